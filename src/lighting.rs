//! OpenGL 1.1 fixed-function lighting (GL 1.1 §2.13.1), for images A and B.
//!
//! One directional light (the sun, `w = 0`), no spotlight, no attenuation,
//! `GL_LIGHT_MODEL_LOCAL_VIEWER = FALSE`, `GL_LIGHT_MODEL_TWO_SIDE = TRUE`.
//! The colour of a vertex with unit normal `n` is
//!
//! ```text
//! c = e_cm + a_cm·a_cs + a_cm·a_cl + (n⊙L)·d_cm·d_cl + f·(n⊙h)^s_rm·s_cm·s_cl
//! ```
//!
//! where `L` is the unit direction to the light, `h = normalize(L + v)` with
//! `v` the eye's `+z` axis (local viewer off), `x⊙y = max(x·y, 0)`, `f = 1`
//! when `n·L ≠ 0` else 0, and `0^0 = 1`. Each component is then clamped to
//! `[0, 1]`; alpha is the material's diffuse alpha. Dot products are invariant
//! under the rigid view transform, so sylva evaluates them in world space.

use glam::{Vec3, Vec4};

/// GL material parameters (GL 1.1 Table 2.8), RGBA.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// `a_cm`, ambient reflectance.
    pub ambient: Vec4,
    /// `d_cm`, diffuse reflectance (its alpha is the vertex alpha).
    pub diffuse: Vec4,
    /// `s_cm`, specular reflectance.
    pub specular: Vec4,
    /// `e_cm`, emission.
    pub emission: Vec4,
    /// `s_rm`, specular exponent in `[0, 128]`.
    pub shininess: f32,
}

/// The GL light model and the one directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// `a_cs`, the scene ambient (GL default 0.2, 0.2, 0.2, 1).
    pub scene_ambient: Vec4,
    /// `a_cl`, the light's ambient intensity.
    pub ambient: Vec4,
    /// `d_cl`, the light's diffuse intensity.
    pub diffuse: Vec4,
    /// `s_cl`, the light's specular intensity.
    pub specular: Vec4,
    /// Unit vector from the scene toward the sun, world space.
    pub to_light: Vec3,
}

impl Light {
    /// The sun's diffuse intensity `d_cl` as RGB (I0 of §2, the sun of §3).
    pub fn sun_rgb(&self) -> Vec3 {
        Vec3::new(self.diffuse.x, self.diffuse.y, self.diffuse.z)
    }

    /// The ambient light `a_cs + a_cl` as RGB (Ia of §2 and §3).
    pub fn ambient_rgb(&self) -> Vec3 {
        Vec3::new(
            self.scene_ambient.x + self.ambient.x,
            self.scene_ambient.y + self.ambient.y,
            self.scene_ambient.z + self.ambient.z,
        )
    }
}

/// Which terms of the lighting equation a pass keeps (paper S3 vs S4, A5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Terms {
    /// Image A (S3): every term.
    Full,
    /// Image B (S4): emission, scene ambient and the light's ambient only;
    /// the sun's diffuse and specular contributions are dropped.
    AmbientOnly,
}

/// `x ⊙ y = max(x · y, 0)` (GL 1.1 §2.13.1).
pub fn dot_clamped(x: Vec3, y: Vec3) -> f32 {
    let d = x.dot(y);
    if d > 0.0 {
        d
    } else {
        0.0
    }
}

/// Clamp each component to `[0, 1]` (GL 1.1 §2.13.6, colour clamping).
pub fn clamp01(c: Vec4) -> Vec4 {
    Vec4::new(
        c.x.clamp(0.0, 1.0),
        c.y.clamp(0.0, 1.0),
        c.z.clamp(0.0, 1.0),
        c.w.clamp(0.0, 1.0),
    )
}

/// The GL 1.1 lighting equation for one vertex and one directional light.
///
/// `n` is the unit normal (for a back face the caller passes `-n`, GL's
/// two-sided rule), `eye_z` the unit `+z` axis of eye space in world
/// coordinates (the direction from the target back to the eye).
pub fn gl_vertex_color(n: Vec3, eye_z: Vec3, mat: &Material, light: &Light, terms: Terms) -> Vec4 {
    GlLighting::new(eye_z, light).color(n, mat, terms)
}

/// The lighting equation with what is constant over a pass evaluated once:
/// for a directional light and local viewer off, `h = normalize(L + v)` is
/// the same at every vertex.
#[derive(Clone, Copy, Debug)]
pub struct GlLighting<'a> {
    light: &'a Light,
    h: Vec3,
}

impl<'a> GlLighting<'a> {
    /// Prepare the pass: `h = normalize(to_light + eye_z)`.
    pub fn new(eye_z: Vec3, light: &'a Light) -> Self {
        GlLighting {
            light,
            h: (light.to_light + eye_z).normalize_or_zero(),
        }
    }

    /// The colour of a vertex with unit normal `n` (see [`gl_vertex_color`]).
    pub fn color(&self, n: Vec3, mat: &Material, terms: Terms) -> Vec4 {
        match terms {
            Terms::Full => self.color_lit(n, mat, 1.0),
            Terms::AmbientOnly => self.color_lit(n, mat, 0.0),
        }
    }

    /// The colour with the sun's diffuse and specular terms scaled by `lit`
    /// in `[0, 1]` (the light reaching the point, §2's E7); `lit = 1` is
    /// [`Terms::Full`] to the bit, `lit = 0` is [`Terms::AmbientOnly`].
    pub fn color_lit(&self, n: Vec3, mat: &Material, lit: f32) -> Vec4 {
        let terms = if lit == 0.0 {
            Terms::AmbientOnly
        } else {
            Terms::Full
        };
        let light = self.light;
        let rgb = |v: Vec4| Vec3::new(v.x, v.y, v.z);
        let mut c = rgb(mat.emission) + rgb(mat.ambient) * rgb(light.scene_ambient);
        c += rgb(mat.ambient) * rgb(light.ambient);
        if terms == Terms::Full {
            let l = light.to_light;
            let n_dot_l = n.dot(l);
            c += rgb(mat.diffuse) * rgb(light.diffuse) * (dot_clamped(n, l) * lit);
            let s_cm_cl = rgb(mat.specular) * rgb(light.specular);
            let base = dot_clamped(n, self.h);
            // The specular term is skipped only where it is exactly zero:
            // f = 0 (n·L = 0), s_cm·s_cl = 0, or 0^s with s > 0. Adding it
            // there would add 0 and change no bit.
            if n_dot_l != 0.0 && s_cm_cl != Vec3::ZERO && (base != 0.0 || mat.shininess == 0.0) {
                let spec = crate::math::pow(base, mat.shininess);
                c += s_cm_cl * (spec * lit);
            }
        }
        clamp01(Vec4::new(c.x, c.y, c.z, mat.diffuse.w))
    }
}
