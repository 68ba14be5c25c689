//! `DLPMController.fmu`: estimation, trajectory, feedback/feedforward and overactuated
//! commutation of the double layer planar motor behind FMI 2.0 Co-Simulation.
//!
//! The interface is the contract of docs/design.md §5 (names are fixed; add, don't rename).
//!
//! The control is `dlpm::control::controller::Controller` (estimation, reference, feedback and
//! feedforward, switching, Γ̂ from the nominal coupling tables, rigid-body or overactuated
//! commutation, disturbance generator); this crate only maps the FMU variables onto it. The
//! feedback design is also exposed as calculatedParameters (`plant_gain`, `kp`, `ki`, `kd`,
//! `f_p`, `f_lp`, `zeta_lp`, `phase_margin` per DOF).
//!
//! Sampling: the controller runs at t_k = k·T_s (an absolute grid, T_s = `ts_s`, 100 µs). A
//! communication step [t, t + h) runs every sample t_k in it, all with the y held at t, then
//! writes the outputs of the last one; h need not be a multiple of T_s (with h < T_s the
//! outputs are held between samples). The outputs computed from y(t_k) are what the master
//! reads at t + h, i.e. they act on the plant one communication step later.
//!
//! Tables: the nominal coupling tables from `resources/` when shipped, else from (or built
//! into, ~90 s, logged in `logProgress`) the cache directory (`$DLPM_CACHE_DIR`, else
//! `~/.cache/dlpm`); loaded once per
//! process and shared by all instances.

use dlpm::control::controller::{
    Commutation, Controller as Ctrl, ControllerConfig, ControllerOutputs, ControllerState,
    NominalModel,
};
use fmi2::variables::{Boolean, Integer, IntegerArray, Real, RealArray, Str};
use fmi2::{Context, Decl, ModelError, ModelInfo, Slave, TableBuilder, View};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// Default trajectory bounds: those of the motion experiment.
const MOTION: dlpm::control::trajectory::Bounds =
    dlpm::control::trajectory::Bounds::MOTION_EXPERIMENT;

use dlpm::{POSE_NAMES, POSE_UNITS, WRENCH_NAMES, WRENCH_UNITS};

pub struct Vars {
    pub y: RealArray,
    pub i: RealArray,
    pub sel: IntegerArray,
    pub qhat: RealArray,
    pub r: RealArray,
    pub what: RealArray,
    pub ffhat: RealArray,
    pub commutation: Integer,
    pub nf_ctrl: Integer,
    pub ff_oa: Boolean,
    pub dist_amp: Real,
    pub dist_freq: Real,
    pub dist_coil: Integer,
    pub bandwidth: Real,
    pub x_ref: Real,
    pub y_ref: Real,
    pub z_ref: Real,
    pub traj_dx: Real,
    pub v_max: Real,
    pub a_max: Real,
    pub j_max: Real,
    pub s_max: Real,
    pub t_move: Real,
    pub config: Str,
    pub design: DesignVars,
    pub wpred: RealArray,
    pub ffpred: RealArray,
    pub switch_hysteresis: Real,
    pub nf_est: Integer,
    pub qfhat: RealArray,
    pub modal_damping: Real,
    pub offset_meas: RealArray,
    pub offset_filter: Real,
    pub comm_delay: Integer,
    pub amplifier_bandwidth: Real,
}

/// The feedback design, per DOF in pose order, as FMI calculatedParameters: any tool can
/// rebuild C(s) = (kp + ki/s + kd·s/(1 + s/(2π f_p)))·ω_lp²/(s² + 2ζ_lp ω_lp s + ω_lp²) from them.
pub struct DesignVars {
    pub plant_gain: RealArray,
    pub kp: RealArray,
    pub ki: RealArray,
    pub kd: RealArray,
    pub f_p: RealArray,
    pub f_lp: RealArray,
    pub zeta_lp: RealArray,
    pub phase_margin: RealArray,
}

/// Reads one design figure of a DOF.
type DesignField = fn(&dlpm::control::feedback::DofDesign) -> f64;

const TRANSLATION: [bool; 6] = [true, true, true, false, false, false];

impl DesignVars {
    fn declare(t: &mut TableBuilder) -> Self {
        let per_dof = |what: &str, tr: &'static str, rot: &'static str| {
            let what = what.to_string();
            move |k: usize| {
                Decl::calculated(&format!("{what} of the {} loop", POSE_NAMES[k]))
                    .unit(if TRANSLATION[k] { tr } else { rot })
            }
        };
        DesignVars {
            plant_gain: t.real_array_with(
                "plant_gain",
                6,
                per_dof("Mass or inertia used by the design", "kg", "kg.m2"),
                |_| 0.0,
            ),
            kp: t.real_array_with(
                "kp",
                6,
                per_dof("Proportional gain", "N/m", "N.m/rad"),
                |_| 0.0,
            ),
            ki: t.real_array_with(
                "ki",
                6,
                per_dof("Integral gain", "N/(m.s)", "N.m/(rad.s)"),
                |_| 0.0,
            ),
            kd: t.real_array_with(
                "kd",
                6,
                per_dof("Derivative gain", "N.s/m", "N.m.s/rad"),
                |_| 0.0,
            ),
            f_p: t.real_array_with(
                "f_p",
                6,
                per_dof("Pole taming the derivative action", "Hz", "Hz"),
                |_| 0.0,
            ),
            f_lp: t.real_array_with(
                "f_lp",
                6,
                per_dof("Corner of the second-order low-pass", "Hz", "Hz"),
                |_| 0.0,
            ),
            zeta_lp: t.real_array_with(
                "zeta_lp",
                6,
                per_dof("Damping ratio of the low-pass", "1", "1"),
                |_| 0.0,
            ),
            phase_margin: t.real_array_with(
                "phase_margin",
                6,
                per_dof("Phase margin (continuous design)", "deg", "deg"),
                |_| 0.0,
            ),
        }
    }

    /// Design the six loops for the crossover in `bandwidth` and write the calculated parameters.
    fn write(&self, view: &mut View, bandwidth_hz: f64, ts_s: f64) -> Result<(), ModelError> {
        let spec = dlpm::control::feedback::ControllerSpec {
            bandwidth_hz,
            ts_s,
            ..Default::default()
        };
        let designs = spec
            .design()
            .map_err(|e| ModelError::error(format!("bandwidth = {} Hz: {e}", spec.bandwidth_hz)))?;
        let fields: [(RealArray, DesignField); 8] = [
            (self.plant_gain, |d| d.inertia),
            (self.kp, |d| d.kp),
            (self.ki, |d| d.ki),
            (self.kd, |d| d.kd),
            (self.f_p, |d| d.f_p_hz),
            (self.f_lp, |d| d.f_lp_hz),
            (self.zeta_lp, |d| d.zeta_lp),
            (self.phase_margin, |d| d.phase_margin_deg),
        ];
        for (handle, get) in fields {
            for (x, d) in view.reals_mut(handle).iter_mut().zip(designs.iter()) {
                *x = get(d);
            }
        }
        Ok(())
    }
}

/// What get/set FMU state saves: the controller's evolving state (filters, estimator warm
/// start, warned flag, sample count).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    ctrl: ControllerState,
}

pub struct Controller {
    ctrl: Ctrl,
    out: ControllerOutputs,
    /// The tunable parameters `ctrl` was built with.
    tuned: Tuned,
    /// A state that did not fit this controller (reported by the next step).
    restore_error: Option<String>,
    /// Whether the all-zero-readings warning was given.
    warned_zero_y: bool,
}

/// The nominal model (geometry, plate, ~30 MB of tables) is the same for every instance:
/// built or loaded once per process.
static NOMINAL: Mutex<Option<Arc<NominalModel>>> = Mutex::new(None);

fn nominal(ctx: &Context) -> Result<Arc<NominalModel>, ModelError> {
    let mut guard = NOMINAL.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(m) = guard.as_ref() {
        return Ok(m.clone());
    }
    let log = |s: &str| ctx.log("logProgress", s);
    let m = NominalModel::reference(ctx.resource_dir(), 2, &log)
        .map_err(|e| ModelError::error(format!("nominal model / coupling tables: {e}")))?;
    let m = Arc::new(m);
    *guard = Some(m.clone());
    Ok(m)
}

/// The controller configuration from the parameters, then the `config` file's keys on top.
fn config(v: &Vars, view: &View, ctx: &Context) -> Result<ControllerConfig, ModelError> {
    let e = ModelError::error;
    let non_negative = |name: &str, x: i32| {
        usize::try_from(x).map_err(|_| e(format!("{name}: expected >= 0, got {x}")))
    };
    let mut c = ControllerConfig {
        commutation: Commutation::from_code(view.integer(v.commutation)).map_err(e)?,
        nf_ctrl: non_negative("nf_ctrl", view.integer(v.nf_ctrl))?,
        ff_oa: view.boolean(v.ff_oa),
        dist_amp: view.real(v.dist_amp),
        dist_freq: view.real(v.dist_freq),
        dist_coil: non_negative("dist_coil", view.integer(v.dist_coil))?,
        bandwidth: view.real(v.bandwidth),
        x_ref: view.real(v.x_ref),
        y_ref: view.real(v.y_ref),
        z_ref: view.real(v.z_ref),
        traj_dx: view.real(v.traj_dx),
        v_max: view.real(v.v_max),
        a_max: view.real(v.a_max),
        j_max: view.real(v.j_max),
        s_max: view.real(v.s_max),
        t_move: view.real(v.t_move),
        switch_hysteresis_m: view.real(v.switch_hysteresis),
        nf_est: non_negative("nf_est", view.integer(v.nf_est))?,
        modal_damping: view.real(v.modal_damping),
        offset_filter_s: view.real(v.offset_filter),
        comm_delay_samples: f64::from(view.integer(v.comm_delay)),
        amplifier_bandwidth_hz: view.real(v.amplifier_bandwidth),
        ..ControllerConfig::default()
    };
    c.validate().map_err(e)?;
    let file = view.string(v.config);
    if !file.is_empty() {
        let path = ctx
            .resolve_path(file)
            .map_err(|m| e(format!("config: {m}")))?;
        c.apply_file(&path).map_err(e)?;
    }
    Ok(c)
}

/// The tunable parameters (`commutation`, `ff_oa`, `dist_amp`, `dist_freq`, `modal_damping`): what a master
/// may change between steps, e.g. to run several experiments on from one settled FMU state
/// (`fmi2SetFMUstate`, then the experiment's settings) instead of settling each from rest. A
/// change rebuilds the controller from all parameters and carries its evolving state
/// (`ControllerState`: filters, integrators, estimator warm start, switching) over, so the
/// loop goes on without a restart; it acts from the next sample on.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tuned {
    commutation: i32,
    ff_oa: bool,
    dist_amp: f64,
    dist_freq: f64,
    modal_damping: f64,
}

impl Tuned {
    fn of(v: &Vars, view: &View) -> Self {
        Tuned {
            commutation: view.integer(v.commutation),
            ff_oa: view.boolean(v.ff_oa),
            dist_amp: view.real(v.dist_amp),
            dist_freq: view.real(v.dist_freq),
            modal_damping: view.real(v.modal_damping),
        }
    }
}

/// The input `offset_meas`, m and rad.
fn offset_input(v: &Vars, view: &View) -> [f64; 6] {
    let mut o = [0.0; 6];
    o.copy_from_slice(view.reals(v.offset_meas));
    o
}

fn write_outputs(v: &Vars, view: &mut View, out: &ControllerOutputs) {
    view.reals_mut(v.i).copy_from_slice(&out.i);
    view.integers_mut(v.sel).copy_from_slice(&out.sel);
    view.reals_mut(v.qhat).copy_from_slice(&out.qhat);
    view.reals_mut(v.r).copy_from_slice(&out.r);
    view.reals_mut(v.what).copy_from_slice(&out.what);
    view.reals_mut(v.ffhat).copy_from_slice(&out.ffhat);
    view.reals_mut(v.wpred).copy_from_slice(&out.w_pred);
    view.reals_mut(v.ffpred).copy_from_slice(&out.ff_pred);
    view.reals_mut(v.qfhat).copy_from_slice(&out.qfhat);
}

/// z of the centre of mass at nominal levitation (1 mm air gap) at x = y = 0, m.
fn nominal_z_m() -> f64 {
    dlpm::geometry::Geometry::reference()
        .nominal_pose(0.0, 0.0)
        .z_m
}

/// Relative tolerance of the sample grid: a communication point within 1e-6 T_s of a sample
/// time counts as that sample (accumulated rounding of t + h).
const GRID_TOLERANCE: f64 = 1e-6;

/// Most controller samples one fmi2DoStep computes (10⁵: 10 s at T_s = 100 µs, longer than
/// any experiment of docs/design.md §6 in one step, about a second of CPU). The controller runs
/// sample by sample, so a communication step of, say, 1e9 s would otherwise look like a hung
/// FMU (the fuzzer found one that ran past its 120 s timeout); such a step is refused instead.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e5;

impl Controller {
    /// Rebuilds the controller from the parameters now in `view` (a tunable one changed) and
    /// carries the evolving state over.
    fn retune(&mut self, v: &Vars, view: &View, ctx: &Context, t: f64) -> Result<(), ModelError> {
        let fail = |e: String| {
            ModelError::error(format!(
                "tunable parameters changed before the step at t = {t} s: {e}"
            ))
        };
        let cfg = config(v, view, ctx).map_err(|e| fail(e.message))?;
        let model = nominal(ctx)?;
        let mut ctrl = Ctrl::new(&cfg, &model).map_err(fail)?;
        ctrl.restore(self.ctrl.state()).map_err(fail)?;
        self.ctrl = ctrl;
        Ok(())
    }
}

impl Slave for Controller {
    type Vars = Vars;
    type State = State;

    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "DLPMController",
            model_identifier: "DLPMController",
            description: "Double layer planar motor controller: estimation, 4th-order trajectory, PID feedback, feedforward, \
                          rigid-body or overactuated commutation with coil switching and a disturbance generator (Ts = 100 us)",
            version: env!("CARGO_PKG_VERSION"),
            author: "DLPM co-simulation project",
            default_start_time: 0.0,
            default_stop_time: 1.0,
            default_step_size: 1e-4,
            log_categories: &[("logProgress", "Progress of long work (building coupling tables)")],
        }
    }

    fn declare(t: &mut TableBuilder) -> Vars {
        Vars {
            // Start values: the readings of the plate levitated at rest at the origin (a beam
            // along axis a reads the translation along a), so that a master that leaves y
            // unset runs a plate in the stroke rather than one lying on the stator.
            y: t.real_array(
                "y",
                9,
                Decl::continuous_input(
                    "Interferometer {k} (1-3 along x, 4-6 along y, 7-9 along z; start: plate levitated at rest at x = y = 0)",
                )
                .unit("m"),
                |k| if k >= 6 { nominal_z_m() } else { 0.0 },
            ),
            i: t.real_array(
                "i",
                40,
                Decl::discrete_output("Current demand of amplifier {k}").unit("A"),
                |_| 0.0,
            ),
            sel: t.integer_array(
                "sel",
                40,
                Decl::discrete_output(
                    "Quadrant (1..4) whose copy of coil {k} amplifier {k} drives",
                ),
                |_| 1,
            ),
            qhat: t.real_array_with(
                "qhat",
                6,
                |k| {
                    Decl::discrete_output(&format!("Estimated pose: {}", POSE_NAMES[k]))
                        .unit(POSE_UNITS[k])
                },
                |_| 0.0,
            ),
            r: t.real_array_with(
                "r",
                6,
                |k| {
                    Decl::discrete_output(&format!("Reference pose: {}", POSE_NAMES[k]))
                        .unit(POSE_UNITS[k])
                },
                |_| 0.0,
            ),
            what: t.real_array_with(
                "What",
                6,
                |k| {
                    Decl::discrete_output(&format!("Wrench demand W-hat: {}", WRENCH_NAMES[k]))
                        .unit(WRENCH_UNITS[k])
                },
                |_| 0.0,
            ),
            ffhat: t.real_array(
                "Ffhat",
                9,
                Decl::discrete_output(
                    "Modal force demand F-hat_f of flexible mode {k} (zero: the controlled modes are demanded zero, the others carry no demand)",
                )
                .unit("N/kg0.5"),
                |_| 0.0,
            ),
            commutation: t.integer(
                "commutation",
                Decl::tunable(
                    "Commutation: 1 rigid-body, eqs. (5)-(6); 2 overactuated, eqs. (10)-(12) (tunable: a change between steps acts from the next sample on)",
                )
                .range(1.0, 2.0),
                2,
            ),
            nf_ctrl: t.integer(
                "nf_ctrl",
                Decl::parameter(
                    "Number of flexible modes controlled by the overactuated commutation (S_f)",
                )
                .range(0.0, 9.0),
                4,
            ),
            ff_oa: t.boolean(
                "ff_oa",
                Decl::tunable("Overactuation feedforward -Gamma_d(q) i_d of eq. (13) on (tunable)"),
                false,
            ),
            dist_amp: t.real(
                "dist_amp",
                Decl::tunable("Disturbance current amplitude (tunable: a change between steps acts from the next sample on)")
                    .unit("A")
                    .range(0.0, 10.0),
                0.0,
            ),
            dist_freq: t.real(
                "dist_freq",
                Decl::tunable("Disturbance current frequency (tunable)")
                    .unit("Hz")
                    .range(0.0, 5000.0),
                0.0,
            ),
            dist_coil: t.integer(
                "dist_coil",
                Decl::parameter(
                    "Amplifier carrying the disturbance, taken out of the commutation (0: none)",
                )
                .range(0.0, 40.0),
                0,
            ),
            bandwidth: t.real(
                "bandwidth",
                Decl::parameter("Crossover frequency of the feedback loops")
                    .unit("Hz")
                    .range(0.1, 500.0),
                9.5,
            ),
            x_ref: t.real(
                "x_ref",
                Decl::parameter("Set-point x (start of the move)")
                    .unit("m")
                    .range(-0.2, 0.2),
                0.0,
            ),
            y_ref: t.real(
                "y_ref",
                Decl::parameter("Set-point y").unit("m").range(-0.2, 0.2),
                0.0,
            ),
            z_ref: t.real(
                "z_ref",
                Decl::parameter(
                    "Set-point z of the centre of mass (default: nominal levitation, 1 mm air gap)",
                )
                .unit("m")
                .range(0.0, 0.05),
                nominal_z_m(),
            ),
            traj_dx: t.real(
                "traj_dx",
                Decl::parameter(
                    "Length of the x move of the fourth-order trajectory (0: standstill)",
                )
                .unit("m")
                .range(-0.4, 0.4),
                0.0,
            ),
            v_max: t.real(
                "v_max",
                Decl::parameter("Trajectory velocity bound")
                    .unit("m/s")
                    .range(1e-6, 10.0),
                MOTION.v_max,
            ),
            a_max: t.real(
                "a_max",
                Decl::parameter("Trajectory acceleration bound")
                    .unit("m/s2")
                    .range(1e-6, 100.0),
                MOTION.a_max,
            ),
            j_max: t.real(
                "j_max",
                Decl::parameter("Trajectory jerk bound")
                    .unit("m/s3")
                    .range(1e-6, 1e5),
                MOTION.j_max,
            ),
            s_max: t.real(
                "s_max",
                Decl::parameter("Trajectory snap bound")
                    .unit("m/s4")
                    .range(1e-6, 1e8),
                MOTION.s_max,
            ),
            t_move: t.real(
                "t_move",
                Decl::parameter("Start time of the move")
                    .unit("s")
                    .range(0.0, 1e4),
                0.5,
            ),
            config: t.string(
                "config",
                Decl::parameter("JSON/TOML file overriding any default (empty: defaults)"),
                "",
            ),
            design: DesignVars::declare(t),
            // Declared last so that the value references above stay as they were.
            wpred: t.real_array_with(
                "Wpred",
                6,
                |k| {
                    Decl::discrete_output(&format!(
                        "Wrench the nominal model predicts for the currents i (disturbance included): {}",
                        WRENCH_NAMES[k]
                    ))
                    .unit(WRENCH_UNITS[k])
                },
                |_| 0.0,
            ),
            ffpred: t.real_array(
                "Ffpred",
                9,
                Decl::discrete_output(
                    "Modal force of flexible mode {k} the nominal model predicts for the currents i (disturbance included)",
                )
                .unit("N/kg0.5"),
                |_| 0.0,
            ),
            switch_hysteresis: t.real(
                "switch_hysteresis",
                Decl::parameter(
                    "Switching hysteresis: an amplifier changes coil copy only once the plate is this far past the line where the two copies are equally near (0: plain nearest copy)",
                )
                .unit("m")
                .range(0.0, dlpm::control::controller::SWITCH_HYSTERESIS_MAX_M),
                dlpm::control::controller::SWITCH_HYSTERESIS_DEFAULT_M,
            ),
            nf_est: t.integer(
                "nf_est",
                Decl::parameter(
                    "Number of flexible modes estimated next to the pose from the nine interferometers (0: rigid-body fit; at most 3, the redundant readings)",
                )
                .range(0.0, dlpm::metrology::estimation::MAX_EST_MODES as f64),
                dlpm::control::controller::NF_EST_DEFAULT as i32,
            ),
            qfhat: t.real_array(
                "qfhat",
                dlpm::metrology::estimation::MAX_EST_MODES,
                Decl::discrete_output(
                    "Estimated modal coordinate of flexible mode {k} (mass-normalised; zero beyond nf_est)",
                )
                .unit("m.kg0.5"),
                |_| 0.0,
            ),
            modal_damping: t.real(
                "modal_damping",
                Decl::tunable(
                    "Damping ratio added to the estimated flexible modes 1..min(nf_est, nf_ctrl) by modal feedback through the overactuated commutation (0: off, the paper's controller; tunable)",
                )
                .unit("1")
                .range(0.0, 1.0),
                0.0,
            ),
            offset_meas: t.real_array_with(
                "offset_meas",
                6,
                |k| {
                    Decl::continuous_input(&format!(
                        "Measured metrology offset (the plant's eddy-current reading offset_meas: the metrology frame's pose in the stator frame), which moves the commutation pose; 0 = not connected: {}",
                        POSE_NAMES[k]
                    ))
                    .unit(POSE_UNITS[k])
                },
                |_| 0.0,
            ),
            offset_filter: t.real(
                "offset_filter",
                Decl::parameter(
                    "Time constant of the first-order low-pass on offset_meas (0: the raw reading)",
                )
                .unit("s")
                .range(0.0, 100.0),
                dlpm::control::controller::OFFSET_FILTER_DEFAULT_S,
            ),
            comm_delay: t.integer(
                "comm_delay",
                Decl::parameter(
                    "Samples of delay the master's communication order adds between these outputs and the plant, which the delay compensation (feedforward lead, pose prediction, modal-damping phase) includes: 1 for a Jacobi master (outputs at t_k reach the plant at t_k+1: the project's master, fmpy's SSP runner), 0 when the controller steps first and the plant gets its currents in the same step (the container DLPMSystem.fmu sets 0)",
                )
                .range(0.0, 10.0),
                1,
            ),
            amplifier_bandwidth: t.real(
                "amplifier_bandwidth",
                Decl::parameter(
                    "Bandwidth of the amplifiers' current loop (first order) that the delay compensation includes (its time constant adds to the lead); 0 = ideal amplifiers, the nominal model's",
                )
                .unit("Hz")
                .range(0.0, 1e6),
                0.0,
            ),
        }
    }

    fn initialize(v: &Vars, view: &mut View, ctx: &mut Context) -> Result<Self, ModelError> {
        let cfg = config(v, view, ctx)?;
        v.design.write(view, cfg.bandwidth, cfg.ts_s)?;
        let model = nominal(ctx)?;
        let mut ctrl = Ctrl::new(&cfg, &model).map_err(ModelError::error)?;
        ctrl.set_offset_reading(&offset_input(v, view))
            .map_err(ModelError::error)?;
        let mut out = ControllerOutputs::new(&ctrl);
        // Until the first sample: the feedforward currents at the reference pose.
        ctrl.initial_outputs(0.0, &mut out)
            .map_err(ModelError::error)?;
        write_outputs(v, view, &out);
        Ok(Controller {
            ctrl,
            out,
            tuned: Tuned::of(v, view),
            restore_error: None,
            warned_zero_y: false,
        })
    }

    fn do_step(
        &mut self,
        v: &Vars,
        view: &mut View,
        t: f64,
        h: f64,
        ctx: &mut Context,
    ) -> Result<(), ModelError> {
        if let Some(e) = self.restore_error.take() {
            return Err(ModelError::error(e));
        }
        let tuned = Tuned::of(v, view);
        if tuned != self.tuned {
            self.retune(v, view, ctx, t)?;
            self.tuned = tuned;
        }
        let ts = self.ctrl.config().ts_s;
        let mut y = [0.0; 9];
        y.copy_from_slice(view.reals(v.y));
        self.ctrl
            .set_offset_reading(&offset_input(v, view))
            .map_err(ModelError::error)?;
        let first = (t / ts - GRID_TOLERANCE).ceil();
        let end = ((t + h) / ts - GRID_TOLERANCE).ceil();
        if end - first > MAX_SAMPLES_PER_STEP {
            return Err(ModelError::error(format!(
                "communicationStepSize {h} s spans {:.3e} controller samples (T_s = {ts} s); \
                 at most {MAX_SAMPLES_PER_STEP:.0} per fmi2DoStep: use shorter steps",
                end - first
            )));
        }
        // Both within i64 now (a start time beyond 9e14 s saturates both alike: no sample).
        let (first, end) = (first as i64, end as i64);
        // All nine readings exactly 0 put no plate pose in the stroke (the x beams alone read
        // ≈ 0.16 m): it is a master whose connections start at 0 before the first exchange, as
        // fmpy's SSP runner does. Hold the feed-forward currents at the reference until
        // readings arrive, and say so once.
        let no_reading = y.iter().all(|v| *v == 0.0);
        if no_reading && !self.warned_zero_y && end > first {
            self.warned_zero_y = true;
            ctx.warn(&format!(
                "t = {t} s: y[1..9] are all 0, no reading has arrived yet (a master that starts \
                 its connections at 0); holding the feed-forward levitation currents at the \
                 reference until readings arrive"
            ));
        }
        for k in first..end {
            let tk = k as f64 * ts;
            let res = if no_reading {
                self.ctrl.initial_outputs(tk, &mut self.out)
            } else {
                self.ctrl.step(tk, &y, &mut self.out)
            };
            res.map_err(|e| ModelError::error(format!("controller sample at t = {tk} s: {e}")))?;
            if self.out.rank_warning_due {
                ctx.warn(&self.ctrl.rank_warning(tk, &self.out));
            }
        }
        if end > first {
            write_outputs(v, view, &self.out);
        }
        Ok(())
    }

    fn state(&self) -> State {
        State {
            ctrl: self.ctrl.state().clone(),
        }
    }

    fn restore(&mut self, s: &State) {
        self.restore_error = self.ctrl.restore(&s.ctrl).err();
    }
}

fmi2::export_fmu!(Controller);
// The FMI 3.0 ABI of the same model, in the same library (fmi3* symbols beside the fmi2* ones).
fmi3::export_fmu!(Controller);

/// The model description written into `DLPMController.fmu` and committed as
/// `modelDescription/DLPMController.xml`.
pub fn model_description() -> String {
    fmi2::description::model_description_xml::<Controller>()
}

/// The FMI 3.0 model description written into the FMI 3.0 `DLPMController.fmu` and committed as `modelDescription/fmi3/DLPMController.xml`.
pub fn model_description_fmi3() -> String {
    fmi3::description::model_description_xml::<Controller>()
}
