//! PCG32 against published and independently computed reference outputs (spec/determinism.md).
use sylva::rng::Pcg32;

/// The published PCG demo (`pcg32-demo.c` of the minimal C edition):
/// `pcg32_srandom_r(&rng, 42, 54)`, first six outputs.
#[test]
fn pcg32_matches_published_demo_42_54() {
    let mut r = Pcg32::new(42, 54);
    let expected = [
        0xa15c02b7u32,
        0x7b47f409,
        0xba1d3330,
        0x83d2f293,
        0xbfa4784b,
        0xcbed606e,
    ];
    for e in expected {
        assert_eq!(r.next_u32(), e);
    }
}

/// Seed 0 on sylva's default stream (54): values from an independent
/// arbitrary-precision Python transcription of `pcg32_srandom_r`/`pcg32_random_r`
/// (which reproduces the 42/54 demo above).
#[test]
fn pcg32_seed_0_first_outputs() {
    let mut r = Pcg32::seeded(0);
    let expected = [
        0x47c28b93u32,
        0xb98f6a27,
        0x7d3dcb1e,
        0xf0761116,
        0x9cc33f5b,
        0xbe0e744d,
    ];
    for e in expected {
        assert_eq!(r.next_u32(), e);
    }
}

#[test]
fn same_seed_same_stream_different_seed_different_stream() {
    let a: Vec<u32> = {
        let mut r = Pcg32::seeded(9);
        (0..16).map(|_| r.next_u32()).collect()
    };
    let b: Vec<u32> = {
        let mut r = Pcg32::seeded(9);
        (0..16).map(|_| r.next_u32()).collect()
    };
    let c: Vec<u32> = {
        let mut r = Pcg32::seeded(10);
        (0..16).map(|_| r.next_u32()).collect()
    };
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn next_f32_is_top_24_bits() {
    let mut a = Pcg32::new(42, 54);
    // 0xa15c02b7 >> 8 = 0xa15c02 = 10574850; / 2^24.
    assert_eq!(a.next_f32(), 10_574_850.0 / 16_777_216.0);
}
