//! The occluded chord integral `∫ V Tr ds` (`control_variate` module): the control
//! variate of the supplement (Eq. 10) against naive Monte Carlo, at equal sample
//! count (one uniform sample, one visibility query each), for how much of the chord
//! is occluded.
//!
//! The chord is `[1, 3]` in a medium of `σ_t = 0.5`; the occluder is the interval of
//! `s` of the stated fraction of the chord, centred on it. Visibility is an interval
//! test (the cost of a real shadow ray is the renderer's, and the same for both).
//!
//! Besides the criterion timings, the set-up measures each estimator's mean and
//! variance over 2^20 fixed-seed samples and prints them beside their closed forms;
//! after the timings it prints the efficiency `1 / (cost × variance)` of both and their
//! ratio to stdout. The cost is the median paired ratio to `exp` of `common`, the
//! load-robust measure, so the efficiency is per unit of `exp` time.

use criterion::Criterion;
use photon_kernels::control_variate::{control_variate, control_variate_affine, naive};
use photon_kernels::geometry::{Affine, Chord};
use photon_kernels::random::uniform;

mod common;
use common::{BATCH, print_summary, rng, start_group, summary};

const SIGMA_T: f64 = 0.5;
const CHORD: Chord = Chord {
    s_minus: 1.0,
    s_plus: 3.0,
};
const FRACTIONS: [f64; 3] = [0.05, 0.2, 0.5];
/// Samples of the variance estimate: its relative standard error is about
/// `√(κ − 1) / √N`, well under 1% here.
const VARIANCE_SAMPLES: usize = 1 << 20;

/// The occluded interval `[a, b]` of the chord for an occluded fraction `f`.
fn occluder(f: f64) -> (f64, f64) {
    let mid = 0.5 * (CHORD.s_minus + CHORD.s_plus);
    let half = 0.5 * f * CHORD.length();
    (mid - half, mid + half)
}

/// `∫_a^b e^{−k s} ds` by the plain difference of exponentials (well conditioned for
/// the `k (b − a) ≥ 0.05` used here), an independent route to the crate's integral.
fn exp_integral(k: f64, a: f64, b: f64) -> f64 {
    (libm::exp(-k * a) - libm::exp(-k * b)) / k
}

/// Exact mean and variance of one sample of each estimator, `s` uniform on the chord
/// (`p = 1/Δ`): control variate `A − Δ Tr(s) [s occluded]`, variance
/// `Δ ∫_occ Tr² − (∫_occ Tr)²`; naive `Δ Tr(s) [s visible]`, variance
/// `Δ ∫_vis Tr² − (∫_vis Tr)²`. Returns `(mean, var_cv, var_naive)`.
fn exact_moments(f: f64) -> (f64, f64, f64) {
    let (a, b) = occluder(f);
    let delta = CHORD.length();
    let (s0, s1) = (CHORD.s_minus, CHORD.s_plus);
    let all = exp_integral(SIGMA_T, s0, s1);
    let all2 = exp_integral(2.0 * SIGMA_T, s0, s1);
    let occ = exp_integral(SIGMA_T, a, b);
    let occ2 = exp_integral(2.0 * SIGMA_T, a, b);
    let (vis, vis2) = (all - occ, all2 - occ2);
    (vis, delta * occ2 - occ * occ, delta * vis2 - vis * vis)
}

/// Sample mean and variance (two-pass) of `n` fixed-seed single-sample estimates.
fn sample_moments(stream: u64, estimator: impl Fn(f64) -> f64) -> (f64, f64) {
    let mut r = rng(stream);
    let xs: Vec<f64> = (0..VARIANCE_SAMPLES)
        .map(|_| estimator(uniform(&mut r)))
        .collect();
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

struct Row {
    fraction: f64,
    /// `(mean, var_cv, var_naive)` in closed form.
    exact: (f64, f64, f64),
    /// Sample `(mean, variance)` of each estimator.
    cv: (f64, f64),
    naive: (f64, f64),
}

fn ids(fraction: f64) -> (String, String) {
    let pct = (fraction * 100.0).round();
    (
        format!("control_variate (occluded {pct}%)"),
        format!("naive (occluded {pct}%)"),
    )
}

fn main() {
    let mut c = Criterion::default().configure_from_args();

    let rows: Vec<Row> = FRACTIONS
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            let (a, b) = occluder(f);
            let vis = move |s: f64| !(a..=b).contains(&s);
            let stream = 100 + i as u64;
            Row {
                fraction: f,
                exact: exact_moments(f),
                cv: sample_moments(stream, |u| {
                    control_variate(SIGMA_T, CHORD, &[u], vis).unwrap().value
                }),
                naive: sample_moments(stream, |u| naive(SIGMA_T, CHORD, &[u], vis).unwrap().value),
            }
        })
        .collect();

    let us: Vec<f64> = {
        let mut r = rng(1);
        (0..BATCH).map(|_| uniform(&mut r)).collect()
    };
    {
        let mut g = start_group(&mut c, "control_variate", 0);
        for row in &rows {
            let (a, b) = occluder(row.fraction);
            let vis = move |s: f64| !(a..=b).contains(&s);
            let (id_cv, id_naive) = ids(row.fraction);
            g.bench(&id_cv, &us, |&u| {
                control_variate(SIGMA_T, CHORD, &[u], vis).map(|e| e.value)
            });
            g.bench(&id_naive, &us, |&u| {
                naive(SIGMA_T, CHORD, &[u], vis).map(|e| e.value)
            });
        }
        // The exact integrand of a long-edged plane, `exp(−(c0 + c1 s))`: the same path.
        let (a, b) = occluder(0.2);
        let exponent = Affine {
            at0: 0.1,
            rate: SIGMA_T + 0.3,
        };
        g.bench("control_variate_affine (occluded 20%)", &us, |&u| {
            control_variate_affine(exponent, CHORD, &[u], |s| !(a..=b).contains(&s))
        });
        g.finish();
    }
    print_summary();
    let lines = summary();
    // Cost per estimate as (median ns, median paired ratio to `exp`): the ratio is the
    // load-robust one, so the efficiencies are per unit of `exp` time.
    let cost = |id: &str| {
        lines
            .iter()
            .find(|l| l.id == id)
            .map(|l| (l.ns_median, l.ratio))
    };
    c.final_summary();

    println!();
    println!(
        "control variate vs naive, one sample each: chord [1, 3], sigma_t = 0.5, occluder centred"
    );
    println!("variance over {VARIANCE_SAMPLES} fixed-seed samples (exact closed form in brackets)");
    println!(
        "| occluded | estimator | ns/estimate (median pass) | cost in exp | mean (exact) | variance (exact) | efficiency 1/(cost·var), cost in exp | CV/naive |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for row in &rows {
        let (mean, var_cv, var_naive) = row.exact;
        let (id_cv, id_naive) = ids(row.fraction);
        let cv = cost(&id_cv).map(|(ns, x)| (ns, x, 1.0 / (x * row.cv.1)));
        let nv = cost(&id_naive).map(|(ns, x)| (ns, x, 1.0 / (x * row.naive.1)));
        let ratio = match (cv, nv) {
            (Some((.., e_cv)), Some((.., e_nv))) => format!("{:.2}", e_cv / e_nv),
            _ => "-".into(),
        };
        for (name, sample, exact_var, timed) in [
            ("control variate", row.cv, var_cv, cv),
            ("naive", row.naive, var_naive, nv),
        ] {
            let (ns, x, e) = timed.map_or(("-".into(), "-".into(), "-".into()), |(ns, x, e)| {
                (format!("{ns:.2}"), format!("{x:.2}"), format!("{e:.2}"))
            });
            let r = if name == "naive" { ratio.as_str() } else { "" };
            println!(
                "| {:.0}% | {name} | {ns} | {x} | {:.6} ({mean:.6}) | {:.4e} ({exact_var:.4e}) | {e} | {r} |",
                row.fraction * 100.0,
                sample.0,
                sample.1,
            );
        }
        println!(
            "| {:.0}% | variance ratio naive/CV (the efficiency ratio when a shadow ray dominates) | | | | {:.2} | | |",
            row.fraction * 100.0,
            row.naive.1 / row.cv.1
        );
    }
}
