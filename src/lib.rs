//! # photon-kernels
//!
//! The numeric kernels of volumetric photon density estimation in homogeneous media:
//! transmittance integrals, phase functions, density kernels, the geometry of camera
//! segments against photon points, beams, planes and volumes, their Jacobians, the
//! control variate for blurred photon planes, and one estimator function per row of
//! the table in [`estimator`] (also in the README's "The estimators" section).
//!
//! The method is Bitterli & Jarosz 2017, *Beyond Points and Beams: Higher-Dimensional
//! Photon Samples for Volumetric Light Transport*, and its supplement (the control
//! variate, Eqs. 6–10); point and beam estimators follow Jarosz et al. 2011, *A
//! Comprehensive Theory of Volumetric Radiance Estimation using Photon Points and
//! Beams*.
//!
//! ## Conventions
//!
//! - Everything is `f64`; vectors are [`glam::DVec3`].
//! - Directions are unit vectors of *propagation*. A camera [`Segment`] is
//!   `y(s) = o + s w_c`, `s ∈ [s_min, s_max]`, `w_c` pointing away from the camera;
//!   light reaching the camera travels along `−w_c`, so the camera-vertex phase is
//!   `f_p(w · (−w_c))` for a photon direction `w`.
//! - Medium: `σ_s`, `σ_a`, `σ_t = σ_s + σ_a`, `Tr(t) = exp(−σ_t t)`.
//! - A photon primitive carries the weight `Φ` it had before the collisions it
//!   replaces. Short edges (extent = sampled free-flight length) have unit distance
//!   throughput; long edges carry `Tr`. Each replaced collision contributes `σ_s`.
//! - Randomness enters as uniform numbers in `[0, 1)`, so a renderer feeds its own
//!   sampler; visibility enters as a closure `FnMut(origin, dir, distance) -> bool`.
//!   The crate never traces rays and never allocates.
//!
//! ## Totality
//!
//! Every kernel is total: finite input gives a finite value or `None`, never NaN and
//! never a panic; non-finite input gives `None`. Degenerate primitives are refused
//! when they are built ([`PhotonPlane::new`](estimator::PhotonPlane::new) and friends
//! return `None`), with relative thresholds stated in each doc comment
//! ([`geometry::DEGENERACY_THRESHOLD`]); a query's `None` then means "no
//! contribution". Each item's `# Numerics` section lists its hazards and ranges.
//!
//! ## Example: one blurred photon plane with the control variate
//!
//! ```
//! use glam::DVec3;
//! use photon_kernels::control_variate::ChordSampling;
//! use photon_kernels::estimator::{qb1d, Edge, Medium, PhotonPlane};
//! use photon_kernels::geometry::Segment;
//! use photon_kernels::phase::Isotropic;
//!
//! let fog = Medium::new(0.5, 0.1, Isotropic).unwrap();
//! let plane = PhotonPlane::new(
//!     DVec3::ZERO,
//!     Edge::short(DVec3::X, 1.0),
//!     Edge::short(DVec3::Y, 2.0),
//!     0.8,
//! )
//! .unwrap();
//! let ray = Segment::new(DVec3::new(0.5, 0.5, -1.0), DVec3::Z, 0.0, 5.0).unwrap();
//! let c = qb1d(&fog, &plane, &ray, 0.05, &[0.37], ChordSampling::ControlVariate, |_, _, _| true)
//!     .unwrap();
//! assert!(c.value > 0.0 && c.shadow_rays == 1);
//!
//! // A pinhole camera's rays all start at the camera: form each plane's view of it
//! // once (its coordinates of the camera, edge frame and 1/2r) and reuse it for every
//! // ray; the chord and value are `qb1d`'s, to rounding.
//! use photon_kernels::estimator::qb1d_from;
//! let view = plane.view_from(ray.origin(), 0.05);
//! let d = qb1d_from(&fog, &view, &ray, &[0.37], ChordSampling::ControlVariate, |_, _, _| true)
//!     .unwrap();
//! assert!((d.value - c.value).abs() <= 1e-14 * c.value);
//! ```
//!
//! ## Cargo features
//!
//! | feature | default | what it compiles |
//! |---|---|---|
//! | `points` | yes | `PhotonPoint`, [`pp3d`](estimator::pp3d), `pb2d`, `pb3d` |
//! | `beams` | yes | `PhotonBeam`, [`bb1d`](estimator::bb1d) |
//! | `planes` | yes | `PhotonPlane`, `PlaneView`, [`qb0d`](estimator::qb0d), `qb1d`, `qb1d_from` |
//! | `volumes` | yes | `PhotonVolume`, [`vp0d`](estimator::vp0d), `vb` |
//! | `std` | no | elementary functions from `std` instead of `libm` |
//!
//! The crate is `#![no_std]` without `std`; the modules other than `estimator` are
//! always compiled (they are small and shared).

#![no_std]
#![warn(missing_docs)]
// `!(x >= 0.0)` is true for NaN as well: the idiom by which a total kernel rejects
// non-finite input in the same test as out-of-range input.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod math;
mod pair;

pub mod control_variate;
pub mod estimator;
pub mod geometry;
pub mod jacobian;
pub mod kernel;
pub mod phase;
pub mod random;
pub mod transmittance;

pub use geometry::{Chord, Segment};
