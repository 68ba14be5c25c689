//! The controller's configuration [`ControllerConfig`] (the FMU's parameters and `config` file):
//! the commutation law, set point and move, the modes controlled and estimated, the disturbance,
//! the feedforward options, with their defaults and checks.

use crate::control::commutation::RCOND_MIN_DEFAULT;
use crate::control::feedback::{FEEDFORWARD_LEAD_SAMPLES, TS_S};
use crate::control::learning::LearnedFeedforward;
use crate::control::trajectory::Bounds;
use crate::geometry::Geometry;
use crate::metrology::estimation::MetrologyOffset;
use crate::metrology::sensors::SensorLayout;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Commutation law, the FMU's `commutation` parameter (1 or 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "CommutationRepr", into = "CommutationRepr")]
pub enum Commutation {
    /// (5)–(6): Ŵ = M̂^r i, minimum norm; the modal forces are left free.
    RigidBody,
    /// (10)–(12): [Ŵ; F̂_f] = Γ̂_ext i with the first `nf_ctrl` modes.
    Overactuated,
}

/// Accepted spellings in a config file: 1, 2, "rigid_body", "overactuated".
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum CommutationRepr {
    Code(i64),
    Name(String),
}

impl TryFrom<CommutationRepr> for Commutation {
    type Error = String;
    fn try_from(r: CommutationRepr) -> Result<Self, String> {
        match r {
            CommutationRepr::Code(1) => Ok(Commutation::RigidBody),
            CommutationRepr::Code(2) => Ok(Commutation::Overactuated),
            CommutationRepr::Name(s) if s == "rigid_body" => Ok(Commutation::RigidBody),
            CommutationRepr::Name(s) if s == "overactuated" => Ok(Commutation::Overactuated),
            CommutationRepr::Code(c) => Err(format!(
                "expected 1 (rigid_body) or 2 (overactuated), got {c}"
            )),
            CommutationRepr::Name(s) => Err(format!(
                "expected 1, 2, \"rigid_body\" or \"overactuated\", got \"{s}\""
            )),
        }
    }
}

impl From<Commutation> for CommutationRepr {
    fn from(c: Commutation) -> Self {
        CommutationRepr::Name(
            match c {
                Commutation::RigidBody => "rigid_body",
                Commutation::Overactuated => "overactuated",
            }
            .into(),
        )
    }
}

impl Commutation {
    /// From the FMU's integer parameter.
    pub fn from_code(code: i32) -> Result<Self, String> {
        CommutationRepr::Code(code as i64)
            .try_into()
            .map_err(|e| format!("commutation: {e}"))
    }
}

/// Default relative gap ω_{n+1}/ω_n − 1 below which S_f would cut a near-degenerate pair
/// (`PlateModel::pair_split_by_cut`). 0.1 %: the reference plate's modes 4 and 5 are 0.21 %
/// apart (docs/controller.md §7), a distinct pair for a model that has the true plate's
/// asymmetry; a homogeneous square plate's exact pair (gap ~1e-12) is refused.
pub const PAIR_TOLERANCE_DEFAULT: f64 = 1e-3;

/// Everything the controller is built from besides the nominal model. Keys are the FMU's
/// parameter names (docs/design.md §5), so a `config` file overrides them by the same names; the
/// last five have no FMU parameter. Defaults are the FMU's start values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Rigid-body (5)–(6) or overactuated (10)–(12).
    pub commutation: Commutation,
    /// n_f^I: flexible modes in S_f (overactuated commutation only).
    pub nf_ctrl: usize,
    /// Overactuation feedforward (13) on.
    pub ff_oa: bool,
    /// Flexible modes 1..nf_est estimated next to q̂_r from the nine readings (0..=3: the
    /// three redundant readings), so that their deflection at the beams is not read as a
    /// rigid-body motion (`Estimator::estimate_with_modes`). 0: the rigid fit of the paper.
    pub nf_est: usize,
    /// ζ_a: damping ratio added to the estimated modes 1..min(nf_est, nf_ctrl) by modal
    /// feedback through the overactuated commutation (beyond the paper, which names it as the
    /// next step in its conclusion): F̂_f,k = −2 ζ_a ω_k q̂̇_f,k, with the loop's delay
    /// compensated at ω_k (`Controller::modal_damping_demand`). 0: off, the paper's controller.
    pub modal_damping: f64,
    /// Disturbance current amplitude, A.
    pub dist_amp: f64,
    /// Disturbance frequency, Hz (below the Nyquist frequency 1/(2 T_s)).
    pub dist_freq: f64,
    /// Amplifier 1..n_c carrying the disturbance, taken out of the commutation; 0: none.
    pub dist_coil: usize,
    /// Crossover of every feedback loop, Hz.
    pub bandwidth: f64,
    /// Set-point of the centre of mass in the stator frame, m (x_ref is the start of the move).
    pub x_ref: f64,
    pub y_ref: f64,
    pub z_ref: f64,
    /// Length of the move along x, m (0: standstill).
    pub traj_dx: f64,
    /// Trajectory bounds: m/s, m/s², m/s³, m/s⁴.
    pub v_max: f64,
    pub a_max: f64,
    pub j_max: f64,
    pub s_max: f64,
    /// Start time of the move, s.
    pub t_move: f64,
    /// Sample time T_s, s.
    pub ts_s: f64,
    /// Relative frequency gap below which `nf_ctrl` is refused as splitting a pair.
    pub pair_tolerance: f64,
    /// σ_min/σ_max of the row-scaled Γ̂_ext below which the rank condition (11) fails.
    pub rcond_min: f64,
    /// The lead (samples) that compensates one sample of communication delay and the
    /// half-sample hold with ideal amplifiers. The delay compensation (feedforward, pose
    /// prediction, modal-damping phase) uses [`ControllerConfig::lead_samples`]: this plus
    /// the master's own delay beyond one sample and the amplifiers' lag.
    pub ff_lead_samples: f64,
    /// Samples of delay the master's communication order puts between the controller's
    /// outputs and the plant: 1 for a Jacobi master (`master.run`, fmpy's SSP runner: the
    /// currents computed at t_k reach the plant at t_{k+1}), 0 for the container FMU (the
    /// controller steps first and its currents reach the plant in the same step).
    pub comm_delay_samples: f64,
    /// Bandwidth of the amplifiers' current loop (first order) the controller compensates,
    /// Hz; 0: ideal amplifiers (the nominal model's). Its time constant 1/(2π f_a) adds to the
    /// lead (32 µs, 0.32 samples, at 5 kHz: docs/design.md §3.7).
    pub amplifier_bandwidth_hz: f64,
    /// Commutate (switching and Γ̂) at q̂ advanced by the reference's motion over
    /// the lead, where the plate is while the currents act, instead of at q̂.
    pub predict_pose: bool,
    /// Switching hysteresis, m: an amplifier leaves its coil copy for a nearer one only once
    /// the plate's centre is this far past the line where the two are equally near. Without
    /// it a plate held on a switching line (x = 0 or y = 0) flips copies with the noise, and
    /// each flip steps the force by the model error of the copies (≈ 300 nm transients with
    /// the §3.7 realism). At most [`SWITCH_HYSTERESIS_MAX_M`].
    pub switch_hysteresis_m: f64,
    /// Pose of the metrology frame in the stator frame as the controller assumes it
    /// (the true one, docs/design.md §3.7, is the plant's). It maps the estimate, so that the
    /// feedback then positions the plate in the stator frame; the measured offset
    /// (`Controller::set_offset_reading`) is the rig's way and moves only the commutation pose.
    /// Give one of the two: they add.
    pub metrology_offset: MetrologyOffset,
    /// Time constant of the first-order low-pass on the offset reading `offset_meas`, s (0: the
    /// raw reading), after a running mean over the first τ/T_s samples. The offset moves only
    /// with temperature; the filter keeps the reading's noise (µm per sample) out of the
    /// commutation pose.
    pub offset_filter_s: f64,
    /// The interferometer beams (must be the plant's).
    pub sensors: SensorLayout,
    /// A learned feedforward wrench (`learning`, `dlpm ilc`), added to Ŵ; its time axis
    /// starts relative to `t_move`. None: no learned part.
    pub learned_ff: Option<LearnedFeedforward>,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        let b = Bounds::MOTION_EXPERIMENT;
        ControllerConfig {
            commutation: Commutation::Overactuated,
            nf_ctrl: 4,
            ff_oa: false,
            nf_est: NF_EST_DEFAULT,
            modal_damping: 0.0,
            dist_amp: 0.0,
            dist_freq: 0.0,
            dist_coil: 0,
            bandwidth: 9.5,
            x_ref: 0.0,
            y_ref: 0.0,
            z_ref: Geometry::reference().nominal_pose(0.0, 0.0).z_m,
            traj_dx: 0.0,
            v_max: b.v_max,
            a_max: b.a_max,
            j_max: b.j_max,
            s_max: b.s_max,
            t_move: 0.5,
            ts_s: TS_S,
            pair_tolerance: PAIR_TOLERANCE_DEFAULT,
            rcond_min: RCOND_MIN_DEFAULT,
            ff_lead_samples: FEEDFORWARD_LEAD_SAMPLES,
            comm_delay_samples: 1.0,
            amplifier_bandwidth_hz: 0.0,
            predict_pose: true,
            switch_hysteresis_m: SWITCH_HYSTERESIS_DEFAULT_M,
            metrology_offset: MetrologyOffset::default(),
            offset_filter_s: OFFSET_FILTER_DEFAULT_S,
            sensors: SensorLayout::default(),
            learned_ff: None,
        }
    }
}

impl ControllerConfig {
    /// The whole lead of the delay compensation, samples: `ff_lead_samples` (one sample of
    /// delay and the hold) + (`comm_delay_samples` − 1) + the amplifiers' time constant
    /// 1/(2π f_a T_s) (a first-order lag acts as that delay below its bandwidth: 11.7° against
    /// 11.9° at 1 kHz for 5 kHz).
    pub fn lead_samples(&self) -> f64 {
        let lag = if self.amplifier_bandwidth_hz > 0.0 {
            1.0 / (2.0 * std::f64::consts::PI * self.amplifier_bandwidth_hz * self.ts_s)
        } else {
            0.0
        };
        self.ff_lead_samples + (self.comm_delay_samples - 1.0) + lag
    }
}

/// Default `offset_filter_s`: 10 s. The offset moves only with temperature (minutes), while
/// the commutation is sensitive to it: Γ̂ 1 µm off errs by ≈ 7 mN in F_y (0.96 N for the 141 µm
/// of the realism's offset), and the feedback's low stiffness at a few Hz turns 0.2 mN there into
/// nm of tracking error (with τ = 50 ms, 5 / 20 / 16 nm RMS in x / y / z at standstill). At 10 s the reading's white
/// noise reaches the commutation pose as √(T_s/2τ) of it (1.15 µm → 2.6 nm RMS, below 0.02 Hz).
pub const OFFSET_FILTER_DEFAULT_S: f64 = 10.0;

/// The modal damping's gains (g_d, g_s) of a mode at ω (rad/s): F̂_f = g_d (q[n] − q[n−1]) +
/// g_s (q[n] + q[n−1]). The velocity of q̂_f by a backward difference, its lag at ω
/// compensated. The currents of the sample at t_n act from t_n + T_s on, held over a sample
/// (`lead_samples()` = 1.5 of delay in all with a Jacobi master and ideal amplifiers), and the
/// difference adds half a sample: τ = (lead_samples() + 0.5) T_s. A velocity measured τ late at ω is v_m = v e^{−jωτ}, so
/// v = cos θ v_m − ω sin θ q_m with θ = ω τ, q_m the midpoint (the same half-sample lag), exactly
/// at ω once the difference's and the midpoint's gains there, sin(x)/x and cos(x) with
/// x = ω T_s/2 (up to 1.5 % at mode 2), are divided out; then F = −2 ζ_a ω v. Modal
/// coordinates are mass-normalised, so this adds ζ_a to the mode's damping ratio at its
/// frequency (mode equation (3)).
pub(super) fn modal_damping_gains(cfg: &ControllerConfig, w: f64) -> (f64, f64) {
    let ts = cfg.ts_s;
    let (s, c) = (w * (cfg.lead_samples() + 0.5) * ts).sin_cos();
    let x = 0.5 * w * ts;
    let k = -2.0 * cfg.modal_damping * w;
    (k * c * x / (x.sin() * ts), -k * w * s * 0.5 / x.cos())
}

/// Default `nf_est`: modes 1 and 2, the two the experiments drive. Costs in noise (the three
/// redundant readings now carry the modes): at the mode-1 standstill position ψ 3.6 → 20.6 nrad
/// RMS, z 0.18 → 0.25 nm (`dlpm closed-loop`, realism on).
pub const NF_EST_DEFAULT: usize = 2;

/// Default switching hysteresis, m.
pub const SWITCH_HYSTERESIS_DEFAULT_M: f64 = 0.5e-3;
/// Largest switching hysteresis, m: for the reference coil array the coupling tables reach
/// 1.75 mm (the 10 mrad yaw allowance of the 175 mm window) beyond the half quadrant that the
/// nearest copy can be away;
/// a held copy must stay inside them at any yaw the stroke allows, so hysteresis may use
/// about half of that margin.
pub const SWITCH_HYSTERESIS_MAX_M: f64 = 0.8e-3;

fn finite(key: &str, v: f64, ok: bool, expected: &str) -> Result<(), String> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(format!("config key {key}: expected {expected}, got {v}"))
    }
}

impl ControllerConfig {
    /// Checks what does not need the model (the rest is checked by [`Controller::new`]).
    pub fn validate(&self) -> Result<(), String> {
        finite("ts_s", self.ts_s, self.ts_s > 0.0, "a finite value > 0 s")?;
        finite(
            "bandwidth",
            self.bandwidth,
            self.bandwidth > 0.0 && self.bandwidth < 0.5 / self.ts_s,
            "a finite value in (0, 1/(2 ts_s)) Hz",
        )?;
        finite("dist_amp", self.dist_amp, true, "a finite value (A)")?;
        finite(
            "dist_freq",
            self.dist_freq,
            self.dist_freq >= 0.0 && self.dist_freq < 0.5 / self.ts_s,
            &format!("in [0, {}) Hz (below Nyquist)", 0.5 / self.ts_s),
        )?;
        for (k, v) in [
            ("x_ref", self.x_ref),
            ("y_ref", self.y_ref),
            ("z_ref", self.z_ref),
            ("traj_dx", self.traj_dx),
        ] {
            finite(k, v, true, "a finite value (m)")?;
        }
        for (k, v) in [
            ("v_max", self.v_max),
            ("a_max", self.a_max),
            ("j_max", self.j_max),
            ("s_max", self.s_max),
        ] {
            finite(k, v, v > 0.0, "a finite value > 0")?;
        }
        finite("t_move", self.t_move, self.t_move >= 0.0, "finite >= 0 s")?;
        finite(
            "modal_damping",
            self.modal_damping,
            (0.0..=1.0).contains(&self.modal_damping),
            "a damping ratio in [0, 1]",
        )?;
        finite(
            "switch_hysteresis_m",
            self.switch_hysteresis_m,
            (0.0..=SWITCH_HYSTERESIS_MAX_M).contains(&self.switch_hysteresis_m),
            &format!("in [0, {SWITCH_HYSTERESIS_MAX_M}] m"),
        )?;
        finite(
            "pair_tolerance",
            self.pair_tolerance,
            self.pair_tolerance >= 0.0,
            "finite >= 0",
        )?;
        finite(
            "rcond_min",
            self.rcond_min,
            self.rcond_min > 0.0 && self.rcond_min < 1.0,
            "in (0, 1)",
        )?;
        finite(
            "ff_lead_samples",
            self.ff_lead_samples,
            self.ff_lead_samples >= 0.0,
            "finite >= 0",
        )?;
        if let Some(f) = &self.learned_ff {
            f.validate(self.ts_s)?;
        }
        finite(
            "comm_delay_samples",
            self.comm_delay_samples,
            self.comm_delay_samples >= 0.0,
            "finite >= 0",
        )?;
        finite(
            "amplifier_bandwidth_hz",
            self.amplifier_bandwidth_hz,
            self.amplifier_bandwidth_hz >= 0.0,
            "finite >= 0",
        )?;
        if self.lead_samples() < 0.0 {
            return Err(format!(
                "config keys ff_lead_samples, comm_delay_samples: the lead ff_lead_samples + comm_delay_samples - 1 = {} samples is negative",
                self.lead_samples()
            ));
        }
        finite(
            "offset_filter_s",
            self.offset_filter_s,
            self.offset_filter_s >= 0.0,
            "finite >= 0",
        )?;
        let o = &self.metrology_offset;
        if o.translation_m.iter().any(|v| !v.is_finite()) || !o.rotation_z_rad.is_finite() {
            return Err(format!(
                "config key metrology_offset: expected finite values, got {o:?}"
            ));
        }
        Ok(())
    }

    /// Overrides keys from a JSON or TOML text (`toml` chooses). Every key must be a field of
    /// this struct; the error names the first unknown key or the key whose value is wrong.
    pub fn apply_overrides(&mut self, text: &str, toml: bool) -> Result<(), String> {
        let file: serde_json::Value = if toml {
            toml::from_str(text).map_err(|e| format!("config (TOML): {e}"))?
        } else {
            serde_json::from_str(text).map_err(|e| format!("config (JSON): {e}"))?
        };
        let serde_json::Value::Object(keys) = file else {
            return Err("config: expected a table of keys at the top level".into());
        };
        let mut merged = serde_json::to_value(&*self).map_err(|e| format!("config: {e}"))?;
        let known: Vec<String> = match &merged {
            serde_json::Value::Object(m) => m.keys().cloned().collect(),
            _ => vec![],
        };
        for (k, v) in keys {
            if !known.contains(&k) {
                return Err(format!(
                    "config key {k}: unknown (expected one of {})",
                    known.join(", ")
                ));
            }
            merged[&k] = v;
            // One key at a time so that a bad value is reported with its key.
            ControllerConfig::deserialize(&merged).map_err(|e| format!("config key {k}: {e}"))?;
        }
        *self = ControllerConfig::deserialize(&merged).map_err(|e| format!("config: {e}"))?;
        self.validate()
    }

    /// [`ControllerConfig::apply_overrides`] from a file (TOML if its extension is `.toml`,
    /// JSON otherwise).
    pub fn apply_file(&mut self, path: &Path) -> Result<(), String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("config file {}: {e}", path.display()))?;
        let toml = path.extension().is_some_and(|e| e == "toml");
        self.apply_overrides(&text, toml)
            .map_err(|e| format!("config file {}: {e}", path.display()))
    }
}
