//! Photon volumes: V-P0D and V-B (Bitterli & Jarosz 2017; the chord control variate
//! that the supplement only suggests for volumes, Sec. 1).

use glam::DVec3;

use super::{Contribution, Edge, Medium, at_point, is_camera_point};
use crate::control_variate::{ChordSampling, estimate_value};
use crate::geometry::{Affine, Parallelepiped, Segment};
use crate::math;
use crate::phase::Phase;

/// A photon volume `x + α t_a w_a + β t_b w_b + γ t_d w_d`, `α, β, γ ∈ [0, 1]`, swept
/// along three photon path segments, with the weight `Φ` before the first swept
/// distance.
///
/// A point of the volume is reached from edge `a` along `w_b`, then along `w_d`: the
/// estimators ask the visibility closure for both legs, `(x + α a, w_b, β t_b)` and
/// then `(x + α a + β b, w_d, γ t_d)`, the second only if the first is clear.
///
/// 136 bytes: the frame stores `1/det`, the dual vectors and edge lengths are
/// recomputed per query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonVolume {
    frame: Parallelepiped,
    weight: f64,
    /// The optical depths `k_i t_i` of the whole edges (0 for short ones).
    depth: [f64; 3],
}

impl PhotonVolume {
    /// A volume, checked.
    ///
    /// # Numerics
    ///
    /// `None` for non-finite input, non-unit directions (beyond 1e-9), a negative
    /// weight, or a degenerate parallelepiped: an edge of zero length or
    /// `|det[w_a, w_b, w_d]| ≤ 1e-12` ([`Parallelepiped::new`]). A renderer falls back
    /// to the plane spanned by `a`, `b` for such a sample. `None` also for an edge
    /// shorter than about 1.5e-154 or longer than 1.3e154, whose square leaves the
    /// normal range: the queries take the edges' lengths from their squares.
    #[must_use]
    pub fn new(origin: DVec3, a: Edge, b: Edge, d: Edge, weight: f64) -> Option<Self> {
        let edges = [a, b, d];
        if !(edges.iter().all(Edge::is_valid_side) && weight >= 0.0 && weight.is_finite()) {
            return None;
        }
        let frame = Parallelepiped::new(origin, a.vector(), b.vector(), d.vector())?;
        Some(Self {
            frame,
            weight,
            depth: edges.map(|e| e.decay * e.length),
        })
    }

    /// The parallelepiped and its frame.
    #[inline]
    #[must_use]
    pub fn frame(&self) -> &Parallelepiped {
        &self.frame
    }

    /// The edges `[a, b, d]` (directions and lengths recovered from the edge vectors,
    /// to a few ulp: [`new`](Self::new) keeps their squares in the normal range).
    #[inline]
    #[must_use]
    pub fn edges(&self) -> [Edge; 3] {
        let v = self.frame.edges();
        [0, 1, 2].map(|i| Edge::from_vector_depth(v[i], self.depth[i]))
    }

    /// The weight `Φ`.
    #[inline]
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// The Jacobian `|det[w_a, w_b, w_d]| = |det[a, b, d]| / (|a| |b| |d|)`, from the
    /// frame's own `det` (that of the chord lengths).
    ///
    /// # Numerics
    ///
    /// A few ulp: each length from its own square, which [`new`](Self::new) keeps in the
    /// normal range, and the lengths divided out after a product of two (not of their
    /// squares, which can leave the range for edges of 1e-136 beside 1e2).
    #[inline]
    #[must_use]
    pub fn jacobian(&self) -> f64 {
        // The lengths one by one: the product of their squares can overflow or underflow
        // for edges in range (1e-136 beside 1e2).
        let [a, b, d] = self.frame.edges();
        let lengths = math::sqrt(a.length_squared()) * math::sqrt(b.length_squared());
        self.frame.volume() / lengths / math::sqrt(d.length_squared())
    }

    /// Visibility of the volume point at local coordinates `c`: both legs. Returns
    /// whether it is visible and how many queries were made.
    #[inline]
    fn visibility(
        &self,
        c: [f64; 3],
        visible: &mut impl FnMut(DVec3, DVec3, f64) -> bool,
    ) -> (bool, u32) {
        let [alpha, beta, gamma] = c.map(|x| x.clamp(0.0, 1.0));
        let [a, b, d] = self.frame.edges();
        let on_a = self.frame.origin() + a * alpha;
        let len_b = b.length();
        if !visible(on_a, b / len_b, beta * len_b) {
            return (false, 1);
        }
        let len_d = d.length();
        (visible(on_a + b * beta, d / len_d, gamma * len_d), 2)
    }

    /// The exponent `Σ k_i t_i c_i` of the edges' distance throughput (exactly 0 for
    /// short edges and finite `c`).
    #[inline]
    fn edge_exponent(&self, c: [f64; 3]) -> f64 {
        self.depth[0] * c[0] + self.depth[1] * c[1] + self.depth[2] * c[2]
    }

    /// The direction `w_d` of the last edge, which meets the camera.
    #[inline]
    fn last_dir(&self) -> DVec3 {
        self.frame.edges()[2].normalize()
    }
}

/// V-P0D: a photon volume's contribution at a camera point `y(s)` inside it,
/// `σ_s³ f_p(w_d · −w_c) T V Φ / |det[w_a, w_b, w_d]| · Tr(s)/p(s)`.
///
/// `camera = (s, Tr(s)/p(s))` as in [`pp3d`](super::pp3d). Up to two visibility
/// queries; an occluded point gives `Some` with value 0.
///
/// # Numerics
///
/// `None` if `y(s)` is outside the volume (faces inclusive) or `s` outside the
/// segment, or the camera weight is negative or non-finite.
#[inline]
pub fn vp0d<P: Phase>(
    medium: &Medium<P>,
    volume: &PhotonVolume,
    seg: &Segment,
    camera: (f64, f64),
    mut visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    if !is_camera_point(seg, camera) {
        return None;
    }
    let (s, weight) = camera;
    let c = volume.frame.coordinates(seg.at(s));
    if !c.iter().all(|x| (0.0..=1.0).contains(x)) {
        return None;
    }
    let (seen, rays) = volume.visibility(c, &mut visible);
    let jacobian = volume.jacobian();
    if !seen {
        return Contribution::finite(0.0, at_point(s), jacobian, rays);
    }
    let sigma_s = medium.sigma_s();
    let phase = medium.camera_phase(volume.last_dir(), seg.dir())?;
    let throughput = math::exp(-volume.edge_exponent(c));
    let value =
        sigma_s * sigma_s * sigma_s * phase * throughput * volume.weight * weight / jacobian;
    Contribution::finite(value, at_point(s), jacobian, rays)
}

/// V-B: a photon volume integrated along the chord of the segment through it,
/// `σ_s³ f_p(w_d · −w_c) Φ / |det[w_a, w_b, w_d]| · ∫_{s−}^{s+} V(s) T(s) Tr(s) ds`,
/// with the chord integral by the control variate (or naively), as for
/// [`qb1d`](super::qb1d).
///
/// # Numerics
///
/// `None` if the segment misses the volume, `u` is empty or leaves `[0, 1)`, or the
/// value overflows. The throughput is formed before the other factors, as in
/// [`qb1d`](super::qb1d), with the same absolute error where it is subnormal.
#[inline]
pub fn vb<P: Phase>(
    medium: &Medium<P>,
    volume: &PhotonVolume,
    seg: &Segment,
    u: &[f64],
    sampling: ChordSampling,
    mut visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    let bc = volume.frame.chord(seg)?;
    // Integrate in the local parameter σ = s − s_ref, s_ref at a face plane's crossing
    // (Parallelepiped::chord). There the coordinates are accurate and O(1), so for a
    // nearly flat box, whose coordinates change by O(1) over a chord of length
    // O(det), the exponent is O(1) at σ = 0 and its rate times the chord length is
    // O(1) too: nothing cancels. The chord length carries the same rounding of det as
    // the Jacobian, which cancels in their ratio.
    // From the chord's start where `σ_t s_ref` overflows.
    let (local, coords) = bc
        .local
        .with_finite_exponent(medium.sigma_t(), bc.local_coords);
    let exponent = Affine {
        at0: medium.sigma_t() * local.s_ref + volume.edge_exponent(coords.map(|c| c.at0)),
        rate: medium.sigma_t() + volume.edge_exponent(coords.map(|c| c.rate)),
    };
    let mut rays = 0;
    let integral = estimate_value(
        exponent,
        local.span,
        u,
        |sigma| {
            let (seen, n) = volume.visibility(coords.map(|c| c.at(sigma)), &mut visible);
            rays += n;
            seen
        },
        sampling,
    )?;
    let sigma_s = medium.sigma_s();
    let phase = medium.camera_phase(volume.last_dir(), seg.dir())?;
    let jacobian = volume.jacobian();
    let value = sigma_s * sigma_s * sigma_s * phase * volume.weight * integral / jacobian;
    Contribution::finite(value, bc.chord, jacobian, rays)
}
