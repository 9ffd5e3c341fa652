//! The procedural textures of the built-in scenes: leaves by shape, bark,
//! ground. Each draws from the stream it is given ([`crate::rng::streams`]:
//! `TEXTURE` for the ground, `bark(k)` and `leaf(k)` for species `k`).

use crate::math;
use crate::rng::Pcg32;
use crate::scene::Texture;
use crate::weber_penn::LeafShape;
use alloc::vec::Vec;
use core::f32::consts::PI;

pub(super) fn to_u8(c: f32) -> u8 {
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
