//! Rayleigh–Ritz discretisation of the laminated plate: the orthonormal Legendre basis and
//! Gauss–Legendre quadrature, the stiffness and mass assembly, the analytic rigid modes and the
//! generalised eigenproblem with the rigid modes deflated.

use super::*;
use crate::mechanics::rigid_body::RigidBody;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::prelude::Solve;
use faer::{Mat, Par, Side};

// ---------------------------------------------------------------------------------------------
// Legendre basis and quadrature
// ---------------------------------------------------------------------------------------------

/// Orthonormal Legendre polynomials P̃_n = √((2n+1)/2)·P_n on [−1, 1] and their first two
/// derivatives at x, for n = 0..=p. Returns (values, d/dx, d²/dx²).
pub fn legendre_normalised(p: usize, x: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = p + 1;
    let (mut v, mut d, mut dd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    v[0] = 1.0;
    if n > 1 {
        v[1] = x;
        d[1] = 1.0;
    }
    for k in 1..p {
        let kf = k as f64;
        v[k + 1] = ((2.0 * kf + 1.0) * x * v[k] - kf * v[k - 1]) / (kf + 1.0);
        // P'_{k+1} = P'_{k-1} + (2k+1) P_k, and its derivative.
        d[k + 1] = d[k - 1] + (2.0 * kf + 1.0) * v[k];
        dd[k + 1] = dd[k - 1] + (2.0 * kf + 1.0) * d[k];
    }
    for k in 0..n {
        let s = ((2 * k + 1) as f64 / 2.0).sqrt();
        v[k] *= s;
        d[k] *= s;
        dd[k] *= s;
    }
    (v, d, dd)
}

/// Largest basis size p + 1 (basis_degree ≤ 30) and largest n_f, for stack buffers.
pub(super) const MAX_BASIS: usize = 31;
/// Largest number of flexible modes.
pub const MAX_MODES: usize = 64;

/// Orthonormal Legendre values and first derivatives (times `scale`, i.e. d/dx = scale·d/dξ)
/// into stack buffers, no allocation.
pub(super) fn legendre_into(p: usize, x: f64, scale: f64, out: &mut [[f64; MAX_BASIS]; 2]) {
    let [v, d] = out;
    v[0] = 1.0;
    d[0] = 0.0;
    if p >= 1 {
        v[1] = x;
        d[1] = 1.0;
    }
    for k in 1..p {
        let kf = k as f64;
        v[k + 1] = ((2.0 * kf + 1.0) * x * v[k] - kf * v[k - 1]) / (kf + 1.0);
        d[k + 1] = d[k - 1] + (2.0 * kf + 1.0) * v[k];
    }
    for k in 0..=p {
        let s = ((2 * k + 1) as f64 / 2.0).sqrt();
        v[k] *= s;
        d[k] *= s * scale;
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (n points, exact to degree 2n − 1).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, t);
            for k in 1..n {
                let kf = k as f64;
                let p2 = ((2.0 * kf + 1.0) * t * p1 - kf * p0) / (kf + 1.0);
                p0 = p1;
                p1 = p2;
            }
            if n == 1 {
                p1 = t;
                p0 = 1.0;
            }
            dp = n as f64 * (t * p1 - p0) / (t * t - 1.0);
            let dt = p1 / dp;
            t -= dt;
            if dt.abs() < 1e-16 {
                break;
            }
        }
        x[i] = t;
        w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
    }
    (x, w)
}

// ---------------------------------------------------------------------------------------------
// Ritz discretisation
// ---------------------------------------------------------------------------------------------

/// Field index in the coefficient vector: [u0 | v0 | w], each (p+1)² long, (m, n) row-major.
pub(super) const U: usize = 0;
pub(super) const V: usize = 1;
pub(super) const W: usize = 2;

/// The planform and reference plane of the Ritz basis, in frame T.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Grid {
    pub(super) p: usize,
    pub(super) nb: usize,
    pub(super) half_a: f64,
    pub(super) half_b: f64,
    /// Planform centre in T, m.
    pub(super) xc: f64,
    pub(super) yc: f64,
}

impl Grid {
    pub(super) fn n_dof(&self) -> usize {
        3 * self.nb * self.nb
    }
    pub(super) fn xi(&self, x: f64) -> f64 {
        (x - self.xc) / self.half_a
    }
    pub(super) fn eta(&self, y: f64) -> f64 {
        (y - self.yc) / self.half_b
    }
}

/// Basis values at one planform point: per direction (value, d/dx, d²/dx²) in physical units.
struct BasisAt {
    x: [Vec<f64>; 3],
    y: [Vec<f64>; 3],
}

impl BasisAt {
    pub(super) fn new(g: &Grid, x: f64, y: f64) -> Self {
        let (vx, dx, ddx) = legendre_normalised(g.p, g.xi(x));
        let (vy, dy, ddy) = legendre_normalised(g.p, g.eta(y));
        let (sa, sb) = (1.0 / g.half_a, 1.0 / g.half_b);
        BasisAt {
            x: [
                vx,
                dx.iter().map(|d| d * sa).collect(),
                ddx.iter().map(|d| d * sa * sa).collect(),
            ],
            y: [
                vy,
                dy.iter().map(|d| d * sb).collect(),
                ddy.iter().map(|d| d * sb * sb).collect(),
            ],
        }
    }

    /// Adds scale · ∂^(i+j) field / ∂x^i ∂y^j to the coefficient row.
    fn add(&self, g: &Grid, row: &mut [f64], field: usize, i: usize, j: usize, scale: f64) {
        let nb = g.nb;
        let off = field * nb * nb;
        for m in 0..nb {
            let a = self.x[i][m] * scale;
            let r = &mut row[off + m * nb..off + (m + 1) * nb];
            for (n, v) in r.iter_mut().enumerate() {
                *v += a * self.y[j][n];
            }
        }
    }
}

/// Rows (over the Ritz coefficients) of the generalised kinematic quantities
/// g = [u0, v0, w, ∂w/∂x, ∂w/∂y, θ_z] at a planform point, θ_z = (∂v0/∂x − ∂u0/∂y)/2.
fn kinematic_rows(g: &Grid, b: &BasisAt) -> [Vec<f64>; 6] {
    let n = g.n_dof();
    let mut r: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; n]);
    b.add(g, &mut r[0], U, 0, 0, 1.0);
    b.add(g, &mut r[1], V, 0, 0, 1.0);
    b.add(g, &mut r[2], W, 0, 0, 1.0);
    b.add(g, &mut r[3], W, 1, 0, 1.0);
    b.add(g, &mut r[4], W, 0, 1, 1.0);
    b.add(g, &mut r[5], V, 1, 0, 0.5);
    b.add(g, &mut r[5], U, 0, 1, -0.5);
    r
}

/// 3×6 map from g to the displacement of a body point at depth z and horizontal offset
/// (s_x, s_y) from its nearest planform point: plate kinematics plus a rigid lever for the
/// side mirrors, d = (u0 − z w_x − θ_z s_y, v0 − z w_y + θ_z s_x, w + w_x s_x + w_y s_y).
fn lever(z: f64, sx: f64, sy: f64) -> [[f64; 6]; 3] {
    [
        [1.0, 0.0, 0.0, -z, 0.0, -sy],
        [0.0, 1.0, 0.0, 0.0, -z, sx],
        [0.0, 0.0, 1.0, sx, sy, 0.0],
    ]
}

/// Plane-stress stiffness of an isotropic material, Pa (Voigt order xx, yy, xy-engineering).
fn q_matrix(e: f64, nu: f64) -> [[f64; 3]; 3] {
    let c = e / (1.0 - nu * nu);
    [
        [c, c * nu, 0.0],
        [c * nu, c, 0.0],
        [0.0, 0.0, 0.5 * e / (1.0 + nu)],
    ]
}

/// Collects weighted quadratic forms Σ w·Gᵀ C G and builds the matrix with one product.
struct FormSum {
    n: usize,
    rows: Vec<Vec<f64>>,
    crows: Vec<Vec<f64>>,
}

impl FormSum {
    pub(super) fn new(n: usize) -> Self {
        FormSum {
            n,
            rows: Vec::new(),
            crows: Vec::new(),
        }
    }
    /// Adds weight · Gᵀ C G, G given by its rows, C symmetric.
    fn add(&mut self, g: &[Vec<f64>], c: &[Vec<f64>], weight: f64) {
        for (i, ci) in c.iter().enumerate() {
            let mut cr = vec![0.0; self.n];
            for (j, gj) in g.iter().enumerate() {
                let s = ci[j] * weight;
                if s != 0.0 {
                    for (o, v) in cr.iter_mut().zip(gj) {
                        *o += s * v;
                    }
                }
            }
            self.rows.push(g[i].clone());
            self.crows.push(cr);
        }
    }
    fn build(&self) -> Mat<f64> {
        let r = self.rows.len();
        let g = Mat::from_fn(r, self.n, |i, j| self.rows[i][j]);
        let cg = Mat::from_fn(r, self.n, |i, j| self.crows[i][j]);
        let mut k = g.transpose() * &cg;
        // Exact symmetry (the sum is symmetric up to rounding).
        for i in 0..self.n {
            for j in 0..i {
                let s = 0.5 * (k[(i, j)] + k[(j, i)]);
                k[(i, j)] = s;
                k[(j, i)] = s;
            }
        }
        k
    }
}

/// Stiffness K and mass M of the Ritz model, the analytic rigid modes R (columns x, y, z, χ,
/// ψ, ζ; unit translations and rotations about the centre of mass) and the grid.
pub(super) struct Discrete {
    pub(super) k: Mat<f64>,
    pub(super) m: Mat<f64>,
    pub(super) rigid: Mat<f64>,
    pub(super) grid: Grid,
}

pub(super) fn assemble(spec: &PlateSpec, rb: &RigidBody) -> Discrete {
    let p = spec.basis_degree;
    let nb = p + 1;
    let com = rb.com_g_m;
    let grid = Grid {
        p,
        nb,
        half_a: 0.5 * spec.length_x_m,
        half_b: 0.5 * spec.width_y_m,
        xc: -com[0],
        yc: -com[1],
    };
    let n = grid.n_dof();
    let ef = spec.modulus_factor;

    // Section of the layer stack about z_T = 0: ABD (6×6) and inertia (5×5 on
    // [u0, v0, w, w_x, w_y]).
    let mut abd = vec![vec![0.0; 6]; 6];
    // the magnet layer's own, which `magnet_bond_gradient` varies over the planform
    let mut abd_magnets = vec![vec![0.0; 6]; 6];
    let (mut i0, mut i1, mut i2) = (0.0, 0.0, 0.0);
    let mut z0 = -com[2];
    for (index, l) in spec.layers.iter().enumerate() {
        let z1 = z0 + l.thickness_m;
        let mut q = q_matrix(
            l.youngs_modulus_pa * l.stiffness_fraction * ef,
            l.poisson_ratio,
        );
        if index == 0 {
            q[2][2] *= spec.magnet_shear_factor;
        }
        let (h1, h2, h3) = (
            z1 - z0,
            (z1 * z1 - z0 * z0) / 2.0,
            (z1.powi(3) - z0.powi(3)) / 3.0,
        );
        let mut own = vec![vec![0.0; 6]; 6];
        for r in 0..3 {
            for c in 0..3 {
                own[r][c] = q[r][c] * h1;
                own[r][c + 3] = q[r][c] * h2;
                own[r + 3][c] = q[r][c] * h2;
                own[r + 3][c + 3] = q[r][c] * h3;
            }
        }
        for (sum, layer) in abd.iter_mut().zip(&own) {
            for (s, l) in sum.iter_mut().zip(layer) {
                *s += l;
            }
        }
        if index == 0 {
            abd_magnets = own;
        }
        let rho = l.density_kg_m3 * l.mass_fraction;
        i0 += rho * h1;
        i1 += rho * h2;
        i2 += rho * h3;
        z0 = z1;
    }
    let inertia = vec![
        vec![i0, 0.0, 0.0, -i1, 0.0],
        vec![0.0, i0, 0.0, 0.0, -i1],
        vec![0.0, 0.0, i0, 0.0, 0.0],
        vec![-i1, 0.0, 0.0, i2, 0.0],
        vec![0.0, -i1, 0.0, 0.0, i2],
    ];

    let mut kf = FormSum::new(n);
    let mut mf = FormSum::new(n);
    let nq = nb + 2;
    let (gx, gw) = gauss_legendre(nq);
    let mut abd_here = vec![vec![0.0; 6]; 6];
    let [bond_x, bond_y] = spec.magnet_bond_gradient;
    let jac = grid.half_a * grid.half_b;
    for (ix, &xi) in gx.iter().enumerate() {
        for (iy, &eta) in gx.iter().enumerate() {
            let x = grid.xc + grid.half_a * xi;
            let y = grid.yc + grid.half_b * eta;
            let b = BasisAt::new(&grid, x, y);
            let mut e: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; n]);
            b.add(&grid, &mut e[0], U, 1, 0, 1.0);
            b.add(&grid, &mut e[1], V, 0, 1, 1.0);
            b.add(&grid, &mut e[2], U, 0, 1, 1.0);
            b.add(&grid, &mut e[2], V, 1, 0, 1.0);
            b.add(&grid, &mut e[3], W, 2, 0, -1.0);
            b.add(&grid, &mut e[4], W, 0, 2, -1.0);
            b.add(&grid, &mut e[5], W, 1, 1, -2.0);
            let wq = gw[ix] * gw[iy] * jac;
            // the uniform plate's ABD exactly when the gradient is zero
            let df = bond_x * xi + bond_y * eta;
            for r in 0..6 {
                for c in 0..6 {
                    abd_here[r][c] = abd[r][c] + df * abd_magnets[r][c];
                }
            }
            kf.add(&e, &abd_here, wq);
            let kin = kinematic_rows(&grid, &b);
            mf.add(&kin[..5], &inertia, wq);
        }
    }

    // Side mirrors: bars along their face, rigidly bonded (lever kinematics).
    let (g2, w2) = gauss_legendre(2);
    for sm in &spec.side_mirrors {
        let along_x = matches!(sm.face, MirrorFace::PlusY | MirrorFace::MinusY);
        let (lo, hi) = sm.offset_range_m(spec.length_x_m, spec.width_y_m);
        // Edge coordinate in T and the offset range from it.
        let (edge_t, s0, s1) = match sm.face {
            MirrorFace::PlusX => (grid.xc + grid.half_a, 0.0, hi - lo),
            MirrorFace::MinusX => (grid.xc - grid.half_a, lo - hi, 0.0),
            MirrorFace::PlusY => (grid.yc + grid.half_b, 0.0, hi - lo),
            MirrorFace::MinusY => (grid.yc - grid.half_b, lo - hi, 0.0),
        };
        let zb0 = sm.z_bottom_m - com[2];
        let zb1 = zb0 + sm.height_m;
        let e = sm.youngs_modulus_pa * ef;
        let shear = e / (2.0 * (1.0 + sm.poisson_ratio));
        let (tn, hz) = (s1 - s0, sm.height_m);
        let (long, short) = if tn > hz { (tn, hz) } else { (hz, tn) };
        // St-Venant torsion constant of a solid rectangle (Roark's approximation).
        let j_torsion = long
            * short.powi(3)
            * (1.0 / 3.0 - 0.21 * short / long * (1.0 - short.powi(4) / (12.0 * long.powi(4))));
        // Section integrals by 2×2 Gauss (exact: integrands are quadratic in s, z).
        // Bar strain ε = e0 + c1·e1 + c2·e2 with e = [axial, bending, θ_z'] and c = [1, −z, ±s].
        let sign_s = if along_x { -1.0 } else { 1.0 };
        let mut sec = vec![vec![0.0; 4]; 4];
        let mut mass6 = vec![vec![0.0; 6]; 6];
        for (a, &ga) in g2.iter().enumerate() {
            for (bq, &gb) in g2.iter().enumerate() {
                let s = 0.5 * (s0 + s1) + 0.5 * tn * ga;
                let z = 0.5 * (zb0 + zb1) + 0.5 * hz * gb;
                let da = w2[a] * w2[bq] * 0.25 * tn * hz;
                let c = [1.0, -z, sign_s * s];
                for r in 0..3 {
                    for q in 0..3 {
                        sec[r][q] += e * c[r] * c[q] * da;
                    }
                }
                let (sx, sy) = if along_x { (0.0, s) } else { (s, 0.0) };
                let lv = lever(z, sx, sy);
                for r in 0..6 {
                    for q in 0..6 {
                        let v: f64 = (0..3).map(|k| lv[k][r] * lv[k][q]).sum();
                        mass6[r][q] += sm.density_kg_m3 * v * da;
                    }
                }
            }
        }
        sec[3][3] = shear * j_torsion;
        let half_len = 0.5 * sm.length_m;
        let (gl, wl) = gauss_legendre(nq);
        for (iq, &t) in gl.iter().enumerate() {
            let along = t * half_len;
            let (x, y) = if along_x {
                (grid.xc + along, edge_t)
            } else {
                (edge_t, grid.yc + along)
            };
            let b = BasisAt::new(&grid, x, y);
            let mut e4: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n]);
            if along_x {
                b.add(&grid, &mut e4[0], U, 1, 0, 1.0);
                b.add(&grid, &mut e4[1], W, 2, 0, 1.0);
                b.add(&grid, &mut e4[2], V, 2, 0, 0.5);
                b.add(&grid, &mut e4[2], U, 1, 1, -0.5);
            } else {
                b.add(&grid, &mut e4[0], V, 0, 1, 1.0);
                b.add(&grid, &mut e4[1], W, 0, 2, 1.0);
                b.add(&grid, &mut e4[2], V, 1, 1, 0.5);
                b.add(&grid, &mut e4[2], U, 0, 2, -0.5);
            }
            b.add(&grid, &mut e4[3], W, 1, 1, 1.0);
            let wq = wl[iq] * half_len;
            kf.add(&e4, &sec, wq);
            let kin = kinematic_rows(&grid, &b);
            mf.add(&kin, &mass6, wq);
        }
    }

    // Corner point mass (§3.7), bonded through the same lever kinematics.
    if spec.corner_mass_kg > 0.0 {
        let pg = spec.corner_mass_position_g_m;
        let pt = [pg[0] - com[0], pg[1] - com[1], pg[2] - com[2]];
        let (rows, _) = point_rows(&grid, pt);
        let c = vec![
            vec![spec.corner_mass_kg, 0.0, 0.0],
            vec![0.0, spec.corner_mass_kg, 0.0],
            vec![0.0, 0.0, spec.corner_mass_kg],
        ];
        mf.add(&rows, &c, 1.0);
    }

    let k = kf.build();
    let m = mf.build();
    let rigid = rigid_modes(&grid);
    Discrete { k, m, rigid, grid }
}

/// Coefficient rows of the displacement (x, y, z) of a body point given in T, and whether the
/// point lies over the planform (false: reached through the side-mirror lever).
pub(super) fn point_rows(g: &Grid, p: [f64; 3]) -> ([Vec<f64>; 3], bool) {
    let xe = p[0].clamp(g.xc - g.half_a, g.xc + g.half_a);
    let ye = p[1].clamp(g.yc - g.half_b, g.yc + g.half_b);
    let b = BasisAt::new(g, xe, ye);
    let kin = kinematic_rows(g, &b);
    let lv = lever(p[2], p[0] - xe, p[1] - ye);
    let n = g.n_dof();
    let rows = std::array::from_fn(|d| {
        let mut r = vec![0.0; n];
        for (k, kr) in kin.iter().enumerate() {
            let s = lv[d][k];
            if s != 0.0 {
                for (o, v) in r.iter_mut().zip(kr) {
                    *o += s * v;
                }
            }
        }
        r
    });
    (rows, xe == p[0] && ye == p[1])
}

/// Ritz coefficients of the six rigid motions about the T origin (unit translation / unit
/// rotation): x: u0 = 1; y: v0 = 1; z: w = 1; χ: w = y; ψ: w = −x; ζ: u0 = −y, v0 = x.
fn rigid_modes(g: &Grid) -> Mat<f64> {
    let nb = g.nb;
    let n = g.n_dof();
    // 1 = 2·P̃0(ξ)P̃0(η); ξ = √(2/3)·P̃1(ξ) so ξ·1 = (2/√3)·P̃1(ξ)P̃0(η).
    let c1 = 2.0;
    let cl = 2.0 / 3f64.sqrt();
    let idx = |f: usize, m: usize, k: usize| f * nb * nb + m * nb + k;
    let mut r = Mat::zeros(n, 6);
    r[(idx(U, 0, 0), 0)] = c1;
    r[(idx(V, 0, 0), 1)] = c1;
    r[(idx(W, 0, 0), 2)] = c1;
    // w = y = yc + half_b·η
    r[(idx(W, 0, 0), 3)] = c1 * g.yc;
    r[(idx(W, 0, 1), 3)] = cl * g.half_b;
    // w = −x
    r[(idx(W, 0, 0), 4)] = -c1 * g.xc;
    r[(idx(W, 1, 0), 4)] = -cl * g.half_a;
    // u0 = −y, v0 = x
    r[(idx(U, 0, 0), 5)] = -c1 * g.yc;
    r[(idx(U, 0, 1), 5)] = -cl * g.half_b;
    r[(idx(V, 0, 0), 5)] = c1 * g.xc;
    r[(idx(V, 1, 0), 5)] = cl * g.half_a;
    r
}

/// Result of the generalised eigenproblem in the Ritz space.
pub(super) struct Eigen {
    /// ω² of the flexible modes, ascending (rad²/s²).
    pub(super) omega_sq: Vec<f64>,
    /// Mass-normalised flexible mode coefficients (n × n_keep).
    pub(super) phi: Mat<f64>,
}

pub(super) fn solve_eigen(d: &Discrete, n_keep: usize) -> Result<Eigen, String> {
    let n = d.k.nrows();
    let llt =
        d.m.llt(Side::Lower)
            .map_err(|e| format!("plate mass matrix is not positive definite ({e:?})"))?;
    let l = llt.L().to_owned();
    // C = L⁻¹ K L⁻ᵀ
    let mut x = d.k.clone();
    solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    // Deflate the analytic rigid modes exactly: orthonormal complement of Lᵀ R.
    let yr = l.transpose() * &d.rigid;
    let q = yr.qr().compute_Q();
    let qc = q.subcols(6, n - 6).to_owned();
    let mut cc = qc.transpose() * (&c * &qc);
    for i in 0..cc.nrows() {
        for j in 0..i {
            let s = 0.5 * (cc[(i, j)] + cc[(j, i)]);
            cc[(i, j)] = s;
            cc[(j, i)] = s;
        }
    }
    let evd = cc
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| format!("plate eigen decomposition failed ({e:?})"))?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let omega_sq: Vec<f64> = (0..n_keep).map(|k| s[k]).collect::<Vec<f64>>();
    if omega_sq[0] <= 0.0 {
        return Err(format!(
            "plate model: first flexible eigenvalue is not positive ({})",
            omega_sq[0]
        ));
    }
    let mut phi = &qc * u.subcols(0, n_keep);
    solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), Par::Seq);
    // The membrane modes make K very stiff (‖C‖/ω_1² ~ 1e10), which leaves the dense
    // eigenvectors with small stiff components; two steps of shifted subspace iteration
    // (K + αM)⁻¹M followed by a Rayleigh–Ritz step remove them (each step damps a component of
    // eigenvalue Λ by (ω_k² + α)/(Λ + α)).
    let alpha = omega_sq[0];
    let mut shifted = d.k.clone();
    for i in 0..n {
        for j in 0..n {
            shifted[(i, j)] += alpha * d.m[(i, j)];
        }
    }
    let sh = shifted
        .llt(Side::Lower)
        .map_err(|e| format!("plate shifted stiffness is not positive definite ({e:?})"))?;
    let rmr = d.rigid.transpose() * (&d.m * &d.rigid);
    let rmr_llt = rmr
        .llt(Side::Lower)
        .map_err(|e| format!("plate rigid mass matrix is singular ({e:?})"))?;
    let mut omega_sq = omega_sq;
    for _ in 0..2 {
        let mut x = sh.solve(&d.m * &phi);
        // Keep the iterate exactly M-orthogonal to the rigid modes.
        let coef = rmr_llt.solve(d.rigid.transpose() * (&d.m * &x));
        x -= &d.rigid * &coef;
        let km = x.transpose() * (&d.k * &x);
        let mm = x.transpose() * (&d.m * &x);
        let (w2, v) = small_generalised_eigen(&km, &mm)?;
        phi = &x * &v;
        omega_sq = w2;
    }
    // Deterministic sign: the largest coefficient of each mode is positive.
    for k in 0..n_keep {
        let mut big = 0.0f64;
        for i in 0..n {
            if phi[(i, k)].abs() > big.abs() {
                big = phi[(i, k)];
            }
        }
        if big < 0.0 {
            for i in 0..n {
                phi[(i, k)] = -phi[(i, k)];
            }
        }
    }
    Ok(Eigen { omega_sq, phi })
}

/// Generalised symmetric eigenproblem of a small (Ritz) pencil: K v = λ M v, M positive
/// definite; λ ascending, V M-orthonormal.
fn small_generalised_eigen(k: &Mat<f64>, m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), String> {
    let llt = m
        .llt(Side::Lower)
        .map_err(|e| format!("plate Ritz mass matrix is singular ({e:?})"))?;
    let l = llt.L().to_owned();
    let mut x = k.clone();
    solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    let n = c.nrows();
    for i in 0..n {
        for j in 0..i {
            let s = 0.5 * (c[(i, j)] + c[(j, i)]);
            c[(i, j)] = s;
            c[(j, i)] = s;
        }
    }
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| format!("plate Ritz eigen decomposition failed ({e:?})"))?;
    let s = evd.S().column_vector();
    let mut v = evd.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), v.as_mut(), Par::Seq);
    Ok(((0..n).map(|i| s[i]).collect(), v))
}
