//! # photon-verify
//!
//! Verification of `photon-kernels` beyond unit tests. Today one subcommand:
//!
//! - `photon-verify accuracy [--out FILE] [--check]`: the accuracy table. Every kernel
//!   of the crate — transmittance and chord integrals, the samplers, Henyey–Greenstein
//!   value and sampling, the density kernels, every chord and intersection routine,
//!   the Jacobians and the estimator values — is evaluated over named stiff regimes
//!   (optical depths from 1e-12 to 1e4, grazing rays and nearly parallel edges down to
//!   1e-9 rad, `|g|` up to 0.9999 and down to 1e-12, coordinates at 1e6 with 1e-3
//!   features, nearly flat parallelepipeds) and compared with a 256-bit oracle
//!   ([`accuracy::oracle`]) that evaluates the textbook formula from the same f64
//!   inputs. The table gives max and RMS error in ε per kernel and regime, each row
//!   against a bound written down with its reason in [`accuracy::bounds`];
//!   `tests/accuracy.rs` fails when a row exceeds its bound.
//!
//! The crate is laid out for what it will become, a small std renderer that exercises
//! the kernels on full scenes (`DESIGN.md`): modules `scene`, `photon`, `query`,
//! `integrator` and `report` join [`accuracy`] and [`cli`] then. It calls the kernel
//! crate for every formula and reimplements none — the oracle's formulas are the
//! exception by design: they must share nothing with the kernels they check.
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
pub mod sampling;
pub mod scene;
pub mod transport;
