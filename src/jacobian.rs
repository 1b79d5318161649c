//! The Jacobians that turn a photon primitive's parameter measure into the measure
//! its estimator divides by (Bitterli & Jarosz 2017, Sec. 5; Jarosz et al. 2011).
//!
//! All take unit directions. They are plain magnitudes: where one is zero the
//! primitive is degenerate for that estimator, and the estimators return `None` rather
//! than divide by it.

use glam::DVec3;

/// B-B1D: `|w_b × w_c|`, the sine of the angle between photon beam and camera ray.
///
/// # Numerics
///
/// The cross product keeps full relative accuracy for nearly parallel directions,
/// where `√(1 − (w_b·w_c)²)` would cancel.
///
/// ```
/// use glam::DVec3;
/// assert_eq!(photon_kernels::jacobian::beam_beam(DVec3::X, DVec3::Y), 1.0);
/// ```
#[inline]
#[must_use]
pub fn beam_beam(w_b: DVec3, w_c: DVec3) -> f64 {
    w_b.cross(w_c).length()
}

/// Q-B0D: `|(w_a × w_b) · w_c|`, the volume spanned by the plane's edge directions
/// and the camera ray.
///
/// # Numerics
///
/// Exact to a few ulp of `|w_a × w_b|`; zero for a ray in the plane.
#[inline]
#[must_use]
pub fn plane_ray(w_a: DVec3, w_b: DVec3, w_c: DVec3) -> f64 {
    w_a.cross(w_b).dot(w_c).abs()
}

/// Q-B1D: `|w_a × w_b|`, the area of the plane per unit of its two swept distances.
///
/// # Numerics
///
/// As [`beam_beam`].
#[inline]
#[must_use]
pub fn plane_area(w_a: DVec3, w_b: DVec3) -> f64 {
    w_a.cross(w_b).length()
}

/// V-P0D and V-B: `|det[w_a, w_b, w_c]|` of the three edge directions of a photon
/// volume.
///
/// # Numerics
///
/// Evaluated as `|w_a · (w_b × w_c)|`; zero for coplanar edges.
#[inline]
#[must_use]
pub fn volume(w_a: DVec3, w_b: DVec3, w_c: DVec3) -> f64 {
    w_a.dot(w_b.cross(w_c)).abs()
}
