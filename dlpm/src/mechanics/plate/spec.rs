//! The plate's specification [`PlateSpec`]: planform, layered section, side mirrors, corner
//! mass, Ritz basis and damping, with its checks and its derivation from the magnet-plate geometry.

use super::*;
use crate::geometry::{Body, Geometry, MagnetPlate};
use crate::mechanics::rigid_body::RigidBody;
use serde::{Deserialize, Serialize};

/// Face of the plate a side mirror is bonded to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MirrorFace {
    #[serde(rename = "+x")]
    PlusX,
    #[serde(rename = "-x")]
    MinusX,
    #[serde(rename = "+y")]
    PlusY,
    #[serde(rename = "-y")]
    MinusY,
}

/// One layer of the plate's section (bottom to top in `PlateSpec::layers`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    pub name: String,
    pub thickness_m: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
    /// Fraction of the planform filled with material (mass): < 1 for the magnet array.
    pub mass_fraction: f64,
    /// Fraction of the layer's plane-stress stiffness that carries load: the magnet layer is made
    /// of separate blocks bonded by thin glue joints, so it is far less stiff than solid NdFeB.
    pub stiffness_fraction: f64,
}

/// A side mirror: a glass bar bonded along one face of the plate, over the plate's height.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideMirror {
    pub face: MirrorFace,
    /// Along the face, centred on it, m.
    pub length_m: f64,
    /// Along z, m.
    pub height_m: f64,
    /// Normal to the face, m.
    pub thickness_m: f64,
    /// Bottom of the bar in frame G (0 = bottom face of the magnets), m.
    pub z_bottom_m: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
}

impl SideMirror {
    /// Range of the bar's normal coordinate (x for ±x faces, y for ±y faces) in frame G, m.
    pub fn offset_range_m(&self, length_x_m: f64, width_y_m: f64) -> (f64, f64) {
        match self.face {
            MirrorFace::PlusX => (0.5 * length_x_m, 0.5 * length_x_m + self.thickness_m),
            MirrorFace::MinusX => (-0.5 * length_x_m - self.thickness_m, -0.5 * length_x_m),
            MirrorFace::PlusY => (0.5 * width_y_m, 0.5 * width_y_m + self.thickness_m),
            MirrorFace::MinusY => (-0.5 * width_y_m - self.thickness_m, -0.5 * width_y_m),
        }
    }
}

/// Everything the plate's mechanics depend on. Defaults are the reference design numbers
/// (docs/design.md §3.4). Serde: any subset of keys may be given; unknown keys are
/// rejected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlateSpec {
    /// Planform along x, m.
    pub length_x_m: f64,
    /// Planform along y, m.
    pub width_y_m: f64,
    /// Section layers, bottom (magnets) to top (mirror).
    pub layers: Vec<Layer>,
    pub side_mirrors: Vec<SideMirror>,
    /// Unmodelled point mass (§3.7: glue, mirror mount), kg; 0 = none.
    pub corner_mass_kg: f64,
    /// Its position in frame G, m.
    pub corner_mass_position_g_m: [f64; 3],
    /// Factor on every Young's modulus (§3.7 "modulus 3 % off" = 0.97 or 1.03); not seen by
    /// the updating, which is computed with 1.
    pub modulus_factor: f64,
    /// Factor on the in-plane shear stiffness Q₆₆ of the bottom layer (the magnet array of the
    /// reference stack), dimensionless, in (0, 1]; 1 = the model's. The array is separate blocks
    /// bonded by glue joints, which carry shear (the twisting curvature's membrane strain) worse
    /// than the smeared isotropic layer assumes: the twist mode (mode 1) softens most and its
    /// shape changes (§3.7 "plate shear"). Like `modulus_factor`, not seen by the updating.
    pub magnet_shear_factor: f64,
    /// Relative change of the magnet layer's stiffness (every entry of its Q) per half-length
    /// of the planform in x and in y, [g_x, g_y]: the layer's stiffness at planform coordinates
    /// (ξ, η) ∈ [−1, 1]² is (1 + g_x ξ + g_y η) times the uniform one. A distribution of the
    /// glue joints' stiffness (cure, joint thickness); [0, 0] = uniform. |g_x| + |g_y| < 1.
    #[serde(default)]
    pub magnet_bond_gradient: [f64; 2],
    pub updating: Updating,
    /// Modal damping ratio ζ_k of every flexible mode (paper's Z in (3)).
    pub damping_ratio: f64,
    /// Per-mode ζ_k overriding `damping_ratio` for the first entries (may be shorter than n_f).
    pub damping_ratio_per_mode: Vec<f64>,
    /// n_f, the number of flexible modes kept.
    pub n_flexible: usize,
    /// Highest Legendre degree p per direction of the Ritz basis (3·(p+1)² unknowns).
    pub basis_degree: usize,
    /// Mass properties (frame G, without the corner mass) of the discrete plate this spec was
    /// derived from (`geometry::MagnetPlate::mass_properties`: rotated magnet blocks, carrier,
    /// mirrors), set by [`PlateSpec::from_magnet_plate`]. When present it is the plant's rigid
    /// body (plus the corner mass) instead of the smeared layers'; the layers still give the
    /// Ritz mass matrix of the flexible modes. `null` in a file = use the layers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub discrete_rigid_body: Option<RigidBody>,
}

/// Fill fraction of the reference magnet array (85 main magnets 0.7τ_n × 0.7τ_n and 196 Halbach
/// magnets 0.3τ_n × 0.7τ_n, τ_n = √2·25 mm) over the 325 mm × 350 mm planform (0.91), from the
/// reference geometry (`PlateSpec::from_magnet_plate`).
pub fn reference_magnet_fill_fraction() -> f64 {
    PlateSpec::default().layers[0].mass_fraction
}

/// Young's modulus of sintered NdFeB, Pa (the geometry has no elastic data for the magnets).
pub const MAGNET_YOUNGS_MODULUS_PA: f64 = 160e9;

/// ζ of every flexible mode unless stated otherwise (paper's Z in (3)): the one default of the
/// plate spec, the plant (`PlantConfig`, the plant FMU's `zeta`) and what `dlpm modes` prints.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.01;
/// Poisson's ratio of sintered NdFeB.
pub const MAGNET_POISSON_RATIO: f64 = 0.24;
/// Fraction of solid NdFeB's stiffness the bonded magnet layer carries: blocks bonded at their
/// sides by glue joints, an assumed quarter; the remaining uncertainty is what the updating's
/// global stiffness factor absorbs (reported by `dlpm modes`).
pub const MAGNET_LAYER_STIFFNESS_FRACTION: f64 = 0.25;

/// Origin of the plate model's frame G in the geometry's build frame B, m: the centre of the
/// carrier's planform in x, y and the magnets' bottom face in z (the lowest magnet bottom).
pub fn plate_frame_origin_b_m(plate: &MagnetPlate) -> Result<[f64; 3], String> {
    let z0 = plate
        .magnets
        .iter()
        .map(|m| m.center_m[2] - 0.5 * m.size_m[2])
        .fold(f64::INFINITY, f64::min);
    if !z0.is_finite() {
        return Err("plate.magnets: expected at least one magnet, got 0".into());
    }
    Ok([plate.carrier.center_m[0], plate.carrier.center_m[1], z0])
}

/// Length tolerance of the layered-section checks of `from_magnet_plate`, m.
const LAYER_TOL_M: f64 = 1e-9;

fn near(key: &str, got: f64, expected: f64, what: &str) -> Result<(), String> {
    if (got - expected).abs() <= LAYER_TOL_M {
        Ok(())
    } else {
        Err(format!(
            "{key}: expected {expected} m ({what}) for the layered plate model, got {got} m"
        ))
    }
}

impl PlateSpec {
    /// The plate model of a magnet-plate geometry: planform = carrier, layers = magnets
    /// (thickness = block height, density and fill fraction = total magnet mass / volume and
    /// volume / (planform × height)), carrier and top mirror (thickness, E, ν, ρ), side mirrors
    /// from the geometry's bars, and the discrete body's mass properties as the rigid body.
    /// Kept from this module (the geometry lacks them): the magnets' E, ν and stiffness fraction,
    /// updating, damping, n_f, basis degree, corner mass. Errors if the geometry is not a layered
    /// stack (magnets of one height on one plane under the carrier, top mirror on the carrier
    /// with its planform, side mirrors bonded to and centred on a face), naming the field.
    pub fn from_magnet_plate(plate: &MagnetPlate) -> Result<Self, String> {
        plate.validate()?;
        let o = plate_frame_origin_b_m(plate)?;
        let (c, t) = (&plate.carrier, &plate.top_mirror);
        let h = plate.magnets[0].size_m[2];
        for (k, m) in plate.magnets.iter().enumerate() {
            near(
                &format!("plate.magnets[{k}].size_m[2]"),
                m.size_m[2],
                h,
                "the height of magnet 0",
            )?;
            near(
                &format!("plate.magnets[{k}].center_m[2]"),
                m.center_m[2],
                o[2] + 0.5 * h,
                "all magnets on one plane",
            )?;
        }
        near(
            "plate.carrier.center_m[2]",
            c.center_m[2] - 0.5 * c.size_m[2],
            o[2] + h,
            "carrier bottom on the magnets' top",
        )?;
        near(
            "plate.top_mirror.center_m[2]",
            t.center_m[2] - 0.5 * t.size_m[2],
            c.center_m[2] + 0.5 * c.size_m[2],
            "top mirror bottom on the carrier's top",
        )?;
        for a in 0..2 {
            near(
                &format!("plate.top_mirror.center_m[{a}]"),
                t.center_m[a],
                c.center_m[a],
                "centred on the carrier",
            )?;
            near(
                &format!("plate.top_mirror.size_m[{a}]"),
                t.size_m[a],
                c.size_m[a],
                "the carrier's planform",
            )?;
        }
        let (a, b) = (c.size_m[0], c.size_m[1]);
        let (magnet_mass, magnet_volume) = plate.magnet_mass_and_volume();
        let fill = magnet_volume / (a * b * h);
        if fill > 1.0 + 1e-12 {
            return Err(format!(
                "plate.magnets: expected a total volume <= planform × height ({} m³), got {} m³",
                a * b * h,
                magnet_volume
            ));
        }
        let layer = |name: &str, body: &Body| Layer {
            name: name.into(),
            thickness_m: body.size_m[2],
            youngs_modulus_pa: body.youngs_modulus_pa,
            poisson_ratio: body.poisson_ratio,
            density_kg_m3: body.density_kg_m3,
            mass_fraction: 1.0,
            stiffness_fraction: 1.0,
        };
        let layers = vec![
            Layer {
                name: "magnets".into(),
                thickness_m: h,
                youngs_modulus_pa: MAGNET_YOUNGS_MODULUS_PA,
                poisson_ratio: MAGNET_POISSON_RATIO,
                density_kg_m3: magnet_mass / magnet_volume,
                mass_fraction: fill.min(1.0),
                stiffness_fraction: MAGNET_LAYER_STIFFNESS_FRACTION,
            },
            layer("aluminium carrier", c),
            layer("top mirror", t),
        ];
        let mut side_mirrors = Vec::new();
        for (i, m) in plate.side_mirrors.iter().enumerate() {
            let key = format!("plate.side_mirrors[{i}] ({})", m.name);
            let (x, y) = (m.center_m[0] - c.center_m[0], m.center_m[1] - c.center_m[1]);
            let (sx, sy) = (m.size_m[0], m.size_m[1]);
            let tol = LAYER_TOL_M;
            let (face, length, thickness, along) = if (x.abs() - 0.5 * sx - 0.5 * a).abs() <= tol {
                let f = if x > 0.0 {
                    MirrorFace::PlusX
                } else {
                    MirrorFace::MinusX
                };
                (f, sy, sx, y)
            } else if (y.abs() - 0.5 * sy - 0.5 * b).abs() <= tol {
                let f = if y > 0.0 {
                    MirrorFace::PlusY
                } else {
                    MirrorFace::MinusY
                };
                (f, sx, sy, x)
            } else {
                return Err(format!(
                    "{key}.center_m: expected a bar bonded to a face of the carrier (inner face \
                     at x or y = ±{} m from its centre), got centre offset ({x}, {y}) m",
                    0.5 * a
                ));
            };
            near(
                &format!("{key}.center_m"),
                along,
                0.0,
                "centred on its face",
            )?;
            side_mirrors.push(SideMirror {
                face,
                length_m: length,
                height_m: m.size_m[2],
                thickness_m: thickness,
                z_bottom_m: m.center_m[2] - 0.5 * m.size_m[2] - o[2],
                youngs_modulus_pa: m.youngs_modulus_pa,
                poisson_ratio: m.poisson_ratio,
                density_kg_m3: m.density_kg_m3,
            });
        }
        let stack_top = h + c.size_m[2] + t.size_m[2];
        let spec = PlateSpec {
            length_x_m: a,
            width_y_m: b,
            layers,
            side_mirrors,
            corner_mass_kg: 0.0,
            // Near the (−x, −y) corner on the top face, deliberately off the x = y diagonal (the
            // reference plate's symmetry line) so that it can rotate near-degenerate pairs.
            corner_mass_position_g_m: [-0.150, -0.130, stack_top],
            modulus_factor: 1.0,
            magnet_shear_factor: 1.0,
            magnet_bond_gradient: [0.0, 0.0],
            updating: Updating::default(),
            damping_ratio: DEFAULT_DAMPING_RATIO,
            damping_ratio_per_mode: Vec::new(),
            n_flexible: 9,
            basis_degree: 12,
            discrete_rigid_body: Some(RigidBody::from_geometry(plate)?),
        };
        spec.validate()?;
        Ok(spec)
    }

    /// [`PlateSpec::from_magnet_plate`] of the geometry's plate.
    pub fn from_geometry(geometry: &Geometry) -> Result<Self, String> {
        Self::from_magnet_plate(&geometry.plate)
    }
}

impl Default for PlateSpec {
    /// The reference plate: `from_geometry(&Geometry::reference())`.
    fn default() -> Self {
        // The reference geometry is a constant of this crate and a layered stack (test
        // `default_spec_is_the_reference_geometrys`), so this cannot fail on user input.
        PlateSpec::from_magnet_plate(&MagnetPlate::reference())
            .expect("the reference magnet plate is a layered stack")
    }
}

fn check(key: &str, ok: bool, expected: &str, got: f64) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(format!(
            "plate spec key {key}: expected {expected}, got {got}"
        ))
    }
}

impl PlateSpec {
    /// A plain homogeneous free rectangular plate (no mirrors, no updating): the validation case
    /// of Leissa/Gorman and `dlpm modes --plate`.
    pub fn homogeneous(
        length_x_m: f64,
        width_y_m: f64,
        thickness_m: f64,
        e_pa: f64,
        nu: f64,
        rho: f64,
    ) -> Self {
        PlateSpec {
            length_x_m,
            width_y_m,
            layers: vec![Layer {
                name: "plate".into(),
                thickness_m,
                youngs_modulus_pa: e_pa,
                poisson_ratio: nu,
                density_kg_m3: rho,
                mass_fraction: 1.0,
                stiffness_fraction: 1.0,
            }],
            side_mirrors: Vec::new(),
            corner_mass_kg: 0.0,
            corner_mass_position_g_m: [0.0; 3],
            modulus_factor: 1.0,
            magnet_shear_factor: 1.0,
            magnet_bond_gradient: [0.0, 0.0],
            updating: Updating {
                enabled: false,
                ..Updating::default()
            },
            discrete_rigid_body: None,
            ..PlateSpec::default()
        }
    }

    /// Total height of the layer stack, m.
    pub fn stack_height_m(&self) -> f64 {
        self.layers.iter().map(|l| l.thickness_m).sum()
    }

    /// Checks every field; the message names the key, the expectation and the value.
    pub fn validate(&self) -> Result<(), String> {
        check(
            "length_x_m",
            self.length_x_m > 0.0 && self.length_x_m.is_finite(),
            "> 0",
            self.length_x_m,
        )?;
        check(
            "width_y_m",
            self.width_y_m > 0.0 && self.width_y_m.is_finite(),
            "> 0",
            self.width_y_m,
        )?;
        if self.layers.is_empty() {
            return Err("plate spec key layers: expected at least one layer, got none".into());
        }
        for (i, l) in self.layers.iter().enumerate() {
            let k = |f: &str| format!("layers[{i}].{f}");
            check(&k("thickness_m"), l.thickness_m > 0.0, "> 0", l.thickness_m)?;
            check(
                &k("youngs_modulus_pa"),
                l.youngs_modulus_pa > 0.0,
                "> 0",
                l.youngs_modulus_pa,
            )?;
            check(
                &k("poisson_ratio"),
                l.poisson_ratio > -1.0 && l.poisson_ratio < 0.5,
                "in (-1, 0.5)",
                l.poisson_ratio,
            )?;
            check(
                &k("density_kg_m3"),
                l.density_kg_m3 > 0.0,
                "> 0",
                l.density_kg_m3,
            )?;
            check(
                &k("mass_fraction"),
                (0.0..=1.0).contains(&l.mass_fraction),
                "in [0, 1]",
                l.mass_fraction,
            )?;
            check(
                &k("stiffness_fraction"),
                (0.0..=1.0).contains(&l.stiffness_fraction),
                "in [0, 1]",
                l.stiffness_fraction,
            )?;
        }
        for (i, m) in self.side_mirrors.iter().enumerate() {
            let k = |f: &str| format!("side_mirrors[{i}].{f}");
            let span = match m.face {
                MirrorFace::PlusX | MirrorFace::MinusX => self.width_y_m,
                MirrorFace::PlusY | MirrorFace::MinusY => self.length_x_m,
            };
            check(
                &k("length_m"),
                m.length_m > 0.0 && m.length_m <= span * (1.0 + 1e-12),
                "in (0, length of its face]",
                m.length_m,
            )?;
            check(&k("height_m"), m.height_m > 0.0, "> 0", m.height_m)?;
            check(&k("thickness_m"), m.thickness_m > 0.0, "> 0", m.thickness_m)?;
            check(
                &k("z_bottom_m"),
                m.z_bottom_m.is_finite(),
                "finite",
                m.z_bottom_m,
            )?;
            check(
                &k("youngs_modulus_pa"),
                m.youngs_modulus_pa > 0.0,
                "> 0",
                m.youngs_modulus_pa,
            )?;
            check(
                &k("poisson_ratio"),
                m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5,
                "in (-1, 0.5)",
                m.poisson_ratio,
            )?;
            check(
                &k("density_kg_m3"),
                m.density_kg_m3 > 0.0,
                "> 0",
                m.density_kg_m3,
            )?;
        }
        check(
            "corner_mass_kg",
            self.corner_mass_kg >= 0.0 && self.corner_mass_kg.is_finite(),
            ">= 0",
            self.corner_mass_kg,
        )?;
        check(
            "modulus_factor",
            self.modulus_factor > 0.0 && self.modulus_factor.is_finite(),
            "> 0",
            self.modulus_factor,
        )?;
        check(
            "magnet_shear_factor",
            self.magnet_shear_factor > 0.0 && self.magnet_shear_factor <= 1.0,
            "in (0, 1]",
            self.magnet_shear_factor,
        )?;
        let [gx, gy] = self.magnet_bond_gradient;
        check(
            "magnet_bond_gradient (|g_x| + |g_y|)",
            gx.is_finite() && gy.is_finite() && gx.abs() + gy.abs() < 1.0,
            "< 1",
            gx.abs() + gy.abs(),
        )?;
        check(
            "damping_ratio",
            self.damping_ratio >= 0.0 && self.damping_ratio.is_finite(),
            ">= 0",
            self.damping_ratio,
        )?;
        for (i, z) in self.damping_ratio_per_mode.iter().enumerate() {
            check(
                &format!("damping_ratio_per_mode[{i}]"),
                *z >= 0.0 && z.is_finite(),
                ">= 0",
                *z,
            )?;
        }
        check(
            "n_flexible",
            self.n_flexible >= 1,
            ">= 1",
            self.n_flexible as f64,
        )?;
        check(
            "updating.pair_tolerance",
            self.updating.pair_tolerance >= 0.0,
            ">= 0",
            self.updating.pair_tolerance,
        )?;
        check(
            "basis_degree",
            (3..=30).contains(&self.basis_degree),
            "in [3, 30]",
            self.basis_degree as f64,
        )?;
        let n_dof = 3 * (self.basis_degree + 1).pow(2);
        check(
            "n_flexible",
            self.n_flexible + 6 <= n_dof,
            &format!("<= {} for basis_degree {}", n_dof - 6, self.basis_degree),
            self.n_flexible as f64,
        )?;
        if self.updating.enabled {
            let t = &self.updating.target_frequencies_hz;
            if t.is_empty() || t.len() > self.n_flexible {
                return Err(format!(
                    "plate spec key updating.target_frequencies_hz: expected 1..={} values, got {}",
                    self.n_flexible,
                    t.len()
                ));
            }
            for (i, f) in t.iter().enumerate() {
                let prev = if i == 0 { 0.0 } else { t[i - 1] };
                check(
                    &format!("updating.target_frequencies_hz[{i}]"),
                    f.is_finite() && *f > prev,
                    "ascending and > 0",
                    *f,
                )?;
            }
        }
        Ok(())
    }

    /// The controller's view: the same plate without §3.7's errors (no corner mass, nominal
    /// moduli). The updating is always computed on this one.
    pub fn nominal(&self) -> PlateSpec {
        PlateSpec {
            corner_mass_kg: 0.0,
            modulus_factor: 1.0,
            magnet_shear_factor: 1.0,
            magnet_bond_gradient: [0.0, 0.0],
            ..self.clone()
        }
    }
}
