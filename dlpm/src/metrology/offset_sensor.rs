//! The eddy-current sensors on the metrology frame that measure where the stator is (paper
//! Section II: the commutation needs the plate's pose in the stator frame C, the
//! interferometers give it in the metrology frame M; the rig measures the offset between the
//! two frames and combines it with q̂_r into the commutation pose).
//!
//! The reading is the offset of §3.7 as the controller's `metrology_offset` key defines it —
//! the pose of M in C, [d_x d_y d_z 0 0 γ] (m, rad) — with white noise and quantised to the
//! sensors' resolution. The plant's offset has no tilt (both frames are levelled in the model),
//! so readings 4 and 5 are noise around zero.
//!
//! Defaults (stated, not measured on the rig, which the paper does not give): 1 µm RMS noise and
//! a 2 µm resolution per translation, 2 µrad RMS and 2 µrad per rotation (an angle from two
//! sensors some 0.5 m apart). The offset itself moves only with temperature, so the controller
//! low-passes the reading (`offset_filter_s`).

use crate::metrology::estimation::MetrologyOffset;
use crate::rng::CounterNormal;
use serde::{Deserialize, Serialize};

/// Noise and resolution of the offset reading `offset_meas[1..6]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OffsetSensor {
    /// White noise per translation reading (x, y, z), m RMS.
    pub noise_rms_m: f64,
    /// White noise per rotation reading (χ, ψ, ζ), rad RMS.
    pub noise_rms_rad: f64,
    /// Quantisation step of the translation readings, m (0: none).
    pub resolution_m: f64,
    /// Quantisation step of the rotation readings, rad (0: none).
    pub resolution_rad: f64,
}

impl Default for OffsetSensor {
    fn default() -> Self {
        OffsetSensor {
            noise_rms_m: 1e-6,
            noise_rms_rad: 2e-6,
            resolution_m: 2e-6,
            resolution_rad: 2e-6,
        }
    }
}

impl OffsetSensor {
    /// An exact sensor (no noise, no quantisation).
    pub fn exact() -> Self {
        OffsetSensor {
            noise_rms_m: 0.0,
            noise_rms_rad: 0.0,
            resolution_m: 0.0,
            resolution_rad: 0.0,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        for (k, v) in [
            ("noise_rms_m", self.noise_rms_m),
            ("noise_rms_rad", self.noise_rms_rad),
            ("resolution_m", self.resolution_m),
            ("resolution_rad", self.resolution_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!(
                    "offset_sensor.{k}: expected a finite value >= 0, got {v}"
                ));
            }
        }
        Ok(())
    }

    /// The reading of sensor sample `sample` of `offset` (the true pose of M in C):
    /// [d_x d_y d_z 0 0 γ] plus noise (deviates 6·sample + j of `noise`), each rounded to the
    /// resolution. m and rad.
    pub fn read(&self, offset: &MetrologyOffset, noise: &CounterNormal, sample: u64) -> [f64; 6] {
        let first = sample.wrapping_mul(6);
        let d = offset.translation_m;
        let exact = [d[0], d[1], d[2], 0.0, 0.0, offset.rotation_z_rad];
        std::array::from_fn(|k| {
            let (sigma, lsb) = if k < 3 {
                (self.noise_rms_m, self.resolution_m)
            } else {
                (self.noise_rms_rad, self.resolution_rad)
            };
            let v = exact[k]
                + if sigma > 0.0 {
                    sigma * noise.normal(first.wrapping_add(k as u64))
                } else {
                    0.0
                };
            if lsb > 0.0 {
                (v / lsb).round() * lsb
            } else {
                v
            }
        })
    }
}

/// The offset a reading [d_x d_y d_z χ ψ γ] stands for. The tilts are dropped: the offset model
/// (`MetrologyOffset`) has none, and the plant's readings 4–5 are noise.
pub fn offset_of_reading(r: &[f64; 6]) -> MetrologyOffset {
    MetrologyOffset {
        translation_m: [r[0], r[1], r[2]],
        rotation_z_rad: r[5],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn offset() -> MetrologyOffset {
        MetrologyOffset {
            translation_m: [100e-6, 100e-6, 20e-6],
            rotation_z_rad: 50e-6,
        }
    }

    #[test]
    fn exact_sensor_reads_the_offset_and_round_trips() {
        let r = OffsetSensor::exact().read(&offset(), &CounterNormal::new(1, 0), 0);
        assert_eq!(r, [100e-6, 100e-6, 20e-6, 0.0, 0.0, 50e-6]);
        assert_eq!(offset_of_reading(&r), offset());
    }

    #[test]
    fn readings_are_quantised_with_the_stated_noise() {
        let s = OffsetSensor::default();
        let noise = CounterNormal::new(3, 0);
        let n = 20_000;
        let (mut sum, mut sq) = ([0.0; 6], [0.0; 6]);
        for sample in 0..n {
            let r = s.read(&offset(), &noise, sample);
            for k in 0..6 {
                let lsb = if k < 3 {
                    s.resolution_m
                } else {
                    s.resolution_rad
                };
                let steps = r[k] / lsb;
                assert!(
                    (steps - steps.round()).abs() < 1e-6,
                    "reading {k} not on the grid: {}",
                    r[k]
                );
                sum[k] += r[k];
                sq[k] += r[k] * r[k];
            }
        }
        let exact = [100e-6, 100e-6, 20e-6, 0.0, 0.0, 50e-6];
        for k in 0..6 {
            let mean = sum[k] / n as f64;
            let sd = (sq[k] / n as f64 - mean * mean).sqrt();
            let (sigma, lsb) = if k < 3 {
                (s.noise_rms_m, s.resolution_m)
            } else {
                (s.noise_rms_rad, s.resolution_rad)
            };
            // quantisation adds lsb²/12 to the variance and keeps the mean (dithered by the noise)
            let expect = (sigma * sigma + lsb * lsb / 12.0).sqrt();
            assert!(
                (mean - exact[k]).abs() < 4.0 * expect / (n as f64).sqrt() + 1e-12,
                "mean {k}: {mean}"
            );
            assert!(
                (sd / expect - 1.0).abs() < 0.05,
                "sd {k}: {sd} against {expect}"
            );
        }
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        let s = OffsetSensor {
            resolution_m: -1.0,
            ..OffsetSensor::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .contains("offset_sensor.resolution_m"));
    }
}
