//! The seeding generators against their reference streams.

use airl::rng::*;


#[test]
fn splitmix64_matches_the_reference_stream() {
    // The first outputs of SplitMix64 seeded with 0 (Vigna's reference implementation).
    let mut s = 0u64;
    assert_eq!(splitmix64(&mut s), 0xe220_a839_7b1d_cdaf);
    assert_eq!(splitmix64(&mut s), 0x6e78_9e6a_a1b9_65f4);
    let mut s = 7u64;
    let u = uniform(&mut s);
    assert!((0.0..1.0).contains(&u));
}
