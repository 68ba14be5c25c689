//! Free–free flexible magnet plate: the modal model of paper eq. (3), Table I and Fig. 4, and the
//! mode-shape matrices Φ_f^I (forces at the magnet centres, eq. (9)) and Φ_f^O (displacements
//! at the interferometer hit points, eq. (3)). DESIGN.md §3.4.
//!
//! Model: classical laminated (Kirchhoff) plate theory with membrane–bending coupling, because
//! the section (magnets below, aluminium carrier, glass mirror on top) is not symmetric about
//! its mid-plane. Fields u0, v0 (in-plane, at the reference plane z = 0 of frame T, i.e. the
//! height of the centre of mass) and w (out of plane); a material point at depth z moves by
//! (u0 − z·∂w/∂x, v0 − z·∂w/∂y, w). Rayleigh–Ritz with products of orthonormal Legendre
//! polynomials P̃_m(ξ)·P̃_n(η), m, n ≤ p, for each field; no constraints (free edges), so the
//! six rigid motions are exactly in the basis. Energies are integrated by Gauss–Legendre
//! quadrature, exact for these polynomial integrands.
//!
//! What breaks the square's symmetry (DESIGN.md §3.4 "Beware of symmetry"): the two side
//! mirrors on the +x and +y faces are Euler–Bernoulli bars rigidly bonded along the edges
//! (axial/bending stiffness about their own offset section, St-Venant torsion, full
//! translational mass of their cross-section), and the optional corner point mass of §3.7.
//!
//! Eigenproblem: K φ = ω² M φ (generalised, symmetric) solved with faer: Cholesky M = L·Lᵀ,
//! the six analytic rigid modes deflated exactly by a QR of Lᵀ·R, then the symmetric eigen
//! decomposition of the reduced L⁻¹KL⁻ᵀ. Flexible modes are mass-normalised (Φᵀ M Φ = I).
//!
//! Model updating to Table I (`Updating`): (1) one global stiffness factor (an effective
//! modulus of the bonded stack; mode shapes unchanged) fitted in the least-squares sense to the
//! logarithms of the four measured frequencies, (2) the remaining per-mode residual of modes
//! 1–4 removed by replacing ω_k with the measured value, modes 5..n_f scaled by mode 4's factor
//! so the spacing above the controlled band is the model's. Computed on the nominal plate (no
//! corner mass, modulus factor 1) and applied unchanged to a perturbed plate, so §3.7's errors
//! survive the update.
//!
//! Units: SI (m, Pa, kg/m³, rad/s). Frames: G (spec, planform centre, z = 0 at the magnets'
//! bottom face) and T (origin at the centre of mass, parallel to G); all public evaluation
//! points are in T.

use crate::geometry::{Body, Geometry, MagnetPlate};
use crate::rigid_body::RigidBody;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::prelude::Solve;
use faer::{Mat, Par, Side};
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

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

/// Model updating to measured frequencies (Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Updating {
    pub enabled: bool,
    /// Measured flexible frequencies, ascending, Hz (Table I: 226.5, 546.5, 698.5, 1050).
    pub target_frequencies_hz: Vec<f64>,
    /// Neighbouring model modes closer than this relative gap are a near-degenerate pair and
    /// get one common correction factor, so the update never splits (or merges) a pair.
    pub pair_tolerance: f64,
}

impl Default for Updating {
    fn default() -> Self {
        Updating {
            enabled: true,
            target_frequencies_hz: vec![226.5, 546.5, 698.5, 1050.0],
            pair_tolerance: 0.01,
        }
    }
}

/// Everything the plate's mechanics depend on. Defaults are the reference design numbers
/// (`briefs/reference-numbers.md`). Serde: any subset of keys may be given; unknown keys are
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
/// magnets 0.3τ_n × 0.7τ_n, τ_n = √2·25 mm) over the 325 mm × 325 mm planform, from the
/// reference geometry (`PlateSpec::from_magnet_plate`).
pub fn reference_magnet_fill_fraction() -> f64 {
    PlateSpec::default().layers[0].mass_fraction
}

/// Young's modulus of sintered NdFeB, Pa (the geometry has no elastic data for the magnets).
pub const MAGNET_YOUNGS_MODULUS_PA: f64 = 160e9;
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
            updating: Updating::default(),
            damping_ratio: 0.015,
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
            ..self.clone()
        }
    }
}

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
const MAX_BASIS: usize = 31;
/// Largest number of flexible modes.
pub const MAX_MODES: usize = 64;

/// Orthonormal Legendre values and first derivatives (times `scale`, i.e. d/dx = scale·d/dξ)
/// into stack buffers, no allocation.
fn legendre_into(p: usize, x: f64, scale: f64, out: &mut [[f64; MAX_BASIS]; 2]) {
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
const U: usize = 0;
const V: usize = 1;
const W: usize = 2;

/// The planform and reference plane of the Ritz basis, in frame T.
#[derive(Clone, Copy, Debug)]
struct Grid {
    p: usize,
    nb: usize,
    half_a: f64,
    half_b: f64,
    /// Planform centre in T, m.
    xc: f64,
    yc: f64,
}

impl Grid {
    fn n_dof(&self) -> usize {
        3 * self.nb * self.nb
    }
    fn xi(&self, x: f64) -> f64 {
        (x - self.xc) / self.half_a
    }
    fn eta(&self, y: f64) -> f64 {
        (y - self.yc) / self.half_b
    }
}

/// Basis values at one planform point: per direction (value, d/dx, d²/dx²) in physical units.
struct BasisAt {
    x: [Vec<f64>; 3],
    y: [Vec<f64>; 3],
}

impl BasisAt {
    fn new(g: &Grid, x: f64, y: f64) -> Self {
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
    fn new(n: usize) -> Self {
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
struct Discrete {
    k: Mat<f64>,
    m: Mat<f64>,
    rigid: Mat<f64>,
    grid: Grid,
}

fn assemble(spec: &PlateSpec, rb: &RigidBody) -> Discrete {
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
    let (mut i0, mut i1, mut i2) = (0.0, 0.0, 0.0);
    let mut z0 = -com[2];
    for l in &spec.layers {
        let z1 = z0 + l.thickness_m;
        let q = q_matrix(
            l.youngs_modulus_pa * l.stiffness_fraction * ef,
            l.poisson_ratio,
        );
        let (h1, h2, h3) = (
            z1 - z0,
            (z1 * z1 - z0 * z0) / 2.0,
            (z1.powi(3) - z0.powi(3)) / 3.0,
        );
        for r in 0..3 {
            for c in 0..3 {
                abd[r][c] += q[r][c] * h1;
                abd[r][c + 3] += q[r][c] * h2;
                abd[r + 3][c] += q[r][c] * h2;
                abd[r + 3][c + 3] += q[r][c] * h3;
            }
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
            kf.add(&e, &abd, wq);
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
fn point_rows(g: &Grid, p: [f64; 3]) -> ([Vec<f64>; 3], bool) {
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
struct Eigen {
    /// ω² of the flexible modes, ascending (rad²/s²).
    omega_sq: Vec<f64>,
    /// Mass-normalised flexible mode coefficients (n × n_keep).
    phi: Mat<f64>,
}

fn solve_eigen(d: &Discrete, n_keep: usize) -> Result<Eigen, String> {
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

/// What the updating did (reported by `dlpm modes`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct UpdateReport {
    /// Global stiffness factor s (frequencies × √s) fitted to the targets.
    pub stiffness_factor: f64,
    /// Nominal model frequencies before updating, Hz.
    pub nominal_model_hz: Vec<f64>,
    /// Per-mode factor applied after the global one (modes beyond the targets: the last one's).
    pub per_mode_factor: Vec<f64>,
}

/// The flexible plate's modal model.
#[derive(Clone, Debug)]
pub struct PlateModel {
    pub spec: PlateSpec,
    /// Rigid-body properties: `RigidBody::from_spec`, i.e. the discrete magnet plate's
    /// (`geometry::MagnetPlate::mass_properties`) when the spec came from the geometry (the
    /// default), plus the corner mass. Its centre of mass is the origin of frame T.
    pub rigid: RigidBody,
    grid: Grid,
    /// Mode coefficients with the mode index innermost: [field][m][n][k], so one pass over the
    /// basis evaluates every mode at a point (vectorised, no allocation).
    coeffs: Vec<f64>,
    /// ω_k of the discrete model of this spec (with its modulus factor and corner mass),
    /// before updating, rad/s.
    pub model_omega_rad_s: Vec<f64>,
    /// ω_k used in (3), after updating, rad/s, ascending.
    pub omega_rad_s: Vec<f64>,
    /// ζ_k, (3).
    pub zeta: Vec<f64>,
    pub update: Option<UpdateReport>,
    /// The contact candidates of [`Self::lowest_point_z_m`] (frame T) with every mode's z
    /// deflection there, n_f values each: fixed body points, so evaluated once here instead
    /// of in every plant step (the same numbers: same function, same point).
    contact: Vec<([f64; 3], [f64; MAX_MODES])>,
}

impl PlateModel {
    /// Builds the model (assembly, eigenproblem, updating). About 0.1–1 s for p = 12.
    pub fn new(spec: &PlateSpec) -> Result<Self, String> {
        spec.validate()?;
        let rigid = RigidBody::from_spec(spec)?;
        let disc = assemble(spec, &rigid);
        let nf = spec.n_flexible;
        let mut eig = solve_eigen(&disc, nf)?;
        let model_omega: Vec<f64> = eig.omega_sq.iter().map(|w2| w2.sqrt()).collect();

        // The controller's (nominal) plate: the updating is computed on it, and a perturbed
        // plate's modes take the sign of the nominal mode of the same index (dot product of
        // their w coefficients, same planform basis), so plant and controller agree on the sign
        // of q_f.
        let nominal = spec.nominal();
        let nominal_eig = if nominal == *spec {
            None
        } else {
            let rb = RigidBody::from_spec(&nominal)?;
            Some(solve_eigen(&assemble(&nominal, &rb), nf)?)
        };
        if let Some(ne) = &nominal_eig {
            let nb2 = disc.grid.nb * disc.grid.nb;
            for k in 0..nf {
                let dot: f64 = (W * nb2..(W + 1) * nb2)
                    .map(|i| eig.phi[(i, k)] * ne.phi[(i, k)])
                    .sum();
                if dot < 0.0 {
                    for i in 0..eig.phi.nrows() {
                        eig.phi[(i, k)] = -eig.phi[(i, k)];
                    }
                }
            }
        }
        let (omega, update) = if spec.updating.enabled {
            let nominal_omega: Vec<f64> = match &nominal_eig {
                None => model_omega.clone(),
                Some(e) => e.omega_sq.iter().map(|w2| w2.sqrt()).collect(),
            };
            let targets: Vec<f64> = spec
                .updating
                .target_frequencies_hz
                .iter()
                .map(|f| 2.0 * std::f64::consts::PI * f)
                .collect();
            let nt = targets.len();
            let mean_log: f64 = targets
                .iter()
                .zip(&nominal_omega)
                .map(|(t, m)| (t / m).ln())
                .sum::<f64>()
                / nt as f64;
            let freq_scale = mean_log.exp();
            let mut per_mode: Vec<f64> = (0..nf)
                .map(|k| {
                    let j = k.min(nt - 1);
                    targets[j] / (freq_scale * nominal_omega[j])
                })
                .collect();
            // Near-degenerate clusters share one factor (geometric mean over their measured
            // members), so a pair keeps the model's spacing.
            let tol = spec.updating.pair_tolerance;
            let mut start = 0;
            while start < nf {
                let mut end = start + 1;
                while end < nf && nominal_omega[end] / nominal_omega[end - 1] - 1.0 < tol {
                    end += 1;
                }
                let measured: Vec<f64> = (start..end.min(nt)).map(|k| per_mode[k].ln()).collect();
                let common = if measured.is_empty() {
                    per_mode[start]
                } else {
                    (measured.iter().sum::<f64>() / measured.len() as f64).exp()
                };
                for f in &mut per_mode[start..end] {
                    *f = common;
                }
                start = end;
            }
            let omega: Vec<f64> = (0..nf)
                .map(|k| model_omega[k] * freq_scale * per_mode[k])
                .collect();
            let rep = UpdateReport {
                stiffness_factor: freq_scale * freq_scale,
                nominal_model_hz: nominal_omega
                    .iter()
                    .map(|w| w / (2.0 * std::f64::consts::PI))
                    .collect(),
                per_mode_factor: per_mode,
            };
            (omega, Some(rep))
        } else {
            (model_omega.clone(), None)
        };
        let zeta = (0..nf)
            .map(|k| {
                spec.damping_ratio_per_mode
                    .get(k)
                    .copied()
                    .unwrap_or(spec.damping_ratio)
            })
            .collect();
        let n = disc.grid.n_dof();
        let mut coeffs = vec![0.0; n * nf];
        for i in 0..n {
            for k in 0..nf {
                coeffs[i * nf + k] = eig.phi[(i, k)];
            }
        }
        let mut model = PlateModel {
            spec: spec.clone(),
            rigid,
            grid: disc.grid,
            coeffs,
            model_omega_rad_s: model_omega,
            omega_rad_s: omega,
            zeta,
            update,
            contact: Vec::new(),
        };
        model.contact = model
            .contact_points()
            .into_iter()
            .map(|p| {
                let mut w = [0.0; MAX_MODES];
                model.mode_component(p, 2, &mut w);
                (p, w)
            })
            .collect();
        Ok(model)
    }

    /// The same model as [`Self::new`] of an equal spec built earlier in this process, else
    /// `new` (and remembered). A co-simulation master that instantiates one plant after
    /// another (`cargo xtask reproduce` runs 8 per worker process) then solves each distinct
    /// plate once: the solve is deterministic, so the clone is what `new` would return. Keeps
    /// the last few specs (a model is ≈ 40 kB).
    pub fn shared(spec: &PlateSpec) -> Result<Self, String> {
        static CACHE: Mutex<Vec<PlateModel>> = Mutex::new(Vec::new());
        const KEEP: usize = 4;
        let found = {
            let cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
            cache.iter().find(|m| m.spec == *spec).cloned()
        };
        if let Some(m) = found {
            return Ok(m);
        }
        let m = PlateModel::new(spec)?;
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if !cache.iter().any(|c| c.spec == *spec) {
            if cache.len() >= KEEP {
                cache.remove(0);
            }
            cache.push(m.clone());
        }
        Ok(m)
    }

    /// n_f.
    pub fn n_flexible(&self) -> usize {
        self.omega_rad_s.len()
    }

    /// If controlling the first `n_controlled` flexible modes (S_f) would cut through a
    /// near-degenerate pair, i.e. ω_{n+1}/ω_n − 1 < `relative_tolerance`, that relative gap;
    /// None when the cut is clean (DESIGN.md §3.4 "Beware of symmetry").
    pub fn pair_split_by_cut(&self, n_controlled: usize, relative_tolerance: f64) -> Option<f64> {
        if n_controlled == 0 || n_controlled >= self.n_flexible() {
            return None;
        }
        let gap = self.omega_rad_s[n_controlled] / self.omega_rad_s[n_controlled - 1] - 1.0;
        (gap < relative_tolerance).then_some(gap)
    }

    /// Flexible frequencies used in (3), Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega_rad_s
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Planform of the plate in frame T: (x_min, x_max, y_min, y_max), m.
    pub fn planform_t_m(&self) -> (f64, f64, f64, f64) {
        let g = &self.grid;
        (
            g.xc - g.half_a,
            g.xc + g.half_a,
            g.yc - g.half_b,
            g.yc + g.half_b,
        )
    }

    /// z of the top surface (top mirror) and of the magnets' bottom face in frame T, m.
    pub fn top_and_bottom_z_t_m(&self) -> (f64, f64) {
        let zc = self.rigid.com_g_m[2];
        (self.spec.stack_height_m() - zc, -zc)
    }

    /// Lowest point of the plate's underside in the stator/metrology frame at pose q_r with
    /// modal coordinates q_f (DESIGN.md §3.6: contact when it reaches z = 0), m, and that point
    /// in frame T. Checks the bottom corners of the planform and the outer bottom corners of the
    /// side mirrors (exact rotation, flexible z deflection added): with rotations of ~1e-4 rad
    /// the rigid part (~10 µm across the plate) dominates the flexible one (nm–µm), whose
    /// extremes on a free plate sit at the corners for the low modes.
    pub fn lowest_point_z_m(&self, q_r: &[f64; 6], q_f: &[f64]) -> (f64, [f64; 3]) {
        let r = crate::rigid_body::rotation(q_r[3], q_r[4], q_r[5]);
        let nf = self.n_flexible();
        let mut best = (f64::INFINITY, self.contact[0].0);
        for (p, w) in &self.contact {
            let flex: f64 = w[..nf].iter().zip(q_f).map(|(a, b)| a * b).sum();
            let z = q_r[2] + r[(2, 0)] * p[0] + r[(2, 1)] * p[1] + r[(2, 2)] * p[2] + flex;
            if z < best.0 {
                best = (z, *p);
            }
        }
        best
    }

    /// The candidates of [`Self::lowest_point_z_m`] in frame T, in the order they are tried
    /// (the first of equal heights wins): the bottom corners of the planform, then the outer
    /// bottom corners of each side mirror.
    fn contact_points(&self) -> Vec<[f64; 3]> {
        let (x0, x1, y0, y1) = self.planform_t_m();
        let (_, zbot) = self.top_and_bottom_z_t_m();
        let mut points = vec![
            [x0, y0, zbot],
            [x1, y0, zbot],
            [x0, y1, zbot],
            [x1, y1, zbot],
        ];
        for m in &self.spec.side_mirrors {
            let (lo, hi) = m.offset_range_m(self.spec.length_x_m, self.spec.width_y_m);
            let outer = if lo.abs() > hi.abs() { lo } else { hi };
            let z = m.z_bottom_m - self.rigid.com_g_m[2];
            let half = 0.5 * m.length_m;
            let c = self.g_to_t([0.0, 0.0, 0.0]);
            match m.face {
                MirrorFace::PlusX | MirrorFace::MinusX => {
                    let x = outer - self.rigid.com_g_m[0];
                    points.push([x, c[1] - half, z]);
                    points.push([x, c[1] + half, z]);
                }
                MirrorFace::PlusY | MirrorFace::MinusY => {
                    let y = outer - self.rigid.com_g_m[1];
                    points.push([c[0] - half, y, z]);
                    points.push([c[0] + half, y, z]);
                }
            }
        }
        points
    }

    /// z in frame T of the mid-height of layer `index` (0 = magnets: the depth of the magnet
    /// centres for Φ_f^I), m; None if there is no such layer.
    pub fn layer_mid_z_t_m(&self, index: usize) -> Option<f64> {
        let layers = &self.spec.layers;
        let layer = layers.get(index)?;
        let below: f64 = layers[..index].iter().map(|l| l.thickness_m).sum();
        Some(below + 0.5 * layer.thickness_m - self.rigid.com_g_m[2])
    }

    /// Converts a point of frame G (spec geometry: planform centre, bottom of magnets) to T.
    pub fn g_to_t(&self, p_g: [f64; 3]) -> [f64; 3] {
        let c = self.rigid.com_g_m;
        [p_g[0] - c[0], p_g[1] - c[1], p_g[2] - c[2]]
    }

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
    fn accumulate(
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
    /// `out[k]` = w_k(x, y) (frame T), interpolated.
    pub fn eval(&self, x: f64, y: f64, out: &mut [f64]) {
        let fx = (x - self.x0) / self.dx;
        let fy = (y - self.y0) / self.dy;
        // truncation after the clamp at 0 is floor() there (floor is a libm call without
        // SSE4.1); NaN clamps to 0 as before
        let ix = (fx.max(0.0) as usize).min(self.nx - 2);
        let iy = (fy.max(0.0) as usize).min(self.ny - 2);
        let (u, v) = (fx - ix as f64, fy - iy as f64);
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
    /// `out[k]` = displacement along the face normal at body point p (frame T).
    pub fn eval(&self, p: [f64; 3], out: &mut [f64]) {
        let along = if self.axis == 0 { p[1] } else { p[0] };
        let f = (along - self.s0) / self.ds;
        let i = (f.max(0.0) as usize).min(self.n - 2); // = floor() after the clamp
        let t = f - i as f64;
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

impl PlateModel {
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

/// Frequency parameters λ_k = ω_k a² √(ρh/D) of the first flexible modes of a homogeneous free
/// square plate of side a (Leissa's normalisation), from this Ritz model with degree p.
pub fn square_plate_lambdas(nu: f64, degree: usize, count: usize) -> Result<Vec<f64>, String> {
    let (a, h, e, rho) = (1.0, 0.01, 1.0e9, 1000.0);
    let mut spec = PlateSpec::homogeneous(a, a, h, e, nu, rho);
    spec.basis_degree = degree;
    spec.n_flexible = count;
    let model = PlateModel::new(&spec)?;
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    Ok(model
        .model_omega_rad_s
        .iter()
        .map(|w| w * a * a * (rho * h / d).sqrt())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Free square plate, ν = 0.3: published frequency parameters λ = ωa²√(ρh/D) of the first six
    /// flexible modes (modes 4 and 5 are the degenerate pair).
    /// PUBLISHED: D. J. Gorman, "Free Vibration Analysis of Rectangular Plates", Elsevier 1982
    /// (superposition method): 13.468, 19.596, 24.270, 34.801, 34.801, 61.093.
    /// LEISSA_1973: A. W. Leissa, "The free vibration of rectangular plates", J. Sound Vib. 31(3),
    /// 1973, 257–293, 36-term Ritz with beam functions (upper bounds): 13.489, 19.789, 24.432,
    /// 35.024, 35.024, 61.526; the first five are also the reference of code_aster's validation
    /// case SDLS01 (13.49, 19.79, 24.43, 35.02, 35.02).
    const PUBLISHED: [f64; 6] = [13.468, 19.596, 24.270, 34.801, 34.801, 61.093];
    const LEISSA_1973: [f64; 6] = [13.489, 19.789, 24.432, 35.024, 35.024, 61.526];

    #[test]
    fn free_square_plate_matches_leissa_gorman_to_1_percent_and_converges_from_above() {
        let degrees = [4usize, 6, 8, 10, 12, 14];
        let mut table = Vec::new();
        for &p in &degrees {
            table.push(square_plate_lambdas(0.3, p, 6).unwrap());
        }
        println!("free square plate, nu = 0.3: lambda = omega a^2 sqrt(rho h / D)");
        println!(
            "{:>11} {}",
            "p",
            (1..=6)
                .map(|k| format!("{:>10}", format!("mode {k}")))
                .collect::<String>()
        );
        for (p, row) in degrees.iter().zip(&table) {
            println!(
                "{:>11} {}",
                p,
                row.iter().map(|l| format!("{l:>10.4}")).collect::<String>()
            );
        }
        println!(
            "Gorman 1982 {}",
            PUBLISHED
                .iter()
                .map(|l| format!("{l:>10.3}"))
                .collect::<String>()
        );
        let finest = table.last().unwrap();
        println!(
            "Leissa 1973 {}",
            LEISSA_1973
                .iter()
                .map(|l| format!("{l:>10.3}"))
                .collect::<String>()
        );
        for k in 0..6 {
            // Leissa's beam-function Ritz values are upper bounds up to 1 % high; ours, from a
            // complete polynomial basis, must lie below them and within 1 %.
            assert!(finest[k] < LEISSA_1973[k] && rel(finest[k], LEISSA_1973[k]) < 0.01);
            assert!(
                rel(finest[k], PUBLISHED[k]) < 0.01,
                "mode {}: {} vs {}",
                k + 1,
                finest[k],
                PUBLISHED[k]
            );
            // Nested Ritz bases: eigenvalues never increase as p grows (interlacing).
            for w in table.windows(2) {
                // (1e-7: the dense solve's relative accuracy for these stiff membrane-bending pencils.)
                assert!(
                    w[1][k] <= w[0][k] * (1.0 + 1e-7),
                    "mode {} rose with p: {} -> {}",
                    k + 1,
                    w[0][k],
                    w[1][k]
                );
            }
        }
        // The degenerate pair is a pair in the model too.
        assert!(rel(finest[3], finest[4]) < 1e-6);
    }

    #[test]
    fn modes_are_mass_and_stiffness_orthogonal_and_rigid_modes_have_zero_energy() {
        // The default basis (p = 12), with the corner mass breaking the diagonal symmetry.
        let spec = PlateSpec {
            corner_mass_kg: 0.02,
            ..PlateSpec::default()
        };
        let rb = RigidBody::from_spec(&spec).unwrap();
        let d = assemble(&spec, &rb);
        let e = solve_eigen(&d, 9).unwrap();
        let mphi = &d.m * &e.phi;
        let gm = e.phi.transpose() * &mphi;
        let gk = e.phi.transpose() * (&d.k * &e.phi);
        let mut worst_m: f64 = 0.0;
        let mut worst_k: f64 = 0.0;
        for i in 0..9 {
            for j in 0..9 {
                let id = if i == j { 1.0 } else { 0.0 };
                worst_m = worst_m.max((gm[(i, j)] - id).abs());
                let om = if i == j { e.omega_sq[i] } else { 0.0 };
                worst_k = worst_k.max((gk[(i, j)] - om).abs() / e.omega_sq[8]);
            }
        }
        println!(
            "|Phi^T M Phi - I| = {worst_m:.2e}, |Phi^T K Phi - Omega^2|/omega_9^2 = {worst_k:.2e}"
        );
        assert!(worst_m < 1e-9 && worst_k < 1e-9);
        // Rigid modes: no strain energy (K R = 0) and M-orthogonal to the flexible ones.
        let kr = &d.k * &d.rigid;
        let knorm = d.k.norm_max();
        let rmax = d.rigid.norm_max();
        let mut worst_r: f64 = 0.0;
        for i in 0..kr.nrows() {
            for j in 0..6 {
                worst_r = worst_r.max(kr[(i, j)].abs() / (knorm * rmax));
            }
        }
        let rm = d.rigid.transpose() * &mphi;
        // Rigid "frequencies" from the Rayleigh quotient of each rigid mode.
        let rkr = d.rigid.transpose() * &kr;
        let rmr = d.rigid.transpose() * (&d.m * &d.rigid);
        for j in 0..6 {
            let w2 = rkr[(j, j)] / rmr[(j, j)];
            println!("rigid mode {j}: omega^2 = {w2:.2e} rad^2/s^2");
            assert!(w2.abs() < 1e-9 * e.omega_sq[0], "rigid mode {j}: {w2}");
        }
        println!(
            "|K R|/(|K||R|) = {worst_r:.2e}, max |R^T M Phi| = {:.2e}",
            rm.norm_max()
        );
        assert!(worst_r < 1e-13);
        assert!(rm.norm_max() < 1e-9);
    }

    #[test]
    fn ritz_rigid_mass_matrix_equals_volumes_times_densities() {
        let spec = PlateSpec {
            basis_degree: 6,
            corner_mass_kg: 0.02,
            ..PlateSpec::default()
        };
        // The smeared body (the discrete one differs by the magnets' overhang, see
        // `default_rigid_body_is_the_discrete_magnet_plates_and_the_ritz_one_is_smeared`).
        let rb = RigidBody::smeared(&spec).unwrap();
        let d = assemble(&spec, &rb);
        let rmr = d.rigid.transpose() * (&d.m * &d.rigid);
        let m6 = rb.mass_matrix();
        for r in 0..6 {
            for c in 0..6 {
                assert!(
                    (rmr[(r, c)] - m6[r][c]).abs() < 1e-10 * rb.mass_kg,
                    "({r},{c}): {} vs {}",
                    rmr[(r, c)],
                    m6[r][c]
                );
            }
        }
    }

    #[test]
    fn default_spec_is_the_reference_geometrys_with_the_design_numbers() {
        let spec = PlateSpec::default();
        assert_eq!(
            spec,
            PlateSpec::from_geometry(&crate::geometry::Geometry::reference()).unwrap()
        );
        // The numbers the layered model had as constants before it read them from the geometry.
        let tau_n = 2f64.sqrt() * 0.025;
        let fill = (85.0 * 0.49 + 196.0 * 0.21) * tau_n * tau_n / (0.325 * 0.325);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-3);
        assert!(close(spec.length_x_m, 0.325) && close(spec.width_y_m, 0.325));
        let want = [
            (0.007, 7500.0, fill),
            (0.008, 2700.0, 1.0),
            (0.003, 2530.0, 1.0),
        ];
        for (l, (t, rho, f)) in spec.layers.iter().zip(want) {
            assert!(
                close(l.thickness_m, t) && close(l.density_kg_m3, rho) && close(l.mass_fraction, f),
                "{l:?}"
            );
        }
        assert_eq!(spec.side_mirrors.len(), 2);
        let faces: Vec<MirrorFace> = spec.side_mirrors.iter().map(|m| m.face).collect();
        assert_eq!(faces, [MirrorFace::PlusX, MirrorFace::PlusY]);
        for m in &spec.side_mirrors {
            assert!(close(m.length_m, 0.325) && close(m.height_m, 0.018));
            assert!(close(m.thickness_m, 0.010) && m.z_bottom_m.abs() < 1e-15);
        }
    }

    #[test]
    fn default_rigid_body_is_the_discrete_magnet_plates_and_the_ritz_one_is_smeared() {
        let mp = crate::geometry::Geometry::reference()
            .plate
            .mass_properties();
        let model = PlateModel::new(&PlateSpec {
            basis_degree: 6,
            ..PlateSpec::default()
        })
        .unwrap();
        let rb = &model.rigid;
        assert!((rb.mass_kg - mp.mass_kg).abs() <= 1e-12 * mp.mass_kg);
        let dc = (nalgebra::Vector3::from(rb.com_g_m) - mp.com_build_m).norm();
        assert!(dc <= 1e-12 * mp.com_build_m.norm(), "com {dc}");
        let scale = mp.inertia_kg_m2.abs().max();
        assert!(
            (rb.inertia() - mp.inertia_kg_m2).abs().max() <= 1e-12 * scale,
            "{:?} vs {}",
            rb.inertia_kg_m2,
            mp.inertia_kg_m2
        );
        // The smeared body (= the Ritz model's rigid mass matrix): same mass and centre of
        // mass, I_x = I_y smaller because the rotated edge magnets overhang the carrier.
        let sm = RigidBody::smeared(&model.spec).unwrap();
        let (id, is) = (rb.inertia(), sm.inertia());
        println!(
            "discrete I diag {:.5} {:.5} {:.5}, smeared {:.5} {:.5} {:.5} kg m^2",
            id[(0, 0)],
            id[(1, 1)],
            id[(2, 2)],
            is[(0, 0)],
            is[(1, 1)],
            is[(2, 2)]
        );
        assert!((sm.mass_kg - rb.mass_kg).abs() < 1e-12 * rb.mass_kg);
        let dcs = nalgebra::Vector3::from(sm.com_g_m) - nalgebra::Vector3::from(rb.com_g_m);
        assert!(dcs.norm() < 1e-12, "com {dcs:?}");
        let r = is[(0, 0)] / id[(0, 0)];
        assert!(r > 0.93 && r < 0.97, "I_x smeared / discrete {r}");
    }

    #[test]
    fn a_spec_whose_layers_disagree_with_its_discrete_body_is_rejected_and_null_uses_layers() {
        let mut spec = PlateSpec::default();
        spec.layers[1].thickness_m = 0.009;
        let e = PlateModel::new(&spec).unwrap_err();
        assert!(e.contains("discrete_rigid_body"), "{e}");
        let v: PlateSpec = serde_json::from_str(
            r#"{"layers": [{"name": "al", "thickness_m": 0.01, "youngs_modulus_pa": 7e10,
                "poisson_ratio": 0.33, "density_kg_m3": 2700, "mass_fraction": 1,
                "stiffness_fraction": 1}], "side_mirrors": [], "discrete_rigid_body": null}"#,
        )
        .unwrap();
        let rb = RigidBody::from_spec(&v).unwrap();
        assert!((rb.mass_kg - 0.325 * 0.325 * 0.01 * 2700.0).abs() < 1e-12);
    }

    #[test]
    fn a_geometry_that_is_not_a_layered_stack_is_rejected_naming_the_field() {
        let mut g = crate::geometry::Geometry::reference();
        g.plate.top_mirror.center_m[2] += 0.001;
        let e = PlateSpec::from_geometry(&g).unwrap_err();
        assert!(e.contains("plate.top_mirror.center_m[2]"), "{e}");
        let mut g = crate::geometry::Geometry::reference();
        g.plate.side_mirrors[1].center_m[0] = 0.01;
        let e = PlateSpec::from_geometry(&g).unwrap_err();
        assert!(e.contains("plate.side_mirrors[1]"), "{e}");
    }

    fn updated_model() -> PlateModel {
        PlateModel::new(&PlateSpec::default()).unwrap()
    }

    #[test]
    fn updated_model_has_table_i_frequencies_and_keeps_the_near_pair_together() {
        let m = updated_model();
        let f = m.frequencies_hz();
        let rep = m.update.clone().unwrap();
        println!("nominal model Hz {:?}", rep.nominal_model_hz);
        println!(
            "stiffness factor {:.4}, per-mode {:?}",
            rep.stiffness_factor, rep.per_mode_factor
        );
        println!("updated Hz {:?}", f);
        for (k, t) in [226.5, 546.5, 698.5, 1050.0].iter().enumerate() {
            assert!(rel(f[k], *t) < 1e-12);
        }
        for w in f.windows(2) {
            assert!(w[1] > w[0]);
        }
        let gap = f[4] / f[3] - 1.0;
        println!("gap mode 4 -> mode 5 (updated): {:.3} %", 100.0 * gap);
        // The update never opens (or closes) the gap inside a near-degenerate pair: modes 4
        // and 5 keep the model's ratio.
        let model_ratio = m.model_omega_rad_s[4] / m.model_omega_rad_s[3];
        assert!(rel(f[4] / f[3], model_ratio) < 1e-12);
        // The reference plate is symmetric about x = y, so modes 4/5 stay a near pair and a
        // cut after mode 4 is reported as splitting it.
        let g = m
            .pair_split_by_cut(4, 0.01)
            .expect("modes 4/5 are a near pair");
        assert!((g - gap).abs() < 1e-12);
        assert_eq!(m.pair_split_by_cut(3, 0.01), None);
    }

    #[test]
    fn in_plane_force_below_mid_plane_bends_through_depth_times_slope() {
        let m = updated_model();
        let nf = m.n_flexible();
        let (x, y) = (0.05, -0.03);
        let mut slopes = vec![[0.0; 2]; nf];
        m.mode_slopes(x, y, &mut slopes);
        let mut at0 = vec![[0.0; 3]; nf];
        let mut at1 = vec![[0.0; 3]; nf];
        m.mode_displacements([x, y, 0.0], &mut at0);
        m.mode_displacements([x, y, -0.01], &mut at1);
        for k in 0..nf {
            assert!((at1[k][0] - at0[k][0] - 0.01 * slopes[k][0]).abs() < 1e-12);
            assert!((at1[k][1] - at0[k][1] - 0.01 * slopes[k][1]).abs() < 1e-12);
            assert_eq!(at1[k][2], at0[k][2]);
        }
        let zm = m.layer_mid_z_t_m(0).unwrap();
        assert!((zm - (0.0035 - m.rigid.com_g_m[2])).abs() < 1e-15 && zm < 0.0);
        let phi = m.phi_input(&[[x, y, -0.01]]);
        assert_eq!(phi[(0, 2)], at1[2][0]);
        let ff = m
            .modal_forces(&[[x, y, -0.01]], &[[1.0, 0.0, 0.0]])
            .unwrap();
        assert!((ff[2] - at1[2][0]).abs() < 1e-15);
    }

    #[test]
    fn fast_mode_evaluation_equals_the_assembly_kinematics_inside_and_beyond_the_edges() {
        let spec = PlateSpec {
            basis_degree: 8,
            ..PlateSpec::default()
        };
        let m = PlateModel::new(&spec).unwrap();
        let nf = m.n_flexible();
        let n = m.grid.n_dof();
        let (x0, x1, y0, y1) = m.planform_t_m();
        let pts = [
            [0.03, -0.07, -0.005],
            [x1 + 0.01, 0.02, 0.004],
            [-0.1, y1 + 0.007, 0.0],
            [x0, y0, 0.01],
        ];
        let mut fast = vec![[0.0; 3]; nf];
        for p in pts {
            m.mode_displacements(p, &mut fast);
            let (rows, _) = point_rows(&m.grid, p);
            for (k, fk) in fast.iter().enumerate() {
                for d in 0..3 {
                    let slow: f64 = (0..n).map(|i| rows[d][i] * m.coeffs[i * nf + k]).sum();
                    assert!(
                        (fk[d] - slow).abs() < 1e-12 * slow.abs().max(1e-3),
                        "point {p:?} mode {k} axis {d}: {} vs {slow}",
                        fk[d]
                    );
                }
            }
        }
    }

    #[test]
    fn bimaterial_laminate_bends_like_a_plate_with_its_neutral_plane_stiffness() {
        // Two bonded layers with equal ν behave exactly like a homogeneous plate of stiffness
        // D* = Σ Q_i ∫(z − z_n)² dz about the neutral plane z_n = Σ E_i S_i / Σ E_i A_i. The
        // densities are chosen so that the centre of mass (the model's reference plane) is far
        // from the neutral plane: without the membrane–bending coupling B the frequencies would
        // be off by tens of percent.
        let (a, nu) = (1.0, 0.3);
        let (h1, e1, r1) = (0.005, 70e9, 7800.0); // bottom
        let (h2, e2, r2) = (0.005, 200e9, 2700.0); // top
        let mut spec = PlateSpec::homogeneous(a, a, h1, e1, nu, r1);
        spec.layers.push(Layer {
            name: "top".into(),
            thickness_m: h2,
            youngs_modulus_pa: e2,
            poisson_ratio: nu,
            density_kg_m3: r2,
            mass_fraction: 1.0,
            stiffness_fraction: 1.0,
        });
        spec.basis_degree = 10;
        spec.n_flexible = 6;
        let model = PlateModel::new(&spec).unwrap();
        let zn = (e1 * h1 * h1 / 2.0 + e2 * h2 * (h1 + h2 / 2.0)) / (e1 * h1 + e2 * h2);
        let cube = |z0: f64, z1: f64| ((z1 - zn).powi(3) - (z0 - zn).powi(3)) / 3.0;
        let d_star = (e1 * cube(0.0, h1) + e2 * cube(h1, h1 + h2)) / (1.0 - nu * nu);
        let rho_h = r1 * h1 + r2 * h2;
        let homogeneous = square_plate_lambdas(nu, 10, 6).unwrap();
        let zc = model.rigid.com_g_m[2];
        println!(
            "neutral plane {:.3} mm, centre of mass {:.3} mm",
            1e3 * zn,
            1e3 * zc
        );
        assert!((zn - zc).abs() > 0.002);
        for (k, w) in model.model_omega_rad_s.iter().enumerate() {
            let lam = w * a * a * (rho_h / d_star).sqrt();
            println!(
                "mode {}: laminate {lam:.4}, homogeneous {:.4}",
                k + 1,
                homogeneous[k]
            );
            assert!(
                rel(lam, homogeneous[k]) < 1e-3,
                "mode {}: {lam} vs {}",
                k + 1,
                homogeneous[k]
            );
        }
    }

    #[test]
    fn a_side_bar_of_plate_material_acts_like_a_wider_plate() {
        // A 1 m × 1 m × 20 mm plate with a 30 mm bar of its own material along +x over its
        // full height should behave almost like a 1.03 m × 1 m plate (the bar model lacks only
        // the Poisson coupling across the bar); without the bar the frequencies are clearly off.
        let (e, nu, rho, h, t) = (70e9, 0.3, 2700.0, 0.02, 0.03);
        let freqs = |spec: &PlateSpec| PlateModel::new(spec).unwrap().frequencies_hz();
        let mut plain = PlateSpec::homogeneous(1.0, 1.0, h, e, nu, rho);
        plain.basis_degree = 10;
        plain.n_flexible = 6;
        let mut barred = plain.clone();
        barred.side_mirrors.push(SideMirror {
            face: MirrorFace::PlusX,
            length_m: 1.0,
            height_m: h,
            thickness_m: t,
            z_bottom_m: 0.0,
            youngs_modulus_pa: e,
            poisson_ratio: nu,
            density_kg_m3: rho,
        });
        let wider = PlateSpec {
            length_x_m: 1.0 + t,
            ..plain.clone()
        };
        let (fp, fb, fw) = (freqs(&plain), freqs(&barred), freqs(&wider));
        for k in 0..6 {
            println!(
                "mode {}: plain {:.3} Hz, plate + bar {:.3} Hz, wider plate {:.3} Hz",
                k + 1,
                fp[k],
                fb[k],
                fw[k]
            );
            assert!(
                rel(fb[k], fw[k]) < 0.25 * rel(fp[k], fw[k]).max(2e-3),
                "mode {}",
                k + 1
            );
        }
    }

    #[test]
    fn top_surface_table_interpolates_the_modes_to_a_millionth() {
        let m = updated_model();
        let t = m.top_surface_table(0.004).unwrap();
        let (x0, x1, y0, y1) = m.planform_t_m();
        let (ztop, _) = m.top_and_bottom_z_t_m();
        let nf = m.n_flexible();
        let (mut fast, mut exact) = (vec![0.0; nf], vec![0.0; nf]);
        let mut rng = crate::rng::Rng::new(3);
        let mut worst: f64 = 0.0;
        for _ in 0..500 {
            let x = x0 + (x1 - x0) * rng.uniform();
            let y = y0 + (y1 - y0) * rng.uniform();
            t.eval(x, y, &mut fast);
            m.mode_component([x, y, ztop], 2, &mut exact);
            for k in 0..nf {
                worst = worst.max((fast[k] - exact[k]).abs());
            }
        }
        let (_, _, w) = m.top_surface_grid(8, 41, 41);
        let scale = w.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        println!("table (4 mm) worst error / max|w| = {:.2e}", worst / scale);
        assert!(worst < 1e-6 * scale);
    }

    #[test]
    fn corner_mass_and_modulus_error_survive_the_update() {
        let spec = PlateSpec {
            corner_mass_kg: 0.02,
            modulus_factor: 1.03,
            ..PlateSpec::default()
        };
        let true_plate = PlateModel::new(&spec).unwrap();
        let f = true_plate.frequencies_hz();
        println!("perturbed plant Hz {:?}", &f[..6]);
        // √1.03 = +1.5 %, less the 20 g mass-loading.
        assert!(rel(f[0], 226.5) > 0.005 && rel(f[0], 226.5) < 0.03);
        // Shape change, as the modal assurance criterion on the top surface against the
        // controller's (nominal) modes: isolated modes barely change, while the 20 g mass off
        // the symmetry line rotates the near pair 4/5.
        let nominal = updated_model();
        let mac = |k: usize| {
            let (_, _, a) = nominal.top_surface_grid(k, 21, 21);
            let (_, _, b) = true_plate.top_surface_grid(k, 21, 21);
            let ab: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let aa: f64 = a.iter().map(|x| x * x).sum();
            let bb: f64 = b.iter().map(|x| x * x).sum();
            ab * ab / (aa * bb)
        };
        let macs: Vec<f64> = (0..6).map(mac).collect();
        println!("MAC(nominal, perturbed) modes 1-6: {macs:.4?}");
        assert!(macs[..3].iter().all(|m| *m > 0.999));
        // Same sign as the controller's mode: positive correlation on the top surface.
        for k in 0..3 {
            let (_, _, a) = nominal.top_surface_grid(k, 21, 21);
            let (_, _, b) = true_plate.top_surface_grid(k, 21, 21);
            assert!(
                a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() > 0.0,
                "mode {} flipped",
                k + 1
            );
        }
    }

    #[test]
    fn lowest_point_is_the_tilted_corner_and_the_gap_is_1_mm_when_level() {
        let m = updated_model();
        let (_, zbot) = m.top_and_bottom_z_t_m();
        let level = [0.0, 0.0, 0.001 - zbot, 0.0, 0.0, 0.0];
        let (z, _) = m.lowest_point_z_m(&level, &[0.0; 9]);
        assert!((z - 0.001).abs() < 1e-15, "{z}");
        // Tilt about y by ψ > 0: the +x side goes down; the +x side mirror's outer bottom edge
        // (10 mm further out) is lowest.
        let psi = 1e-3;
        let tilted = [0.0, 0.0, 0.001 - zbot, 0.0, psi, 0.0];
        let (z, p) = m.lowest_point_z_m(&tilted, &[0.0; 9]);
        let (_, x1, _, _) = m.planform_t_m();
        assert!((p[0] - (x1 + 0.010)).abs() < 1e-12, "{p:?}");
        let expect = 0.001 - zbot - psi.sin() * p[0] + psi.cos() * zbot;
        assert!((z - expect).abs() < 1e-15);
        // A mode adds its corner deflection.
        let mut qf = [0.0; 9];
        qf[0] = 1e-6;
        let (zf, pf) = m.lowest_point_z_m(&level, &qf);
        let mut w = [0.0; 9];
        m.mode_component(pf, 2, &mut w);
        assert!(zf < 0.001 && (zf - (0.001 + 1e-6 * w[0])).abs() < 1e-15);
    }

    /// The precomputed contact candidates give the heights that evaluating the modes at the
    /// candidate points gives (bit for bit: the per-step work was only moved to `new`), and
    /// the lowest of them.
    #[test]
    fn contact_check_equals_the_modes_evaluated_at_the_candidates_bit_for_bit() {
        let m = updated_model();
        let mut rng = crate::rng::Rng::new(7);
        let nf = m.n_flexible();
        for _ in 0..20 {
            // mm and mrad: the tilt decides which candidate is lowest
            let q: [f64; 6] = std::array::from_fn(|_| 1e-3 * rng.normal());
            let qf: Vec<f64> = (0..nf).map(|_| 1e-5 * rng.normal()).collect();
            let r = crate::rigid_body::rotation(q[3], q[4], q[5]);
            let mut best = (f64::INFINITY, [0.0; 3]);
            for p in m.contact_points() {
                let mut w = [0.0; MAX_MODES];
                m.mode_component(p, 2, &mut w);
                let flex: f64 = w[..nf].iter().zip(&qf).map(|(a, b)| a * b).sum();
                let z = q[2] + r[(2, 0)] * p[0] + r[(2, 1)] * p[1] + r[(2, 2)] * p[2] + flex;
                if z < best.0 {
                    best = (z, p);
                }
            }
            let got = m.lowest_point_z_m(&q, &qf);
            assert_eq!(got.0.to_bits(), best.0.to_bits(), "pose {q:?}");
            assert_eq!(got.1, best.1);
        }
    }

    /// `shared` hands out the model `new` builds (same frequencies, shapes and contact data)
    /// and a different spec gets its own.
    #[test]
    fn shared_model_is_the_model_new_builds_and_is_keyed_by_the_whole_spec() {
        let spec = PlateSpec {
            basis_degree: 6,
            ..PlateSpec::default()
        };
        let fresh = PlateModel::new(&spec).unwrap();
        for _ in 0..2 {
            let s = PlateModel::shared(&spec).unwrap();
            assert_eq!(s.omega_rad_s, fresh.omega_rad_s);
            assert_eq!(s.coeffs, fresh.coeffs);
            assert_eq!(s.contact, fresh.contact);
        }
        let other = PlateSpec {
            corner_mass_kg: 0.02,
            ..spec.clone()
        };
        let s = PlateModel::shared(&other).unwrap();
        assert_eq!(s.spec, other);
        assert_eq!(s.omega_rad_s, PlateModel::new(&other).unwrap().omega_rad_s);
        assert_ne!(s.omega_rad_s, fresh.omega_rad_s);
    }

    #[test]
    fn spec_round_trips_through_json_and_toml() {
        let spec = PlateSpec::default();
        let json = serde_json::to_string(&spec).unwrap();
        assert_eq!(serde_json::from_str::<PlateSpec>(&json).unwrap(), spec);
        let text = toml::to_string(&spec).unwrap();
        assert_eq!(toml::from_str::<PlateSpec>(&text).unwrap(), spec);
        let partial: PlateSpec = serde_json::from_str(r#"{"damping_ratio": 0.02}"#).unwrap();
        assert_eq!(partial.damping_ratio, 0.02);
        assert_eq!(partial.layers, spec.layers);
    }

    #[test]
    fn bad_spec_is_an_error_naming_the_key() {
        let mut spec = PlateSpec::default();
        spec.layers[1].thickness_m = -0.01;
        let e = PlateModel::new(&spec).unwrap_err();
        assert!(
            e.contains("layers[1].thickness_m") && e.contains("-0.01"),
            "{e}"
        );
        let e = serde_json::from_str::<PlateSpec>(r#"{"lenght_x_m": 1}"#).unwrap_err();
        assert!(e.to_string().contains("lenght_x_m"));
    }
}
