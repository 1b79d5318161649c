//! Pearson's chi-square goodness-of-fit test for samplers, one harness for all of them.
//!
//! The caller gives a sampler (a closure drawing one point of a 1D interval or of a 2D
//! rectangle from a fixed-seed `Pcg64Mcg`), the density it claims to sample, and the
//! cell edges. The harness
//!
//! 1. integrates the density over every cell by double-exponential quadrature (nested
//!    for 2D; a last 1D edge of `+∞` is a tail cell, integrated after the substitution
//!    `x = L + w t/(1-t)`): the expected counts never come from the sampler;
//! 2. checks that the cell probabilities sum to 1 (the density is normalised over the
//!    domain) and that no sample fell outside the domain or was refused;
//! 3. pools every cell expecting fewer than [`CHI2_MIN_EXPECTED`] samples into one cell
//!    (grown by the next-smallest cells until it expects that many itself);
//! 4. computes Pearson's statistic `Σ (O - E)² / E` with `cells - 1` degrees of freedom
//!    and its p-value `Q(dof/2, stat/2)`, the regularised upper incomplete gamma
//!    function ([`gamma_q`], series plus continued fraction, tested below);
//! 5. rejects when `p < α`, where `α` is the Šidák share of the suite's family-wise
//!    significance [`CHI2_ALPHA_FAMILY`] among the `m` tests of the suite.
//!
//! On an unexpected verdict the table of observed against expected counts per cell is
//! written to `target/chi2/NAME.txt` (under `CARGO_TARGET_DIR` if set) and the panic
//! message gives the path. `PHOTON_TESTS_HEAVY=1` multiplies sample counts by 10
//! ([`sample_count`]).

use std::cell::Cell;
use std::fmt::Write as _;
use std::path::PathBuf;

use rand_pcg::Pcg64Mcg;

use super::tolerance::{
    CHI2_ALPHA_FAMILY, CHI2_CELL_QUADRATURE_ABS, CHI2_MIN_EXPECTED, CHI2_PDF_MASS,
};

/// The per-test significance that keeps the family-wise false-rejection rate of `m`
/// independent tests at `alpha_family`: `1 - (1 - α_family)^(1/m)` (Šidák 1967),
/// evaluated as `-expm1(log1p(-α_family) / m)` so it keeps its digits for large `m`.
#[must_use]
pub fn sidak_alpha(alpha_family: f64, m: usize) -> f64 {
    assert!((0.0..1.0).contains(&alpha_family) && m > 0);
    -(((-alpha_family).ln_1p()) / m as f64).exp_m1()
}

/// `base` samples, or ten times as many with `PHOTON_TESTS_HEAVY=1`.
#[must_use]
pub fn sample_count(base: usize) -> usize {
    if std::env::var("PHOTON_TESTS_HEAVY").is_ok_and(|v| v == "1") {
        10 * base
    } else {
        base
    }
}

/// What one chi-square test needs besides its sampler, density and cells.
#[derive(Clone, Debug)]
pub struct Chi2Test {
    /// Names the test in messages and the failure table's file name.
    pub name: String,
    /// Number of samples drawn.
    pub samples: usize,
    /// Seed of the `Pcg64Mcg`; by default derived from `name` (FNV-1a), so each test
    /// has its own fixed stream.
    pub seed: u128,
    /// Per-test significance.
    pub alpha: f64,
}

impl Chi2Test {
    /// A test named `name` with `sample_count(base_samples)` samples, rejecting at the
    /// Šidák share of [`CHI2_ALPHA_FAMILY`] among `tests_in_suite` tests.
    #[must_use]
    pub fn new(name: impl Into<String>, base_samples: usize, tests_in_suite: usize) -> Self {
        let name = name.into();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in name.bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
        Self {
            seed: (u128::from(h) << 64) | u128::from(h.rotate_left(17) ^ 0x9e37_79b9_7f4a_7c15),
            samples: sample_count(base_samples),
            alpha: sidak_alpha(CHI2_ALPHA_FAMILY, tests_in_suite),
            name,
        }
    }

    /// Tests a 1D sampler on the cells `[edges[i], edges[i+1])` (the last one closed).
    /// `edges` is strictly increasing and finite but for a last edge of `+∞`.
    /// `sampler` returns `None` for a refused draw, which counts as outside the domain.
    pub fn run_1d(
        &self,
        edges: &[f64],
        mut sampler: impl FnMut(&mut Pcg64Mcg) -> Option<f64>,
        pdf: impl Fn(f64) -> f64,
    ) -> Chi2Outcome {
        check_edges(edges, true);
        let n = edges.len() - 1;
        let quad = QuadratureLog::default();
        let mut cells: Vec<CellRecord> = (0..n)
            .map(|i| {
                let (a, b) = (edges[i], edges[i + 1]);
                let p = quad.integrate(&pdf, a, b, CHI2_CELL_QUADRATURE_ABS);
                CellRecord {
                    label: format!("[{a:.9e}, {b:.9e})"),
                    observed: 0,
                    expected: p * self.samples as f64,
                    probability: p,
                }
            })
            .collect();
        let mut rng = Pcg64Mcg::new(self.seed);
        let mut outside = 0u64;
        for _ in 0..self.samples {
            match sampler(&mut rng).and_then(|x| locate(edges, x)) {
                Some(i) => cells[i].observed += 1,
                None => outside += 1,
            }
        }
        self.finish(cells, outside, quad, "x cell")
    }

    /// Tests a 2D sampler on the product cells of `x_edges` and `y_edges` (finite,
    /// strictly increasing). `pdf(x, y)` is the density per unit `x` and `y`; each cell
    /// is integrated as `∫ dx ∫ dy pdf` (nested quadrature).
    pub fn run_2d(
        &self,
        x_edges: &[f64],
        y_edges: &[f64],
        mut sampler: impl FnMut(&mut Pcg64Mcg) -> Option<[f64; 2]>,
        pdf: impl Fn(f64, f64) -> f64,
    ) -> Chi2Outcome {
        check_edges(x_edges, false);
        check_edges(y_edges, false);
        let (nx, ny) = (x_edges.len() - 1, y_edges.len() - 1);
        let quad = QuadratureLog::default();
        let mut cells = Vec::with_capacity(nx * ny);
        for i in 0..nx {
            let (x0, x1) = (x_edges[i], x_edges[i + 1]);
            for j in 0..ny {
                let (y0, y1) = (y_edges[j], y_edges[j + 1]);
                // The inner error is integrated over the x width, hence its target.
                let inner_target = CHI2_CELL_QUADRATURE_ABS / (x1 - x0);
                let p = quad.integrate(
                    |x| quad.integrate(|y| pdf(x, y), y0, y1, inner_target),
                    x0,
                    x1,
                    CHI2_CELL_QUADRATURE_ABS,
                );
                cells.push(CellRecord {
                    label: format!("[{x0:.9e}, {x1:.9e}) x [{y0:.6e}, {y1:.6e})"),
                    observed: 0,
                    expected: p * self.samples as f64,
                    probability: p,
                });
            }
        }
        let mut rng = Pcg64Mcg::new(self.seed);
        let mut outside = 0u64;
        for _ in 0..self.samples {
            let cell = sampler(&mut rng)
                .and_then(|[x, y]| Some(locate(x_edges, x)? * ny + locate(y_edges, y)?));
            match cell {
                Some(k) => cells[k].observed += 1,
                None => outside += 1,
            }
        }
        self.finish(cells, outside, quad, "x cell x y cell")
    }

    fn finish(
        &self,
        cells: Vec<CellRecord>,
        outside: u64,
        quad: QuadratureLog,
        cell_header: &str,
    ) -> Chi2Outcome {
        let mass: f64 = cells.iter().map(|c| c.probability).sum();
        let pooled = pool(&cells);
        let p_value = chi2_p_value(pooled.statistic, pooled.dof);
        let mut reasons = Vec::new();
        if outside > 0 {
            reasons.push(format!(
                "{outside} samples outside the domain or refused by the sampler"
            ));
        }
        if (mass - 1.0).abs() > CHI2_PDF_MASS {
            reasons.push(format!(
                "the pdf integrates to {mass:.15} over the domain, not 1 (± {CHI2_PDF_MASS:e})"
            ));
        }
        if quad.worst_ratio.get() > 1.0 {
            reasons.push(format!(
                "quadrature missed its error target by a factor {:.3e}",
                quad.worst_ratio.get()
            ));
        }
        if p_value < self.alpha {
            reasons.push(format!("p = {p_value:.4e} < α = {:.4e}", self.alpha));
        }
        Chi2Outcome {
            test: self.clone(),
            statistic: pooled.statistic,
            dof: pooled.dof,
            p_value,
            mass,
            outside,
            reasons,
            cells,
            pooled: pooled.in_pool,
            cell_header: cell_header.to_owned(),
        }
    }
}

/// The verdict of one chi-square test, with everything needed to explain it.
#[derive(Clone, Debug)]
pub struct Chi2Outcome {
    /// The test that was run.
    pub test: Chi2Test,
    /// Pearson's statistic after pooling.
    pub statistic: f64,
    /// Degrees of freedom: cells after pooling, minus one.
    pub dof: usize,
    /// `P(χ²_dof ≥ statistic)`.
    pub p_value: f64,
    /// Sum of the cell probabilities (1 for a normalised pdf).
    pub mass: f64,
    /// Samples outside the domain or refused.
    pub outside: u64,
    /// Why the test rejects; empty when it accepts.
    pub reasons: Vec<String>,
    cells: Vec<CellRecord>,
    pooled: Vec<bool>,
    cell_header: String,
}

impl Chi2Outcome {
    /// Whether the sampler is rejected (any reason: p-value, outside samples, pdf mass,
    /// quadrature).
    #[must_use]
    pub fn rejected(&self) -> bool {
        !self.reasons.is_empty()
    }

    /// One line for the log: name, counts, statistic, p-value and verdict.
    #[must_use]
    pub fn summary(&self) -> String {
        format!(
            "chi2 {}: N = {}, cells = {}, dof = {}, stat = {:.3}, p = {:.4e}, α = {:.4e}: {}",
            self.test.name,
            self.test.samples,
            self.cells.len(),
            self.dof,
            self.statistic,
            self.p_value,
            self.test.alpha,
            if self.rejected() { "REJECT" } else { "accept" }
        )
    }

    /// Prints the summary; panics, after writing the cell table, if the sampler is
    /// rejected.
    pub fn assert_accepted(&self) {
        println!("{}", self.summary());
        if self.rejected() {
            let path = self.write_table();
            panic!(
                "chi-square test {} rejects the sampler: {}. Table of observed vs expected \
                 counts: {}",
                self.test.name,
                self.reasons.join("; "),
                path.display()
            );
        }
    }

    /// Prints the summary; panics, after writing the cell table, if the sampler is
    /// *not* rejected (for tests that the harness can fail).
    pub fn assert_rejected(&self) {
        println!("{} (rejection expected)", self.summary());
        if !self.rejected() {
            let path = self.write_table();
            panic!(
                "chi-square test {} accepts a sampler it should reject (p = {:.4e}, α = \
                 {:.4e}). Table: {}",
                self.test.name,
                self.p_value,
                self.test.alpha,
                path.display()
            );
        }
    }

    /// Writes the table of observed vs expected counts to `target/chi2/NAME.txt` and
    /// returns its path.
    pub fn write_table(&self) -> PathBuf {
        let mut t = String::new();
        let _ = writeln!(t, "{}", self.summary());
        let _ = writeln!(
            t,
            "seed = {:#x}, pdf mass = {:.15}, outside = {}",
            self.test.seed, self.mass, self.outside
        );
        for r in &self.reasons {
            let _ = writeln!(t, "reason: {r}");
        }
        let _ = writeln!(
            t,
            "\n{:>6}  {:<64} {:>10} {:>14} {:>12} {:>8}",
            "cell", self.cell_header, "observed", "expected", "(O-E)^2/E", "pooled"
        );
        for (k, c) in self.cells.iter().enumerate() {
            let contribution = if c.expected > 0.0 {
                (c.observed as f64 - c.expected).powi(2) / c.expected
            } else {
                f64::INFINITY
            };
            let _ = writeln!(
                t,
                "{k:>6}  {:<64} {:>10} {:>14.4} {:>12.4} {:>8}",
                c.label,
                c.observed,
                c.expected,
                contribution,
                if self.pooled[k] { "yes" } else { "" }
            );
        }
        let dir = target_dir().join("chi2");
        std::fs::create_dir_all(&dir).expect("create target/chi2");
        let file: String = self
            .test
            .name
            .chars()
            .map(|ch| {
                if ch.is_ascii_alphanumeric() || "-_.".contains(ch) {
                    ch
                } else {
                    '_'
                }
            })
            .collect();
        let path = dir.join(format!("{file}.txt"));
        std::fs::write(&path, t).expect("write chi-square table");
        path
    }
}

/// Prints every summary, then panics naming each rejected test and its table (so one
/// failing case does not hide the p-values of the others).
pub fn assert_all_accepted(outcomes: &[Chi2Outcome]) {
    let mut failures = Vec::new();
    for o in outcomes {
        println!("{}", o.summary());
        if o.rejected() {
            failures.push(format!(
                "{} ({}; table: {})",
                o.test.name,
                o.reasons.join("; "),
                o.write_table().display()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "chi-square rejects {} of {} samplers:\n{}",
        failures.len(),
        outcomes.len(),
        failures.join("\n")
    );
}

/// `CARGO_TARGET_DIR` (relative to the package root if relative), else `target/` of the
/// package root, which is the workspace root here.
fn target_dir() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => root.join(dir),
        None => root.join("target"),
    }
}

#[derive(Clone, Debug)]
struct CellRecord {
    label: String,
    observed: u64,
    expected: f64,
    probability: f64,
}

/// Double-exponential quadrature that remembers the worst ratio of its error estimate to
/// its target, so a cell whose integral did not converge makes the test reject.
#[derive(Default)]
struct QuadratureLog {
    worst_ratio: Cell<f64>,
}

impl QuadratureLog {
    /// `∫_a^b f`, `b` finite or `+∞` (then `x = a + w t/(1-t)` with `w = max(1, |a|)`).
    fn integrate(&self, f: impl Fn(f64) -> f64, a: f64, b: f64, target: f64) -> f64 {
        let out = if b == f64::INFINITY {
            let w = a.abs().max(1.0);
            quadrature::double_exponential::integrate(
                |t| {
                    let s = 1.0 - t;
                    f(a + w * t / s) * w / (s * s)
                },
                0.0,
                1.0,
                target,
            )
        } else {
            quadrature::double_exponential::integrate(f, a, b, target)
        };
        let ratio = out.error_estimate / target;
        if ratio > self.worst_ratio.get() || ratio.is_nan() {
            self.worst_ratio
                .set(if ratio.is_nan() { f64::INFINITY } else { ratio });
        }
        out.integral
    }
}

fn check_edges(edges: &[f64], allow_infinite_end: bool) {
    assert!(edges.len() >= 2, "need at least one cell");
    for w in edges.windows(2) {
        assert!(
            w[0] < w[1],
            "cell edges must increase strictly: {} !< {}",
            w[0],
            w[1]
        );
    }
    let last = edges.len() - 1;
    for (i, &e) in edges.iter().enumerate() {
        assert!(
            e.is_finite() || (allow_infinite_end && i == last && e == f64::INFINITY),
            "edge {i} = {e} is not allowed"
        );
    }
}

/// The cell `i` with `edges[i] ≤ x < edges[i+1]`; `x = edges[last]` belongs to the last
/// cell; `None` outside or for NaN.
fn locate(edges: &[f64], x: f64) -> Option<usize> {
    let last = edges.len() - 1;
    if !(x >= edges[0] && x <= edges[last]) {
        return None;
    }
    Some((edges.partition_point(|&e| e <= x) - 1).min(last - 1))
}

/// The statistic after pooling, its degrees of freedom and which cells went into the pool.
#[derive(Debug)]
struct Pooled {
    statistic: f64,
    dof: usize,
    in_pool: Vec<bool>,
}

fn pool(cells: &[CellRecord]) -> Pooled {
    pool_counts(
        &cells.iter().map(|c| c.observed).collect::<Vec<_>>(),
        &cells.iter().map(|c| c.expected).collect::<Vec<_>>(),
    )
}

fn pool_counts(observed: &[u64], expected: &[f64]) -> Pooled {
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let mut in_pool = vec![false; expected.len()];
    let (mut pool_o, mut pool_e, mut pool_n) = (0u64, 0.0f64, 0usize);
    for &k in &order {
        // Cells below the threshold, and then the next-smallest cells until the pool
        // itself expects enough.
        if expected[k] < CHI2_MIN_EXPECTED || (pool_n > 0 && pool_e < CHI2_MIN_EXPECTED) {
            in_pool[k] = true;
            pool_o += observed[k];
            pool_e += expected[k];
            pool_n += 1;
        } else {
            break;
        }
    }
    let mut statistic = 0.0;
    let mut bins = 0usize;
    for k in 0..expected.len() {
        if !in_pool[k] {
            statistic += (observed[k] as f64 - expected[k]).powi(2) / expected[k];
            bins += 1;
        }
    }
    if pool_n > 0 {
        statistic += if pool_e > 0.0 {
            (pool_o as f64 - pool_e).powi(2) / pool_e
        } else if pool_o == 0 {
            0.0
        } else {
            f64::INFINITY
        };
        bins += 1;
    }
    assert!(
        bins >= 2,
        "after pooling only {bins} cell is left: more samples or fewer cells"
    );
    Pooled {
        statistic,
        dof: bins - 1,
        in_pool,
    }
}

/// `P(χ²_k ≥ x) = Q(k/2, x/2)`.
#[must_use]
pub fn chi2_p_value(statistic: f64, dof: usize) -> f64 {
    if statistic == f64::INFINITY {
        return 0.0;
    }
    gamma_q(0.5 * dof as f64, 0.5 * statistic)
}

/// The regularised upper incomplete gamma function `Q(a, x) = Γ(a, x) / Γ(a)`, `a > 0`,
/// `x ≥ 0`.
///
/// For `x < a + 1`: `1 - P(a, x)` with the power series
/// `P(a, x) = e^{-x} x^a / Γ(a) Σ_{n≥0} x^n / (a (a+1) ⋯ (a+n))`; otherwise Legendre's
/// continued fraction `Γ(a, x) = e^{-x} x^a / (x+1-a - 1(1-a)/(x+3-a - 2(2-a)/(x+5-a - ⋯)))`
/// (the even contraction of Abramowitz & Stegun 6.5.31) evaluated by the modified Lentz
/// method; the series is A&S 6.5.29 times `x^a Γ(a)`. In
/// each region the evaluated quantity is not small, so neither cancels.
#[must_use]
pub fn gamma_q(a: f64, x: f64) -> f64 {
    assert!(
        a > 0.0 && a.is_finite() && x >= 0.0,
        "Q({a}, {x}) undefined"
    );
    if x == 0.0 {
        1.0
    } else if x == f64::INFINITY {
        0.0
    } else if x < a + 1.0 {
        1.0 - gamma_p_series(a, x)
    } else {
        gamma_q_continued_fraction(a, x)
    }
}

/// `e^{-x} x^a / Γ(a)`, the common prefactor, through its logarithm.
fn gamma_prefactor(a: f64, x: f64) -> f64 {
    (a * x.ln() - x - libm::lgamma(a)).exp()
}

fn gamma_p_series(a: f64, x: f64) -> f64 {
    let mut term = 1.0 / a;
    let mut sum = term;
    for n in 1..100_000 {
        term *= x / (a + n as f64);
        sum += term;
        if term <= 0.5 * f64::EPSILON * sum {
            return sum * gamma_prefactor(a, x);
        }
    }
    panic!("incomplete-gamma series did not converge at a = {a}, x = {x}");
}

fn gamma_q_continued_fraction(a: f64, x: f64) -> f64 {
    // f = b0 + a1/(b1 + a2/(b2 + ⋯)), a_n = -n(n - a), b_n = x + 2n + 1 - a.
    const TINY: f64 = 1e-300;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let mut f = guard(x + 1.0 - a);
    let mut c = f;
    let mut d = 0.0;
    for n in 1..100_000 {
        let n = n as f64;
        let an = -n * (n - a);
        let bn = x + 2.0 * n + 1.0 - a;
        d = 1.0 / guard(bn + an * d);
        c = guard(bn + an / c);
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() <= 0.5 * f64::EPSILON {
            return gamma_prefactor(a, x) / f;
        }
    }
    panic!("incomplete-gamma continued fraction did not converge at a = {a}, x = {x}");
}

#[cfg(test)]
mod tests {
    use super::super::tolerance::{CHI2_TABLE_P_ABS, EPS, GAMMA_Q_REL, SIDAK_ROUNDTRIP_ULPS};
    use super::*;

    fn assert_rel(got: f64, want: f64, what: &str) {
        let err = ((got - want) / want).abs();
        assert!(
            err <= GAMMA_Q_REL,
            "{what}: got {got:e} ({:#018x}), want {want:e}, rel err {err:e}",
            got.to_bits()
        );
    }

    /// Q for even dof `k = 2m`: `e^{-y} Σ_{j<m} y^j / j!`, `y = x/2` (Poisson tail; the
    /// integral of `t^{m-1} e^{-t}` by parts), terms by recurrence, all positive.
    fn q_even(m: usize, y: f64) -> f64 {
        let mut term = (-y).exp();
        let mut sum = term;
        for j in 1..m {
            term *= y / j as f64;
            sum += term;
        }
        sum
    }

    /// Q for odd dof `k = 2m + 1`: `erfc(√y) + e^{-y} Σ_{j=1}^{m} y^{j-1/2} / Γ(j+1/2)`,
    /// from `Q(1/2, y) = erfc(√y)` and `Q(a+1, y) = Q(a, y) + y^a e^{-y} / Γ(a+1)`
    /// (integration by parts); `erfc` is libm's, a route independent of the harness.
    /// The terms `t_j = y^{j-1/2} e^{-y} / Γ(j+1/2)` by the ratio `t_{j+1} = t_j y/(j+1/2)`
    /// from `t_1 = √y e^{-y} / Γ(3/2)`, `Γ(3/2) = √π/2`, so nothing overflows.
    fn q_odd(m: usize, y: f64) -> f64 {
        let mut sum = libm::erfc(y.sqrt());
        let mut term = y.sqrt() * (-y).exp() / (0.5 * core::f64::consts::PI.sqrt());
        for j in 1..=m {
            sum += term;
            term *= y / (j as f64 + 0.5);
        }
        sum
    }

    #[test]
    fn gamma_q_matches_exp_for_two_dof() {
        // k = 2: Q(1, x/2) = exp(-x/2), both regimes (series below x/2 = 2).
        for i in 0..200 {
            let x = 1e-3 * 1.06f64.powi(i);
            assert_rel(chi2_p_value(x, 2), (-0.5 * x).exp(), &format!("k=2, x={x}"));
        }
    }

    #[test]
    fn gamma_q_matches_closed_forms() {
        for &k in &[1usize, 3, 4, 7, 10, 31, 50, 99, 400, 1000] {
            // x around the mean k, in both regimes, out to a 1e-250-ish tail.
            for i in 0..120 {
                let x = (k as f64) * 0.02 * 1.045f64.powi(i);
                if x > 1200.0 {
                    break;
                }
                let y = 0.5 * x;
                let want = if k % 2 == 0 {
                    q_even(k / 2, y)
                } else {
                    q_odd(k / 2, y)
                };
                if want < 1e-280 {
                    continue;
                }
                assert_rel(chi2_p_value(x, k), want, &format!("k={k}, x={x}"));
            }
        }
    }

    #[test]
    fn series_and_fraction_agree_where_both_converge() {
        // Two independent expansions of the same function near the switch point.
        for &a in &[0.5, 3.0, 12.5, 200.0] {
            for &dx in &[-0.5, 0.0, 0.5, 2.0] {
                let x: f64 = a + 1.0 + dx;
                let series = 1.0 - gamma_p_series(a, x);
                let fraction = gamma_q_continued_fraction(a, x);
                assert_rel(series, fraction, &format!("a={a}, x={x}"));
            }
        }
    }

    #[test]
    fn gamma_q_matches_published_chi2_table() {
        // 95% points of χ² (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.4), 3 decimals.
        for &(k, x) in &[
            (1usize, 3.841),
            (5, 11.070),
            (10, 18.307),
            (30, 43.773),
            (100, 124.342),
        ] {
            let p = chi2_p_value(x, k);
            assert!((p - 0.05).abs() <= CHI2_TABLE_P_ABS, "k={k}: p({x}) = {p}");
        }
        assert_eq!(chi2_p_value(0.0, 3), 1.0);
        assert_eq!(chi2_p_value(f64::INFINITY, 3), 0.0);
    }

    #[test]
    fn sidak_alpha_inverts() {
        // (1 - α)^m = 1 - α_family, by construction; m = 1 is α_family itself. The
        // check's own rounding: 1 - α rounded (ε/2, amplified m times by the power) and
        // ≤ 2 log2 m products in powi.
        assert!((sidak_alpha(0.01, 1) - 0.01).abs() <= 0.01 * SIDAK_ROUNDTRIP_ULPS * EPS);
        for &m in &[2usize, 35, 1000] {
            let a = sidak_alpha(0.01, m);
            let family = 1.0 - (1.0 - a).powi(m as i32);
            let bound = SIDAK_ROUNDTRIP_ULPS * (0.5 * m as f64 + (m as f64).log2() + 1.0) * EPS;
            assert!((family - 0.01).abs() <= bound, "m={m}: {family}");
            assert!(a < 0.01 / m as f64 * 1.01 && a > 0.01 / m as f64);
        }
    }

    #[test]
    fn pooling_follows_its_rule() {
        // Hand example: expected [1, 2, 3, 10, 20] -> pool {1, 2, 3} expects 6 ≥ 5.
        let observed = [0u64, 4, 2, 12, 18];
        let expected = [1.0, 2.0, 3.0, 10.0, 20.0];
        let p = pool_counts(&observed, &expected);
        assert_eq!(p.in_pool, [true, true, true, false, false]);
        assert_eq!(p.dof, 2);
        let want = 0.0 / 6.0 + 4.0 / 10.0 + 4.0 / 20.0; // (6-6)², (12-10)², (18-20)²
        assert!((p.statistic - want).abs() <= 1e-15);
        // Pool below 5 grows by the next-smallest cell: [1, 2, 8, 9] -> {1, 2, 8}.
        let p = pool_counts(&[1, 2, 8, 9], &[1.0, 2.0, 8.0, 9.0]);
        assert_eq!(p.in_pool, [true, true, true, false]);
        assert_eq!(p.dof, 1);
    }

    #[test]
    fn locate_half_open_cells() {
        let e = [0.0, 1.0, 2.0];
        assert_eq!(locate(&e, 0.0), Some(0));
        assert_eq!(locate(&e, 1.0), Some(1));
        assert_eq!(locate(&e, 2.0), Some(1));
        assert_eq!(locate(&e, 2.0000001), None);
        assert_eq!(locate(&e, -0.0), Some(0));
        assert_eq!(locate(&e, f64::NAN), None);
        assert_eq!(locate(&[0.0, 1.0, f64::INFINITY], 1e300), Some(1));
    }
}
