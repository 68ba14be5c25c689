//! Geometry of the DLPM as plain data (serde): the magnet plate (§3.1), the coil array with
//! its multiplexer and switching rule (§3.2), the stroke, and the rigid pose q_r of eq. (4).
//!
//! Frames: stator frame C (z up, top of the coil array at z = 0); plate frame T (origin at the
//! plate's centre of mass, axes parallel to C at zero rotation). The configuration of the plate
//! is written in a *build frame* B (origin at the centre of the magnet lattice, z = 0 at the
//! magnets' bottom faces) because that is how a drawing gives it; the centre of mass is computed
//! from volumes and densities and everything the rest of the code uses is in T (= B − com_B).

pub mod coil_array;
pub mod magnet_plate;
pub mod stroke;

pub use coil_array::{Axis, Coil, CoilArray, CoilArrayDesign, Layer};
pub use magnet_plate::{Body, HalbachDesign, Magnet, MagnetKind, MagnetPlate, MassProperties};
pub use stroke::Stroke;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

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

/// Rigid pose q_r = [x y z χ ψ ζ] of eq. (4): position of the plate's centre of mass in the
/// stator frame (m) and rotations about x, y, z (rad).
///
/// Rotation convention: R = Rz(ζ)·Ry(ψ)·Rx(χ) (rotations about the fixed stator axes, x first);
/// for the small angles of the DLPM every convention agrees to first order.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    pub rx_rad: f64,
    pub ry_rad: f64,
    pub rz_rad: f64,
}

impl Pose {
    /// Pose from [x, y, z, χ, ψ, ζ] (m, m, m, rad, rad, rad).
    pub fn from_array(q: [f64; 6]) -> Self {
        Pose {
            x_m: q[0],
            y_m: q[1],
            z_m: q[2],
            rx_rad: q[3],
            ry_rad: q[4],
            rz_rad: q[5],
        }
    }

    pub fn to_array(&self) -> [f64; 6] {
        [
            self.x_m,
            self.y_m,
            self.z_m,
            self.rx_rad,
            self.ry_rad,
            self.rz_rad,
        ]
    }

    /// Parses "x,y,z,rx,ry,rz" (SI units); every entry must be a finite number.
    pub fn parse(text: &str) -> Result<Self, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        if parts.len() != 6 {
            return Err(format!(
                "pose: expected 6 comma-separated numbers x,y,z,rx,ry,rz (m, rad), got {} in {text:?}",
                parts.len()
            ));
        }
        let names = ["x", "y", "z", "rx", "ry", "rz"];
        let mut q = [0.0; 6];
        for (k, p) in parts.iter().enumerate() {
            let v: f64 = p
                .parse()
                .map_err(|_| format!("pose.{}: expected a number, got {p:?}", names[k]))?;
            if !v.is_finite() {
                return Err(format!(
                    "pose.{}: expected a finite number, got {v}",
                    names[k]
                ));
            }
            q[k] = v;
        }
        Ok(Pose::from_array(q))
    }

    /// Translation of the centre of mass in the stator frame (m).
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::new(self.x_m, self.y_m, self.z_m)
    }

    /// R = Rz(ζ)·Ry(ψ)·Rx(χ): maps plate-frame vectors to stator-frame vectors
    /// ([`rotation`], the one implementation).
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation(self.rx_rad, self.ry_rad, self.rz_rad)
    }

    /// Maps a point from the plate frame T to the stator frame C (m).
    pub fn to_stator(&self, p_plate: &Vector3<f64>) -> Vector3<f64> {
        self.rotation() * p_plate + self.translation()
    }
}

/// Rotation by `angle_rad` about z.
pub fn rot_z(angle_rad: f64) -> Matrix3<f64> {
    let (s, c) = angle_rad.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The whole electromagnetic geometry: plate, coils and stroke.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    pub plate: MagnetPlate,
    pub coils: CoilArray,
    pub stroke: Stroke,
}

impl Default for Geometry {
    fn default() -> Self {
        Geometry::reference()
    }
}

impl Geometry {
    /// The DLPM reference design (docs/design.md §3.1–3.2).
    pub fn reference() -> Self {
        Geometry {
            plate: MagnetPlate::reference(),
            coils: CoilArray::reference(),
            stroke: Stroke::reference(),
        }
    }

    /// Checks every field; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        self.plate.validate()?;
        self.coils.validate()?;
        self.stroke.validate()?;
        Ok(())
    }

    /// Reads a JSON or TOML file (by extension; unknown keys are rejected) and validates it.
    pub fn from_file(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("geometry file {}: {e}", path.display()))?;
        let is_toml = path.extension().is_some_and(|e| e == "toml");
        let g: Geometry = if is_toml {
            toml::from_str(&text).map_err(|e| format!("geometry file {}: {e}", path.display()))?
        } else {
            serde_json::from_str(&text)
                .map_err(|e| format!("geometry file {}: {e}", path.display()))?
        };
        g.validate()?;
        Ok(g)
    }

    /// Pose of nominal levitation at stator position (x, y): magnets' bottom faces
    /// `stroke.nominal_gap_m` above the coils, no rotation.
    pub fn nominal_pose(&self, x_m: f64, y_m: f64) -> Pose {
        let com = self.plate.mass_properties().com_build_m;
        Pose::from_array([x_m, y_m, self.stroke.nominal_gap_m + com.z, 0.0, 0.0, 0.0])
    }
}

/// Rejects NaN/inf and values not > 0, naming the field.
pub(crate) fn check_positive(name: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() || v <= 0.0 {
        return Err(format!("{name}: expected a finite value > 0, got {v}"));
    }
    Ok(())
}

pub(crate) fn check_finite(name: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{name}: expected a finite value, got {v}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_tmp(name: &str, text: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("dlpm-geom-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn geometry_round_trips_through_json_and_toml_files() {
        let g = Geometry::reference();
        let pj = write_tmp("g.json", &serde_json::to_string(&g).unwrap());
        assert_eq!(Geometry::from_file(&pj).unwrap(), g);
        let pt = write_tmp("g.toml", &toml::to_string(&g).unwrap());
        assert_eq!(Geometry::from_file(&pt).unwrap(), g);
        let _ = (std::fs::remove_file(pj), std::fs::remove_file(pt));
    }

    #[test]
    fn unknown_keys_and_bad_values_in_a_file_are_rejected_naming_the_field() {
        let mut v = serde_json::to_value(Geometry::reference()).unwrap();
        v["stroke"]["max_gap_mm"] = serde_json::json!(3.0);
        let pu = write_tmp("u.json", &v.to_string());
        let e = Geometry::from_file(&pu).unwrap_err();
        assert!(e.contains("max_gap_mm"), "{e}");
        let mut v = serde_json::to_value(Geometry::reference()).unwrap();
        v["coils"]["coils"][4]["height_m"] = serde_json::json!(0.0);
        let pb = write_tmp("b.json", &v.to_string());
        let e = Geometry::from_file(&pb).unwrap_err();
        assert!(e.contains("coils.coils[4].height_m"), "{e}");
        let _ = (std::fs::remove_file(pu), std::fs::remove_file(pb));
    }

    #[test]
    fn pose_parsing_rejects_nan_and_wrong_length() {
        assert!(Pose::parse("0,0,nan,0,0,0").unwrap_err().contains("pose.z"));
        assert!(Pose::parse("0,0,0").unwrap_err().contains("expected 6"));
        let p = Pose::parse("0.1, -0.2, 0.008, 1e-3, 0, 0").unwrap();
        assert_eq!(p.to_array(), [0.1, -0.2, 0.008, 1e-3, 0.0, 0.0]);
    }

    #[test]
    fn rotation_is_rz_ry_rx_and_orthonormal() {
        let p = Pose::from_array([0.0, 0.0, 0.0, 0.01, -0.02, 0.03]);
        let r = p.rotation();
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-14);
        // small angles: R ≈ I + skew(θ)
        assert!(
            (r[(2, 1)] - 0.01).abs() < 1e-3
                && (r[(0, 2)] + 0.02).abs() < 1e-3
                && (r[(1, 0)] - 0.03).abs() < 1e-3
        );
    }
}
