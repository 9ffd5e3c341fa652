//! Paper §2: conifers by needle bundles as texels, ray tracing with volume
//! rendering (E1–E7, T1), polygons for trunk and branches, a BSP (R1).
//!
//! Each equation of §2 is a named function computing exactly the paper's
//! formula ([`e1_transparency`] … [`e7_light_reaching`], [`t1_tangent`]).
//! The renderer ([`render`]) evaluates them with the decisions A7–A13 of
//! `spec/decisions.md`: sums carry the step length, a sample stands for a
//! segment of constant density (exact alpha compositing), emission is
//! weighted like extinction, ambient is weighted by density. Where it departs
//! from the literal formula the literal function stays and a test shows why.

use crate::bsp::{Aabb, Bsp};
use crate::error::Error;
use crate::lighting::GlLighting;
use crate::math;
use crate::raycast::{Candidates, Hit};
use crate::rng::Pcg32;
use crate::scene::{Camera, Scene};
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use glam::{Vec3, Vec4};

pub use crate::raycast::{ray_triangle, RAY_T_MIN};

// ---------------------------------------------------------------------------
// The equations, literally.
// ---------------------------------------------------------------------------

/// Paper E1 (§2.1): transparency along a ray through a texel,
/// `T = exp(−r · Σ_{s = Pnear..Pfar} ρ(s))`, over the given samples.
pub fn e1_transparency(r: f32, rho: &[f32]) -> f32 {
    let sum: f32 = rho.iter().sum();
    math::exp(-r * sum)
}

/// Paper E2 (§2.1): Kajiya's brightness,
/// `B = Σ_d exp(−r Σ_{u = Pnear..d} ρ(u)) · [Σ_i I_i(d) Ψ(d)] · ρ(d)`.
/// `samples[d] = (ρ(d), Σ_i I_i(d)·Ψ(d))`, front to back.
pub fn e2_kajiya_brightness(r: f32, samples: &[(f32, f32)]) -> f32 {
    let mut acc = 0.0;
    let mut b = 0.0;
    for &(rho, ipsi) in samples {
        acc += rho;
        b += math::exp(-r * acc) * ipsi * rho;
    }
    b
}

/// `|a × b|` and `a · b` of unit vectors, the sine clamped to `[0, 1]` and
/// the cosine to `[−1, 1]` (rounding can put them a hair outside).
fn sin_cos(a: Vec3, b: Vec3) -> (f32, f32) {
    let c = a.dot(b).clamp(-1.0, 1.0);
    let s = a.cross(b).length().clamp(0.0, 1.0);
    (s, c)
}

/// Paper E3 (§2.2): `Ψd = Kd · sin(t, l)` for unit `t`, `l`.
pub fn e3_diffuse(kd: f32, t: Vec3, l: Vec3) -> f32 {
    kd * sin_cos(t, l).0
}

/// Paper E4 (§2.2): `Ψs = Ks · [cos(t,l)·cos(t,e) + sin(t,l)·sin(t,e)]^n`.
/// A9: `l` points from the sample to the light, `e` is the viewing direction
/// (from the eye to the sample), both unit; the base is `cos(θ_l − θ_e)`,
/// clamped to `[0, 1]` before the power (a negative base would make a
/// fractional power NaN; it is where no highlight is), `0^0 = 1`.
pub fn e4_specular(ks: f32, t: Vec3, l: Vec3, e: Vec3, n: f32) -> f32 {
    let (sl, cl) = sin_cos(t, l);
    let (se, ce) = sin_cos(t, e);
    let base = (cl * ce + sl * se).clamp(0.0, 1.0);
    ks * math::pow(base, n)
}

/// Paper T1 (§2.3): the needle tangent at a sample. `p_c` is the reference
/// centre of the voxel holding it, `t_t` the voxel's stored tangent;
/// `P1 = world(p_c)`, `P2 = world(p_c + t_t)`, `t = (P2 − P1)/|P2 − P1|`.
/// Zero when `P2 = P1` (a voxel without needles).
pub fn t1_tangent(b: &TexelBox, p_c: Vec3, t_t: Vec3) -> Vec3 {
    let p1 = b.world_from_texel(p_c);
    let p2 = b.world_from_texel(p_c + t_t);
    (p2 - p1).normalize_or_zero()
}

/// Paper E5 (§2.4): brightness at the eye,
/// `Br = Σ_p exp(−γ Σ_{s = Pnear..p} ρ(s)) · Ir(p)`;
/// `samples[p] = (ρ(p), Ir(p))`, front to back.
pub fn e5_brightness(gamma: f32, samples: &[(f32, f32)]) -> f32 {
    let mut acc = 0.0;
    let mut br = 0.0;
    for &(rho, ir) in samples {
        acc += rho;
        br += math::exp(-gamma * acc) * ir;
    }
    br
}

/// Paper E6 (§2.4): `Ir(p) = ρ(p)·I(p)·[Ψd(p) + Ψs(p)] + Ia(p)·Ka(p)` (the
/// ambient term, literally, is not weighted by ρ: A8).
pub fn e6_sample_radiance(rho: f32, i: f32, psi_d: f32, psi_s: f32, ia: f32, ka: f32) -> f32 {
    rho * i * (psi_d + psi_s) + ia * ka
}

/// Paper E7 (§2.4): light reaching a sample whose light ray crosses N other
/// texels: `I(p) = I0 · exp(−γ [Σ_{r=p..Pin} ρ(r) + Σ_k Σ_{r=Pout,k..Pin,k} ρ(r)])`.
/// `own` are the samples from p to where the light entered its own texel,
/// `others[k]` those through texel k.
pub fn e7_light_reaching(i0: f32, gamma: f32, own: &[f32], others: &[&[f32]]) -> f32 {
    let mut sum: f32 = own.iter().sum();
    for k in others {
        sum += k.iter().sum::<f32>();
    }
    i0 * math::exp(-gamma * sum)
}

// ---------------------------------------------------------------------------
// Texels.
// ---------------------------------------------------------------------------

/// One voxel of a texel (A13: scalar materials; colour is the texel's).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Voxel {
    /// Density ρ ≥ 0: the fraction of the voxel the needles cover.
    pub rho: f32,
    /// Needle tangent `t_T` in reference space, shorter than half the voxel's edge.
    pub t: Vec3,
    /// Diffuse reflectance Kd (scalar).
    pub kd: f32,
    /// Specular reflectance Ks (scalar).
    pub ks: f32,
    /// Ambient reflectance Ka (scalar).
    pub ka: f32,
}

/// A texel: `nu × nv × nw` voxels over the reference box `[0, 1]^3`,
/// u fastest, then v, then w.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelGrid {
    /// Voxels along u.
    pub nu: u32,
    /// Voxels along v.
    pub nv: u32,
    /// Voxels along w.
    pub nw: u32,
    /// The voxels.
    pub voxels: Vec<Voxel>,
    /// Needle colour (RGB, linear), multiplying the diffuse and ambient terms.
    pub color: [f32; 3],
    /// Specular exponent n of E4.
    pub shininess: f32,
}

impl TexelGrid {
    /// The voxel holding reference point `q` (in `[0, 1]^3`) and its index triple.
    pub fn voxel_at(&self, q: Vec3) -> (&Voxel, [u32; 3]) {
        let i = ((q.x * self.nu as f32) as u32).min(self.nu - 1);
        let j = ((q.y * self.nv as f32) as u32).min(self.nv - 1);
        let k = ((q.z * self.nw as f32) as u32).min(self.nw - 1);
        (
            &self.voxels[((k * self.nv + j) * self.nu + i) as usize],
            [i, j, k],
        )
    }

    /// Reference centre of voxel `[i, j, k]`.
    pub fn centre(&self, ijk: [u32; 3]) -> Vec3 {
        Vec3::new(
            (ijk[0] as f32 + 0.5) / self.nu as f32,
            (ijk[1] as f32 + 0.5) / self.nv as f32,
            (ijk[2] as f32 + 0.5) / self.nw as f32,
        )
    }

    /// The smallest voxel edge in reference units.
    pub fn min_edge(&self) -> f32 {
        1.0 / self.nu.max(self.nv).max(self.nw) as f32
    }
}

/// Newton iterations at most when inverting the trilinear map (A12).
pub const NEWTON_MAX_ITERATIONS: u32 = 12;
/// Newton stops when every component of its step is below this (reference units).
pub const NEWTON_TOLERANCE: f32 = 1e-5;

/// A texel placed in the world: the reference box deformed onto 8 corners.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelBox {
    /// Corner `i` is the image of `(i & 1, (i >> 1) & 1, (i >> 2) & 1)`.
    pub corners: [Vec3; 8],
    /// Index of its grid in the scene.
    pub grid: usize,
}

impl TexelBox {
    /// `world_from_texel`: the trilinear map of the reference box onto the corners.
    pub fn world_from_texel(&self, q: Vec3) -> Vec3 {
        let c = &self.corners;
        let (u, v, w) = (q.x, q.y, q.z);
        let x00 = c[0] + (c[1] - c[0]) * u;
        let x10 = c[2] + (c[3] - c[2]) * u;
        let x01 = c[4] + (c[5] - c[4]) * u;
        let x11 = c[6] + (c[7] - c[6]) * u;
        let y0 = x00 + (x10 - x00) * v;
        let y1 = x01 + (x11 - x01) * v;
        y0 + (y1 - y0) * w
    }

    /// The Jacobian columns `∂world/∂u, ∂world/∂v, ∂world/∂w` at `q`.
    pub fn jacobian(&self, q: Vec3) -> [Vec3; 3] {
        let c = &self.corners;
        let (u, v, w) = (q.x, q.y, q.z);
        let lerp = |a: Vec3, b: Vec3, t: f32| a + (b - a) * t;
        let du = lerp(
            lerp(c[1] - c[0], c[3] - c[2], v),
            lerp(c[5] - c[4], c[7] - c[6], v),
            w,
        );
        let dv = lerp(
            lerp(c[2] - c[0], c[3] - c[1], u),
            lerp(c[6] - c[4], c[7] - c[5], u),
            w,
        );
        let dw = lerp(
            lerp(c[4] - c[0], c[5] - c[1], u),
            lerp(c[6] - c[2], c[7] - c[3], u),
            v,
        );
        [du, dv, dw]
    }

    /// `texel_from_world` (A12): the reference point of world point `p`, by
    /// Newton's method from `(½, ½, ½)`, at most [`NEWTON_MAX_ITERATIONS`]
    /// steps, stopping when a step is below [`NEWTON_TOLERANCE`]. `None`
    /// (outside) when the Jacobian's determinant is not positive (a folded or
    /// flat box there), when Newton does not converge, or when the point is
    /// outside `[0, 1]^3`.
    pub fn texel_from_world(&self, p: Vec3) -> Option<Vec3> {
        let mut q = Vec3::splat(0.5);
        for _ in 0..NEWTON_MAX_ITERATIONS {
            let f = self.world_from_texel(q) - p;
            let [a, b, c] = self.jacobian(q);
            let det = a.dot(b.cross(c));
            if !(det > 0.0) {
                return None;
            }
            // Cramer's rule for J·δ = −f.
            let rhs = -f;
            let delta = Vec3::new(
                rhs.dot(b.cross(c)) / det,
                a.dot(rhs.cross(c)) / det,
                a.dot(b.cross(rhs)) / det,
            );
            q += delta;
            if !q.is_finite() {
                return None;
            }
            if delta.abs().max_element() < NEWTON_TOLERANCE {
                let inside = (0.0..=1.0).contains(&q.x)
                    && (0.0..=1.0).contains(&q.y)
                    && (0.0..=1.0).contains(&q.z);
                return if inside { Some(q) } else { None };
            }
        }
        None
    }

    /// The box's axis-aligned bounds.
    pub fn aabb(&self) -> Aabb {
        Aabb::of(&self.corners)
    }

    /// A11: the smallest world voxel edge of the box, the minimum over its 12
    /// edges of the edge's length divided by the grid's voxel count along
    /// that edge's axis (u-edges: corners 0–1, 2–3, 4–5, 6–7 over `nu`;
    /// v-edges: 0–2, 1–3, 4–6, 5–7 over `nv`; w-edges: 0–4, 1–5, 2–6, 3–7
    /// over `nw`), taken in that order. `Δs = step × this` on every ray.
    pub fn smallest_voxel_edge(&self, grid: &TexelGrid) -> f32 {
        let c = &self.corners;
        let mut e = f32::INFINITY;
        for (axis, n) in [grid.nu, grid.nv, grid.nw].into_iter().enumerate() {
            let bit = 1 << axis;
            for i in (0..8).filter(|i| i & bit == 0) {
                e = e.min((c[i | bit] - c[i]).length() / n as f32);
            }
        }
        e
    }
}

/// Needles rasterised into a texel's voxels: sub-samples per voxel edge (A texel
/// voxel is covered at `SUBSAMPLES^3` fixed points `(i + (a + ½)/SUBSAMPLES)/n`).
pub const SUBSAMPLES: u32 = 4;
/// `|t_T|` as a fraction of the voxel's smallest edge (§2.3: shorter than half).
pub const TANGENT_LENGTH: f32 = 0.45;

/// One needle: a thin cylinder in reference space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Needle {
    /// Base (reference space).
    pub a: Vec3,
    /// Tip (reference space).
    pub b: Vec3,
    /// Radius (reference units).
    pub radius: f32,
    /// Diffuse reflectance.
    pub kd: f32,
    /// Specular reflectance.
    pub ks: f32,
}

/// Distance from `p` to segment `ab`.
pub fn distance_to_segment(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.dot(ab)).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

/// Rasterise needles into an `n × n × n` texel: ρ is the covered fraction of
/// each voxel's sub-samples (a sub-sample covered by several needles counts
/// once), `t_T` the mean of the covering needles' unit directions (each
/// weighted by the sub-samples it covers) scaled to [`TANGENT_LENGTH`] of the
/// edge, Kd and Ks the same weighted means, Ka = Kd.
pub fn rasterize_needles(n: u32, needles: &[Needle], color: [f32; 3], shininess: f32) -> TexelGrid {
    let mut voxels = alloc::vec![Voxel::default(); (n * n * n) as usize];
    let s = SUBSAMPLES;
    let edge = 1.0 / n as f32;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let lo = Vec3::new(i as f32, j as f32, k as f32) * edge;
                let hi = lo + Vec3::splat(edge);
                let near: Vec<&Needle> = needles
                    .iter()
                    .filter(|nd| {
                        let nlo = nd.a.min(nd.b) - Vec3::splat(nd.radius);
                        let nhi = nd.a.max(nd.b) + Vec3::splat(nd.radius);
                        nlo.cmple(hi).all() && nhi.cmpge(lo).all()
                    })
                    .collect();
                if near.is_empty() {
                    continue;
                }
                let mut covered = 0u32;
                let mut dir = Vec3::ZERO;
                let (mut kd, mut ks, mut weight) = (0.0f32, 0.0f32, 0.0f32);
                for c in 0..s {
                    for b in 0..s {
                        for a in 0..s {
                            let p = lo
                                + Vec3::new(a as f32 + 0.5, b as f32 + 0.5, c as f32 + 0.5)
                                    * (edge / s as f32);
                            let mut any = false;
                            for nd in &near {
                                if distance_to_segment(p, nd.a, nd.b) <= nd.radius {
                                    any = true;
                                    dir += (nd.b - nd.a).normalize();
                                    kd += nd.kd;
                                    ks += nd.ks;
                                    weight += 1.0;
                                }
                            }
                            if any {
                                covered += 1;
                            }
                        }
                    }
                }
                if covered > 0 {
                    let v = &mut voxels[((k * n + j) * n + i) as usize];
                    v.rho = covered as f32 / (s * s * s) as f32;
                    v.t = dir.normalize_or_zero() * (TANGENT_LENGTH * edge);
                    v.kd = kd / weight;
                    v.ks = ks / weight;
                    v.ka = v.kd;
                }
            }
        }
    }
    TexelGrid {
        nu: n,
        nv: n,
        nw: n,
        voxels,
        color,
        shininess,
    }
}

/// The needles of a bundle: `count` needles from the bundle's axis (u = v = ½),
/// spread along w, pointing outward and forward at 40°–70° from the axis,
/// with Kd and Ks varied per needle, all drawn from `rng`.
pub fn bundle_needles(count: u32, rng: &mut Pcg32) -> Vec<Needle> {
    (0..count)
        .map(|_| {
            let w0 = rng.range(0.05, 0.85);
            let phi = rng.range(0.0, 2.0 * core::f32::consts::PI);
            let alpha = math::radians(rng.range(40.0, 70.0));
            let len = rng.range(0.35, 0.5);
            let d = Vec3::new(
                math::sin(alpha) * math::cos(phi),
                math::sin(alpha) * math::sin(phi),
                math::cos(alpha),
            );
            let a = Vec3::new(0.5, 0.5, w0);
            let b = a + d * len;
            let b = b.clamp(Vec3::ZERO, Vec3::ONE);
            Needle {
                a,
                b,
                radius: 0.035,
                kd: rng.range(0.7, 1.0),
                ks: rng.range(0.1, 0.3),
            }
        })
        .collect()
}

/// Shininess `n` of E4 for needle bundles.
pub const BUNDLE_SHININESS: f32 = 24.0;

/// A needle bundle's texel: [`bundle_needles`] rasterised into `n³` voxels.
pub fn needle_bundle(n: u32, count: u32, color: [f32; 3], rng: &mut Pcg32) -> TexelGrid {
    rasterize_needles(n, &bundle_needles(count, rng), color, BUNDLE_SHININESS)
}

// ---------------------------------------------------------------------------
// The renderer.
// ---------------------------------------------------------------------------

/// A scene for §2: polygons (trunk, branches, ground) and texel boxes.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelScene {
    /// The polygons, camera, sun and sky (as §1 draws them).
    pub polygons: Scene,
    /// Texel grids (shared by boxes).
    pub grids: Vec<TexelGrid>,
    /// Texel boxes.
    pub boxes: Vec<TexelBox>,
    /// For the first grids, the needles each was rasterised from (reference
    /// space): the §2 ground truth draws them ([`crate::needles`]). Grids past
    /// the end (grass) have none known.
    pub needles: Vec<Vec<Needle>>,
}

/// Ray-marching settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarchSettings {
    /// γ (= r): optical depth per unit density per metre.
    pub gamma: f32,
    /// Eye-ray step Δs as a fraction of the smallest voxel edge in world units (per box).
    pub step: f32,
    /// Shadow-ray step as the same fraction.
    pub shadow_step: f32,
    /// Use the BSP (R1); without it every primitive is tested.
    pub bsp: bool,
}

/// Primitive index space of the BSP: triangles first, then texel boxes.
struct Accel {
    bsp: Option<Bsp>,
    n_tris: usize,
    n_all: usize,
    /// Smallest world voxel edge of each box.
    box_edge: Vec<f32>,
}

impl Accel {
    fn new(scene: &TexelScene, bsp: bool) -> Accel {
        let m = &scene.polygons.mesh;
        let mut boxes: Vec<Aabb> = Aabb::of_triangles(m);
        boxes.extend(scene.boxes.iter().map(|b| b.aabb()));
        let box_edge = scene
            .boxes
            .iter()
            .map(|b| b.smallest_voxel_edge(&scene.grids[b.grid]))
            .collect();
        Accel {
            bsp: bsp.then(|| Bsp::build(&boxes)),
            n_tris: m.triangles.len(),
            n_all: boxes.len(),
            box_edge,
        }
    }

    /// Where rays find their primitives: the BSP, or every primitive.
    fn candidates(&self) -> Candidates<'_> {
        match &self.bsp {
            Some(bsp) => Candidates::Bsp(bsp),
            None => Candidates::All(self.n_all),
        }
    }
}

/// Everything one ray through the texels accumulates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RaySums {
    /// `γ Σ ρ Δs` (optical depth).
    pub optical_depth: f32,
    /// Diffuse radiance (RGB).
    pub diffuse: Vec3,
    /// Specular radiance (RGB).
    pub specular: Vec3,
    /// Ambient radiance (RGB).
    pub ambient: Vec3,
    /// `Σ ρ·(I/I0)` and `Σ ρ` over the samples, for the light stage.
    pub light_weighted: f32,
    /// `Σ ρ` over the samples.
    pub rho_sum: f32,
}

pub(crate) struct Ctx<'a> {
    scene: &'a TexelScene,
    accel: Accel,
    ms: MarchSettings,
    to_light: Vec3,
}

impl<'a> Ctx<'a> {
    /// Nearest opaque triangle along a ray, smallest `(t, index)`.
    fn nearest_triangle(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        let m = &self.scene.polygons.mesh;
        let n_tris = self.accel.n_tris;
        self.accel.candidates().nearest(o, d, &mut |p| {
            (p < n_tris).then_some(())?;
            let t = &m.triangles[p];
            let pos = |k: usize| m.positions[t.v[k] as usize];
            ray_triangle(o, d, pos(0), pos(1), pos(2))
        })
    }

    /// Is any opaque triangle hit in `(RAY_T_MIN, ∞)`?
    fn occluded(&self, o: Vec3, d: Vec3) -> bool {
        let m = &self.scene.polygons.mesh;
        let n_tris = self.accel.n_tris;
        self.accel.candidates().any(o, d, &mut |p| {
            p < n_tris && {
                let t = &m.triangles[p];
                let pos = |k: usize| m.positions[t.v[k] as usize];
                ray_triangle(o, d, pos(0), pos(1), pos(2)).is_some()
            }
        })
    }

    /// Texel boxes whose bounds the segment `[0, tmax]` crosses, by index, with their `[t0, t1]`.
    pub(crate) fn new(scene: &'a TexelScene, ms: MarchSettings) -> Ctx<'a> {
        Ctx {
            scene,
            accel: Accel::new(scene, ms.bsp),
            ms,
            to_light: scene.polygons.light.to_light,
        }
    }

    fn boxes_on(&self, o: Vec3, d: Vec3, tmax: f32) -> Vec<(usize, f32, f32)> {
        let inv_d = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let mut found: Vec<usize> = Vec::new();
        self.accel.candidates().each(o, d, tmax, &mut |p| {
            if p >= self.accel.n_tris {
                found.push(p - self.accel.n_tris);
            }
            false
        });
        found.sort_unstable();
        found.dedup();
        found
            .into_iter()
            .filter_map(|b| {
                self.scene.boxes[b]
                    .aabb()
                    .clip_ray(o, inv_d, 0.0, tmax)
                    .map(|(t0, t1)| (b, t0, t1))
            })
            .collect()
    }

    /// Density of box `b` at world point `p` and the voxel (with its reference
    /// index) holding it, or `None` outside the box.
    fn sample(&self, b: usize, p: Vec3) -> Option<(&Voxel, [u32; 3])> {
        let bx = &self.scene.boxes[b];
        let q = bx.texel_from_world(p)?;
        Some(self.scene.grids[bx.grid].voxel_at(q))
    }

    /// Optical depth `γ Σ ρ Δs_l` along the light ray from `p` (A10): through
    /// the rest of its own box `own` (from p) and through every other box it
    /// crosses (whole segments), samples at the segment midpoints (A11).
    pub(crate) fn light_optical_depth(&self, p: Vec3, own: Option<usize>) -> f32 {
        let l = self.to_light;
        let mut sum = 0.0;
        for (b, t0, t1) in self.boxes_on(p, l, f32::INFINITY) {
            let ds = self.ms.shadow_step * self.accel.box_edge[b];
            let start = if Some(b) == own { 0.0 } else { t0 };
            let mut k = 0u32;
            loop {
                let t = start + (k as f32 + 0.5) * ds;
                if t >= t1 {
                    break;
                }
                if let Some((v, _)) = self.sample(b, p + l * t) {
                    sum += v.rho * ds;
                }
                k += 1;
            }
        }
        self.ms.gamma * sum
    }

    /// The light reaching `p` as a fraction of I0: 0 when a polygon blocks
    /// the sun (A10), else `exp(−optical depth)` (E7 with Δs).
    fn light_fraction(&self, p: Vec3, own: Option<usize>) -> f32 {
        if self.occluded(p, self.to_light) {
            return 0.0;
        }
        math::exp(-self.light_optical_depth(p, own))
    }
}

/// One sample position on a ray through a texel box (A11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MarchSample {
    /// Ray parameter of the sample.
    pub t: f32,
    /// The box.
    pub b: usize,
    /// Sample index within the box.
    pub k: u32,
    /// The segment length it stands for.
    pub ds: f32,
}

/// What one texel sample adds, before the compositing weight: the single
/// §2 shading path of `pine`, `needle-bundle` and the landscape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ShadedSample {
    /// Density ρ of the voxel.
    pub rho: f32,
    /// Optical depth of the segment, `γ·ρ·Δs`.
    pub sigma_ds: f32,
    /// Opacity `1 − e^{−γρΔs}` (A7).
    pub alpha: f32,
    /// The light fraction `I/I0` (E7, A10).
    pub frac: f32,
    /// `I0 · C · (frac · Ψd)` (E3, E6 without ρ: A7).
    pub diffuse: Vec3,
    /// `I0 · (frac · Ψs)` (E4; A13: the light's colour only).
    pub specular: Vec3,
    /// `Ia · C · Ka` (A8).
    pub ambient: Vec3,
}

impl Ctx<'_> {
    /// A11: the samples of every box whose bounds the segment `o + t·d`,
    /// `t ∈ [0, tmax]` crosses, `t_k = t0 + (k + ½)Δs` while `t_k < t1`,
    /// `Δs = step × ` the box's smallest voxel edge; in box order, then `k`.
    pub(crate) fn march(&self, o: Vec3, d: Vec3, tmax: f32, out: &mut Vec<MarchSample>) {
        for (b, t0, t1) in self.boxes_on(o, d, tmax) {
            let ds = self.ms.step * self.accel.box_edge[b];
            let mut k = 0u32;
            loop {
                let t = t0 + (k as f32 + 0.5) * ds;
                if t >= t1 {
                    break;
                }
                out.push(MarchSample { t, b, k, ds });
                k += 1;
            }
        }
    }

    /// Shade the sample `s` of a ray of direction `d` (E3, E4, E6 with the
    /// decisions A7–A13): `None` where the point is outside the box (A12)
    /// or its voxel is empty; `light(p, b)` gives the light fraction.
    pub(crate) fn shade(
        &self,
        s: &MarchSample,
        p: Vec3,
        d: Vec3,
        light: &dyn Fn(Vec3, usize) -> f32,
    ) -> Option<ShadedSample> {
        let scene = self.scene;
        let (v, ijk) = self.sample(s.b, p)?;
        if !(v.rho > 0.0) {
            return None;
        }
        let l = &scene.polygons.light;
        let i0 = l.sun_rgb();
        let ia = l.ambient_rgb();
        let bx = &scene.boxes[s.b];
        let grid = &scene.grids[bx.grid];
        let c = Vec3::from(grid.color);
        let sigma_ds = self.ms.gamma * v.rho * s.ds;
        let alpha = 1.0 - math::exp(-sigma_ds);
        let tan = t1_tangent(bx, grid.centre(ijk), v.t);
        let frac = light(p, s.b);
        let psi_d = e3_diffuse(v.kd, tan, self.to_light);
        let psi_s = e4_specular(v.ks, tan, self.to_light, d, grid.shininess);
        Some(ShadedSample {
            rho: v.rho,
            sigma_ds,
            alpha,
            frac,
            diffuse: i0 * c * (frac * psi_d),
            specular: i0 * (frac * psi_s),
            ambient: ia * c * v.ka,
        })
    }

    /// Every needle sample on the segment `o + t·d`, `t ∈ [0, tmax]`, as a V1
    /// sample (§2's weight `T_before·(1 − e^{−γρΔs})` is α-compositing with
    /// `α = 1 − e^{−γρΔs}`), its colour the sum of [`Ctx::shade`]'s
    /// diffuse, specular and ambient with the light fraction `light(p, box)`;
    /// box `b` becomes source `first_source + b`.
    pub(crate) fn samples(
        &self,
        o: Vec3,
        d: Vec3,
        tmax: f32,
        first_source: u32,
        light: &dyn Fn(Vec3, usize) -> f32,
        out: &mut Vec<crate::media::Sample>,
    ) {
        let mut marched = Vec::new();
        self.march(o, d, tmax, &mut marched);
        for s in &marched {
            if let Some(sh) = self.shade(s, o + d * s.t, d, light) {
                out.push(crate::media::Sample {
                    t: s.t,
                    cell: first_source + s.b as u32,
                    k: s.k,
                    alpha: sh.alpha,
                    color: sh.diffuse + sh.specular + sh.ambient,
                    level: 0,
                });
            }
        }
    }
}

/// One pixel's result.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelResult {
    /// The texel sums along the eye ray.
    pub sums: RaySums,
    /// Transparency E1 of the texels in front of the polygon (or the sky).
    pub transparency: f32,
    /// The polygon (or sky) colour behind the texels.
    pub polygon: Vec3,
}

impl PixelResult {
    /// The final colour: texel radiance plus transparency times what lies behind.
    pub fn color(&self) -> Vec3 {
        self.sums.diffuse
            + self.sums.specular
            + self.sums.ambient
            + self.polygon * self.transparency
    }
}

/// Trace one eye ray.
fn trace(ctx: &Ctx, o: Vec3, d: Vec3, eye_z: Vec3) -> PixelResult {
    let scene = ctx.scene;
    let hit = ctx.nearest_triangle(o, d);
    let t_hit = hit.map_or(f32::INFINITY, |h| h.t);
    // Gather every texel sample in front of the polygon.
    let mut samples: Vec<MarchSample> = Vec::new();
    ctx.march(o, d, t_hit, &mut samples);
    // Front to back; ties by box, then by order of making (V1's rule).
    samples.sort_by(|a, b| a.t.total_cmp(&b.t).then(a.b.cmp(&b.b)));
    let light = |p: Vec3, b: usize| ctx.light_fraction(p, Some(b));
    let mut sums = RaySums::default();
    let mut tau = 0.0f32; // optical depth before the current sample
    for s in &samples {
        let Some(sh) = ctx.shade(s, o + d * s.t, d, &light) else {
            continue;
        };
        // Exact for a segment of constant density: T_before·(1 − e^{−σΔs}).
        let w = math::exp(-tau) * sh.alpha;
        tau += sh.sigma_ds;
        sums.diffuse += sh.diffuse * w;
        sums.specular += sh.specular * w;
        sums.ambient += sh.ambient * w;
        sums.light_weighted += sh.rho * sh.frac;
        sums.rho_sum += sh.rho;
    }
    sums.optical_depth = tau;
    let polygon = match hit {
        None => scene.polygons.sky,
        Some(h) => {
            let frac = ctx.light_fraction(o + d * h.t, None);
            lit_polygon(&scene.polygons, eye_z, d, (h.index, h.u, h.v), frac)
        }
    };
    PixelResult {
        sums,
        transparency: math::exp(-tau),
        polygon,
    }
}

/// The colour of triangle `ti` at barycentrics `(u, v)` seen along `d`, by
/// GL 1.1 lighting (two-sided: the normal facing the eye) with the sun's
/// fraction `frac`, modulated by its texture.
pub(crate) fn lit_polygon(
    scene: &Scene,
    eye_z: Vec3,
    d: Vec3,
    (ti, u, v): (usize, f32, f32),
    frac: f32,
) -> Vec3 {
    let (n, uv) = scene.mesh.surface_at(ti, u, v);
    // Two-sided: the side facing the eye.
    let n = if n.dot(d) > 0.0 { -n } else { n };
    let tri = scene.mesh.triangles[ti];
    let surf = &scene.surfaces[tri.surface as usize];
    let c = GlLighting::new(eye_z, &scene.light).color_lit(n, &surf.material, frac);
    let tex = surf
        .texture
        .map_or(Vec4::ONE, |t| scene.textures[t].sample(uv.x, uv.y));
    Vec3::new(c.x * tex.x, c.y * tex.y, c.z * tex.z)
}

/// Render every pixel of a §2 scene; `progress(row)` after each row.
pub fn render(
    scene: &TexelScene,
    width: u32,
    height: u32,
    ms: MarchSettings,
    progress: &mut dyn FnMut(u32),
) -> Result<Vec<PixelResult>, Error> {
    scene.polygons.validate()?;
    if scene
        .boxes
        .iter()
        .any(|b| b.grid >= scene.grids.len() || !b.corners.iter().all(|c| c.is_finite()))
    {
        return Err(Error::Degenerate(String::from(
            "a texel box names a missing grid or has a non-finite corner",
        )));
    }
    if !(ms.gamma >= 0.0 && ms.gamma.is_finite() && ms.step > 0.0 && ms.shadow_step > 0.0) {
        return Err(Error::Degenerate(format!(
            "march settings out of range: {ms:?}"
        )));
    }
    let ctx = Ctx {
        scene,
        accel: Accel::new(scene, ms.bsp),
        ms,
        to_light: scene.polygons.light.to_light,
    };
    let cam: &Camera = &scene.polygons.camera;
    let eye_z = cam.eye_z();
    let rays = crate::scene::EyeRays::new(cam, width, height);
    let mut out = Vec::with_capacity((width * height) as usize);
    for row in 0..height {
        for col in 0..width {
            // Pixel centre, row 0 at the top (as every stored image).
            let d = rays.dir(col, row);
            out.push(trace(&ctx, cam.eye, d, eye_z));
        }
        progress(row);
    }
    Ok(out)
}

/// The BSP's node count for a scene (for the manifest).
pub fn bsp_nodes(scene: &TexelScene) -> usize {
    Accel::new(scene, true).bsp.map_or(0, |b| b.node_count())
}
