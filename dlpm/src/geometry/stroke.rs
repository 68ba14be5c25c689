//! The stroke: the range of plate poses q_r (4) the design supports, in which the switching
//! rule gives one active copy of every amplifier's coil under the plate's 350 mm window and the
//! rank condition of eq. (6) holds (checked by `dlpm coupling --rank-map`).

use super::{check_positive, Pose};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stroke {
    /// |x|, |y| of the centre of mass ≤ this (m). The active window (±175 mm around the
    /// plate) must stay inside the ±350 mm stator, and ties of the switching rule at exactly
    /// ±175 mm are avoided.
    pub xy_half_range_m: f64,
    /// Air gap between the magnets' bottom faces and the coils' top (z = 0) at zero tilt (m).
    pub nominal_gap_m: f64,
    pub min_gap_m: f64,
    pub max_gap_m: f64,
    /// |χ|, |ψ| ≤ this (rad).
    pub max_tilt_rad: f64,
    /// |ζ| ≤ this (rad).
    pub max_rz_rad: f64,
}

impl Stroke {
    pub fn reference() -> Self {
        Stroke {
            xy_half_range_m: 0.170,
            nominal_gap_m: 0.001,
            min_gap_m: 0.0005,
            max_gap_m: 0.003,
            max_tilt_rad: 1e-3,
            max_rz_rad: 10e-3,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        check_positive("stroke.xy_half_range_m", self.xy_half_range_m)?;
        check_positive("stroke.nominal_gap_m", self.nominal_gap_m)?;
        check_positive("stroke.min_gap_m", self.min_gap_m)?;
        check_positive("stroke.max_gap_m", self.max_gap_m)?;
        check_positive("stroke.max_tilt_rad", self.max_tilt_rad)?;
        check_positive("stroke.max_rz_rad", self.max_rz_rad)?;
        if !(self.min_gap_m <= self.nominal_gap_m && self.nominal_gap_m <= self.max_gap_m) {
            return Err(format!(
                "stroke.nominal_gap_m: expected within [min_gap_m, max_gap_m] = [{}, {}], got {}",
                self.min_gap_m, self.max_gap_m, self.nominal_gap_m
            ));
        }
        Ok(())
    }

    /// Whether a pose is inside the stroke; `com_height_m` is the centre of mass above the
    /// magnets' bottom faces (from `MagnetPlate::mass_properties`). Err names the violated limit.
    pub fn check(&self, pose: &Pose, com_height_m: f64) -> Result<(), String> {
        let gap = pose.z_m - com_height_m;
        let checks = [
            ("x_m", pose.x_m.abs() <= self.xy_half_range_m, pose.x_m),
            ("y_m", pose.y_m.abs() <= self.xy_half_range_m, pose.y_m),
            ("gap", gap >= self.min_gap_m && gap <= self.max_gap_m, gap),
            (
                "rx_rad",
                pose.rx_rad.abs() <= self.max_tilt_rad,
                pose.rx_rad,
            ),
            (
                "ry_rad",
                pose.ry_rad.abs() <= self.max_tilt_rad,
                pose.ry_rad,
            ),
            ("rz_rad", pose.rz_rad.abs() <= self.max_rz_rad, pose.rz_rad),
        ];
        for (name, ok, v) in checks {
            if !ok || !v.is_finite() {
                return Err(format!("pose.{name}: outside the stroke {self:?}, got {v}"));
            }
        }
        Ok(())
    }
}
