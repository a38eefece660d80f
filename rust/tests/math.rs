//! The fast trigonometry against libm.

use airl::math::*;
use std::f32::consts::FRAC_PI_2;

#[test]
fn sin_cos_matches_libm() {
    let mut worst: f32 = 0.0;
    for i in -200_000..=200_000 {
        let x = i as f32 * 1e-3; // -200 .. 200 rad
        let (s, c) = sin_cos(x);
        worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
    }
    assert!(worst < 1e-6, "{worst}");
}

#[test]
#[allow(clippy::needless_range_loop)]
fn lanes_give_the_scalar_bits() {
    use airl::simd::f32x8;
    for i in -2000..2000 {
        let xs: [f32; 8] = std::array::from_fn(|l| (i * 8 + l as i32) as f32 * 0.013);
        let (s8, c8) = sin_cos(f32x8::from(xs));
        let t8 = atan(f32x8::from(xs));
        for l in 0..8 {
            let (s, c) = sin_cos(xs[l]);
            assert_eq!((s.to_bits(), c.to_bits()), (s8.to_array()[l].to_bits(), c8.to_array()[l].to_bits()), "{}", xs[l]);
            assert_eq!(atan(xs[l]).to_bits(), t8.to_array()[l].to_bits());
        }
    }
}

#[test]
fn tan_matches_libm_over_the_steering_range() {
    for i in -1500..=1500 {
        let x = i as f32 * 1e-3;
        assert!((tan(x) - x.tan()).abs() < 2e-6 * (1.0 + x.tan().abs()), "{x}");
    }
}

#[test]
fn atan_matches_libm() {
    for i in -100_000..=100_000 {
        let x = i as f32 * 1e-3 * (1.0 + (i as f32).abs() * 1e-3);
        assert!((atan(x) - x.atan()).abs() < 5e-7, "{x}: {} vs {}", atan(x), x.atan());
    }
    assert_eq!(atan(0.0), 0.0);
    assert!((atan(f32::INFINITY) - FRAC_PI_2).abs() < 1e-7);
}

#[test]
fn the_unreduced_polynomials_are_sin_cos_on_the_reduced_range() {
    // The planners' steering angle (|delta| <= pi/4) skips the reduction: the same bits.
    let quarter = std::f32::consts::FRAC_PI_4;
    for i in -100_000..=100_000 {
        let x = i as f32 * (quarter / 100_000.0);
        let (a, b) = sin_cos(x);
        let (s, c) = sin_cos_reduced(x);
        assert_eq!((a.to_bits(), b.to_bits()), (s.to_bits(), c.to_bits()), "{x}");
    }
}
