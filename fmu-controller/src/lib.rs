//! `DLPMController.fmu`: estimation, trajectory, feedback/feedforward and overactuated
//! commutation of the double layer planar motor behind FMI 2.0 Co-Simulation.
//!
//! The interface is the contract of DESIGN.md §5 (names are fixed; add, don't rename).
//!
//! STATUS: the feedback design is live (calculatedParameters `plant_gain`, `kp`, `ki`, `kd`,
//! `f_p`, `f_lp`, `zeta_lp`, `phase_margin` per DOF, from `dlpm::feedback` for the `bandwidth`
//! parameter and the geometry's mass properties). The control itself (issue 6) has not landed:
//! every output holds zero and the inputs have no effect. The README says so too.

use fmi2::variables::{Boolean, Integer, IntegerArray, Real, RealArray, Str};
use fmi2::{Context, Decl, ModelError, ModelInfo, Slave, TableBuilder, View};
use serde::{Deserialize, Serialize};

/// Default trajectory bounds: those of the motion experiment.
const MOTION: dlpm::trajectory::Bounds = dlpm::trajectory::Bounds::MOTION_EXPERIMENT;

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
type DesignField = fn(&dlpm::feedback::DofDesign) -> f64;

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
    fn write(&self, view: &mut View, bandwidth: Real) -> Result<(), ModelError> {
        let spec = dlpm::feedback::ControllerSpec {
            bandwidth_hz: view.real(bandwidth),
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

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    samples: u64,
}

pub struct Controller {
    state: State,
}

impl Slave for Controller {
    type Vars = Vars;
    type State = State;

    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "DLPMController",
            model_identifier: "DLPMController",
            description: "Double layer planar motor controller: estimation, 4th-order trajectory, PID feedback, feedforward, \
                          overactuated commutation (Ts = 100 us). STATUS: interface only, outputs hold zero (control not yet implemented)",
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
            y: t.real_array(
                "y",
                9,
                Decl::continuous_input(
                    "Interferometer {k} (1-3 along x, 4-6 along y, 7-9 along z)",
                )
                .unit("m"),
                |_| 0.0,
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
                Decl::discrete_output("Modal force demand F-hat_f of flexible mode {k}")
                    .unit("N/kg0.5"),
                |_| 0.0,
            ),
            commutation: t.integer(
                "commutation",
                Decl::parameter(
                    "Commutation: 1 rigid-body, eqs. (5)-(6); 2 overactuated, eqs. (10)-(12)",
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
                Decl::parameter("Overactuation feedforward -Gamma_d(q) i_d of eq. (13) on"),
                false,
            ),
            dist_amp: t.real(
                "dist_amp",
                Decl::parameter("Disturbance current amplitude")
                    .unit("A")
                    .range(0.0, 10.0),
                0.0,
            ),
            dist_freq: t.real(
                "dist_freq",
                Decl::parameter("Disturbance current frequency")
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
                dlpm::geometry::Geometry::reference()
                    .nominal_pose(0.0, 0.0)
                    .z_m,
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
        }
    }

    fn initialize(v: &Vars, view: &mut View, _ctx: &mut Context) -> Result<Self, ModelError> {
        if !view.string(v.config).is_empty() {
            return Err(ModelError::error(format!(
                "config `{}`: configuration files are not supported yet (controller not implemented)",
                view.string(v.config)
            )));
        }
        v.design.write(view, v.bandwidth)?;
        Ok(Controller {
            state: State { samples: 0 },
        })
    }

    fn do_step(
        &mut self,
        _v: &Vars,
        _view: &mut View,
        _t: f64,
        _h: f64,
        _ctx: &mut Context,
    ) -> Result<(), ModelError> {
        self.state.samples += 1;
        Ok(())
    }

    fn state(&self) -> State {
        self.state.clone()
    }

    fn restore(&mut self, s: &State) {
        self.state = s.clone();
    }
}

fmi2::export_fmu!(Controller);

/// The model description written into `DLPMController.fmu` and committed as
/// `modelDescription/DLPMController.xml`.
pub fn model_description() -> String {
    fmi2::description::model_description_xml::<Controller>()
}
