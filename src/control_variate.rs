//! Chord integrals with visibility: `∫_{s−}^{s+} V(s) T(s) ds` for a throughput
//! `T(s) = exp(−(c0 + c1 s))`, by the control variate of the supplement (Eqs. 6–10) or
//! by naive Monte Carlo.
//!
//! With the camera transmittance alone, `T = Tr` (`c0 = 0`, `c1 = σ_t`). Long photon
//! edges and chromatic media multiply in further exponentials of affine functions of
//! `s`, which fold into `c0`, `c1`: the `*_affine` forms integrate that exact integrand
//! instead of freezing the plane's throughputs at the chord's centre (supplement
//! Eqs. 4–5), at no extra cost.
//!
//! Both estimators draw `s_i` uniformly on the chord, as the paper's implementation
//! does, from caller-supplied uniform numbers `u_i ∈ [0, 1)`, one visibility query per
//! sample. (Sampling `s_i ∝ T` instead would make the two estimators identical:
//! `analytic × mean V`.)

use crate::geometry::{Affine, Chord};
use crate::math;
use crate::transmittance::{affine_chord_integral, affine_chord_integral_unchecked};

/// Which estimator of the occluded chord integral to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ChordSampling {
    /// Analytic integral plus `(V − 1) T / p` (supplement Eq. 10): exact when nothing
    /// occludes the chord.
    #[default]
    ControlVariate,
    /// Plain `V T / p`.
    Naive,
}

/// An estimate of an occluded chord integral.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChordEstimate {
    /// The estimate of `∫ V T ds`.
    pub value: f64,
    /// The unoccluded integral `∫ T ds`, in closed form.
    pub analytic: f64,
    /// How many visibility queries were made.
    pub shadow_rays: u32,
}

/// Supplement Eq. (10) for `T = Tr`:
/// `(e^{−σ_t s−} − e^{−σ_t s+}) / σ_t + (1/N) Σ (V(s_i) − 1) Tr(s_i) / p(s_i)`,
/// `p = 1/(s+ − s−)`, `N = u.len()`.
///
/// Unbiased for `∫ V Tr ds` for any visibility; equal to the analytic term, with zero
/// variance, when every sample is visible. `visible(s)` is asked once per sample.
///
/// # Numerics
///
/// The analytic term is [`chord_integral`](crate::transmittance::chord_integral)'s:
/// accurate from optical depth 1e-12 to 1e4. The correction evaluates `Tr` only for
/// occluded samples. `None` unless `σ_t ≥ 0`, the chord is finite and ordered, `u` is
/// non-empty with every entry in `[0, 1)`, and the result is finite.
///
/// ```
/// use photon_kernels::control_variate::control_variate;
/// use photon_kernels::geometry::Chord;
/// let chord = Chord { s_minus: 1.0, s_plus: 2.0 };
/// let all = control_variate(0.5, chord, &[0.3], |_| true).unwrap();
/// assert_eq!(all.value, all.analytic);
/// let none = control_variate(0.5, chord, &[0.3], |_| false).unwrap();
/// assert!(none.value < all.value);
/// ```
#[inline]
pub fn control_variate(
    sigma_t: f64,
    chord: Chord,
    u: &[f64],
    visible: impl FnMut(f64) -> bool,
) -> Option<ChordEstimate> {
    if !(sigma_t >= 0.0) {
        return None;
    }
    control_variate_affine(
        Affine {
            at0: 0.0,
            rate: sigma_t,
        },
        chord,
        u,
        visible,
    )
}

/// Naive Monte Carlo `(1/N) Σ V(s_i) Tr(s_i) / p(s_i)` of the same integral as
/// [`control_variate`], with the same samples.
///
/// # Numerics
///
/// As [`control_variate`].
#[inline]
pub fn naive(
    sigma_t: f64,
    chord: Chord,
    u: &[f64],
    visible: impl FnMut(f64) -> bool,
) -> Option<ChordEstimate> {
    if !(sigma_t >= 0.0) {
        return None;
    }
    naive_affine(
        Affine {
            at0: 0.0,
            rate: sigma_t,
        },
        chord,
        u,
        visible,
    )
}

/// Eq. (10) for the exact integrand `T(s) = exp(−(c0 + c1 s))` with
/// `exponent = Affine { at0: c0, rate: c1 }`: analytic
/// [`affine_chord_integral`] plus `(1/N) Σ (V(s_i) − 1) T(s_i) / p(s_i)`.
///
/// # Numerics
///
/// As [`control_variate`]; `c1` may be negative.
#[inline]
pub fn control_variate_affine(
    exponent: Affine,
    chord: Chord,
    u: &[f64],
    visible: impl FnMut(f64) -> bool,
) -> Option<ChordEstimate> {
    estimate(exponent, chord, u, visible, ChordSampling::ControlVariate)
}

/// Naive Monte Carlo of `∫ V T ds` for `T(s) = exp(−(c0 + c1 s))`.
///
/// # Numerics
///
/// As [`control_variate`].
#[inline]
pub fn naive_affine(
    exponent: Affine,
    chord: Chord,
    u: &[f64],
    visible: impl FnMut(f64) -> bool,
) -> Option<ChordEstimate> {
    estimate(exponent, chord, u, visible, ChordSampling::Naive)
}

/// Either estimator of `∫ V T ds`, chosen at run time (a renderer's `--no-cv`).
///
/// # Numerics
///
/// As [`control_variate`].
#[inline]
pub fn estimate(
    exponent: Affine,
    chord: Chord,
    u: &[f64],
    visible: impl FnMut(f64) -> bool,
    sampling: ChordSampling,
) -> Option<ChordEstimate> {
    if !valid_samples(u) {
        return None;
    }
    let analytic = affine_chord_integral(exponent.at0, exponent.rate, chord.s_minus, chord.s_plus)?;
    let mc = sample_sum(exponent, chord, u, visible, sampling);
    let value = match sampling {
        ChordSampling::ControlVariate => analytic - mc,
        ChordSampling::Naive => mc,
    };
    value.is_finite().then_some(ChordEstimate {
        value,
        analytic,
        shadow_rays: u.len() as u32,
    })
}

/// The estimate's value alone, for the estimators: `u` is tested (`None` if empty or
/// outside `[0, 1)`), nothing else is, and naive sampling skips the analytic term. The
/// caller checks its final value for finiteness (a non-finite input gives a
/// non-finite value or a finite limit, never a panic); `exponent` and `chord` come from
/// its own validated geometry, with `chord` ordered.
#[inline(always)]
#[cfg_attr(not(any(feature = "planes", feature = "volumes")), allow(dead_code))]
pub(crate) fn estimate_value(
    exponent: Affine,
    chord: Chord,
    u: &[f64],
    visible: impl FnMut(f64) -> bool,
    sampling: ChordSampling,
) -> Option<f64> {
    if !valid_samples(u) {
        return None;
    }
    let mc = sample_sum(exponent, chord, u, visible, sampling);
    Some(match sampling {
        ChordSampling::ControlVariate => {
            affine_chord_integral_unchecked(
                exponent.at0,
                exponent.rate,
                chord.s_minus,
                chord.s_plus,
            ) - mc
        }
        ChordSampling::Naive => mc,
    })
}

/// Whether `u` is a non-empty list of uniform numbers in `[0, 1)`.
#[inline(always)]
fn valid_samples(u: &[f64]) -> bool {
    !u.is_empty() && u.iter().all(|&u| math::is_unit_interval(u))
}

/// `(Δ/N) Σ T(s_i)` over the samples that count: the occluded ones for the control
/// variate (`V − 1 = −1`), the visible ones for naive sampling. `visible(s)` is asked
/// once per sample.
#[inline(always)]
fn sample_sum(
    exponent: Affine,
    chord: Chord,
    u: &[f64],
    mut visible: impl FnMut(f64) -> bool,
    sampling: ChordSampling,
) -> f64 {
    let mut sum = 0.0;
    for &u in u {
        let s = chord.lerp(u);
        let v = visible(s);
        let counts = match sampling {
            ChordSampling::ControlVariate => !v,
            ChordSampling::Naive => v,
        };
        if counts {
            sum += math::exp(-exponent.at(s));
        }
    }
    // Nothing counted (every sample visible, for the control variate): no division.
    if sum == 0.0 {
        0.0
    } else {
        chord.length() * sum / u.len() as f64
    }
}
