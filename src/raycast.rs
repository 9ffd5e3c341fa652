//! The ray layer shared by §1's exact shadows, §2's texels and needles and
//! §3's volumes: ray–triangle intersection, the [`Hit`] it gives, and the
//! one nearest-hit and one any-hit query over the BSP (R1) or over every
//! primitive.
//!
//! Sections depend on this layer and never on one another
//! (`spec/architecture.md`).

use crate::bsp::{Bsp, Visit};
use glam::Vec3;

/// Smallest ray parameter counted as a hit (metres), so a shadow ray leaving
/// a surface does not find that surface again (A10).
pub const RAY_T_MIN: f32 = 1e-4;

/// Möller–Trumbore, two-sided; `(t, u, v)` with `t > RAY_T_MIN`, the hit
/// point `a + (b − a)·u + (c − a)·v`.
pub fn ray_triangle(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<(f32, f32, f32)> {
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > RAY_T_MIN).then_some((t, u, v))
}

/// The nearest hit of a ray: its parameter, the primitive and the
/// primitive's own coordinates (barycentrics `u`, `v` for a triangle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter.
    pub t: f32,
    /// Primitive index.
    pub index: usize,
    /// First barycentric coordinate (0 for primitives without one).
    pub u: f32,
    /// Second barycentric coordinate (0 for primitives without one).
    pub v: f32,
}

/// Where a query finds the primitives a ray may meet: the BSP's leaves along
/// the ray, or every one of `n` primitives in index order (`bsp=off`).
#[derive(Clone, Copy)]
pub enum Candidates<'a> {
    /// The leaves of a BSP the ray passes, front to back.
    Bsp(&'a Bsp),
    /// Every primitive `0..n`.
    All(usize),
}

impl Candidates<'_> {
    /// The nearest hit: the smallest `(t, index)` among the primitives for
    /// which `hit(p)` gives `Some((t, u, v))`. Through a BSP the walk stops
    /// after the first leaf whose exit lies beyond the best `t` (no nearer
    /// hit can follow); the result is the same as testing every primitive.
    pub fn nearest(
        &self,
        o: Vec3,
        d: Vec3,
        hit: &mut impl FnMut(usize) -> Option<(f32, f32, f32)>,
    ) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut consider = |p: usize, best: &mut Option<Hit>| {
            if let Some((t, u, v)) = hit(p) {
                if best.is_none_or(|b| t < b.t || (t == b.t && p < b.index)) {
                    *best = Some(Hit { t, index: p, u, v });
                }
            }
        };
        match self {
            Candidates::Bsp(bsp) => bsp.traverse(o, d, 0.0, f32::INFINITY, &mut |prims, _, t1| {
                for &p in prims {
                    consider(p as usize, &mut best);
                }
                match best {
                    Some(b) if b.t <= t1 => Visit::Stop,
                    _ => Visit::Continue,
                }
            }),
            Candidates::All(n) => {
                for p in 0..*n {
                    consider(p, &mut best);
                }
            }
        }
        best
    }

    /// Whether any primitive on the ray is hit: `hit(p)` for the candidates
    /// in turn, stopping at the first `true`.
    pub fn any(&self, o: Vec3, d: Vec3, hit: &mut impl FnMut(usize) -> bool) -> bool {
        let mut found = false;
        self.each(o, d, f32::INFINITY, &mut |p| {
            found = hit(p);
            found
        });
        found
    }

    /// Every candidate on the segment `o + t·d`, `t ∈ [0, tmax]`, in the
    /// order found (a primitive in several leaves is visited once per leaf),
    /// until `f` returns `true`.
    pub fn each(&self, o: Vec3, d: Vec3, tmax: f32, f: &mut impl FnMut(usize) -> bool) {
        match self {
            Candidates::Bsp(bsp) => bsp.traverse(o, d, 0.0, tmax, &mut |prims, _, _| {
                for &p in prims {
                    if f(p as usize) {
                        return Visit::Stop;
                    }
                }
                Visit::Continue
            }),
            Candidates::All(n) => {
                for p in 0..*n {
                    if f(p) {
                        return;
                    }
                }
            }
        }
    }
}
