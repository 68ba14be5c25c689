//! Γ(q) of the active coils: the coupling tables (`coupling`, docs/design.md §3.3) evaluated at each
//! active coil's position relative to the plate, one column [W; F_f] per amplifier, eq. (2) and
//! (9); its first 6 + n_f^I rows are Γ_ext of eq. (10).
//!
//! One implementation for both FMUs: the plant evaluates it with the tables of the true magnets
//! at the true pose q_r, the controller with the nominal tables at the estimate q̂_r.
//!
//! Rotations. The tables sample a coil at relative position Δ with the plate unrotated. At pose
//! q_r = [p; θ] the coil centre c is expressed in the plate frame, Δ = Rᵀ(c − p), so a tilt or
//! yaw changes where the coil sits under the magnets (first order in θ, and large: 10 mrad of
//! yaw moves a coil 175 mm away by 1.75 mm). The tabulated wrench, in plate axes, is rotated
//! back to stator axes (W_C = blockdiag(R, R) W_T); modal forces are plate quantities. What is
//! neglected is the coil's own orientation relative to the magnets (its conductors stay along x
//! or y of the plate): measured in `coupling`'s ignored rotation test, at most 2.9 % of the
//! torque peak and 3.9 % of the modal-force peak at 10 mrad of yaw, < 0.3 % at 1 mrad of tilt,
//! scaling linearly (≈ 1.5e-5 at the 50 µrad stator rotation of §3.7).
//!
//! Switching (§3.2): amplifier k drives the copy of coil k in quadrant `sel[k]` (1..4).

use crate::em::coupling::{table_key_of, CouplingTables, MagnetErrors, TableSpec, N_WRENCH};
use crate::em::force::DirectModel;
use crate::geometry::{CoilArray, Layer, Pose};
use crate::mechanics::plate::PlateModel;
use crate::shared::Shared;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Environment variable naming the directory where tables are cached when they are not
/// shipped; unset, every part (FMUs, `dlpm`, `cargo xtask`) uses the same default, [`cache_dir`].
pub const CACHE_DIR_ENV: &str = "DLPM_CACHE_DIR";

/// Where tables that are not shipped are built and kept: `$DLPM_CACHE_DIR`, else on Windows
/// `%LOCALAPPDATA%\dlpm\cache`, elsewhere `$XDG_CACHE_HOME/dlpm`, else `$HOME/.cache/dlpm`;
/// else the system temporary directory (`dlpm-cache` in it). See [`cache_dir_from`].
pub fn cache_dir() -> PathBuf {
    cache_dir_from(|k| std::env::var_os(k), cfg!(windows))
        .unwrap_or_else(|| std::env::temp_dir().join("dlpm-cache"))
}

/// The rule of [`cache_dir`] as a pure function of the environment (`var`) and the platform
/// (`windows`), so both platforms' choice is tested everywhere; None: no variable applies.
/// Empty variables count as unset.
pub fn cache_dir_from(
    var: impl Fn(&str) -> Option<std::ffi::OsString>,
    windows: bool,
) -> Option<PathBuf> {
    let var = |k: &str| var(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    let own = var(CACHE_DIR_ENV);
    if windows {
        own.or_else(|| var("LOCALAPPDATA").map(|d| d.join("dlpm").join("cache")))
    } else {
        own.or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("dlpm")))
            .or_else(|| var("HOME").map(|d| d.join(".cache").join("dlpm")))
    }
}

/// The tables of this configuration: shared with any live instance in this process that
/// uses the same (tens of MB each, read-only), else loaded from `shipped` (an FMU's resources
/// directory) when its file for this key is there and valid, else loaded from or built into
/// [`cache_dir`] (progress through `log`; a default build takes about 90 s on 2 threads).
pub fn load_tables(
    shipped: Option<&Path>,
    model: &DirectModel,
    plate: &PlateModel,
    spec: &TableSpec,
    errors: Option<&MagnetErrors>,
    threads: usize,
    log: &dyn Fn(&str),
) -> Result<Arc<CouplingTables>, String> {
    static LIVE: Shared<CouplingTables> = Shared::new();
    let key = table_key_of(
        model.geometry(),
        model.quadrature(),
        &plate.spec,
        spec,
        errors,
    )?;
    LIVE.get_or_try_build(key, || {
        read_or_build(shipped, key, model, plate, spec, errors, threads, log)
    })
}

#[allow(clippy::too_many_arguments)]
fn read_or_build(
    shipped: Option<&Path>,
    key: u64,
    model: &DirectModel,
    plate: &PlateModel,
    spec: &TableSpec,
    errors: Option<&MagnetErrors>,
    threads: usize,
    log: &dyn Fn(&str),
) -> Result<CouplingTables, String> {
    if let Some(t) = shipped.and_then(|dir| CouplingTables::load_valid(dir, key, log)) {
        return Ok(t);
    }
    CouplingTables::load_or_build_with(&cache_dir(), model, plate, spec, errors, threads, log)
}

/// How far beyond the tables' smallest gap [`Actuation::gamma_near_contact`] holds the
/// coupling (m): more than the tables' distance to contact.
const NEAR_CONTACT_M: f64 = 0.5e-3;

/// Most amplifiers an [`Actuation`] serves (the batched lookup's stack buffers).
pub const MAX_AMPLIFIERS: usize = 64;

/// Evaluates Γ(q) for a given coil selection. Holds the multiplexer map and nothing that
/// changes with time, so one value serves every sample.
#[derive(Clone, Debug)]
pub struct Actuation {
    /// `coil[k][s − 1]`: (layer, centre in frame C) of the copy quadrant s of amplifier k + 1.
    copies: Vec<[(Layer, [f64; 3]); 4]>,
    n_out: usize,
}

impl Actuation {
    /// From the coil array (every amplifier must have one copy per quadrant 1..4) and the
    /// tables' output count (6 + n_f).
    pub fn new(coils: &CoilArray, tables: &CouplingTables) -> Result<Self, String> {
        if coils.n_amplifiers > MAX_AMPLIFIERS || N_WRENCH + tables.n_flexible > 64 {
            return Err(format!(
                "actuation: expected at most {MAX_AMPLIFIERS} amplifiers and 58 modes, got {} and {}",
                coils.n_amplifiers, tables.n_flexible
            ));
        }
        let mut copies = Vec::with_capacity(coils.n_amplifiers);
        for k in 1..=coils.n_amplifiers {
            let mut row = [(Layer::Top, [0.0; 3]); 4];
            for (s, slot) in row.iter_mut().enumerate() {
                let c = coils.coil_for(k, s + 1).ok_or_else(|| {
                    format!("coils: amplifier {k} has no copy in quadrant {}", s + 1)
                })?;
                *slot = (c.layer, c.center_m);
            }
            copies.push(row);
        }
        Ok(Actuation {
            copies,
            n_out: N_WRENCH + tables.n_flexible,
        })
    }

    /// Number of amplifiers n_c (columns of Γ).
    pub fn n_amplifiers(&self) -> usize {
        self.copies.len()
    }

    /// Rows of Γ: 6 wrench rows then n_f modal rows.
    pub fn n_out(&self) -> usize {
        self.n_out
    }

    /// Checks a selection vector (quadrant 1..4 per amplifier, or 0: amplifier disconnected,
    /// its current drives no coil), naming the first bad entry with its 1-based interface name
    /// `sel[k]`.
    pub fn check_selection(&self, sel: &[i32]) -> Result<(), String> {
        if sel.len() != self.copies.len() {
            return Err(format!(
                "sel: expected {} entries, got {}",
                self.copies.len(),
                sel.len()
            ));
        }
        match sel.iter().position(|s| !(0..=4).contains(s)) {
            Some(k) => Err(format!(
                "sel[{}]: expected a quadrant 1..4 (or 0: disconnected), got {}",
                k + 1,
                sel[k]
            )),
            None => Ok(()),
        }
    }

    /// Γ(q_r) for selection `sel`, column-major n_out × n_c into `out` (column k = amplifier
    /// k + 1, per ampere: N/A, N·m/A about the centre of mass in stator axes, then modal force
    /// per ampere). Err (naming the amplifier) when a coil lies outside the tables, i.e. the
    /// plate has left the stroke the tables cover.
    pub fn gamma(
        &self,
        tables: &CouplingTables,
        q_r: &[f64; 6],
        sel: &[i32],
        out: &mut [f64],
    ) -> Result<(), String> {
        self.columns(tables, q_r, sel, out, false).map(|_| ())
    }

    /// As [`Actuation::gamma`], but a coil closer to the magnets than the tables reach (the
    /// last ≈ 0.15 mm before contact, below the stroke's minimum gap) gets the coupling of the
    /// tables' smallest gap instead of an error, so that a falling plate can be followed to
    /// contact. Returns whether that happened (the coupling there is then too small by about
    /// the field's growth over the missing distance, e^{π·Δg/τ_p} − 1 ≈ 2 % at 0.15 mm).
    pub fn gamma_near_contact(
        &self,
        tables: &CouplingTables,
        q_r: &[f64; 6],
        sel: &[i32],
        out: &mut [f64],
    ) -> Result<bool, String> {
        self.columns(tables, q_r, sel, out, true)
    }

    fn columns(
        &self,
        tables: &CouplingTables,
        q_r: &[f64; 6],
        sel: &[i32],
        out: &mut [f64],
        clamp_near_contact: bool,
    ) -> Result<bool, String> {
        self.check_selection(sel)?;
        let n_out = self.n_out;
        if out.len() != n_out * self.copies.len() {
            return Err(format!(
                "gamma out: expected {} values ({n_out} × {}), got {}",
                n_out * self.copies.len(),
                self.copies.len(),
                out.len()
            ));
        }
        let pose = Pose::from_array(*q_r);
        let r = pose.rotation();
        let rt = r.transpose();
        let p = pose.translation();
        let mut clamped = false;
        // One batched lookup of the connected amplifiers, written to the front of `out`, then
        // spread to the amplifiers' columns.
        let mut queries = [(Layer::Top, [0.0; 3]); MAX_AMPLIFIERS];
        let mut index = [0usize; MAX_AMPLIFIERS];
        let mut n_active = 0;
        for (k, s) in sel.iter().enumerate() {
            if *s == 0 {
                continue;
            }
            let (layer, c) = self.copies[k][(*s - 1) as usize];
            let d = rt * (Vector3::from(c) - p);
            let mut d = [d.x, d.y, d.z];
            if clamp_near_contact {
                // Δz grows as the gap shrinks; the top of the grid is the smallest gap.
                let top = tables.table(layer).grid.upper_m(2);
                if d[2] > top && d[2] <= top + NEAR_CONTACT_M {
                    d[2] = top;
                    clamped = true;
                }
            }
            queries[n_active] = (layer, d);
            index[n_active] = k;
            n_active += 1;
        }
        // warm: consecutive samples look up (nearly) the same nodes
        if let Err(e) = tables.eval_many_warm(&queries[..n_active], &mut out[..n_active * n_out]) {
            // name the amplifier: find the first query outside
            let mut col = [0.0; 64];
            for (q, k) in queries[..n_active].iter().zip(&index) {
                if let Err(e) = tables.eval(q.0, &q.1, &mut col[..n_out]) {
                    return Err(format!("amplifier {} (sel {}): {e}", k + 1, sel[*k]));
                }
            }
            return Err(e);
        }
        // spread from the back: destination index ≥ source index
        for j in (0..n_active).rev() {
            let k = index[j];
            if k != j {
                out.copy_within(j * n_out..(j + 1) * n_out, k * n_out);
            }
        }
        for (k, s) in sel.iter().enumerate() {
            let col = &mut out[k * n_out..(k + 1) * n_out];
            if *s == 0 {
                col.iter_mut().for_each(|v| *v = 0.0);
                continue;
            }
            let f = r * Vector3::new(col[0], col[1], col[2]);
            let t = r * Vector3::new(col[3], col[4], col[5]);
            col[..3].copy_from_slice(f.as_slice());
            col[3..6].copy_from_slice(t.as_slice());
        }
        Ok(clamped)
    }

    /// Γ i: the wrench W (6, N and N·m) and the modal forces F_f (n_f) that currents `i` (A)
    /// produce through Γ (column-major n_out × n_c, from [`Actuation::gamma`]).
    pub fn apply(&self, gamma: &[f64], i: &[f64], wrench: &mut [f64; 6], modal: &mut [f64]) {
        let n_out = self.n_out;
        let mut acc = vec![0.0; n_out];
        self.apply_into(gamma, i, &mut acc);
        wrench.copy_from_slice(&acc[..N_WRENCH]);
        for (m, a) in modal.iter_mut().zip(&acc[N_WRENCH..]) {
            *m = *a;
        }
    }

    /// out = Γ i, all n_out rows (no allocation).
    pub fn apply_into(&self, gamma: &[f64], i: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for (col, ik) in gamma.chunks_exact(self.n_out).zip(i) {
            for (o, g) in out.iter_mut().zip(col) {
                *o += g * ik;
            }
        }
    }
}

/// The plate position and amplifier chosen to drive one mode (docs/design.md §6: the
/// experiments' disturbance coil, computed rather than hard-coded).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModalChoice {
    /// Flexible mode, 1-based.
    pub mode: usize,
    /// Plate centre of mass at nominal levitation, m.
    pub x_m: f64,
    pub y_m: f64,
    /// Amplifier 1..n_c and the quadrant its coil copy is in at that position (§3.2 switching).
    pub amplifier: usize,
    pub quadrant: usize,
    /// Modal force per ampere on the mode, Φ_f,modeᵀ M^M column (signed), N/(A·√kg).
    pub modal_force_per_a: f64,
    /// With a [`Selectivity`]: the steady-state response on the auxiliary beams, at the mode's
    /// own frequency, of the modes the controller does not control, relative to the mode's own
    /// response (both RMS over the beams); 0 without one.
    #[serde(default)]
    pub leak_ratio: f64,
}

/// What an experimenter asks of a disturbance actuator beyond strength: that the experiment
/// can show what the commutation does to the driven mode. A sine of frequency ω_m and unit
/// amplitude in amplifier k (Exp. 2) puts the modal forces Γ_{6+j,k} on the plate; with the
/// overactuation feedforward (Exp. 3, eq. (13)) the other amplifiers add the minimum-norm
/// currents that cancel the wrench and the controlled modes' share (S_f = [I 0]), and whatever
/// those currents put into the uncontrolled modes j > n_f^c stays. Per mode (mass-normalised,
/// eq. (3)) a force f_j gives q_j = f_j / (ω_j² − ω_m² + 2iζ_j ω_j ω_m), seen on auxiliary beam b
/// as Σ_j Φ_j(b) q_j. The leak ratio is the uncontrolled modes' response in Exp. 3 over the
/// driven mode's in Exp. 2 (RMS over the beams): it bounds the reduction of eq. (15) near
/// 100 % · (1 − leak ratio). With modes 4 and 5 5.4 % apart the strongest amplifier for mode 4
/// leaks 0.08 through mode 5 on the model (0.084 measured in the closed loop; 0.24 with the
/// realism plant, whose mode 5 is nearer), so the strongest one is not always the one to use.
#[derive(Clone, Copy, Debug)]
pub struct Selectivity<'a> {
    /// The model plate (the one the controller assumes).
    pub plate: &'a PlateModel,
    /// (x, y) of the auxiliary beams in the metrology frame, m.
    pub aux_xy_m: &'a [[f64; 2]],
    /// n_f^c: the modes 1..=n_controlled are controlled (S_f = [I 0], eq. (13)).
    pub n_controlled: usize,
    /// Candidates with a leak ratio at most this are chosen by strength; if none is, the most
    /// selective one is taken.
    pub max_leak_ratio: f64,
}

impl Selectivity<'_> {
    /// Φ_j at the auxiliary beams (beam-major, n_f per beam) with the plate's centre of mass at
    /// (x, y), no rotation.
    fn beam_shapes(&self, x: f64, y: f64) -> Vec<f64> {
        let p = self.plate;
        let nf = p.n_flexible();
        let (z_top, _) = p.top_and_bottom_z_t_m();
        let mut phi = vec![0.0; crate::mechanics::plate::MAX_MODES];
        let mut out = Vec::with_capacity(nf * self.aux_xy_m.len());
        for b in self.aux_xy_m {
            p.mode_component([b[0] - x, b[1] - y, z_top], 2, &mut phi);
            out.extend_from_slice(&phi[..nf]);
        }
        out
    }

    /// Exp. 3's modal forces per A of disturbance in amplifier `k`: its own column plus the
    /// minimum-norm compensation (13) of its wrench and controlled modes by the others. `gamma`
    /// is Γ (n_out rows, one column per amplifier, column-major), `solver` a workspace for
    /// 6 + n_controlled rows.
    fn exp3_modal_forces(
        &self,
        gamma: &[f64],
        n_out: usize,
        k: usize,
        solver: &mut crate::control::commutation::MinNormSolver,
    ) -> Result<Vec<f64>, String> {
        use faer::MatRef;
        let n_amp = gamma.len() / n_out;
        let nf = self.plate.n_flexible().min(n_out - N_WRENCH);
        let rows = N_WRENCH + self.n_controlled;
        let g = MatRef::from_column_major_slice_with_stride(gamma, n_out, n_amp, n_out);
        let own_col = &gamma[k * n_out..(k + 1) * n_out];
        let demand: Vec<f64> = own_col[..rows].iter().map(|v| -v).collect();
        let mut ic = vec![0.0; n_amp];
        crate::control::commutation::overactuated(
            solver,
            g.subrows(0, rows),
            Some(k),
            &demand,
            &mut ic,
        )?;
        let mut f: Vec<f64> = own_col[N_WRENCH..N_WRENCH + nf].to_vec();
        for (col, i) in gamma.chunks_exact(n_out).zip(&ic) {
            for (fj, gj) in f.iter_mut().zip(&col[N_WRENCH..N_WRENCH + nf]) {
                *fj += gj * i;
            }
        }
        Ok(f)
    }

    /// Leak ratio of driving `mode` with the modal force `own` per A (Exp. 2) when Exp. 3 leaves
    /// the modal forces `exp3` (from [`Self::exp3_modal_forces`]); `shapes` from
    /// [`Self::beam_shapes`] at the same position.
    fn leak_ratio(&self, own: f64, exp3: &[f64], shapes: &[f64], mode: usize) -> f64 {
        let p = self.plate;
        let nf = p.n_flexible();
        let w = p.omega_rad_s[mode - 1];
        let h = |j: usize, fj: f64| {
            let wj = p.omega_rad_s[j];
            let (re, im) = (wj * wj - w * w, 2.0 * p.zeta[j] * wj * w);
            let d = re * re + im * im;
            (fj * re / d, -fj * im / d)
        };
        let own_q = h(mode - 1, own);
        let (mut own_sq, mut leak_sq) = (0.0, 0.0);
        for phi in shapes.chunks_exact(nf) {
            let (mut lr, mut li) = (0.0, 0.0);
            for (j, fj) in exp3.iter().enumerate().skip(self.n_controlled) {
                let q = h(j, *fj);
                lr += phi[j] * q.0;
                li += phi[j] * q.1;
            }
            let (or, oi) = (phi[mode - 1] * own_q.0, phi[mode - 1] * own_q.1);
            own_sq += or * or + oi * oi;
            leak_sq += lr * lr + li * li;
        }
        if own_sq > 0.0 {
            (leak_sq / own_sq).sqrt()
        } else {
            f64::INFINITY
        }
    }
}

/// Searches `positions` (x, y of the centre of mass, m; nominal levitation height, no rotation)
/// for the amplifier whose selected coil couples most strongly (|Γ_{6+mode}|) to `mode`.
pub fn strongest_modal_coupling(
    act: &Actuation,
    tables: &CouplingTables,
    geometry: &crate::geometry::Geometry,
    mode: usize,
    positions: &[(f64, f64)],
) -> Result<ModalChoice, String> {
    let mut c = modal_coupling_choices(act, tables, geometry, &[mode], positions, None)?;
    Ok(c.remove(0))
}

/// Per mode of `modes`, [`strongest_modal_coupling`], and with `selectivity` among the
/// candidates whose leak ratio is within its bound (the most selective one if none is). Γ,
/// the beams' mode shapes and each amplifier's Exp. 3 forces are computed once per position
/// for all modes.
pub fn modal_coupling_choices(
    act: &Actuation,
    tables: &CouplingTables,
    geometry: &crate::geometry::Geometry,
    modes: &[usize],
    positions: &[(f64, f64)],
    selectivity: Option<&Selectivity>,
) -> Result<Vec<ModalChoice>, String> {
    let n = act.n_out();
    for &mode in modes {
        if mode == 0 || N_WRENCH + mode > n {
            return Err(format!("mode: expected 1..={}, got {mode}", n - N_WRENCH));
        }
        if let Some(s) = selectivity {
            if mode > s.plate.n_flexible() {
                return Err(format!(
                    "mode: expected 1..={} (the plate's modes), got {mode}",
                    s.plate.n_flexible()
                ));
            }
        }
    }
    if let Some(s) = selectivity {
        if s.max_leak_ratio.is_nan() || s.max_leak_ratio < 0.0 {
            return Err(format!(
                "max_leak_ratio: expected >= 0, got {}",
                s.max_leak_ratio
            ));
        }
    }
    let mut gamma = vec![0.0; n * act.n_amplifiers()];
    let mut solver = selectivity.map(|s| {
        crate::control::commutation::MinNormSolver::new(
            N_WRENCH + s.n_controlled,
            act.n_amplifiers(),
        )
    });
    // Per mode (within the bound, choice): a selective candidate beats any unselective one;
    // among selective ones the stronger wins, among unselective ones the less leaky.
    let mut best: Vec<Option<(bool, ModalChoice)>> = vec![None; modes.len()];
    for &(x, y) in positions {
        let pose = geometry.nominal_pose(x, y);
        let sel: Vec<i32> = geometry
            .coils
            .selection(&pose)
            .iter()
            .map(|q| *q as i32)
            .collect();
        act.gamma(tables, &pose.to_array(), &sel, &mut gamma)
            .map_err(|e| format!("position ({x}, {y}) m: {e}"))?;
        let shapes = selectivity.map(|s| s.beam_shapes(x, y));
        for k in 0..act.n_amplifiers() {
            let exp3 = match (selectivity, solver.as_mut()) {
                (Some(s), Some(solver)) => Some(s.exp3_modal_forces(&gamma, n, k, solver)?),
                _ => None,
            };
            for (&mode, best) in modes.iter().zip(best.iter_mut()) {
                let v = gamma[k * n + N_WRENCH + mode - 1];
                let leak = match (selectivity, &exp3, &shapes) {
                    (Some(s), Some(f), Some(sh)) => s.leak_ratio(v, f, sh, mode),
                    _ => 0.0,
                };
                let ok = selectivity.is_none_or(|s| leak <= s.max_leak_ratio);
                let better = match &*best {
                    None => true,
                    Some((bok, b)) => match (ok, *bok) {
                        (true, false) => true,
                        (false, true) => false,
                        (true, true) => v.abs() > b.modal_force_per_a.abs(),
                        (false, false) => leak < b.leak_ratio,
                    },
                };
                if better {
                    *best = Some((
                        ok,
                        ModalChoice {
                            mode,
                            x_m: x,
                            y_m: y,
                            amplifier: k + 1,
                            quadrant: sel[k] as usize,
                            modal_force_per_a: v,
                            leak_ratio: leak,
                        },
                    ));
                }
            }
        }
    }
    best.into_iter()
        .map(|b| {
            b.map(|(_, c)| c)
                .ok_or_else(|| "positions: expected at least one".to_string())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::em::coupling::{direct_outputs, TableSpec};
    use crate::em::force::{DirectModel, Quadrature};
    use crate::geometry::Geometry;
    use crate::mechanics::plate::{PlateModel, PlateSpec};

    /// The environment as a list, for [`cache_dir_from`].
    fn env<'a>(kv: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<std::ffi::OsString> + 'a {
        move |k| kv.iter().find(|(n, _)| *n == k).map(|(_, v)| v.into())
    }

    #[test]
    fn windows_cache_is_under_localappdata_unless_dlpm_cache_dir_is_set() {
        let local = [
            ("LOCALAPPDATA", r"C:\Users\a b\AppData\Local"),
            ("HOME", "/h"),
        ];
        assert_eq!(
            cache_dir_from(env(&local), true),
            Some(
                PathBuf::from(r"C:\Users\a b\AppData\Local")
                    .join("dlpm")
                    .join("cache")
            )
        );
        let own = [(CACHE_DIR_ENV, r"D:\c"), ("LOCALAPPDATA", r"C:\L")];
        assert_eq!(
            cache_dir_from(env(&own), true),
            Some(PathBuf::from(r"D:\c"))
        );
        // HOME and XDG_CACHE_HOME (set by MSYS shells) are not Windows' convention.
        let unix_only = [
            ("HOME", "/h"),
            ("XDG_CACHE_HOME", "/x"),
            ("LOCALAPPDATA", ""),
        ];
        assert_eq!(cache_dir_from(env(&unix_only), true), None);
    }

    #[test]
    fn unix_cache_is_xdg_then_home_unless_dlpm_cache_dir_is_set() {
        let both = [
            ("XDG_CACHE_HOME", "/x"),
            ("HOME", "/h"),
            ("LOCALAPPDATA", "/l"),
        ];
        assert_eq!(
            cache_dir_from(env(&both), false),
            Some(PathBuf::from("/x/dlpm"))
        );
        let home = [("XDG_CACHE_HOME", ""), ("HOME", "/h")];
        assert_eq!(
            cache_dir_from(env(&home), false),
            Some(PathBuf::from("/h/.cache/dlpm"))
        );
        let own = [(CACHE_DIR_ENV, "/c"), ("HOME", "/h")];
        assert_eq!(cache_dir_from(env(&own), false), Some(PathBuf::from("/c")));
        assert_eq!(cache_dir_from(env(&[]), false), None);
    }

    /// Tables over a small Δ range (fast to build): only coils within 12.5 mm of the plate's
    /// centre are inside, so the test places the plate over one coil of each layer.
    /// Built once for all tests of this module.
    fn small_tables() -> &'static (Geometry, DirectModel, PlateModel, CouplingTables) {
        static T: std::sync::OnceLock<(Geometry, DirectModel, PlateModel, CouplingTables)> =
            std::sync::OnceLock::new();
        T.get_or_init(|| {
            let g = Geometry::reference();
            let model = DirectModel::new(&g, Quadrature::default()).unwrap();
            let plate = PlateModel::new(&PlateSpec::default()).unwrap();
            let spec = TableSpec {
                xy_half_range_m: Some(0.0125),
                gap_range_m: Some([0.0005, 0.003]),
                ..TableSpec::default()
            };
            let t = CouplingTables::build(&model, &plate, &spec, 2, &|_| {}).unwrap();
            (g, model, plate, t)
        })
    }

    #[test]
    fn a_column_is_the_table_at_the_coils_relative_position_rotated_to_stator_axes() {
        let (g, model, plate, tables) = small_tables();
        let act = Actuation::new(&g.coils, tables).unwrap();
        let coil = g.coils.coil_for(7, 2).unwrap().clone();
        let z = g.nominal_pose(0.0, 0.0).z_m;
        let mut sel = vec![1i32; 40];
        sel[6] = 2;
        // Without rotation: exactly the direct model's relative outputs at c − p (to the
        // tables' interpolation error).
        let q = [
            coil.center_m[0] + 0.004,
            coil.center_m[1] - 0.003,
            z,
            0.0,
            0.0,
            0.0,
        ];
        // only amplifier 7 is inside the small tables: evaluate it through a one-coil view
        let col = one_column(&act, tables, &q, &sel, 6);
        let d = [
            coil.center_m[0] - q[0],
            coil.center_m[1] - q[1],
            coil.center_m[2] - q[2],
        ];
        let r = direct_outputs(model, plate, coil.layer, &d).unwrap();
        let tab = tables.table(coil.layer);
        for o in 0..act.n_out() {
            assert!(
                (col[o] - r[o]).abs() <= 2e-3 * tab.peak[o],
                "output {o}: {} vs {}",
                col[o],
                r[o]
            );
        }
        // With 2 mrad of yaw: the position is rotated into the plate and the force rotated back.
        let mut qr = q;
        qr[5] = 2e-3;
        let col_r = one_column(&act, tables, &qr, &sel, 6);
        let rot = Pose::from_array(qr).rotation();
        let dr = rot.transpose() * (Vector3::from(coil.center_m) - Vector3::new(q[0], q[1], q[2]));
        let mut t = vec![0.0; act.n_out()];
        tables
            .eval(coil.layer, &[dr.x, dr.y, dr.z], &mut t)
            .unwrap();
        let f = rot * Vector3::new(t[0], t[1], t[2]);
        for a in 0..3 {
            assert!((col_r[a] - f[a]).abs() < 1e-12, "force {a}");
        }
        assert!(
            (col_r[6] - t[6]).abs() < 1e-15,
            "modal forces are not rotated"
        );
        assert!(
            (col_r[0] - col[0]).abs() > 1e-6,
            "the rotation changed nothing"
        );
    }

    /// Column k alone through the same code path (small tables cover one coil, not 40).
    fn one_column(
        act: &Actuation,
        tables: &CouplingTables,
        q: &[f64; 6],
        sel: &[i32],
        k: usize,
    ) -> Vec<f64> {
        let single = Actuation {
            copies: vec![act.copies[k]],
            n_out: act.n_out,
        };
        let mut col = vec![0.0; act.n_out];
        single.gamma(tables, q, &sel[k..=k], &mut col).unwrap();
        col
    }

    #[test]
    fn bad_selections_and_coils_outside_the_tables_are_errors_naming_the_amplifier() {
        let (g, _, _, tables) = small_tables();
        let act = Actuation::new(&g.coils, tables).unwrap();
        let mut sel = vec![1i32; 40];
        sel[12] = 5;
        assert!(act.check_selection(&sel).unwrap_err().contains("sel[13]"));
        sel[12] = -1;
        let e = act.check_selection(&sel).unwrap_err();
        assert!(e.contains("sel[13]"), "{e}");
        sel[12] = 1;
        let mut gamma = vec![0.0; act.n_out() * 40];
        let q = g.nominal_pose(0.0, 0.0).to_array();
        let e = act.gamma(tables, &q, &sel, &mut gamma).unwrap_err();
        assert!(e.contains("amplifier"), "{e}");
        assert!(act.gamma(tables, &q, &sel, &mut gamma[1..]).is_err());
    }

    #[test]
    fn apply_is_the_matrix_vector_product() {
        let (g, _, _, tables) = small_tables();
        let act = Actuation::new(&g.coils, tables).unwrap();
        let n = act.n_out();
        let gamma: Vec<f64> = (0..n * 40).map(|v| (v as f64 * 0.37).sin()).collect();
        let i: Vec<f64> = (0..40).map(|k| (k as f64 * 0.11).cos()).collect();
        let mut w = [0.0; 6];
        let mut m = vec![0.0; n - 6];
        act.apply(&gamma, &i, &mut w, &mut m);
        for row in 0..n {
            let want: f64 = (0..40).map(|k| gamma[k * n + row] * i[k]).sum();
            let got = if row < 6 { w[row] } else { m[row - 6] };
            assert!((got - want).abs() < 1e-12);
        }
    }
}
