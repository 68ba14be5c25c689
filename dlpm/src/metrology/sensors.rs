//! Laser interferometers (LIFM) of the plate: the output equation of (3),
//! y_L = Φ_r^O(q_r)·q_r + Φ_f^O(q_r)·q_f, evaluated exactly at the moving hit points
//! (docs/design.md §3.5).
//!
//! Nine beams fixed in the metrology frame: three along x onto the +x side mirror, three along
//! y onto the +y side mirror, three along z onto the top mirror; plus the auxiliary 5 × 5 grid of
//! z beams over the top mirror. A beam along axis a reads the a-coordinate of the point where it
//! meets the (rotated, translated and deformed) mirror, minus that coordinate at the zero pose,
//! so a pure translation (dx, dy, dz) reads dx, dy, dz. The rigid part is a ray–plane
//! intersection with the exact rotation R = R_z(ζ)R_y(ψ)R_x(χ) (`geometry::rotation`); the
//! flexible part adds the mirror's normal deflection Σ_k q_k·φ_k(p_hit) at the hit point p_hit
//! (body frame), divided by the cosine between beam and mirror normal. White Gaussian noise of
//! `noise_rms_m` (default 0.3 nm), one deviate per reading and sensor sample (period
//! `sample_period_s`, held between samples), from the counter-based `crate::rng::CounterNormal`:
//! the noise of a reading is a function of (seed, sample index, beam) alone.
//!
//! Units: m, rad. Pose q_r = [x y z χ ψ ζ] of frame T (centre of mass) in the metrology frame.

use crate::geometry::rotation;
use crate::mechanics::plate::{MirrorFace, PlateModel, SurfaceTables};
use crate::rng::{sample_index, CounterNormal};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Number of main interferometers (3 x, 3 y, 3 z) and of auxiliary z beams.
pub const N_LIFM: usize = 9;
pub const N_AUX: usize = 25;

/// Stream of the interferometers' noise under the plant's seed ("lifm").
const INTERFEROMETER_NOISE_STREAM: u64 = 0x6c69_666d;

/// Where the beams are, in the metrology frame (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorLayout {
    /// (y, z) of the three beams along x (readings y[1..3]).
    pub x_beams_yz_m: [[f64; 2]; 3],
    /// (x, z) of the three beams along y (readings y[4..6]).
    pub y_beams_xz_m: [[f64; 2]; 3],
    /// (x, y) of the three beams along z (readings y[7..9]).
    pub z_beams_xy_m: [[f64; 2]; 3],
    /// x of the auxiliary grid's columns; zaux index = 5·iy + ix (1-based names zaux[1..25]).
    pub aux_x_m: [f64; 5],
    /// y of the auxiliary grid's rows.
    pub aux_y_m: [f64; 5],
    /// White measurement noise, m RMS, per reading and sample.
    pub noise_rms_m: f64,
    /// Sample period of the interferometer electronics, s (10 kHz, the controller's T_s): the
    /// noise is drawn per sample k on the grid k·T from the start of the simulation and held
    /// between samples, so that a master stepping finer or coarser reads the same noise at the
    /// same instant.
    pub sample_period_s: f64,
    /// 0: every beam evaluates the polynomial modes exactly. > 0 (default 5 mm): beams use
    /// tables with this node spacing instead, bicubic over the top surface and cubic along the side mirrors
    /// (5 mm: ~1e-6 of the deflection, several times faster; `plate::TopSurfaceTable`,
    /// `plate::EdgeTable`).
    pub top_table_spacing_m: f64,
}

impl Default for SensorLayout {
    /// For the reference plate levitated with its magnets 1 mm above the stator: side beams at
    /// 8 mm ± 4 mm height (the 18 mm mirror spans 1..19 mm), lateral spacing ±60 mm so a
    /// ±100 mm stroke keeps them on the 325 mm mirrors; the auxiliary grid spans ±100 mm
    /// (50 mm pitch), so that it stays on the top mirror for plate positions within ±55 mm of
    /// the metrology origin (the motion experiment's 0.1 m move centred there).
    fn default() -> Self {
        let (lo, hi) = (0.006, 0.014);
        SensorLayout {
            x_beams_yz_m: [[-0.06, lo], [0.06, lo], [0.0, hi]],
            y_beams_xz_m: [[-0.06, lo], [0.06, lo], [0.0, hi]],
            z_beams_xy_m: [[-0.06, -0.06], [0.06, -0.06], [0.0, 0.06]],
            aux_x_m: [-0.10, -0.05, 0.0, 0.05, 0.10],
            aux_y_m: [-0.10, -0.05, 0.0, 0.05, 0.10],
            noise_rms_m: 0.3e-9,
            sample_period_s: 1e-4,
            top_table_spacing_m: 0.005,
        }
    }
}

/// All readings: y[1..9] and zaux[1..25] of the FMU interface (0-based here), m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Readings {
    pub y: [f64; N_LIFM],
    pub zaux: [f64; N_AUX],
}

/// A reflecting surface: the plane p_B[axis] = offset of frame T, with its extent.
#[derive(Clone, Copy, Debug)]
struct Mirror {
    axis: usize,
    offset_m: f64,
    /// Extent in the two other body coordinates (ascending axes), m.
    lo: [f64; 2],
    hi: [f64; 2],
    name: &'static str,
}

/// The interferometer system of one plate.
#[derive(Clone, Debug)]
pub struct Sensors {
    /// Fixed at construction (the beams and tables are derived from it).
    layout: SensorLayout,
    x_mirror: Mirror,
    y_mirror: Mirror,
    top: Mirror,
    noise: CounterNormal,
    /// The 34 beams in reading order, each with the index of its mirror (0 = +x, 1 = +y,
    /// 2 = top).
    beams: Vec<(Beam, usize)>,
    /// The top surface's and the side mirrors' (+x, +y) tables when `top_table_spacing_m` > 0
    /// (shared with the other instances in the process that use the same plate).
    tables: Option<Arc<SurfaceTables>>,
    buf: Vec<f64>,
}

/// Interface name of reading i (0-based): y[1..9] then zaux[1..25].
fn beam_name(i: usize) -> String {
    match i {
        0..=2 => format!("y[{}] (x beam)", i + 1),
        3..=5 => format!("y[{}] (y beam)", i + 1),
        6..=8 => format!("y[{}] (z beam)", i + 1),
        _ => format!("zaux[{}]", i - N_LIFM + 1),
    }
}

/// One beam: axis and a point on it (metrology frame).
#[derive(Clone, Copy, Debug)]
struct Beam {
    axis: usize,
    origin: [f64; 3],
}

impl Sensors {
    /// Mirrors from the plate model (its +x and +y side mirrors and top surface), beams from the
    /// layout, noise seeded with `seed`.
    pub fn new(model: &PlateModel, layout: SensorLayout, seed: u64) -> Result<Self, String> {
        if !(layout.noise_rms_m >= 0.0 && layout.noise_rms_m.is_finite()) {
            return Err(format!(
                "sensor layout key noise_rms_m: expected >= 0, got {}",
                layout.noise_rms_m
            ));
        }
        if !(layout.sample_period_s > 0.0 && layout.sample_period_s.is_finite()) {
            return Err(format!(
                "sensor layout key sample_period_s: expected a finite period > 0 s, got {}",
                layout.sample_period_s
            ));
        }
        let spec = &model.spec;
        let side = |face: MirrorFace, name: &'static str| -> Result<Mirror, String> {
            let m = spec
                .side_mirrors
                .iter()
                .find(|m| m.face == face)
                .ok_or_else(|| {
                    format!("sensors: the plate has no side mirror on its {name} face")
                })?;
            let (_, outer) = m.offset_range_m(spec.length_x_m, spec.width_y_m);
            let c = model.g_to_t([outer, outer, m.z_bottom_m]);
            let axis = if face == MirrorFace::PlusX { 0 } else { 1 };
            let other = 1 - axis;
            let centre_other = model.g_to_t([0.0, 0.0, 0.0])[other];
            Ok(Mirror {
                axis,
                offset_m: c[axis],
                lo: [centre_other - 0.5 * m.length_m, c[2]],
                hi: [centre_other + 0.5 * m.length_m, c[2] + m.height_m],
                name,
            })
        };
        let (x0, x1, y0, y1) = model.planform_t_m();
        let (ztop, _) = model.top_and_bottom_z_t_m();
        let l = &layout;
        let mut beams = Vec::with_capacity(N_LIFM + N_AUX);
        for p in &l.x_beams_yz_m {
            beams.push((
                Beam {
                    axis: 0,
                    origin: [0.0, p[0], p[1]],
                },
                0,
            ));
        }
        for p in &l.y_beams_xz_m {
            beams.push((
                Beam {
                    axis: 1,
                    origin: [p[0], 0.0, p[1]],
                },
                1,
            ));
        }
        for p in &l.z_beams_xy_m {
            beams.push((
                Beam {
                    axis: 2,
                    origin: [p[0], p[1], 0.0],
                },
                2,
            ));
        }
        for k in 0..N_AUX {
            beams.push((
                Beam {
                    axis: 2,
                    origin: [l.aux_x_m[k % 5], l.aux_y_m[k / 5], 0.0],
                },
                2,
            ));
        }
        for (i, (b, _)) in beams.iter().enumerate() {
            if b.origin.iter().any(|v| !v.is_finite()) {
                return Err(format!(
                    "sensor layout: beam {} has a non-finite position {:?}",
                    beam_name(i),
                    b.origin
                ));
            }
        }
        let tables = if layout.top_table_spacing_m > 0.0 {
            Some(model.surface_tables(layout.top_table_spacing_m)?)
        } else if layout.top_table_spacing_m == 0.0 {
            None
        } else {
            return Err(format!(
                "sensor layout key top_table_spacing_m: expected >= 0, got {}",
                layout.top_table_spacing_m
            ));
        };
        Ok(Sensors {
            beams,
            tables,
            x_mirror: side(MirrorFace::PlusX, "+x")?,
            y_mirror: side(MirrorFace::PlusY, "+y")?,
            top: Mirror {
                axis: 2,
                offset_m: ztop,
                lo: [x0, y0],
                hi: [x1, y1],
                name: "top",
            },
            layout,
            noise: CounterNormal::new(seed, INTERFEROMETER_NOISE_STREAM),
            buf: vec![0.0; model.n_flexible()],
        })
    }

    fn mirror(&self, index: usize) -> &Mirror {
        match index {
            0 => &self.x_mirror,
            1 => &self.y_mirror,
            _ => &self.top,
        }
    }

    /// Hit point of a beam on the rigidly moved mirror: (reading without deformation, hit
    /// point in body frame T, cosine between mirror normal and beam).
    #[inline(always)]
    fn rigid_hit(
        beam: &Beam,
        mirror: &Mirror,
        q_r: &[f64; 6],
        r: &Matrix3<f64>,
    ) -> ([f64; 3], f64, f64) {
        let t = Vector3::new(q_r[0], q_r[1], q_r[2]);
        let o = Vector3::from(beam.origin);
        let a = beam.axis;
        let n = r.column(a).into_owned();
        // n·(o + s·e_a − t) = c  (the mirror plane p_B[a] = c in the world)
        let s = (mirror.offset_m - n.dot(&(o - t))) / n[a];
        let mut p = o;
        p[a] += s;
        let pb = r.transpose() * (p - t);
        ([pb.x, pb.y, pb.z], p[a] - mirror.offset_m, n[a])
    }

    /// Every mode's deflection along beam i (0-based reading index) at its hit point on the
    /// rigidly moved mirror, into `self.buf`: from the tables when built, else from the exact
    /// polynomial modes of `model` (an error if there is none). Returns (rigid reading, cosine
    /// between beam and mirror normal). Errors if the beam misses its mirror (naming the beam
    /// and the hit point).
    #[inline(always)]
    fn modes_at_hit(
        &mut self,
        model: Option<&PlateModel>,
        i: usize,
        q_r: &[f64; 6],
        rot: &Matrix3<f64>,
    ) -> Result<(f64, f64), String> {
        let (beam, mi) = self.beams[i];
        let mirror = *self.mirror(mi);
        let (pb, rigid, cosine) = Self::rigid_hit(&beam, &mirror, q_r, rot);
        let (u, v) = match mirror.axis {
            0 => (pb[1], pb[2]),
            1 => (pb[0], pb[2]),
            _ => (pb[0], pb[1]),
        };
        let tol = 1e-12;
        if !(u >= mirror.lo[0] - tol
            && u <= mirror.hi[0] + tol
            && v >= mirror.lo[1] - tol
            && v <= mirror.hi[1] + tol)
        {
            return Err(format!(
                "sensors: beam {} misses the {} mirror at pose {:?} (hit at ({u:.4}, {v:.4}) m in the plate, mirror spans ({:.4}..{:.4}, {:.4}..{:.4}))",
                beam_name(i), mirror.name, q_r, mirror.lo[0], mirror.hi[0], mirror.lo[1], mirror.hi[1]
            ));
        }
        match (&self.tables, mirror.axis, model) {
            (Some(t), 2, _) => t.top.eval(pb[0], pb[1], &mut self.buf),
            (Some(t), a, _) if a < 2 => t.edges[a].eval(pb, &mut self.buf),
            (_, a, Some(m)) => m.mode_component(pb, a, &mut self.buf),
            _ => {
                return Err(
                    "sensors: mode shapes without a plate model need the surface tables (top_table_spacing_m > 0)"
                        .to_string(),
                )
            }
        }
        Ok((rigid, cosine))
    }

    /// Noise-free readings at pose q_r with modal coordinates q_f. Errors if a beam misses its
    /// mirror (naming the beam and the hit point). Compiled for AVX when the CPU has it
    /// (chosen at run time; the same operations in the same order, no fused multiply-add:
    /// bit-identical to the SSE2 build, tested).
    pub fn read_exact(
        &mut self,
        model: &PlateModel,
        q_r: &[f64; 6],
        q_f: &[f64],
        out: &mut Readings,
    ) -> Result<(), String> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            return unsafe { self.read_exact_avx(model, q_r, q_f, out) };
        }
        self.read_exact_baseline(model, q_r, q_f, out)
    }

    /// [`Self::read_exact_baseline`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(crate) unsafe fn read_exact_avx(
        &mut self,
        model: &PlateModel,
        q_r: &[f64; 6],
        q_f: &[f64],
        out: &mut Readings,
    ) -> Result<(), String> {
        self.read_exact_baseline(model, q_r, q_f, out)
    }

    /// [`Self::read_exact`] in the baseline instruction set (SSE2 on x86_64).
    #[inline(always)]
    pub(crate) fn read_exact_baseline(
        &mut self,
        model: &PlateModel,
        q_r: &[f64; 6],
        q_f: &[f64],
        out: &mut Readings,
    ) -> Result<(), String> {
        if q_f.len() != model.n_flexible() {
            return Err(format!(
                "sensors: expected {} modal coordinates, got {}",
                model.n_flexible(),
                q_f.len()
            ));
        }
        if q_r.iter().chain(q_f).any(|v| !v.is_finite()) {
            return Err(format!("sensors: expected a finite pose and modal coordinates, got q_r = {q_r:?}, q_f = {q_f:?}"));
        }
        let rot = rotation(q_r[3], q_r[4], q_r[5]);
        let mut values = [0.0; N_LIFM + N_AUX];
        for (i, v) in values.iter_mut().enumerate() {
            let (rigid, cosine) = self.modes_at_hit(Some(model), i, q_r, &rot)?;
            let normal_shift: f64 = self.buf.iter().zip(q_f).map(|(d, q)| d * q).sum();
            *v = rigid + normal_shift / cosine;
        }
        out.y.copy_from_slice(&values[..N_LIFM]);
        out.zaux.copy_from_slice(&values[N_LIFM..]);
        Ok(())
    }

    /// The beam layout this system was built with.
    pub fn layout(&self) -> &SensorLayout {
        &self.layout
    }

    /// Offsets c of the three mirror planes p_T[axis] = c in the plate frame T (m): the +x side
    /// mirror (x = c), the +y side mirror (y = c) and the top mirror (z = c). With `layout` this
    /// is the whole rigid geometry of the readings (used by `estimation` to invert it).
    pub fn mirror_plane_offsets_m(&self) -> [f64; 3] {
        [
            self.x_mirror.offset_m,
            self.y_mirror.offset_m,
            self.top.offset_m,
        ]
    }

    /// The sensor sample a reading at `t_s` (s from the start) carries.
    pub fn sample_at(&self, t_s: f64) -> u64 {
        sample_index(t_s, self.layout.sample_period_s)
    }

    /// Readings at time `t_s` (s from the start of the simulation) with the seeded white noise
    /// of its sensor sample added: reading j of sample k gets deviate 34·k + j of the stream.
    pub fn read(
        &mut self,
        model: &PlateModel,
        q_r: &[f64; 6],
        q_f: &[f64],
        t_s: f64,
        out: &mut Readings,
    ) -> Result<(), String> {
        self.read_exact(model, q_r, q_f, out)?;
        let s = self.layout.noise_rms_m;
        if s > 0.0 {
            let first = self.sample_at(t_s).wrapping_mul((N_LIFM + N_AUX) as u64);
            for (j, v) in out.y.iter_mut().chain(out.zaux.iter_mut()).enumerate() {
                *v += s * self.noise.normal(first.wrapping_add(j as u64));
            }
        }
        Ok(())
    }

    /// Φ_r^O(q_r) of (3) to first order in the angles: the rows of the 9 main readings in q_r,
    /// with the position-dependent lever arms from the beam to the plate's centre of mass:
    /// x beam at (y_b, z_b): x − ζ(y_b − y) + ψ(z_b − z); y beam at (x_b, z_b):
    /// y + ζ(x_b − x) − χ(z_b − z); z beam at (x_b, y_b): z − ψ(x_b − x) + χ(y_b − y).
    pub fn rigid_output_matrix(&self, q_r: &[f64; 6]) -> [[f64; 6]; N_LIFM] {
        let (x, y, z) = (q_r[0], q_r[1], q_r[2]);
        let l = &self.layout;
        let mut m = [[0.0; 6]; N_LIFM];
        for i in 0..3 {
            let [yb, zb] = l.x_beams_yz_m[i];
            m[i] = [1.0, 0.0, 0.0, 0.0, zb - z, -(yb - y)];
            let [xb, zb] = l.y_beams_xz_m[i];
            m[3 + i] = [0.0, 1.0, 0.0, -(zb - z), 0.0, xb - x];
            let [xb, yb] = l.z_beams_xy_m[i];
            m[6 + i] = [0.0, 0.0, 1.0, yb - y, -(xb - x), 0.0];
        }
        m
    }

    /// Φ_f^O(q_r) of (3) for the nine main readings and the first `out.len()` modes:
    /// `out[k][i]` = deflection of the mirror along beam i per unit modal coordinate k at its
    /// current hit point (m per √kg·m, the plate's mass-normalised modes). From the surface
    /// tables, so the system must have been built with `top_table_spacing_m` > 0; no
    /// allocation (the controller's modal estimator calls it every sample). Errors if a beam
    /// misses its mirror or more modes are asked than the plate has.
    pub fn flexible_output_matrix(
        &mut self,
        q_r: &[f64; 6],
        out: &mut [[f64; N_LIFM]],
    ) -> Result<(), String> {
        if out.len() > self.buf.len() {
            return Err(format!(
                "sensors: Φ_f^O of {} modes asked, the plate has {}",
                out.len(),
                self.buf.len()
            ));
        }
        let rot = rotation(q_r[3], q_r[4], q_r[5]);
        for i in 0..N_LIFM {
            let (_, cosine) = self.modes_at_hit(None, i, q_r, &rot)?;
            for (col, d) in out.iter_mut().zip(&self.buf) {
                col[i] = d / cosine;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::plate::PlateSpec;
    use std::sync::OnceLock;

    fn model() -> &'static PlateModel {
        static M: OnceLock<PlateModel> = OnceLock::new();
        M.get_or_init(|| {
            PlateModel::new(&PlateSpec {
                basis_degree: 10,
                ..PlateSpec::default()
            })
            .unwrap()
        })
    }

    /// Nominal levitated pose: magnets 1 mm above the stator.
    fn nominal() -> [f64; 6] {
        let (_, zbot) = model().top_and_bottom_z_t_m();
        [0.0, 0.0, 0.001 - zbot, 0.0, 0.0, 0.0]
    }

    /// Noise-free, exact polynomial modes (no tables).
    fn sensors() -> Sensors {
        let layout = SensorLayout {
            noise_rms_m: 0.0,
            top_table_spacing_m: 0.0,
            ..SensorLayout::default()
        };
        Sensors::new(model(), layout, 1).unwrap()
    }

    #[test]
    fn pure_translation_reads_the_translation_on_every_beam() {
        let mut s = sensors();
        let q0 = nominal();
        let mut r = Readings::default();
        let q = [q0[0] + 0.03, q0[1] - 0.02, q0[2] + 1e-4, 0.0, 0.0, 0.0];
        s.read_exact(model(), &q, &[0.0; 9], &mut r).unwrap();
        for i in 0..3 {
            assert!((r.y[i] - q[0]).abs() < 1e-15);
            assert!((r.y[3 + i] - q[1]).abs() < 1e-15);
            assert!((r.y[6 + i] - q[2]).abs() < 1e-15);
        }
        assert!(r.zaux.iter().all(|z| (z - q[2]).abs() < 1e-15));
    }

    /// Independent geometry: rotate three points of the mirror plane, intersect the beam with
    /// the plane through them (Cramer's rule on the plane's parametrisation).
    fn predicted(axis: usize, beam: [f64; 3], q: &[f64; 6], plane_offset: f64) -> f64 {
        let r = rotation(q[3], q[4], q[5]);
        let t = Vector3::new(q[0], q[1], q[2]);
        let (b1, b2) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut p0 = Vector3::zeros();
        p0[axis] = plane_offset;
        let mut p1 = p0;
        p1[b1] += 0.1;
        let mut p2 = p0;
        p2[b2] += 0.1;
        let (w0, w1, w2) = (r * p0 + t, r * p1 + t, r * p2 + t);
        // o + s e_a = w0 + α (w1 − w0) + β (w2 − w0)
        let mut e = Vector3::zeros();
        e[axis] = 1.0;
        let m = nalgebra::Matrix3::from_columns(&[e, w0 - w1, w0 - w2]);
        let sol = m.try_inverse().unwrap() * (w0 - Vector3::from(beam));
        beam[axis] + sol[0] - plane_offset
    }

    #[test]
    fn pure_rotation_reads_what_ray_plane_geometry_and_lever_arms_predict() {
        let mut s = sensors();
        let q0 = nominal();
        let mut r = Readings::default();
        for (k, angle) in [(3usize, 2e-4), (4, -3e-4), (5, 5e-4)] {
            let mut q = q0;
            q[k] = angle;
            q[0] += 0.01;
            s.read_exact(model(), &q, &[0.0; 9], &mut r).unwrap();
            let lin = s.rigid_output_matrix(&q);
            for (i, lin_i) in lin.iter().enumerate() {
                let (axis, beam, mirror) = match i {
                    0..=2 => (
                        0,
                        [
                            0.0,
                            s.layout.x_beams_yz_m[i][0],
                            s.layout.x_beams_yz_m[i][1],
                        ],
                        s.x_mirror,
                    ),
                    3..=5 => (
                        1,
                        [
                            s.layout.y_beams_xz_m[i - 3][0],
                            0.0,
                            s.layout.y_beams_xz_m[i - 3][1],
                        ],
                        s.y_mirror,
                    ),
                    _ => (
                        2,
                        [
                            s.layout.z_beams_xy_m[i - 6][0],
                            s.layout.z_beams_xy_m[i - 6][1],
                            0.0,
                        ],
                        s.top,
                    ),
                };
                let exact = predicted(axis, beam, &q, mirror.offset_m);
                assert!(
                    (r.y[i] - exact).abs() < 1e-14,
                    "angle {k} beam {i}: {} vs {exact}",
                    r.y[i]
                );
                // First-order lever arms: error of second order in the angle (θ²·lever).
                let first: f64 = lin_i.iter().zip(&q).map(|(a, b)| a * b).sum();
                assert!(
                    (r.y[i] - first).abs() < 2.0 * angle * angle,
                    "angle {k} beam {i}: {} vs {first}",
                    r.y[i]
                );
                // and the rotation is seen at all
                if lin_i[k].abs() > 1e-3 {
                    assert!((r.y[i] - q[axis]).abs() > 0.5 * (lin_i[k] * angle).abs());
                }
            }
        }
    }

    #[test]
    fn a_pure_mode_shows_its_shape_on_the_auxiliary_grid() {
        let mut s = sensors();
        let q0 = nominal();
        let m = model();
        let mut r = Readings::default();
        let (ztop, _) = m.top_and_bottom_z_t_m();
        for k in 0..4 {
            let mut qf = vec![0.0; 9];
            qf[k] = 1e-6;
            s.read_exact(m, &q0, &qf, &mut r).unwrap();
            let mut buf = vec![[0.0; 3]; 9];
            let mut dot = 0.0;
            let (mut n1, mut n2) = (0.0, 0.0);
            for (i, z) in r.zaux.iter().enumerate() {
                let (x, y) = (s.layout.aux_x_m[i % 5], s.layout.aux_y_m[i / 5]);
                m.mode_displacements([x, y, ztop], &mut buf);
                let expect = q0[2] + 1e-6 * buf[k][2];
                assert!(
                    (z - expect).abs() < 1e-17,
                    "mode {k} aux {i}: {z} vs {expect}"
                );
                dot += (z - q0[2]) * buf[k][2];
                n1 += (z - q0[2]).powi(2);
                n2 += buf[k][2].powi(2);
            }
            assert!(dot / (n1 * n2).sqrt() > 1.0 - 1e-12);
            // Modes deform the plate: the grid is not flat.
            let spread = r.zaux.iter().fold(0.0f64, |a, z| a.max((z - q0[2]).abs()));
            assert!(spread > 1e-8, "mode {k} invisible on the grid");
        }
    }

    #[test]
    fn tabulated_top_surface_reads_like_the_exact_modes() {
        let mut exact = sensors();
        let layout = SensorLayout {
            noise_rms_m: 0.0,
            top_table_spacing_m: 0.005,
            ..SensorLayout::default()
        };
        let mut fast = Sensors::new(model(), layout, 1).unwrap();
        let mut q = nominal();
        q[0] = 0.013;
        q[4] = 2e-5;
        let qf = [3e-7, -2e-7, 1e-7, 5e-8, -4e-8, 2e-8, 1e-8, -1e-8, 5e-9];
        let (mut a, mut b) = (Readings::default(), Readings::default());
        exact.read_exact(model(), &q, &qf, &mut a).unwrap();
        fast.read_exact(model(), &q, &qf, &mut b).unwrap();
        for (x, y) in a.y.iter().zip(&b.y).chain(a.zaux.iter().zip(&b.zaux)) {
            assert!((x - y).abs() < 1e-13, "{x} vs {y}");
        }
    }

    /// The AVX build of the readings gives exactly the SSE2 one (tables and exact modes, the
    /// plate moved and tilted over the stroke, random modal coordinates).
    #[test]
    fn avx_readings_are_bit_identical_to_the_baseline() {
        #[cfg(target_arch = "x86_64")]
        {
            if !std::arch::is_x86_feature_detected!("avx") {
                println!("no AVX on this CPU: nothing to compare");
                return;
            }
            let layout = SensorLayout {
                noise_rms_m: 0.0,
                top_table_spacing_m: 0.005,
                aux_x_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
                aux_y_m: [-0.02, -0.01, 0.0, 0.01, 0.02],
                ..SensorLayout::default()
            };
            let mut tabled = Sensors::new(model(), layout.clone(), 1).unwrap();
            let mut exact = Sensors::new(
                model(),
                SensorLayout {
                    top_table_spacing_m: 0.0,
                    ..layout
                },
                1,
            )
            .unwrap();
            let mut rng = crate::rng::Rng::new(12);
            let (mut a, mut b) = (Readings::default(), Readings::default());
            let bits = |r: &Readings| {
                r.y.iter()
                    .chain(&r.zaux)
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            for k in 0..300 {
                let mut q = nominal();
                q[0] = 0.08 * (2.0 * rng.uniform() - 1.0);
                q[1] = 0.08 * (2.0 * rng.uniform() - 1.0);
                q[3] = 1e-3 * (2.0 * rng.uniform() - 1.0);
                q[4] = 1e-3 * (2.0 * rng.uniform() - 1.0);
                q[5] = 1e-2 * (2.0 * rng.uniform() - 1.0);
                let qf: Vec<f64> = (0..model().n_flexible())
                    .map(|_| 1e-6 * (2.0 * rng.uniform() - 1.0))
                    .collect();
                let s = if k % 3 == 0 { &mut exact } else { &mut tabled };
                s.read_exact_baseline(model(), &q, &qf, &mut a).unwrap();
                // SAFETY: AVX detected above.
                unsafe { s.read_exact_avx(model(), &q, &qf, &mut b) }.unwrap();
                assert_eq!(bits(&a), bits(&b), "pose {q:?}");
            }
        }
    }

    fn layout_period() -> f64 {
        SensorLayout::default().sample_period_s
    }

    #[test]
    fn the_noise_is_held_over_a_sample_and_new_at_the_next() {
        let mut s = Sensors::new(model(), SensorLayout::default(), 3).unwrap();
        let q0 = nominal();
        let ts = layout_period();
        let mut at = |t: f64| {
            let mut r = Readings::default();
            s.read(model(), &q0, &[0.0; 9], t, &mut r).unwrap();
            r
        };
        let (r0, r_mid, r1) = (at(2.0 * ts), at(2.7 * ts), at(3.0 * ts));
        assert_eq!(r0, r_mid);
        assert!(r0.y.iter().zip(&r1.y).all(|(a, b)| a != b));
        // the same sample read again, after others, is the same reading
        assert_eq!(at(2.0 * ts), r0);
        // and the seed changes it
        let mut other = Sensors::new(model(), SensorLayout::default(), 4).unwrap();
        let mut r = Readings::default();
        other
            .read(model(), &q0, &[0.0; 9], 2.0 * ts, &mut r)
            .unwrap();
        assert_ne!(r, r0);
    }

    #[test]
    fn noise_is_seeded_and_has_the_requested_rms() {
        let layout = SensorLayout::default();
        let mut a = Sensors::new(model(), layout.clone(), 42).unwrap();
        let mut b = Sensors::new(model(), layout, 42).unwrap();
        let q0 = nominal();
        let (mut ra, mut rb) = (Readings::default(), Readings::default());
        let mut sum2 = 0.0;
        let n = 400;
        let ts = layout_period();
        for k in 0..n {
            let t = k as f64 * ts;
            a.read(model(), &q0, &[0.0; 9], t, &mut ra).unwrap();
            b.read(model(), &q0, &[0.0; 9], t, &mut rb).unwrap();
            assert_eq!(ra, rb);
            sum2 +=
                ra.y.iter()
                    .map(|y| (y - q0[0].max(0.0)).powi(2))
                    .take(3)
                    .sum::<f64>();
        }
        let rms = (sum2 / (3 * n) as f64).sqrt();
        assert!((rms / 0.3e-9 - 1.0).abs() < 0.1, "rms {rms}");
    }

    #[test]
    fn a_beam_off_its_mirror_is_an_error_naming_it() {
        let mut s = sensors();
        let mut q = nominal();
        q[0] = 0.2;
        let e = s
            .read_exact(model(), &q, &[0.0; 9], &mut Readings::default())
            .unwrap_err();
        assert!(e.contains("y[4]") && e.contains("+y mirror"), "{e}");
    }
}
