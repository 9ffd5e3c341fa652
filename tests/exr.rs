//! OpenEXR beside PFM (`sylva render --format`, `spec/formats.md`,
//! "OpenEXR"): the render's EXR read back through the exr crate holds the
//! stages' bits and the provenance attributes; `compare` and `check` read
//! EXR layers and PFM files alike; a broken EXR is bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use sylva::output::{write_render_as, Format, RunInfo};
use sylva::stages::{Stage, StageData};

fn sylva(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sylva"))
        .args(args)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sylva-exr-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Render `scene` at 40×30 through the command line into `dir`.
fn render_cli(dir: &Path, scene: &str, format: &str) -> PathBuf {
    let o = sylva(&[
        "render",
        scene,
        "--out",
        dir.to_str().unwrap(),
        "--width",
        "40",
        "--height",
        "30",
        "--set",
        "sz-size=64",
        "--format",
        format,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    dir.join(scene)
}

/// FNV-1a 64 over `bytes`, written out here from its definition (offset
/// basis cbf29ce484222325, prime 100000001b3), not taken from the library.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

fn read_exr(path: &Path) -> exr::image::FlatImage {
    use exr::prelude::traits::*;
    exr::image::read::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .non_parallel()
        .from_file(path)
        .unwrap()
}

fn text_attribute(
    layer: &exr::image::Layer<exr::image::AnyChannels<exr::image::FlatSamples>>,
    name: &str,
) -> Option<String> {
    let key = exr::meta::attribute::Text::from(name);
    match layer.attributes.other.get(&key) {
        Some(exr::meta::attribute::AttributeValue::Text(t)) => Some(t.to_string()),
        Some(other) => panic!("attribute {name} is not a string: {other:?}"),
        None => None,
    }
}

/// Change value `channel` of pixel `(x, y)` of layer `layer` in an EXR
/// written by sylva (channels `<layer>.R/G/B` or `.Y`) by `delta`, through
/// the exr crate.
fn edit_exr(path: &Path, layer: &str, channel: &str, (x, y): (usize, usize), delta: f32) {
    use exr::prelude::traits::*;
    let mut image = read_exr(path);
    let part = image
        .layer_data
        .iter_mut()
        .find(|l| l.attributes.layer_name.as_ref().map(|t| t.to_string()) == Some(layer.into()))
        .unwrap();
    let w = part.size.0;
    let want = format!("{layer}.{channel}");
    let ch = part
        .channel_data
        .list
        .iter_mut()
        .find(|c| c.name.to_string() == want)
        .unwrap();
    let exr::image::FlatSamples::F32(v) = &mut ch.sample_data else {
        panic!("not f32")
    };
    v[y * w + x] += delta;
    image.write().non_parallel().to_file(path).unwrap();
}

/// Through the library: every float stage of a §1 render is one part of
/// `broadleaf.exr`, named after the stage, channels `<stage>.R/G/B` (or
/// `.Y`) of 32-bit floats with exactly the stage's bits, and the part's
/// attributes name the program, its version, the scene, every setting and
/// the stage's digest (FNV-1a 64 of the raw data, computed here). The 8-bit
/// stages stay PNG only; no PFM is written; the same render twice gives
/// the same bytes.
#[test]
fn an_exr_render_reads_back_with_the_stage_bits_and_attributes() {
    let mut s = sylva::scenes::default_settings("broadleaf").unwrap();
    for (k, v) in [("width", "40"), ("height", "30"), ("sz-size", "64")] {
        s.apply(k, v).unwrap();
    }
    let r = sylva::render::render("broadleaf", &s, &mut |_| {}).unwrap();
    let entries = s.entries();
    let seconds = vec![0.0; r.stages.len()];
    let info = RunInfo {
        scene: r.scene.polygons(),
        settings: &entries,
        seconds: &seconds,
        texel_boxes: 0,
    };
    let d = tmp("library");
    let dir = write_render_as(&d.join("one"), &info, &r.stages, Format::Exr).unwrap();
    let file = dir.join("broadleaf.exr");
    let image = read_exr(&file);

    let floats: Vec<&Stage> = r
        .stages
        .iter()
        .filter(|st| matches!(st.data, StageData::F32 { .. }))
        .collect();
    let names: Vec<&str> = floats.iter().map(|st| st.name).collect();
    assert_eq!(names, ["sz-depth", "sc-position", "a", "b"]);
    assert_eq!(image.layer_data.len(), floats.len());
    let settings: String = entries.iter().map(|(k, v)| format!("{k}={v}\n")).collect();
    for (part, st) in image.layer_data.iter().zip(&floats) {
        let StageData::F32 { channels, data } = &st.data else {
            unreachable!()
        };
        assert_eq!(
            part.attributes.layer_name.as_ref().unwrap().to_string(),
            st.name
        );
        assert_eq!(part.size.0 as u32, st.width, "{}", st.name);
        assert_eq!(part.size.1 as u32, st.height, "{}", st.name);
        let wanted: &[&str] = if *channels == 1 {
            &["Y"]
        } else {
            &["R", "G", "B"]
        };
        // OpenEXR lists channels by name: B, G, R.
        let mut listed: Vec<String> = part
            .channel_data
            .list
            .iter()
            .map(|c| c.name.to_string())
            .collect();
        listed.sort();
        let mut expected: Vec<String> = wanted.iter().map(|c| format!("{}.{c}", st.name)).collect();
        expected.sort();
        assert_eq!(listed, expected);
        for (k, c) in wanted.iter().enumerate() {
            let name = format!("{}.{c}", st.name);
            let ch = part
                .channel_data
                .list
                .iter()
                .find(|x| x.name.to_string() == name)
                .unwrap();
            let exr::image::FlatSamples::F32(v) = &ch.sample_data else {
                panic!("{name} is not f32")
            };
            let stage: Vec<u32> = data
                .iter()
                .skip(k)
                .step_by(*channels as usize)
                .map(|x| x.to_bits())
                .collect();
            let file: Vec<u32> = v.iter().map(|x| x.to_bits()).collect();
            assert!(stage == file, "{name}: the bits differ");
        }
        let raw: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let attr = |n: &str| text_attribute(part, n);
        assert_eq!(
            attr("sylva/digest"),
            Some(format!("{:016x}", fnv1a(&raw))),
            "{}",
            st.name
        );
        assert_eq!(
            attr("sylva/version").as_deref(),
            Some(env!("CARGO_PKG_VERSION"))
        );
        assert_eq!(
            attr("sylva/commit").as_deref(),
            option_env!("SYLVA_GIT_COMMIT")
        );
        assert_eq!(attr("sylva/scene").as_deref(), Some("broadleaf"));
        assert_eq!(attr("sylva/settings"), Some(settings.clone()));
        assert_eq!(
            part.attributes.software_name.as_ref().unwrap().to_string(),
            format!("sylva {}", env!("CARGO_PKG_VERSION"))
        );
        // Lossless: ZIP of 16 scan lines.
        assert_eq!(
            part.encoding.compression,
            exr::compression::Compression::ZIP16
        );
    }
    let files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(!files.iter().any(|f| f.ends_with(".pfm")), "{files:?}");
    for png in [
        "sz-id.ids.png",
        "sc-id.ids.png",
        "shadow-mask.png",
        "final.png",
    ] {
        assert!(files.iter().any(|f| f == png), "{png} missing: {files:?}");
    }
    // The manifest says where each float stage is.
    let manifest = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    for st in &floats {
        let line = manifest
            .lines()
            .find(|l| l.contains(&format!("{{\"name\": \"{}\"", st.name)))
            .unwrap();
        assert!(
            line.contains(&format!(
                "\"data\": \"broadleaf.exr\", \"exr\": \"broadleaf.exr\", \"layer\": \"{}\"",
                st.name
            )),
            "{line}"
        );
    }
    let again = write_render_as(&d.join("two"), &info, &r.stages, Format::Exr).unwrap();
    assert!(
        std::fs::read(&file).unwrap() == std::fs::read(again.join("broadleaf.exr")).unwrap(),
        "two writes of one render differ"
    );
}

/// `--format both`: every float stage's EXR layer compares `exact` with
/// its PFM twin; an EXR of several layers without `#LAYER`, or with a layer
/// it lacks, is bad input naming the layers; a PNG against an EXR layer is
/// refused like a PNG against a PFM.
#[test]
fn compare_of_an_exr_layer_against_its_pfm_twin_passes_exact() {
    let d = tmp("twins");
    let dir = render_cli(&d, "needle-bundle", "both");
    let exr = dir.join("needle-bundle.exr");
    let exr = exr.to_str().unwrap();
    let stages = sylva::stages::SECTION2_STAGES;
    for st in stages {
        let pfm = dir.join(format!("{st}.pfm"));
        let layer = format!("{exr}#{st}");
        let o = sylva(&[
            "compare",
            pfm.to_str().unwrap(),
            &layer,
            "--method",
            "exact",
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{st}: {out}{}", stderr(&o));
        assert!(out.contains("failing pixels 0 of 1200"), "{st}: {out}");
        assert!(out.contains("f32"), "{out}");
    }
    let o = sylva(&["compare", exr, exr]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("layers ('optical-depth', 'transparency'"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let o = sylva(&[
        "compare",
        &format!("{exr}#final"),
        &format!("{exr}#nothing"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no layer 'nothing'"), "{}", stderr(&o));
    let png = dir.join("final.png");
    let o = sylva(&[
        "compare",
        png.to_str().unwrap(),
        &format!("{exr}#final"),
        "--method",
        "threshold",
        "--threshold",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("are not comparable"), "{}", stderr(&o));
}

/// `check` of an EXR-only candidate against a PFM reference (and the other
/// way round) passes every stage with 0 failing pixels; one value of the
/// EXR's `final` raised by 0.25 fails `--stage final --method exact` with
/// exactly 1 failing pixel, and is the worst pixel.
#[test]
fn check_of_an_exr_candidate_against_a_pfm_reference_passes_and_a_changed_pixel_fails() {
    let d = tmp("check");
    let reference = render_cli(&d.join("ref"), "needle-bundle", "pfm");
    let candidate = render_cli(&d.join("cand"), "needle-bundle", "exr");
    assert!(reference.join("final.pfm").is_file());
    assert!(!candidate.join("final.pfm").exists());
    for (r, c) in [(&reference, &candidate), (&candidate, &reference)] {
        let o = sylva(&["check", r.to_str().unwrap(), c.to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
        assert_eq!(out.matches("identical").count(), 8, "{out}");
    }
    edit_exr(
        &candidate.join("needle-bundle.exr"),
        "final",
        "G",
        (7, 5),
        0.25,
    );
    let o = sylva(&[
        "check",
        reference.to_str().unwrap(),
        candidate.to_str().unwrap(),
        "--stage",
        "final",
        "--method",
        "exact",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}{}", stderr(&o));
    let row = out
        .lines()
        .find(|l| l.starts_with("final "))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(row.contains(" 1 (0.08%)"), "{row}");
    assert!(row.contains("FAIL"), "{row}");
    assert!(row.contains("(7, 5, 1:"), "{row}");
}

/// A truncated EXR, one whose header bytes are overwritten, and one whose
/// first part claims a data window 2^24 pixels wide (over
/// `settings::MAX_SIDE`, refused before anything that size is allocated)
/// are bad input: exit 2 and one line naming the file, from `check` and
/// `compare`.
#[test]
fn a_truncated_or_corrupt_exr_is_bad_input_naming_the_file() {
    let d = tmp("broken");
    let reference = render_cli(&d.join("ref"), "needle-bundle", "exr");
    let candidate = render_cli(&d.join("cand"), "needle-bundle", "exr");
    let file = candidate.join("needle-bundle.exr");
    let bytes = std::fs::read(&file).unwrap();
    let mut corrupt = bytes.clone();
    for b in &mut corrupt[8..200] {
        *b = 0xff;
    }
    let mut wide = bytes.clone();
    let key = b"dataWindow\0box2i\0";
    let at = wide.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    // box2i: x min, y min, x max, y max (i32, little-endian); x max = 2^24 − 1.
    wide[at + 8..at + 12].copy_from_slice(&((1i32 << 24) - 1).to_le_bytes());
    let cases = [
        (bytes[..bytes.len() / 2].to_vec(), "not a readable EXR file"),
        (corrupt, "not a readable EXR file"),
        (wide, "over the limit of 16384 a side"),
    ];
    for (broken, why) in cases {
        std::fs::write(&file, &broken).unwrap();
        let o = sylva(&[
            "check",
            reference.to_str().unwrap(),
            candidate.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(file.to_str().unwrap()), "{err}");
        assert!(err.contains(why), "{err}");
        let layer = format!("{}#final", file.to_str().unwrap());
        let o = sylva(&["compare", &layer, &layer]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(file.to_str().unwrap()), "{err}");
    }
}

/// `--format` takes `pfm`, `exr` or `both`; anything else is refused with
/// exit 2 naming the option; the default is `exr`.
#[test]
fn the_format_option_takes_pfm_exr_or_both() {
    assert_eq!(Format::parse("pfm").unwrap(), Format::Pfm);
    assert_eq!(Format::parse("exr").unwrap(), Format::Exr);
    assert_eq!(Format::parse("both").unwrap(), Format::Both);
    assert!(Format::parse("png").is_err());
    assert_eq!(Format::default(), Format::Exr);
    let d = tmp("option");
    let o = sylva(&[
        "render",
        "needle-bundle",
        "--out",
        d.to_str().unwrap(),
        "--format",
        "tiff",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("--format") && err.contains("tiff"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// EXR files written by another program (the OpenEXR Python bindings, 3.5):
/// one with plain `R`, `G`, `B` half-float channels, ZIP, 5×4, values
/// `R = x/4`, `G = y/2`, `B = (x + y)/8`; one with a single `Y` f32
/// channel, uncompressed, 3×2, values `k + 0.5` for pixel k. Each is one
/// layer, so it reads without `#LAYER`; the halves widen exactly.
#[test]
fn a_single_layer_exr_from_another_writer_reads_without_a_layer_name() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/corpus/picture");
    let rgb = sylva::compare::read_picture(&corpus.join("openexr-rgb-half-5x4.exr")).unwrap();
    assert_eq!(
        (rgb.width, rgb.height, rgb.channels, rgb.float),
        (5, 4, 3, true)
    );
    for y in 0..4u32 {
        for x in 0..5u32 {
            let want = [x as f32 / 4.0, y as f32 / 2.0, (x + y) as f32 / 8.0];
            for (c, v) in want.iter().enumerate() {
                assert_eq!(rgb.at(x, y, c as u8), *v, "({x}, {y}) channel {c}");
            }
        }
    }
    let grey = sylva::compare::read_picture(&corpus.join("openexr-y-float-3x2.exr")).unwrap();
    assert_eq!((grey.width, grey.height, grey.channels), (3, 2, 1));
    assert_eq!(grey.data, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5]);
    // A layer it does not have is refused, naming the one it has ('').
    let e = sylva::compare::read_picture(&corpus.join("openexr-y-float-3x2.exr#final"));
    assert!(format!("{}", e.unwrap_err()).contains("no layer 'final' (layers: '')"));
}

/// One ZIP block as OpenEXR defines it, undone by hand: inflate, add the
/// differences back (minus 128), put the even bytes and the odd bytes back
/// in turn; that gives the samples again. A block that cannot shrink is
/// stored as it is.
#[test]
fn an_exr_zip_block_undone_by_hand_gives_the_samples() {
    use sylva::output::exr_zip_block;
    let raw: Vec<u8> = (0..3000u32)
        .flat_map(|i| ((i / 7) as f32 * 0.25).to_le_bytes())
        .collect();
    let mut scratch = Vec::new();
    let zipped = exr_zip_block(&raw, &mut scratch);
    assert!(zipped.len() < raw.len() / 4, "{} bytes", zipped.len());
    let mut t = miniz_oxide::inflate::decompress_to_vec_zlib(&zipped).unwrap();
    for i in 1..t.len() {
        t[i] = (t[i - 1] as i32 + t[i] as i32 - 128) as u8;
    }
    let half = t.len().div_ceil(2);
    let mut back = Vec::new();
    for i in 0..half {
        back.push(t[i]);
        if half + i < t.len() {
            back.push(t[half + i]);
        }
    }
    assert_eq!(back, raw);
    // Eleven bytes of noise cannot shrink under zlib's six bytes of framing.
    let noise = [7u8, 200, 13, 99, 250, 1, 64, 128, 33, 177, 90];
    assert_eq!(exr_zip_block(&noise, &mut scratch), noise.to_vec());
}
