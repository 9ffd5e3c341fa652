//! Paper R1 (§2): the scene is partitioned by a BSP to accelerate ray tracing.
//!
//! A kd-tree (axis-aligned BSP) over primitives given by their bounding
//! boxes (triangles and texel boxes alike). Build (deterministic):
//! a node holding more than [`LEAF_SIZE`] primitives, at depth below
//! [`MAX_DEPTH`], is split at the plane of least surface-area cost among
//! [`SAH_BINS`]` − 1` evenly spaced planes per axis (`sah_plane`), if that
//! cost is below the leaf's; a primitive goes to every side its box (padded
//! by [`BOX_PAD`] of the scene's size) touches. A split that leaves both
//! sides with every primitive makes a leaf. Traversal visits every leaf the ray segment passes,
//! front to back; callers make their answers independent of the visiting
//! order (nearest hit by smallest `(t, index)`, sets sorted by index), so an
//! image is bit-identical with and without the tree (tested).

use alloc::vec::Vec;
use glam::Vec3;

/// Most primitives in a leaf.
pub const LEAF_SIZE: usize = 4;
/// Deepest node.
pub const MAX_DEPTH: u32 = 24;
/// Padding of primitive boxes when they are sorted into nodes, as a fraction
/// of the root's largest extent, so that rounding at a split plane never
/// loses a primitive from a side it touches.
pub const BOX_PAD: f32 = 1e-5;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub lo: Vec3,
    /// Maximum corner.
    pub hi: Vec3,
}

impl Aabb {
    /// The empty box (grows from nothing).
    pub const EMPTY: Aabb = Aabb {
        lo: Vec3::splat(f32::INFINITY),
        hi: Vec3::splat(f32::NEG_INFINITY),
    };

    /// The box of some points.
    pub fn of(points: &[Vec3]) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.lo = b.lo.min(*p);
            b.hi = b.hi.max(*p);
        }
        b
    }

    /// The box of triangle `t` of `mesh`.
    pub fn of_triangle(mesh: &crate::scene::Mesh, t: &crate::scene::Triangle) -> Aabb {
        Aabb::of(&t.v.map(|v| mesh.positions[v as usize]))
    }

    /// The boxes of every triangle of `mesh`, in index order (a BSP's first
    /// primitives).
    pub fn of_triangles(mesh: &crate::scene::Mesh) -> Vec<Aabb> {
        mesh.triangles
            .iter()
            .map(|t| Aabb::of_triangle(mesh, t))
            .collect()
    }

    /// The union of two boxes.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    /// Slab test: the parameter interval `[t0, t1]` of `o + t·d` inside the
    /// box, intersected with `[tmin, tmax]`, or `None`. `inv_d` is `1/d`
    /// per component (±∞ for a zero component).
    pub fn clip_ray(&self, o: Vec3, inv_d: Vec3, tmin: f32, tmax: f32) -> Option<(f32, f32)> {
        let mut t0 = tmin;
        let mut t1 = tmax;
        for k in 0..3 {
            let (lo, hi, ok, ik) = (self.lo[k], self.hi[k], o[k], inv_d[k]);
            if ik.is_infinite() {
                // Ray parallel to the slab: inside or never.
                if ok < lo || ok > hi {
                    return None;
                }
                continue;
            }
            let (mut a, mut b) = ((lo - ok) * ik, (hi - ok) * ik);
            if a > b {
                core::mem::swap(&mut a, &mut b);
            }
            t0 = t0.max(a);
            t1 = t1.min(b);
            if t0 > t1 {
                return None;
            }
        }
        Some((t0, t1))
    }
}

#[derive(Clone, Copy, Debug)]
enum Node {
    Leaf {
        start: u32,
        count: u32,
    },
    Inner {
        axis: u8,
        split: f32,
        left: u32,
        right: u32,
    },
}

/// Evenly spaced candidate planes per axis of a node are the `SAH_BINS − 1`
/// inner boundaries of this many bins.
pub const SAH_BINS: usize = 32;
/// Surface-area cost of stepping through an inner node, relative to
/// [`SAH_INTERSECT_COST`].
pub const SAH_TRAVERSAL_COST: f32 = 1.0;
/// Surface-area cost of testing one primitive.
pub const SAH_INTERSECT_COST: f32 = 2.0;
/// A side with no primitive has its cost lowered by this fraction (empty
/// space cut off early).
pub const SAH_EMPTY_BONUS: f32 = 0.5;

/// Surface area of a box (half of it: only ratios are used).
fn half_area(b: &Aabb) -> f32 {
    let e = (b.hi - b.lo).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// The surface-area heuristic's best plane for a node of `prims` in
/// `bounds` (primitive boxes `boxes`), as `(axis, position)`, or `None`
/// when no plane costs less than a leaf. A primitive counts on the left of
/// plane `k` when its box starts in a bin below `k`, on the right when it
/// ends in bin `k` or above (so a box across the plane counts on both).
fn sah_plane(prims: &[u32], bounds: Aabb, boxes: &[Aabb]) -> Option<(usize, f32)> {
    let n = prims.len();
    let total = half_area(&bounds);
    if !(total > 0.0) || !total.is_finite() {
        return None;
    }
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        let (lo, ext) = (bounds.lo[axis], bounds.hi[axis] - bounds.lo[axis]);
        if !(ext > 0.0) {
            continue;
        }
        let scale = SAH_BINS as f32 / ext;
        let bin = |x: f32| {
            let f = (x - lo) * scale;
            if f >= 0.0 {
                (f as usize).min(SAH_BINS - 1)
            } else {
                0
            }
        };
        let mut starts = [0u32; SAH_BINS];
        let mut ends = [0u32; SAH_BINS];
        for &i in prims {
            let b = &boxes[i as usize];
            starts[bin(b.lo[axis])] += 1;
            ends[bin(b.hi[axis])] += 1;
        }
        let mut right_after = [0u32; SAH_BINS + 1];
        for k in (0..SAH_BINS).rev() {
            right_after[k] = right_after[k + 1] + ends[k];
        }
        let mut nl = 0u32;
        for k in 1..SAH_BINS {
            nl += starts[k - 1];
            let nr = right_after[k];
            let plane = lo + ext * (k as f32 / SAH_BINS as f32);
            let (mut lb, mut rb) = (bounds, bounds);
            lb.hi[axis] = plane;
            rb.lo[axis] = plane;
            let bonus = if nl == 0 || nr == 0 {
                1.0 - SAH_EMPTY_BONUS
            } else {
                1.0
            };
            let cost = SAH_TRAVERSAL_COST
                + SAH_INTERSECT_COST
                    * bonus
                    * (half_area(&lb) * nl as f32 + half_area(&rb) * nr as f32)
                    / total;
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, axis, plane));
            }
        }
    }
    let (cost, axis, plane) = best?;
    (cost < SAH_INTERSECT_COST * n as f32).then_some((axis, plane))
}

/// A kd-tree over primitive boxes.
#[derive(Clone, Debug)]
pub struct Bsp {
    nodes: Vec<Node>,
    items: Vec<u32>,
    root: Aabb,
}

/// What a leaf visitor tells the traversal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visit {
    /// Go on to the next leaf.
    Continue,
    /// Stop the traversal.
    Stop,
}

impl Bsp {
    /// Build over `boxes` (primitive `i` has box `boxes[i]`).
    pub fn build(boxes: &[Aabb]) -> Bsp {
        let root = boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
        let size = (root.hi - root.lo).max_element();
        let pad = if size.is_finite() {
            size * BOX_PAD
        } else {
            0.0
        };
        let padded: Vec<Aabb> = boxes
            .iter()
            .map(|b| Aabb {
                lo: b.lo - Vec3::splat(pad),
                hi: b.hi + Vec3::splat(pad),
            })
            .collect();
        let mut bsp = Bsp {
            nodes: Vec::new(),
            items: Vec::new(),
            root,
        };
        let all: Vec<u32> = (0..boxes.len() as u32).collect();
        bsp.nodes.push(Node::Leaf { start: 0, count: 0 });
        bsp.split(0, all, root, &padded, 0);
        bsp
    }

    fn split(&mut self, node: usize, prims: Vec<u32>, bounds: Aabb, boxes: &[Aabb], depth: u32) {
        let n = prims.len();
        let ext = bounds.hi - bounds.lo;
        let make_leaf = |bsp: &mut Bsp, prims: Vec<u32>| {
            let start = bsp.items.len() as u32;
            bsp.items.extend_from_slice(&prims);
            bsp.nodes[node] = Node::Leaf {
                start,
                count: prims.len() as u32,
            };
        };
        if n <= LEAF_SIZE || depth >= MAX_DEPTH || !ext.is_finite() {
            return make_leaf(self, prims);
        }
        // The plane of least surface-area cost among SAH_BINS − 1 evenly
        // spaced planes per axis (x, then y, then z; the first least wins).
        let Some((axis, split)) = sah_plane(&prims, bounds, boxes) else {
            return make_leaf(self, prims);
        };
        let left: Vec<u32> = prims
            .iter()
            .copied()
            .filter(|&i| boxes[i as usize].lo[axis] <= split)
            .collect();
        let right: Vec<u32> = prims
            .iter()
            .copied()
            .filter(|&i| boxes[i as usize].hi[axis] >= split)
            .collect();
        if left.len() == n && right.len() == n {
            return make_leaf(self, prims);
        }
        let (mut lb, mut rb) = (bounds, bounds);
        lb.hi[axis] = split;
        rb.lo[axis] = split;
        let l = self.nodes.len();
        self.nodes.push(Node::Leaf { start: 0, count: 0 });
        let r = self.nodes.len();
        self.nodes.push(Node::Leaf { start: 0, count: 0 });
        self.nodes[node] = Node::Inner {
            axis: axis as u8,
            split,
            left: l as u32,
            right: r as u32,
        };
        self.split(l, left, lb, boxes, depth + 1);
        self.split(r, right, rb, boxes, depth + 1);
    }

    /// Number of nodes (for the manifest and tests).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Visit, front to back, every leaf the segment `o + t·d`, `t ∈ [tmin, tmax]`,
    /// passes through: `visit(primitives, t_enter, t_exit)`. A primitive lying in
    /// several leaves is reported once per leaf.
    pub fn traverse(
        &self,
        o: Vec3,
        d: Vec3,
        tmin: f32,
        tmax: f32,
        visit: &mut impl FnMut(&[u32], f32, f32) -> Visit,
    ) {
        let inv_d = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let Some((t0, t1)) = self.root.clip_ray(o, inv_d, tmin, tmax) else {
            return;
        };
        // A node's children are pushed at most one level deeper than it was
        // popped, and at most two: the stack never holds more than the
        // depth + 2 entries.
        let mut stack = [(0u32, 0.0f32, 0.0f32); MAX_DEPTH as usize + 2];
        stack[0] = (0, t0, t1);
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let (node, t0, t1) = stack[len];
            if t0 > t1 {
                continue;
            }
            match self.nodes[node as usize] {
                Node::Leaf { start, count } => {
                    let prims = &self.items[start as usize..(start + count) as usize];
                    if visit(prims, t0, t1) == Visit::Stop {
                        return;
                    }
                }
                Node::Inner {
                    axis,
                    split,
                    left,
                    right,
                } => {
                    let a = axis as usize;
                    let (oa, da) = (o[a], d[a]);
                    let below = oa < split || (oa == split && da <= 0.0);
                    let (near, far) = if below { (left, right) } else { (right, left) };
                    let mut push = |e: (u32, f32, f32)| {
                        stack[len] = e;
                        len += 1;
                    };
                    if da == 0.0 {
                        push((near, t0, t1));
                        continue;
                    }
                    let ts = (split - oa) * inv_d[a];
                    // ts ≤ 0: the plane is behind (or at) the origin, so the
                    // ray stays on the side it is heading into.
                    if ts > t1 || ts <= 0.0 {
                        push((near, t0, t1));
                    } else if ts < t0 {
                        push((far, t0, t1));
                    } else {
                        // Far first on the stack, so near is visited first.
                        push((far, ts, t1));
                        push((near, t0, ts));
                    }
                }
            }
        }
    }
}
