//! Paper R1 (§2), for shadow rays: every shadow ray toward the sun has the
//! same direction, so the primitives one may meet are those whose shadow
//! (their projection along that direction) covers the ray's origin. A
//! *light grid* is a 2-D grid over the plane perpendicular to the sun: each
//! cell lists, in index order and once, every primitive whose padded
//! footprint reaches into it. A shadow ray from `p` looks up the one cell
//! holding `p`'s projection; the caller then tests those primitives exactly
//! as it tests every primitive without acceleration, so the answers (any
//! hit; the set of boxes crossed, in index order) are the same bits as
//! testing every primitive (tested), like the BSP's.
//!
//! The footprint of a primitive is the 2-D bounding rectangle of its points
//! (a triangle's 3 vertices, a box's 8 corners) projected on the plane's
//! axes `u`, `v`, widened by [`LIGHT_GRID_PAD`] of the scene's largest
//! coordinate magnitude `M`: far more than the f32 rounding of a projection
//! and the drift of a ray whose direction is not exactly perpendicular to
//! the computed axes, both a few ulps of `M` (`spec/numerics.md`). A query
//! point farther out than [`LIGHT_GRID_REACH`]`·M` is not answered (the
//! caller uses the BSP), so that bound holds for every point answered.

use alloc::vec;
use alloc::vec::Vec;
use glam::Vec3;

/// Widening of every footprint: this fraction of the largest coordinate
/// magnitude of the primitives' points.
pub const LIGHT_GRID_PAD: f32 = 1e-4;
/// Query points with a coordinate magnitude above this multiple of the
/// primitives' largest are not answered by the grid.
pub const LIGHT_GRID_REACH: f32 = 4.0;
/// Cells of a light grid at most.
pub const LIGHT_GRID_MAX_CELLS: usize = 1 << 20;
/// A light grid cell's side as a fraction of the median footprint side
/// (before the doubling that keeps the cells under
/// [`LIGHT_GRID_MAX_CELLS`]): a shadow ray tests every primitive listed in
/// its cell, so smaller cells list fewer that it misses.
pub const LIGHT_GRID_CELL_FRACTION: f32 = 0.25;

/// A light grid over some primitives for one direction.
#[derive(Clone, Debug)]
pub struct LightGrid {
    u: Vec3,
    v: Vec3,
    lo: [f32; 2],
    inv_h: [f32; 2],
    n: [u32; 2],
    /// Cell `c`'s primitives are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
    /// Largest coordinate magnitude a query may have.
    reach: f32,
}

/// Two unit axes perpendicular to the unit direction `l`: `u = normalize(l ×
/// e)`, `e` the coordinate axis of `l`'s smallest component (ties: x, then
/// y, then z), and `v = l × u`.
pub fn plane_axes(l: Vec3) -> (Vec3, Vec3) {
    let a = l.abs();
    let e = if a.x <= a.y && a.x <= a.z {
        Vec3::X
    } else if a.y <= a.z {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let u = l.cross(e).normalize();
    (u, l.cross(u))
}

impl LightGrid {
    /// Build over primitives `0..n` for the unit direction `dir`;
    /// `points(i, f)` calls `f` with each point of primitive `i`. `None`
    /// when `dir` or a point is not finite, or there is nothing to grid.
    pub fn build(
        dir: Vec3,
        n: usize,
        points: impl Fn(usize, &mut dyn FnMut(Vec3)),
    ) -> Option<Self> {
        if n == 0 || !dir.is_finite() || dir.length_squared() == 0.0 {
            return None;
        }
        let (u, v) = plane_axes(dir);
        let mut m = 0.0f32;
        let mut finite = true;
        let mut rects: Vec<[f32; 4]> = Vec::with_capacity(n);
        for i in 0..n {
            let mut r = [
                f32::INFINITY,
                f32::INFINITY,
                f32::NEG_INFINITY,
                f32::NEG_INFINITY,
            ];
            points(i, &mut |p| {
                finite &= p.is_finite();
                m = m.max(p.abs().max_element());
                let (a, b) = (p.dot(u), p.dot(v));
                r = [r[0].min(a), r[1].min(b), r[2].max(a), r[3].max(b)];
            });
            rects.push(r);
        }
        if !finite || !(m > 0.0) {
            return None;
        }
        let pad = LIGHT_GRID_PAD * m;
        let mut lo = [f32::INFINITY; 2];
        let mut hi = [f32::NEG_INFINITY; 2];
        for r in rects.iter_mut() {
            *r = [r[0] - pad, r[1] - pad, r[2] + pad, r[3] + pad];
            lo = [lo[0].min(r[0]), lo[1].min(r[1])];
            hi = [hi[0].max(r[2]), hi[1].max(r[3])];
        }
        // Cell side: LIGHT_GRID_CELL_FRACTION of the median footprint side
        // (sorted by value), so a primitive covers a few cells; at most
        // LIGHT_GRID_MAX_CELLS cells.
        let mut sides: Vec<f32> = rects
            .iter()
            .map(|r| (r[2] - r[0]).max(r[3] - r[1]))
            .collect();
        sides.sort_by(f32::total_cmp);
        let ext = [hi[0] - lo[0], hi[1] - lo[1]];
        let mut h = sides[sides.len() / 2] * LIGHT_GRID_CELL_FRACTION;
        let count = |h: f32| {
            let c = |e: f32| ((e / h) as u64).clamp(1, 1 << 20);
            [c(ext[0]), c(ext[1])]
        };
        while count(h)[0] * count(h)[1] > LIGHT_GRID_MAX_CELLS as u64 {
            h *= 2.0;
        }
        let nn = count(h);
        let nc = [nn[0] as u32, nn[1] as u32];
        let mut g = LightGrid {
            u,
            v,
            lo,
            inv_h: [nc[0] as f32 / ext[0], nc[1] as f32 / ext[1]],
            n: nc,
            start: vec![0; (nc[0] * nc[1]) as usize + 1],
            items: Vec::new(),
            reach: LIGHT_GRID_REACH * m,
        };
        // Count, then fill (primitives in index order: each cell's list sorted).
        let range = |g: &LightGrid, r: &[f32; 4]| (g.cell_xy(r[0], r[1]), g.cell_xy(r[2], r[3]));
        for r in &rects {
            let ((x0, y0), (x1, y1)) = range(&g, r);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    g.start[(y * nc[0] + x) as usize + 1] += 1;
                }
            }
        }
        for c in 0..(nc[0] * nc[1]) as usize {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        g.items = vec![0; g.start[(nc[0] * nc[1]) as usize] as usize];
        for (i, r) in rects.iter().enumerate() {
            let ((x0, y0), (x1, y1)) = range(&g, r);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let c = (y * nc[0] + x) as usize;
                    g.items[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
        Some(g)
    }

    /// The cell of projected coordinates `(a, b)`, clamped to the grid
    /// (monotonic in each coordinate).
    fn cell_xy(&self, a: f32, b: f32) -> (u32, u32) {
        let c = |x: f32, k: usize| {
            let f = (x - self.lo[k]) * self.inv_h[k];
            if f >= 0.0 {
                (f as u32).min(self.n[k] - 1)
            } else {
                0
            }
        };
        (c(a, 0), c(b, 1))
    }

    /// The primitives a ray from `p` along the grid's direction may meet,
    /// in index order, each once (a superset of those it meets), or `None`
    /// when `p` is too far out (or not finite) for the grid to answer.
    pub fn candidates(&self, p: Vec3) -> Option<&[u32]> {
        if !p.is_finite() || !(p.abs().max_element() <= self.reach) {
            return None;
        }
        // Outside the grid, the clamped edge cell: a superset of nothing.
        let (x, y) = self.cell_xy(p.dot(self.u), p.dot(self.v));
        let c = (y * self.n[0] + x) as usize;
        Some(&self.items[self.start[c] as usize..self.start[c + 1] as usize])
    }

    /// Cells per axis (for tests and the manifest).
    pub fn cells(&self) -> [u32; 2] {
        self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_axes_are_orthonormal_to_the_direction() {
        for l in [
            Vec3::Z,
            Vec3::new(0.3, 0.8, 0.52).normalize(),
            Vec3::new(-1.0, 0.0, 0.0),
        ] {
            let (u, v) = plane_axes(l);
            assert!(u.dot(l).abs() < 1e-6 && v.dot(l).abs() < 1e-6 && u.dot(v).abs() < 1e-6);
            assert!((u.length() - 1.0).abs() < 1e-6 && (v.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_point_below_a_square_finds_it_and_a_point_beside_it_does_not() {
        // Sun straight up; primitive 0 a unit square at z = 5 over [0,1]²,
        // primitive 1 a square over [10,11]² (so the grid has some extent).
        let sq = |x0: f32| [Vec3::new(x0, 0.0, 5.0), Vec3::new(x0 + 1.0, 1.0, 5.0)];
        let prims = [sq(0.0), sq(10.0)];
        let g = LightGrid::build(Vec3::Z, 2, |i, f| prims[i].iter().for_each(|p| f(*p))).unwrap();
        assert_eq!(g.candidates(Vec3::new(0.5, 0.5, 0.0)), Some(&[0u32][..]));
        assert_eq!(g.candidates(Vec3::new(10.5, 0.5, -3.0)), Some(&[1u32][..]));
        assert_eq!(g.candidates(Vec3::new(5.0, 0.5, 0.0)), Some(&[][..]));
        // Too far out (reach 4 × 11): not answered.
        assert_eq!(g.candidates(Vec3::new(0.5, 0.5, 100.0)), None);
        assert_eq!(g.candidates(Vec3::new(f32::NAN, 0.5, 0.0)), None);
    }
}
