//! The seeding generator shared by every seeded part of the core (track shapes, looks, the
//! control noise's stream seeds): SplitMix64, and uniform draws from it.

/// SplitMix64: the seeding generator of the xoshiro family.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Uniform in [0, 1) from a SplitMix64 stream, with 53 bits.
#[inline]
pub fn uniform(state: &mut u64) -> f64 {
    (splitmix64(state) >> 11) as f64 / (1u64 << 53) as f64
}

/// Uniform in [0, 1) as f32, from the same 53 bits (rounded to f32).
#[inline]
pub fn uniform_f32(state: &mut u64) -> f32 {
    (splitmix64(state) >> 11) as f32 / (1u64 << 53) as f32
}
