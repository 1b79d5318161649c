//! Error of an image against a reference, and how error falls with time.
//!
//! Definitions (every number in the report uses these):
//!
//! - `MSE = mean over pixels and channels of (x − r)²`, `RMSE = √MSE`;
//! - `relMSE = mean over pixels and channels of (x − r)² / (r² + ε)`, with the guard
//!   `ε = (0.01 · r̄)²`, `r̄` the mean of the reference over pixels and channels, so that
//!   dark pixels do not dominate and the metric does not depend on the scene's units;
//! - a reference rendered by Monte Carlo has its own error: the per-pixel variance of its
//!   mean, `v`. For a run `x` independent of it, `E[(x − r)²] = E[(x − t)²] + v` (`t`
//!   the true image), so `relMSE − mean(v / (r² + ε))` is an unbiased estimate of the
//!   run's relMSE against the truth: the *net* error, which the fits use.

use glam::DVec3;

/// The relative guard of relMSE: `ε = (GUARD · r̄)²`.
pub const GUARD: f64 = 0.01;

/// How an image is measured against one reference.
#[derive(Clone, Debug)]
pub struct Metric {
    /// The reference image.
    pub reference: Vec<DVec3>,
    /// `ε` of relMSE.
    pub epsilon: f64,
}

/// Errors of one image.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Errors {
    /// Root mean squared error.
    pub rmse: f64,
    /// Relative mean squared error.
    pub relmse: f64,
}

impl Metric {
    /// The metric of `reference`.
    pub fn new(reference: Vec<DVec3>) -> Self {
        let n = (reference.len() * 3).max(1) as f64;
        let mean = reference.iter().map(|p| p.x + p.y + p.z).sum::<f64>() / n;
        let epsilon = (GUARD * mean).powi(2).max(f64::MIN_POSITIVE);
        Self { reference, epsilon }
    }

    /// The errors of `image` (same size as the reference).
    pub fn errors(&self, image: &[DVec3]) -> Errors {
        assert_eq!(
            image.len(),
            self.reference.len(),
            "image and reference differ in size"
        );
        self.weighted(
            image
                .iter()
                .zip(&self.reference)
                .map(|(x, r)| (*x - *r) * (*x - *r)),
        )
    }

    /// The image's mean over pixels and channels over the reference's: 1 for an unbiased
    /// image up to noise, whatever the error's spread (the bias at a glance).
    pub fn mean_ratio(&self, image: &[DVec3]) -> f64 {
        let sum = |v: &[DVec3]| v.iter().map(|p| p.x + p.y + p.z).sum::<f64>();
        sum(image) / sum(&self.reference)
    }

    /// The expected errors of a Monte Carlo image with per-pixel variance `variance`
    /// (of its mean) around the truth: `√mean(v)` and `mean(v / (r² + ε))`.
    pub fn expected(&self, variance: &[DVec3]) -> Errors {
        assert_eq!(
            variance.len(),
            self.reference.len(),
            "variance and reference differ in size"
        );
        self.weighted(variance.iter().copied())
    }

    /// `(√mean(e), mean(e / (r² + ε)))` over pixels and channels for per-pixel squared
    /// errors `e`.
    fn weighted(&self, squared: impl Iterator<Item = DVec3>) -> Errors {
        let (mut sum, mut rel) = (0.0, 0.0);
        for (e, r) in squared.zip(&self.reference) {
            sum += e.x + e.y + e.z;
            let w = DVec3::ONE / (*r * *r + DVec3::splat(self.epsilon));
            rel += e.dot(w);
        }
        let n = (self.reference.len() * 3).max(1) as f64;
        Errors {
            rmse: (sum / n).sqrt(),
            relmse: rel / n,
        }
    }

    /// Per-pixel relative error of luminance, `|L(x) − L(r)| / (L(r) + √ε)`, for the
    /// false-colour error images.
    pub fn relative_error_map(&self, image: &[DVec3]) -> Vec<f64> {
        let guard = self.epsilon.sqrt();
        image
            .iter()
            .zip(&self.reference)
            .map(|(x, r)| {
                let (lx, lr) = (crate::output::luminance(*x), crate::output::luminance(*r));
                (lx - lr).abs() / (lr.abs() + guard)
            })
            .collect()
    }
}

/// Efficiency `1 / (relMSE_net × seconds)`; NaN where the net error or the time is not
/// positive.
pub fn efficiency(relmse_net: f64, seconds: f64) -> f64 {
    if relmse_net > 0.0 && seconds > 0.0 {
        1.0 / (relmse_net * seconds)
    } else {
        f64::NAN
    }
}

/// Mean and standard error of the mean of `values` (standard error 0 for fewer than two).
pub fn mean_and_standard_error(values: &[f64]) -> (f64, f64) {
    let k = values.len() as f64;
    if values.is_empty() {
        return (f64::NAN, 0.0);
    }
    let mean = values.iter().sum::<f64>() / k;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1.0);
    (mean, (var / k).sqrt())
}

/// Least-squares slope and intercept of `ln y` against `ln x` over the points with
/// positive finite coordinates: `y ≈ e^a x^b`, returned as `(a, b)`; `None` with fewer
/// than two such points or all `x` equal.
pub fn log_log_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

/// How the time to reach an error was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    /// Interpolated (log-log) between two measured budgets.
    Interpolated,
    /// Every budget was already below the target: extrapolated back from the first.
    Below,
    /// Every budget was still above the target: extrapolated forward from the last.
    Beyond,
}

/// The time at which the curve `(time, error)` (sorted by time) first reaches `target`:
/// log-log interpolation between the measured points that bracket it; outside the
/// measured range, extrapolation from the nearest end at the Monte Carlo rate
/// (error ∝ 1/time), which a variance-dominated error follows and a blurred
/// estimator's bias does not — a reader must weigh those rows. `None` without a usable
/// (positive, finite) point.
pub fn time_to_error(curve: &[(f64, f64)], target: f64) -> Option<(f64, Reach)> {
    let pts: Vec<(f64, f64)> = curve
        .iter()
        .copied()
        .filter(|(t, e)| *t > 0.0 && *e > 0.0 && t.is_finite() && e.is_finite())
        .collect();
    if pts.is_empty() || !(target > 0.0) {
        return None;
    }
    let (first, last) = (pts[0], pts[pts.len() - 1]);
    if first.1 <= target {
        return Some((first.0 * first.1 / target, Reach::Below));
    }
    for w in pts.windows(2) {
        if w[1].1 <= target {
            let (a, b) = (w[0], w[1]);
            let f = (target.ln() - a.1.ln()) / (b.1.ln() - a.1.ln());
            return Some((
                (a.0.ln() + f * (b.0.ln() - a.0.ln())).exp(),
                Reach::Interpolated,
            ));
        }
    }
    Some((last.0 * last.1 / target, Reach::Beyond))
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected values below are worked by hand from the definitions above.

    #[test]
    fn errors_of_a_constant_offset() {
        let m = Metric::new(vec![DVec3::splat(2.0); 4]);
        // ε = (0.01 · 2)² = 4e-4.
        assert!((m.epsilon - 4e-4).abs() < 1e-18);
        let e = m.errors(&[DVec3::splat(3.0); 4]);
        assert!((e.rmse - 1.0).abs() < 1e-15);
        assert_eq!(m.mean_ratio(&[DVec3::splat(3.0); 4]), 1.5);
        assert!((e.relmse - 1.0 / (4.0 + 4e-4)).abs() < 1e-15);
    }

    #[test]
    fn expected_error_of_a_variance_matches_its_definition() {
        let m = Metric::new(vec![DVec3::new(1.0, 2.0, 3.0)]);
        let e = m.expected(&[DVec3::new(0.5, 0.5, 0.5)]);
        let eps = (0.01f64 * 2.0).powi(2);
        let rel = 0.5 / (1.0 + eps) + 0.5 / (4.0 + eps) + 0.5 / (9.0 + eps);
        assert!((e.relmse - rel / 3.0).abs() < 1e-15);
        assert!((e.rmse - 0.5f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn log_log_fit_recovers_a_power_law() {
        let pts: Vec<(f64, f64)> = [1.0, 2.0, 4.0, 8.0].iter().map(|&t| (t, 3.0 / t)).collect();
        let (a, b) = log_log_fit(&pts).unwrap();
        assert!((b + 1.0).abs() < 1e-12 && (a - 3f64.ln()).abs() < 1e-12);
        assert_eq!(log_log_fit(&[(1.0, 1.0), (1.0, 2.0)]), None);
    }

    #[test]
    fn time_to_error_interpolates_and_extrapolates() {
        let curve = [(1.0, 1.0), (2.0, 0.5), (4.0, 0.4)];
        // Between (1, 1) and (2, 0.5), log-log: e = 1/t, so e = 1/√2 at t = √2.
        let (t, how) = time_to_error(&curve, std::f64::consts::FRAC_1_SQRT_2).unwrap();
        assert_eq!(how, Reach::Interpolated);
        assert!((t - 2f64.sqrt()).abs() < 1e-12);
        // Beyond the last point at rate −1: 4 · 0.4 / 0.1 = 16.
        let (t, how) = time_to_error(&curve, 0.1).unwrap();
        assert_eq!(how, Reach::Beyond);
        assert!((t - 16.0).abs() < 1e-12);
        // Before the first: 1 · 1 / 2.
        let (t, how) = time_to_error(&curve, 2.0).unwrap();
        assert_eq!(how, Reach::Below);
        assert!((t - 0.5).abs() < 1e-12);
        assert_eq!(time_to_error(&[(1.0, -1.0)], 0.1), None);
    }
}
