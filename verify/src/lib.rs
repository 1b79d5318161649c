//! # photon-verify
//!
//! Verification of `photon-kernels` beyond unit tests: a small std renderer that
//! exercises every estimator of the crate on full scenes, and the tools around it.
//!
//! - `photon-verify report` ([`report`]): error against run time — every estimator at
//!   equal time on the volume-only and the full image against a path-traced reference
//!   (shipped for the built-in scenes in `verify/references`, else rendered and cached),
//!   written as `index.html`/`report.md` with log-log plots, image grids with
//!   false-colour error, the control-variate figure and the anisotropic comparison.
//! - `photon-verify render | probe | scenes | export`: the renderer ([`scene`],
//!   [`photon`], [`query`], [`integrator`], [`render`]).
//! - `photon-verify accuracy [--out FILE] [--check]`: the accuracy table. Every kernel
//!   of the crate is evaluated over named stiff regimes (optical depths from 1e-12 to
//!   1e4, grazing rays and nearly parallel edges down to 1e-9 rad, `|g|` up to 0.9999
//!   and down to 1e-12, coordinates at 1e6 with 1e-3 features, nearly flat
//!   parallelepipeds) against a 256-bit oracle ([`accuracy::oracle`]) that evaluates
//!   the textbook formula from the same f64 inputs; each row has a bound written down
//!   with its reason in [`accuracy::bounds`], and `tests/accuracy.rs` fails when a row
//!   exceeds it.
//!
//! The renderer calls the kernel crate for every formula and reimplements none — the
//! oracle's formulas are the exception by design: they must share nothing with the
//! kernels they check.
//!
//! ```no_run
//! let report = photon_verify::accuracy::evaluate(&Default::default());
//! assert_eq!(report.failures().count(), 0);
//! print!("{}", report.markdown());
//! ```

#![warn(missing_docs)]
// `!(x > 0.0)` is true for NaN as well: the idiom that rejects non-finite input in the
// same test as out-of-range input.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accuracy;
pub mod cli;
pub mod commands;
pub mod integrator;
pub mod output;
pub mod photon;
pub mod query;
pub mod render;
pub mod report;
pub mod sampling;
pub mod scene;
pub mod transport;
