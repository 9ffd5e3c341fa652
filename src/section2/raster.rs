//! Needles rasterised into texels (§2.1): needle bundles, coverage, mean
//! tangents and materials per voxel.

use super::{TexelGrid, Voxel};
use crate::math;
use crate::rng::Pcg32;
use alloc::vec::Vec;
use glam::Vec3;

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
