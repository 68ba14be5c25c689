//! Quadrature of ∫ J × B dV over a coil's conductor: the parameters ([`Quadrature`]), the
//! Gauss–Legendre rules, and each coil cut into straight and corner segments with their
//! distance-adaptive panels.

use crate::geometry::Coil;
use nalgebra::Vector3;

/// Parameters of the quadrature of ∫ J × B dV over a coil.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadrature {
    /// Gauss–Legendre points per panel and direction (the quadrature order n), ≥ 1.
    pub order: usize,
    /// Smallest panel edge (m), used for magnets right above a segment.
    pub panel_min_m: f64,
    /// η: panel edge ≤ 2·η·distance (–).
    pub admissibility: f64,
    /// Straight bundles are cut into segments no longer than this (m).
    pub segment_max_m: f64,
    /// Beyond mid_factor × (segment size) a segment is one panel of 2³ points.
    pub mid_factor: f64,
    /// Beyond far_factor × (segment size) a segment is its midpoint (one point).
    pub far_factor: f64,
}

impl Default for Quadrature {
    fn default() -> Self {
        Quadrature {
            order: 3,
            panel_min_m: 0.005,
            admissibility: 1.0,
            segment_max_m: 0.020,
            mid_factor: 1.5,
            far_factor: 8.0,
        }
    }
}

impl Quadrature {
    pub fn with_order(order: usize) -> Self {
        Quadrature {
            order,
            ..Default::default()
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.order == 0 || self.order > 32 {
            return Err(format!(
                "quadrature.order: expected 1..=32, got {}",
                self.order
            ));
        }
        for (name, v) in [
            ("quadrature.panel_min_m", self.panel_min_m),
            ("quadrature.admissibility", self.admissibility),
            ("quadrature.segment_max_m", self.segment_max_m),
            ("quadrature.mid_factor", self.mid_factor),
            ("quadrature.far_factor", self.far_factor),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return Err(format!("{name}: expected a finite value > 0, got {v}"));
            }
        }
        Ok(())
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n, Golub–Welsch not needed for n ≤ 32).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { z } else { p1 };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pnm1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Composite Gauss–Legendre rule on [a, b]: `panels` panels of `n` points.
fn composite(a: f64, b: f64, panels: usize, n: usize) -> Vec<(f64, f64)> {
    let (x, w) = gauss_legendre(n);
    let h = (b - a) / panels as f64;
    let mut out = Vec::with_capacity(panels * n);
    for p in 0..panels {
        let lo = a + p as f64 * h;
        for k in 0..n {
            out.push((lo + 0.5 * h * (x[k] + 1.0), 0.5 * h * w[k]));
        }
    }
    out
}

/// A quadrature point: position in the coil frame (m, origin at the coil centre) and current
/// element e = w·J/i·t̂ (m), so that the force per ampere on the coil is Σ e × B.
#[derive(Clone, Copy, Debug)]
pub(super) struct QPoint {
    pub(super) p: Vector3<f64>,
    pub(super) e: Vector3<f64>,
}

/// Shape of a coil segment in the coil frame.
#[derive(Clone, Copy, Debug)]
enum Shape {
    /// Box [lo, hi] with the current along `dir` (unit vector).
    Bar {
        lo: Vector3<f64>,
        hi: Vector3<f64>,
        dir: Vector3<f64>,
    },
    /// Quarter annulus around (cx, cy): r ∈ [r0, r1], θ ∈ [t0, t0 + π/2], z ∈ [z0, z1];
    /// counter-clockwise current along θ̂.
    Corner {
        cx: f64,
        cy: f64,
        r0: f64,
        r1: f64,
        t0: f64,
        z0: f64,
        z1: f64,
    },
}

/// One segment with its rules from fine (index 0) to coarse (last: 2 points per direction).
#[derive(Clone, Debug)]
pub(super) struct Segment {
    pub(super) lo: Vector3<f64>,
    pub(super) hi: Vector3<f64>,
    /// Panel edge (m) of each rule; the last one is the far rule.
    panel_m: Vec<f64>,
    pub(super) rules: Vec<Vec<QPoint>>,
}

impl Segment {
    /// Index of the rule for a magnet at distance `d_m` (m) from this segment.
    pub(super) fn level(&self, q: &Quadrature, d_m: f64) -> usize {
        let size = (self.hi - self.lo).max();
        let nr = self.rules.len();
        if d_m >= q.far_factor * size {
            nr - 1
        } else if d_m >= q.mid_factor * size {
            nr - 2
        } else {
            let mut l = 0;
            while l + 3 < nr && self.panel_m[l + 1] <= 2.0 * q.admissibility * d_m {
                l += 1;
            }
            l
        }
    }
}

impl Shape {
    fn bbox(&self) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            Shape::Bar { lo, hi, .. } => (lo, hi),
            Shape::Corner {
                cx,
                cy,
                r1,
                t0,
                z0,
                z1,
                ..
            } => {
                let (s, c) = (t0 + std::f64::consts::FRAC_PI_4).sin_cos();
                // the quarter annulus lies in the quadrant (sign c, sign s) of its centre
                let (x0, x1) = if c > 0.0 {
                    (cx, cx + r1)
                } else {
                    (cx - r1, cx)
                };
                let (y0, y1) = if s > 0.0 {
                    (cy, cy + r1)
                } else {
                    (cy - r1, cy)
                };
                (Vector3::new(x0, y0, z0), Vector3::new(x1, y1, z1))
            }
        }
    }

    /// Rule with panels no larger than `panel_m` and `n` points per panel and direction.
    fn rule(&self, panel_m: f64, n: usize, j_per_a: f64) -> Vec<QPoint> {
        let panels = |len: f64| ((len / panel_m) - 1e-9).ceil().max(1.0) as usize;
        let mut pts = Vec::new();
        match *self {
            Shape::Bar { lo, hi, dir } => {
                let d = hi - lo;
                let gx = composite(lo.x, hi.x, panels(d.x), n);
                let gy = composite(lo.y, hi.y, panels(d.y), n);
                let gz = composite(lo.z, hi.z, panels(d.z), n);
                for &(x, wx) in &gx {
                    for &(y, wy) in &gy {
                        for &(z, wz) in &gz {
                            pts.push(QPoint {
                                p: Vector3::new(x, y, z),
                                e: dir * (j_per_a * wx * wy * wz),
                            });
                        }
                    }
                }
            }
            Shape::Corner {
                cx,
                cy,
                r0,
                r1,
                t0,
                z0,
                z1,
            } => {
                let gr = composite(r0, r1, panels(r1 - r0), n);
                let arc = r1 * std::f64::consts::FRAC_PI_2;
                let gt = composite(t0, t0 + std::f64::consts::FRAC_PI_2, panels(arc), n);
                let gz = composite(z0, z1, panels(z1 - z0), n);
                for &(r, wr) in &gr {
                    for &(t, wt) in &gt {
                        let (s, c) = t.sin_cos();
                        for &(z, wz) in &gz {
                            pts.push(QPoint {
                                p: Vector3::new(cx + r * c, cy + r * s, z),
                                e: Vector3::new(-s, c, 0.0) * (j_per_a * r * wr * wt * wz),
                            });
                        }
                    }
                }
            }
        }
        pts
    }
}

/// The quadrature rules of one coil shape (all coils of the reference share two shapes).
#[derive(Clone, Debug)]
pub(super) struct CoilTemplate {
    pub(super) key: [f64; 6],
    pub(super) segments: Vec<Segment>,
}

pub(super) fn coil_key(c: &Coil) -> [f64; 6] {
    [
        c.outer_x_m,
        c.outer_y_m,
        c.bundle_width_m,
        c.height_m,
        c.turns,
        c.corner_inner_radius_m,
    ]
}

impl CoilTemplate {
    pub(super) fn new(c: &Coil, q: &Quadrature) -> Self {
        let (ax, ay) = (0.5 * c.outer_x_m, 0.5 * c.outer_y_m);
        let w = c.bundle_width_m;
        let (z0, z1) = (-0.5 * c.height_m, 0.5 * c.height_m);
        let ri = c.corner_inner_radius_m;
        let (kx, ky) = (ax - w - ri, ay - w - ri); // corner centres at (±kx, ±ky)
        let j = c.turns / (w * c.height_m);
        let mut shapes = Vec::new();
        let mut bar = |lo: Vector3<f64>, hi: Vector3<f64>, dir: Vector3<f64>| {
            let along = if dir.x != 0.0 { 0 } else { 1 };
            let len = hi[along] - lo[along];
            if len <= 0.0 {
                return;
            }
            let pieces = ((len / q.segment_max_m) - 1e-9).ceil().max(1.0) as usize;
            for p in 0..pieces {
                let (mut l, mut h) = (lo, hi);
                l[along] = lo[along] + len * p as f64 / pieces as f64;
                h[along] = lo[along] + len * (p + 1) as f64 / pieces as f64;
                shapes.push(Shape::Bar { lo: l, hi: h, dir });
            }
        };
        // counter-clockwise seen from +z
        bar(
            Vector3::new(-kx, -ay, z0),
            Vector3::new(kx, -ay + w, z1),
            Vector3::x(),
        );
        bar(
            Vector3::new(ax - w, -ky, z0),
            Vector3::new(ax, ky, z1),
            Vector3::y(),
        );
        bar(
            Vector3::new(-kx, ay - w, z0),
            Vector3::new(kx, ay, z1),
            -Vector3::x(),
        );
        bar(
            Vector3::new(-ax, -ky, z0),
            Vector3::new(-ax + w, ky, z1),
            -Vector3::y(),
        );
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (k, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .into_iter()
            .enumerate()
        {
            shapes.push(Shape::Corner {
                cx: sx * kx,
                cy: sy * ky,
                r0: ri,
                r1: ri + w,
                t0: k as f64 * half_pi,
                z0,
                z1,
            });
        }
        let segments = shapes
            .iter()
            .map(|s| {
                let (lo, hi) = s.bbox();
                let size = (hi - lo).max();
                let mut panel_m = Vec::new();
                let mut rules = Vec::new();
                let mut p = q.panel_min_m;
                loop {
                    panel_m.push(p);
                    rules.push(s.rule(p, q.order, j));
                    if p >= size {
                        break;
                    }
                    p *= 2.0;
                }
                // mid-far: one panel of 2 points per direction; far: the midpoint rule
                panel_m.push(f64::INFINITY);
                rules.push(s.rule(f64::INFINITY, 2.min(q.order), j));
                panel_m.push(f64::INFINITY);
                rules.push(s.rule(f64::INFINITY, 1, j));
                Segment {
                    lo,
                    hi,
                    panel_m,
                    rules,
                }
            })
            .collect();
        CoilTemplate {
            key: coil_key(c),
            segments,
        }
    }
}
