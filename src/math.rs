//! The floating-point backend: the same names over `libm` (default, `no_std`) or `std`.
//!
//! Nothing else in the crate names `libm` or `std` for elementary functions, so the
//! backend is chosen in exactly one place.

#[cfg(not(feature = "std"))]
mod imp {
    /// The backend's `exp`, for the arguments [`exp`](super::exp) does not reduce.
    #[inline(never)]
    #[cold]
    pub fn exp_outside(x: f64) -> f64 {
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
    /// The backend's `exp`, for the arguments [`exp`](super::exp) does not reduce.
    #[inline(never)]
    #[cold]
    pub fn exp_outside(x: f64) -> f64 {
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

/// `|v|` without the overflow or underflow of its square: `√(v·v)` where that square
/// is a normal finite number, else `m |v / m|` with `m` the largest component (a cold
/// path, for vectors shorter than about 1e-154 or longer than 1e154). To an ulp or
/// two either way; `∞` and NaN components give `∞` and NaN.
#[inline(always)]
pub(crate) fn length(v: glam::DVec3) -> f64 {
    let l2 = v.length_squared();
    if is_normal_square(l2) {
        sqrt(l2)
    } else {
        scaled_length(v)
    }
}

/// Whether a squared length is a normal finite number, so that its square root is the
/// length to an ulp (else the square under- or overflowed).
#[inline(always)]
pub(crate) fn is_normal_square(l2: f64) -> bool {
    (f64::MIN_POSITIVE..=f64::MAX).contains(&l2)
}

#[cold]
#[inline(never)]
fn scaled_length(v: glam::DVec3) -> f64 {
    // 0, ∞ or NaN components: the plain form gives that value.
    split_length(v).map_or_else(|| sqrt(v.length_squared()), |(m, unit)| m * unit)
}

/// `|v|` as `m · |v / m|` with `m` the largest component magnitude: `(m, |v / m|)`,
/// the second in `[1, √3]`, for lengths (or products of lengths) whose squares would
/// leave the normal range; `None` where `m` is 0, infinite or NaN.
#[inline]
pub(crate) fn split_length(v: glam::DVec3) -> Option<(f64, f64)> {
    let m = v.abs().max_element();
    (m > 0.0 && m < f64::INFINITY).then(|| (m, sqrt((v / m).length_squared())))
}

/// The largest `|x|` that [`exp`] reduces itself: `e^x` is then a normal double
/// (`e^{−708} ≈ 3.3e−308 > 2^{−1022}`), and so is every intermediate.
const EXP_REDUCED: f64 = 708.0;

/// `2^{j/64}`, `j = 0 … 63`, as the bits of `hi = fl(2^{j/64})` and of
/// `lo = fl(2^{j/64} − hi)`: together about 107 correct bits. Computed with 300-bit
/// mpmath; the test `exp_table_squares_into_itself` checks every entry by a separate
/// route.
const EXP_TABLE: [[u64; 2]; 64] = [
    [0x3ff0000000000000, 0x0000000000000000],
    [0x3ff02c9a3e778061, 0xbc719083535b085d],
    [0x3ff059b0d3158574, 0x3c8d73e2a475b465],
    [0x3ff0874518759bc8, 0x3c6186be4bb284ff],
    [0x3ff0b5586cf9890f, 0x3c98a62e4adc610b],
    [0x3ff0e3ec32d3d1a2, 0x3c403a1727c57b53],
    [0x3ff11301d0125b51, 0xbc96c51039449b3a],
    [0x3ff1429aaea92de0, 0xbc932fbf9af1369e],
    [0x3ff172b83c7d517b, 0xbc819041b9d78a76],
    [0x3ff1a35beb6fcb75, 0x3c8e5b4c7b4968e4],
    [0x3ff1d4873168b9aa, 0x3c9e016e00a2643c],
    [0x3ff2063b88628cd6, 0x3c8dc775814a8495],
    [0x3ff2387a6e756238, 0x3c99b07eb6c70573],
    [0x3ff26b4565e27cdd, 0x3c82bd339940e9d9],
    [0x3ff29e9df51fdee1, 0x3c8612e8afad1255],
    [0x3ff2d285a6e4030b, 0x3c90024754db41d5],
    [0x3ff306fe0a31b715, 0x3c86f46ad23182e4],
    [0x3ff33c08b26416ff, 0x3c932721843659a6],
    [0x3ff371a7373aa9cb, 0xbc963aeabf42eae2],
    [0x3ff3a7db34e59ff7, 0xbc75e436d661f5e3],
    [0x3ff3dea64c123422, 0x3c8ada0911f09ebc],
    [0x3ff4160a21f72e2a, 0xbc5ef3691c309278],
    [0x3ff44e086061892d, 0x3c489b7a04ef80d0],
    [0x3ff486a2b5c13cd0, 0x3c73c1a3b69062f0],
    [0x3ff4bfdad5362a27, 0x3c7d4397afec42e2],
    [0x3ff4f9b2769d2ca7, 0xbc94b309d25957e3],
    [0x3ff5342b569d4f82, 0xbc807abe1db13cad],
    [0x3ff56f4736b527da, 0x3c99bb2c011d93ad],
    [0x3ff5ab07dd485429, 0x3c96324c054647ad],
    [0x3ff5e76f15ad2148, 0x3c9ba6f93080e65e],
    [0x3ff6247eb03a5585, 0xbc9383c17e40b497],
    [0x3ff6623882552225, 0xbc9bb60987591c34],
    [0x3ff6a09e667f3bcd, 0xbc9bdd3413b26456],
    [0x3ff6dfb23c651a2f, 0xbc6bbe3a683c88ab],
    [0x3ff71f75e8ec5f74, 0xbc816e4786887a99],
    [0x3ff75feb564267c9, 0xbc90245957316dd3],
    [0x3ff7a11473eb0187, 0xbc841577ee04992f],
    [0x3ff7e2f336cf4e62, 0x3c705d02ba15797e],
    [0x3ff82589994cce13, 0xbc9d4c1dd41532d8],
    [0x3ff868d99b4492ed, 0xbc9fc6f89bd4f6ba],
    [0x3ff8ace5422aa0db, 0x3c96e9f156864b27],
    [0x3ff8f1ae99157736, 0x3c85cc13a2e3976c],
    [0x3ff93737b0cdc5e5, 0xbc675fc781b57ebc],
    [0x3ff97d829fde4e50, 0xbc9d185b7c1b85d1],
    [0x3ff9c49182a3f090, 0x3c7c7c46b071f2be],
    [0x3ffa0c667b5de565, 0xbc9359495d1cd533],
    [0x3ffa5503b23e255d, 0xbc9d2f6edb8d41e1],
    [0x3ffa9e6b5579fdbf, 0x3c90fac90ef7fd31],
    [0x3ffae89f995ad3ad, 0x3c97a1cd345dcc81],
    [0x3ffb33a2b84f15fb, 0xbc62805e3084d708],
    [0x3ffb7f76f2fb5e47, 0xbc75584f7e54ac3b],
    [0x3ffbcc1e904bc1d2, 0x3c823dd07a2d9e84],
    [0x3ffc199bdd85529c, 0x3c811065895048dd],
    [0x3ffc67f12e57d14b, 0x3c92884dff483cad],
    [0x3ffcb720dcef9069, 0x3c7503cbd1e949db],
    [0x3ffd072d4a07897c, 0xbc9cbc3743797a9c],
    [0x3ffd5818dcfba487, 0x3c82ed02d75b3707],
    [0x3ffda9e603db3285, 0x3c9c2300696db532],
    [0x3ffdfc97337b9b5f, 0xbc91a5cd4f184b5c],
    [0x3ffe502ee78b3ff6, 0x3c839e8980a9cc8f],
    [0x3ffea4afa2a490da, 0xbc9e9c23179c2893],
    [0x3ffefa1bee615a27, 0x3c9dc7f486a4b6b0],
    [0x3fff50765b6e4540, 0x3c99d3e12dd8a18b],
    [0x3fffa7c1819e90d8, 0x3c874853f3a5931e],
];

/// `e^x`, inlined: Tang's table-driven method (ACM TOMS 15, 1989). With
/// `k = round(64 x / ln 2)`, `x = k ln 2 / 64 + r` and `|r| ≤ ln 2 / 128` (plus the
/// rounding of the product), so `e^x = 2^{⌊k/64⌋} · 2^{(k mod 64)/64} · e^r`, the middle
/// factor from [`EXP_TABLE`] and `e^r − 1` by its Taylor polynomial through `r^6`. No
/// division and no call: about 35 instructions where the backend's `exp` (a rational
/// approximation with a division) takes 60 and a call that spills every live register.
///
/// # Numerics
///
/// For `|x| ≤ 708`: `ln 2 / 64 = L_hi + L_lo` with `L_hi` of 36 significant bits, so
/// `k L_hi` is exact for `|k| < 2^17` and `x − k L_hi` is exact (a multiple of the ulp
/// of `x`, no larger than `|x|`); `r` carries the rounding of `k L_lo` and its own, both
/// below `2^{−60}`. The omitted Taylor terms are below `r^7/7! ≤ 3e−20`. With
/// `2^{j/64} = hi + lo`, the result is `hi + (hi p + lo)`, `p ≈ e^r − 1`, `|p| < 0.0055`:
/// the bracket's roundings are below `2^{−59}` relative to the result, so all but the
/// final rounding stays under 0.02 ulp and the error is below 0.52 ulp (0.51 ulp the
/// largest measured over 40,000 points of `[−708, 708]` and `[−1, 1]` against 120-bit
/// mpmath; tests: within 1 ulp of the backend's `exp`, an independent algorithm, over
/// a dense sweep, and against a 256-bit oracle in the accuracy table). The scaling by
/// `2^{⌊k/64⌋}` is exact. Outside `|x| ≤ 708` (the ends of the range, subnormal
/// results, overflow, infinities and NaN) it is the backend's `exp`.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    if !(x.abs() <= EXP_REDUCED) {
        return exp_outside(x);
    }
    const STEPS_PER_LN2: f64 = 64.0 * core::f64::consts::LOG2_E;
    const L_HI: f64 = f64::from_bits(0x3f86_2e42_fefa_0000);
    const L_LO: f64 = f64::from_bits(0x3d1c_f79a_bc9e_3b3a);
    // 1.5 · 2^52: adding it rounds to an integer, held in the low bits of the sum, for
    // any |value| < 2^51.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * STEPS_PER_LN2 + SHIFT;
    let k = shifted - SHIFT;
    let r = (x - k * L_HI) - k * L_LO;
    // e^r − 1 = r + r² (1/2 + r/6 + r²/24 + r³/120 + r⁴/720).
    let r2 = r * r;
    let inner =
        (0.5 + r * (1.0 / 6.0)) + r2 * ((1.0 / 24.0 + r * (1.0 / 120.0)) + r2 * (1.0 / 720.0));
    let p = r + r2 * inner;
    // k in two's complement in the low mantissa bits of `shifted`: j = k mod 64 and
    // ⌊k/64⌋ (|k| < 2^17, far inside the 51 bits the shift leaves).
    let k_bits = shifted.to_bits().wrapping_sub(SHIFT.to_bits());
    let [hi, lo] = EXP_TABLE[(k_bits & 63) as usize].map(f64::from_bits);
    let e = hi + (hi * p + lo);
    // Scale by 2^⌊k/64⌋ in the exponent field (the result stays normal for |x| ≤ 708).
    let exponent_step = ((k_bits as i64) >> 6) as u64;
    f64::from_bits(e.to_bits().wrapping_add(exponent_step << 52))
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
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_max_sd, _mm_set_sd};
        // SAFETY: built only where the target enables SSE2; no memory is touched.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(a), _mm_set_sd(b)))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        if a > b { a } else { b }
    }
}

/// `if a < b { a } else { b }`: `b` when either is NaN. One `minsd` on x86-64.
#[inline(always)]
pub fn min_or_second(a: f64, b: f64) -> f64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_min_sd, _mm_set_sd};
        // SAFETY: built only where the target enables SSE2; no memory is touched.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b)))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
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

/// `a b` exactly, as `hi + lo` (Dekker 1971, by splitting each factor in halves of 26
/// bits: the x86-64 baseline has no FMA). Exact for factors below `2^995` whose product
/// neither overflows nor comes near underflow (the low halves' product must stay
/// normal: `|a b|` above about `2^-969`); non-finite parts beyond `2^995`.
#[inline]
pub(crate) fn two_product(a: f64, b: f64) -> (f64, f64) {
    let split = |x: f64| {
        let c = 134_217_729.0 * x;
        let hi = c - (c - x);
        (hi, x - hi)
    };
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// `a b − c d` with an error of a few ulp of the result plus `O(ε²) max(|a b|, |c d|)`,
/// however much the two products cancel: both products error-free ([`two_product`]),
/// their leading difference with its rounding recovered (TwoSum), then the small parts
/// added. (For the cross products of edges more than 1e-12 rad apart the second term is
/// far below the first.) Non-finite where [`two_product`] is.
#[inline]
pub(crate) fn difference_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let (p, e) = two_product(a, b);
    let (q, f) = two_product(c, d);
    let s = p - q;
    let back = s - p;
    let t = (p - (s - back)) + (-q - back);
    s + (t + (e - f))
}

/// Whether `u` is a valid uniform number, in `[0, 1)`.
#[inline]
pub fn is_unit_interval(u: f64) -> bool {
    (0.0..1.0).contains(&u)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    /// The distance in ulps between two positive finite doubles.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    /// A different algorithm (libm's: a rational approximation of `e^r` after the same
    /// kind of reduction) with an error below 1 ulp: two results within 1 ulp of the
    /// truth are the two doubles around it, so they differ by 1 ulp at most.
    #[test]
    fn exp_agrees_with_the_backend_within_one_ulp() {
        let mut xs: Vec<f64> = Vec::new();
        // A uniform sweep of the reduced range, both signs.
        let n = 1 << 20;
        xs.extend((0..=n).map(|i| -EXP_REDUCED + 2.0 * EXP_REDUCED * f64::from(i) / f64::from(n)));
        // Tiny arguments, log-uniform from 1e-300 to 1, both signs.
        xs.extend((0..4000).flat_map(|i| {
            let x = 10f64.powf(-300.0 + 300.0 * f64::from(i) / 4000.0);
            [x, -x]
        }));
        // Around the reduction's switching points (k ± ½) ln 2, a few ulps either side.
        for k in -1022..=1022 {
            let x = (f64::from(k) + 0.5) * core::f64::consts::LN_2;
            let mut y = x;
            for _ in 0..4 {
                xs.extend([y, -y]);
                y = f64::from_bits(y.to_bits() + 1);
            }
            let mut y = x;
            for _ in 0..4 {
                y = f64::from_bits(y.to_bits() - 1);
                xs.extend([y, -y]);
            }
        }
        xs.extend([EXP_REDUCED, -EXP_REDUCED, 0.0, -0.0]);
        let mut worst = (0, 0.0);
        for &x in xs.iter().filter(|x| x.abs() <= EXP_REDUCED) {
            let d = ulps(exp(x), libm::exp(x));
            if d > worst.0 {
                worst = (d, x);
            }
        }
        assert!(
            worst.0 <= 1,
            "exp({:e}) differs from libm by {} ulps",
            worst.1,
            worst.0
        );
    }

    /// The table by a separate route: `T_j² = T_{2j}` for `j < 32` and `2 T_{2j−64}`
    /// beyond, in double-double arithmetic, with `T_0 = 1`. Every `j` reaches 0 by
    /// doubling modulo 64, so these relations fix each entry as a chain of square
    /// roots of 2 (each halving the error): holding to 2^{−100} they pin every entry to
    /// better than that. Also: `lo` is below half an ulp of `hi`.
    #[test]
    fn exp_table_squares_into_itself() {
        let t = |j: usize| EXP_TABLE[j].map(f64::from_bits);
        assert_eq!(t(0), [1.0, 0.0]);
        for j in 0..64 {
            let [hi, lo] = t(j);
            assert_eq!(hi + lo, hi, "entry {j} is not normalised");
            let (p, e) = two_product(hi, hi);
            let (sq_hi, sq_lo) = (p, e + 2.0 * hi * lo);
            let [th, tl] = t(2 * j % 64);
            let scale = if 2 * j >= 64 { 2.0 } else { 1.0 };
            let diff = (sq_hi - scale * th) + (sq_lo - scale * tl);
            assert!(
                diff.abs() <= 2f64.powi(-100) * th,
                "entry {j}: T² − T[{}] = {diff:e}",
                2 * j % 64
            );
        }
    }

    /// Values fixed by definition, and the limits handed to the backend.
    #[test]
    fn exp_exact_values_and_limits() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(-1000.0), 0.0);
        assert_eq!(exp(1000.0), f64::INFINITY);
        // 709.78 is just below ln(f64::MAX) = 709.782712893384: finite, handed on.
        assert!(exp(709.78).is_finite());
        // e^{k ln 2} for integer k is 2^k up to the rounding of k ln 2 (≤ ½ ulp of a
        // number below 708, i.e. a relative 2^{-44} at most).
        for k in [-1000, -100, -1, 1, 100, 1000] {
            let x = f64::from(k) * core::f64::consts::LN_2;
            let rel = (exp(x) / 2f64.powi(k) - 1.0).abs();
            assert!(rel < 1e-13, "k = {k}: {rel:e}");
        }
    }
}
