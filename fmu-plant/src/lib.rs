//! `DLPMPlant.fmu`: the plant of the double layer planar motor behind FMI 2.0 Co-Simulation.
//!
//! The interface is the contract of DESIGN.md §5 (names are fixed; add, don't rename).
//!
//! STATUS: interface only. The physics (coupling tables, rigid and modal mechanics, sensors;
//! issue 5) has not landed: for now every output holds its initial value (the pose outputs `q`
//! hold the initial pose, everything else is zero) and the inputs are accepted and range-checked
//! but have no effect. The README says so too.

use fmi2::variables::{Boolean, Integer, IntegerArray, Real, RealArray, Str};
use fmi2::{Context, Decl, ModelError, ModelInfo, Slave, TableBuilder, View};
use serde::{Deserialize, Serialize};

/// Amplifier current limit (A): inputs beyond it are refused by the layer.
pub const CURRENT_LIMIT_A: f64 = 10.0;

use dlpm::{POSE_NAMES, POSE_UNITS, WRENCH_NAMES, WRENCH_UNITS};

/// z of the centre of mass at nominal levitation of the reference geometry (m).
pub fn nominal_z_m() -> f64 {
    dlpm::geometry::Geometry::reference()
        .nominal_pose(0.0, 0.0)
        .z_m
}

pub struct Vars {
    pub i: RealArray,
    pub sel: IntegerArray,
    pub y: RealArray,
    pub zaux: RealArray,
    pub q: RealArray,
    pub qf: RealArray,
    pub w: RealArray,
    pub ff: RealArray,
    pub gap: Real,
    pub x0: Real,
    pub y0: Real,
    pub z0: Real,
    pub seed: Integer,
    pub noise_lifm: Real,
    pub zeta: Real,
    pub realism: Boolean,
    pub config: Str,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    pose: [f64; 6],
}

pub struct Plant {
    state: State,
}

impl Slave for Plant {
    type Vars = Vars;
    type State = State;

    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "DLPMPlant",
            model_identifier: "DLPMPlant",
            description: "Double layer planar motor plant: 160 coils (40 amplifiers), 281-magnet flexible plate, 9+25 interferometers. \
                          STATUS: interface only, outputs hold their initial values (physics not yet implemented)",
            version: env!("CARGO_PKG_VERSION"),
            author: "DLPM co-simulation project",
            default_start_time: 0.0,
            default_stop_time: 1.0,
            default_step_size: 1e-4,
            log_categories: &[("logProgress", "Progress of long work (building coupling tables)")],
        }
    }

    fn declare(t: &mut TableBuilder) -> Vars {
        let lim = CURRENT_LIMIT_A;
        Vars {
            i: t.real_array("i", 40, Decl::continuous_input("Current of amplifier {k}, held over the step").unit("A").range(-lim, lim), |_| 0.0),
            sel: t.integer_array("sel", 40, Decl::input("Quadrant (1..4) whose copy of coil {k} amplifier {k} drives").range(1.0, 4.0), |_| 1),
            y: t.real_array("y", 9, Decl::output("Interferometer {k} (1-3 along x, 4-6 along y, 7-9 along z), with noise").unit("m"), |_| 0.0),
            zaux: t.real_array("zaux", 25, Decl::output("Auxiliary z interferometer {k} of the 5x5 grid over the top mirror").unit("m"), |_| 0.0),
            q: t.real_array_with("q", 6, |k| Decl::output(&format!("True pose of the plate's centre of mass in the stator frame: {}", POSE_NAMES[k])).unit(POSE_UNITS[k]), |_| 0.0),
            qf: t.real_array("qf", 9, Decl::output("Modal coordinate of flexible mode {k} (mass-normalised)").unit("m.kg0.5"), |_| 0.0),
            w: t.real_array_with("W", 6, |k| Decl::output(&format!("True wrench from the coils about the centre of mass: {}", WRENCH_NAMES[k])).unit(WRENCH_UNITS[k]), |_| 0.0),
            ff: t.real_array("Ff", 9, Decl::output("True modal force on flexible mode {k}, eq. (9)").unit("N/kg0.5"), |_| 0.0),
            gap: t.real("gap", Decl::output("Smallest air gap between the magnets and the coil array top").unit("m"), 0.0),
            x0: t.real("x0", Decl::parameter("Initial x of the centre of mass").unit("m").range(-0.2, 0.2), 0.0),
            y0: t.real("y0", Decl::parameter("Initial y of the centre of mass").unit("m").range(-0.2, 0.2), 0.0),
            // Nominal levitation: the magnets' bottom faces at the design air gap (1 mm).
            z0: t.real("z0", Decl::parameter("Initial z of the centre of mass").unit("m").range(0.0, 0.05), nominal_z_m()),
            seed: t.integer("seed", Decl::parameter("Seed of the measurement noise and of the manufacturing scatter"), 1),
            noise_lifm: t.real("noise_lifm", Decl::parameter("Interferometer white noise, RMS").unit("m").range(0.0, 1e-6), 0.3e-9),
            zeta: t.real("zeta", Decl::parameter("Modal damping ratio of the flexible modes").unit("1").range(0.0, 1.0), 0.01),
            realism: t.boolean("realism", Decl::parameter("Differences between plant and controller model on (DESIGN.md 3.7); false = nominal model"), true),
            config: t.string("config", Decl::parameter("JSON/TOML file overriding any default (empty: defaults)"), ""),
        }
    }

    fn initialize(v: &Vars, view: &mut View, _ctx: &mut Context) -> Result<Self, ModelError> {
        if !view.string(v.config).is_empty() {
            return Err(ModelError::error(format!(
                "config `{}`: configuration files are not supported yet (plant physics not implemented)",
                view.string(v.config)
            )));
        }
        let pose = [
            view.real(v.x0),
            view.real(v.y0),
            view.real(v.z0),
            0.0,
            0.0,
            0.0,
        ];
        view.reals_mut(v.q).copy_from_slice(&pose);
        Ok(Plant {
            state: State { pose },
        })
    }

    fn do_step(
        &mut self,
        v: &Vars,
        view: &mut View,
        _t: f64,
        _h: f64,
        _ctx: &mut Context,
    ) -> Result<(), ModelError> {
        view.reals_mut(v.q).copy_from_slice(&self.state.pose);
        Ok(())
    }

    fn state(&self) -> State {
        self.state.clone()
    }

    fn restore(&mut self, s: &State) {
        self.state = s.clone();
    }
}

fmi2::export_fmu!(Plant);

/// The model description written into `DLPMPlant.fmu` and committed as
/// `modelDescription/DLPMPlant.xml`.
pub fn model_description() -> String {
    fmi2::description::model_description_xml::<Plant>()
}
