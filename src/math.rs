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

/// `0 < x < ∞` (false for NaN), as one integer comparison of the bits: the positive
/// finite non-zero doubles are exactly the bit patterns `1 ..= f64::MAX.to_bits()`.
/// (LLVM turns `x > 0.0 && x < INFINITY` into a class test of about 18 instructions.)
#[inline(always)]
pub fn is_positive_finite(x: f64) -> bool {
    x.to_bits().wrapping_sub(1) < f64::MAX.to_bits()
}

/// `if a > b { a } else { b }`: `b` when either is NaN. One `maxsd` on x86-64 (LLVM
/// otherwise packs neighbouring selects into masked vector blends, several times the
/// instructions, under SSE2).
#[inline(always)]
pub fn max_or_second(a: f64, b: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_max_sd, _mm_set_sd};
        // SAFETY: SSE2 is part of the x86-64 baseline; no memory is touched.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(a), _mm_set_sd(b)))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        if a > b { a } else { b }
    }
}

/// `if a < b { a } else { b }`: `b` when either is NaN. One `minsd` on x86-64.
#[inline(always)]
pub fn min_or_second(a: f64, b: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_min_sd, _mm_set_sd};
        // SAFETY: SSE2 is part of the x86-64 baseline; no memory is touched.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b)))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        if a < b { a } else { b }
    }
}

/// Whether `u` is a valid uniform number, in `[0, 1)`.
#[inline]
pub fn is_unit_interval(u: f64) -> bool {
    (0.0..1.0).contains(&u)
}
