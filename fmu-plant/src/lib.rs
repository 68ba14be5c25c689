//! `DLPMPlant.fmu`: the plant of the double layer planar motor behind FMI 2.0 Co-Simulation:
//! `dlpm::plant` (coupling tables, rigid and modal mechanics, interferometers, realism).
//!
//! The interface is the contract of docs/design.md §5 (names are fixed; add, don't rename).
//! Parameters map onto `dlpm::plant::PlantConfig`; a `config` file (JSON/TOML) then overrides
//! any of its keys (a key in the file wins over the parameter of the same meaning). The
//! coupling tables of the nominal plate are shipped in `resources/`; other configurations
//! build theirs into the cache directory (`DLPM_CACHE_DIR`, else `~/.cache/dlpm`), logging
//! progress in the `logProgress` category.

use fmi2::variables::{Boolean, Integer, IntegerArray, Real, RealArray, Str};
use fmi2::{Context, Decl, ModelError, ModelInfo, Slave, TableBuilder, View};
use serde::{Deserialize, Serialize};

/// Amplifier current limit (A): inputs beyond it are refused by the layer.
pub const CURRENT_LIMIT_A: f64 = 10.0;

use dlpm::plant::{PlantConfig, PlantInputs, PlantOutputs, PlantState, Realism, N_AMPLIFIERS};
use dlpm::{POSE_NAMES, POSE_UNITS, WRENCH_NAMES, WRENCH_UNITS};

/// z of the centre of mass at nominal levitation of the reference geometry (m).
pub fn nominal_z_m() -> f64 {
    dlpm::geometry::Geometry::reference()
        .nominal_pose(0.0, 0.0)
        .z_m
}

/// The switching (§3.2) at nominal levitation over the stator centre: quadrant per amplifier.
pub fn nominal_selection() -> Vec<i32> {
    let g = dlpm::geometry::Geometry::reference();
    g.coils
        .selection(&g.nominal_pose(0.0, 0.0))
        .iter()
        .map(|q| *q as i32)
        .collect()
}

/// The initial pose must be one the first doStep can compute: with the switching of §3.2 at
/// that pose (the nearest copy per amplifier, what any sensible `sel` is), every active coil
/// inside the coupling tables. Otherwise an initial gap of, say, 5 mm (z0 in its declared
/// range, above the tables' 3.3 mm) would initialise and fail only at the first step.
fn check_initial_pose_in_tables(plant: &dlpm::plant::Plant) -> Result<(), String> {
    let q0 = plant.state().plate.q_r;
    let sel: Vec<i32> = plant
        .geometry()
        .coils
        .selection(&dlpm::geometry::Pose::from_array(q0))
        .iter()
        .map(|q| *q as i32)
        .collect();
    let mut gamma = vec![0.0; plant.actuation().n_out() * N_AMPLIFIERS];
    plant
        .actuation()
        .gamma_near_contact(plant.tables(), &q0, &sel, &mut gamma)
        .map(|_| ())
        .map_err(|e| {
            format!(
                "initial pose x0, y0, z0 = {}, {}, {} m (air gap {} m): outside the coupling \
                 tables even with the nearest coil copies: {e}",
                q0[0],
                q0[1],
                q0[2],
                plant.outputs().gap_m
            )
        })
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
    pub realism_scale: Real,
    pub offset_meas: RealArray,
    pub qm: RealArray,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    plant: PlantState,
}

pub struct Plant {
    plant: dlpm::plant::Plant,
}

/// The configuration from the parameters, then the `config` file.
fn config_from(v: &Vars, view: &View, ctx: &Context) -> Result<PlantConfig, String> {
    let mut c = PlantConfig::default();
    c.initial_pose[0] = view.real(v.x0);
    c.initial_pose[1] = view.real(v.y0);
    c.initial_pose[2] = view.real(v.z0);
    c.seed = u64::try_from(view.integer(v.seed))
        .map_err(|_| format!("seed: expected >= 0, got {}", view.integer(v.seed)))?;
    c.sensors.noise_rms_m = view.real(v.noise_lifm);
    c.damping_ratio = view.real(v.zeta);
    c.realism = if view.boolean(v.realism) {
        Realism::typical()
    } else {
        Realism::off()
    };
    let file = view.string(v.config);
    if !file.is_empty() {
        let path = ctx.resolve_path(file).map_err(|e| format!("config: {e}"))?;
        c = dlpm::config::apply_file(&c, &path)?;
    }
    // on the realism as configured (the Boolean's typical one, or the file's `realism.*`)
    c.realism = c.realism.scaled(view.real(v.realism_scale))?;
    Ok(c)
}

fn write_outputs(v: &Vars, view: &mut View, o: &PlantOutputs) {
    view.reals_mut(v.y).copy_from_slice(&o.readings.y);
    view.reals_mut(v.zaux).copy_from_slice(&o.readings.zaux);
    view.reals_mut(v.q).copy_from_slice(&o.q_r);
    view.reals_mut(v.qf).copy_from_slice(&o.q_f);
    view.reals_mut(v.w).copy_from_slice(&o.wrench);
    view.reals_mut(v.ff).copy_from_slice(&o.modal_force);
    view.set_real(v.gap, o.gap_m);
    view.reals_mut(v.offset_meas)
        .copy_from_slice(&o.offset_meas);
    view.reals_mut(v.qm).copy_from_slice(&o.q_metrology);
}

impl Slave for Plant {
    type Vars = Vars;
    type State = State;

    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "DLPMPlant",
            model_identifier: "DLPMPlant",
            description: "Double layer planar motor plant: 160 coils (40 amplifiers), 281-magnet flexible plate, 9+25 interferometers. \
                           Outputs at the end of each step; inputs held over it (zero-order hold).",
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
        let sel0 = nominal_selection();
        Vars {
            i: t.real_array("i", 40, Decl::continuous_input("Current of amplifier {k}, held over the step").unit("A").range(-lim, lim), |_| 0.0),
            // start: the switching of §3.2 at the default initial pose (stator centre)
            sel: t.integer_array("sel", 40, Decl::input("Quadrant (1..4) whose copy of coil {k} amplifier {k} drives (the controller's switching output); 0 = amplifier disconnected").range(0.0, 4.0), |k| sel0[k]),
            y: t.real_array("y", 9, Decl::output("Interferometer {k} (1-3 along x, 4-6 along y, 7-9 along z), with white noise drawn once per 0.1 ms sample (sample floor(t / 0.1 ms)): the reading at a time is the same whatever steps, retries or restores led there").unit("m"), |_| 0.0),
            zaux: t.real_array("zaux", 25, Decl::output("Auxiliary z interferometer {k} of the 5x5 grid over the top mirror, with the noise of y (per 0.1 ms sample)").unit("m"), |_| 0.0),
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
            noise_lifm: t.real("noise_lifm", Decl::parameter("Interferometer white noise (y, zaux), RMS per 0.1 ms sample").unit("m").range(0.0, 1e-6), 0.3e-9),
            zeta: t.real("zeta", Decl::parameter("Modal damping ratio of the flexible modes").unit("1").range(0.0, 1.0), dlpm::mechanics::plate::DEFAULT_DAMPING_RATIO),
            realism: t.boolean("realism", Decl::parameter("Differences between plant and controller model on (docs/design.md §3.7: magnet scatter, metrology offset, plate modulus and corner mass, amplifier bandwidth, multiplexer dead time); false = the nominal model, exactly the controller's"), false),
            config: t.string("config", Decl::parameter("JSON/TOML file overriding any default (empty: defaults)"), ""),
            // last, so that the value references of the variables before it stay what they were
            realism_scale: t.real("realism_scale", Decl::parameter("Factor on every magnitude of the realism (docs/design.md §3.7: magnet scatter sigmas, metrology offset, modulus error, corner mass, amplifier lag time constant, multiplexer dead time, metrology frame sway), applied after the config file; 0 = the nominal plant, 1 = as configured").unit("1").range(0.0, 100.0), 1.0),
            offset_meas: t.real_array_with("offset_meas", 6, |k| Decl::output(&format!("Eddy-current reading of the metrology frame's pose in the stator frame (the metrology offset; the controller's offset_meas), with noise (drawn per 0.1 ms sample) and quantised (config key offset_sensor): {}", POSE_NAMES[k])).unit(POSE_UNITS[k]), |_| 0.0),
            qm: t.real_array_with("qm", 6, |k| Decl::output(&format!("True pose of the plate's centre of mass in the metrology frame (q through the metrology offset: the frame of y, of the controller's estimate and of its reference): {}", POSE_NAMES[k])).unit(POSE_UNITS[k]), |_| 0.0),
        }
    }

    fn initialize(v: &Vars, view: &mut View, ctx: &mut Context) -> Result<Self, ModelError> {
        let config = config_from(v, view, ctx).map_err(ModelError::error)?;
        let log = |m: &str| ctx.log("logProgress", m);
        let plant =
            dlpm::plant::Plant::new(config, ctx.resource_dir(), &log).map_err(ModelError::error)?;
        check_initial_pose_in_tables(&plant).map_err(ModelError::error)?;
        write_outputs(v, view, plant.outputs());
        Ok(Plant { plant })
    }

    fn do_step(
        &mut self,
        v: &Vars,
        view: &mut View,
        _t: f64,
        h: f64,
        _ctx: &mut Context,
    ) -> Result<(), ModelError> {
        // The layer has checked t against the FMU's time (abi::do_step).
        let sel: [i32; N_AMPLIFIERS] = std::array::from_fn(|k| view.integers(v.sel)[k]);
        let mut currents = [0.0; N_AMPLIFIERS];
        currents.copy_from_slice(view.reals(v.i));
        self.plant
            .step(
                &PlantInputs {
                    currents_a: &currents,
                    sel: &sel,
                },
                h,
            )
            .map_err(ModelError::error)?;
        write_outputs(v, view, self.plant.outputs());
        Ok(())
    }

    fn state(&self) -> State {
        State {
            plant: self.plant.state().clone(),
        }
    }

    fn restore(&mut self, s: &State) {
        // Only states of this instance's configuration reach here (the layer checks the GUID);
        // a dimension mismatch cannot happen, and is ignored rather than half-applied.
        let _ = self.plant.restore(&s.plant);
    }
}

fmi2::export_fmu!(Plant);
// The FMI 3.0 ABI of the same model, in the same library (fmi3* symbols beside the fmi2* ones).
fmi3::export_fmu!(Plant);

/// The model description written into `DLPMPlant.fmu` and committed as
/// `modelDescription/DLPMPlant.xml`.
pub fn model_description() -> String {
    fmi2::description::model_description_xml::<Plant>()
}

/// The FMI 3.0 model description written into the FMI 3.0 `DLPMPlant.fmu` and committed as `modelDescription/fmi3/DLPMPlant.xml`.
pub fn model_description_fmi3() -> String {
    fmi3::description::model_description_xml::<Plant>()
}
