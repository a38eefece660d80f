//! The lane-parallel noise generator against rand_xoshiro and wide.

use airl::mppi::sampler::*;
use airl::dynamics::LANES;
use airl::simd::f32x8;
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

/// The Box-Muller transform's ln and sin_cos give `wide`'s bits on every input the
/// sampler makes: all 2^24 values of u1 and of u2.
#[test]
fn ln_and_sin_cos_are_wides_on_every_sampler_input() {
    let unit = 1.0 / 16_777_216.0f32;
    for chunk in 0..(1u32 << 24) / LANES as u32 {
        let k: [f32; LANES] = std::array::from_fn(|l| ((chunk * LANES as u32 + l as u32) as i32) as f32);
        let u1: [f32; LANES] = k.map(|v| (v + 0.5) * unit);
        let angle: [f32; LANES] = k.map(|v| std::f32::consts::TAU * (v * unit));
        let ours = ln_unit(f32x8::from(u1)).to_array();
        let theirs = wide::f32x8::from(u1).ln().to_array();
        let (s, c) = sin_cos_turn(f32x8::from(angle));
        let (ws, wc) = wide::f32x8::from(angle).sin_cos();
        for l in 0..LANES {
            assert_eq!(ours[l].to_bits(), theirs[l].to_bits(), "ln({})", u1[l]);
            assert_eq!(s.to_array()[l].to_bits(), ws.to_array()[l].to_bits(), "sin({})", angle[l]);
            assert_eq!(c.to_array()[l].to_bits(), wc.to_array()[l].to_bits(), "cos({})", angle[l]);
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

/// 2^24 standard normals from one sampler (half throttle, half steering).
fn draws(kind: Sampler) -> Vec<f64> {
    let s = NoiseSampler::with_kind(11, [1.0, 1.0], kind);
    let mut buf = vec![[[0.0; LANES]; 2]; 1024];
    let mut out = Vec::with_capacity(1 << 24);
    for first in 0..(1u64 << 24) / (2 * LANES as u64 * 1024) {
        s.fill_lanes(5, 0, first * LANES as u64, &mut buf);
        out.extend(buf.iter().flat_map(|e| e.iter().flatten().map(|x| *x as f64)));
    }
    out
}

/// The standard normal CDF, from erfc by its Chebyshev fit (Numerical Recipes' erfcc,
/// relative error below 1.2e-7): far finer than the test below resolves.
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68 + t * (0.374_091_96 + t * (0.096_784_18 + t * (-0.186_288_06 + t * (0.278_868_07
        + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 { 1.0 - 0.5 * erfc } else { 0.5 * erfc }
}

/// Both samplers over 2^24 draws: the first four moments within five standard errors of the
/// normal's, and the Kolmogorov-Smirnov distance to the normal CDF below the 1 % critical
/// value (1.63 / sqrt(n) = 4e-4).
#[test]
fn both_samplers_are_standard_normal_over_2_24_draws() {
    for kind in [Sampler::BoxMuller, Sampler::Fast] {
        let mut v = draws(kind);
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let m = |k: i32| v.iter().map(|x| (x - mean).powi(k)).sum::<f64>() / n;
        let (var, skew, kurt) = (m(2), m(3) / m(2).powf(1.5), m(4) / m(2).powi(2));
        let se = |k: f64| (k / n).sqrt();
        assert!(mean.abs() < 5.0 * se(1.0), "{kind:?}: mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * se(2.0), "{kind:?}: variance {var}");
        assert!(skew.abs() < 5.0 * se(6.0), "{kind:?}: skewness {skew}");
        assert!((kurt - 3.0).abs() < 5.0 * se(24.0), "{kind:?}: kurtosis {kurt}");
        v.sort_by(|a, b| a.total_cmp(b));
        let ks = v.iter().enumerate().map(|(i, x)| {
            let f = normal_cdf(*x);
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        }).fold(0.0f64, f64::max);
        assert!(ks < 1.63 / n.sqrt(), "{kind:?}: KS distance {ks}");
    }
}

/// The fast transform is Box-Muller on the same bits, to within 1e-6 per unit of |z| (f32's
/// own rounding of r sin and r cos is 6e-8 of it): checked against f64 over 2^20 pairs.
#[test]
fn the_fast_transform_is_box_muller_on_the_same_bits() {
    let keys = std::array::from_fn(|l| 77 + l as u64);
    let (mut fast, mut bits) = (LaneRng::from_keys(keys), LaneRng::from_keys(keys));
    let mut worst = 0.0f64;
    for _ in 0..(1 << 20) / LANES {
        let (zc, zs) = fast.next_normal_pair_fast();
        let (a, b) = (bits.next_u32().to_array(), bits.next_u32().to_array());
        for l in 0..LANES {
            // u1 as both transforms round it in f32 (to 1 at the top, as Box-Muller's does).
            let u1 = (((a[l] >> 8) as f32 + 0.5) * (1.0 / 16_777_216.0)) as f64;
            let f = ((b[l] >> 6) & 0x00FF_FFFF) as f64;
            let angle = (b[l] >> 30) as f64 * std::f64::consts::FRAC_PI_2 + (f + 0.5) / 16_777_216.0 * std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4;
            let r = (-2.0 * u1.ln()).sqrt();
            for (z, want) in [(zc.to_array()[l] as f64, r * angle.cos()), (zs.to_array()[l] as f64, r * angle.sin())] {
                worst = worst.max((z - want).abs() / want.abs().max(1.0));
            }
        }
    }
    assert!(worst < 1e-6, "worst error {worst} per unit of |z|");
}
