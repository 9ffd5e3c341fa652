//! §3 renderer-level closed forms: what `section3::render` makes of uniform
//! texcells under an overhead sun, computed in f64 from the rules of
//! `spec/decisions.md` A14–A15 (and `spec/section3.md`), not by calling the
//! renderer's helpers.
//!
//! The scenes are chosen so that every sample of a ray sees the same light
//! cache value exactly: the sun is overhead (`to_light = +y`), the eye ray is
//! horizontal (the centre pixel of an odd-sized image looks along the
//! camera's axis) at the height of a row of light-cache points, and the
//! volumes are uniform, so the cache is the same along x and z.
//!
//! Tolerance: 2e-6 absolute. The renderer works in f32 (each `exp`, product
//! and sum rounds to within 6e-8 relative of its value); a pixel is a sum of
//! at most 16 such terms of values below 1.

use glam::{Vec2, Vec3, Vec4};
use sylva::lighting::{Light, Material};
use sylva::scene::{Camera, Mesh, Scene, Surface};
use sylva::section3::*;

const TOL: f64 = 2e-6;
const G: f64 = 0.5; // Ross's G for randomly oriented leaves (A14)

/// Sun overhead; the sun's diffuse colour and the ambient sum are chosen so
/// the unshadowed terrain lighting exceeds 1 in red and green (GL clamps it).
fn light() -> Light {
    Light {
        scene_ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
        ambient: Vec4::new(0.1, 0.1, 0.1, 1.0),
        diffuse: Vec4::new(0.8, 0.75, 0.5, 1.0),
        specular: Vec4::ZERO,
        to_light: Vec3::Y,
    }
}
const SUN: [f64; 3] = [0.8, 0.75, 0.5];
const AMB: [f64; 3] = [0.3, 0.3, 0.3];
const SKY: [f64; 3] = [0.25, 0.5, 0.75];

/// A uniform volume of `n³` voxels at every level, with a given normal
/// (length `1 − spread`) and albedo.
fn uniform(n: u32, density: f32, normal: Vec3, albedo: Vec3, size: Vec3) -> VolumeTexture {
    let mut levels = Vec::new();
    let mut m = n;
    loop {
        levels.push(VolumeLevel {
            n: m,
            voxels: vec![
                VolumeVoxel {
                    density,
                    normal,
                    albedo
                };
                (m * m * m) as usize
            ],
        });
        if m == 1 {
            break;
        }
        m /= 2;
    }
    VolumeTexture {
        levels,
        size,
        species: "uniform".into(),
    }
}

/// Flat untextured ground (albedo 1) over `[-20, 20]²`, an odd-sized image's
/// camera at `eye` looking at `target`.
fn scene(eye: Vec3, target: Vec3, volumes: Vec<VolumeTexture>, cells: Vec<Texcell>) -> VolumeScene {
    let mut mesh = Mesh::default();
    terrain_mesh(&mut mesh, 20.0, 4, &|_, _| 0.0, 0);
    let mat = Material {
        ambient: Vec4::ONE,
        diffuse: Vec4::ONE,
        specular: Vec4::ZERO,
        emission: Vec4::ZERO,
        shininess: 0.0,
    };
    VolumeScene {
        polygons: Scene {
            name: "closed-form".into(),
            mesh,
            surfaces: vec![Surface {
                name: "ground".into(),
                material: mat,
                texture: None,
                alpha_test: false,
            }],
            textures: vec![],
            camera: Camera {
                eye,
                target,
                up: Vec3::Y,
                fovy_deg: 30.0,
                near: 0.1,
                far: 100.0,
            },
            light: light(),
            sky: Vec3::new(SKY[0] as f32, SKY[1] as f32, SKY[2] as f32),
            trees: vec![],
        },
        volumes,
        cells,
    }
}

fn settings() -> VolumeSettings {
    VolumeSettings {
        step: 0.5,
        level_bias: 0.0,
        light_grid: 4,
    }
}

const W: u32 = 9;
const H: u32 = 9;
const CENTRE: usize = (4 * W + 4) as usize;

fn close(got: Vec3, want: [f64; 3], what: &str) {
    for c in 0..3 {
        let d = (got[c] as f64 - want[c]).abs();
        assert!(
            d <= TOL,
            "{what}: channel {c} is {} not {} (off {d:e})",
            got[c],
            want[c]
        );
    }
}

/// Density and albedo of [`uniform_row`]'s texcell.
const RHO: f64 = 0.6;
const ALBEDO: [f64; 3] = [0.5, 0.4, 0.3];

/// The uniform 2 m texcell of the first closed forms (x, z ∈ [−1, 1],
/// y ∈ [1, 3], ρ = 0.6, normal `(0, 0.6, 0)`, albedo (0.5, 0.4, 0.3)) seen
/// by the centre pixel along −z at height `eye_y`.
fn uniform_row(eye_y: f32) -> VolumePixel {
    let size = Vec3::splat(2.0);
    let vol = uniform(
        16,
        RHO as f32,
        Vec3::new(0.0, 0.6, 0.0),
        Vec3::new(0.5, 0.4, 0.3),
        size,
    );
    let cell = Texcell::new(0, Vec3::new(0.0, 1.0, 0.0), size, 0.0, Vec2::ZERO);
    let s = scene(
        Vec3::new(0.0, eye_y, 10.0),
        Vec3::new(0.0, eye_y, 0.0),
        vec![vol],
        vec![cell],
    );
    render(&s, W, H, settings()).unwrap()[CENTRE]
}

/// The final colour of [`uniform_row`] when every sample's cached
/// transmittance is `t_sun` and its reflectance `r`: each sample's colour
/// `c = albedo·(sun·r·t_sun + ambient)`, the ray crosses 2 m:
/// `c (1 − e^{−2Gρ}) + sky e^{−2Gρ}`.
fn uniform_row_final(t_sun: f64, r: f64) -> [f64; 3] {
    let t_view = (-G * RHO * 2.0).exp();
    core::array::from_fn(|c| {
        let col = ALBEDO[c] * (SUN[c] * r * t_sun + AMB[c]);
        col * (1.0 - t_view) + SKY[c] * t_view
    })
}

/// A14 + A15: a uniform 2 m texcell (x, z ∈ [−1, 1], y ∈ [1, 3]) seen
/// horizontally at y = 2.25 under an overhead sun. The light cache point
/// row at q_y = (2 + ½)/4 = 0.625 is exactly at the ray's height; its value
/// is the exact-cut transmittance from there to the top, `e^{−G ρ 0.75}`.
/// Reflectance `(1 − s)|n̂·l| + s/2` with `|normal| = 0.6`: 0.8. Every
/// sample has the colour `c = albedo·(sun·0.8·T + ambient)`, the ray
/// crosses 2 m, so `final = c (1 − e^{−2Gρ}) + sky e^{−2Gρ}`; 8 samples
/// (Δs = ½ × the level-2 voxel of 0.5 m); the level chosen at every sample
/// is 2 (footprints 0.54–0.65 m against a finest voxel of 0.125 m).
#[test]
fn uniform_texcell_under_an_overhead_sun_in_closed_form() {
    let px = uniform_row(2.25);
    let t_sun = (-G * RHO * 0.75).exp();
    let (spread, nl) = (0.4, 1.0);
    let r = (1.0 - spread) * nl + spread * 0.5;
    assert!((r - 0.8f64).abs() < 1e-12);
    let t_view = (-G * RHO * 2.0).exp();
    let want = uniform_row_final(t_sun, r);
    close(px.color, want, "final");
    assert!((px.opacity as f64 - (1.0 - t_view)).abs() <= TOL);
    assert_eq!(px.samples, 8);
    assert_eq!(px.boxes, 1);
    assert!((px.level - 2.0).abs() < 1e-5, "level {}", px.level);
    // The horizontal ray never meets the ground: the sky is behind.
    close(px.terrain, SKY, "terrain (sky)");
}

/// A14: a 2.2 m tall uniform box floating 1 m above the ground casts the
/// closed-form shadow `e^{−G ρ 2.2}` on the ground under it (exact cut at
/// the box's top: 4.4 level-2 voxels of 0.5 m; full-length samples would
/// count 2.0 m), and the terrain's lighting is clamped as GL's:
/// `1 × clamp(ambient + sun·(n·l)·T, 0, 1)`, so the unshadowed ground is
/// (1, 1, 0.8), not (1.1, 1.05, 0.8).
#[test]
fn a_box_above_the_terrain_casts_the_closed_form_shadow() {
    let rho = 0.6f32;
    let size = Vec3::new(2.0, 2.2, 2.0);
    let vol = uniform(16, rho, Vec3::ZERO, Vec3::splat(0.5), size);
    let cell = Texcell::new(0, Vec3::new(0.0, 1.0, 0.0), size, 0.0, Vec2::ZERO);
    let eye = Vec3::new(0.0, 0.5, 8.0);
    let s = scene(eye, Vec3::ZERO, vec![vol], vec![cell]);
    let px = render(&s, W, H, settings()).unwrap();
    let t_sun = (-G * rho as f64 * 2.2).exp();
    let shadowed: [f64; 3] = core::array::from_fn(|c| (AMB[c] + SUN[c] * t_sun).min(1.0));
    // The eye ray stays below y = 0.5: no box on it, the pixel is the terrain.
    assert_eq!(px[CENTRE].boxes, 0);
    close(px[CENTRE].terrain, shadowed, "shadowed terrain");
    close(px[CENTRE].color, shadowed, "shadowed final");
    // The leftmost and rightmost pixels of the centre row see the ground at
    // |x| ≈ 2.1 m (outside the box's footprint |x| ≤ 1): lit, clamped.
    let lit = [1.0, 1.0, 0.8];
    for col in [0, W - 1] {
        let p = &px[(4 * W + col) as usize];
        close(p.terrain, lit, "lit terrain");
    }
}

/// V1 with the sun on (A15): two texcells with identical geometry and
/// different uniform volumes, seen horizontally at a light-cache row. Both
/// caches hold `T = e^{−G (ρA + ρB) 0.75}`; the samples coincide in pairs
/// (same Δs from the same entry) and the tie rule puts box 0 first, so with
/// `αX = 1 − e^{−G ρX ℓ}`, `ℓ = 0.25`, a pair adds
/// `P = αA cA + (1 − αA) αB cB` and passes `q = (1 − αA)(1 − αB)`, and the
/// 8 pairs sum to `P (1 − q⁸)/(1 − q)`. With the order reversed the colour
/// would be `αB cB + (1 − αB) αA cA` per pair: the test tells them apart.
#[test]
fn v1_with_the_sun_on_composites_coincident_samples_in_the_tie_order() {
    let (ra, rb) = (0.3f32, 0.5f32);
    let (aa, ab) = ([0.9, 0.2, 0.2], [0.2, 0.3, 0.9]);
    let size = Vec3::splat(2.0);
    let n = Vec3::new(0.0, 0.6, 0.0); // reflectance 0.8 under the overhead sun
    let vols = vec![
        uniform(16, ra, n, Vec3::new(0.9, 0.2, 0.2), size),
        uniform(16, rb, n, Vec3::new(0.2, 0.3, 0.9), size),
    ];
    let base = Vec3::new(0.0, 1.0, 0.0);
    let cells = vec![
        Texcell::new(0, base, size, 0.0, Vec2::ZERO),
        Texcell::new(1, base, size, 0.0, Vec2::ZERO),
    ];
    let s = scene(
        Vec3::new(0.0, 2.25, 10.0),
        Vec3::new(0.0, 2.25, 0.0),
        vols,
        cells,
    );
    let px = render(&s, W, H, settings()).unwrap()[CENTRE];
    let (ra, rb) = (ra as f64, rb as f64);
    let t_sun = (-G * (ra + rb) * 0.75).exp();
    let ell = 0.25;
    let (al_a, al_b) = (1.0 - (-G * ra * ell).exp(), 1.0 - (-G * rb * ell).exp());
    let q = (1.0 - al_a) * (1.0 - al_b);
    let pairs = 8;
    let t_view = q.powi(pairs);
    let colour = |alb: [f64; 3], c: usize| alb[c] * (SUN[c] * 0.8 * t_sun + AMB[c]);
    let want: [f64; 3] = core::array::from_fn(|c| {
        let p = al_a * colour(aa, c) + (1.0 - al_a) * al_b * colour(ab, c);
        p * (1.0 - t_view) / (1.0 - q) + SKY[c] * t_view
    });
    let reversed: [f64; 3] = core::array::from_fn(|c| {
        let p = al_b * colour(ab, c) + (1.0 - al_b) * al_a * colour(aa, c);
        p * (1.0 - t_view) / (1.0 - q) + SKY[c] * t_view
    });
    assert_eq!(px.samples, 16);
    assert_eq!(px.boxes, 2);
    close(px.color, want, "final (box 0 first)");
    let apart = (0..3)
        .map(|c| (want[c] - reversed[c]).abs())
        .fold(0.0, f64::max);
    assert!(apart > 100.0 * TOL, "the tie orders differ by only {apart}");
}

/// A14: voxel normals are covectors of the frame the volume was filtered
/// in (metres): a texcell of the volume's own size and no yaw or shear maps
/// that frame to the world unchanged, so a normal at 45° stays at 45°
/// whatever the box's proportions. In a 2 × 4 × 2 m box (twice as tall as
/// wide), the stored normal `0.8·(1, 1, 0)/√2` (spread 0.2) under an
/// overhead sun reflects `0.8·cos 45° + 0.2·½`; mapping it like a point
/// (`axes · n`) would tilt it to `(1, 2, 0)/√5` and reflect
/// `0.8·2/√5 + 0.1`. The ray at y = 3.5 is on the cache row q_y = 0.625,
/// 1.5 m under the top.
#[test]
fn tilted_voxel_normals_transform_as_covectors_in_a_tall_texcell() {
    let rho = 0.6f32;
    let albedo = [0.5, 0.4, 0.3];
    let size = Vec3::new(2.0, 4.0, 2.0);
    let n = Vec3::new(1.0, 1.0, 0.0).normalize() * 0.8;
    let vol = uniform(16, rho, n, Vec3::new(0.5, 0.4, 0.3), size);
    let cell = Texcell::new(0, Vec3::new(0.0, 1.0, 0.0), size, 0.0, Vec2::ZERO);
    let s = scene(
        Vec3::new(0.0, 3.5, 10.0),
        Vec3::new(0.0, 3.5, 0.0),
        vec![vol],
        vec![cell],
    );
    let px = render(&s, W, H, settings()).unwrap()[CENTRE];
    let rho = rho as f64;
    let t_sun = (-G * rho * 1.5).exp();
    let r = 0.8 * core::f64::consts::FRAC_1_SQRT_2 + 0.2 * 0.5;
    let t_view = (-G * rho * 2.0).exp();
    let want: [f64; 3] = core::array::from_fn(|c| {
        let col = albedo[c] * (SUN[c] * r * t_sun + AMB[c]);
        col * (1.0 - t_view) + SKY[c] * t_view
    });
    close(px.color, want, "final");
}

/// A14's light cache beyond its outermost points keeps the outermost value
/// (clamp to edge, no extrapolation): the uniform texcell seen at
/// y = 2.9, q_y = 0.95, above the top cache row q_y = 0.875, takes that
/// row's transmittance `e^{−Gρ·0.25}` (the row is 0.25 m under the top).
#[test]
fn the_light_cache_is_clamped_beyond_its_outermost_points() {
    let px = uniform_row(2.9);
    let want = uniform_row_final((-G * RHO * 0.25).exp(), 0.6 * 1.0 + 0.4 * 0.5);
    close(px.color, want, "final");
}

/// A14's shadow rays sample each segment at its midpoint: a 2 m box whose
/// level-2 layers (0.5 m each, bottom to top) hold densities 0.2, 0.4,
/// 0.6 and 0.8 shadows the ground under it by
/// `e^{−G·0.5·(0.2 + 0.4 + 0.6 + 0.8)}` = e^{−0.5}: the segments from the
/// box's bottom fall one per layer.
#[test]
fn a_layered_box_shadows_the_terrain_layer_by_layer() {
    let size = Vec3::splat(2.0);
    let mut vol = uniform(16, 0.0, Vec3::ZERO, Vec3::splat(0.5), size);
    let layers = [0.2f32, 0.4, 0.6, 0.8];
    let l2 = &mut vol.levels[2];
    assert_eq!(l2.n, 4);
    for (i, v) in l2.voxels.iter_mut().enumerate() {
        v.density = layers[(i / 4) % 4]; // index (z·4 + y)·4 + x: y = (i / 4) % 4
    }
    let cell = Texcell::new(0, Vec3::new(0.0, 1.0, 0.0), size, 0.0, Vec2::ZERO);
    let s = scene(Vec3::new(0.0, 0.5, 8.0), Vec3::ZERO, vec![vol], vec![cell]);
    let px = render(&s, W, H, settings()).unwrap();
    let t_sun = (-G * 0.5 * 2.0f64).exp();
    let shadowed: [f64; 3] = core::array::from_fn(|c| (AMB[c] + SUN[c] * t_sun).min(1.0));
    close(
        px[CENTRE].terrain,
        shadowed,
        "terrain under the layered box",
    );
}

/// A14's light cache is trilinear between its points: a 2 m texcell whose
/// level-2 columns (x index i, z index k) hold `ρ = 0.2 + 0.1·i + 0.05·k`,
/// uniform in y, under an overhead sun; cache point (i, 2, k) holds
/// `e^{−G ρ(i,k)·0.75}`. The horizontal ray along −z at x = −0.125
/// (cache coordinate 1.25 in x: a quarter of the way from column 1 to 2)
/// and y = 2.25 (cache row 2) reads, at each of its 8 segments, the cache
/// interpolated in x and z, and the density of column 1 at the segment's
/// z. Computed here in f64 from those rules.
#[test]
fn the_light_cache_is_interpolated_in_x_and_z() {
    let size = Vec3::splat(2.0);
    let n = 16u32;
    let rho = |i: usize, k: usize| 0.2 + 0.1 * i as f64 + 0.05 * k as f64;
    let cell_volume = (size.x / n as f32).powi(3);
    let mut finest = Vec::new();
    for z in 0..n as usize {
        for _y in 0..n as usize {
            for x in 0..n as usize {
                let d = rho(x / 4, z / 4) as f32;
                let area = d * cell_volume;
                finest.push(AreaSums {
                    area,
                    normal: Vec3::new(0.0, 0.6, 0.0) * area,
                    albedo: Vec3::new(0.5, 0.4, 0.3) * area,
                });
            }
        }
    }
    let mut levels = vec![VolumeLevel {
        n,
        voxels: finest.iter().map(|a| a.voxel(cell_volume)).collect(),
    }];
    levels.extend(coarser_levels(finest, n, cell_volume));
    let vol = VolumeTexture {
        levels,
        size,
        species: "columns".into(),
    };
    let cell = Texcell::new(0, Vec3::new(0.0, 1.0, 0.0), size, 0.0, Vec2::ZERO);
    let s = scene(
        Vec3::new(-0.125, 2.25, 10.0),
        Vec3::new(-0.125, 2.25, 0.0),
        vec![vol],
        vec![cell],
    );
    let px = render(&s, W, H, settings()).unwrap()[CENTRE];
    let albedo = [0.5, 0.4, 0.3];
    let cache = |i: usize, k: usize| (-G * rho(i, k) * 0.75).exp();
    let (ix, fx) = (1usize, 0.25f64);
    let (mut c, mut t) = ([0.0f64; 3], 1.0f64);
    for m in 0..8 {
        let qz = 1.0 - (0.125 * m as f64 + 0.0625);
        let k = ((qz * 4.0) as usize).min(3);
        let f = (qz * 4.0 - 0.5).clamp(0.0, 3.0);
        let iz = (f as usize).min(2);
        let fz = f - iz as f64;
        let at = |i: usize, k: usize| cache(i, k);
        let t_sun = (1.0 - fx) * (1.0 - fz) * at(ix, iz)
            + fx * (1.0 - fz) * at(ix + 1, iz)
            + (1.0 - fx) * fz * at(ix, iz + 1)
            + fx * fz * at(ix + 1, iz + 1);
        let alpha = 1.0 - (-G * rho(1, k) * 0.25).exp();
        for ch in 0..3 {
            c[ch] += t * alpha * albedo[ch] * (SUN[ch] * 0.8 * t_sun + AMB[ch]);
        }
        t *= 1.0 - alpha;
    }
    let want: [f64; 3] = core::array::from_fn(|ch| c[ch] + SKY[ch] * t);
    close(px.color, want, "final");
    assert_eq!(px.samples, 8);
}

/// Out-of-range §3 settings are refused before any ray (a step of 0 would
/// never leave a box): step 0 or negative, a NaN level bias, a light grid of 0.
#[test]
fn out_of_range_volume_settings_are_refused() {
    let size = Vec3::splat(2.0);
    let vol = uniform(4, 0.5, Vec3::ZERO, Vec3::splat(0.5), size);
    let cell = Texcell::new(0, Vec3::new(0.0, 1.0, 0.0), size, 0.0, Vec2::ZERO);
    let s = scene(
        Vec3::new(0.0, 2.0, 10.0),
        Vec3::new(0.0, 2.0, 0.0),
        vec![vol],
        vec![cell],
    );
    let ok = settings();
    assert!(render(&s, 3, 3, ok).is_ok());
    for bad in [
        VolumeSettings { step: 0.0, ..ok },
        VolumeSettings { step: -0.5, ..ok },
        VolumeSettings {
            level_bias: f32::NAN,
            ..ok
        },
        VolumeSettings {
            light_grid: 0,
            ..ok
        },
    ] {
        let e = render(&s, 3, 3, bad).unwrap_err().to_string();
        assert!(e.contains("volume settings out of range"), "{e}");
    }
}
