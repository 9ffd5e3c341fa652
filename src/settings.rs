//! Render settings: every knob a scene or a user may turn, with its range.
//!
//! Each key, its type, default and range is listed in `spec/scene-settings.md`.
//! A value that does not parse, is not finite, or is out of range is refused
//! with [`Error::BadSetting`]; an unknown key with [`Error::UnknownSetting`].

use crate::error::Error;
use alloc::format;
use alloc::string::{String, ToString};

/// Largest image or SZ-buffer side accepted (see [`crate::gl::MAX_VIEWPORT_SIDE`]).
pub const MAX_SIDE: u32 = crate::gl::MAX_VIEWPORT_SIDE;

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
}

/// Every settable key, in the order `spec/` lists them.
pub const KEYS: [&str; 6] = [
    "width",
    "height",
    "seed",
    "sz-size",
    "sun-azimuth",
    "sun-elevation",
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

fn parse_side(key: &str, value: &str) -> Result<u32, Error> {
    let v: u32 = value
        .parse()
        .map_err(|_| bad(key, value, "not a whole number"))?;
    if v == 0 || v > MAX_SIDE {
        return Err(bad(key, value, &format!("must be in 1..={MAX_SIDE}")));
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

impl Settings {
    /// Set `key` to `value` (both as typed on the command line).
    pub fn apply(&mut self, key: &str, value: &str) -> Result<(), Error> {
        match key {
            "width" => self.width = parse_side(key, value)?,
            "height" => self.height = parse_side(key, value)?,
            "sz-size" => self.sz_size = parse_side(key, value)?,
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
            _ => return Err(Error::UnknownSetting(key.to_string())),
        }
        Ok(())
    }

    /// `(key, value)` pairs of every setting, in [`KEYS`] order, for the manifest.
    pub fn entries(&self) -> [(&'static str, String); 6] {
        [
            ("width", self.width.to_string()),
            ("height", self.height.to_string()),
            ("seed", self.seed.to_string()),
            ("sz-size", self.sz_size.to_string()),
            ("sun-azimuth", format!("{}", self.sun_azimuth_deg)),
            ("sun-elevation", format!("{}", self.sun_elevation_deg)),
        ]
    }
}
