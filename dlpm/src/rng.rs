//! Seeded, reproducible random numbers for noise and manufacturing scatter.
//!
//! Small generators of our own (SplitMix64, xoshiro256**, Box–Muller for normals) so that a seed
//! gives the same numbers on every platform and with every dependency version: the experiments'
//! traces must be bit-identical across runs and machines.
//!
//! Two kinds: [`Rng`], a sequential stream, for what is drawn once (the manufacturing scatter,
//! tests); and [`CounterNormal`], a counter-based generator whose deviate number n is a pure
//! function of (seed, stream, n), for the measurement noise: a reading at time t then carries
//! the noise of its sensor sample whatever steps, retries or state restores led the master
//! there.

use serde::{Deserialize, Serialize};

/// xoshiro256** seeded through SplitMix64 (Blackman & Vigna).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rng {
    s: [u64; 4],
    /// Second normal deviate of the last Box–Muller pair, kept so the stream is a pure
    /// function of the seed and the number of draws.
    spare: Option<u64>,
}

impl Rng {
    /// A generator whose whole stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (mean 0, standard deviation 1), Box–Muller.
    pub fn normal(&mut self) -> f64 {
        if let Some(bits) = self.spare.take() {
            return f64::from_bits(bits);
        }
        // 1 - uniform() is in (0, 1], so the logarithm is finite.
        let r = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        let phi = 2.0 * std::f64::consts::PI * self.uniform();
        self.spare = Some((r * phi.sin()).to_bits());
        r * phi.cos()
    }
}

/// The SplitMix64 output function (Steele, Lea & Flood 2014): a bijective 64-bit mix. Applied
/// to an arithmetic sequence it is SplitMix64's generator, which passes BigCrush; evaluated at
/// position n it is that generator's n-th output without the n − 1 before it.
const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64's increment (2⁶⁴/φ, odd).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Standard normal deviates indexed by a counter: `normal(n)` is a pure function of the key
/// (seed and stream) and n, so any subset of them, in any order, is the same numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CounterNormal {
    key: u64,
}

impl CounterNormal {
    /// The deviates of `stream` under `seed`; different streams of one seed are independent
    /// (their keys are mixed apart, so their SplitMix64 sequences do not overlap in practice).
    pub fn new(seed: u64, stream: u64) -> Self {
        CounterNormal {
            key: mix64(mix64(seed) ^ stream),
        }
    }

    /// Uniform in [0, 1) with 53 bits: SplitMix64's output number m of this key.
    pub fn uniform(&self, m: u64) -> f64 {
        let bits = mix64(
            self.key
                .wrapping_add(m.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)),
        );
        (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Deviate number n (mean 0, standard deviation 1): Box–Muller on uniforms 2n and 2n + 1,
    /// the cosine branch only, so that each deviate stands alone.
    pub fn normal(&self, n: u64) -> f64 {
        let m = n.wrapping_mul(2);
        // 1 − u is in (0, 1], so the logarithm is finite.
        let r = (-2.0 * (1.0 - self.uniform(m)).ln()).sqrt();
        r * (2.0 * std::f64::consts::PI * self.uniform(m.wrapping_add(1))).cos()
    }
}

/// Index of the sensor sample a reading at time `t_s` (s, from the start of the simulation)
/// carries: the last sample k·`period_s` at or before it, a time within 10⁻⁶ of a period of a
/// sample time counting as that sample (the accumulated rounding of t + h; the controller's
/// grid has the same tolerance). Times before the start count as sample 0.
pub fn sample_index(t_s: f64, period_s: f64) -> u64 {
    let k = (t_s / period_s + 1e-6).floor();
    // `as` saturates: NaN and negative times give 0, times beyond 2⁶⁴ samples the last one.
    k as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_gives_same_stream_and_other_seed_does_not() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut c = Rng::new(8);
        let va: Vec<f64> = (0..100).map(|_| a.normal()).collect();
        let vb: Vec<f64> = (0..100).map(|_| b.normal()).collect();
        let vc: Vec<f64> = (0..100).map(|_| c.normal()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn counter_deviates_are_pure_functions_of_seed_stream_and_index() {
        let a = CounterNormal::new(7, 1);
        let forward: Vec<f64> = (0..1000).map(|n| a.normal(n)).collect();
        let backward: Vec<f64> = (0..1000).rev().map(|n| a.normal(n)).collect();
        assert!(forward.iter().eq(backward.iter().rev()));
        assert_eq!(CounterNormal::new(7, 1).normal(999), forward[999]);
        let other_stream: Vec<f64> = (0..1000)
            .map(|n| CounterNormal::new(7, 2).normal(n))
            .collect();
        let other_seed: Vec<f64> = (0..1000)
            .map(|n| CounterNormal::new(8, 1).normal(n))
            .collect();
        assert_ne!(forward, other_stream);
        assert_ne!(forward, other_seed);
    }

    #[test]
    fn counter_deviates_are_white_and_standard_normal() {
        let g = CounterNormal::new(1, 0);
        let n = 200_000u64;
        let xs: Vec<f64> = (0..n).map(|k| g.normal(k)).collect();
        let nf = n as f64;
        let mean = xs.iter().sum::<f64>() / nf;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / nf;
        // lag-1 correlation: independent deviates give N(0, 1/n), |r| < 0.01 is 4.5 sigma
        let r1 = xs
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (nf * var);
        // the tail: P(|x| > 3) = 0.27 %
        let tail = xs.iter().filter(|x| x.abs() > 3.0).count() as f64 / nf;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        assert!(r1.abs() < 0.01, "lag-1 correlation {r1}");
        assert!((tail - 0.0027).abs() < 0.0006, "P(|x| > 3) = {tail}");
        // neighbouring streams are uncorrelated too
        let h = CounterNormal::new(1, 1);
        let c = (0..n).map(|k| g.normal(k) * h.normal(k)).sum::<f64>() / nf;
        assert!(c.abs() < 0.01, "cross-correlation {c}");
    }

    #[test]
    fn sample_index_takes_the_last_sample_at_or_before_t() {
        let ts = 1e-4;
        assert_eq!(sample_index(0.0, ts), 0);
        assert_eq!(sample_index(0.5e-4, ts), 0);
        // 3 × 1e-4 accumulated is 3.0000000000000003e-4, 3e-4 itself 2.9999999999999997e-4 / ts
        assert_eq!(sample_index(1e-4 + 1e-4 + 1e-4, ts), 3);
        assert_eq!(sample_index(3e-4, ts), 3);
        assert_eq!(sample_index(0.3, ts), 3000);
        let mut t = 0.0;
        for _ in 0..100_000 {
            t += 1e-4;
        }
        assert_eq!(sample_index(t, ts), 100_000);
        assert_eq!(sample_index(3.99e-4, ts), 3);
        assert_eq!(sample_index(-1.0, ts), 0);
        assert_eq!(sample_index(f64::NAN, ts), 0);
    }

    #[test]
    fn normal_deviates_have_unit_variance() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
    }
}
