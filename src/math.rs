//! The one float facade.
//!
//! Every transcendental function sylva evaluates goes through this module, and
//! every one of them is `libm`'s portable Rust implementation, so the same
//! inputs give the same bits on every target, in debug and release, with or
//! without `std`. glam is built with its `libm` feature, so its internal
//! `sqrt` (used by `normalize` and `length`) is the same `libm` routine.
//!
//! Rules (see `spec/determinism.md`): no `mul_add`, no platform `f32::sin` and
//! friends, no fast-math. Plain `+ - * /` and `sqrt` are IEEE-754 correctly
//! rounded, so they need no facade of their own beyond [`sqrt`].

/// Square root (`libm::sqrtf`, correctly rounded).
#[inline]
pub fn sqrt(x: f32) -> f32 {
    libm::sqrtf(x)
}

/// Square root in double precision (`libm::sqrt`).
#[inline]
pub fn sqrt64(x: f64) -> f64 {
    libm::sqrt(x)
}

/// Sine of `x` radians.
#[inline]
pub fn sin(x: f32) -> f32 {
    libm::sinf(x)
}

/// Cosine of `x` radians.
#[inline]
pub fn cos(x: f32) -> f32 {
    libm::cosf(x)
}

/// Tangent of `x` radians.
#[inline]
pub fn tan(x: f32) -> f32 {
    libm::tanf(x)
}

/// `x` raised to the power `y`, with `pow(0, 0) = 1` (C99, as GL 1.1 §2.13.1 requires for 0^0).
#[inline]
pub fn pow(x: f32, y: f32) -> f32 {
    libm::powf(x, y)
}

/// Natural exponential.
#[inline]
pub fn exp(x: f32) -> f32 {
    libm::expf(x)
}

/// Largest integer value not greater than `x`.
#[inline]
pub fn floor(x: f32) -> f32 {
    libm::floorf(x)
}

/// Largest integer value not greater than `x`, double precision.
#[inline]
pub fn floor64(x: f64) -> f64 {
    libm::floor(x)
}

/// Round half away from zero, double precision.
#[inline]
pub fn round64(x: f64) -> f64 {
    libm::round(x)
}

/// Absolute value.
#[inline]
pub fn abs(x: f32) -> f32 {
    libm::fabsf(x)
}

/// Degrees to radians, as `deg * (π / 180)` in f32.
#[inline]
pub fn radians(deg: f32) -> f32 {
    deg * (core::f32::consts::PI / 180.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_zero_to_zero_is_one() {
        // GL 1.1 §2.13.1 defines 0^0 = 1 for the specular term.
        assert_eq!(pow(0.0, 0.0), 1.0);
    }

    #[test]
    fn exact_values() {
        assert_eq!(sqrt(4.0), 2.0);
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(floor(-0.5), -1.0);
        assert_eq!(round64(2.5), 3.0);
        assert_eq!(round64(-2.5), -3.0);
    }
}
