//! Photon planes: Q-B0D and Q-B1D (Bitterli & Jarosz 2017, Sec. 5; supplement Sec. 1).

use glam::DVec3;

use super::{Contribution, Edge, Medium, at_point};
use crate::control_variate::{ChordSampling, estimate_value};
use crate::geometry::{Affine, Parallelogram, Segment, SlabChord, Viewpoint};
use crate::math;
use crate::pair::quotients;
use crate::phase::Phase;

/// What a photon plane stores of its edges' optical depths: [`AnyEdges`] (short or
/// long, 16 bytes) or [`ShortEdges`] (both short, nothing: the edge throughput is 1 and
/// its exponent is not computed at all).
pub trait EdgeDepths: Copy + core::fmt::Debug + PartialEq + private::Sealed {
    /// The storage of the depths `[k_a t_a, k_b t_b]`; `None` if it cannot hold them.
    ///
    /// # Numerics
    ///
    /// [`AnyEdges`] holds any depths as given (never `None`, not checked for
    /// finiteness); [`ShortEdges`] only exactly `[0, 0]` (either sign of zero, no
    /// tolerance), so a short edge with a tiny non-zero decay gives `None`.
    fn from_depths(depths: [f64; 2]) -> Option<Self>;
    /// The depths `[k_a t_a, k_b t_b]` (0 for a short edge).
    fn depths(&self) -> [f64; 2];
    /// The exponent of the edges' distance throughput, `k_a t_a α + k_b t_b β` (exactly
    /// 0 for short edges and finite `α`, `β`).
    ///
    /// # Numerics
    ///
    /// [`AnyEdges`]: two products and a sum, rounded; NaN for a non-finite `α` or `β`
    /// even beside a zero depth (`0 · ∞`). [`ShortEdges`]: the constant 0, its arguments
    /// unread.
    fn exponent(&self, alpha: f64, beta: f64) -> f64;
}

mod private {
    pub trait Sealed {}
    impl Sealed for super::AnyEdges {}
    impl Sealed for super::ShortEdges {}
}

/// Edge depths of any plane: the optical depths `k_a t_a`, `k_b t_b` of the whole
/// edges (0 for short ones), so that the edge throughput's exponent is affine in
/// `(α, β)` with no length to recover per query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnyEdges([f64; 2]);

impl EdgeDepths for AnyEdges {
    #[inline]
    fn from_depths(depths: [f64; 2]) -> Option<Self> {
        Some(Self(depths))
    }
    #[inline]
    fn depths(&self) -> [f64; 2] {
        self.0
    }
    #[inline]
    fn exponent(&self, alpha: f64, beta: f64) -> f64 {
        self.0[0] * alpha + self.0[1] * beta
    }
}

/// Edge depths of a short–short plane (the one the paper's renderer builds): none
/// stored, none computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShortEdges;

impl EdgeDepths for ShortEdges {
    #[inline]
    fn from_depths(depths: [f64; 2]) -> Option<Self> {
        (depths == [0.0, 0.0]).then_some(Self)
    }
    #[inline]
    fn depths(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
    #[inline]
    fn exponent(&self, _alpha: f64, _beta: f64) -> f64 {
        0.0
    }
}

/// A photon plane `x + α t_a w_a + β t_b w_b`, `α, β ∈ [0, 1]`, swept from the photon
/// vertex `x` along two path segments, with the weight `Φ` before the first swept
/// distance.
///
/// For a short–short plane from vertices `x_{l−2}, x_{l−1}` (Bitterli & Jarosz 2017,
/// Sec. 5): `a` is segment `l−2` with its actual length `t_{l−2}`, `b` is segment `l−1`
/// with its *unclamped* sampled length `ℓ_{l−1}`, both short. A point of the plane can
/// then be hidden from its point on edge `a`: the estimators ask the visibility closure
/// for `(x + α a, w_b, β t_b)`.
///
/// The frame is precomputed at construction, as a renderer does once per primitive.
/// `PhotonPlane` (any edges, [`new`](Self::new)) is 128 bytes and
/// `PhotonPlane<ShortEdges>` (both edges short, [`short`](PhotonPlane::short)) 112
/// (checked at compile time): what is cheap to recompute (edge lengths, the dual
/// vectors) is recomputed per query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonPlane<D: EdgeDepths = AnyEdges> {
    frame: Parallelogram,
    /// `Φ |a| |b| / |a × b|`: the weight over the area Jacobian, the product both
    /// estimators multiply by, formed once.
    weight_per_jacobian: f64,
    depth: D,
}

const _: () = assert!(core::mem::size_of::<PhotonPlane>() <= 128);
const _: () = assert!(core::mem::size_of::<PhotonPlane<ShortEdges>>() <= 112);

impl PhotonPlane {
    /// A plane, checked.
    ///
    /// # Numerics
    ///
    /// `None` for non-finite input, non-unit directions (beyond 1e-9), a negative
    /// weight, or a degenerate parallelogram: an edge of zero length or edges parallel
    /// to within 1e-12 rad ([`Parallelogram::new`]). A renderer falls back to the
    /// beam along `a` for such a sample. `None` for an edge shorter than about 1.5e-154
    /// or longer than 1.3e154, whose square leaves the normal range: the queries take
    /// the edges' lengths from their squares. `None` also where `Φ / |w_a × w_b|` (stored:
    /// both estimators multiply by it) overflows, for `Φ` above about 1e296: no query
    /// of such a plane could return a finite value.
    #[must_use]
    pub fn new(origin: DVec3, a: Edge, b: Edge, weight: f64) -> Option<Self> {
        Self::build(origin, a, b, weight)
    }
}

impl PhotonPlane<ShortEdges> {
    /// A short–short plane, checked as [`PhotonPlane::new`]; `None` also if an edge's
    /// optical depth `k t` is not 0 (a long edge).
    ///
    /// # Numerics
    ///
    /// `None` wherever [`PhotonPlane::new`] gives it, and where either product `k t` (as
    /// rounded) is not exactly 0: no tolerance, so a chromatic short edge with a small
    /// non-zero decay needs [`PhotonPlane::new`].
    #[must_use]
    pub fn short(origin: DVec3, a: Edge, b: Edge, weight: f64) -> Option<Self> {
        Self::build(origin, a, b, weight)
    }
}

impl<D: EdgeDepths> PhotonPlane<D> {
    fn build(origin: DVec3, a: Edge, b: Edge, weight: f64) -> Option<Self> {
        if !(a.is_valid_side() && b.is_valid_side() && weight >= 0.0 && weight.is_finite()) {
            return None;
        }
        let depth = D::from_depths([a.decay * a.length, b.decay * b.length])?;
        let frame = Parallelogram::new(origin, a.vector(), b.vector())?;
        let plane = Self {
            frame,
            weight_per_jacobian: 0.0,
            depth,
        };
        let weight_per_jacobian = weight * plane.inv_area_jacobian();
        weight_per_jacobian.is_finite().then_some(Self {
            weight_per_jacobian,
            ..plane
        })
    }

    /// The parallelogram and its frame.
    #[inline]
    #[must_use]
    pub fn frame(&self) -> &Parallelogram {
        &self.frame
    }

    /// The first edge (direction and length recovered from the edge vector).
    ///
    /// # Numerics
    ///
    /// The vector is rebuilt from the frame (a rounding per component) and its length
    /// taken from its own square, which [`new`](PhotonPlane::new) keeps in the normal
    /// range: to a few ulp.
    #[inline]
    #[must_use]
    pub fn edge_a(&self) -> Edge {
        Edge::from_vector_depth(self.frame.edge_a(), self.depth.depths()[0])
    }

    /// The second edge (direction and length recovered from the edge vector, to an ulp).
    ///
    /// # Numerics
    ///
    /// As [`edge_a`](Self::edge_a): to a few ulp.
    #[inline]
    #[must_use]
    pub fn edge_b(&self) -> Edge {
        Edge::from_vector_depth(self.frame.edge_b(), self.depth.depths()[1])
    }

    /// The weight `Φ` (recovered from the stored `Φ / |w_a × w_b|`, to an ulp or two).
    ///
    /// # Numerics
    ///
    /// `(Φ / J) · J` with `J` the [`area_jacobian`](Self::area_jacobian): three roundings
    /// (the stored quotient, `J`, the product), so about `1.5 ε` relative; exactly 0 for
    /// `Φ = 0`. Finite for every plane that was built (its `Φ / J` and `1 / J` are).
    #[inline]
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.weight_per_jacobian * self.area_jacobian()
    }

    /// The Q-B1D Jacobian `|w_a × w_b| = |a × b| / (|a| |b|)`, from the frame's dual
    /// vectors: `|a| = |a × b| |dual_b|` and `|b| = |a × b| |dual_a|`.
    ///
    /// # Numerics
    ///
    /// `1 / ((|a × b| |dual_b|) |dual_a|)`: the first product is `|a|` and the second
    /// `1 / sin`, both in range for any plane [`PhotonPlane::new`] accepts. Where a dual
    /// vector's squared length leaves the normal range, the duals are scaled first: an
    /// edge of 6e-154 beside one of 56 at a sine of 1e-10 (a fuzz input) has
    /// `|dual_b|² ≈ 2e324`, and one of 4e-309 beside one of 5e150 has `|dual_b|` itself
    /// beyond f64.
    #[inline]
    #[must_use]
    pub fn area_jacobian(&self) -> f64 {
        1.0 / self.inv_area_jacobian()
    }

    /// `1 / |w_a × w_b| = |a| |b| / |a × b|`, with no division: what the estimators
    /// multiply by.
    #[inline]
    fn inv_area_jacobian(&self) -> f64 {
        match self.frame.dual_lengths() {
            Some([la, lb]) => (self.frame.area() * lb) * la,
            None => {
                let (dual_a, dual_b) = self.frame.duals();
                inv_area_jacobian_scaled(self.frame.area(), dual_a, dual_b)
            }
        }
    }

    /// The Q-B0D Jacobian `|(w_a × w_b) · w_c|` for a camera direction `w_c`.
    ///
    /// # Numerics
    ///
    /// Assumes a unit `w_c` (not checked: the result scales with `|w_c|`). The
    /// [`area_jacobian`](Self::area_jacobian) times `|w_c · n̂|`, two more roundings; 0
    /// where `w_c · n̂` is (a ray parallel to the plane).
    #[inline]
    #[must_use]
    pub fn ray_jacobian(&self, w_c: DVec3) -> f64 {
        self.area_jacobian() * w_c.dot(self.frame.normal()).abs()
    }

    /// What the estimators form from the frame alone (the compiler drops what a query
    /// does not use): per query in [`qb0d`] and [`qb1d`], once per viewpoint in
    /// [`PlaneView`].
    #[inline(always)]
    fn edge_frame(&self) -> EdgeFrame {
        self.edge_frame_with(self.area_jacobian())
    }

    /// [`edge_frame`](Self::edge_frame) with the area Jacobian given (the caller has
    /// divided for it).
    #[inline(always)]
    fn edge_frame_with(&self, area_jacobian: f64) -> EdgeFrame {
        let b = self.frame.edge_b();
        let len_b = b.length();
        EdgeFrame {
            edge_a: self.frame.edge_a(),
            // One division, not three: the direction is unit to an ulp either way.
            dir_b: b * (1.0 / len_b),
            len_b,
            area_jacobian,
        }
    }

    /// The plane blurred by `r` seen from the point `o`: what every camera segment
    /// starting there shares, formed once, for [`qb1d_from`] (a pinhole camera forms
    /// one per plane and reuses it for all its rays).
    ///
    /// # Numerics
    ///
    /// The viewpoint's ([`Parallelogram::viewpoint`]); a bad `r` is kept as given (its
    /// queries are `None`, as `qb1d`'s are).
    #[inline]
    #[must_use]
    pub fn view_from(&self, o: DVec3, r: f64) -> PlaneView<'_, D> {
        PlaneView {
            plane: self,
            view: self.frame.viewpoint(o, r),
            edges: self.edge_frame(),
            inv_width: 0.5 / r,
        }
    }

    /// The exponent of the edges' distance throughput ([`EdgeDepths::exponent`]).
    #[inline]
    fn edge_exponent(&self, alpha: f64, beta: f64) -> f64 {
        self.depth.exponent(alpha, beta)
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
/// (a ray grazing the plane at ~1e-300 rad) that it underflows to 0 or the value
/// overflows.
#[inline]
pub fn qb0d<P: Phase, D: EdgeDepths>(
    medium: &Medium<P>,
    plane: &PhotonPlane<D>,
    seg: &Segment,
    mut visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    let hit = plane.frame.hit(seg)?;
    let edges = plane.edge_frame();
    let w_c_dot_n = seg.dir().dot(plane.frame.normal());
    let jacobian = edges.area_jacobian * w_c_dot_n.abs();
    if !(jacobian > 0.0) {
        return None;
    }
    let (o, w, t) = edges.shadow_ray(plane.frame.origin(), hit.alpha, hit.beta);
    if !visible(o, w, t) {
        return Contribution::finite(0.0, at_point(hit.s), jacobian, 1);
    }
    let sigma_s = medium.sigma_s();
    let phase = medium.camera_phase(edges.dir_b, seg.dir())?;
    let throughput =
        math::exp(-(medium.sigma_t() * hit.s + plane.edge_exponent(hit.alpha, hit.beta)));
    let value =
        sigma_s * sigma_s * phase * throughput * plane.weight_per_jacobian / w_c_dot_n.abs();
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
/// `None` if the segment misses the slab, `r` is not positive (or so small, below
/// 2.8e-309, that `1/2r` overflows), `u` is empty or leaves `[0, 1)`, or the value
/// overflows. A segment parallel to the plane gets all of its
/// range inside the slab or none. The throughput `T Tr` (at a sample, or integrated
/// over the chord) is formed before the weight and the other factors multiply it:
/// where it is subnormal (an exponent above about 708), the value carries that
/// subnormal's absolute error, up to 2^-1074 times those factors and the chord's
/// length, and can keep few digits (a throughput of 13.2 · 2^-1074 under a weight of
/// 8e21 came out 1.6 % low; `fuzz/regressions/qb1d`).
#[inline]
pub fn qb1d<P: Phase, D: EdgeDepths>(
    medium: &Medium<P>,
    plane: &PhotonPlane<D>,
    seg: &Segment,
    r: f64,
    u: &[f64],
    sampling: ChordSampling,
    visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    let slab = plane.frame.slab_chord(seg, r)?;
    // `1 / 2r` and the area Jacobian by one paired division.
    let [inv_width, area_jacobian] = quotients([0.5, 1.0], [r, plane.inv_area_jacobian()]);
    let edges = plane.edge_frame_with(area_jacobian);
    qb1d_on(
        medium, plane, edges, slab, seg, inv_width, u, sampling, visible,
    )
}

/// `|a × b| |dual_b| |dual_a|` where a dual vector's squared length leaves the normal
/// range (edges of 1e-154 beside ones of 1e150): each dual scaled by its largest
/// component `m`, and the product taken as `((|a × b| m_a) m_b) |dual_a/m_a| |dual_b/m_b|`,
/// whose partial products are about `|b|` and `1 / sin`, both in range.
#[cold]
#[inline(never)]
fn inv_area_jacobian_scaled(area: f64, dual_a: DVec3, dual_b: DVec3) -> f64 {
    match (math::split_length(dual_a), math::split_length(dual_b)) {
        (Some((ma, la)), Some((mb, lb))) => ((area * ma) * mb) * (la * lb),
        _ => area * math::sqrt(dual_a.length_squared() * dual_b.length_squared()),
    }
}

/// The plane's edge vectors and Jacobian as the estimators use them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct EdgeFrame {
    edge_a: DVec3,
    dir_b: DVec3,
    len_b: f64,
    area_jacobian: f64,
}

impl EdgeFrame {
    /// The visibility query for the plane point `(α, β)` of the plane with corner
    /// `origin`: from its point on edge `a` along `w_b` for `β t_b`.
    #[inline(always)]
    fn shadow_ray(&self, origin: DVec3, alpha: f64, beta: f64) -> (DVec3, DVec3, f64) {
        let (alpha, beta) = (alpha.clamp(0.0, 1.0), beta.clamp(0.0, 1.0));
        (origin + self.edge_a * alpha, self.dir_b, beta * self.len_b)
    }
}

/// A photon plane blurred by `r` seen from one point ([`PhotonPlane::view_from`]): its
/// coordinates of the point ([`Viewpoint`]), its edge frame and `1 / 2r`, formed once
/// for the camera segments that start there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneView<'a, D: EdgeDepths = AnyEdges> {
    plane: &'a PhotonPlane<D>,
    view: Viewpoint<'a>,
    edges: EdgeFrame,
    inv_width: f64,
}

impl<D: EdgeDepths> PlaneView<'_, D> {
    /// The plane.
    #[inline]
    #[must_use]
    pub fn plane(&self) -> &PhotonPlane<D> {
        self.plane
    }
}

/// [`qb1d`] for a segment from the point a plane is viewed from
/// ([`PhotonPlane::view_from`]): the chord from [`Viewpoint::slab_chord`],
/// the edge frame from the view, the rest as `qb1d`.
///
/// # Numerics
///
/// As [`qb1d`]; the chord has `slab_chord`'s accuracy (it is `slab_chord`'s own
/// wherever the viewpoint cannot give it as accurately, or `seg` does not start there).
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::control_variate::ChordSampling;
/// use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d, qb1d_from};
/// use photon_kernels::geometry::Segment;
/// use photon_kernels::phase::Isotropic;
/// let fog = Medium::new(0.5, 0.1, Isotropic).unwrap();
/// let plane =
///     PhotonPlane::short(DVec3::ZERO, Edge::short(DVec3::X, 1.0), Edge::short(DVec3::Y, 1.0), 1.0)
///         .unwrap();
/// let camera = DVec3::new(0.3, 0.4, 2.0);
/// let view = plane.view_from(camera, 0.01);
/// let cv = ChordSampling::ControlVariate;
/// for target in [DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.9, 0.2, 0.0)] {
///     let ray = Segment::new(camera, (target - camera).normalize(), 0.0, 5.0).unwrap();
///     let one = qb1d(&fog, &plane, &ray, 0.01, &[0.5], cv, |_, _, _| true).unwrap();
///     let many = qb1d_from(&fog, &view, &ray, &[0.5], cv, |_, _, _| true).unwrap();
///     assert!((one.value - many.value).abs() <= 1e-13 * one.value);
/// }
/// ```
#[inline]
pub fn qb1d_from<P: Phase, D: EdgeDepths>(
    medium: &Medium<P>,
    view: &PlaneView<'_, D>,
    seg: &Segment,
    u: &[f64],
    sampling: ChordSampling,
    visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    let plane = view.plane;
    let slab = view.view.slab_chord(seg)?;
    let (edges, inv_width) = (view.edges, view.inv_width);
    qb1d_on(
        medium, plane, edges, slab, seg, inv_width, u, sampling, visible,
    )
}

/// Q-B1D on the segment's slab chord `slab`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn qb1d_on<P: Phase, D: EdgeDepths>(
    medium: &Medium<P>,
    plane: &PhotonPlane<D>,
    edges: EdgeFrame,
    slab: SlabChord,
    seg: &Segment,
    inv_width: f64,
    u: &[f64],
    sampling: ChordSampling,
    mut visible: impl FnMut(DVec3, DVec3, f64) -> bool,
) -> Option<Contribution> {
    // Integrate in the local parameter σ = s − s_ref: the chord's length keeps full
    // relative accuracy however far the camera is (from the chord's start where
    // `σ_t s_ref` overflows).
    let (local, [alpha, beta]) = slab
        .local
        .with_finite_exponent(medium.sigma_t(), [slab.local_alpha, slab.local_beta]);
    let origin = plane.frame.origin();
    let exponent = Affine {
        at0: medium.sigma_t() * local.s_ref + plane.edge_exponent(alpha.at0, beta.at0),
        rate: medium.sigma_t() + plane.edge_exponent(alpha.rate, beta.rate),
    };
    let integral = estimate_value(
        exponent,
        local.span,
        u,
        |sigma| {
            let (o, w, t) = edges.shadow_ray(origin, alpha.at(sigma), beta.at(sigma));
            visible(o, w, t)
        },
        sampling,
    )?;
    let sigma_s = medium.sigma_s();
    let phase = medium.camera_phase(edges.dir_b, seg.dir())?;
    let value = sigma_s * sigma_s * phase * plane.weight_per_jacobian * integral * inv_width;
    Contribution::finite(value, slab.chord, edges.area_jacobian, u.len() as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control_variate::ChordSampling;
    use crate::phase::{HenyeyGreenstein, Isotropic};
    use crate::random::uniform;
    use rand_pcg::Pcg64Mcg;

    fn unit(rng: &mut Pcg64Mcg) -> DVec3 {
        loop {
            let v = DVec3::new(uniform(rng), uniform(rng), uniform(rng)) * 2.0 - 1.0;
            let l = v.length();
            if l > 0.1 && l < 1.0 {
                return v / l;
            }
        }
    }

    /// A short–short plane without stored depths gives the values of the general
    /// plane with zero depths, bit for bit (its exponent is exactly 0 there: the
    /// general form's `0 α + 0 β`), for both estimators and both phase functions;
    /// `short` refuses a long edge, which the general plane takes.
    #[test]
    fn short_planes_match_general_planes_with_short_edges() {
        let mut rng = Pcg64Mcg::new(0x5eed_0004);
        let iso = Medium::new(0.9, 0.1, Isotropic).unwrap();
        let hg = Medium::new(0.9, 0.1, HenyeyGreenstein::new(0.9).unwrap()).unwrap();
        let mut hits = 0;
        for _ in 0..2000 {
            let (a, b) = (
                Edge::short(unit(&mut rng), 0.1 + uniform(&mut rng)),
                Edge::short(unit(&mut rng), 0.1 + uniform(&mut rng)),
            );
            let origin = DVec3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng));
            let (Some(any), Some(short)) = (
                PhotonPlane::new(origin, a, b, 0.7),
                PhotonPlane::short(origin, a, b, 0.7),
            ) else {
                continue;
            };
            let target = origin + a.vector() * uniform(&mut rng) + b.vector() * uniform(&mut rng);
            let dir = unit(&mut rng);
            let seg = Segment::new(target - dir * 2.0, dir, 0.0, 4.0).unwrap();
            let u = [uniform(&mut rng)];
            let cv = ChordSampling::ControlVariate;
            let vis = |_: DVec3, _: DVec3, _: f64| true;
            let got = qb1d(&iso, &short, &seg, 0.02, &u, cv, vis);
            assert_eq!(got, qb1d(&iso, &any, &seg, 0.02, &u, cv, vis));
            assert_eq!(
                qb1d(&hg, &short, &seg, 0.02, &u, cv, vis),
                qb1d(&hg, &any, &seg, 0.02, &u, cv, vis)
            );
            assert_eq!(qb0d(&iso, &short, &seg, vis), qb0d(&iso, &any, &seg, vis));
            // From a viewpoint at the segment's origin: the same value to the chords'
            // rounding (these chords are well conditioned: 1e-9 is ample and still
            // catches any wrong end).
            let from = qb1d_from(
                &iso,
                &short.view_from(seg.origin(), 0.02),
                &seg,
                &u,
                cv,
                vis,
            );
            assert_eq!(from.is_some(), got.is_some());
            if let (Some(a), Some(b)) = (got, from) {
                assert!(
                    (a.value - b.value).abs() <= 1e-9 * a.value.abs(),
                    "{a:?} vs {b:?}"
                );
            }
            assert_eq!(short.edge_a(), any.edge_a());
            hits += usize::from(got.is_some());
        }
        assert!(hits > 500, "only {hits} chords");
        let long = Edge::long(DVec3::X, 1.0, 0.5);
        let b = Edge::short(DVec3::Y, 1.0);
        assert!(PhotonPlane::new(DVec3::ZERO, long, b, 1.0).is_some());
        assert!(PhotonPlane::short(DVec3::ZERO, long, b, 1.0).is_none());
    }
}
