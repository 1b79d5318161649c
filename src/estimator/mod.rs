//! One function per estimator of Bitterli & Jarosz 2017, *Beyond Points and Beams*, and
//! Jarosz et al. 2011 (the table below, as in the README's "The estimators" section),
//! over a homogeneous medium.
//!
//! Each takes the medium, one photon primitive with its weight `Φ`, the camera
//! segment, uniform numbers where it samples, and — where a sample needs it — a
//! visibility closure `visible(origin, unit direction, distance) -> bool` that the
//! kernel calls only when it must (never for points and beams, once per sample for
//! planes, up to twice for volumes). Each returns a [`Contribution`]: its `value` is
//! the primitive's contribution to the radiance arriving along `−w_c` at the segment's
//! origin, to be multiplied by the camera path's own throughput.
//!
//! | function | primitive | blur | value |
//! |---|---|---|---|
//! | [`pp3d`] | point | 3D | `K3(|x−y|) f_p σ_s/σ_t Φ · Tr(s)/p(s)` |
//! | [`pb2d`] | point | 2D | `K2(d) f_p Tr(s*) σ_s/σ_t Φ` |
//! | [`pb3d`] | point | 3D, chord | `f_p σ_s/σ_t Φ / V_r · ∫ Tr` |
//! | [`bb1d`] | beam | 1D | `K1(d) σ_s f_p Tr(s*) e^{−k t*} Φ / |w_b × w_c|` |
//! | [`qb0d`] | plane | none | `σ_s² f_p Tr(s) T V Φ / |(w_a×w_b)·w_c|` |
//! | [`qb1d`] | plane | 1D, chord | `σ_s² f_p Φ / (2r |w_a×w_b|) · ∫ V T Tr` |
//! | [`vp0d`] | volume | none | `σ_s³ f_p T V Φ / |det| · Tr(s)/p(s)` |
//! | [`vb`] | volume | none, chord | `σ_s³ f_p Φ / |det| · ∫ V T Tr` |
//!
//! `T` is the primitive's distance throughput along its own edges, `e^{−Σ k_i t_i}`
//! with each edge's `decay` `k_i` (0 for a short edge, `σ_t` for a long one; see
//! [`Edge`]). For chord estimators it is an exponential of an affine function of `s`,
//! integrated exactly ([`control_variate`](crate::control_variate)).
//!
//! For segments that share their origin (a pinhole camera's rays), [`qb1d_from`] takes
//! a [`PlaneView`] formed once per plane ([`PhotonPlane::view_from`]: the plane's
//! coordinates of that point, its edge frame and `1/2r`) and does per segment only the
//! rates, three reciprocals and the clipping before the chord integral.

use glam::DVec3;

use crate::geometry::Chord;
use crate::phase::{INV_4PI, Phase};

#[cfg(feature = "beams")]
mod beams;
#[cfg(feature = "planes")]
mod planes;
#[cfg(feature = "points")]
mod points;
#[cfg(feature = "volumes")]
mod volumes;

#[cfg(feature = "beams")]
pub use beams::{PhotonBeam, bb1d};
#[cfg(feature = "planes")]
pub use planes::{AnyEdges, EdgeDepths, PhotonPlane, PlaneView, ShortEdges, qb0d, qb1d, qb1d_from};
#[cfg(feature = "points")]
pub use points::{PhotonPoint, pb2d, pb3d, pp3d};
#[cfg(feature = "volumes")]
pub use volumes::{PhotonVolume, vb, vp0d};

/// A homogeneous medium: scattering and extinction coefficients and a phase function.
///
/// ```
/// use photon_kernels::estimator::Medium;
/// use photon_kernels::phase::Isotropic;
/// let fog = Medium::new(0.3, 0.1, Isotropic).unwrap();
/// assert_eq!(fog.sigma_t(), 0.4);
/// assert!(Medium::new(-0.1, 0.1, Isotropic).is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium<P: Phase> {
    sigma_s: f64,
    sigma_t: f64,
    phase: P,
}

impl<P: Phase> Medium<P> {
    /// A medium with scattering `σ_s` and absorption `σ_a`, `σ_t = σ_s + σ_a`.
    ///
    /// # Numerics
    ///
    /// `None` unless both coefficients are finite and non-negative.
    #[inline]
    #[must_use]
    pub fn new(sigma_s: f64, sigma_a: f64, phase: P) -> Option<Self> {
        let ok = sigma_s >= 0.0 && sigma_a >= 0.0 && (sigma_s + sigma_a).is_finite();
        ok.then_some(Self {
            sigma_s,
            sigma_t: sigma_s + sigma_a,
            phase,
        })
    }

    /// The scattering coefficient `σ_s`.
    #[inline]
    #[must_use]
    pub fn sigma_s(&self) -> f64 {
        self.sigma_s
    }

    /// The extinction coefficient `σ_t`.
    #[inline]
    #[must_use]
    pub fn sigma_t(&self) -> f64 {
        self.sigma_t
    }

    /// The single-scattering albedo `σ_s / σ_t`; 0 for a vacuum.
    ///
    /// # Numerics
    ///
    /// One rounding, always in `[0, 1]`: `σ_t = σ_s + σ_a` rounds to no less than `σ_s`.
    /// A vacuum (`σ_t = 0`) gives 0 rather than `0/0`. Never NaN.
    #[inline]
    #[must_use]
    pub fn albedo(&self) -> f64 {
        if self.sigma_t > 0.0 {
            self.sigma_s / self.sigma_t
        } else {
            0.0
        }
    }

    /// The phase function.
    #[inline]
    #[must_use]
    pub fn phase(&self) -> &P {
        &self.phase
    }

    /// The camera-vertex phase `f_p(w · (−w_c))` for a photon direction `w`; the
    /// constant without the dot product for an isotropic medium.
    #[inline]
    pub(crate) fn camera_phase(&self, w: DVec3, w_c: DVec3) -> Option<f64> {
        if P::ISOTROPIC {
            Some(INV_4PI)
        } else {
            self.phase.eval(-w.dot(w_c))
        }
    }
}

/// One edge of a photon beam, plane or volume: a unit direction, a length, and the
/// decay `k` of its distance throughput `e^{−k t}`.
///
/// A short edge (extent = sampled free-flight length, or clamped by a surface) has
/// `k = 0`: `Tr(t) / P(ℓ > t) = 1` when the medium is sampled with its own `σ_t`.
/// A long edge (extent = distance to a surface) has `k = σ_t`. A chromatic medium
/// sampled with `σ_sample` has `k = σ_t,channel − σ_sample` on a short edge, which may
/// be negative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// The unit direction of propagation.
    pub dir: DVec3,
    /// The extent along `dir`.
    pub length: f64,
    /// The decay `k` of the distance throughput along the edge.
    pub decay: f64,
}

impl Edge {
    /// A short edge: decay 0.
    #[inline]
    #[must_use]
    pub fn short(dir: DVec3, length: f64) -> Self {
        Self {
            dir,
            length,
            decay: 0.0,
        }
    }

    /// A long edge in a medium of extinction `σ_t`: decay `σ_t`.
    #[inline]
    #[must_use]
    pub fn long(dir: DVec3, length: f64, sigma_t: f64) -> Self {
        Self {
            dir,
            length,
            decay: sigma_t,
        }
    }

    /// Whether the edge is usable: finite, unit direction (to 1e-9), length ≥ 0.
    #[inline]
    #[cfg_attr(
        not(any(feature = "beams", feature = "planes", feature = "volumes")),
        allow(dead_code)
    )]
    pub(crate) fn is_valid(&self) -> bool {
        self.dir.is_finite()
            && (self.dir.length_squared() - 1.0).abs() <= 1e-9
            && self.length >= 0.0
            && self.length.is_finite()
            && self.decay.is_finite()
    }

    /// Whether the edge can be a side of a plane or volume: [valid](Self::is_valid), and
    /// its length's square a normal number (about 1.5e-154 to 1.3e154), so that the
    /// lengths those primitives take of their edge vectors, `√(v·v)`, are exact to an
    /// ulp or two.
    #[inline]
    #[cfg_attr(not(any(feature = "planes", feature = "volumes")), allow(dead_code))]
    pub(crate) fn is_valid_side(&self) -> bool {
        self.is_valid() && crate::math::is_normal_square(self.length * self.length)
    }

    /// The edge along `v` whose whole optical depth is `depth`: direction `v/|v|`,
    /// length `|v|`, decay `depth/|v|`.
    #[inline]
    #[cfg_attr(not(any(feature = "planes", feature = "volumes")), allow(dead_code))]
    pub(crate) fn from_vector_depth(v: DVec3, depth: f64) -> Self {
        let length = v.length();
        Self {
            dir: v / length,
            length,
            decay: depth / length,
        }
    }

    /// The edge vector `length · dir`.
    #[inline]
    #[cfg_attr(not(any(feature = "planes", feature = "volumes")), allow(dead_code))]
    pub(crate) fn vector(&self) -> DVec3 {
        self.dir * self.length
    }
}

/// What one primitive contributes to one camera segment, with what a renderer's
/// statistics need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contribution {
    /// The contribution to the radiance along the segment. Finite; non-negative except
    /// for a control-variate chord estimate, whose single-sample value can be negative
    /// (its mean is right).
    pub value: f64,
    /// The segment parameters involved: the chord for chord estimators, `[s, s]` for
    /// a point evaluation or crossing.
    pub chord: Chord,
    /// The Jacobian divided by (1 where the estimator has none).
    pub jacobian: f64,
    /// Visibility queries made.
    pub shadow_rays: u32,
}

impl Contribution {
    /// `Some` if `value` is finite.
    #[inline]
    pub(crate) fn finite(
        value: f64,
        chord: Chord,
        jacobian: f64,
        shadow_rays: u32,
    ) -> Option<Self> {
        value.is_finite().then_some(Self {
            value,
            chord,
            jacobian,
            shadow_rays,
        })
    }
}

/// Whether `camera = (s, Tr(s)/p(s))` is a camera point of `seg` with a usable weight:
/// `s` in the segment, the weight finite and non-negative.
#[inline]
#[cfg_attr(not(any(feature = "points", feature = "volumes")), allow(dead_code))]
pub(crate) fn is_camera_point(seg: &crate::geometry::Segment, (s, weight): (f64, f64)) -> bool {
    s >= seg.s_min() && s <= seg.s_max() && weight >= 0.0 && weight.is_finite()
}

/// `Chord { s, s }`.
#[inline]
pub(crate) fn at_point(s: f64) -> Chord {
    Chord {
        s_minus: s,
        s_plus: s,
    }
}
