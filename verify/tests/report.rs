//! The report on a tiny image: it writes every file, its CSV parses back, every
//! estimator's error falls as its budget grows, and the unblurred estimators' errors
//! fall at the Monte Carlo rate.
//!
//! Budgets count passes and photon counts are fixed, so the run is deterministic for its
//! seeds (images do not depend on the thread count: `tests/render.rs`); the references
//! are rendered by `pt` into the output directory, as a user's scene would be.

// `!(x < y)` is true for NaN as well: a NaN error fails the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::Path;
use std::sync::atomic::AtomicBool;

use photon_verify::report::page::{curve, pooled_slope};
use photon_verify::report::reference::Component;
use photon_verify::report::{BudgetUnit, ReportArgs, Row, page, run, unblurred};

/// Budgets in passes: a factor 16 from first to last.
const BUDGETS: [f64; 5] = [1.0, 2.0, 4.0, 8.0, 16.0];
const SEEDS: u64 = 4;

fn args(out: &Path) -> ReportArgs {
    ReportArgs {
        scenes: vec![],
        budgets: BUDGETS.to_vec(),
        budget_unit: BudgetUnit::Passes,
        estimators: photon_verify::report::DEFAULT_ESTIMATORS
            .split(',')
            .map(String::from)
            .collect(),
        seeds: SEEDS,
        components: vec!["volume".into(), "full".into()],
        resolution: "16x16".into(),
        photons: Some(200),
        radius: None,
        target_relmse: 0.05,
        // The reference sits an order below the runs' errors at 16 passes (≳ 2e-2), and
        // its own error is subtracted (net relMSE) in any case.
        reference_relmse: 2e-3,
        reference_time: 300.0,
        no_anisotropic: false,
        out: out.to_path_buf(),
        seed: 1,
        quiet: true,
    }
}

#[test]
fn the_report_on_a_tiny_image() {
    let out =
        std::env::temp_dir().join(format!("photon-verify-report-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let stop = AtomicBool::new(false);
    let results = run(args(&out), &stop).expect("report runs");
    let index = page::write(&results).expect("report writes");

    // The files.
    assert_eq!(index, out.join("index.html"));
    for f in [
        "index.html",
        "report.md",
        "runs.csv",
        "plots/cornell-fog-volume.svg",
        "plots/cornell-fog-full.svg",
        "plots/cornell-fog-hg-volume.svg",
        "images/cornell-fog-volume-reference.png",
        "images/cornell-fog-volume-qb1d.png",
        "images/cornell-fog-volume-qb1d-error.png",
        "images/cornell-fog-full-vb.png",
        "images/cv-variance-naive.png",
        "images/cv-variance-control-variate.png",
        "images/cornell-fog-hg-volume-bb1d.png",
        "images/cornell-fog-hg-volume-qb0d.png",
    ] {
        let p = out.join(f);
        assert!(
            p.metadata().is_ok_and(|m| m.len() > 0),
            "{} missing or empty",
            p.display()
        );
    }
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for needle in ["control variate", "g = 0.9", "Time to reach", "Machine:"] {
        assert!(html.contains(needle), "index.html lacks `{needle}`");
    }

    // The CSV: a header and one row per estimator, component, seed and budget, equal to
    // what the run measured.
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(Row::HEADER));
    let rows: Vec<Row> = lines
        .map(|l| Row::parse_csv(l).expect("CSV parses"))
        .collect();
    let n_est = results.args.estimators.len();
    let expected = (n_est * 2 + 2) * SEEDS as usize * BUDGETS.len();
    assert_eq!(rows.len(), expected);
    assert_eq!(rows.len(), results.rows.len());
    for (a, b) in rows.iter().zip(&results.rows) {
        // The CSV keeps 6 decimals of seconds and every other field exactly.
        assert_eq!(
            (a.errors, a.passes, &a.estimator),
            (b.errors, b.passes, &b.estimator)
        );
    }
    for r in &rows {
        assert_eq!(r.passes as f64, r.budget, "a passes budget is met exactly");
        assert!(r.errors.relmse.is_finite() && r.errors.relmse > 0.0);
    }

    let mut failures = Vec::new();
    for (scene, c) in [
        ("cornell-fog", Component::Volume),
        ("cornell-fog", Component::Full),
    ] {
        for label in &results.args.estimators {
            // Every estimator: the seed-mean error at 16 passes is below that at one pass.
            // The variance part falls 16-fold; the blur bias at this radius (1/100 of the
            // box diagonal, a fifth of a pixel here) is far below one pass's variance, so
            // no tolerance is needed.
            let pts = curve(&rows, scene, c, label);
            let (first, last) = (pts[0].relmse.0, pts[pts.len() - 1].relmse.0);
            if !(last < first) {
                failures.push(format!(
                    "{scene} {c:?} {label}: relMSE {first:e} → {last:e} does not fall"
                ));
            }
            // Unblurred estimators: the Monte Carlo rate, E[net relMSE_n] ∝ 1/n. The
            // slope of the seed-mean net relMSE against passes, log-log, over 2–16 passes
            // (a single pass is the most heavy-tailed point), must be −1 within 4
            // jackknife standard errors over the seeds (a false alarm near 1e-4 under
            // normality) plus 0.1 for the beam-carried light that directly follows a
            // surface or the light, blurred even in these estimators, and the bias of
            // the log of a mean.
            if unblurred(label) {
                let (m, se) =
                    pooled_slope(&rows, scene, c, label, BudgetUnit::Passes, 2.0).expect("a slope");
                if !((m + 1.0).abs() <= 4.0 * se + 0.1) {
                    failures.push(format!(
                        "{scene} {c:?} {label}: slope {m:.3} ± {se:.3}, not the Monte Carlo rate −1"
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&out);
}

/// The default report needs no rendering of references: the built-in scenes it uses
/// ship theirs in `verify/references`, keyed by the scene's text, so editing a built-in
/// scene without regenerating them fails here rather than in a five-minute job.
#[test]
fn shipped_references_match_the_built_in_scenes() {
    use photon_verify::report::metrics::Metric;
    use photon_verify::report::reference::{Key, find, shipped_dir};
    // The bound on each reference's own relMSE: a fifth of the smallest net relMSE the
    // default report measures in that scene at its largest budget (4 s): ≈ 5e-2 on
    // cornell-fog (pb2d, volume image), ≥ 1 on cornell-fog-hg (every estimator, g = 0.9
    // makes all of them heavy-tailed), so the reference's error stays out of sight of
    // the curves.
    for (scene, bound) in [("cornell-fog", 1e-2), ("cornell-fog-hg", 0.2)] {
        for c in Component::ALL {
            let key = Key::new(scene, c, [128, 128]).unwrap();
            let r = find(&key, &[shipped_dir()]).unwrap().unwrap_or_else(|| {
                panic!(
                    "no shipped reference {}; regenerate: photon-verify reference {scene} \
                         --components {} --out verify/references",
                    key.stem(),
                    c.name()
                )
            });
            // A consistency check, not an independent route: the sidecar was written
            // by the same metric, so this only proves that the sidecar belongs to the
            // two EXRs beside it (recomputed here from them, after their f32 rounding).
            // The bound below is the requirement.
            let own = Metric::new(r.image.pixels.clone())
                .expected(&r.variance)
                .relmse;
            assert!(
                (own - r.info.relmse).abs() <= 1e-3 * r.info.relmse,
                "{}: sidecar relMSE {} but its variance gives {own}",
                key.stem(),
                r.info.relmse
            );
            assert!(
                own < bound,
                "{}: own relMSE {own} above {bound}",
                key.stem()
            );
        }
    }
}
