//! Transmittance in a homogeneous medium, its integrals along a chord, and free-flight
//! sampling.
//!
//! Notation of Bitterli & Jarosz 2017, *Beyond Points and Beams*, and Jarosz et al.
//! 2011: `Tr(t) = exp(-σ_t t)`; a chord is an interval `[s0, s1]` of a camera
//! segment's parameter.

use crate::math;

/// Transmittance `Tr(t) = exp(-σ_t t)` over a distance `t`.
///
/// Equal to the survival probability `P(ℓ > t)` of a free-flight length sampled with
/// the same `σ_t` (see [`sample_free_flight`]).
///
/// # Numerics
///
/// `None` unless `σ_t ≥ 0`, `t ≥ 0` and both are finite. The result is in `[0, 1]`;
/// it underflows to 0 beyond an optical depth of about 745.
///
/// ```
/// use photon_kernels::transmittance::transmittance;
/// assert_eq!(transmittance(0.5, 2.0), Some((-1.0f64).exp()));
/// assert_eq!(transmittance(-1.0, 2.0), None);
/// ```
#[inline]
#[must_use]
pub fn transmittance(sigma_t: f64, t: f64) -> Option<f64> {
    (is_coefficient(sigma_t) && is_coefficient(t)).then(|| math::exp(-sigma_t * t))
}

/// The chord integral `∫_{s0}^{s1} e^{-σ_t s} ds`.
///
/// This is the analytic part of the control variate (supplement Eq. 9) and the
/// point–beam 3D blur of Jarosz et al. 2011, Eq. 11.
///
/// # Numerics
///
/// Written as `e^{-σ_t s0} · Δ · (1 - e^{-σ_t Δ}) / (σ_t Δ)` with `Δ = s1 - s0`, the
/// last factor through `expm1`, so it keeps full relative accuracy from `σ_t Δ = 1e-12`
/// (where the naive difference of exponentials loses every digit) to `σ_t Δ = 1e4`,
/// and is exactly `Δ` at `σ_t = 0`. `None` unless `σ_t ≥ 0`, `s0 ≤ s1`, all finite, and
/// the result is finite (a very negative `s0` can overflow `e^{-σ_t s0}`).
///
/// ```
/// use photon_kernels::transmittance::chord_integral;
/// let exact = ((-1.0f64).exp() - (-3.0f64).exp()) / 2.0;
/// approx::assert_relative_eq!(chord_integral(2.0, 0.5, 1.5).unwrap(), exact, max_relative = 1e-15);
/// assert_eq!(chord_integral(0.0, 1.0, 4.0), Some(3.0));
/// ```
#[inline]
#[must_use]
pub fn chord_integral(sigma_t: f64, s0: f64, s1: f64) -> Option<f64> {
    if !is_coefficient(sigma_t) {
        return None;
    }
    affine_chord_integral(0.0, sigma_t, s0, s1)
}

/// The integral `∫_{s0}^{s1} exp(-(c0 + c1 s)) ds` of an exponential of an affine
/// function.
///
/// Products of exponentials along a chord — camera transmittance times the distance
/// throughputs of long photon-plane edges, or a chromatic medium sampled at another
/// `σ_t` — collapse to this form, so the exact chord integral needs no centre
/// approximation (compare supplement Eqs. 4–5).
///
/// # Numerics
///
/// For an optical depth `τ = |c1| Δ ≤ 1` (every thin slab), as
/// `Δ e^{-(c0 + c1 s_near + τ/2)} · sinh(τ/2)/(τ/2)` about the midpoint, the last factor a
/// polynomial accurate to about an ulp and the sum in the exponent compensated (its
/// rounding applied as a factor): one `exp` in all. Above, from the endpoint
/// where the integrand is largest, as
/// `e^{-(c0 + c1 s_near)} · (1 - e^{-τ}) / |c1|` with `expm1` (the same as
/// `Δ (1 − e^{−τ}) / τ`, without the overflow of `τ` for a huge rate). In both forms no
/// intermediate overflows when the result does not (the midpoint's integrand is below
/// the largest one), and the small-`τ` limit is exact (`c1 = 0` gives `Δ e^{-c0}`).
/// `None` unless all inputs are finite, `s0 ≤ s1` and the result is finite. `c1` may
/// have either sign.
///
/// ```
/// use photon_kernels::transmittance::affine_chord_integral;
/// // ∫_0^1 e^{s} ds = e - 1
/// approx::assert_relative_eq!(
///     affine_chord_integral(0.0, -1.0, 0.0, 1.0).unwrap(),
///     core::f64::consts::E - 1.0,
///     max_relative = 1e-15
/// );
/// ```
#[inline]
#[must_use]
pub fn affine_chord_integral(c0: f64, c1: f64, s0: f64, s1: f64) -> Option<f64> {
    if !(c0.is_finite() && c1.is_finite() && s0.is_finite() && s1.is_finite() && s0 <= s1) {
        return None;
    }
    let value = affine_chord_integral_unchecked(c0, c1, s0, s1);
    value.is_finite().then_some(value)
}

/// [`affine_chord_integral`] without its input and result tests, for the estimators,
/// whose inputs are checked once and whose final value is tested for finiteness:
/// for finite inputs with `s0 ≤ s1` the same value, and otherwise a non-finite one or
/// a finite limit (0 for an infinite exponent), never a panic.
#[inline(always)]
pub(crate) fn affine_chord_integral_unchecked(c0: f64, c1: f64, s0: f64, s1: f64) -> f64 {
    let delta = s1 - s0;
    let tau = c1.abs() * delta;
    // `τ/2`, as `0.5 τ` (the halving is exact but for a subnormal rate, where `exp` is
    // 1 anyway), with the rate halved before the length is known, so the midpoint's
    // exponent does not wait for `τ` as well.
    let half = (0.5 * c1.abs()) * delta;
    // The exponent at the endpoint with the larger integrand (for c1 ≥ 0 that is s0).
    let start = if c1 >= 0.0 { s0 } else { s1 };
    let near = c0 + c1 * start;
    if tau <= math::SINH_RATIO_MAX_DEPTH {
        // The midpoint's exponent is τ/2 above it. Its sum's rounding (up to
        // ε |near| / 2, not small for a distant chord) is recovered exactly (TwoSum) and
        // applied to first order, `e^{−err} = 1 − err` to O(ε²): the result then carries
        // only the rounding of `near` itself, as the `expm1` form does.
        let x = near + half;
        let back = x - near;
        let err = (near - (x - back)) + (half - back);
        // Two products after the exponential (so the other factors are ready when it
        // is), `Δ e^{−x}` first: it is below the result, so nothing overflows before.
        (delta * math::exp(-x)) * ((1.0 - err) * math::sinh_ratio_half(tau))
    } else {
        // `Δ (1 − e^{−τ}) / τ` as `(1 − e^{−τ}) / |c1|`: no overflow of `τ` (which
        // would give 0 for a finite `1 / |c1|`) and one rounding fewer.
        math::exp(-near) * (-math::expm1(-tau) / c1.abs())
    }
}

/// Samples a free-flight length `ℓ = -ln(1 - u) / σ_t`, with pdf `σ_t Tr(ℓ)`.
///
/// # Numerics
///
/// `ln(1 - u)` is evaluated as `log1p(-u)`, exact for small `u`. `None` unless
/// `σ_t > 0` is finite and `u ∈ [0, 1)` (at `σ_t = 0` the photon never collides), and
/// `None` where the length overflows (`σ_t` below about 1e-307).
///
/// ```
/// use photon_kernels::transmittance::sample_free_flight;
/// assert_eq!(sample_free_flight(2.0, 0.0), Some(0.0));
/// assert_eq!(sample_free_flight(0.0, 0.5), None);
/// ```
#[inline]
#[must_use]
pub fn sample_free_flight(sigma_t: f64, u: f64) -> Option<f64> {
    if !(sigma_t > 0.0 && sigma_t.is_finite() && math::is_unit_interval(u)) {
        return None;
    }
    // A subnormal-small σ_t can overflow the quotient: no finite length to return.
    let length = -math::log1p(-u) / sigma_t;
    length.is_finite().then_some(length)
}

/// The pdf `σ_t Tr(ℓ)` of [`sample_free_flight`].
///
/// # Numerics
///
/// `None` unless `σ_t ≥ 0`, `ℓ ≥ 0`, both finite.
#[inline]
#[must_use]
pub fn free_flight_pdf(sigma_t: f64, length: f64) -> Option<f64> {
    transmittance(sigma_t, length).map(|tr| sigma_t * tr)
}

/// The cumulative distribution `P(ℓ ≤ t) = 1 - Tr(t)` of [`sample_free_flight`];
/// its survival probability `P(ℓ > t)` is [`transmittance`].
///
/// # Numerics
///
/// `-expm1(-σ_t t)`, accurate for tiny optical depths. `None` unless `σ_t ≥ 0`,
/// `t ≥ 0`, both finite.
#[inline]
#[must_use]
pub fn free_flight_cdf(sigma_t: f64, t: f64) -> Option<f64> {
    (is_coefficient(sigma_t) && is_coefficient(t)).then(|| -math::expm1(-sigma_t * t))
}

/// Samples a parameter `s ∈ [s0, s1]` with pdf `p(s) ∝ Tr(s)` on the chord, for camera
/// points along a segment. Returns `(s, Tr(s) / p(s))`.
///
/// The weight `Tr(s) / p(s)` is the same for every `s`: it is the
/// [`chord_integral`] over `[s0, s1]`.
///
/// # Numerics
///
/// The offset `-log1p(u · expm1(-σ_t Δ)) / σ_t` keeps relative accuracy for optical
/// depths from 1e-12 to 1e4 and becomes `u Δ` at `σ_t = 0`. `None` unless `σ_t ≥ 0`,
/// `s0 ≤ s1`, all finite, `u ∈ [0, 1)`, and the weight is finite. The interval is
/// closed: `s1` itself is returned for `s0 = s1`, and where rounding carries `s0 +
/// offset` to `s1` or past it (clamped), for `u` near 1 — within about `ulp(s1) / Δ` of
/// it in a thin medium, so a whole range of `u` for a chord short beside `|s1|`.
#[inline]
#[must_use]
pub fn sample_chord(sigma_t: f64, s0: f64, s1: f64, u: f64) -> Option<(f64, f64)> {
    if !math::is_unit_interval(u) {
        return None;
    }
    let weight = chord_integral(sigma_t, s0, s1)?;
    let delta = s1 - s0;
    let tau = sigma_t * delta;
    let offset = if tau == 0.0 {
        u * delta
    } else {
        // -log1p(u expm1(-τ)) / τ ∈ [0, 1), times Δ.
        delta * (-math::log1p(u * math::expm1(-tau)) / tau)
    };
    // Rounding may push `s0 + offset` to `s1` or past it; keep the closed interval.
    let s = (s0 + offset).min(s1);
    Some((s, weight))
}

#[inline]
fn is_coefficient(x: f64) -> bool {
    x >= 0.0 && x.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chord_integral_over_the_whole_range_does_not_overflow_before_its_value() {
        // A review's repro: the chord `[0, f64::MAX]` at the subnormal `σ = 3.48e-310`
        // (τ = 0.0625). Closed form `(1 − e^{−τ}) / σ` (`expm1` of the std library, a
        // different implementation), 1.74e308, in range; a product `Δ · …` taken
        // before `e^{−x}` overflowed on the way.
        let sigma = f64::from_bits(0x0000_4000_0000_0000);
        let tau = sigma * f64::MAX;
        let want = -(-tau).exp_m1() / sigma;
        let got = chord_integral(sigma, 0.0, f64::MAX).expect("a finite value");
        assert!((got / want - 1.0).abs() < 1e-14, "{got:e} against {want:e}");
    }

    #[test]
    fn affine_chord_integral_of_a_huge_rate() {
        // Closed form: `(1 − e^{−c1 Δ}) / c1` with `e^{−c1 Δ} = 0` in f64, so exactly
        // `1 / c1` to the division's rounding, although `τ = c1 Δ` overflows (it gave 0
        // while the integral was formed as `Δ (1 − e^{−τ}) / τ`); from the far end of a
        // falling exponent by symmetry, `e^{c1 s1} / c1` for `c1 < 0`.
        assert_eq!(
            affine_chord_integral(0.0, 1e300, 0.0, 1e10),
            Some(1.0 / 1e300)
        );
        assert_eq!(
            affine_chord_integral(0.0, 2e305, 0.0, 3e42),
            Some(1.0 / 2e305)
        );
        assert_eq!(
            affine_chord_integral(0.0, -1e300, -1e10, 0.0),
            Some(1.0 / 1e300)
        );
    }

    #[test]
    fn chord_integral_is_additive() {
        // ∫_a^c = ∫_a^b + ∫_b^c holds for the exact integral; the two routes share no
        // rounding, so agreement to a few ulp checks the formula's conditioning.
        for &sigma in &[0.0, 1e-12, 0.3, 7.0, 1e3] {
            let whole = chord_integral(sigma, 0.25, 2.0).unwrap();
            let parts = chord_integral(sigma, 0.25, 1.1).unwrap()
                + chord_integral(sigma, 1.1, 2.0).unwrap();
            assert!(
                (whole - parts).abs() <= 4.0 * f64::EPSILON * whole,
                "σ = {sigma}"
            );
        }
    }

    #[test]
    fn affine_reduces_to_plain() {
        let a = affine_chord_integral(0.0, 1.7, 0.2, 0.9).unwrap();
        let b = chord_integral(1.7, 0.2, 0.9).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(chord_integral(1.0, 2.0, 1.0), None);
        assert_eq!(chord_integral(f64::NAN, 0.0, 1.0), None);
        assert_eq!(affine_chord_integral(0.0, -1e3, 0.0, 1e3), None); // overflow
        assert_eq!(transmittance(1.0, f64::INFINITY), None);
        assert_eq!(sample_chord(1.0, 0.0, 1.0, 1.0), None);
    }

    #[test]
    fn sample_chord_stays_inside() {
        for &sigma in &[0.0, 1e-9, 1.0, 1e4] {
            for i in 0..100 {
                let u = i as f64 / 100.0;
                let (s, w) = sample_chord(sigma, 1.0, 3.0, u).unwrap();
                assert!((1.0..=3.0).contains(&s));
                assert_eq!(w, chord_integral(sigma, 1.0, 3.0).unwrap());
            }
        }
    }
}
