//! Trees by species: the parametric model of Weber & Penn, *Creation and
//! Rendering of Realistic Trees* (SIGGRAPH 1995), the paper's reference \[8\].
//!
//! A species is data: a preset file (`src/presets/*.wp`, `key = value` lines)
//! parsed into one typed [`Species`]. Unknown, missing, duplicated, non-finite
//! or out-of-range parameters are errors naming the preset, line and key.
//! [`grow`] turns a species and a PCG32 stream into a skeleton (stems as
//! polylines with radii, leaves as oriented rectangles); [`mesh_tree`] turns
//! that into triangles. Where sylva reads Weber & Penn's prose in a particular
//! way, `spec/species.md` says so.

use crate::error::Error;
use crate::math;
use crate::rng::streams::{self, SALT_CHILD, SALT_CLONE, SALT_LEAVES};
use crate::rng::{child_seed, Pcg32};
use crate::scene::Mesh;
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::f32::consts::PI;
use glam::{Vec2, Vec3};

/// Stem levels a species may have (trunk, branches, twigs).
pub const MAX_LEVELS: usize = 3;
/// Entries of every per-level parameter: one per stem level plus the leaves.
pub const PARAM_LEVELS: usize = MAX_LEVELS + 1;
/// Most stems one tree may have; a preset that would make more is refused
/// while growing, before any mesh is built.
pub const MAX_STEMS_PER_TREE: usize = 100_000;
/// Most leaves one tree may have.
pub const MAX_LEAVES_PER_TREE: usize = 1_000_000;
/// A stem's radius never tapers below this fraction of its base radius, so
/// its tip ring keeps a non-zero area.
pub const MIN_TIP_RADIUS_FRACTION: f32 = 0.05;

/// Broadleaf or conifer: what the classification of the paper keys on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeClass {
    /// Broadleaf (§1 when near).
    Broadleaf,
    /// Conifer (§2 when near).
    Conifer,
}

/// The outline of a leaf's alpha cut-out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LeafShape {
    /// Egg-shaped, widest below the middle (aspen).
    Ovate,
    /// Long and narrow (willow).
    Lanceolate,
    /// Triangular with a broad base (poplar).
    Deltoid,
    /// A bundle of needles (conifers).
    Needle,
}

/// Parameters of one level (Weber & Penn's `n`-prefixed parameters).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LevelParams {
    /// `nLength`: child length relative to its parent (level 0: trunk length / scale).
    pub length: f32,
    /// `nLengthV`: its variation.
    pub length_v: f32,
    /// `nTaper` in `[0, 1]`: 0 a cylinder, 1 a cone.
    pub taper: f32,
    /// `nDownAngle`, degrees from the parent's axis.
    pub down_angle: f32,
    /// `nDownAngleV`, degrees; negative: varies along the parent.
    pub down_angle_v: f32,
    /// `nRotate`, degrees about the parent's axis between successive children.
    pub rotate: f32,
    /// `nRotateV`, degrees.
    pub rotate_v: f32,
    /// `nBranches`: children of a stem of the level above (maximum).
    pub branches: u32,
    /// `nSegSplits`: clones per segment (fractional, error-diffused).
    pub seg_splits: f32,
    /// `nSplitAngle`, degrees between a clone and its stem.
    pub split_angle: f32,
    /// `nSplitAngleV`, degrees.
    pub split_angle_v: f32,
    /// `nCurveRes`: segments per stem.
    pub curve_res: u32,
    /// `nCurve`: total curvature, degrees.
    pub curve: f32,
    /// `nCurveBack`: curvature of the second half, degrees (0: none).
    pub curve_back: f32,
    /// `nCurveV`: random curvature, degrees.
    pub curve_v: f32,
}

/// One species: every Weber & Penn parameter sylva uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Species {
    /// Preset name.
    pub name: String,
    /// Broadleaf or conifer.
    pub class: TreeClass,
    /// `Shape`, 0..=7 (conical … tend flame; 8, the pruning envelope, is off).
    pub shape: u8,
    /// `Scale`: tree size in metres.
    pub scale: f32,
    /// `ScaleV`.
    pub scale_v: f32,
    /// `Levels`: stem levels, 1..=3; leaves hang on the last.
    pub levels: u32,
    /// `Ratio`: trunk radius / trunk length.
    pub ratio: f32,
    /// `RatioPower`: how child radii shrink.
    pub ratio_power: f32,
    /// `Flare`: trunk base flare.
    pub flare: f32,
    /// `BaseSize`: fraction of the trunk without branches.
    pub base_size: f32,
    /// `AttractionUp`: bend of stems of level ≥ 2 toward (+) or away from (−) the sky.
    pub attraction_up: f32,
    /// `Leaves`: leaves per stem of the last level (maximum).
    pub leaves: u32,
    /// `LeafShape`.
    pub leaf_shape: LeafShape,
    /// `LeafScale`: leaf length in metres.
    pub leaf_scale: f32,
    /// `LeafScaleX`: leaf width / length.
    pub leaf_scale_x: f32,
    /// `LeafBend` in `[0, 1]`: how far leaves turn their faces to the sky.
    pub leaf_bend: f32,
    /// Leaf colour (linear RGB in `[0, 1]`), used by the leaf texture.
    pub leaf_color: [f32; 3],
    /// Bark colour, used by the bark texture.
    pub bark_color: [f32; 3],
    /// Per-level parameters: `[0]` trunk … `[levels]` leaves.
    pub level: [LevelParams; PARAM_LEVELS],
}

/// The built-in presets: name and file text.
pub const PRESETS: [(&str, &str); 5] = [
    ("quaking-aspen", include_str!("presets/quaking-aspen.wp")),
    (
        "lombardy-poplar",
        include_str!("presets/lombardy-poplar.wp"),
    ),
    ("weeping-willow", include_str!("presets/weeping-willow.wp")),
    ("balsam-fir", include_str!("presets/balsam-fir.wp")),
    ("small-pine", include_str!("presets/small-pine.wp")),
];

/// The keys of a preset file, in the order `spec/species.md` lists them.
pub const KEYS: [&str; 33] = [
    "name",
    "class",
    "shape",
    "scale",
    "scale_v",
    "levels",
    "ratio",
    "ratio_power",
    "flare",
    "base_size",
    "attraction_up",
    "leaves",
    "leaf_shape",
    "leaf_scale",
    "leaf_scale_x",
    "leaf_bend",
    "leaf_color",
    "bark_color",
    "length",
    "length_v",
    "taper",
    "down_angle",
    "down_angle_v",
    "rotate",
    "rotate_v",
    "branches",
    "seg_splits",
    "split_angle",
    "split_angle_v",
    "curve_res",
    "curve",
    "curve_back",
    "curve_v",
];

struct Parser<'a> {
    preset: &'a str,
    line: usize,
    key: &'a str,
    value: &'a str,
}

impl Parser<'_> {
    fn err(&self, reason: &str) -> Error {
        Error::BadPreset(format!(
            "preset '{}' line {}: '{}' = '{}' refused: {}",
            self.preset, self.line, self.key, self.value, reason
        ))
    }

    fn float_of(&self, s: &str, lo: f32, hi: f32) -> Result<f32, Error> {
        let v: f32 = s.trim().parse().map_err(|_| self.err("not a number"))?;
        if !v.is_finite() {
            return Err(self.err("not finite"));
        }
        if v < lo || v > hi {
            return Err(self.err(&format!("must be in {lo}..={hi}")));
        }
        Ok(v)
    }

    fn float(&self, lo: f32, hi: f32) -> Result<f32, Error> {
        self.float_of(self.value, lo, hi)
    }

    fn int_of(&self, s: &str, lo: i64, hi: i64) -> Result<u32, Error> {
        let v: i64 = s
            .trim()
            .parse()
            .map_err(|_| self.err("not a whole number"))?;
        if v < lo || v > hi {
            return Err(self.err(&format!("must be in {lo}..={hi}")));
        }
        Ok(v as u32)
    }

    fn list(&self, n: usize) -> Result<Vec<&str>, Error> {
        let parts: Vec<&str> = self.value.split(',').map(|p| p.trim()).collect();
        if parts.len() != n {
            return Err(self.err(&format!(
                "needs {n} comma-separated values, has {}",
                parts.len()
            )));
        }
        Ok(parts)
    }

    fn floats(&self, lo: f32, hi: f32) -> Result<[f32; PARAM_LEVELS], Error> {
        let mut out = [0.0; PARAM_LEVELS];
        for (o, p) in out.iter_mut().zip(self.list(PARAM_LEVELS)?) {
            *o = self.float_of(p, lo, hi)?;
        }
        Ok(out)
    }

    fn ints(&self, lo: i64, hi: i64) -> Result<[u32; PARAM_LEVELS], Error> {
        let mut out = [0; PARAM_LEVELS];
        for (o, p) in out.iter_mut().zip(self.list(PARAM_LEVELS)?) {
            *o = self.int_of(p, lo, hi)?;
        }
        Ok(out)
    }

    fn color(&self) -> Result<[f32; 3], Error> {
        let parts = self.list(3)?;
        Ok([
            self.float_of(parts[0], 0.0, 1.0)?,
            self.float_of(parts[1], 0.0, 1.0)?,
            self.float_of(parts[2], 0.0, 1.0)?,
        ])
    }
}

impl Species {
    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Species, Error> {
        let (_, text) = PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| Error::BadPreset(format!("no preset named '{name}'")))?;
        Species::parse(name, text)
    }

    /// Parse a preset file. `preset` names it in error messages.
    pub fn parse(preset: &str, text: &str) -> Result<Species, Error> {
        let mut s = Species {
            name: String::new(),
            class: TreeClass::Broadleaf,
            shape: 0,
            scale: 0.0,
            scale_v: 0.0,
            levels: 0,
            ratio: 0.0,
            ratio_power: 0.0,
            flare: 0.0,
            base_size: 0.0,
            attraction_up: 0.0,
            leaves: 0,
            leaf_shape: LeafShape::Ovate,
            leaf_scale: 0.0,
            leaf_scale_x: 0.0,
            leaf_bend: 0.0,
            leaf_color: [0.0; 3],
            bark_color: [0.0; 3],
            level: [LevelParams::default(); PARAM_LEVELS],
        };
        let mut seen: Vec<&str> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let (key, value) = line.split_once('=').ok_or_else(|| {
                Error::BadPreset(format!(
                    "preset '{preset}' line {}: expected 'key = value', got '{line}'",
                    i + 1
                ))
            })?;
            let (key, value) = (key.trim(), value.trim());
            let p = Parser {
                preset,
                line: i + 1,
                key,
                value,
            };
            if seen.contains(&key) {
                return Err(p.err("given twice"));
            }
            let lv = &mut s.level;
            macro_rules! per_level {
                ($field:ident, $vals:expr) => {{
                    let v = $vals;
                    for (l, x) in lv.iter_mut().zip(v) {
                        l.$field = x;
                    }
                }};
            }
            match key {
                "name" => s.name = value.to_string(),
                "class" => {
                    s.class = match value {
                        "broadleaf" => TreeClass::Broadleaf,
                        "conifer" => TreeClass::Conifer,
                        _ => return Err(p.err("must be 'broadleaf' or 'conifer'")),
                    }
                }
                "shape" => s.shape = p.int_of(value, 0, 7)? as u8,
                "scale" => s.scale = p.float(0.01, 200.0)?,
                "scale_v" => s.scale_v = p.float(0.0, 200.0)?,
                "levels" => s.levels = p.int_of(value, 1, MAX_LEVELS as i64)?,
                "ratio" => s.ratio = p.float(0.0001, 1.0)?,
                "ratio_power" => s.ratio_power = p.float(0.0, 5.0)?,
                "flare" => s.flare = p.float(0.0, 10.0)?,
                "base_size" => s.base_size = p.float(0.0, 0.99)?,
                "attraction_up" => s.attraction_up = p.float(-10.0, 10.0)?,
                "leaves" => s.leaves = p.int_of(value, 0, 10_000)?,
                "leaf_shape" => {
                    s.leaf_shape = match value {
                        "ovate" => LeafShape::Ovate,
                        "lanceolate" => LeafShape::Lanceolate,
                        "deltoid" => LeafShape::Deltoid,
                        "needle" => LeafShape::Needle,
                        _ => return Err(p.err("must be ovate, lanceolate, deltoid or needle")),
                    }
                }
                "leaf_scale" => s.leaf_scale = p.float(0.001, 10.0)?,
                "leaf_scale_x" => s.leaf_scale_x = p.float(0.01, 10.0)?,
                "leaf_bend" => s.leaf_bend = p.float(0.0, 1.0)?,
                "leaf_color" => s.leaf_color = p.color()?,
                "bark_color" => s.bark_color = p.color()?,
                "length" => per_level!(length, p.floats(0.0, 10.0)?),
                "length_v" => per_level!(length_v, p.floats(0.0, 10.0)?),
                "taper" => per_level!(taper, p.floats(0.0, 1.0)?),
                "down_angle" => per_level!(down_angle, p.floats(-180.0, 180.0)?),
                "down_angle_v" => per_level!(down_angle_v, p.floats(-180.0, 180.0)?),
                "rotate" => per_level!(rotate, p.floats(-360.0, 360.0)?),
                "rotate_v" => per_level!(rotate_v, p.floats(0.0, 360.0)?),
                "branches" => per_level!(branches, p.ints(0, 1000)?),
                "seg_splits" => per_level!(seg_splits, p.floats(0.0, 3.0)?),
                "split_angle" => per_level!(split_angle, p.floats(0.0, 180.0)?),
                "split_angle_v" => per_level!(split_angle_v, p.floats(0.0, 180.0)?),
                "curve_res" => per_level!(curve_res, p.ints(1, 64)?),
                "curve" => per_level!(curve, p.floats(-3600.0, 3600.0)?),
                "curve_back" => per_level!(curve_back, p.floats(-3600.0, 3600.0)?),
                "curve_v" => per_level!(curve_v, p.floats(-3600.0, 3600.0)?),
                _ => {
                    return Err(Error::BadPreset(format!(
                        "preset '{preset}' line {}: unknown parameter '{key}'",
                        i + 1
                    )))
                }
            }
            seen.push(key);
        }
        if let Some(missing) = KEYS.iter().find(|k| !seen.contains(k)) {
            return Err(Error::BadPreset(format!(
                "preset '{preset}': parameter '{missing}' is missing"
            )));
        }
        if s.scale_v >= s.scale {
            return Err(Error::BadPreset(format!(
                "preset '{preset}': 'scale_v' = {} must be less than 'scale' = {}",
                s.scale_v, s.scale
            )));
        }
        Ok(s)
    }
}

/// Weber & Penn's `ShapeRatio(shape, ratio)` for shapes 0..=7 (8, the pruning
/// envelope, is not supported).
pub fn shape_ratio(shape: u8, ratio: f32) -> f32 {
    match shape {
        0 => 0.2 + 0.8 * ratio,
        1 => 0.2 + 0.8 * math::sin(PI * ratio),
        2 => 0.2 + 0.8 * math::sin(0.5 * PI * ratio),
        3 => 1.0,
        4 => 0.5 + 0.5 * ratio,
        5 => {
            if ratio <= 0.7 {
                ratio / 0.7
            } else {
                (1.0 - ratio) / 0.3
            }
        }
        6 => 1.0 - 0.8 * ratio,
        _ => {
            if ratio <= 0.7 {
                0.5 + 0.5 * ratio / 0.7
            } else {
                0.5 + 0.5 * (1.0 - ratio) / 0.3
            }
        }
    }
}

/// Level of detail a scene asks for: what to make and how finely.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detail {
    /// Multiplies every leaf count (Weber & Penn's quality); 0 makes no leaves.
    pub leaf_density: f32,
    /// Stem levels to make (1..=3); leaves only when the species' last level is made.
    pub stem_levels: u32,
    /// Cylinder sides per stem level.
    pub sides: [u32; MAX_LEVELS],
    /// Segments per stem level; 0 keeps the species' `curve_res`.
    pub segments: [u32; MAX_LEVELS],
}

impl Default for Detail {
    fn default() -> Self {
        Detail {
            leaf_density: 1.0,
            stem_levels: MAX_LEVELS as u32,
            sides: [10, 6, 4],
            segments: [0; MAX_LEVELS],
        }
    }
}

/// A stem of the skeleton: a polyline with a radius at each point.
#[derive(Clone, Debug, PartialEq)]
pub struct Stem {
    /// Level (0 = trunk).
    pub level: u32,
    /// Points from base to tip.
    pub points: Vec<Vec3>,
    /// Radius at each point.
    pub radii: Vec<f32>,
}

impl Stem {
    /// Length of the polyline.
    pub fn length(&self) -> f32 {
        self.points.windows(2).map(|w| (w[1] - w[0]).length()).sum()
    }
}

/// A leaf: a rectangle from `base` along `axis`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leaf {
    /// Where the stalk meets the twig.
    pub base: Vec3,
    /// Unit direction from base to tip.
    pub axis: Vec3,
    /// Unit normal of the blade.
    pub normal: Vec3,
    /// Length in metres.
    pub length: f32,
    /// Width in metres.
    pub width: f32,
}

/// A grown tree.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Tree {
    /// Stems in the order they were made (depth first).
    pub stems: Vec<Stem>,
    /// Leaves in the order they were made.
    pub leaves: Vec<Leaf>,
}

/// Counts and extents of a tree, for golden tests and the manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeStats {
    /// Stems per level.
    pub stems_per_level: [usize; MAX_LEVELS],
    /// Leaves.
    pub leaves: usize,
    /// Bounding box of stem points and leaf corners.
    pub bounds: (Vec3, Vec3),
    /// Sum of stem lengths.
    pub total_stem_length: f32,
}

impl Tree {
    /// Counts and extents.
    pub fn stats(&self) -> TreeStats {
        let mut per = [0; MAX_LEVELS];
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut total = 0.0;
        for s in &self.stems {
            per[s.level as usize] += 1;
            total += s.length();
            for p in &s.points {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        for l in &self.leaves {
            for c in leaf_corners(l) {
                lo = lo.min(c);
                hi = hi.max(c);
            }
        }
        TreeStats {
            stems_per_level: per,
            leaves: self.leaves.len(),
            bounds: (lo, hi),
            total_stem_length: total,
        }
    }
}

/// Rodrigues rotation of `v` about unit `axis` by `angle` radians.
pub fn rotate(v: Vec3, axis: Vec3, angle: f32) -> Vec3 {
    let (s, c) = (math::sin(angle), math::cos(angle));
    v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
}

/// A unit vector perpendicular to unit `v` (deterministic choice).
pub fn perpendicular(v: Vec3) -> Vec3 {
    let a = if math::abs(v.y) < 0.9 {
        Vec3::Y
    } else {
        Vec3::X
    };
    v.cross(a).normalize()
}

/// `x` made perpendicular to unit `d` and normalised (Gram–Schmidt); falls back
/// to [`perpendicular`] when `x` is (nearly) parallel to `d`.
fn orthonormal(x: Vec3, d: Vec3) -> Vec3 {
    let y = x - d * x.dot(d);
    let n = y.length();
    if n > 1e-4 {
        y / n
    } else {
        perpendicular(d)
    }
}

/// A uniform number in `[-1, 1)`: Weber & Penn's "±" variation.
fn sym(rng: &mut Pcg32) -> f32 {
    rng.range(-1.0, 1.0)
}

struct Grower<'a> {
    sp: &'a Species,
    detail: Detail,
    tree: Tree,
}

/// The PCG32 stream of every stem's own generator ([`streams::STEM`]).
pub use crate::rng::streams::STEM as STEM_STREAM;

/// Where a stem hangs: its start, direction, a perpendicular, its length and
/// base radius, and its offset along a parent of length `parent_length`.
#[derive(Clone, Copy)]
struct StemStart {
    level: u32,
    start: Vec3,
    dir: Vec3,
    x: Vec3,
    length: f32,
    radius: f32,
    offset: f32,
    parent_length: f32,
    segments: u32,
    /// Seed of this stem's own generator: a stem's shape never depends on
    /// whether other stems or leaves were made.
    key: u64,
}

impl Grower<'_> {
    fn radius_at(&self, level: u32, radius: f32, z: f32) -> f32 {
        let taper = self.sp.level[level as usize].taper;
        let mut r = radius * (1.0 - taper * z);
        if level == 0 && self.sp.flare > 0.0 {
            let y = 1.0 - 8.0 * z;
            r *= self.sp.flare * (math::pow(100.0, y) - 1.0) / 100.0 + 1.0;
        }
        r.max(radius * MIN_TIP_RADIUS_FRACTION)
    }

    fn stem(&mut self, st: StemStart) -> Result<(), Error> {
        if self.tree.stems.len() >= MAX_STEMS_PER_TREE {
            return Err(Error::BadPreset(format!(
                "species '{}' makes more than {MAX_STEMS_PER_TREE} stems per tree",
                self.sp.name
            )));
        }
        let lv = self.sp.level[st.level as usize];
        let rng = &mut Pcg32::new(st.key, streams::STEM);
        let res = st.segments.max(1);
        let seg = st.length / res as f32;
        let mut pos = st.start;
        let mut d = st.dir;
        let mut x = st.x;
        let mut points = alloc::vec![pos];
        let mut radii = alloc::vec![self.radius_at(st.level, st.radius, 0.0)];
        let mut split_error = 0.0f32;
        let mut clones: Vec<StemStart> = Vec::new();
        for i in 0..res {
            if i > 0 {
                // Curve: about the stem's x axis, nCurve spread over the segments
                // (or nCurve over the first half and nCurveBack over the second).
                let mut bend = if lv.curve_back == 0.0 {
                    lv.curve / res as f32
                } else if i < res.div_ceil(2) {
                    lv.curve / (res as f32 * 0.5)
                } else {
                    lv.curve_back / (res as f32 * 0.5)
                };
                bend += lv.curve_v / res as f32 * sym(rng);
                d = rotate(d, x, math::radians(bend)).normalize();
                // Attraction up (levels ≥ 2): turn toward (or away from) the sky
                // by attraction_up · declination / segments, never past it.
                if st.level >= 2 && self.sp.attraction_up != 0.0 {
                    let axis = d.cross(Vec3::Y);
                    if axis.length() > 1e-4 {
                        let axis = axis.normalize();
                        let decl = math::acos(d.y.clamp(-1.0, 1.0));
                        let mut turn = self.sp.attraction_up * decl / res as f32;
                        turn = turn.clamp(-(PI - decl), decl);
                        d = rotate(d, axis, turn).normalize();
                    }
                }
                x = orthonormal(x, d);
                // Splits: error-diffused nSegSplits clones at this point.
                if lv.seg_splits > 0.0 {
                    let want = lv.seg_splits + split_error;
                    let k = math::floor(want) as u32;
                    split_error = want - k as f32;
                    for j in 0..k {
                        let angle = math::radians(lv.split_angle + lv.split_angle_v * sym(rng));
                        let spin = math::radians(137.5 * j as f32 + rng.range(0.0, 360.0));
                        let axis = rotate(x, d, spin);
                        let clone_dir = rotate(d, axis, angle * 0.5).normalize();
                        if j == 0 {
                            d = rotate(d, axis, -angle * 0.5).normalize();
                            x = orthonormal(x, d);
                        }
                        let z = i as f32 / res as f32;
                        clones.push(StemStart {
                            level: st.level,
                            start: pos,
                            dir: clone_dir,
                            x: orthonormal(x, clone_dir),
                            length: st.length - seg * i as f32,
                            radius: self.radius_at(st.level, st.radius, z),
                            offset: st.offset,
                            parent_length: st.parent_length,
                            segments: res - i,
                            key: child_seed(st.key, SALT_CLONE, clones.len() as u32),
                        });
                    }
                }
            }
            pos += d * seg;
            points.push(pos);
            radii.push(self.radius_at(st.level, st.radius, (i + 1) as f32 / res as f32));
        }
        let stem = Stem {
            level: st.level,
            points,
            radii,
        };
        self.children(&st, &stem, rng)?;
        self.tree.stems.push(stem);
        for c in clones {
            self.stem(c)?;
        }
        Ok(())
    }

    /// Point, direction and perpendicular at distance `off` along a stem.
    fn sample(stem: &Stem, off: f32) -> (Vec3, Vec3) {
        let mut acc = 0.0;
        for w in stem.points.windows(2) {
            let len = (w[1] - w[0]).length();
            if acc + len >= off || len == 0.0 {
                let t = if len > 0.0 {
                    ((off - acc) / len).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                return (w[0] + (w[1] - w[0]) * t, (w[1] - w[0]).normalize_or_zero());
            }
            acc += len;
        }
        let n = stem.points.len();
        (
            stem.points[n - 1],
            (stem.points[n - 1] - stem.points[n - 2]).normalize_or_zero(),
        )
    }

    /// Direction of child `c` of a stem: rotated about the stem by the
    /// level's rotate, tilted from it by the level's down angle.
    fn child_direction(
        rng: &mut Pcg32,
        lv: &LevelParams,
        c: u32,
        d: Vec3,
        x: Vec3,
        ratio: f32,
    ) -> (Vec3, Vec3) {
        let angle = if lv.rotate >= 0.0 {
            (lv.rotate * c as f32) + lv.rotate_v * sym(rng)
        } else {
            // Negative rotate: children alternate sides of the parent.
            180.0 * c as f32 + (c % 2) as f32 * (-lv.rotate - 180.0) + lv.rotate_v * sym(rng)
        };
        let down = if lv.down_angle_v >= 0.0 {
            lv.down_angle + lv.down_angle_v * sym(rng)
        } else {
            lv.down_angle + lv.down_angle_v * (1.0 - 2.0 * shape_ratio(0, ratio))
        };
        let out = rotate(x, d, math::radians(angle));
        let down = math::radians(down);
        let dir = (d * math::cos(down) + out * math::sin(down)).normalize();
        // The child's x axis is normal to the plane of its parent and itself,
        // so its curve bends it within that plane (positive: down and out).
        (dir, orthonormal(d.cross(out), dir))
    }

    fn children(&mut self, st: &StemStart, stem: &Stem, rng: &mut Pcg32) -> Result<(), Error> {
        let sp = self.sp;
        let next = st.level + 1;
        let make_stems = (next as usize) < (sp.levels.min(self.detail.stem_levels)) as usize;
        let make_leaves = next == sp.levels && sp.leaves > 0 && self.detail.leaf_density > 0.0;
        if !make_stems && !make_leaves {
            return Ok(());
        }
        let lv = sp.level[next as usize];
        let length = stem.length();
        if length <= 0.0 {
            return Ok(());
        }
        let base = if st.level == 0 {
            sp.base_size * length
        } else {
            0.0
        };
        let parent_ratio = if st.parent_length > 0.0 {
            st.offset / st.parent_length
        } else {
            0.0
        };
        let count = if make_stems {
            if st.level == 0 {
                lv.branches as f32
            } else {
                lv.branches as f32 * (1.0 - 0.5 * parent_ratio)
            }
        } else {
            sp.leaves as f32 * shape_ratio(4, parent_ratio) * self.detail.leaf_density
        };
        let count = math::floor(count + 0.5) as u32;
        // Leaves draw from their own generator, so making them (or not)
        // never changes a stem.
        let mut leaf_rng = Pcg32::new(child_seed(st.key, SALT_LEAVES, 0), streams::STEM);
        let rng = if make_stems { rng } else { &mut leaf_rng };
        let mut x = st.x;
        for c in 0..count {
            let off = base + (length - base) * (c as f32 + 0.5) / count as f32;
            let (p, d) = Self::sample(stem, off);
            if d == Vec3::ZERO {
                continue;
            }
            x = orthonormal(x, d);
            let ratio = if length > base {
                (length - off) / (length - base)
            } else {
                0.0
            };
            let (dir, cx) = Self::child_direction(rng, &lv, c, d, x, ratio);
            if make_stems {
                let lmax = lv.length + lv.length_v * sym(rng);
                let len = if st.level == 0 {
                    length * lmax * shape_ratio(sp.shape, ratio)
                } else {
                    lmax * (length - 0.6 * off)
                };
                if len <= 0.0 {
                    continue;
                }
                let z = off / length;
                let r = (st.radius * math::pow(len / length, sp.ratio_power))
                    .min(self.radius_at(st.level, st.radius, z));
                let segs = match self.detail.segments[next as usize] {
                    0 => lv.curve_res,
                    n => n,
                };
                self.stem(StemStart {
                    level: next,
                    start: p,
                    dir,
                    x: cx,
                    length: len,
                    radius: r,
                    offset: off,
                    parent_length: length,
                    segments: segs,
                    key: child_seed(st.key, SALT_CHILD, c),
                })?;
            } else {
                if self.tree.leaves.len() >= MAX_LEAVES_PER_TREE {
                    return Err(Error::BadPreset(format!(
                        "species '{}' makes more than {MAX_LEAVES_PER_TREE} leaves per tree",
                        sp.name
                    )));
                }
                // The blade contains the leaf's axis and faces away from the twig;
                // leaf bend turns its face toward the sky.
                let side = d.cross(dir);
                let side = if side.length() > 1e-4 {
                    side.normalize()
                } else {
                    cx
                };
                let mut n = side.cross(dir).normalize();
                if n.y < 0.0 {
                    n = -n;
                }
                let n = (n + (Vec3::Y - n) * sp.leaf_bend).normalize();
                let axis = orthonormal(dir, n);
                self.tree.leaves.push(Leaf {
                    base: p,
                    axis,
                    normal: n,
                    length: sp.leaf_scale,
                    width: sp.leaf_scale * sp.leaf_scale_x,
                });
            }
        }
        Ok(())
    }
}

/// Upper bounds of the stems and leaves a species makes (every count at its
/// maximum, splits aside), for refusing absurd presets before growing.
pub fn estimate(species: &Species, detail: &Detail) -> (f64, f64) {
    let levels = species.levels.min(detail.stem_levels) as usize;
    let mut stems = 1.0f64;
    let mut at_level = 1.0f64;
    for l in 1..levels {
        at_level *= species.level[l].branches as f64;
        stems += at_level;
    }
    let leaves = if levels == species.levels as usize {
        at_level * species.leaves as f64 * detail.leaf_density as f64
    } else {
        0.0
    };
    (stems, leaves)
}

/// An upper bound of the triangles one tree of `species` makes with `detail`
/// (every count at its maximum, the most sides and segments of any level).
pub fn triangle_estimate(species: &Species, detail: &Detail) -> f64 {
    let (stems, leaves) = estimate(species, detail);
    let sides = *detail.sides.iter().max().unwrap_or(&3) as f64;
    let segs = species
        .level
        .iter()
        .map(|l| l.curve_res)
        .chain(detail.segments.iter().copied())
        .max()
        .unwrap_or(1) as f64;
    stems * 2.0 * sides * segs + 2.0 * leaves
}

/// Grow one tree of `species` at `origin`, turned by `yaw` radians about `+y`.
/// `rng` is the tree's own stream: it draws the tree's scale, trunk length
/// and the seed from which every stem derives its own generator.
pub fn grow(
    species: &Species,
    detail: Detail,
    rng: &mut Pcg32,
    origin: Vec3,
    yaw: f32,
) -> Result<Tree, Error> {
    let (stems, leaves) = estimate(species, &detail);
    if stems > MAX_STEMS_PER_TREE as f64 || leaves > MAX_LEAVES_PER_TREE as f64 {
        return Err(Error::BadPreset(format!(
            "species '{}' would make up to {stems} stems and {leaves} leaves per tree; at most {MAX_STEMS_PER_TREE} stems and {MAX_LEAVES_PER_TREE} leaves",
            species.name
        )));
    }
    let scale = species.scale + species.scale_v * sym(rng);
    let l0 = species.level[0];
    let length = (l0.length + l0.length_v * sym(rng)) * scale;
    let key = (rng.next_u32() as u64) << 32 | rng.next_u32() as u64;
    let mut g = Grower {
        sp: species,
        detail,
        tree: Tree::default(),
    };
    let segments = match detail.segments[0] {
        0 => l0.curve_res,
        n => n,
    };
    g.stem(StemStart {
        level: 0,
        start: origin,
        dir: Vec3::Y,
        x: rotate(Vec3::X, Vec3::Y, yaw),
        length,
        radius: length * species.ratio,
        offset: 0.0,
        parent_length: 0.0,
        segments,
        key,
    })?;
    Ok(g.tree)
}

/// The four corners of a leaf: base−, base+, tip+, tip− (uv (0,0), (1,0), (1,1), (0,1)).
pub fn leaf_corners(l: &Leaf) -> [Vec3; 4] {
    let side = l.normal.cross(l.axis) * (l.width * 0.5);
    let tip = l.base + l.axis * l.length;
    [l.base - side, l.base + side, tip + side, tip - side]
}

/// Append a tree's triangles: stems as tapered generalized cylinders
/// (`detail.sides` per level, rings at the skeleton's points, a parallel-
/// transported frame, uv `u` around and `v` along in units of the base
/// circumference), then leaves as quads of two triangles.
pub fn mesh_tree(tree: &Tree, detail: &Detail, mesh: &mut Mesh, bark: u16, leaf: u16) {
    mesh_stems(tree, detail, mesh, bark, MAX_LEVELS as u32);
    mesh_leaves(tree, mesh, leaf);
}

/// Append the stems of level `< max_level` only (§2 draws twigs as texels).
pub fn mesh_stems(tree: &Tree, detail: &Detail, mesh: &mut Mesh, bark: u16, max_level: u32) {
    for stem in tree.stems.iter().filter(|s| s.level < max_level) {
        let sides = detail.sides[stem.level as usize].max(3);
        let first = mesh.positions.len() as u32;
        let circumference = 2.0 * PI * stem.radii[0].max(1e-6);
        let mut x = perpendicular((stem.points[1] - stem.points[0]).normalize_or_zero());
        let mut along = 0.0;
        for (i, p) in stem.points.iter().enumerate() {
            let d = if i + 1 < stem.points.len() {
                stem.points[i + 1] - *p
            } else {
                *p - stem.points[i - 1]
            }
            .normalize_or_zero();
            x = orthonormal(x, d);
            let y = d.cross(x);
            if i > 0 {
                along += (*p - stem.points[i - 1]).length();
            }
            for k in 0..=sides {
                let a = 2.0 * PI * k as f32 / sides as f32;
                let n = x * math::cos(a) + y * math::sin(a);
                mesh.vertex(
                    *p + n * stem.radii[i],
                    n,
                    Vec2::new(k as f32 / sides as f32, along / circumference),
                );
            }
        }
        let row = sides + 1;
        for i in 0..stem.points.len() as u32 - 1 {
            for k in 0..sides {
                let a = first + i * row + k;
                let (b, c, d) = (a + 1, a + row, a + row + 1);
                mesh.triangle(a, b, d, bark);
                mesh.triangle(a, d, c, bark);
            }
        }
    }
}

/// Append the leaves as quads of two triangles.
pub fn mesh_leaves(tree: &Tree, mesh: &mut Mesh, leaf: u16) {
    for l in &tree.leaves {
        let c = leaf_corners(l);
        let uv = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        let v: Vec<u32> = (0..4).map(|k| mesh.vertex(c[k], l.normal, uv[k])).collect();
        mesh.triangle(v[0], v[1], v[2], leaf);
        mesh.triangle(v[0], v[2], v[3], leaf);
    }
}

/// Triangles [`mesh_tree`] will make for `tree`.
pub fn triangle_count(tree: &Tree, detail: &Detail) -> usize {
    let stems: usize = tree
        .stems
        .iter()
        .map(|s| 2 * detail.sides[s.level as usize].max(3) as usize * (s.points.len() - 1))
        .sum();
    stems + 2 * tree.leaves.len()
}
