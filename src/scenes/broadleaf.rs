//! The §1 scenes (polygons): `broadleaf`, `poplars-sunset`,
//! `willow-sunshine`, `broadleaf-1m`, and the daylight most scenes share.

use super::{check_tree_budget, Builder};
use crate::error::Error;
use crate::lighting::Light;
use crate::rng::{streams, Pcg32};
use crate::scene::{sun_direction, Camera, Scene};
use crate::settings::Settings;
use glam::{Vec3, Vec4};

/// A daylight sun from the settings: white-yellow, GL default scene ambient.
pub fn daylight(settings: &Settings) -> Light {
    Light {
        scene_ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
        ambient: Vec4::new(0.12, 0.13, 0.16, 1.0),
        diffuse: Vec4::new(0.95, 0.9, 0.8, 1.0),
        specular: Vec4::new(0.3, 0.3, 0.3, 1.0),
        to_light: sun_direction(settings.sun_azimuth_deg, settings.sun_elevation_deg),
    }
}

/// `broadleaf` (the paper's Figs. 1–5): one quaking aspen on a 60 m ground, sun high to one side.
pub fn broadleaf(s: &Settings) -> Result<Scene, Error> {
    let mut b = Builder::new(s.seed, 30.0);
    b.plant("quaking-aspen", 0, Vec3::ZERO, s)?;
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(3.0, 5.5, 30.0),
        target: Vec3::new(0.0, 7.0, 0.0),
        up: Vec3::Y,
        fovy_deg: 40.0,
        near: 0.5,
        far: 200.0,
    });
    Ok(b.finish("broadleaf", camera, daylight(s), Vec3::new(0.62, 0.75, 0.9)))
}

/// `poplars-sunset` (Fig. 6): a row of Lombardy poplars, 8 m apart along x
/// from x = −16 (five by default),
/// under a low warm sun from −x, so the shadows run along the ground and
/// across the neighbouring trees.
/// More `trees` than IDcolors can name are refused before growing any
/// ([`check_tree_budget`]).
pub fn poplars_sunset(s: &Settings) -> Result<Scene, Error> {
    check_tree_budget("lombardy-poplar", s.trees, s)?;
    let mut b = Builder::new(s.seed, 70.0);
    let n = s.trees;
    let mut place = Pcg32::new(s.seed, streams::PLACEMENT);
    for i in 0..n {
        // Fixed spots (tree 2 at x = 0), so adding a tree moves no other.
        let x = (i as f32 - 2.0) * 8.0 + place.range(-0.8, 0.8);
        let z = place.range(-1.0, 1.0);
        b.plant("lombardy-poplar", i as u64, Vec3::new(x, 0.0, z), s)?;
    }
    let light = Light {
        scene_ambient: Vec4::new(0.16, 0.14, 0.16, 1.0),
        ambient: Vec4::new(0.10, 0.07, 0.09, 1.0),
        diffuse: Vec4::new(1.0, 0.62, 0.36, 1.0),
        specular: Vec4::new(0.3, 0.2, 0.1, 1.0),
        to_light: sun_direction(s.sun_azimuth_deg, s.sun_elevation_deg),
    };
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(-30.0, 6.0, 44.0),
        target: Vec3::new(2.0, 10.0, 0.0),
        up: Vec3::Y,
        fovy_deg: 45.0,
        near: 0.5,
        far: 300.0,
    });
    Ok(b.finish("poplars-sunset", camera, light, Vec3::new(0.93, 0.64, 0.47)))
}

/// `willow-sunshine` (Fig. 7): one weeping willow in a high sun.
pub fn willow_sunshine(s: &Settings) -> Result<Scene, Error> {
    let mut b = Builder::new(s.seed, 30.0);
    b.plant("weeping-willow", 0, Vec3::ZERO, s)?;
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(4.0, 4.0, 27.0),
        target: Vec3::new(0.0, 6.5, 0.0),
        up: Vec3::Y,
        fovy_deg: 45.0,
        near: 0.5,
        far: 200.0,
    });
    Ok(b.finish(
        "willow-sunshine",
        camera,
        daylight(s),
        Vec3::new(0.55, 0.72, 0.95),
    ))
}

/// `broadleaf-1m`: a grove of quaking aspens in rows of four, 10 m apart,
/// every tree in view; the default 10 trees make over 1,000,000 triangles.
/// More `trees` than IDcolors can name are refused before growing any
/// ([`check_tree_budget`]).
pub fn broadleaf_1m(s: &Settings) -> Result<Scene, Error> {
    check_tree_budget("quaking-aspen", s.trees, s)?;
    let mut b = Builder::new(s.seed, 80.0);
    let mut place = Pcg32::new(s.seed, streams::PLACEMENT);
    for i in 0..s.trees {
        let (row, col) = ((i / 4) as f32, (i % 4) as f32);
        let x = (col - 1.5) * 10.0
            + place.range(-1.5, 1.5)
            + if row as u32 % 2 == 1 { 5.0 } else { 0.0 };
        let z = -row * 10.0 + place.range(-1.5, 1.5);
        b.plant("quaking-aspen", i as u64, Vec3::new(x, 0.0, z), s)?;
    }
    // The camera frames the default three rows whatever the count, so
    // scaling runs with fewer trees see the same view.
    let rows = 3.0;
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.0, 9.0 + 3.0 * rows, 20.0 + 6.0 * rows),
        target: Vec3::new(0.0, 6.0, -5.0 * (rows - 1.0)),
        up: Vec3::Y,
        fovy_deg: 55.0,
        near: 0.5,
        far: 500.0,
    });
    Ok(b.finish(
        "broadleaf-1m",
        camera,
        daylight(s),
        Vec3::new(0.62, 0.75, 0.9),
    ))
}
