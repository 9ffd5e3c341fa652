//! The light cache (setting `light-cache`): E7's texel transmittance
//! `exp(−γ Σ ρ Δs_l)` toward the sun, computed at fixed points of every
//! texel box and interpolated, instead of marching a shadow ray from every
//! shaded sample. Off by default (`light-cache=0`: the literal E7 at every
//! sample, the same bits as without the cache).
//!
//! The rules, for a port, are in `spec/section2.md` ("The light cache"):
//!
//! - with `N` = `light-cache` points per box edge, every box has `N³`
//!   points, point `(i, j, k)` at texel coordinates
//!   `((i + ½)/N, (j + ½)/N, (k + ½)/N)` ([`LIGHT_CACHE_OFFSET`] = ½), mapped
//!   to the world by `world_from_texel`; with `N` = the grid's voxels per
//!   edge the points are the voxel centres;
//! - a point's value is `expf(−(γ·Σ))` of [`Ctx::light_optical_depth`] from
//!   the point with its own box `b` (A10: from the point through the rest of
//!   the box, whole crossings of the others), polygons not tested;
//! - a point is computed on its first use and kept (memoised): its value
//!   does not depend on which sample asked first, so the image does not
//!   depend on the order of the pixels;
//! - a shaded sample of box `b` at `p` is lit 0 when a polygon blocks the sun
//!   (the per-sample test of A10, not cached), else by the trilinear blend of
//!   the 8 points around its texel coordinates `q = texel_from_world(p)`,
//!   clamped to the outermost points within half a spacing of the faces;
//! - polygon points (own box none) keep the literal E7.

use super::Ctx;
use crate::math;
use alloc::vec::Vec;
use glam::Vec3;

/// Where a box's cache points sit within their cell: point `i` of `N` along
/// an axis is at texel coordinate `(i + LIGHT_CACHE_OFFSET)/N` (the cell
/// centres). The lookup's continuous index `q·N − LIGHT_CACHE_OFFSET` is
/// clamped to `[0, N − 1]`: within half a spacing of a face a sample takes
/// the outermost points' value along that axis (clamp to edge).
pub const LIGHT_CACHE_OFFSET: f32 = 0.5;

/// The largest `light-cache` (points per box edge): a box keeps up to `N³`
/// values of 4 bytes, allocated when the box is first used (`pine`, 493
/// boxes: at most 0.1 MiB at 4, 8 MiB at 16, 63 MiB at 32).
pub const MAX_LIGHT_CACHE: u32 = 32;

/// A value not yet computed (every value lies in `[0, 1]`).
const UNSET: f32 = -1.0;

/// The memoised cache points of every box, each box's allocated on its
/// first use ([`Ctx::sample_light`]).
#[derive(Default)]
pub(crate) struct LightCache {
    /// Per box, its `N_u·N_v·N_w` values, `u` fastest, then `v`, then `w`
    /// ([`UNSET`] until computed); empty until the box is first used.
    values: core::cell::RefCell<Vec<Vec<f32>>>,
}

/// The cache's lookup along one axis of `n` points at texel coordinate `x`:
/// the lower point `i`, the weight `f` of point `i + 1` (`φ = x·n − ½`
/// clamped to `[0, n − 1]`, `i = min(trunc(φ), n − 2)`, `f = φ − i`; `n = 1`
/// gives `(0, 0)`).
pub fn light_cache_axis(x: f32, n: u32) -> (u32, f32) {
    if n < 2 {
        return (0, 0.0);
    }
    let phi = (x * n as f32 - LIGHT_CACHE_OFFSET).clamp(0.0, (n - 1) as f32);
    let i = (phi as u32).min(n - 2);
    (i, phi - i as f32)
}

impl Ctx<'_> {
    /// Cache points per axis of box `b` (`light-cache` along every axis).
    fn cache_points(&self, _b: usize) -> [u32; 3] {
        [self.ms.light_cache; 3]
    }

    /// The texel transmittance toward the sun at cache point `ijk` of box
    /// `b` (computed now, or kept from its first use).
    fn cache_point(&self, b: usize, n: [u32; 3], ijk: [u32; 3]) -> f32 {
        let idx = ((ijk[2] * n[1] + ijk[1]) * n[0] + ijk[0]) as usize;
        {
            let mut all = self.light_cache.values.borrow_mut();
            if all.len() != self.scene.boxes.len() {
                all.resize(self.scene.boxes.len(), Vec::new());
            }
            let v = &mut all[b];
            if v.is_empty() {
                v.resize((n[0] * n[1] * n[2]) as usize, UNSET);
            }
            if v[idx] != UNSET {
                return v[idx];
            }
        }
        let q = Vec3::new(
            (ijk[0] as f32 + LIGHT_CACHE_OFFSET) / n[0] as f32,
            (ijk[1] as f32 + LIGHT_CACHE_OFFSET) / n[1] as f32,
            (ijk[2] as f32 + LIGHT_CACHE_OFFSET) / n[2] as f32,
        );
        let p = self.scene.boxes[b].world_from_texel(q);
        let t = math::exp(-self.light_optical_depth(p, Some(b)));
        self.light_cache.values.borrow_mut()[b][idx] = t;
        t
    }

    /// The cached texel transmittance of box `b` at texel coordinates `q`:
    /// the trilinear blend of the 8 cache points around it
    /// ([`light_cache_axis`] per axis), summed from 0 over `dz`, then `dy`,
    /// then `dx` (innermost) as `T + ((w_x·w_y)·w_z)·value`; a term of
    /// weight 0 is left out (its point is not computed; the sum is the
    /// same). `light-cache` must be at least 1.
    pub fn cached_transmittance(&self, b: usize, q: Vec3) -> f32 {
        let n = self.cache_points(b);
        let (ix, fx) = light_cache_axis(q.x, n[0]);
        let (iy, fy) = light_cache_axis(q.y, n[1]);
        let (iz, fz) = light_cache_axis(q.z, n[2]);
        let w = |d: u32, f: f32| if d == 1 { f } else { 1.0 - f };
        let mut t = 0.0;
        for dz in 0..2u32 {
            for dy in 0..2u32 {
                for dx in 0..2u32 {
                    let wt = (w(dx, fx) * w(dy, fy)) * w(dz, fz);
                    if wt == 0.0 {
                        continue;
                    }
                    // Within 0..N: i ≤ N − 2, and with N = 1 the term of
                    // d = 1 has weight f = 0 and was left out.
                    t += wt * self.cache_point(b, n, [ix + dx, iy + dy, iz + dz]);
                }
            }
        }
        t
    }

    /// E7's texel part toward the sun from `p` of box `own`: the cached
    /// transmittance when `light-cache` is on and `p` is a sample of a box,
    /// else the literal `expf(−`[`Ctx::light_optical_depth`]`)`. Polygons
    /// are not tested here. The landscape's texel samples (its conifers and
    /// its grass) are lit by this.
    pub fn texel_transmittance(&self, p: Vec3, own: Option<usize>) -> f32 {
        if let (Some(b), true) = (own, self.ms.light_cache > 0) {
            if let Some(q) = self.scene.boxes[b].texel_from_world_with(&self.accel.newton[b], p) {
                return self.cached_transmittance(b, q);
            }
        }
        math::exp(-self.light_optical_depth(p, own))
    }

    /// The light fraction `I/I0` of a shaded sample of box `b` at `p`: the
    /// literal E7 (`Ctx::light_fraction`) with `light-cache=0`; with the
    /// cache, 0 where a polygon blocks the sun (tested per sample, A10), else
    /// the cached transmittance ([`Ctx::texel_transmittance`]).
    pub fn sample_light(&self, p: Vec3, b: usize) -> f32 {
        if self.ms.light_cache == 0 {
            return self.light_fraction(p, Some(b));
        }
        if self.occluded(p) {
            return 0.0;
        }
        self.texel_transmittance(p, Some(b))
    }
}
