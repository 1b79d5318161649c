//! Photon points: P-P3D, P-B2D and P-B3D (Jarosz et al. 2011).

use glam::DVec3;

use super::{Contribution, Medium, at_point, is_camera_point};
use crate::geometry::{Segment, ball_chord_local};
use crate::kernel::Kernel;
use crate::phase::Phase;
use crate::transmittance::{affine_chord_integral, transmittance};

/// A photon point: a collision at `position` reached along the unit `dir`, with the
/// weight `Φ` it carried into the collision (before its albedo).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonPoint {
    position: DVec3,
    dir: DVec3,
    weight: f64,
}

impl PhotonPoint {
    /// A photon point, checked.
    ///
    /// # Numerics
    ///
    /// `None` unless all is finite, `dir` unit to 1e-9 and `weight ≥ 0`.
    #[inline]
    #[must_use]
    pub fn new(position: DVec3, dir: DVec3, weight: f64) -> Option<Self> {
        let ok = position.is_finite()
            && dir.is_finite()
            && (dir.length_squared() - 1.0).abs() <= 1e-9
            && weight >= 0.0
            && weight.is_finite();
        ok.then_some(Self {
            position,
            dir,
            weight,
        })
    }

    /// The collision point.
    #[inline]
    #[must_use]
    pub fn position(&self) -> DVec3 {
        self.position
    }

    /// The incoming propagation direction.
    #[inline]
    #[must_use]
    pub fn dir(&self) -> DVec3 {
        self.dir
    }

    /// The weight `Φ`.
    #[inline]
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// `f_p σ_s/σ_t Φ`, the photon's in-scattering towards the camera before blur.
    #[inline]
    fn scattered<P: Phase>(&self, medium: &Medium<P>, w_c: DVec3) -> Option<f64> {
        Some(medium.camera_phase(self.dir, w_c)? * medium.albedo() * self.weight)
    }
}

/// P-P3D: a photon point's contribution at a camera point `y(s)`,
/// `K3(|x − y|) f_p(w · −w_c) (σ_s/σ_t) Φ · Tr(s)/p(s)`.
///
/// `camera = (s, Tr(s)/p(s))` is the camera point on `seg` and its weight, for example
/// from [`sample_chord`](crate::transmittance::sample_chord) over the segment (Jarosz et
/// al. 2011, "Point × Point (3D)", the standard volumetric radiance estimate).
///
/// # Numerics
///
/// `None` for `s` outside the segment, a non-finite or negative camera weight, or a
/// kernel radius not positive. A photon outside the kernel gives `Some` with value 0.
#[inline]
pub fn pp3d<P: Phase>(
    medium: &Medium<P>,
    photon: &PhotonPoint,
    seg: &Segment,
    camera: (f64, f64),
    kernel: Kernel,
    r: f64,
) -> Option<Contribution> {
    if !is_camera_point(seg, camera) {
        return None;
    }
    let (s, weight) = camera;
    let k = kernel.k3((photon.position - seg.at(s)).length(), r)?;
    let value = k * photon.scattered(medium, seg.dir())? * weight;
    Contribution::finite(value, at_point(s), 1.0, 0)
}

/// P-B2D: the beam radiance estimate of a photon point,
/// `K2(d) f_p(w · −w_c) Tr(s*) (σ_s/σ_t) Φ`, with `d` the distance from the photon to
/// the segment's line and `s*` the parameter of the foot point.
///
/// Jarosz et al. 2011, the "Point × Beam (2D)" beam radiance estimate.
///
/// # Numerics
///
/// `None` if the foot point is outside the segment or `r` is not positive; value 0
/// outside the kernel.
#[inline]
pub fn pb2d<P: Phase>(
    medium: &Medium<P>,
    photon: &PhotonPoint,
    seg: &Segment,
    kernel: Kernel,
    r: f64,
) -> Option<Contribution> {
    let s = seg.project(photon.position);
    if !(s >= seg.s_min() && s <= seg.s_max()) {
        return None;
    }
    let d = (photon.position - seg.at(s)).length();
    let k = kernel.k2(d, r)?;
    let value = k * transmittance(medium.sigma_t(), s)? * photon.scattered(medium, seg.dir())?;
    Contribution::finite(value, at_point(s), 1.0, 0)
}

/// P-B3D: a photon point blurred over a ball of radius `r`, integrated along the
/// chord `[s−, s+]` of the segment through it:
/// `f_p(w · −w_c) (σ_s/σ_t) Φ / (4/3 π r³) · ∫_{s−}^{s+} Tr(s) ds`.
///
/// Jarosz et al. 2011, Eq. 11 — the analytic term of the control variate. Box kernel
/// only: that is what makes the chord integral closed-form.
///
/// # Numerics
///
/// `None` if the segment misses the ball or `r` is not positive. The chord integral
/// is [`chord_integral`](crate::transmittance::chord_integral)'s, taken in the local
/// parameter of the ball's centre: accurate from optical depth 1e-12 to 1e4, and for a
/// ball far from the camera. The product is formed weight first, `(f_p σ_s/σ_t Φ · ∫) ·
/// K₃`, so that a ball of radius 1e6 (`K₃` ≈ 2e-19) behind an optical depth of 700
/// keeps its value for a photon weight of 1 or more (`K₃ ∫` alone underflows there).
/// `None` where `f_p σ_s/σ_t Φ · ∫` overflows, which needs a weight and a chord
/// integral (at most the chord's length) whose product exceeds about 1e309: a weight
/// of 1e303 over a ball of radius 1e9 in a thin medium.
#[inline]
pub fn pb3d<P: Phase>(
    medium: &Medium<P>,
    photon: &PhotonPoint,
    seg: &Segment,
    r: f64,
) -> Option<Contribution> {
    let chord = ball_chord_local(seg, photon.position, r)?;
    let k = Kernel::Box.k3(0.0, r)?;
    // In the local parameter σ = s − s_ref, so the chord's length keeps full accuracy.
    let sigma_t = medium.sigma_t();
    let (lo, hi) = (chord.span.s_minus, chord.span.s_plus);
    let integral = affine_chord_integral(sigma_t * chord.s_ref, sigma_t, lo, hi)?;
    // The weight first, then the integral, then the kernel's normalisation, as the
    // other chord estimators order their products: `K₃ ∫` of a large ball under a
    // dense medium underflows where the whole value does not. (An order chosen per
    // query by the factors' sizes, which also avoids the overflow below, made `pb3d`
    // with Henyey–Greenstein 13 % slower: 51.9 → 58.7 ns.)
    let value = photon.scattered(medium, seg.dir())? * integral * k;
    Contribution::finite(value, chord.global, 1.0, 0)
}
