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

/// The named streams keep the values the digests were made with
/// (`spec/determinism.md`): 2^16 = 65536, 2^32 = 4294967296,
/// 3·2^32 = 12884901888, and the derived streams by their formulas.
#[test]
fn named_streams_keep_their_values() {
    use sylva::rng::streams;
    assert_eq!(streams::DEFAULT, 54);
    assert_eq!(streams::PLACEMENT, 3);
    assert_eq!(streams::STEM, 7);
    assert_eq!(
        (
            streams::SALT_CHILD,
            streams::SALT_CLONE,
            streams::SALT_LEAVES
        ),
        (1, 2, 3)
    );
    assert_eq!((streams::VECTORS_SEED, streams::VECTORS), (2026, 7));
    assert_eq!(streams::TEXTURE, 65_536);
    assert_eq!(streams::bark(0), 65_537);
    assert_eq!(streams::leaf(0), 65_538);
    assert_eq!(streams::bark(4), 65_545);
    assert_eq!(streams::leaf(4), 65_546);
    assert_eq!(streams::bundle(0), 65_636);
    assert_eq!(streams::bundle(3), 65_639);
    assert_eq!(streams::grass(0), 65_736);
    assert_eq!(streams::grass(3), 65_739);
    assert_eq!(streams::TREE, 4_294_967_296);
    assert_eq!(streams::tree(181), 4_294_967_477);
    assert_eq!(streams::VOLUME, 12_884_901_888);
    assert_eq!(streams::volume(2), 12_884_901_890);
}

/// No two uses share a stream: every preset's bark and leaf, every bundle
/// and grass variant, the scene-level streams and the trees are all distinct.
#[test]
fn named_streams_do_not_collide() {
    use sylva::rng::streams;
    use sylva::scenes::BUNDLE_VARIANTS;
    let presets = sylva::weber_penn::PRESETS.len() as u64;
    let mut all = vec![
        streams::DEFAULT,
        streams::PLACEMENT,
        streams::STEM,
        streams::TEXTURE,
    ];
    // `surfaces_for` gives an unknown species the index `PRESETS.len()`.
    for k in 0..=presets {
        all.push(streams::bark(k));
        all.push(streams::leaf(k));
    }
    for k in 0..BUNDLE_VARIANTS {
        all.push(streams::bundle(k));
        all.push(streams::grass(k));
    }
    // The largest `trees` setting is 10000; `landscape` has 187 candidates.
    for i in [0, 186, 9_999] {
        all.push(streams::tree(i));
    }
    for k in 0..presets {
        all.push(streams::volume(k));
    }
    let mut sorted = all.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), all.len(), "{all:?}");
    assert!(streams::tree(9_999) < streams::VOLUME);
    assert!(streams::leaf(presets) < streams::BUNDLE);
    assert!(streams::bundle(BUNDLE_VARIANTS - 1) < streams::GRASS);
}
