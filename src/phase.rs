//! Phase functions: isotropic and Henyey–Greenstein, each as value, sample and pdf.
//!
//! `cos = w_in · w_out` of two directions of propagation; `f_p` is normalised over
//! the sphere, `∫ f_p dω = 1`. Both functions are sampled exactly, so the pdf of a
//! sampled direction (per unit solid angle) is the value itself and the phase ratio at
//! a swept vertex is 1.

use core::f64::consts::{FRAC_1_PI, TAU};

use glam::DVec3;

use crate::geometry::orthonormal_basis;
use crate::math;

/// `1 / (4π)`, the isotropic phase function.
pub const INV_4PI: f64 = 0.25 * FRAC_1_PI;

/// A phase function of the angle between incoming and outgoing propagation directions.
///
/// The estimators are generic over it, so an isotropic medium pays nothing for phase
/// evaluation: [`Isotropic::eval`] is a constant the optimiser folds in, and the dot
/// product that feeds it is never computed.
pub trait Phase: Copy {
    /// Whether `eval` is the constant `1 / (4π)`.
    const ISOTROPIC: bool;

    /// The value `f_p(cos)` per steradian.
    ///
    /// # Numerics
    ///
    /// `cos` is clamped to `[-1, 1]` (a dot product of unit vectors may leave it by an
    /// ulp); `None` if `cos` is NaN.
    fn eval(&self, cos: f64) -> Option<f64>;

    /// Samples the cosine of the scattering angle from a uniform `u ∈ [0, 1)`, with
    /// density `2π f_p(cos)` over `cos ∈ [-1, 1]`. Returns `(cos θ, sin θ)`.
    ///
    /// # Numerics
    ///
    /// Both computed without cancellation. `None` if `u ∉ [0, 1)`.
    fn sample_cos(&self, u: f64) -> Option<(f64, f64)>;

    /// Samples an outgoing direction for the incoming propagation direction `w_in`
    /// (unit) from two uniform numbers; its pdf per steradian is
    /// [`eval`](Phase::eval)`(w_in · w_out)`.
    ///
    /// # Numerics
    ///
    /// `None` if `w_in` is not finite or a uniform number is outside `[0, 1)`. The
    /// result is unit to a few ulp; `debug_assert!` checks `w_in` is unit.
    #[inline]
    fn sample(&self, w_in: DVec3, u: [f64; 2]) -> Option<DVec3> {
        if !w_in.is_finite() || !math::is_unit_interval(u[1]) {
            return None;
        }
        debug_assert!(
            (w_in.length_squared() - 1.0).abs() < 1e-9,
            "w_in must be unit"
        );
        let (cos, sin) = self.sample_cos(u[0])?;
        let (sin_phi, cos_phi) = math::sin_cos(TAU * u[1]);
        let (t1, t2) = orthonormal_basis(w_in);
        Some(t1 * (sin * cos_phi) + t2 * (sin * sin_phi) + w_in * cos)
    }

    /// The pdf per steradian of [`sample`](Phase::sample): `f_p(w_in · w_out)`.
    ///
    /// # Numerics
    ///
    /// `None` where [`eval`](Phase::eval) of the dot product is: for this crate's phase
    /// functions, where `w_in · w_out` is NaN (a NaN component, or `∞ · 0`). The
    /// directions are not checked: non-unit or infinite ones give `Some` (clamped).
    #[inline]
    fn pdf(&self, w_in: DVec3, w_out: DVec3) -> Option<f64> {
        self.eval(w_in.dot(w_out))
    }
}

/// The isotropic phase function `f_p = 1 / (4π)`.
///
/// ```
/// use photon_kernels::phase::{Isotropic, Phase, INV_4PI};
/// assert_eq!(Isotropic.eval(0.3), Some(INV_4PI));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Isotropic;

impl Phase for Isotropic {
    const ISOTROPIC: bool = true;

    /// # Numerics
    ///
    /// Constant; `None` only for a NaN `cos`, so that every phase function rejects
    /// the same inputs.
    #[inline]
    fn eval(&self, cos: f64) -> Option<f64> {
        (!cos.is_nan()).then_some(INV_4PI)
    }

    /// `cos = 1 - 2u`, `sin = 2 √(u (1 - u))`.
    ///
    /// # Numerics
    ///
    /// `sin` from `u (1 - u)`, not `√(1 - cos²)`, which cancels near `cos = ±1`; `cos`
    /// is exact for `u ≥ 1/4` (Sterbenz), one rounding below. `None` if `u ∉ [0, 1)`.
    #[inline]
    fn sample_cos(&self, u: f64) -> Option<(f64, f64)> {
        math::is_unit_interval(u).then(|| (1.0 - 2.0 * u, 2.0 * math::sqrt(u * (1.0 - u))))
    }
}

/// The Henyey–Greenstein phase function
/// `f_p(cos) = (1 - g²) / (4π (1 + g² - 2g cos)^{3/2})`, mean cosine `g`.
///
/// Henyey & Greenstein 1941; the sampling is the inversion of its cdf, rearranged here
/// so that it has no cancellation anywhere (see [`HenyeyGreenstein::sample_cos`]).
///
/// # Numerics
///
/// Accurate for `|g|` up to 0.9999 and beyond, and continuous into `g = 0` (no switch
/// to the isotropic sampler, which would bias small `g`).
///
/// ```
/// use photon_kernels::phase::{HenyeyGreenstein, Phase};
/// let hg = HenyeyGreenstein::new(0.9).unwrap();
/// // Forward peak: (1 - g²) / (4π (1 - g)³)
/// let peak = (1.0 - 0.81) / (4.0 * core::f64::consts::PI * 0.1f64.powi(3));
/// approx::assert_relative_eq!(hg.eval(1.0).unwrap(), peak, max_relative = 1e-13);
/// assert!(HenyeyGreenstein::new(1.0).is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HenyeyGreenstein {
    g: f64,
}

impl HenyeyGreenstein {
    /// A Henyey–Greenstein phase function with mean cosine `g`.
    ///
    /// # Numerics
    ///
    /// `None` unless `|g| < 1` (at `|g| = 1` it is a delta distribution).
    #[inline]
    #[must_use]
    pub fn new(g: f64) -> Option<Self> {
        (g.abs() < 1.0).then_some(Self { g })
    }

    /// The mean cosine `g`.
    #[inline]
    #[must_use]
    pub fn g(&self) -> f64 {
        self.g
    }

    /// `f_p` from `1 - cos` directly, for callers that have it without cancellation
    /// (a forward peak at `g → 1` lives in `1 - cos ≈ (1 - g)²`).
    ///
    /// # Numerics
    ///
    /// `one_minus_cos` is clamped to `[0, 2]`; `None` if it is NaN. For `g ≥ 0` the
    /// denominator `1 + g² - 2g cos` is formed as `(1 - g)² + 2g (1 - cos)`, a sum of
    /// non-negative terms.
    #[inline]
    #[must_use]
    pub fn eval_one_minus_cos(&self, one_minus_cos: f64) -> Option<f64> {
        if one_minus_cos.is_nan() {
            return None;
        }
        let a = one_minus_cos.clamp(0.0, 2.0);
        let g = self.g;
        if g >= 0.0 {
            Some(self.value_at_denominator((1.0 - g) * (1.0 - g) + 2.0 * g * a))
        } else {
            Some(self.value_at_denominator((1.0 + g) * (1.0 + g) - 2.0 * g * (2.0 - a)))
        }
    }

    /// `(1 - g²) / (4π d^{3/2})` for the denominator `d = 1 + g² - 2g cos`.
    #[inline]
    fn value_at_denominator(&self, d: f64) -> f64 {
        let g = self.g;
        INV_4PI * (1.0 - g) * (1.0 + g) / (d * math::sqrt(d))
    }
}

impl Phase for HenyeyGreenstein {
    const ISOTROPIC: bool = false;

    /// # Numerics
    ///
    /// The denominator is a sum of non-negative terms around the peak:
    /// `(1 - g)² + 2g (1 - cos)` for `g ≥ 0`, `(1 + g)² + 2|g| (1 + cos)` for `g < 0`,
    /// where `1 ∓ cos` is exact near the peak (Sterbenz). Relative error a few ulp
    /// times `|g| (1 ∓ cos) / d`, bounded by the conditioning of `f_p` in `cos`.
    #[inline]
    fn eval(&self, cos: f64) -> Option<f64> {
        if cos.is_nan() {
            return None;
        }
        let c = cos.clamp(-1.0, 1.0);
        let g = self.g;
        let d = if g >= 0.0 {
            (1.0 - g) * (1.0 - g) + 2.0 * g * (1.0 - c)
        } else {
            (1.0 + g) * (1.0 + g) - 2.0 * g * (1.0 + c)
        };
        Some(self.value_at_denominator(d))
    }

    /// Inverts the cdf in closed form. With `d = (1 - u)(1 + g) + u (1 - g)`
    /// (`= 1 + g - 2gu`, a sum of non-negative terms):
    ///
    /// `1 - cos = 2u (1 - g)² (1 + g(1 - u)) / d²`,
    /// `1 + cos = 2(1 - u) (1 + g)² (1 - g u) / d²`;
    ///
    /// `cos` is taken from whichever is smaller and `sin = √((1 - cos)(1 + cos))`.
    /// (Derived from the textbook inversion
    /// `cos = (1 + g² - ((1 - g²)/(1 + g - 2gu))²) / (2g)`.)
    ///
    /// # Numerics
    ///
    /// Both are products of non-negative factors, each factor itself a sum of
    /// non-negative terms once regrouped by the sign of `g` (`1 + g(1 − u) = (1 + g) − g u`
    /// for `g < 0`, `1 − g u = (1 − g) + g(1 − u)` for `g > 0`), so nothing cancels. At
    /// `g = 0` this is `cos = 1 - 2u` exactly; the textbook inversion cancels
    /// catastrophically as `g → 0`. `cos` is clamped to `[-1, 1]`; `None` if
    /// `u ∉ [0, 1)`.
    #[inline]
    fn sample_cos(&self, u: f64) -> Option<(f64, f64)> {
        if !math::is_unit_interval(u) {
            return None;
        }
        let g = self.g;
        let d = (1.0 - u) * (1.0 + g) + u * (1.0 - g);
        let inv_d2 = 1.0 / (d * d);
        // `1 + g(1 − u)` and `1 − g u`, each regrouped by the sign of g into a sum of
        // non-negative terms: `(1 + g) − g u` for g < 0, `(1 − g) + g (1 − u)` for g > 0.
        let (plus, minus) = if g >= 0.0 {
            (1.0 + g * (1.0 - u), (1.0 - g) + g * (1.0 - u))
        } else {
            ((1.0 + g) - g * u, 1.0 - g * u)
        };
        let one_minus = 2.0 * u * (1.0 - g) * (1.0 - g) * plus * inv_d2;
        let one_plus = 2.0 * (1.0 - u) * (1.0 + g) * (1.0 + g) * minus * inv_d2;
        let cos = if one_minus < one_plus {
            1.0 - one_minus
        } else {
            one_plus - 1.0
        };
        Some((cos.clamp(-1.0, 1.0), math::sqrt(one_minus * one_plus)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hg_at_zero_is_isotropic() {
        let hg = HenyeyGreenstein::new(0.0).unwrap();
        for i in 0..=20 {
            let c = -1.0 + 0.1 * i as f64;
            assert_eq!(hg.eval(c), Some(INV_4PI));
        }
        for i in 0..100 {
            let u = i as f64 / 100.0;
            let (c, s) = hg.sample_cos(u).unwrap();
            let (ci, si) = Isotropic.sample_cos(u).unwrap();
            assert!((c - ci).abs() <= f64::EPSILON && (s - si).abs() <= 2.0 * f64::EPSILON);
        }
    }

    #[test]
    fn hg_sample_is_monotone_and_bounded() {
        for &g in &[-0.9999, -0.5, 1e-9, 0.3, 0.9, 0.9999] {
            let hg = HenyeyGreenstein::new(g).unwrap();
            let mut last = 2.0;
            for i in 0..1000 {
                let (c, s) = hg.sample_cos(i as f64 / 1000.0).unwrap();
                assert!(c <= last && (-1.0..=1.0).contains(&c) && (0.0..=1.0).contains(&s));
                assert!((c * c + s * s - 1.0).abs() < 1e-12, "g = {g}");
                last = c;
            }
        }
    }

    #[test]
    fn sampled_direction_is_unit() {
        let hg = HenyeyGreenstein::new(0.7).unwrap();
        let w = DVec3::new(0.3, -0.4, 0.5).normalize();
        let d = hg.sample(w, [0.25, 0.8]).unwrap();
        assert!((d.length() - 1.0).abs() < 1e-14);
        assert!(Isotropic.sample(w, [0.25, 1.0]).is_none());
    }
}
