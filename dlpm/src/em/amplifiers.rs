//! The 40 single-phase current amplifiers behind their 4:1 multiplexers (paper Sec. II-A: "to
//! each amplifier, four different coils are connected via a multiplexer ... a switching
//! mechanism selects the closest coil"): the current the selected coil carries for the
//! controller's set-point (docs/design.md §3.7).
//!
//! - **Current loop**: first order, bandwidth f_a (0 = ideal: the coil carries its set-point at
//!   once). Over a step with the set-point i_c held, i(τ) = i_c + (i_0 − i_c)·e^{−2π f_a τ}.
//! - **Multiplexer**: when the selection of an amplifier changes, its switch breaks the old coil
//!   before it makes the new one (two coils of one amplifier are never connected together): for
//!   the dead time t_m the amplifier drives no coil, and then the new coil's current rises from
//!   zero through the current loop, as in a coil that carried none. The controller is not told:
//!   its commutation assumes the coil carries what it asked for. t_m = 0 is an instantaneous
//!   switch, after which the new coil's current still starts from zero.
//!
//! - **Current noise**: white, σ_i RMS per amplifier and 0.1 ms sample (the controller's), on
//!   the set-point the loop follows: the noise of the current measurement and the DAC that a
//!   current loop cannot tell from the set-point. Deviate 40·n + k of its own stream for
//!   amplifier k in sample n, the plant's sensor sample of the step's start
//!   (`Sensors::sample_at`, the clock of all its noise): a pure function of time, held over a
//!   step.
//!
//! The mechanics see each coil's step average (which makes the impulse of the step exact), the
//! next step starts from the current at its end.

use crate::rng::CounterNormal;
use serde::{Deserialize, Serialize};

/// The amplifiers' model errors, from the plant's realism.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Amplifiers {
    /// f_a, Hz; 0 = ideal.
    pub bandwidth_hz: f64,
    /// t_m, s: how long an amplifier drives no coil when its selection changes.
    pub dead_time_s: f64,
    /// σ_i, A RMS per sample (0: none), and the deviates it scales.
    pub current_noise_a: f64,
    pub noise: CounterNormal,
    /// The sensor sample n of the step's start, which numbers its deviates.
    pub sample: u64,
}

/// What the multiplexers remember between steps (part of the plant's FMU state).
#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiplexerState {
    /// The selection of the last step, quadrant 1..4 per amplifier (empty before the first
    /// step: the initial selection is made before the start).
    pub sel: Vec<i32>,
    /// Per amplifier, the time its switch makes the newly selected coil, s (before the start:
    /// connected).
    pub connects_at_s: Vec<f64>,
}

impl Clone for MultiplexerState {
    fn clone(&self) -> Self {
        MultiplexerState {
            sel: self.sel.clone(),
            connects_at_s: self.connects_at_s.clone(),
        }
    }

    /// Into the buffers already there: the plant's step copies the state without allocating.
    fn clone_from(&mut self, source: &Self) {
        self.sel.clone_from(&source.sel);
        self.connects_at_s.clone_from(&source.connects_at_s);
    }
}

impl Amplifiers {
    /// One step `(t0, h)`, [t0, t0 + h] in s, with the set-points `set_a` and the selection `sel` held:
    /// `currents_a` (what each coil carries at t0, A) becomes the currents at t0 + h, and
    /// `avg_a` receives each coil's average current over the step, A. `mux` is updated with the
    /// switches `sel` makes.
    pub fn step(
        &self,
        mux: &mut MultiplexerState,
        currents_a: &mut [f64],
        set_a: &[f64],
        sel: &[i32],
        (t0, h): (f64, f64),
        avg_a: &mut [f64],
    ) {
        let n = currents_a.len();
        if mux.connects_at_s.len() != n {
            mux.connects_at_s = vec![f64::NEG_INFINITY; n];
        }
        if mux.sel.len() == n {
            for k in 0..n {
                if sel[k] != mux.sel[k] {
                    // the old coil is broken off: the new one carries no current yet
                    currents_a[k] = 0.0;
                    mux.connects_at_s[k] = t0 + self.dead_time_s;
                }
            }
        }
        mux.sel.clear();
        mux.sel.extend_from_slice(sel);
        let whole = self.weights(h);
        let first = self.sample.wrapping_mul(n as u64);
        for k in 0..n {
            let mut ic = set_a[k];
            if self.current_noise_a > 0.0 {
                ic += self.current_noise_a * self.noise.normal(first.wrapping_add(k as u64));
            }
            let i0 = currents_a[k];
            // the part of the step before the switch makes the coil carries nothing
            let dead = (mux.connects_at_s[k] - t0).clamp(0.0, h);
            if dead < h {
                // live / h is exactly 1 for a connected coil
                let live = h - dead;
                let (decay, avg) = if dead == 0.0 {
                    whole
                } else {
                    self.weights(live)
                };
                avg_a[k] = (ic + (i0 - ic) * avg) * (live / h);
                currents_a[k] = ic + (i0 - ic) * decay;
            } else {
                avg_a[k] = 0.0;
                currents_a[k] = 0.0;
            }
        }
    }

    /// Weights of (i_0 − i_c) in the current after `span` s and in its average over `span`:
    /// (e^{−a}, (1 − e^{−a})/a) with a = 2π f_a·span; ideal amplifiers (0, 0).
    fn weights(&self, span: f64) -> (f64, f64) {
        if self.bandwidth_hz > 0.0 {
            let a = 2.0 * std::f64::consts::PI * self.bandwidth_hz * span;
            // (1 − e^{−a})/a without cancellation for small a
            let avg = if a < 1e-6 {
                1.0 - 0.5 * a
            } else {
                -(-a).exp_m1() / a
            };
            ((-a).exp(), avg)
        } else {
            (0.0, 0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(amp: Amplifiers, sels: &[i32], h: f64) -> Vec<(f64, f64)> {
        let mut mux = MultiplexerState::default();
        let mut i = [0.0];
        let mut avg = [0.0];
        let mut out = Vec::new();
        for (n, &s) in sels.iter().enumerate() {
            amp.step(&mut mux, &mut i, &[1.0], &[s], (n as f64 * h, h), &mut avg);
            out.push((avg[0], i[0]));
        }
        out
    }

    #[test]
    fn a_switch_leaves_the_amplifier_without_a_coil_for_the_dead_time() {
        let amp = Amplifiers {
            bandwidth_hz: 0.0,
            dead_time_s: 2.5e-4,
            current_noise_a: 0.0,
            noise: CounterNormal::new(1, 2),
            sample: 0,
        };
        let h = 1e-4;
        let r = run(amp, &[1, 1, 2, 2, 2, 2], h);
        // before the switch the ideal amplifier follows at once
        assert_eq!(r[0], (1.0, 1.0));
        assert_eq!(r[1], (1.0, 1.0));
        // dead over [0.2, 0.45] ms: two whole steps, then half of the third
        assert_eq!(r[2], (0.0, 0.0));
        assert_eq!(r[3], (0.0, 0.0));
        assert!((r[4].0 - 0.5).abs() < 1e-9, "{:?}", r[4]);
        assert_eq!(r[5], (1.0, 1.0));
    }

    /// σ_i per sample and amplifier, white, a function of the sample alone: two steps of half
    /// a sample carry the same deviate, the next sample another.
    #[test]
    fn the_current_noise_is_white_per_sample_with_its_rms() {
        let amp = Amplifiers {
            bandwidth_hz: 0.0,
            dead_time_s: 0.0,
            current_noise_a: 2e-3,
            noise: CounterNormal::new(1, 2),
            sample: 0,
        };
        let (n, h) = (2, 1e-4);
        // the plant's numbering of a step's sensor sample
        let at = |t: f64| Amplifiers {
            sample: crate::rng::sample_index(t, h),
            ..amp
        };
        let mut mux = MultiplexerState::default();
        let (mut i, mut avg) = (vec![0.0; n], vec![0.0; n]);
        let mut e = Vec::new();
        for s in 0..20_000 {
            at(s as f64 * h).step(
                &mut mux,
                &mut i,
                &[1.0, -1.0],
                &[1, 1],
                (s as f64 * h, h),
                &mut avg,
            );
            e.push([avg[0] - 1.0, avg[1] + 1.0]);
        }
        let rms = |j: usize| (e.iter().map(|v| v[j] * v[j]).sum::<f64>() / e.len() as f64).sqrt();
        let lag1 = e.windows(2).map(|w| w[0][0] * w[1][0]).sum::<f64>() / e.len() as f64;
        let cross = e.iter().map(|v| v[0] * v[1]).sum::<f64>() / e.len() as f64;
        println!(
            "rms {:.4e} {:.4e} A, lag-1 and cross correlation {:.3} {:.3}",
            rms(0),
            rms(1),
            lag1 / 4e-6,
            cross / 4e-6
        );
        for j in 0..n {
            assert!((rms(j) / 2e-3 - 1.0).abs() < 0.03, "rms {}", rms(j));
        }
        assert!((lag1 / 4e-6).abs() < 0.03 && (cross / 4e-6).abs() < 0.03);
        // half-sample steps within sample 7 carry its deviate twice
        let t = 7.0 * h;
        at(t).step(
            &mut mux,
            &mut i,
            &[1.0, -1.0],
            &[1, 1],
            (t, h / 2.0),
            &mut avg,
        );
        let a = avg[0];
        at(t + h / 2.0).step(
            &mut mux,
            &mut i,
            &[1.0, -1.0],
            &[1, 1],
            (t + h / 2.0, h / 2.0),
            &mut avg,
        );
        assert_eq!(avg[0], a);
        assert_eq!(a - 1.0, e[7][0]);
    }

    #[test]
    fn without_a_switch_the_current_loop_is_first_order_and_a_new_coil_starts_from_zero() {
        let amp = Amplifiers {
            bandwidth_hz: 5000.0,
            dead_time_s: 0.0,
            current_noise_a: 0.0,
            noise: CounterNormal::new(1, 2),
            sample: 0,
        };
        let h = 1e-4;
        let r = run(amp, &[1, 1, 3], h);
        let w = 2.0 * std::f64::consts::PI * 5000.0;
        let end1 = 1.0 - (-w * h).exp();
        assert!((r[0].1 - end1).abs() < 1e-15);
        // the average of 1 − e^{−wτ} over the step
        let avg1 = 1.0 - (1.0 - (-w * h).exp()) / (w * h);
        assert!((r[0].0 - avg1).abs() < 1e-15);
        assert!(r[1].1 > end1);
        // switched: starts again from zero although the old coil carried nearly 1 A
        assert!((r[2].1 - end1).abs() < 1e-15 && (r[2].0 - avg1).abs() < 1e-15);
    }
}
