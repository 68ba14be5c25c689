//! The metrology frame on its air mounts (paper Sec. II-A: "the metrology frame rests upon four
//! air-mounts, which act as low-pass filters, thereby suppressing the influence of floor
//! vibrations on the measurement system"): the frame, which carries the interferometers, moves
//! against the stator, which stands on the concrete base, at the mounts' natural frequencies.
//!
//! Model: each of the offset's four coordinates (the translation d_x, d_y, d_z and the yaw γ of
//! the metrology frame in the stator frame, docs/design.md §3.7) sways sinusoidally about its
//! constant value at the mount's natural frequency in that direction, with a phase drawn from
//! the seed. A lightly damped mount driven by broadband floor motion responds mostly at its
//! resonance, so one sinusoid per direction is the dominant part of the sway; its amplitude is
//! that of floor velocity of a few µm/s at 1–3 Hz amplified by the mount's quality factor.
//! The offset is then a pure function of time, like the noise (`rng::CounterNormal`): restoring
//! a state restores it.
//!
//! Not modelled: the frame's rocking (tilts about x and y; the offset of the plant has no
//! tilts) and the frame's own structural modes.

use crate::metrology::estimation::MetrologyOffset;
use crate::rng::CounterNormal;
use serde::{Deserialize, Serialize};

/// Stream of the sway's phases under the seed (ASCII "airmount").
const PHASE_STREAM: u64 = 0x6169_726d_6f75_6e74;

/// The sway of the metrology frame on its mounts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrameSuspension {
    /// Amplitude of the sway in x and y and of the heave in z, m (0: the frame stands still).
    pub amplitude_m: [f64; 3],
    /// Amplitude of the yaw about z, rad.
    pub amplitude_rad: f64,
    /// The mounts' natural frequencies in x, y, z and yaw, Hz.
    pub frequency_hz: [f64; 4],
}

impl Default for FrameSuspension {
    fn default() -> Self {
        FrameSuspension::still()
    }
}

impl FrameSuspension {
    /// A frame that does not move.
    pub fn still() -> Self {
        FrameSuspension {
            amplitude_m: [0.0; 3],
            amplitude_rad: 0.0,
            frequency_hz: Self::TYPICAL_FREQUENCY_HZ,
        }
    }

    /// Air mounts of 1–3 Hz: lower horizontally than vertically (a pneumatic isolator's
    /// horizontal stiffness is its pendulum's and the diaphragm's shear, below the vertical
    /// gas spring's).
    pub const TYPICAL_FREQUENCY_HZ: [f64; 4] = [1.5, 1.7, 2.5, 2.0];

    /// 1 µm in x, y and z and 2 µrad in yaw (1 µm over the frame's half-width of about 0.5 m):
    /// floor velocity of a few µm/s at 1–3 Hz (a ground floor's level, e.g. the VC-B vibration
    /// criterion's 25 µm/s is an upper bound) is 0.2–0.5 µm, which a mount of quality factor
    /// 3–5 amplifies at its resonance.
    pub fn typical() -> Self {
        FrameSuspension {
            amplitude_m: [1e-6; 3],
            amplitude_rad: 2e-6,
            frequency_hz: Self::TYPICAL_FREQUENCY_HZ,
        }
    }

    /// Whether the frame moves at all.
    pub fn moves(&self) -> bool {
        self.amplitude_m.iter().any(|&a| a != 0.0) || self.amplitude_rad != 0.0
    }

    /// The amplitudes × k (a robustness sweep's scale, `plant::Realism::scaled`).
    pub fn scaled(&self, k: f64) -> Self {
        FrameSuspension {
            amplitude_m: self.amplitude_m.map(|a| a * k),
            amplitude_rad: self.amplitude_rad * k,
            frequency_hz: self.frequency_hz,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        if self
            .amplitude_m
            .iter()
            .chain([&self.amplitude_rad])
            .any(|a| !(a.is_finite() && *a >= 0.0))
        {
            return Err(format!(
                "realism.frame_suspension: expected finite amplitudes >= 0, got {:?} m and {} rad",
                self.amplitude_m, self.amplitude_rad
            ));
        }
        if self
            .frequency_hz
            .iter()
            .any(|f| !(f.is_finite() && *f > 0.0))
        {
            return Err(format!(
                "realism.frame_suspension.frequency_hz: expected finite frequencies > 0, got {:?}",
                self.frequency_hz
            ));
        }
        Ok(())
    }

    /// The offset at time `t_s` (s from the start): `mean` with the sway of seed `seed` added.
    pub fn offset_at(&self, mean: &MetrologyOffset, seed: u64, t_s: f64) -> MetrologyOffset {
        if !self.moves() {
            return *mean;
        }
        let phases = CounterNormal::new(seed, PHASE_STREAM);
        let tau = 2.0 * std::f64::consts::PI;
        let sway = |j: usize, a: f64| {
            // the phase, uniform in [0, 2π)
            a * (tau * (self.frequency_hz[j] * t_s + phases.uniform(j as u64))).sin()
        };
        let d = mean.translation_m;
        MetrologyOffset {
            translation_m: std::array::from_fn(|j| d[j] + sway(j, self.amplitude_m[j])),
            rotation_z_rad: mean.rotation_z_rad + sway(3, self.amplitude_rad),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_sways_at_its_frequencies_with_its_amplitudes_and_a_still_one_does_not() {
        let mean = MetrologyOffset {
            translation_m: [100e-6, 100e-6, 20e-6],
            rotation_z_rad: 50e-6,
        };
        let s = FrameSuspension::typical();
        let samples: Vec<MetrologyOffset> = (0..20_000)
            .map(|n| s.offset_at(&mean, 1, n as f64 * 1e-4))
            .collect();
        // over 2 s every coordinate sweeps its full amplitude about the mean
        for j in 0..3 {
            let v: Vec<f64> = samples
                .iter()
                .map(|o| o.translation_m[j] - mean.translation_m[j])
                .collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            assert!(
                (hi - 1e-6).abs() < 1e-9 && (lo + 1e-6).abs() < 1e-9,
                "{j}: {lo} {hi}"
            );
        }
        // periodic with 1/f: x after 1/1.5 s is where it was
        let p = 1.0 / 1.5;
        let (a, b) = (s.offset_at(&mean, 1, 0.3), s.offset_at(&mean, 1, 0.3 + p));
        assert!((a.translation_m[0] - b.translation_m[0]).abs() < 1e-15);
        // other seeds, other phases
        assert_ne!(s.offset_at(&mean, 2, 0.3), a);
        assert_eq!(FrameSuspension::still().offset_at(&mean, 1, 0.3), mean);
        assert!(
            FrameSuspension::typical()
                .scaled(0.0)
                .offset_at(&mean, 1, 0.3)
                == mean
        );
    }
}
