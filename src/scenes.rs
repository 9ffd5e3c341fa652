//! Built-in scenes and the procedural textures they use.
//!
//! Every tree is a Weber & Penn species ([`crate::weber_penn`]) grown from its
//! own PCG32 stream `srandom(seed, TREE_STREAM + index)`, so adding a tree never
//! changes another. Textures are made by code from their own streams.

use crate::error::Error;
use crate::lighting::{Light, Material};
use crate::math;
use crate::rng::Pcg32;
use crate::scene::{sun_direction, Camera, Mesh, Scene, Surface, Texture, TreeInfo};
use crate::section2::{
    bundle_needles, rasterize_needles, Needle, TexelBox, TexelGrid, TexelScene, BUNDLE_SHININESS,
};
use crate::section3::{
    filter_volume, terrain_mesh, Texcell, VolumeLevel, VolumeScene, VolumeTexture, VolumeVoxel,
};
use crate::settings::Settings;
use crate::weber_penn::{self, LeafShape, Species, PRESETS};
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::f32::consts::PI;
use glam::{Vec2, Vec3, Vec4};

/// Names of the built-in scenes, in the order `sylva scenes` prints them.
pub const SCENES: [&str; 11] = [
    "broadleaf",
    "poplars-sunset",
    "willow-sunshine",
    "broadleaf-1m",
    "pine",
    "needle-bundle",
    "forest",
    "overlap",
    "volume-check",
    "landscape",
    "far-tree",
];

/// The technique a built-in scene is drawn with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// §1: polygons, z-buffer shadows through ID colours.
    Polygons,
    /// §2: texels and polygons, ray traced with volume rendering.
    Texels,
    /// §3: volumetric textures in texcells over a terrain, V1 compositing.
    Volumes,
    /// All three at once, each tree classified (§4).
    Landscape,
}

impl Technique {
    /// Its name in manifests.
    pub fn name(self) -> &'static str {
        match self {
            Technique::Polygons => "polygons",
            Technique::Texels => "texels",
            Technique::Volumes => "volumes",
            Technique::Landscape => "landscape",
        }
    }
}

/// The technique of a built-in scene.
pub fn technique(name: &str) -> Result<Technique, Error> {
    match name {
        "broadleaf" | "poplars-sunset" | "willow-sunshine" | "broadleaf-1m" => {
            Ok(Technique::Polygons)
        }
        "pine" | "needle-bundle" => Ok(Technique::Texels),
        "forest" | "overlap" | "volume-check" => Ok(Technique::Volumes),
        "landscape" | "far-tree" => Ok(Technique::Landscape),
        _ => Err(Error::UnknownScene(name.to_string())),
    }
}

/// First PCG32 stream of the trees: tree `i` uses stream `TREE_STREAM + i`.
pub const TREE_STREAM: u64 = 1 << 32;
/// First PCG32 stream of the textures.
pub const TEXTURE_STREAM: u64 = 1 << 16;

/// The defaults of a built-in scene; `--set` applies on top.
pub fn default_settings(name: &str) -> Result<Settings, Error> {
    let mut s = Settings::default();
    match name {
        "broadleaf" => {}
        "poplars-sunset" => {
            s.sun_azimuth_deg = -80.0;
            s.sun_elevation_deg = 15.0;
            s.trees = 5;
        }
        "willow-sunshine" => {
            s.sun_azimuth_deg = -40.0;
            s.sun_elevation_deg = 65.0;
        }
        "broadleaf-1m" => {
            s.width = 1024;
            s.height = 768;
            s.trees = 10;
        }
        "pine" => {
            s.sun_azimuth_deg = -60.0;
            s.sun_elevation_deg = 40.0;
        }
        "forest" => {
            s.trees = 350;
            s.sun_azimuth_deg = -40.0;
            s.sun_elevation_deg = 35.0;
        }
        "far-tree" => {
            s.width = 320;
            s.height = 240;
        }
        "landscape" => {
            s.width = 1024;
            s.height = 768;
            s.sun_azimuth_deg = -35.0;
            s.sun_elevation_deg = 50.0;
        }
        "overlap" => {
            s.width = 160;
            s.height = 120;
            s.sun_azimuth_deg = -30.0;
            s.sun_elevation_deg = 60.0;
        }
        "volume-check" => {
            s.width = 160;
            s.height = 120;
            s.sun_azimuth_deg = -40.0;
            s.sun_elevation_deg = 45.0;
        }
        "needle-bundle" => {
            s.width = 320;
            s.height = 240;
            s.texel_resolution = 32;
            s.sun_azimuth_deg = -30.0;
            s.sun_elevation_deg = 45.0;
        }
        _ => return Err(Error::UnknownScene(name.to_string())),
    }
    Ok(s)
}

/// Refuse, before growing anything, a planting whose triangles could exceed
/// IDcolor capacity (`2^24 − 1`): `count` trees of `species`, each at most
/// [`weber_penn::triangle_estimate`].
pub fn check_tree_budget(species: &str, count: u32, s: &Settings) -> Result<(), Error> {
    let sp = Species::preset(species)?;
    let est = weber_penn::triangle_estimate(&sp, &s.detail) * count as f64;
    if est > crate::scene::MAX_TRIANGLES as f64 {
        return Err(Error::BadSetting {
            key: String::from("trees"),
            value: count.to_string(),
            reason: format!(
                "{count} trees of {species} could make up to {est:.0} triangles; IDcolors name at most 16777215 (2^24 - 1)"
            ),
        });
    }
    Ok(())
}

/// Build a built-in scene by name with the given settings.
pub fn build(name: &str, settings: &Settings) -> Result<Scene, Error> {
    match name {
        "poplars-sunset" => check_tree_budget("lombardy-poplar", settings.trees, settings)?,
        "broadleaf-1m" => check_tree_budget("quaking-aspen", settings.trees, settings)?,
        _ => {}
    }
    match name {
        "broadleaf" => broadleaf(settings),
        "poplars-sunset" => poplars_sunset(settings),
        "willow-sunshine" => willow_sunshine(settings),
        "broadleaf-1m" => broadleaf_1m(settings),
        "pine" | "needle-bundle" | "forest" | "overlap" | "volume-check" | "landscape"
        | "far-tree" => Err(Error::Degenerate(format!(
            "scene '{name}' is not drawn by §1 polygons"
        ))),
        _ => Err(Error::UnknownScene(name.to_string())),
    }
}

/// Build a built-in §2 scene (polygons and texel boxes) by name.
pub fn build_texels(name: &str, settings: &Settings) -> Result<TexelScene, Error> {
    if name == "pine" {
        check_tree_budget("small-pine", settings.trees, settings)?;
    }
    match name {
        "pine" => pine(settings),
        "needle-bundle" => needle_bundle_scene(settings),
        _ if SCENES.contains(&name) => Err(Error::Degenerate(format!(
            "scene '{name}' is drawn by §1 polygons"
        ))),
        _ => Err(Error::UnknownScene(name.to_string())),
    }
}

/// Needle-bundle grids a §2 scene shares among its boxes.
pub const BUNDLE_VARIANTS: u64 = 4;

fn bundle_grids(s: &Settings, color: [f32; 3]) -> (Vec<TexelGrid>, Vec<Vec<Needle>>) {
    (0..BUNDLE_VARIANTS)
        .map(|k| {
            let needles =
                bundle_needles(s.needles, &mut Pcg32::new(s.seed, TEXTURE_STREAM + 100 + k));
            let grid = rasterize_needles(s.texel_resolution, &needles, color, BUNDLE_SHININESS);
            (grid, needles)
        })
        .unzip()
}

/// A texel box around a twig from `start` to `end`: w along the twig (a
/// little beyond both ends), u and v across it, `half_base` wide at the base
/// tapering to 70 % at the tip (so the box is a true trilinear, not a
/// parallelepiped), turned about its axis by `spin`.
pub fn twig_box(start: Vec3, end: Vec3, half_base: f32, spin: f32, grid: usize) -> TexelBox {
    let axis = (end - start).normalize_or_zero();
    let len = (end - start).length();
    let side = weber_penn::rotate(weber_penn::perpendicular(axis), axis, spin);
    let up = axis.cross(side);
    let base = start - axis * (0.05 * len);
    let span = len * 1.15;
    let mut corners = [Vec3::ZERO; 8];
    for (i, c) in corners.iter_mut().enumerate() {
        let (u, v, w) = ((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
        let h = half_base * (1.0 - 0.3 * w);
        *c = base + axis * (w * span) + side * ((2.0 * u - 1.0) * h) + up * ((2.0 * v - 1.0) * h);
    }
    TexelBox { corners, grid }
}

/// Where pine `i` of the `pine` scene stands: the first at the origin, the
/// others behind it, alternating left and right, so adding one moves no other.
pub fn pine_spot(i: u32) -> Vec3 {
    if i == 0 {
        return Vec3::ZERO;
    }
    let row = i.div_ceil(2) as f32;
    let side = if i % 2 == 1 { -1.0 } else { 1.0 };
    Vec3::new(side * 2.5 * row, 0.0, -3.5 * row)
}

/// `pine` (Fig. 11): small pines (one by default, `trees` of them) whose
/// trunks and branches are polygons and whose twigs are needle-bundle
/// texels, on a textured ground under the sky.
pub fn pine(s: &Settings) -> Result<TexelScene, Error> {
    let mut b = Builder::new(s.seed, 20.0);
    let sp = Species::preset("small-pine")?;
    let (bark, _) = b.surfaces_for(&sp);
    let (grids, needles) = bundle_grids(s, sp.leaf_color);
    let mut boxes: Vec<TexelBox> = Vec::new();
    for i in 0..s.trees {
        let mut rng = Pcg32::new(s.seed, TREE_STREAM + i as u64);
        let yaw = rng.range(0.0, 2.0 * PI);
        // Needles are texels here: the skeleton is grown without leaf quads.
        let detail = weber_penn::Detail {
            leaf_density: 0.0,
            ..s.detail
        };
        let at = pine_spot(i);
        let tree = weber_penn::grow(&sp, detail, &mut rng, at, yaw)?;
        let first = b.mesh.triangles.len();
        weber_penn::mesh_stems(&tree, &detail, &mut b.mesh, bark, 2);
        for (k, st) in tree.stems.iter().filter(|st| st.level == 2).enumerate() {
            let (a, e) = (st.points[0], st.points[st.points.len() - 1]);
            boxes.push(twig_box(
                a,
                e,
                0.15,
                k as f32 * 2.399_963,
                k % BUNDLE_VARIANTS as usize,
            ));
        }
        b.trees.push(TreeInfo {
            species: sp.name.clone(),
            position: at,
            stems: tree.stems.len(),
            leaves: 0,
            first_triangle: first,
            triangles: b.mesh.triangles.len() - first,
            technique: String::from("texels"),
            screen_fraction: 0.0,
            distance: 0.0,
        });
    }
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(2.0, 3.2, 10.5),
        target: Vec3::new(0.0, 2.9, 0.0),
        up: Vec3::Y,
        fovy_deg: 40.0,
        near: 0.1,
        far: 100.0,
    });
    let polygons = b.finish("pine", camera, daylight(s), Vec3::new(0.62, 0.75, 0.9));
    Ok(TexelScene {
        polygons,
        grids,
        boxes,
        needles,
    })
}

/// `needle-bundle`: one texel box, 0.8 m long, 1 m above the ground, seen up close.
pub fn needle_bundle_scene(s: &Settings) -> Result<TexelScene, Error> {
    let b = Builder::new(s.seed, 5.0);
    let (grids, needles) = bundle_grids(s, Species::preset("small-pine")?.leaf_color);
    let boxes = alloc::vec![twig_box(
        Vec3::new(-0.4, 1.0, 0.0),
        Vec3::new(0.4, 1.0, 0.0),
        0.15,
        0.3,
        0
    )];
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.2, 1.4, 1.6),
        target: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Y,
        fovy_deg: 40.0,
        near: 0.05,
        far: 50.0,
    });
    let polygons = b.finish(
        "needle-bundle",
        camera,
        daylight(s),
        Vec3::new(0.62, 0.75, 0.9),
    );
    Ok(TexelScene {
        polygons,
        grids,
        boxes,
        needles,
    })
}

fn to_u8(c: f32) -> u8 {
    math::floor(c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// Half-width of a leaf outline at `t` (0 stalk, 1 tip) in texture units.
fn leaf_half_width(shape: LeafShape, t: f32) -> f32 {
    match shape {
        LeafShape::Ovate => 0.48 * math::pow(math::sin(PI * t), 0.7) * (1.0 - 0.3 * t),
        LeafShape::Lanceolate => 0.46 * math::pow(math::sin(PI * t), 0.6),
        LeafShape::Deltoid => 0.48 * math::pow(1.0 - t, 0.9) * (t * 6.0).min(1.0),
        LeafShape::Needle => 0.0,
    }
}

/// A leaf texture: the species' colour with noise and a midrib, alpha 255
/// inside the outline of its shape and 0 outside. Needles: seven thin
/// needles fanning out from the base.
pub fn leaf_texture(shape: LeafShape, color: [f32; 3], rng: &mut Pcg32) -> Texture {
    let (w, h) = (32u32, 64u32);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        let t = (j as f32 + 0.5) / h as f32;
        for i in 0..w {
            let s = (i as f32 + 0.5) / w as f32;
            let d = math::abs(s - 0.5);
            let (inside, vein) = if shape == LeafShape::Needle {
                let mut hit = false;
                for k in 0..7 {
                    let a = math::radians(-36.0 + 12.0 * k as f32);
                    // Distance from (s, t) to the ray from (0.5, 0) at angle a from +t.
                    let (dx, dy) = (s - 0.5, t);
                    let along = dx * math::sin(a) + dy * math::cos(a);
                    let across = math::abs(dx * math::cos(a) - dy * math::sin(a));
                    if along > 0.0 && along < 0.95 && across < 0.035 {
                        hit = true;
                    }
                }
                (hit, false)
            } else {
                (t > 0.03 && d < leaf_half_width(shape, t), d < 0.03)
            };
            let g = rng.range(-0.05, 0.05);
            let c = if vein {
                [
                    color[0] * 1.4 + 0.05,
                    color[1] * 1.25 + 0.05,
                    color[2] * 1.3,
                ]
            } else {
                [color[0] + g, color[1] + g, color[2] + g * 0.5]
            };
            texels.push([
                to_u8(c[0]),
                to_u8(c[1]),
                to_u8(c[2]),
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

/// Bark: the species' colour with vertical streaks.
pub fn bark_texture(color: [f32; 3], rng: &mut Pcg32) -> Texture {
    let (w, h) = (32u32, 32u32);
    let streak: Vec<f32> = (0..w).map(|_| rng.range(-0.1, 0.1)).collect();
    let mut texels = Vec::with_capacity((w * h) as usize);
    for _ in 0..h {
        for s in &streak {
            let v = s + rng.range(-0.04, 0.04);
            texels.push([
                to_u8(color[0] + v),
                to_u8(color[1] + v),
                to_u8(color[2] + v),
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

/// Ground: grass with dry patches, value noise per texel.
pub fn ground_texture(rng: &mut Pcg32) -> Texture {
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
        texels.push([to_u8(r + v), to_u8(g + v), to_u8(b + v), 255]);
    }
    Texture {
        width: w,
        height: h,
        texels,
    }
}

fn material(specular: f32, shininess: f32) -> Material {
    Material {
        ambient: Vec4::new(1.0, 1.0, 1.0, 1.0),
        diffuse: Vec4::new(1.0, 1.0, 1.0, 1.0),
        specular: Vec4::new(specular, specular, specular, 1.0),
        emission: Vec4::new(0.0, 0.0, 0.0, 1.0),
        shininess,
    }
}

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

/// A scene under construction: ground, surfaces and textures, then trees.
struct Builder {
    mesh: Mesh,
    surfaces: Vec<Surface>,
    textures: Vec<Texture>,
    trees: Vec<TreeInfo>,
    /// Species already given surfaces: (name, bark surface, leaf surface).
    species_surfaces: Vec<(String, u16, u16)>,
    seed: u64,
}

impl Builder {
    /// Start with a square textured ground of half-side `half` metres (two triangles, IDs 1 and 2).
    fn new(seed: u64, half: f32) -> Builder {
        let mut b = Builder {
            mesh: Mesh::default(),
            surfaces: Vec::new(),
            textures: alloc::vec![ground_texture(&mut Pcg32::new(seed, TEXTURE_STREAM))],
            trees: Vec::new(),
            species_surfaces: Vec::new(),
            seed,
        };
        b.surfaces.push(Surface {
            name: String::from("ground"),
            material: material(0.0, 0.0),
            texture: Some(0),
            alpha_test: false,
        });
        let m = &mut b.mesh;
        let rep = half / 2.0; // the texture repeats every 2 m
        let v0 = m.vertex(Vec3::new(-half, 0.0, half), Vec3::Y, Vec2::new(0.0, 0.0));
        let v1 = m.vertex(Vec3::new(half, 0.0, half), Vec3::Y, Vec2::new(rep, 0.0));
        let v2 = m.vertex(Vec3::new(half, 0.0, -half), Vec3::Y, Vec2::new(rep, rep));
        let v3 = m.vertex(Vec3::new(-half, 0.0, -half), Vec3::Y, Vec2::new(0.0, rep));
        m.triangle(v0, v1, v2, 0);
        m.triangle(v0, v2, v3, 0);
        b
    }

    fn surfaces_for(&mut self, sp: &Species) -> (u16, u16) {
        if let Some((_, b, l)) = self.species_surfaces.iter().find(|(n, _, _)| *n == sp.name) {
            return (*b, *l);
        }
        let k = PRESETS
            .iter()
            .position(|(n, _)| *n == sp.name)
            .unwrap_or(PRESETS.len()) as u64;
        let bark_tex = self.textures.len();
        self.textures.push(bark_texture(
            sp.bark_color,
            &mut Pcg32::new(self.seed, TEXTURE_STREAM + 1 + 2 * k),
        ));
        self.textures.push(leaf_texture(
            sp.leaf_shape,
            sp.leaf_color,
            &mut Pcg32::new(self.seed, TEXTURE_STREAM + 2 + 2 * k),
        ));
        let bark = self.surfaces.len() as u16;
        self.surfaces.push(Surface {
            name: format!("{}-bark", sp.name),
            material: material(0.05, 8.0),
            texture: Some(bark_tex),
            alpha_test: false,
        });
        self.surfaces.push(Surface {
            name: format!("{}-leaf", sp.name),
            material: material(0.15, 24.0),
            texture: Some(bark_tex + 1),
            alpha_test: true,
        });
        self.species_surfaces
            .push((sp.name.clone(), bark, bark + 1));
        (bark, bark + 1)
    }

    /// Grow tree number `index` of `species` at `at` and append its triangles.
    fn plant(
        &mut self,
        species: &str,
        index: u64,
        at: Vec3,
        settings: &Settings,
    ) -> Result<(), Error> {
        let sp = Species::preset(species)?;
        let (bark, leaf) = self.surfaces_for(&sp);
        let mut rng = Pcg32::new(self.seed, TREE_STREAM + index);
        let yaw = rng.range(0.0, 2.0 * PI);
        let tree = weber_penn::grow(&sp, settings.detail, &mut rng, at, yaw)?;
        let first = self.mesh.triangles.len();
        weber_penn::mesh_tree(&tree, &settings.detail, &mut self.mesh, bark, leaf);
        let stats = tree.stats();
        self.trees.push(TreeInfo {
            species: sp.name.clone(),
            position: at,
            stems: tree.stems.len(),
            leaves: stats.leaves,
            first_triangle: first,
            triangles: self.mesh.triangles.len() - first,
            technique: String::from("polygons"),
            screen_fraction: 0.0,
            distance: 0.0,
        });
        Ok(())
    }

    fn finish(self, name: &str, camera: Camera, light: Light, sky: Vec3) -> Scene {
        Scene {
            name: name.to_string(),
            mesh: self.mesh,
            surfaces: self.surfaces,
            textures: self.textures,
            camera,
            light,
            sky,
            trees: self.trees,
        }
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
pub fn poplars_sunset(s: &Settings) -> Result<Scene, Error> {
    let mut b = Builder::new(s.seed, 70.0);
    let n = s.trees;
    let mut place = Pcg32::new(s.seed, 3);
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
pub fn broadleaf_1m(s: &Settings) -> Result<Scene, Error> {
    let mut b = Builder::new(s.seed, 80.0);
    let mut place = Pcg32::new(s.seed, 3);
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

/// A14: the volumetric texture of one tree of `species`, grown from its own
/// stream `srandom(seed, VOLUME_STREAM + k)` (k its place in the preset list)
/// at the origin and filtered into `n³` voxels over its bounds (square in x, z;
/// from the ground to its top).
pub fn species_volume(species: &str, s: &Settings, n: u32) -> Result<VolumeTexture, Error> {
    let sp = Species::preset(species)?;
    let mut b = Builder::new(s.seed, 1.0);
    let (bark, leaf) = b.surfaces_for(&sp);
    let k = PRESETS.iter().position(|(p, _)| *p == species).unwrap_or(0) as u64;
    let mut rng = Pcg32::new(s.seed, VOLUME_STREAM + k);
    let tree = weber_penn::grow(&sp, s.detail, &mut rng, Vec3::ZERO, 0.0)?;
    weber_penn::mesh_tree(&tree, &s.detail, &mut b.mesh, bark, leaf);
    let (lo, hi) = tree.stats().bounds;
    let half = lo.x.abs().max(hi.x.abs()).max(lo.z.abs()).max(hi.z.abs());
    let scene = b.finish(
        species,
        Camera {
            eye: Vec3::Z,
            target: Vec3::ZERO,
            up: Vec3::Y,
            fovy_deg: 45.0,
            near: 0.1,
            far: 10.0,
        },
        daylight(s),
        Vec3::ZERO,
    );
    let mut v = filter_volume(
        &scene,
        0,
        Vec3::new(-half, 0.0, -half),
        Vec3::new(half, hi.y, half),
        n,
    )?;
    v.species = species.to_string();
    Ok(v)
}

/// First PCG32 stream of the trees a volume is made from.
pub const VOLUME_STREAM: u64 = 3 << 32;

/// The hills of `forest`: a sum of sines, metres.
pub fn forest_height(x: f32, z: f32) -> f32 {
    12.0 * math::sin(x / 37.0) * math::cos(z / 29.0)
        + 6.0 * math::sin((x + z) / 17.0)
        + 3.0 * math::cos((x - 2.0 * z) / 11.0)
}

/// `forest` (Fig. 12): far trees of three species (quaking aspen, Lombardy
/// poplar, small pine) as volumetric textures in texcells on hills: a
/// jittered grid, 13 m apart, in front of the camera; each box scaled
/// 0.8–1.2, turned, and sheared to the slope under it.
pub fn forest(s: &Settings) -> Result<VolumeScene, Error> {
    let n = s.volume_resolution;
    let species = ["quaking-aspen", "lombardy-poplar", "small-pine"];
    let volumes = species
        .iter()
        .map(|sp| species_volume(sp, s, n))
        .collect::<Result<Vec<_>, _>>()?;
    let mut b = Builder::new(s.seed, 1.0);
    b.mesh = Mesh::default();
    terrain_mesh(&mut b.mesh, 260.0, 64, &forest_height, 0);
    let mut cells = Vec::new();
    let cols = 25u32;
    for i in 0..s.trees {
        // Tree i's spot and look come from its own stream.
        let mut rng = Pcg32::new(s.seed, TREE_STREAM + i as u64);
        let (row, col) = ((i / cols) as f32, (i % cols) as f32);
        let x = (col - (cols - 1) as f32 * 0.5) * 13.0 + rng.range(-4.0, 4.0);
        let z = -40.0 - row * 13.0 + rng.range(-4.0, 4.0);
        let pick = rng.next_f32();
        let v = if pick < 0.45 {
            0
        } else if pick < 0.7 {
            1
        } else {
            2
        };
        let scale = rng.range(0.8, 1.2);
        let yaw = rng.range(0.0, 2.0 * PI);
        let e = 0.5;
        let slope = Vec2::new(
            (forest_height(x + e, z) - forest_height(x - e, z)) / (2.0 * e),
            (forest_height(x, z + e) - forest_height(x, z - e)) / (2.0 * e),
        );
        let base = Vec3::new(x, forest_height(x, z), z);
        cells.push(Texcell::new(v, base, volumes[v].size * scale, yaw, slope));
    }
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.0, 45.0, 60.0),
        target: Vec3::new(0.0, 0.0, -130.0),
        up: Vec3::Y,
        fovy_deg: 45.0,
        near: 0.5,
        far: 1000.0,
    });
    let polygons = b.finish("forest", camera, daylight(s), Vec3::new(0.62, 0.75, 0.9));
    Ok(VolumeScene {
        polygons,
        volumes,
        cells,
    })
}

/// A uniform test volume: density `d` everywhere, normal spread 1, `albedo`.
pub fn uniform_volume(n: u32, d: f32, albedo: Vec3, size: Vec3) -> VolumeTexture {
    let mut levels = Vec::new();
    let mut m = n;
    loop {
        levels.push(VolumeLevel { n: m, voxels: alloc::vec![VolumeVoxel { density: d, normal: Vec3::ZERO, albedo }; (m * m * m) as usize] });
        if m == 1 {
            break;
        }
        m /= 2;
    }
    VolumeTexture {
        levels,
        size,
        species: String::from("uniform"),
    }
}

/// `overlap`: two interpenetrating boxes (a red and a blue uniform volume,
/// 4 m cubes overlapping by 2 m along x) on flat ground, for the V1 tests.
pub fn overlap(s: &Settings) -> Result<VolumeScene, Error> {
    let size = Vec3::splat(4.0);
    let volumes = alloc::vec![
        uniform_volume(16, 1.0, Vec3::new(0.9, 0.2, 0.2), size),
        uniform_volume(16, 1.0, Vec3::new(0.2, 0.3, 0.9), size),
    ];
    let mut b = Builder::new(s.seed, 1.0);
    b.mesh = Mesh::default();
    terrain_mesh(&mut b.mesh, 20.0, 4, &|_, _| 0.0, 0);
    let cells = alloc::vec![
        Texcell::new(0, Vec3::new(-1.0, 0.0, 0.0), size, 0.0, Vec2::ZERO),
        Texcell::new(1, Vec3::new(1.0, 0.0, 0.0), size, 0.0, Vec2::ZERO),
    ];
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.0, 2.0, 14.0),
        target: Vec3::new(0.0, 2.0, 0.0),
        up: Vec3::Y,
        fovy_deg: 35.0,
        near: 0.1,
        far: 100.0,
    });
    let polygons = b.finish("overlap", camera, daylight(s), Vec3::new(0.62, 0.75, 0.9));
    Ok(VolumeScene {
        polygons,
        volumes,
        cells,
    })
}

/// The terrain of `volume-check`: a plane, `∂h/∂x`, `∂h/∂z` (rising to +x and
/// away from the eye, toward −z).
pub const VOLUME_CHECK_SLOPE: Vec2 = Vec2::new(0.12, -0.06);

/// The height of `volume-check`'s terrain plane, metres.
pub fn volume_check_height(x: f32, z: f32) -> f32 {
    VOLUME_CHECK_SLOPE.x * x + VOLUME_CHECK_SLOPE.y * z
}

/// Voxels per edge of `volume-check`'s volumes (five levels: 16³ … 1).
pub const VOLUME_CHECK_RESOLUTION: u32 = 16;

/// The procedural voxel of `volume-check` at reference point `q` (a voxel's
/// centre), with `p = 2q − 1` and `r² = p.x² + p.y² + wz·p.z²` (`wz` = 1: a
/// round crown; 0: a hedge, the same cross-section all along w): empty where
/// `r² ≥ 1`; elsewhere density `peak × (1 − r²)`, normal
/// `(p.x, |p.y|, wz·p.z)` (pointing out of the crown, turned to the upper
/// hemisphere, its length `r`: spread 1 in the middle, aligned at the rim),
/// albedo `tint × (½ + ½ q.y)` (brighter toward the top).
pub fn volume_check_voxel(q: Vec3, peak: f32, tint: Vec3, wz: f32) -> VolumeVoxel {
    let p = q * 2.0 - Vec3::ONE;
    let r2 = p.x * p.x + p.y * p.y + wz * p.z * p.z;
    if r2 >= 1.0 {
        return VolumeVoxel::default();
    }
    VolumeVoxel {
        density: peak * (1.0 - r2),
        normal: Vec3::new(p.x, math::abs(p.y), wz * p.z),
        albedo: tint * (0.5 + 0.5 * q.y),
    }
}

/// A14's multiscale rule applied to a finest level made by hand: level k+1
/// from level k by 2×2×2 children, areas (density × voxel volume, the voxel
/// being `size / n`) adding up, normals and albedo merging area-weighted;
/// down to one voxel. The same sums, in the same order, as
/// `section3::filter_volume` makes from its filtered areas.
pub fn volume_levels(level0: VolumeLevel, size: Vec3) -> Vec<VolumeLevel> {
    let n = level0.n;
    let cell_volume = (size.x / n as f32) * (size.y / n as f32) * (size.z / n as f32);
    // (area, area × normal, area × albedo) per voxel.
    let mut cur: Vec<(f32, Vec3, Vec3)> = level0
        .voxels
        .iter()
        .map(|v| {
            let area = v.density * cell_volume;
            (area, v.normal * area, v.albedo * area)
        })
        .collect();
    let mut levels = alloc::vec![level0];
    let mut cn = n;
    let mut vol = cell_volume;
    while cn > 1 {
        let nn = cn / 2;
        let mut next = alloc::vec![(0.0f32, Vec3::ZERO, Vec3::ZERO); (nn * nn * nn) as usize];
        for z in 0..cn {
            for y in 0..cn {
                for x in 0..cn {
                    let a = cur[((z * cn + y) * cn + x) as usize];
                    let b = &mut next[(((z / 2) * nn + y / 2) * nn + x / 2) as usize];
                    b.0 += a.0;
                    b.1 += a.1;
                    b.2 += a.2;
                }
            }
        }
        vol *= 8.0;
        levels.push(VolumeLevel {
            n: nn,
            voxels: next
                .iter()
                .map(|&(area, normal, albedo)| {
                    if area > 0.0 {
                        VolumeVoxel {
                            density: area / vol,
                            normal: normal / area,
                            albedo: albedo / area,
                        }
                    } else {
                        VolumeVoxel::default()
                    }
                })
                .collect(),
        });
        cur = next;
        cn = nn;
    }
    levels
}

/// `volume-check`'s volume: [`volume_check_voxel`] at every voxel centre
/// `(i + ½)/n` of an `n³` level 0, coarser levels by [`volume_levels`].
pub fn volume_check_volume(n: u32, peak: f32, tint: Vec3, wz: f32, size: Vec3) -> VolumeTexture {
    let mut voxels = Vec::with_capacity((n * n * n) as usize);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let q = (Vec3::new(x as f32, y as f32, z as f32) + Vec3::splat(0.5)) / n as f32;
                voxels.push(volume_check_voxel(q, peak, tint, wz));
            }
        }
    }
    VolumeTexture {
        levels: volume_levels(VolumeLevel { n, voxels }, size),
        size,
        species: String::from("volume-check"),
    }
}

/// Peak density of `volume-check`'s two coincident crowns (m²/m³): dense
/// enough that a ray through their middle ends by `TERMINATION`.
pub const VOLUME_CHECK_DENSE: f32 = 12.0;
/// Peak density of `volume-check`'s hedge (m²/m³).
pub const VOLUME_CHECK_HEDGE: f32 = 5.0;
/// Tints of `volume-check`'s volumes: the red crown, the green crown, the hedge.
pub const VOLUME_CHECK_TINTS: [Vec3; 3] = [
    Vec3::new(0.85, 0.15, 0.1),
    Vec3::new(0.15, 0.8, 0.1),
    Vec3::new(0.45, 0.35, 0.7),
];

/// `volume-check`: what `overlap` leaves out, on a sloped plane (every box
/// sheared to it, [`VOLUME_CHECK_SLOPE`]). Cells 0 and 1 have the very same
/// box (4 m, turned 0.3 rad) holding a red and a green dense crown
/// ([`volume_check_volume`]): their samples tie in `t` and A15's tie rule
/// (lower box index first) decides the colour; the middle of the pair ends
/// by termination. Cell 2 is a hedge (`wz` = 0) 0.8 m wide, 4 m tall and 56 m deep
/// (its finest voxel 5 cm, the narrow side over 16) seen along its length,
/// from 14 m to 70 m away, so the level chosen from the footprint goes from
/// 0 near the eye to 3 at its far end. The volumes are 16³ whatever
/// `volume-resolution` says.
pub fn volume_check(s: &Settings) -> Result<VolumeScene, Error> {
    let n = VOLUME_CHECK_RESOLUTION;
    let crown = Vec3::splat(4.0);
    let hedge = Vec3::new(0.8, 4.0, 56.0);
    let [red, green, purple] = VOLUME_CHECK_TINTS;
    let volumes = alloc::vec![
        volume_check_volume(n, VOLUME_CHECK_DENSE, red, 1.0, crown),
        volume_check_volume(n, VOLUME_CHECK_DENSE, green, 1.0, crown),
        volume_check_volume(n, VOLUME_CHECK_HEDGE, purple, 0.0, hedge),
    ];
    let mut b = Builder::new(s.seed, 1.0);
    b.mesh = Mesh::default();
    terrain_mesh(&mut b.mesh, 100.0, 8, &volume_check_height, 0);
    let on_ground = |x: f32, z: f32| Vec3::new(x, volume_check_height(x, z), z);
    let cells = alloc::vec![
        Texcell::new(0, on_ground(-2.5, 2.0), crown, 0.3, VOLUME_CHECK_SLOPE),
        Texcell::new(1, on_ground(-2.5, 2.0), crown, 0.3, VOLUME_CHECK_SLOPE),
        Texcell::new(2, on_ground(3.0, -28.0), hedge, 0.0, VOLUME_CHECK_SLOPE),
    ];
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.0, 4.0, 14.0),
        target: Vec3::new(0.5, 1.5, -20.0),
        up: Vec3::Y,
        fovy_deg: 40.0,
        near: 0.1,
        far: 300.0,
    });
    let polygons = b.finish(
        "volume-check",
        camera,
        daylight(s),
        Vec3::new(0.62, 0.75, 0.9),
    );
    Ok(VolumeScene {
        polygons,
        volumes,
        cells,
    })
}

/// Build a built-in §3 scene by name.
pub fn build_volumes(name: &str, settings: &Settings) -> Result<VolumeScene, Error> {
    match name {
        "forest" => forest(settings),
        "overlap" => overlap(settings),
        "volume-check" => volume_check(settings),
        _ if SCENES.contains(&name) => Err(Error::Degenerate(format!(
            "scene '{name}' is not drawn by §3 volumes"
        ))),
        _ => Err(Error::UnknownScene(name.to_string())),
    }
}

/// Grass as a species of its own: blades are thin cylinders in a texel box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grass {
    /// Blades per box.
    pub blades: u32,
    /// Box height (metres); blades reach 60–95 % of it.
    pub height: f32,
    /// Box side (metres).
    pub side: f32,
    /// Largest tilt of a blade from the vertical, degrees.
    pub tilt_deg: f32,
    /// Blade radius, reference units.
    pub radius: f32,
    /// Blade colour (linear RGB).
    pub color: [f32; 3],
}

/// The meadow grass of `landscape`.
pub const MEADOW: Grass = Grass {
    blades: 90,
    height: 0.5,
    side: 1.0,
    tilt_deg: 25.0,
    radius: 0.02,
    color: [0.36, 0.60, 0.20],
};

/// A grass texel: blades from the box floor (w = 0, the box's up axis) at
/// random (u, v), tilted up to `tilt_deg` toward a random azimuth.
pub fn grass_texel(n: u32, g: &Grass, rng: &mut Pcg32) -> TexelGrid {
    use crate::section2::{rasterize_needles, Needle};
    let blades: Vec<Needle> = (0..g.blades)
        .map(|_| {
            let a = Vec3::new(rng.range(0.05, 0.95), rng.range(0.05, 0.95), 0.0);
            let tilt = math::radians(rng.range(0.0, g.tilt_deg));
            let phi = rng.range(0.0, 2.0 * PI);
            let len = rng.range(0.6, 0.95);
            let dir = Vec3::new(
                math::sin(tilt) * math::cos(phi),
                math::sin(tilt) * math::sin(phi),
                math::cos(tilt),
            );
            Needle {
                a,
                b: (a + dir * len).clamp(Vec3::ZERO, Vec3::ONE),
                radius: g.radius,
                kd: rng.range(0.7, 1.0),
                ks: rng.range(0.05, 0.15),
            }
        })
        .collect();
    rasterize_needles(n, &blades, g.color, 8.0)
}

/// A grass box standing on the ground at `(x0, y, z0)`: u along +z, v along
/// +x, w up (a right-handed reference box).
pub fn grass_box(x0: f32, y: f32, z0: f32, g: &Grass, grid: usize) -> TexelBox {
    let mut corners = [Vec3::ZERO; 8];
    for (i, c) in corners.iter_mut().enumerate() {
        let (u, v, w) = ((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
        *c = Vec3::new(x0 + v * g.side, y + w * g.height, z0 + u * g.side);
    }
    TexelBox { corners, grid }
}

/// The ground of `landscape`: flat near the eye, rising into `forest`'s
/// hills beyond z = −60 (full height from z = −160).
pub fn landscape_height(x: f32, z: f32) -> f32 {
    let t = ((-60.0 - z) / 100.0).clamp(0.0, 1.0);
    let ramp = t * t * (3.0 - 2.0 * t);
    1.6 * ramp * forest_height(x, z)
}

/// Build a built-in landscape scene (`landscape` or `far-tree`) by name.
pub fn build_landscape(
    name: &str,
    settings: &Settings,
) -> Result<crate::landscape::Landscape, Error> {
    match name {
        "landscape" => landscape(settings),
        "far-tree" => far_tree(settings),
        _ if SCENES.contains(&name) => Err(Error::Degenerate(format!(
            "scene '{name}' is not a landscape"
        ))),
        _ => Err(Error::UnknownScene(name.to_string())),
    }
}

/// The tree of `far-tree`, its volume box `(lo, hi)` in world space and the
/// camera: the quaking aspen [`species_volume`] filters (its stream, yaw 0),
/// standing at the origin; the eye `distance` metres away on +z, 1.7 m
/// above the ground, looking at the middle of the tree.
pub fn far_tree_setup(s: &Settings) -> Result<(weber_penn::Tree, Vec3, Vec3, Camera), Error> {
    let species = "quaking-aspen";
    let sp = Species::preset(species)?;
    let k = PRESETS.iter().position(|(p, _)| *p == species).unwrap_or(0) as u64;
    let mut rng = Pcg32::new(s.seed, VOLUME_STREAM + k);
    let tree = weber_penn::grow(&sp, s.detail, &mut rng, Vec3::ZERO, 0.0)?;
    let (lo, hi) = tree.stats().bounds;
    let half = lo.x.abs().max(hi.x.abs()).max(lo.z.abs()).max(hi.z.abs());
    let (lo, hi) = (Vec3::new(-half, 0.0, -half), Vec3::new(half, hi.y, half));
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.0, 1.7, s.distance),
        target: Vec3::new(0.0, 0.5 * hi.y, 0.0),
        up: Vec3::Y,
        fovy_deg: 45.0,
        near: 0.5,
        far: s.distance * 2.0 + 1000.0,
    });
    Ok((tree, lo, hi, camera))
}

/// `far-tree` (the §3 ground truth): one quaking aspen `distance` metres
/// away on flat ground, classified like every landscape tree: far → its
/// volumetric texture (the one [`species_volume`] filters from this very
/// tree), near → its full Weber–Penn polygons. `far-fraction=1` forces the volume,
/// a tiny `far-fraction` the polygons, so the same tree can be drawn both
/// ways at any distance (`spec/tradeoffs.md`).
pub fn far_tree(s: &Settings) -> Result<crate::landscape::Landscape, Error> {
    use crate::landscape::{class, classify, screen_fraction};
    check_tree_budget("quaking-aspen", 1, s)?;
    let (tree, lo, hi, camera) = far_tree_setup(s)?;
    let aspect = s.width as f32 / s.height as f32;
    let sp = Species::preset("quaking-aspen")?;
    let fraction = screen_fraction(lo, hi, &camera, aspect);
    let tech = classify(sp.class, fraction, s.far_fraction);
    let mut b = Builder::new(s.seed, 1.0);
    // The ground is one triangle (no seam for the SZ test to alias on, A2)
    // reaching well past the eye and the tree; its texture repeats every 2 m.
    b.mesh = Mesh::default();
    let reach = 4.0 * (s.distance + 100.0);
    let corners = [
        Vec3::new(-reach, 0.0, reach),
        Vec3::new(reach, 0.0, reach),
        Vec3::new(0.0, 0.0, -reach),
    ];
    let v = corners.map(|c| b.mesh.vertex(c, Vec3::Y, Vec2::new(c.x * 0.5, c.z * 0.5)));
    b.mesh.triangle(v[0], v[1], v[2], 0);
    let (bark, leaf) = b.surfaces_for(&sp);
    let mut volumes = Vec::new();
    let mut cells = Vec::new();
    let mut triangle_classes = Vec::new();
    let first = b.mesh.triangles.len();
    if tech == Technique::Volumes {
        volumes.push(species_volume("quaking-aspen", s, s.volume_resolution)?);
        cells.push(Texcell::new(0, Vec3::ZERO, hi - lo, 0.0, Vec2::ZERO));
    } else {
        weber_penn::mesh_tree(&tree, &s.detail, &mut b.mesh, bark, leaf);
        triangle_classes.push((first, b.mesh.triangles.len() - first, class::BROADLEAF));
    }
    b.trees.push(TreeInfo {
        species: sp.name.clone(),
        position: Vec3::ZERO,
        stems: tree.stems.len(),
        leaves: tree.leaves.len(),
        first_triangle: first,
        triangles: b.mesh.triangles.len() - first,
        technique: String::from(tech.name()),
        screen_fraction: fraction,
        distance: camera.eye.length(),
    });
    let light = daylight(s);
    let sky = Vec3::new(0.62, 0.75, 0.9);
    let polygons = b.finish("far-tree", camera, light, sky);
    // The SZ-buffer covers the tree and its shadow on the ground.
    let reach = Vec3::new(hi.y, 0.0, hi.y);
    Ok(crate::landscape::Landscape {
        texels: media_scene(&polygons, "far-tree-texels", |p| TexelScene {
            polygons: p,
            grids: Vec::new(),
            boxes: Vec::new(),
            needles: Vec::new(),
        }),
        grass_first_box: 0,
        volumes: media_scene(&polygons, "far-tree-volumes", |p| VolumeScene {
            polygons: p,
            volumes,
            cells,
        }),
        polygons,
        sz_bounds: (lo - reach - Vec3::Y, hi + reach),
        triangle_classes,
    })
}

/// A landscape's §2 or §3 part: `make` given a scene named `name` with the
/// polygons' camera, light and sky and no polygons of its own (the §1 layer
/// draws them all).
fn media_scene<T>(polygons: &Scene, name: &str, make: impl FnOnce(Scene) -> T) -> T {
    make(Scene {
        name: name.to_string(),
        mesh: Mesh::default(),
        surfaces: Vec::new(),
        textures: Vec::new(),
        camera: polygons.camera,
        light: polygons.light,
        sky: polygons.sky,
        trees: Vec::new(),
    })
}

/// `landscape` (§4): near broadleaf trees, near conifers, a far forest on
/// hills, grass near the eye, sky. Every tree is classified by its box's
/// screen height (`far-fraction`); the box is its species' volume box,
/// scaled, at its place.
pub fn landscape(s: &Settings) -> Result<crate::landscape::Landscape, Error> {
    landscape_subset(s, None, true)
}

/// `landscape` with only the trees whose indices are in `keep` (all when
/// `None`) and with or without its grass: for the tests that render a tree
/// alone. Every tree keeps its own stream and place.
pub fn landscape_subset(
    s: &Settings,
    keep: Option<&[usize]>,
    with_grass: bool,
) -> Result<crate::landscape::Landscape, Error> {
    use crate::landscape::{class, classify, screen_fraction, Landscape};
    let camera = s.camera.unwrap_or(Camera {
        eye: Vec3::new(0.0, 5.0, 42.0),
        target: Vec3::new(0.0, 4.0, 0.0),
        up: Vec3::Y,
        fovy_deg: 45.0,
        near: 0.2,
        far: 1000.0,
    });
    let aspect = s.width as f32 / s.height as f32;
    let mut b = Builder::new(s.seed, 1.0);
    b.mesh = Mesh::default();
    terrain_mesh(&mut b.mesh, 320.0, 80, &landscape_height, 0);
    let species = ["quaking-aspen", "lombardy-poplar", "small-pine"];
    let volumes = species
        .iter()
        .map(|sp| species_volume(sp, s, s.volume_resolution))
        .collect::<Result<Vec<_>, _>>()?;
    // Candidates: five near trees, then the far forest's rows.
    let mut spots: Vec<(usize, f32, f32)> = alloc::vec![
        (0, -10.0, -4.0),
        (0, 12.0, -12.0),
        (2, 4.0, 12.0),
        (2, -6.0, 18.0),
        (1, -24.0, -26.0)
    ];
    let mut place = Pcg32::new(s.seed, 3);
    for r in 0..7 {
        for c in 0..26 {
            let x = -150.0 + c as f32 * 12.0 + place.range(-4.0, 4.0);
            let z = -150.0 - r as f32 * 12.0 + place.range(-4.0, 4.0);
            let pick = place.next_f32();
            spots.push((
                if pick < 0.45 {
                    0
                } else if pick < 0.7 {
                    1
                } else {
                    2
                },
                x,
                z,
            ));
        }
    }
    let mut cells = Vec::new();
    let mut boxes = Vec::new();
    let (mut texel_grids, needles) = bundle_grids(s, Species::preset("small-pine")?.leaf_color);
    let mut triangle_classes = Vec::new();
    for (i, &(v, x, z)) in spots.iter().enumerate() {
        if keep.is_some_and(|k| !k.contains(&i)) {
            continue;
        }
        let sp = Species::preset(species[v])?;
        let mut rng = Pcg32::new(s.seed, TREE_STREAM + i as u64);
        let yaw = rng.range(0.0, 2.0 * PI);
        let scale = rng.range(0.8, 1.2);
        let base = Vec3::new(x, landscape_height(x, z), z);
        let size = volumes[v].size * scale;
        let (lo, hi) = (
            base - Vec3::new(size.x * 0.5, 0.0, size.z * 0.5),
            base + Vec3::new(size.x * 0.5, size.y, size.z * 0.5),
        );
        let fraction = screen_fraction(lo, hi, &camera, aspect);
        let tech = classify(sp.class, fraction, s.far_fraction);
        let first = b.mesh.triangles.len();
        let mut stems = 0;
        let mut leaves = 0;
        match tech {
            Technique::Polygons | Technique::Texels => {
                let (bark, leaf) = b.surfaces_for(&sp);
                let detail = if tech == Technique::Texels {
                    weber_penn::Detail {
                        leaf_density: 0.0,
                        ..s.detail
                    }
                } else {
                    s.detail
                };
                let tree = weber_penn::grow(&sp, detail, &mut rng, base, yaw)?;
                stems = tree.stems.len();
                leaves = tree.leaves.len();
                if tech == Technique::Polygons {
                    weber_penn::mesh_tree(&tree, &detail, &mut b.mesh, bark, leaf);
                    triangle_classes.push((
                        first,
                        b.mesh.triangles.len() - first,
                        class::BROADLEAF,
                    ));
                } else {
                    weber_penn::mesh_stems(&tree, &detail, &mut b.mesh, bark, 2);
                    triangle_classes.push((first, b.mesh.triangles.len() - first, class::CONIFER));
                    for (k, st) in tree.stems.iter().filter(|st| st.level == 2).enumerate() {
                        let (a, e) = (st.points[0], st.points[st.points.len() - 1]);
                        boxes.push(twig_box(
                            a,
                            e,
                            0.15,
                            k as f32 * 2.399_963,
                            k % BUNDLE_VARIANTS as usize,
                        ));
                    }
                }
            }
            _ => {
                let e = 0.5;
                let slope = Vec2::new(
                    (landscape_height(x + e, z) - landscape_height(x - e, z)) / (2.0 * e),
                    (landscape_height(x, z + e) - landscape_height(x, z - e)) / (2.0 * e),
                );
                cells.push(Texcell::new(v, base, size, yaw, slope));
            }
        }
        b.trees.push(TreeInfo {
            species: sp.name.clone(),
            position: base,
            stems,
            leaves,
            first_triangle: first,
            triangles: b.mesh.triangles.len() - first,
            technique: String::from(tech.name()),
            screen_fraction: fraction,
            distance: (base - camera.eye).length(),
        });
    }
    // Grass: 1 m texel boxes over the ground in front of the eye.
    let grass_first_box = boxes.len();
    let g0 = texel_grids.len();
    for k in 0..BUNDLE_VARIANTS {
        texel_grids.push(grass_texel(
            s.texel_resolution,
            &MEADOW,
            &mut Pcg32::new(s.seed, TEXTURE_STREAM + 200 + k),
        ));
    }
    let mut gi = 0;
    for zi in 0..if with_grass { 8 } else { 0 } {
        for xi in 0..16 {
            let (x0, z0) = (-8.0 + xi as f32, 26.0 + zi as f32);
            boxes.push(grass_box(
                x0,
                landscape_height(x0, z0),
                z0,
                &MEADOW,
                g0 + gi % BUNDLE_VARIANTS as usize,
            ));
            gi += 1;
        }
    }
    let light = daylight(s);
    let sky = Vec3::new(0.62, 0.75, 0.9);
    let polygons = b.finish("landscape", camera, light, sky);
    Ok(Landscape {
        texels: media_scene(&polygons, "landscape-texels", |p| TexelScene {
            polygons: p,
            grids: texel_grids,
            boxes,
            needles,
        }),
        grass_first_box,
        volumes: media_scene(&polygons, "landscape-volumes", |p| VolumeScene {
            polygons: p,
            volumes,
            cells,
        }),
        polygons,
        sz_bounds: (Vec3::new(-45.0, -1.0, -60.0), Vec3::new(45.0, 30.0, 45.0)),
        triangle_classes,
    })
}
