//! Rigid-body mechanics of the magnet plate (DESIGN.md §3.4; paper (3)–(4) and the
//! substitution Φ_r^T F_M = diag(1/m, 1/m, 1/m, 1/I_x, 1/I_y, 1/I_z) W below Table I).
//!
//! Mass, centre of mass and inertia tensor come from the same [`PlateSpec`] as the flexible
//! model (volumes × densities of the layers, side mirrors and corner point mass), never from
//! constants. The equations of motion are the linear small-angle ones:
//! m·ẍ = F + m·g, I·θ̈ = τ (about the centre of mass, axes of frame T), θ = [χ ψ ζ].
//!
//! Frames: G is the geometric frame of the spec (origin at the centre of the carrier's
//! planform, z = 0 at the bottom face of the magnets); T is parallel to G with its origin at the
//! centre of mass, so r_T = r_G − c_G. Units: kg, m, kg·m².

use crate::plate::{MirrorFace, PlateSpec};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Standard gravity used for the plate's weight, m/s² (acting along −z of the stator frame).
pub const GRAVITY_M_PER_S2: f64 = 9.80665;

/// One homogeneous box (or point) of the plate body, in frame G.
#[derive(Clone, Copy, Debug)]
struct MassPart {
    mass_kg: f64,
    centre_g_m: Vector3<f64>,
    /// Edge lengths of the box; zero for a point mass.
    size_m: Vector3<f64>,
}

/// Rigid-body properties of the plate, about its centre of mass in the axes of frame T.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RigidBody {
    /// m, kg.
    pub mass_kg: f64,
    /// Centre of mass in frame G (planform centre, bottom of magnets), m.
    pub com_g_m: [f64; 3],
    /// Inertia tensor about the centre of mass, axes of T, kg·m² (products of inertia
    /// included: the side mirrors on +x and +y make them non-zero).
    pub inertia_kg_m2: [[f64; 3]; 3],
}

fn parts(spec: &PlateSpec) -> Vec<MassPart> {
    let mut out = Vec::new();
    let (a, b) = (spec.length_x_m, spec.width_y_m);
    let mut z0 = 0.0;
    for layer in &spec.layers {
        let m = a * b * layer.thickness_m * layer.density_kg_m3 * layer.mass_fraction;
        out.push(MassPart {
            mass_kg: m,
            centre_g_m: Vector3::new(0.0, 0.0, z0 + 0.5 * layer.thickness_m),
            size_m: Vector3::new(a, b, layer.thickness_m),
        });
        z0 += layer.thickness_m;
    }
    for mirror in &spec.side_mirrors {
        let (lo, hi) = mirror.offset_range_m(a, b);
        let m = mirror.length_m * mirror.thickness_m * mirror.height_m * mirror.density_kg_m3;
        let zc = mirror.z_bottom_m + 0.5 * mirror.height_m;
        let sc = 0.5 * (lo + hi);
        let (centre, size) = match mirror.face {
            MirrorFace::PlusX | MirrorFace::MinusX => (
                Vector3::new(sc, 0.0, zc),
                Vector3::new(mirror.thickness_m, mirror.length_m, mirror.height_m),
            ),
            MirrorFace::PlusY | MirrorFace::MinusY => (
                Vector3::new(0.0, sc, zc),
                Vector3::new(mirror.length_m, mirror.thickness_m, mirror.height_m),
            ),
        };
        out.push(MassPart {
            mass_kg: m,
            centre_g_m: centre,
            size_m: size,
        });
    }
    if spec.corner_mass_kg > 0.0 {
        let p = spec.corner_mass_position_g_m;
        out.push(MassPart {
            mass_kg: spec.corner_mass_kg,
            centre_g_m: Vector3::new(p[0], p[1], p[2]),
            size_m: Vector3::zeros(),
        });
    }
    out
}

impl RigidBody {
    /// Mass properties from the spec's volumes and densities (the magnet layer counts with its
    /// fill fraction, `Layer::mass_fraction`).
    pub fn from_spec(spec: &PlateSpec) -> Result<Self, String> {
        spec.validate()?;
        let ps = parts(spec);
        let mass: f64 = ps.iter().map(|p| p.mass_kg).sum();
        if mass <= 0.0 {
            return Err(format!(
                "plate spec: expected a positive total mass, got {mass} kg"
            ));
        }
        let com = ps
            .iter()
            .fold(Vector3::zeros(), |acc, p| acc + p.centre_g_m * p.mass_kg)
            / mass;
        let mut inertia = Matrix3::zeros();
        for p in &ps {
            let s = p.size_m;
            let own = Matrix3::from_diagonal(&Vector3::new(
                s.y * s.y + s.z * s.z,
                s.x * s.x + s.z * s.z,
                s.x * s.x + s.y * s.y,
            )) * (p.mass_kg / 12.0);
            let r = p.centre_g_m - com;
            let shift = (Matrix3::identity() * r.dot(&r) - r * r.transpose()) * p.mass_kg;
            inertia += own + shift;
        }
        let mut i = [[0.0; 3]; 3];
        for (r, row) in i.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = inertia[(r, c)];
            }
        }
        Ok(RigidBody {
            mass_kg: mass,
            com_g_m: [com.x, com.y, com.z],
            inertia_kg_m2: i,
        })
    }

    /// Inertia tensor as a nalgebra matrix, kg·m².
    pub fn inertia(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.inertia_kg_m2[r][c])
    }

    /// Rigid-body accelerations q̈_r = [ẍ ÿ z̈ χ̈ ψ̈ ζ̈] from the wrench W = [F; τ] about the centre
    /// of mass (N, N·m, axes of T ≈ stator axes for small angles), including gravity along −z.
    /// Small-angle, linear: I·θ̈ = τ, no gyroscopic terms.
    pub fn accelerations(&self, wrench: &[f64; 6]) -> Result<[f64; 6], String> {
        let inv = self
            .inertia()
            .try_inverse()
            .ok_or_else(|| "rigid body: inertia tensor is singular".to_string())?;
        let tau = inv * Vector3::new(wrench[3], wrench[4], wrench[5]);
        Ok([
            wrench[0] / self.mass_kg,
            wrench[1] / self.mass_kg,
            wrench[2] / self.mass_kg - GRAVITY_M_PER_S2,
            tau.x,
            tau.y,
            tau.z,
        ])
    }

    /// The 6×6 rigid mass matrix diag(m, m, m, I) in the coordinates q_r, kg and kg·m².
    pub fn mass_matrix(&self) -> [[f64; 6]; 6] {
        let mut m = [[0.0; 6]; 6];
        for (k, row) in m.iter_mut().enumerate().take(3) {
            row[k] = self.mass_kg;
        }
        for r in 0..3 {
            for c in 0..3 {
                m[3 + r][3 + c] = self.inertia_kg_m2[r][c];
            }
        }
        m
    }
}

/// Rotation matrix of the small-angle pose angles θ = [χ ψ ζ] (rad): the Cardan product
/// R = R_z(ζ)·R_y(ψ)·R_x(χ). It is used where geometry must be exact (interferometer hit
/// points); to first order it equals I + `[θ]×`, the linearisation of the dynamics.
pub fn rotation(chi: f64, psi: f64, zeta: f64) -> Matrix3<f64> {
    let (sx, cx) = chi.sin_cos();
    let (sy, cy) = psi.sin_cos();
    let (sz, cz) = zeta.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_plate_weighs_about_8_8_kg_and_its_com_leans_to_the_mirrors() {
        let rb = RigidBody::from_spec(&PlateSpec::default()).unwrap();
        println!(
            "mass {:.4} kg, com_G {:?} m, I {:?}",
            rb.mass_kg, rb.com_g_m, rb.inertia_kg_m2
        );
        assert!((8.0..9.0).contains(&rb.mass_kg), "mass {}", rb.mass_kg);
        // Mirrors on +x and +y pull the centre of mass that way, symmetric about x = y.
        assert!(rb.com_g_m[0] > 1e-3 && (rb.com_g_m[0] - rb.com_g_m[1]).abs() < 1e-12);
        // Heavy magnets at the bottom: the centre of mass is below the stack mid-height (9 mm).
        assert!(rb.com_g_m[2] < 0.009);
        let i = rb.inertia_kg_m2;
        assert!(i[2][2] > i[0][0] && i[0][1] > 0.0, "I {:?}", i);
    }

    #[test]
    fn a_single_box_has_the_textbook_inertia() {
        let spec = PlateSpec::homogeneous(0.4, 0.2, 0.01, 70e9, 0.33, 2700.0);
        let rb = RigidBody::from_spec(&spec).unwrap();
        let m = 0.4 * 0.2 * 0.01 * 2700.0;
        assert!((rb.mass_kg - m).abs() < 1e-12);
        let izz = m * (0.4f64.powi(2) + 0.2f64.powi(2)) / 12.0;
        assert!((rb.inertia_kg_m2[2][2] - izz).abs() < 1e-15);
        assert!(rb.inertia_kg_m2[0][1].abs() < 1e-18);
    }

    #[test]
    fn gravity_accelerates_a_free_plate_down_at_g() {
        let rb = RigidBody::from_spec(&PlateSpec::default()).unwrap();
        let acc = rb.accelerations(&[0.0; 6]).unwrap();
        assert_eq!(acc[2], -GRAVITY_M_PER_S2);
        let hover = rb
            .accelerations(&[0.0, 0.0, rb.mass_kg * GRAVITY_M_PER_S2, 0.0, 0.0, 0.0])
            .unwrap();
        assert!(hover.iter().all(|a| a.abs() < 1e-12));
    }

    #[test]
    fn small_rotation_matches_its_linearisation() {
        let r = rotation(1e-4, -2e-4, 3e-4);
        let lin = Matrix3::new(1.0, -3e-4, -2e-4, 3e-4, 1.0, -1e-4, 2e-4, 1e-4, 1.0);
        assert!((r - lin).abs().max() < 1e-7);
        assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-15);
    }
}
