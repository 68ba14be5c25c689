//! The plant (docs/design.md §3): the levitated, flexible magnet plate driven by the 40
//! active coils, seen through the interferometers.
//!
//! State: rigid pose q_r and rate (4), the n_f modal coordinates q_f and rates of (3), the
//! amplifier output currents and the multiplexers' last selection, the time. Per communication
//! step [t, t + h] with the master's currents i and selection `sel` held (zero-order hold):
//! 1. the amplifiers and their multiplexers (`em::amplifiers`, §3.7: first-order current loop of
//!    bandwidth f_a, off = ideal; a switched amplifier drives no coil for the dead time and its
//!    new coil starts from zero) give the currents the coils carry; the mechanics see their
//!    step average, which makes the impulse ∫W dt of the step exact (the position error is
//!    O(h²·Δi), below a nanometre per 0.3 A at h = 1e-4 s and 5 kHz);
//! 2. Γ(q_r) of the selected coils from the coupling tables (`actuation`), held over the step
//!    and evaluated at its midpoint pose q_r + q̇_r h/2: W = M^r i (2) in stator axes about the
//!    centre of mass, F_f = Φ_f^T M^M i (9). The force the coils exert over the step is Γ along
//!    the path; the midpoint makes the plant's error of its step average second order in h
//!    (held at the initial pose it was first order: 7.7 mN of F_x during the 0.05 m/s move);
//! 3. exact ZOH propagation of the rigid body (with gravity) and of every mode
//!    (`propagation`), for any h;
//! 4. contact and range checks (§3.6): the plate's lowest point at z ≤ 0, or the centre of mass
//!    outside the stroke's x–y range, is an error stating the time and the pose; the state is
//!    then left at the last valid step;
//! 5. readings y (9) and zaux (25) at t + h in the metrology frame (with the §3.7 stator-to-
//!    metrology offset, swaying with the frame when `frame_suspension` moves it), with seeded
//!    white noise; the eddy-current reading of that offset (`offset_meas`,
//!    `metrology::offset_sensor`), from a noise stream of its own.
//!
//! Realism (§3.7, [`Realism`]): all zero is the nominal model exactly, i.e. the controller's
//! model. What it changes: the plate's modulus and an unmodelled corner mass (a different
//! `PlateModel`: true frequencies and shapes), the metrology offset and the frame's sway, the
//! amplifiers' bandwidth, dead time and current noise, and the magnets' remanence and placement
//! scatter (drawn from `seed`).

use crate::em::actuation::{load_tables, Actuation};
use crate::em::amplifiers::{Amplifiers, MultiplexerState};
use crate::em::coupling::{CouplingTables, MagnetErrors, TableSpec, N_WRENCH};
use crate::em::force::{DirectModel, Quadrature};
use crate::geometry::Geometry;
use crate::mechanics::plate::{PlateModel, PlateSpec};
use crate::mechanics::propagation::{PlateState, Propagator};
use crate::metrology::estimation::MetrologyOffset;
use crate::metrology::offset_sensor::OffsetSensor;
use crate::metrology::sensors::{Readings, SensorLayout, Sensors};
use crate::metrology::suspension::FrameSuspension;
use crate::rng::CounterNormal;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Number of amplifiers (inputs `i`, `sel`).
pub const N_AMPLIFIERS: usize = 40;

/// The largest placement scatter (1σ, m) that [`Realism::scaled`] reaches: the draws are
/// truncated at 3σ, and a shift must stay within half the default tables' z spacing (0.4 mm)
/// for the first-order shift of the tables to hold (docs/coupling.md). 66.7 µm: 1.33 × the
/// typical 50 µm.
pub const PLACEMENT_SCATTER_MAX_M: f64 = 0.5 * 0.0004 / 3.0;

/// The differences between the true plant and the controller's nominal model (§3.7). Every
/// field at its "off" value (0, factor 1) gives the nominal model exactly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Realism {
    /// Per-magnet remanence scatter, relative 1σ (seeded). Typical 0.01.
    pub remanence_scatter: f64,
    /// Per-magnet placement scatter in x, y and z, m 1σ (seeded). Typical 50 µm.
    pub placement_scatter_m: f64,
    /// Pose of the metrology frame in the stator frame, not known to the controller. Typical
    /// 100 µm in x and y, 20 µm in z, 50 µrad about z.
    pub metrology_offset: MetrologyOffset,
    /// Factor on every Young's modulus of the plate. Typical 0.97 (3 % off).
    pub modulus_factor: f64,
    /// Factor on the magnet array's in-plane shear stiffness (`PlateSpec::magnet_shear_factor`,
    /// in (0, 1]): the glue joints between the blocks, softer in shear than the model's smeared
    /// layer; lowers the twist mode most and changes its shape. Typical 1 (off).
    pub magnet_shear_factor: f64,
    /// The magnet layer's stiffness distribution over the planform
    /// (`PlateSpec::magnet_bond_gradient`), [g_x, g_y]; typical [0, 0] (uniform).
    pub magnet_bond_gradient: [f64; 2],
    /// Unmodelled point mass (glue, mirror mount), kg, at `corner_mass_position_g_m`. Typical 0.02.
    pub corner_mass_kg: f64,
    /// Its position in the plate model's frame G (planform centre, bottom of the magnets), m;
    /// `None`: the plate spec's default (near the −x −y corner, on top).
    pub corner_mass_position_g_m: Option<[f64; 3]>,
    /// Bandwidth of the amplifiers' current loop (first order), Hz; 0 = ideal amplifiers.
    pub amplifier_bandwidth_hz: f64,
    /// How long an amplifier drives no coil when the controller's selection switches it to
    /// another (break before make, `em::amplifiers`), s; 0 = an instantaneous switch. Typical
    /// 0.5 ms.
    pub multiplexer_dead_time_s: f64,
    /// White noise on each amplifier's current, A RMS per 0.1 ms sample (`em::amplifiers`);
    /// 0 = none.
    pub amplifier_current_noise_a: f64,
    /// The metrology frame's sway on its air mounts about `metrology_offset`
    /// (`metrology::suspension`); still in the typical realism (`FrameSuspension::typical()`:
    /// 1 µm and 2 µrad at 1.5–2.5 Hz, is reachable by the config file).
    pub frame_suspension: FrameSuspension,
}

impl Realism {
    /// The plate errors of this realism on `spec`: the modulus factor, the magnet layer's shear
    /// factor and bond gradient, and the corner mass (§3.7). What the plant's plate is, and what
    /// `dlpm modes --realism` shows.
    pub fn apply_to_plate(&self, spec: &mut PlateSpec) {
        spec.modulus_factor = self.modulus_factor;
        spec.magnet_shear_factor = self.magnet_shear_factor;
        spec.magnet_bond_gradient = self.magnet_bond_gradient;
        spec.corner_mass_kg = self.corner_mass_kg;
        if let Some(p) = self.corner_mass_position_g_m {
            spec.corner_mass_position_g_m = p;
        }
    }

    /// Nominal plant: identical to the controller's model.
    pub fn off() -> Self {
        Realism {
            remanence_scatter: 0.0,
            placement_scatter_m: 0.0,
            metrology_offset: MetrologyOffset::default(),
            modulus_factor: 1.0,
            magnet_shear_factor: 1.0,
            magnet_bond_gradient: [0.0, 0.0],
            corner_mass_kg: 0.0,
            corner_mass_position_g_m: None,
            amplifier_bandwidth_hz: 0.0,
            multiplexer_dead_time_s: 0.0,
            amplifier_current_noise_a: 0.0,
            frame_suspension: FrameSuspension::still(),
        }
    }

    /// The physically typical magnitudes of docs/design.md §3.7 (the experiments' default).
    pub fn typical() -> Self {
        Realism {
            remanence_scatter: 0.01,
            placement_scatter_m: 50e-6,
            metrology_offset: MetrologyOffset {
                translation_m: [100e-6, 100e-6, 20e-6],
                rotation_z_rad: 50e-6,
            },
            modulus_factor: 0.97,
            magnet_shear_factor: 1.0,
            magnet_bond_gradient: [0.0, 0.0],
            corner_mass_kg: 0.020,
            corner_mass_position_g_m: None,
            amplifier_bandwidth_hz: 5000.0,
            multiplexer_dead_time_s: 0.5e-3,
            amplifier_current_noise_a: 0.0,
            // measured, not typical: it moves the offset below the band of e_ℓ2 and, through
            // the controller's 10 s filter of the offset reading, its tracking (§3.7)
            frame_suspension: FrameSuspension::still(),
        }
    }

    /// This realism with every magnitude multiplied by `k` (dimensionless, finite, ≥ 0): the
    /// model-error scale of a robustness sweep (docs/design.md §3.7). k = 1 is `self`, k = 0
    /// the nominal plant, and in between and beyond:
    /// - remanence scatter σ_B × k and placement scatter σ_p × k (1σ of the seeded draws; the
    ///   seed's normal deviates stay the same, so a seed's magnets scale as a whole), σ_p at
    ///   most [`PLACEMENT_SCATTER_MAX_M`] (or σ_p itself when larger): beyond it the
    ///   3σ-truncated shifts leave the first-order range of the coupling tables;
    /// - metrology offset d × k and γ × k;
    /// - plate modulus: the error (1 − factor) × k, i.e. factor 1 − k·(1 − factor) (an error
    ///   that reaches a factor ≤ 0 is refused by the plant's validation);
    /// - corner mass × k (same position);
    /// - amplifiers: the current loop's time constant 1/(2π f_a) × k, i.e. bandwidth f_a / k
    ///   (ideal amplifiers, f_a = 0, stay ideal; k = 0 makes them ideal); the multiplexers'
    ///   dead time × k;
    /// - the metrology frame's sway: its amplitudes × k (same frequencies).
    pub fn scaled(&self, k: f64) -> Result<Self, String> {
        if !(k.is_finite() && k >= 0.0) {
            return Err(format!(
                "realism_scale: expected a finite value >= 0, got {k}"
            ));
        }
        let o = &self.metrology_offset;
        let cap = PLACEMENT_SCATTER_MAX_M.max(self.placement_scatter_m);
        Ok(Realism {
            remanence_scatter: self.remanence_scatter * k,
            placement_scatter_m: (self.placement_scatter_m * k).min(cap),
            metrology_offset: MetrologyOffset {
                translation_m: o.translation_m.map(|d| d * k),
                rotation_z_rad: o.rotation_z_rad * k,
            },
            modulus_factor: 1.0 - (1.0 - self.modulus_factor) * k,
            magnet_shear_factor: 1.0 - (1.0 - self.magnet_shear_factor) * k,
            magnet_bond_gradient: self.magnet_bond_gradient.map(|g| g * k),
            corner_mass_kg: self.corner_mass_kg * k,
            corner_mass_position_g_m: self.corner_mass_position_g_m,
            amplifier_bandwidth_hz: if k == 0.0 {
                0.0
            } else {
                self.amplifier_bandwidth_hz / k
            },
            multiplexer_dead_time_s: self.multiplexer_dead_time_s * k,
            amplifier_current_noise_a: self.amplifier_current_noise_a,
            frame_suspension: self.frame_suspension.scaled(k),
        })
    }

    /// Whether the magnets differ from the nominal ones (the tables then differ).
    pub fn magnets_scattered(&self) -> bool {
        self.remanence_scatter > 0.0 || self.placement_scatter_m > 0.0
    }

    fn validate(&self) -> Result<(), String> {
        let nonneg = |k: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "realism.{k}: expected a finite value >= 0, got {v}"
                ))
            }
        };
        nonneg("remanence_scatter", self.remanence_scatter)?;
        nonneg("placement_scatter_m", self.placement_scatter_m)?;
        nonneg("corner_mass_kg", self.corner_mass_kg)?;
        nonneg("amplifier_bandwidth_hz", self.amplifier_bandwidth_hz)?;
        nonneg("multiplexer_dead_time_s", self.multiplexer_dead_time_s)?;
        nonneg("amplifier_current_noise_a", self.amplifier_current_noise_a)?;
        self.frame_suspension.validate()?;
        if !(self.magnet_shear_factor > 0.0 && self.magnet_shear_factor <= 1.0) {
            return Err(format!(
                "realism.magnet_shear_factor: expected a value in (0, 1], got {}",
                self.magnet_shear_factor
            ));
        }
        if !(self.modulus_factor.is_finite() && self.modulus_factor > 0.0) {
            return Err(format!(
                "realism.modulus_factor: expected a finite value > 0, got {}",
                self.modulus_factor
            ));
        }
        let o = &self.metrology_offset;
        if o.translation_m
            .iter()
            .chain([&o.rotation_z_rad])
            .any(|v| !v.is_finite())
        {
            return Err(format!(
                "realism.metrology_offset: expected finite values, got {o:?}"
            ));
        }
        if self.remanence_scatter > 0.2 || self.placement_scatter_m > 0.05e-3 * 4.0 {
            return Err(format!(
                "realism: scatter beyond the first-order range of the tables (remanence ≤ 0.2, \
                 placement ≤ 0.2 mm 1σ), got {} and {} m",
                self.remanence_scatter, self.placement_scatter_m
            ));
        }
        Ok(())
    }
}

impl Default for Realism {
    fn default() -> Self {
        Realism::typical()
    }
}

/// Everything the plant depends on (serde: a JSON/TOML `config` file may give any subset of
/// keys; unknown keys are rejected).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Initial pose q_r(0) = [x y z χ ψ ζ] of the centre of mass in the stator frame, m and rad;
    /// the plate starts at rest and undeformed. Default: nominal levitation (1 mm air gap) at
    /// the stator centre.
    pub initial_pose: [f64; 6],
    /// Seed of the measurement noise and of the magnet scatter.
    pub seed: u64,
    /// Modal damping ratio ζ_k of every flexible mode, (3).
    pub damping_ratio: f64,
    pub realism: Realism,
    /// Beams, mirrors' use and noise (`noise_rms_m`, default 0.3 nm).
    pub sensors: SensorLayout,
    /// Noise and resolution of the metrology-offset reading `offset_meas`.
    pub offset_sensor: OffsetSensor,
    /// Grid of the coupling tables.
    pub tables: TableSpec,
    /// Threads used when tables must be built.
    pub build_threads: usize,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            initial_pose: Geometry::reference().nominal_pose(0.0, 0.0).to_array(),
            seed: 1,
            damping_ratio: crate::mechanics::plate::DEFAULT_DAMPING_RATIO,
            realism: Realism::typical(),
            sensors: SensorLayout::default(),
            offset_sensor: OffsetSensor::default(),
            tables: TableSpec::default(),
            build_threads: 2,
        }
    }
}

/// The true magnets' errors (§3.7) drawn from `seed` (a stream of its own, independent of
/// the measurement noise): remanence factors 1 + σ_B·n and centre shifts σ_p·n in x, y, z,
/// each truncated at 3σ (a part outside its tolerance band is rejected at inspection; this also
/// keeps every shift inside the first-order range of the tables). None when the realism has
/// no magnet scatter.
pub fn magnet_errors(n_magnets: usize, seed: u64, realism: &Realism) -> Option<MagnetErrors> {
    realism.magnets_scattered().then(|| {
        let s = realism.placement_scatter_m;
        let mut e = MagnetErrors::random(
            n_magnets,
            realism.remanence_scatter,
            [s, s, s],
            seed ^ 0x6d61_676e_6574_7321,
        );
        let r = realism.remanence_scatter;
        for v in &mut e.remanence_scale {
            *v = v.clamp(1.0 - 3.0 * r, 1.0 + 3.0 * r);
        }
        for d in &mut e.shift_m {
            d.iter_mut().for_each(|x| *x = x.clamp(-3.0 * s, 3.0 * s));
        }
        e
    })
}

/// The evolving part of the plant (FMU state).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    pub plate: PlateState,
    /// Currents the coils carry (amplifier outputs), A.
    pub coil_currents_a: Vec<f64>,
    /// The multiplexers' last selection and pending switches (serialised FMU states format 3).
    pub multiplexer: MultiplexerState,
    /// Time of `plate`, s from the start of the simulation. The noise of every reading is a
    /// function of the sensor sample this time falls in (`rng::CounterNormal`), so the state
    /// needs no generator: restoring it restores the readings.
    pub time_s: f64,
    /// Whether the coupling was held at the tables' lowest gap (warned once).
    pub warned_low_gap: bool,
}

/// The master's inputs of one step.
pub struct PlantInputs<'a> {
    /// i[1..40], A (amplifier set-points).
    pub currents_a: &'a [f64],
    /// sel[1..40], quadrant 1..4 per amplifier.
    pub sel: &'a [i32],
}

/// The outputs after a step (docs/design.md §5 names in the comments).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlantOutputs {
    /// y[1..9] and zaux[1..25], m.
    pub readings: Readings,
    /// q[1..6], true pose in the stator frame.
    pub q_r: [f64; 6],
    /// qf[1..n_f].
    pub q_f: Vec<f64>,
    /// W[1..6], the wrench the coils exerted during the step (N, N·m, stator axes, about the
    /// centre of mass).
    pub wrench: [f64; 6],
    /// Ff[1..n_f], the modal forces of the step.
    pub modal_force: Vec<f64>,
    /// gap: lowest point of the plate above the coils' top (z = 0), m.
    pub gap_m: f64,
    /// qm[1..6]: the true pose in the metrology frame (q through the metrology offset), the
    /// frame of the readings, of q̂ and of the controller's reference r.
    pub q_metrology: [f64; 6],
    /// offset_meas[1..6]: the eddy-current reading of the metrology frame's pose in the
    /// stator frame, [d_x d_y d_z χ ψ γ], m and rad (`metrology::offset_sensor`).
    pub offset_meas: [f64; 6],
}

/// Stream of the offset reading's noise under the seed (ASCII "offset!!"): its own, so that
/// the interferometers' noise is the same with and without it.
const OFFSET_NOISE_STREAM: u64 = 0x6f66_6673_6574_2121;

/// Stream of the amplifiers' current noise under the seed (ASCII "current!").
const CURRENT_NOISE_STREAM: u64 = 0x6375_7272_656e_7421;

/// The plant: models (fixed after construction) and state.
pub struct Plant {
    pub config: PlantConfig,
    geometry: Geometry,
    plate: PlateModel,
    tables: Arc<CouplingTables>,
    actuation: Actuation,
    propagator: Propagator,
    sensors: Sensors,
    offset_noise: CounterNormal,
    state: PlantState,
    /// Scratch (no allocation per step); `next` is the state being computed.
    gamma: Vec<f64>,
    next: PlateState,
    mux_next: MultiplexerState,
    acc: Vec<f64>,
    /// The last outputs.
    out: PlantOutputs,
}

impl Plant {
    /// Builds the plant: the true plate model, the tables of the true magnets (from
    /// `shipped` when there, else the cache directory; building logs through `log`), the
    /// sensors. Validates every key.
    pub fn new(
        config: PlantConfig,
        shipped_tables: Option<&Path>,
        log: &dyn Fn(&str),
    ) -> Result<Self, String> {
        config.realism.validate()?;
        if !(config.damping_ratio.is_finite() && (0.0..1.0).contains(&config.damping_ratio)) {
            return Err(format!(
                "damping_ratio: expected a value in [0, 1), got {}",
                config.damping_ratio
            ));
        }
        if config.build_threads == 0 {
            return Err("build_threads: expected >= 1, got 0".into());
        }
        let geometry = Geometry::reference();
        let realism = &config.realism;
        let mut spec = PlateSpec::from_geometry(&geometry)?;
        spec.damping_ratio = config.damping_ratio;
        realism.apply_to_plate(&mut spec);
        // shared: a master instantiating plant after plant solves each plate once
        let plate = PlateModel::shared(&spec, shipped_tables, log)?;
        let model = DirectModel::new(&geometry, Quadrature::default())?;
        let errors = magnet_errors(geometry.plate.magnets.len(), config.seed, realism);
        let tables = load_tables(
            shipped_tables,
            &model,
            &plate,
            &config.tables,
            errors.as_ref(),
            config.build_threads,
            log,
        )?;
        Self::from_parts(config, geometry, plate, tables)
    }

    /// From already built models (tests, benches; `tables` must be those of `plate`).
    pub fn from_parts(
        config: PlantConfig,
        geometry: Geometry,
        plate: PlateModel,
        tables: Arc<CouplingTables>,
    ) -> Result<Self, String> {
        if tables.n_flexible != plate.n_flexible() {
            return Err(format!(
                "plant: tables have {} modes, the plate model {}",
                tables.n_flexible,
                plate.n_flexible()
            ));
        }
        let actuation = Actuation::new(&geometry.coils, &tables)?;
        if actuation.n_amplifiers() != N_AMPLIFIERS {
            return Err(format!(
                "plant: expected {N_AMPLIFIERS} amplifiers, the coil array has {}",
                actuation.n_amplifiers()
            ));
        }
        let propagator = Propagator::new(plate.rigid.clone(), &plate.omega_rad_s, &plate.zeta)?;
        let sensors = Sensors::new(&plate, config.sensors.clone(), config.seed)?;
        config.offset_sensor.validate()?;
        let q0 = config.initial_pose;
        if q0.iter().any(|v| !v.is_finite()) {
            return Err(format!("initial_pose: expected finite values, got {q0:?}"));
        }
        let nf = plate.n_flexible();
        let state = PlantState {
            plate: PlateState::at_rest(q0, nf),
            coil_currents_a: vec![0.0; N_AMPLIFIERS],
            multiplexer: MultiplexerState::default(),
            time_s: 0.0,
            warned_low_gap: false,
        };
        let n_out = actuation.n_out();
        let offset_noise = CounterNormal::new(config.seed, OFFSET_NOISE_STREAM);
        let mut plant = Plant {
            config,
            geometry,
            plate,
            tables,
            actuation,
            propagator,
            sensors,
            offset_noise,
            state,
            gamma: vec![0.0; n_out * N_AMPLIFIERS],
            next: PlateState::at_rest(q0, nf),
            mux_next: MultiplexerState::default(),
            acc: vec![0.0; n_out],
            out: PlantOutputs {
                q_f: vec![0.0; nf],
                modal_force: vec![0.0; nf],
                ..PlantOutputs::default()
            },
        };
        let gap = plant.check_limits(&q0, &vec![0.0; nf], 0.0)?;
        let s0 = plant.state.plate.clone();
        plant.observe_state(&s0, gap, 0.0)?;
        Ok(plant)
    }

    pub fn plate(&self) -> &PlateModel {
        &self.plate
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    pub fn tables(&self) -> &Arc<CouplingTables> {
        &self.tables
    }

    pub fn actuation(&self) -> &Actuation {
        &self.actuation
    }

    pub fn outputs(&self) -> &PlantOutputs {
        &self.out
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Restores a state taken with [`Plant::state`] (same configuration).
    pub fn restore(&mut self, s: &PlantState) -> Result<(), String> {
        let nf = self.plate.n_flexible();
        if s.plate.q_f.len() != nf || s.coil_currents_a.len() != N_AMPLIFIERS {
            return Err("plant state: dimensions differ from this configuration".into());
        }
        // The outputs of the restored instant are restored by the master's view (the FMU
        // layer keeps them with the state); the noise to come follows from the time.
        self.state = s.clone();
        Ok(())
    }

    /// Advances by h (s) from the state's time with the inputs held. On error the state and
    /// outputs stay those of the last valid instant and the message says what happened, when
    /// and where.
    pub fn step(&mut self, inputs: &PlantInputs, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("plant step: expected a step size > 0, got {h}"));
        }
        if inputs.currents_a.len() != N_AMPLIFIERS {
            return Err(format!(
                "i: expected {N_AMPLIFIERS} currents, got {}",
                inputs.currents_a.len()
            ));
        }
        if let Some(k) = inputs.currents_a.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "i[{}]: expected a finite current, got {}",
                k + 1,
                inputs.currents_a[k]
            ));
        }
        self.actuation.check_selection(inputs.sel)?;
        let t0 = self.state.time_s;
        let q0 = self.state.plate.q_r;
        let (qd0, half) = (self.state.plate.qd_r, 0.5 * h);
        let q_mid: [f64; 6] = std::array::from_fn(|k| q0[k] + qd0[k] * half);

        // 1. amplifiers and multiplexers: exact response to the held set-points; the
        // mechanics get the step average. Into a copy, committed with the rest.
        let r = &self.config.realism;
        let amplifiers = Amplifiers {
            bandwidth_hz: r.amplifier_bandwidth_hz,
            dead_time_s: r.multiplexer_dead_time_s,
            current_noise_a: r.amplifier_current_noise_a,
            noise: CounterNormal::new(self.config.seed, CURRENT_NOISE_STREAM),
            sample: self.sensors.sample_at(t0),
        };
        let mut mux = std::mem::take(&mut self.mux_next);
        mux.clone_from(&self.state.multiplexer);
        let mut i_end = [0.0; N_AMPLIFIERS];
        i_end.copy_from_slice(&self.state.coil_currents_a);
        let mut i_avg = [0.0; N_AMPLIFIERS];
        amplifiers.step(
            &mut mux,
            &mut i_end,
            inputs.currents_a,
            inputs.sel,
            (t0, h),
            &mut i_avg,
        );

        // 2. Γ at the step's midpoint pose, held over the step; below the tables' lowest gap
        // (within 0.15 mm of contact) the coupling is held at the tables' edge.
        let clamped = self
            .actuation
            .gamma_near_contact(&self.tables, &q_mid, inputs.sel, &mut self.gamma)
            .map_err(|e| {
                format!(
                    "t = {t0} s, midpoint pose {q_mid:?}: a selected coil is outside the coupling tables \
                     (sel must pick, per amplifier, the copy nearest the plate, §3.2; or the \
                     plate left the stroke): {e}"
                )
            })?;
        self.actuation
            .apply_into(&self.gamma, &i_avg, &mut self.acc);
        let mut wrench = [0.0; 6];
        wrench.copy_from_slice(&self.acc[..N_WRENCH]);

        // 3.–5. into the scratch state; committed only if all succeed
        let mut next = std::mem::take(&mut self.next);
        next.clone_from(&self.state.plate);
        let advanced = self.advance(&mut next, &wrench, h, t0);
        if advanced.is_ok() {
            std::mem::swap(&mut self.state.plate, &mut next);
        }
        self.next = next;
        advanced?;
        self.state.coil_currents_a.copy_from_slice(&i_end);
        self.mux_next = std::mem::replace(&mut self.state.multiplexer, mux);
        self.state.time_s = t0 + h;
        self.state.warned_low_gap |= clamped;
        self.out.wrench = wrench;
        self.out.modal_force.copy_from_slice(&self.acc[N_WRENCH..]);
        Ok(())
    }

    /// Steps 3–5 of [`Plant::step`] on `next` (a copy of the state): exact ZOH propagation,
    /// limits at the end of the step, readings at t + h (so that a beam off its mirror leaves
    /// the state as it was).
    fn advance(
        &mut self,
        next: &mut PlateState,
        wrench: &[f64; 6],
        h: f64,
        t0: f64,
    ) -> Result<(), String> {
        self.propagator
            .step(next, wrench, &self.acc[N_WRENCH..], h)?;
        let gap = self.check_limits(&next.q_r, &next.q_f, t0 + h)?;
        self.observe_state(next, gap, t0 + h)
    }

    /// Contact (§3.6) and the stroke's x–y range.
    /// Returns the gap (lowest point's z, m).
    fn check_limits(&self, q_r: &[f64; 6], q_f: &[f64], t: f64) -> Result<f64, String> {
        let (z_low, p) = self.plate.lowest_point_z_m(q_r, q_f);
        if z_low <= 0.0 || z_low.is_nan() {
            let when = self.contact_time(t, z_low);
            return Err(format!(
                "contact: the plate touches the stator (lowest point z = {z_low:.3e} m at plate \
                 point {p:?}) at t = {when:.6} s (end of step t = {t} s), pose {q_r:?}"
            ));
        }
        let half = self.geometry.stroke.xy_half_range_m;
        if q_r[0].abs() > half || q_r[1].abs() > half {
            return Err(format!(
                "stroke: the plate's centre of mass left |x|, |y| <= {half} m at t = {t} s, \
                 pose {q_r:?}"
            ));
        }
        Ok(z_low)
    }

    /// Time within the last step at which the lowest point crossed z = 0, from the rigid
    /// vertical motion over the step (linear interpolation of the gap when it is not
    /// available): what the contact message reports.
    fn contact_time(&self, t_end: f64, z_end: f64) -> f64 {
        let t0 = self.state.time_s;
        let h = t_end - t0;
        if h <= 0.0 {
            return t_end;
        }
        let (z0, _) = self
            .plate
            .lowest_point_z_m(&self.state.plate.q_r, &self.state.plate.q_f);
        // the lowest point moves with ż and a nearly constant acceleration over a step:
        // z(τ) = z0 + v τ + a τ²/2 with v from the state and a from the end value
        let v = self.state.plate.qd_r[2];
        let a = 2.0 * (z_end - z0 - v * h) / (h * h);
        let roots = if a.abs() < 1e-12 {
            (v != 0.0).then(|| -z0 / v)
        } else {
            let disc = v * v - 2.0 * a * z0;
            (disc >= 0.0).then(|| {
                let s = disc.sqrt();
                let (r1, r2) = ((-v - s) / a, (-v + s) / a);
                let (lo, hi) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
                if lo >= 0.0 {
                    lo
                } else {
                    hi
                }
            })
        };
        match roots {
            Some(tau) if (0.0..=h).contains(&tau) => t0 + tau,
            _ => t0 + h * z0 / (z0 - z_end).max(f64::MIN_POSITIVE),
        }
    }

    /// Outputs of plate state `s` at time `t` (readings with the noise of t's sensor sample,
    /// pose, gap). The readings are written only when every beam hits its mirror.
    fn observe_state(&mut self, s: &PlateState, gap_m: f64, t: f64) -> Result<(), String> {
        let r = &self.config.realism;
        let offset = r
            .frame_suspension
            .offset_at(&r.metrology_offset, self.config.seed, t);
        let q_m = offset.to_metrology(&s.q_r);
        self.sensors
            .read(&self.plate, &q_m, &s.q_f, t, &mut self.out.readings)
            .map_err(|e| format!("t = {t} s: {e}"))?;
        self.out.q_r = s.q_r;
        self.out.q_metrology = q_m;
        self.out.q_f.copy_from_slice(&s.q_f);
        self.out.gap_m = gap_m;
        self.out.offset_meas =
            self.config
                .offset_sensor
                .read(&offset, &self.offset_noise, self.sensors.sample_at(t));
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::em::force::minimum_norm_currents;
    use nalgebra::DMatrix;

    /// The nominal plant (realism off, no noise), its tables loaded or built once per test
    /// binary into the cache directory (`DLPM_CACHE_DIR`; the first build takes ~90 s).
    pub(crate) fn nominal_tables() -> Arc<CouplingTables> {
        static T: std::sync::OnceLock<Arc<CouplingTables>> = std::sync::OnceLock::new();
        T.get_or_init(|| {
            let g = Geometry::reference();
            let model = DirectModel::new(&g, Quadrature::default()).unwrap();
            let plate = PlateModel::new(&PlateSpec::from_geometry(&g).unwrap()).unwrap();
            load_tables(None, &model, &plate, &TableSpec::default(), None, 2, &|s| {
                eprintln!("{s}")
            })
            .unwrap()
        })
        .clone()
    }

    fn nominal_plant(noise: f64) -> Plant {
        let mut config = PlantConfig {
            realism: Realism::off(),
            ..PlantConfig::default()
        };
        config.sensors.noise_rms_m = noise;
        let g = Geometry::reference();
        let mut spec = PlateSpec::from_geometry(&g).unwrap();
        spec.damping_ratio = config.damping_ratio;
        let plate = PlateModel::new(&spec).unwrap();
        Plant::from_parts(config, g, plate, nominal_tables()).unwrap()
    }

    fn sel_of(p: &Plant) -> Vec<i32> {
        let pose = crate::geometry::Pose::from_array(p.state().plate.q_r);
        p.geometry()
            .coils
            .selection(&pose)
            .iter()
            .map(|s| *s as i32)
            .collect()
    }

    /// Minimum-norm currents (6) for the weight through the plant's own Γ at its pose.
    fn levitation_currents(p: &mut Plant, sel: &[i32]) -> Vec<f64> {
        let q = p.state().plate.q_r;
        let n = p.actuation().n_out();
        let mut gamma = vec![0.0; n * N_AMPLIFIERS];
        p.actuation()
            .gamma(p.tables(), &q, sel, &mut gamma)
            .unwrap();
        let mr = DMatrix::from_fn(6, N_AMPLIFIERS, |r, k| gamma[k * n + r]);
        let w = [
            0.0,
            0.0,
            p.plate().rigid.mass_kg * crate::mechanics::rigid_body::GRAVITY_M_PER_S2,
            0.0,
            0.0,
            0.0,
        ];
        minimum_norm_currents(&mr, &w).unwrap()
    }

    /// Γ at the step's midpoint pose: along a move one step of h and two of h/2 end at
    /// velocities whose difference falls as h³ (a step's error of its force average is second
    /// order). Held at the step's initial pose it fell as h² (ratio 4.00 per halving, measured
    /// at 0.05 m/s). The speed is 0.5 m/s and the steps 0.4–3.2 ms so that the differences
    /// stand above the f32 lookup's rounding (~1e-6 of the force, a floor of ~1e-10 m/s at
    /// 0.1 ms); measured ratios 8.6, 6.5, 7.0.
    #[test]
    fn the_step_error_along_a_move_is_second_order_in_h() {
        let mut p = nominal_plant(0.0);
        let sel = sel_of(&p);
        let i = levitation_currents(&mut p, &sel);
        let mut s0 = p.state().clone();
        s0.plate.qd_r = [0.5, 0.2, 0.0, 0.0, 0.0, 1e-2];
        let end_rate = |p: &mut Plant, h: f64, n: usize| {
            p.restore(&s0).unwrap();
            for _ in 0..n {
                let inputs = PlantInputs {
                    currents_a: &i,
                    sel: &sel,
                };
                p.step(&inputs, h / n as f64).unwrap();
            }
            p.state().plate.qd_r
        };
        let diffs: Vec<f64> = [3.2e-3, 1.6e-3, 8e-4, 4e-4]
            .iter()
            .map(|&h| {
                let (a, b) = (end_rate(&mut p, h, 1), end_rate(&mut p, h, 2));
                a.iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let ratios: Vec<f64> = diffs.windows(2).map(|w| w[0] / w[1]).collect();
        println!("one step of h against two of h/2, max |Δq̇_r|: {diffs:?}; ratios {ratios:?}");
        for r in ratios {
            assert!(
                r > 5.5 && r < 11.0,
                "ratio {r} per halving of h: expected ≈ 8 (third order)"
            );
        }
    }

    #[test]
    fn with_the_minimum_norm_levitation_currents_the_plate_hovers() {
        let mut p = nominal_plant(0.0);
        let sel = sel_of(&p);
        let i = levitation_currents(&mut p, &sel);
        let z0 = p.state().plate.q_r[2];
        let n = 200; // 20 ms
        for _ in 0..n {
            p.step(
                &PlantInputs {
                    currents_a: &i,
                    sel: &sel,
                },
                1e-4,
            )
            .unwrap();
        }
        let t = n as f64 * 1e-4;
        let az = 2.0 * (p.state().plate.q_r[2] - z0) / (t * t);
        println!(
            "hover: z acceleration {az:.3e} m/s², W = {:?}",
            p.outputs().wrench
        );
        assert!(az.abs() < 1e-9, "z acceleration {az} m/s²");
    }

    /// The same with currents computed without the tables: the direct model's M^r (2) at the
    /// initial pose and (6). What remains is the tables' interpolation error: measured
    /// −1.27e-3 m/s² in z (1.3e-4 of the weight) and −4.7e-3 rad/s² about x, so the bound here
    /// is 2e-3 m/s², not the 1e-3 that the plant's own Γ meets exactly (test above).
    #[test]
    fn with_levitation_currents_from_the_direct_model_the_plate_hovers_within_2e_3_m_s2() {
        let mut p = nominal_plant(0.0);
        let sel = sel_of(&p);
        let g = p.geometry().clone();
        let model = DirectModel::new(&g, Quadrature::default()).unwrap();
        let q0 = p.state().plate.q_r;
        let am = model
            .active_matrices(&crate::geometry::Pose::from_array(q0), 2)
            .unwrap();
        let w = [
            0.0,
            0.0,
            p.plate().rigid.mass_kg * crate::mechanics::rigid_body::GRAVITY_M_PER_S2,
            0.0,
            0.0,
            0.0,
        ];
        let i = minimum_norm_currents(&am.mr, &w).unwrap();
        let n = 100;
        for _ in 0..n {
            p.step(
                &PlantInputs {
                    currents_a: &i,
                    sel: &sel,
                },
                1e-4,
            )
            .unwrap();
        }
        let t = n as f64 * 1e-4;
        let s = &p.state().plate;
        let acc: Vec<f64> = (0..6).map(|k| 2.0 * (s.q_r[k] - q0[k]) / (t * t)).collect();
        println!("hover with direct-model currents: accelerations after {t} s {acc:?}");
        assert!(acc[2].abs() < 2e-3, "z acceleration {} m/s²", acc[2]);
    }

    #[test]
    fn with_zero_currents_the_plate_falls_with_g_and_contact_is_reported_at_the_free_fall_time() {
        let mut p = nominal_plant(0.0);
        let sel = sel_of(&p);
        let gap0 = p.outputs().gap_m;
        let expected = (2.0 * gap0 / crate::mechanics::rigid_body::GRAVITY_M_PER_S2).sqrt();
        let zero = [0.0; N_AMPLIFIERS];
        let mut err = None;
        for _ in 0..1000 {
            if let Err(e) = p.step(
                &PlantInputs {
                    currents_a: &zero,
                    sel: &sel,
                },
                1e-4,
            ) {
                err = Some(e);
                break;
            }
        }
        let e = err.expect("contact reported");
        println!("{e}; expected {expected:.6} s");
        assert!(e.starts_with("contact"), "{e}");
        let at: f64 = e
            .split("at t = ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        assert!(
            (at - expected).abs() < 0.01 * expected,
            "{at} vs {expected}"
        );
        // the state is the last valid one: above the stator, finite
        assert!(p.outputs().gap_m > 0.0);
        assert!(p.state().time_s < at);
    }

    /// A switch of amplifier k's multiplexer: for the dead time the plate feels the currents
    /// with i_k = 0, then coil k carries its set-point again (ideal amplifiers); a state taken
    /// during the dead time replays it.
    #[test]
    fn a_switched_amplifier_drives_no_coil_for_the_dead_time() {
        let mut p = nominal_plant(0.0);
        p.config.realism.multiplexer_dead_time_s = 2.5e-4;
        let sel = sel_of(&p);
        let i = levitation_currents(&mut p, &sel);
        let k = (0..N_AMPLIFIERS)
            .max_by(|&a, &b| i[a].abs().total_cmp(&i[b].abs()))
            .unwrap();
        let inputs = PlantInputs {
            currents_a: &i,
            sel: &sel,
        };
        let start = p.state().clone();
        // the same plant without coil k, for comparison
        let mut i_off = i.clone();
        i_off[k] = 0.0;
        let mut without = Vec::new();
        for _ in 0..2 {
            p.step(
                &PlantInputs {
                    currents_a: &i_off,
                    sel: &sel,
                },
                1e-4,
            )
            .unwrap();
            without.push(p.outputs().wrench);
        }
        p.restore(&start).unwrap();
        p.step(&inputs, 1e-4).unwrap();
        let all_on = p.outputs().wrench;
        p.restore(&start).unwrap();
        // as if the last step had selected another copy for amplifier k
        let mut s = start.clone();
        s.multiplexer.sel = sel.clone();
        s.multiplexer.sel[k] = sel[k] % 4 + 1;
        p.restore(&s).unwrap();
        p.step(&inputs, 1e-4).unwrap();
        assert_eq!(p.outputs().wrench, without[0]);
        let mid = p.state().clone();
        p.step(&inputs, 1e-4).unwrap();
        let w2 = p.outputs().wrench;
        assert!(w2
            .iter()
            .zip(&without[1])
            .all(|(a, b)| (a - b).abs() < 1e-9));
        // half of the third step dead: F_z halfway between without and with coil k
        p.step(&inputs, 1e-4).unwrap();
        let half = p.outputs().wrench[2];
        let expect = 0.5 * (without[0][2] + all_on[2]);
        assert!((half - expect).abs() < 1e-3 * (all_on[2] - without[0][2]).abs());
        p.restore(&mid).unwrap();
        p.step(&inputs, 1e-4).unwrap();
        assert_eq!(p.outputs().wrench, w2);
    }

    #[test]
    fn the_metrology_frame_sways_in_the_readings_and_the_offset_reading() {
        let mut p = nominal_plant(0.0);
        p.config.offset_sensor = OffsetSensor::exact();
        p.config.realism.frame_suspension = FrameSuspension::typical();
        let sel = sel_of(&p);
        let i = levitation_currents(&mut p, &sel);
        let inputs = PlantInputs {
            currents_a: &i,
            sel: &sel,
        };
        for n in 1..=50 {
            p.step(&inputs, 1e-4).unwrap();
            let t = n as f64 * 1e-4;
            let o = FrameSuspension::typical().offset_at(&MetrologyOffset::default(), 1, t);
            let out = p.outputs();
            assert!((out.offset_meas[0] - o.translation_m[0]).abs() < 1e-18);
            assert!((out.offset_meas[5] - o.rotation_z_rad).abs() < 1e-18);
            // the plate's pose in the metrology frame moves against the frame
            assert!((out.q_metrology[2] - (out.q_r[2] - o.translation_m[2])).abs() < 1e-15);
        }
    }

    #[test]
    fn state_round_trip_continues_bit_identically() {
        let mut p = nominal_plant(0.3e-9);
        let sel = sel_of(&p);
        let mut i = levitation_currents(&mut p, &sel);
        i[3] += 0.3;
        let inp = PlantInputs {
            currents_a: &i,
            sel: &sel,
        };
        for _ in 0..10 {
            p.step(&inp, 1e-4).unwrap();
        }
        let s = p.state().clone();
        let mut a = Vec::new();
        for _ in 0..10 {
            p.step(&inp, 1e-4).unwrap();
            a.push(p.outputs().clone());
        }
        p.restore(&s).unwrap();
        for want in &a {
            p.step(&inp, 1e-4).unwrap();
            assert_eq!(p.outputs(), want);
        }
    }

    #[test]
    fn scaled_realism_multiplies_every_magnitude_and_zero_is_nominal() {
        let t = Realism::typical();
        assert_eq!(t.scaled(1.0).unwrap(), t);
        assert_eq!(t.scaled(0.0).unwrap(), Realism::off());
        let s = t.scaled(3.0).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
        assert!(close(s.remanence_scatter, 0.03));
        // capped: 3 x 50 um would leave the tables' first-order range
        assert_eq!(s.placement_scatter_m, PLACEMENT_SCATTER_MAX_M);
        assert!(close(t.scaled(1.2).unwrap().placement_scatter_m, 60e-6));
        assert!(close(s.metrology_offset.translation_m[0], 300e-6));
        assert!(close(s.metrology_offset.translation_m[2], 60e-6));
        assert!(close(s.metrology_offset.rotation_z_rad, 150e-6));
        assert!(close(s.modulus_factor, 0.91));
        assert!(close(s.corner_mass_kg, 0.06));
        assert_eq!(s.corner_mass_position_g_m, t.corner_mass_position_g_m);
        // the lag's time constant x 3: a third of the bandwidth
        assert!(close(s.amplifier_bandwidth_hz, 5000.0 / 3.0));
        assert!(Realism::off().scaled(0.5).unwrap().amplifier_bandwidth_hz == 0.0);
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let e = t.scaled(bad).unwrap_err();
            assert!(e.contains("realism_scale"), "{e}");
        }
        // a modulus error beyond the plate is refused, not a plate of negative stiffness
        let e = t.scaled(40.0).unwrap().validate().unwrap_err();
        assert!(e.contains("modulus_factor"), "{e}");
        // the cap is the default tables' range: 3 sigma within half the z spacing
        assert!(close(
            3.0 * PLACEMENT_SCATTER_MAX_M,
            0.5 * TableSpec::default().spacing_z_m
        ));
    }

    #[test]
    fn a_seeds_magnet_scatter_scales_as_a_whole() {
        let n = 281;
        let one = magnet_errors(n, 7, &Realism::typical()).unwrap();
        let half = magnet_errors(n, 7, &Realism::typical().scaled(0.5).unwrap()).unwrap();
        for j in 0..n {
            let d1 = one.remanence_scale[j] - 1.0;
            let d2 = half.remanence_scale[j] - 1.0;
            assert!((d2 - 0.5 * d1).abs() < 1e-15, "{j}: {d1} {d2}");
            for a in 0..3 {
                assert!((half.shift_m[j][a] - 0.5 * one.shift_m[j][a]).abs() < 1e-18);
            }
        }
        assert!(magnet_errors(n, 7, &Realism::typical().scaled(0.0).unwrap()).is_none());
    }
}
