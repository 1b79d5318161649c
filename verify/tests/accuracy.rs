//! The accuracy table's bounds as a test: every kernel × regime row of
//! `photon-verify accuracy` stays within the bound written down, with its reason, in
//! `verify/src/accuracy/bounds.rs`, and the kernel and the oracle agree on whether
//! each result exists.
//!
//! Expected values come from an independent route: a 256-bit `astro-float` oracle
//! evaluating the textbook formulas (difference of exponentials, quadratic formula,
//! Cramer's rule, the classical Henyey–Greenstein inversion) from the same f64 inputs;
//! see `photon_verify::accuracy`. The evaluation runs once and each test checks one
//! module's rows, so a failure names the module; its message lists every offending
//! row with its worst inputs in decimal and hex bits, to replay.

use std::sync::OnceLock;

use photon_verify::accuracy::{Config, Entry, Report, evaluate};

fn report() -> &'static Report {
    static REPORT: OnceLock<Report> = OnceLock::new();
    REPORT.get_or_init(|| evaluate(&Config::default()))
}

fn check(kernels: &[&str]) {
    let rows: Vec<&Entry> = report()
        .entries
        .iter()
        .filter(|e| kernels.contains(&e.kernel))
        .collect();
    assert!(!rows.is_empty(), "no rows for {kernels:?}");
    let failures: Vec<String> = rows
        .iter()
        .filter(|e| !e.passes())
        .map(|e| e.describe())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} rows over their bound (verify/src/accuracy/bounds.rs):\n{}",
        failures.len(),
        rows.len(),
        failures.join("\n")
    );
}

/// The table's kernels by module: each test below checks one module's rows.
const TRANSMITTANCE: &[&str] = &[
    "transmittance",
    "chord_integral",
    "affine_chord_integral",
    "sample_free_flight",
    "sample_chord",
];
const PHASE: &[&str] = &["HG eval", "HG eval_one_minus_cos", "HG sample_cos"];
const KERNEL: &[&str] = &["kernel box", "kernel Epanechnikov"];
const GEOMETRY: &[&str] = &[
    "slab_chord",
    "Parallelepiped::chord",
    "ball_chord",
    "cylinder_chord",
    "Parallelogram::hit",
    "closest_approach",
];
const JACOBIAN: &[&str] = &[
    "jacobian::beam_beam",
    "jacobian::plane_ray",
    "jacobian::plane_area",
    "jacobian::volume",
];
const ESTIMATOR: &[&str] = &[
    "qb0d",
    "qb1d",
    "qb1d_from",
    "bb1d (Epanechnikov)",
    "pb3d",
    "vb",
];

#[test]
fn transmittance_rows_within_bounds() {
    check(TRANSMITTANCE);
}

#[test]
fn phase_rows_within_bounds() {
    check(PHASE);
}

#[test]
fn kernel_rows_within_bounds() {
    check(KERNEL);
}

#[test]
fn geometry_rows_within_bounds() {
    check(GEOMETRY);
}

#[test]
fn jacobian_rows_within_bounds() {
    check(JACOBIAN);
}

#[test]
fn estimator_rows_within_bounds() {
    check(ESTIMATOR);
}

#[test]
fn every_kernel_is_checked_above() {
    // A kernel added to the table without a module list above would go unchecked.
    let modules = [TRANSMITTANCE, PHASE, KERNEL, GEOMETRY, JACOBIAN, ESTIMATOR];
    for e in &report().entries {
        assert!(
            modules.iter().any(|m| m.contains(&e.kernel)),
            "{} is not checked",
            e.kernel
        );
    }
}
