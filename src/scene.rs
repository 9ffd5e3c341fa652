//! Scenes: triangles with materials and textures, a camera and the sun.

use crate::error::Error;
use crate::lighting::{Light, Material};
use crate::math;
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use glam::{Mat4, Vec2, Vec3, Vec4};

/// Largest triangle count: IDcolor `i + 1` must fit in 24 bits (A1).
pub const MAX_TRIANGLES: usize = (1 << 24) - 1;

/// How far `|to_light|` may be from 1 and still count as a unit vector
/// (a few f32 ulps of a normalised vector).
pub const SUN_UNIT_TOLERANCE: f32 = 1e-5;

/// One triangle: three vertex indices and a surface index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Triangle {
    /// Indices into the mesh's vertex arrays, counter-clockwise seen from the front.
    pub v: [u32; 3],
    /// Index into [`Scene::surfaces`].
    pub surface: u16,
}

/// An indexed triangle mesh. Triangle `i` of [`Mesh::triangles`] has IDcolor `i + 1`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// World-space positions.
    pub positions: Vec<Vec3>,
    /// Unit normals, one per vertex.
    pub normals: Vec<Vec3>,
    /// Texture coordinates `(s, t)`, one per vertex.
    pub uvs: Vec<Vec2>,
    /// Triangles in ID order.
    pub triangles: Vec<Triangle>,
}

impl Mesh {
    /// Append a vertex and return its index.
    pub fn vertex(&mut self, p: Vec3, n: Vec3, uv: Vec2) -> u32 {
        self.positions.push(p);
        self.normals.push(n);
        self.uvs.push(uv);
        (self.positions.len() - 1) as u32
    }

    /// The interpolated normal (normalised, or zero) and texture coordinates
    /// of triangle `ti` at barycentrics `(u, v)` (weights `1 − u − v`, `u`, `v`
    /// of its three vertices).
    pub fn surface_at(&self, ti: usize, u: f32, v: f32) -> (Vec3, Vec2) {
        let tri = self.triangles[ti];
        let w0 = 1.0 - u - v;
        let n = (self.normals[tri.v[0] as usize] * w0
            + self.normals[tri.v[1] as usize] * u
            + self.normals[tri.v[2] as usize] * v)
            .normalize_or_zero();
        let uv = self.uvs[tri.v[0] as usize] * w0
            + self.uvs[tri.v[1] as usize] * u
            + self.uvs[tri.v[2] as usize] * v;
        (n, uv)
    }

    /// Append a triangle.
    pub fn triangle(&mut self, a: u32, b: u32, c: u32, surface: u16) {
        self.triangles.push(Triangle {
            v: [a, b, c],
            surface,
        });
    }
}

/// An RGBA8 texture, row 0 at `t = 0` (GL's first row), wrap `GL_REPEAT`,
/// filter `GL_NEAREST`.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Texels, row-major from `t = 0`.
    pub texels: Vec<[u8; 4]>,
}

impl Texture {
    /// `GL_NEAREST` lookup with `GL_REPEAT` wrapping; components as `c / 255`
    /// (GL 1.1 Table 2.6 conversion of unsigned bytes).
    pub fn sample(&self, s: f32, t: f32) -> Vec4 {
        // GL_REPEAT: the remainder only off the first period (same value).
        let wrap = |c: i64, n: u32| {
            let n = n as i64;
            if (0..n).contains(&c) {
                c
            } else {
                c.rem_euclid(n)
            }
        };
        let i = wrap(math::floor_to_i64(s * self.width as f32), self.width);
        let j = wrap(math::floor_to_i64(t * self.height as f32), self.height);
        let texel = self.texels[(j as u32 * self.width + i as u32) as usize];
        Vec4::new(
            texel[0] as f32 / 255.0,
            texel[1] as f32 / 255.0,
            texel[2] as f32 / 255.0,
            texel[3] as f32 / 255.0,
        )
    }
}

/// The exponent bits of an f32: all set exactly for ±∞ and NaN.
const F32_EXPONENT: u32 = 0x7f80_0000;

/// Alpha-test reference: a fragment survives when its alpha is `> 0.5`
/// (glAlphaFunc(GL_GREATER, 0.5)), in every pass and on every ray (A4).
pub const ALPHA_TEST_REF: f32 = 0.5;

/// How a surface is drawn: its GL material, texture and alpha test.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// A name for the manifest ("leaf", "bark", "ground").
    pub name: String,
    /// GL material.
    pub material: Material,
    /// Index into [`Scene::textures`], modulating the lit colour (GL_MODULATE).
    pub texture: Option<usize>,
    /// Alpha-test the texture (`GL_GREATER`, [`ALPHA_TEST_REF`]) in every pass.
    pub alpha_test: bool,
}

impl Surface {
    /// The alpha test as a property of the surface: whether a fragment or a
    /// ray hit whose texel alpha is `alpha` is kept (always, for a surface
    /// without the test).
    pub fn keeps(&self, alpha: f32) -> bool {
        !self.alpha_test || alpha > ALPHA_TEST_REF
    }
}

/// A perspective camera (gluLookAt + gluPerspective).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Up vector (not parallel to the view direction).
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fovy_deg: f32,
    /// Near plane distance, > 0.
    pub near: f32,
    /// Far plane distance, > near.
    pub far: f32,
}

/// The eye rays of the ray-traced techniques (§2, §3, the landscape, the §2
/// ground truth): one through each pixel centre, row 0 at the top, the same
/// directions the perspective of [`Camera::clip_from_world`] projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EyeRays {
    f: Vec3,
    s: Vec3,
    u: Vec3,
    /// `tan(fovy / 2)`: half the image height at unit distance.
    pub half_h: f32,
    half_w: f32,
    width: u32,
    height: u32,
}

impl EyeRays {
    /// The rays of `camera` for a `width × height` image.
    pub fn new(camera: &Camera, width: u32, height: u32) -> EyeRays {
        let f = (camera.target - camera.eye).normalize();
        let s = f.cross(camera.up).normalize();
        let u = s.cross(f);
        let half_h = math::tan(math::radians(camera.fovy_deg) * 0.5);
        EyeRays {
            f,
            s,
            u,
            half_h,
            half_w: half_h * width as f32 / height as f32,
            width,
            height,
        }
    }

    /// The unit direction through the centre of pixel `(col, row)`.
    pub fn dir(&self, col: u32, row: u32) -> Vec3 {
        let x = ((col as f32 + 0.5) / self.width as f32) * 2.0 - 1.0;
        let y = 1.0 - ((row as f32 + 0.5) / self.height as f32) * 2.0;
        (self.f + self.s * (x * self.half_w) + self.u * (y * self.half_h)).normalize()
    }
}

impl Camera {
    /// Check that the camera defines a projection.
    pub fn validate(&self) -> Result<(), Error> {
        let finite = self.eye.is_finite()
            && self.target.is_finite()
            && self.up.is_finite()
            && self.fovy_deg.is_finite()
            && self.near.is_finite()
            && self.far.is_finite();
        if !finite {
            return Err(Error::Degenerate(String::from(
                "camera has a non-finite number",
            )));
        }
        let f = self.target - self.eye;
        if f.length_squared() == 0.0 {
            return Err(Error::Degenerate(String::from(
                "camera eye equals its target",
            )));
        }
        if f.cross(self.up).length_squared() == 0.0 {
            return Err(Error::Degenerate(String::from(
                "camera up vector is parallel to the view direction",
            )));
        }
        if !(self.fovy_deg > 0.0 && self.fovy_deg < 180.0) {
            return Err(Error::Degenerate(format!(
                "camera field of view {} is not in (0, 180) degrees",
                self.fovy_deg
            )));
        }
        if !(self.near > 0.0 && self.far > self.near) {
            return Err(Error::Degenerate(String::from(
                "camera needs 0 < near < far",
            )));
        }
        Ok(())
    }

    /// `view_from_world` (gluLookAt): rows `s`, `u`, `−f`.
    pub fn view_from_world(&self) -> Mat4 {
        let f = (self.target - self.eye).normalize();
        let s = f.cross(self.up).normalize();
        let u = s.cross(f);
        Mat4::from_cols(
            Vec4::new(s.x, u.x, -f.x, 0.0),
            Vec4::new(s.y, u.y, -f.y, 0.0),
            Vec4::new(s.z, u.z, -f.z, 0.0),
            Vec4::new(-s.dot(self.eye), -u.dot(self.eye), f.dot(self.eye), 1.0),
        )
    }

    /// `clip_from_view` (gluPerspective) for an image of aspect `width / height`.
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let g = 1.0 / math::tan(math::radians(self.fovy_deg) * 0.5);
        let (n, f) = (self.near, self.far);
        Mat4::from_cols(
            Vec4::new(g / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, g, 0.0, 0.0),
            Vec4::new(0.0, 0.0, (f + n) / (n - f), -1.0),
            Vec4::new(0.0, 0.0, 2.0 * f * n / (n - f), 0.0),
        )
    }

    /// `clip_from_world = clip_from_view · view_from_world`.
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// Unit `+z` axis of eye space in world coordinates (toward the eye).
    pub fn eye_z(&self) -> Vec3 {
        (self.eye - self.target).normalize()
    }
}

/// Unit vector toward the sun from azimuth (clockwise from `+z` toward `+x`)
/// and elevation above the ground plane `y = 0`, both in degrees.
pub fn sun_direction(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    let az = math::radians(azimuth_deg);
    let el = math::radians(elevation_deg);
    Vec3::new(
        math::cos(el) * math::sin(az),
        math::sin(el),
        math::cos(el) * math::cos(az),
    )
    .normalize()
}

/// What the scene knows of each tree it planted (for the manifest).
#[derive(Clone, Debug, PartialEq)]
pub struct TreeInfo {
    /// Species preset name.
    pub species: String,
    /// Where it stands.
    pub position: Vec3,
    /// Stems made.
    pub stems: usize,
    /// Leaves made.
    pub leaves: usize,
    /// Index of its first triangle (IDcolor − 1).
    pub first_triangle: usize,
    /// Its triangle count.
    pub triangles: usize,
    /// The technique that draws it (`polygons` §1, `texels` §2, `volumes` §3).
    pub technique: String,
    /// Height of its bounding box on screen as a fraction of the image height
    /// (what the classification keys on; 0 where a scene does not classify).
    pub screen_fraction: f32,
    /// Distance from the eye to its base, metres.
    pub distance: f32,
}

/// A scene ready to render.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Scene name.
    pub name: String,
    /// All triangles.
    pub mesh: Mesh,
    /// Surfaces, indexed by [`Triangle::surface`].
    pub surfaces: Vec<Surface>,
    /// Textures, indexed by [`Surface::texture`].
    pub textures: Vec<Texture>,
    /// The camera.
    pub camera: Camera,
    /// The sun and the light model.
    pub light: Light,
    /// Colour of pixels that see no polygon (the clear colour of A and B).
    pub sky: Vec3,
    /// The trees, in planting order.
    pub trees: Vec<TreeInfo>,
}

impl Scene {
    /// Triangles whose centroid lies inside the camera's view volume for an
    /// image of aspect `aspect` (what "in view" means in the manifest).
    pub fn triangles_in_view(&self, aspect: f32) -> usize {
        let m = self.camera.clip_from_world(aspect);
        let p = &self.mesh.positions;
        self.mesh
            .triangles
            .iter()
            .filter(|t| {
                let c = (p[t.v[0] as usize] + p[t.v[1] as usize] + p[t.v[2] as usize]) / 3.0;
                let q = m * c.extend(1.0);
                q.w > 0.0 && q.x.abs() <= q.w && q.y.abs() <= q.w && q.z.abs() <= q.w
            })
            .count()
    }

    /// Check everything a render relies on: finite geometry, valid indices,
    /// unit-length light direction, at most [`MAX_TRIANGLES`] triangles.
    pub fn validate(&self) -> Result<(), Error> {
        self.camera.validate()?;
        let m = &self.mesh;
        if m.triangles.len() > MAX_TRIANGLES {
            return Err(Error::TooManyTriangles(m.triangles.len()));
        }
        if m.normals.len() != m.positions.len() || m.uvs.len() != m.positions.len() {
            return Err(Error::Degenerate(String::from(
                "mesh vertex arrays differ in length",
            )));
        }
        // One pass that only says whether any is not finite (an OR of the
        // exponent tests, with no early exit), and the index looked for
        // only then.
        let non_finite = |x: f32| (x.to_bits() & F32_EXPONENT == F32_EXPONENT) as u32;
        let any3 = |v: &[Vec3]| {
            v.iter().fold(0, |a, p| {
                a | non_finite(p.x) | non_finite(p.y) | non_finite(p.z)
            }) != 0
        };
        if any3(&m.positions) {
            let i = m.positions.iter().position(|p| !p.is_finite()).unwrap_or(0);
            return Err(Error::Degenerate(format!(
                "vertex {i} has a non-finite position"
            )));
        }
        if any3(&m.normals) {
            let i = m.normals.iter().position(|n| !n.is_finite()).unwrap_or(0);
            return Err(Error::Degenerate(format!(
                "vertex {i} has a non-finite normal"
            )));
        }
        if m.uvs
            .iter()
            .fold(0, |a, t| a | non_finite(t.x) | non_finite(t.y))
            != 0
        {
            let i = m.uvs.iter().position(|t| !t.is_finite()).unwrap_or(0);
            return Err(Error::Degenerate(format!("vertex {i} has non-finite uv")));
        }
        let nv = m.positions.len() as u32;
        // Whether each surface names a missing texture, found once: the
        // first triangle (in order) that fails any check names the error.
        let missing_texture: Vec<bool> = self
            .surfaces
            .iter()
            .map(|s| s.texture.is_some_and(|tex| tex >= self.textures.len()))
            .collect();
        for (i, t) in m.triangles.iter().enumerate() {
            if t.v.iter().any(|&v| v >= nv) {
                return Err(Error::Degenerate(format!(
                    "triangle {i} names a missing vertex"
                )));
            }
            match missing_texture.get(t.surface as usize) {
                None => {
                    return Err(Error::Degenerate(format!(
                        "triangle {i} names a missing surface"
                    )))
                }
                Some(true) => {
                    return Err(Error::Degenerate(format!(
                        "surface '{}' names a missing texture",
                        self.surfaces[t.surface as usize].name
                    )))
                }
                Some(false) => {}
            }
        }
        for t in &self.textures {
            if t.width == 0 || t.height == 0 || t.texels.len() != (t.width * t.height) as usize {
                return Err(Error::Degenerate(String::from(
                    "texture size does not match its texels",
                )));
            }
        }
        let l = self.light.to_light;
        if !l.is_finite() || (l.length() - 1.0).abs() > SUN_UNIT_TOLERANCE {
            return Err(Error::Degenerate(String::from(
                "sun direction is not a finite unit vector",
            )));
        }
        Ok(())
    }
}
