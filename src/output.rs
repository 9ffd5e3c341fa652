//! File output (feature `std`): stage files, the manifest, PFM.
//!
//! Layout and formats are in `spec/formats.md`. A render is written into a
//! temporary folder beside the target and renamed into place only when every
//! file is written, so a failed render leaves any earlier result untouched.

use crate::error::Error;
use crate::json::{self, Pairs, F32, F64};
use crate::scene::Scene;
use crate::stages::{Stage, StageData};
use serde::Serialize;
use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

pub(crate) fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io(format!("{}: {e}", path.display()))
}

/// Encode a PFM (Portable Float Map): `PF` (3 channels) or `Pf` (1), scale
/// `-1.0` (little-endian), rows **bottom to top** as the format requires.
pub fn encode_pfm(width: u32, height: u32, channels: u8, data: &[f32]) -> Vec<u8> {
    let magic = if channels == 3 { "PF" } else { "Pf" };
    let header = format!("{magic}\n{width} {height}\n-1.0\n");
    let row = width as usize * channels as usize;
    let mut out = Vec::with_capacity(header.len() + 4 * row * height as usize);
    out.extend_from_slice(header.as_bytes());
    for y in (0..height as usize).rev() {
        for v in &data[y * row..(y + 1) * row] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Decode a PFM written by [`encode_pfm`] (or any little- or big-endian PFM):
/// returns width, height, channels and the data top row first.
pub fn decode_pfm(bytes: &[u8]) -> Result<(u32, u32, u8, Vec<f32>), Error> {
    let bad = |why: &str| Error::Io(format!("not a PFM file: {why}"));
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(bad("header ends early"));
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).to_string());
    }
    pos += 1; // the single whitespace byte after the scale
    let channels = match fields[0].as_str() {
        "PF" => 3u8,
        "Pf" => 1u8,
        _ => return Err(bad("magic is not PF or Pf")),
    };
    let w: u32 = fields[1].parse().map_err(|_| bad("width"))?;
    let h: u32 = fields[2].parse().map_err(|_| bad("height"))?;
    let scale: f32 = fields[3].parse().map_err(|_| bad("scale"))?;
    let n = (w as u64) * (h as u64) * channels as u64;
    if bytes.len() < pos || (bytes.len() - pos) as u64 != n * 4 {
        return Err(bad("data length does not match the header"));
    }
    let little = scale < 0.0;
    let row = w as usize * channels as usize;
    let mut data = vec![0.0f32; n as usize];
    for (k, chunk) in bytes[pos..].chunks_exact(4).enumerate() {
        let b = [chunk[0], chunk[1], chunk[2], chunk[3]];
        let v = if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        };
        let (file_row, col) = (k / row, k % row);
        data[(h as usize - 1 - file_row) * row + col] = v;
    }
    Ok((w, h, channels, data))
}

/// The deflate of every PNG a render writes: `image`'s fastest that still
/// compresses (the `fdeflate` coder made for PNG). The stages' digests are
/// of their raw data, so the PNG's compression changes no digest.
pub const PNG_COMPRESSION: image::codecs::png::CompressionType =
    image::codecs::png::CompressionType::Fast;
/// The PNG row filter: `Sub` (each byte less the one to its left) on every
/// row. Against the adaptive choice per row (`image`'s default), it
/// encodes a `broadleaf-1m` render's PNGs in about two thirds of the time
/// for files 1.5 % larger (`spec/decisions.md`, "OpenEXR beside PFM").
pub const PNG_FILTER: image::codecs::png::FilterType = image::codecs::png::FilterType::Sub;

fn png(path: &Path, width: u32, height: u32, channels: u8, data: &[u8]) -> Result<(), Error> {
    let color = if channels == 1 {
        image::ExtendedColorType::L8
    } else {
        image::ExtendedColorType::Rgb8
    };
    use image::codecs::png::PngEncoder;
    use image::ImageEncoder;
    let file = fs::File::create(path).map_err(|e| io(path, e))?;
    // PNG_COMPRESSION and PNG_FILTER: `spec/decisions.md`, "OpenEXR beside PFM".
    PngEncoder::new_with_quality(std::io::BufWriter::new(file), PNG_COMPRESSION, PNG_FILTER)
        .write_image(data, width, height, color)
        .map_err(|e| io(path, e))
}

pub(crate) fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut f = fs::File::create(path).map_err(|e| io(path, e))?;
    f.write_all(bytes).map_err(|e| io(path, e))
}

/// How a render writes its float stages (`sylva render --format`):
/// one PFM per stage, one OpenEXR file for the render with a layer per
/// stage, or both. 8-bit and ID stages are PNG in every format
/// (`spec/formats.md`, "OpenEXR").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    /// `<stage>.pfm` per float stage.
    Pfm,
    /// `<scene>.exr` with one layer per float stage (the default:
    /// `spec/decisions.md`, "OpenEXR beside PFM").
    #[default]
    Exr,
    /// Both of the above; the manifest's `data` names the PFM.
    Both,
}

impl Format {
    /// The names `--format` takes, in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["pfm", "exr", "both"];

    /// Parse `pfm`, `exr` or `both`.
    pub fn parse(s: &str) -> Result<Format, Error> {
        match s {
            "pfm" => Ok(Format::Pfm),
            "exr" => Ok(Format::Exr),
            "both" => Ok(Format::Both),
            _ => Err(Error::BadSetting {
                key: String::from("--format"),
                value: s.to_string(),
                reason: String::from("want pfm, exr or both"),
            }),
        }
    }

    /// Whether float stages are written as PFM.
    pub fn pfm(self) -> bool {
        self != Format::Exr
    }

    /// Whether float stages are written into the render's EXR.
    pub fn exr(self) -> bool {
        self != Format::Pfm
    }
}

impl core::str::FromStr for Format {
    type Err = Error;
    fn from_str(s: &str) -> Result<Format, Error> {
        Format::parse(s)
    }
}

/// The render's OpenEXR file: `<scene>.exr`.
pub fn exr_file(scene: &str) -> String {
    format!("{scene}.exr")
}

/// The files of one stage as the PFM format writes them: `(view file,
/// lossless file)`.
pub fn stage_files(stage: &Stage) -> (String, String) {
    let view = format!("{}.png", stage.name);
    let data = match &stage.data {
        StageData::F32 { .. } => format!("{}.pfm", stage.name),
        _ if view_is_data(stage) => view.clone(),
        StageData::U8 { .. } => format!("{}.ids.png", stage.name),
    };
    (view, data)
}

/// Where a render in `format` keeps one stage: `(view file, data file,
/// EXR layer)`. The layer is `Some` when the render's EXR holds the stage
/// (float stages with `exr` or `both`); the data file is the EXR only with
/// `exr` (with `both` it is the PFM).
pub fn stage_location(
    stage: &Stage,
    scene: &str,
    format: Format,
) -> (String, String, Option<String>) {
    let (view, data) = stage_files(stage);
    match &stage.data {
        StageData::F32 { .. } if format.exr() => {
            let data = if format.pfm() { data } else { exr_file(scene) };
            (view, data, Some(stage.name.to_string()))
        }
        _ => (view, data, None),
    }
}

/// True when a u8 stage's view shows its data exactly (RGB data, or one
/// channel shown as grey), so one PNG serves as both.
pub fn view_is_data(stage: &Stage) -> bool {
    match &stage.data {
        StageData::U8 { channels: 3, data } => *data == stage.view,
        StageData::U8 { channels: 1, data } => data
            .iter()
            .enumerate()
            .all(|(i, v)| stage.view[3 * i..3 * i + 3] == [*v, *v, *v]),
        _ => false,
    }
}

/// Write one stage's files into `dir` as the PFM format does.
pub fn write_stage(dir: &Path, stage: &Stage) -> Result<(), Error> {
    write_stage_as(dir, stage, Format::Pfm)
}

/// Write one stage's own files into `dir`: its PNG view, and its PFM or
/// ID PNG unless `format` keeps the data only in the render's EXR.
pub fn write_stage_as(dir: &Path, stage: &Stage, format: Format) -> Result<(), Error> {
    let (view, data) = stage_files(stage);
    match &stage.data {
        StageData::U8 {
            channels: 1,
            data: d,
        } if view_is_data(stage) => png(&dir.join(&view), stage.width, stage.height, 1, d)?,
        _ => png(&dir.join(&view), stage.width, stage.height, 3, &stage.view)?,
    }
    if data != view {
        match &stage.data {
            StageData::F32 { channels, data: d } if format.pfm() => write_bytes(
                &dir.join(&data),
                &encode_pfm(stage.width, stage.height, *channels, d),
            )?,
            StageData::F32 { .. } => {}
            StageData::U8 { channels, data: d } => {
                png(&dir.join(&data), stage.width, stage.height, *channels, d)?
            }
        }
    }
    Ok(())
}

/// The name of a one-channel stage's channel in the EXR (`<stage>.Y`).
pub const EXR_GREY: &str = "Y";
/// The names of a three-channel stage's channels in the EXR, in data order
/// (`<stage>.R`, `.G`, `.B`; also for `sc-position`'s x, y, z).
pub const EXR_RGB: [&str; 3] = ["R", "G", "B"];

/// The provenance and settings attributes of every part of a render's EXR,
/// and the stage's digest: `(name, value)`, all of type `string`
/// (`spec/formats.md`, "OpenEXR").
fn exr_attributes(info: &RunInfo, digest: u64) -> Vec<(&'static str, String)> {
    let mut a = vec![("sylva/version", String::from(GENERATOR.version))];
    if let Some(c) = GENERATOR.commit {
        a.push(("sylva/commit", String::from(c)));
    }
    a.push(("sylva/scene", info.scene.name.clone()));
    let mut settings = String::new();
    for (k, v) in info.settings {
        let _ = writeln!(settings, "{k}={v}");
    }
    a.push(("sylva/settings", settings));
    a.push(("sylva/digest", format!("{digest:016x}")));
    a
}

/// The render's OpenEXR file: one part per float stage (stage order), the
/// part named after the stage, its channels `<stage>.R`, `.G`, `.B` or
/// `<stage>.Y` as 32-bit floats (the stage's bits), ZIP-compressed in
/// blocks of 16 scan lines ([`EXR_ZIP_LEVEL`]), top row first; `software`
/// and the `sylva/…` attributes (version, commit when known, scene,
/// settings, digest) in every part. `None` when no stage is float. The same render gives the
/// same bytes: each header's attributes are in name order
/// ([`sort_exr_attributes`]).
pub fn encode_exr(info: &RunInfo, stages: &[Stage]) -> Result<Option<Vec<u8>>, Error> {
    let digests = crate::stages::digests(stages);
    encode_exr_with(info, stages, &digests)
}

/// The deflate level of the EXR's ZIP blocks (1 of zlib's 0–9): the
/// fastest level that still finds repeats. The file is lossless at any
/// level; level 1 writes `broadleaf-1m`'s float stages about three times
/// as fast as the exr crate's level 4, in a file about a sixth larger
/// (`spec/decisions.md`, "OpenEXR beside PFM").
pub const EXR_ZIP_LEVEL: u8 = 1;

/// Scan lines in one ZIP block of the EXR (OpenEXR's `ZIP_COMPRESSION`).
const EXR_ZIP_LINES: usize = 16;

/// [`encode_exr`] with each stage's digest already computed. The headers and
/// offset tables are the exr crate's; each block is compressed here
/// ([`exr_zip_block`]), straight from the stage's data.
fn encode_exr_with(
    info: &RunInfo,
    stages: &[Stage],
    digests: &[u64],
) -> Result<Option<Vec<u8>>, Error> {
    use exr::block::chunk::{Chunk, CompressedBlock, CompressedScanLineBlock};
    use exr::block::writer::ChunksWriter;
    use exr::compression::Compression;
    use exr::meta::attribute::{
        AttributeValue, ChannelDescription, IntegerBounds, LineOrder, SampleType, Text,
    };
    use exr::meta::header::{Header, ImageAttributes, LayerAttributes};
    use exr::meta::BlockDescription;
    let text = |s: &str| Text::from_slice_unchecked(s.as_bytes());
    let display = stages
        .iter()
        .find(|st| st.name == "final")
        .or_else(|| {
            stages
                .iter()
                .find(|st| matches!(st.data, StageData::F32 { .. }))
        })
        .map(|st| (st.width as usize, st.height as usize));
    let Some(display) = display else {
        return Ok(None);
    };
    let shared = ImageAttributes::new(IntegerBounds::from_dimensions(display));
    let mut headers = exr::meta::Headers::new();
    // Per part: the stage's data, its channel count, and its channels' data
    // indices in the file's (name) order.
    let mut parts: Vec<(&Stage, &[f32], usize, Vec<usize>)> = Vec::new();
    for (st, digest) in stages.iter().zip(digests) {
        let StageData::F32 { channels, data } = &st.data else {
            continue;
        };
        let names: &[&str] = if *channels == 1 {
            &[EXR_GREY]
        } else {
            &EXR_RGB
        };
        let mut order: Vec<usize> = (0..names.len()).collect();
        order.sort_by(|a, b| names[*a].cmp(names[*b]));
        let list = order
            .iter()
            .map(|k| {
                ChannelDescription::named(
                    text(&format!("{}.{}", st.name, names[*k])),
                    SampleType::F32,
                )
            })
            .collect();
        let mut attributes = LayerAttributes::named(text(st.name));
        attributes.software_name = Some(text(&format!("sylva {}", GENERATOR.version)));
        for (k, v) in exr_attributes(info, *digest) {
            attributes
                .other
                .insert(text(k), AttributeValue::Text(text(&v)));
        }
        let mut header = Header::new(text(st.name), (st.width as usize, st.height as usize), list)
            .with_encoding(
                Compression::ZIP16,
                BlockDescription::ScanLines,
                LineOrder::Increasing,
            );
        header.shared_attributes = shared.clone();
        header.own_attributes = attributes;
        headers.push(header);
        parts.push((st, data, *channels as usize, order));
    }
    if parts.is_empty() {
        return Ok(None);
    }
    let mut bytes = std::io::Cursor::new(Vec::new());
    let mut raw = Vec::new();
    let mut scratch = Vec::new();
    exr::block::write(&mut bytes, headers, true, |_, writer| {
        for (layer_index, (st, data, n, order)) in parts.iter().enumerate() {
            let (w, h) = (st.width as usize, st.height as usize);
            for (block, y0) in (0..h).step_by(EXR_ZIP_LINES).enumerate() {
                let lines = (y0 + EXR_ZIP_LINES).min(h) - y0;
                raw.clear();
                raw.resize(lines * w * n * 4, 0);
                // Per line, per channel in name order, the line's samples.
                let mut out = raw.chunks_exact_mut(4 * w);
                for y in y0..y0 + lines {
                    let row = &data[y * w * n..(y + 1) * w * n];
                    for (k, line) in order.iter().zip(&mut out) {
                        let samples = row.iter().skip(*k).step_by(*n);
                        for (b, v) in line.chunks_exact_mut(4).zip(samples) {
                            b.copy_from_slice(&v.to_le_bytes());
                        }
                    }
                }
                let chunk = Chunk {
                    layer_index,
                    compressed_block: CompressedBlock::ScanLine(CompressedScanLineBlock {
                        y_coordinate: y0 as i32,
                        compressed_pixels_le: exr_zip_block(&raw, &mut scratch),
                    }),
                };
                writer.write_chunk(block, chunk)?;
            }
        }
        Ok(())
    })
    .map_err(|e| Error::Io(format!("writing the EXR: {e}")))?;
    let mut bytes = bytes.into_inner();
    sort_exr_attributes(&mut bytes)?;
    Ok(Some(bytes))
}

/// One block of OpenEXR's `ZIP_COMPRESSION`: the little-endian samples
/// `raw` split into their even and odd bytes, each byte after the first
/// replaced by its difference to the one before plus 128 (mod 256), then
/// zlib at [`EXR_ZIP_LEVEL`].
/// A block that would not shrink is stored as `raw`, as the format says.
pub fn exr_zip_block(raw: &[u8], scratch: &mut Vec<u8>) -> Vec<u8> {
    let n = raw.len();
    let half = n.div_ceil(2);
    // `scratch` holds the split bytes, then (after them) their differences.
    scratch.clear();
    scratch.resize(2 * n, 0);
    let (split, diff) = scratch.split_at_mut(n);
    let (even, odd) = split.split_at_mut(half);
    let pairs = raw.chunks_exact(2);
    if let [last] = pairs.remainder() {
        even[half - 1] = *last;
    }
    for ((e, o), pair) in even.iter_mut().zip(odd.iter_mut()).zip(pairs) {
        *e = pair[0];
        *o = pair[1];
    }
    if let (Some(d0), Some(s0)) = (diff.first_mut(), split.first()) {
        *d0 = *s0;
    }
    for (d, w) in diff.iter_mut().skip(1).zip(split.windows(2)) {
        *d = w[1].wrapping_sub(w[0]).wrapping_add(128);
    }
    let zipped = miniz_oxide::deflate::compress_to_vec_zlib(diff, EXR_ZIP_LEVEL);
    if zipped.len() < n {
        zipped
    } else {
        raw.to_vec()
    }
}

/// Put the attributes of each header of an OpenEXR file in byte order of
/// their names, in place. The exr crate keeps custom attributes in a hash
/// map, so without this their order (never their content) would change
/// from run to run. OpenEXR readers take attributes in any order, and the
/// headers keep their length, so the offset tables stay right.
pub fn sort_exr_attributes(bytes: &mut [u8]) -> Result<(), Error> {
    let bad = || Error::Io(String::from("not an EXR header this program wrote"));
    if bytes.len() < 8 || bytes[..4] != EXR_MAGIC {
        return Err(bad());
    }
    let multipart = bytes[5] & 0x10 != 0;
    let mut pos = 8;
    loop {
        // One header: attributes `name\0 type\0 size:i32 value`, then a 0 byte.
        let start = pos;
        let mut attrs: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
        while *bytes.get(pos).ok_or_else(bad)? != 0 {
            let a = pos;
            for _ in 0..2 {
                while *bytes.get(pos).ok_or_else(bad)? != 0 {
                    pos += 1;
                }
                pos += 1;
            }
            let size = bytes.get(pos..pos + 4).ok_or_else(bad)?;
            let size = i32::from_le_bytes([size[0], size[1], size[2], size[3]]);
            let size = usize::try_from(size).map_err(|_| bad())?;
            let name_end = a + bytes[a..].iter().position(|b| *b == 0).ok_or_else(bad)?;
            pos += 4 + size;
            let all = bytes.get(a..pos).ok_or_else(bad)?.to_vec();
            attrs.push((bytes[a..name_end].to_vec(), all));
        }
        attrs.sort_by(|x, y| x.0.cmp(&y.0));
        let sorted: Vec<u8> = attrs.into_iter().flat_map(|(_, all)| all).collect();
        bytes[start..start + sorted.len()].copy_from_slice(&sorted);
        pos += 1;
        // A multi-part file ends its header list with an empty header.
        if !multipart || *bytes.get(pos).ok_or_else(bad)? == 0 {
            return Ok(());
        }
    }
}

/// The first four bytes of every OpenEXR file.
pub const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// What the manifest records besides the stages.
pub struct RunInfo<'a> {
    /// The scene rendered.
    pub scene: &'a Scene,
    /// `(key, value)` of every setting.
    pub settings: &'a [(&'static str, String)],
    /// Seconds per stage, in stage order.
    pub seconds: &'a [f64],
    /// Texel boxes (§2 scenes; 0 for §1).
    pub texel_boxes: usize,
}

/// One tree of the manifest and of `scene.json`.
#[derive(Serialize)]
struct TreeJson<'a> {
    species: &'a str,
    position: [F32; 3],
    stems: usize,
    leaves: usize,
    first_triangle: usize,
    triangles: usize,
    technique: &'a str,
    screen_fraction: F32,
    distance: F32,
}

fn trees_json(scene: &Scene) -> Vec<TreeJson<'_>> {
    scene
        .trees
        .iter()
        .map(|t| TreeJson {
            species: &t.species,
            position: json::vec3(t.position),
            stems: t.stems,
            leaves: t.leaves,
            first_triangle: t.first_triangle,
            triangles: t.triangles,
            technique: &t.technique,
            screen_fraction: F32(t.screen_fraction),
            distance: F32(t.distance),
        })
        .collect()
}

#[derive(Serialize)]
struct CompareJson {
    method: &'static str,
    threshold: F64,
    max_failing: &'static str,
}

#[derive(Serialize)]
struct StageJson {
    name: &'static str,
    width: u32,
    height: u32,
    #[serde(rename = "type")]
    kind: &'static str,
    channels: u8,
    view: String,
    data: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    exr: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    layer: Option<String>,
    digest: String,
    seconds: F64,
    compare: CompareJson,
}

/// Which program wrote a file: name, version, and the git commit it was
/// built from when the build said (`SYLVA_GIT_COMMIT` at build time),
/// else `null`.
#[derive(Serialize)]
struct GeneratorJson {
    name: &'static str,
    version: &'static str,
    commit: Option<&'static str>,
}

/// This build of sylva, as written into `manifest.json` and `scene.json`.
const GENERATOR: GeneratorJson = GeneratorJson {
    name: "sylva",
    version: env!("CARGO_PKG_VERSION"),
    commit: option_env!("SYLVA_GIT_COMMIT"),
};

#[derive(Serialize)]
struct ManifestJson<'a> {
    generator: GeneratorJson,
    scene: &'a str,
    width: u32,
    height: u32,
    settings: Pairs<'a>,
    triangles: usize,
    texel_boxes: usize,
    leaf_triangles: usize,
    triangles_in_view: usize,
    trees: Vec<TreeJson<'a>>,
    stages: Vec<StageJson>,
}

/// The manifest: scene, size, settings, triangle counts, trees, per stage its
/// files, channel layout, digest, seconds (to the microsecond) and
/// recommended comparison; each tree and each stage on one line. Files as
/// the default [`Format`] writes them.
pub fn manifest_json(info: &RunInfo, stages: &[Stage]) -> String {
    manifest_json_as(info, stages, Format::default())
}

/// [`manifest_json`] of a render written in `format`: a stage the render's
/// EXR holds has `"exr"` (the file) and `"layer"`; `"data"` is the file
/// `sylva check` reads (the EXR only with `exr`).
pub fn manifest_json_as(info: &RunInfo, stages: &[Stage], format: Format) -> String {
    let digests = crate::stages::digests(stages);
    manifest_json_with(info, stages, format, &digests)
}

/// [`manifest_json_as`] with each stage's digest already computed.
fn manifest_json_with(info: &RunInfo, stages: &[Stage], format: Format, digests: &[u64]) -> String {
    let (w, h) = stages
        .iter()
        .find(|st| st.name == "final")
        .map(|st| (st.width, st.height))
        .unwrap_or((0, 0));
    let scene = info.scene;
    let aspect = if h > 0 { w as f32 / h as f32 } else { 1.0 };
    let stages = stages
        .iter()
        .enumerate()
        .map(|(i, st)| {
            let (view, data, layer) = stage_location(st, &scene.name, format);
            let (method, threshold, max_failing) = crate::stages::recommended_comparison(st);
            let secs = info.seconds.get(i).copied().unwrap_or(0.0);
            StageJson {
                name: st.name,
                width: st.width,
                height: st.height,
                kind: match st.data {
                    StageData::U8 { .. } => "u8",
                    StageData::F32 { .. } => "f32",
                },
                channels: st.data.channels(),
                view,
                data,
                exr: layer.as_ref().map(|_| exr_file(&scene.name)),
                layer,
                digest: format!("{:016x}", digests[i]),
                seconds: F64(crate::math::round64(secs * 1e6) / 1e6),
                compare: CompareJson {
                    method,
                    threshold: F64(threshold),
                    max_failing,
                },
            }
        })
        .collect();
    json::to_string(
        &ManifestJson {
            generator: GENERATOR,
            scene: &scene.name,
            width: w,
            height: h,
            settings: Pairs(info.settings),
            triangles: scene.mesh.triangles.len(),
            texel_boxes: info.texel_boxes,
            leaf_triangles: scene.trees.iter().map(|t| 2 * t.leaves).sum(),
            triangles_in_view: scene.triangles_in_view(aspect),
            trees: trees_json(scene),
            stages,
        },
        2,
    )
}

/// Write a folder atomically: `fill` writes into `out_dir/.<name>.partial`,
/// which is then renamed to `out_dir/<name>` (replacing an earlier one only
/// then). On failure the partial folder is removed and an earlier result stays.
pub fn write_atomically(
    out_dir: &Path,
    name: &str,
    fill: impl FnOnce(&Path) -> Result<(), Error>,
) -> Result<PathBuf, Error> {
    fs::create_dir_all(out_dir).map_err(|e| io(out_dir, e))?;
    let target = out_dir.join(name);
    let partial = out_dir.join(format!(".{name}.partial"));
    if partial.exists() {
        fs::remove_dir_all(&partial).map_err(|e| io(&partial, e))?;
    }
    fs::create_dir(&partial).map_err(|e| io(&partial, e))?;
    if let Err(e) = fill(&partial) {
        let _ = fs::remove_dir_all(&partial);
        return Err(e);
    }
    let old = out_dir.join(format!(".{name}.old"));
    if target.exists() {
        if old.exists() {
            fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
        }
        fs::rename(&target, &old).map_err(|e| io(&target, e))?;
    }
    fs::rename(&partial, &target).map_err(|e| io(&target, e))?;
    if old.exists() {
        fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
    }
    Ok(target)
}

/// Write every stage and the manifest to `out_dir/<scene>/`, atomically,
/// in the default [`Format`].
pub fn write_render(out_dir: &Path, info: &RunInfo, stages: &[Stage]) -> Result<PathBuf, Error> {
    write_render_as(out_dir, info, stages, Format::default())
}

/// [`write_render`] in `format`: float stages as PFM files, as layers of
/// `<scene>.exr` ([`encode_exr`]), or both.
pub fn write_render_as(
    out_dir: &Path,
    info: &RunInfo,
    stages: &[Stage],
    format: Format,
) -> Result<PathBuf, Error> {
    write_render_in(out_dir, &info.scene.name, info, stages, format)
}

/// [`write_render_as`] into `out_dir/<name>/` (`sylva animate`'s
/// `frame-NNNN`); the EXR keeps the scene's name.
pub fn write_render_in(
    out_dir: &Path,
    name: &str,
    info: &RunInfo,
    stages: &[Stage],
    format: Format,
) -> Result<PathBuf, Error> {
    // Each digest once, for the EXR's attributes and the manifest.
    let digests = crate::stages::digests(stages);
    write_atomically(out_dir, name, |dir| {
        for st in stages {
            write_stage_as(dir, st, format)?;
        }
        if format.exr() {
            if let Some(bytes) = encode_exr_with(info, stages, &digests)? {
                write_bytes(&dir.join(exr_file(&info.scene.name)), &bytes)?;
            }
        }
        write_bytes(
            &dir.join("manifest.json"),
            manifest_json_with(info, stages, format, &digests).as_bytes(),
        )
    })
}

/// The Wavefront OBJ of a scene: every vertex (`v`, `vt`, `vn` share one
/// index), then faces in ID order (face k, counting from 1, has IDcolor k),
/// with `usemtl` where the surface changes.
pub fn scene_obj(scene: &Scene) -> String {
    let m = &scene.mesh;
    let mut s = String::with_capacity(m.positions.len() * 80 + m.triangles.len() * 40);
    let _ = writeln!(
        s,
        "# sylva export of '{}': face k (from 1) has IDcolor k",
        scene.name
    );
    let _ = writeln!(
        s,
        "# {} vertices, {} faces",
        m.positions.len(),
        m.triangles.len()
    );
    s.push_str("mtllib scene.mtl\n");
    for p in &m.positions {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in &m.uvs {
        let _ = writeln!(s, "vt {} {}", t.x, t.y);
    }
    for n in &m.normals {
        let _ = writeln!(s, "vn {} {} {}", n.x, n.y, n.z);
    }
    let mut current = u16::MAX;
    for t in &m.triangles {
        if t.surface != current {
            current = t.surface;
            let _ = writeln!(s, "usemtl {}", scene.surfaces[current as usize].name);
        }
        let [a, b, c] = t.v.map(|v| v + 1);
        let _ = writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}");
    }
    s
}

fn texture_file(i: usize) -> String {
    format!("texture-{i}.png")
}

/// The MTL of a scene: one material per surface with its GL colours and texture.
pub fn scene_mtl(scene: &Scene) -> String {
    let mut s = String::from(
        "# sylva materials: GL 1.1 material colours; textures GL_MODULATE, GL_NEAREST, GL_REPEAT\n",
    );
    for surf in &scene.surfaces {
        let m = &surf.material;
        let _ = writeln!(s, "newmtl {}", surf.name);
        let _ = writeln!(s, "Ka {} {} {}", m.ambient.x, m.ambient.y, m.ambient.z);
        let _ = writeln!(s, "Kd {} {} {}", m.diffuse.x, m.diffuse.y, m.diffuse.z);
        let _ = writeln!(s, "Ks {} {} {}", m.specular.x, m.specular.y, m.specular.z);
        let _ = writeln!(s, "Ke {} {} {}", m.emission.x, m.emission.y, m.emission.z);
        let _ = writeln!(s, "Ns {}", m.shininess);
        if let Some(t) = surf.texture {
            let _ = writeln!(s, "map_Kd {}", texture_file(t));
            if surf.alpha_test {
                let _ = writeln!(s, "map_d {}", texture_file(t));
                let _ = writeln!(
                    s,
                    "# alpha test: GL_GREATER {}",
                    crate::scene::ALPHA_TEST_REF
                );
            }
        }
    }
    s
}

#[derive(Serialize)]
struct ImageJson {
    width: u32,
    height: u32,
}

#[derive(Serialize)]
struct CameraJson {
    eye: [F32; 3],
    target: [F32; 3],
    up: [F32; 3],
    fovy_deg: F32,
    aspect: F32,
    near: F32,
    far: F32,
    clip_from_world: [F32; 16],
}

#[derive(Serialize)]
struct SunJson {
    to_light: [F32; 3],
    scene_ambient: [F32; 4],
    ambient: [F32; 4],
    diffuse: [F32; 4],
    specular: [F32; 4],
}

#[derive(Serialize)]
struct SzBufferJson {
    width: u32,
    height: u32,
    clip_from_world: [F32; 16],
    fitted_to: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    fit_box: Option<[[F32; 3]; 2]>,
    fit_margin: F32,
    light_up_switch: F32,
    min_half_extent: F32,
}

#[derive(Serialize)]
struct ConstantsJson {
    subpixel_bits: u32,
    depth_clear: F32,
    alpha_test_ref: F32,
    two_sided_lighting: bool,
    local_viewer: bool,
    texture_env: &'static str,
    texture_filter: &'static str,
    texture_wrap: &'static str,
    depth_func: &'static str,
}

#[derive(Serialize)]
struct SurfaceJson<'a> {
    name: &'a str,
    ambient: [F32; 4],
    diffuse: [F32; 4],
    specular: [F32; 4],
    emission: [F32; 4],
    shininess: F32,
    texture: Option<String>,
    alpha_test: bool,
}

#[derive(Serialize)]
struct SceneJson<'a> {
    generator: GeneratorJson,
    scene: &'a str,
    document: &'static str,
    image: ImageJson,
    camera: CameraJson,
    sun: SunJson,
    sz_buffer: SzBufferJson,
    sky: [F32; 3],
    constants: ConstantsJson,
    surfaces: Vec<SurfaceJson<'a>>,
    triangles: usize,
    trees: Vec<TreeJson<'a>>,
    settings: Pairs<'a>,
}

/// `scene.json`: camera, sun, SZ-buffer, image size, surfaces and every
/// constant a renderer needs to draw exactly what sylva draws.
pub fn scene_json(scene: &Scene, settings: &crate::settings::Settings) -> String {
    scene_json_fitted(scene, settings, None)
}

/// [`scene_json`] of a scene whose SZ-buffer is fitted to the world box
/// `fit` (a landscape's `sz_bounds`, a polygon scene's `sz_extent`): the
/// SZ-buffer's `clip_from_world` is then
/// [`crate::section1::light_clip_from_bounds`] of that box, the matrix the
/// render uses, and `fitted_to` says `"box"` with the box.
pub fn scene_json_fitted(
    scene: &Scene,
    settings: &crate::settings::Settings,
    fit: Option<(glam::Vec3, glam::Vec3)>,
) -> String {
    let c = &scene.camera;
    let l = &scene.light;
    let aspect = settings.width as f32 / settings.height as f32;
    let entries = settings.entries();
    let doc = SceneJson {
        generator: GENERATOR,
        scene: &scene.name,
        document: crate::scene2::DOCUMENT_FILE,
        image: ImageJson {
            width: settings.width,
            height: settings.height,
        },
        camera: CameraJson {
            eye: json::vec3(c.eye),
            target: json::vec3(c.target),
            up: json::vec3(c.up),
            fovy_deg: F32(c.fovy_deg),
            aspect: F32(aspect),
            near: F32(c.near),
            far: F32(c.far),
            clip_from_world: json::mat4(&c.clip_from_world(aspect)),
        },
        sun: SunJson {
            to_light: json::vec3(l.to_light),
            scene_ambient: json::vec4(l.scene_ambient),
            ambient: json::vec4(l.ambient),
            diffuse: json::vec4(l.diffuse),
            specular: json::vec4(l.specular),
        },
        sz_buffer: SzBufferJson {
            width: settings.sz_size,
            height: settings.sz_size,
            clip_from_world: json::mat4(&match fit {
                None => crate::section1::light_clip_from_world(scene),
                Some((lo, hi)) => {
                    crate::section1::light_clip_from_bounds(scene.light.to_light, lo, hi)
                }
            }),
            fitted_to: match fit {
                None => "vertices",
                Some(_) => "box",
            },
            fit_box: fit.map(|(lo, hi)| [json::vec3(lo), json::vec3(hi)]),
            fit_margin: F32(crate::section1::SZ_FIT_MARGIN),
            light_up_switch: F32(crate::section1::LIGHT_UP_SWITCH),
            min_half_extent: F32(crate::section1::SZ_MIN_HALF_EXTENT),
        },
        sky: json::vec3(scene.sky),
        constants: ConstantsJson {
            subpixel_bits: crate::gl::SUBPIXEL_BITS,
            depth_clear: F32(crate::gl::DEPTH_CLEAR),
            alpha_test_ref: F32(crate::scene::ALPHA_TEST_REF),
            two_sided_lighting: true,
            local_viewer: false,
            texture_env: "GL_MODULATE",
            texture_filter: "GL_NEAREST",
            texture_wrap: "GL_REPEAT",
            depth_func: "GL_LESS",
        },
        surfaces: scene
            .surfaces
            .iter()
            .map(|surf| {
                let m = &surf.material;
                SurfaceJson {
                    name: &surf.name,
                    ambient: json::vec4(m.ambient),
                    diffuse: json::vec4(m.diffuse),
                    specular: json::vec4(m.specular),
                    emission: json::vec4(m.emission),
                    shininess: F32(m.shininess),
                    texture: surf.texture.map(texture_file),
                    alpha_test: surf.alpha_test,
                }
            })
            .collect(),
        triangles: scene.mesh.triangles.len(),
        trees: trees_json(scene),
        settings: Pairs(&entries),
    };
    json::to_string(&doc, 2)
}

/// `sylva export` of a §1 scene: OBJ, MTL, texture PNGs and `scene.json`
/// into `out_dir/<scene>-export/`, atomically.
pub fn write_export(
    out_dir: &Path,
    scene: &Scene,
    settings: &crate::settings::Settings,
) -> Result<PathBuf, Error> {
    write_export_media(out_dir, scene, None, None, settings)
}

/// The raw little-endian f32 layout of a texel grid: per voxel
/// `rho, t_T.x, t_T.y, t_T.z, kd, ks, ka`, u fastest, then v, then w.
pub fn texel_grid_bytes(g: &crate::section2::TexelGrid) -> Vec<u8> {
    g.voxels
        .iter()
        .flat_map(|v| [v.rho, v.t.x, v.t.y, v.t.z, v.kd, v.ks, v.ka])
        .flat_map(|x| x.to_le_bytes())
        .collect()
}

/// The raw little-endian f32 layout of one volume level: per voxel
/// `density, normal.x, normal.y, normal.z, albedo.r, albedo.g, albedo.b`,
/// u fastest, then v (up), then w.
pub fn volume_level_bytes(l: &crate::section3::VolumeLevel) -> Vec<u8> {
    l.voxels
        .iter()
        .flat_map(|v| {
            [
                v.density, v.normal.x, v.normal.y, v.normal.z, v.albedo.x, v.albedo.y, v.albedo.z,
            ]
        })
        .flat_map(|x| x.to_le_bytes())
        .collect()
}

/// The channels of a texel grid's voxel, in file order.
const TEXEL_CHANNELS: [&str; 7] = ["rho", "t_x", "t_y", "t_z", "kd", "ks", "ka"];
const TEXEL_LAYOUT: &str = "f32 little-endian, channels interleaved, u fastest, then v, then w";
/// The channels of a volume's voxel, in file order.
const VOLUME_CHANNELS: [&str; 7] = [
    "density", "normal_x", "normal_y", "normal_z", "albedo_r", "albedo_g", "albedo_b",
];
const VOLUME_LAYOUT: &str = "f32 little-endian, channels interleaved, u fastest, then v (up), then w; level k has levels[k]^3 voxels";

/// `texel-grid-<i>.json`.
#[derive(Serialize)]
struct TexelGridJson {
    nu: u32,
    nv: u32,
    nw: u32,
    channels: [&'static str; 7],
    layout: &'static str,
    color: [F32; 3],
    shininess: F32,
}

/// One box of `texel-boxes.json`.
#[derive(Serialize)]
struct TexelBoxJson {
    grid: usize,
    corners: [[F32; 3]; 8],
}

/// `volume-<i>.json`.
#[derive(Serialize)]
struct VolumeJson<'a> {
    species: &'a str,
    size: [F32; 3],
    levels: Vec<u32>,
    channels: [&'static str; 7],
    layout: &'static str,
}

/// One cell of `texcells.json`.
#[derive(Serialize)]
struct TexcellJson {
    volume: usize,
    origin: [F32; 3],
    axes: [[F32; 3]; 3],
}

/// `sylva export` of any scene: the polygons as for §1, and where the scene
/// has them, §2's texel grids (`texel-grid-<i>.bin` + `.json`) and boxes
/// (`texel-boxes.json`), §3's volumes (`volume-<i>-level-<k>.bin` +
/// `volume-<i>.json`) and texcells (`texcells.json`); formats in `spec/formats.md`.
pub fn write_export_media(
    out_dir: &Path,
    scene: &Scene,
    texels: Option<&crate::section2::TexelScene>,
    volumes: Option<&crate::section3::VolumeScene>,
    settings: &crate::settings::Settings,
) -> Result<PathBuf, Error> {
    let doc = crate::scene2::export_document(scene, texels, volumes, None, None, settings);
    write_export_document(
        out_dir,
        scene,
        texels,
        volumes,
        &doc,
        &scene_json(scene, settings),
    )
}

/// [`write_export_media`] with `scene.json` given: the scene-2 document
/// ([`crate::scene2::write_export`]).
pub fn write_export_document(
    out_dir: &Path,
    scene: &Scene,
    texels: Option<&crate::section2::TexelScene>,
    volumes: Option<&crate::section3::VolumeScene>,
    document: &str,
    scene_json_text: &str,
) -> Result<PathBuf, Error> {
    scene.validate()?;
    write_atomically(out_dir, &format!("{}-export", scene.name), |dir| {
        if let Some(t) = texels {
            for (i, g) in t.grids.iter().enumerate() {
                write_bytes(
                    &dir.join(format!("texel-grid-{i}.bin")),
                    &texel_grid_bytes(g),
                )?;
                let header = json::to_string(
                    &TexelGridJson {
                        nu: g.nu,
                        nv: g.nv,
                        nw: g.nw,
                        channels: TEXEL_CHANNELS,
                        layout: TEXEL_LAYOUT,
                        color: g.color.map(F32),
                        shininess: F32(g.shininess),
                    },
                    0,
                );
                write_bytes(&dir.join(format!("texel-grid-{i}.json")), header.as_bytes())?;
            }
            let boxes: Vec<TexelBoxJson> = t
                .boxes
                .iter()
                .map(|b| TexelBoxJson {
                    grid: b.grid,
                    corners: b.corners.map(json::vec3),
                })
                .collect();
            let s = json::to_string(&boxes, 1);
            write_bytes(&dir.join("texel-boxes.json"), s.as_bytes())?;
        }
        if let Some(v) = volumes {
            for (i, vol) in v.volumes.iter().enumerate() {
                let mut levels = Vec::new();
                for (k, l) in vol.levels.iter().enumerate() {
                    write_bytes(
                        &dir.join(format!("volume-{i}-level-{k}.bin")),
                        &volume_level_bytes(l),
                    )?;
                    levels.push(l.n);
                }
                let header = json::to_string(
                    &VolumeJson {
                        species: &vol.species,
                        size: json::vec3(vol.size),
                        levels,
                        channels: VOLUME_CHANNELS,
                        layout: VOLUME_LAYOUT,
                    },
                    0,
                );
                write_bytes(&dir.join(format!("volume-{i}.json")), header.as_bytes())?;
            }
            let cells: Vec<TexcellJson> = v
                .cells
                .iter()
                .map(|c| TexcellJson {
                    volume: c.volume,
                    origin: json::vec3(c.origin),
                    axes: [c.axes.x_axis, c.axes.y_axis, c.axes.z_axis].map(json::vec3),
                })
                .collect();
            let s = json::to_string(&cells, 1);
            write_bytes(&dir.join("texcells.json"), s.as_bytes())?;
        }
        write_bytes(&dir.join("scene.obj"), scene_obj(scene).as_bytes())?;
        write_bytes(&dir.join("scene.mtl"), scene_mtl(scene).as_bytes())?;
        for (i, t) in scene.textures.iter().enumerate() {
            // PNG rows top to bottom = t from 1 down to 0 (OBJ's vt convention).
            let mut rgba = Vec::with_capacity(t.texels.len() * 4);
            for row in (0..t.height).rev() {
                for texel in &t.texels[(row * t.width) as usize..((row + 1) * t.width) as usize] {
                    rgba.extend_from_slice(texel);
                }
            }
            let path = dir.join(texture_file(i));
            image::save_buffer_with_format(
                &path,
                &rgba,
                t.width,
                t.height,
                image::ExtendedColorType::Rgba8,
                image::ImageFormat::Png,
            )
            .map_err(|e| io(&path, e))?;
        }
        write_bytes(&dir.join(crate::scene2::DOCUMENT_FILE), document.as_bytes())?;
        write_bytes(&dir.join("scene.json"), scene_json_text.as_bytes())
    })
}

/// What [`read_obj`] returns: vertices, texture coordinates, normals and
/// faces (0-based indices into all three), in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjData {
    /// `v` lines.
    pub positions: Vec<[f32; 3]>,
    /// `vt` lines.
    pub uvs: Vec<[f32; 2]>,
    /// `vn` lines.
    pub normals: Vec<[f32; 3]>,
    /// `f a/a/a b/b/b c/c/c` lines: the three vertex indices, 0-based.
    pub faces: Vec<[u32; 3]>,
}

/// Read the Wavefront OBJ subset `sylva export` writes (`v`, `vt`, `vn`,
/// triangular `f` with `i/i/i` or `i` corners, `usemtl`, `mtllib`, `#`).
/// Errors name the line; indices must name existing vertices.
pub fn read_obj(text: &str) -> Result<ObjData, Error> {
    let mut o = ObjData::default();
    let bad = |n: usize, why: &str| Error::Io(format!("OBJ line {}: {why}", n + 1));
    for (n, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        let Some(tag) = it.next() else { continue };
        let nums = |it: core::str::SplitWhitespace, k: usize| -> Result<Vec<f32>, Error> {
            let v: Vec<f32> = it
                .map(|t| t.parse::<f32>())
                .collect::<Result<_, _>>()
                .map_err(|_| bad(n, "not a number"))?;
            if v.len() != k || !v.iter().all(|x| x.is_finite()) {
                return Err(bad(n, &format!("needs {k} finite numbers")));
            }
            Ok(v)
        };
        match tag {
            "v" => {
                let v = nums(it, 3)?;
                o.positions.push([v[0], v[1], v[2]]);
            }
            "vt" => {
                let v = nums(it, 2)?;
                o.uvs.push([v[0], v[1]]);
            }
            "vn" => {
                let v = nums(it, 3)?;
                o.normals.push([v[0], v[1], v[2]]);
            }
            "f" => {
                let corners: Vec<&str> = it.collect();
                if corners.len() != 3 {
                    return Err(bad(n, "faces must be triangles"));
                }
                let mut f = [0u32; 3];
                for (k, c) in corners.iter().enumerate() {
                    let idx: u64 = c
                        .split('/')
                        .next()
                        .unwrap_or("")
                        .parse()
                        .map_err(|_| bad(n, "bad vertex index"))?;
                    if idx == 0 || idx > o.positions.len() as u64 {
                        return Err(bad(n, "vertex index out of range"));
                    }
                    f[k] = (idx - 1) as u32;
                }
                o.faces.push(f);
            }
            "usemtl" | "mtllib" | "o" | "g" | "s" => {}
            t if t.starts_with('#') => {}
            _ => return Err(bad(n, &format!("unknown statement '{tag}'"))),
        }
    }
    Ok(o)
}

/// Read a texel grid written by `sylva export` (`texel-grid-<i>.json` header
/// and `.bin` data); the data's length must match the header's size before
/// anything is allocated.
pub fn read_texel_grid(header: &str, data: &[u8]) -> Result<crate::section2::TexelGrid, Error> {
    #[derive(serde::Deserialize)]
    struct Header {
        nu: u32,
        nv: u32,
        nw: u32,
        color: [f32; 3],
        shininess: f32,
        #[allow(dead_code)]
        channels: Vec<String>,
        #[allow(dead_code)]
        layout: String,
    }
    let h: Header =
        serde_json::from_str(header).map_err(|e| Error::Io(format!("texel grid header: {e}")))?;
    let n = h.nu as u64 * h.nv as u64 * h.nw as u64;
    if n == 0 || data.len() as u64 != n * 7 * 4 {
        return Err(Error::Io(format!(
            "texel grid data: {} bytes for {}x{}x{} voxels of 7 floats",
            data.len(),
            h.nu,
            h.nv,
            h.nw
        )));
    }
    let f: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let voxels = f
        .chunks_exact(7)
        .map(|v| crate::section2::Voxel {
            rho: v[0],
            t: glam::Vec3::new(v[1], v[2], v[3]),
            kd: v[4],
            ks: v[5],
            ka: v[6],
        })
        .collect();
    Ok(crate::section2::TexelGrid {
        nu: h.nu,
        nv: h.nv,
        nw: h.nw,
        voxels,
        color: h.color,
        shininess: h.shininess,
    })
}
