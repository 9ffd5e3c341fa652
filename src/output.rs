//! File output (feature `std`): stage files, the manifest, PFM.
//!
//! Layout and formats are in `spec/formats.md`. A render is written into a
//! temporary folder beside the target and renamed into place only when every
//! file is written, so a failed render leaves any earlier result untouched.

use crate::error::Error;
use crate::stages::{Stage, StageData};
use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io(format!("{}: {e}", path.display()))
}

/// Encode a PFM (Portable Float Map): `PF` (3 channels) or `Pf` (1), scale
/// `-1.0` (little-endian), rows **bottom to top** as the format requires.
pub fn encode_pfm(width: u32, height: u32, channels: u8, data: &[f32]) -> Vec<u8> {
    let magic = if channels == 3 { "PF" } else { "Pf" };
    let mut out = format!("{magic}\n{width} {height}\n-1.0\n").into_bytes();
    let row = width as usize * channels as usize;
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

fn png(path: &Path, width: u32, height: u32, channels: u8, data: &[u8]) -> Result<(), Error> {
    let color = if channels == 1 {
        image::ExtendedColorType::L8
    } else {
        image::ExtendedColorType::Rgb8
    };
    image::save_buffer_with_format(path, data, width, height, color, image::ImageFormat::Png)
        .map_err(|e| io(path, e))
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut f = fs::File::create(path).map_err(|e| io(path, e))?;
    f.write_all(bytes).map_err(|e| io(path, e))
}

/// The files of one stage: `(view file, lossless file)`.
pub fn stage_files(stage: &Stage) -> (String, String) {
    let view = format!("{}.png", stage.name);
    let data = match &stage.data {
        StageData::F32 { .. } => format!("{}.pfm", stage.name),
        StageData::U8 { channels: 1, .. } => view.clone(),
        StageData::U8 { data, .. } if *data == stage.view => view.clone(),
        StageData::U8 { .. } => format!("{}.ids.png", stage.name),
    };
    (view, data)
}

/// Write one stage's files into `dir`.
pub fn write_stage(dir: &Path, stage: &Stage) -> Result<(), Error> {
    let (view, data) = stage_files(stage);
    match &stage.data {
        StageData::U8 {
            channels: 1,
            data: d,
        } => png(&dir.join(&view), stage.width, stage.height, 1, d)?,
        _ => png(&dir.join(&view), stage.width, stage.height, 3, &stage.view)?,
    }
    if data != view {
        match &stage.data {
            StageData::F32 { channels, data: d } => write_bytes(
                &dir.join(&data),
                &encode_pfm(stage.width, stage.height, *channels, d),
            )?,
            StageData::U8 { channels, data: d } => {
                png(&dir.join(&data), stage.width, stage.height, *channels, d)?
            }
        }
    }
    Ok(())
}

/// A JSON string literal.
pub fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// What the manifest records besides the stages.
pub struct RunInfo<'a> {
    /// Scene name.
    pub scene: &'a str,
    /// `(key, value)` of every setting.
    pub settings: &'a [(&'static str, String)],
    /// Triangle count.
    pub triangles: usize,
    /// Seconds per stage, in stage order.
    pub seconds: &'a [f64],
}

/// The manifest: scene, size, settings, triangle count, per stage its files,
/// channel layout, digest and seconds.
pub fn manifest_json(info: &RunInfo, stages: &[Stage]) -> String {
    let mut s = String::from("{\n");
    let (w, h) = stages
        .iter()
        .find(|st| st.name == "final")
        .map(|st| (st.width, st.height))
        .unwrap_or((0, 0));
    let _ = writeln!(s, "  \"scene\": {},", json_string(info.scene));
    let _ = writeln!(s, "  \"width\": {w},\n  \"height\": {h},");
    s.push_str("  \"settings\": {");
    for (i, (k, v)) in info.settings.iter().enumerate() {
        let _ = write!(
            s,
            "{}\n    {}: {}",
            if i == 0 { "" } else { "," },
            json_string(k),
            json_string(v)
        );
    }
    s.push_str("\n  },\n");
    let _ = writeln!(s, "  \"triangles\": {},", info.triangles);
    s.push_str("  \"stages\": [");
    for (i, st) in stages.iter().enumerate() {
        let (view, data) = stage_files(st);
        let kind = match st.data {
            StageData::U8 { .. } => "u8",
            StageData::F32 { .. } => "f32",
        };
        let secs = info.seconds.get(i).copied().unwrap_or(0.0);
        let _ = write!(
            s,
            "{}\n    {{\"name\": {}, \"width\": {}, \"height\": {}, \"type\": \"{kind}\", \"channels\": {}, \"view\": {}, \"data\": {}, \"digest\": \"{:016x}\", \"seconds\": {:.6}}}",
            if i == 0 { "" } else { "," },
            json_string(st.name),
            st.width,
            st.height,
            st.data.channels(),
            json_string(&view),
            json_string(&data),
            st.digest(),
            secs
        );
    }
    s.push_str("\n  ]\n}\n");
    s
}

/// Write every stage and the manifest to `out_dir/<scene>/`, atomically:
/// into `out_dir/.<scene>.partial` first, then renamed into place.
pub fn write_render(out_dir: &Path, info: &RunInfo, stages: &[Stage]) -> Result<PathBuf, Error> {
    fs::create_dir_all(out_dir).map_err(|e| io(out_dir, e))?;
    let target = out_dir.join(info.scene);
    let partial = out_dir.join(format!(".{}.partial", info.scene));
    if partial.exists() {
        fs::remove_dir_all(&partial).map_err(|e| io(&partial, e))?;
    }
    fs::create_dir(&partial).map_err(|e| io(&partial, e))?;
    let result = (|| {
        for st in stages {
            write_stage(&partial, st)?;
        }
        write_bytes(
            &partial.join("manifest.json"),
            manifest_json(info, stages).as_bytes(),
        )
    })();
    if let Err(e) = result {
        let _ = fs::remove_dir_all(&partial);
        return Err(e);
    }
    let old = out_dir.join(format!(".{}.old", info.scene));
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
