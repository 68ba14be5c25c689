//! `dlpm closed-loop`: one scenario of the assembled loop in-process ([`dlpm::closed_loop`]),
//! to look into a scenario in seconds rather than through an FMI master.

use dlpm::closed_loop::{run, Sample, Span};
use dlpm::control::controller::{ControllerConfig, NominalModel};
use dlpm::geometry::Geometry;
use dlpm::plant::{PlantConfig, Realism};
use std::io::Write;

/// Arguments of `dlpm closed-loop`.
#[derive(clap::Args, Debug, Clone)]
pub struct ClosedLoopArgs {
    /// Set-point x = plant x0 (m).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub x: f64,
    /// Set-point y = plant y0 (m).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub y: f64,
    /// The realism of docs/design.md §3.7 in the plant (off: plant = controller model).
    #[arg(long)]
    pub realism: bool,
    /// Seed of the plant (noise, magnet scatter).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated time (s).
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Start of the evaluation window (s); it ends at --duration.
    #[arg(long, default_value_t = 0.5)]
    pub from: f64,
    /// Start of the settled part of the window (s): the tracking error is also given from here
    /// on, without the start-up transient (default: the 2.5 s `cargo xtask reproduce` settles).
    #[arg(long, default_value_t = 2.5)]
    pub settled: f64,
    /// Controller keys as JSON text (e.g. '{"traj_dx":0.1,"t_move":1.0}'); x_ref, y_ref
    /// default to --x, --y.
    #[arg(long, default_value = "{}")]
    pub controller: String,
    /// Controller config file (JSON or TOML, as the controller FMU's `config` parameter, e.g.
    /// the output of `dlpm ilc --out`), applied after --controller.
    #[arg(long)]
    pub controller_file: Option<std::path::PathBuf>,
    /// Plant keys as JSON text, merged over the realism chosen (e.g. '{"realism":{"corner_mass_kg":0}}').
    #[arg(long, default_value = "{}")]
    pub plant: String,
    /// Writes t, q̂ − r (6), q − r (6), switched, q_f (n_f) per sample to this CSV file (no
    /// header; shortest round-trip decimal: the values exactly).
    #[arg(long)]
    pub trace: Option<std::path::PathBuf>,
    /// Start the plate where the controller holds it (the reference pose in the metrology
    /// frame, i.e. shifted by the plant's metrology offset) instead of at (x, y) in the stator
    /// frame.
    #[arg(long)]
    pub start_at_set_point: bool,
    /// Hold the controller's offset_meas at zero (the eddy-current reading of the metrology
    /// offset not connected: the controller commutates at q̂ in the metrology frame).
    #[arg(long)]
    pub no_offset_reading: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The two configurations of a scenario given on the command line (`closed-loop`, `ilc`): the
/// plate at (x, y) in the stator frame at the nominal gap, the plant's seed and realism, then
/// the `--plant` keys; the controller's set-point (x, y) over `ctrl_base`, then the
/// `--controller` keys.
pub fn scenario_configs(
    x: f64,
    y: f64,
    seed: u64,
    realism: bool,
    plant_json: &str,
    ctrl_base: ControllerConfig,
    ctrl_json: &str,
) -> Result<(PlantConfig, ControllerConfig), String> {
    let g = Geometry::reference();
    let plant = PlantConfig {
        initial_pose: g.nominal_pose(x, y).to_array(),
        seed,
        realism: if realism {
            Realism::typical()
        } else {
            Realism::off()
        },
        ..PlantConfig::default()
    };
    let plant =
        dlpm::config::apply_text(&plant, plant_json, false).map_err(|e| format!("--plant: {e}"))?;
    let mut ctrl = ControllerConfig {
        x_ref: x,
        y_ref: y,
        ..ctrl_base
    };
    ctrl.apply_overrides(ctrl_json, false)
        .map_err(|e| format!("--controller: {e}"))?;
    Ok((plant, ctrl))
}

pub fn closed_loop(a: &ClosedLoopArgs) -> Result<String, String> {
    let (mut plant, mut ctrl) = scenario_configs(
        a.x,
        a.y,
        a.seed,
        a.realism,
        &a.plant,
        ControllerConfig::default(),
        &a.controller,
    )?;
    if let Some(p) = &a.controller_file {
        ctrl.apply_file(p)
            .map_err(|e| format!("--controller-file: {e}"))?;
    }
    if a.start_at_set_point {
        dlpm::closed_loop::start_at_set_point(&mut plant, &ctrl);
    }
    let log = |m: &str| eprintln!("dlpm: {m}");
    let model = NominalModel::reference(None, 2, &log)?;
    let mut trace = match &a.trace {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).map_err(|e| format!("--trace {}: {e}", p.display()))?,
        )),
        None => None,
    };
    let mut werr = None;
    let mut parts = Parts::new(a.from, a.settled);
    let mut observe = |s: &Sample| {
        parts.add(s);
        if let Some(w) = trace.as_mut() {
            let mut line = format!("{}", s.t);
            for k in 0..6 {
                line += &format!(",{:e}", s.ctrl.qhat[k] - s.ctrl.r[k]);
            }
            for k in 0..6 {
                line += &format!(",{:e}", s.plant.outputs().q_r[k] - s.ctrl.r[k]);
            }
            line += &format!(",{}", s.switched as u8);
            for q in &s.plant.outputs().q_f {
                line += &format!(",{q:e}");
            }
            if let Err(e) = writeln!(w, "{line}") {
                werr.get_or_insert(e.to_string());
            }
        }
    };
    let span = Span {
        duration_s: a.duration,
        from_s: a.from,
        step_s: ctrl.ts_s,
        offset_reading: !a.no_offset_reading,
    };
    let s = run(plant, &ctrl, &model, span, &log, &mut observe)?;
    if let Some(e) = werr {
        return Err(format!("--trace: {e}"));
    }
    let p = parts.finish();
    if a.json {
        let mut v = serde_json::to_value(&s).map_err(|e| e.to_string())?;
        let extra = serde_json::json!({
            "settled_from_s": a.settled,
            "settled_samples": p.settled_samples,
            "settled_rms_error": p.settled_rms,
            "settled_peak_error": p.settled_peak,
            "mean_true_error": p.true_mean,
            "rms_true_error_about_mean": p.true_rms_about_mean,
        });
        if let (Some(m), serde_json::Value::Object(e)) = (v.as_object_mut(), extra) {
            m.extend(e);
        }
        return serde_json::to_string_pretty(&v).map_err(|e| e.to_string());
    }
    let nm = |v: &[f64]| {
        v.iter()
            .map(|e| format!("{:.2}", e * 1e9))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut o = format!(
        "closed loop {:.3} s; statistics over the window {:.3}–{:.3} s (--from to --duration, {} samples){}\n",
        s.duration_s,
        s.from_s,
        s.duration_s,
        p.window_samples,
        s.error
            .as_ref()
            .map(|e| format!(" — STOPPED: {e}"))
            .unwrap_or_default()
    );
    o += "  tracking error q̂ − r, as the controller measures it, x y z χ ψ ζ [nm, nrad]:\n";
    o += &format!("    rms  {}\n", nm(&s.rms_error));
    o += &format!(
        "    peak {} (x peak at {:.4} s)\n",
        nm(&s.peak_error),
        s.peak_x_time_s
    );
    if p.settled_samples > 0 {
        o += &format!(
            "    settled, from {:.3} s (--settled): rms {} / peak {}\n",
            a.settled,
            nm(&p.settled_rms),
            nm(&p.settled_peak)
        );
    }
    if a.realism && !a.start_at_set_point {
        o += "    start-up transient: the plate starts at --x, --y in the stator frame, not where \
              the controller holds it\n    (the metrology offset below); the loop pulls it over in \
              ~1 s (slowest pole τ ≈ 0.17 s), so a window from\n    before that peaks at its \
              start and its rms is mostly the transient (the settled part, a later --from or\n    \
              --start-at-set-point leave it out)\n";
    }
    o += "  true pose q − r in the stator frame, x y z χ ψ ζ [nm, nrad]:\n";
    o += &format!(
        "    mean {}{}\n",
        nm(&p.true_mean),
        match (a.realism, a.no_offset_reading) {
            (true, false) => " (the realism's metrology offset: the controller holds q̂ = r in the metrology frame and commutates in the stator frame through its offset reading)",
            (true, true) => " (the realism's metrology offset: the controller holds q̂ = r in the metrology frame and, without its offset reading, commutates there too)",
            _ => "",
        }
    );
    o += &format!("    rms about the mean {}\n", nm(&p.true_rms_about_mean));
    let f3 = |v: &[f64]| {
        v.iter()
            .map(|e| format!("{e:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    o += &format!(
        "  |W − Ŵpred| rms / peak [N, N·m]: {} / {}\n",
        f3(&s.rms_wrench_error),
        f3(&s.peak_wrench_error)
    );
    o += &format!(
        "  rms F_f (true) [N/√kg]: {}\n  rms F_f − Ffpred [N/√kg]: {}\n",
        f3(&s.rms_modal_force),
        f3(&s.rms_modal_force_error)
    );
    o += &format!(
        "  selection changes {}, peak current {:.3} A, peak |q_f| {:?}",
        s.selection_changes,
        s.peak_current_a,
        s.peak_q_f
            .iter()
            .map(|v| format!("{v:.1e}"))
            .collect::<Vec<_>>()
    );
    Ok(o)
}

/// The window's parts the summary of the library does not split: the settled part of the
/// tracking error and the true error's mean (a constant offset) apart from its fluctuation.
struct Parts {
    from_s: f64,
    settled_s: f64,
    window: usize,
    settled: usize,
    settled_sq: [f64; 6],
    settled_peak: [f64; 6],
    // Welford: mean and sum of squared deviations of q − r (an offset of ~1e-4 m with nm
    // fluctuations: a plain sum of squares would cancel them)
    true_mean: [f64; 6],
    true_m2: [f64; 6],
}

/// [`Parts`] at the end of the run, m and rad.
struct PartsSummary {
    window_samples: usize,
    settled_samples: usize,
    settled_rms: [f64; 6],
    settled_peak: [f64; 6],
    true_mean: [f64; 6],
    true_rms_about_mean: [f64; 6],
}

impl Parts {
    fn new(from_s: f64, settled_s: f64) -> Self {
        Parts {
            from_s,
            settled_s,
            window: 0,
            settled: 0,
            settled_sq: [0.0; 6],
            settled_peak: [0.0; 6],
            true_mean: [0.0; 6],
            true_m2: [0.0; 6],
        }
    }

    fn add(&mut self, s: &Sample) {
        if s.t < self.from_s {
            return;
        }
        self.window += 1;
        let n = self.window as f64;
        let q = &s.plant.outputs().q_r;
        for (a, (qa, ra)) in q.iter().zip(&s.ctrl.r).enumerate() {
            let e = qa - ra;
            let d = e - self.true_mean[a];
            self.true_mean[a] += d / n;
            self.true_m2[a] += d * (e - self.true_mean[a]);
        }
        if s.t >= self.settled_s {
            self.settled += 1;
            for a in 0..6 {
                let e = s.ctrl.qhat[a] - s.ctrl.r[a];
                self.settled_sq[a] += e * e;
                self.settled_peak[a] = self.settled_peak[a].max(e.abs());
            }
        }
    }

    fn finish(&self) -> PartsSummary {
        let rms = |sq: &[f64; 6], n: usize| sq.map(|v| (v / n.max(1) as f64).sqrt());
        PartsSummary {
            window_samples: self.window,
            settled_samples: self.settled,
            settled_rms: rms(&self.settled_sq, self.settled),
            settled_peak: self.settled_peak,
            true_mean: self.true_mean,
            true_rms_about_mean: rms(&self.true_m2, self.window),
        }
    }
}
