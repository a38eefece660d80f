//! Deterministic control noise: one random stream per (seed, control step, iteration, sample),
//! so every rollout draws the same noise whichever thread runs it.
//!
//! Rollouts run in groups of [`LANES`], so the noise is drawn for a group at once: eight
//! xoshiro128++ streams side by side in SIMD registers and a Box-Muller transform. Each lane's
//! stream is exactly rand_xoshiro's `Xoshiro128PlusPlus` (tested against it); rand's own
//! generators and `StandardNormal` are scalar and cost more than the whole rollout step.

use wide::{f32x8, i32x8, u32x8};

use crate::rng::splitmix64;
use crate::dynamics::{Lanes, LANES};

/// SplitMix64's finaliser alone: decorrelates nearby counters.
#[inline]
fn mix(z: u64) -> u64 {
    let mut s = z.wrapping_sub(0x9e37_79b9_7f4a_7c15);
    splitmix64(&mut s)
}

#[inline(always)]
fn rotl(x: u32x8, k: u32) -> u32x8 {
    (x << k) | (x >> (32 - k))
}

/// [`LANES`] independent xoshiro128++ generators, one per SIMD lane.
#[derive(Clone, Debug)]
pub struct LaneRng {
    s: [u32x8; 4],
}

impl LaneRng {
    /// Seeds lane `l` from `keys[l]` through SplitMix64, as rand_xoshiro's `seed_from_u64`.
    pub fn from_keys(keys: [u64; LANES]) -> Self {
        let mut words = [[0u32; LANES]; 4];
        for (l, key) in keys.iter().enumerate() {
            let mut st = *key;
            for pair in 0..2 {
                let x = splitmix64(&mut st);
                words[2 * pair][l] = x as u32;
                words[2 * pair + 1][l] = (x >> 32) as u32;
            }
        }
        Self { s: words.map(u32x8::from) }
    }

    /// The raw state of one lane, as rand_xoshiro's `from_seed` reads it.
    pub fn lane_seed(&self, lane: usize) -> [u8; 16] {
        let mut seed = [0u8; 16];
        for (i, word) in self.s.iter().enumerate() {
            seed[4 * i..4 * i + 4].copy_from_slice(&word.to_array()[lane].to_le_bytes());
        }
        seed
    }

    #[inline(always)]
    pub fn next_u32(&mut self) -> u32x8 {
        let [s0, s1, s2, s3] = &mut self.s;
        let out = rotl(*s0 + *s3, 7) + *s0;
        let t = *s1 << 9u32;
        *s2 ^= *s0;
        *s3 ^= *s1;
        *s1 ^= *s2;
        *s0 ^= *s3;
        *s2 ^= t;
        *s3 = rotl(*s3, 11);
        out
    }

    /// Two independent standard normals per lane (Box-Muller on two 24-bit uniforms; the
    /// tails reach 5.9 sigma).
    #[inline(always)]
    pub fn next_normal_pair(&mut self) -> (f32x8, f32x8) {
        let unit = f32x8::splat(1.0 / 16_777_216.0); // 2^-24
        let to_f32 = |x: u32x8| bytemuck::cast::<u32x8, i32x8>(x >> 8u32).round_float();
        // u1 in (0, 1), never 0; u2 in [0, 1).
        let u1 = (to_f32(self.next_u32()) + f32x8::splat(0.5)) * unit;
        let u2 = to_f32(self.next_u32()) * unit;
        let r = (f32x8::splat(-2.0) * u1.ln()).sqrt();
        let (s, c) = (f32x8::splat(std::f32::consts::TAU) * u2).sin_cos();
        (r * c, r * s)
    }
}

#[derive(Clone, Debug)]
pub struct NoiseSampler {
    seed: u64,
    std: [f32; 2],
}

impl NoiseSampler {
    pub fn new(seed: u64, std: [f32; 2]) -> Self {
        Self { seed, std }
    }

    /// The stream key of one sample.
    #[inline]
    pub fn key(&self, step: u64, iteration: u64, sample: u64) -> u64 {
        mix(mix(mix(self.seed ^ 0x5851_f42d_4c95_7f2d) ^ step) ^ ((iteration << 32) | sample))
    }

    /// Fills `out[t] = [throttle lanes, steering lanes]` for samples `first .. first + LANES`,
    /// scaled by the per-control standard deviations.
    #[inline(always)]
    pub fn fill_lanes(&self, step: u64, iteration: u64, first: u64, out: &mut [[Lanes; 2]]) {
        let mut rng = LaneRng::from_keys(std::array::from_fn(|l| self.key(step, iteration, first + l as u64)));
        let (sa, sb) = (f32x8::splat(self.std[0]), f32x8::splat(self.std[1]));
        for e in out.iter_mut() {
            let (a, b) = rng.next_normal_pair();
            *e = [(a * sa).to_array(), (b * sb).to_array()];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngCore, SeedableRng};
    use rand_xoshiro::Xoshiro128PlusPlus;

    #[test]
    fn each_lane_is_rand_xoshiro128plusplus() {
        let keys = std::array::from_fn(|l| 1000 + l as u64 * 7);
        let mut lanes = LaneRng::from_keys(keys);
        // The same seeding as rand_xoshiro's seed_from_u64 ...
        for (l, key) in keys.iter().enumerate() {
            assert_eq!(Xoshiro128PlusPlus::seed_from_u64(*key).next_u32(), Xoshiro128PlusPlus::from_seed(lanes.lane_seed(l)).next_u32());
        }
        // ... and the same stream.
        let mut reference: Vec<Xoshiro128PlusPlus> = keys.iter().map(|k| Xoshiro128PlusPlus::seed_from_u64(*k)).collect();
        for _ in 0..1000 {
            let x = lanes.next_u32().to_array();
            for (l, r) in reference.iter_mut().enumerate() {
                assert_eq!(x[l], r.next_u32());
            }
        }
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let s = NoiseSampler::new(7, [1.0, 1.0]);
        let mut a = vec![[[0.0; LANES]; 2]; 100];
        let mut b = a.clone();
        s.fill_lanes(3, 0, 8, &mut a);
        s.fill_lanes(3, 0, 8, &mut b);
        assert_eq!(a, b);
        s.fill_lanes(3, 0, 16, &mut b);
        assert_ne!(a, b);
        s.fill_lanes(3, 1, 8, &mut b);
        assert_ne!(a, b);
        s.fill_lanes(4, 0, 8, &mut b);
        assert_ne!(a, b);
    }

    #[test]
    fn noise_is_gaussian_with_the_requested_spread() {
        let s = NoiseSampler::new(1, [0.35, 0.3]);
        let mut buf = vec![[[0.0; LANES]; 2]; 50_000];
        s.fill_lanes(0, 0, 0, &mut buf);
        for (c, want) in [(0usize, 0.35f64), (1, 0.3)] {
            let v: Vec<f64> = buf.iter().flat_map(|e| e[c].iter().map(|x| *x as f64 / want)).collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
            let kurt = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n / var.powi(2);
            assert!(mean.abs() < 0.01 && (var.sqrt() - 1.0).abs() < 0.01 && (kurt - 3.0).abs() < 0.05, "{mean} {var} {kurt}");
            // Quantiles of the standard normal.
            for (z, p) in [(-1.0f64, 0.158_655), (0.0, 0.5), (1.645, 0.95), (2.326, 0.99)] {
                let frac = v.iter().filter(|x| **x < z).count() as f64 / n;
                assert!((frac - p).abs() < 0.004, "P(z < {z}) = {frac}, want {p}");
            }
        }
        // Throttle and steering noise are uncorrelated.
        let corr: f64 = buf.iter().flat_map(|e| (0..LANES).map(move |l| e[0][l] as f64 * e[1][l] as f64)).sum::<f64>() / (buf.len() * LANES) as f64 / (0.35 * 0.3);
        assert!(corr.abs() < 0.01, "{corr}");
    }
}
