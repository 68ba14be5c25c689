//! Fourth-order point-to-point trajectory (docs/design.md §4; paper Section IV-C, ref. [31]:
//! Lambrechts, Boerlage and Steinbuch, "Trajectory planning and feedforward design for
//! electromechanical motion systems", Control Eng. Practice 13(2), 2005).
//!
//! The profile is the time-optimal symmetric one for bounds on velocity v̂, acceleration â,
//! jerk ĵ and snap ŝ (the fourth derivative of position). Its snap is piecewise constant,
//! ±s or 0, over 15 segments whose durations are four numbers:
//!
//! ```text
//!  segment   1   2   3   4   5   6   7   8   9  10  11  12  13  14  15
//!  duration t_s t_j t_s t_a t_s t_j t_s t_v t_s t_j t_s t_a t_s t_j t_s
//!  snap     +s   0  -s   0  -s   0  +s   0  -s   0  +s   0  +s   0  -s
//! ```
//!
//! so that the peak jerk is j = s·t_s, the peak acceleration a = s·t_s·(t_s + t_j), the peak
//! velocity v = a·(2t_s + t_j + t_a) and the displacement x = v·(4t_s + 2t_j + t_a + t_v).
//! As in Lambrechts et al. the times are found one at a time, from the innermost (t_s) out,
//! each from the most restrictive bound, then rounded up to a whole number of samples T_s;
//! after each rounding the snap s is lowered so that every bound still holds, and in the last
//! step s is set so that the displacement is met exactly. Every segment boundary then falls on
//! a sample, and the bounds hold at every instant, not only at the samples.
//!
//! Units: metres and seconds (a rotation DOF uses radians in place of metres).

/// Bounds on the derivatives of the reference (all > 0): v̂ (m/s), â (m/s²), ĵ (m/s³), ŝ (m/s⁴).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bounds {
    pub v_max: f64,
    pub a_max: f64,
    pub j_max: f64,
    pub s_max: f64,
}

impl Bounds {
    /// The motion experiment's bounds (docs/design.md §4, paper Section IV-C: v̂ = 0.05 m/s,
    /// â = 1 m/s²). The paper does not give ĵ and ŝ; ours are chosen so that every one of the
    /// fifteen segments is present and lasts at least 10 ms (t_s = ĵ/ŝ = 10 ms,
    /// t_j = â/ĵ − t_s = 15 ms, t_a = v̂/â − t_s − â/ĵ = 15 ms), i.e. the reference has little
    /// content above about 100 Hz, well below the first flexible mode (226.5 Hz).
    pub const MOTION_EXPERIMENT: Bounds = Bounds {
        v_max: 0.05,
        a_max: 1.0,
        j_max: 40.0,
        s_max: 4000.0,
    };

    fn check(&self) -> Result<(), String> {
        for (name, value) in [
            ("v_max", self.v_max),
            ("a_max", self.a_max),
            ("j_max", self.j_max),
            ("s_max", self.s_max),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!(
                    "trajectory bound {name}: expected finite > 0, got {value}"
                ));
            }
        }
        Ok(())
    }
}

/// The motion experiment's move length (m): 0.1 m at 0.05 m/s takes 2.085 s, which leaves
/// standstill before and after the move within the 6 s experiments (docs/design.md §6).
pub const MOTION_EXPERIMENT_DX_M: f64 = 0.1;

/// Durations of the four kinds of segment (s), each a whole number of samples.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentTimes {
    /// Constant-snap segment (8 of them).
    pub t_s: f64,
    /// Constant-jerk segment (4 of them).
    pub t_j: f64,
    /// Constant-acceleration segment (2 of them).
    pub t_a: f64,
    /// Constant-velocity segment (1).
    pub t_v: f64,
}

/// Reference at one instant: position (m), velocity (m/s), acceleration (m/s²), jerk (m/s³),
/// snap (m/s⁴).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    pub pos: f64,
    pub vel: f64,
    pub acc: f64,
    pub jerk: f64,
    pub snap: f64,
}

/// A planned move of `dx_m` from position 0 starting at t = 0 (callers add their own start
/// position and time).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Profile {
    dx_m: f64,
    ts_s: f64,
    times: SegmentTimes,
    /// Snap magnitude actually used, s ≤ ŝ (m/s⁴).
    snap: f64,
    /// Whole samples per segment kind, [t_s, t_j, t_a, t_v] / T_s.
    samples: [u64; 4],
    /// Start time of each of the 15 segments and the end time (s).
    t_start: [f64; 16],
    /// Signed snap of segments 1..=8, in units of s.
    snap_sign: [f64; 8],
    /// State [x, v, a, j] at the start of segments 1..=8 (the first half and the cruise),
    /// for a positive move; the second half follows by symmetry.
    state: [[f64; 4]; 8],
}

/// Samples needed to cover `t` (s), rounding up; a relative 1e-9 slack keeps a time that is
/// a whole number of samples up to rounding error from gaining one extra sample.
fn samples_up(t: f64, ts: f64) -> u64 {
    let n = t / ts;
    if n <= 0.0 {
        0
    } else {
        (n * (1.0 - 1e-9)).ceil() as u64
    }
}

/// Peak jerk, acceleration, velocity and the displacement of the profile with snap `s` and
/// segment times `[t_s, t_j, t_a, t_v]` (the products in the module doc).
fn peaks(s: f64, t: [f64; 4]) -> [f64; 4] {
    let [ts, tj, ta, tv] = t;
    let j = s * ts;
    let a = j * (ts + tj);
    let v = a * (2.0 * ts + tj + ta);
    let x = v * (4.0 * ts + 2.0 * tj + ta + tv);
    [j, a, v, x]
}

/// Largest value of segment time number `k` for which `peaks(s, t)[m] ≤ bound`, the other
/// times as in `t` (each peak grows monotonically and without bound in each time). Found by
/// bisection: planning happens once per move, so robustness matters more than speed.
fn largest_time(s: f64, mut t: [f64; 4], k: usize, m: usize, bound: f64) -> f64 {
    let f = |t: &mut [f64; 4], x: f64| {
        t[k] = x;
        peaks(s, *t)[m]
    };
    // A bound met at zero up to rounding (the previous step lowered s onto it) means this
    // time is zero; without the slack it would become one spurious sample.
    if f(&mut t, 0.0) >= bound * (1.0 - 1e-9) {
        return 0.0;
    }
    let mut hi = 1e-6;
    while f(&mut t, hi) < bound {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(&mut t, mid) < bound {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl Profile {
    /// Plans a move of `dx_m` (any sign, zero allowed) sampled at `ts_s` under `bounds`.
    pub fn plan(dx_m: f64, bounds: &Bounds, ts_s: f64) -> Result<Profile, String> {
        bounds.check()?;
        if !(ts_s.is_finite() && ts_s > 0.0) {
            return Err(format!(
                "trajectory sample time ts_s: expected finite > 0, got {ts_s}"
            ));
        }
        if !dx_m.is_finite() {
            return Err(format!("trajectory move dx_m: expected finite, got {dx_m}"));
        }
        let x = dx_m.abs();
        let limits = [bounds.j_max, bounds.a_max, bounds.v_max, x];
        let mut s = bounds.s_max;
        let mut t = [0.0f64; 4];
        let mut n = [0u64; 4];
        if x > 0.0 {
            // Time k from the most restrictive of the bounds on the peaks k..=3 (jerk,
            // acceleration, velocity, displacement), rounded up; then lower s so that all of
            // those peaks respect their bounds with the rounded time.
            for k in 0..3 {
                let exact = (k..4)
                    .map(|m| largest_time(s, t, k, m, limits[m]))
                    .fold(f64::INFINITY, f64::min);
                n[k] = samples_up(exact, ts_s);
                if k == 0 {
                    n[0] = n[0].max(1);
                }
                t[k] = n[k] as f64 * ts_s;
                let p = peaks(1.0, t);
                for m in k..4 {
                    s = s.min(limits[m] / p[m]);
                }
            }
            // Cruise time, then the snap that makes the displacement exact.
            let v = peaks(s, t)[2];
            let ramps = 4.0 * t[0] + 2.0 * t[1] + t[2];
            let exact = x / v - ramps;
            n[3] = if exact > 1e-9 * ramps {
                samples_up(exact, ts_s)
            } else {
                0
            };
            loop {
                t[3] = n[3] as f64 * ts_s;
                let s_exact = x / peaks(1.0, t)[3];
                // Slack of 1e-10 for rounding: the bounds hold to that relative accuracy.
                if s_exact <= s * (1.0 + 1e-10) {
                    s = s_exact;
                    break;
                }
                n[3] += 1;
            }
        }
        let times = SegmentTimes {
            t_s: t[0],
            t_j: t[1],
            t_a: t[2],
            t_v: t[3],
        };
        let dur = [
            t[0], t[1], t[0], t[2], t[0], t[1], t[0], t[3], t[0], t[1], t[0], t[2], t[0], t[1],
            t[0],
        ];
        let nseg = [
            n[0], n[1], n[0], n[2], n[0], n[1], n[0], n[3], n[0], n[1], n[0], n[2], n[0], n[1],
            n[0],
        ];
        // First half and cruise; the rest follows by symmetry (see `at`).
        let snap_sign = [1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0, 0.0];
        // Boundaries from whole sample counts, so they are exact multiples of T_s.
        let mut t_start = [0.0; 16];
        let mut count = 0u64;
        for i in 0..15 {
            t_start[i] = count as f64 * ts_s;
            count += nseg[i];
        }
        t_start[15] = count as f64 * ts_s;
        let mut state = [[0.0; 4]; 8];
        for i in 1..8 {
            state[i] = propagate(state[i - 1], snap_sign[i - 1] * s, dur[i - 1]);
        }
        Ok(Profile {
            dx_m,
            ts_s,
            times,
            snap: s,
            samples: n,
            t_start,
            snap_sign,
            state,
        })
    }

    /// Move length (m), signed.
    pub fn dx_m(&self) -> f64 {
        self.dx_m
    }

    /// Sample time the profile was rounded to (s).
    pub fn ts_s(&self) -> f64 {
        self.ts_s
    }

    /// Segment durations (s).
    pub fn segment_times(&self) -> SegmentTimes {
        self.times
    }

    /// Segment durations in whole samples, `[t_s, t_j, t_a, t_v] / T_s`.
    pub fn segment_samples(&self) -> [u64; 4] {
        self.samples
    }

    /// Start time of each of the 15 segments, then the end time (s).
    pub fn segment_starts_s(&self) -> &[f64; 16] {
        &self.t_start
    }

    /// Total duration (s), a whole number of samples.
    pub fn duration_s(&self) -> f64 {
        self.t_start[15]
    }

    /// Number of samples of the move: the reference is at rest from this sample on.
    pub fn duration_samples(&self) -> u64 {
        2 * (4 * self.samples[0] + 2 * self.samples[1] + self.samples[2]) + self.samples[3]
    }

    /// Magnitudes actually reached: snap, jerk, acceleration, velocity (each ≤ its bound).
    pub fn peaks(&self) -> Reference {
        let t = [
            self.times.t_s,
            self.times.t_j,
            self.times.t_a,
            self.times.t_v,
        ];
        let [j, a, v, _] = peaks(self.snap, t);
        Reference {
            pos: self.dx_m.abs(),
            vel: v,
            acc: a,
            jerk: j,
            snap: self.snap,
        }
    }

    /// Reference at time `t` (s) since the start of the move; at rest at 0 before and at
    /// `dx_m` (exactly) after it.
    pub fn at(&self, t: f64) -> Reference {
        let total = self.t_start[15];
        let sign = if self.dx_m < 0.0 { -1.0 } else { 1.0 };
        let r = if t.is_nan() || t <= 0.0 || total == 0.0 {
            Reference::default()
        } else if t >= total {
            Reference {
                pos: self.dx_m.abs(),
                ..Reference::default()
            }
        } else if t <= self.t_start[8] {
            self.first_half(t)
        } else {
            // Symmetry of the profile about its midpoint: x(t) = X − x(T − t), v(t) =
            // v(T − t), a(t) = −a(T − t), j(t) = j(T − t), snap(t) = −snap(T − t). This
            // makes the final position exactly X.
            let m = self.first_half(total - t);
            Reference {
                pos: self.dx_m.abs() - m.pos,
                vel: m.vel,
                acc: -m.acc,
                jerk: m.jerk,
                snap: -m.snap,
            }
        };
        if sign < 0.0 {
            Reference {
                pos: -r.pos,
                vel: -r.vel,
                acc: -r.acc,
                jerk: -r.jerk,
                snap: -r.snap,
            }
        } else {
            r
        }
    }

    /// Reference at sample `k` (time k·T_s since the start of the move).
    pub fn at_sample(&self, k: u64) -> Reference {
        if k >= self.duration_samples() {
            return self.at(f64::INFINITY);
        }
        self.at(k as f64 * self.ts_s)
    }

    /// Positive move, 0 < t ≤ start of segment 9 (end of the cruise).
    fn first_half(&self, t: f64) -> Reference {
        // Last segment starting at or before t (segments of zero length are skipped because
        // their start equals the next one's).
        let mut i = 0;
        while i + 1 < 8 && self.t_start[i + 1] <= t {
            i += 1;
        }
        let snap = self.snap_sign[i] * self.snap;
        let [x, v, a, j] = propagate(self.state[i], snap, t - self.t_start[i]);
        Reference {
            pos: x,
            vel: v,
            acc: a,
            jerk: j,
            snap,
        }
    }
}

/// A move placed in time and space: at rest at `start_m` until `t_start_s`, then the profile
/// (the FMU's `traj_dx`, `t_move` parameters and a set-point as start). Keep `t_start_s` a
/// whole number of samples so that the segment boundaries stay on samples.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Move {
    pub start_m: f64,
    pub t_start_s: f64,
    pub profile: Profile,
}

impl Move {
    pub fn new(
        start_m: f64,
        dx_m: f64,
        t_start_s: f64,
        bounds: &Bounds,
        ts_s: f64,
    ) -> Result<Move, String> {
        if !start_m.is_finite() {
            return Err(format!(
                "trajectory start_m: expected finite, got {start_m}"
            ));
        }
        if !(t_start_s.is_finite() && t_start_s >= 0.0) {
            return Err(format!(
                "trajectory t_start_s: expected finite ≥ 0, got {t_start_s}"
            ));
        }
        Ok(Move {
            start_m,
            t_start_s,
            profile: Profile::plan(dx_m, bounds, ts_s)?,
        })
    }

    /// Reference at absolute time `t` (s).
    pub fn at(&self, t: f64) -> Reference {
        let mut r = self.profile.at(t - self.t_start_s);
        r.pos += self.start_m;
        r
    }
}

/// Exact propagation of [x, v, a, j] over `dt` with constant snap.
fn propagate(st: [f64; 4], snap: f64, dt: f64) -> [f64; 4] {
    let [x, v, a, j] = st;
    let dt2 = dt * dt;
    let dt3 = dt2 * dt;
    let dt4 = dt3 * dt;
    [
        x + v * dt + a * dt2 / 2.0 + j * dt3 / 6.0 + snap * dt4 / 24.0,
        v + a * dt + j * dt2 / 2.0 + snap * dt3 / 6.0,
        a + j * dt + snap * dt2 / 2.0,
        j + snap * dt,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 1e-4;

    fn within(value: f64, bound: f64) -> bool {
        value.abs() <= bound * (1.0 + 1e-9)
    }

    /// Every sample of the move (plus a few after it) within every bound.
    fn assert_bounds_at_every_sample(p: &Profile, b: &Bounds) {
        for k in 0..=p.duration_samples() + 10 {
            let r = p.at_sample(k);
            assert!(within(r.vel, b.v_max), "v at sample {k}: {}", r.vel);
            assert!(within(r.acc, b.a_max), "a at sample {k}: {}", r.acc);
            assert!(within(r.jerk, b.j_max), "j at sample {k}: {}", r.jerk);
            assert!(within(r.snap, b.s_max), "s at sample {k}: {}", r.snap);
            let lo = p.dx_m().min(0.0) - 1e-15;
            let hi = p.dx_m().max(0.0) + 1e-15;
            assert!(r.pos >= lo && r.pos <= hi, "x at sample {k}: {}", r.pos);
        }
    }

    /// Numerical derivative of each quantity matches the next one (the profile is one
    /// consistent function, not four independent ones).
    fn assert_consistent(p: &Profile) {
        let h = 1e-7;
        let total = p.duration_s();
        for i in 1..400 {
            let t = total * i as f64 / 400.0 + 0.3 * TS;
            let (m, c, q) = (p.at(t - h), p.at(t), p.at(t + h));
            let d = |f: fn(&Reference) -> f64| (f(&q) - f(&m)) / (2.0 * h);
            let pk = p.peaks();
            assert!((d(|r| r.pos) - c.vel).abs() < 1e-6 * pk.vel.max(1e-9));
            assert!((d(|r| r.vel) - c.acc).abs() < 1e-6 * pk.acc.max(1e-9));
            assert!((d(|r| r.acc) - c.jerk).abs() < 1e-5 * pk.jerk.max(1e-9));
        }
    }

    #[test]
    fn motion_experiment_has_all_fifteen_segments_on_sample_boundaries() {
        let b = Bounds::MOTION_EXPERIMENT;
        let p = Profile::plan(MOTION_EXPERIMENT_DX_M, &b, TS).unwrap();
        let st = p.segment_times();
        // Expected from the bounds: t_s = ĵ/ŝ, t_j = â/ĵ − t_s, t_a = v̂/â − t_s − â/ĵ,
        // t_v = x/v̂ − (4t_s + 2t_j + t_a), all whole samples here.
        assert_eq!(p.segment_samples(), [100, 150, 150, 19_150]);
        assert!((st.t_s - 0.010).abs() < 1e-12);
        assert!((st.t_j - 0.015).abs() < 1e-12);
        assert!((st.t_a - 0.015).abs() < 1e-12);
        assert!((st.t_v - 1.915).abs() < 1e-12);
        // Every bound is reached (time-optimal: each one is active).
        let pk = p.peaks();
        assert!((pk.snap - b.s_max).abs() < 1e-9 * b.s_max);
        assert!((pk.jerk - b.j_max).abs() < 1e-9 * b.j_max);
        assert!((pk.acc - b.a_max).abs() < 1e-9 * b.a_max);
        assert!((pk.vel - b.v_max).abs() < 1e-9 * b.v_max);
        // Snap pattern of the fourth-order scheme at the middle of each segment.
        let expect = [
            1., 0., -1., 0., -1., 0., 1., 0., -1., 0., 1., 0., 1., 0., -1.,
        ];
        let starts = p.segment_starts_s();
        for (i, e) in expect.iter().enumerate() {
            assert!((starts[i] / TS - (starts[i] / TS).round()).abs() < 1e-6);
            let mid = 0.5 * (starts[i] + starts[i + 1]);
            assert_eq!(p.at(mid).snap, e * pk.snap, "segment {}", i + 1);
        }
        assert!((p.duration_s() - 2.085).abs() < 1e-12);
        assert_bounds_at_every_sample(&p, &b);
        assert_consistent(&p);
    }

    #[test]
    fn final_position_is_exact_and_held() {
        let b = Bounds::MOTION_EXPERIMENT;
        for dx in [0.1, 0.0123456789, -0.037, 3e-7] {
            let p = Profile::plan(dx, &b, TS).unwrap();
            let n = p.duration_samples();
            assert_eq!(p.at_sample(n).pos, dx);
            assert_eq!(p.at_sample(n + 1000).pos, dx);
            assert_eq!(p.at(p.duration_s()).pos, dx);
            // Last sample before the end is already within a snap-segment's worth.
            let before = p.at_sample(n - 1);
            assert!((before.pos - dx).abs() < 1e-9 * dx.abs().max(1e-3));
            assert_eq!(p.at_sample(n).vel, 0.0);
            // Continuity at the midpoint (the two halves meet).
            let mid = p.duration_s() / 2.0;
            let (l, r) = (p.at(mid - 1e-9), p.at(mid + 1e-9));
            assert!((p.at(mid).pos - dx / 2.0).abs() < 1e-12 * dx.abs());
            assert!((l.vel - r.vel).abs() < 1e-9 * p.peaks().vel);
            assert!((l.pos - r.pos).abs() <= 2e-9 * p.peaks().vel * (1.0 + 1e-6));
        }
    }

    #[test]
    fn short_moves_never_reach_velocity_or_acceleration_and_keep_bounds() {
        let b = Bounds::MOTION_EXPERIMENT;
        // With the motion experiment's bounds the full profile needs 4.25 mm; with t_a = 0
        // it covers 2.45 mm and with t_j = t_a = 0 (t_s = 10 ms) 0.32 mm. So 3 mm never
        // reaches v̂ (t_v = 0), 1 mm never reaches â (t_a = t_v = 0), 20 µm never reaches ĵ.
        let p = Profile::plan(3e-3, &b, TS).unwrap();
        let st = p.segment_times();
        assert_eq!(st.t_v, 0.0, "{st:?}");
        assert!(st.t_a > 0.0 && st.t_j > 0.0, "{st:?}");
        assert!(p.peaks().vel < b.v_max);
        assert_bounds_at_every_sample(&p, &b);
        assert_consistent(&p);

        let p = Profile::plan(1e-3, &b, TS).unwrap();
        let st = p.segment_times();
        assert_eq!((st.t_a, st.t_v), (0.0, 0.0), "{st:?}");
        assert!(st.t_j > 0.0, "{st:?}");
        assert!(p.peaks().acc < b.a_max);
        assert_bounds_at_every_sample(&p, &b);
        assert_consistent(&p);

        let p = Profile::plan(-20e-6, &b, TS).unwrap();
        let st = p.segment_times();
        assert_eq!((st.t_j, st.t_a, st.t_v), (0.0, 0.0, 0.0), "{st:?}");
        assert!(st.t_s < 0.01, "{st:?}");
        assert!(p.peaks().jerk < b.j_max);
        assert_bounds_at_every_sample(&p, &b);
        assert_eq!(p.at_sample(p.duration_samples()).pos, -20e-6);
    }

    #[test]
    fn negative_move_mirrors_positive_move() {
        let b = Bounds::MOTION_EXPERIMENT;
        let p = Profile::plan(0.07, &b, TS).unwrap();
        let q = Profile::plan(-0.07, &b, TS).unwrap();
        assert_eq!(p.segment_samples(), q.segment_samples());
        for k in (0..p.duration_samples()).step_by(97) {
            let (a, c) = (p.at_sample(k), q.at_sample(k));
            assert_eq!(
                (a.pos, a.vel, a.acc, a.jerk),
                (-c.pos, -c.vel, -c.acc, -c.jerk)
            );
        }
        assert_bounds_at_every_sample(&q, &b);
    }

    #[test]
    fn zero_move_stays_at_rest() {
        let p = Profile::plan(0.0, &Bounds::MOTION_EXPERIMENT, TS).unwrap();
        assert_eq!(p.duration_samples(), 0);
        assert_eq!(p.at(0.5), Reference::default());
        assert_eq!(p.at_sample(3), Reference::default());
    }

    #[test]
    fn rounding_to_coarse_samples_lowers_snap_but_keeps_bounds() {
        // Bounds whose exact times are not whole samples of 1 ms.
        let b = Bounds {
            v_max: 0.3,
            a_max: 7.0,
            j_max: 333.0,
            s_max: 1.0e5,
        };
        let ts = 1e-3;
        let p = Profile::plan(0.25, &b, ts).unwrap();
        for t in [
            p.segment_times().t_s,
            p.segment_times().t_j,
            p.segment_times().t_a,
        ] {
            assert!((t / ts - (t / ts).round()).abs() < 1e-9);
        }
        assert!(p.peaks().snap < b.s_max);
        assert_bounds_at_every_sample(&p, &b);
        assert_eq!(p.at_sample(p.duration_samples()).pos, 0.25);
        // Not grossly slower than the unrounded profile: at most one sample per segment.
        let fine = Profile::plan(0.25, &b, 1e-7).unwrap();
        assert!(p.duration_s() <= fine.duration_s() + 15.0 * ts);
    }

    #[test]
    fn placed_move_starts_at_its_time_and_position() {
        let m = Move::new(0.02, -0.05, 1.0, &Bounds::MOTION_EXPERIMENT, TS).unwrap();
        assert_eq!(m.at(0.5).pos, 0.02);
        assert_eq!(m.at(1.0).pos, 0.02);
        assert!(m.at(1.0 + 1e-3).vel < 0.0);
        let end = 1.0 + m.profile.duration_s();
        assert!((m.at(end + 1.0).pos - (0.02 - 0.05)).abs() < 1e-15);
        assert!(Move::new(0.0, 0.1, -1.0, &Bounds::MOTION_EXPERIMENT, TS)
            .unwrap_err()
            .contains("t_start_s"));
    }

    #[test]
    fn bad_bounds_are_errors_naming_the_field() {
        let mut b = Bounds::MOTION_EXPERIMENT;
        b.j_max = -3.0;
        let e = Profile::plan(0.1, &b, TS).unwrap_err();
        assert!(e.contains("j_max") && e.contains("-3"), "{e}");
        let mut b = Bounds::MOTION_EXPERIMENT;
        b.v_max = f64::NAN;
        assert!(Profile::plan(0.1, &b, TS).unwrap_err().contains("v_max"));
        let mut b = Bounds::MOTION_EXPERIMENT;
        b.s_max = 0.0;
        assert!(Profile::plan(0.1, &b, TS).unwrap_err().contains("s_max"));
        let b = Bounds::MOTION_EXPERIMENT;
        assert!(Profile::plan(0.1, &b, 0.0).unwrap_err().contains("ts_s"));
        assert!(Profile::plan(f64::INFINITY, &b, TS)
            .unwrap_err()
            .contains("dx_m"));
    }
}
