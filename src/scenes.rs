//! Built-in scenes and the procedural textures they use.
//!
//! `broadleaf`: one broadleaf tree (trunk, two levels of branches, textured
//! alpha-tested leaves) on a textured ground, sun high to one side. The tree
//! comes from a small deterministic generator; species models arrive with the
//! Weber–Penn generator.

use crate::error::Error;
use crate::lighting::{Light, Material};
use crate::math;
use crate::rng::Pcg32;
use crate::scene::{sun_direction, Camera, Mesh, Scene, Surface, Texture};
use crate::settings::Settings;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::f32::consts::PI;
use glam::{Vec2, Vec3, Vec4};

/// Names of the built-in scenes, in the order `sylva scenes` prints them.
pub const SCENES: [&str; 1] = ["broadleaf"];

/// Build a built-in scene by name with the given settings.
pub fn build(name: &str, settings: &Settings) -> Result<Scene, Error> {
    match name {
        "broadleaf" => Ok(broadleaf(settings)),
        _ => Err(Error::UnknownScene(name.to_string())),
    }
}

/// Surface indices of the broadleaf scene.
const GROUND: u16 = 0;
const BARK: u16 = 1;
const LEAF: u16 = 2;

/// Rodrigues rotation of `v` about unit `axis` by `angle` radians.
pub fn rotate(v: Vec3, axis: Vec3, angle: f32) -> Vec3 {
    let (s, c) = (math::sin(angle), math::cos(angle));
    v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
}

/// Some unit vector perpendicular to unit `v`.
fn perpendicular(v: Vec3) -> Vec3 {
    let a = if math::abs(v.y) < 0.9 {
        Vec3::Y
    } else {
        Vec3::X
    };
    v.cross(a).normalize()
}

/// Append a tapered cylinder (open at both ends) from `base` along `dir`.
fn cylinder(
    mesh: &mut Mesh,
    base: Vec3,
    dir: Vec3,
    length: f32,
    r0: f32,
    r1: f32,
    sides: u32,
    surface: u16,
) {
    let x = perpendicular(dir);
    let y = dir.cross(x);
    let first = mesh.positions.len() as u32;
    for ring in 0..2u32 {
        let t = ring as f32;
        let r = r0 + (r1 - r0) * t;
        let c = base + dir * (length * t);
        for k in 0..=sides {
            let a = 2.0 * PI * k as f32 / sides as f32;
            let n = x * math::cos(a) + y * math::sin(a);
            // Slope of the taper tilts the normal toward the axis.
            let normal = (n * length + dir * (r0 - r1)).normalize();
            mesh.vertex(
                c + n * r,
                normal,
                Vec2::new(k as f32 / sides as f32, t * length * 2.0),
            );
        }
    }
    let row = sides + 1;
    for k in 0..sides {
        let (a, b) = (first + k, first + k + 1);
        let (c, d) = (a + row, b + row);
        mesh.triangle(a, b, d, surface);
        mesh.triangle(a, d, c, surface);
    }
}

/// Append one leaf: a quad of `length × width` from `base` along `axis`,
/// textured with the whole leaf texture (t = 0 at the stalk).
fn leaf(mesh: &mut Mesh, base: Vec3, axis: Vec3, side: Vec3, length: f32, width: f32) {
    let n = side.cross(axis).normalize();
    let h = side * (width * 0.5);
    let tip = base + axis * length;
    let a = mesh.vertex(base - h, n, Vec2::new(0.0, 0.0));
    let b = mesh.vertex(base + h, n, Vec2::new(1.0, 0.0));
    let c = mesh.vertex(tip + h, n, Vec2::new(1.0, 1.0));
    let d = mesh.vertex(tip - h, n, Vec2::new(0.0, 1.0));
    mesh.triangle(a, b, c, LEAF);
    mesh.triangle(a, c, d, LEAF);
}

/// The golden angle in radians, the azimuth step between successive children.
const GOLDEN_ANGLE: f32 = 2.399_963;

/// One stem and, recursively, its children and leaves.
fn stem(
    mesh: &mut Mesh,
    rng: &mut Pcg32,
    level: u32,
    base: Vec3,
    dir: Vec3,
    length: f32,
    radius: f32,
) {
    let sides = [12, 8, 5][level as usize];
    let tip_radius = radius * 0.35;
    // Two segments with a small bend, so the stem is not a rod.
    let bend_axis = perpendicular(dir);
    let dir2 = rotate(dir, bend_axis, rng.range(-0.25, 0.25)).normalize();
    let mid_r = 0.5 * (radius + tip_radius);
    cylinder(mesh, base, dir, length * 0.5, radius, mid_r, sides, BARK);
    let mid = base + dir * (length * 0.5);
    cylinder(
        mesh,
        mid,
        dir2,
        length * 0.5,
        mid_r,
        tip_radius,
        sides,
        BARK,
    );
    let point_at = |t: f32| {
        if t < 0.5 {
            base + dir * (length * t)
        } else {
            mid + dir2 * (length * (t - 0.5))
        }
    };
    let dir_at = |t: f32| if t < 0.5 { dir } else { dir2 };
    let mut phi = rng.range(0.0, 2.0 * PI);
    if level < 2 {
        let (count, start) = if level == 0 { (9, 0.42) } else { (6, 0.25) };
        for i in 0..count {
            let t = start + (1.0 - start) * (i as f32 + rng.range(0.2, 0.8)) / count as f32;
            let d = dir_at(t);
            phi += GOLDEN_ANGLE + rng.range(-0.3, 0.3);
            let down = if level == 0 {
                rng.range(0.75, 1.05)
            } else {
                rng.range(0.6, 0.9)
            };
            let side = rotate(perpendicular(d), d, phi);
            let child = rotate(d, side.cross(d).normalize(), down).normalize();
            // Upward tendency of the crown.
            let child = (child + Vec3::Y * 0.35).normalize();
            let remaining = 1.0 - t;
            let child_len = if level == 0 {
                length * (0.35 + 0.45 * remaining) * rng.range(0.85, 1.1)
            } else {
                length * (0.45 + 0.3 * remaining)
            };
            let child_r = radius * if level == 0 { 0.38 } else { 0.45 } * (0.6 + 0.4 * remaining);
            stem(mesh, rng, level + 1, point_at(t), child, child_len, child_r);
        }
    } else {
        let count = 14;
        for i in 0..count {
            let t = 0.15 + 0.85 * (i as f32 + 0.5) / count as f32;
            let d = dir_at(t);
            phi += GOLDEN_ANGLE;
            let out = rotate(perpendicular(d), d, phi);
            let axis = rotate(d, d.cross(out).normalize(), -rng.range(0.6, 1.2)).normalize();
            let axis = (axis - Vec3::Y * 0.25).normalize();
            let twist = rng.range(-0.6, 0.6);
            let side = rotate(perpendicular(axis), axis, twist + phi);
            let size = rng.range(0.85, 1.15);
            leaf(mesh, point_at(t), axis, side, 0.34 * size, 0.2 * size);
        }
    }
}

/// A leaf-shaped alpha cut-out: 1 inside `|s − ½| < w(t)`, a pointed ellipse.
fn leaf_texture(rng: &mut Pcg32) -> Texture {
    let (w, h) = (32u32, 64u32);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        let t = (j as f32 + 0.5) / h as f32;
        let half = 0.46 * math::pow(math::sin(PI * t), 0.8) * (1.0 - 0.35 * t);
        for i in 0..w {
            let s = (i as f32 + 0.5) / w as f32;
            let d = math::abs(s - 0.5);
            let inside = t > 0.04 && d < half;
            let vein = d < 0.035;
            let g = rng.range(-0.04, 0.04);
            let (r, gg, b) = if vein {
                (0.55, 0.72, 0.30)
            } else {
                (0.25 + g, 0.55 + g, 0.14)
            };
            texels.push([
                (r * 255.0) as u8,
                (gg * 255.0) as u8,
                (b * 255.0) as u8,
                if inside { 255 } else { 0 },
            ]);
        }
    }
    Texture {
        width: w,
        height: h,
        texels,
    }
}

/// Bark: brown with vertical streaks.
fn bark_texture(rng: &mut Pcg32) -> Texture {
    let (w, h) = (32u32, 32u32);
    let streak: Vec<f32> = (0..w).map(|_| rng.range(-0.08, 0.08)).collect();
    let mut texels = Vec::with_capacity((w * h) as usize);
    for _j in 0..h {
        for s in streak.iter().take(w as usize) {
            let v = s + rng.range(-0.03, 0.03);
            texels.push([
                ((0.42 + v) * 255.0) as u8,
                ((0.30 + v) * 255.0) as u8,
                ((0.20 + v) * 255.0) as u8,
                255,
            ]);
        }
    }
    Texture {
        width: w,
        height: h,
        texels,
    }
}

/// Ground: grass-green value noise.
fn ground_texture(rng: &mut Pcg32) -> Texture {
    let (w, h) = (64u32, 64u32);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for _ in 0..w * h {
        let v = rng.range(-0.06, 0.06);
        let dry = rng.range(0.0, 1.0) < 0.15;
        let (r, g, b) = if dry {
            (0.55, 0.52, 0.30)
        } else {
            (0.36, 0.55, 0.22)
        };
        texels.push([
            ((r + v) * 255.0) as u8,
            ((g + v) * 255.0) as u8,
            ((b + v) * 255.0) as u8,
            255,
        ]);
    }
    Texture {
        width: w,
        height: h,
        texels,
    }
}

fn material(diffuse: f32, specular: f32, shininess: f32) -> Material {
    Material {
        ambient: Vec4::new(1.0, 1.0, 1.0, 1.0),
        diffuse: Vec4::new(diffuse, diffuse, diffuse, 1.0),
        specular: Vec4::new(specular, specular, specular, 1.0),
        emission: Vec4::new(0.0, 0.0, 0.0, 1.0),
        shininess,
    }
}

/// The sun of every built-in scene, from the settings.
pub fn sun(settings: &Settings) -> Light {
    Light {
        scene_ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
        ambient: Vec4::new(0.12, 0.13, 0.16, 1.0),
        diffuse: Vec4::new(0.95, 0.9, 0.8, 1.0),
        specular: Vec4::new(0.3, 0.3, 0.3, 1.0),
        to_light: sun_direction(settings.sun_azimuth_deg, settings.sun_elevation_deg),
    }
}

/// Half the side of the broadleaf scene's square ground, in metres.
pub const BROADLEAF_GROUND_HALF: f32 = 10.0;

/// The `broadleaf` scene (P1): one tree on a ground plane.
pub fn broadleaf(settings: &Settings) -> Scene {
    // Separate streams: textures never change with the tree, and vice versa.
    let mut tex_rng = Pcg32::new(settings.seed, 1);
    let mut tree_rng = Pcg32::new(settings.seed, 2);
    let textures = alloc::vec![
        ground_texture(&mut tex_rng),
        bark_texture(&mut tex_rng),
        leaf_texture(&mut tex_rng),
    ];
    let surfaces = alloc::vec![
        Surface {
            name: String::from("ground"),
            material: material(1.0, 0.0, 0.0),
            texture: Some(0),
            alpha_test: false
        },
        Surface {
            name: String::from("bark"),
            material: material(1.0, 0.05, 8.0),
            texture: Some(1),
            alpha_test: false
        },
        Surface {
            name: String::from("leaf"),
            material: material(1.0, 0.15, 24.0),
            texture: Some(2),
            alpha_test: true
        },
    ];
    let mut mesh = Mesh::default();
    // Ground first: two triangles, uv repeating every 2 m.
    let g = BROADLEAF_GROUND_HALF;
    let rep = g;
    let a = mesh.vertex(Vec3::new(-g, 0.0, g), Vec3::Y, Vec2::new(0.0, 0.0));
    let b = mesh.vertex(Vec3::new(g, 0.0, g), Vec3::Y, Vec2::new(rep, 0.0));
    let c = mesh.vertex(Vec3::new(g, 0.0, -g), Vec3::Y, Vec2::new(rep, rep));
    let d = mesh.vertex(Vec3::new(-g, 0.0, -g), Vec3::Y, Vec2::new(0.0, rep));
    mesh.triangle(a, b, c, GROUND);
    mesh.triangle(a, c, d, GROUND);
    stem(&mut mesh, &mut tree_rng, 0, Vec3::ZERO, Vec3::Y, 5.2, 0.2);
    Scene {
        name: String::from("broadleaf"),
        mesh,
        surfaces,
        textures,
        camera: Camera {
            eye: Vec3::new(1.5, 2.6, 11.0),
            target: Vec3::new(0.6, 2.6, 0.0),
            up: Vec3::Y,
            fovy_deg: 45.0,
            near: 0.5,
            far: 60.0,
        },
        light: sun(settings),
        sky: Vec3::new(0.62, 0.75, 0.9),
    }
}
