//! Commutation solver: the currents that realise a wrench and modal-force demand (paper
//! Section II-C and III; docs/design.md §4).
//!
//! - Rigid body, (5)–(6): min ‖i‖² subject to Ŵ = M̂^r i, i = M̂^{r†} Ŵ.
//! - Overactuated, (10)–(12): min ‖i‖² subject to [Ŵ; F̂_f] = Γ̂_ext i with
//!   Γ̂_ext = [M̂^r; S_f Φ̂_f^{I⊤} M̂^M], i = Γ̂_ext^† [Ŵ; F̂_f], valid under the rank
//!   condition (11), rank Γ̂_ext = n_r + n_f^I.
//! - Overactuation feedforward, (13): the demand correction −[Ŵ_d; F̂_f,d] = −Γ̂_d i_d of the
//!   coil taken out of the commutation.
//!
//! (5)–(6) is (10)–(12) without modal rows, so one solver serves both. It never forms an
//! inverse. The rows of Γ̂ are first scaled to unit 2-norm (D Γ̂; the constraint set, hence
//! the minimum-norm solution, does not change, but forces in N/A, torques in N·m/A and modal
//! forces become comparable for the rank decision). Then:
//!
//! - fast path, every sample: Cholesky G = (DΓ̂)(DΓ̂)ᵀ = RᵀR, i = (DΓ̂)ᵀ R⁻¹R⁻ᵀ D d (two
//!   triangular solves). Singular values of D Γ̂ are those of R. First two bounds that need no
//!   iteration, σ_min ≥ 1/‖R⁻¹‖_F and σ_max ≤ √(max row sum of |G|); only when they do not
//!   already keep clear of the band below are σ_min estimated by inverse iteration and σ_max
//!   by power iteration on R, warm-started from the last solve that needed them.
//!   Squaring the condition number is harmless here: the path is only taken when the
//!   estimated σ_min/σ_max exceeds 1000·`rcond_min` (1e-3 by default), where the relative
//!   error of the currents is about ε·(σ_max/σ_min)² < 1e-9.
//! - otherwise: Householder QR (D Γ̂)ᵀ = Q R (no squaring), and faer's SVD of the r × r R
//!   gives the exact σ and decides the rank condition (11): deficient when
//!   σ_min ≤ `rcond_min`·σ_max. If it holds, i = Q R⁻ᵀ D d; if not, the currents are the
//!   minimum-norm least-squares solution of D(Γ̂ i − d) from that SVD (singular values below
//!   the threshold dropped), and the status says so.
//!
//! The kernels are our own, not faer's: for 39 × 10, faer's general blocked QR took about
//! 10 µs and its SVD of the 10 × 10 R about 24 µs on the test machine, against a budget of
//! 10 µs for the whole controller step; faer's SVD remains for the rare exact path.
//!
//! All memory is allocated in [`MinNormSolver::new`]; a solve allocates nothing.
//! Units: currents in A; Γ̂ rows in N/A, N·m/A and modal force per ampere.

// Index loops over several small arrays at once read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors};
use faer::{Mat, MatRef, Par};

/// Number of rigid-body rows n_r of Γ̂_ext (force and torque).
pub const N_RIGID: usize = 6;

/// Default threshold on σ_min/σ_max of the row-scaled Γ̂ below which the rank condition (11)
/// counts as failed. A working layout has about 0.1 (docs/design.md §3.2); at 1e-6 the
/// minimum-norm currents would be a million times the well-conditioned ones.
pub const RCOND_MIN_DEFAULT: f64 = 1e-6;

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolveStatus {
    /// Rank condition (11) failed: the currents are the minimum-norm least-squares ones and
    /// do not deliver the demand exactly.
    pub rank_deficient: bool,
    /// Smallest and largest singular value of the row-scaled Γ̂ (rows of unit 2-norm), so
    /// σ_min/σ_max is its reciprocal condition number: exact (faer's SVD) on the exact path;
    /// on the fast path a lower bound of σ_min and an upper bound of σ_max (within √r and
    /// r^¼ of them) when those keep the ratio clear of the band, else the iterative estimates
    /// (an upper bound of σ_min and a lower bound of σ_max, to about 1e-9).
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
    /// A = (D Γ̂)ᵀ of the active coils, column-major with leading dimension `max_cols`
    /// (column k = scaled row k of Γ̂); overwritten by R (on and above the diagonal).
    a: Vec<f64>,
    /// Householder vectors u_k (column-major, leading dimension `max_cols`, entries k..n).
    house: Vec<f64>,
    /// β_k of H_k = I − β_k u_k u_kᵀ.
    beta: Vec<f64>,
    /// Row scales D (1/‖row‖).
    scale: Vec<f64>,
    /// Column of Γ̂ for each active coil.
    active: Vec<usize>,
    /// n-vector that Q acts on.
    work_n: Vec<f64>,
    /// Cholesky factor R of the Gram matrix (upper, leading dimension `max_rows`).
    gram: Vec<f64>,
    /// r-vectors: iteration vectors (kept between solves as warm starts) and scratch.
    x_min: Vec<f64>,
    x_max: Vec<f64>,
    tmp_r: Vec<f64>,
    tmp_r2: Vec<f64>,
    /// Exact SVD of R, only when the estimates come near the threshold.
    r_mat: Mat<f64>,
    s: Mat<f64>,
    u: Mat<f64>,
    v: Mat<f64>,
    mem: MemBuffer,
}

impl Clone for MinNormSolver {
    /// A fresh workspace of the same capacity and threshold (the buffers hold nothing but
    /// warm starts between solves).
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

/// Estimates within this factor of the threshold trigger the exact SVD.
const EXACT_SVD_MARGIN: f64 = 1e3;

/// Cap of the power iterations. Warm-started they stop after a few (relative change
/// ≤ 1e-9); a cold start on a matrix whose two smallest singular values are close can need
/// a hundred.
const MAX_ITER: usize = 300;

impl MinNormSolver {
    /// Workspace for up to `max_rows` rows (6 + n_f^I) and `max_cols` coils (40).
    pub fn new(max_rows: usize, max_cols: usize) -> MinNormSolver {
        let max_rows = max_rows.max(1);
        let max_cols = max_cols.max(max_rows);
        let req = svd_scratch::<f64>(
            max_rows,
            max_rows,
            ComputeSvdVectors::Full,
            ComputeSvdVectors::Full,
            Par::Seq,
            Default::default(),
        )
        .or(svd_scratch::<f64>(
            max_rows,
            max_rows,
            ComputeSvdVectors::No,
            ComputeSvdVectors::No,
            Par::Seq,
            Default::default(),
        ));
        // Start vectors of the power iterations: not orthogonal to anything in particular.
        let start: Vec<f64> = (0..max_rows)
            .map(|k| 1.0 + 0.37 * ((k * 7919) % 13) as f64)
            .collect();
        MinNormSolver {
            max_rows,
            max_cols,
            rcond_min: RCOND_MIN_DEFAULT,
            a: vec![0.0; max_cols * max_rows],
            house: vec![0.0; max_cols * max_rows],
            beta: vec![0.0; max_rows],
            scale: vec![0.0; max_rows],
            active: vec![0; max_cols],
            work_n: vec![0.0; max_cols],
            gram: vec![0.0; max_rows * max_rows],
            x_min: start.clone(),
            x_max: start,
            tmp_r: vec![0.0; max_rows],
            tmp_r2: vec![0.0; max_rows],
            r_mat: Mat::zeros(max_rows, max_rows),
            s: Mat::zeros(max_rows, 1),
            u: Mat::zeros(max_rows, max_rows),
            v: Mat::zeros(max_rows, max_rows),
            mem: MemBuffer::new(req),
        }
    }

    /// Minimum-norm currents for Γ̂ i = d: `gamma` is r × n (all coils, one column each),
    /// `removed` a coil left out of the commutation (its current is set to 0 here; the caller
    /// drives it with i_d), `demand` the r-vector d, `currents` the n-vector written.
    ///
    /// Compiled for AVX when the CPU has it (chosen at run time): the dot products' four
    /// partial sums are then one 256-bit register; the same operations in the same order and
    /// no fused multiply-add, so the currents are bit-identical to the SSE2 build (tested).
    pub fn solve(
        &mut self,
        gamma: MatRef<'_, f64>,
        removed: Option<usize>,
        demand: &[f64],
        currents: &mut [f64],
    ) -> Result<SolveStatus, String> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            return unsafe { self.solve_avx(gamma, removed, demand, currents) };
        }
        self.solve_baseline(gamma, removed, demand, currents)
    }

    /// [`Self::solve_baseline`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn solve_avx(
        &mut self,
        gamma: MatRef<'_, f64>,
        removed: Option<usize>,
        demand: &[f64],
        currents: &mut [f64],
    ) -> Result<SolveStatus, String> {
        self.solve_baseline(gamma, removed, demand, currents)
    }

    /// [`Self::solve`] in the baseline instruction set (SSE2 on x86_64); inlined into the AVX
    /// copy with the kernels of the fast path.
    #[inline(always)]
    fn solve_baseline(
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

        // A = (D Γ̂)ᵀ: column k is row k of Γ̂ over the active coils, scaled to unit norm.
        // Read Γ̂ column by column (contiguous in a column-major faer matrix): element-wise
        // indexing of a MatRef cost about as much as the whole factorisation.
        let ld = self.max_cols;
        for (j, &c) in self.active[..na].iter().enumerate() {
            let col = gamma.col(c);
            match col.try_as_col_major() {
                Some(cm) => {
                    for (k, &g) in cm.as_slice().iter().enumerate() {
                        self.a[k * ld + j] = g;
                    }
                }
                None => {
                    for k in 0..r {
                        self.a[k * ld + j] = gamma[(k, c)];
                    }
                }
            }
        }
        for k in 0..r {
            let col = &mut self.a[k * ld..k * ld + na];
            let ss = dot(col, col);
            if !ss.is_finite() {
                return Err(format!(
                    "commutation: Γ̂ row {k}: expected finite entries, got NaN or ∞"
                ));
            }
            let s = if ss > 0.0 { 1.0 / ss.sqrt() } else { 1.0 };
            self.scale[k] = s;
            col.iter_mut().for_each(|g| *g *= s);
        }

        // Fast path: Cholesky of the Gram matrix G = (DΓ̂)(DΓ̂)ᵀ = RᵀR. Its R has the same
        // singular values as D Γ̂ to a relative accuracy of about ε(σ_max/σ_min)², below 1e-9
        // wherever the estimates keep clear of the suspicious band (σ_min/σ_max > 1e-3).
        let chol_ok = gram_cholesky(
            &self.a,
            ld,
            na,
            r,
            &mut self.gram,
            self.max_rows,
            &mut self.tmp_r2,
        );
        let (smin_est, smax_est) = if chol_ok {
            // First the bounds (≈ r³/6 operations, no iteration): when they already keep
            // clear of the band, the iterative estimates could only have agreed (they lie
            // between the bounds and the true values), so they are not computed.
            let (lo, hi) =
                sigma_bounds(&self.gram, self.max_rows, r, &self.tmp_r2, &mut self.tmp_r);
            if lo > EXACT_SVD_MARGIN * self.rcond_min * hi.max(1.0) {
                (lo, hi)
            } else {
                sigma_estimates(
                    &self.gram,
                    self.max_rows,
                    r,
                    &mut self.x_min,
                    &mut self.x_max,
                    &mut self.tmp_r,
                    &mut self.tmp_r2,
                )
            }
        } else {
            (0.0, 1.0)
        };
        // σ_max ≥ 1 because every row has unit norm, so the estimate is floored there.
        let smax_est = smax_est.max(1.0);
        let suspicious =
            smin_est.is_nan() || smin_est <= EXACT_SVD_MARGIN * self.rcond_min * smax_est;
        if !suspicious {
            // RᵀR y = D d, i = (DΓ̂)ᵀ y.
            for k in 0..r {
                self.tmp_r[k] = demand[k] * self.scale[k];
            }
            solve_rt(&self.gram, self.max_rows, r, &mut self.tmp_r);
            solve_r(&self.gram, self.max_rows, r, &mut self.tmp_r);
            // Contiguous axpys into the active-coil vector, then one scatter.
            let w = &mut self.work_n[..na];
            w.iter_mut().for_each(|v| *v = 0.0);
            for k in 0..r {
                let y = self.tmp_r[k];
                for (v, &g) in w.iter_mut().zip(&self.a[k * ld..k * ld + na]) {
                    *v += g * y;
                }
            }
            currents.iter_mut().for_each(|c| *c = 0.0);
            for (&c, &v) in self.active[..na].iter().zip(w.iter()) {
                currents[c] = v;
            }
            return Ok(SolveStatus {
                rank_deficient: false,
                sigma_min: smin_est,
                sigma_max: smax_est,
                rank: r,
            });
        }

        // Near or past the rank limit: Householder QR (D Γ̂)ᵀ = Q R, which does not square
        // the condition number, and the exact SVD of R decides (11).
        householder_qr(&mut self.a, &mut self.house, &mut self.beta, ld, na, r);
        self.exact_svd(r, false)?;
        let sigma_max = self.s[(0, 0)];
        let sigma_min = self.s[(r - 1, 0)];
        let deficient = sigma_min.is_nan() || sigma_min <= self.rcond_min * sigma_max;

        self.work_n[..na].iter_mut().for_each(|v| *v = 0.0);
        let mut rank = r;
        if !deficient {
            // Rᵀ y = D d, then i = Q [y; 0].
            for k in 0..r {
                self.tmp_r[k] = demand[k] * self.scale[k];
            }
            solve_rt(&self.a, ld, r, &mut self.tmp_r);
            self.work_n[..r].copy_from_slice(&self.tmp_r[..r]);
        } else {
            // Minimum-norm least squares: R = U Σ Vᵀ, D Γ̂ = V Σ Uᵀ Qᵀ, so
            // i = Q U Σ⁺ Vᵀ D d, with σ ≤ rcond_min·σ_max treated as zero.
            self.exact_svd(r, true)?;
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
                self.work_n[k] = y;
            }
        }
        apply_q(&self.house, &self.beta, ld, na, r, &mut self.work_n[..na]);
        currents.iter_mut().for_each(|c| *c = 0.0);
        for (j, &c) in self.active[..na].iter().enumerate() {
            currents[c] = self.work_n[j];
        }
        Ok(SolveStatus {
            rank_deficient: deficient,
            sigma_min,
            sigma_max,
            rank,
        })
    }

    /// Singular values (and with `vectors`, U and V) of R, by faer's SVD.
    fn exact_svd(&mut self, r: usize, vectors: bool) -> Result<(), String> {
        let ld = self.max_cols;
        for j in 0..r {
            for i in 0..r {
                self.r_mat[(i, j)] = if i <= j { self.a[j * ld + i] } else { 0.0 };
            }
        }
        let stack = MemStack::new(&mut self.mem);
        let rr = self.r_mat.as_ref().submatrix(0, 0, r, r);
        let s = self.s.as_mut().submatrix_mut(0, 0, r, 1);
        let (u, v) = if vectors {
            (
                Some(self.u.as_mut().submatrix_mut(0, 0, r, r)),
                Some(self.v.as_mut().submatrix_mut(0, 0, r, r)),
            )
        } else {
            (None, None)
        };
        svd(
            rr,
            s.col_mut(0).as_diagonal_mut(),
            u,
            v,
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|e| format!("commutation: SVD of R did not converge: {e:?}"))
    }
}

/// σ_min by inverse iteration and σ_max by power iteration on RᵀR (R upper triangular,
/// `rb[j·ld + i]`, i ≤ j), warm-started from `x_min`, `x_max` (the previous solve's vectors:
/// the pose moves little between samples). The inverse iteration's estimate 1/‖R⁻ᵀx‖ is an
/// upper bound of σ_min that converges from above, fastest exactly when σ_min is far below the
/// next singular value, i.e. when the rank condition is in danger.
#[inline(always)]
fn sigma_estimates(
    rb: &[f64],
    ld: usize,
    r: usize,
    x_min: &mut [f64],
    x_max: &mut [f64],
    tmp: &mut [f64],
    tmp2: &mut [f64],
) -> (f64, f64) {
    // σ_min
    let x = &mut x_min[..r];
    normalise(x);
    let mut est = f64::INFINITY;
    for _ in 0..MAX_ITER {
        tmp[..r].copy_from_slice(x);
        let ok = solve_rt(rb, ld, r, tmp);
        let ny = norm(&tmp[..r]);
        if !ok || !ny.is_finite() || ny == 0.0 {
            est = 0.0;
            break;
        }
        let new = 1.0 / ny;
        solve_r(rb, ld, r, tmp);
        x.copy_from_slice(&tmp[..r]);
        if !normalise(x) {
            est = 0.0;
            break;
        }
        let done = (est - new).abs() <= 1e-9 * new;
        est = new;
        if done {
            break;
        }
    }
    if est == 0.0 || !est.is_finite() {
        // Restart from the fixed vector next time.
        for (k, v) in x.iter_mut().enumerate() {
            *v = 1.0 + 0.37 * ((k * 7919) % 13) as f64;
        }
    }
    // σ_max
    let x = &mut x_max[..r];
    normalise(x);
    let mut smax = 0.0;
    for _ in 0..MAX_ITER {
        mul_r(rb, ld, r, x, tmp2);
        mul_rt(rb, ld, r, tmp2, tmp);
        let new = norm(&tmp2[..r]);
        x.copy_from_slice(&tmp[..r]);
        if !normalise(x) {
            break;
        }
        let done = (smax - new).abs() <= 1e-9 * new;
        smax = new;
        if done {
            break;
        }
    }
    (est, smax)
}

/// Bounds on the extreme singular values of D Γ̂ from its Gram factor R (`rb`, as in
/// [`sigma_estimates`]) and the absolute row sums of G = RᵀR (`row_abs`, from
/// [`gram_cholesky`]), up to rounding: σ_min ≥ 1/‖R⁻¹‖_F (‖R⁻¹‖_F² = Σ_k 1/σ_k², so the
/// bound is within √r of σ_min, and close to it when σ_min is well below the others) and
/// σ_max ≤ √(max_i Σ_j |G_ij|) (Gershgorin: λ_max(G) = σ_max²; within r^¼ of σ_max).
/// ‖R⁻¹‖_F from the r forward substitutions Rᵀ y = e_k (y_i = 0 for i < k). A zero or
/// non-finite pivot gives σ_min ≥ 0.
#[inline(always)]
fn sigma_bounds(rb: &[f64], ld: usize, r: usize, row_abs: &[f64], y: &mut [f64]) -> (f64, f64) {
    let mut fro2 = 0.0;
    for k in 0..r {
        for i in k..r {
            let col = &rb[i * ld..i * ld + i + 1];
            let mut s = if i == k { 1.0 } else { 0.0 };
            for m in k..i {
                s -= col[m] * y[m];
            }
            y[i] = s / col[i];
            fro2 += y[i] * y[i];
        }
    }
    let lo = 1.0 / fro2.sqrt();
    let lo = if lo.is_finite() { lo } else { 0.0 };
    let hi = row_abs[..r].iter().fold(0.0f64, |a, v| a.max(*v)).sqrt();
    (lo, hi)
}

/// Cholesky factor of G = AᵀA for the n × r column-major `a` (its columns are the scaled
/// rows of Γ̂), written as the upper triangular R with RᵀR = G into `rb` (leading dimension
/// `ldr`), and the absolute row sums Σ_j |G_ij| into `row_abs` (for [`sigma_bounds`]). False
/// when a pivot is not positive and finite (numerically singular G).
#[inline(always)]
fn gram_cholesky(
    a: &[f64],
    ld: usize,
    n: usize,
    r: usize,
    rb: &mut [f64],
    ldr: usize,
    row_abs: &mut [f64],
) -> bool {
    row_abs[..r].iter_mut().for_each(|v| *v = 0.0);
    for j in 0..r {
        let aj = &a[j * ld..j * ld + n];
        for i in 0..=j {
            let g = dot(&a[i * ld..i * ld + n], aj);
            row_abs[j] += g.abs();
            if i < j {
                row_abs[i] += g.abs();
            }
            // R_ij = (G_ij − Σ_{k<i} R_ki R_kj) / R_ii, R_jj = sqrt(G_jj − Σ_{k<j} R_kj²).
            let s = g - dot(&rb[i * ldr..i * ldr + i], &rb[j * ldr..j * ldr + i]);
            if i < j {
                rb[j * ldr + i] = s / rb[i * ldr + i];
            } else {
                if !(s.is_finite() && s > 0.0) {
                    return false;
                }
                rb[j * ldr + j] = s.sqrt();
            }
        }
    }
    true
}

/// Dot product with four independent partial sums, so that the compiler can keep them in
/// SIMD lanes (a single running sum is a serial dependency chain); the QR's cost is mostly
/// these 30-element dot products.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (p, q) in (&mut ca).zip(&mut cb) {
        acc[0] += p[0] * q[0];
        acc[1] += p[1] * q[1];
        acc[2] += p[2] * q[2];
        acc[3] += p[3] * q[3];
    }
    let mut tail = 0.0;
    for (p, q) in ca.remainder().iter().zip(cb.remainder()) {
        tail += p * q;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

#[inline(always)]
fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Scales `x` to unit norm; false when it is zero or not finite.
#[inline(always)]
fn normalise(x: &mut [f64]) -> bool {
    let n = norm(x);
    if n > 0.0 && n.is_finite() {
        x.iter_mut().for_each(|v| *v /= n);
        true
    } else {
        false
    }
}

/// Householder QR of the n × r column-major `a` (leading dimension `ld`, n ≥ r) in place:
/// R on and above the diagonal, u_k in `house` (entries k..n of column k) and β_k, with
/// Q = H_0 ⋯ H_{r−1}, H_k = I − β_k u_k u_kᵀ. Unblocked: for 39 × 10 this is several times
/// faster than faer's general blocked kernel (measured, docs/controller.md).
fn householder_qr(
    a: &mut [f64],
    house: &mut [f64],
    beta: &mut [f64],
    ld: usize,
    n: usize,
    r: usize,
) {
    for k in 0..r {
        let (head, tail) = a.split_at_mut((k + 1) * ld);
        let colk = &mut head[k * ld..k * ld + n];
        let x0 = colk[k];
        let sigma = dot(&colk[k + 1..n], &colk[k + 1..n]);
        let u = &mut house[k * ld..k * ld + n];
        if sigma == 0.0 && x0 >= 0.0 {
            // Already upper triangular in this column: H_k = I.
            beta[k] = 0.0;
            u[k..n].iter_mut().for_each(|v| *v = 0.0);
            continue;
        }
        let nx = (x0 * x0 + sigma).sqrt();
        let alpha = if x0 >= 0.0 { -nx } else { nx };
        u[k] = x0 - alpha;
        u[k + 1..n].copy_from_slice(&colk[k + 1..n]);
        // uᵀu = 2α(α − x0), so 2/(uᵀu) = 1/(α(α − x0)).
        let b = 1.0 / (alpha * (alpha - x0));
        beta[k] = b;
        colk[k] = alpha;
        colk[k + 1..n].iter_mut().for_each(|v| *v = 0.0);
        for j in k + 1..r {
            let colj = &mut tail[(j - k - 1) * ld..(j - k - 1) * ld + n];
            let w = dot(&u[k..n], &colj[k..n]);
            let f = b * w;
            for (c, p) in colj[k..n].iter_mut().zip(&u[k..n]) {
                *c -= f * p;
            }
        }
    }
}

/// y ← Q y = H_0 ⋯ H_{r−1} y for the n-vector y.
fn apply_q(house: &[f64], beta: &[f64], ld: usize, n: usize, r: usize, y: &mut [f64]) {
    for k in (0..r).rev() {
        let u = &house[k * ld + k..k * ld + n];
        let w = dot(u, &y[k..n]);
        let f = beta[k] * w;
        for (c, p) in y[k..n].iter_mut().zip(u) {
            *c -= f * p;
        }
    }
}

/// Solves Rᵀ y = b in place (forward substitution; R_{ij} = a[j·ld + i], i ≤ j). False if a
/// diagonal entry is zero.
#[inline(always)]
fn solve_rt(a: &[f64], ld: usize, r: usize, b: &mut [f64]) -> bool {
    for i in 0..r {
        let col = &a[i * ld..i * ld + i + 1];
        let mut s = b[i];
        for k in 0..i {
            s -= col[k] * b[k];
        }
        if col[i] == 0.0 {
            return false;
        }
        b[i] = s / col[i];
    }
    true
}

/// Solves R y = b in place (back substitution).
#[inline(always)]
fn solve_r(a: &[f64], ld: usize, r: usize, b: &mut [f64]) -> bool {
    for i in (0..r).rev() {
        let d = a[i * ld + i];
        if d == 0.0 {
            return false;
        }
        let yi = b[i] / d;
        b[i] = yi;
        let col = &a[i * ld..i * ld + i];
        for k in 0..i {
            b[k] -= col[k] * yi;
        }
    }
    true
}

/// out = R x.
#[inline(always)]
fn mul_r(a: &[f64], ld: usize, r: usize, x: &[f64], out: &mut [f64]) {
    out[..r].iter_mut().for_each(|v| *v = 0.0);
    for j in 0..r {
        let col = &a[j * ld..j * ld + j + 1];
        for i in 0..=j {
            out[i] += col[i] * x[j];
        }
    }
}

/// out = Rᵀ x.
#[inline(always)]
fn mul_rt(a: &[f64], ld: usize, r: usize, x: &[f64], out: &mut [f64]) {
    for j in 0..r {
        let col = &a[j * ld..j * ld + j + 1];
        out[j] = col.iter().zip(&x[..=j]).map(|(p, q)| p * q).sum();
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
        check_minimum_norm(MinNormSolver::new(10, 40));
    }

    /// The same through the QR + SVD path: a threshold so high that every (well-conditioned,
    /// σ ratio ≈ 0.1–0.5) matrix lands in the band where the exact SVD decides.
    #[test]
    fn qr_path_currents_deliver_the_demand_and_are_minimum_norm() {
        let mut solver = MinNormSolver::new(10, 40);
        solver.rcond_min = 1e-2;
        check_minimum_norm(solver);
    }

    fn check_minimum_norm(mut solver: MinNormSolver) {
        let mut rng = Rng::new(6);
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

    /// A mode no coil can drive (all-zero modal row) fails (11): flagged with σ_min = 0 and
    /// rank 9, and the least-squares currents still deliver every other row exactly.
    #[test]
    fn unreachable_mode_is_flagged_and_the_rest_still_delivered() {
        let mut rng = Rng::new(8);
        let mut gamma = random_gamma(&mut rng, 10, 40);
        for c in 0..40 {
            gamma[(8, c)] = 0.0;
        }
        let d: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
        let mut i = vec![0.0; 40];
        let mut solver = MinNormSolver::new(10, 40);
        let st = solver.solve(gamma.as_ref(), Some(0), &d, &mut i).unwrap();
        assert!(st.rank_deficient);
        assert_eq!(st.rank, 9);
        assert!(st.sigma_min.abs() < 1e-14, "{}", st.sigma_min);
        let g = to_na(gamma.as_ref());
        let delivered = g * nalgebra::DVector::from_column_slice(&i);
        for k in (0..10).filter(|&k| k != 8) {
            assert!(
                (delivered[k] - d[k]).abs() < 1e-9 * d[k].abs().max(1.0),
                "row {k}"
            );
        }
        assert_eq!(delivered[8], 0.0);
    }

    /// The rank decision (11) sits exactly at σ_min/σ_max = rcond_min: just above it the
    /// demand is met exactly, just below it the status is deficient.
    #[test]
    fn rank_decision_switches_at_the_threshold() {
        let mut rng = Rng::new(21);
        let mut gamma = random_gamma(&mut rng, 10, 40);
        for c in 0..40 {
            gamma[(9, c)] = 0.3 * gamma[(1, c)] + 0.7 * gamma[(8, c)] + 1e-7 * rng.normal();
        }
        let mut g = to_na(gamma.as_ref());
        for r in 0..10 {
            let s = 1.0 / g.row(r).norm();
            g.row_mut(r).scale_mut(s);
        }
        let sv = g.transpose().svd(false, false).singular_values;
        let ratio = sv.min() / sv.max();
        assert!(ratio > 1e-9 && ratio < 1e-5, "{ratio}");
        let d: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
        let mut i = vec![0.0; 40];
        let mut solver = MinNormSolver::new(10, 40);
        solver.rcond_min = 0.99 * ratio;
        let st = solver.solve(gamma.as_ref(), None, &d, &mut i).unwrap();
        assert!(!st.rank_deficient);
        assert!(residual_rel(gamma.as_ref(), &i, &d) < 1e-6);
        assert!((st.sigma_min / sv.min() - 1.0).abs() < 1e-6);
        solver.rcond_min = 1.01 * ratio;
        let st = solver.solve(gamma.as_ref(), None, &d, &mut i).unwrap();
        assert!(st.rank_deficient);
        assert_eq!(st.rank, 9);
    }

    /// Bounds that do not clear the band hand over to the iterative estimates, which decide as
    /// before: with rcond_min just above what the bounds can certify, the estimates (nearer
    /// the true σ) still keep the fast path, and the currents are those of the cheap decision.
    #[test]
    fn inconclusive_bounds_fall_back_to_the_estimates() {
        let mut rng = Rng::new(4);
        let gamma = random_gamma(&mut rng, 10, 40);
        let d: Vec<f64> = (0..10).map(|k| 0.5 + 0.1 * k as f64).collect();
        let mut cheap = MinNormSolver::new(10, 40);
        let mut i_cheap = vec![0.0; 40];
        let st = cheap
            .solve(gamma.as_ref(), Some(4), &d, &mut i_cheap)
            .unwrap();
        let bounds_ratio = st.sigma_min / st.sigma_max;
        let mut fallback = MinNormSolver::new(10, 40);
        fallback.rcond_min = 1.01 * bounds_ratio / EXACT_SVD_MARGIN;
        let x_before = fallback.x_min.clone();
        let mut i_fallback = vec![0.0; 40];
        let sf = fallback
            .solve(gamma.as_ref(), Some(4), &d, &mut i_fallback)
            .unwrap();
        assert_ne!(fallback.x_min, x_before, "the estimates ran");
        assert!(!sf.rank_deficient);
        assert!(sf.sigma_min / sf.sigma_max > EXACT_SVD_MARGIN * fallback.rcond_min);
        assert!(sf.sigma_min >= st.sigma_min && sf.sigma_max <= st.sigma_max);
        assert_eq!(i_cheap, i_fallback);
    }

    /// The AVX build of the solve gives exactly the SSE2 one, currents and status, on the fast
    /// path (well-conditioned, warm-started along a drift) and on the exact path (a matrix
    /// near the rank limit): the currents do not depend on the CPU.
    #[test]
    fn avx_solve_is_bit_identical_to_the_baseline() {
        #[cfg(target_arch = "x86_64")]
        {
            if !std::arch::is_x86_feature_detected!("avx") {
                println!("no AVX on this CPU: nothing to compare");
                return;
            }
            let mut rng = Rng::new(7);
            let (mut base, mut avx) = (MinNormSolver::new(10, 40), MinNormSolver::new(10, 40));
            let g0 = random_gamma(&mut rng, 10, 40);
            let drift = random_gamma(&mut rng, 10, 40);
            let d: Vec<f64> = (0..10).map(|k| 1.0 + 0.1 * k as f64).collect();
            let (mut ib, mut ia) = (vec![0.0; 40], vec![0.0; 40]);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for step in 0..40 {
                let t = step as f64 * 0.01;
                let mut gamma = Mat::from_fn(10, 40, |r, c| g0[(r, c)] + t * drift[(r, c)]);
                if step >= 30 {
                    // rows 8 and 9 nearly parallel: the exact QR + SVD path
                    for c in 0..40 {
                        gamma[(9, c)] = gamma[(8, c)] * (1.0 + 1e-9 * (step as f64) * c as f64);
                    }
                }
                let sb = base
                    .solve_baseline(gamma.as_ref(), Some(4), &d, &mut ib)
                    .unwrap();
                // SAFETY: AVX detected above.
                let sa = unsafe { avx.solve_avx(gamma.as_ref(), Some(4), &d, &mut ia) }.unwrap();
                assert_eq!(bits(&ib), bits(&ia), "currents at step {step}");
                assert_eq!(sb.rank_deficient, sa.rank_deficient);
                assert_eq!(sb.rank, sa.rank);
                assert_eq!(
                    sb.sigma_min.to_bits(),
                    sa.sigma_min.to_bits(),
                    "σ_min at step {step}"
                );
                assert_eq!(
                    sb.sigma_max.to_bits(),
                    sa.sigma_max.to_bits(),
                    "σ_max at step {step}"
                );
            }
        }
    }

    /// Without the exact SVD: the bounds of a well-conditioned Γ̂ bracket nalgebra's singular
    /// values within their factors (√r, r^¼) and decide the fast path alone; the iterative
    /// estimates on the same R agree with the SVD to 1e-6, from a cold start and along a
    /// sequence of slowly changing Γ̂ (warm starts).
    #[test]
    fn well_conditioned_sigma_bounds_and_estimates_match_svd() {
        let mut rng = Rng::new(2);
        let mut solver = MinNormSolver::new(10, 40);
        let base = random_gamma(&mut rng, 10, 40);
        let drift = random_gamma(&mut rng, 10, 40);
        let d = vec![1.0; 10];
        let mut i = vec![0.0; 40];
        let start: Vec<f64> = (0..10)
            .map(|k| 1.0 + 0.37 * ((k * 7919) % 13) as f64)
            .collect();
        let (mut x_min, mut x_max) = (start.clone(), start);
        let (mut t1, mut t2) = (vec![0.0; 10], vec![0.0; 10]);
        let mut worst: f64 = 0.0;
        let mut loosest: f64 = 1.0;
        for step in 0..20 {
            let t = step as f64 * 0.01;
            let gamma = Mat::from_fn(10, 40, |r, c| base[(r, c)] + t * drift[(r, c)]);
            let x_before = solver.x_min.clone();
            let st = solver.solve(gamma.as_ref(), Some(4), &d, &mut i).unwrap();
            let cols: Vec<usize> = (0..40).filter(|&c| c != 4).collect();
            let mut g = DMatrix::from_fn(10, 39, |r, j| gamma[(r, cols[j])]);
            for r in 0..10 {
                let s = 1.0 / g.row(r).norm();
                g.row_mut(r).scale_mut(s);
            }
            let sv = g.transpose().svd(false, false).singular_values;
            // the bounds: lower of σ_min, upper of σ_max (up to rounding), within their factors
            assert!(!st.rank_deficient);
            assert!(st.sigma_min <= sv.min() * (1.0 + 1e-12));
            assert!(st.sigma_min >= sv.min() / 10f64.sqrt() * (1.0 - 1e-12));
            assert!(st.sigma_max >= sv.max() * (1.0 - 1e-12));
            assert!(st.sigma_max <= sv.max() * 10f64.powf(0.25) * (1.0 + 1e-12));
            loosest = loosest.min((st.sigma_min / st.sigma_max) / (sv.min() / sv.max()));
            // no iteration ran: the warm start is untouched
            assert_eq!(solver.x_min, x_before, "step {step}");
            // the estimates on the same factor R
            let (smin, smax) = sigma_estimates(
                &solver.gram,
                10,
                10,
                &mut x_min,
                &mut x_max,
                &mut t1,
                &mut t2,
            );
            // Upper bound of σ_min, lower bound of σ_max (up to rounding).
            assert!(smin >= sv.min() * (1.0 - 1e-12));
            assert!(smax <= sv.max() * (1.0 + 1e-12));
            worst = worst
                .max((smin / sv.min() - 1.0).abs())
                .max((smax / sv.max() - 1.0).abs());
        }
        println!("bounds' ratio σ_min/σ_max at worst {loosest:.3} of the true one");
        assert!(
            worst < 1e-6,
            "worst relative error of the σ estimates {worst}"
        );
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
