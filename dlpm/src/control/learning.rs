//! Learned feedforward by iterative learning control (ILC) for a repeated motion
//! (docs/controller.md §9; no equation of the paper: its motion experiment, Section IV-B, uses
//! the feedforward m·r̈ only).
//!
//! The motion experiment meets the same position-dependent force ripple on every run (the
//! true Γ of the scattered magnets against the controller's nominal Γ̂, docs/design.md §3.7), so a
//! time-indexed wrench f(t) learned over a few trials removes what the 9.5 Hz loops cannot.
//! The update law is the robust model-inverse ILC of Bristow, Tharayil and Alleyne ("A survey
//! of iterative learning control", IEEE Control Syst. Mag. 26(3), 2006):
//!
//! ```text
//! f_{j+1} = Q( f_j + α · L e_j ),   L = (P̂ S)^{-1} = P̂^{-1} + C
//! ```
//!
//! with e_j = r − q̂ of trial j (m, rad), P̂ = e^{−sτ}/(m s²) (1/(I s²) for rotations) the
//! rigid-body model the feedback is designed on, τ the lead the feedforward already
//! compensates (`feedback::FEEDFORWARD_LEAD_SAMPLES`), and C e_j the feedback output u_fb,j
//! recorded in the trial, so that L e_j = m·ë_j(t + τ) + u_fb,j(t) (central second
//! difference). Q is a zero-phase Butterworth low-pass (applied forward and backward).
//!
//! Convergence (same derivation as the survey's robust monotonic condition): with the true
//! plant P = P̂·Δ, 1 − L P S = (1 − Δ) S, so the error of a frequency that Q passes shrinks per
//! trial by |Q|·|1 − α + α(1 − Δ)S|. For α = 1 and Δ = e^{−jωδ} (a delay δ the model does not
//! have: the 5 kHz current loop's 32 µs, or the whole 182 µs if τ were left out) that is
//! |1 − e^{−jωδ}|·|S| ≤ ωδ·|S|_max: at the 30 Hz default cut-off 0.006 (0.034 without τ) times
//! |S| ≤ 1.7. Delay does not matter at the cut-off; the flexible modes (226.5 Hz and up, where
//! Δ is far from 1) are where Q must be small: |Q(226.5 Hz)| = 3·10⁻⁴ for order 2 at 30 Hz.
//!
//! Units: SI; the wrench is [Fx Fy Fz τx τy τz] in N and N·m, in the controller's DOF order
//! and frame (metrology, the frame of q̂ and Ŵ), added to Ŵ.

use serde::{Deserialize, Serialize};

/// A time-indexed feedforward wrench, added to the controller's Ŵ (`learned_ff` of
/// `ControllerConfig`). Sample n is at t_move + `t_first_after_move_s` + n·`ts_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedFeedforward {
    /// Sample time, s: must equal the controller's T_s.
    pub ts_s: f64,
    /// Time of the first sample relative to the start of the move t_move, s (negative: before
    /// it), so that a feedforward learned with one t_move applies to a run with another.
    pub t_first_after_move_s: f64,
    /// Per sample [Fx Fy Fz τx τy τz], N and N·m.
    pub wrench: Vec<[f64; 6]>,
}

impl LearnedFeedforward {
    /// Checks it against the controller's sample time `ts_s`; errors name the key.
    pub fn validate(&self, ts_s: f64) -> Result<(), String> {
        let tol = 1e-9 * ts_s.abs();
        if !(self.ts_s.is_finite() && (self.ts_s - ts_s).abs() <= tol) {
            return Err(format!(
                "config key learned_ff.ts_s: expected the controller's sample time {ts_s} s, got {}",
                self.ts_s
            ));
        }
        if !self.t_first_after_move_s.is_finite() {
            return Err(format!(
                "config key learned_ff.t_first_after_move_s: expected a finite time (s), got {}",
                self.t_first_after_move_s
            ));
        }
        if self.wrench.is_empty() {
            return Err(
                "config key learned_ff.wrench: expected at least one sample, got none".into(),
            );
        }
        if let Some((n, w)) = self
            .wrench
            .iter()
            .enumerate()
            .find(|(_, w)| w.iter().any(|v| !v.is_finite()))
        {
            return Err(format!(
                "config key learned_ff.wrench[{n}]: expected finite values (N, N·m), got {w:?}"
            ));
        }
        Ok(())
    }

    /// The wrench at `t_since_move_s` = t − t_move (s): zero before the first sample, the
    /// nearest sample inside, the last sample held after the end (there the integrators no
    /// longer carry the difference of the force errors at the end and start positions).
    #[inline]
    pub fn at(&self, t_since_move_s: f64) -> [f64; 6] {
        let x = ((t_since_move_s - self.t_first_after_move_s) / self.ts_s).round();
        if x.is_nan() || x < 0.0 || self.wrench.is_empty() {
            return [0.0; 6];
        }
        let n = (x as usize).min(self.wrench.len() - 1);
        self.wrench[n]
    }

    /// Duration covered by the samples, s.
    pub fn duration_s(&self) -> f64 {
        self.wrench.len() as f64 * self.ts_s
    }
}

/// One biquad [b0, b1, b2, a1, a2] (a0 = 1) in direct form II transposed.
type Section = [f64; 5];

/// Q: a Butterworth low-pass applied forward and backward, so zero phase, |Q| = |H|², and unit
/// DC gain.
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroPhaseLowPass {
    sections: Vec<Section>,
    cutoff_hz: f64,
    ts_s: f64,
}

impl ZeroPhaseLowPass {
    /// Butterworth of even `order` (2, 4, …) with −3 dB (single pass) at `cutoff_hz`, by the
    /// bilinear transform prewarped at the cut-off.
    pub fn butterworth(order: usize, cutoff_hz: f64, ts_s: f64) -> Result<Self, String> {
        if !(ts_s.is_finite() && ts_s > 0.0) {
            return Err(format!("ILC filter ts_s: expected > 0 s, got {ts_s}"));
        }
        let nyquist = 0.5 / ts_s;
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < nyquist) {
            return Err(format!(
                "ILC cutoff: expected in (0, {nyquist}) Hz (below Nyquist), got {cutoff_hz}"
            ));
        }
        if order == 0 || !order.is_multiple_of(2) || order > 16 {
            return Err(format!(
                "ILC filter order: expected an even number in 2..=16, got {order}"
            ));
        }
        let k = (std::f64::consts::PI * cutoff_hz * ts_s).tan();
        let sections = (1..=order / 2)
            .map(|s| {
                // pole pair at angle θ from the negative real axis: s² + 2cos θ s + 1
                let theta = std::f64::consts::PI * (2 * s - 1) as f64 / (2 * order) as f64;
                let c = 2.0 * theta.cos();
                let d = 1.0 + c * k + k * k;
                let b0 = k * k / d;
                [
                    b0,
                    2.0 * b0,
                    b0,
                    2.0 * (k * k - 1.0) / d,
                    (1.0 - c * k + k * k) / d,
                ]
            })
            .collect();
        Ok(ZeroPhaseLowPass {
            sections,
            cutoff_hz,
            ts_s,
        })
    }

    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// |Q(j2πf)| = |H(e^{j2πf T_s})|² (real and ≥ 0: no phase).
    pub fn gain(&self, f_hz: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f_hz * self.ts_s;
        let z1 = nalgebra::Complex::new(w.cos(), -w.sin());
        let z2 = z1 * z1;
        self.sections
            .iter()
            .map(|[b0, b1, b2, a1, a2]| {
                ((z2 * *b2 + z1 * *b1 + *b0) / (z2 * *a2 + z1 * *a1 + 1.0)).norm_sqr()
            })
            .product()
    }

    /// Filters `x` in place, forward then backward. The signal is taken as constant beyond
    /// its ends, at its mean over one period of the cut-off at each end (not the end sample:
    /// in m·ë that is mostly differentiated noise, ≈ 0.6 N per sample): the forward pass starts
    /// in the steady state of the first mean, the end is padded with the last one long enough
    /// for the transients to die out — what the controller does with a learned wrench after
    /// its last sample (it holds it).
    pub fn filtfilt(&self, x: &mut Vec<f64>) {
        let n = x.len();
        if n == 0 {
            return;
        }
        let edge = ((1.0 / (self.cutoff_hz * self.ts_s)).round() as usize).clamp(1, n);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (first, last) = (mean(&x[..edge]), mean(&x[n - edge..]));
        let pad = (5.0 / (self.cutoff_hz * self.ts_s)).ceil() as usize * self.sections.len();
        x.resize(n + pad, last);
        for s in &self.sections {
            run_section(s, first, x.iter_mut());
        }
        let end = x[n + pad - 1];
        for s in &self.sections {
            run_section(s, end, x.iter_mut().rev());
        }
        x.truncate(n);
    }
}

/// One section over the samples, starting in the steady state of the input `x0` (unit DC
/// gain: b0 + b1 + b2 = 1 + a1 + a2, so the output then equals the input).
fn run_section<'a>(c: &Section, x0: f64, xs: impl Iterator<Item = &'a mut f64>) {
    let [b0, b1, b2, a1, a2] = *c;
    let mut z1 = (b1 + b2 - a1 - a2) * x0;
    let mut z2 = (b2 - a2) * x0;
    for v in xs {
        let x = *v;
        let y = b0 * x + z1;
        z1 = b1 * x - a1 * y + z2;
        z2 = b2 * x - a2 * y;
        *v = y;
    }
}

/// What the update law needs, its parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IlcParams {
    /// Cut-off of Q, Hz.
    pub cutoff_hz: f64,
    /// Order of the Butterworth of Q (single pass; even).
    pub order: usize,
    /// Learning gain α.
    pub gain: f64,
    /// τ of P̂ in samples: m·ë is taken this far ahead.
    pub lead_samples: f64,
    /// The learned wrench is held constant over this last part of the window, s (see
    /// [`TAIL_HOLD_DEFAULT_S`]).
    pub tail_hold_s: f64,
}

/// Default tail hold, s. What the wrench does in the last ~0.1 s of a trial shows in e only
/// after the trial has ended (the loop's response to a force step peaks ≈ 65 ms later), so
/// the update cannot see it and it drifts from trial to trial: measured, a 20 mN step in the
/// last 50 ms that left 1.5 µm after the window in a longer run. Holding the wrench over the
/// last 0.2 s (the plate is at rest there: the default window ends 1 s after the move) keeps
/// every change the update makes observable inside the trial.
pub const TAIL_HOLD_DEFAULT_S: f64 = 0.2;

/// Default cut-off of Q, Hz: 3× the 9.5 Hz crossover (so what the loops leave, up to the
/// jerk and snap content of the move, is learned; the ripple is at 0.6–2.5 Hz) and 7.5×
/// below the first flexible mode at 226.5 Hz, where the rigid-body model stops being right.
pub const CUTOFF_DEFAULT_HZ: f64 = 30.0;
/// Default learning gain α = 1: the model inverse is exact to the delay's few per cent below
/// the cut-off, so one trial nearly removes the repeatable error; α < 1 only slows it
/// (trial-to-trial noise is not an issue here: the machine's noise is sub-nm).
pub const GAIN_DEFAULT: f64 = 1.0;
/// Default order of Q's Butterworth: 2, i.e. |Q| of order 4 (forward and backward).
pub const ORDER_DEFAULT: usize = 2;

/// Samples at the start of the window over which the feedback's output at rest (the
/// integrators' hold of the start position's force error) is averaged: 10 ms, inside the
/// lead-in where e ≈ 0.
pub const BASELINE_SAMPLES: usize = 100;

/// One trial's record over the learning window: sample n at t_move + `t_first_after_move_s`
/// + n·`ts_s`.
#[derive(Clone, Debug, Default)]
pub struct TrialRecord {
    pub ts_s: f64,
    pub t_first_after_move_s: f64,
    /// e = r − q̂ per sample, m and rad.
    pub error: Vec<[f64; 6]>,
    /// The feedback's output u_fb = C e per sample, N and N·m.
    pub feedback: Vec<[f64; 6]>,
}

/// f_{j+1} = Q(f_j + α (m·ë_j(t + τ) + u_fb,j − u_fb,j(start))) on the trial's window, with
/// u_fb,j(start) its mean over the first [`BASELINE_SAMPLES`]; `plant_gains` =
/// [m m m I_xx I_yy I_zz] (kg, kg·m²), `previous` = f_j (None: zero).
// Index loops over the DOFs of several per-sample arrays read like the law.
#[allow(clippy::needless_range_loop)]
pub fn update(
    previous: Option<&LearnedFeedforward>,
    trial: &TrialRecord,
    plant_gains: &[f64; 6],
    p: &IlcParams,
) -> Result<LearnedFeedforward, String> {
    let n = trial.error.len();
    if n < 3 || trial.feedback.len() != n {
        return Err(format!(
            "ILC trial: expected ≥ 3 samples of error and feedback alike, got {} and {}",
            n,
            trial.feedback.len()
        ));
    }
    if !(p.gain.is_finite() && p.gain > 0.0 && p.gain <= 2.0) {
        return Err(format!("ILC gain: expected in (0, 2], got {}", p.gain));
    }
    let hold = (p.tail_hold_s / trial.ts_s).round();
    if !(hold.is_finite() && hold >= 0.0 && (hold as usize) < n) {
        return Err(format!(
            "ILC tail_hold_s: expected in [0, window) = [0, {}) s, got {}",
            n as f64 * trial.ts_s,
            p.tail_hold_s
        ));
    }
    if !(p.lead_samples.is_finite() && p.lead_samples >= 0.0) {
        return Err(format!(
            "ILC lead_samples: expected finite >= 0, got {}",
            p.lead_samples
        ));
    }
    let q = ZeroPhaseLowPass::butterworth(p.order, p.cutoff_hz, trial.ts_s)?;
    // The integrators enter the window holding the force error at the start position (a
    // constant the loop learned during the settle, ≈ 1 N in y with the §3.7 realism): that is
    // not C·e of this window's error, and learning it would apply it twice.
    let base_n = BASELINE_SAMPLES.min(n);
    let mut u_start = [0.0; 6];
    for u in &trial.feedback[..base_n] {
        for d in 0..6 {
            u_start[d] += u[d] / base_n as f64;
        }
    }
    let h2 = trial.ts_s * trial.ts_s;
    let mut out = vec![[0.0; 6]; n];
    let mut v = Vec::with_capacity(n);
    let mut acc = vec![0.0; n];
    for d in 0..6 {
        for k in 1..n - 1 {
            let e = |i: usize| trial.error[i][d];
            acc[k] = (e(k + 1) - 2.0 * e(k) + e(k - 1)) / h2;
        }
        acc[0] = acc[1];
        acc[n - 1] = acc[n - 2];
        v.clear();
        for k in 0..n {
            let ahead = (k as f64 + p.lead_samples).min((n - 1) as f64);
            let (i, frac) = (ahead.floor() as usize, ahead.fract());
            let a = if i + 1 < n {
                acc[i] * (1.0 - frac) + acc[i + 1] * frac
            } else {
                acc[n - 1]
            };
            let f_prev = previous.map_or(0.0, |f| {
                f.at(trial.t_first_after_move_s + k as f64 * trial.ts_s)[d]
            });
            let u_fb = trial.feedback[k][d] - u_start[d];
            v.push(f_prev + p.gain * (plant_gains[d] * a + u_fb));
        }
        q.filtfilt(&mut v);
        let last = n - 1 - hold as usize;
        let held = v[last];
        v[last..].iter_mut().for_each(|x| *x = held);
        for (o, x) in out.iter_mut().zip(&v) {
            o[d] = *x;
        }
    }
    let f = LearnedFeedforward {
        ts_s: trial.ts_s,
        t_first_after_move_s: trial.t_first_after_move_s,
        wrench: out,
    };
    f.validate(trial.ts_s)?;
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 1e-4;

    fn sine(f_hz: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * f_hz * k as f64 * TS).sin())
            .collect()
    }

    #[test]
    fn q_filter_is_zero_phase_with_unit_dc_gain_and_attenuates_above_cut_off() {
        let q = ZeroPhaseLowPass::butterworth(2, 30.0, TS).unwrap();
        // DC: a constant comes out unchanged, to rounding, ends included.
        let mut c = vec![0.7; 5000];
        q.filtfilt(&mut c);
        let worst = c.iter().fold(0.0f64, |a, v| a.max((v - 0.7).abs()));
        assert!(worst < 1e-12, "{worst:e}");
        // (1 + a1 + a2 ≈ 4K² ≈ 4e-4 loses 4 digits to cancellation)
        assert!((q.gain(0.0) - 1.0).abs() < 1e-9, "{}", q.gain(0.0));
        // -6 dB (|H|² = 1/2) at the cut-off, the bilinear transform prewarped there.
        assert!((q.gain(30.0) - 0.5).abs() < 1e-9, "{}", q.gain(30.0));
        // Zero phase: away from the ends a sinusoid below the cut-off comes out in phase,
        // scaled by |Q| (a one-sample lag at 10 Hz would leave 6e-3 of difference).
        let n = 40_000;
        let x = sine(10.0, n);
        let mut y = x.clone();
        q.filtfilt(&mut y);
        let g = q.gain(10.0);
        let worst = (5000..n - 5000)
            .map(|k| (y[k] - g * x[k]).abs())
            .fold(0.0, f64::max);
        println!("|Q(10 Hz)| = {g:.6}, worst |y − |Q| x| {worst:.2e}");
        assert!(worst < 1e-6, "{worst}");
        // Well above: 226.5 Hz (mode 1) down to (30/226.5)⁴ = 3.1e-4.
        let mut y = sine(226.5, n);
        q.filtfilt(&mut y);
        let peak = y[5000..n - 5000].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        println!(
            "226.5 Hz through Q: {peak:.2e} (|Q| = {:.2e})",
            q.gain(226.5)
        );
        assert!(peak < 3.5e-4 && q.gain(226.5) < 3.5e-4, "{peak}");
        assert!(ZeroPhaseLowPass::butterworth(3, 30.0, TS).is_err());
        assert!(ZeroPhaseLowPass::butterworth(2, 6000.0, TS).is_err());
    }

    fn ff() -> LearnedFeedforward {
        LearnedFeedforward {
            ts_s: TS,
            t_first_after_move_s: -0.01,
            wrench: (0..200).map(|n| [n as f64 + 1.0; 6]).collect(),
        }
    }

    #[test]
    fn learned_wrench_is_zero_before_sampled_inside_and_held_after_the_end() {
        let f = ff();
        assert_eq!(f.at(-0.02), [0.0; 6]);
        assert_eq!(f.at(-0.01 - 0.6 * TS), [0.0; 6]);
        assert_eq!(f.at(-0.01 - 0.4 * TS), [1.0; 6], "rounds to sample 0");
        assert_eq!(f.at(-0.01 + 37.0 * TS), [38.0; 6]);
        assert_eq!(f.at(-0.01 + 37.4 * TS), [38.0; 6]);
        assert_eq!(f.at(-0.01 + 199.0 * TS), [200.0; 6]);
        assert_eq!(f.at(5.0), [200.0; 6], "the last sample held");
        assert_eq!(f.at(f64::NAN), [0.0; 6]);
    }

    #[test]
    fn a_learned_wrench_of_another_sample_time_or_with_nan_is_refused_naming_the_key() {
        let mut f = ff();
        f.validate(TS).unwrap();
        f.ts_s = 2e-4;
        let e = f.validate(TS).unwrap_err();
        assert!(e.contains("learned_ff.ts_s") && e.contains("0.0002"), "{e}");
        let mut f = ff();
        f.wrench[17][4] = f64::NAN;
        let e = f.validate(TS).unwrap_err();
        assert!(
            e.contains("learned_ff.wrench[17]") && e.contains("NaN"),
            "{e}"
        );
        let mut f = ff();
        f.wrench.clear();
        assert!(f.validate(TS).unwrap_err().contains("learned_ff.wrench"));
        let mut f = ff();
        f.t_first_after_move_s = f64::INFINITY;
        assert!(f
            .validate(TS)
            .unwrap_err()
            .contains("learned_ff.t_first_after_move_s"));
    }

    /// The law on a plant that is exactly its model (a double integrator m q̈ = f + u_fb +
    /// ripple under a PD loop, same delay as the model): the error shrinks by far more than
    /// the loop's own rejection in one trial and keeps shrinking.
    #[test]
    fn model_inverse_update_removes_a_repeatable_force_error_on_its_own_model() {
        let m = 8.5;
        let n = 25_000;
        // A move's worth of force error: ripple at 1.5 Hz under a sin² envelope over
        // 0.3–1.7 s and a step of 0.2 N (another force error at the end position), the
        // window at rest at both ends as in a trial.
        let ripple = |k: usize| {
            let t = k as f64 * TS;
            let u = ((t - 0.3) / 1.4).clamp(0.0, 1.0);
            let env = (std::f64::consts::PI * u).sin().powi(2);
            let step = 0.2 * (3.0 * u * u - 2.0 * u * u * u);
            0.5 * env * (2.0 * std::f64::consts::PI * 1.5 * t).sin() + step
        };
        // PD with a crossover near 10 Hz (k_p = m ω², k_d = 2 m ω), forward-Euler plant.
        let w = 2.0 * std::f64::consts::PI * 10.0;
        let (kp, kd) = (m * w * w, 2.0 * m * w);
        let p = IlcParams {
            cutoff_hz: 30.0,
            order: 2,
            gain: 1.0,
            // the force of sample k shows in the central ë at k + 1 (explicit Euler)
            lead_samples: 1.0,
            tail_hold_s: 0.2,
        };
        let gains = [m; 6];
        let trial = |f: Option<&LearnedFeedforward>| {
            let (mut q, mut v, mut e_prev) = (0.0, 0.0, 0.0);
            let mut rec = TrialRecord {
                ts_s: TS,
                t_first_after_move_s: 0.0,
                ..TrialRecord::default()
            };
            for k in 0..n {
                let e = -q;
                let u = kp * e + kd * (e - e_prev) / TS;
                e_prev = e;
                let ff = f.map_or(0.0, |f| f.at(k as f64 * TS)[0]);
                rec.error.push([e; 6]);
                rec.feedback.push([u; 6]);
                let a = (u + ff + ripple(k)) / m;
                q += v * TS;
                v += a * TS;
            }
            let peak = rec.error.iter().fold(0.0f64, |a, e| a.max(e[0].abs()));
            (rec, peak)
        };
        let (r0, p0) = trial(None);
        let f1 = update(None, &r0, &gains, &p).unwrap();
        let (r1, p1) = trial(Some(&f1));
        let f2 = update(Some(&f1), &r1, &gains, &p).unwrap();
        let (r2, p2) = trial(Some(&f2));
        let f3 = update(Some(&f2), &r2, &gains, &p).unwrap();
        let (_, p3) = trial(Some(&f3));
        println!("peak error per trial: {p0:.3e} {p1:.3e} {p2:.3e} {p3:.3e} m");
        // From trial 2 on it sits at the fixed point (1 − Q)·e_0 to rounding.
        let flat = |a: f64, b: f64| b <= a * (1.0 + 1e-6);
        assert!(
            p1 < p0 / 1e4 && flat(p1, p2) && flat(p2, p3),
            "{p0} {p1} {p2} {p3}"
        );
        // After the window the last sample is held: the end position's force error.
        let held = f3.at(10.0)[0];
        assert!((held + 0.2).abs() < 1e-3, "{held}");
    }
}
