//! Fast, deterministic f32 trigonometry for the rollout loop. libm's sinf/tanf/atanf are
//! correctly rounded but cost 10-20 ns each, and a rollout step needs several; these are
//! within 1e-6 of them over the ranges the models use (see the tests) at a few ns, and give
//! the same bits on every thread.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_6};

/// Rounds to the nearest integer (ties to even) without a libm call: adding 1.5 * 2^23
/// pushes the fraction out of an f32's mantissa. Exact for |x| < 2^22.
#[inline(always)]
fn round_nearest(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0;
    (x + MAGIC) - MAGIC
}

/// (sin x, cos x). Accurate to about 1e-6 for |x| < 1e4 rad.
#[inline(always)]
pub fn sin_cos(x: f32) -> (f32, f32) {
    // Cody-Waite reduction to r in [-pi/4, pi/4]: x = k pi/2 + r, with pi/2 split in three
    // so that k * P1 and k * P2 are exact (Cephes' constants).
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_512_969_970_703e-4;
    const P3: f32 = 7.549_79e-8;
    let k = round_nearest(x * std::f32::consts::FRAC_2_PI);
    let r = ((x - k * P1) - k * P2) - k * P3;
    let r2 = r * r;
    // Taylor series to r^7 and r^8: truncation below 3e-7 on the reduced range.
    let s = r + r * r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0)));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0))));
    match (k as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// tan x for |x| < pi/2.
#[inline(always)]
pub fn tan(x: f32) -> f32 {
    let (s, c) = sin_cos(x);
    s / c
}

/// atan x, accurate to about 1e-7 everywhere.
#[inline(always)]
pub fn atan(x: f32) -> f32 {
    const TAN_PI_12: f32 = 0.267_949_2;
    const SQRT_3: f32 = 1.732_050_8;
    let mut a = x.abs();
    let invert = a > 1.0;
    if invert {
        a = 1.0 / a;
    }
    // atan(a) = pi/6 + atan((a sqrt3 - 1) / (a + sqrt3)) brings a into [-tan(pi/12), tan(pi/12)].
    let shift = a > TAN_PI_12;
    if shift {
        a = (a * SQRT_3 - 1.0) / (a + SQRT_3);
    }
    let a2 = a * a;
    let mut r = a * (1.0 + a2 * (-1.0 / 3.0 + a2 * (1.0 / 5.0 + a2 * (-1.0 / 7.0 + a2 * (1.0 / 9.0)))));
    if shift {
        r += FRAC_PI_6;
    }
    if invert {
        r = FRAC_PI_2 - r;
    }
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
