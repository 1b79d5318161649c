//! The floating-point backend: the same names over `libm` (default, `no_std`) or `std`.
//!
//! Nothing else in the crate names `libm` or `std` for elementary functions, so the
//! backend is chosen in exactly one place.

#[cfg(not(feature = "std"))]
mod imp {
    #[inline(always)]
    pub fn exp(x: f64) -> f64 {
        libm::exp(x)
    }
    #[inline(always)]
    pub fn expm1(x: f64) -> f64 {
        libm::expm1(x)
    }
    #[inline(always)]
    pub fn log1p(x: f64) -> f64 {
        libm::log1p(x)
    }
    #[inline(always)]
    pub fn sqrt(x: f64) -> f64 {
        libm::sqrt(x)
    }
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        libm::sincos(x)
    }
}

#[cfg(feature = "std")]
mod imp {
    extern crate std;
    #[inline(always)]
    pub fn exp(x: f64) -> f64 {
        x.exp()
    }
    #[inline(always)]
    pub fn expm1(x: f64) -> f64 {
        x.exp_m1()
    }
    #[inline(always)]
    pub fn log1p(x: f64) -> f64 {
        x.ln_1p()
    }
    #[inline(always)]
    pub fn sqrt(x: f64) -> f64 {
        x.sqrt()
    }
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }
}

pub use imp::*;

/// `-expm1(-x) / x`, the relative chord integral `(1 - e^{-x}) / x`, for `x ≥ 0`;
/// exactly 1 at `x = 0`. Accurate to a few ulp for every `x ≥ 0`: `expm1` carries the
/// small-`x` cancellation and the division is exact in relative terms.
#[inline]
pub fn one_minus_exp_over_x(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { -expm1(-x) / x }
}

/// Whether `u` is a valid uniform number, in `[0, 1)`.
#[inline]
pub fn is_unit_interval(u: f64) -> bool {
    (0.0..1.0).contains(&u)
}
