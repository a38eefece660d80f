//! Deterministic control noise: one random stream per (seed, control step, iteration, sample),
//! so every rollout draws the same noise whichever thread runs it.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::dynamics::Control;

/// SplitMix64's finaliser: decorrelates nearby counters.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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

    /// The stream of one sample.
    #[inline]
    pub fn stream(&self, step: u64, iteration: u64, sample: u64) -> Xoshiro256PlusPlus {
        let key = mix(mix(mix(self.seed ^ 0x5851_f42d_4c95_7f2d) ^ step) ^ (iteration << 32 | sample));
        Xoshiro256PlusPlus::seed_from_u64(key)
    }

    /// Fills `out` with Gaussian noise scaled by the per-control standard deviations.
    #[inline]
    pub fn fill(&self, step: u64, iteration: u64, sample: u64, out: &mut [Control]) {
        let mut rng = self.stream(step, iteration, sample);
        for e in out.iter_mut() {
            let a: f32 = StandardNormal.sample(&mut rng);
            let b: f32 = StandardNormal.sample(&mut rng);
            *e = [a * self.std[0], b * self.std[1]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let s = NoiseSampler::new(7, [1.0, 1.0]);
        let mut a = vec![[0.0; 2]; 100];
        let mut b = vec![[0.0; 2]; 100];
        s.fill(3, 0, 5, &mut a);
        s.fill(3, 0, 5, &mut b);
        assert_eq!(a, b);
        s.fill(3, 0, 6, &mut b);
        assert_ne!(a, b);
        s.fill(3, 1, 5, &mut b);
        assert_ne!(a, b);
    }

    #[test]
    fn noise_has_the_requested_spread() {
        let s = NoiseSampler::new(1, [0.35, 0.3]);
        let mut buf = vec![[0.0; 2]; 200_000];
        s.fill(0, 0, 0, &mut buf);
        for (c, want) in [(0, 0.35f64), (1, 0.3)] {
            let n = buf.len() as f64;
            let mean = buf.iter().map(|e| e[c] as f64).sum::<f64>() / n;
            let var = buf.iter().map(|e| (e[c] as f64 - mean).powi(2)).sum::<f64>() / n;
            assert!(mean.abs() < 0.005 && (var.sqrt() - want).abs() < 0.005, "{mean} {}", var.sqrt());
        }
    }
}
