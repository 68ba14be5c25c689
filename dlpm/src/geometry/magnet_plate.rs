//! The magnet plate (§3.1): the 45° quasi-Halbach array of 281 NdFeB cuboids under an aluminium
//! carrier, a top mirror and two side mirrors; mass, centre of mass and inertia tensor from the
//! volumes and densities (the m and I_x, I_y, I_z that replace Φ_r^T F_M in eq. (3)).
//!
//! Lattice: τ_n = √2·τ_p, rotated 45°, lattice point (u, v) at (x, y) = τ_p·(u − v, u + v) in
//! the build frame B. Main magnets (±z) at integer (u, v) with polarisation sign (−1)^(u+v)
//! (+z at the lattice centre); Halbach magnets at the edge midpoints (u + ½, v) and (u, v + ½),
//! polarised along ±û = ±(1, 1)/√2 or ±v̂ = (−1, 1)/√2, pointing from the +z neighbour to the
//! −z neighbour. With M = (sin ks, cos ks) along a lattice line the field above the array
//! cancels and the strong side is below, facing the stator. Kept: |u − v| ≤ 6.5 and
//! |u + v| ≤ 6.5, i.e. 85 main + 196 Halbach magnets.

use super::{check_finite, check_positive, rot_z};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Which role a magnet plays in the Halbach array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MagnetKind {
    /// ±z magnetised, at an integer lattice point.
    Main,
    /// At (u + ½, v), magnetised along ±û.
    HalbachU,
    /// At (u, v + ½), magnetised along ±v̂.
    HalbachV,
}

/// One uniformly magnetised cuboid (in the build frame B).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Magnet {
    pub kind: MagnetKind,
    /// Centre in the build frame B (m).
    pub center_m: [f64; 3],
    /// Edge lengths along the magnet's own axes before its rotation about z (m).
    pub size_m: [f64; 3],
    /// Rotation of the magnet's own axes about z, relative to the plate axes (degrees).
    pub rotation_z_deg: f64,
    /// Polarisation J = μ0·M in the plate axes (T); |J| is the remanence B_r.
    pub polarization_t: [f64; 3],
    /// Relative permeability μ_r (recoil). Kept for the record: the force model treats the
    /// magnets as rigid (μ_r = 1), the usual surface-charge model, see docs/electromagnetics.md.
    pub mu_r: f64,
    /// Density (kg/m³).
    pub density_kg_m3: f64,
}

impl Magnet {
    /// Rotation from the magnet's own axes to the plate axes.
    pub fn rotation(&self) -> Matrix3<f64> {
        rot_z(self.rotation_z_deg.to_radians())
    }

    pub fn volume_m3(&self) -> f64 {
        self.size_m[0] * self.size_m[1] * self.size_m[2]
    }

    /// Half the diagonal: every point of the magnet is within this distance of its centre (m).
    pub fn bounding_radius_m(&self) -> f64 {
        0.5 * (self.size_m[0].powi(2) + self.size_m[1].powi(2) + self.size_m[2].powi(2)).sqrt()
    }
}

/// A homogeneous rigid cuboid (carrier, mirror), axis-aligned with the plate, in frame B.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    pub name: String,
    /// Centre in the build frame B (m).
    pub center_m: [f64; 3],
    /// Edge lengths along x, y, z (m).
    pub size_m: [f64; 3],
    pub density_kg_m3: f64,
    /// Young's modulus E (Pa), for the plate model.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν (–).
    pub poisson_ratio: f64,
}

/// The parameters from which the reference array is generated (§3.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalbachDesign {
    /// Pole pitch τ_p (m).
    pub pole_pitch_m: f64,
    /// Main magnet side / τ_n (–).
    pub main_side_over_lattice: f64,
    /// Halbach magnet width (along its polarisation) / τ_n (–).
    pub halbach_width_over_lattice: f64,
    /// Magnet height (m).
    pub magnet_height_m: f64,
    /// Remanence B_r (T).
    pub remanence_t: f64,
    /// μ_r (–).
    pub mu_r: f64,
    /// NdFeB density (kg/m³).
    pub magnet_density_kg_m3: f64,
    /// Keep magnets with |u − v| ≤ limit and |u + v| ≤ limit (lattice units).
    pub lattice_limit: f64,
    /// Plate length along x (m); along y it is this plus `plate_extra_y_m`.
    pub plate_side_m: f64,
    /// Extra length of the plate along y (m), centred: carrier and top mirror are
    /// `plate_side_m` × (`plate_side_m` + this), the magnet array unchanged. A square plate with
    /// its mirrors on +x and +y is symmetric about the diagonal x = y, which makes modes 4 and 5
    /// a near-degenerate pair (0.21 % apart) that any small error (a corner mass) rotates into
    /// each other; 25 mm keeps them 5.4 % apart and themselves under the realism model
    /// (docs/plate.md, "Breaking the diagonal symmetry"). Absent in a file: 0 (square).
    #[serde(default)]
    pub plate_extra_y_m: f64,
    /// Carrier thickness (m), density (kg/m³), E (Pa), ν.
    pub carrier_thickness_m: f64,
    pub carrier_density_kg_m3: f64,
    pub carrier_youngs_modulus_pa: f64,
    pub carrier_poisson_ratio: f64,
    /// Top mirror thickness (m) and glass-ceramic properties.
    pub mirror_thickness_m: f64,
    pub mirror_density_kg_m3: f64,
    pub mirror_youngs_modulus_pa: f64,
    pub mirror_poisson_ratio: f64,
    /// Side mirrors (on +x and +y): height (m, from the magnets' bottom) and thickness (m).
    pub side_mirror_height_m: f64,
    pub side_mirror_thickness_m: f64,
}

impl HalbachDesign {
    pub fn reference() -> Self {
        HalbachDesign {
            pole_pitch_m: 0.025,
            main_side_over_lattice: 0.7,
            halbach_width_over_lattice: 0.3,
            magnet_height_m: 0.007,
            remanence_t: 1.23,
            mu_r: 1.05,
            magnet_density_kg_m3: 7500.0,
            lattice_limit: 6.5,
            plate_side_m: 0.325,
            plate_extra_y_m: 0.025,
            carrier_thickness_m: 0.008,
            carrier_density_kg_m3: 2700.0,
            carrier_youngs_modulus_pa: 70e9,
            carrier_poisson_ratio: 0.33,
            mirror_thickness_m: 0.003,
            mirror_density_kg_m3: 2530.0,
            mirror_youngs_modulus_pa: 90e9,
            mirror_poisson_ratio: 0.24,
            side_mirror_height_m: 0.018,
            side_mirror_thickness_m: 0.010,
        }
    }

    /// τ_n = √2·τ_p (m).
    pub fn lattice_constant_m(&self) -> f64 {
        std::f64::consts::SQRT_2 * self.pole_pitch_m
    }

    /// Generates the plate: magnets, carrier, top mirror, side mirrors (frame B).
    pub fn build(&self) -> MagnetPlate {
        let tp = self.pole_pitch_m;
        let tn = self.lattice_constant_m();
        let h = self.magnet_height_m;
        let br = self.remanence_t;
        let lim = self.lattice_limit + 1e-9;
        let u_hat = [
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ];
        let v_hat = [
            -std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ];
        let sign = |u: i64, v: i64| {
            if (u + v).rem_euclid(2) == 0 {
                1.0
            } else {
                -1.0
            }
        };
        let n = (self.lattice_limit.ceil() as i64) + 1;
        let mut magnets = Vec::new();
        let push =
            |magnets: &mut Vec<Magnet>, kind, u: f64, v: f64, size: [f64; 3], j: [f64; 3]| {
                magnets.push(Magnet {
                    kind,
                    center_m: [tp * (u - v), tp * (u + v), 0.5 * h],
                    size_m: size,
                    rotation_z_deg: 45.0,
                    polarization_t: j,
                    mu_r: self.mu_r,
                    density_kg_m3: self.magnet_density_kg_m3,
                })
            };
        let main = self.main_side_over_lattice * tn;
        let hw = self.halbach_width_over_lattice * tn;
        for u in -n..=n {
            for v in -n..=n {
                let (uf, vf) = (u as f64, v as f64);
                if (uf - vf).abs() <= lim && (uf + vf).abs() <= lim {
                    let s = sign(u, v);
                    push(
                        &mut magnets,
                        MagnetKind::Main,
                        uf,
                        vf,
                        [main, main, h],
                        [0.0, 0.0, s * br],
                    );
                }
                // Edge (u, v)–(u+1, v): polarised from the +z end towards the −z end.
                let (hu, hv) = (uf + 0.5, vf);
                if (hu - hv).abs() <= lim && (hu + hv).abs() <= lim {
                    let s = sign(u, v) * br;
                    push(
                        &mut magnets,
                        MagnetKind::HalbachU,
                        hu,
                        hv,
                        [hw, main, h],
                        [s * u_hat[0], s * u_hat[1], 0.0],
                    );
                }
                let (hu, hv) = (uf, vf + 0.5);
                if (hu - hv).abs() <= lim && (hu + hv).abs() <= lim {
                    let s = sign(u, v) * br;
                    push(
                        &mut magnets,
                        MagnetKind::HalbachV,
                        hu,
                        hv,
                        [main, hw, h],
                        [s * v_hat[0], s * v_hat[1], 0.0],
                    );
                }
            }
        }
        let side = self.plate_side_m;
        let side_y = side + self.plate_extra_y_m;
        let ct = self.carrier_thickness_m;
        let mt = self.mirror_thickness_m;
        let carrier = Body {
            name: "carrier".into(),
            center_m: [0.0, 0.0, h + 0.5 * ct],
            size_m: [side, side_y, ct],
            density_kg_m3: self.carrier_density_kg_m3,
            youngs_modulus_pa: self.carrier_youngs_modulus_pa,
            poisson_ratio: self.carrier_poisson_ratio,
        };
        let top_mirror = Body {
            name: "top_mirror".into(),
            center_m: [0.0, 0.0, h + ct + 0.5 * mt],
            size_m: [side, side_y, mt],
            density_kg_m3: self.mirror_density_kg_m3,
            youngs_modulus_pa: self.mirror_youngs_modulus_pa,
            poisson_ratio: self.mirror_poisson_ratio,
        };
        let sh = self.side_mirror_height_m;
        let st = self.side_mirror_thickness_m;
        let glass = |name: &str, c: [f64; 3], s: [f64; 3]| Body {
            name: name.into(),
            center_m: c,
            size_m: s,
            density_kg_m3: self.mirror_density_kg_m3,
            youngs_modulus_pa: self.mirror_youngs_modulus_pa,
            poisson_ratio: self.mirror_poisson_ratio,
        };
        let side_mirrors = vec![
            glass(
                "side_mirror_x",
                [0.5 * side + 0.5 * st, 0.0, 0.5 * sh],
                [st, side_y, sh],
            ),
            glass(
                "side_mirror_y",
                [0.0, 0.5 * side_y + 0.5 * st, 0.5 * sh],
                [side, st, sh],
            ),
        ];
        MagnetPlate {
            design: self.clone(),
            magnets,
            carrier,
            top_mirror,
            side_mirrors,
        }
    }
}

/// The magnet plate as data (frame B). `design` records the generator parameters; the
/// `magnets` list is what the physics uses, so single magnets may be edited (scatter, §3.7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagnetPlate {
    pub design: HalbachDesign,
    pub magnets: Vec<Magnet>,
    pub carrier: Body,
    pub top_mirror: Body,
    pub side_mirrors: Vec<Body>,
}

/// Mass m, centre of mass and inertia tensor of the rigid plate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// m (kg).
    pub mass_kg: f64,
    /// Centre of mass in the build frame B (m): subtract it to go from B to the plate frame T.
    pub com_build_m: Vector3<f64>,
    /// Inertia tensor about the centre of mass, plate axes (kg·m²).
    pub inertia_kg_m2: Matrix3<f64>,
}

/// Inertia of a homogeneous cuboid of mass m and edges (a, b, c) about its centre, own axes.
pub fn cuboid_inertia(m: f64, s: &[f64; 3]) -> Matrix3<f64> {
    let (a2, b2, c2) = (s[0] * s[0], s[1] * s[1], s[2] * s[2]);
    Matrix3::from_diagonal(&Vector3::new(b2 + c2, a2 + c2, a2 + b2)) * (m / 12.0)
}

/// Mass, centre of mass and inertia about it of rigid parts given as (mass kg, centre m,
/// inertia about the part's own centre in the common axes kg·m²): the parallel-axis theorem
/// I = Σ I_k + m_k·(|d_k|²·1 − d_k·d_kᵀ), d_k = c_k − c. The one implementation of this sum:
/// `rigid_body::RigidBody` uses it too. The centre is in the parts' frame.
pub fn combine_parts(parts: &[(f64, Vector3<f64>, Matrix3<f64>)]) -> MassProperties {
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    let com = parts
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.1 * p.0)
        / mass;
    let mut inertia = Matrix3::zeros();
    for (m, c, i) in parts {
        let d = c - com;
        inertia += i + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m;
    }
    MassProperties {
        mass_kg: mass,
        com_build_m: com,
        inertia_kg_m2: inertia,
    }
}

impl MagnetPlate {
    /// The DLPM reference plate.
    pub fn reference() -> Self {
        HalbachDesign::reference().build()
    }

    /// All rigid parts as (mass kg, centre m in B, inertia about own centre in plate axes).
    fn parts(&self) -> Vec<(f64, Vector3<f64>, Matrix3<f64>)> {
        let mut parts = Vec::with_capacity(self.magnets.len() + 4);
        for m in &self.magnets {
            let mass = m.volume_m3() * m.density_kg_m3;
            let r = m.rotation();
            let i = r * cuboid_inertia(mass, &m.size_m) * r.transpose();
            parts.push((mass, Vector3::from(m.center_m), i));
        }
        let bodies = [&self.carrier, &self.top_mirror]
            .into_iter()
            .chain(self.side_mirrors.iter());
        for b in bodies {
            let mass = b.size_m[0] * b.size_m[1] * b.size_m[2] * b.density_kg_m3;
            parts.push((
                mass,
                Vector3::from(b.center_m),
                cuboid_inertia(mass, &b.size_m),
            ));
        }
        parts
    }

    /// m, centre of mass and inertia tensor about it (parallel-axis theorem over all parts).
    pub fn mass_properties(&self) -> MassProperties {
        combine_parts(&self.parts())
    }

    /// Total mass (kg) and volume (m³) of the magnets alone: the smeared magnet layer of the
    /// plate model (`PlateSpec::from_magnet_plate`) takes its density and fill fraction from
    /// these.
    pub fn magnet_mass_and_volume(&self) -> (f64, f64) {
        self.magnets.iter().fold((0.0, 0.0), |(m, v), mag| {
            (m + mag.volume_m3() * mag.density_kg_m3, v + mag.volume_m3())
        })
    }

    /// The four corners of the top mirror's surface relative to the centre of mass, plate axes,
    /// m: the points of the mirror that a rigid-body pose error moves most (the plate's edge).
    pub fn top_mirror_corners_from_com_m(&self) -> [Vector3<f64>; 4] {
        let com = self.mass_properties().com_build_m;
        let b = &self.top_mirror;
        let top = b.center_m[2] + 0.5 * b.size_m[2];
        let (hx, hy) = (0.5 * b.size_m[0], 0.5 * b.size_m[1]);
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
            .map(|(x, y)| Vector3::new(b.center_m[0] + x, b.center_m[1] + y, top) - com)
    }

    /// Lowest z (m, stator frame) of any magnet at `pose`: the air gap to the coils' top
    /// surface (z = 0); ≤ 0 means contact (§3.6). The magnets are the plate's lowest parts.
    pub fn lowest_point_z_m(&self, pose: &super::Pose) -> f64 {
        let com = self.mass_properties().com_build_m;
        let (r, t) = (pose.rotation(), pose.translation());
        let mut z_min = f64::INFINITY;
        for m in &self.magnets {
            let (own, c) = (m.rotation(), Vector3::from(m.center_m) - com);
            for k in 0..8 {
                let s = |b: usize| if k & (1 << b) == 0 { -0.5 } else { 0.5 };
                let corner = c + own
                    * Vector3::new(s(0) * m.size_m[0], s(1) * m.size_m[1], s(2) * m.size_m[2]);
                z_min = z_min.min((r * corner + t).z);
            }
        }
        z_min
    }

    /// Magnet centres in the plate frame T (origin at the centre of mass, m).
    pub fn magnet_centers_plate_m(&self) -> Vec<Vector3<f64>> {
        let com = self.mass_properties().com_build_m;
        self.magnets
            .iter()
            .map(|m| Vector3::from(m.center_m) - com)
            .collect()
    }

    /// Checks sizes, densities, polarisations and that no two magnets overlap (touching faces
    /// are allowed: the reference Halbach magnets fill the gaps between main magnets exactly).
    pub fn validate(&self) -> Result<(), String> {
        let d = &self.design;
        check_positive("plate.design.pole_pitch_m", d.pole_pitch_m)?;
        check_positive("plate.design.magnet_height_m", d.magnet_height_m)?;
        check_positive("plate.design.remanence_t", d.remanence_t)?;
        if !(d.plate_extra_y_m.is_finite() && d.plate_extra_y_m >= 0.0) {
            return Err(format!(
                "plate.design.plate_extra_y_m: expected a finite value >= 0, got {}",
                d.plate_extra_y_m
            ));
        }
        if self.magnets.is_empty() {
            return Err("plate.magnets: expected at least one magnet, got 0".into());
        }
        for (k, m) in self.magnets.iter().enumerate() {
            for a in 0..3 {
                check_finite(&format!("plate.magnets[{k}].center_m[{a}]"), m.center_m[a])?;
                check_positive(&format!("plate.magnets[{k}].size_m[{a}]"), m.size_m[a])?;
                check_finite(
                    &format!("plate.magnets[{k}].polarization_t[{a}]"),
                    m.polarization_t[a],
                )?;
            }
            check_finite(
                &format!("plate.magnets[{k}].rotation_z_deg"),
                m.rotation_z_deg,
            )?;
            check_positive(
                &format!("plate.magnets[{k}].density_kg_m3"),
                m.density_kg_m3,
            )?;
            if !m.mu_r.is_finite() || m.mu_r < 1.0 {
                return Err(format!(
                    "plate.magnets[{k}].mu_r: expected a finite value >= 1, got {}",
                    m.mu_r
                ));
            }
        }
        let bodies = [&self.carrier, &self.top_mirror]
            .into_iter()
            .chain(self.side_mirrors.iter());
        for b in bodies {
            for a in 0..3 {
                check_finite(&format!("plate.{}.center_m[{a}]", b.name), b.center_m[a])?;
                check_positive(&format!("plate.{}.size_m[{a}]", b.name), b.size_m[a])?;
            }
            check_positive(&format!("plate.{}.density_kg_m3", b.name), b.density_kg_m3)?;
            check_positive(
                &format!("plate.{}.youngs_modulus_pa", b.name),
                b.youngs_modulus_pa,
            )?;
            if !(b.poisson_ratio.is_finite() && b.poisson_ratio > -1.0 && b.poisson_ratio < 0.5) {
                return Err(format!(
                    "plate.{}.poisson_ratio: expected a value in (-1, 0.5), got {}",
                    b.name, b.poisson_ratio
                ));
            }
        }
        for i in 0..self.magnets.len() {
            for j in i + 1..self.magnets.len() {
                if magnets_overlap(&self.magnets[i], &self.magnets[j]) {
                    return Err(format!(
                        "plate.magnets[{i}] and plate.magnets[{j}]: expected disjoint magnets, \
                         they overlap (centres {:?} and {:?} m)",
                        self.magnets[i].center_m, self.magnets[j].center_m
                    ));
                }
            }
        }
        Ok(())
    }
}

/// True if the two cuboids (rotated about z only) share interior volume; a tolerance of 1 µm
/// lets faces touch. Separating-axis test on the four in-plane edge normals, then z.
fn magnets_overlap(a: &Magnet, b: &Magnet) -> bool {
    const TOL: f64 = 1e-6;
    let dz = (a.center_m[2] - b.center_m[2]).abs();
    if dz >= 0.5 * (a.size_m[2] + b.size_m[2]) - TOL {
        return false;
    }
    let d = [b.center_m[0] - a.center_m[0], b.center_m[1] - a.center_m[1]];
    if (d[0] * d[0] + d[1] * d[1]).sqrt() >= a.bounding_radius_m() + b.bounding_radius_m() {
        return false;
    }
    let axes = |m: &Magnet| {
        let t = m.rotation_z_deg.to_radians();
        let (s, c) = t.sin_cos();
        [[c, s], [-s, c]]
    };
    let (aa, ba) = (axes(a), axes(b));
    let half = |m: &Magnet, ax: &[[f64; 2]; 2], n: &[f64; 2]| {
        0.5 * m.size_m[0] * (ax[0][0] * n[0] + ax[0][1] * n[1]).abs()
            + 0.5 * m.size_m[1] * (ax[1][0] * n[0] + ax[1][1] * n[1]).abs()
    };
    for n in aa.iter().chain(ba.iter()) {
        let dist = (d[0] * n[0] + d[1] * n[1]).abs();
        if dist >= half(a, &aa, n) + half(b, &ba, n) - TOL {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_array_has_85_main_and_196_halbach_magnets() {
        let p = MagnetPlate::reference();
        let main = p
            .magnets
            .iter()
            .filter(|m| m.kind == MagnetKind::Main)
            .count();
        assert_eq!(main, 85);
        assert_eq!(p.magnets.len() - main, 196);
    }

    #[test]
    fn reference_array_centres_cover_the_325_mm_plate_and_magnets_do_not_overlap() {
        let p = MagnetPlate::reference();
        p.validate().unwrap();
        let max_centre = p
            .magnets
            .iter()
            .map(|m| m.center_m[0].abs().max(m.center_m[1].abs()))
            .fold(0.0, f64::max);
        assert!((max_centre - 0.1625).abs() < 1e-12, "{max_centre}");
        let mut max_extent: f64 = 0.0;
        for m in &p.magnets {
            let r = m.rotation();
            for sx in [-0.5, 0.5] {
                for sy in [-0.5, 0.5] {
                    let c = r * Vector3::new(sx * m.size_m[0], sy * m.size_m[1], 0.0);
                    max_extent = max_extent
                        .max((m.center_m[0] + c.x).abs())
                        .max((m.center_m[1] + c.y).abs());
                }
            }
        }
        // the 45°-rotated edge Halbach magnets overhang the carrier by (0.15 + 0.35)·τ_n/√2
        assert!(
            (max_extent - 0.175).abs() < 1e-9,
            "array half-extent {max_extent} m"
        );
    }

    #[test]
    fn halbach_magnets_point_from_plus_z_towards_minus_z_neighbour() {
        let p = MagnetPlate::reference();
        let mains: Vec<&Magnet> = p
            .magnets
            .iter()
            .filter(|m| m.kind == MagnetKind::Main)
            .collect();
        for h in p.magnets.iter().filter(|m| m.kind != MagnetKind::Main) {
            let j = Vector3::from(h.polarization_t);
            let c = Vector3::from(h.center_m);
            // the neighbour the polarisation points to must be a −z main magnet (if present)
            let target = c + j.normalize() * 0.5 * p.design.lattice_constant_m();
            let source = c - j.normalize() * 0.5 * p.design.lattice_constant_m();
            for m in &mains {
                let mc = Vector3::from(m.center_m);
                if (mc - target).norm() < 1e-9 {
                    assert!(m.polarization_t[2] < 0.0);
                }
                if (mc - source).norm() < 1e-9 {
                    assert!(m.polarization_t[2] > 0.0);
                }
            }
        }
        let centre = mains
            .iter()
            .find(|m| m.center_m[0].abs() < 1e-12 && m.center_m[1].abs() < 1e-12);
        assert!(centre.is_some_and(|m| m.polarization_t[2] > 0.0));
    }

    #[test]
    fn plate_mass_is_about_9_1_kg_and_inertia_is_positive_definite() {
        let mp = MagnetPlate::reference().mass_properties();
        assert!(mp.mass_kg > 8.5 && mp.mass_kg < 9.5, "mass {}", mp.mass_kg);
        // side mirrors on +x and +y pull the centre of mass that way, by a few mm
        assert!(mp.com_build_m.x > 0.0 && mp.com_build_m.x < 0.005);
        assert!(mp.com_build_m.y > 0.0 && mp.com_build_m.y < 0.005);
        let i = mp.inertia_kg_m2;
        assert!((i - i.transpose()).norm() < 1e-15);
        let eig = i.symmetric_eigen().eigenvalues;
        assert!(eig.min() > 0.0);
        // thin a × b plate: I_z ≈ I_x + I_y ≈ m·(a² + b²)/12
        let iz_thin = mp.mass_kg * (0.325f64.powi(2) + 0.350f64.powi(2)) / 12.0;
        assert!(
            (i[(2, 2)] - iz_thin).abs() / iz_thin < 0.1,
            "I_z {} vs {}",
            i[(2, 2)],
            iz_thin
        );
    }

    #[test]
    fn mass_of_a_single_cuboid_matches_hand_calculation() {
        let mut p = MagnetPlate::reference();
        p.magnets.truncate(1);
        p.side_mirrors.clear();
        let m = p.magnets[0].clone();
        let expect = m.volume_m3() * m.density_kg_m3
            + 0.325 * 0.350 * 0.008 * 2700.0
            + 0.325 * 0.350 * 0.003 * 2530.0;
        assert!((p.mass_properties().mass_kg - expect).abs() < 1e-12);
    }

    #[test]
    fn overlapping_magnets_are_rejected_naming_both() {
        let mut p = MagnetPlate::reference();
        p.magnets[1].center_m = p.magnets[0].center_m;
        p.magnets[1].center_m[0] += 0.001;
        let e = p.validate().unwrap_err();
        assert!(
            e.contains("plate.magnets[0]") && e.contains("overlap"),
            "{e}"
        );
    }

    #[test]
    fn non_positive_size_and_nan_are_rejected_naming_the_field() {
        let mut p = MagnetPlate::reference();
        p.magnets[3].size_m[1] = -0.01;
        let e = p.validate().unwrap_err();
        assert!(
            e.contains("plate.magnets[3].size_m[1]") && e.contains("-0.01"),
            "{e}"
        );
        let mut p = MagnetPlate::reference();
        p.magnets[5].polarization_t[0] = f64::NAN;
        let e = p.validate().unwrap_err();
        assert!(e.contains("plate.magnets[5].polarization_t[0]"), "{e}");
    }

    #[test]
    fn lowest_point_is_the_nominal_gap_and_drops_with_tilt_by_the_lever_arm() {
        let g = crate::geometry::Geometry::reference();
        let p = g.nominal_pose(0.05, -0.02);
        assert!((g.plate.lowest_point_z_m(&p) - 0.001).abs() < 1e-12);
        let mut tilted = p;
        tilted.rx_rad = 1e-3;
        // the farthest magnet corner in y is at 175 mm (overhanging Halbach corner) from the
        // lattice centre, minus the 2.81 mm centre-of-mass offset on the −y side
        let drop = 0.001 - g.plate.lowest_point_z_m(&tilted);
        assert!(drop > 1e-3 * 0.17 && drop < 1e-3 * 0.18, "{drop}");
    }
}
