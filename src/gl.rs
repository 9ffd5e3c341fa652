//! A software pipeline with OpenGL 1.x semantics, for §1 ("based on OpenGL").
//!
//! No OpenGL library is used. This module is the part of GL 1.1 that the
//! paper's five steps need, with every choice an implementation may make
//! written down (`spec/decisions.md`, "rasterizer"):
//!
//! - clipping against the six planes of the clip volume `-w ≤ x, y, z ≤ w`
//!   (GL 1.1 §2.11), attributes interpolated linearly in clip space;
//! - the viewport transform `x_w = (x/w + 1)·W/2`, `y_w = (y/w + 1)·H/2`,
//!   `z_w = (z/w + 1)/2` (glDepthRange(0, 1)), window origin bottom-left;
//! - window coordinates snapped to [`SUBPIXEL_BITS`] bits of sub-pixel
//!   precision (rounded half away from zero); edge functions evaluated
//!   exactly in `i64`; barycentrics `λ_i = E_i · (1/A)` in f64;
//! - a fragment for pixel `(x, y)` when its centre `(x + ½, y + ½)` is inside
//!   the triangle; a centre exactly on an edge belongs to the triangle for
//!   which that edge is a *left* or *bottom* edge (y up), which is the
//!   "top-left" rule in image rows, so triangles sharing an edge produce each
//!   fragment exactly once;
//! - facing from the sign of the window-space area (counter-clockwise is
//!   front, glFrontFace(GL_CCW)); no culling;
//! - window depth `Σ λ_i z_i` interpolated linearly in screen space, every
//!   other attribute perspective-correct (GL 1.1 eq. 3.4) as
//!   `(Σ q_i a_i) · (1 / Σ q_i)` with `q_i = λ_i / w_i`, in f64;
//! - depth test `GL_LESS` against a buffer cleared to 1.

use glam::Vec4;

/// Bits of sub-pixel precision of snapped window coordinates (1/256 pixel).
pub const SUBPIXEL_BITS: u32 = 8;
/// `2^SUBPIXEL_BITS`: fixed-point units per pixel.
pub const SUBPIXEL_SCALE: i64 = 1 << SUBPIXEL_BITS;
/// Largest viewport side the fixed-point edge functions are proven for:
/// coordinates up to 2^14 pixels · 2^8 sub-pixels give products below 2^45.
pub const MAX_VIEWPORT_SIDE: u32 = 16_384;
/// Value the depth buffer is cleared to (glClearDepth(1)).
pub const DEPTH_CLEAR: f32 = 1.0;

/// A vertex after the vertex stage: clip-space position and `N` varyings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex<const N: usize> {
    /// Clip coordinates `(x, y, z, w)`.
    pub clip: Vec4,
    /// Attributes to interpolate (perspective-correct).
    pub varyings: [f32; N],
}

/// The viewport: a window of `width × height` pixels with origin bottom-left.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Viewport {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// Window coordinates of a clip-space point: `(x_w, y_w, z_w)`.
///
/// GL 1.1 §2.10.1: perspective division (as multiplication by `1/w`, in f64)
/// then the viewport transform with glDepthRange(0, 1). Used by the rasterizer and by every lookup into a
/// buffer, so the two agree to the bit.
///
/// For `w = 1` (a parallel projection's points) `1/w` is 1 and each product
/// by it is exact, so the division is skipped: the same values.
pub fn window_from_clip(clip: Vec4, vp: Viewport) -> (f64, f64, f64) {
    window_and_inv_w(clip, vp).0
}

/// [`window_from_clip`] and the `1/w` it multiplied by (1 for `w = 1`).
#[inline(always)]
fn window_and_inv_w(clip: Vec4, vp: Viewport) -> ((f64, f64, f64), f64) {
    let ((xn, yn, zn), inv_w) = if clip.w == 1.0 {
        ((clip.x as f64, clip.y as f64, clip.z as f64), 1.0)
    } else {
        let inv_w = 1.0 / clip.w as f64;
        (
            (
                clip.x as f64 * inv_w,
                clip.y as f64 * inv_w,
                clip.z as f64 * inv_w,
            ),
            inv_w,
        )
    };
    (
        (
            (xn + 1.0) * 0.5 * vp.width as f64,
            (yn + 1.0) * 0.5 * vp.height as f64,
            (zn + 1.0) * 0.5,
        ),
        inv_w,
    )
}

/// One fragment produced by [`rasterize`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment<const N: usize> {
    /// Pixel column, 0 at the left.
    pub x: u32,
    /// Pixel row in window coordinates, 0 at the **bottom** (GL).
    pub y: u32,
    /// Window depth in `[0, 1]`, interpolated linearly in screen space.
    pub depth: f32,
    /// Perspective-correct varyings.
    pub varyings: [f32; N],
    /// True when the triangle is counter-clockwise in window space.
    pub front_facing: bool,
}

/// The rectangle of window pixels fragments may be produced in (glScissor):
/// columns `x0..x1`, rows `y0..y1` (window rows, 0 at the bottom; ends
/// excluded). A
/// fragment outside it is not produced; the others are produced with exactly
/// the arithmetic of an unscissored scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scissor {
    /// First column.
    pub x0: u32,
    /// One past the last column.
    pub x1: u32,
    /// First window row.
    pub y0: u32,
    /// One past the last window row.
    pub y1: u32,
}

impl Scissor {
    /// The whole viewport (no scissoring).
    pub fn full(vp: Viewport) -> Self {
        Scissor {
            x0: 0,
            x1: vp.width,
            y0: 0,
            y1: vp.height,
        }
    }
}

/// A fragment whose varyings are interpolated when asked for (the same
/// arithmetic, and so the same bits, as [`Fragment::varyings`]): a pass can
/// test depth first and interpolate only what a surviving fragment needs.
#[derive(Clone, Copy)]
pub struct LazyFragment<'a, const N: usize> {
    /// Pixel column, 0 at the left.
    pub x: u32,
    /// Pixel row in window coordinates, 0 at the **bottom** (GL).
    pub y: u32,
    /// Window depth in `[0, 1]`, interpolated linearly in screen space.
    pub depth: f32,
    /// True when the polygon is counter-clockwise in window space.
    pub front_facing: bool,
    l: [f64; 3],
    inv_w: [f64; 3],
    corners: [&'a [f32; N]; 3],
}

/// The perspective-correct weights of one fragment, from
/// [`LazyFragment::interpolator`]: `q_i = λ_i / w_i` and `1 / Σ q_i`.
#[derive(Clone, Copy)]
pub struct Interpolator<'a, const N: usize> {
    q: [f64; 3],
    inv_qs: f64,
    corners: [&'a [f32; N]; 3],
}

impl<const N: usize> Interpolator<'_, N> {
    /// Varying `k`, perspective-correct: `(Σ q_i a_i) · (1 / Σ q_i)` in f64.
    #[inline(always)]
    pub fn varying(&self, k: usize) -> f32 {
        let [a, b, c] = self.corners;
        ((self.q[0] * a[k] as f64 + self.q[1] * b[k] as f64 + self.q[2] * c[k] as f64)
            * self.inv_qs) as f32
    }

    /// Every varying.
    #[inline(always)]
    pub fn varyings(&self) -> [f32; N] {
        let mut v = [0.0f32; N];
        for (k, x) in v.iter_mut().enumerate() {
            *x = self.varying(k);
        }
        v
    }
}

impl<'a, const N: usize> LazyFragment<'a, N> {
    /// The fragment's interpolation weights (computed on each call, the
    /// same bits every time).
    #[inline(always)]
    pub fn interpolator(&self) -> Interpolator<'a, N> {
        let q0 = self.l[0] * self.inv_w[0];
        let q1 = self.l[1] * self.inv_w[1];
        let q2 = self.l[2] * self.inv_w[2];
        Interpolator {
            q: [q0, q1, q2],
            inv_qs: 1.0 / (q0 + q1 + q2),
            corners: self.corners,
        }
    }

    /// The fragment with its varyings.
    #[inline(always)]
    pub fn fragment(&self) -> Fragment<N> {
        Fragment {
            x: self.x,
            y: self.y,
            depth: self.depth,
            varyings: self.interpolator().varyings(),
            front_facing: self.front_facing,
        }
    }
}

/// Signed distance of a clip-space point to clip plane `k` (inside when ≥ 0).
fn plane_distance(p: Vec4, k: usize) -> f32 {
    match k {
        0 => p.w + p.x,
        1 => p.w - p.x,
        2 => p.w + p.y,
        3 => p.w - p.y,
        4 => p.w + p.z,
        _ => p.w - p.z,
    }
}

fn lerp_vertex<const N: usize>(a: &ClipVertex<N>, b: &ClipVertex<N>, t: f32) -> ClipVertex<N> {
    let mut varyings = [0.0; N];
    for (i, v) in varyings.iter_mut().enumerate() {
        *v = a.varyings[i] + (b.varyings[i] - a.varyings[i]) * t;
    }
    ClipVertex {
        clip: a.clip + (b.clip - a.clip) * t,
        varyings,
    }
}

/// Maximum vertices of a triangle clipped by six planes (3 + 6).
pub const MAX_CLIPPED_VERTICES: usize = 9;

/// Clip a triangle against the six planes of the clip volume (Sutherland–Hodgman).
///
/// Returns the vertices of the convex clipped polygon in order (0 to 9 of
/// them). A vertex on a plane (distance exactly 0) is inside. Attributes of
/// new vertices are interpolated linearly in clip space at
/// `t = d_a / (d_a − d_b)`.
pub fn clip_triangle<const N: usize>(
    tri: &[ClipVertex<N>; 3],
) -> ([ClipVertex<N>; MAX_CLIPPED_VERTICES], usize) {
    let mut buf = [tri[0]; MAX_CLIPPED_VERTICES];
    let mut len = 3;
    buf[1] = tri[1];
    buf[2] = tri[2];
    for k in 0..6 {
        let input = buf;
        let n = len;
        len = 0;
        for i in 0..n {
            let a = &input[i];
            let b = &input[(i + 1) % n];
            let da = plane_distance(a.clip, k);
            let db = plane_distance(b.clip, k);
            if da >= 0.0 {
                buf[len] = *a;
                len += 1;
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                buf[len] = lerp_vertex(a, b, t);
                len += 1;
            }
        }
        if len == 0 {
            break;
        }
    }
    (buf, len)
}

/// A vertex in window space: snapped position, window depth and `1/w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projected {
    /// Snapped x in 1/`SUBPIXEL_SCALE` pixel units.
    pub fx: i64,
    /// Snapped y in 1/`SUBPIXEL_SCALE` pixel units.
    pub fy: i64,
    /// Window depth.
    pub z: f64,
    /// `1 / w_clip`, for perspective-correct interpolation.
    pub inv_w: f64,
}

/// Project a clip-space vertex: [`window_from_clip`], [`snap`], `1/w`.
pub fn project(clip: Vec4, vp: Viewport) -> Projected {
    let ((x, y, z), inv_w) = window_and_inv_w(clip, vp);
    Projected {
        fx: snap(x),
        fy: snap(y),
        z,
        inv_w,
    }
}

/// A window-space vertex ready for scan conversion.
#[derive(Clone, Copy)]
struct WinVertex<const N: usize> {
    p: Projected,
    varyings: [f32; N],
}

/// Snap a window coordinate to the fixed-point grid (round half away from zero).
pub fn snap(coord: f64) -> i64 {
    crate::math::round_to_i64(coord * SUBPIXEL_SCALE as f64)
}

/// Edge function of the directed edge `a → b` at point `p` (twice the signed
/// area of `a, b, p`; positive when `p` is to the left, y up).
pub fn edge_function(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// The tie rule: does a counter-clockwise triangle own its directed edge
/// `a → b` (a sample exactly on it is inside)? Left edges (going down) and
/// bottom edges (horizontal, going right) are owned. For any edge exactly one
/// of `a → b` and `b → a` is owned.
pub fn owns_edge(dx: i64, dy: i64) -> bool {
    dy < 0 || (dy == 0 && dx > 0)
}

/// True when `p` is inside all six clip planes with `w > 0`: such a vertex
/// needs no clipping, and a triangle of three such vertices may be drawn by
/// [`rasterize_projected`].
///
/// Written as `w − |x| ≥ 0` per axis, which is both of its planes: with
/// `w > 0`, for `x ≥ 0` (and `−0`) `w + x ≥ 0` always holds and `w − |x|`
/// is `w − x`; for `x < 0` `w − x ≥ 0` always holds and `w − |x|` is
/// `w + x`, the same rounding; a NaN fails both ways (tested, with
/// infinities).
#[inline(always)]
pub fn inside_clip_volume(p: Vec4) -> bool {
    p.w > 0.0 && p.w - p.x.abs() >= 0.0 && p.w - p.y.abs() >= 0.0 && p.w - p.z.abs() >= 0.0
}

/// Scan-convert one triangle: clip, project, snap, and call `emit` for every
/// fragment whose pixel centre the triangle covers. Degenerate triangles
/// (zero snapped area) produce nothing. A triangle wholly inside the clip
/// volume skips the clipper (which would return its vertices unchanged, in
/// the same order).
pub fn rasterize<const N: usize>(
    tri: &[ClipVertex<N>; 3],
    vp: Viewport,
    emit: &mut impl FnMut(&Fragment<N>),
) {
    rasterize_lazy(tri, vp, Scissor::full(vp), &mut |f| emit(&f.fragment()));
}

/// [`rasterize`] within `scissor`, each fragment's varyings interpolated on
/// demand ([`LazyFragment`]).
pub fn rasterize_lazy<const N: usize>(
    tri: &[ClipVertex<N>; 3],
    vp: Viewport,
    scissor: Scissor,
    emit: &mut impl FnMut(&LazyFragment<N>),
) {
    if !tri.iter().all(|v| v.clip.is_finite()) {
        return;
    }
    if tri.iter().all(|v| inside_clip_volume(v.clip)) {
        let p = [
            project(tri[0].clip, vp),
            project(tri[1].clip, vp),
            project(tri[2].clip, vp),
        ];
        rasterize_projected_lazy(
            &p,
            &[tri[0].varyings, tri[1].varyings, tri[2].varyings],
            scissor,
            emit,
        );
    } else {
        let (poly, len) = clip_triangle(tri);
        raster_polygon(&poly[..len], vp, scissor, emit);
    }
}

/// Scan-convert a triangle whose three vertices satisfy [`inside_clip_volume`]
/// and were projected by [`project`] (callers that project each vertex once
/// for many triangles use this directly; the result is the same as
/// [`rasterize`]).
pub fn rasterize_projected<const N: usize>(
    p: &[Projected; 3],
    varyings: &[[f32; N]; 3],
    vp: Viewport,
    emit: &mut impl FnMut(&Fragment<N>),
) {
    rasterize_projected_lazy(p, varyings, Scissor::full(vp), &mut |f| emit(&f.fragment()));
}

/// [`rasterize_projected`] within `scissor` (which must lie in the
/// viewport), varyings on demand ([`LazyFragment`]).
pub fn rasterize_projected_lazy<const N: usize>(
    p: &[Projected; 3],
    varyings: &[[f32; N]; 3],
    scissor: Scissor,
    emit: &mut impl FnMut(&LazyFragment<N>),
) {
    let win = [
        WinVertex {
            p: p[0],
            varyings: varyings[0],
        },
        WinVertex {
            p: p[1],
            varyings: varyings[1],
        },
        WinVertex {
            p: p[2],
            varyings: varyings[2],
        },
    ];
    fan(&win, scissor, emit);
}

/// Project, snap and fill a convex clipped polygon.
fn raster_polygon<const N: usize>(
    poly: &[ClipVertex<N>],
    vp: Viewport,
    scissor: Scissor,
    emit: &mut impl FnMut(&LazyFragment<N>),
) {
    let len = poly.len();
    // After clipping w ≥ |z| ≥ 0; w = 0 only at the eye point itself, which
    // a perspective projection with near > 0 has already clipped away.
    if len < 3 || poly.iter().any(|v| v.clip.w <= 0.0) {
        return;
    }
    let mut win = [WinVertex {
        p: Projected {
            fx: 0,
            fy: 0,
            z: 0.0,
            inv_w: 0.0,
        },
        varyings: [0.0; N],
    }; MAX_CLIPPED_VERTICES];
    for i in 0..len {
        win[i] = WinVertex {
            p: project(poly[i].clip, vp),
            varyings: poly[i].varyings,
        };
    }
    fan(&win[..len], scissor, emit);
}

/// Facing from the window-space area of the whole polygon (GL 1.1 eq. 2.6),
/// then the polygon as a fan of triangles from its first vertex.
fn fan<const N: usize>(
    win: &[WinVertex<N>],
    scissor: Scissor,
    emit: &mut impl FnMut(&LazyFragment<N>),
) {
    let len = win.len();
    // No pixel centre in the polygon's bounding box (a polygon smaller than
    // a pixel, mostly): no fragment from any of its triangles.
    let (mut min_x, mut max_x) = (win[0].p.fx, win[0].p.fx);
    let (mut min_y, mut max_y) = (win[0].p.fy, win[0].p.fy);
    for v in &win[1..] {
        min_x = min_x.min(v.p.fx);
        max_x = max_x.max(v.p.fx);
        min_y = min_y.min(v.p.fy);
        max_y = max_y.max(v.p.fy);
    }
    let ((px0, px1), (py0, py1)) = (
        pixel_span(min_x, max_x, scissor.x0, scissor.x1),
        pixel_span(min_y, max_y, scissor.y0, scissor.y1),
    );
    if px0 > px1 || py0 > py1 {
        return;
    }
    // A triangle's shoelace sum is its edge function (found below); a
    // clipped polygon's is summed here.
    let mut area2: i64 = 0;
    if len > 3 {
        for i in 0..len {
            let a = &win[i].p;
            let b = &win[if i + 1 == len { 0 } else { i + 1 }].p;
            area2 += a.fx * b.fy - b.fx * a.fy;
        }
        if area2 == 0 {
            return;
        }
    }
    for i in 1..len - 1 {
        let (v0, v1, v2) = (&win[0], &win[i], &win[i + 1]);
        // Orient counter-clockwise so that "inside" is E ≥ 0 on all edges.
        let area = edge_function(v0.p.fx, v0.p.fy, v1.p.fx, v1.p.fy, v2.p.fx, v2.p.fy);
        if area == 0 {
            continue;
        }
        let front_facing = if len == 3 { area > 0 } else { area2 > 0 };
        let (a, b, c) = if area < 0 { (v0, v2, v1) } else { (v0, v1, v2) };
        // A triangle's bounding box is the polygon's, found above.
        let span = if len == 3 {
            ((px0, px1), (py0, py1))
        } else {
            let min_x = a.p.fx.min(b.p.fx).min(c.p.fx);
            let max_x = a.p.fx.max(b.p.fx).max(c.p.fx);
            let min_y = a.p.fy.min(b.p.fy).min(c.p.fy);
            let max_y = a.p.fy.max(b.p.fy).max(c.p.fy);
            (
                pixel_span(min_x, max_x, scissor.x0, scissor.x1),
                pixel_span(min_y, max_y, scissor.y0, scissor.y1),
            )
        };
        let ((qx0, qx1), (qy0, qy1)) = span;
        if qx0 > qx1 || qy0 > qy1 {
            continue;
        }
        scan_triangle(a, b, c, area.abs(), front_facing, span, emit);
    }
}

/// The pixels `first..=last` whose centre `p·s + s/2` lies in the snapped
/// interval `[min, max]`, within the scissor's `lo..hi`: `first` is the
/// smallest `p` with `p·s + s/2 ≥ min` (a ceiling), `last` the largest
/// with `p·s + s/2 ≤ max` (a floor). Empty (`first > last`) when no centre
/// lies in it.
#[inline(always)]
fn pixel_span(min: i64, max: i64, lo: u32, hi: u32) -> (i64, i64) {
    let s = SUBPIXEL_SCALE;
    (
        ((min - s / 2 + (s - 1)).div_euclid(s)).max(lo as i64),
        ((max - s / 2).div_euclid(s)).min(hi as i64 - 1),
    )
}

/// The fragments of the counter-clockwise triangle `a, b, c` (twice its
/// area `area` > 0) at the pixels `span = ((px0, px1), (py0, py1))` of its
/// bounding box within the scissor.
#[inline(always)]
fn scan_triangle<const N: usize>(
    a: &WinVertex<N>,
    b: &WinVertex<N>,
    c: &WinVertex<N>,
    area: i64,
    front_facing: bool,
    span: ((i64, i64), (i64, i64)),
    emit: &mut impl FnMut(&LazyFragment<N>),
) {
    let ((px0, px1), (py0, py1)) = span;
    let s = SUBPIXEL_SCALE;
    // A sample is inside when every edge function is > 0, or = 0 on an
    // owned edge: E + bias ≥ 0 with bias 0 (owned) or −1, for all three
    // at once by the sign of their OR.
    let bias = |dx: i64, dy: i64| if owns_edge(dx, dy) { 0 } else { -1 };
    let b0 = bias(c.p.fx - b.p.fx, c.p.fy - b.p.fy);
    let b1 = bias(a.p.fx - c.p.fx, a.p.fy - c.p.fy);
    let b2 = bias(b.p.fx - a.p.fx, b.p.fy - a.p.fy);
    let inv_area = 1.0 / area as f64;
    // Edge functions are affine in the sample position: step them exactly,
    // in integers, from one pixel centre to the next.
    let (d0, d1, d2) = (
        -(c.p.fy - b.p.fy) * s,
        -(a.p.fy - c.p.fy) * s,
        -(b.p.fy - a.p.fy) * s,
    );
    let corners = [&a.varyings, &b.varyings, &c.varyings];
    let inv_w = [a.p.inv_w, b.p.inv_w, c.p.inv_w];
    // And from one row of pixel centres to the next (`E(x, y + s) = E + dx·s`).
    let (r0, r1, r2) = (
        (c.p.fx - b.p.fx) * s,
        (a.p.fx - c.p.fx) * s,
        (b.p.fx - a.p.fx) * s,
    );
    let cx0 = px0 * s + s / 2;
    let cy0 = py0 * s + s / 2;
    // Biased edge functions at the first row, one step left of the first pixel.
    let mut f0 = edge_function(b.p.fx, b.p.fy, c.p.fx, c.p.fy, cx0, cy0) - d0 + b0;
    let mut f1 = edge_function(c.p.fx, c.p.fy, a.p.fx, a.p.fy, cx0, cy0) - d1 + b1;
    let mut f2 = edge_function(a.p.fx, a.p.fy, b.p.fx, b.p.fy, cx0, cy0) - d2 + b2;
    let mut py = py0;
    while py <= py1 {
        let (mut e0, mut e1, mut e2) = (f0, f1, f2);
        let mut px = px0;
        while px <= px1 {
            e0 += d0;
            e1 += d1;
            e2 += d2;
            px += 1;
            if (e0 | e1 | e2) < 0 {
                continue;
            }
            let px = px - 1;
            let l0 = (e0 - b0) as f64 * inv_area;
            let l1 = (e1 - b1) as f64 * inv_area;
            let l2 = (e2 - b2) as f64 * inv_area;
            let depth = (l0 * a.p.z + l1 * b.p.z + l2 * c.p.z) as f32;
            emit(&LazyFragment {
                x: px as u32,
                y: py as u32,
                depth,
                front_facing,
                l: [l0, l1, l2],
                inv_w,
                corners,
            });
        }
        f0 += r0;
        f1 += r1;
        f2 += r2;
        py += 1;
    }
}

/// A depth buffer, row-major, top image row first (like every stored image).
#[derive(Clone, Debug, PartialEq)]
pub struct DepthBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Depth values, `width · height`, cleared to [`DEPTH_CLEAR`].
    pub data: alloc::vec::Vec<f32>,
}

impl DepthBuffer {
    /// A buffer cleared to [`DEPTH_CLEAR`].
    pub fn new(vp: Viewport) -> Self {
        DepthBuffer {
            width: vp.width,
            height: vp.height,
            data: alloc::vec![DEPTH_CLEAR; vp.width as usize * vp.height as usize],
        }
    }

    /// Depth test `GL_LESS` with depth write: returns true (and stores the
    /// depth) when `depth` is strictly less than the stored value.
    pub fn test_and_write(&mut self, x: u32, y: u32, depth: f32) -> bool {
        let i = ((self.height - 1 - y) * self.width + x) as usize;
        if depth < self.data[i] {
            self.data[i] = depth;
            true
        } else {
            false
        }
    }
}

/// Index into a top-row-first image of the window pixel `(x, y)` (y up).
pub fn image_index(x: u32, y: u32, vp: Viewport) -> usize {
    ((vp.height - 1 - y) * vp.width + x) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `pixel_span` against the centres counted one by one: the first and
    /// last pixel of `lo..hi` whose centre `p·s + s/2` is in `[min, max]`.
    #[test]
    fn pixel_span_is_the_pixels_whose_centres_lie_in_the_interval() {
        let s = SUBPIXEL_SCALE;
        let (lo, hi) = (0u32, 6u32);
        for min in -2 * s..7 * s {
            for max in [
                min,
                min + 1,
                min + s / 2,
                min + s - 1,
                min + s,
                min + 3 * s + 7,
            ] {
                let inside: alloc::vec::Vec<i64> = (lo as i64..hi as i64)
                    .filter(|p| (min..=max).contains(&(p * s + s / 2)))
                    .collect();
                let (first, last) = pixel_span(min, max, lo, hi);
                match (inside.first(), inside.last()) {
                    (Some(&f), Some(&l)) => assert_eq!((first, last), (f, l), "[{min}, {max}]"),
                    _ => assert!(first > last, "[{min}, {max}]: {first}..={last} not empty"),
                }
            }
        }
    }
}
