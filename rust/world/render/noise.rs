//! Procedural noise and colour arithmetic: hashed value noise, fractal noise that fades its
//! octaves below a pixel's footprint, and the camera noise table.

/// Unit-variance camera noise values, approximately Gaussian: the sum of four uniform
/// bytes of one hash (Irwin-Hall), centred and scaled.
#[doc(hidden)] // for rust/tests
pub fn noise_table(seed: u32) -> Vec<f32> {
    (0..1 << 16)
        .map(|i| {
            let bits = (hash(i, 0, seed ^ 0x6e6f_6973) * 16_777_216.0) as u32;
            let bytes = (bits & 63) + ((bits >> 6) & 63) + ((bits >> 12) & 63) + ((bits >> 18) & 63);
            (bytes as f32 / 63.0 - 2.0) * 1.732
        })
        .collect()
}

/// Integer hash to [0, 1).
#[inline]
pub(super) fn hash(ix: i32, iy: i32, seed: u32) -> f32 {
    let mut h = (ix as u32).wrapping_mul(0x8da6_b343) ^ (iy as u32).wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// floor(x) as an integer without a libm call.
#[inline(always)]
pub(super) fn floor_i(x: f32) -> i32 {
    let i = x as i32;
    if (i as f32) > x {
        i - 1
    } else {
        i
    }
}

#[inline(always)]
pub(super) fn hypot(x: f32, y: f32) -> f32 {
    (x * x + y * y).sqrt()
}

#[inline]
pub(super) fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Value noise in [0, 1) with cells of size 1.
#[inline]
pub(super) fn value_noise(x: f32, y: f32, seed: u32) -> f32 {
    let (ix, iy) = (floor_i(x), floor_i(y));
    let (tx, ty) = (x - ix as f32, y - iy as f32);
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    let a = hash(ix, iy, seed) + sx * (hash(ix + 1, iy, seed) - hash(ix, iy, seed));
    let b = hash(ix, iy + 1, seed) + sx * (hash(ix + 1, iy + 1, seed) - hash(ix, iy + 1, seed));
    a + sy * (b - a)
}

/// Fractal noise around 0.5: octaves of value noise from cells of `scale` m down, each
/// faded out once it is finer than the pixel's footprint (this is what stops the flicker).
#[inline]
pub(super) fn fbm(x: f32, y: f32, scale: f32, footprint: f32, seed: u32) -> f32 {
    let (mut sum, mut amp, mut cell) = (0.0, 0.5, scale);
    for k in 0..2 {
        let weight = smoothstep(1.0 * footprint, 3.0 * footprint, cell);
        if weight <= 0.0 {
            break;
        }
        sum += weight * amp * (value_noise(x / cell, y / cell, seed.wrapping_add(k)) - 0.5);
        amp *= 0.5;
        cell *= 0.5;
    }
    0.5 + sum
}

#[inline]
pub(super) fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])]
}

#[inline]
pub(super) fn scale(a: [f32; 3], k: f32) -> [f32; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}
