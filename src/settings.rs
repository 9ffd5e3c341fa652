//! Render settings: every knob a scene or a user may turn, with its range.
//!
//! Each scene has its own defaults ([`crate::scenes::default_settings`]); the
//! command line applies `--set KEY=VALUE` on top. Every key, its type and range
//! is listed in `spec/scene-settings.md`. A value that does not parse, is not
//! finite, or is out of range is refused with [`Error::BadSetting`]; an
//! unknown key with [`Error::UnknownSetting`].

use crate::error::Error;
use crate::weber_penn::{Detail, MAX_LEVELS};
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;

/// Largest image or SZ-buffer side accepted (see [`crate::gl::MAX_VIEWPORT_SIDE`]).
pub const MAX_SIDE: u32 = crate::gl::MAX_VIEWPORT_SIDE;
/// Most trees a scene's `trees` setting may ask for.
pub const MAX_TREES: u32 = 10_000;

/// The settings of one render.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Image width in pixels (`width`, 1..=16384).
    pub width: u32,
    /// Image height in pixels (`height`, 1..=16384).
    pub height: u32,
    /// Scene seed (`seed`, any u64): the only source of randomness.
    pub seed: u64,
    /// SZ-buffer side in texels (`sz-size`, 1..=16384), A3.
    pub sz_size: u32,
    /// Sun azimuth in degrees (`sun-azimuth`, -360..=360), clockwise from +z toward +x.
    pub sun_azimuth_deg: f32,
    /// Sun elevation in degrees above the horizon (`sun-elevation`, (0, 90]).
    pub sun_elevation_deg: f32,
    /// Trees in scenes that plant several (`trees`, 1..=10000).
    pub trees: u32,
    /// Level of detail of every tree (`leaf-density`, `stem-levels`, `stem-sides`, `stem-segments`).
    pub detail: Detail,
    /// §2: γ, optical depth per unit density per metre (`gamma`, [0, 10000]).
    pub gamma: f32,
    /// §2: eye-ray step as a fraction of a box's smallest world voxel edge (`step`, (0, 16]).
    pub step: f32,
    /// §2: shadow-ray step, the same fraction (`shadow-step`, (0, 16]).
    pub shadow_step: f32,
    /// §2: voxels per texel edge (`texel-resolution`, 1..=128).
    pub texel_resolution: u32,
    /// §2: needles per bundle (`needles`, 0..=1000).
    pub needles: u32,
    /// §2: accelerate rays with the BSP (`bsp`, `on` or `off`).
    pub bsp: bool,
    /// §3: finest volume voxels per edge (`volume-resolution`, a power of two in 2..=256).
    pub volume_resolution: u32,
    /// §3: added to the level chosen from the footprint (`level-bias`, [-8, 8]).
    pub level_bias: f32,
    /// §3: light-cache points per box edge (`light-grid`, 1..=32).
    pub light_grid: u32,
    /// §4: a tree covering less than this fraction of the image height is far (`far-fraction`, (0, 1]).
    pub far_fraction: f32,
    /// §1: how the shadow mask is made (`shadow-mode`: `sz`, `pcf` or `exact`; `pcf-kernel` odd 1..=15).
    pub shadow_mode: crate::section1::ShadowMode,
    /// A camera replacing the scene's own (scene files' `camera`); `None` keeps the scene's.
    pub camera: Option<crate::scene::Camera>,
    /// Refuse a render whose estimated memory is above this (`memory-limit-mib`, 16..=1048576).
    pub memory_limit_mib: u32,
    /// Samples per pixel edge (`supersample`, 1..=16): the scene is rendered
    /// at `supersample` times the width and height and `final` is their box
    /// filter (`spec/tradeoffs.md`).
    pub supersample: u32,
    /// §2 ground truth: draw texel boxes as their texels (`conifer-mode=texels`,
    /// the paper) or as the needles they were made from, ray traced as
    /// explicit cylinders (`cylinders`, [`crate::needles`]).
    pub cylinders: bool,
    /// `far-tree`: metres from the eye to the tree (`distance`, [1, 5000]).
    pub distance: f32,
}

/// Every settable key, in the order `spec/` lists them.
pub const KEYS: [&str; 27] = [
    "width",
    "height",
    "seed",
    "sz-size",
    "sun-azimuth",
    "sun-elevation",
    "trees",
    "leaf-density",
    "stem-levels",
    "stem-sides",
    "stem-segments",
    "gamma",
    "step",
    "shadow-step",
    "texel-resolution",
    "needles",
    "bsp",
    "volume-resolution",
    "level-bias",
    "light-grid",
    "far-fraction",
    "shadow-mode",
    "pcf-kernel",
    "memory-limit-mib",
    "supersample",
    "conifer-mode",
    "distance",
];

impl Default for Settings {
    fn default() -> Self {
        Settings {
            width: 640,
            height: 480,
            seed: 1,
            sz_size: 2048,
            sun_azimuth_deg: -50.0,
            sun_elevation_deg: 50.0,
            trees: 1,
            detail: Detail::default(),
            gamma: 80.0,
            step: 0.5,
            shadow_step: 1.0,
            texel_resolution: 16,
            needles: 40,
            bsp: true,
            volume_resolution: 32,
            level_bias: 0.0,
            light_grid: 6,
            far_fraction: crate::landscape::DEFAULT_FAR_FRACTION,
            shadow_mode: crate::section1::ShadowMode::Sz,
            camera: None,
            memory_limit_mib: 8192,
            supersample: 1,
            cylinders: false,
            distance: 150.0,
        }
    }
}

fn bad(key: &str, value: &str, reason: &str) -> Error {
    Error::BadSetting {
        key: key.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

fn parse_int(key: &str, value: &str, lo: u32, hi: u32) -> Result<u32, Error> {
    let v: u32 = value
        .trim()
        .parse()
        .map_err(|_| bad(key, value, "not a whole number"))?;
    if v < lo || v > hi {
        return Err(bad(key, value, &format!("must be in {lo}..={hi}")));
    }
    Ok(v)
}

fn parse_finite(key: &str, value: &str) -> Result<f32, Error> {
    let v: f32 = value.parse().map_err(|_| bad(key, value, "not a number"))?;
    if !v.is_finite() {
        return Err(bad(key, value, "not finite"));
    }
    Ok(v)
}

fn parse_levels(key: &str, value: &str, lo: u32, hi: u32) -> Result<[u32; MAX_LEVELS], Error> {
    let parts: Vec<&str> = value.split(',').collect();
    if parts.len() != MAX_LEVELS {
        return Err(bad(
            key,
            value,
            &format!("needs {MAX_LEVELS} comma-separated values, one per stem level"),
        ));
    }
    let mut out = [0; MAX_LEVELS];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = parse_int(key, p, lo, hi)
            .map_err(|_| bad(key, value, &format!("each value must be in {lo}..={hi}")))?;
    }
    Ok(out)
}

fn join(v: &[u32]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl Settings {
    /// A conservative estimate of a render's peak memory in MiB from the
    /// settings alone (before anything is allocated): about 200 bytes per
    /// image pixel, 16 per SZ texel, 64 per texel voxel in four variants,
    /// and 600 MiB for the largest scene's geometry.
    pub fn memory_estimate_mib(&self) -> f64 {
        let n = self.supersample as f64;
        let px = self.width as f64 * self.height as f64 * n * n * 200.0;
        let sz = self.sz_size as f64 * self.sz_size as f64 * 16.0;
        let (t, v) = (self.texel_resolution as f64, self.volume_resolution as f64);
        let tex = t * t * t * 64.0 * 8.0 + v * v * v * 48.0 * 3.0;
        (px + sz + tex) / (1024.0 * 1024.0) + 600.0
    }

    /// Refuse settings whose estimated memory is above `memory-limit-mib`.
    pub fn check_memory(&self) -> Result<(), Error> {
        let est = self.memory_estimate_mib();
        if est > self.memory_limit_mib as f64 {
            return Err(Error::BadSetting {
                key: String::from("memory-limit-mib"),
                value: self.memory_limit_mib.to_string(),
                reason: format!("this render needs about {est:.0} MiB (image, SZ-buffer, texels); raise the limit or lower the sizes"),
            });
        }
        Ok(())
    }

    /// §2's ray-marching settings (`gamma`, `step`, `shadow-step`, `bsp`).
    pub fn march(&self) -> crate::section2::MarchSettings {
        crate::section2::MarchSettings {
            gamma: self.gamma,
            step: self.step,
            shadow_step: self.shadow_step,
            bsp: self.bsp,
        }
    }

    /// §3's settings (`step`, shared with §2, `level-bias`, `light-grid`).
    pub fn volume(&self) -> crate::section3::VolumeSettings {
        crate::section3::VolumeSettings {
            step: self.step,
            level_bias: self.level_bias,
            light_grid: self.light_grid,
        }
    }

    /// The landscape's settings: §1's SZ size and shadow mode, §2's and §3's.
    pub fn landscape(&self) -> crate::landscape::LandscapeSettings {
        crate::landscape::LandscapeSettings {
            sz_size: self.sz_size,
            march: self.march(),
            volume: self.volume(),
            shadow_mode: self.shadow_mode,
        }
    }

    /// The settings the renderer samples at: width and height times
    /// `supersample`, `supersample` 1. Refused when a side would exceed
    /// [`MAX_SIDE`].
    pub fn sampled(&self) -> Result<Settings, Error> {
        let n = self.supersample;
        for (side, v) in [("width", self.width), ("height", self.height)] {
            if v as u64 * n as u64 > MAX_SIDE as u64 {
                return Err(bad(
                    "supersample",
                    &n.to_string(),
                    &format!("{side} {v} × supersample {n} exceeds {MAX_SIDE} samples"),
                ));
            }
        }
        Ok(Settings {
            width: self.width * n,
            height: self.height * n,
            supersample: 1,
            ..self.clone()
        })
    }

    /// Set `key` to `value` (both as typed on the command line).
    pub fn apply(&mut self, key: &str, value: &str) -> Result<(), Error> {
        match key {
            "width" => self.width = parse_int(key, value, 1, MAX_SIDE)?,
            "height" => self.height = parse_int(key, value, 1, MAX_SIDE)?,
            "sz-size" => self.sz_size = parse_int(key, value, 1, MAX_SIDE)?,
            "seed" => {
                self.seed = value
                    .parse()
                    .map_err(|_| bad(key, value, "not a whole number in 0..=2^64-1"))?
            }
            "sun-azimuth" => {
                let v = parse_finite(key, value)?;
                if !(-360.0..=360.0).contains(&v) {
                    return Err(bad(key, value, "must be in -360..=360 degrees"));
                }
                self.sun_azimuth_deg = v;
            }
            "sun-elevation" => {
                let v = parse_finite(key, value)?;
                if !(v > 0.0 && v <= 90.0) {
                    return Err(bad(
                        key,
                        value,
                        "must be in (0, 90] degrees: a sun at or below the horizon lights nothing",
                    ));
                }
                self.sun_elevation_deg = v;
            }
            "trees" => self.trees = parse_int(key, value, 1, MAX_TREES)?,
            "leaf-density" => {
                let v = parse_finite(key, value)?;
                if !(0.0..=8.0).contains(&v) {
                    return Err(bad(key, value, "must be in 0..=8"));
                }
                self.detail.leaf_density = v;
            }
            "stem-levels" => self.detail.stem_levels = parse_int(key, value, 1, MAX_LEVELS as u32)?,
            "stem-sides" => self.detail.sides = parse_levels(key, value, 3, 64)?,
            "stem-segments" => self.detail.segments = parse_levels(key, value, 0, 64)?,
            "gamma" => {
                let v = parse_finite(key, value)?;
                if !(0.0..=10_000.0).contains(&v) {
                    return Err(bad(key, value, "must be in 0..=10000"));
                }
                self.gamma = v;
            }
            "step" | "shadow-step" => {
                let v = parse_finite(key, value)?;
                if !(v > 0.0 && v <= 16.0) {
                    return Err(bad(key, value, "must be in (0, 16] voxel edges"));
                }
                if key == "step" {
                    self.step = v;
                } else {
                    self.shadow_step = v;
                }
            }
            "texel-resolution" => self.texel_resolution = parse_int(key, value, 1, 128)?,
            "volume-resolution" => {
                let v = parse_int(key, value, 2, 256)?;
                if !v.is_power_of_two() {
                    return Err(bad(key, value, "must be a power of two"));
                }
                self.volume_resolution = v;
            }
            "level-bias" => {
                let v = parse_finite(key, value)?;
                if !(-8.0..=8.0).contains(&v) {
                    return Err(bad(key, value, "must be in -8..=8"));
                }
                self.level_bias = v;
            }
            "light-grid" => self.light_grid = parse_int(key, value, 1, 32)?,
            "shadow-mode" => {
                use crate::section1::ShadowMode;
                self.shadow_mode = match value {
                    "sz" => ShadowMode::Sz,
                    "pcf" => ShadowMode::Pcf(match self.shadow_mode {
                        ShadowMode::Pcf(k) => k,
                        _ => 3,
                    }),
                    "exact" => ShadowMode::Exact,
                    _ => return Err(bad(key, value, "must be 'sz', 'pcf' or 'exact'")),
                }
            }
            "pcf-kernel" => {
                let k = parse_int(key, value, 1, 15)?;
                if k % 2 == 0 {
                    return Err(bad(key, value, "must be odd"));
                }
                self.shadow_mode = crate::section1::ShadowMode::Pcf(k);
            }
            "memory-limit-mib" => self.memory_limit_mib = parse_int(key, value, 16, 1 << 20)?,
            "far-fraction" => {
                let v = parse_finite(key, value)?;
                if !(v > 0.0 && v <= 1.0) {
                    return Err(bad(key, value, "must be in (0, 1]"));
                }
                self.far_fraction = v;
            }
            "needles" => self.needles = parse_int(key, value, 0, 1000)?,
            "supersample" => self.supersample = parse_int(key, value, 1, 16)?,
            "conifer-mode" => {
                self.cylinders = match value {
                    "texels" => false,
                    "cylinders" => true,
                    _ => return Err(bad(key, value, "must be 'texels' or 'cylinders'")),
                }
            }
            "distance" => {
                let v = parse_finite(key, value)?;
                if !(1.0..=5000.0).contains(&v) {
                    return Err(bad(key, value, "must be in 1..=5000 metres"));
                }
                self.distance = v;
            }
            "bsp" => {
                self.bsp = match value {
                    "on" => true,
                    "off" => false,
                    _ => return Err(bad(key, value, "must be 'on' or 'off'")),
                }
            }
            _ => return Err(Error::UnknownSetting(key.to_string())),
        }
        Ok(())
    }

    /// `(key, value)` pairs of every setting, in [`KEYS`] order, for the manifest.
    pub fn entries(&self) -> Vec<(&'static str, String)> {
        alloc::vec![
            ("width", self.width.to_string()),
            ("height", self.height.to_string()),
            ("seed", self.seed.to_string()),
            ("sz-size", self.sz_size.to_string()),
            ("sun-azimuth", format!("{}", self.sun_azimuth_deg)),
            ("sun-elevation", format!("{}", self.sun_elevation_deg)),
            ("trees", self.trees.to_string()),
            ("leaf-density", format!("{}", self.detail.leaf_density)),
            ("stem-levels", self.detail.stem_levels.to_string()),
            ("stem-sides", join(&self.detail.sides)),
            ("stem-segments", join(&self.detail.segments)),
            ("gamma", format!("{}", self.gamma)),
            ("step", format!("{}", self.step)),
            ("shadow-step", format!("{}", self.shadow_step)),
            ("texel-resolution", self.texel_resolution.to_string()),
            ("needles", self.needles.to_string()),
            ("bsp", String::from(if self.bsp { "on" } else { "off" })),
            ("volume-resolution", self.volume_resolution.to_string()),
            ("level-bias", format!("{}", self.level_bias)),
            ("light-grid", self.light_grid.to_string()),
            ("far-fraction", format!("{}", self.far_fraction)),
            (
                "shadow-mode",
                String::from(match self.shadow_mode {
                    crate::section1::ShadowMode::Sz => "sz",
                    crate::section1::ShadowMode::Pcf(_) => "pcf",
                    crate::section1::ShadowMode::Exact => "exact",
                }),
            ),
            (
                "pcf-kernel",
                match self.shadow_mode {
                    crate::section1::ShadowMode::Pcf(k) => k.to_string(),
                    _ => String::from("1"),
                },
            ),
            ("memory-limit-mib", self.memory_limit_mib.to_string()),
            ("supersample", self.supersample.to_string()),
            (
                "conifer-mode",
                String::from(if self.cylinders {
                    "cylinders"
                } else {
                    "texels"
                }),
            ),
            ("distance", format!("{}", self.distance)),
        ]
    }
}
