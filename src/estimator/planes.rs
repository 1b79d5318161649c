//! Photon planes: Q-B0D and Q-B1D (Bitterli & Jarosz 2017, Sec. 5; supplement Sec. 1).

use glam::DVec3;

use super::{Contribution, Edge, Medium, at_point};
use crate::control_variate::{ChordSampling, estimate_value};
use crate::geometry::{Affine, Parallelogram, Segment};
use crate::math;
use crate::phase::Phase;

/// A photon plane `x + α t_a w_a + β t_b w_b`, `α, β ∈ [0, 1]`, swept from the photon
/// vertex `x` along two path segments, with the weight `Φ` before the first swept
/// distance.
///
/// For a short–short plane from vertices `x_{l−2}, x_{l−1}` (`DESIGN.md`): `a` is
/// segment `l−2` with its actual length `t_{l−2}`, `b` is segment `l−1` with its
/// *unclamped* sampled length `ℓ_{l−1}`, both short. A point of the plane can then be
/// hidden from its point on edge `a`: the estimators ask the visibility closure for
/// `(x + α a, w_b, β t_b)`.
///
/// The frame is precomputed at construction, as a renderer does once per primitive.
/// The whole plane is 128 bytes (checked at compile time): what is cheap to recompute
/// (edge lengths, the dual vectors) is recomputed per query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonPlane {
    frame: Parallelogram,
    weight: f64,
    /// The optical depths `k_a t_a`, `k_b t_b` of the whole edges (0 for short ones),
    /// so that the edge throughput's exponent is affine in `(α, β)` with no length
    /// to recover per query.
    depth: [f64; 2],
}

const _: () = assert!(core::mem::size_of::<PhotonPlane>() <= 128);

impl PhotonPlane {
    /// A plane, checked.
    ///
    /// # Numerics
    ///
    /// `None` for non-finite input, non-unit directions (beyond 1e-9), a negative
    /// weight, or a degenerate parallelogram: an edge of zero length or edges parallel
    /// to within 1e-12 rad ([`Parallelogram::new`]). A renderer falls back to the
    /// beam along `a` for such a sample.
    #[must_use]
    pub fn new(origin: DVec3, a: Edge, b: Edge, weight: f64) -> Option<Self> {
        if !(a.is_valid() && b.is_valid() && weight >= 0.0 && weight.is_finite()) {
            return None;
        }
        let frame = Parallelogram::new(origin, a.vector(), b.vector())?;
        Some(Self {
            frame,
            weight,
            depth: [a.decay * a.length, b.decay * b.length],
        })
    }

    /// The parallelogram and its frame.
    #[inline]
    #[must_use]
    pub fn frame(&self) -> &Parallelogram {
        &self.frame
    }

    /// The first edge (direction and length recovered from the edge vector, to an ulp).
    #[inline]
    #[must_use]
    pub fn edge_a(&self) -> Edge {
        Edge::from_vector_depth(self.frame.edge_a(), self.depth[0])
    }

    /// The second edge (direction and length recovered from the edge vector, to an ulp).
    #[inline]
    #[must_use]
    pub fn edge_b(&self) -> Edge {
        Edge::from_vector_depth(self.frame.edge_b(), self.depth[1])
    }

    /// The weight `Φ`.
    #[inline]
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// The Q-B1D Jacobian `|w_a × w_b| = |a × b| / (|a| |b|)`, from the frame's dual
    /// vectors: `|a| = |a × b| |dual_b|` and `|b| = |a × b| |dual_a|`.
    ///
    /// # Numerics
    ///
    /// `1 / ((|a × b| |dual_b|) |dual_a|)`: the first product is `|a|` and the second
    /// `1 / sin`, both in range for any plane [`PhotonPlane::new`] accepts (the square
    /// of their product, `|dual_a|² |dual_b|²`, overflows for an edge of 1e-136 beside
    /// one of 49 at a sine of 1e-11).
    #[inline]
    #[must_use]
    pub fn area_jacobian(&self) -> f64 {
        1.0 / self.inv_area_jacobian()
    }

    /// `1 / |w_a × w_b| = |a| |b| / |a × b|`, with no division: what the estimators
    /// multiply by.
    #[inline]
    fn inv_area_jacobian(&self) -> f64 {
        let (la2, lb2) = self.frame.dual_lengths_squared();
        (self.frame.area() * math::sqrt(la2)) * math::sqrt(lb2)
    }

    /// The Q-B0D Jacobian `|(w_a × w_b) · w_c|` for a camera direction `w_c`.
    #[inline]
    #[must_use]
    pub fn ray_jacobian(&self, w_c: DVec3) -> f64 {
        self.area_jacobian() * w_c.dot(self.frame.normal()).abs()
    }

    /// The unit direction `w_b` of the second edge.
    #[inline]
    fn dir_b(&self) -> DVec3 {
        self.frame.edge_b().normalize()
    }

    /// The visibility query for the plane point `(α, β)`: from its point on edge `a`
    /// along `w_b` for `β t_b`.
    #[inline]
    fn shadow_ray(&self, alpha: f64, beta: f64) -> (DVec3, DVec3, f64) {
        let (alpha, beta) = (alpha.clamp(0.0, 1.0), beta.clamp(0.0, 1.0));
        let (a, b) = (self.frame.edge_a(), self.frame.edge_b());
        let len_b = b.length();
        let on_a = self.frame.origin() + a * alpha;
        (on_a, b / len_b, beta * len_b)
    }

    /// The exponent of the edges' distance throughput, `k_a t_a α + k_b t_b β` (exactly
    /// 0 for short edges and finite `α`, `β`).
    #[inline]
    fn edge_exponent(&self, alpha: f64, beta: f64) -> f64 {
        self.depth[0] * alpha + self.depth[1] * beta
    }
}

/// Q-B0D, the unblurred photon plane: where the segment crosses the plane at `y(s)`
/// with plane coordinates `(α, β)`,
/// `σ_s² f_p(w_b · −w_c) Tr(s) T(α, β) V Φ / |(w_a × w_b) · w_c|`,
/// `T = e^{−(k_a t_a α + k_b t_b β)}` (1 for short edges).
///
/// Bitterli & Jarosz 2017 (the unblurred plane estimator). One visibility query per crossing;
/// an occluded crossing gives `Some` with value 0.
///
/// # Numerics
///
/// `None` if the segment misses the plane, lies in it, or the Jacobian is so small
/// (a ray grazing the plane at ~1e-300 rad) that the value overflows.
#[inline]
pub fn qb0d<P: Phase>(
    medium: &Medium<P>,
    plane: &PhotonPlane,
    seg: &Segment,
    mut visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    let hit = plane.frame.hit(seg)?;
    let jacobian = plane.ray_jacobian(seg.dir());
    let (o, w, t) = plane.shadow_ray(hit.alpha, hit.beta);
    if !visible(o, w, t) {
        return Contribution::finite(0.0, at_point(hit.s), jacobian, 1);
    }
    let sigma_s = medium.sigma_s();
    let phase = medium.camera_phase(plane.dir_b(), seg.dir())?;
    let throughput =
        math::exp(-(medium.sigma_t() * hit.s + plane.edge_exponent(hit.alpha, hit.beta)));
    let value = sigma_s * sigma_s * phase * throughput * plane.weight / jacobian;
    Contribution::finite(value, at_point(hit.s), jacobian, 1)
}

/// Q-B1D, the photon plane blurred by a box of half-width `r` along its normal:
/// `σ_s² f_p(w_b · −w_c) Φ / (2r |w_a × w_b|) · ∫_{s−}^{s+} V(s) T(s) Tr(s) ds` over the
/// chord `[s−, s+]` of the segment through the slab.
///
/// Bitterli & Jarosz 2017, Eq. 17; the chord integral by the supplement's control
/// variate (Eq. 10) or naively, with `u.len()` uniform samples and one visibility
/// query each. The edge throughput `T(s)` of long edges is integrated exactly (it is
/// affine in the exponent), not frozen at the chord's centre.
///
/// # Numerics
///
/// `None` if the segment misses the slab, `r` is not positive, `u` is empty or leaves
/// `[0, 1)`, or the value overflows. A segment parallel to the plane gets all of its
/// range inside the slab or none.
#[inline]
pub fn qb1d<P: Phase>(
    medium: &Medium<P>,
    plane: &PhotonPlane,
    seg: &Segment,
    r: f64,
    u: &[f64],
    sampling: ChordSampling,
    mut visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    let slab = plane.frame.slab_chord(seg, r)?;
    // Integrate in the local parameter σ = s − s_ref: the chord's length keeps full
    // relative accuracy however far the camera is.
    let (alpha, beta, local) = (slab.local_alpha, slab.local_beta, slab.local);
    let exponent = Affine {
        at0: medium.sigma_t() * local.s_ref + plane.edge_exponent(alpha.at0, beta.at0),
        rate: medium.sigma_t() + plane.edge_exponent(alpha.rate, beta.rate),
    };
    let integral = estimate_value(
        exponent,
        local.span,
        u,
        |sigma| {
            let (o, w, t) = plane.shadow_ray(alpha.at(sigma), beta.at(sigma));
            visible(o, w, t)
        },
        sampling,
    )?;
    let sigma_s = medium.sigma_s();
    let phase = medium.camera_phase(plane.dir_b(), seg.dir())?;
    let inv_jacobian = plane.inv_area_jacobian();
    let value = sigma_s * sigma_s * phase * plane.weight * integral * inv_jacobian / (2.0 * r);
    Contribution::finite(value, slab.chord, 1.0 / inv_jacobian, u.len() as u32)
}
