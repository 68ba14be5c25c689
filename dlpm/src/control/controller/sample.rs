//! The discrete-time [`Controller`] and its sample: estimation, reference, feedback, switching,
//! Γ̂, commutation and disturbance, in that order (the steps listed in the module above).

use super::*;
use crate::control::commutation::{
    add_disturbance_feedforward, overactuated, rigid_body, MinNormSolver, N_RIGID,
};
use crate::control::feedback::{ControllerSpec, Feedback};
use crate::control::trajectory::{Bounds, Move};
use crate::em::actuation::Actuation;
use crate::em::coupling::CouplingTables;
use crate::geometry::Pose;
use crate::metrology::estimation::{Estimator, PoseEstimate, MAX_EST_MODES};
use crate::metrology::offset_sensor::offset_of_reading;
use crate::metrology::sensors::{SensorLayout, Sensors, N_LIFM};
use faer::MatRef;
use std::sync::Arc;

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
    pub(super) motion: Move,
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
    pub(super) damped: usize,
    /// Per damped mode (g_d, g_s): F̂_f,k = g_d (q̂_f[n] − q̂_f[n−1]) + g_s (q̂_f[n] + q̂_f[n−1])
    /// (`modal_damping_gains`), fixed by the parameters.
    damping_gains: [(f64, f64); MAX_EST_MODES],
    pub(super) state: ControllerState,
    pub(super) initial: ControllerState,
    /// The offset reading `offset_meas` held since the last `set_offset_reading` (an input,
    /// not state), [d_x d_y d_z χ ψ γ] m and rad; zero: not connected.
    offset_reading: [f64; 6],
    /// Gain of the reading's low-pass per sample: 1 − exp(−T_s/τ) (1 without a filter).
    offset_alpha: f64,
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
            offset_filtered: None,
        };
        let offset_alpha = if cfg.offset_filter_s > 0.0 {
            -(-cfg.ts_s / cfg.offset_filter_s).exp_m1()
        } else {
            1.0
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
            offset_reading: [0.0; 6],
            offset_alpha,
        })
    }

    /// The eddy-current reading of the metrology offset (the FMU input `offset_meas`: the
    /// plant's output of that name), [d_x d_y d_z χ ψ γ] m and rad, held until the next call.
    /// Errors on a non-finite value and keeps the last reading.
    pub fn set_offset_reading(&mut self, r: &[f64; 6]) -> Result<(), String> {
        if let Some(k) = r.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "offset_meas[{}]: expected a finite value, got {}",
                k + 1,
                r[k]
            ));
        }
        self.offset_reading = *r;
        Ok(())
    }

    /// This sample's low-passed offset reading: the running mean of the readings while it is
    /// the stronger average (gain 1/n at the n-th sample), then the first-order low-pass (gain
    /// α). So the filter starts at the first reading and its noise falls as 1/√n from there,
    /// instead of the first reading's error (µm) decaying over τ, which the feedback's
    /// integrators would have to follow as a slow force drift.
    fn filtered_offset(&mut self) -> [f64; 6] {
        let r = self.offset_reading;
        let gain = (1.0 / (self.state.samples as f64 + 1.0)).max(self.offset_alpha);
        let f = match self.state.offset_filtered {
            None => r,
            Some(mut f) => {
                for (f, r) in f.iter_mut().zip(&r) {
                    *f += gain * (r - *f);
                }
                f
            }
        };
        self.state.offset_filtered = Some(f);
        f
    }

    /// q̂_T^c: the commutation pose, the estimate `q` (metrology frame, or the stator frame of the
    /// assumed `metrology_offset`) through the measured offset `o` into the stator frame. The
    /// tilts of the reading add (small angles; the offset model has none). A zero reading
    /// returns `q` bit for bit.
    fn commutation_pose(q: &[f64; 6], o: &[f64; 6]) -> [f64; 6] {
        let mut p = offset_of_reading(o).to_stator(q);
        p[3] += o[3];
        p[4] += o[4];
        p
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
    /// `lead_samples()` ahead.
    /// The third value is how far the reference moves along x over that lead, m.
    fn reference(&self, t: f64) -> ([f64; 6], [f64; 6], f64) {
        let now = self.motion.at(t);
        let ahead = self.motion.at(t + self.cfg.lead_samples() * self.cfg.ts_s);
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
        let offset = self.filtered_offset();
        // Commutate for where the plate will be while these currents act (1.5 samples on).
        let mut q_comm = Self::commutation_pose(&qhat, &offset);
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
    pub(super) fn modal_damping_demand(&self, qf: &[f64; MAX_EST_MODES]) -> [f64; MAX_EST_MODES] {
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
        let q_comm = Self::commutation_pose(&r, &self.offset_reading);
        self.select(q_comm[0], q_comm[1], &mut out.sel);
        self.actuation
            .gamma(&self.tables, &q_comm, &out.sel, &mut self.gamma)
            .map_err(|e| format!("controller: Γ̂ at the reference pose {q_comm:?}: {e}"))?;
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
