//! One arithmetic interface for a single rollout (`f32`) and for [`LANES`] rollouts at once
//! ([`f32x8`]). The models, the cost terms and the fast trigonometry are written once, generic
//! over [`Real`], so the batched path gives the very bits of the scalar path.
//!
//! [`f32x8`] is eight plain `f32` lanes whose every operation is a loop over the lanes. The
//! compiler turns those loops into whatever vector registers the enclosing function may use:
//! two SSE registers in the baseline x86-64 build, one AVX register inside the functions that
//! [`dispatch`] compiles with `#[target_feature(enable = "avx2,fma")]`. So one
//! `pip install .` carries every path and picks one at run time, as numpy does. No operation
//! is fused (Rust never contracts `a * b + c`), so every path gives the same bits.

use std::ops::{Add, AddAssign, BitAnd, BitAndAssign, BitOr, BitOrAssign, BitXor, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

mod dispatch;
pub(crate) use dispatch::{multiversion, multiversion_module};
pub use dispatch::{active, default_path, from_env, set_active, supported, Simd, ENV};

/// `$body` for each lane index `$l` in `0..$n` (`$n` at most 16, a constant after
/// monomorphisation), written out as straight-line code instead of a loop. The code after the
/// compiler's unrolling is the same, but the rollout kernels hold thousands of these
/// operations, and as loops each had to be rotated and unrolled one at a time: that was most
/// of the build's time (`docs/results/build_time.md`).
macro_rules! each_lane {
    ($n:expr, |$l:ident| $body:expr) => {{
        const { assert!($n <= 16, "each_lane! writes out at most 16 lanes") };
        $crate::simd::each_lane!(@ $n, $l, $body; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15)
    }};
    (@ $n:expr, $l:ident, $body:expr; $($i:literal)*) => {{
        $(
            if $i < $n {
                let $l: usize = $i;
                $body;
            }
        )*
    }};
}
pub(crate) use each_lane;

/// Rollouts advance in groups of this many, one array per state component (structure of
/// arrays), so that the per-step arithmetic runs on SIMD registers.
pub const LANES: usize = 8;
pub type Lanes = [f32; LANES];

/// Two groups of lanes side by side: the rollout loop advances this many at once, so that
/// the two groups' independent chains of dependent operations interleave (one group's step
/// is mostly latency: each operation waits for the one before).
pub const WIDE: usize = 2 * LANES;
pub type WideLanes = [f32; WIDE];

/// `N` plain `f32` lanes. A mask is an `F32s` whose lanes are all ones or all zeros (bit
/// patterns, as SIMD compares give them).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F32s<const N: usize>([f32; N]);

/// [`LANES`] lanes: one group of rollouts.
#[allow(non_camel_case_types)]
pub type f32x8 = F32s<LANES>;
/// [`WIDE`] lanes: two groups of rollouts in one register pair.
#[allow(non_camel_case_types)]
pub type f32x16 = F32s<WIDE>;

impl<const N: usize> Default for F32s<N> {
    #[inline(always)]
    fn default() -> Self {
        Self::ZERO
    }
}

const TRUE: u32 = u32::MAX;

impl<const N: usize> F32s<N> {
    /// Lane operations start from a copy of this constant, never from `[0.0; N]`: a repeat
    /// expression of floats compiles to a loop that stores each lane (integer zeros become a
    /// memset, floats do not), and the rollout kernels hold thousands of lane operations,
    /// whose little loops LLVM rotated, hoisted and deleted one by one before it saw they were
    /// stores. A constant is one copy.
    pub const ZERO: Self = Self([0.0; N]);
    pub const ONE: Self = Self([1.0; N]);

    #[inline(always)]
    pub const fn splat(v: f32) -> Self {
        // Not `[v; N]`, which the compiler lowers to a loop (see `each_lane!`).
        let mut out = Self::ZERO.0;
        each_lane!(N, |l| out[l] = v);
        Self(out)
    }
    #[inline(always)]
    pub fn to_array(self) -> [f32; N] {
        self.0
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut out = Self::ZERO.0;
        each_lane!(N, |l| out[l] = f(self.0[l]));
        Self(out)
    }
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut out = Self::ZERO.0;
        each_lane!(N, |l| out[l] = f(self.0[l], other.0[l]));
        Self(out)
    }
    #[inline(always)]
    fn bits(self, other: Self, f: impl Fn(u32, u32) -> u32) -> Self {
        self.zip(other, |a, b| f32::from_bits(f(a.to_bits(), b.to_bits())))
    }
    #[inline(always)]
    fn mask(self, other: Self, f: impl Fn(f32, f32) -> bool) -> Self {
        self.zip(other, |a, b| f32::from_bits(if f(a, b) { TRUE } else { 0 }))
    }
    #[inline(always)]
    pub fn simd_lt(self, other: Self) -> Self {
        self.mask(other, |a, b| a < b)
    }
    #[inline(always)]
    pub fn simd_gt(self, other: Self) -> Self {
        self.mask(other, |a, b| a > b)
    }
    #[inline(always)]
    pub fn simd_ge(self, other: Self) -> Self {
        self.mask(other, |a, b| a >= b)
    }
    #[inline(always)]
    pub fn simd_le(self, other: Self) -> Self {
        self.mask(other, |a, b| a <= b)
    }
    #[inline(always)]
    pub fn simd_eq(self, other: Self) -> Self {
        self.mask(other, |a, b| a == b)
    }
    /// With `self` a mask: `a` where it is set, else `b` (a bitwise blend).
    #[inline(always)]
    pub fn select(self, a: Self, b: Self) -> Self {
        let mut out = Self::ZERO.0;
        each_lane!(N, |l| {
            let m = self.0[l].to_bits();
            out[l] = f32::from_bits((a.0[l].to_bits() & m) | (b.0[l].to_bits() & !m));
        });
        Self(out)
    }
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }
    /// The lanes rounded towards zero as `i32` (`cvttps2dq`, where `as i32` would add the
    /// saturation's scalar checks).
    ///
    /// # Safety
    /// Every lane must be finite and within `i32`'s range.
    #[inline(always)]
    pub unsafe fn to_i32_in_range(self) -> [i32; N] {
        // SAFETY: the caller's contract.
        let mut out = [0; N];
        each_lane!(N, |l| out[l] = unsafe { self.0[l].to_int_unchecked::<i32>() });
        out
    }
    /// [`f32x8::to_i32_in_range`] back as floats: rounded towards zero (SSE2 has no vector
    /// `trunc`).
    ///
    /// # Safety
    /// As [`f32x8::to_i32_in_range`].
    #[inline(always)]
    pub unsafe fn trunc_in_range(self) -> Self {
        // SAFETY: the caller's contract.
        let ints = unsafe { self.to_i32_in_range() };
        let mut out = Self::ZERO.0;
        each_lane!(N, |l| out[l] = ints[l] as f32);
        Self(out)
    }
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(|v| f32::from_bits(v.to_bits() & !(1 << 31)))
    }
    /// The larger lane, as x86's `maxps` and `wide` give it: the other operand where `other`
    /// is NaN, and `other` where `self` is NaN or the two are equal.
    #[inline(always)]
    pub fn max(self, other: Self) -> Self {
        self.zip(other, |a, b| if b.is_nan() || a > b { a } else { b })
    }
    /// The smaller lane, with `max`'s NaN rule.
    #[inline(always)]
    pub fn min(self, other: Self) -> Self {
        self.zip(other, |a, b| if b.is_nan() || a < b { a } else { b })
    }
    /// The lanes' sign bits, lane 0 in bit 0 (`movmskps`).
    #[inline(always)]
    pub fn to_bitmask(self) -> u32 {
        let mut m = 0;
        each_lane!(N, |l| m |= (self.0[l].to_bits() >> 31) << l);
        m
    }
}

/// `data[index[l]]` for eight lanes, 0 where an index is negative or past the end (as
/// `data.get(i).copied().unwrap_or(0.0)` gives it, lane by lane). On the AVX2 path one masked
/// `vgatherdps` instead of eight scalar loads and inserts: the same values, so the same bits.
/// `simd` is the path the caller runs on: pass the one its copy was compiled for.
#[inline(always)]
pub fn gather(simd: Simd, data: &[f32], index: [i32; LANES]) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 && data.len() <= i32::MAX as usize && simd.is_supported() {
        // SAFETY: AVX2 was found on this CPU just above; the mask keeps every load in bounds.
        return unsafe { gather_avx2(data, index) };
    }
    let _ = simd;
    std::array::from_fn(|l| data.get(index[l] as usize).copied().unwrap_or(0.0))
}

/// `data[index[l]]` for eight lanes whose indices are all in bounds: [`gather`] without its
/// mask (one unmasked `vgatherdps` on AVX2, eight loads elsewhere).
///
/// # Safety
/// Every `index[l]` is in `0..data.len()`.
#[inline(always)]
pub unsafe fn gather_in_bounds(simd: Simd, data: &[f32], index: [i32; LANES]) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 && simd.is_supported() {
        // SAFETY: AVX2 was found on this CPU just above; the caller keeps every load in bounds.
        return unsafe { gather_avx2_in_bounds(data, index) };
    }
    let _ = simd;
    // SAFETY: the caller's contract.
    std::array::from_fn(|l| unsafe { *data.get_unchecked(index[l] as usize) })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn gather_avx2_in_bounds(data: &[f32], index: [i32; LANES]) -> Lanes {
    use std::arch::x86_64::*;
    let idx = _mm256_loadu_si256(index.as_ptr().cast());
    let v = _mm256_i32gather_ps::<4>(data.as_ptr(), idx);
    let mut out = [0.0f32; LANES];
    _mm256_storeu_ps(out.as_mut_ptr(), v);
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn gather_avx2(data: &[f32], index: [i32; LANES]) -> Lanes {
    use std::arch::x86_64::*;
    let idx = _mm256_loadu_si256(index.as_ptr().cast());
    // 0 <= index < len, in signed 32-bit compares (len <= i32::MAX, checked by the caller).
    let below = _mm256_cmpgt_epi32(_mm256_set1_epi32(data.len() as i32), idx);
    let negative = _mm256_cmpgt_epi32(_mm256_setzero_si256(), idx);
    let ok = _mm256_castsi256_ps(_mm256_andnot_si256(negative, below));
    let v = _mm256_mask_i32gather_ps::<4>(_mm256_setzero_ps(), data.as_ptr(), idx, ok);
    let mut out = [0.0f32; LANES];
    _mm256_storeu_ps(out.as_mut_ptr(), v);
    out
}

impl f32x16 {
    /// Two groups side by side: `a`'s lanes, then `b`'s.
    #[inline(always)]
    pub fn concat(a: f32x8, b: f32x8) -> Self {
        let mut out = f32x16::ZERO.0;
        each_lane!(LANES, |l| {
            out[l] = a.0[l];
            out[LANES + l] = b.0[l];
        });
        Self(out)
    }
    /// Group `g`'s lanes (0 or 1).
    #[inline(always)]
    pub fn half(self, g: usize) -> Lanes {
        let mut out = f32x8::ZERO.0;
        each_lane!(LANES, |l| out[l] = self.0[g * LANES + l]);
        out
    }
}

impl<const N: usize> From<[f32; N]> for F32s<N> {
    #[inline(always)]
    fn from(l: [f32; N]) -> Self {
        Self(l)
    }
}

impl<const N: usize> From<f32> for F32s<N> {
    #[inline(always)]
    fn from(v: f32) -> Self {
        Self::splat(v)
    }
}

macro_rules! lanewise {
    ($($trait:ident $method:ident $assign:ident $assign_method:ident $op:tt),*) => {$(
        impl<const N: usize> $trait for F32s<N> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.zip(other, |a, b| a $op b)
            }
        }
        impl<const N: usize> $assign for F32s<N> {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                *self = *self $op other;
            }
        }
    )*};
}
lanewise!(Add add AddAssign add_assign +, Sub sub SubAssign sub_assign -, Mul mul MulAssign mul_assign *);

impl<const N: usize> Div for F32s<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, other: Self) -> Self {
        self.zip(other, |a, b| a / b)
    }
}

impl<const N: usize> Neg for F32s<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
}

impl<const N: usize> BitAnd for F32s<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, other: Self) -> Self {
        self.bits(other, |a, b| a & b)
    }
}
impl<const N: usize> BitOr for F32s<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, other: Self) -> Self {
        self.bits(other, |a, b| a | b)
    }
}
impl<const N: usize> BitXor for F32s<N> {
    type Output = Self;
    #[inline(always)]
    fn bitxor(self, other: Self) -> Self {
        self.bits(other, |a, b| a ^ b)
    }
}
impl<const N: usize> BitAndAssign for F32s<N> {
    #[inline(always)]
    fn bitand_assign(&mut self, other: Self) {
        *self = *self & other;
    }
}
impl<const N: usize> BitOrAssign for F32s<N> {
    #[inline(always)]
    fn bitor_assign(&mut self, other: Self) {
        *self = *self | other;
    }
}
impl<const N: usize> Not for F32s<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        self.map(|v| f32::from_bits(!v.to_bits()))
    }
}

const _: () = assert!(LANES == 8 && WIDE <= 32, "f32x8 holds LANES rollouts; a bitmask holds WIDE");

mod real;
pub use real::Real;
