//! Rigid-body position estimation from the nine interferometers: the inverse of the rigid part
//! of the output equation (3), y_L = Φ_r^O(q_r)·q_r (+ Φ_f^O(q_r)·q_f, treated as unknown
//! disturbance here), by geometric least squares with the position-dependent lever arms
//! (paper Section II-C; docs/design.md §3.5, §3.7).
//!
//! The forward model is the exact ray–plane intersection of `sensors` (same beams, same mirror
//! planes, same rotation R = R_z(ζ)R_y(ψ)R_x(χ) of `geometry::rotation`), so for a rigid plate
//! without noise the estimate equals the true pose to rounding. Beam i along axis a, origin o
//! (o_a = 0) in the metrology frame M, mirror plane p_T[a] = c in the plate frame T, unit
//! normal n = R e_a, hit point p = o + s e_a:
//!
//!   h_i(q) = s − c,  s = (c − n·(o − t)) / n_a                     (reading, m)
//!   ∂h_i/∂t = n / n_a,  ∂h_i/∂θ_k = −w_k·(n × (p − t)) / n_a        (Jacobian)
//!
//! with ∂R/∂θ_k = [w_k]× R: w_χ = R_z R_y e_x, w_ψ = R_z e_y, w_ζ = e_z. p − t is the lever arm
//! from the centre of mass to the moving hit point; to first order the Jacobian is
//! `Sensors::rigid_output_matrix`. Gauss–Newton on the 9 × 6 problem (normal equations by a
//! 6 × 6 Cholesky on the stack, no allocation), from the previous estimate (warm start) or from
//! the zero pose, where the first step is the closed-form small-angle solution.
//!
//! Frames: the estimate is the pose of frame T in the metrology frame M, as the beams see it.
//! The stator frame C (where the coils are) differs from M by the stator–metrology offset, which
//! the controller does not know (§3.7); `MetrologyOffset` is the controller's *assumed* offset
//! (default zero), applied exactly to give the pose in C. Units: m, rad.

use crate::geometry::rotation;
use crate::metrology::sensors::{SensorLayout, Sensors, N_LIFM};
use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Pose of the metrology frame M in the stator frame C as the controller assumes it:
/// p_C = R_z(γ)·p_M + d. Both translation and γ are known corrections, not estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetrologyOffset {
    /// d, m.
    pub translation_m: [f64; 3],
    /// γ, rotation of M about z relative to C, rad.
    pub rotation_z_rad: f64,
}

impl MetrologyOffset {
    /// The plate pose in C from its pose in M. Exact: R_z(γ)·R_z(ζ)R_y(ψ)R_x(χ) =
    /// R_z(ζ + γ)R_y(ψ)R_x(χ), so only ζ and the translation change.
    pub fn to_stator(&self, q_m: &[f64; 6]) -> [f64; 6] {
        let (s, c) = self.rotation_z_rad.sin_cos();
        let d = self.translation_m;
        [
            c * q_m[0] - s * q_m[1] + d[0],
            s * q_m[0] + c * q_m[1] + d[1],
            q_m[2] + d[2],
            q_m[3],
            q_m[4],
            q_m[5] + self.rotation_z_rad,
        ]
    }

    /// Inverse of `to_stator`.
    pub fn to_metrology(&self, q_c: &[f64; 6]) -> [f64; 6] {
        let (s, c) = self.rotation_z_rad.sin_cos();
        let d = self.translation_m;
        let (x, y) = (q_c[0] - d[0], q_c[1] - d[1]);
        [
            c * x + s * y,
            -s * x + c * y,
            q_c[2] - d[2],
            q_c[3],
            q_c[4],
            q_c[5] - self.rotation_z_rad,
        ]
    }
}

/// One estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseEstimate {
    /// q̂_r of frame T in the metrology frame M (what the beams measure), [m m m rad rad rad].
    pub q_metrology: [f64; 6],
    /// q̂_r in the stator frame C with the assumed `MetrologyOffset` (what commutation needs).
    pub q_stator: [f64; 6],
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
    /// RMS of the 9 residuals y − h(q), m, at the last linearisation point (within one
    /// sub-tolerance step of q̂): ≈ noise (0.3 nm) plus the plate's unmodelled
    /// deformation as the rigid fit sees it. With modes estimated, of the residuals after
    /// their part is removed.
    pub residual_rms_m: f64,
    /// q̂_f: the modal coordinates estimated next to q̂_r (√kg·m, the plate's mass-normalised
    /// modes), the first `n_modes` of them; zero beyond and without modes.
    pub q_flexible: [f64; MAX_EST_MODES],
    /// How many modes the estimate includes (0: rigid fit only).
    pub n_modes: usize,
}

/// The most flexible modes the nine readings can estimate next to the six rigid-body
/// coordinates: 9 − 6.
pub const MAX_EST_MODES: usize = N_LIFM - 6;

/// One main beam: axis a, origin o (o_a = 0) in M, and the offset c of its mirror plane in T.
#[derive(Clone, Copy, Debug)]
struct Beam {
    axis: usize,
    origin: Vector3<f64>,
    plane_m: f64,
}

/// Geometric least-squares pose estimator of the nine main interferometers.
#[derive(Clone, Debug)]
pub struct Estimator {
    beams: [Beam; N_LIFM],
    offset: MetrologyOffset,
    /// Warm start for the next call (metrology frame); `None` after `reset`.
    last: Option<[f64; 6]>,
    /// Stop when the step is below this (m, and rad × `LEVER_M`).
    pub tolerance_m: f64,
    /// Give up (error) after this many iterations.
    pub max_iterations: usize,
}

/// Weight of an angle step in the convergence test: a typical lever arm, m.
const LEVER_M: f64 = 0.1;
/// Beyond this tilt the model is outside any physical pose of the plate (and n_a → 0).
const MAX_ANGLE_RAD: f64 = 0.2;

impl Estimator {
    /// From the beam layout and the three mirror plane offsets (+x, +y, top; frame T, m) of the
    /// controller's nominal plate. Errors on non-finite geometry.
    pub fn new(layout: &SensorLayout, mirror_plane_offsets_m: [f64; 3]) -> Result<Self, String> {
        let mut beams = [Beam {
            axis: 0,
            origin: Vector3::zeros(),
            plane_m: 0.0,
        }; N_LIFM];
        for i in 0..3 {
            let [yb, zb] = layout.x_beams_yz_m[i];
            let [xb, zb2] = layout.y_beams_xz_m[i];
            let [xb3, yb3] = layout.z_beams_xy_m[i];
            beams[i] = Beam {
                axis: 0,
                origin: Vector3::new(0.0, yb, zb),
                plane_m: mirror_plane_offsets_m[0],
            };
            beams[3 + i] = Beam {
                axis: 1,
                origin: Vector3::new(xb, 0.0, zb2),
                plane_m: mirror_plane_offsets_m[1],
            };
            beams[6 + i] = Beam {
                axis: 2,
                origin: Vector3::new(xb3, yb3, 0.0),
                plane_m: mirror_plane_offsets_m[2],
            };
        }
        for (i, b) in beams.iter().enumerate() {
            if b.origin.iter().any(|v| !v.is_finite()) || !b.plane_m.is_finite() {
                return Err(format!(
                    "estimation: beam y[{}]: expected finite position and mirror plane, got {:?}, plane {}",
                    i + 1,
                    b.origin.as_slice(),
                    b.plane_m
                ));
            }
        }
        Ok(Estimator {
            beams,
            offset: MetrologyOffset::default(),
            last: None,
            tolerance_m: 1e-13,
            max_iterations: 25,
        })
    }

    /// Same geometry as a sensor system (the controller's nominal one).
    pub fn from_sensors(sensors: &Sensors) -> Result<Self, String> {
        Self::new(sensors.layout(), sensors.mirror_plane_offsets_m())
    }

    /// Sets the assumed stator–metrology offset. Errors on non-finite values.
    pub fn set_metrology_offset(&mut self, offset: MetrologyOffset) -> Result<(), String> {
        if offset.translation_m.iter().any(|v| !v.is_finite()) || !offset.rotation_z_rad.is_finite()
        {
            return Err(format!(
                "estimation: metrology offset: expected finite values, got {offset:?}"
            ));
        }
        self.offset = offset;
        Ok(())
    }

    pub fn metrology_offset(&self) -> &MetrologyOffset {
        &self.offset
    }

    /// Forgets the warm start (controller re-initialisation).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Noise-free rigid readings h(q) at pose q (metrology frame): the rigid part of
    /// `Sensors::read_exact`.
    pub fn rigid_readings(&self, q: &[f64; 6]) -> [f64; N_LIFM] {
        let r = rotation(q[3], q[4], q[5]);
        let t = Vector3::new(q[0], q[1], q[2]);
        let mut h = [0.0; N_LIFM];
        for (hi, b) in h.iter_mut().zip(&self.beams) {
            let n = r.column(b.axis);
            *hi = (b.plane_m - n.dot(&(b.origin - t))) / n[b.axis] - b.plane_m;
        }
        h
    }

    /// Readings h(q) and their exact Jacobian ∂h/∂q (9 × 6).
    pub fn readings_and_jacobian(&self, q: &[f64; 6]) -> ([f64; N_LIFM], SMatrix<f64, 9, 6>) {
        let r: Matrix3<f64> = rotation(q[3], q[4], q[5]);
        let t = Vector3::new(q[0], q[1], q[2]);
        let (sy, cy) = q[4].sin_cos();
        let (sz, cz) = q[5].sin_cos();
        let w = [
            Vector3::new(cz * cy, sz * cy, -sy),
            Vector3::new(-sz, cz, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        let mut h = [0.0; N_LIFM];
        let mut j = SMatrix::<f64, 9, 6>::zeros();
        for (i, b) in self.beams.iter().enumerate() {
            let n: Vector3<f64> = r.column(b.axis).into_owned();
            let na = n[b.axis];
            let s = (b.plane_m - n.dot(&(b.origin - t))) / na;
            h[i] = s - b.plane_m;
            let mut lever = b.origin - t;
            lever[b.axis] += s;
            let m = n.cross(&lever);
            for k in 0..3 {
                j[(i, k)] = n[k] / na;
                j[(i, 3 + k)] = -w[k].dot(&m) / na;
            }
        }
        (h, j)
    }

    /// Least-squares covariance σ²(JᵀJ)⁻¹ of the estimate at pose q for white reading noise of
    /// `noise_rms_m` (the Cramér–Rao bound for Gaussian noise). Errors if JᵀJ is singular.
    pub fn covariance(&self, q: &[f64; 6], noise_rms_m: f64) -> Result<Matrix6<f64>, String> {
        let (_, j) = self.readings_and_jacobian(q);
        let inv = (j.transpose() * j)
            .try_inverse()
            .ok_or_else(|| format!("estimation: JᵀJ singular at pose {q:?}"))?;
        Ok(inv * noise_rms_m * noise_rms_m)
    }

    /// Estimate from readings `y` (m), warm-started from the previous estimate (or the zero
    /// pose after `new`/`reset`); remembers the result. On error the warm start is kept.
    pub fn estimate(&mut self, y: &[f64; N_LIFM]) -> Result<PoseEstimate, String> {
        let start = self.last.unwrap_or([0.0; 6]);
        let e = self.estimate_from(y, &start)?;
        self.last = Some(e.q_metrology);
        Ok(e)
    }

    /// Estimate from readings `y` starting at `q0` (metrology frame); no state. The rigid fit:
    /// the plate's deformation at the beams is left in the residual (and in q̂ as far as it
    /// looks like a rigid motion).
    pub fn estimate_from(&self, y: &[f64; N_LIFM], q0: &[f64; 6]) -> Result<PoseEstimate, String> {
        self.estimate_with_modes(y, q0, &[])
    }

    /// Estimate q̂_r and the first `flex.len()` ≤ 3 modal coordinates q̂_f jointly from the
    /// whole output equation (3), y = h(q_r) + Φ_f^O q_f, by variable projection: Gauss–Newton
    /// on ‖P (y − h(q_r))‖², P the projector onto the complement of the columns of Φ_f^O,
    /// then q̂_f = (Φ_f^Oᵀ Φ_f^O)⁻¹ Φ_f^Oᵀ (y − h(q̂_r)). That is the least-squares (for white
    /// noise, maximum-likelihood) estimate of both, so a mode the rigid fit would read as a
    /// translation or tilt no longer enters q̂_r; the price is the noise of the three redundant
    /// readings now spent on the modes (`covariance_with_modes`).
    ///
    /// `flex[k][i]`: Φ_f^O of mode k at beam i (m per √kg·m, `Sensors::flexible_output_matrix`),
    /// taken as constant over the iterations: it changes with the hit points, which move by
    /// µm within a sample, so evaluate it at the warm-start pose. Errors on more than 3 modes,
    /// non-finite columns, a mode the beams cannot tell from the others or from a rigid motion
    /// (its column in the span of the rest), and everything `estimate_from` errors on.
    pub fn estimate_with_modes(
        &self,
        y: &[f64; N_LIFM],
        q0: &[f64; 6],
        flex: &[[f64; N_LIFM]],
    ) -> Result<PoseEstimate, String> {
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "estimation: reading y[{}]: expected a finite value, got {}",
                i + 1,
                y[i]
            ));
        }
        if q0.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "estimation: start pose: expected finite, got {q0:?}"
            ));
        }
        let basis = ModalBasis::new(flex)?;
        let mut q = *q0;
        let mut last_step = f64::INFINITY;
        for it in 1..=self.max_iterations {
            let (h, mut j) = self.readings_and_jacobian(&q);
            if it == 1 {
                basis.check_apart_from_rigid_motion(&j, flex, &q)?;
            }
            let full = SMatrix::<f64, 9, 1>::from_fn(|i, _| y[i] - h[i]);
            let mut res = full;
            basis.project(&mut res);
            for c in 0..6 {
                let mut col = j.column(c).into_owned();
                basis.project(&mut col);
                j.set_column(c, &col);
            }
            let jt = j.transpose();
            let normal: Matrix6<f64> = jt * j;
            let rhs: Vector6<f64> = jt * res;
            let chol = normal.cholesky().ok_or_else(|| {
                if basis.n == 0 {
                    format!("estimation: normal matrix JᵀJ not positive definite at pose {q:?} (iteration {it})")
                } else {
                    format!("estimation: the six rigid-body coordinates are not observable next to {} modes at pose {q:?} (projected JᵀJ not positive definite, iteration {it})", basis.n)
                }
            })?;
            let dq = chol.solve(&rhs);
            for (qk, d) in q.iter_mut().zip(dq.iter()) {
                *qk += d;
            }
            if q.iter().any(|v| !v.is_finite()) || q[3..].iter().any(|a| a.abs() > MAX_ANGLE_RAD) {
                return Err(format!(
                    "estimation: Gauss–Newton diverged at iteration {it}: pose {q:?} (expected finite, |angles| <= {MAX_ANGLE_RAD} rad); readings {y:?}"
                ));
            }
            let step = dq
                .iter()
                .enumerate()
                .map(|(k, d)| if k < 3 { d.abs() } else { d.abs() * LEVER_M })
                .fold(0.0, f64::max);
            last_step = step;
            if step <= self.tolerance_m {
                // Residual at the last linearisation point, one step (≤ tolerance) before q̂:
                // saves a model evaluation and differs by ~|J|·tolerance.
                let ss = res.norm_squared();
                return Ok(PoseEstimate {
                    q_metrology: q,
                    q_stator: self.offset.to_stator(&q),
                    iterations: it,
                    residual_rms_m: (ss / N_LIFM as f64).sqrt(),
                    q_flexible: basis.coordinates(&full),
                    n_modes: basis.n,
                });
            }
        }
        Err(format!(
            "estimation: Gauss–Newton did not converge in {} iterations (last step {last_step:.3e} m, tolerance {:.1e} m) at pose {q:?}",
            self.max_iterations, self.tolerance_m
        ))
    }

    /// σ² of (q̂_r, q̂_f) for white reading noise of `noise_rms_m` with the modes of `flex`
    /// estimated too: the diagonal of σ²(CᵀC)⁻¹, C = [J Φ_f^O] (9 × (6 + k)), rigid first.
    /// Errors if C has not full column rank.
    pub fn covariance_with_modes(
        &self,
        q: &[f64; 6],
        flex: &[[f64; N_LIFM]],
        noise_rms_m: f64,
    ) -> Result<Vec<f64>, String> {
        let (_, j) = self.readings_and_jacobian(q);
        let n = 6 + flex.len();
        let c = nalgebra::DMatrix::<f64>::from_fn(N_LIFM, n, |i, k| {
            if k < 6 {
                j[(i, k)]
            } else {
                flex[k - 6][i]
            }
        });
        let inv = (c.transpose() * &c)
            .try_inverse()
            .ok_or_else(|| format!("estimation: [J Φ_f] has not full column rank at pose {q:?}"))?;
        Ok((0..n)
            .map(|k| inv[(k, k)] * noise_rms_m * noise_rms_m)
            .collect())
    }
}

/// The columns of Φ_f^O made orthonormal (modified Gram–Schmidt, F = U R) for the
/// projection of `Estimator::estimate_with_modes`; on the stack.
struct ModalBasis {
    n: usize,
    u: [SMatrix<f64, 9, 1>; MAX_EST_MODES],
    /// R, upper triangular.
    r: [[f64; MAX_EST_MODES]; MAX_EST_MODES],
}

/// A column whose part outside the span of the columns before it is below this fraction of
/// its length is a mode the beams cannot tell apart.
const MODAL_COLUMN_RTOL: f64 = 1e-6;

impl ModalBasis {
    fn new(flex: &[[f64; N_LIFM]]) -> Result<Self, String> {
        if flex.len() > MAX_EST_MODES {
            return Err(format!(
                "estimation: at most {MAX_EST_MODES} modes can be estimated next to the rigid body from {N_LIFM} readings, got {}",
                flex.len()
            ));
        }
        let mut b = ModalBasis {
            n: flex.len(),
            u: [SMatrix::zeros(); MAX_EST_MODES],
            r: [[0.0; MAX_EST_MODES]; MAX_EST_MODES],
        };
        for (k, col) in flex.iter().enumerate() {
            if col.iter().any(|v| !v.is_finite()) {
                return Err(format!(
                    "estimation: Φ_f^O of mode {}: expected finite values, got {col:?}",
                    k + 1
                ));
            }
            let mut v = SMatrix::<f64, 9, 1>::from_column_slice(col);
            let len = v.norm();
            for m in 0..k {
                let c = b.u[m].dot(&v);
                b.r[m][k] = c;
                v -= b.u[m] * c;
            }
            let rest = v.norm();
            // finite: the columns were checked, the Jacobian is of a finite pose
            if rest <= MODAL_COLUMN_RTOL * len {
                return Err(format!(
                    "estimation: mode {} is invisible to the nine beams or indistinguishable from the modes before it (|Φ_f^O| = {len:.3e}, independent part {rest:.3e})",
                    k + 1
                ));
            }
            b.r[k][k] = rest;
            b.u[k] = v / rest;
        }
        Ok(b)
    }

    /// Errors if a mode's column of `flex` (the columns this basis was built from) is (to
    /// `MODAL_COLUMN_RTOL`) a combination of the rigid-body columns of `j` and the modes before
    /// it: the beams would read it as a rigid motion.
    fn check_apart_from_rigid_motion(
        &self,
        j: &SMatrix<f64, 9, 6>,
        flex: &[[f64; N_LIFM]],
        q: &[f64; 6],
    ) -> Result<(), String> {
        if self.n == 0 {
            return Ok(());
        }
        let mut basis: [SMatrix<f64, 9, 1>; 6 + MAX_EST_MODES] =
            [SMatrix::zeros(); 6 + MAX_EST_MODES];
        let mut m = 0;
        for c in 0..6 {
            let mut v = j.column(c).into_owned();
            for b in &basis[..m] {
                v -= b * b.dot(&v);
            }
            let len = v.norm();
            if len > 0.0 {
                basis[m] = v / len;
                m += 1;
            }
        }
        for (k, col) in flex.iter().enumerate() {
            let mut v = SMatrix::<f64, 9, 1>::from_column_slice(col);
            let len = v.norm();
            for b in &basis[..m] {
                v -= b * b.dot(&v);
            }
            let rest = v.norm();
            // finite: the columns were checked, the Jacobian is of a finite pose
            if rest <= MODAL_COLUMN_RTOL * len {
                return Err(format!(
                    "estimation: mode {} is not observable next to the rigid body at pose {q:?}: its deflection at the nine beams is a rigid-body motion (|Φ_f^O| = {len:.3e}, independent part {rest:.3e})",
                    k + 1
                ));
            }
            basis[m] = v / rest;
            m += 1;
        }
        Ok(())
    }

    /// v ← (I − U Uᵀ) v.
    fn project(&self, v: &mut SMatrix<f64, 9, 1>) {
        for u in &self.u[..self.n] {
            let c = u.dot(v);
            *v -= u * c;
        }
    }

    /// The least-squares coordinates R⁻¹ Uᵀ v (zero beyond n).
    fn coordinates(&self, v: &SMatrix<f64, 9, 1>) -> [f64; MAX_EST_MODES] {
        let mut q = [0.0; MAX_EST_MODES];
        for k in (0..self.n).rev() {
            let mut acc = self.u[k].dot(v);
            for (r_km, q_m) in self.r[k][k + 1..self.n].iter().zip(&q[k + 1..self.n]) {
                acc -= r_km * q_m;
            }
            q[k] = acc / self.r[k][k];
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::plate::{PlateModel, PlateSpec};
    use crate::metrology::sensors::Readings;
    use crate::rng::Rng;
    use std::sync::OnceLock;

    fn model() -> &'static PlateModel {
        static M: OnceLock<PlateModel> = OnceLock::new();
        M.get_or_init(|| {
            PlateModel::new(&PlateSpec {
                basis_degree: 8,
                ..PlateSpec::default()
            })
            .unwrap()
        })
    }

    fn sensors(noise_rms_m: f64, seed: u64) -> Sensors {
        let layout = SensorLayout {
            noise_rms_m,
            top_table_spacing_m: 0.0,
            // The default ±120 mm auxiliary grid leaves the top mirror beyond ~±40 mm of stroke
            // (and `read_exact` then errors); the nine main beams keep the default layout.
            aux_x_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
            aux_y_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
            ..SensorLayout::default()
        };
        Sensors::new(model(), layout, seed).unwrap()
    }

    fn nominal_z() -> f64 {
        let (_, zbot) = model().top_and_bottom_z_t_m();
        0.001 - zbot
    }

    /// Uniform over the stroke: ±95 mm in x, y (at ±100 mm a main beam 60 mm off-centre
    /// leaves the mirror, which ends 159.7 mm from the centre of mass), ±0.5 mm in z about
    /// levitation height, |χ|, |ψ| ≤ 1 mrad, |ζ| ≤ 10 mrad.
    fn random_pose(rng: &mut Rng) -> [f64; 6] {
        let mut u = |a: f64| a * (2.0 * rng.uniform() - 1.0);
        [
            u(0.095),
            u(0.095),
            nominal_z() + u(5e-4),
            u(1e-3),
            u(1e-3),
            u(1e-2),
        ]
    }

    fn err_m_rad(a: &[f64; 6], b: &[f64; 6]) -> (f64, f64) {
        let t = (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max);
        let r = (3..6).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max);
        (t, r)
    }

    #[test]
    fn forward_model_reads_like_the_sensors_over_the_stroke() {
        let mut s = sensors(0.0, 1);
        let est = Estimator::from_sensors(&s).unwrap();
        let mut rng = Rng::new(7);
        let nf = model().n_flexible();
        let mut r = Readings::default();
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let q = random_pose(&mut rng);
            s.read_exact(model(), &q, &vec![0.0; nf], &mut r).unwrap();
            let h = est.rigid_readings(&q);
            for (a, b) in r.y.iter().zip(&h) {
                worst = worst.max((a - b).abs());
            }
        }
        println!("worst |h − y_sensors| = {worst:.2e} m");
        assert!(worst < 1e-15, "{worst}");
    }

    #[test]
    fn jacobian_equals_central_differences_and_first_order_lever_arms_at_zero_angle() {
        let s = sensors(0.0, 1);
        let est = Estimator::from_sensors(&s).unwrap();
        let mut rng = Rng::new(3);
        for _ in 0..20 {
            let q = random_pose(&mut rng);
            let (_, j) = est.readings_and_jacobian(&q);
            for k in 0..6 {
                let hstep = if k < 3 { 1e-4 } else { 1e-5 };
                let (mut qp, mut qm) = (q, q);
                qp[k] += hstep;
                qm[k] -= hstep;
                let (hp, hm) = (est.rigid_readings(&qp), est.rigid_readings(&qm));
                for i in 0..N_LIFM {
                    let fd = (hp[i] - hm[i]) / (2.0 * hstep);
                    assert!(
                        (fd - j[(i, k)]).abs() < 1e-8,
                        "row {i} col {k}: fd {fd} vs {}",
                        j[(i, k)]
                    );
                }
            }
        }
        // At zero angles the exact Jacobian is the sensors' first-order Φ_r^O (lever arms to the
        // hit point, which at zero angle lies on the beam).
        let q = [0.03, -0.02, nominal_z(), 0.0, 0.0, 0.0];
        let (_, j) = est.readings_and_jacobian(&q);
        let lin = s.rigid_output_matrix(&q);
        for i in 0..N_LIFM {
            for k in 0..6 {
                assert!((j[(i, k)] - lin[i][k]).abs() < 1e-15, "{i},{k}");
            }
        }
    }

    #[test]
    fn noise_free_rigid_plate_is_estimated_exactly_at_200_poses_over_the_stroke() {
        let mut s = sensors(0.0, 1);
        let mut est = Estimator::from_sensors(&s).unwrap();
        let mut rng = Rng::new(11);
        let nf = model().n_flexible();
        let mut r = Readings::default();
        let (mut worst_t, mut worst_r, mut max_it_cold, mut max_it_warm) = (0.0f64, 0.0f64, 0, 0);
        for _ in 0..200 {
            let q = random_pose(&mut rng);
            s.read_exact(model(), &q, &vec![0.0; nf], &mut r).unwrap();
            // Cold: from the zero pose (closed-form small-angle first step).
            let cold = est.estimate_from(&r.y, &[0.0; 6]).unwrap();
            // Warm: from a pose one 10 kHz sample away at 1 m/s, 10 rad/s.
            let near = [
                q[0] - 1e-4,
                q[1] + 1e-4,
                q[2] - 1e-6,
                q[3] + 1e-5,
                q[4] - 1e-5,
                q[5] + 1e-3,
            ];
            let warm = est.estimate_from(&r.y, &near).unwrap();
            for e in [&cold, &warm] {
                let (t, a) = err_m_rad(&e.q_metrology, &q);
                worst_t = worst_t.max(t);
                worst_r = worst_r.max(a);
                // Residual reported one sub-tolerance (1e-13 m) step before q̂.
                assert!(e.residual_rms_m < 2e-13, "{}", e.residual_rms_m);
            }
            max_it_cold = max_it_cold.max(cold.iterations);
            max_it_warm = max_it_warm.max(warm.iterations);
            // The stateful call warm-starts from the last pose, 200 poses apart: still exact.
            let st = est.estimate(&r.y).unwrap();
            let (t, a) = err_m_rad(&st.q_metrology, &q);
            worst_t = worst_t.max(t);
            worst_r = worst_r.max(a);
        }
        println!(
            "worst error {worst_t:.2e} m, {worst_r:.2e} rad; iterations cold ≤ {max_it_cold}, warm ≤ {max_it_warm}"
        );
        assert!(
            worst_t < 1e-12 && worst_r < 1e-12,
            "{worst_t} m {worst_r} rad"
        );
    }

    #[test]
    fn with_0_3_nm_noise_the_estimate_is_unbiased_with_the_least_squares_covariance() {
        let sigma = 0.3e-9;
        let mut s = sensors(sigma, 2024);
        let mut est = Estimator::from_sensors(&s).unwrap();
        let nf = model().n_flexible();
        let q = [0.07, -0.05, nominal_z() + 2e-4, 6e-4, -8e-4, 7e-3];
        let c = est.covariance(&q, sigma).unwrap();
        let cinv = c.try_inverse().unwrap();
        let n = 4000;
        let mut r = Readings::default();
        let mut sum = Vector6::<f64>::zeros();
        let mut sum2 = Matrix6::<f64>::zeros();
        let mut mahal = 0.0;
        for k in 0..n {
            let t = k as f64 * s.layout().sample_period_s;
            s.read(model(), &q, &vec![0.0; nf], t, &mut r).unwrap();
            let e = est.estimate(&r.y).unwrap();
            let d = Vector6::from_fn(|k, _| e.q_metrology[k] - q[k]);
            sum += d;
            sum2 += d * d.transpose();
            mahal += (d.transpose() * cinv * d)[0];
        }
        let nf64 = n as f64;
        let mean = sum / nf64;
        let cov = sum2 / nf64 - mean * mean.transpose();
        let names = ["x", "y", "z", "χ", "ψ", "ζ"];
        for k in 0..6 {
            let pred = c[(k, k)].sqrt();
            let got = cov[(k, k)].sqrt();
            println!(
                "{}: σ predicted {pred:.3e}, measured {got:.3e} (ratio {:.3}), mean {:.2e} = {:.2} σ/√N",
                names[k],
                got / pred,
                mean[k],
                mean[k] / (pred / nf64.sqrt())
            );
            // Unbiased: mean within 4.5 standard errors.
            assert!(
                mean[k].abs() < 4.5 * pred / nf64.sqrt(),
                "{} bias",
                names[k]
            );
            // Efficient: variance ratio within ±5 standard errors (√(2/N) ≈ 2.2 %).
            let ratio = cov[(k, k)] / c[(k, k)];
            assert!(
                (ratio - 1.0).abs() < 5.0 * (2.0 / nf64).sqrt(),
                "{} ratio {ratio}",
                names[k]
            );
        }
        // The full covariance, correlations included: E[dᵀC⁻¹d] = 6 (χ² with 6 DOF, var 12).
        let m = mahal / nf64;
        println!(
            "mean Mahalanobis² {m:.3} (expected 6 ± {:.3})",
            (12.0 / nf64).sqrt()
        );
        assert!((m - 6.0).abs() < 5.0 * (12.0 / nf64).sqrt(), "{m}");
    }

    #[test]
    fn a_non_finite_reading_is_an_error_naming_it() {
        let s = sensors(0.0, 1);
        let mut est = Estimator::from_sensors(&s).unwrap();
        let mut y = [0.0; N_LIFM];
        y[4] = f64::NAN;
        let e = est.estimate(&y).unwrap_err();
        assert!(e.contains("y[5]") && e.contains("NaN"), "{e}");
        y[4] = 0.0;
        y[8] = f64::INFINITY;
        let e = est.estimate(&y).unwrap_err();
        assert!(e.contains("y[9]") && e.contains("inf"), "{e}");
    }

    #[test]
    fn too_few_iterations_is_an_error_naming_non_convergence() {
        let mut s = sensors(0.0, 1);
        let mut est = Estimator::from_sensors(&s).unwrap();
        est.max_iterations = 1;
        let mut r = Readings::default();
        let q = [0.09, -0.09, nominal_z(), 1e-3, -1e-3, 1e-2];
        s.read_exact(model(), &q, &vec![0.0; model().n_flexible()], &mut r)
            .unwrap();
        let e = est.estimate(&r.y).unwrap_err();
        assert!(e.contains("did not converge in 1 iterations"), "{e}");
        // Inconsistent readings far outside any pose diverge into an error, not a panic.
        est.max_iterations = 25;
        let y = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 1.0];
        let e = est.estimate(&y).unwrap_err();
        assert!(e.contains("estimation"), "{e}");
    }

    #[test]
    fn metrology_offset_moves_the_stator_pose_exactly_and_round_trips() {
        let s = sensors(0.0, 1);
        let mut est = Estimator::from_sensors(&s).unwrap();
        let off = MetrologyOffset {
            translation_m: [1e-4, -1e-4, 2e-5],
            rotation_z_rad: 5e-5,
        };
        est.set_metrology_offset(off).unwrap();
        let q_m = [0.08, -0.03, nominal_z(), 4e-4, -2e-4, 3e-3];
        let y = est.rigid_readings(&q_m);
        let e = est.estimate(&y).unwrap();
        // Plate orientation in C is R_z(γ)·R(χ, ψ, ζ); its position is R_z(γ)t + d.
        let rc = rotation(0.0, 0.0, off.rotation_z_rad) * rotation(q_m[3], q_m[4], q_m[5]);
        let re = rotation(e.q_stator[3], e.q_stator[4], e.q_stator[5]);
        assert!((rc - re).abs().max() < 1e-15);
        let tc = rotation(0.0, 0.0, off.rotation_z_rad) * Vector3::new(q_m[0], q_m[1], q_m[2])
            + Vector3::from(off.translation_m);
        for k in 0..3 {
            assert!((e.q_stator[k] - tc[k]).abs() < 1e-15);
        }
        let (t, a) = err_m_rad(&off.to_metrology(&e.q_stator), &e.q_metrology);
        assert!(t < 1e-16 && a < 1e-16);
        // Without an offset the two frames coincide.
        est.set_metrology_offset(MetrologyOffset::default())
            .unwrap();
        let e = est.estimate(&y).unwrap();
        assert_eq!(e.q_stator, e.q_metrology);
        assert!(est
            .set_metrology_offset(MetrologyOffset {
                rotation_z_rad: f64::NAN,
                ..off
            })
            .is_err());
    }

    /// Sensors of the same beams with surface tables (what `flexible_output_matrix` needs) and
    /// the same shrunk auxiliary grid.
    fn tabled_sensors() -> Sensors {
        let layout = SensorLayout {
            top_table_spacing_m: SensorLayout::default().top_table_spacing_m,
            ..sensors(0.0, 1).layout().clone()
        };
        Sensors::new(model(), layout, 1).unwrap()
    }

    #[test]
    fn modes_estimated_next_to_the_pose_leave_it_exact_where_the_rigid_fit_is_pulled_off() {
        let mut exact = sensors(0.0, 1);
        let mut tabled = tabled_sensors();
        let est = Estimator::from_sensors(&exact).unwrap();
        let nf = model().n_flexible();
        let mut rng = Rng::new(5);
        let mut r = Readings::default();
        let (mut rigid_worst, mut modal_worst, mut qf_worst) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..50 {
            let q = random_pose(&mut rng);
            // Modes 1 and 2 at up to 20 um (modal), the size Exp. 2 drives mode 1 to; the rest 0.
            let mut qf = vec![0.0; nf];
            qf[0] = 2e-5 * (2.0 * rng.uniform() - 1.0);
            qf[1] = 2e-5 * (2.0 * rng.uniform() - 1.0);
            exact.read_exact(model(), &q, &qf, &mut r).unwrap();
            let rigid = est.estimate_from(&r.y, &q).unwrap();
            let mut flex = [[0.0; N_LIFM]; 2];
            tabled.flexible_output_matrix(&q, &mut flex).unwrap();
            let modal = est.estimate_with_modes(&r.y, &q, &flex).unwrap();
            assert_eq!((rigid.n_modes, modal.n_modes), (0, 2));
            rigid_worst = rigid_worst.max(err_m_rad(&rigid.q_metrology, &q).0);
            modal_worst = modal_worst.max(err_m_rad(&modal.q_metrology, &q).0);
            for (est, truth) in modal.q_flexible[..2].iter().zip(&qf) {
                qf_worst = qf_worst.max((est - truth).abs());
            }
            assert_eq!(modal.q_flexible[2], 0.0);
        }
        println!(
            "worst translation error: rigid fit {rigid_worst:.3e} m, with modes 1-2 {modal_worst:.3e} m; worst |q̂_f − q_f| {qf_worst:.3e}"
        );
        // The rigid fit reads the deflection as motion (~1e-7 m); the joint fit is exact to the
        // tables' interpolation (~1e-6 of the deflection).
        assert!(rigid_worst > 1e-8, "{rigid_worst}");
        assert!(modal_worst < 1e-11, "{modal_worst}");
        assert!(qf_worst < 1e-9, "{qf_worst}");
    }

    #[test]
    fn modal_estimation_refuses_what_the_beams_cannot_tell_apart() {
        let s = sensors(0.0, 1);
        let mut tabled = tabled_sensors();
        let est = Estimator::from_sensors(&s).unwrap();
        let q = [0.02, -0.01, nominal_z(), 0.0, 0.0, 0.0];
        let y = est.rigid_readings(&q);
        let mut flex = [[0.0; N_LIFM]; 4];
        tabled.flexible_output_matrix(&q, &mut flex).unwrap();
        let e = est.estimate_with_modes(&y, &q, &flex).unwrap_err();
        assert!(e.contains("at most 3 modes"), "{e}");
        // A mode whose deflection at the beams is a rigid motion: z translation.
        let mut as_z = [[0.0; N_LIFM]; 1];
        as_z[0][6..9].copy_from_slice(&[1e-1; 3]);
        let e = est.estimate_with_modes(&y, &q, &as_z).unwrap_err();
        assert!(
            e.contains("mode 1 is not observable next to the rigid body"),
            "{e}"
        );
        let e = est
            .estimate_with_modes(&y, &q, &[flex[0], flex[0]])
            .unwrap_err();
        assert!(e.contains("mode 2 is invisible"), "{e}");
        let mut nan = [flex[0]];
        nan[0][4] = f64::NAN;
        let e = est.estimate_with_modes(&y, &q, &nan).unwrap_err();
        assert!(e.contains("mode 1: expected finite"), "{e}");
        // Noise cost of the redundancy spent on the modes (printed for docs/controller.md §6).
        for n in 0..=3 {
            let var = est.covariance_with_modes(&q, &flex[..n], 0.3e-9).unwrap();
            let sd: Vec<String> = var
                .iter()
                .map(|v| format!("{:.3}", v.sqrt() * 1e9))
                .collect();
            println!("{n} modes: σ (nm, nrad, then modal ×1e9) {}", sd.join(" "));
        }
        // What the rigid fit reads as z per unit of mode 1 (m per √kg·m) along the motion
        // experiment's line (docs/controller.md §6).
        for x in [-0.05, 0.0, 0.05] {
            let qm = [x, -0.02, nominal_z(), 0.0, 0.0, 0.0];
            let mut f1 = [[0.0; N_LIFM]; 1];
            tabled.flexible_output_matrix(&qm, &mut f1).unwrap();
            let (_, j) = est.readings_and_jacobian(&qm);
            let jt = j.transpose();
            let dz = ((jt * j).try_inverse().unwrap()
                * jt
                * SMatrix::<f64, 9, 1>::from_column_slice(&f1[0]))[2];
            println!("rigid fit at x = {x} m, y = -0.02 m: z {dz:+.4} m per unit of mode 1");
        }
    }
}
