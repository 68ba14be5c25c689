//! The controller's sample (DESIGN.md §4; paper Section III and IV-A, Figs. 3 and 5): one
//! call of [`Controller::step`] per T_s turns the nine interferometer readings into the 40
//! amplifier currents and the coil selection.
//!
//! Per sample t_k = k·T_s, from y(t_k):
//! 1. estimation q̂_r (geometric least squares, `estimation`, warm-started from the last
//!    sample), mapped into the stator frame with the *assumed* metrology offset;
//! 2. reference r(t_k): the set-point (x_ref, y_ref, z_ref, 0, 0, 0) plus the fourth-order move
//!    along x (`trajectory::Move`);
//! 3. wrench demand Ŵ = C(z)(r − q̂_r) + m·r̈(t_k + lead) + m·g e_z (`feedback`), plus the
//!    learned feedforward f(t_k − t_move) if the config has one (`learning`, ILC);
//! 4. modal-force demand F̂_f = 0 for the S_f-selected modes (the paper's "modal forces zero");
//!    with `ff_oa`, the overactuation feedforward (13): [Ŵ; F̂_f] −= Γ̂_d(q̂_r)·i_d;
//! 5. switching: per amplifier the coil copy nearest the plate (`CoilArray::active_coils`'
//!    rule, evaluated here without allocation), `sel`;
//! 6. Γ̂(q̂_r, sel) from the NOMINAL coupling tables (`actuation::Actuation::gamma`); 5 and 6
//!    at q̂_r advanced by the reference's motion over the feedforward lead (`predict_pose`),
//!    where the plate is while the currents act;
//! 7. commutation: rigid-body (5)–(6) on M̂^r, or overactuated (10)–(12) on
//!    Γ̂_ext = [M̂^r; S_f Φ̂_f^{I⊤} M̂^M] with the first `nf_ctrl` modal rows, minimum-norm, the
//!    disturbance amplifier taken out (`commutation`);
//! 8. disturbance: i[dist_coil] = i_d = dist_amp·sin(2π·dist_freq·t_k).
//!
//! Timing. The outputs of the sample at t_k are computed from y(t_k). Through a master they
//! become visible at the next communication point t_{k+1} and act on the plant during
//! [t_{k+1}, t_{k+2}): the one-sample computational delay of a real controller, which the
//! feedforward's lead of 1.5 samples (`feedback::FEEDFORWARD_LEAD_SAMPLES`) compensates.
//!
//! Units: SI (m, rad, N, N·m, A, s, Hz); modal forces in N/√kg per mass-normalised mode.

use crate::actuation::{load_tables, Actuation};
use crate::commutation::{
    add_disturbance_feedforward, overactuated, rigid_body, MinNormSolver, SolveStatus, N_RIGID,
    RCOND_MIN_DEFAULT,
};
use crate::coupling::{CouplingTables, TableSpec};
use crate::estimation::{Estimator, MetrologyOffset, PoseEstimate, MAX_EST_MODES};
use crate::feedback::{ControllerSpec, Feedback, FEEDFORWARD_LEAD_SAMPLES, TS_S};
use crate::force::{DirectModel, Quadrature};
use crate::geometry::{Geometry, Pose};
use crate::learning::LearnedFeedforward;
use crate::plate::{PlateModel, PlateSpec};
use crate::sensors::{SensorLayout, Sensors, N_LIFM};
use crate::trajectory::{Bounds, Move};
use faer::MatRef;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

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
/// parameter names (DESIGN.md §5), so a `config` file overrides them by the same names; the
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
    /// The feedforward evaluates r̈ this many samples ahead (delay and hold compensation).
    pub ff_lead_samples: f64,
    /// Commutate (switching and Γ̂) at q̂ advanced by the reference's motion over
    /// `ff_lead_samples`, where the plate is while the currents act, instead of at q̂.
    pub predict_pose: bool,
    /// Switching hysteresis, m: an amplifier leaves its coil copy for a nearer one only once
    /// the plate's centre is this far past the line where the two are equally near. Without
    /// it a plate held on a switching line (x = 0 or y = 0) flips copies with the noise, and
    /// each flip steps the force by the model error of the copies (≈ 300 nm transients with
    /// the §3.7 realism). At most [`SWITCH_HYSTERESIS_MAX_M`].
    pub switch_hysteresis_m: f64,
    /// Pose of the metrology frame in the stator frame as the controller assumes it
    /// (the true one, DESIGN.md §3.7, is the plant's and unknown here).
    pub metrology_offset: MetrologyOffset,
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
            predict_pose: true,
            switch_hysteresis_m: SWITCH_HYSTERESIS_DEFAULT_M,
            metrology_offset: MetrologyOffset::default(),
            sensors: SensorLayout::default(),
            learned_ff: None,
        }
    }
}

/// The modal damping's gains (g_d, g_s) of a mode at ω (rad/s): F̂_f = g_d (q[n] − q[n−1]) +
/// g_s (q[n] + q[n−1]). The velocity of q̂_f by a backward difference, its lag at ω
/// compensated. The currents of the sample at t_n act from t_n + T_s on, held over a sample
/// (`ff_lead_samples` = 1.5 of delay in all), and the difference adds half a sample:
/// τ = (ff_lead_samples + 0.5) T_s. A velocity measured τ late at ω is v_m = v e^{−jωτ}, so
/// v = cos θ v_m − ω sin θ q_m with θ = ω τ, q_m the midpoint (the same half-sample lag), exactly
/// at ω once the difference's and the midpoint's gains there, sin(x)/x and cos(x) with
/// x = ω T_s/2 (up to 1.5 % at mode 2), are divided out; then F = −2 ζ_a ω v. Modal
/// coordinates are mass-normalised, so this adds ζ_a to the mode's damping ratio at its
/// frequency (mode equation (3)).
fn modal_damping_gains(cfg: &ControllerConfig, w: f64) -> (f64, f64) {
    let ts = cfg.ts_s;
    let (s, c) = (w * (cfg.ff_lead_samples + 0.5) * ts).sin_cos();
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

/// The controller's model of the motor: nominal geometry, nominal plate and the coupling tables
/// built from them (DESIGN.md §3.3: the controller uses the nominal magnets). Shared between
/// controllers (the tables are ~30 MB).
#[derive(Debug)]
pub struct NominalModel {
    pub geometry: Geometry,
    pub plate: PlateModel,
    pub tables: Arc<CouplingTables>,
}

impl NominalModel {
    /// The reference geometry, the default (nominal) plate and default table grid; tables from
    /// `shipped` (an FMU's resources) if there, else the cache directory (built on a miss:
    /// ~90 s on 2 threads, progress through `log`).
    pub fn reference(
        shipped: Option<&Path>,
        threads: usize,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        let geometry = Geometry::reference();
        let plate = PlateModel::new(&PlateSpec::default())?;
        let model = DirectModel::new(&geometry, Quadrature::default())?;
        let tables = load_tables(
            shipped,
            &model,
            &plate,
            &TableSpec::default(),
            None,
            threads,
            log,
        )?;
        Ok(NominalModel {
            geometry,
            plate,
            tables,
        })
    }
}

/// Everything that evolves from sample to sample (what get/set FMU state saves): the feedback
/// filters (integrators, lead and low-pass states; the struct carries its coefficients, which
/// the parameters fix), the estimator's warm start (metrology frame), whether the rank failure
/// was reported, and the sample count. The solver's power-iteration vectors are not in it: they
/// change only its σ estimates, not the currents (docs/controller.md §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    pub feedback: Feedback,
    pub warm_start: Option<[f64; 6]>,
    pub rank_warned: bool,
    pub samples: u64,
    /// The selection the last sample sent (quadrant per amplifier; empty before the first
    /// sample): what the switching hysteresis holds on to.
    #[serde(default)]
    pub sel: Vec<i32>,
    /// q̂_f of the last sample (for the modal damping's difference); None before the first.
    #[serde(default)]
    pub qf_last: Option<[f64; MAX_EST_MODES]>,
}

/// One sample's outputs; sized once by [`ControllerOutputs::new`], overwritten by every step.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerOutputs {
    /// Amplifier currents i (A), amplifier k + 1 at index k; the disturbance amplifier carries
    /// i_d.
    pub i: Vec<f64>,
    /// Quadrant 1..4 of the coil copy each amplifier drives (the FMU's `sel`).
    pub sel: Vec<i32>,
    /// q̂_r in the stator frame, [m m m rad rad rad].
    pub qhat: [f64; 6],
    /// q̂_f of modes 1..nf_est (√kg·m), zero beyond.
    pub qfhat: [f64; MAX_EST_MODES],
    /// Reference pose r(t_k).
    pub r: [f64; 6],
    /// Wrench demand Ŵ (feedback + feedforward + gravity + learned), N and N·m, before (13).
    pub what: [f64; 6],
    /// Its feedback part u_fb = C(z)(r − q̂), N and N·m (what the ILC update needs).
    pub w_feedback: [f64; 6],
    /// Its learned part (`learned_ff` at this sample; zero without one), N and N·m.
    pub w_learned: [f64; 6],
    /// Modal-force demand F̂_f of all n_f modes (zero: the S_f modes are demanded zero, the
    /// others carry no demand), before (13).
    pub ffhat: Vec<f64>,
    /// Γ̂(q̂_r) i over all amplifiers (disturbance included): the wrench and every modal force
    /// the nominal model predicts for these currents.
    pub w_pred: [f64; 6],
    pub ff_pred: Vec<f64>,
    /// i_d of this sample (A).
    pub i_dist: f64,
    /// The commutation solve.
    pub status: SolveStatus,
    /// True on the first sample whose solve failed the rank condition (11) since
    /// (re-)initialisation: the caller reports it once (see [`Controller::rank_warning`]).
    pub rank_warning_due: bool,
}

impl ControllerOutputs {
    pub fn new(c: &Controller) -> Self {
        let (n_c, n_f) = (c.n_amplifiers(), c.n_flexible());
        ControllerOutputs {
            i: vec![0.0; n_c],
            sel: vec![1; n_c],
            qhat: [0.0; 6],
            qfhat: [0.0; MAX_EST_MODES],
            r: [0.0; 6],
            what: [0.0; 6],
            w_feedback: [0.0; 6],
            w_learned: [0.0; 6],
            ffhat: vec![0.0; n_f],
            w_pred: [0.0; 6],
            ff_pred: vec![0.0; n_f],
            i_dist: 0.0,
            status: SolveStatus {
                rank_deficient: false,
                sigma_min: f64::NAN,
                sigma_max: f64::NAN,
                rank: 0,
            },
            rank_warning_due: false,
        }
    }
}

/// One amplifier's four coil copies in coil-id order: (x, y, quadrant).
type Copies = [(f64, f64, i32); 4];

/// The discrete-time controller. Build with [`Controller::new`], call [`Controller::step`] once
/// per sample; nothing is allocated per sample.
pub struct Controller {
    cfg: ControllerConfig,
    tables: Arc<CouplingTables>,
    actuation: Actuation,
    estimator: Estimator,
    /// The nominal plate's mode shapes at the nine beams (surface tables) when `nf_est` > 0.
    modal_sensors: Option<Sensors>,
    motion: Move,
    /// Per amplifier its four coil copies (x, y, quadrant), for the switching.
    copies: Vec<Copies>,
    solver: MinNormSolver,
    /// Γ̂(q̂_r, sel), column-major n_out × n_c.
    gamma: Vec<f64>,
    demand: Vec<f64>,
    /// Rows used by the commutation: 6, or 6 + nf_ctrl.
    rows: usize,
    /// 0-based disturbance amplifier.
    dist: Option<usize>,
    n_flexible: usize,
    /// Modes 1..damped get the modal damping (0: off).
    damped: usize,
    /// Per damped mode (g_d, g_s): F̂_f,k = g_d (q̂_f[n] − q̂_f[n−1]) + g_s (q̂_f[n] + q̂_f[n−1])
    /// (`modal_damping_gains`), fixed by the parameters.
    damping_gains: [(f64, f64); MAX_EST_MODES],
    state: ControllerState,
    initial: ControllerState,
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("cfg", &self.cfg)
            .field("state", &self.state)
            .finish()
    }
}

impl Controller {
    /// Builds the controller. Errors name the config key: a pose outside the stroke, `nf_ctrl`
    /// above n_f or cutting a near-degenerate pair, a bad disturbance amplifier, a trajectory
    /// that cannot be planned.
    pub fn new(cfg: &ControllerConfig, model: &NominalModel) -> Result<Self, String> {
        cfg.validate()?;
        let g = &model.geometry;
        let plate = &model.plate;
        let tables = model.tables.clone();
        let n_f = plate.n_flexible();
        if tables.n_flexible != n_f {
            return Err(format!(
                "controller: coupling tables have {} modes, the plate model {n_f}",
                tables.n_flexible
            ));
        }
        let n_c = g.coils.n_amplifiers;
        if cfg.dist_coil > n_c {
            return Err(format!(
                "config key dist_coil: expected 0 (none) or an amplifier 1..{n_c}, got {}",
                cfg.dist_coil
            ));
        }
        let dist = (cfg.dist_coil > 0).then(|| cfg.dist_coil - 1);
        let n_active = n_c - usize::from(dist.is_some());
        let rows = match cfg.commutation {
            Commutation::RigidBody => N_RIGID,
            Commutation::Overactuated => {
                if cfg.nf_ctrl > n_f {
                    return Err(format!(
                        "config key nf_ctrl: expected 0..={n_f} (the plate model's flexible modes), got {}",
                        cfg.nf_ctrl
                    ));
                }
                if let Some(gap) = plate.pair_split_by_cut(cfg.nf_ctrl, cfg.pair_tolerance) {
                    let f = plate.frequencies_hz();
                    return Err(format!(
                        "config key nf_ctrl = {}: S_f would split the near-degenerate pair of flexible modes {} ({:.2} Hz) and {} ({:.2} Hz), {:.3} % apart (pair_tolerance {:.3} %); control both or neither",
                        cfg.nf_ctrl,
                        cfg.nf_ctrl,
                        f[cfg.nf_ctrl - 1],
                        cfg.nf_ctrl + 1,
                        f[cfg.nf_ctrl],
                        100.0 * gap,
                        100.0 * cfg.pair_tolerance
                    ));
                }
                N_RIGID + cfg.nf_ctrl
            }
        };
        if rows > n_active {
            return Err(format!(
                "config key nf_ctrl: 6 + nf_ctrl = {rows} rows need at least as many active amplifiers, got {n_active}"
            ));
        }
        let com_height = g.plate.mass_properties().com_build_m.z;
        let motion = Move::new(
            cfg.x_ref,
            cfg.traj_dx,
            cfg.t_move,
            &Bounds {
                v_max: cfg.v_max,
                a_max: cfg.a_max,
                j_max: cfg.j_max,
                s_max: cfg.s_max,
            },
            cfg.ts_s,
        )
        .map_err(|e| format!("config (trajectory): {e}"))?;
        for (what, x) in [
            ("x_ref, y_ref, z_ref", cfg.x_ref),
            ("x_ref + traj_dx", cfg.x_ref + cfg.traj_dx),
        ] {
            let pose = Pose::from_array([x, cfg.y_ref, cfg.z_ref, 0.0, 0.0, 0.0]);
            g.stroke
                .check(&pose, com_height)
                .map_err(|e| format!("config keys {what}: {e}"))?;
        }
        let feedback = Feedback::new(&ControllerSpec::for_plate(
            &g.plate,
            cfg.ts_s,
            cfg.bandwidth,
        ))
        .map_err(|e| format!("config key bandwidth = {} Hz: {e}", cfg.bandwidth))?;
        // The estimator needs only the beams and the mirror planes; no surface tables.
        let layout = SensorLayout {
            top_table_spacing_m: 0.0,
            ..cfg.sensors.clone()
        };
        let sensors = Sensors::new(plate, layout.clone(), 0)
            .map_err(|e| format!("config key sensors: {e}"))?;
        let mut estimator = Estimator::new(&layout, sensors.mirror_plane_offsets_m())
            .map_err(|e| format!("config key sensors: {e}"))?;
        estimator
            .set_metrology_offset(cfg.metrology_offset)
            .map_err(|e| format!("config key metrology_offset: {e}"))?;
        if cfg.nf_est > MAX_EST_MODES.min(n_f) {
            return Err(format!(
                "config key nf_est: expected 0..={} (9 readings − 6 rigid-body coordinates, and at most the plate model's {n_f} modes), got {}",
                MAX_EST_MODES.min(n_f),
                cfg.nf_est
            ));
        }
        let modal_sensors = if cfg.nf_est > 0 {
            let spacing = if cfg.sensors.top_table_spacing_m > 0.0 {
                cfg.sensors.top_table_spacing_m
            } else {
                SensorLayout::default().top_table_spacing_m
            };
            let layout = SensorLayout {
                top_table_spacing_m: spacing,
                ..cfg.sensors.clone()
            };
            Some(Sensors::new(plate, layout, 0).map_err(|e| format!("config key sensors: {e}"))?)
        } else {
            None
        };
        let damped = if cfg.modal_damping > 0.0 {
            let n = match cfg.commutation {
                Commutation::Overactuated => cfg.nf_est.min(cfg.nf_ctrl),
                Commutation::RigidBody => 0,
            };
            if n == 0 {
                return Err(format!(
                    "config key modal_damping = {}: needs modes both estimated and controlled (nf_est >= 1, overactuated commutation with nf_ctrl >= 1), got nf_est = {}, nf_ctrl = {}, commutation {:?}",
                    cfg.modal_damping, cfg.nf_est, cfg.nf_ctrl, cfg.commutation
                ));
            }
            n
        } else {
            0
        };
        let mut damping_gains = [(0.0, 0.0); MAX_EST_MODES];
        for (g, w) in damping_gains
            .iter_mut()
            .zip(&plate.omega_rad_s)
            .take(damped)
        {
            *g = modal_damping_gains(cfg, *w);
        }
        let actuation = Actuation::new(&g.coils, &tables)?;
        let mut copies = Vec::with_capacity(n_c);
        for k in 1..=n_c {
            let mut c: Vec<_> = (1..=4)
                .map(|s| {
                    g.coils
                        .coil_for(k, s)
                        .map(|c| (c.id, c.center_m[0], c.center_m[1], s as i32))
                        .ok_or_else(|| format!("coils: amplifier {k} has no copy in quadrant {s}"))
                })
                .collect::<Result<_, _>>()?;
            // `CoilArray::active_coils` keeps the first of equally near copies in id order.
            c.sort_by_key(|t| t.0);
            copies.push([
                (c[0].1, c[0].2, c[0].3),
                (c[1].1, c[1].2, c[1].3),
                (c[2].1, c[2].2, c[2].3),
                (c[3].1, c[3].2, c[3].3),
            ]);
        }
        let mut solver = MinNormSolver::new(N_RIGID + n_f, n_c);
        solver.rcond_min = cfg.rcond_min;
        let state = ControllerState {
            feedback,
            warm_start: None,
            rank_warned: false,
            samples: 0,
            sel: Vec::with_capacity(n_c),
            qf_last: None,
        };
        Ok(Controller {
            cfg: cfg.clone(),
            gamma: vec![0.0; actuation.n_out() * n_c],
            demand: vec![0.0; N_RIGID + n_f],
            tables,
            actuation,
            estimator,
            modal_sensors,
            motion,
            copies,
            solver,
            rows,
            dist,
            n_flexible: n_f,
            damped,
            damping_gains,
            initial: state.clone(),
            state,
        })
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }
    pub fn n_amplifiers(&self) -> usize {
        self.copies.len()
    }
    pub fn n_flexible(&self) -> usize {
        self.n_flexible
    }
    /// Rows of Γ̂ the commutation uses: 6 (rigid body) or 6 + nf_ctrl.
    pub fn commutation_rows(&self) -> usize {
        self.rows
    }

    /// The state to save (FMU get/serialize state).
    pub fn state(&self) -> &ControllerState {
        &self.state
    }

    /// Continue from a saved state (FMU set/deserialize state). Errors if it does not fit this
    /// controller (another sample time or plant, i.e. other feedback coefficients).
    pub fn restore(&mut self, s: &ControllerState) -> Result<(), String> {
        let mut a = s.feedback.clone();
        let mut b = self.initial.feedback.clone();
        a.reset();
        b.reset();
        if a != b {
            return Err("controller state: its feedback design differs from this controller's (other bandwidth, sample time or plant)".into());
        }
        if !(s.sel.is_empty() || s.sel.len() == self.copies.len())
            || s.sel.iter().any(|q| !(1..=4).contains(q))
        {
            return Err(format!(
                "controller state: sel: expected none or {} quadrants in 1..=4, got {:?}",
                self.copies.len(),
                s.sel
            ));
        }
        self.state = s.clone();
        Ok(())
    }

    /// Back to the state after construction: integrators and filters cleared, cold estimator.
    pub fn reset(&mut self) {
        self.state = self.initial.clone();
    }

    /// Reference pose r(t) (m, rad) and reference acceleration for the feedforward, taken
    /// `ff_lead_samples` ahead.
    /// The third value is how far the reference moves along x over that lead, m.
    fn reference(&self, t: f64) -> ([f64; 6], [f64; 6], f64) {
        let now = self.motion.at(t);
        let ahead = self.motion.at(t + self.cfg.ff_lead_samples * self.cfg.ts_s);
        (
            [now.pos, self.cfg.y_ref, self.cfg.z_ref, 0.0, 0.0, 0.0],
            [ahead.acc, 0.0, 0.0, 0.0, 0.0, 0.0],
            ahead.pos - now.pos,
        )
    }

    /// Switching (§3.2): for each amplifier the copy nearest the plate's centre of mass in
    /// x–y, ties to the first in coil-id order (the rule of `CoilArray::active_coils`).
    pub fn select(&self, x_m: f64, y_m: f64, sel: &mut [i32]) {
        for (s, copies) in sel.iter_mut().zip(&self.copies) {
            let mut best = f64::INFINITY;
            for &(cx, cy, q) in copies {
                let d2 = (cx - x_m).powi(2) + (cy - y_m).powi(2);
                if d2 < best {
                    best = d2;
                    *s = q;
                }
            }
        }
    }

    /// The switching hysteresis on the nearest-copy selection `sel` (from [`Self::select`]):
    /// an amplifier keeps the copy of the last sample unless the plate at (x, y) is more than
    /// `switch_hysteresis_m` past the bisector of that copy and the nearest one, i.e.
    /// d²(held) − d²(nearest) > 2·|held − nearest|·hysteresis.
    fn hold_selection(&self, x_m: f64, y_m: f64, sel: &mut [i32]) {
        let h = self.cfg.switch_hysteresis_m;
        if h <= 0.0 || self.state.sel.len() != sel.len() {
            return;
        }
        for ((s, held), copies) in sel.iter_mut().zip(&self.state.sel).zip(&self.copies) {
            if *s == *held {
                continue;
            }
            let find = |q: i32| copies.iter().find(|c| c.2 == q);
            if let (Some(&(hx, hy, _)), Some(&(nx, ny, _))) = (find(*held), find(*s)) {
                let d2 = |cx: f64, cy: f64| (cx - x_m).powi(2) + (cy - y_m).powi(2);
                let apart = ((hx - nx).powi(2) + (hy - ny).powi(2)).sqrt();
                if d2(hx, hy) - d2(nx, ny) <= 2.0 * apart * h {
                    *s = *held;
                }
            }
        }
    }

    /// i_d(t) = dist_amp·sin(2π·dist_freq·t), A (0 without a disturbance amplifier).
    pub fn disturbance(&self, t: f64) -> f64 {
        match self.dist {
            Some(_) => {
                self.cfg.dist_amp * (2.0 * std::f64::consts::PI * self.cfg.dist_freq * t).sin()
            }
            None => 0.0,
        }
    }

    /// Γ̂ at the last step's q̂ and sel (column-major, 6 + n_f rows × n_c).
    pub fn gamma(&self) -> &[f64] {
        &self.gamma
    }

    /// One sample at t (s) from the readings y(t) (m). Errors (non-finite readings, estimation
    /// failure, plate outside the tables' stroke, solver failure) say what; a rank failure is
    /// not an error: the currents are then the least-squares ones and `out.rank_warning_due`
    /// is set on the first occurrence.
    pub fn step(
        &mut self,
        t: f64,
        y: &[f64; N_LIFM],
        out: &mut ControllerOutputs,
    ) -> Result<(), String> {
        let est = self.estimate(y)?;
        let qhat = est.q_stator;
        let (r, acc, advance) = self.reference(t);
        // Commutate for where the plate will be while these currents act (1.5 samples on).
        let mut q_comm = qhat;
        if self.cfg.predict_pose {
            q_comm[0] += advance;
        }
        self.select(q_comm[0], q_comm[1], &mut out.sel);
        self.hold_selection(q_comm[0], q_comm[1], &mut out.sel);
        self.actuation
            .gamma(&self.tables, &q_comm, &out.sel, &mut self.gamma)
            .map_err(|e| format!("controller: Γ̂ at {q_comm:?}: {e}"))?;
        self.state.sel.clear();
        self.state.sel.extend_from_slice(&out.sel);
        let mut e = [0.0; 6];
        for k in 0..6 {
            e[k] = r[k] - qhat[k];
        }
        let fb = self.state.feedback.step(&e);
        let ff = self.state.feedback.feedforward(&acc);
        let mut what = [0.0; 6];
        for k in 0..6 {
            what[k] = fb[k] + ff[k];
        }
        out.w_learned = self.add_learned(t, &mut what);
        out.w_feedback = fb;
        self.state.warm_start = Some(est.q_metrology);
        self.state.samples += 1;
        out.qhat = qhat;
        out.qfhat = est.q_flexible;
        out.r = r;
        let modal = self.modal_damping_demand(&est.q_flexible);
        self.state.qf_last = Some(est.q_flexible);
        self.commutate(t, &what, &modal, out)
    }

    /// The modal damping's force demand F̂_f,k (N/√kg) for modes 1..damped, zero beyond (and
    /// on the first sample): `modal_damping_gains` on the last two q̂_f.
    fn modal_damping_demand(&self, qf: &[f64; MAX_EST_MODES]) -> [f64; MAX_EST_MODES] {
        let mut f = [0.0; MAX_EST_MODES];
        let Some(last) = self.state.qf_last else {
            return f;
        };
        for k in 0..self.damped {
            let (g_d, g_s) = self.damping_gains[k];
            f[k] = g_d * (qf[k] - last[k]) + g_s * (qf[k] + last[k]);
        }
        f
    }

    /// q̂_r, and q̂_f of modes 1..nf_est, from this sample's readings, warm-started at the last
    /// estimate. The modes' Φ_f^O is taken at the warm start (on the first sample, at a rigid
    /// fit's pose).
    fn estimate(&mut self, y: &[f64; N_LIFM]) -> Result<PoseEstimate, String> {
        let start = self.state.warm_start.unwrap_or([0.0; 6]);
        let Some(sensors) = self.modal_sensors.as_mut() else {
            return self.estimator.estimate_from(y, &start);
        };
        let at = match self.state.warm_start {
            Some(q) => q,
            None => self.estimator.estimate_from(y, &start)?.q_metrology,
        };
        let mut flex = [[0.0; N_LIFM]; MAX_EST_MODES];
        let flex = &mut flex[..self.cfg.nf_est];
        sensors
            .flexible_output_matrix(&at, flex)
            .map_err(|e| format!("controller: modal estimation at {at:?}: {e}"))?;
        self.estimator.estimate_with_modes(y, &at, flex)
    }

    /// The currents at t_0 before any reading: feedforward only (gravity and m·r̈) at the
    /// reference pose, so that a plant that starts there is levitated from the first step. The
    /// state is not changed.
    pub fn initial_outputs(&mut self, t: f64, out: &mut ControllerOutputs) -> Result<(), String> {
        let (r, acc, _) = self.reference(t);
        self.select(r[0], r[1], &mut out.sel);
        self.actuation
            .gamma(&self.tables, &r, &out.sel, &mut self.gamma)
            .map_err(|e| format!("controller: Γ̂ at the reference pose {r:?}: {e}"))?;
        let mut what = self.state.feedback.feedforward(&acc);
        out.w_learned = self.add_learned(t, &mut what);
        out.w_feedback = [0.0; 6];
        out.qhat = r;
        out.r = r;
        let warned = self.state.rank_warned;
        let res = self.commutate(t, &what, &[0.0; MAX_EST_MODES], out);
        self.state.rank_warned = warned;
        res
    }

    /// Adds the learned feedforward at t to `what`; returns it (zero without one).
    #[inline]
    fn add_learned(&self, t: f64, what: &mut [f64; 6]) -> [f64; 6] {
        let Some(f) = &self.cfg.learned_ff else {
            return [0.0; 6];
        };
        let w = f.at(t - self.cfg.t_move);
        for k in 0..6 {
            what[k] += w[k];
        }
        w
    }

    /// Steps 4, 7, 8 of the module doc on the current Γ̂.
    fn commutate(
        &mut self,
        t: f64,
        what: &[f64; 6],
        modal: &[f64; MAX_EST_MODES],
        out: &mut ControllerOutputs,
    ) -> Result<(), String> {
        let n_out = self.actuation.n_out();
        let n_c = self.copies.len();
        let rows = self.rows;
        let i_d = self.disturbance(t);
        let d = &mut self.demand[..rows];
        d[..N_RIGID].copy_from_slice(what);
        d[N_RIGID..].iter_mut().for_each(|v| *v = 0.0);
        for (dk, m) in d[N_RIGID..].iter_mut().zip(&modal[..self.damped]) {
            *dk = *m;
        }
        let gamma = MatRef::from_column_major_slice_with_stride(&self.gamma, n_out, n_c, n_out);
        let ext = gamma.subrows(0, rows);
        if let (true, Some(k)) = (self.cfg.ff_oa, self.dist) {
            add_disturbance_feedforward(ext, k, i_d, d)?;
        }
        let status = match self.cfg.commutation {
            Commutation::Overactuated => {
                overactuated(&mut self.solver, ext, self.dist, d, &mut out.i)?
            }
            Commutation::RigidBody => rigid_body(&mut self.solver, ext, self.dist, d, &mut out.i)?,
        };
        if let Some(k) = self.dist {
            out.i[k] = i_d;
        }
        out.what = *what;
        out.ffhat.iter_mut().for_each(|v| *v = 0.0);
        out.ffhat[..self.damped].copy_from_slice(&modal[..self.damped]);
        out.i_dist = i_d;
        // Γ̂ i, all rows and all amplifiers.
        let mut pred = [0.0; 6];
        out.ff_pred.iter_mut().for_each(|v| *v = 0.0);
        for (col, ik) in self.gamma.chunks_exact(n_out).zip(&out.i) {
            for (p, g) in pred.iter_mut().zip(&col[..N_RIGID]) {
                *p += g * ik;
            }
            for (p, g) in out.ff_pred.iter_mut().zip(&col[N_RIGID..]) {
                *p += g * ik;
            }
        }
        out.w_pred = pred;
        out.status = status;
        out.rank_warning_due = status.rank_deficient && !self.state.rank_warned;
        if status.rank_deficient {
            self.state.rank_warned = true;
        }
        Ok(())
    }

    /// The message for the first rank failure (allocates; call only when
    /// `out.rank_warning_due`).
    pub fn rank_warning(&self, t: f64, out: &ControllerOutputs) -> String {
        format!(
            "rank condition (11) failed at t = {t} s, q̂ = {:?}: σ_min = {:.3e}, σ_max = {:.3e} of the row-scaled Γ̂_ext ({} rows, rank {}, rcond_min {:.1e}); continuing with the minimum-norm least-squares currents (reported once)",
            out.qhat, out.status.sigma_min, out.status.sigma_max, self.rows, out.status.rank, self.cfg.rcond_min
        )
    }
}

/// The full nominal model and tables, loaded (or built, ~90 s the first time, then cached in
/// `actuation::cache_dir()`) once per test binary, for the tests of every module.
#[cfg(test)]
pub(crate) fn nominal_for_tests() -> &'static NominalModel {
    static M: std::sync::OnceLock<NominalModel> = std::sync::OnceLock::new();
    M.get_or_init(|| {
        NominalModel::reference(None, 2, &|s| eprintln!("{s}")).expect("nominal model and tables")
    })
}

#[cfg(test)]
// Index loops over several pose arrays at once read like the claims they check.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::propagation::{PlateState, Propagator};
    use crate::rng::Rng;
    use crate::sensors::Readings;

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
        let act = cfg.ff_lead_samples * ts;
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
        let mg =
            nominal().geometry.plate.mass_properties().mass_kg * crate::feedback::GRAVITY_M_PER_S2;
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
        let text = r#"{"learned_ff": {"ts_s": 0.0002, "t_first_after_move_s": 0, "wrench": [[0,0,0,0,0,0]]}}"#;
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
                Propagator::new(m.plate.rigid.clone(), &m.plate.omega_rad_s, &m.plate.zeta)
                    .unwrap();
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

    /// What S_f = modes 1..4 means on the true plate: the plant's plate (§3.7: 20 g corner mass,
    /// Young's modulus 3 % off) against the controller's nominal one, MAC of the top-surface z
    /// shapes on a 21 × 21 grid (1 = same shape). Modes 4 and 5 are 0.21 % apart nominally.
    /// Measured (docs/controller.md §7): the perturbation does not mix them but SWAPS them
    /// (MAC(nominal 4, true 5) = 0.944), so S_f = the first four nominal shapes acts on the
    /// plant's modes 1, 2, 3 and 5. The claim tested is that structure. A measurement of
    /// someone else's model, so by hand:
    /// `cargo test -p dlpm --lib controller::tests::perturbed -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn perturbed_plate_swaps_the_shapes_of_modes_4_and_5() {
        let nominal = &nominal().plate;
        let spec = PlateSpec {
            corner_mass_kg: 0.02,
            modulus_factor: 1.03,
            ..PlateSpec::default()
        };
        let true_plate = PlateModel::new(&spec).unwrap();
        let (x0, x1, y0, y1) = nominal.planform_t_m();
        let (ztop, _) = nominal.top_and_bottom_z_t_m();
        let nf = nominal.n_flexible();
        let (mut a, mut b) = (vec![0.0; nf], vec![0.0; nf]);
        let mut shapes_n = vec![vec![]; nf];
        let mut shapes_t = vec![vec![]; nf];
        for i in 0..21 {
            for j in 0..21 {
                let p = [
                    x0 + (x1 - x0) * i as f64 / 20.0,
                    y0 + (y1 - y0) * j as f64 / 20.0,
                    ztop,
                ];
                nominal.mode_component(p, 2, &mut a);
                true_plate.mode_component(p, 2, &mut b);
                for k in 0..nf {
                    shapes_n[k].push(a[k]);
                    shapes_t[k].push(b[k]);
                }
            }
        }
        let mac = |u: &[f64], v: &[f64]| {
            let d: f64 = u.iter().zip(v).map(|(p, q)| p * q).sum();
            d * d / (u.iter().map(|p| p * p).sum::<f64>() * v.iter().map(|q| q * q).sum::<f64>())
        };
        println!(
            "true plate frequencies {:.2?} Hz",
            true_plate.frequencies_hz()
        );
        for k in 0..6 {
            let row: Vec<String> = (0..6)
                .map(|l| format!("{:.3}", mac(&shapes_n[k], &shapes_t[l])))
                .collect();
            println!(
                "MAC nominal mode {} vs true modes 1..6: {}",
                k + 1,
                row.join(" ")
            );
        }
        for k in 0..3 {
            assert!(mac(&shapes_n[k], &shapes_t[k]) > 0.99, "mode {}", k + 1);
        }
        assert!(mac(&shapes_n[3], &shapes_t[4]) > 0.9 && mac(&shapes_n[4], &shapes_t[3]) > 0.9);
    }
}
