//! Paper §2's equations E1–E7 and T1, each literally as the paper writes it
//! (the renderer's readings of them are A7–A13 in `spec/decisions.md`).

use super::TexelBox;
use crate::math;
use glam::Vec3;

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
