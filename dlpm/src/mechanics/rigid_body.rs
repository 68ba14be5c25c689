//! Rigid-body mechanics of the magnet plate (docs/design.md §3.4; paper (3)–(4) and the
//! substitution Φ_r^T F_M = diag(1/m, 1/m, 1/m, 1/I_x, 1/I_y, 1/I_z) W below Table I).
//!
//! Mass, centre of mass and inertia tensor come from the discrete magnet-plate geometry
//! (`geometry::MagnetPlate::mass_properties`: 281 rotated magnet blocks, carrier, top and side
//! mirrors) whenever the [`PlateSpec`] was derived from it (`PlateSpec::from_magnet_plate`, which
//! `PlateSpec::default()` is), plus the spec's corner point mass. A spec without that
//! (`PlateSpec::homogeneous`, or `discrete_rigid_body: null` in a file) uses the smeared layers'
//! volumes × densities instead ([`RigidBody::smeared`]). Both sum their parts with the one
//! parallel-axis implementation, `geometry::magnet_plate::combine_parts`. The equations of motion
//! are the linear small-angle ones: m·ẍ = F + m·g, I·θ̈ = τ (about the centre of mass, axes of
//! frame T), θ = [χ ψ ζ].
//!
//! Frames: G is the geometric frame of the spec (origin at the centre of the carrier's
//! planform, z = 0 at the bottom face of the magnets; for the reference geometry it coincides
//! with the build frame B); T is parallel to G with its origin at the centre of mass, so
//! r_T = r_G − c_G. Units: kg, m, kg·m².

use crate::geometry::magnet_plate::{combine_parts, cuboid_inertia, MassProperties};
use crate::geometry::MagnetPlate;
use crate::mechanics::plate::{plate_frame_origin_b_m, MirrorFace, PlateSpec};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Standard gravity used for the plate's weight, m/s² (acting along −z of the stator frame).
pub const GRAVITY_M_PER_S2: f64 = 9.80665;

/// A spec's smeared layers must reproduce the mass of the discrete body it carries to this
/// relative tolerance (`from_magnet_plate` makes them equal by construction)...
const CONSISTENT_MASS_REL: f64 = 1e-9;
/// ...and its centre of mass to this distance, m (scattered magnets move the discrete centre of
/// mass by µm; an edited layer or mirror moves it by mm).
const CONSISTENT_COM_M: f64 = 1e-4;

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

type Part = (f64, Vector3<f64>, Matrix3<f64>);

/// The smeared body's parts in frame G: layers as full-planform boxes of density × fill
/// fraction, side mirrors as boxes; the corner point mass is added separately.
fn smeared_parts(spec: &PlateSpec) -> Vec<Part> {
    let mut out = Vec::new();
    let (a, b) = (spec.length_x_m, spec.width_y_m);
    let mut z0 = 0.0;
    for layer in &spec.layers {
        let m = a * b * layer.thickness_m * layer.density_kg_m3 * layer.mass_fraction;
        let size = [a, b, layer.thickness_m];
        out.push((
            m,
            Vector3::new(0.0, 0.0, z0 + 0.5 * layer.thickness_m),
            cuboid_inertia(m, &size),
        ));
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
                [mirror.thickness_m, mirror.length_m, mirror.height_m],
            ),
            MirrorFace::PlusY | MirrorFace::MinusY => (
                Vector3::new(0.0, sc, zc),
                [mirror.length_m, mirror.thickness_m, mirror.height_m],
            ),
        };
        out.push((m, centre, cuboid_inertia(m, &size)));
    }
    out
}

fn corner_part(spec: &PlateSpec) -> Option<Part> {
    (spec.corner_mass_kg > 0.0).then(|| {
        (
            spec.corner_mass_kg,
            Vector3::from(spec.corner_mass_position_g_m),
            Matrix3::zeros(),
        )
    })
}

impl RigidBody {
    /// The plant's rigid body: the spec's discrete body (`discrete_rigid_body`, from the
    /// magnet-plate geometry) if it has one, else the smeared layers ([`RigidBody::smeared`]);
    /// in both cases plus the corner point mass. Errors if the spec's layers and mirrors do not
    /// reproduce the discrete body's mass (relative 1e-9) and centre of mass (0.1 mm), i.e.
    /// when a file edited the layers but kept the reference plate's discrete body.
    pub fn from_spec(spec: &PlateSpec) -> Result<Self, String> {
        spec.validate()?;
        let Some(d) = &spec.discrete_rigid_body else {
            return Self::smeared(spec);
        };
        let s = combine_parts(&smeared_parts(spec));
        let dcom = Vector3::from(d.com_g_m);
        let (dm, dc) = (
            (s.mass_kg - d.mass_kg).abs() / d.mass_kg,
            (s.com_build_m - dcom).norm(),
        );
        if !(d.mass_kg > 0.0 && dm <= CONSISTENT_MASS_REL && dc <= CONSISTENT_COM_M) {
            return Err(format!(
                "plate spec key discrete_rigid_body: expected the mass ({} kg) and centre of \
                 mass ({:?} m) of the layers and side mirrors, got {} kg at {:?} m (build the \
                 spec with PlateSpec::from_magnet_plate, or set discrete_rigid_body to null to \
                 use the layers)",
                s.mass_kg,
                [s.com_build_m.x, s.com_build_m.y, s.com_build_m.z],
                d.mass_kg,
                d.com_g_m
            ));
        }
        let mut parts = vec![(d.mass_kg, dcom, d.inertia())];
        parts.extend(corner_part(spec));
        Self::from_parts(&parts)
    }

    /// Mass properties of the smeared model: layer volumes × densities × fill fractions
    /// (`Layer::mass_fraction`), side mirrors and the corner mass. This is exactly the rigid
    /// part of the Ritz mass matrix (test `ritz_rigid_mass_matrix_equals_volumes_times_densities`);
    /// for the reference plate it has the discrete body's mass and centre of mass but I_x, I_y
    /// 4.8 % lower, because the 45°-rotated edge magnets overhang the carrier by up to 12.5 mm.
    pub fn smeared(spec: &PlateSpec) -> Result<Self, String> {
        spec.validate()?;
        let mut parts = smeared_parts(spec);
        parts.extend(corner_part(spec));
        Self::from_parts(&parts)
    }

    /// Mass properties of the discrete magnet plate (`MagnetPlate::mass_properties`), centre of
    /// mass expressed in the plate model's frame G ([`plate_frame_origin_b_m`]).
    pub fn from_geometry(plate: &MagnetPlate) -> Result<Self, String> {
        plate.validate()?;
        let origin = Vector3::from(plate_frame_origin_b_m(plate)?);
        let mp = plate.mass_properties();
        Self::from_mass_properties(&mp, &origin)
    }

    fn from_mass_properties(
        mp: &MassProperties,
        origin_b_m: &Vector3<f64>,
    ) -> Result<Self, String> {
        if !(mp.mass_kg > 0.0 && mp.mass_kg.is_finite()) {
            return Err(format!(
                "plate: expected a positive total mass, got {} kg",
                mp.mass_kg
            ));
        }
        let c = mp.com_build_m - origin_b_m;
        Ok(RigidBody {
            mass_kg: mp.mass_kg,
            com_g_m: [c.x, c.y, c.z],
            inertia_kg_m2: std::array::from_fn(|r| {
                std::array::from_fn(|k| mp.inertia_kg_m2[(r, k)])
            }),
        })
    }

    fn from_parts(parts: &[Part]) -> Result<Self, String> {
        Self::from_mass_properties(&combine_parts(parts), &Vector3::zeros())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rotation;

    #[test]
    fn reference_plate_weighs_about_9_1_kg_and_its_com_leans_to_the_mirrors() {
        let rb = RigidBody::from_spec(&PlateSpec::default()).unwrap();
        println!(
            "mass {:.4} kg, com_G {:?} m, I {:?}",
            rb.mass_kg, rb.com_g_m, rb.inertia_kg_m2
        );
        assert!((8.5..9.5).contains(&rb.mass_kg), "mass {}", rb.mass_kg);
        // Mirrors on +x and +y pull the centre of mass that way by about 3 mm (the plate is no
        // longer symmetric about x = y: it is 25 mm longer along y).
        assert!(rb.com_g_m[0] > 1e-3 && rb.com_g_m[1] > 1e-3);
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
