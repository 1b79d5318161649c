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

/// The largest optical depth `τ` for which [`sinh_ratio_half`] is used (its series then
/// needs 8 terms for < 1 ulp).
pub const SINH_RATIO_MAX_DEPTH: f64 = 1.0;

/// `sinh(τ/2) / (τ/2)` for `0 ≤ τ ≤ SINH_RATIO_MAX_DEPTH`, by its Taylor series
/// `Σ_k z^{2k}/(2k+1)!`, `z = τ/2 ≤ 1/2`, through `k = 7`: the first omitted term is
/// `z^16/17! ≤ 4.3e-20`, below an ulp of the sum (≥ 1); every term is positive, so
/// the evaluation (Estrin's scheme, for a short dependency chain) is accurate to
/// about an ulp. Exactly 1 at `τ = 0`.
///
/// `∫_{s0}^{s1} e^{−(c0 + c1 s)} ds = Δ e^{−(c0 + c1 s_mid)} · sinh(τ/2)/(τ/2)` with
/// `τ = |c1| Δ`: one `exp` and this polynomial instead of `exp`, `expm1` and a
/// division.
#[inline(always)]
pub fn sinh_ratio_half(tau: f64) -> f64 {
    const C: [f64; 8] = [
        1.0,
        1.0 / 6.0,
        1.0 / 120.0,
        1.0 / 5040.0,
        1.0 / 362_880.0,
        1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        1.0 / 1_307_674_368_000.0,
    ];
    let w = 0.25 * tau * tau;
    let w2 = w * w;
    let w4 = w2 * w2;
    let lo = (C[0] + C[1] * w) + w2 * (C[2] + C[3] * w);
    let hi = (C[4] + C[5] * w) + w2 * (C[6] + C[7] * w);
    lo + w4 * hi
}

/// Whether `u` is a valid uniform number, in `[0, 1)`.
#[inline]
pub fn is_unit_interval(u: f64) -> bool {
    (0.0..1.0).contains(&u)
}
