//! The accuracy table: every kernel of `photon-kernels`, over named stiff and extreme
//! regimes, against a multiple-precision oracle.
//!
//! For each kernel a *subject* pairs the crate call with an oracle: the textbook
//! formula, evaluated in [`oracle::R`] (256-bit `astro-float`, with input
//! sensitivities) from the same f64 inputs. A *case* is a subject with a regime and a
//! generator of inputs; each of its *rows* (one output, or outputs pooled, such as the
//! two ends of a chord) becomes one line of the table: max and RMS error in ε by the
//! row's [`Measure`], its bound from [`bounds`], the largest condition number and
//! relative error seen, and how often the crate and the oracle disagreed on whether
//! there is a result at all (the generators keep inputs clear of support boundaries,
//! so that count must be 0).
//!
//! [`evaluate`] runs every case; [`Report::markdown`] prints the table.

pub mod bounds;
pub mod generate;
pub mod measure;
pub mod oracle;
mod subjects;
mod table;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub use measure::{Measure, Stats};
use oracle::R;

/// The regimes of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Regime {
    /// Moderate inputs, the baseline.
    Typical,
    /// Optical depth `1e-12 ..= 1e-6`.
    SmallDepth,
    /// Optical depth `1 ..= 1e4`.
    HugeDepth,
    /// Rays at `1e-9 ..= 1e-3` rad to a plane or face.
    Grazing,
    /// Plane edges at `1e-9 ..= 1e-3` rad to each other.
    ParallelEdges,
    /// Beam, axis or second direction at `1e-9 ..= 1e-3` rad to the ray.
    ParallelLines,
    /// `|g|` up to 0.9999, directions at the peak.
    ForwardPhase,
    /// `|g|` in `1e-12 ..= 1e-6` (and 0).
    WeakPhase,
    /// Coordinates about 1e6, features 1e-3.
    Far,
    /// Parallelepipeds with `det` down to `1e-9` of the edge lengths' product.
    Degenerate,
    /// Kernel argument `q = d/r` walking to 1, radii over 180 decades.
    KernelEdge,
    /// Rays passing within `r·1e-12 ..= r·0.1` of a ball's surface or cylinder's.
    Tangent,
}

impl Regime {
    /// Every regime, in table order.
    pub const ALL: [Regime; 12] = [
        Regime::Typical,
        Regime::SmallDepth,
        Regime::HugeDepth,
        Regime::Grazing,
        Regime::ParallelEdges,
        Regime::ParallelLines,
        Regime::ForwardPhase,
        Regime::WeakPhase,
        Regime::Far,
        Regime::Degenerate,
        Regime::KernelEdge,
        Regime::Tangent,
    ];

    /// The short name used in the table.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Regime::Typical => "typical",
            Regime::SmallDepth => "small τ",
            Regime::HugeDepth => "huge τ",
            Regime::Grazing => "grazing",
            Regime::ParallelEdges => "parallel edges",
            Regime::ParallelLines => "parallel lines",
            Regime::ForwardPhase => "|g| → 1",
            Regime::WeakPhase => "g → 0",
            Regime::Far => "far (1e6)",
            Regime::Degenerate => "degenerate box",
            Regime::KernelEdge => "q → 1",
            Regime::Tangent => "tangent",
        }
    }

    /// What the regime's generators draw.
    #[must_use]
    pub fn description(self) -> &'static str {
        match self {
            Regime::Typical => {
                "moderate inputs: optical depths 0.01–10, angles ≥ 0.2 rad, sizes 0.5–2, |g| ≤ 0.95"
            }
            Regime::SmallDepth => {
                "optical depth σ_t·Δ log-spaced over 1e-12..1e-6 (thin media and short chords)"
            }
            Regime::HugeDepth => {
                "optical depth log-spaced over 1..1e4 (results underflow like the exact value; below 2e-292 errors count in absolute terms); samplers: u walking to 1 (τ ≤ 37)"
            }
            Regime::Grazing => {
                "camera ray at 1e-9..1e-3 rad to the plane (or a face), log-spaced; half in the axis frame, half rotated"
            }
            Regime::ParallelEdges => {
                "plane edges at 1e-9..1e-3 rad to each other, log-spaced; half in the axis frame, half rotated"
            }
            Regime::ParallelLines => {
                "beam (cylinder axis, second direction) at 1e-9..1e-3 rad to the ray, parallel and antiparallel"
            }
            Regime::ForwardPhase => {
                "g = ±(1 − 10^-k), k = 1..4, and |g| ∈ [0.9, 0.9999]; directions at 1 − cos ∈ [1e-16, 2] around the peak"
            }
            Regime::WeakPhase => "g = ±1e-12..1e-6 log-spaced, and g = 0",
            Regime::Far => {
                "the typical scene shrunk to 1e-3 and moved to 1e6–2e6 from the origin; half with the camera up to 1e6 further back"
            }
            Regime::Degenerate => {
                "third edge at 1e-9..1e-3 rad to the plane of the other two (det/∏|e| ≈ 1e-9..1e-3)"
            }
            Regime::KernelEdge => "q = 1 − k·2^-53 and 1 − 10^-j, q → 0, radii 1e-90..1e90",
            Regime::Tangent => {
                "ray passing at r(1 − 10^-k), k = 1..12, from the centre (axis): chords ≪ r"
            }
        }
    }
}

/// One line of a subject's table: the outputs it pools and the measure it uses.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// The label in the table.
    pub output: &'static str,
    /// Indices into the subject's outputs.
    pub indices: &'static [usize],
    /// The error measure the bound applies to.
    pub measure: Measure,
}

/// A kernel under test: the crate call and its oracle over the same flat f64 inputs.
pub struct Subject {
    /// The kernel's name as in the table.
    pub name: &'static str,
    /// Input names, space-separated; `name:3` is a vector (`name.x name.y name.z`).
    pub inputs: &'static str,
    /// The rows.
    pub rows: &'static [Row],
    /// The crate: `None` where it returns `None`.
    pub eval: fn(&[f64]) -> Option<Vec<f64>>,
    /// The oracle: `None` where the exact result does not exist.
    pub oracle: fn(&[R]) -> Option<Vec<R>>,
}

impl Subject {
    /// The inputs as half-open index ranges, one per scalar or vector.
    #[must_use]
    pub fn input_groups(&self) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        let mut i = 0;
        for tok in self.inputs.split_whitespace() {
            let n = if tok.ends_with(":3") { 3 } else { 1 };
            v.push((i, i + n));
            i += n;
        }
        v
    }

    /// The expanded input names.
    #[must_use]
    pub fn input_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for tok in self.inputs.split_whitespace() {
            if let Some(base) = tok.strip_suffix(":3") {
                for c in ["x", "y", "z"] {
                    v.push(format!("{base}.{c}"));
                }
            } else {
                v.push(tok.to_string());
            }
        }
        v
    }
}

/// A subject in a regime with its inputs.
pub struct Case {
    /// The kernel.
    pub subject: &'static Subject,
    /// The regime.
    pub regime: Regime,
    /// Draws the inputs from a generator seeded by the case's names.
    pub generate: fn(&mut generate::Gen) -> Vec<Vec<f64>>,
}

/// How to run the evaluation.
#[derive(Clone, Debug)]
pub struct Config {
    /// Worker threads (the result does not depend on it).
    pub threads: usize,
    /// Oracle precision in bits.
    pub precision: usize,
    /// Only the kernels whose name contains one of these (all if empty).
    pub kernels: Vec<String>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            threads: std::thread::available_parallelism().map_or(1, |n| n.get().min(2)),
            precision: oracle::PRECISION,
            kernels: Vec::new(),
        }
    }
}

impl Config {
    fn selects(&self, kernel: &str) -> bool {
        self.kernels.is_empty() || self.kernels.iter().any(|k| kernel.contains(k.as_str()))
    }
}

/// One line of the table.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The kernel.
    pub kernel: &'static str,
    /// The row's output label.
    pub output: &'static str,
    /// The regime.
    pub regime: Regime,
    /// The row's measure.
    pub measure: Measure,
    /// The statistics.
    pub stats: Stats,
    /// The bound on `stats.max`, in ε.
    pub bound: f64,
    /// Why the bound is what it is.
    pub reason: &'static str,
    /// The input names and the worst inputs (for the report and failures).
    pub input_names: Vec<String>,
    /// The inputs at the worst comparison.
    pub worst_inputs: Option<Vec<f64>>,
    /// The inputs at the first existence mismatch.
    pub mismatch_inputs: Option<Vec<f64>>,
}

/// `√ε` in units of ε: the flag threshold of the table.
pub const SQRT_EPS_IN_EPS: f64 = 67_108_864.0; // 2^26 = √(2^52)

impl Entry {
    /// Whether the entry is within its bound and has no existence mismatch.
    #[must_use]
    pub fn passes(&self) -> bool {
        self.stats.max <= self.bound && self.stats.mismatches == 0 && self.stats.n > 0
    }

    /// Whether the row's measured error is above √ε.
    #[must_use]
    pub fn above_sqrt_eps(&self) -> bool {
        self.stats.max > SQRT_EPS_IN_EPS
    }
}

/// The evaluated table.
#[derive(Clone, Debug)]
pub struct Report {
    /// The entries, in table order.
    pub entries: Vec<Entry>,
    /// The oracle's precision in bits.
    pub precision: usize,
    /// Wall-clock time of the evaluation (not printed in the table, which is
    /// deterministic).
    pub elapsed: Duration,
}

impl Report {
    /// The entries that exceed their bound or have mismatches.
    pub fn failures(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter().filter(|e| !e.passes())
    }
}

/// Every case of the table, in order.
#[must_use]
pub fn cases() -> Vec<Case> {
    subjects::cases()
}

/// Runs one case: every input through the crate and the oracle.
fn run_case(case: &Case) -> Vec<Entry> {
    let s = case.subject;
    let mut g = generate::Gen::new(&format!("{}/{}", s.name, case.regime.name()));
    let inputs = (case.generate)(&mut g);
    let mut stats = vec![Stats::default(); s.rows.len()];
    let groups = s.input_groups();
    for (index, x) in inputs.iter().enumerate() {
        assert_eq!(
            groups.last().map(|g| g.1),
            Some(x.len()),
            "{}: input count",
            s.name
        );
        let got = (s.eval)(x);
        let seeds = oracle::seeds(x, &groups);
        let args: Vec<R> = x
            .iter()
            .zip(&seeds)
            .enumerate()
            .map(|(i, (&v, &k))| R::input(v, i, k))
            .collect();
        let want = (s.oracle)(&args);
        for (row, st) in s.rows.iter().zip(stats.iter_mut()) {
            match (&got, &want) {
                (Some(got), Some(want)) => {
                    for &k in row.indices {
                        let m = oracle::sensitivity(&want[k], &groups);
                        let e = measure::compare(got[k], &want[k], m);
                        st.push(e, row.measure, index, (got[k], want[k].f64()));
                    }
                }
                (None, None) => {}
                _ => st.mismatch(index),
            }
        }
    }
    s.rows
        .iter()
        .zip(stats)
        .map(|(row, stats)| {
            let b = bounds::bound(s.name, row.output, case.regime);
            Entry {
                kernel: s.name,
                output: row.output,
                regime: case.regime,
                measure: row.measure,
                worst_inputs: stats.worst.map(|i| inputs[i].clone()),
                mismatch_inputs: stats.first_mismatch.map(|i| inputs[i].clone()),
                stats,
                bound: b.eps,
                reason: b.reason,
                input_names: s.input_names(),
            }
        })
        .collect()
}

/// Evaluates every case (in parallel over cases; the result is the same for any
/// number of threads).
#[must_use]
pub fn evaluate(cfg: &Config) -> Report {
    let start = Instant::now();
    let cases: Vec<Case> = cases()
        .into_iter()
        .filter(|c| cfg.selects(c.subject.name))
        .collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Vec<Entry>)>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..cfg.threads.max(1) {
            scope.spawn(|| {
                oracle::with_precision(cfg.precision, || {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(case) = cases.get(i) else { break };
                        let entries = run_case(case);
                        results.lock().expect("no worker panics").push((i, entries));
                    }
                });
            });
        }
    });
    let mut results = results.into_inner().expect("no worker panics");
    results.sort_by_key(|(i, _)| *i);
    let mut entries: Vec<Entry> = results.into_iter().flat_map(|(_, e)| e).collect();
    // Table order: kernel (first appearance), then output row, then regime (case order).
    let kernel_pos = |name: &str| cases.iter().position(|c| c.subject.name == name);
    let row_pos = |e: &Entry| {
        cases
            .iter()
            .find(|c| c.subject.name == e.kernel)
            .and_then(|c| c.subject.rows.iter().position(|r| r.output == e.output))
    };
    entries.sort_by_key(|e| (kernel_pos(e.kernel), row_pos(e)));
    Report {
        entries,
        precision: cfg.precision,
        elapsed: start.elapsed(),
    }
}

#[cfg(test)]
mod tests {
    use astro_float::RoundingMode;

    use super::*;

    /// The oracle at 256 bits against itself at 384 bits, on an eighth of every case's
    /// inputs: the textbook formulas' cancellations leave far more than an f64's 53
    /// bits, so the table measures the kernels, not the oracle.
    #[test]
    fn oracle_is_converged_at_its_precision() {
        let hi_p = 384;
        let rm = RoundingMode::ToEven;
        for case in cases() {
            let s = case.subject;
            let mut g = generate::Gen::new(&format!("{}/{}", s.name, case.regime.name()));
            let inputs = (case.generate)(&mut g);
            let groups = s.input_groups();
            for x in inputs.iter().step_by(8) {
                let seeds = oracle::seeds(x, &groups);
                let eval = || {
                    let args: Vec<R> = x
                        .iter()
                        .zip(&seeds)
                        .enumerate()
                        .map(|(i, (&v, &k))| R::input(v, i, k))
                        .collect();
                    (s.oracle)(&args)
                };
                let lo = eval();
                let hi = oracle::with_precision(hi_p, eval);
                assert_eq!(
                    lo.is_some(),
                    hi.is_some(),
                    "{} {:?} {x:?}",
                    s.name,
                    case.regime
                );
                let (Some(lo), Some(hi)) = (lo, hi) else {
                    continue;
                };
                for (a, b) in lo.iter().zip(&hi) {
                    let m = oracle::sensitivity(b, &groups);
                    let scale = b.f64().abs().max(m).max(measure::UNDERFLOW_FLOOR);
                    let diff = a.value().sub(b.value(), hi_p, rm).abs();
                    let diff = oracle::big_to_f64(&diff);
                    assert!(
                        diff <= scale * 2f64.powi(-150),
                        "{} {:?}: {diff:e} at scale {scale:e}, inputs {x:?}",
                        s.name,
                        case.regime
                    );
                }
            }
        }
    }

    #[test]
    fn every_row_has_a_written_bound() {
        for case in cases() {
            for row in case.subject.rows {
                let b = bounds::bound(case.subject.name, row.output, case.regime);
                assert!(
                    b.eps > 0.0,
                    "{} / {} has no bound",
                    case.subject.name,
                    row.output
                );
            }
        }
    }

    #[test]
    fn table_does_not_depend_on_threads() {
        let cfg = |threads| Config {
            threads,
            kernels: vec!["jacobian".into(), "kernel".into()],
            ..Config::default()
        };
        let (a, b) = (evaluate(&cfg(1)), evaluate(&cfg(3)));
        assert!(!a.entries.is_empty());
        assert_eq!(a.markdown(), b.markdown());
    }
}
