//! The direct force model [`DirectModel`]: the magnets placed at a pose, the force per ampere of
//! a coil on each magnet, and M^M(q) (eq. (7)) and M^r(q) = T(q)·M^M(q) (eq. (2)) of a coil set.

use super::*;
use crate::em::field::cuboid_b;
use crate::geometry::{Coil, Geometry, Layer, Pose};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// A magnet placed at a pose: stator-frame centre, rotation (own axes → stator), half sizes,
/// own-axes polarisation, and a conservative footprint radius for the distance test.
#[derive(Clone, Copy, Debug)]
pub struct PlacedMagnet {
    pub center_m: Vector3<f64>,
    pub(super) rot: Matrix3<f64>,
    pub(super) half_m: Vector3<f64>,
    pub(super) j_own_t: Vector3<f64>,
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

    pub(super) fn template(&self, coil: &Coil) -> Result<&CoilTemplate, String> {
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
    /// of `crate::em::coupling`.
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
    /// one shape in the reference design (the coupling tables are per coil type).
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
    /// position only, which is what the coupling tables sample.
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
