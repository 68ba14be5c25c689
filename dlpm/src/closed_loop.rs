//! The assembled loop without FMI: [`Plant`] and [`Controller`] stepped in-process with the
//! communication order of the Python master (Jacobi, docs/design.md §5): at t_k the controller
//! reads y(t_k) and computes currents that the plant applies over [t_{k+1}, t_{k+2}] — one
//! sample of computational delay. The same scenario through the FMUs must give the same numbers
//! (the FMUs wrap these two structs); this runner is ~4× faster than any FMI master and is
//! what `dlpm closed-loop` uses to look into a scenario.

use crate::control::controller::{Controller, ControllerConfig, ControllerOutputs, NominalModel};
use crate::plant::{Plant, PlantConfig, PlantInputs, N_AMPLIFIERS};
use serde::Serialize;

/// What one run measured over the evaluation window [from_s, end].
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Start of the evaluation window, s.
    pub from_s: f64,
    /// RMS of q̂ − r per rigid-body axis [x y z χ ψ ζ] over the window, m and rad.
    pub rms_error: [f64; 6],
    /// Peak |q̂ − r| per axis over the window, m and rad.
    pub peak_error: [f64; 6],
    /// Time of the x peak, s.
    pub peak_x_time_s: f64,
    /// RMS of the true pose minus the reference (the metrology offset included), m and rad.
    pub rms_true_error: [f64; 6],
    /// Number of samples in the window at which any amplifier changed its coil.
    pub selection_changes: usize,
    /// Peak |q_f,k| of the flexible modes over the window (modal coordinates, √kg·m).
    pub peak_q_f: Vec<f64>,
    /// Peak |W − Ŵ| over the window, N and N·m: the wrench the plant's true Γ(q) gives the
    /// applied currents against what the controller's nominal Γ̂(q̂) predicted for them
    /// (`Wpred`) — the commutation's model error as the plate feels it.
    pub peak_wrench_error: [f64; 6],
    /// RMS of the same, N and N·m.
    pub rms_wrench_error: [f64; 6],
    /// RMS of the true modal forces F_f on the plate per flexible mode, N/√kg (what excites the
    /// modes: with overactuation the controller means them to be zero on S_f).
    pub rms_modal_force: Vec<f64>,
    /// RMS of F_f minus the controller's prediction `Ffpred` for the same currents, N/√kg.
    pub rms_modal_force_error: Vec<f64>,
    /// Peak |i| over all amplifiers in the window, A.
    pub peak_current_a: f64,
    /// The error that stopped the run, if any (the summary covers the steps before it).
    pub error: Option<String>,
}

/// Puts the plate where the controller holds it: the controller's set-point (metrology frame)
/// through the plant's true metrology offset into the stator frame. The loop then starts
/// without the 100 µm offset transient (the integrators still learn the model error).
pub fn start_at_set_point(plant: &mut PlantConfig, ctrl: &ControllerConfig) {
    let r = [ctrl.x_ref, ctrl.y_ref, ctrl.z_ref, 0.0, 0.0, 0.0];
    plant.initial_pose = plant.realism.metrology_offset.to_stator(&r);
}

/// One sample of the loop, handed to the observer of [`run`].
pub struct Sample<'a> {
    pub t: f64,
    pub plant: &'a Plant,
    pub ctrl: &'a ControllerOutputs,
    /// Whether the selection changed at this sample.
    pub switched: bool,
}

/// How long a run is and what it evaluates.
#[derive(Clone, Copy, Debug)]
pub struct Span {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Start of the evaluation window, s.
    pub from_s: f64,
    /// Communication step, s (the controller's T_s: it samples once per step).
    pub step_s: f64,
    /// Whether the plant's offset reading `offset_meas` reaches the controller (the
    /// eddy-current sensors connected, as on the rig); false holds it at zero.
    pub offset_reading: bool,
}

/// Runs the span from the two configurations; statistics over t ≥ `from_s`. `observe` sees
/// every sample.
pub fn run(
    plant_cfg: PlantConfig,
    ctrl_cfg: &ControllerConfig,
    model: &NominalModel,
    span: Span,
    log: &dyn Fn(&str),
    observe: &mut dyn FnMut(&Sample),
) -> Result<Summary, String> {
    let plant = Plant::new(plant_cfg, None, log)?;
    run_plant(plant, ctrl_cfg, model, span, observe)
}

/// [`run`] with a plant already built (fresh, at its initial state): repeated trials on one
/// machine share its tables (`Plant::from_parts` with the same plate and tables, another
/// noise seed if wanted).
pub fn run_plant(
    mut plant: Plant,
    ctrl_cfg: &ControllerConfig,
    model: &NominalModel,
    span: Span,
    observe: &mut dyn FnMut(&Sample),
) -> Result<Summary, String> {
    let Span {
        duration_s,
        from_s,
        step_s: h_s,
        offset_reading,
    } = span;
    if !(h_s.is_finite() && h_s > 0.0) {
        return Err(format!("step: expected > 0 s, got {h_s}"));
    }
    if !(duration_s.is_finite() && duration_s >= 0.0) {
        return Err(format!("duration: expected >= 0 s, got {duration_s}"));
    }
    let mut ctrl = Controller::new(ctrl_cfg, model)?;
    let mut out = ControllerOutputs::new(&ctrl);
    if offset_reading {
        ctrl.set_offset_reading(&plant.outputs().offset_meas)?;
    }
    ctrl.initial_outputs(0.0, &mut out)?;
    let mut i = out.i.clone();
    let mut sel = out.sel.clone();
    if i.len() != N_AMPLIFIERS {
        return Err(format!(
            "controller drives {} amplifiers, the plant has {N_AMPLIFIERS}",
            i.len()
        ));
    }
    let n = (duration_s / h_s).round() as usize;
    let nf = plant.outputs().q_f.len();
    let mut s = Summary {
        duration_s,
        from_s,
        rms_error: [0.0; 6],
        peak_error: [0.0; 6],
        peak_x_time_s: 0.0,
        rms_true_error: [0.0; 6],
        selection_changes: 0,
        peak_q_f: vec![0.0; nf],
        peak_wrench_error: [0.0; 6],
        rms_wrench_error: [0.0; 6],
        rms_modal_force: vec![0.0; nf],
        rms_modal_force_error: vec![0.0; nf],
        peak_current_a: 0.0,
        error: None,
    };
    let mut count = 0usize;
    // Ŵ predicted for the currents the plant applies this step (sent one sample earlier)
    let mut w_pred = out.w_pred;
    let mut ff_pred = out.ff_pred.clone();
    for k in 0..n {
        let t = k as f64 * h_s;
        let y = plant.outputs().readings.y;
        if offset_reading {
            ctrl.set_offset_reading(&plant.outputs().offset_meas)?;
        }
        if let Err(e) = ctrl.step(t, &y, &mut out) {
            s.error = Some(format!("controller at t = {t} s: {e}"));
            break;
        }
        let switched = out.sel != sel;
        if t >= from_s {
            count += 1;
            s.selection_changes += switched as usize;
            for a in 0..6 {
                let e = out.qhat[a] - out.r[a];
                s.rms_error[a] += e * e;
                if e.abs() > s.peak_error[a] {
                    s.peak_error[a] = e.abs();
                    if a == 0 {
                        s.peak_x_time_s = t;
                    }
                }
                let et = plant.outputs().q_r[a] - out.r[a];
                s.rms_true_error[a] += et * et;
            }
            for (p, q) in s.peak_q_f.iter_mut().zip(&plant.outputs().q_f) {
                *p = p.max(q.abs());
            }
            s.peak_current_a = out.i.iter().fold(s.peak_current_a, |a, v| a.max(v.abs()));
        }
        observe(&Sample {
            t,
            plant: &plant,
            ctrl: &out,
            switched,
        });
        let inputs = PlantInputs {
            currents_a: &i,
            sel: &sel,
        };
        if let Err(e) = plant.step(&inputs, h_s) {
            s.error = Some(format!("plant: {e}"));
            break;
        }
        if t >= from_s {
            for (a, (w, p)) in plant.outputs().wrench.iter().zip(&w_pred).enumerate() {
                let e = w - p;
                s.peak_wrench_error[a] = s.peak_wrench_error[a].max(e.abs());
                s.rms_wrench_error[a] += e * e;
            }
            let f = &plant.outputs().modal_force;
            for k in 0..nf.min(ff_pred.len()) {
                s.rms_modal_force[k] += f[k] * f[k];
                s.rms_modal_force_error[k] += (f[k] - ff_pred[k]).powi(2);
            }
        }
        w_pred = out.w_pred;
        ff_pred.copy_from_slice(&out.ff_pred);
        i.copy_from_slice(&out.i);
        sel.copy_from_slice(&out.sel);
    }
    let c = count.max(1) as f64;
    for a in 0..6 {
        s.rms_error[a] = (s.rms_error[a] / c).sqrt();
        s.rms_true_error[a] = (s.rms_true_error[a] / c).sqrt();
        s.rms_wrench_error[a] = (s.rms_wrench_error[a] / c).sqrt();
    }
    for v in s
        .rms_modal_force
        .iter_mut()
        .chain(s.rms_modal_force_error.iter_mut())
    {
        *v = (*v / c).sqrt();
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrology::estimation::MetrologyOffset;
    use crate::plant::Realism;

    use crate::control::controller::nominal_for_tests as nominal;

    /// Standstill on the switching line x = 0 with the unknown metrology offset of §3.7 (so Γ̂
    /// is evaluated 0.14 mm off and the two copies of an amplifier carry different model
    /// errors): with the switching hysteresis the coils stay put and the rigid-body error is
    /// noise-level (< 10 nm RMS per translation); without it the selection
    /// flips with the noise and every flip leaves a transient of some 100 nm. The flips come
    /// at random (measured: 11 between 1 and 3 s, none between 2 and 3 s), so the run without
    /// hysteresis is judged from 1 s on.
    #[test]
    fn hysteresis_keeps_the_standstill_error_at_noise_level_on_a_switching_line() {
        let run_with = |h: f64, from_s: f64| {
            let ctrl = ControllerConfig {
                x_ref: 0.0,
                y_ref: -0.02,
                switch_hysteresis_m: h,
                ..ControllerConfig::default()
            };
            let mut plant = PlantConfig {
                realism: Realism {
                    metrology_offset: MetrologyOffset {
                        translation_m: [100e-6, 100e-6, 20e-6],
                        rotation_z_rad: 50e-6,
                    },
                    ..Realism::off()
                },
                ..PlantConfig::default()
            };
            start_at_set_point(&mut plant, &ctrl);
            let span = Span {
                duration_s: 3.0,
                from_s,
                step_s: ctrl.ts_s,
                offset_reading: false,
            };
            run(plant, &ctrl, nominal(), span, &|_| {}, &mut |_| {}).unwrap()
        };
        let held = run_with(crate::control::controller::SWITCH_HYSTERESIS_DEFAULT_M, 2.0);
        let plain = run_with(0.0, 1.0);
        println!("with hysteresis {held:?}\nwithout {plain:?}");
        assert!(held.error.is_none() && plain.error.is_none());
        assert_eq!(held.selection_changes, 0);
        assert!(held.rms_error[..3].iter().all(|e| *e < 10e-9), "{held:?}");
        assert!(plain.selection_changes > 0);
        assert!(plain.rms_error[..3].iter().any(|e| *e > 20e-9), "{plain:?}");
    }

    /// Mode 1 driven at resonance, nominal plant: 0.3 A at its frequency on amplifier 11 at
    /// (0, −20) mm, the controller's `modal_damping` ζ_a. Returns (peak |q_1| over
    /// [from, t_end], the closed form |Γ_f1,d| i_d / (2(ζ + ζ_a)ω_1²)). The coupling is read from
    /// the tables at the pose, not from the run.
    fn mode_1_at_resonance(zeta_a: f64, t_end: f64, from: f64) -> (f64, f64) {
        use crate::em::actuation::Actuation;
        let m = nominal();
        let (x, y, amp, i_d) = (0.0, -0.02, 11usize, 0.3);
        let w1 = m.plate.omega_rad_s[0];
        let ctrl = ControllerConfig {
            x_ref: x,
            y_ref: y,
            dist_amp: i_d,
            dist_freq: w1 / (2.0 * std::f64::consts::PI),
            dist_coil: amp,
            modal_damping: zeta_a,
            ..ControllerConfig::default()
        };
        let plant = PlantConfig {
            realism: Realism::off(),
            initial_pose: m.geometry.nominal_pose(x, y).to_array(),
            ..PlantConfig::default()
        };
        let zeta = plant.damping_ratio;
        let act = Actuation::new(&m.geometry.coils, &m.tables).unwrap();
        let sel = m.geometry.coils.selection(&m.geometry.nominal_pose(x, y));
        let sel: Vec<i32> = sel.iter().map(|q| *q as i32).collect();
        let mut g = vec![0.0; act.n_out() * sel.len()];
        act.gamma(&m.tables, &plant.initial_pose, &sel, &mut g)
            .unwrap();
        let coupling = g[(amp - 1) * act.n_out() + 6]; // N/√kg per A on mode 1
        let want = coupling.abs() * i_d / (2.0 * (zeta + zeta_a) * w1 * w1);
        let mut peak = 0.0f64;
        let span = Span {
            duration_s: t_end,
            from_s: 0.0,
            step_s: ctrl.ts_s,
            offset_reading: false,
        };
        let s = run(plant, &ctrl, m, span, &|_| {}, &mut |smp| {
            if smp.t >= from {
                peak = peak.max(smp.plant.outputs().q_f[0].abs());
            }
        })
        .unwrap();
        assert!(s.error.is_none(), "{s:?}");
        println!("ζ_a = {zeta_a}: |q_1| {peak:.4e} against |Γ_f1,d| i_d/(2(ζ+ζ_a)ω²) = {want:.4e} (coupling {coupling:.3} N/√kg per A)");
        (peak, want)
    }

    /// Exp. 2 from first principles: the overactuated commutation holds the modal forces of the
    /// other 39 amplifiers at zero, so in steady state the mode is a driven oscillator at
    /// resonance, |q_1| = |Γ_{f1,d}| i_d / (2 ζ ω_1²) (3). This ties the tables, the modal
    /// propagation, the disturbance generator and the commutation together; measured 0.07 %
    /// apart.
    #[test]
    fn disturbance_at_resonance_drives_mode_1_to_the_closed_form_amplitude() {
        // 6 time constants 1/(ζω) ≈ 0.42 s to steady state, then the peak over 0.1 s
        let (peak, want) = mode_1_at_resonance(0.0, 0.55, 0.45);
        assert!((peak / want - 1.0).abs() < 0.01, "{peak} vs {want}");
    }

    /// The modal damping (`modal_damping` ζ_a, from q̂_f of the nine beams, delay compensated
    /// at ω_1) adds ζ_a to mode 1's damping ratio: 11× below the undamped amplitude for
    /// ζ_a = 0.1. (At resonance this does not tell the delay compensation apart, the lost
    /// damping and the added stiffness nearly cancel there; the controller's own test does.)
    #[test]
    fn modal_damping_adds_its_ratio_to_the_driven_mode() {
        // 1/((ζ + ζ_a)ω) = 6.4 ms: steady after 0.2 s
        let (peak, want) = mode_1_at_resonance(0.1, 0.3, 0.2);
        assert!((peak / want - 1.0).abs() < 0.03, "{peak} vs {want}");
    }
}
