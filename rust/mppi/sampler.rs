//! Deterministic control noise: one random stream per (seed, control step, iteration, sample),
//! so every rollout draws the same noise whichever thread runs it.
//!
//! Rollouts run in groups of [`LANES`], so the noise is drawn for a group at once: eight
//! xoshiro128++ streams side by side in SIMD registers and a Box-Muller transform. Each lane's
//! stream is exactly rand_xoshiro's `Xoshiro128PlusPlus` (tested against it); rand's own
//! generators and `StandardNormal` are scalar and cost more than the whole rollout step.
//!
//! Two transforms ([`Sampler`]): `wide`'s ln and sin_cos, the bits the project has always
//! drawn and the map expert keeps (its datasets and networks were made with them), and a
//! cheaper one for the image-space planners.

use crate::rng::splitmix64;
use crate::dynamics::{Lanes, LANES};
use crate::simd::{each_lane, f32x8};

/// SplitMix64's finaliser alone: decorrelates nearby counters.
#[inline]
fn mix(z: u64) -> u64 {
    let mut s = z.wrapping_sub(0x9e37_79b9_7f4a_7c15);
    splitmix64(&mut s)
}

/// Eight `u32` lanes: the generators' words (wrapping arithmetic, as xoshiro wants).
#[allow(non_camel_case_types)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct u32x8([u32; LANES]);

impl u32x8 {
    #[inline(always)]
    pub fn to_array(self) -> [u32; LANES] {
        self.0
    }
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(u32, u32) -> u32) -> Self {
        let mut out = [0; LANES];
        each_lane!(LANES, |l| out[l] = f(self.0[l], other.0[l]));
        Self(out)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(u32) -> u32) -> Self {
        let mut out = [0; LANES];
        each_lane!(LANES, |l| out[l] = f(self.0[l]));
        Self(out)
    }
    #[inline(always)]
    fn wrapping_add(self, other: Self) -> Self {
        self.zip(other, u32::wrapping_add)
    }
    #[inline(always)]
    fn rotl(self, k: u32) -> Self {
        self.map(|x| x.rotate_left(k))
    }
    /// The top 24 bits as an exact float in [0, 2^24).
    #[inline(always)]
    fn top24(self) -> f32x8 {
        let mut out = f32x8::ZERO.to_array();
        each_lane!(LANES, |l| out[l] = (self.0[l] >> 8) as i32 as f32);
        f32x8::from(out)
    }
}

impl std::ops::BitXorAssign for u32x8 {
    #[inline(always)]
    fn bitxor_assign(&mut self, other: Self) {
        *self = self.zip(other, |a, b| a ^ b);
    }
}

/// Storage the compiler keeps whole in one vector register (or two) from one time step to the
/// next: an array of lanes carried around a loop is split into scalars, and put together
/// again with an insert per lane at every step.
#[cfg(target_arch = "x86_64")]
type Word = std::arch::x86_64::__m256i;
#[cfg(not(target_arch = "x86_64"))]
type Word = [u32; LANES];

#[inline(always)]
fn word(v: u32x8) -> Word {
    // SAFETY: both are 32 bytes of plain integers, every bit pattern valid.
    unsafe { std::mem::transmute::<[u32; LANES], Word>(v.0) }
}

#[inline(always)]
fn lanes_of(w: Word) -> u32x8 {
    // SAFETY: as in `word`.
    u32x8(unsafe { std::mem::transmute::<Word, [u32; LANES]>(w) })
}

/// [`LANES`] independent xoshiro128++ generators, one per SIMD lane.
#[derive(Clone, Debug)]
pub struct LaneRng {
    s: [Word; 4],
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
        Self { s: words.map(|w| word(u32x8(w))) }
    }

    /// The raw state of one lane, as rand_xoshiro's `from_seed` reads it.
    pub fn lane_seed(&self, lane: usize) -> [u8; 16] {
        let mut seed = [0u8; 16];
        for (i, w) in self.s.iter().enumerate() {
            seed[4 * i..4 * i + 4].copy_from_slice(&lanes_of(*w).to_array()[lane].to_le_bytes());
        }
        seed
    }

    #[inline(always)]
    pub fn next_u32(&mut self) -> u32x8 {
        let [w0, w1, w2, w3] = self.s;
        let (mut s0, mut s1, mut s2, mut s3) = (lanes_of(w0), lanes_of(w1), lanes_of(w2), lanes_of(w3));
        let out = s0.wrapping_add(s3).rotl(7).wrapping_add(s0);
        let t = s1.map(|x| x << 9);
        s2 ^= s0;
        s3 ^= s1;
        s1 ^= s2;
        s0 ^= s3;
        s2 ^= t;
        s3 = s3.rotl(11);
        self.s = [word(s0), word(s1), word(s2), word(s3)];
        out
    }

    /// Two independent standard normals per lane, the cheaper way ([`Sampler::Fast`]): the
    /// radius from 24 bits as in [`LaneRng::next_normal_pair`], with ln by the series of
    /// atanh (error below 3e-8), and the angle in quarter turns read off the bits: the top two
    /// bits pick the quadrant, the next 24 an angle in (-pi/4, pi/4), whose sine and cosine
    /// are Taylor polynomials (error below 3e-7 and 3e-8). No range reduction and no float
    /// quadrant logic; the angle is still uniform on the circle.
    #[inline(always)]
    pub fn next_normal_pair_fast(&mut self) -> (f32x8, f32x8) {
        let c = f32x8::splat;
        let unit = c(1.0 / 16_777_216.0); // 2^-24
        let u1 = (self.next_u32().top24() + c(0.5)) * unit;
        let r = (c(-2.0) * ln_fast(u1)).sqrt();
        let b = self.next_u32();
        // The angle: quadrant q = the top two bits, then theta = (f + 1/2) 2^-24 pi/2 - pi/4
        // for the next 24 bits f.
        let f = b.map(|x| x << 2).top24();
        let theta = (f + c(0.5)) * c(std::f32::consts::FRAC_PI_2 / 16_777_216.0) - c(std::f32::consts::FRAC_PI_4);
        let t2 = theta * theta;
        let s = theta + theta * t2 * (c(-1.0 / 6.0) + t2 * (c(1.0 / 120.0) + t2 * c(-1.0 / 5040.0)));
        let co = f32x8::ONE + t2 * (c(-0.5) + t2 * (c(1.0 / 24.0) + t2 * (c(-1.0 / 720.0) + t2 * c(1.0 / 40320.0))));
        // Rotate (sin, cos) by q quarter turns: q = 1 swaps them, q = 2 negates both.
        let q = b.to_array();
        let (mut swap, mut sin_sign, mut cos_sign) = (f32x8::ZERO.to_array(), f32x8::ZERO.to_array(), f32x8::ZERO.to_array());
        each_lane!(LANES, |l| {
            let q = q[l] >> 30;
            swap[l] = f32::from_bits((q & 1).wrapping_neg());
            sin_sign[l] = f32::from_bits((q >> 1) << 31);
            cos_sign[l] = f32::from_bits(((q ^ (q >> 1)) & 1) << 31);
        });
        let swap = f32x8::from(swap);
        let sin = swap.select(co, s) ^ f32x8::from(sin_sign);
        let cos = swap.select(s, co) ^ f32x8::from(cos_sign);
        (r * cos, r * sin)
    }

    /// Two independent standard normals per lane (Box-Muller on two 24-bit uniforms; the
    /// tails reach 5.9 sigma).
    #[inline(always)]
    pub fn next_normal_pair(&mut self) -> (f32x8, f32x8) {
        let unit = f32x8::splat(1.0 / 16_777_216.0); // 2^-24
        // u1 in (0, 1), never 0; u2 in [0, 1).
        let u1 = (self.next_u32().top24() + f32x8::splat(0.5)) * unit;
        let u2 = self.next_u32().top24() * unit;
        let r = (f32x8::splat(-2.0) * ln_unit(u1)).sqrt();
        let (s, c) = sin_cos_turn(f32x8::splat(std::f32::consts::TAU) * u2);
        (r * c, r * s)
    }
}

// The Box-Muller transform's ln and sin_cos: `wide`'s (Agner Fog's vector class library, as
// `wide` 1.7 computes them without FMA), written out on `f32x8` so that they run on every SIMD
// path and give the noise the project has always drawn. They are exact copies on the
// sampler's inputs only; a test compares all 2^24 of each with `wide`.

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f32) -> f32x8 {
    let mut out = f32x8::ZERO.to_array();
    each_lane!(LANES, |l| out[l] = f(l));
    f32x8::from(out)
}

#[inline(always)]
fn bits(x: f32x8, f: impl Fn(u32) -> u32) -> f32x8 {
    let a = x.to_array();
    lanes(|l| f32::from_bits(f(a[l].to_bits())))
}

#[allow(clippy::excessive_precision)] // `wide`'s constants, digit for digit
/// ln x for the sampler's u1: positive, normal and finite (`wide`'s special cases for zero,
/// subnormals, infinities and NaN are left out; they never occur here).
#[inline(always)]
#[doc(hidden)] // for rust/tests
pub fn ln_unit(x1: f32x8) -> f32x8 {
    let c = f32x8::splat;
    let (p0, p1, p2) = (c(3.3333331174E-1), c(-2.4999993993E-1), c(2.0000714765E-1));
    let (p3, p4, p5) = (c(-1.6668057665E-1), c(1.4249322787E-1), c(-1.2420140846E-1));
    let (p6, p7, p8) = (c(1.1676998740E-1), c(-1.1514610310E-1), c(7.0376836292E-2));
    let (ln2_hi, ln2_lo, half, one) = (c(0.693359375), c(-2.12194440e-4), c(0.5), f32x8::ONE);
    // The mantissa in [0.5, 1) and the exponent, from the bits.
    let x = bits(x1, |b| (b & 0x007F_FFFF) | 0x3F00_0000);
    let e = bits(x1, |b| (b >> 23) | 0x4B00_0000) - c(8_388_608.0 + 127.0);
    let mask = x.simd_gt(c(std::f32::consts::SQRT_2 * 0.5));
    let x = (!mask).select(x + x, x);
    let fe = mask.select(e + one, e);
    let x = x - one;
    // polynomial_8!(x, p0 .. p8), its additions in `wide`'s order.
    let (x2, x4) = (x * x, x * x * (x * x));
    let x8 = x4 * x4;
    let res = x4 * (x2 * (p7 * x + p6) + (x * p5 + p4)) + (x8 * p8 + (x2 * (x * p3 + p2) + (x * p1 + p0)));
    let res = x2 * x * res;
    let res = fe * ln2_lo + res;
    let res = res + (x - x2 * half);
    fe * ln2_hi + res
}

#[allow(clippy::excessive_precision)]
/// (sin x, cos x) for the sampler's angles, 0 <= x < 2 pi (`wide`'s range reduction, whose
/// quadrant is exact below 2^22; its overflow and NaN cases never occur here).
#[inline(always)]
#[doc(hidden)] // for rust/tests
pub fn sin_cos_turn(x: f32x8) -> (f32x8, f32x8) {
    let c = f32x8::splat;
    let (dp1, dp2, dp3) = (c(0.78515625_f32 * 2.0), c(2.4187564849853515625E-4_f32 * 2.0), c(3.77489497744594108E-8_f32 * 2.0));
    let (s0, s1, s2) = (c(-1.6666654611E-1), c(8.3321608736E-3), c(-1.9515295891E-4));
    let (c0, c1, c2) = (c(4.166664568298827E-2), c(-1.388731625493765E-3), c(2.443315711809948E-5));
    let xa = x.abs();
    // The quadrant: round to nearest even (cvtps2dq), exact as an integer below 2^22.
    let y = (xa * c(2.0 / std::f32::consts::PI) + c(12_582_912.0)) - c(12_582_912.0);
    let r = xa - y * dp1;
    let r = r - y * dp2;
    let r = r - y * dp3;
    let r2 = r * r;
    let r4 = r2 * r2;
    let s = (r4 * s2 + (r2 * s1 + s0)) * (r * r2) + r;
    let cs = (r4 * c2 + (r2 * c1 + c0)) * (r2 * r2) + (f32x8::ONE - c(0.5) * r2);
    // The quadrant's masks and signs, as `wide`'s integer lanes compute them (plain loops over
    // the lanes, which the compiler keeps in vector registers).
    let (ya, xs) = (y.to_array(), x.to_array());
    let (mut swap, mut sin_sign, mut cos_sign) = (f32x8::ZERO.to_array(), f32x8::ZERO.to_array(), f32x8::ZERO.to_array());
    each_lane!(LANES, |l| {
        // SAFETY: 0 <= y <= 4, an integer.
        let q = unsafe { ya[l].to_int_unchecked::<i32>() };
        swap[l] = f32::from_bits(((q & 1) as u32).wrapping_neg());
        sin_sign[l] = f32::from_bits((((q << 30) as u32) ^ xs[l].to_bits()) & 0x8000_0000);
        cos_sign[l] = f32::from_bits((((q + 1) & 2) << 30) as u32);
    });
    let swap = f32x8::from(swap);
    let sin = swap.select(cs, s);
    (sin ^ f32x8::from(sin_sign), swap.select(s, cs) ^ f32x8::from(cos_sign))
}

/// ln x for the fast sampler's u1 in (0, 1): x = 2^e m with m in [sqrt(1/2), sqrt(2)), and
/// ln m = 2 atanh(z), z = (m - 1) / (m + 1), |z| < 0.172, by its series to z^7 (the next
/// term is below 3e-8).
#[inline(always)]
fn ln_fast(x: f32x8) -> f32x8 {
    let c = f32x8::splat;
    // The mantissa in [1, 2) and the unbiased exponent, from the bits.
    let m = bits(x, |b| (b & 0x007F_FFFF) | 0x3F80_0000);
    let e = bits(x, |b| (b >> 23) | 0x4B00_0000) - c(8_388_608.0 + 127.0);
    let big = m.simd_gt(c(std::f32::consts::SQRT_2));
    let m = big.select(m * c(0.5), m);
    let e = big.select(e + f32x8::ONE, e);
    let z = (m - f32x8::ONE) / (m + f32x8::ONE);
    let z2 = z * z;
    let series = z * (c(2.0) + z2 * (c(2.0 / 3.0) + z2 * (c(2.0 / 5.0) + z2 * c(2.0 / 7.0))));
    e * c(std::f32::consts::LN_2) + series
}

/// How the control noise is drawn. Both use the same xoshiro128++ stream per (seed, control
/// step, iteration, sample), so neither depends on the thread count or the SIMD path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampler {
    /// Box-Muller on `wide`'s ln and sin_cos: the noise the project has always drawn. The map
    /// expert keeps it, so its datasets and the networks trained on them stay valid.
    BoxMuller,
    /// Box-Muller with the cheaper ln and sin/cos of [`LaneRng::next_normal_pair_fast`]: other
    /// bits from the same streams, normal to within 3e-7. The image-space planners' default.
    #[default]
    Fast,
}

#[derive(Clone, Debug)]
pub struct NoiseSampler {
    seed: u64,
    std: [f32; 2],
    kind: Sampler,
}

impl NoiseSampler {
    /// The default transform ([`Sampler::Fast`]); [`NoiseSampler::with_kind`] picks one.
    pub fn new(seed: u64, std: [f32; 2]) -> Self {
        Self::with_kind(seed, std, Sampler::default())
    }

    pub fn with_kind(seed: u64, std: [f32; 2], kind: Sampler) -> Self {
        Self { seed, std, kind }
    }

    /// The stream key of one sample.
    #[inline]
    pub fn key(&self, step: u64, iteration: u64, sample: u64) -> u64 {
        mix(mix(mix(self.seed ^ 0x5851_f42d_4c95_7f2d) ^ step) ^ ((iteration << 32) | sample))
    }

    /// The generators of samples `first .. first + LANES`.
    #[inline(always)]
    pub fn lanes(&self, step: u64, iteration: u64, first: u64) -> LaneRng {
        LaneRng::from_keys(std::array::from_fn(|l| self.key(step, iteration, first + l as u64)))
    }

    /// The next time step's [throttle, steering] noise of one group, scaled by the per-control
    /// standard deviations.
    #[inline(always)]
    pub fn draw(&self, rng: &mut LaneRng) -> [f32x8; 2] {
        let (a, b) = match self.kind {
            Sampler::BoxMuller => rng.next_normal_pair(),
            Sampler::Fast => rng.next_normal_pair_fast(),
        };
        [a * f32x8::splat(self.std[0]), b * f32x8::splat(self.std[1])]
    }

    /// Fills `out[t] = [throttle lanes, steering lanes]` for samples `first .. first + LANES`:
    /// what [`NoiseSampler::draw`] gives step after step.
    #[inline(always)]
    pub fn fill_lanes(&self, step: u64, iteration: u64, first: u64, out: &mut [[Lanes; 2]]) {
        let mut rng = self.lanes(step, iteration, first);
        for e in out.iter_mut() {
            *e = self.draw(&mut rng).map(f32x8::to_array);
        }
    }
}
