//! The Weber & Penn generator (src/weber_penn/): presets as data, golden
//! statistics per preset, one stream per tree, bad presets.

use std::fmt::Write as _;
use sylva::rng::Pcg32;
use sylva::scenes::{self, TREE_STREAM};
use sylva::weber_penn::{grow, shape_ratio, Detail, Species, TreeClass, PRESETS};
use sylva::Error;

fn stats_text(name: &str) -> String {
    let sp = Species::preset(name).unwrap();
    let mut rng = Pcg32::new(1, TREE_STREAM);
    let tree = grow(&sp, Detail::default(), &mut rng, glam::Vec3::ZERO, 0.0).unwrap();
    let st = tree.stats();
    let mut out = String::new();
    let _ = writeln!(out, "species: {name} ({:?})", sp.class);
    let _ = writeln!(out, "stems per level: {:?}", st.stems_per_level);
    let _ = writeln!(out, "leaves: {}", st.leaves);
    let (lo, hi) = st.bounds;
    let _ = writeln!(
        out,
        "bounds: [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
    );
    let _ = writeln!(out, "total stem length: {:.4}", st.total_stem_length);
    let _ = writeln!(
        out,
        "triangles: {}",
        sylva::weber_penn::triangle_count(&tree, &Detail::default())
    );
    out
}

/// Golden statistics of one tree per preset (seed 1, first tree stream).
#[test]
fn golden_statistics_per_preset() {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.set_omit_expression(true);
    settings.bind(|| {
        for (name, _) in PRESETS {
            insta::assert_snapshot!(format!("species-{name}"), stats_text(name));
        }
    });
}

/// Shape ratios at their defining points (Weber & Penn, Table of shapes).
#[test]
fn shape_ratio_closed_forms() {
    assert_eq!(shape_ratio(0, 0.0), 0.2);
    assert_eq!(shape_ratio(0, 1.0), 1.0);
    assert!((shape_ratio(1, 0.5) - 1.0).abs() < 1e-6);
    assert!((shape_ratio(2, 1.0) - 1.0).abs() < 1e-6);
    assert_eq!(shape_ratio(3, 0.3), 1.0);
    assert_eq!(shape_ratio(4, 0.0), 0.5);
    assert!((shape_ratio(5, 0.7) - 1.0).abs() < 1e-6);
    assert!((shape_ratio(6, 1.0) - 0.2).abs() < 1e-6);
    assert!((shape_ratio(7, 0.7) - 1.0).abs() < 1e-6);
}

#[test]
fn presets_have_the_required_species() {
    for (name, class) in [
        ("lombardy-poplar", TreeClass::Broadleaf),
        ("weeping-willow", TreeClass::Broadleaf),
        ("quaking-aspen", TreeClass::Broadleaf),
        ("balsam-fir", TreeClass::Conifer),
        ("small-pine", TreeClass::Conifer),
    ] {
        let sp = Species::preset(name).unwrap();
        assert_eq!(sp.name, name);
        assert_eq!(sp.class, class);
    }
}

/// A tree depends only on its own stream: the first k trees of a scene are
/// the same triangles whether or not tree k+1 is planted.
#[test]
fn adding_a_tree_never_changes_another() {
    let mut s3 = scenes::default_settings("poplars-sunset").unwrap();
    s3.apply("trees", "3").unwrap();
    s3.apply("leaf-density", "0.2").unwrap();
    let mut s4 = s3.clone();
    s4.apply("trees", "4").unwrap();
    let a = scenes::build("poplars-sunset", &s3).unwrap();
    let b = scenes::build("poplars-sunset", &s4).unwrap();
    assert_eq!(a.trees.len(), 3);
    assert_eq!(b.trees.len(), 4);
    assert_eq!(&b.trees[..3], &a.trees[..]);
    let n = a.mesh.triangles.len();
    assert_eq!(&b.mesh.triangles[..n], &a.mesh.triangles[..]);
    let nv = a.mesh.positions.len();
    assert_eq!(&b.mesh.positions[..nv], &a.mesh.positions[..]);
    assert!(b.mesh.triangles.len() > n);
}

/// Level of detail: no leaves at density 0, fewer stems with fewer levels,
/// more triangles with more sides.
#[test]
fn detail_settings_model_only_what_is_asked() {
    let sp = Species::preset("quaking-aspen").unwrap();
    let g = |d: Detail| {
        grow(
            &sp,
            d,
            &mut Pcg32::new(1, TREE_STREAM),
            glam::Vec3::ZERO,
            0.0,
        )
        .unwrap()
    };
    let full = g(Detail::default());
    let bare = g(Detail {
        leaf_density: 0.0,
        ..Detail::default()
    });
    assert!(full.leaves.len() > 1000);
    assert_eq!(bare.leaves.len(), 0);
    assert_eq!(bare.stems, full.stems);
    let trunk_and_branches = g(Detail {
        stem_levels: 2,
        ..Detail::default()
    });
    assert_eq!(trunk_and_branches.stats().stems_per_level[2], 0);
    assert_eq!(
        trunk_and_branches.leaves.len(),
        0,
        "leaves hang only on the species' last level"
    );
    let coarse = Detail {
        sides: [3, 3, 3],
        ..Detail::default()
    };
    let fine = Detail {
        sides: [16, 16, 16],
        ..Detail::default()
    };
    assert!(
        sylva::weber_penn::triangle_count(&full, &coarse)
            < sylva::weber_penn::triangle_count(&full, &fine)
    );
}

fn aspen_with(key: &str, value: &str) -> String {
    let (_, text) = PRESETS[0];
    let mut out = String::new();
    let mut replaced = false;
    for line in text.lines() {
        if line.split('=').next().map(str::trim) == Some(key) {
            let _ = writeln!(out, "{key} = {value}");
            replaced = true;
        } else {
            let _ = writeln!(out, "{line}");
        }
    }
    if !replaced {
        let _ = writeln!(out, "{key} = {value}");
    }
    out
}

/// Bad presets: each refused with an error naming the preset, the key and why.
#[test]
fn bad_presets_are_clear_errors() {
    let cases: &[(&str, &str, &str)] = &[
        ("scale", "NaN", "'scale' = 'NaN' refused: not finite"),
        ("ratio", "inf", "not finite"),
        (
            "leaves",
            "-5",
            "'leaves' = '-5' refused: must be in 0..=10000",
        ),
        ("branches", "1, -50, 30, 1", "must be in 0..=1000"),
        ("levels", "4", "'levels' = '4' refused: must be in 1..=3"),
        ("levels", "0", "must be in 1..=3"),
        ("shape", "8", "must be in 0..=7"),
        ("taper", "1, 1, 1", "needs 4 comma-separated values"),
        ("curve_res", "5, 0, 5, 1", "must be in 1..=64"),
        (
            "leaf_shape",
            "star",
            "must be ovate, lanceolate, deltoid or needle",
        ),
        ("class", "fern", "must be 'broadleaf' or 'conifer'"),
        ("height", "3", "unknown parameter 'height'"),
    ];
    for (key, value, needle) in cases {
        let text = aspen_with(key, value);
        let err = Species::parse("test", &text).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::BadPreset(_)));
        assert!(msg.contains("preset 'test'"), "{msg}");
        assert!(msg.contains(needle), "{key}={value}: {msg}");
    }
    // Missing and duplicated parameters.
    let (_, text) = PRESETS[0];
    let missing: String = text
        .lines()
        .filter(|l| !l.starts_with("flare"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(Species::parse("test", &missing)
        .unwrap_err()
        .to_string()
        .contains("'flare' is missing"));
    let twice = format!("{text}flare = 0.5\n");
    assert!(Species::parse("test", &twice)
        .unwrap_err()
        .to_string()
        .contains("given twice"));
    assert!(Species::preset("oak")
        .unwrap_err()
        .to_string()
        .contains("no preset named 'oak'"));
}

/// A preset whose branch counts would make an absurd tree is refused while
/// growing, before any mesh exists.
#[test]
fn absurd_trees_are_refused_before_meshing() {
    let text = aspen_with("branches", "1, 1000, 1000, 1");
    let sp = Species::parse("huge", &text).unwrap();
    let err = grow(
        &sp,
        Detail::default(),
        &mut Pcg32::new(1, TREE_STREAM),
        glam::Vec3::ZERO,
        0.0,
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("would make up to 1001001 stems"),
        "{err}"
    );
}

/// No preset grows below its own base (the ground): the lowest stem point or
/// leaf corner is at the trunk's foot or above (within 1 mm).
#[test]
fn no_preset_grows_into_the_ground() {
    for (name, _) in PRESETS {
        let sp = Species::preset(name).unwrap();
        let tree = grow(
            &sp,
            Detail::default(),
            &mut Pcg32::new(1, TREE_STREAM),
            glam::Vec3::ZERO,
            0.0,
        )
        .unwrap();
        let (lo, _) = tree.stats().bounds;
        assert!(lo.y >= -1e-3, "{name}: lowest point at y = {}", lo.y);
    }
}

/// spec/species.md holds every preset file verbatim.
#[test]
fn spec_lists_every_preset_verbatim() {
    let spec =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/spec/species.md")).unwrap();
    for (name, text) in PRESETS {
        assert!(
            spec.contains(text),
            "spec/species.md does not hold src/presets/{name}.wp as it is"
        );
    }
}
