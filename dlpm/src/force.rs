//! The direct ("reference") electromagnetic force model (DESIGN.md §3.3): force per ampere on
//! every magnet from every coil, assembled into M^M(q) (3·n_M × n_c) of eq. (7) and
//! M^r(q) = T(q)·M^M(q) (6 × n_c) of eq. (2), for the active coil set at pose q.
//!
//! Physics. The force on coil c is F_c = ∫ J × B_magnets dV over its conductor volume (J =
//! N·i/(w·h) along the conductor); by Newton's third law (the field of the coil acting on the
//! rigid magnets) the force on the magnets is −F_c, split magnet by magnet: f_jc = −∫ J × B_j dV
//! with B_j the analytic field of magnet j alone (`crate::field`). Torques on individual
//! magnets are neglected, as in the paper; each magnet's force acts at its centre, so the wrench
//! about the centre of mass is W = Σ_j [f_j; r_j × f_j] with r_j = R(q)·p_j the lever arm of
//! magnet j (p_j its centre in the plate frame) — that linear map is T(q) of eq. (2).
//!
//! Quadrature. Each coil is split into segments (straight bundles cut to ≤ `segment_max_m`
//! along the conductor, and four quarter-annulus corners). A segment is integrated with a
//! composite Gauss–Legendre rule of `order` points per panel and direction; the panel size is
//! chosen per (segment, magnet) pair from the distance d between them: the smallest panels
//! (`panel_min_m`) for the magnets right above the segment, panels doubled each time d allows
//! (panel ≤ 2·η·d, η = `admissibility`), and a single panel with 2 points per direction for
//! magnets farther than `far_factor` segment sizes. For an integrand analytic within distance d
//! of a panel of half-size L ≤ η·d, the Gauss–Legendre error falls like ρ^(−2n) with
//! ρ = η⁻¹ + √(η⁻² + 1) (Bernstein ellipse), i.e. geometric convergence in the order n; every
//! magnet is always included (no truncation). The convergence table is printed by the test
//! `quadrature_order_convergence_table` and copied in docs/electromagnetics.md.
//!
//! Threading: `DirectModel` is immutable after construction (Send + Sync); every evaluation takes
//! `&self` and its own output buffers, so it can be called from many threads at once.

use crate::field::cuboid_b;
use crate::geometry::{Coil, Geometry, Layer, Pose};
use nalgebra::{DMatrix, Matrix3, Vector3};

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
struct QPoint {
    p: Vector3<f64>,
    e: Vector3<f64>,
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
struct Segment {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    /// Panel edge (m) of each rule; the last one is the far rule.
    panel_m: Vec<f64>,
    rules: Vec<Vec<QPoint>>,
}

impl Segment {
    /// Index of the rule for a magnet at distance `d_m` (m) from this segment.
    fn level(&self, q: &Quadrature, d_m: f64) -> usize {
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
struct CoilTemplate {
    key: [f64; 6],
    segments: Vec<Segment>,
}

fn coil_key(c: &Coil) -> [f64; 6] {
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
    fn new(c: &Coil, q: &Quadrature) -> Self {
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

/// A magnet placed at a pose: stator-frame centre, rotation (own axes → stator), half sizes,
/// own-axes polarisation, and a conservative footprint radius for the distance test.
#[derive(Clone, Copy, Debug)]
pub struct PlacedMagnet {
    pub center_m: Vector3<f64>,
    rot: Matrix3<f64>,
    half_m: Vector3<f64>,
    j_own_t: Vector3<f64>,
    /// Lever arm r_j = R(q)·p_j about the centre of mass (m), stator axes.
    pub lever_m: Vector3<f64>,
    /// Lowest z of the magnet (m).
    z_min_m: f64,
    /// Footprint corners in x–y (m, stator frame, rotation about z only) and how much the tilt
    /// can move the true outline beyond them (m): the distance test subtracts that margin.
    footprint_m: [[f64; 2]; 4],
    tilt_margin_m: f64,
    /// Radius of a vertical cylinder about the centre containing the magnet (m).
    r_xy_m: f64,
}

/// Distance (m) between the convex quadrilateral `quad` and the axis-aligned rectangle
/// [lo, hi] in the plane; 0 if they intersect.
fn quad_box_distance(quad: &[[f64; 2]; 4], lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let rect = [
        [lo[0], lo[1]],
        [hi[0], lo[1]],
        [hi[0], hi[1]],
        [lo[0], hi[1]],
    ];
    // separating-axis test: box axes, then the quad's edge normals
    let separated_on = |n: [f64; 2]| {
        let proj = |p: &[f64; 2]| p[0] * n[0] + p[1] * n[1];
        let (a0, a1) = quad
            .iter()
            .map(proj)
            .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
        let (b0, b1) = rect
            .iter()
            .map(proj)
            .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
        a1 < b0 || b1 < a0
    };
    let mut separated = separated_on([1.0, 0.0]) || separated_on([0.0, 1.0]);
    for k in 0..4 {
        let (p, q) = (quad[k], quad[(k + 1) % 4]);
        separated = separated || separated_on([q[1] - p[1], p[0] - q[0]]);
    }
    if !separated {
        return 0.0;
    }
    let seg_dist = |p: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
    };
    let mut d = f64::MAX;
    for k in 0..4 {
        for p in quad {
            d = d.min(seg_dist(*p, rect[k], rect[(k + 1) % 4]));
        }
        for p in &rect {
            d = d.min(seg_dist(*p, quad[k], quad[(k + 1) % 4]));
        }
    }
    d
}

/// Zeroes components below 1e-12 of the largest: a Halbach magnet polarised along its own x
/// axis then costs one field evaluation, not two (the 45° rotation leaves ~1e-17 T in y).
fn clean_small(v: Vector3<f64>) -> Vector3<f64> {
    let tol = 1e-12 * v.amax();
    v.map(|c| if c.abs() <= tol { 0.0 } else { c })
}

/// Distance (m) between a placed magnet and a coil segment (coil centre `c`), a lower bound
/// of the true distance: vertical gap to the magnet's lowest point combined with the x–y
/// distance of its footprint. The cheap bounding-circle bound is tried first: when it already
/// selects the far rule the exact footprint distance (≥ it) would too.
fn segment_distance(m: &PlacedMagnet, seg: &Segment, c: &Vector3<f64>, q: &Quadrature) -> f64 {
    let (lo, hi) = (seg.lo + c, seg.hi + c);
    let dz = (m.z_min_m - hi.z).max(0.0);
    let ex = (lo.x - m.center_m.x).max(m.center_m.x - hi.x).max(0.0);
    let ey = (lo.y - m.center_m.y).max(m.center_m.y - hi.y).max(0.0);
    let circle = ((ex * ex + ey * ey).sqrt() - m.r_xy_m).max(0.0);
    let d_circle = (dz * dz + circle * circle).sqrt();
    if d_circle >= q.far_factor * (seg.hi - seg.lo).max() {
        return d_circle;
    }
    let dxy =
        (quad_box_distance(&m.footprint_m, [lo.x, lo.y], [hi.x, hi.y]) - m.tilt_margin_m).max(0.0);
    (dz * dz + dxy * dxy).sqrt()
}

/// All magnets of the plate at one pose. Cheap to build (281 small transforms).
#[derive(Clone, Debug)]
pub struct PlacedPlate {
    pub pose: Pose,
    pub magnets: Vec<PlacedMagnet>,
}

/// Immutable direct model: magnets in the plate frame and coil quadrature templates.
#[derive(Clone, Debug)]
pub struct DirectModel {
    geometry: Geometry,
    quadrature: Quadrature,
    /// Magnet centres p_j in the plate frame (m).
    magnet_centers_plate_m: Vec<Vector3<f64>>,
    templates: Vec<CoilTemplate>,
    /// The plate at the identity pose (centre of mass at the origin), for `relative_forces`.
    plate_at_origin: PlacedPlate,
}

impl DirectModel {
    /// Validates the geometry and the quadrature and builds the rules.
    pub fn new(geometry: &Geometry, quadrature: Quadrature) -> Result<Self, String> {
        geometry.validate()?;
        quadrature.validate()?;
        let mut templates: Vec<CoilTemplate> = Vec::new();
        for c in &geometry.coils.coils {
            if !templates.iter().any(|t| t.key == coil_key(c)) {
                templates.push(CoilTemplate::new(c, &quadrature));
            }
        }
        let mut model = DirectModel {
            magnet_centers_plate_m: geometry.plate.magnet_centers_plate_m(),
            geometry: geometry.clone(),
            quadrature,
            templates,
            plate_at_origin: PlacedPlate {
                pose: Pose::from_array([0.0; 6]),
                magnets: Vec::new(),
            },
        };
        model.plate_at_origin = model.place(&Pose::from_array([0.0; 6]));
        Ok(model)
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    pub fn quadrature(&self) -> &Quadrature {
        &self.quadrature
    }

    pub fn n_magnets(&self) -> usize {
        self.magnet_centers_plate_m.len()
    }

    /// Places every magnet at pose q (stator frame).
    pub fn place(&self, pose: &Pose) -> PlacedPlate {
        let r = pose.rotation();
        let t = pose.translation();
        let tilt = (r[(2, 0)].powi(2) + r[(2, 1)].powi(2)).sqrt(); // sin of the tilt angle
        let magnets = self
            .geometry
            .plate
            .magnets
            .iter()
            .zip(&self.magnet_centers_plate_m)
            .map(|(m, p)| {
                let own = m.rotation();
                let rot = r * own;
                let lever = r * p;
                let center = lever + t;
                let half = Vector3::from(m.size_m) * 0.5;
                let r_xy = (half.x * half.x + half.y * half.y).sqrt();
                let yaw = (rot[(1, 0)]).atan2(rot[(0, 0)]);
                let (s, c) = yaw.sin_cos();
                let corner = |sx: f64, sy: f64| {
                    let (a, b) = (sx * half.x, sy * half.y);
                    [center.x + c * a - s * b, center.y + s * a + c * b]
                };
                PlacedMagnet {
                    center_m: center,
                    rot,
                    half_m: half,
                    j_own_t: clean_small(own.transpose() * Vector3::from(m.polarization_t)),
                    lever_m: lever,
                    z_min_m: center.z - half.z - r_xy * tilt,
                    footprint_m: [
                        corner(-1.0, -1.0),
                        corner(1.0, -1.0),
                        corner(1.0, 1.0),
                        corner(-1.0, 1.0),
                    ],
                    tilt_margin_m: (r_xy + half.z) * tilt,
                    r_xy_m: r_xy + (r_xy + half.z) * tilt,
                }
            })
            .collect();
        PlacedPlate {
            pose: *pose,
            magnets,
        }
    }

    fn template(&self, coil: &Coil) -> Result<&CoilTemplate, String> {
        let key = coil_key(coil);
        self.templates.iter().find(|t| t.key == key).ok_or_else(|| {
            format!(
                "coil {}: its shape is not part of this model's coil array",
                coil.id
            )
        })
    }

    /// Force per ampere (N/A) on every magnet from `coil` (any position; stator frame), written
    /// into `out` (length n_M): f_jc = −∫ J × B_j dV. Pure function of its inputs.
    pub fn forces_on_magnets(
        &self,
        plate: &PlacedPlate,
        coil: &Coil,
        out: &mut [Vector3<f64>],
    ) -> Result<(), String> {
        if out.len() != plate.magnets.len() {
            return Err(format!(
                "forces_on_magnets out: expected length {}, got {}",
                plate.magnets.len(),
                out.len()
            ));
        }
        let tpl = self.template(coil)?;
        let c = Vector3::from(coil.center_m);
        for (m, f) in plate.magnets.iter().zip(out.iter_mut()) {
            *f = self.force_on_placed_magnet(tpl, m, &c);
        }
        Ok(())
    }

    /// Force per ampere (N/A) on magnet `index` of `plate` alone from `coil`: one entry of
    /// `forces_on_magnets` (same rule, same numbers) at 1/n_M of its cost, for the pair tables
    /// of `crate::coupling`.
    pub fn force_on_magnet(
        &self,
        plate: &PlacedPlate,
        index: usize,
        coil: &Coil,
    ) -> Result<Vector3<f64>, String> {
        let m = plate.magnets.get(index).ok_or_else(|| {
            format!(
                "force_on_magnet index: expected < {}, got {index}",
                plate.magnets.len()
            )
        })?;
        let tpl = self.template(coil)?;
        Ok(self.force_on_placed_magnet(tpl, m, &Vector3::from(coil.center_m)))
    }

    fn force_on_placed_magnet(
        &self,
        tpl: &CoilTemplate,
        m: &PlacedMagnet,
        c: &Vector3<f64>,
    ) -> Vector3<f64> {
        let q = &self.quadrature;
        let rt = m.rot.transpose();
        let mut f_coil_own = Vector3::zeros();
        for seg in &tpl.segments {
            let level = seg.level(q, segment_distance(m, seg, c, q));
            // In the magnet's own axes: the field formula needs no rotation per point.
            let off = rt * (c - m.center_m);
            for qp in &seg.rules[level] {
                let p = rt * qp.p + off;
                let b = cuboid_b(&p, &m.half_m, &m.j_own_t);
                f_coil_own += (rt * qp.e).cross(&b);
            }
        }
        -(m.rot * f_coil_own)
    }

    /// A coil of `layer` (the first in the array) to move around: all coils of a layer share
    /// one shape in the reference design (issue 5 tabulates per coil type).
    pub fn layer_coil(&self, layer: Layer) -> Result<Coil, String> {
        self.geometry
            .coils
            .coils
            .iter()
            .find(|c| c.layer == layer)
            .cloned()
            .ok_or_else(|| format!("coils: no coil in layer {}", layer.name()))
    }

    /// Forces per ampere on every magnet (into `out`) and the wrench about the centre of mass
    /// of a `layer` coil whose centre is at `offset_m` from the plate's centre of mass (stator
    /// axes, plate at zero rotation): the coupling as a function of the coil's relative
    /// position only, which is what the interpolation tables of issue 5 sample.
    pub fn relative_forces(
        &self,
        layer: Layer,
        offset_m: &Vector3<f64>,
        out: &mut [Vector3<f64>],
    ) -> Result<[f64; 6], String> {
        let mut coil = self.layer_coil(layer)?;
        coil.center_m = [offset_m.x, offset_m.y, offset_m.z];
        self.forces_on_magnets(&self.plate_at_origin, &coil, out)?;
        Ok(Self::wrench(&self.plate_at_origin, out))
    }

    /// Number of field evaluations (quadrature points × magnets) behind M^M for these coils:
    /// the cost measure of the adaptive rule.
    pub fn count_evaluations(&self, plate: &PlacedPlate, coil_ids: &[usize]) -> usize {
        let mut n = 0;
        for id in coil_ids {
            let Some(coil) = self.geometry.coils.coil(*id) else {
                continue;
            };
            let Ok(tpl) = self.template(coil) else {
                continue;
            };
            let c = Vector3::from(coil.center_m);
            for m in &plate.magnets {
                for seg in &tpl.segments {
                    let d = segment_distance(m, seg, &c, &self.quadrature);
                    n += seg.rules[seg.level(&self.quadrature, d)].len();
                }
            }
        }
        n
    }

    /// Wrench per ampere [Fx Fy Fz τx τy τz] (N/A, N·m/A) about the centre of mass, stator axes,
    /// from the per-magnet forces: the columns of T(q) of eq. (2) applied to them.
    pub fn wrench(plate: &PlacedPlate, forces: &[Vector3<f64>]) -> [f64; 6] {
        let mut f = Vector3::zeros();
        let mut t = Vector3::zeros();
        for (m, fj) in plate.magnets.iter().zip(forces) {
            f += fj;
            t += m.lever_m.cross(fj);
        }
        [f.x, f.y, f.z, t.x, t.y, t.z]
    }

    /// Per-magnet forces and wrench of one coil at a pose (convenience for the CLI, the tables).
    pub fn coil_forces(
        &self,
        pose: &Pose,
        coil: &Coil,
    ) -> Result<(Vec<Vector3<f64>>, [f64; 6]), String> {
        let plate = self.place(pose);
        let mut f = vec![Vector3::zeros(); plate.magnets.len()];
        self.forces_on_magnets(&plate, coil, &mut f)?;
        let w = Self::wrench(&plate, &f);
        Ok((f, w))
    }

    /// M^M(q) (3·n_M × n_c) of eq. (7) for the given coils (columns in that order), computed on
    /// up to `threads` threads. Rows 3j..3j+3 are the x, y, z force on magnet j (N/A).
    pub fn magnet_force_matrix(
        &self,
        plate: &PlacedPlate,
        coil_ids: &[usize],
        threads: usize,
    ) -> Result<DMatrix<f64>, String> {
        let coils: Vec<&Coil> = coil_ids
            .iter()
            .map(|id| {
                self.geometry.coils.coil(*id).ok_or_else(|| {
                    format!(
                        "coil id: expected 1..={}, got {id}",
                        self.geometry.coils.coils.len()
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        let nm = plate.magnets.len();
        let mut cols = vec![vec![Vector3::zeros(); nm]; coils.len()];
        let threads = threads.clamp(1, coils.len().max(1));
        let chunk = coils.len().div_ceil(threads).max(1);
        let results: Vec<Result<(), String>> = std::thread::scope(|s| {
            let handles: Vec<_> = cols
                .chunks_mut(chunk)
                .zip(coils.chunks(chunk))
                .map(|(out, cs)| {
                    s.spawn(move || {
                        for (o, c) in out.iter_mut().zip(cs) {
                            self.forces_on_magnets(plate, c, o)?;
                        }
                        Ok(())
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err("force worker thread panicked".into()))
                })
                .collect()
        });
        for r in results {
            r?;
        }
        let mut mm = DMatrix::zeros(3 * nm, coils.len());
        for (k, col) in cols.iter().enumerate() {
            for (j, f) in col.iter().enumerate() {
                for a in 0..3 {
                    mm[(3 * j + a, k)] = f[a];
                }
            }
        }
        Ok(mm)
    }

    /// T(q) (6 × 3·n_M) of eq. (2): M^r = T·M^M; forces act at the magnet centres.
    pub fn wrench_map(plate: &PlacedPlate) -> DMatrix<f64> {
        let nm = plate.magnets.len();
        let mut t = DMatrix::zeros(6, 3 * nm);
        for (j, m) in plate.magnets.iter().enumerate() {
            let r = m.lever_m;
            for a in 0..3 {
                t[(a, 3 * j + a)] = 1.0;
            }
            // r × f = skew(r)·f
            let skew = [[0.0, -r.z, r.y], [r.z, 0.0, -r.x], [-r.y, r.x, 0.0]];
            for a in 0..3 {
                for b in 0..3 {
                    t[(3 + a, 3 * j + b)] = skew[a][b];
                }
            }
        }
        t
    }

    /// M^M(q) and M^r(q) for the active coils of pose q (switching rule of §3.2).
    pub fn active_matrices(&self, pose: &Pose, threads: usize) -> Result<ActiveMatrices, String> {
        let plate = self.place(pose);
        let active = self.geometry.coils.active_coils(pose);
        let mm = self.magnet_force_matrix(&plate, &active, threads)?;
        let mr = Self::wrench_map(&plate) * &mm;
        Ok(ActiveMatrices { active, mm, mr })
    }
}

/// The coupling of the active coil set at one pose.
#[derive(Clone, Debug)]
pub struct ActiveMatrices {
    /// Active coil ids, column order (= amplifier 1..n_c).
    pub active: Vec<usize>,
    /// M^M(q), 3·n_M × n_c (N/A), eq. (7).
    pub mm: DMatrix<f64>,
    /// M^r(q) = T(q)·M^M(q), 6 × n_c (N/A, N·m/A), eq. (2).
    pub mr: DMatrix<f64>,
}

/// Minimum-norm currents (6): i = M^rᵀ (M^r M^rᵀ)⁻¹ W, by a Cholesky factorisation of the 6 × 6
/// M^r M^rᵀ (no explicit inverse). Err when M^r lacks full row rank.
pub fn minimum_norm_currents(mr: &DMatrix<f64>, wrench: &[f64; 6]) -> Result<Vec<f64>, String> {
    if mr.nrows() != 6 {
        return Err(format!("M^r: expected 6 rows, got {}", mr.nrows()));
    }
    let g = mr * mr.transpose();
    let chol =
        nalgebra::Cholesky::new(g).ok_or("M^r M^rᵀ is not positive definite: rank(M^r) < 6")?;
    let y = chol.solve(&nalgebra::DVector::from_row_slice(wrench));
    Ok((mr.transpose() * y).iter().copied().collect())
}

/// Singular values of a matrix, descending.
pub fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = m
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// Standard gravity (m/s²) for the levitation check.
pub const GRAVITY_M_S2: f64 = 9.80665;

/// Characteristic length (m) dividing the torque rows of M^r before comparing singular values
/// across rows of different units (a torque of ℓ·F counts like a force F).
pub const TORQUE_SCALE_M: f64 = 0.1;

/// Rank and levitation figures of M^r at one pose (eqs. (2), (5), (6)).
#[derive(Clone, Debug, PartialEq)]
pub struct RankEntry {
    pub pose: Pose,
    /// σ_min of M^r with all 40 coils (mixed units N/A, N·m/A).
    pub sigma_min_all: f64,
    /// min over the removed coil of σ_min of the 6 × 39 M^r without it.
    pub sigma_min_drop_one: f64,
    /// Amplifier (1..n_c) whose removal gives the smallest scaled σ_min.
    pub worst_dropped_amplifier: usize,
    /// With the torque rows divided by `TORQUE_SCALE_M` (all rows in N/A): σ_max of the full
    /// M^r and min over the removed coil of σ_min; their ratio is the relative margin to
    /// rank loss.
    pub sigma_max_scaled: f64,
    pub sigma_min_drop_one_scaled: f64,
    /// Peak |i| (A) of the minimum-norm currents (6) that carry the plate's weight.
    pub levitation_peak_a: f64,
}

/// A grid of n_xy × n_xy poses over the stroke; the gap and the rotations cycle through the
/// nominal pose and two opposite extremes of the stroke so that those are covered too.
pub fn stroke_grid(geometry: &Geometry, n_xy: usize) -> Vec<Pose> {
    let s = &geometry.stroke;
    let com_z = geometry.plate.mass_properties().com_build_m.z;
    let n = n_xy.max(2);
    let mut poses = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let x = -s.xy_half_range_m + 2.0 * s.xy_half_range_m * i as f64 / (n - 1) as f64;
            let y = -s.xy_half_range_m + 2.0 * s.xy_half_range_m * j as f64 / (n - 1) as f64;
            let (gap, t, rz) = match (i * n + j) % 3 {
                0 => (s.nominal_gap_m, 0.0, 0.0),
                1 => (s.min_gap_m, s.max_tilt_rad, s.max_rz_rad),
                _ => (s.max_gap_m, -s.max_tilt_rad, -s.max_rz_rad),
            };
            poses.push(Pose::from_array([x, y, com_z + gap, t, -t, rz]));
        }
    }
    poses
}

/// Rank check of M^r at one pose: every single coil removed in turn, and the levitation currents.
pub fn rank_entry(model: &DirectModel, pose: &Pose, threads: usize) -> Result<RankEntry, String> {
    let am = model.active_matrices(pose, threads)?;
    let mr = &am.mr;
    let n = mr.ncols();
    let sigma_all = singular_values(mr);
    let mut scaled = mr.clone();
    for r in 3..6 {
        for c in 0..n {
            scaled[(r, c)] /= TORQUE_SCALE_M;
        }
    }
    let sigma_scaled = singular_values(&scaled);
    let (mut raw_min, mut worst) = (f64::INFINITY, (f64::INFINITY, 0));
    for k in 0..n {
        let s_raw = singular_values(&mr.clone().remove_column(k));
        raw_min = raw_min.min(s_raw.last().copied().unwrap_or(0.0));
        let s = singular_values(&scaled.clone().remove_column(k));
        let smin = s.last().copied().unwrap_or(0.0);
        if smin < worst.0 {
            worst = (smin, k + 1);
        }
    }
    let weight_n = model.geometry().plate.mass_properties().mass_kg * GRAVITY_M_S2;
    let i = minimum_norm_currents(mr, &[0.0, 0.0, weight_n, 0.0, 0.0, 0.0])?;
    Ok(RankEntry {
        pose: *pose,
        sigma_min_all: sigma_all.last().copied().unwrap_or(0.0),
        sigma_min_drop_one: raw_min,
        worst_dropped_amplifier: worst.1,
        sigma_max_scaled: sigma_scaled[0],
        sigma_min_drop_one_scaled: worst.0,
        levitation_peak_a: i.iter().fold(0.0, |a: f64, v| a.max(v.abs())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;
    use crate::rng::Rng;

    fn model(q: Quadrature) -> DirectModel {
        DirectModel::new(&Geometry::reference(), q).unwrap()
    }

    fn model_of(g: &Geometry) -> DirectModel {
        DirectModel::new(g, Quadrature::default()).unwrap()
    }

    /// Random poses in the stroke, and a coil under the plate for each.
    fn random_cases(n: usize, seed: u64) -> Vec<(Pose, usize)> {
        let g = Geometry::reference();
        let mut rng = Rng::new(seed);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.uniform();
        (0..n)
            .map(|k| {
                let nominal = g.nominal_pose(0.0, 0.0);
                let pose = Pose::from_array([
                    u(-0.17, 0.17),
                    u(-0.17, 0.17),
                    nominal.z_m + u(-0.0005, 0.002),
                    u(-1e-3, 1e-3),
                    u(-1e-3, 1e-3),
                    u(-0.01, 0.01),
                ]);
                let active = g.coils.active_coils(&pose);
                (pose, active[(k * 7) % active.len()])
            })
            .collect()
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_of_degree_2n_minus_1_exactly() {
        for n in 1..=12 {
            let (x, w) = gauss_legendre(n);
            for deg in 0..(2 * n) {
                let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!(
                    (got - exact).abs() < 1e-13,
                    "n {n} deg {deg}: {got} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn quadrature_order_convergence_table() {
        // Reference: order 7 on 2.5 mm panels without the coarse far rules. Errors: worst over
        // all (coil, magnet) pairs of |f − f_ref| / (largest |f_ref| of any pair), and of the
        // total force of a coil / the largest total force. "pure": far rules off (the
        // Gauss–Legendre convergence itself); "default": with the default far rules.
        let reference = model(Quadrature {
            order: 7,
            panel_min_m: 0.0025,
            mid_factor: 1e9,
            far_factor: 1e9,
            ..Default::default()
        });
        let cases = random_cases(4, 11);
        let refs: Vec<_> = cases
            .iter()
            .map(|(p, c)| {
                reference
                    .coil_forces(p, reference.geometry().coils.coil(*c).unwrap())
                    .unwrap()
            })
            .collect();
        let peak_pair = refs
            .iter()
            .flat_map(|r| r.0.iter().map(|f| f.norm()))
            .fold(0.0, f64::max);
        let norm3 = |w: &[f64; 6]| (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let peak_force = refs.iter().map(|r| norm3(&r.1)).fold(0.0, f64::max);
        let errors = |m: &DirectModel| {
            let (mut e_pair, mut e_force): (f64, f64) = (0.0, 0.0);
            for ((p, c), r) in cases.iter().zip(&refs) {
                let (f, w) = m
                    .coil_forces(p, m.geometry().coils.coil(*c).unwrap())
                    .unwrap();
                for (a, b) in f.iter().zip(&r.0) {
                    e_pair = e_pair.max((a - b).norm() / peak_pair);
                }
                let dw = [w[0] - r.1[0], w[1] - r.1[1], w[2] - r.1[2], 0.0, 0.0, 0.0];
                e_force = e_force.max(norm3(&dw) / peak_force);
            }
            (e_pair, e_force)
        };
        println!("order | pure: pair err | pure: force err | default: pair err | default: force err | evals for M^M");
        let pose = Geometry::reference().nominal_pose(0.013, -0.021);
        let mut pure = Vec::new();
        for order in 1..=5 {
            let mp = model(Quadrature {
                order,
                mid_factor: 1e9,
                far_factor: 1e9,
                ..Default::default()
            });
            let md = model(Quadrature::with_order(order));
            let (pp, pf) = errors(&mp);
            let (dp, df) = errors(&md);
            let plate = md.place(&pose);
            let evals = md.count_evaluations(&plate, &md.geometry().coils.active_coils(&pose));
            println!("{order:5} | {pp:.2e} | {pf:.2e} | {dp:.2e} | {df:.2e} | {evals}");
            pure.push(pp);
            if order == Quadrature::default().order {
                assert!(dp < 1e-3, "default rule: pair error {dp}");
            }
        }
        // geometric convergence of the Gauss–Legendre rule: each order gains a factor ≥ 3
        for k in 1..pure.len() {
            assert!(
                pure[k] < pure[k - 1] / 3.0,
                "no geometric convergence: {pure:?}"
            );
        }
    }

    /// B of the coil (Biot–Savart over the same current elements) at `p`.
    fn coil_b(m: &DirectModel, coil: &Coil, p: &Vector3<f64>) -> Vector3<f64> {
        let tpl = m.template(coil).unwrap();
        let c = Vector3::from(coil.center_m);
        let mut b = Vector3::zeros();
        for seg in &tpl.segments {
            for q in &seg.rules[0] {
                let r = p - (q.p + c);
                b += q.e.cross(&r) / r.norm().powi(3);
            }
        }
        b * 1e-7
    }

    #[test]
    fn force_on_magnets_is_minus_the_force_on_the_coil_computed_from_the_coil_field() {
        // Independent route: the coil's own field (Biot–Savart) acting on the magnet's surface
        // charges σ = J·n/μ0: F_magnet = ∮ σ B_coil dA. Gap 6 mm so that point elements are a
        // good model of the coil's field at the magnet faces.
        let g = Geometry::reference();
        let m = model(Quadrature {
            order: 4,
            panel_min_m: 0.0025,
            ..Default::default()
        });
        let mut pose = g.nominal_pose(0.0, 0.0);
        pose.z_m += 0.005;
        let plate = m.place(&pose);
        let coil = g
            .coils
            .coil(g.coils.active_coils(&pose)[2])
            .unwrap()
            .clone();
        let (f, _) = m.coil_forces(&pose, &coil).unwrap();
        let (x, w) = gauss_legendre(10);
        let mu0 = 4e-7 * std::f64::consts::PI;
        // the three magnets with the largest force
        let mut idx: Vec<usize> = (0..f.len()).collect();
        idx.sort_by(|a, b| f[*b].norm().total_cmp(&f[*a].norm()));
        for &j in &idx[..3] {
            let pm = &plate.magnets[j];
            let h = pm.half_m;
            let jw = pm.rot * pm.j_own_t; // polarisation, stator axes
            let mut fm = Vector3::zeros();
            for axis in 0..3 {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for side in [-1.0, 1.0] {
                    let mut n_own = Vector3::zeros();
                    n_own[axis] = side;
                    let sigma = jw.dot(&(pm.rot * n_own)) / mu0;
                    if sigma.abs() < 1e-12 {
                        continue;
                    }
                    for (a, wa) in x.iter().zip(&w) {
                        for (b, wb) in x.iter().zip(&w) {
                            let mut p = Vector3::zeros();
                            p[axis] = side * h[axis];
                            p[u] = a * h[u];
                            p[v] = b * h[v];
                            let area = wa * wb * h[u] * h[v];
                            fm += coil_b(&m, &coil, &(pm.rot * p + pm.center_m)) * (sigma * area);
                        }
                    }
                }
            }
            let err = (fm - f[j]).norm() / f[j].norm();
            assert!(
                err < 2e-3,
                "magnet {j}: Lorentz {:?} vs charges {:?} ({err:.2e})",
                f[j],
                fm
            );
        }
    }

    #[test]
    fn z_force_of_a_coil_reverses_when_it_moves_by_one_pole_pitch() {
        // The 45° array's field is a wave along x plus a wave along y, each of period 2·τ_p.
        // (1) Moving a coil by τ_p across its conductors flips the wave its long bundles see;
        // with the coil centred τ_p/2 off a main-magnet column along the conductors, the end
        // bundles' share of the force vanishes (first harmonic), so the z and the across
        // force reverse. (2) Moving it by τ_p in x and in y (one lattice step) reverses the
        // whole magnetisation pattern under it: every component reverses, at any position.
        let g = Geometry::reference();
        let m = model(Quadrature::default());
        let pose = g.nominal_pose(0.0, 0.0);
        let tp = g.plate.design.pole_pitch_m;
        let com = g.plate.mass_properties().com_build_m;
        let lattice_centre = [pose.x_m - com.x, pose.y_m - com.y];
        let check = |a: &Coil, shift: [f64; 2], comps: &[usize]| {
            let mut b = a.clone();
            b.center_m[0] += shift[0];
            b.center_m[1] += shift[1];
            let (_, wa) = m.coil_forces(&pose, a).unwrap();
            let (_, wb) = m.coil_forces(&pose, &b).unwrap();
            let peak = comps.iter().map(|k| wa[*k].abs()).fold(0.0, f64::max);
            assert!(peak > 1.0, "coil {}: force too small {wa:?}", a.id);
            for &k in comps {
                assert!(
                    (wa[k] + wb[k]).abs() < 0.03 * peak,
                    "coil {} shift {shift:?} component {k}: {} vs {}",
                    a.id,
                    wa[k],
                    wb[k]
                );
            }
        };
        // top layer: conductors along x, across = y
        let mut top = g.coils.coil(7).unwrap().clone();
        top.center_m[0] = lattice_centre[0] + 0.5 * tp;
        top.center_m[1] = lattice_centre[1] + 0.006;
        check(&top, [0.0, tp], &[1, 2]);
        let mut bottom = g.coils.coil(27).unwrap().clone();
        bottom.center_m[0] = lattice_centre[0] + 0.004;
        bottom.center_m[1] = lattice_centre[1] + 0.5 * tp;
        check(&bottom, [tp, 0.0], &[0, 2]);
        for c in [&mut top, &mut bottom] {
            c.center_m[0] = lattice_centre[0] + 0.0071;
            c.center_m[1] = lattice_centre[1] - 0.0133;
            check(c, [tp, tp], &[0, 1, 2]);
        }
    }

    #[test]
    fn mirrored_coil_position_gives_mirrored_forces() {
        // The array satisfies J(P r) = P J(r) for the mirrors y → −y and x → −x about the
        // lattice centre (J transforms like a polar vector, so the physical mirror image is the
        // array with all magnets flipped); a coil's current loop reverses its sense under a
        // mirror. Both signs cancel: f_{j'}(mirrored coil) = P f_j(coil), j' = mirror of j.
        let g = Geometry::reference();
        let m = model(Quadrature::default());
        let pose = g.nominal_pose(0.0, 0.0);
        let plate = m.place(&pose);
        let com = g.plate.mass_properties().com_build_m;
        let centre = [pose.x_m - com.x, pose.y_m - com.y];
        for axis in 0..2 {
            for coil_id in [3usize, 33] {
                let mut a = g.coils.coil(coil_id).unwrap().clone();
                a.center_m[0] = centre[0] + 0.0123;
                a.center_m[1] = centre[1] + 0.0311;
                let mut b = a.clone();
                b.center_m[axis] = 2.0 * centre[axis] - a.center_m[axis];
                let (fa, _) = m.coil_forces(&pose, &a).unwrap();
                let (fb, _) = m.coil_forces(&pose, &b).unwrap();
                let peak = fa.iter().map(|f| f.norm()).fold(0.0, f64::max);
                for (j, mj) in plate.magnets.iter().enumerate() {
                    let mut target = mj.center_m;
                    target[axis] = 2.0 * centre[axis] - target[axis];
                    let jm = plate
                        .magnets
                        .iter()
                        .position(|o| (o.center_m - target).norm() < 1e-9)
                        .unwrap();
                    let mut expect = fa[j];
                    expect[axis] = -expect[axis];
                    assert!(
                        (fb[jm] - expect).norm() < 2e-3 * peak,
                        "axis {axis} coil {coil_id} magnet {j}"
                    );
                }
            }
        }
    }

    #[test]
    fn wrench_matrix_is_t_times_magnet_force_matrix_and_matches_per_coil_wrench() {
        let g = Geometry::reference();
        let m = model(Quadrature::with_order(2));
        let pose = Pose::from_array([0.03, -0.05, g.nominal_pose(0.0, 0.0).z_m, 5e-4, -3e-4, 2e-3]);
        let ActiveMatrices { active, mm, mr } = m.active_matrices(&pose, 2).unwrap();
        assert_eq!(
            (mm.nrows(), mm.ncols(), mr.nrows(), mr.ncols()),
            (3 * 281, 40, 6, 40)
        );
        for k in [0, 19, 25] {
            let (_, w) = m
                .coil_forces(&pose, g.coils.coil(active[k]).unwrap())
                .unwrap();
            for r in 0..6 {
                assert!((mr[(r, k)] - w[r]).abs() < 1e-9 * (1.0 + w[r].abs()));
            }
        }
    }

    #[test]
    fn bad_quadrature_is_rejected_naming_the_field() {
        let e = DirectModel::new(&Geometry::reference(), Quadrature::with_order(0)).unwrap_err();
        assert!(e.contains("quadrature.order"), "{e}");
        let q = Quadrature {
            panel_min_m: f64::NAN,
            ..Default::default()
        };
        assert!(DirectModel::new(&Geometry::reference(), q)
            .unwrap_err()
            .contains("quadrature.panel_min_m"));
    }

    #[test]
    fn m_r_keeps_rank_6_with_any_coil_removed_and_levitation_stays_below_the_amplifier_limit() {
        // 100 poses over the stroke at quadrature order 1 (1 % accuracy is ample for a rank
        // and a current; `dlpm coupling --rank-map` repeats this at the default order).
        let g = Geometry::reference();
        let m = model(Quadrature::with_order(1));
        let poses = stroke_grid(&g, 10);
        assert!(poses.len() >= 100);
        let (mut worst_raw, mut worst_rel) = (f64::INFINITY, f64::INFINITY);
        let mut peak: f64 = 0.0;
        for p in &poses {
            let e = rank_entry(&m, p, 2).unwrap();
            worst_raw = worst_raw.min(e.sigma_min_drop_one);
            worst_rel = worst_rel.min(e.sigma_min_drop_one_scaled / e.sigma_max_scaled);
            peak = peak.max(e.levitation_peak_a);
        }
        println!("min σ_min (one coil removed) {worst_raw:.3}, scaled σ_min/σ_max {worst_rel:.3}; levitation peak {peak:.3} A");
        // rank 6 with a margin far above the order-1 quadrature error (≈ 1 % of the entries)
        assert!(worst_rel > 0.05, "σ_min/σ_max {worst_rel}");
        assert!(
            peak < g.coils.amplifier_limit_a,
            "levitation needs {peak} A"
        );
    }

    #[test]
    fn direct_model_is_shareable_between_threads_and_gives_identical_results() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<DirectModel>();
        assert_send_sync::<PlacedPlate>();
        let g = Geometry::reference();
        let m = model(Quadrature::with_order(1));
        let pose = g.nominal_pose(0.02, 0.01);
        let plate = m.place(&pose);
        let ids = g.coils.active_coils(&pose);
        let a = m.magnet_force_matrix(&plate, &ids, 1).unwrap();
        let b = m.magnet_force_matrix(&plate, &ids, 4).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn relative_forces_depend_only_on_the_coil_position_relative_to_the_plate() {
        let g = Geometry::reference();
        let m = model(Quadrature::with_order(2));
        let pose = Pose::from_array([0.041, -0.067, g.nominal_pose(0.0, 0.0).z_m, 0.0, 0.0, 0.0]);
        for id in [9usize, 30] {
            let coil = g.coils.coil(id).unwrap();
            let (f, w) = m.coil_forces(&pose, coil).unwrap();
            let offset = Vector3::from(coil.center_m) - pose.translation();
            let mut fr = vec![Vector3::zeros(); m.n_magnets()];
            let wr = m.relative_forces(coil.layer, &offset, &mut fr).unwrap();
            for k in 0..6 {
                assert!(
                    (w[k] - wr[k]).abs() < 1e-9 * (1.0 + w[k].abs()),
                    "coil {id} wrench {k}"
                );
            }
            assert!(f.iter().zip(&fr).all(|(a, b)| (a - b).norm() < 1e-9));
        }
    }

    #[test]
    fn halbach_array_field_is_strong_below_towards_the_stator_and_weak_above() {
        // Compared with the same array with the Halbach magnets reversed (strong side up): the
        // reference orientation must put more field below and less above.
        let ratio_and_below = |flip: bool| {
            let mut g = Geometry::reference();
            if flip {
                for mg in g
                    .plate
                    .magnets
                    .iter_mut()
                    .filter(|mg| mg.kind != crate::geometry::MagnetKind::Main)
                {
                    mg.polarization_t = mg.polarization_t.map(|v| -v);
                }
            }
            let m = model_of(&g);
            let pose = g.nominal_pose(0.0, 0.0);
            let plate = m.place(&pose);
            let field = |p: Vector3<f64>| {
                plate.magnets.iter().fold(Vector3::zeros(), |acc, pm| {
                    acc + pm.rot
                        * cuboid_b(
                            &(pm.rot.transpose() * (p - pm.center_m)),
                            &pm.half_m,
                            &pm.j_own_t,
                        )
                })
            };
            let z_bottom = pose.z_m - g.plate.mass_properties().com_build_m.z;
            let (mut below, mut above) = (0.0, 0.0);
            for k in 0..20 {
                let (x, y) = (0.003 * k as f64 - 0.03, 0.0021 * k as f64 - 0.02);
                below += field(Vector3::new(x, y, z_bottom - 0.001)).norm() / 20.0;
                above += field(Vector3::new(x, y, z_bottom + 0.008)).norm() / 20.0;
            }
            (below, above)
        };
        let (b, a) = ratio_and_below(false);
        let (bf, af) = ratio_and_below(true);
        println!("mean |B| 1 mm below / above the magnets: reference {b:.3} / {a:.3} T, Halbach reversed {bf:.3} / {af:.3} T");
        assert!(
            b > 1.5 * a && b > 1.5 * bf && af > 1.5 * bf,
            "reference {b}/{a}, reversed {bf}/{af}"
        );
    }
}
