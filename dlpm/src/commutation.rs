//! Commutation solver: the currents that realise a wrench and modal-force demand (paper
//! Section II-C and III; DESIGN.md §4).
//!
//! - Rigid body, (5)–(6): min ‖i‖² subject to Ŵ = M̂^r i, i = M̂^{r†} Ŵ.
//! - Overactuated, (10)–(12): min ‖i‖² subject to [Ŵ; F̂_f] = Γ̂_ext i with
//!   Γ̂_ext = [M̂^r; S_f Φ̂_f^{I⊤} M̂^M], i = Γ̂_ext^† [Ŵ; F̂_f], valid under the rank
//!   condition (11), rank Γ̂_ext = n_r + n_f^I.
//! - Overactuation feedforward, (13): the demand correction −[Ŵ_d; F̂_f,d] = −Γ̂_d i_d of the
//!   coil taken out of the commutation.
//!
//! (5)–(6) is (10)–(12) without modal rows, so one solver serves both. It never forms an
//! inverse: the rows of Γ̂ are first scaled to unit 2-norm (D Γ̂; the constraint set, hence
//! the minimum-norm solution, does not change, but forces in N/A, torques in N·m/A and modal
//! forces become comparable for the rank decision), then (D Γ̂)ᵀ = Q R by Householder QR
//! (faer), and i = Q R^{-⊤} D d by one triangular solve and one application of Q.
//! The singular values of D Γ̂ are those of the small r × r factor R; their extremes decide
//! the rank condition (11): rank deficient when σ_min ≤ `rcond_min`·σ_max. Then the currents
//! are the minimum-norm least-squares solution of D(Γ̂ i − d) from the SVD of R (singular
//! values below the threshold dropped), and the status says so.
//!
//! All memory is allocated in [`MinNormSolver::new`]; a solve allocates nothing.
//! Units: currents in A; Γ̂ rows in N/A, N·m/A and modal force per ampere.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_left_in_place_scratch,
    apply_block_householder_sequence_on_the_left_in_place_with_conj,
};
use faer::linalg::qr::no_pivoting::factor::{qr_in_place, qr_in_place_scratch};
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Conj, Mat, MatRef, Par};

/// Number of rigid-body rows n_r of Γ̂_ext (force and torque).
pub const N_RIGID: usize = 6;

/// Default threshold on σ_min/σ_max of the row-scaled Γ̂ below which the rank condition (11)
/// counts as failed. A working layout has about 0.1 (DESIGN.md §3.2); at 1e-6 the
/// minimum-norm currents would be a million times the well-conditioned ones.
pub const RCOND_MIN_DEFAULT: f64 = 1e-6;

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolveStatus {
    /// Rank condition (11) failed: the currents are the minimum-norm least-squares ones and
    /// do not deliver the demand exactly.
    pub rank_deficient: bool,
    /// Smallest and largest singular value of the row-scaled Γ̂ (rows of unit 2-norm), so
    /// σ_min/σ_max is its reciprocal condition number.
    pub sigma_min: f64,
    pub sigma_max: f64,
    /// Numerical rank used (= number of rows when not deficient).
    pub rank: usize,
}

/// Minimum-norm solver for Γ̂ i = d with a workspace sized once for at most `max_rows` rows
/// and `max_cols` coils.
pub struct MinNormSolver {
    max_rows: usize,
    max_cols: usize,
    /// σ_min/σ_max threshold of the rank condition (11).
    pub rcond_min: f64,
    block_size: usize,
    /// (D Γ̂)ᵀ of the active coils, overwritten by its QR factors (max_cols × max_rows).
    at: Mat<f64>,
    /// Householder block factors.
    hh: Mat<f64>,
    /// Row scales D (1/‖row‖).
    scale: Vec<f64>,
    /// Column of Γ̂ for each active coil.
    active: Vec<usize>,
    /// Right-hand side: r entries, then the n-vector Q acts on.
    work_n: Mat<f64>,
    /// R (r × r, zero below the diagonal) and its SVD.
    r: Mat<f64>,
    s: Mat<f64>,
    u: Mat<f64>,
    v: Mat<f64>,
    tmp_r: Vec<f64>,
    mem: MemBuffer,
}

impl Clone for MinNormSolver {
    /// A fresh workspace of the same capacity and threshold (the buffers hold no state
    /// between solves).
    fn clone(&self) -> Self {
        let mut c = MinNormSolver::new(self.max_rows, self.max_cols);
        c.rcond_min = self.rcond_min;
        c
    }
}

impl std::fmt::Debug for MinNormSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MinNormSolver")
            .field("max_rows", &self.max_rows)
            .field("max_cols", &self.max_cols)
            .field("rcond_min", &self.rcond_min)
            .finish()
    }
}

impl MinNormSolver {
    /// Workspace for up to `max_rows` rows (6 + n_f^I) and `max_cols` coils (40).
    pub fn new(max_rows: usize, max_cols: usize) -> MinNormSolver {
        let max_rows = max_rows.max(1);
        let max_cols = max_cols.max(max_rows);
        let block_size = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(
            max_cols, max_rows,
        )
        .max(1);
        let par = Par::Seq;
        let req = StackReq::any_of(&[
            qr_in_place_scratch::<f64>(max_cols, max_rows, block_size, par, Default::default()),
            apply_block_householder_sequence_on_the_left_in_place_scratch::<f64>(
                max_cols, block_size, 1,
            ),
            svd_scratch::<f64>(
                max_rows,
                max_rows,
                ComputeSvdVectors::Full,
                ComputeSvdVectors::Full,
                par,
                Default::default(),
            ),
            svd_scratch::<f64>(
                max_rows,
                max_rows,
                ComputeSvdVectors::No,
                ComputeSvdVectors::No,
                par,
                Default::default(),
            ),
        ]);
        MinNormSolver {
            max_rows,
            max_cols,
            rcond_min: RCOND_MIN_DEFAULT,
            block_size,
            at: Mat::zeros(max_cols, max_rows),
            hh: Mat::zeros(block_size, max_rows),
            scale: vec![0.0; max_rows],
            active: vec![0; max_cols],
            work_n: Mat::zeros(max_cols, 1),
            r: Mat::zeros(max_rows, max_rows),
            s: Mat::zeros(max_rows, 1),
            u: Mat::zeros(max_rows, max_rows),
            v: Mat::zeros(max_rows, max_rows),
            tmp_r: vec![0.0; max_rows],
            mem: MemBuffer::new(req),
        }
    }

    /// Minimum-norm currents for Γ̂ i = d: `gamma` is r × n (all coils, one column each),
    /// `removed` a coil left out of the commutation (its current is set to 0 here; the caller
    /// drives it with i_d), `demand` the r-vector d, `currents` the n-vector written.
    pub fn solve(
        &mut self,
        gamma: MatRef<'_, f64>,
        removed: Option<usize>,
        demand: &[f64],
        currents: &mut [f64],
    ) -> Result<SolveStatus, String> {
        let (r, n) = (gamma.nrows(), gamma.ncols());
        if r == 0 || r > self.max_rows {
            return Err(format!(
                "commutation: Γ̂ rows: expected 1..={}, got {r}",
                self.max_rows
            ));
        }
        if n > self.max_cols {
            return Err(format!(
                "commutation: Γ̂ columns: expected ≤ {}, got {n}",
                self.max_cols
            ));
        }
        if demand.len() != r {
            return Err(format!(
                "commutation: demand length: expected {r} (rows of Γ̂), got {}",
                demand.len()
            ));
        }
        if currents.len() != n {
            return Err(format!(
                "commutation: currents length: expected {n} (columns of Γ̂), got {}",
                currents.len()
            ));
        }
        if let Some(c) = removed {
            if c >= n {
                return Err(format!(
                    "commutation: removed coil: expected column 0..{n}, got {c}"
                ));
            }
        }
        let mut na = 0;
        for c in 0..n {
            if Some(c) != removed {
                self.active[na] = c;
                na += 1;
            }
        }
        if na < r {
            return Err(format!(
                "commutation: active coils: expected ≥ {r} (rows, rank condition (11)), got {na}"
            ));
        }
        if !demand.iter().all(|d| d.is_finite()) {
            return Err("commutation: demand: expected finite values, got NaN or ∞".into());
        }

        // Row scaling and transposed copy of the active columns.
        for k in 0..r {
            let mut ss = 0.0;
            for &c in &self.active[..na] {
                let g = gamma[(k, c)];
                ss += g * g;
            }
            if !ss.is_finite() {
                return Err(format!(
                    "commutation: Γ̂ row {k}: expected finite entries, got NaN or ∞"
                ));
            }
            self.scale[k] = if ss > 0.0 { 1.0 / ss.sqrt() } else { 1.0 };
        }
        for (j, &c) in self.active[..na].iter().enumerate() {
            for k in 0..r {
                self.at[(j, k)] = gamma[(k, c)] * self.scale[k];
            }
        }

        let par = Par::Seq;
        let bs = self.block_size.min(r);
        {
            let stack = MemStack::new(&mut self.mem);
            qr_in_place(
                self.at.as_mut().submatrix_mut(0, 0, na, r),
                self.hh.as_mut().submatrix_mut(0, 0, bs, r),
                par,
                stack,
                Default::default(),
            );
        }

        // Singular values of R = those of D Γ̂.
        for j in 0..r {
            for i in 0..r {
                self.r[(i, j)] = if i <= j { self.at[(i, j)] } else { 0.0 };
            }
        }
        {
            let stack = MemStack::new(&mut self.mem);
            let rr = self.r.as_ref().submatrix(0, 0, r, r);
            let s = self.s.as_mut().submatrix_mut(0, 0, r, 1);
            svd(
                rr,
                s.col_mut(0).as_diagonal_mut(),
                None,
                None,
                par,
                stack,
                Default::default(),
            )
            .map_err(|e| format!("commutation: SVD of R did not converge: {e:?}"))?;
        }
        let sigma_max = self.s[(0, 0)];
        let sigma_min = self.s[(r - 1, 0)];
        let deficient = !(sigma_min > self.rcond_min * sigma_max);

        // Scaled demand into the top of the n-vector.
        for v in self.work_n.as_mut().col_mut(0).iter_mut() {
            *v = 0.0;
        }
        let mut rank = r;
        if !deficient {
            for k in 0..r {
                self.work_n[(k, 0)] = demand[k] * self.scale[k];
            }
            // Rᵀ y = D d (Rᵀ is the lower triangle of the transposed factor).
            let rt = self.at.as_ref().submatrix(0, 0, r, r).transpose();
            solve_lower_triangular_in_place(
                rt,
                self.work_n.as_mut().submatrix_mut(0, 0, r, 1),
                par,
            );
        } else {
            // Minimum-norm least squares: R = U Σ Vᵀ, D Γ̂ = V Σ Uᵀ Qᵀ, so
            // i = Q U Σ⁺ Vᵀ D d, with σ ≤ rcond_min·σ_max treated as zero.
            {
                let stack = MemStack::new(&mut self.mem);
                let rr = self.r.as_ref().submatrix(0, 0, r, r);
                let s = self.s.as_mut().submatrix_mut(0, 0, r, 1);
                svd(
                    rr,
                    s.col_mut(0).as_diagonal_mut(),
                    Some(self.u.as_mut().submatrix_mut(0, 0, r, r)),
                    Some(self.v.as_mut().submatrix_mut(0, 0, r, r)),
                    par,
                    stack,
                    Default::default(),
                )
                .map_err(|e| format!("commutation: SVD of R did not converge: {e:?}"))?;
            }
            let cut = self.rcond_min * sigma_max;
            rank = 0;
            for m in 0..r {
                let sm = self.s[(m, 0)];
                let mut c = 0.0;
                if sm > cut {
                    rank += 1;
                    for k in 0..r {
                        c += self.v[(k, m)] * demand[k] * self.scale[k];
                    }
                    c /= sm;
                }
                self.tmp_r[m] = c;
            }
            for k in 0..r {
                let mut y = 0.0;
                for m in 0..r {
                    y += self.u[(k, m)] * self.tmp_r[m];
                }
                self.work_n[(k, 0)] = y;
            }
        }
        {
            let stack = MemStack::new(&mut self.mem);
            apply_block_householder_sequence_on_the_left_in_place_with_conj(
                self.at.as_ref().submatrix(0, 0, na, r),
                self.hh.as_ref().submatrix(0, 0, bs, r),
                Conj::No,
                self.work_n.as_mut().submatrix_mut(0, 0, na, 1),
                par,
                stack,
            );
        }
        currents.iter_mut().for_each(|c| *c = 0.0);
        for (j, &c) in self.active[..na].iter().enumerate() {
            currents[c] = self.work_n[(j, 0)];
        }
        Ok(SolveStatus {
            rank_deficient: deficient,
            sigma_min,
            sigma_max,
            rank,
        })
    }
}

/// Overactuated commutation (10)–(12): `gamma_ext` is Γ̂_ext (6 wrench rows, then the
/// S_f-selected modal rows; one column per coil), `demand` = [Ŵ; F̂_f].
pub fn overactuated(
    solver: &mut MinNormSolver,
    gamma_ext: MatRef<'_, f64>,
    removed: Option<usize>,
    demand: &[f64],
    currents: &mut [f64],
) -> Result<SolveStatus, String> {
    if gamma_ext.nrows() < N_RIGID {
        return Err(format!(
            "commutation: Γ̂_ext rows: expected ≥ {N_RIGID} (wrench rows first), got {}",
            gamma_ext.nrows()
        ));
    }
    solver.solve(gamma_ext, removed, demand, currents)
}

/// Rigid-body commutation (5)–(6): only the 6 wrench rows of `gamma_ext` (M̂^r) are used;
/// `wrench` = Ŵ.
pub fn rigid_body(
    solver: &mut MinNormSolver,
    gamma_ext: MatRef<'_, f64>,
    removed: Option<usize>,
    wrench: &[f64],
    currents: &mut [f64],
) -> Result<SolveStatus, String> {
    if gamma_ext.nrows() < N_RIGID {
        return Err(format!(
            "commutation: M̂^r rows: expected ≥ {N_RIGID}, got {}",
            gamma_ext.nrows()
        ));
    }
    let m_r = gamma_ext.subrows(0, N_RIGID);
    solver.solve(m_r, removed, wrench, currents)
}

/// Overactuation feedforward (13): adds −Γ̂_d i_d to `demand`, where Γ̂_d is column `coil`
/// of Γ̂_ext (same rows as the demand) and `i_d` (A) the disturbance current on that coil.
pub fn add_disturbance_feedforward(
    gamma_ext: MatRef<'_, f64>,
    coil: usize,
    i_d: f64,
    demand: &mut [f64],
) -> Result<(), String> {
    if coil >= gamma_ext.ncols() {
        return Err(format!(
            "commutation: disturbance coil: expected column 0..{}, got {coil}",
            gamma_ext.ncols()
        ));
    }
    if demand.len() != gamma_ext.nrows() {
        return Err(format!(
            "commutation: demand length: expected {} (rows of Γ̂_ext), got {}",
            gamma_ext.nrows(),
            demand.len()
        ));
    }
    for (k, d) in demand.iter_mut().enumerate() {
        *d -= gamma_ext[(k, coil)] * i_d;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use nalgebra::DMatrix;

    fn random_gamma(rng: &mut Rng, r: usize, n: usize) -> Mat<f64> {
        // Rows with the spread of units of a real Γ̂_ext: forces ~6 N/A, torques ~0.6 N·m/A,
        // modal forces ~0.05 per A.
        let row_scale = |k: usize| match k {
            0..=2 => 6.0,
            3..=5 => 0.6,
            _ => 0.05,
        };
        Mat::from_fn(r, n, |i, _| rng.normal() * row_scale(i))
    }

    fn to_na(m: MatRef<'_, f64>) -> DMatrix<f64> {
        DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
    }

    /// Independent reference: nalgebra's SVD pseudo-inverse of Γ̂ without the removed column.
    fn pinv_solution(
        gamma: MatRef<'_, f64>,
        removed: Option<usize>,
        d: &[f64],
        row_scale: bool,
    ) -> Vec<f64> {
        let n = gamma.ncols();
        let cols: Vec<usize> = (0..n).filter(|&c| Some(c) != removed).collect();
        let mut g = DMatrix::from_fn(gamma.nrows(), cols.len(), |i, j| gamma[(i, cols[j])]);
        let mut dv = nalgebra::DVector::from_column_slice(d);
        if row_scale {
            for i in 0..g.nrows() {
                let s = 1.0 / g.row(i).norm();
                g.row_mut(i).scale_mut(s);
                dv[i] *= s;
            }
        }
        // SVD of the tall Γ̂ᵀ = U Σ Vᵀ, so Γ̂^† = U Σ⁺ Vᵀ (nalgebra's wide-matrix SVD and
        // `pseudo_inverse` were seen to stop at a 1e-4 residual on these matrices).
        let svd = g
            .transpose()
            .try_svd(true, true, 1e-15, 0)
            .expect("reference SVD converges");
        let (u, v_t, sv) = (svd.u.unwrap(), svd.v_t.unwrap(), svd.singular_values);
        let tol = RCOND_MIN_DEFAULT * sv.max();
        let mut c = v_t * dv; // Vᵀ d  (Γ̂ᵀ = U Σ Vᵀ ⇒ V is r × r)
        for k in 0..c.len() {
            c[k] = if sv[k] > tol { c[k] / sv[k] } else { 0.0 };
        }
        let x = u * c;
        let mut out = vec![0.0; n];
        for (j, &c) in cols.iter().enumerate() {
            out[c] = x[j];
        }
        out
    }

    fn residual_rel(gamma: MatRef<'_, f64>, i: &[f64], d: &[f64]) -> f64 {
        let g = to_na(gamma);
        let iv = nalgebra::DVector::from_column_slice(i);
        let dv = nalgebra::DVector::from_column_slice(d);
        (g * iv - &dv).norm() / dv.norm()
    }

    #[test]
    fn overactuated_currents_deliver_the_demand_and_are_minimum_norm() {
        let mut rng = Rng::new(6);
        let mut solver = MinNormSolver::new(10, 40);
        let mut currents = vec![0.0; 40];
        for trial in 0..50 {
            let nf = trial % 5; // 0..4 modal rows: includes the rigid-body case.
            let r = N_RIGID + nf;
            let gamma = random_gamma(&mut rng, r, 40);
            let removed = if trial % 7 == 0 {
                None
            } else {
                Some((rng.uniform() * 40.0) as usize)
            };
            let d: Vec<f64> = (0..r).map(|_| 10.0 * rng.normal()).collect();
            let st = overactuated(&mut solver, gamma.as_ref(), removed, &d, &mut currents).unwrap();
            assert!(!st.rank_deficient);
            assert_eq!(st.rank, r);
            assert!(
                residual_rel(gamma.as_ref(), &currents, &d) < 1e-9,
                "trial {trial}"
            );
            if let Some(c) = removed {
                assert_eq!(currents[c], 0.0);
            }
            let reference = pinv_solution(gamma.as_ref(), removed, &d, false);
            assert!(residual_rel(gamma.as_ref(), &reference, &d) < 1e-12);
            let err: f64 = currents
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            let norm: f64 = reference.iter().map(|a| a * a).sum::<f64>().sqrt();
            let inorm: f64 = currents.iter().map(|a| a * a).sum::<f64>().sqrt();
            assert!(
                err < 1e-9 * norm,
                "trial {trial}: {err} vs {norm}, |i| = {inorm}, ref residual {}, removed {removed:?}",
                residual_rel(gamma.as_ref(), &reference, &d)
            );
        }
    }

    #[test]
    fn rigid_body_commutation_uses_only_the_wrench_rows() {
        let mut rng = Rng::new(5);
        let mut solver = MinNormSolver::new(10, 40);
        let gamma = random_gamma(&mut rng, 10, 40);
        let w: Vec<f64> = (0..6).map(|_| rng.normal()).collect();
        let mut i = vec![0.0; 40];
        let st = rigid_body(&mut solver, gamma.as_ref(), Some(3), &w, &mut i).unwrap();
        assert!(!st.rank_deficient);
        let m_r = gamma.as_ref().subrows(0, 6);
        assert!(residual_rel(m_r, &i, &w) < 1e-9);
        let reference = pinv_solution(m_r, Some(3), &w, false);
        for (a, b) in i.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-9 * reference.iter().map(|x| x.abs()).fold(0.0, f64::max));
        }
        // The modal forces it produces are generally not zero (paper, after (9)).
        let fmod = to_na(gamma.as_ref().subrows(6, 4)) * nalgebra::DVector::from_column_slice(&i);
        assert!(fmod.norm() > 1e-3);
    }

    #[test]
    fn rank_deficiency_is_flagged_with_the_smallest_singular_value() {
        let mut rng = Rng::new(11);
        let mut solver = MinNormSolver::new(10, 40);
        let mut gamma = random_gamma(&mut rng, 10, 40);
        // Modal row 9 a combination of rows 0 and 7 (plus 1e-9 noise): rank 9 numerically.
        for c in 0..40 {
            gamma[(9, c)] = 0.02 * gamma[(0, c)] - 0.7 * gamma[(7, c)] + 1e-12 * rng.normal();
        }
        let d: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
        let mut i = vec![0.0; 40];
        let st = overactuated(&mut solver, gamma.as_ref(), Some(17), &d, &mut i).unwrap();
        assert!(st.rank_deficient);
        assert_eq!(st.rank, 9);
        // σ_min of the row-scaled Γ̂ without coil 17, from nalgebra's SVD.
        let cols: Vec<usize> = (0..40).filter(|&c| c != 17).collect();
        let mut g = DMatrix::from_fn(10, 39, |r, j| gamma[(r, cols[j])]);
        for r in 0..10 {
            let s = 1.0 / g.row(r).norm();
            g.row_mut(r).scale_mut(s);
        }
        let sv = g.svd(false, false).singular_values;
        let (smin, smax) = (sv.min(), sv.max());
        assert!((st.sigma_max - smax).abs() < 1e-12 * smax);
        assert!(
            (st.sigma_min - smin).abs() < 1e-3 * smin + 1e-15,
            "{} vs {smin}",
            st.sigma_min
        );
        assert!(smin < 1e-10);
        // Best least-squares currents: equal to the (row-scaled) pseudo-inverse solution.
        let reference = pinv_solution(gamma.as_ref(), Some(17), &d, true);
        let norm: f64 = reference.iter().map(|a| a * a).sum::<f64>().sqrt();
        for (a, b) in i.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-8 * norm, "{a} vs {b}");
        }
        assert_eq!(i[17], 0.0);
    }

    #[test]
    fn well_conditioned_sigma_min_matches_svd() {
        let mut rng = Rng::new(2);
        let mut solver = MinNormSolver::new(10, 40);
        let gamma = random_gamma(&mut rng, 10, 40);
        let d = vec![1.0; 10];
        let mut i = vec![0.0; 40];
        let st = solver.solve(gamma.as_ref(), None, &d, &mut i).unwrap();
        let mut g = to_na(gamma.as_ref());
        for r in 0..10 {
            let s = 1.0 / g.row(r).norm();
            g.row_mut(r).scale_mut(s);
        }
        let sv = g.svd(false, false).singular_values;
        assert!((st.sigma_min - sv.min()).abs() < 1e-12);
        assert!((st.sigma_max - sv.max()).abs() < 1e-12);
    }

    #[test]
    fn disturbance_feedforward_cancels_the_disturbance_coil() {
        // With the correction −Γ̂_d i_d added, the commutated currents plus i_d on the
        // disturbance coil deliver exactly the original demand (13).
        let mut rng = Rng::new(13);
        let mut solver = MinNormSolver::new(10, 40);
        let gamma = random_gamma(&mut rng, 10, 40);
        let d0: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
        let (coil, i_d) = (22, 0.3);
        let mut d = d0.clone();
        add_disturbance_feedforward(gamma.as_ref(), coil, i_d, &mut d).unwrap();
        let mut i = vec![0.0; 40];
        overactuated(&mut solver, gamma.as_ref(), Some(coil), &d, &mut i).unwrap();
        i[coil] = i_d;
        assert!(residual_rel(gamma.as_ref(), &i, &d0) < 1e-9);
    }

    #[test]
    fn bad_shapes_are_errors() {
        let mut solver = MinNormSolver::new(10, 40);
        let g = Mat::<f64>::zeros(10, 40);
        let mut i = vec![0.0; 40];
        assert!(solver
            .solve(g.as_ref(), None, &[0.0; 9], &mut i)
            .unwrap_err()
            .contains("demand"));
        assert!(solver
            .solve(g.as_ref(), Some(40), &[0.0; 10], &mut i)
            .unwrap_err()
            .contains("removed"));
        let big = Mat::<f64>::zeros(11, 40);
        assert!(solver
            .solve(big.as_ref(), None, &[0.0; 11], &mut i)
            .unwrap_err()
            .contains("rows"));
        let mut g = Mat::<f64>::zeros(10, 40);
        g[(3, 3)] = f64::NAN;
        assert!(solver
            .solve(g.as_ref(), None, &[0.0; 10], &mut i)
            .unwrap_err()
            .contains("row 3"));
        let mut d = vec![0.0; 10];
        assert!(add_disturbance_feedforward(g.as_ref(), 41, 1.0, &mut d).is_err());
    }
}
