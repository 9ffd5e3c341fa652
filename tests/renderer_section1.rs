//! §1's image A as the renderer draws it, against closed forms evaluated in
//! f64 here: two-sided lighting of a back face, GL_MODULATE with GL_NEAREST
//! texels, and Gouraud colours interpolated perspective-correctly (A4, "The
//! rasterizer" in `spec/decisions.md`). A16's `to_u8` at its boundaries.
//!
//! The expectations use nothing of the library but its types: the camera's
//! projection (gluLookAt, gluPerspective), the viewport, the 1/256 sub-pixel
//! snap, the edge functions, the perspective-correct weights and the GL 1.1
//! lighting equation are all written out again below, in f64.

use glam::{DVec3, Vec2, Vec3, Vec4};
use sylva::gl::Viewport;
use sylva::lighting::{Light, Material};
use sylva::scene::{Camera, Mesh, Scene, Surface, Texture};
use sylva::section1::{s3_image_a, to_u8};

const SKY: [f32; 3] = [0.5, 0.6, 0.7];

/// One vertex of a hand-made triangle.
#[derive(Clone, Copy)]
struct V {
    p: Vec3,
    n: Vec3,
    uv: Vec2,
}

fn v(p: Vec3, n: Vec3, uv: Vec2) -> V {
    V {
        p,
        n: n.normalize(),
        uv,
    }
}

/// A sun with white diffuse and a grey specular intensity (so the specular
/// term is in play), GL's default scene ambient.
fn sun(to_light: Vec3) -> Light {
    Light {
        scene_ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
        ambient: Vec4::new(0.1, 0.05, 0.0, 1.0),
        diffuse: Vec4::new(1.0, 0.9, 0.8, 1.0),
        specular: Vec4::new(0.5, 0.5, 0.5, 1.0),
        to_light: to_light.normalize(),
    }
}

/// Coloured, with every term of the equation non-zero and sums below 1.
fn material() -> Material {
    Material {
        ambient: Vec4::new(0.2, 0.3, 0.4, 1.0),
        diffuse: Vec4::new(0.5, 0.35, 0.2, 1.0),
        specular: Vec4::new(0.3, 0.25, 0.2, 1.0),
        emission: Vec4::new(0.01, 0.02, 0.03, 1.0),
        shininess: 6.0,
    }
}

/// A scene of the given triangles (one surface, optionally textured).
fn scene(tris: &[[V; 3]], texture: Option<Texture>, camera: Camera, light: Light) -> Scene {
    let mut mesh = Mesh::default();
    for t in tris {
        let i = t.map(|c| mesh.vertex(c.p, c.n, c.uv));
        mesh.triangle(i[0], i[1], i[2], 0);
    }
    Scene {
        name: "test".into(),
        mesh,
        surfaces: vec![Surface {
            name: "plain".into(),
            material: material(),
            texture: texture.as_ref().map(|_| 0),
            alpha_test: false,
        }],
        textures: texture.into_iter().collect(),
        camera,
        light,
        sky: Vec3::from(SKY),
        trees: Vec::new(),
    }
}

fn rgb(v: Vec4) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// GL 1.1 §2.13.1 for one directional light, local viewer off, in f64:
/// `e + a·a_cs + a·a_cl + (n⊙L)·d·d_cl + f·(n⊙h)^s·s_m·s_l`, `h = normalize(L + v)`,
/// `f = 1` when `n⊙L ≠ 0`, `0^0 = 1`, each component clamped to `[0, 1]`.
fn gl_color_f64(n: Vec3, eye_z: DVec3, m: &Material, l: &Light) -> DVec3 {
    let n = n.as_dvec3();
    let to_l = l.to_light.as_dvec3();
    let h = (to_l + eye_z).normalize();
    let n_l = n.dot(to_l).max(0.0);
    let mut c = rgb(m.emission) + rgb(m.ambient) * rgb(l.scene_ambient);
    c += rgb(m.ambient) * rgb(l.ambient);
    c += rgb(m.diffuse) * rgb(l.diffuse) * n_l;
    if n_l != 0.0 {
        let base = n.dot(h).max(0.0);
        let spec = if m.shininess == 0.0 {
            1.0
        } else {
            base.powf(m.shininess as f64)
        };
        c += rgb(m.specular) * rgb(l.specular) * spec;
    }
    c.clamp(DVec3::ZERO, DVec3::ONE)
}

/// A point in window space: snapped position (1/256 pixel units) and clip `w`.
#[derive(Clone, Copy, Debug)]
struct Win {
    fx: i64,
    fy: i64,
    w: f64,
}

/// gluLookAt + gluPerspective + the viewport in f64, then the 1/256 snap
/// (half away from zero). Also checks that the unsnapped coordinate is not
/// within 1e-3 sub-pixel of a rounding tie, so the f32 transform of the
/// renderer snaps it to the same grid point as this f64 one.
fn window(cam: &Camera, vp: Viewport, p: Vec3) -> Win {
    let eye = cam.eye.as_dvec3();
    let f = (cam.target.as_dvec3() - eye).normalize();
    let s = f.cross(cam.up.as_dvec3()).normalize();
    let u = s.cross(f);
    let r = p.as_dvec3() - eye;
    let g = 1.0 / ((cam.fovy_deg as f64).to_radians() * 0.5).tan();
    let aspect = vp.width as f64 / vp.height as f64;
    let (xc, yc, w) = (g / aspect * s.dot(r), g * u.dot(r), f.dot(r));
    let xw = (xc / w + 1.0) * 0.5 * vp.width as f64 * 256.0;
    let yw = (yc / w + 1.0) * 0.5 * vp.height as f64 * 256.0;
    for c in [xw, yw] {
        assert!(
            (c - c.floor() - 0.5).abs() > 1e-3,
            "vertex {p} lands within 1e-3 sub-pixel of a snapping tie ({c})"
        );
    }
    Win {
        fx: xw.round() as i64,
        fy: yw.round() as i64,
        w,
    }
}

fn edge(a: Win, b: Win, px: i64, py: i64) -> i64 {
    (b.fx - a.fx) * (py - a.fy) - (b.fy - a.fy) * (px - a.fx)
}

/// Where the centre of image pixel `(col, row)` falls with respect to a triangle.
enum Cover {
    /// Strictly inside: perspective-correct weights `λ_i/w_i / Σ λ_j/w_j`
    /// and whether the triangle is front-facing (counter-clockwise).
    Inside([f64; 3], bool),
    /// On an edge: the tie rule decides; not checked.
    OnEdge,
    Outside,
}

/// Pixel centres at `(x + ½, y + ½)` in window coordinates (y up, image row
/// `H − 1 − y`); barycentrics from the exact edge functions of the snapped
/// vertices; perspective-correct weights `q_i = λ_i / w_i` normalised.
fn cover(w: [Win; 3], vp: Viewport, col: u32, row: u32) -> Cover {
    let px = col as i64 * 256 + 128;
    let py = (vp.height - 1 - row) as i64 * 256 + 128;
    let area = edge(w[0], w[1], w[2].fx, w[2].fy);
    assert_ne!(area, 0, "degenerate test triangle");
    let e = [
        edge(w[1], w[2], px, py),
        edge(w[2], w[0], px, py),
        edge(w[0], w[1], px, py),
    ]
    .map(|e| e * area.signum());
    if e.iter().any(|&x| x < 0) {
        return Cover::Outside;
    }
    if e.contains(&0) {
        return Cover::OnEdge;
    }
    let a = area.abs() as f64;
    let q = [0, 1, 2].map(|i| e[i] as f64 / a / w[i].w);
    let sum: f64 = q.iter().sum();
    Cover::Inside(q.map(|x| x / sum), area > 0)
}

/// Every pixel of image A: strictly inside some triangle → `expect(triangle,
/// weights, front)`; outside all → the sky; on an edge → skipped. Returns the
/// number of inside pixels checked.
fn check_image(
    scene: &Scene,
    tris: &[[V; 3]],
    vp: Viewport,
    tol: f64,
    expect: &dyn Fn(usize, [f64; 3], bool) -> Option<DVec3>,
) -> usize {
    let img = s3_image_a(scene, vp).unwrap();
    let wins: Vec<[Win; 3]> = tris
        .iter()
        .map(|t| t.map(|c| window(&scene.camera, vp, c.p)))
        .collect();
    let mut checked = 0;
    for row in 0..vp.height {
        for col in 0..vp.width {
            let got = img.rgb[(row * vp.width + col) as usize];
            let covers: Vec<Cover> = wins.iter().map(|w| cover(*w, vp, col, row)).collect();
            if covers.iter().all(|c| matches!(c, Cover::Outside)) {
                assert_eq!(got, SKY, "pixel ({col}, {row}) is sky");
                continue;
            }
            let Some((ti, q, front)) = covers.iter().enumerate().find_map(|(i, c)| match c {
                Cover::Inside(q, f) => Some((i, *q, *f)),
                _ => None,
            }) else {
                continue;
            };
            let Some(want) = expect(ti, q, front) else {
                continue;
            };
            for ch in 0..3 {
                assert!(
                    (got[ch] as f64 - want[ch]).abs() <= tol,
                    "pixel ({col}, {row}) channel {ch}: {} against {}",
                    got[ch],
                    want[ch]
                );
            }
            checked += 1;
        }
    }
    checked
}

/// A4 (GL_LIGHT_MODEL_TWO_SIDE): a quad whose vertex normals point away from
/// the eye is drawn clockwise on screen, so it is back-facing, and takes the
/// colour lit with −n. Eye on +z, quad in z = 0 with n = −z, sun
/// (0, 0.6, 0.8): lit with −n = +z, n⊙L = 0.8 and n⊙h = 1.8/√3.6; lit with n
/// it would be ambient and emission only. Every pixel strictly inside holds
/// the f64 equation with −n, to 1e-6 (the renderer's f32 lighting is good to
/// a few ulps of 1; 1.0e-7 is seen); every pixel outside the sky.
#[test]
fn back_face_takes_the_colour_lit_with_the_negated_normal() {
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fovy_deg: 40.0,
        near: 0.5,
        far: 20.0,
    };
    let n = -Vec3::Z;
    let c = |x: f32, y: f32| v(Vec3::new(x, y, 0.0), n, Vec2::ZERO);
    // Counter-clockwise seen from −z: clockwise on the eye's screen.
    let (a, b, cc, d) = (c(-1.1, -0.9), c(-1.1, 1.0), c(0.9, 1.0), c(0.9, -0.9));
    let tris = [[a, b, cc], [a, cc, d]];
    let light = sun(Vec3::new(0.0, 0.6, 0.8));
    let s = scene(&tris, None, cam, light);
    let eye_z = (cam.eye - cam.target).as_dvec3().normalize();
    let back = gl_color_f64(-n, eye_z, &material(), &light);
    let front = gl_color_f64(n, eye_z, &material(), &light);
    assert!(
        (back - front).abs().min_element() > 0.1,
        "the two sides differ in every channel: {back} vs {front}"
    );
    let vp = Viewport {
        width: 32,
        height: 24,
    };
    let checked = check_image(&s, &tris, vp, 1e-6, &|_, _, is_front| {
        assert!(!is_front, "the quad is seen from behind");
        Some(back)
    });
    assert!(checked > 150, "{checked} pixels inside");
}

/// A4 (GL_MODULATE, GL_NEAREST, GL_REPEAT, row 0 at t = 0): a quad with
/// uv (0, 0)…(1, 1) seen obliquely, textured with 4 × 2 texels of distinct
/// colours. At each pixel the uv is the perspective-correct interpolation
/// (f64, from the snapped vertices), the texel is `(⌊4s⌋, ⌊2t⌋)`, and the
/// pixel is the lit colour (f64 GL equation, n = +z) times texel/255, to
/// 1e-6 (f32 products of f32 values; 4.2e-8 is seen). Pixels whose uv is
/// within 0.02 texel of a texel edge are skipped; every texel is checked.
#[test]
fn textured_quad_is_lit_colour_times_nearest_texel() {
    let cam = Camera {
        eye: Vec3::new(0.7, -1.2, 3.5),
        target: Vec3::new(0.0, 0.1, 0.0),
        up: Vec3::Y,
        fovy_deg: 45.0,
        near: 0.5,
        far: 20.0,
    };
    let n = Vec3::Z;
    let c = |x: f32, y: f32, s: f32, t: f32| v(Vec3::new(x, y, 0.0), n, Vec2::new(s, t));
    let (a, b, cc, d) = (
        c(-1.0, -1.0, 0.0, 0.0),
        c(1.0, -1.0, 1.0, 0.0),
        c(1.0, 1.0, 1.0, 1.0),
        c(-1.0, 1.0, 0.0, 1.0),
    );
    let tris = [[a, b, cc], [a, cc, d]];
    let texel = |i: u32, j: u32| -> [u8; 4] {
        [
            (15 + 60 * i) as u8,
            (255 - 200 * j) as u8,
            (40 + 40 * i + 90 * j) as u8,
            255,
        ]
    };
    let texture = Texture {
        width: 4,
        height: 2,
        texels: (0..2)
            .flat_map(|j| (0..4).map(move |i| texel(i, j)))
            .collect(),
    };
    let light = sun(Vec3::new(0.3, 0.5, 0.8));
    let s = scene(&tris, Some(texture), cam, light);
    let eye_z = (cam.eye - cam.target).as_dvec3().normalize();
    let lit = gl_color_f64(n, eye_z, &material(), &light);
    assert!(lit.max_element() < 1.0, "no channel clamps: {lit}");
    let vp = Viewport {
        width: 48,
        height: 40,
    };
    let seen = std::cell::RefCell::new([[0u32; 4]; 2]);
    let checked = check_image(&s, &tris, vp, 1e-6, &|ti, q, is_front| {
        assert!(is_front);
        let uv = |k: usize| tris[ti][k].uv.as_dvec2();
        let st = uv(0) * q[0] + uv(1) * q[1] + uv(2) * q[2];
        let (fs, ft) = (st.x * 4.0, st.y * 2.0);
        let near_edge = |x: f64| (x - x.round()).abs() < 0.02;
        if near_edge(fs) || near_edge(ft) {
            return None;
        }
        let (i, j) = (fs.floor() as u32, ft.floor() as u32);
        seen.borrow_mut()[j as usize][i as usize] += 1;
        let t = texel(i, j);
        Some(lit * DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) / 255.0)
    });
    assert!(checked > 400, "{checked} pixels inside");
    let seen = seen.into_inner();
    assert!(
        seen.iter().flatten().all(|&n| n > 10),
        "every texel is checked at several pixels: {seen:?}"
    );
}

/// A4 and "The rasterizer": Gouraud shading. A triangle slanted in depth
/// (clip w from about 4 to 9) with three vertex normals, hence three lit
/// colours (f64 GL equation each). Every pixel strictly inside holds
/// `Σ q_i c_i / Σ q_i`, `q_i = λ_i / w_i` from the exact edge functions of the
/// snapped vertices at the pixel centre (+½), to 1e-6 (the renderer's
/// vertex colours are f32, a few ulps of 1; its interpolation is f64 rounded
/// once to f32; 1.1e-7 is seen). The test's design is checked to tell this
/// apart from screen-linear interpolation (off by 0.11 at some pixel) and
/// from flat shading (0.33).
#[test]
fn gouraud_colours_are_interpolated_perspective_correctly() {
    let cam = Camera {
        eye: Vec3::new(0.0, 0.5, 3.0),
        target: Vec3::new(0.0, 0.0, -2.0),
        up: Vec3::Y,
        fovy_deg: 60.0,
        near: 0.5,
        far: 30.0,
    };
    let tri = [
        v(
            Vec3::new(-1.3, -0.9, 0.8),
            Vec3::new(0.4, 0.3, 1.0),
            Vec2::ZERO,
        ),
        v(
            Vec3::new(2.1, -0.7, -5.9),
            Vec3::new(-0.7, 0.1, 0.7),
            Vec2::ZERO,
        ),
        v(
            Vec3::new(-0.4, 1.6, -2.3),
            Vec3::new(0.1, 0.9, 0.4),
            Vec2::ZERO,
        ),
    ];
    let tris = [tri];
    let light = sun(Vec3::new(0.2, 0.7, 0.6));
    let s = scene(&tris, None, cam, light);
    let eye_z = (cam.eye - cam.target).as_dvec3().normalize();
    let colors = tri.map(|c| gl_color_f64(c.n, eye_z, &material(), &light));
    for (i, c) in colors.iter().enumerate() {
        assert!(c.max_element() < 1.0, "vertex {i} does not clamp: {c}");
        assert!(
            light.to_light.dot(tri[i].n) > 0.0,
            "vertex {i} faces the sun (no GL f = 0 edge case)"
        );
    }
    let vp = Viewport {
        width: 64,
        height: 48,
    };
    let wins = tri.map(|c| window(&cam, vp, c.p));
    let (mut off_linear, mut off_flat) = (0.0f64, 0.0f64);
    let checked = check_image(&s, &tris, vp, 1e-6, &|_, q, is_front| {
        assert!(is_front, "the triangle is counter-clockwise on screen");
        Some(colors[0] * q[0] + colors[1] * q[1] + colors[2] * q[2])
    });
    for row in 0..vp.height {
        for col in 0..vp.width {
            if let Cover::Inside(q, _) = cover(wins, vp, col, row) {
                // Screen-linear weights: q_i · w_i, normalised.
                let l = [0, 1, 2].map(|i| q[i] * wins[i].w);
                let ls: f64 = l.iter().sum();
                let persp = colors[0] * q[0] + colors[1] * q[1] + colors[2] * q[2];
                let linear = (colors[0] * l[0] + colors[1] * l[1] + colors[2] * l[2]) / ls;
                off_linear = off_linear.max((persp - linear).abs().max_element());
                off_flat = off_flat.max((persp - colors[0]).abs().max_element());
            }
        }
    }
    assert!(checked > 300, "{checked} pixels inside");
    assert!(
        off_linear > 0.05,
        "screen-linear would differ by {off_linear}"
    );
    assert!(off_flat > 0.1, "flat shading would differ by {off_flat}");
}

// ---- A16: to_u8 ------------------------------------------------------------

/// The f32 `steps` ulps away from `x` (negative: below).
fn ulps(x: f32, steps: i32) -> f32 {
    f32::from_bits((x.to_bits() as i64 + steps as i64) as u32)
}

/// The largest f32 below the real number `b` and the smallest above it.
fn f32_around(b: f64) -> (f32, f32) {
    let mut lo = b as f32;
    while lo as f64 >= b {
        lo = ulps(lo, -1);
    }
    let mut hi = b as f32;
    while hi as f64 <= b {
        hi = ulps(hi, 1);
    }
    (lo, hi)
}

/// A16: `floor(clamp(c, 0, 1)·255 + 0.5)`, evaluated exactly in f64 here
/// (an f32 times 255 is exact in f64), around every half boundary
/// `(k + ½)/255`: the smallest f32 above it gives k + 1, and f32 values two
/// ulps below it give k. (One ulp below, the renderer's f32 product rounds
/// up to k + ½ for 128 of the 255 boundaries and gives k + 1: the spec's
/// formula does not say in which arithmetic it is evaluated.)
#[test]
fn a16_to_u8_rounds_half_up_at_every_boundary() {
    // c·255 has at most 32 significant bits and adding ½ keeps it below 2^53:
    // both are exact in f64.
    let exact = |c: f32| ((c as f64).clamp(0.0, 1.0) * 255.0 + 0.5).floor() as u8;
    for k in 0..255u32 {
        let b = (k as f64 + 0.5) / 255.0;
        let (lo, hi) = f32_around(b);
        assert_eq!(exact(hi), (k + 1) as u8);
        assert_eq!(to_u8(hi), (k + 1) as u8, "just above (k + ½)/255, k = {k}");
        for below in [ulps(lo, -1), ulps(lo, -8)] {
            assert_eq!(exact(below), k as u8);
            assert_eq!(to_u8(below), k as u8, "just below (k + ½)/255, k = {k}");
        }
        // Exactly on the grid: k/255 is k.
        assert_eq!(to_u8(k as f32 / 255.0), k as u8);
    }
    assert_eq!(to_u8(1.0), 255);
    assert_eq!(to_u8(0.0), 0);
}

/// A16's clamp: below 0 is 0, above 1 is 255, the infinities likewise.
#[test]
fn a16_to_u8_clamps_below_zero_and_above_one() {
    for c in [-0.0, -1e-30, -1e-7, -0.5, -1.0, -300.0, f32::NEG_INFINITY] {
        assert_eq!(to_u8(c), 0, "{c}");
    }
    for c in [ulps(1.0, 1), 1.001, 1.5, 2.0, 1e30, f32::INFINITY] {
        assert_eq!(to_u8(c), 255, "{c}");
    }
}

/// A16 does not state NaN. The code gives 0: `clamp` passes NaN through,
/// `floor(NaN) = NaN`, and Rust's float-to-integer cast maps NaN to 0. This
/// pins that, so a change is seen (and the spec can name it).
#[test]
fn a16_to_u8_maps_nan_to_zero() {
    assert_eq!(to_u8(f32::NAN), 0);
    assert_eq!(to_u8(-f32::NAN), 0);
}

/// S5 with a soft (PCF) mask, the float composite: a pixel is
/// `A + (B − A)·m/255` for `0 < m < 255`, exactly A at 0 and exactly B at
/// 255 (`spec/decisions.md`, shadow modes).
#[test]
fn soft_mask_blends_a_toward_b_by_its_coverage() {
    use sylva::section1::{composite_float, Image};
    let a = [0.2f32, 0.4, 0.6];
    let b = [0.8f32, 0.1, 0.0];
    let masks = [0u8, 255, 51, 128, 1, 254];
    let img = |c: [f32; 3]| Image {
        width: masks.len() as u32,
        height: 1,
        rgb: vec![c; masks.len()],
    };
    let out = composite_float(&img(a), &img(b), &masks);
    assert_eq!(out.rgb[0], a);
    assert_eq!(out.rgb[1], b);
    for (i, &m) in masks.iter().enumerate().skip(2) {
        let t = m as f64 / 255.0;
        for c in 0..3 {
            let want = a[c] as f64 + (b[c] as f64 - a[c] as f64) * t;
            let got = out.rgb[i][c] as f64;
            assert!(
                (got - want).abs() < 1e-7,
                "mask {m}, channel {c}: {got} not {want}"
            );
        }
    }
}
