// Index loops over several pose arrays at once read like the claims they check.
#![allow(clippy::needless_range_loop)]
use super::*;
use crate::control::feedback::TS_S;
use crate::control::learning::LearnedFeedforward;
use crate::em::actuation::Actuation;
use crate::geometry::Pose;
use crate::mechanics::propagation::{PlateState, Propagator};
use crate::metrology::estimation::{MetrologyOffset, MAX_EST_MODES};
use crate::metrology::sensors::Readings;
use crate::metrology::sensors::{SensorLayout, Sensors, N_LIFM};
use crate::rng::Rng;

use super::nominal_for_tests as nominal;

/// Noise-free beams, no table tilt, the auxiliary grid shrunk to ±20 mm: the default
/// ±120 mm grid leaves the top mirror beyond ~±40 mm of stroke and `read_exact` then
/// errors; aux beams do not enter the estimate.
fn exact_layout() -> SensorLayout {
    SensorLayout {
        noise_rms_m: 0.0,
        top_table_spacing_m: 0.0,
        aux_x_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
        aux_y_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
        ..SensorLayout::default()
    }
}

/// Noise-free readings of the rigid, undeformed plate at pose q (metrology = stator frame).
fn readings(q: &[f64; 6]) -> [f64; N_LIFM] {
    let m = nominal();
    let mut s = Sensors::new(&m.plate, exact_layout(), 1).unwrap();
    let mut r = Readings::default();
    s.read_exact(&m.plate, q, &vec![0.0; m.plate.n_flexible()], &mut r)
        .unwrap();
    r.y
}

fn z0() -> f64 {
    ControllerConfig::default().z_ref
}

fn controller(cfg: &ControllerConfig) -> (Controller, ControllerOutputs) {
    let c = Controller::new(cfg, nominal()).unwrap();
    let o = ControllerOutputs::new(&c);
    (c, o)
}

/// The modal damping's force for a mode vibrating at its own frequency is −2ζ_aω times the
/// velocity at the time the force acts (1.5 samples after the reading), exactly; without
/// the delay compensation it would be 16° (mode 1) and 39° (mode 2) late.
#[test]
fn modal_damping_demands_the_velocity_at_the_time_the_force_acts() {
    let cfg = ControllerConfig {
        modal_damping: 0.1,
        ..ControllerConfig::default()
    };
    let (mut c, _) = controller(&cfg);
    assert_eq!(c.damped, 2);
    let ts = cfg.ts_s;
    let act = cfg.lead_samples() * ts;
    let mut worst = 0.0f64;
    for k in 0..2 {
        let w = nominal().plate.omega_rad_s[k];
        let a = 1e-5;
        for n in 1..200 {
            let q = |t: f64| a * (w * t).sin();
            let (t, t_last) = (n as f64 * ts, (n - 1) as f64 * ts);
            let mut last = [0.0; MAX_EST_MODES];
            let mut now = [0.0; MAX_EST_MODES];
            last[k] = q(t_last);
            now[k] = q(t);
            c.state.qf_last = Some(last);
            let f = c.modal_damping_demand(&now);
            let want = -2.0 * cfg.modal_damping * w * (a * w * (w * (t + act)).cos());
            let scale = 2.0 * cfg.modal_damping * w * a * w;
            worst = worst.max((f[k] - want).abs() / scale);
            assert_eq!(f[1 - k], 0.0);
        }
    }
    println!("worst |F − F_wanted| / amplitude: {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
    c.state.qf_last = None;
    assert_eq!(
        c.modal_damping_demand(&[1.0; MAX_EST_MODES]),
        [0.0; MAX_EST_MODES]
    );
    // refused where it cannot act
    for bad in [
        ControllerConfig {
            modal_damping: 0.1,
            nf_est: 0,
            ..ControllerConfig::default()
        },
        ControllerConfig {
            modal_damping: 0.1,
            commutation: Commutation::RigidBody,
            ..ControllerConfig::default()
        },
    ] {
        let e = Controller::new(&bad, nominal()).unwrap_err();
        assert!(e.contains("config key modal_damping"), "{e}");
    }
    let e = ControllerConfig {
        modal_damping: -0.1,
        ..ControllerConfig::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.contains("modal_damping"), "{e}");
}

/// Γ̂ of the last step, recomputed independently through `Actuation` at the output q̂, sel.
fn gamma_at(out: &ControllerOutputs) -> (Vec<f64>, usize) {
    let m = nominal();
    let act = Actuation::new(&m.geometry.coils, &m.tables).unwrap();
    let mut g = vec![0.0; act.n_out() * 40];
    act.gamma(&m.tables, &out.qhat, &out.sel, &mut g).unwrap();
    (g, act.n_out())
}

/// Worst |Σ_k Γ_rk i_k − d_r| / Σ_k |Γ_rk i_k| over rows 0..d.len(), coils `skip` excluded.
fn worst_residual(g: &[f64], n_out: usize, i: &[f64], d: &[f64], skip: Option<usize>) -> f64 {
    let mut worst = 0.0f64;
    for (r, dr) in d.iter().enumerate() {
        let (mut sum, mut mag) = (0.0, 0.0);
        for (k, ik) in i.iter().enumerate() {
            if Some(k) == skip {
                continue;
            }
            sum += g[k * n_out + r] * ik;
            mag += (g[k * n_out + r] * ik).abs();
        }
        worst = worst.max((sum - dr).abs() / mag.max(1e-300));
    }
    worst
}

const POSE: [f64; 6] = [0.031, -0.022, 0.0, 2e-4, -3e-4, 2e-3];

fn pose() -> [f64; 6] {
    let mut q = POSE;
    q[2] = z0() + 1e-4;
    q
}

#[test]
fn estimate_equals_the_pose_of_a_rigid_plate_and_applies_the_assumed_offset() {
    let q = pose();
    let y = readings(&q);
    let (mut c, mut o) = controller(&ControllerConfig::default());
    c.step(0.0, &y, &mut o).unwrap();
    for k in 0..6 {
        assert!(
            (o.qhat[k] - q[k]).abs() < 1e-12,
            "{k}: {} vs {}",
            o.qhat[k],
            q[k]
        );
    }
    let off = MetrologyOffset {
        translation_m: [1e-4, -1e-4, 2e-5],
        rotation_z_rad: 5e-5,
    };
    let cfg = ControllerConfig {
        metrology_offset: off,
        ..ControllerConfig::default()
    };
    let (mut c, mut o) = controller(&cfg);
    c.step(0.0, &y, &mut o).unwrap();
    let want = off.to_stator(&q);
    for k in 0..6 {
        assert!((o.qhat[k] - want[k]).abs() < 1e-12, "{k}");
    }
}

#[test]
fn overactuated_currents_deliver_the_wrench_and_zero_modal_forces_to_1e_9() {
    let q = pose();
    let y = readings(&q);
    let (mut c, mut o) = controller(&ControllerConfig::default());
    for k in 0..5 {
        c.step(k as f64 * 1e-4, &y, &mut o).unwrap();
    }
    assert_eq!(c.commutation_rows(), 10);
    // The set-point (0, 0, z0) is away from the pose: feedback acts on every DOF.
    assert!(o.what.iter().all(|w| w.abs() > 1e-6), "{:?}", o.what);
    let (g, n_out) = gamma_at(&o);
    assert_eq!(g, c.gamma(), "Γ̂ is the nominal tables' at q̂ and sel");
    let mut d = o.what.to_vec();
    d.extend([0.0; 4]);
    let res = worst_residual(&g, n_out, &o.i, &d, None);
    println!("worst relative residual of Γ̂_ext i = [Ŵ; 0]: {res:.2e}");
    assert!(res < 1e-9, "{res}");
    // The prediction output is the same product over all rows.
    for r in 0..6 {
        assert!((o.w_pred[r] - o.what[r]).abs() <= 1e-9 * o.what[r].abs().max(1.0));
    }
    assert!(o.ff_pred[..4].iter().all(|f| f.abs() < 1e-9));
    assert!(o.sel.iter().all(|s| (1..=4).contains(s)));
    assert!(!o.status.rank_deficient && !o.rank_warning_due);
}

#[test]
fn disturbance_amplifier_carries_exactly_i_d_and_is_left_out_unless_fed_forward() {
    let q = pose();
    let y = readings(&q);
    let t = 37e-4;
    let base = ControllerConfig {
        dist_coil: 7,
        dist_amp: 0.3,
        dist_freq: 226.5,
        ..ControllerConfig::default()
    };
    let i_d = 0.3 * (2.0 * std::f64::consts::PI * 226.5 * t).sin();
    for ff in [false, true] {
        let (mut c, mut o) = controller(&ControllerConfig {
            ff_oa: ff,
            ..base.clone()
        });
        c.step(t, &y, &mut o).unwrap();
        assert_eq!(o.i[6].to_bits(), i_d.to_bits());
        assert_eq!(o.i_dist, i_d);
        let (g, n_out) = gamma_at(&o);
        let mut d = o.what.to_vec();
        d.extend([0.0; 4]);
        // Commutated coils alone deliver [Ŵ; 0] − (ff ? Γ̂_d i_d : 0) ...
        let mut d_comm = d.clone();
        if ff {
            for (r, v) in d_comm.iter_mut().enumerate() {
                *v -= g[6 * n_out + r] * i_d;
            }
        }
        let res = worst_residual(&g, n_out, &o.i, &d_comm, Some(6));
        assert!(res < 1e-9, "ff {ff}: commutated residual {res}");
        // ... so with (13) all 40 deliver the demand, and without it the disturbance's
        // share Γ̂_d i_d is what is left over.
        let res_all = worst_residual(&g, n_out, &o.i, &d, None);
        if ff {
            assert!(res_all < 1e-9, "{res_all}");
        } else {
            assert!(res_all > 1e-4, "{res_all}");
        }
    }
}

#[test]
fn rigid_body_commutation_leaves_the_modal_forces_free_with_smaller_currents() {
    let q = pose();
    let y = readings(&q);
    let run = |commutation| {
        let (mut c, mut o) = controller(&ControllerConfig {
            commutation,
            ..ControllerConfig::default()
        });
        c.step(0.0, &y, &mut o).unwrap();
        (c.commutation_rows(), o)
    };
    let (rows_rb, rb) = run(Commutation::RigidBody);
    let (rows_oa, oa) = run(Commutation::Overactuated);
    assert_eq!((rows_rb, rows_oa), (6, 10));
    assert_eq!(rb.what, oa.what);
    let (g, n_out) = gamma_at(&rb);
    assert!(worst_residual(&g, n_out, &rb.i, &rb.what, None) < 1e-9);
    let norm = |i: &[f64]| i.iter().map(|v| v * v).sum::<f64>().sqrt();
    let peak = nominal().tables.top.peak.clone();
    let rb_modal = rb.ff_pred[..4].iter().map(|f| f.abs()).fold(0.0, f64::max);
    let oa_modal = oa.ff_pred[..4].iter().map(|f| f.abs()).fold(0.0, f64::max);
    println!(
            "|F_f,1..4| rigid-body {rb_modal:.3e}, overactuated {oa_modal:.3e}; ‖i‖ {:.4} vs {:.4} A (modal peaks per A {:?})",
            norm(&rb.i),
            norm(&oa.i),
            &peak[6..10]
        );
    assert!(rb_modal > 1e-6 * norm(&rb.i) * peak[6]);
    assert!(oa_modal < 1e-9 * rb_modal.max(1e-9));
    // More constraints, same minimum-norm problem: never smaller currents.
    assert!(norm(&oa.i) >= norm(&rb.i) * (1.0 - 1e-12));
}

#[test]
fn levitation_at_rest_at_the_set_point_needs_the_weight_only_well_inside_the_amplifier_limit() {
    let cfg = ControllerConfig {
        x_ref: 0.05,
        y_ref: -0.04,
        ..ControllerConfig::default()
    };
    let q = [cfg.x_ref, cfg.y_ref, cfg.z_ref, 0.0, 0.0, 0.0];
    let y = readings(&q);
    let (mut c, mut o) = controller(&cfg);
    c.step(0.0, &y, &mut o).unwrap();
    let mg = nominal().geometry.plate.mass_properties().mass_kg
        * crate::control::feedback::GRAVITY_M_PER_S2;
    let want = [0.0, 0.0, mg, 0.0, 0.0, 0.0];
    for k in 0..6 {
        assert!((o.what[k] - want[k]).abs() < 1e-6, "Ŵ {k}: {}", o.what[k]);
        assert!((o.w_pred[k] - o.what[k]).abs() < 1e-9 * mg);
    }
    let imax = o.i.iter().map(|v| v.abs()).fold(0.0, f64::max);
    println!("levitation: m g = {mg:.3} N, max |i| = {imax:.3} A");
    assert!(imax > 0.1 && imax < 0.5 * nominal().geometry.coils.amplifier_limit_a);
    // Before any reading the FMU outputs the same feedforward currents at the set-point.
    let (mut c2, mut o2) = controller(&cfg);
    c2.initial_outputs(0.0, &mut o2).unwrap();
    assert_eq!(o2.what, want);
    for (a, b) in o2.i.iter().zip(&o.i) {
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    }
    assert_eq!(
        c2.state(),
        &c2.initial,
        "initial outputs leave the state alone"
    );
}

/// Hysteresis: on the switching line x = 0 a plate jittering ±0.3 mm keeps its coils (each
/// flip would step the force by the copies' model error); 0.6 mm past the line (beyond the
/// 0.5 mm default) it switches, and coming back to 0.3 mm past keeps the new copies.
/// Without hysteresis every crossing switches.
#[test]
fn switching_hysteresis_holds_the_coils_on_a_switching_line() {
    let run = |h: f64, xs: &[f64]| -> Vec<Vec<i32>> {
        let cfg = ControllerConfig {
            switch_hysteresis_m: h,
            y_ref: -0.02,
            ..ControllerConfig::default()
        };
        let (mut c, mut o) = controller(&cfg);
        xs.iter()
            .enumerate()
            .map(|(k, x)| {
                let q = [*x, -0.02, z0(), 0.0, 0.0, 0.0];
                c.step(k as f64 * 1e-4, &readings(&q), &mut o).unwrap();
                o.sel.clone()
            })
            .collect()
    };
    let jitter = [-3e-4, 3e-4, -3e-4, 3e-4, -3e-4, 6e-4, 3e-4];
    let held = run(SWITCH_HYSTERESIS_DEFAULT_M, &jitter);
    assert!(held[..5].iter().all(|s| *s == held[0]), "{held:?}");
    assert_ne!(held[5], held[4], "0.6 mm past the line must switch");
    assert_eq!(held[6], held[5]);
    let plain = run(0.0, &jitter);
    let flips = plain.windows(2).filter(|w| w[0] != w[1]).count();
    assert_eq!(flips, 5, "{plain:?}");
    // the nearest-copy selection either side is what the hysteresis switches between
    assert_eq!(held[5], plain[5]);
    assert_eq!(held[0], plain[0]);
}

/// The held selection is part of the state: restored, the next sample holds the same
/// coils; a state with a bad selection is refused with a message.
#[test]
fn the_held_selection_round_trips_through_the_state() {
    let cfg = ControllerConfig {
        y_ref: -0.02,
        ..ControllerConfig::default()
    };
    let (mut a, mut o) = controller(&cfg);
    let q = |x: f64| [x, -0.02, z0(), 0.0, 0.0, 0.0];
    a.step(0.0, &readings(&q(-3e-4)), &mut o).unwrap();
    let saved = a.state().clone();
    assert_eq!(saved.sel, o.sel);
    let (mut b, mut ob) = controller(&cfg);
    b.restore(&saved).unwrap();
    a.step(1e-4, &readings(&q(3e-4)), &mut o).unwrap();
    b.step(1e-4, &readings(&q(3e-4)), &mut ob).unwrap();
    assert_eq!(o.sel, ob.sel);
    assert_eq!(o.i, ob.i);
    let mut bad = saved.clone();
    bad.sel[3] = 7;
    let e = b.restore(&bad).unwrap_err();
    assert!(e.contains("sel"), "{e}");
}

#[test]
fn switching_is_the_coil_arrays_nearest_copy_rule() {
    let (c, _) = controller(&ControllerConfig::default());
    let coils = &nominal().geometry.coils;
    let mut rng = Rng::new(5);
    let mut sel = vec![0i32; 40];
    let mut poses: Vec<(f64, f64)> = (0..400)
        .map(|_| (0.34 * rng.uniform() - 0.17, 0.34 * rng.uniform() - 0.17))
        .collect();
    // Exact ties (the plate's centre on a symmetry line of the coil pattern).
    poses.extend([(0.0, 0.0), (0.0, 0.05), (0.175, 0.0), (-0.035, 0.0875)]);
    for (x, y) in poses {
        c.select(x, y, &mut sel);
        let want: Vec<i32> = coils
            .selection(&Pose::from_array([x, y, z0(), 0.0, 0.0, 0.0]))
            .iter()
            .map(|s| *s as i32)
            .collect();
        assert_eq!(sel, want, "at ({x}, {y})");
    }
}

/// A trajectory of poses for the state tests: a slow wobble in every DOF.
fn wobble(k: usize) -> [f64; 6] {
    let t = k as f64 * 1e-4;
    let s = (2.0 * std::f64::consts::PI * 30.0 * t).sin();
    [
        1e-5 * s,
        -2e-5 * s,
        z0() + 3e-6 * s,
        1e-6 * s,
        -1e-6 * s,
        2e-6 * s,
    ]
}

/// Every output bit for bit; of the solve status only the decision (the σ values are the
/// solver's warm-started estimates, not part of the state: docs/controller.md §7).
fn assert_same(a: &ControllerOutputs, b: &ControllerOutputs, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.i), bits(&b.i), "{what}: i");
    assert_eq!(a.sel, b.sel, "{what}: sel");
    for (x, y, n) in [
        (&a.qhat[..], &b.qhat[..], "qhat"),
        (&a.r[..], &b.r[..], "r"),
        (&a.what[..], &b.what[..], "what"),
        (&a.ffhat[..], &b.ffhat[..], "ffhat"),
        (&a.w_pred[..], &b.w_pred[..], "w_pred"),
        (&a.ff_pred[..], &b.ff_pred[..], "ff_pred"),
    ] {
        assert_eq!(bits(x), bits(y), "{what}: {n}");
    }
    assert_eq!(a.i_dist.to_bits(), b.i_dist.to_bits(), "{what}: i_dist");
    assert_eq!(
        (a.status.rank_deficient, a.status.rank, a.rank_warning_due),
        (b.status.rank_deficient, b.status.rank, b.rank_warning_due),
        "{what}: status"
    );
    assert!((a.status.sigma_min / b.status.sigma_min - 1.0).abs() < 1e-6);
}

#[test]
fn state_round_trip_through_json_continues_bit_identically() {
    let cfg = ControllerConfig {
        dist_coil: 12,
        dist_amp: 0.3,
        dist_freq: 546.5,
        ff_oa: true,
        traj_dx: 0.002,
        t_move: 0.001,
        // its differentiator's last q̂_f is state too
        modal_damping: 0.1,
        ..ControllerConfig::default()
    };
    let (mut a, mut oa) = controller(&cfg);
    for k in 0..30 {
        a.step(k as f64 * 1e-4, &readings(&wobble(k)), &mut oa)
            .unwrap();
    }
    let json = serde_json::to_string(a.state()).unwrap();
    let saved: ControllerState = serde_json::from_str(&json).unwrap();
    assert_eq!(&saved, a.state());
    let (mut b, mut ob) = controller(&cfg);
    b.restore(&saved).unwrap();
    for k in 30..60 {
        let y = readings(&wobble(k));
        let t = k as f64 * 1e-4;
        a.step(t, &y, &mut oa).unwrap();
        b.step(t, &y, &mut ob).unwrap();
        assert_same(&oa, &ob, &format!("sample {k}"));
    }
    // A state from another design is refused.
    let (mut other, _) = controller(&ControllerConfig {
        bandwidth: 12.0,
        ..cfg.clone()
    });
    let e = other.restore(&saved).unwrap_err();
    assert!(e.contains("feedback design"), "{e}");
}

#[test]
fn a_failed_rank_condition_is_reported_once_and_least_squares_currents_go_on() {
    // rcond_min above the real Γ̂_ext's σ_min/σ_max (≈ 0.1) makes (11) fail everywhere.
    let cfg = ControllerConfig {
        rcond_min: 0.5,
        ..ControllerConfig::default()
    };
    let (mut c, mut o) = controller(&cfg);
    let y = readings(&pose());
    let mut due = vec![];
    for k in 0..3 {
        c.step(k as f64 * 1e-4, &y, &mut o).unwrap();
        assert!(
            o.status.rank_deficient && o.status.rank < 10,
            "{:?}",
            o.status
        );
        assert!(o.i.iter().all(|v| v.is_finite()));
        due.push(o.rank_warning_due);
    }
    assert_eq!(due, [true, false, false]);
    let msg = c.rank_warning(0.0, &o);
    assert!(msg.contains("σ_min") && msg.contains("q̂"), "{msg}");
    c.reset();
    c.step(0.0, &y, &mut o).unwrap();
    assert!(o.rank_warning_due, "re-armed by the reset");
}

#[test]
fn reset_clears_integrators_and_the_warm_start() {
    let (mut c, mut o) = controller(&ControllerConfig::default());
    for k in 0..20 {
        c.step(k as f64 * 1e-4, &readings(&wobble(k)), &mut o)
            .unwrap();
    }
    let y = readings(&wobble(3));
    c.reset();
    c.step(0.0, &y, &mut o).unwrap();
    let (mut fresh, mut of) = controller(&ControllerConfig::default());
    fresh.step(0.0, &y, &mut of).unwrap();
    assert_same(&o, &of, "after reset");
    assert_eq!(c.state(), fresh.state());
}

#[test]
fn nf_ctrl_that_splits_a_near_degenerate_pair_is_refused_naming_both_frequencies() {
    let plate = &nominal().plate;
    let f = plate.frequencies_hz();
    let gap = f[4] / f[3] - 1.0;
    println!(
        "nominal plate flexible frequencies {f:.2?} Hz; modes 4/5 gap {:.3} %",
        100.0 * gap
    );
    // A tolerance above the 4/5 gap refuses nf_ctrl = 4 ...
    let cfg = ControllerConfig {
        pair_tolerance: 2.0 * gap,
        ..ControllerConfig::default()
    };
    let e = Controller::new(&cfg, nominal()).unwrap_err();
    assert!(e.contains("nf_ctrl = 4"), "{e}");
    assert!(
        e.contains(&format!("{:.2} Hz", f[3])) && e.contains(&format!("{:.2} Hz", f[4])),
        "{e}"
    );
    // ... but not nf_ctrl = 5 (both) or the rigid-body commutation (no S_f).
    let mut ok = cfg.clone();
    ok.nf_ctrl = 5;
    if plate.pair_split_by_cut(5, ok.pair_tolerance).is_none() {
        assert!(Controller::new(&ok, nominal()).is_ok());
    }
    ok.nf_ctrl = 4;
    ok.commutation = Commutation::RigidBody;
    assert!(Controller::new(&ok, nominal()).is_ok());
    // Above n_f: refused.
    let e = Controller::new(
        &ControllerConfig {
            nf_ctrl: 10,
            ..ControllerConfig::default()
        },
        nominal(),
    )
    .unwrap_err();
    assert!(e.contains("nf_ctrl") && e.contains("got 10"), "{e}");
}

/// The learned wrench enters Ŵ (and only Ŵ: the feedback part is the same) at t − t_move,
/// in the first-sample path too; a learned_ff of another T_s or with NaN is refused with
/// its key, from a config file and from a struct alike.
#[test]
fn learned_feedforward_is_added_to_the_wrench_demand_and_a_bad_one_is_refused() {
    let q = pose();
    let y = readings(&q);
    let learned = LearnedFeedforward {
        ts_s: TS_S,
        t_first_after_move_s: -2e-4,
        wrench: vec![[0.5, -0.25, 1.0, 0.01, -0.02, 0.03]; 3],
    };
    let base = ControllerConfig {
        t_move: 1e-3,
        ..ControllerConfig::default()
    };
    let with = ControllerConfig {
        learned_ff: Some(learned.clone()),
        ..base.clone()
    };
    let (mut a, mut oa) = controller(&base);
    let (mut b, mut ob) = controller(&with);
    a.initial_outputs(0.0, &mut oa).unwrap();
    b.initial_outputs(0.0, &mut ob).unwrap();
    assert_eq!(oa.what, ob.what, "t = 0 is before the first learned sample");
    for k in 0..15 {
        let t = k as f64 * TS_S;
        a.step(t, &y, &mut oa).unwrap();
        b.step(t, &y, &mut ob).unwrap();
        assert_eq!(oa.w_feedback, ob.w_feedback, "k = {k}: same feedback");
        let want = learned.at(t - base.t_move);
        assert_eq!(ob.w_learned, want, "k = {k}");
        for d in 0..6 {
            assert_eq!(ob.what[d], oa.what[d] + want[d], "k = {k}, dof {d}");
        }
        // before the first sample (k < 8) nothing, then the samples, then held
        assert_eq!(want == [0.0; 6], k < 8, "k = {k}");
    }
    let mut early = with.clone();
    early.t_move = 1e-4;
    let (mut c, mut oc) = controller(&early);
    c.initial_outputs(0.0, &mut oc).unwrap();
    assert_eq!(oc.w_learned, learned.wrench[0], "first-sample path");
    let text =
        r#"{"learned_ff": {"ts_s": 0.0002, "t_first_after_move_s": 0, "wrench": [[0,0,0,0,0,0]]}}"#;
    let e = ControllerConfig::default()
        .apply_overrides(text, false)
        .unwrap_err();
    assert!(e.contains("learned_ff.ts_s") && e.contains("0.0002"), "{e}");
    let mut bad = learned;
    bad.wrench[1][2] = f64::NAN;
    let e = Controller::new(
        &ControllerConfig {
            learned_ff: Some(bad),
            ..base
        },
        nominal(),
    )
    .unwrap_err();
    assert!(
        e.contains("learned_ff.wrench[1]") && e.contains("NaN"),
        "{e}"
    );
}

#[test]
fn config_overrides_by_key_and_bad_keys_or_values_are_named() {
    let mut c = ControllerConfig::default();
    c.apply_overrides(
        r#"{"nf_ctrl": 2, "commutation": "rigid_body", "sensors": {"noise_rms_m": 1e-9}}"#,
        false,
    )
    .unwrap();
    assert_eq!((c.nf_ctrl, c.commutation), (2, Commutation::RigidBody));
    assert_eq!(c.sensors.noise_rms_m, 1e-9);
    assert_eq!(c.sensors.x_beams_yz_m, SensorLayout::default().x_beams_yz_m);
    c.apply_overrides("bandwidth = 12.5\ncommutation = 2\n", true)
        .unwrap();
    assert_eq!(
        (c.bandwidth, c.commutation),
        (12.5, Commutation::Overactuated)
    );
    for (text, key) in [
        (r#"{"nf_ctr": 2}"#, "config key nf_ctr: unknown"),
        (r#"{"dist_amp": "big"}"#, "config key dist_amp"),
        (r#"{"commutation": 3}"#, "config key commutation"),
        (r#"{"ts_s": -1e-4}"#, "config key ts_s"),
        (r#"{"dist_freq": 6000}"#, "config key dist_freq"),
        (r#"[1, 2]"#, "top level"),
    ] {
        let e = ControllerConfig::default()
            .apply_overrides(text, false)
            .unwrap_err();
        assert!(e.contains(key), "{text}: {e}");
    }
    let e = Controller::new(
        &ControllerConfig {
            dist_coil: 41,
            ..ControllerConfig::default()
        },
        nominal(),
    )
    .unwrap_err();
    assert!(e.contains("dist_coil") && e.contains("41"), "{e}");
    let e = Controller::new(
        &ControllerConfig {
            x_ref: 0.16,
            traj_dx: 0.1,
            ..ControllerConfig::default()
        },
        nominal(),
    )
    .unwrap_err();
    assert!(e.contains("x_ref + traj_dx"), "{e}");
}

/// End to end on the nominal plant: rigid body + 9 modes propagated exactly (ZOH), forces
/// from the same tables at the true pose, readings from `Sensors`, one sample of delay
/// between the controller's output and the plant. From a 20 µm, 10 µrad offset the loop
/// settles to the set-point, and the overactuated commutation keeps the controlled modes
/// unexcited while the rigid-body one does not.
#[test]
fn closed_loop_on_the_nominal_plant_settles_at_the_set_point() {
    let m = nominal();
    let act = Actuation::new(&m.geometry.coils, &m.tables).unwrap();
    let n_out = act.n_out();
    let mut sensors = Sensors::new(&m.plate, exact_layout(), 1).unwrap();
    for commutation in [Commutation::Overactuated, Commutation::RigidBody] {
        let cfg = ControllerConfig {
            commutation,
            ..ControllerConfig::default()
        };
        let (mut c, mut o) = controller(&cfg);
        let mut prop =
            Propagator::new(m.plate.rigid.clone(), &m.plate.omega_rad_s, &m.plate.zeta).unwrap();
        let mut st = PlateState::at_rest(
            [2e-5, -1e-5, cfg.z_ref + 2e-5, 1e-5, -1e-5, 1e-5],
            m.plate.n_flexible(),
        );
        c.initial_outputs(0.0, &mut o).unwrap();
        let (mut i_applied, mut sel_applied) = (o.i.clone(), o.sel.clone());
        let mut g = vec![0.0; n_out * 40];
        let mut r = Readings::default();
        let mut acc = vec![0.0; n_out];
        let mut qf_max = 0.0f64;
        let n = 8000;
        for k in 0..n {
            sensors
                .read_exact(&m.plate, &st.q_r, &st.q_f, &mut r)
                .unwrap();
            c.step(k as f64 * 1e-4, &r.y, &mut o).unwrap();
            act.gamma(&m.tables, &st.q_r, &sel_applied, &mut g).unwrap();
            act.apply_into(&g, &i_applied, &mut acc);
            let w: [f64; 6] = acc[..6].try_into().unwrap();
            prop.step(&mut st, &w, &acc[6..], 1e-4).unwrap();
            i_applied.copy_from_slice(&o.i);
            sel_applied.copy_from_slice(&o.sel);
            if k > n / 2 {
                qf_max = st.q_f[..4].iter().fold(qf_max, |a, q| a.max(q.abs()));
            }
        }
        let target = [0.0, 0.0, cfg.z_ref, 0.0, 0.0, 0.0];
        let err: Vec<f64> = (0..6).map(|k| (st.q_r[k] - target[k]).abs()).collect();
        let est_err: Vec<f64> = (0..6).map(|k| (o.qhat[k] - target[k]).abs()).collect();
        let f = |v: &[f64]| v.iter().map(|e| format!("{e:.1e}")).collect::<Vec<_>>();
        println!(
                "{commutation:?} after 0.8 s: |q − r| {:?}, |q̂ − r| {:?}; max |q_f 1..4| in the second half {qf_max:.2e}",
                f(&err),
                f(&est_err)
            );
        // The loop settles on what it measures ...
        assert!(est_err[..3].iter().all(|e| *e < 1e-7), "{est_err:?}");
        assert!(est_err[3..].iter().all(|e| *e < 1e-6), "{est_err:?}");
        match commutation {
            // ... and with the S_f modal forces held at zero the plate stays flat, so the
            // measurement is the true pose.
            Commutation::Overactuated => {
                assert!(qf_max < 1e-10, "{qf_max}");
                assert!(err[..3].iter().all(|e| *e < 1e-7), "{err:?}");
                assert!(err[3..].iter().all(|e| *e < 1e-6), "{err:?}");
            }
            // The rigid-body currents that levitate the plate bend it statically; the
            // beams read the bending as a tilt.
            Commutation::RigidBody => assert!(qf_max > 1e-8, "{qf_max}"),
        }
    }
}

/// The nominal plant for closed-loop tests: exact ZOH rigid body + modes, forces from the
/// tables at the true pose with the selection the controller sent, noise-free readings.
struct NominalPlant {
    act: Actuation,
    sensors: Sensors,
    prop: Propagator,
    st: PlateState,
    g: Vec<f64>,
    acc: Vec<f64>,
    r: Readings,
}

impl NominalPlant {
    fn new(q0: [f64; 6]) -> Self {
        let m = nominal();
        let act = Actuation::new(&m.geometry.coils, &m.tables).unwrap();
        NominalPlant {
            g: vec![0.0; act.n_out() * 40],
            acc: vec![0.0; act.n_out()],
            act,
            sensors: Sensors::new(&m.plate, exact_layout(), 1).unwrap(),
            prop: Propagator::new(m.plate.rigid.clone(), &m.plate.omega_rad_s, &m.plate.zeta)
                .unwrap(),
            st: PlateState::at_rest(q0, m.plate.n_flexible()),
            r: Readings::default(),
        }
    }
    fn read(&mut self) -> [f64; N_LIFM] {
        let m = nominal();
        self.sensors
            .read_exact(&m.plate, &self.st.q_r, &self.st.q_f, &mut self.r)
            .unwrap();
        self.r.y
    }
    fn step(&mut self, i: &[f64], sel: &[i32]) {
        let m = nominal();
        self.act
            .gamma(&m.tables, &self.st.q_r, sel, &mut self.g)
            .unwrap();
        self.act.apply_into(&self.g, i, &mut self.acc);
        let w: [f64; 6] = self.acc[..6].try_into().unwrap();
        self.prop
            .step(&mut self.st, &w, &self.acc[6..], 1e-4)
            .unwrap();
    }
}

/// A 20 mm move along x across the switching lines at x = 0 with the motion experiment's
/// bounds, overactuated: the plate follows within a few µm (the m·r̈ feedforward with its
/// delay compensation), the coil selection changes on the way, the controlled modes stay
/// nearly at rest, and the plate ends at x_ref + traj_dx.
#[test]
fn closed_loop_move_across_switching_lines_tracks_within_microns() {
    let (worst_pred, qf_pred) = closed_loop_move(true);
    let (worst_now, qf_now) = closed_loop_move(false);
    // Commutating at the pose the plate has while the currents act removes most of the
    // delay's commutation error.
    assert!(worst_pred < 0.7 * worst_now, "{worst_pred} vs {worst_now}");
    assert!(qf_pred <= qf_now, "{qf_pred} vs {qf_now}");
}

/// Returns (max |r_x − x̂|, max |q_f 1..4|).
fn closed_loop_move(predict_pose: bool) -> (f64, f64) {
    let cfg = ControllerConfig {
        x_ref: -0.01,
        traj_dx: 0.02,
        t_move: 0.02,
        predict_pose,
        ..ControllerConfig::default()
    };
    let q0 = [cfg.x_ref, cfg.y_ref, cfg.z_ref, 0.0, 0.0, 0.0];
    let (mut c, mut o) = controller(&cfg);
    let mut plant = NominalPlant::new(q0);
    c.initial_outputs(0.0, &mut o).unwrap();
    let (mut i, mut sel) = (o.i.clone(), o.sel.clone());
    let (mut worst, mut switches, mut qf_max) = (0.0f64, 0, 0.0f64);
    let duration = c.motion.profile.duration_s();
    let n = ((cfg.t_move + duration + 0.1) / 1e-4) as usize;
    for k in 0..n {
        let y = plant.read();
        c.step(k as f64 * 1e-4, &y, &mut o).unwrap();
        plant.step(&i, &sel);
        if o.sel != sel {
            switches += 1;
        }
        i.copy_from_slice(&o.i);
        sel.copy_from_slice(&o.sel);
        worst = worst.max((o.r[0] - o.qhat[0]).abs());
        qf_max = plant.st.q_f[..4].iter().fold(qf_max, |a, q| a.max(q.abs()));
    }
    let end = (plant.st.q_r[0] - (cfg.x_ref + cfg.traj_dx)).abs();
    println!(
            "predict_pose {predict_pose}: move {:.3} s: max |r_x − x̂| {worst:.2e} m, {switches} selection changes, max |q_f 1..4| {qf_max:.1e}, end error {end:.1e} m",
            duration
        );
    assert!(switches >= 1);
    assert!(worst < 5e-6, "{worst}");
    // Not zero: the plant applies the currents one sample later (5 µm further at 50 mm/s)
    // and Γ changes with the pose; still ~1000× below the static deformation that the
    // rigid-body commutation leaves (2e-6, `closed_loop_on_the_nominal_plant_…`).
    assert!(qf_max < 1e-8, "{qf_max}");
    // 0.1 s after the move the integrators are still settling.
    assert!(end < 2e-6, "{end}");
    (worst, qf_max)
}

/// The measured offset (`offset_meas`) moves only the commutation pose, to where the assumed
/// offset of the config maps the estimate: Γ̂ at the same stator pose, bit for bit. A zero
/// reading (not connected) leaves every output as without it; the reading is low-passed.
#[test]
fn the_offset_reading_moves_the_commutation_pose_and_a_zero_reading_nothing() {
    use crate::metrology::offset_sensor::offset_of_reading;
    let y = readings(&pose());
    let r = [100e-6, 100e-6, 20e-6, 0.0, 0.0, 50e-6];
    let cfg = ControllerConfig::default();
    let (mut plain, mut o_plain) = controller(&cfg);
    let (mut zero, mut o_zero) = controller(&cfg);
    let (mut read, mut o_read) = controller(&cfg);
    let (mut assumed, mut o_assumed) = controller(&ControllerConfig {
        metrology_offset: offset_of_reading(&r),
        ..cfg.clone()
    });
    zero.set_offset_reading(&[0.0; 6]).unwrap();
    read.set_offset_reading(&r).unwrap();
    for k in 0..3 {
        let t = 37e-4 + k as f64 * TS_S;
        plain.step(t, &y, &mut o_plain).unwrap();
        zero.step(t, &y, &mut o_zero).unwrap();
        read.step(t, &y, &mut o_read).unwrap();
        assumed.step(t, &y, &mut o_assumed).unwrap();
        assert_eq!(o_plain, o_zero);
        let bits = |c: &Controller| c.gamma().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&plain), bits(&zero));
        assert_eq!(bits(&read), bits(&assumed));
        assert_ne!(bits(&read), bits(&plain));
        // the feedback still positions in the metrology frame: q̂ is the estimate's, not moved
        assert_eq!(o_read.qhat, o_plain.qhat);
    }
    // the reading is averaged: the running mean of the first samples (the second reading weighs
    // 1/2), then the first-order low-pass (1 - exp(-T_s/τ) per sample)
    let (mut c, mut o) = controller(&ControllerConfig {
        offset_filter_s: 1e-3,
        ..cfg.clone()
    });
    c.step(0.0, &y, &mut o).unwrap();
    c.set_offset_reading(&r).unwrap();
    c.step(TS_S, &y, &mut o).unwrap();
    let f = c.state().offset_filtered.unwrap();
    assert!((f[0] - 0.5 * r[0]).abs() < 1e-18, "{f:?}");
    for k in 2..40 {
        c.step(k as f64 * TS_S, &y, &mut o).unwrap();
    }
    let alpha = 1.0 - (-1e-4f64 / 1e-3).exp();
    let f38 = c.state().offset_filtered.unwrap()[0];
    c.step(40.0 * TS_S, &y, &mut o).unwrap();
    let f39 = c.state().offset_filtered.unwrap()[0];
    assert!(
        (f39 - (f38 + alpha * (r[0] - f38))).abs() < 1e-18,
        "{f38} {f39}"
    );
    let e = c
        .set_offset_reading(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(e.contains("offset_meas[2]"), "{e}");
}

/// The lead of the delay compensation: one sample of communication delay and the hold by
/// default, the container's order one sample less, finite amplifiers their time constant more.
#[test]
fn the_lead_includes_the_masters_order_and_the_amplifiers_lag() {
    let c = ControllerConfig::default();
    assert_eq!(c.lead_samples(), 1.5);
    let container = ControllerConfig {
        comm_delay_samples: 0.0,
        ..c.clone()
    };
    assert_eq!(container.lead_samples(), 0.5);
    let lag = ControllerConfig {
        amplifier_bandwidth_hz: 5000.0,
        ..c.clone()
    };
    assert!(
        (lag.lead_samples() - (1.5 + 1.0 / (2.0 * std::f64::consts::PI * 5000.0 * 1e-4))).abs()
            < 1e-12
    );
    let bad = ControllerConfig {
        ff_lead_samples: 0.2,
        comm_delay_samples: 0.0,
        ..c
    };
    assert!(bad.validate().unwrap_err().contains("negative"));
}
