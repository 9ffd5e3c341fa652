//! GL 1.1 §2.13.1 lighting against hand-computed vertex colours.
use approx::assert_relative_eq;
use glam::{Vec3, Vec4};
use sylva::lighting::{gl_vertex_color, Light, Material, Terms};

fn setup() -> (Material, Light) {
    let m = Material {
        ambient: Vec4::new(0.2, 0.3, 0.4, 1.0),
        diffuse: Vec4::new(0.5, 0.25, 0.1, 0.75),
        specular: Vec4::new(1.0, 1.0, 1.0, 1.0),
        emission: Vec4::new(0.01, 0.02, 0.03, 1.0),
        shininess: 2.0,
    };
    let l = Light {
        scene_ambient: Vec4::new(0.2, 0.2, 0.2, 1.0),
        ambient: Vec4::new(0.1, 0.1, 0.1, 1.0),
        diffuse: Vec4::new(1.0, 1.0, 1.0, 1.0),
        specular: Vec4::new(0.5, 0.5, 0.5, 1.0),
        to_light: Vec3::new(0.6, 0.0, 0.8),
    };
    (m, l)
}

/// n = +z, L = (0.6, 0, 0.8), eye +z (local viewer off):
/// n·L = 0.8; h = normalize(0.6, 0, 1.8), n·h = 1.8/√3.6, (n·h)² = 3.24/3.6 = 0.9.
/// r = 0.01 + 0.2·(0.2+0.1) + 0.5·0.8 + 1·0.5·0.9 = 0.01 + 0.06 + 0.40 + 0.45 = 0.92
/// g = 0.02 + 0.3·0.3 + 0.25·0.8 + 0.45 = 0.02 + 0.09 + 0.20 + 0.45 = 0.76
/// b = 0.03 + 0.4·0.3 + 0.1·0.8 + 0.45 = 0.03 + 0.12 + 0.08 + 0.45 = 0.68
/// alpha = diffuse alpha = 0.75.
#[test]
fn full_equation_by_hand() {
    let (m, l) = setup();
    let c = gl_vertex_color(Vec3::Z, Vec3::Z, &m, &l, Terms::Full);
    assert_relative_eq!(c.x, 0.92, epsilon = 1e-6);
    assert_relative_eq!(c.y, 0.76, epsilon = 1e-6);
    assert_relative_eq!(c.z, 0.68, epsilon = 1e-6);
    assert_eq!(c.w, 0.75);
}

/// Paper A5 (S4): ambient only keeps emission + a_cm·(a_cs + a_cl):
/// (0.01 + 0.06, 0.02 + 0.09, 0.03 + 0.12) = (0.07, 0.11, 0.15).
#[test]
fn ambient_only_by_hand() {
    let (m, l) = setup();
    let c = gl_vertex_color(Vec3::Z, Vec3::Z, &m, &l, Terms::AmbientOnly);
    assert_relative_eq!(c.x, 0.07, epsilon = 1e-6);
    assert_relative_eq!(c.y, 0.11, epsilon = 1e-6);
    assert_relative_eq!(c.z, 0.15, epsilon = 1e-6);
}

/// A normal facing away from the light: n·L < 0, so f = 0 and the diffuse
/// term is max(n·L, 0) = 0: only the ambient part remains, as in B.
#[test]
fn back_facing_normal_gets_ambient_only() {
    let (m, l) = setup();
    let full = gl_vertex_color(-Vec3::Z, Vec3::Z, &m, &l, Terms::Full);
    let amb = gl_vertex_color(-Vec3::Z, Vec3::Z, &m, &l, Terms::AmbientOnly);
    assert_eq!(full, amb);
    assert_relative_eq!(full.x, 0.07, epsilon = 1e-6);
}

/// Clamping to [0, 1] (GL 1.1 §2.13.6): a bright diffuse term saturates.
#[test]
fn colours_clamp_to_one() {
    let (mut m, l) = setup();
    m.diffuse = Vec4::new(2.0, 2.0, 2.0, 1.0);
    let c = gl_vertex_color(Vec3::Z, Vec3::Z, &m, &l, Terms::Full);
    assert_eq!(c.x, 1.0);
    assert_eq!(c.y, 1.0);
    assert_eq!(c.z, 1.0);
}

/// 0^0 = 1: shininess 0 makes the specular term s_cm·s_cl whenever n·L ≠ 0.
/// n = +z, L = (0.6, 0, 0.8): r = 0.01 + 0.06 + 0.40 + 0.5 = 0.97.
#[test]
fn shininess_zero_gives_full_specular() {
    let (mut m, l) = setup();
    m.shininess = 0.0;
    let c = gl_vertex_color(Vec3::Z, Vec3::Z, &m, &l, Terms::Full);
    assert_relative_eq!(c.x, 0.97, epsilon = 1e-6);
}

/// f = 0 when n·L = 0: a normal perpendicular to the light gets no specular
/// even at shininess 0, where (n⊙h)^0 would otherwise be 1.
/// n = (0.8, 0, −0.6) ⟂ L: r = 0.01 + 0.06 + 0 + 0 = 0.07.
#[test]
fn no_specular_when_normal_is_perpendicular_to_light() {
    let (mut m, l) = setup();
    m.shininess = 0.0;
    let c = gl_vertex_color(Vec3::new(0.8, 0.0, -0.6), Vec3::Z, &m, &l, Terms::Full);
    assert_relative_eq!(c.x, 0.07, epsilon = 1e-6);
}

/// 0^0 = 1 also where n⊙h is clamped to 0: n = (1, 0, −0.4)/√1.16 faces
/// away from h ∝ (0.6, 0, 1.8) (n·h ∝ 0.6 − 0.72 < 0) but toward L
/// (n·L = 0.28/√1.16 = 0.2599725), so at shininess 0 the specular term is
/// s_cm·s_cl = 0.5: r = 0.01 + 0.06 + 0.5·0.2599725 + 0.5 = 0.69998625.
#[test]
fn shininess_zero_gives_full_specular_even_where_n_faces_away_from_h() {
    let (mut m, l) = setup();
    m.shininess = 0.0;
    let n = Vec3::new(1.0, 0.0, -0.4).normalize();
    let c = gl_vertex_color(n, Vec3::Z, &m, &l, Terms::Full);
    assert_relative_eq!(
        c.x,
        0.01 + 0.06 + 0.5 * 0.28 / 1.16f32.sqrt() + 0.5,
        epsilon = 1e-6
    );
    // At shininess 2 the same normal has no specular: 0² = 0.
    m.shininess = 2.0;
    let c = gl_vertex_color(n, Vec3::Z, &m, &l, Terms::Full);
    assert_relative_eq!(
        c.x,
        0.01 + 0.06 + 0.5 * 0.28 / 1.16f32.sqrt(),
        epsilon = 1e-6
    );
}

/// §2's lit polygon (`GlLighting::color_lit`): the sun's diffuse and
/// specular terms scaled by the light fraction. With lit = ½ at n = +z
/// (the first test's terms halved): r = 0.01 + 0.06 + 0.40·½ + 0.45·½ =
/// 0.495, g = 0.02 + 0.09 + 0.20·½ + 0.45·½ = 0.435, b = 0.03 + 0.12 +
/// 0.08·½ + 0.45·½ = 0.415. With the light's diffuse d_cl = 0.5 as well,
/// the diffuse terms halve again: r = 0.07 + 0.5·0.5·0.8·½ + 0.225 = 0.395,
/// g = 0.11 + 0.25·0.5·0.4 + 0.225 = 0.385, b = 0.15 + 0.1·0.5·0.4 + 0.225
/// = 0.395.
#[test]
fn a_fraction_of_the_sun_scales_its_diffuse_and_specular_terms() {
    let (m, mut l) = setup();
    let c = sylva::lighting::GlLighting::new(Vec3::Z, &l).color_lit(Vec3::Z, &m, 0.5);
    assert_relative_eq!(c.x, 0.495, epsilon = 1e-6);
    assert_relative_eq!(c.y, 0.435, epsilon = 1e-6);
    assert_relative_eq!(c.z, 0.415, epsilon = 1e-6);
    assert_eq!(c.w, 0.75);
    l.diffuse = Vec4::new(0.5, 0.5, 0.5, 1.0);
    let c = sylva::lighting::GlLighting::new(Vec3::Z, &l).color_lit(Vec3::Z, &m, 0.5);
    assert_relative_eq!(c.x, 0.395, epsilon = 1e-6);
    assert_relative_eq!(c.y, 0.385, epsilon = 1e-6);
    assert_relative_eq!(c.z, 0.395, epsilon = 1e-6);
}

/// §2's I0 and Ia, §3's sun and ambient (`Light::sun_rgb`, `ambient_rgb`):
/// the light's diffuse colour, and the scene ambient plus the light's
/// ambient, channel by channel (0.2 + 0.1 = 0.3, and 0.05 + 0.2 = 0.25).
#[test]
fn the_sun_and_the_ambient_of_sections_2_and_3_by_hand() {
    let (_, mut l) = setup();
    l.diffuse = Vec4::new(0.9, 0.8, 0.7, 1.0);
    l.ambient = Vec4::new(0.1, 0.3, 0.05, 1.0);
    l.scene_ambient = Vec4::new(0.2, 0.4, 0.2, 1.0);
    assert_eq!(l.sun_rgb(), Vec3::new(0.9, 0.8, 0.7));
    let a = l.ambient_rgb();
    assert_relative_eq!(a.x, 0.3, epsilon = 1e-7);
    assert_relative_eq!(a.y, 0.7, epsilon = 1e-7);
    assert_relative_eq!(a.z, 0.25, epsilon = 1e-7);
}
