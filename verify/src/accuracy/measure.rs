//! Error measures and their statistics.
//!
//! For a kernel result `x` (f64) and the oracle's value `X` with sensitivity
//! `M = Σ_g |x_g| |∂X/∂x_g|` over the inputs, vectors taken as one input each
//! ([`oracle::sensitivity`](super::oracle::sensitivity)):
//!
//! - **rel**: `|x − X| / max(|X|, λ/ε)` with `λ = f64::MIN_POSITIVE`: an absolute
//!   error up to the smallest normal number counts as at most 1 ε. So a result that
//!   underflows like the exact value (no f64 holds `e^{−10⁴}`) counts as exact, and so
//!   does the loss of relative precision of a value within 53 binades of underflow,
//!   where a factor of a product may be subnormal (such values are below 2e-292).
//! - **cond**: `|x − X| / max(|X|, M, λ/ε)`: the error relative to the
//!   condition-scaled magnitude. `ε M` is the first-order change of `X` when every
//!   input (every vector, in norm) is perturbed by a relative `ε`: the error that the
//!   rounding of the inputs alone implies. Equal to **rel** where the problem is well conditioned
//!   (`κ = M/|X| ≤ 1`); for quantities that cross zero (a coordinate, a distance) or are
//!   ill-conditioned by nature (a grazing hit, the forward peak of Henyey–Greenstein as
//!   a function of `cos`) it says whether the kernel is as accurate as its inputs allow.
//!
//! Both are reported in units of `f64::EPSILON`.

use astro_float::{BigFloat, RoundingMode};

use super::oracle::{R, big_from_f64, big_to_f64, precision};

/// `λ/ε = 2⁻⁹⁷⁰ ≈ 2.0e-292`: magnitudes below this are compared in absolute terms.
pub const UNDERFLOW_FLOOR: f64 = f64::MIN_POSITIVE / f64::EPSILON;

/// Which error a row is judged by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Relative error, denominator floored at `λ/ε = 2⁻⁹⁷⁰`.
    Rel,
    /// Error relative to `max(|X|, M, λ/ε)`.
    Cond,
}

impl Measure {
    /// The name used in the table.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Measure::Rel => "rel",
            Measure::Cond => "cond",
        }
    }
}

/// The errors of one comparison, in units of ε.
#[derive(Clone, Copy, Debug)]
pub struct Errors {
    /// Relative error (floored denominator).
    pub rel: f64,
    /// Condition-scaled error.
    pub cond: f64,
    /// `κ = M / |X|` (∞ for `X = 0`).
    pub kappa: f64,
}

impl Errors {
    /// The error a measure selects.
    #[must_use]
    pub fn get(&self, m: Measure) -> f64 {
        match m {
            Measure::Rel => self.rel,
            Measure::Cond => self.cond,
        }
    }
}

/// Compares a kernel result with the oracle's value `truth` of sensitivity `m`.
#[must_use]
pub fn compare(x: f64, truth: &R, m: f64) -> Errors {
    let p = precision();
    let rm = RoundingMode::ToEven;
    let diff = big_from_f64(x, p).sub(truth.value(), p, rm).abs();
    let mag = truth.value().abs();
    let floor = BigFloat::from_f64(UNDERFLOW_FLOOR, p);
    let rel_den = if mag > floor {
        mag.clone()
    } else {
        floor.clone()
    };
    let m_big = BigFloat::from_f64(if m.is_finite() { m } else { f64::MAX }, p);
    let cond_den = if m_big > rel_den {
        m_big
    } else {
        rel_den.clone()
    };
    let eps = f64::EPSILON;
    let rel = big_to_f64(&diff.div(&rel_den, p, rm)) / eps;
    let cond = if m.is_finite() {
        big_to_f64(&diff.div(&cond_den, p, rm)) / eps
    } else {
        0.0
    };
    let xv = truth.f64().abs();
    let kappa = if xv > 0.0 { m / xv } else { f64::INFINITY };
    Errors { rel, cond, kappa }
}

/// Running statistics of one row of the table.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Comparisons made.
    pub n: usize,
    /// Largest error of the row's measure (ε).
    pub max: f64,
    sum_sq: f64,
    /// Largest relative error (ε), whatever the measure.
    pub rel_max: f64,
    /// Largest condition number seen.
    pub kappa_max: f64,
    /// Index (into the case's inputs) of the worst comparison.
    pub worst: Option<usize>,
    /// The crate's and the oracle's values at the worst comparison.
    pub worst_values: Option<(f64, f64)>,
    /// Inputs where the crate and the oracle disagree on whether there is a result.
    pub mismatches: usize,
    /// Index of the first mismatch.
    pub first_mismatch: Option<usize>,
}

impl Stats {
    /// Adds one comparison of input `index`.
    pub fn push(&mut self, e: Errors, m: Measure, index: usize, values: (f64, f64)) {
        let v = e.get(m);
        self.n += 1;
        self.sum_sq += v * v;
        if v > self.max || self.worst.is_none() {
            self.max = self.max.max(v);
            self.worst = Some(index);
            self.worst_values = Some(values);
        }
        self.rel_max = self.rel_max.max(e.rel);
        if e.kappa > self.kappa_max {
            self.kappa_max = e.kappa;
        }
    }

    /// Records an existence mismatch at input `index`.
    pub fn mismatch(&mut self, index: usize) {
        self.mismatches += 1;
        self.first_mismatch.get_or_insert(index);
    }

    /// Root mean square of the row's measure (ε).
    #[must_use]
    pub fn rms(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.sum_sq / self.n as f64).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_ulp_is_about_half_to_one_eps() {
        let x = 1.5f64;
        let e = compare(f64::from_bits(x.to_bits() + 1), &R::c(x), 0.0);
        assert!((e.rel - 2.0 / 3.0).abs() < 1e-12, "{}", e.rel);
        assert_eq!(e.cond, e.rel);
    }

    #[test]
    fn underflow_counts_as_exact() {
        let tiny = R::c(-1e4).exp();
        let e = compare(0.0, &tiny, 0.0);
        assert!(e.rel < 1e-300);
        // One smallest-normal of absolute error at a subnormal value: 1 ε.
        let sub = R::c(1e-310);
        let e = compare(1e-310 + f64::MIN_POSITIVE, &sub, 0.0);
        assert!((e.rel - 1.0).abs() < 1e-6, "{}", e.rel);
    }

    #[test]
    fn cond_divides_by_the_sensitivity() {
        // X = x − 1 at x = 1 + 2⁻²⁰: M = |x|, so cond = rel · |X| / |x|.
        let x = 1.0 + 2f64.powi(-20);
        let xr = R::input(x, 0, x);
        let truth = &xr - 1.0;
        let m = super::super::oracle::sensitivity(&truth, &[(0, 1)]);
        let e = compare(2f64.powi(-20) * (1.0 + 2f64.powi(-40)), &truth, m);
        assert!((e.cond / e.rel - 2f64.powi(-20) / x).abs() < 1e-12);
        assert!((e.kappa - x / 2f64.powi(-20)).abs() < 1e-3);
    }
}
