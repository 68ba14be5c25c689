//! `dlpm ilc`: learns the feedforward wrench of a repeated move by iterative learning control
//! ([`dlpm::control::learning`]) over trials of the in-process loop ([`dlpm::closed_loop`]), and
//! writes it as a controller config file (`{"learned_ff": …}`) that the controller FMU's
//! `config` parameter takes unchanged.
//!
//! Every trial runs the same machine (one plant seed: the same magnets and metrology offset;
//! the plate and tables are built once and shared), starting at the set point with a settle
//! of `settle` seconds before the move, and learns over [t_move − lead_in, t_move + window].
//! A final check runs the learned feedforward with another noise realisation of the same
//! machine and another t_move.

use dlpm::closed_loop::{run_plant, start_at_set_point, Sample, Span};
use dlpm::control::controller::{ControllerConfig, NominalModel};
use dlpm::control::learning::{
    update, IlcParams, LearnedFeedforward, TrialRecord, CUTOFF_DEFAULT_HZ, GAIN_DEFAULT,
    ORDER_DEFAULT, TAIL_HOLD_DEFAULT_S,
};
use dlpm::control::trajectory::{Bounds, Profile};
use dlpm::plant::{Plant, PlantConfig};
use serde::Serialize;

/// Default settle before the move in a trial, s. The plate starts at the set point, but the
/// first currents are the feedforward's on the nominal model, so with the §3.7 realism the
/// loop starts with the whole force error at the start position: measured 55 µm peak in y
/// (19 µm x, 23 µm z) in the first 50 ms, then decaying with the integrator's τ ≈ 0.17 s
/// (4.96 µm at 0.5 s, 0.28 µm at 1.0 s, 16 nm at 1.5 s, ≈ 1 nm at 2 s). The window starts
/// `LEAD_IN_DEFAULT_S` before t_move, where ≈ 1.5 nm of it is left: a learned wrench carries
/// what it sees in the window into any run, and a run with a longer settle has none of it.
pub const SETTLE_DEFAULT_S: f64 = 2.0;
/// Default lead-in of the window before t_move, s: room for the zero-phase Q (its impulse
/// response at 30 Hz spans ±20 ms) and for m·ë ahead of the first jerk.
pub const LEAD_IN_DEFAULT_S: f64 = 0.1;
/// Default window after the end of the move, s: the loops settle the last of the move's
/// error in ≈ 3τ ≈ 0.5 s; 1 s takes the whole tail.
pub const AFTER_MOVE_DEFAULT_S: f64 = 1.0;

/// Arguments of `dlpm ilc`.
#[derive(clap::Args, Debug, Clone)]
pub struct IlcArgs {
    /// Start of the move = set-point x (m).
    #[arg(long, default_value_t = -0.05, allow_negative_numbers = true)]
    pub x: f64,
    /// Set-point y (m).
    #[arg(long, default_value_t = -0.02, allow_negative_numbers = true)]
    pub y: f64,
    /// The realism of docs/design.md §3.7 in the plant (off: plant = controller model).
    #[arg(long)]
    pub realism: bool,
    /// Seed of the plant: the machine (magnet scatter) and the trials' noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Controller keys as JSON text; default the motion experiment ('{"traj_dx":0.1}'),
    /// x_ref, y_ref from --x, --y. t_move is set to --settle in the trials.
    #[arg(long, default_value = "{}")]
    pub controller: String,
    /// Plant keys as JSON text, merged over the realism chosen.
    #[arg(long, default_value = "{}")]
    pub plant: String,
    /// Hold the controller's offset_meas at zero (the eddy-current reading of the metrology
    /// offset not connected: the controller commutates at q̂ in the metrology frame).
    #[arg(long)]
    pub no_offset_reading: bool,
    /// Number of trials (each followed by an update; the last update is what --out gets).
    #[arg(long, default_value_t = 4)]
    pub trials: usize,
    /// Cut-off of the zero-phase Q filter (Hz).
    #[arg(long, default_value_t = CUTOFF_DEFAULT_HZ)]
    pub cutoff: f64,
    /// Learning gain α.
    #[arg(long, default_value_t = GAIN_DEFAULT)]
    pub gain: f64,
    /// Order of Q's Butterworth (even; applied forward and backward).
    #[arg(long, default_value_t = ORDER_DEFAULT)]
    pub order: usize,
    /// τ of the model P̂ = e^{−sτ}/(m s²) in samples (default: the controller's feedforward
    /// lead, 1.5).
    #[arg(long)]
    pub lead_samples: Option<f64>,
    /// The learned wrench is held over this last part of the window (s): what it did there
    /// would only show after the trial.
    #[arg(long, default_value_t = TAIL_HOLD_DEFAULT_S)]
    pub tail_hold: f64,
    /// How long after t_move to learn (s); default the move's duration + 1 s.
    #[arg(long)]
    pub window: Option<f64>,
    /// Time at the set point before the move in a trial (s).
    #[arg(long, default_value_t = SETTLE_DEFAULT_S)]
    pub settle: f64,
    /// The window starts this long before t_move (s).
    #[arg(long, default_value_t = LEAD_IN_DEFAULT_S)]
    pub lead_in: f64,
    /// Writes {"learned_ff": …} to this file (a controller `config` file).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Noise seed of the check run (same machine); default --seed + 1.
    #[arg(long)]
    pub check_noise_seed: Option<u64>,
    /// t_move of the check run (s): another than the trials' (--settle), to show that the
    /// learned wrench follows t_move.
    #[arg(long, default_value_t = 3.0)]
    pub check_t_move: f64,
    /// Skip the check run.
    #[arg(long)]
    pub no_check: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Where the learning looks, relative to t_move.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Window {
    /// Start relative to t_move, s (negative: before).
    pub from_after_move_s: f64,
    /// End relative to t_move, s.
    pub to_after_move_s: f64,
}

/// One run's figures over the window.
#[derive(Clone, Debug, Serialize)]
pub struct TrialReport {
    /// 1-based trial number (0 for the check run).
    pub trial: usize,
    /// Seed of the measurement noise of this run.
    pub noise_seed: u64,
    pub t_move_s: f64,
    /// RMS of q̂ − r per axis [x y z χ ψ ζ] over the window, m and rad.
    pub rms_error: [f64; 6],
    /// Peak |q̂ − r| per axis over the window, m and rad.
    pub peak_error: [f64; 6],
    /// Peak |learned wrench| applied per axis, N and N·m.
    pub peak_learned: [f64; 6],
    /// CPU time of the run, s (Linux /proc; wall time elsewhere).
    pub cpu_s: f64,
    pub wall_s: f64,
}

impl TrialReport {
    /// One line: RMS and peak of q̂ − r in x, y, z (nm) and the CPU time.
    pub fn line(&self) -> String {
        format!(
            "rms q̂−r x y z {:8.1} {:8.1} {:8.1} nm  peak {:8.1} {:8.1} {:8.1} nm  cpu {:.2} s",
            self.rms_error[0] * 1e9,
            self.rms_error[1] * 1e9,
            self.rms_error[2] * 1e9,
            self.peak_error[0] * 1e9,
            self.peak_error[1] * 1e9,
            self.peak_error[2] * 1e9,
            self.cpu_s
        )
    }
}

/// What `dlpm ilc` reports.
#[derive(Clone, Debug, Serialize)]
pub struct IlcReport {
    pub params: IlcParams,
    pub window: Window,
    pub settle_s: f64,
    pub move_duration_s: f64,
    pub trials: Vec<TrialReport>,
    /// The learned feedforward with another noise seed and t_move.
    pub check: Option<TrialReport>,
    pub out: Option<String>,
}

/// The machine every trial runs on: built once (tables of its magnets), copied per trial.
pub struct Machine {
    pub config: PlantConfig,
    pub template: Plant,
    /// Whether the plant's offset reading reaches the controller (`Span::offset_reading`;
    /// `new` connects it, as on the rig).
    pub offset_reading: bool,
}

impl Machine {
    pub fn new(config: PlantConfig, log: &dyn Fn(&str)) -> Result<Self, String> {
        let template = Plant::new(config.clone(), None, log)?;
        Ok(Machine {
            config,
            template,
            offset_reading: true,
        })
    }

    /// A fresh plant of this machine (same magnets, plate, offset) with the noise of
    /// `noise_seed`, at the initial pose `start`.
    pub fn plant(&self, noise_seed: u64, start: [f64; 6]) -> Result<Plant, String> {
        let cfg = PlantConfig {
            seed: noise_seed,
            initial_pose: start,
            ..self.config.clone()
        };
        let t = &self.template;
        Plant::from_parts(
            cfg,
            t.geometry().clone(),
            t.plate().clone(),
            t.tables().clone(),
        )
    }
}

/// Process CPU time (user + system), s, from /proc/self/stat; None where there is none.
fn cpu_time_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// One run of `ctrl` (its t_move and learned_ff as given) on a fresh copy of the machine:
/// the figures over `window` and the record the update needs.
#[allow(clippy::needless_range_loop)]
pub fn trial(
    machine: &Machine,
    noise_seed: u64,
    ctrl: &ControllerConfig,
    model: &NominalModel,
    window: &Window,
) -> Result<(TrialReport, TrialRecord), String> {
    let (cpu0, wall0) = (cpu_time_s(), std::time::Instant::now());
    let mut pc = machine.config.clone();
    start_at_set_point(&mut pc, ctrl);
    let plant = machine.plant(noise_seed, pc.initial_pose)?;
    let ts = ctrl.ts_s;
    let t_start = ctrl.t_move + window.from_after_move_s;
    if t_start < 0.0 {
        return Err(format!(
            "ILC window starts {:.3} s before t_move = {} s, i.e. before the run",
            -window.from_after_move_s, ctrl.t_move
        ));
    }
    let n = ((window.to_after_move_s - window.from_after_move_s) / ts).round() as usize;
    let k0 = (t_start / ts).round() as usize;
    let mut rec = TrialRecord {
        ts_s: ts,
        t_first_after_move_s: window.from_after_move_s,
        error: vec![[0.0; 6]; n],
        feedback: vec![[0.0; 6]; n],
    };
    let mut peak_learned = [0.0f64; 6];
    let mut seen = 0usize;
    let mut observe = |s: &Sample| {
        let k = (s.t / ts).round() as usize;
        if k < k0 || k - k0 >= n {
            return;
        }
        let j = k - k0;
        for a in 0..6 {
            rec.error[j][a] = s.ctrl.r[a] - s.ctrl.qhat[a];
            rec.feedback[j][a] = s.ctrl.w_feedback[a];
            peak_learned[a] = peak_learned[a].max(s.ctrl.w_learned[a].abs());
        }
        seen += 1;
    };
    let span = Span {
        duration_s: (k0 + n) as f64 * ts,
        from_s: t_start,
        step_s: ts,
        offset_reading: machine.offset_reading,
    };
    let s = run_plant(plant, ctrl, model, span, &mut observe)?;
    if let Some(e) = s.error {
        return Err(format!("ILC trial stopped: {e}"));
    }
    if seen != n {
        return Err(format!(
            "ILC trial: recorded {seen} of the window's {n} samples"
        ));
    }
    let wall = wall0.elapsed().as_secs_f64();
    let cpu = match (cpu0, cpu_time_s()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };
    Ok((
        TrialReport {
            trial: 0,
            noise_seed,
            t_move_s: ctrl.t_move,
            rms_error: s.rms_error,
            peak_error: s.peak_error,
            peak_learned,
            cpu_s: cpu,
            wall_s: wall,
        },
        rec,
    ))
}

/// [m m m I_xx I_yy I_zz] of the controller's rigid-body model, kg and kg·m².
pub fn plant_gains(model: &NominalModel) -> [f64; 6] {
    // the sample time and crossover do not enter the gains
    dlpm::control::feedback::ControllerSpec::for_plate(
        &model.geometry.plate,
        dlpm::control::feedback::TS_S,
        9.5,
    )
    .plant_gains()
}

/// The learning: `trials` runs of `ctrl` (t_move = `settle_s`), each followed by an update.
/// Returns the learned feedforward after the last trial and the per-trial figures.
#[allow(clippy::too_many_arguments)]
pub fn learn(
    machine: &Machine,
    noise_seed: u64,
    ctrl: &ControllerConfig,
    model: &NominalModel,
    params: &IlcParams,
    window: &Window,
    trials: usize,
    progress: &dyn Fn(&TrialReport),
) -> Result<(LearnedFeedforward, Vec<TrialReport>), String> {
    if trials == 0 {
        return Err("--trials: expected >= 1, got 0".into());
    }
    let gains = plant_gains(model);
    let mut cfg = ctrl.clone();
    let mut reports = Vec::with_capacity(trials);
    let mut learned: Option<LearnedFeedforward> = None;
    for j in 1..=trials {
        cfg.learned_ff = learned.clone();
        let (mut rep, rec) = trial(machine, noise_seed, &cfg, model, window)?;
        rep.trial = j;
        progress(&rep);
        reports.push(rep);
        learned = Some(update(learned.as_ref(), &rec, &gains, params)?);
    }
    let f = learned.ok_or("ILC: no trial ran")?;
    Ok((f, reports))
}

pub fn ilc(a: &IlcArgs) -> Result<String, String> {
    let (plant, mut ctrl) = crate::closed_loop::scenario_configs(
        a.x,
        a.y,
        a.seed,
        a.realism,
        &a.plant,
        ControllerConfig {
            traj_dx: 0.1,
            ..ControllerConfig::default()
        },
        &a.controller,
    )?;
    if ctrl.learned_ff.is_some() {
        return Err("--controller: learned_ff is what dlpm ilc learns; give none".into());
    }
    for (k, v) in [("--settle", a.settle), ("--lead-in", a.lead_in)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{k}: expected finite >= 0 s, got {v}"));
        }
    }
    if a.lead_in > a.settle {
        return Err(format!(
            "--lead-in: expected at most --settle = {} s, got {}",
            a.settle, a.lead_in
        ));
    }
    let bounds = Bounds {
        v_max: ctrl.v_max,
        a_max: ctrl.a_max,
        j_max: ctrl.j_max,
        s_max: ctrl.s_max,
    };
    let move_s = Profile::plan(ctrl.traj_dx, &bounds, ctrl.ts_s)
        .map_err(|e| format!("--controller (trajectory): {e}"))?
        .duration_s();
    let after = a.window.unwrap_or(move_s + AFTER_MOVE_DEFAULT_S);
    if !(after.is_finite() && after > 0.0) {
        return Err(format!("--window: expected finite > 0 s, got {after}"));
    }
    let window = Window {
        from_after_move_s: -a.lead_in,
        to_after_move_s: after,
    };
    let params = IlcParams {
        cutoff_hz: a.cutoff,
        order: a.order,
        gain: a.gain,
        lead_samples: a.lead_samples.unwrap_or(ctrl.lead_samples()),
        tail_hold_s: a.tail_hold,
    };
    // Fail on bad filter parameters before the first trial.
    dlpm::control::learning::ZeroPhaseLowPass::butterworth(
        params.order,
        params.cutoff_hz,
        ctrl.ts_s,
    )
    .map_err(|e| format!("--cutoff/--order: {e}"))?;
    if !(params.gain.is_finite() && params.gain > 0.0 && params.gain <= 2.0) {
        return Err(format!("--gain: expected in (0, 2], got {}", params.gain));
    }
    ctrl.t_move = a.settle;
    ctrl.validate().map_err(|e| format!("--settle: {e}"))?;
    let log = |m: &str| eprintln!("dlpm: {m}");
    let model = NominalModel::reference(None, 2, &log)?;
    let mut machine = Machine::new(plant, &log)?;
    machine.offset_reading = !a.no_offset_reading;
    let progress =
        |r: &TrialReport| eprintln!("dlpm: ilc trial {}/{}: {}", r.trial, a.trials, r.line());
    let (learned, trials) = learn(
        &machine, a.seed, &ctrl, &model, &params, &window, a.trials, &progress,
    )?;
    let check = if a.no_check {
        None
    } else {
        let mut c = ctrl.clone();
        c.t_move = a.check_t_move;
        c.learned_ff = Some(learned.clone());
        c.validate().map_err(|e| format!("--check-t-move: {e}"))?;
        let seed = a.check_noise_seed.unwrap_or(a.seed.wrapping_add(1));
        let (r, _) = trial(&machine, seed, &c, &model, &window)?;
        eprintln!(
            "dlpm: ilc check (noise seed {seed}, t_move {} s): {}",
            c.t_move,
            r.line()
        );
        Some(r)
    };
    if let Some(p) = &a.out {
        #[derive(Serialize)]
        struct File<'a> {
            learned_ff: &'a LearnedFeedforward,
        }
        let text = serde_json::to_string(&File {
            learned_ff: &learned,
        })
        .map_err(|e| e.to_string())?;
        std::fs::write(p, text).map_err(|e| format!("--out {}: {e}", p.display()))?;
    }
    let report = IlcReport {
        params,
        window,
        settle_s: a.settle,
        move_duration_s: move_s,
        trials,
        check,
        out: a.out.as_ref().map(|p| p.display().to_string()),
    };
    if a.json {
        return serde_json::to_string_pretty(&report).map_err(|e| e.to_string());
    }
    let mut o = format!(
        "ILC: Q Butterworth of order {} forward and backward at {} Hz, α {}, τ {} samples; window t_move {:+.3} … {:+.3} s (move {:.3} s), settle {} s\n",
        report.params.order,
        report.params.cutoff_hz,
        report.params.gain,
        report.params.lead_samples,
        window.from_after_move_s,
        window.to_after_move_s,
        move_s,
        a.settle
    );
    for r in &report.trials {
        o += &format!("  trial {:2}: {}\n", r.trial, r.line());
    }
    if let Some(r) = &report.check {
        o += &format!(
            "  check (noise seed {}, t_move {} s): {}\n",
            r.noise_seed,
            r.t_move_s,
            r.line()
        );
    }
    if let Some(p) = &report.out {
        o += &format!("  learned feedforward written to {p} (controller config key learned_ff)\n");
    }
    Ok(o.trim_end().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dlpm::em::actuation::{strongest_modal_coupling, Actuation};
    use dlpm::plant::Realism;

    use dlpm::control::controller::nominal_for_tests as nominal;

    /// y of mode 1's plate position by the experiments' rule (highest computed coupling,
    /// docs/design.md §6; `dlpm coupling --modal-choice` gives (0, −0.02) m).
    fn mode_1_y() -> f64 {
        let m = nominal();
        let act = Actuation::new(&m.geometry.coils, &m.tables).unwrap();
        let positions: Vec<(f64, f64)> = (-10..=10)
            .flat_map(|i| (-10..=10).map(move |j| (i as f64 * 0.005, j as f64 * 0.005)))
            .collect();
        strongest_modal_coupling(&act, &m.tables, &m.geometry, 1, &positions)
            .unwrap()
            .y_m
    }

    /// Trials of the motion experiment's profile over `dx` m from x = −0.05 m at mode 1's y on
    /// the plant with `realism`; returns the per-trial reports and the check run (noise seed 2,
    /// t_move one second later than the trials', 0.5 s longer than the learned window).
    fn learn_motion(
        realism: Realism,
        offset_reading: bool,
        dx: f64,
        settle: f64,
        after: f64,
        trials: usize,
    ) -> (Vec<TrialReport>, TrialReport) {
        let m = nominal();
        let y = mode_1_y();
        let plant = PlantConfig {
            seed: 1,
            realism,
            ..PlantConfig::default()
        };
        let mut machine = Machine::new(plant, &|s| eprintln!("{s}")).unwrap();
        machine.offset_reading = offset_reading;
        let ctrl = ControllerConfig {
            x_ref: -0.05,
            y_ref: y,
            traj_dx: dx,
            t_move: settle,
            ..ControllerConfig::default()
        };
        let params = IlcParams {
            cutoff_hz: CUTOFF_DEFAULT_HZ,
            order: ORDER_DEFAULT,
            gain: GAIN_DEFAULT,
            lead_samples: ctrl.lead_samples(),
            tail_hold_s: TAIL_HOLD_DEFAULT_S,
        };
        let window = Window {
            from_after_move_s: -LEAD_IN_DEFAULT_S,
            to_after_move_s: after,
        };
        let show = |r: &TrialReport| println!("trial {}: {}", r.trial, r.line());
        let (f, reports) = learn(&machine, 1, &ctrl, m, &params, &window, trials, &show).unwrap();
        let check_cfg = ControllerConfig {
            t_move: settle + 1.0,
            learned_ff: Some(f),
            ..ctrl
        };
        // Half a second past the learned samples too: the last one held must be right.
        let longer = Window {
            to_after_move_s: after + 0.5,
            ..window
        };
        let (check, _) = trial(&machine, 2, &check_cfg, m, &longer).unwrap();
        show(&check);
        (reports, check)
    }

    /// The claim on what the motion experiment needs, with the peak and RMS of q̂ − r per
    /// translation: trial 1 (no learned wrench) above `before_m` somewhere, and from trial 2
    /// on every peak below 1 µm, the RMS not growing from trial to trial (beyond 2 %: the
    /// fixed point (1 − Q)·e_1 is reached in one trial, then the last nanometres move with
    /// the noise), and the same below 1 µm with another noise realisation and t_move.
    fn assert_learned(reports: &[TrialReport], check: &TrialReport, before_m: f64) {
        let peak = |r: &TrialReport| r.peak_error[..3].iter().fold(0.0f64, |a, v| a.max(*v));
        assert!(peak(&reports[0]) > before_m, "{:?}", reports[0]);
        for w in reports.windows(2) {
            for a in 0..3 {
                assert!(
                    w[1].rms_error[a] <= 1.02 * w[0].rms_error[a],
                    "axis {a}: trial {} rms {:e} after {:e}",
                    w[1].trial,
                    w[1].rms_error[a],
                    w[0].rms_error[a]
                );
            }
        }
        for r in &reports[1..] {
            assert!(peak(r) < 1e-6, "{r:?}");
        }
        assert!(peak(check) < 1e-6, "{check:?}");
        assert!(
            peak(&reports[1]) < peak(&reports[0]) / 5.0,
            "{:?}",
            reports[1]
        );
    }

    /// CI variant (nominal tables, so no table build on a fresh cache): the §3.7 metrology
    /// offset unread (the offset reading not connected: the controller commutates 0.14 mm off;
    /// read, trial 1 peaks at 0.74 µm) and the 5 kHz current loop, a 30 mm move
    /// (0.69 s), window to 0.5 s after it. Trial 1 tracks to ≈ 2–7 µm; the learned wrench
    /// brings every peak below 1 µm after one trial, and holds with another noise seed and
    /// t_move, and past its last sample. ≈ 10 s in the dev profile.
    #[test]
    fn learned_feedforward_takes_the_metrology_offset_ripple_below_1_um_in_one_trial() {
        let realism = Realism {
            metrology_offset: Realism::typical().metrology_offset,
            amplifier_bandwidth_hz: Realism::typical().amplifier_bandwidth_hz,
            ..Realism::off()
        };
        let (reports, check) = learn_motion(realism, false, 0.03, 1.5, 1.2, 3);
        assert_learned(&reports, &check, 2e-6);
    }

    /// The learned feedforward's claim, under full §3.7 realism (magnet scatter and the rest: the scattered
    /// magnets' tables, built once, ~90 s, then cached) on the motion experiment (0.1 m, 2.085
    /// s) at mode 1's position, 4 trials: 8.2 µm peak in trial 1, then below 1 µm. ≈ 30 s.
    /// The same from the command line:
    /// `dlpm ilc --realism --trials 4` (x −0.05, y −0.02 are its defaults).
    #[test]
    #[ignore]
    fn learned_feedforward_takes_the_full_realism_motion_error_below_1_um() {
        let (reports, check) =
            learn_motion(Realism::typical(), true, 0.1, SETTLE_DEFAULT_S, 3.085, 4);
        assert_learned(&reports, &check, 5e-6);
    }
}
