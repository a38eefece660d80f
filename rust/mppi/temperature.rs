//! The adaptive temperature: the lambda whose weights have a target effective sample size,
//! found by bisection with the exact computation's bits on every SIMD path.

use crate::simd::Simd;

/// The effective sample size of the weights exp(-excess / lambda), `excess` = S - min, as
/// the exact reference computes it (libm's exp, summed in order).
#[doc(hidden)] // for rust/tests
pub fn ess_at(excess: &[f64], lambda: f32) -> f64 {
    let inv = 1.0 / lambda as f64;
    let (mut sum, mut sq) = (0.0f64, 0.0f64);
    for d in excess {
        let w = (-d * inv).exp();
        sum += w;
        sq += w * w;
    }
    sum * sum / sq
}

/// Half-width, relative to the target, of the band where [`ess_for_decision`] falls back to
/// the exact [`ess_at`]: a thousand times both computations' own error (about 1e-12).
const ESS_BAND: f64 = 1e-9;

/// A value of the effective sample size that compares with `target` as [`ess_at`]'s does.
/// On the AVX2 path: an estimate whose exponentials are within 1e-14 of e^x, trusted where it
/// lies outside the band around `target`, else `ess_at`'s value itself; on the baseline path,
/// `ess_at`'s. The bisection reads only these comparisons, so its temperature has the exact
/// computation's bits on every path, with a fraction of the libm calls on AVX2.
#[doc(hidden)] // for rust/tests
pub fn ess_for_decision(excess: &[f64], lambda: f32, target: f64, simd: Simd) -> f64 {
    let inv = 1.0 / lambda as f64;
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 && simd.is_supported() && inv.is_finite() && inv > 0.0 {
        // SAFETY: AVX2 and FMA were found on this CPU just above.
        let ess = unsafe { ess_estimate_avx2(excess, inv) };
        if (ess - target).abs() > ESS_BAND * target {
            return ess;
        }
    }
    let _ = (simd, inv);
    ess_at(excess, lambda)
}

/// The effective sample size of exp(-excess * inv), four lanes at a time: e^x by Cody-Waite
/// reduction by ln 2 and the degree-11 Taylor polynomial on |r| <= 0.35 (remainder below
/// 1e-14), x clamped at -700 (e^-700 < 1e-304, nothing beside the minimum's weight of 1), the
/// sums in lanes. An estimate: its bits are not `ess_at`'s, only its value within 1e-12.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[doc(hidden)] // for rust/tests
pub unsafe fn ess_estimate_avx2(excess: &[f64], inv: f64) -> f64 {
    use std::arch::x86_64::*;
    // fdlibm's split of ln 2: n * LN2_HI is exact for |n| < 2^20.
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-01;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52: adding it rounds to an integer
    let (scale, floor) = (_mm256_set1_pd(-inv), _mm256_set1_pd(-700.0));
    let (log2e, round) = (_mm256_set1_pd(std::f64::consts::LOG2_E), _mm256_set1_pd(ROUND));
    let (hi, lo) = (_mm256_set1_pd(LN2_HI), _mm256_set1_pd(LN2_LO));
    let (round_bits, bias) = (_mm256_set1_epi64x(ROUND.to_bits() as i64), _mm256_set1_epi64x(1023));
    let (mut sum, mut sq) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let chunks = excess.chunks_exact(4);
    let tail = chunks.remainder();
    for d in chunks {
        let x = _mm256_max_pd(_mm256_mul_pd(_mm256_loadu_pd(d.as_ptr()), scale), floor);
        let shifted = _mm256_add_pd(_mm256_mul_pd(x, log2e), round);
        let n = _mm256_sub_pd(shifted, round);
        let r = _mm256_sub_pd(_mm256_sub_pd(x, _mm256_mul_pd(n, hi)), _mm256_mul_pd(n, lo));
        let mut p = _mm256_set1_pd(INV_FACTORIAL[11]);
        for k in (0..11).rev() {
            p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(INV_FACTORIAL[k]));
        }
        // 2^n from the exponent bits, n read off the shifted sum's mantissa: -1010 <= n <= 0.
        let two_n = _mm256_slli_epi64::<52>(_mm256_add_epi64(_mm256_sub_epi64(_mm256_castpd_si256(shifted), round_bits), bias));
        let w = _mm256_mul_pd(p, _mm256_castsi256_pd(two_n));
        sum = _mm256_add_pd(sum, w);
        sq = _mm256_fmadd_pd(w, w, sq);
    }
    let (mut s4, mut q4) = ([0.0f64; 4], [0.0f64; 4]);
    _mm256_storeu_pd(s4.as_mut_ptr(), sum);
    _mm256_storeu_pd(q4.as_mut_ptr(), sq);
    let (mut sum, mut sq) = ((s4[0] + s4[1]) + (s4[2] + s4[3]), (q4[0] + q4[1]) + (q4[2] + q4[3]));
    for d in tail {
        let w = (-d * inv).exp();
        sum += w;
        sq += w * w;
    }
    sum * sum / sq
}

/// 1 / k! for k = 0 ..= 11.
const INV_FACTORIAL: [f64; 12] = {
    let mut t = [1.0f64; 12];
    let mut k = 1;
    while k < 12 {
        t[k] = t[k - 1] / k as f64;
        k += 1;
    }
    t
};

/// The temperature whose effective sample size is `target` (within a factor 1.001 of
/// lambda), by bisection on log lambda: the sample size grows with lambda, from the number of
/// rollouts tied at the minimum to K. Deterministic: a fixed number of halvings.
#[doc(hidden)] // for rust/tests
pub fn temperature_for_ess(costs: &[f32], min: f32, target: f32, simd: Simd) -> f32 {
    // The scale of the spread: the mean excess over the minimum of the finite costs.
    let (mut sum, mut n) = (0.0f64, 0usize);
    for c in costs {
        if *c < f32::MAX {
            sum += (c - min) as f64;
            n += 1;
        }
    }
    let scale = if n > 0 && sum > 0.0 { (sum / n as f64) as f32 } else { return 1.0 };
    let target = target as f64;
    let excess: Vec<f64> = costs.iter().map(|c| (c - min) as f64).collect();
    let ess = |lambda: f32| ess_for_decision(&excess, lambda, target, simd);
    let (mut lo, mut hi) = ((scale * 1e-4).ln(), (scale * 1e4).ln());
    if ess(hi.exp()) <= target {
        return hi.exp();
    }
    if ess(lo.exp()) >= target {
        return lo.exp();
    }
    // 15 halvings of a range of ln(1e8) = 18.4 leave 5.6e-4.
    for _ in 0..15 {
        let mid = 0.5 * (lo + hi);
        if ess(mid.exp()) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}
