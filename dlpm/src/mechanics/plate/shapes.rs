//! Mode shapes of the plate at body points: Φ_f^I at the magnet centres (eq. (9)), Φ_f^O at the
//! interferometer hit points (eq. (3)), slopes, modal forces, and the Hermite tables of the top
//! surface and side mirrors that the interferometers read fast.

use super::*;
use crate::shared::{fnv1a64, Shared};
use faer::Mat;
use std::sync::Arc;

impl PlateModel {
    /// Displacement (x, y, z) of every flexible mode at a body point p (frame T), per unit modal
    /// coordinate: the rows of Φ_f^O (3) or, at a magnet centre, of Φ_f^I (9). Points over the
    /// planform use the plate kinematics at their depth (in-plane motion −z·∂w/∂x, −z·∂w/∂y);
    /// points beyond an edge (side mirrors) are carried by a rigid lever from the edge.
    /// `out` must have n_f entries.
    pub fn mode_displacements(&self, p: [f64; 3], out: &mut [[f64; 3]]) {
        let mut c = [0.0; MAX_MODES];
        for d in 0..3 {
            self.mode_component(p, d, &mut c);
            for (o, v) in out.iter_mut().zip(&c[..self.n_flexible()]) {
                o[d] = *v;
            }
        }
    }

    /// One component (axis 0, 1, 2 = x, y, z) of every mode's displacement at body point p
    /// (frame T): what an interferometer along that axis sees. `out` needs n_f entries. Same
    /// kinematics as [`Self::mode_displacements`], but only the partial derivatives this
    /// component needs: d_x = u0 − z w_x − θ_z s_y, d_y = v0 − z w_y + θ_z s_x,
    /// d_z = w + w_x s_x + w_y s_y, θ_z = (∂v0/∂x − ∂u0/∂y)/2, (s_x, s_y) the offset beyond the
    /// planform's edge.
    pub fn mode_component(&self, p: [f64; 3], axis: usize, out: &mut [f64]) {
        let g = &self.grid;
        let xe = p[0].clamp(g.xc - g.half_a, g.xc + g.half_a);
        let ye = p[1].clamp(g.yc - g.half_b, g.yc + g.half_b);
        let (sx, sy, z) = (p[0] - xe, p[1] - ye, p[2]);
        let mut lx = [[0.0; MAX_BASIS]; 2];
        let mut ly = [[0.0; MAX_BASIS]; 2];
        legendre_into(g.p, g.xi(xe), 1.0 / g.half_a, &mut lx);
        legendre_into(g.p, g.eta(ye), 1.0 / g.half_b, &mut ly);
        let nf = self.n_flexible();
        let out = &mut out[..nf];
        out.iter_mut().for_each(|v| *v = 0.0);
        // (field, x-derivative order, y-derivative order, factor)
        let terms: [(usize, usize, usize, f64); 4] = match axis {
            0 => [
                (U, 0, 0, 1.0),
                (W, 1, 0, -z),
                (V, 1, 0, -0.5 * sy),
                (U, 0, 1, 0.5 * sy),
            ],
            1 => [
                (V, 0, 0, 1.0),
                (W, 0, 1, -z),
                (V, 1, 0, 0.5 * sx),
                (U, 0, 1, -0.5 * sx),
            ],
            _ => [(W, 0, 0, 1.0), (W, 1, 0, sx), (W, 0, 1, sy), (W, 0, 0, 0.0)],
        };
        for (field, i, j, factor) in terms {
            if factor != 0.0 {
                self.accumulate(field, &lx[i], &ly[j], factor, out);
            }
        }
    }

    /// out[k] += factor · Σ_mn c_k[field][m][n]·px[m]·py[n] for every mode k, as two passes of
    /// long contiguous AXPYs (first over m on rows of length (p+1)·n_f, then over n).
    #[inline]
    pub(super) fn accumulate(
        &self,
        field: usize,
        px: &[f64; MAX_BASIS],
        py: &[f64; MAX_BASIS],
        factor: f64,
        out: &mut [f64],
    ) {
        let nb = self.grid.nb;
        let nf = out.len();
        let len = nb * nf;
        let base = field * nb * len;
        let mut t = [0.0; MAX_BASIS * MAX_MODES];
        let t = &mut t[..len];
        for (m, pxm) in px.iter().enumerate().take(nb) {
            let row = &self.coeffs[base + m * len..base + (m + 1) * len];
            for (tj, cj) in t.iter_mut().zip(row) {
                *tj += pxm * cj;
            }
        }
        for (n, tn) in t.chunks_exact(nf).enumerate() {
            let b = factor * py[n];
            for (o, v) in out.iter_mut().zip(tn) {
                *o += b * v;
            }
        }
    }

    /// Slopes (∂w/∂x, ∂w/∂y) of every flexible mode at planform point (x, y) of frame T, rad per
    /// unit modal coordinate.
    pub fn mode_slopes(&self, x: f64, y: f64, out: &mut [[f64; 2]]) {
        let g = &self.grid;
        let mut lx = [[0.0; MAX_BASIS]; 2];
        let mut ly = [[0.0; MAX_BASIS]; 2];
        legendre_into(g.p, g.xi(x), 1.0 / g.half_a, &mut lx);
        legendre_into(g.p, g.eta(y), 1.0 / g.half_b, &mut ly);
        let nf = self.n_flexible();
        let (mut wx, mut wy) = ([0.0; MAX_MODES], [0.0; MAX_MODES]);
        self.accumulate(W, &lx[1], &ly[0], 1.0, &mut wx[..nf]);
        self.accumulate(W, &lx[0], &ly[1], 1.0, &mut wy[..nf]);
        for (k, o) in out.iter_mut().enumerate().take(nf) {
            *o = [wx[k], wy[k]];
        }
    }

    /// Φ_f^I of (9): for points p_j (frame T, each with its own depth z_j, e.g. the magnet
    /// centres), the 3·n_p × n_f matrix whose rows 3j, 3j+1, 3j+2 are the modal displacements
    /// in x, y, z at p_j, so that F_f = Φ_f^Iᵀ F_M with F_M = [F_1x, F_1y, F_1z, F_2x, …].
    pub fn phi_input(&self, points_t_m: &[[f64; 3]]) -> Mat<f64> {
        let nf = self.n_flexible();
        let mut phi = Mat::zeros(3 * points_t_m.len(), nf);
        let mut buf = vec![[0.0; 3]; nf];
        for (j, p) in points_t_m.iter().enumerate() {
            self.mode_displacements(*p, &mut buf);
            for (k, d) in buf.iter().enumerate() {
                for a in 0..3 {
                    phi[(3 * j + a, k)] = d[a];
                }
            }
        }
        phi
    }

    /// Modal forces F_f = Φ_f^Iᵀ F_M (9) of point forces (N) at points of frame T.
    pub fn modal_forces(
        &self,
        points_t_m: &[[f64; 3]],
        forces_n: &[[f64; 3]],
    ) -> Result<Vec<f64>, String> {
        if points_t_m.len() != forces_n.len() {
            return Err(format!(
                "modal_forces: expected as many forces as points ({}), got {}",
                points_t_m.len(),
                forces_n.len()
            ));
        }
        let nf = self.n_flexible();
        let mut ff = vec![0.0; nf];
        let mut buf = vec![[0.0; 3]; nf];
        for (p, f) in points_t_m.iter().zip(forces_n) {
            self.mode_displacements(*p, &mut buf);
            for k in 0..nf {
                ff[k] += buf[k][0] * f[0] + buf[k][1] * f[1] + buf[k][2] * f[2];
            }
        }
        Ok(ff)
    }

    /// z deflection of mode k on an nx × ny grid of the top surface (frame T), row-major
    /// in y then x, with the grid's x and y coordinates: for plots like Fig. 4.
    pub fn top_surface_grid(
        &self,
        k: usize,
        nx: usize,
        ny: usize,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (x0, x1, y0, y1) = self.planform_t_m();
        let (ztop, _) = self.top_and_bottom_z_t_m();
        let xs: Vec<f64> = (0..nx)
            .map(|i| x0 + (x1 - x0) * i as f64 / (nx - 1).max(1) as f64)
            .collect();
        let ys: Vec<f64> = (0..ny)
            .map(|i| y0 + (y1 - y0) * i as f64 / (ny - 1).max(1) as f64)
            .collect();
        let mut w = Vec::with_capacity(nx * ny);
        let mut buf = vec![[0.0; 3]; self.n_flexible()];
        for &y in &ys {
            for &x in &xs {
                self.mode_displacements([x, y, ztop], &mut buf);
                w.push(buf[k.min(self.n_flexible() - 1)][2]);
            }
        }
        (xs, ys, w)
    }
}

/// The z deflection of every mode on the top surface as a bicubic Hermite table (node values w,
/// ∂w/∂x, ∂w/∂y, ∂²w/∂x∂y from the exact polynomial modes): O(spacing⁴) accurate and about
/// 16·n_f operations per point instead of (p+1)²·n_f, for fast interferometer reads.
#[derive(Clone, Debug)]
pub struct TopSurfaceTable {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    nx: usize,
    ny: usize,
    nf: usize,
    /// Lanes of 4 modes per component: ⌈n_f/4⌉ (the padding lanes are zero).
    nq: usize,
    /// [((iy·nx + ix)·4 + c)·nq + q][l] = mode 4q + l, c = w, w_x·dx, w_y·dy, w_xy·dx·dy:
    /// fixed 4-wide lanes, so the sum over the 16 terms runs as packed multiplies and adds
    /// (each lane the same operations in the same order as a scalar loop).
    data: Vec<[f64; 4]>,
}

impl TopSurfaceTable {
    /// `out[k]` = w_k(x, y) (frame T), interpolated. Compiled for AVX when the CPU has it
    /// (chosen at run time): a lane of 4 modes is then one 256-bit register instead of two
    /// SSE2 ones; the same operations per lane in the same order and no fused multiply-add,
    /// so the result is bit-identical to the SSE2 build (tested).
    pub fn eval(&self, x: f64, y: f64, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            return unsafe { self.eval_avx(x, y, out) };
        }
        self.eval_baseline(x, y, out)
    }

    /// [`Self::eval`] in the baseline instruction set (SSE2 on x86_64).
    #[inline(always)]
    pub(super) fn eval_baseline(&self, x: f64, y: f64, out: &mut [f64]) {
        let fx = (x - self.x0) / self.dx;
        let fy = (y - self.y0) / self.dy;
        // truncation after the clamp at 0 is floor() there (floor is a libm call without
        // SSE4.1); NaN clamps to 0 as before
        let ix = (fx.max(0.0) as usize).min(self.nx - 2);
        let iy = (fy.max(0.0) as usize).min(self.ny - 2);
        // through i64: the same exact integers as `usize as f64`, without the unsigned
        // conversion's instruction sequence
        let (u, v) = (fx - ix as i64 as f64, fy - iy as i64 as f64);
        let herm = |t: f64| {
            let (t2, t3) = (t * t, t * t * t);
            [
                [2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t],
                [-2.0 * t3 + 3.0 * t2, t3 - t2],
            ]
        };
        let (hu, hv) = (herm(u), herm(v));
        let mut wts = [0.0; 16];
        let mut nodes = [0usize; 4];
        for (b, hvb) in hv.iter().enumerate() {
            for (a, hua) in hu.iter().enumerate() {
                let t = 2 * b + a;
                nodes[t] = ((iy + b) * self.nx + ix + a) * 4 * self.nq;
                wts[4 * t..4 * t + 4].copy_from_slice(&[
                    hua[0] * hvb[0],
                    hua[1] * hvb[0],
                    hua[0] * hvb[1],
                    hua[1] * hvb[1],
                ]);
            }
        }
        // fixed lane counts keep the accumulators in registers (n_f = 9: 3 lanes)
        match self.nq {
            1 => self.sum_lanes::<1>(&nodes, &wts, out),
            2 => self.sum_lanes::<2>(&nodes, &wts, out),
            3 => self.sum_lanes::<3>(&nodes, &wts, out),
            4 => self.sum_lanes::<4>(&nodes, &wts, out),
            _ => self.sum_lanes::<{ MAX_MODES / 4 }>(&nodes, &wts, out),
        }
    }

    /// out[k] = Σ over the 4 nodes and 4 components (in that order) of weight × value, in
    /// NQ ≥ nq lanes of 4 modes (the lanes beyond nq stay zero).
    #[inline(always)]
    fn sum_lanes<const NQ: usize>(&self, nodes: &[usize; 4], wts: &[f64; 16], out: &mut [f64]) {
        let nq = self.nq.min(NQ);
        let mut acc = [[0.0f64; 4]; NQ];
        for (t, node) in nodes.iter().enumerate() {
            let vals = &self.data[*node..*node + 4 * self.nq];
            for c in 0..4 {
                let wt = wts[4 * t + c];
                let comp = &vals[c * self.nq..c * self.nq + nq];
                for (aq, vq) in acc.iter_mut().zip(comp) {
                    for l in 0..4 {
                        aq[l] += wt * vq[l];
                    }
                }
            }
        }
        for (k, o) in out[..self.nf].iter_mut().enumerate() {
            *o = acc[k / 4][k % 4];
        }
    }

    /// [`Self::eval_baseline`] compiled for AVX (bit-identical: tested).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn eval_avx(&self, x: f64, y: f64, out: &mut [f64]) {
        self.eval_baseline(x, y, out)
    }
}

impl PlateModel {
    /// Builds the [`TopSurfaceTable`] with nodes at most `spacing_m` apart over the planform.
    pub fn top_surface_table(&self, spacing_m: f64) -> Result<TopSurfaceTable, String> {
        let (x0, x1, y0, y1) = self.planform_t_m();
        if !(spacing_m > 0.0 && spacing_m <= (x1 - x0).min(y1 - y0)) {
            return Err(format!(
                "top surface table spacing: expected in (0, plate size], got {spacing_m}"
            ));
        }
        let nx = ((x1 - x0) / spacing_m).ceil() as usize + 1;
        let ny = ((y1 - y0) / spacing_m).ceil() as usize + 1;
        let (dx, dy) = ((x1 - x0) / (nx - 1) as f64, (y1 - y0) / (ny - 1) as f64);
        let g = &self.grid;
        let nf = self.n_flexible();
        let nq = nf.div_ceil(4);
        let mut data = vec![[0.0; 4]; nx * ny * 4 * nq];
        let mut vals = [0.0; MAX_MODES];
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = (x0 + ix as f64 * dx, y0 + iy as f64 * dy);
                let mut lx = [[0.0; MAX_BASIS]; 2];
                let mut ly = [[0.0; MAX_BASIS]; 2];
                legendre_into(g.p, g.xi(x), 1.0 / g.half_a, &mut lx);
                legendre_into(g.p, g.eta(y), 1.0 / g.half_b, &mut ly);
                let node = (iy * nx + ix) * 4 * nq;
                let parts = [(0, 0, 1.0), (1, 0, dx), (0, 1, dy), (1, 1, dx * dy)];
                for (c, (i, j, scale)) in parts.into_iter().enumerate() {
                    let v = &mut vals[..nf];
                    v.iter_mut().for_each(|x| *x = 0.0);
                    self.accumulate(W, &lx[i], &ly[j], scale, v);
                    for (k, x) in v.iter().enumerate() {
                        data[node + c * nq + k / 4][k % 4] = *x;
                    }
                }
            }
        }
        Ok(TopSurfaceTable {
            x0,
            y0,
            dx,
            dy,
            nx,
            ny,
            nf,
            nq,
            data,
        })
    }
}

/// The normal displacement of every mode on a side mirror over the +x (axis 0) or +y (axis 1)
/// face as cubic Hermite tables along the face of f₁ = u0 (v0) and f₂ = ∂w/∂x (∂w/∂y) at the
/// edge, so that d_axis = f₁ − z·f₂ (the lever adds nothing along the face normal).
#[derive(Clone, Debug)]
pub struct EdgeTable {
    axis: usize,
    s0: f64,
    ds: f64,
    n: usize,
    nf: usize,
    /// [(i·4 + c)·n_f + k], c = f₁, f₁'·ds, f₂, f₂'·ds.
    data: Vec<f64>,
}

impl EdgeTable {
    /// `out[k]` = displacement along the face normal at body point p (frame T). Compiled for
    /// AVX when the CPU has it, as [`TopSurfaceTable::eval`] (bit-identical, tested).
    pub fn eval(&self, p: [f64; 3], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            return unsafe { self.eval_avx(p, out) };
        }
        self.eval_baseline(p, out)
    }

    /// [`Self::eval_baseline`] compiled for AVX (bit-identical: tested).
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn eval_avx(&self, p: [f64; 3], out: &mut [f64]) {
        self.eval_baseline(p, out)
    }

    /// [`Self::eval`] in the baseline instruction set (SSE2 on x86_64).
    #[inline(always)]
    pub(super) fn eval_baseline(&self, p: [f64; 3], out: &mut [f64]) {
        let along = if self.axis == 0 { p[1] } else { p[0] };
        let f = (along - self.s0) / self.ds;
        let i = (f.max(0.0) as usize).min(self.n - 2); // = floor() after the clamp
        let t = f - i as i64 as f64; // the same exact integer as `i as f64`
        let (t2, t3) = (t * t, t * t * t);
        let h = [
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        ];
        let nf = self.nf;
        let out = &mut out[..nf];
        out.iter_mut().for_each(|o| *o = 0.0);
        let z = p[2];
        for (node, hv, hd) in [(i, h[0], h[1]), (i + 1, h[2], h[3])] {
            let base = node * 4 * nf;
            let wts = [hv, hd, -z * hv, -z * hd];
            for (c, wt) in wts.iter().enumerate() {
                let vals = &self.data[base + c * nf..base + (c + 1) * nf];
                for (o, v) in out.iter_mut().zip(vals) {
                    *o += wt * v;
                }
            }
        }
    }
}

/// What the interferometers read the plate's modes from: the top surface and the two side
/// mirrors' edges, tabulated at one node spacing.
#[derive(Clone, Debug)]
pub struct SurfaceTables {
    pub top: TopSurfaceTable,
    /// +x (axis 0) and +y (axis 1) edges.
    pub edges: [EdgeTable; 2],
}

impl PlateModel {
    /// The [`SurfaceTables`] of this model with nodes at most `spacing_m` apart, shared with
    /// every live user in this process of the same modes and spacing ([`crate::shared`]):
    /// building them evaluates the modes at every node (≈ 10 ms), and each instance of the
    /// plant and of the controller (and each retuning of one) needs them.
    pub fn surface_tables(&self, spacing_m: f64) -> Result<Arc<SurfaceTables>, String> {
        static LIVE: Shared<SurfaceTables> = Shared::new();
        // keyed by what the tables are computed from: the spec (planform, mirrors) and the
        // mode coefficients themselves
        let spec = serde_json::to_string(&self.spec).map_err(|e| format!("plate spec: {e}"))?;
        let mut bytes = spec.into_bytes();
        bytes.extend_from_slice(&spacing_m.to_le_bytes());
        for c in &self.coeffs {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        LIVE.get_or_try_build(fnv1a64(&bytes), || {
            Ok(SurfaceTables {
                top: self.top_surface_table(spacing_m)?,
                edges: [
                    self.edge_table(0, spacing_m)?,
                    self.edge_table(1, spacing_m)?,
                ],
            })
        })
    }

    /// Builds the [`EdgeTable`] of the +x (axis 0) or +y (axis 1) edge, nodes ≤ `spacing_m`.
    pub fn edge_table(&self, axis: usize, spacing_m: f64) -> Result<EdgeTable, String> {
        let (x0, x1, y0, y1) = self.planform_t_m();
        let (s0, s1) = if axis == 0 { (y0, y1) } else { (x0, x1) };
        if axis > 1 || !(spacing_m > 0.0 && spacing_m <= s1 - s0) {
            return Err(format!("edge table: expected axis 0 or 1 and spacing in (0, plate size], got {axis}, {spacing_m}"));
        }
        let n = ((s1 - s0) / spacing_m).ceil() as usize + 1;
        let ds = (s1 - s0) / (n - 1) as f64;
        let g = &self.grid;
        let nf = self.n_flexible();
        let mut data = vec![0.0; n * 4 * nf];
        for i in 0..n {
            let s = s0 + i as f64 * ds;
            let (x, y) = if axis == 0 { (x1, s) } else { (s, y1) };
            let mut lx = [[0.0; MAX_BASIS]; 2];
            let mut ly = [[0.0; MAX_BASIS]; 2];
            legendre_into(g.p, g.xi(x), 1.0 / g.half_a, &mut lx);
            legendre_into(g.p, g.eta(y), 1.0 / g.half_b, &mut ly);
            // (field, ∂x order, ∂y order, scale) of f₁, f₁', f₂, f₂' (derivatives along the face)
            let parts: [(usize, usize, usize, f64); 4] = if axis == 0 {
                [(U, 0, 0, 1.0), (U, 0, 1, ds), (W, 1, 0, 1.0), (W, 1, 1, ds)]
            } else {
                [(V, 0, 0, 1.0), (V, 1, 0, ds), (W, 0, 1, 1.0), (W, 1, 1, ds)]
            };
            let base = i * 4 * nf;
            for (c, (f, a, b, scale)) in parts.into_iter().enumerate() {
                self.accumulate(
                    f,
                    &lx[a],
                    &ly[b],
                    scale,
                    &mut data[base + c * nf..base + (c + 1) * nf],
                );
            }
        }
        Ok(EdgeTable {
            axis,
            s0,
            ds,
            n,
            nf,
            data,
        })
    }
}

impl PlateModel {
    /// Modal assurance criterion between the first `n` modes of this plate (rows) and of
    /// `other` (columns), on the z deflection of the top surface at a 21 × 21 grid over this
    /// plate's planform (frame T of each): MAC_kl = (φ_kᵀψ_l)² / (φ_kᵀφ_k · ψ_lᵀψ_l), 1 for the
    /// same shape, 0 for orthogonal ones. What tells whether a perturbed plate's mode k is still
    /// the nominal mode k (a near-degenerate pair is rotated by small errors).
    pub fn mac_matrix(&self, other: &PlateModel, n: usize) -> Vec<Vec<f64>> {
        let n = n.min(self.n_flexible()).min(other.n_flexible());
        let (x0, x1, y0, y1) = self.planform_t_m();
        let (z_self, _) = self.top_and_bottom_z_t_m();
        let (z_other, _) = other.top_and_bottom_z_t_m();
        let mut a = vec![0.0; self.n_flexible()];
        let mut b = vec![0.0; other.n_flexible()];
        let (mut dot, mut na, mut nb) = (vec![vec![0.0; n]; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..21 {
            for j in 0..21 {
                let (x, y) = (
                    x0 + (x1 - x0) * i as f64 / 20.0,
                    y0 + (y1 - y0) * j as f64 / 20.0,
                );
                self.mode_component([x, y, z_self], 2, &mut a);
                other.mode_component([x, y, z_other], 2, &mut b);
                for k in 0..n {
                    na[k] += a[k] * a[k];
                    nb[k] += b[k] * b[k];
                    for l in 0..n {
                        dot[k][l] += a[k] * b[l];
                    }
                }
            }
        }
        (0..n)
            .map(|k| {
                (0..n)
                    .map(|l| dot[k][l].powi(2) / (na[k] * nb[l]))
                    .collect()
            })
            .collect()
    }
}
