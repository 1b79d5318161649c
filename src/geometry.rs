//! Camera segments, chords, and the geometric queries of the estimators: ray–plane hits,
//! chords through slabs, parallelepipeds, balls and cylinders, closest approaches.
//!
//! Every query subtracts the primitive's origin from the segment's first, so it works
//! in the primitive's local frame: a feature of size 1e-3 at coordinates 1e6 keeps
//! about 1e-7 relative accuracy, which is what the inputs themselves carry (their ulp is
//! about 1e-10). A coordinate that is constant along the segment (a ray parallel to a
//! face) is tested exactly, so the chord is then all of the segment or nothing.

use glam::DVec3;

use crate::pair::Pair;

/// Edges whose normalised cross product (the sine of the angle between them) or whose
/// normalised determinant falls to this value or below are degenerate: the primitive
/// has no area or volume that f64 can resolve. At the limit the normal still carries
/// about 4 correct digits.
pub const DEGENERACY_THRESHOLD: f64 = 1e-12;

/// A slab chord is referred to another point than its usual one (the plane's crossing,
/// or for the segments that cannot use it the corner's foot) when a coordinate there
/// (height, `α` or `β`) is more than this many half-widths outside its range: below it
/// the chord's length loses at most `log2(SLAB_REREFERENCE)` bits (a relative error
/// under `2^10 ε`), and a renderer's slabs (`r` about 1 % of the scene, heights up to
/// the scene's size) and planes seen from within the scene never pay for the move. A
/// segment with `|w_c·n̂|` below its reciprocal grazes the plane and is referred to
/// the foot, not the crossing (which may lie that many times `|o − p|` along it).
const SLAB_REREFERENCE: f64 = 1024.0;

/// A camera segment `y(s) = o + s w_c`, `s ∈ [s_min, s_max]`, with `w_c` unit and
/// pointing away from the camera.
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::geometry::Segment;
/// let seg = Segment::new(DVec3::ZERO, DVec3::X, 0.0, 2.0).unwrap();
/// assert_eq!(seg.at(1.5), DVec3::new(1.5, 0.0, 0.0));
/// assert!(Segment::new(DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0), 0.0, 1.0).is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    origin: DVec3,
    dir: DVec3,
    s_min: f64,
    s_max: f64,
}

impl Segment {
    /// A segment, checked.
    ///
    /// # Numerics
    ///
    /// `None` unless everything is finite, `0 ≤ s_min ≤ s_max` (parameters are
    /// distances from the camera vertex `o`, so that `Tr(s)` is the camera
    /// transmittance) and `dir` is unit to
    /// `|dir·dir − 1| ≤ 1e-9` (a normalised f64 vector is unit to about 1e-16; the
    /// parameters `s` are distances only for unit directions).
    #[inline]
    #[must_use]
    pub fn new(origin: DVec3, dir: DVec3, s_min: f64, s_max: f64) -> Option<Self> {
        let ok = origin.is_finite()
            && dir.is_finite()
            && s_min.is_finite()
            && s_max.is_finite()
            && 0.0 <= s_min
            && s_min <= s_max
            && (dir.length_squared() - 1.0).abs() <= 1e-9;
        ok.then_some(Self {
            origin,
            dir,
            s_min,
            s_max,
        })
    }

    /// The origin `o`.
    #[inline]
    #[must_use]
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The unit direction `w_c`.
    #[inline]
    #[must_use]
    pub fn dir(&self) -> DVec3 {
        self.dir
    }

    /// The first parameter `s_min`.
    #[inline]
    #[must_use]
    pub fn s_min(&self) -> f64 {
        self.s_min
    }

    /// The last parameter `s_max`.
    #[inline]
    #[must_use]
    pub fn s_max(&self) -> f64 {
        self.s_max
    }

    /// The point `y(s) = o + s w_c`.
    #[inline]
    #[must_use]
    pub fn at(&self, s: f64) -> DVec3 {
        self.origin + self.dir * s
    }

    /// The whole parameter range as a chord.
    #[inline]
    #[must_use]
    pub fn full_chord(&self) -> Chord {
        Chord {
            s_minus: self.s_min,
            s_plus: self.s_max,
        }
    }

    /// The parameter of the orthogonal projection of `x` onto the segment's line,
    /// `(x − o) · w_c`, not clamped to the segment.
    #[inline]
    #[must_use]
    pub fn project(&self, x: DVec3) -> f64 {
        (x - self.origin).dot(self.dir)
    }

    /// Clips the segment's range with the constraints `lo ≤ c(σ) ≤ hi` (`lo ≤ hi`) on
    /// coordinates affine in the local parameter `σ = s − s_ref`, returning the chord
    /// where they all hold, in `σ` and in `s`.
    ///
    /// Straight-line on the common path: per constraint a reciprocal, the two
    /// crossings, and `minsd`/`maxsd`, with no data-dependent branch; one emptiness
    /// test at the end. A rate whose reciprocal is not finite (a coordinate constant
    /// along the segment, to f64 range) takes a branch that a segment crossing the
    /// faces never takes, and is all or nothing. A NaN offset (an overflowed input
    /// offset) gives `None`.
    #[inline(always)]
    fn clip<const N: usize>(
        &self,
        s_ref: f64,
        constraints: [(Affine, f64, f64); N],
    ) -> Option<LocalChord> {
        self.clip_within(s_ref, (f64::NEG_INFINITY, f64::INFINITY), constraints)
    }

    /// [`clip`](Self::clip) inside the window `[lo_c, hi_c]` of `σ` that another
    /// constraint, already solved, leaves (finite or infinite, not NaN).
    #[inline(always)]
    fn clip_within<const N: usize>(
        &self,
        s_ref: f64,
        window: (f64, f64),
        constraints: [(Affine, f64, f64); N],
    ) -> Option<LocalChord> {
        let inv = constraints.map(|(c, _, _)| 1.0 / c.rate);
        // −0.0 is the additive identity, so the test adds nothing for it.
        if !clippable(-0.0, constraints, inv) {
            return self.clip_careful(s_ref, window, constraints);
        }
        self.clip_clippable(s_ref, window, constraints, inv)
    }

    /// [`clip_within`](Self::clip_within) for constraints that pass [`clippable`]
    /// with their reciprocal rates `inv`.
    #[inline(always)]
    fn clip_clippable<const N: usize>(
        &self,
        s_ref: f64,
        window: (f64, f64),
        constraints: [(Affine, f64, f64); N],
        inv: [f64; N],
    ) -> Option<LocalChord> {
        let mut window = window;
        for ((c, lo, hi), inv) in constraints.into_iter().zip(inv) {
            window = narrowed(window, crossings(c, lo, hi, inv));
        }
        self.local_chord(s_ref, window.0, window.1)
    }

    /// [`clip_clippable`](Self::clip_clippable) for a parallelogram's `α` and `β`
    /// (range [`PLANE_RANGE`]) as one pair: `at` their values at `s_ref`, `inv` their
    /// reciprocal rates, which pass [`clippable_pair`].
    #[inline(always)]
    fn clip_plane(
        &self,
        s_ref: f64,
        window: (f64, f64),
        at: Pair,
        inv: Pair,
    ) -> Option<LocalChord> {
        let (lo, hi) = PLANE_RANGE;
        let a = (Pair::splat(lo) - at) * inv;
        let b = (Pair::splat(hi) - at) * inv;
        let (enter, leave) = (a.min_or_second(b).lanes(), a.max_or_second(b).lanes());
        let window = narrowed(window, (enter[0], leave[0]));
        let window = narrowed(window, (enter[1], leave[1]));
        self.local_chord(s_ref, window.0, window.1)
    }

    /// [`clip_within`](Self::clip_within) for constraints with a non-finite reciprocal
    /// rate or offset: a coordinate constant along the segment (to f64 range) is all or
    /// nothing, a NaN offset gives `None`, an infinite one (with a finite rate) an
    /// empty chord.
    #[cold]
    #[inline(always)]
    fn clip_careful<const N: usize>(
        &self,
        s_ref: f64,
        mut window: (f64, f64),
        constraints: [(Affine, f64, f64); N],
    ) -> Option<LocalChord> {
        for (c, lo, hi) in constraints {
            let inv = 1.0 / c.rate;
            if c.at0.is_nan() {
                return None;
            } else if inv.is_finite() {
                window = narrowed(window, crossings(c, lo, hi, inv));
            } else if !(lo <= c.at0 && c.at0 <= hi) {
                return None;
            }
        }
        self.local_chord(s_ref, window.0, window.1)
    }

    /// The chord of the segment with the constraints' range `[lo_c, hi_c]` (in `σ`;
    /// infinite where no constraint bounds it), if not empty. In `s` each end is
    /// `s_ref + σ` moved into `[s_min, s_max]`: an end the constraints leave beyond
    /// the segment's (by more than the rounding of that sum) is `s_min` or `s_max`
    /// exactly.
    #[inline(always)]
    fn local_chord(&self, s_ref: f64, lo_c: f64, hi_c: f64) -> Option<LocalChord> {
        let lo = crate::math::max_or_second(lo_c, self.s_min - s_ref);
        let hi = crate::math::min_or_second(hi_c, self.s_max - s_ref);
        (lo <= hi).then(|| LocalChord {
            s_ref,
            span: Chord {
                s_minus: lo,
                s_plus: hi,
            },
            global: Chord {
                s_minus: self.clamp(s_ref + lo_c),
                s_plus: self.clamp(s_ref + hi_c),
            },
        })
    }

    /// `s` moved into `[s_min, s_max]`, as two selects (`maxsd`, `minsd`); NaN gives
    /// `s_min`. (`f64::clamp` also asserts `s_min ≤ s_max`, which `new` guarantees.)
    #[inline(always)]
    fn clamp(&self, s: f64) -> f64 {
        crate::math::min_or_second(crate::math::max_or_second(s, self.s_min), self.s_max)
    }

    /// The local frame of a primitive at `anchor`: the parameter `s_ref` of the foot of
    /// the perpendicular from `anchor` to the segment's line, and the offset
    /// `y(s_ref) − anchor`. Chords are computed in `σ = s − s_ref`, so their length
    /// does not lose `ε · s` to the difference of two large parameters.
    #[inline(always)]
    fn local_frame_clamped(&self, anchor: DVec3) -> (f64, DVec3) {
        // The foot of the perpendicular from `anchor`, moved into the segment's range:
        // a primitive far larger than the segment (a plane swept along a 1e40 free
        // flight) must be referred to the part of it near the segment.
        let q = self.origin - anchor;
        let s_ref = self.clamp(-q.dot(self.dir));
        (s_ref, q + self.dir * s_ref)
    }

    /// The local frame at the foot of the perpendicular from `centre` (not clamped).
    #[inline(always)]
    fn local_frame(&self, centre: DVec3) -> (f64, DVec3) {
        let q = self.origin - centre;
        let s_ref = -q.dot(self.dir);
        (s_ref, q + self.dir * s_ref)
    }
}

/// Whether `extra` and every constraint's offset and reciprocal rate `inv` are finite,
/// by one test of their sum: a NaN or infinite term makes it non-finite (so may two
/// infinite offsets of opposite signs, or a sum that overflows, which the caller's
/// careful path then sorts out).
#[inline(always)]
fn clippable<const N: usize>(
    extra: f64,
    constraints: [(Affine, f64, f64); N],
    inv: [f64; N],
) -> bool {
    finite_sum(
        extra,
        core::array::from_fn::<_, N, _>(|i| inv[i] + constraints[i].0.at0),
    )
}

/// [`clippable`] for `α` and `β` as one pair: offsets `at`, reciprocal rates `inv`.
#[inline(always)]
fn clippable_pair(at: Pair, inv: Pair) -> bool {
    // −0.0 is the additive identity, so the test adds nothing for it.
    finite_sum(-0.0, (inv + at).lanes())
}

/// Whether `extra + terms[0] + terms[1] + …` is finite.
#[inline(always)]
fn finite_sum<const N: usize>(extra: f64, terms: [f64; N]) -> bool {
    terms.into_iter().fold(extra, |acc, t| acc + t).abs() < f64::INFINITY
}

/// `α` and `β` as affine coordinates from the pairs of their offsets and rates.
#[inline(always)]
fn plane_affines(at: Pair, rate: Pair) -> [Affine; 2] {
    let ([a0, b0], [a1, b1]) = (at.lanes(), rate.lanes());
    [Affine { at0: a0, rate: a1 }, Affine { at0: b0, rate: b1 }]
}

/// The intersection of the windows `[lo, hi]` and `[l, h]` (`maxsd`, `minsd`: a NaN
/// in the second keeps the first's end).
#[inline(always)]
fn narrowed((lo, hi): (f64, f64), (l, h): (f64, f64)) -> (f64, f64) {
    (
        crate::math::max_or_second(l, lo),
        crate::math::min_or_second(h, hi),
    )
}

/// Where `lo ≤ c(σ) ≤ hi` holds, `[σ_lo, σ_hi]`, for `inv = 1 / c.rate` finite and
/// non-zero and `c.at0` finite: the two crossings, ordered by a `minsd` and a `maxsd`
/// (no select on the sign of the rate). No NaN under these conditions.
#[inline(always)]
fn crossings(c: Affine, lo: f64, hi: f64, inv: f64) -> (f64, f64) {
    let a = (lo - c.at0) * inv;
    let b = (hi - c.at0) * inv;
    (
        crate::math::min_or_second(a, b),
        crate::math::max_or_second(a, b),
    )
}

/// A chord in a local parameter: `s = s_ref + σ`, `σ ∈ [span.s_minus, span.s_plus]`,
/// with `s_ref` near the primitive, so that the chord's length `span.length()` keeps
/// full relative accuracy however far the segment's origin is. Integrals over the
/// chord should be taken in `σ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalChord {
    /// The segment parameter of the local origin.
    pub s_ref: f64,
    /// The chord in the local parameter `σ = s − s_ref`.
    pub span: Chord,
    /// The chord in the segment's parameter `s`, inside `[s_min, s_max]`.
    pub global: Chord,
}

impl LocalChord {
    /// The reference `s_ref` and span referred to the chord's own start,
    /// `s_ref + span.s_minus` and `[0, length]`; a coordinate `c(σ)` of the old
    /// reference becomes `c.at(span.s_minus)` there. For
    /// [`with_finite_exponent`](Self::with_finite_exponent): out of line, with scalar
    /// arguments, so that a caller's values stay in registers on its hot path (the
    /// chord passed whole makes LLVM store it there).
    #[cold]
    #[inline(never)]
    #[cfg_attr(not(any(feature = "planes", feature = "volumes")), allow(dead_code))]
    fn at_start(s_ref: f64, span: Chord) -> (f64, Chord) {
        let lo = span.s_minus;
        let span = Chord {
            s_minus: 0.0,
            s_plus: span.s_plus - lo,
        };
        (s_ref + lo, span)
    }

    /// The chord and its coordinates `coords(σ)` as an estimator integrates them with
    /// extinction `σ_t`: unchanged where the exponent `σ_t s_ref` at the reference is
    /// finite, else referred to the chord's start ([`at_start`](Self::at_start)), where
    /// it is finite along the chord (a huge `σ_t`, the reference far into a long chord).
    #[inline(always)]
    #[cfg_attr(not(any(feature = "planes", feature = "volumes")), allow(dead_code))]
    pub(crate) fn with_finite_exponent<const N: usize>(
        self,
        sigma_t: f64,
        coords: [Affine; N],
    ) -> (Self, [Affine; N]) {
        if sigma_t * self.s_ref < f64::INFINITY {
            return (self, coords);
        }
        let lo = self.span.s_minus;
        let (s_ref, span) = Self::at_start(self.s_ref, self.span);
        let local = Self {
            s_ref,
            span,
            ..self
        };
        (local, coords.map(|c| c.shifted(lo)))
    }
}

/// An interval `[s_minus, s_plus]` of a camera segment's parameter, inside the segment:
/// the overlap of the segment with a primitive's support.
///
/// `s_minus ≤ s_plus` is expected but not enforced (the fields are public). The chords
/// the crate's queries return are ordered; the functions that take one from the caller
/// (those of [`control_variate`](crate::control_variate)) return `None` for an unordered
/// or non-finite chord, before any visibility query. `Chord`'s own methods do not check
/// ([`length`](Self::length) is then negative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chord {
    /// Where the segment enters the support.
    pub s_minus: f64,
    /// Where it leaves.
    pub s_plus: f64,
}

impl Chord {
    /// `s_plus − s_minus`.
    ///
    /// # Numerics
    ///
    /// One subtraction, but each end carries its own rounding, about `ε |s|`: a chord far
    /// from `s = 0` beside its length (`|s| ≫ length`) has its length only to about
    /// `ε |s| / length` relative, which is why [`LocalChord`] keeps a primitive's chord in
    /// a local parameter. Negative for an unordered chord (`s_minus > s_plus`).
    #[inline]
    #[must_use]
    pub fn length(&self) -> f64 {
        self.s_plus - self.s_minus
    }

    /// The point of the chord at fraction `u ∈ [0, 1]`.
    #[inline]
    #[must_use]
    pub fn lerp(&self, u: f64) -> f64 {
        // Clamped: s_minus + u Δ may round past s_plus.
        (self.s_minus + u * self.length()).min(self.s_plus)
    }
}

/// A coordinate that is affine along a segment, `c(s) = at0 + rate · s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// The value at `s = 0`.
    pub at0: f64,
    /// The derivative with respect to `s`.
    pub rate: f64,
}

impl Affine {
    /// The same coordinate in the parameter `s = s_ref + σ` when `self` is in `σ`.
    #[inline]
    fn to_global(self, s_ref: f64) -> Self {
        Self {
            at0: self.at0 - self.rate * s_ref,
            rate: self.rate,
        }
    }

    /// `c(s)`.
    #[inline]
    #[must_use]
    pub fn at(&self, s: f64) -> f64 {
        self.at0 + self.rate * s
    }

    /// The same coordinate in the parameter `s − d`: `at0` moved to `c(d)`.
    #[inline]
    pub(crate) fn shifted(self, d: f64) -> Self {
        Self {
            at0: self.at(d),
            rate: self.rate,
        }
    }

    /// The coordinate whose gradient in space is `grad`, along `seg`, from the offset
    /// `y(s₀) − origin` at the parameter `s₀` where the coordinate is wanted as `at0`.
    #[inline]
    fn along(seg: &Segment, local_origin: DVec3, grad: DVec3) -> Self {
        Self::starting(seg, local_origin.dot(grad), grad)
    }

    /// The coordinate whose gradient in space is `grad`, along `seg`, from its value
    /// `at0` at the parameter where it is wanted as `at0`.
    #[inline(always)]
    fn starting(seg: &Segment, at0: f64, grad: DVec3) -> Self {
        Self {
            at0,
            rate: seg.dir.dot(grad),
        }
    }
}

/// A parallelogram `p + α a + β b`, `α, β ∈ [0, 1]`, with its frame precomputed: the corner
/// `p` as given, the unit normal `n̂ = (a × b)/|a × b|`, the dual vectors
/// `(b × n̂)/|a × b|` and `(n̂ × a)/|a × b|` that read `α`, `β` off a point, and the area.
/// The edges are not stored: `a = |a × b| (dual_b × n̂)` and `b = |a × b| (n̂ × dual_a)`
/// are rebuilt (to a few ulp) where a shadow ray needs them. The duals are stored
/// interleaved by axis, so that `α` and `β` are formed together, two lanes of one register
/// on x86-64 (each lane rounded as its own dot product would be). 104 bytes, so a photon
/// plane fits in 128. Queries refer to a point of the segment near the plane, clamped into
/// the segment's range, so a plane much larger than the segment is measured from the part
/// of it near the segment: the hit and the slab chord of a grazing segment to the point
/// nearest `p`, the slab chord otherwise to the segment's crossing of the plane; a slab
/// chord with a coordinate there far outside its range is referred to the middle of its
/// narrowest constraint's crossing instead, so a slab or an edge far thinner than its
/// distance from that point keeps its length.
///
/// Build it once per photon plane; each query is then a handful of dot products.
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::geometry::{Parallelogram, Segment};
/// let plane = Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
/// let ray = Segment::new(DVec3::new(0.25, 0.5, -1.0), DVec3::Z, 0.0, 2.0).unwrap();
/// let hit = plane.hit(&ray).unwrap();
/// assert_eq!((hit.s, hit.alpha, hit.beta), (1.0, 0.25, 0.5));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parallelogram {
    origin: DVec3,
    normal: DVec3,
    /// The dual vectors interleaved by axis, `[(dual_a.x, dual_b.x), (…y), (…z)]`, so
    /// that `α` and `β` of a point are formed as one [`Pair`].
    duals: [[f64; 2]; 3],
    area: f64,
}

/// Where a segment crosses a parallelogram: parameter `s` and plane coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneHit {
    /// The segment parameter of the crossing.
    pub s: f64,
    /// The coordinate along edge `a`, in `[0, 1]`.
    pub alpha: f64,
    /// The coordinate along edge `b`, in `[0, 1]`.
    pub beta: f64,
}

/// The chord of a segment through a thickened parallelogram, with the plane
/// coordinates of the foot point of `y(s)` along it (affine in the local parameter;
/// [`alpha`](Self::alpha) and [`beta`](Self::beta) give them in `s`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabChord {
    /// The overlap with the segment.
    pub chord: Chord,
    /// The chord in the local parameter `σ = s − s_ref` (full relative accuracy of
    /// its length), with `α` and `β` as functions of `σ`.
    pub local: LocalChord,
    /// `α(σ)`.
    pub local_alpha: Affine,
    /// `β(σ)`.
    pub local_beta: Affine,
    /// `α(0)` and `β(0)`, formed at the segment's origin or carried back from the foot
    /// point, never from a reference that may lie farther along the segment than the
    /// chord's distance from `p`.
    at_origin: [f64; 2],
}

impl SlabChord {
    /// The chord `local` with `α(σ)`, `β(σ)` and `α(0)`, `β(0)`.
    #[inline(always)]
    fn new(local: LocalChord, [alpha, beta]: [Affine; 2], at_origin: [f64; 2]) -> Self {
        Self {
            chord: local.global,
            local,
            local_alpha: alpha,
            local_beta: beta,
            at_origin,
        }
    }

    /// `α(s)` of the foot point of `y(s)` on the plane. (An estimator integrates in
    /// `σ` and never needs it.)
    #[inline]
    #[must_use]
    pub fn alpha(&self) -> Affine {
        Affine {
            at0: self.at_origin[0],
            rate: self.local_alpha.rate,
        }
    }

    /// `β(s)` of the foot point of `y(s)` on the plane.
    #[inline]
    #[must_use]
    pub fn beta(&self) -> Affine {
        Affine {
            at0: self.at_origin[1],
            rate: self.local_beta.rate,
        }
    }
}

impl Parallelogram {
    /// Builds the frame of `origin + α a + β b`.
    ///
    /// # Numerics
    ///
    /// `None` for non-finite input or when `|a × b| ≤ DEGENERACY_THRESHOLD · |a| |b|`
    /// (edges parallel to within 1e-12 rad, or an edge of zero length). Edges parallel
    /// to 1e-9 rad are accepted, with the normal correct to a few ulp: the cross product
    /// of nearly parallel edges is formed from error-free products (Dekker, TwoSum),
    /// not plainly (which errs by `ε / sin θ`, 1e-7 at 1e-9 rad).
    #[must_use]
    pub fn new(origin: DVec3, edge_a: DVec3, edge_b: DVec3) -> Option<Self> {
        if !(origin.is_finite() && edge_a.is_finite() && edge_b.is_finite()) {
            return None;
        }
        let cross = cross_product(edge_a, edge_b);
        // Lengths without squaring into underflow: with `|b|` read as 0 (an edge below
        // 1e-154) the test below would pass any area, even of parallel edges (a fuzz
        // input: edges of 2.5e151 and 2.8e-173 along opposite directions, accepted).
        let area = crate::math::length(cross);
        let scale = crate::math::length(edge_a) * crate::math::length(edge_b);
        let resolved = scale > 0.0 && scale.is_finite();
        if !(area > DEGENERACY_THRESHOLD * scale && area.is_finite() && resolved) {
            return None;
        }
        let inv_area = 1.0 / area;
        let normal = cross * inv_area;
        let dual_a = edge_b.cross(normal) * inv_area;
        let dual_b = normal.cross(edge_a) * inv_area;
        let finite = inv_area.is_finite() && dual_a.is_finite() && dual_b.is_finite();
        finite.then_some(Self {
            origin,
            normal,
            duals: [
                [dual_a.x, dual_b.x],
                [dual_a.y, dual_b.y],
                [dual_a.z, dual_b.z],
            ],
            area,
        })
    }

    /// The corner `p`.
    #[inline]
    #[must_use]
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The edge vector `a = |a × b| (dual_b × n̂)` (rebuilt, to a few ulp).
    #[inline]
    #[must_use]
    pub fn edge_a(&self) -> DVec3 {
        self.duals().1.cross(self.normal) * self.area
    }

    /// The four corners `p, p + a, p + b, p + a + b` (edges rebuilt, to a few ulp):
    /// what a renderer bounds the plane by.
    #[inline]
    #[must_use]
    pub fn corners(&self) -> [DVec3; 4] {
        let (p, a, b) = (self.origin, self.edge_a(), self.edge_b());
        [p, p + a, p + b, p + a + b]
    }

    /// The edge vector `b = |a × b| (n̂ × dual_a)` (rebuilt, to a few ulp).
    #[inline]
    #[must_use]
    pub fn edge_b(&self) -> DVec3 {
        self.normal.cross(self.duals().0) * self.area
    }

    /// The dual vectors `(dual_a, dual_b)`, `α = (x − p)·dual_a`, `β = (x − p)·dual_b`:
    /// `|dual_a| = |b| / |a × b|` and `|dual_b| = |a| / |a × b|`, from which edge
    /// lengths follow without rebuilding the edges (their squares leave f64 for an
    /// edge below about 1e-154 beside a long one: see `PhotonPlane::area_jacobian`).
    #[inline]
    #[must_use]
    pub fn duals(&self) -> (DVec3, DVec3) {
        let [x, y, z] = self.duals;
        (DVec3::new(x[0], y[0], z[0]), DVec3::new(x[1], y[1], z[1]))
    }

    /// `(|dual_a|, |dual_b|)` (`|b| / |a × b|` and `|a| / |a × b|`) where both squares
    /// are normal numbers, so that their square roots are the lengths to an ulp;
    /// `None` where a square under- or overflows (edges below about 1e-154 beside long
    /// ones), for the caller's scaled form.
    #[inline(always)]
    #[cfg_attr(not(feature = "planes"), allow(dead_code))]
    pub(crate) fn dual_lengths(&self) -> Option<[f64; 2]> {
        let [x, y, z] = self.duals.each_ref().map(Pair::load);
        let squares = x * x + y * y + z * z;
        squares
            .all_within(f64::MIN_POSITIVE, f64::MAX)
            .then(|| squares.sqrt().lanes())
    }

    /// `(v·dual_a, v·dual_b)`, each summed as `DVec3::dot` sums (`x`, `y`, then `z`).
    #[inline(always)]
    fn plane_dots(&self, v: DVec3) -> Pair {
        let [x, y, z] = self.duals.each_ref().map(Pair::load);
        Pair::splat(v.x) * x + Pair::splat(v.y) * y + Pair::splat(v.z) * z
    }

    /// The unit normal `n̂`, along `a × b`.
    #[inline]
    #[must_use]
    pub fn normal(&self) -> DVec3 {
        self.normal
    }

    /// The area `|a × b|`.
    #[inline]
    #[must_use]
    pub fn area(&self) -> f64 {
        self.area
    }

    /// `1 / |a × b|`.
    #[inline]
    #[must_use]
    pub fn inv_area(&self) -> f64 {
        1.0 / self.area
    }

    /// The plane coordinates `(α, β, h)` of a point: `x = p + α a + β b + h n̂`.
    ///
    /// # Numerics
    ///
    /// Dot products of `x − p` with the duals and `n̂`, so each coordinate errs by a few
    /// `ε |x − p|` times its gradient's length: for a point far from `p` beside the edges,
    /// `α` is good to about `ε |x − p| |dual_a|` absolute (`β` likewise), not to an ulp.
    #[inline]
    #[must_use]
    pub fn coordinates(&self, x: DVec3) -> (f64, f64, f64) {
        let q = x - self.origin;
        let [alpha, beta] = self.plane_dots(q).lanes();
        (alpha, beta, q.dot(self.normal))
    }

    /// `α` and `β` along `seg` in the local parameter about `s_ref`, from the offset
    /// `h = y(s_ref) − p`.
    #[inline(always)]
    fn local_coordinates(&self, seg: &Segment, h: DVec3) -> (Affine, Affine) {
        let [a0, b0] = self.plane_dots(h).lanes();
        let [a1, b1] = self.plane_dots(seg.dir).lanes();
        (Affine { at0: a0, rate: a1 }, Affine { at0: b0, rate: b1 })
    }

    /// The crossing of `seg` with the parallelogram.
    ///
    /// `s = −(o − p)·n̂ / (w_c·n̂)`, then `α`, `β` from the dual vectors.
    ///
    /// # Numerics
    ///
    /// `None` when the segment misses (crossing outside `[s_min, s_max]` or outside
    /// `[0, 1]²`, edges inclusive) and when `w_c · n̂` is exactly 0 (a ray in the
    /// plane's direction crosses it nowhere or everywhere; either way a set of
    /// measure zero). Grazing rays down to 1e-9 rad are solved in full precision.
    #[inline]
    #[must_use]
    pub fn hit(&self, seg: &Segment) -> Option<PlaneHit> {
        let (s_ref, h) = seg.local_frame_clamped(self.origin);
        let rate = seg.dir.dot(self.normal);
        let sigma = -h.dot(self.normal) / rate;
        let s = s_ref + sigma;
        // NaN (0/0) and ±∞ fail this test too.
        if !(s >= seg.s_min && s <= seg.s_max) {
            return None;
        }
        let (alpha, beta) = self.local_coordinates(seg, h);
        let (alpha, beta) = (alpha.at(sigma), beta.at(sigma));
        ((0.0..=1.0).contains(&alpha) && (0.0..=1.0).contains(&beta)).then_some(PlaneHit {
            s,
            alpha,
            beta,
        })
    }

    /// The chord of `seg` through the parallelogram thickened by `±r` along its normal
    /// (the right prism `{p + α a + β b + h n̂ : α, β ∈ [0, 1], |h| ≤ r}`), the
    /// supplement's `[s_k−, s_k+]` for a blurred photon plane.
    ///
    /// # Numerics
    ///
    /// `None` for an empty chord, for `r` not positive and finite. A ray parallel to a face
    /// gives all of its range or nothing. The chord length of a grazing ray is
    /// `2r / |w_c·n̂|` up to the edges, well conditioned down to 1e-9 rad. The chord is
    /// measured from the point where the segment's line crosses the plane (clamped into the
    /// segment), so the height's constraint is the window `±r / |w_c·n̂|` about it, its
    /// length rounded once. Where `α` or `β` there lies more than 1024 half-widths (½)
    /// outside its range, or the segment grazes the plane (`|w_c·n̂| < 1/1024`, so that the
    /// crossing may lie more than 1024 `|o − p|` along it, or nowhere), the chord is
    /// measured from the foot of the perpendicular from `p` instead (clamped into the
    /// segment), and where a coordinate there lies more than 1024 half-widths outside its
    /// range (`r` for the height), from the middle of the narrowest constraint's crossing
    /// (clamped), the coordinates carried there from the foot along the segment. Every
    /// coordinate is then within a few half-widths of its range wherever the chord is, so
    /// an end on a face is placed to below `2^10 ε` of that constraint's crossing length
    /// `2w / |rate|`, plus the rounding `δ` of the coordinate at the reference (about
    /// `ε (|o − p| + |s_ref|)` times its gradient) over its rate. A chord between the two
    /// faces of one constraint (the same `δ` moves both ends) therefore has its length to
    /// below `2^10 ε` relative (down to chords shorter than the ulp of their own position,
    /// where `δ` leaves `ε δ` over the half-width); any other chord — between faces of two
    /// constraints, or cut short by the segment's end — keeps those absolute errors at its
    /// ends, large beside its length when it is short (near a corner of the prism, or where
    /// a steep coordinate of nearly parallel edges crosses it slowly; checked in
    /// `tests/quadrature.rs` against each end's conditioning). A coordinate that far out
    /// and constant along the segment gives `None` at once.
    #[inline(always)]
    #[must_use]
    pub fn slab_chord(&self, seg: &Segment, r: f64) -> Option<SlabChord> {
        let q = seg.origin - self.origin;
        let h = q.dot(self.normal);
        // `α` and `β` as one pair: at the origin, and their rates along the segment.
        let (at_origin, rate) = (self.plane_dots(q), self.plane_dots(seg.dir));
        // `−1 / (w_c·n̂)`, the sign folded into the constant.
        let neg_inv = -1.0 / seg.dir.dot(self.normal);
        // The crossing of the plane, where `h = 0`, and the window's half-length.
        let s_cross = h * neg_inv;
        let half = r * neg_inv.abs();
        let s_ref = seg.clamp(s_cross);
        let at_ref = at_origin + rate * Pair::splat(s_ref);
        let inv_ab = Pair::splat(1.0) / rate;
        // With `r > 0`, a finite window means a finite `r` and height reciprocal; the
        // foot's form handles every other case (a constant coordinate among them).
        // `α` and `β` at the reference are finite where they pass the reach test below.
        let finite = r > 0.0 && finite_sum(s_cross + half, inv_ab.lanes());
        // The crossing of a grazing segment can lie farther along it than 1024
        // |o − p|, beyond the distances to which coordinates carried back from it
        // stay local.
        let near = neg_inv.abs() <= SLAB_REREFERENCE && within_plane_reach(at_ref);
        if !(finite && near) {
            return self.slab_chord_foot(seg, r);
        }
        // Exactly 0 unless the crossing lies beyond the segment.
        let centre = s_cross - s_ref;
        let window = (centre - half, centre + half);
        let local = seg.clip_plane(s_ref, window, at_ref, inv_ab)?;
        Some(SlabChord::new(
            local,
            plane_affines(at_ref, rate),
            at_origin.lanes(),
        ))
    }

    /// [`slab_chord`](Self::slab_chord) for a [`Viewpoint`] that cannot serve a
    /// segment, out of its hot path.
    #[cold]
    #[inline(never)]
    fn slab_chord_elsewhere(&self, seg: &Segment, r: f64) -> Option<SlabChord> {
        self.slab_chord(seg, r)
    }

    /// [`slab_chord`](Self::slab_chord) measured from the foot of the perpendicular
    /// from `p`, for a segment that crosses the plane far outside the parallelogram,
    /// grazes it, has a coordinate constant along it or a non-finite (overflowed)
    /// offset or reciprocal rate, and for a bad `r`.
    #[cold]
    #[inline(never)]
    fn slab_chord_foot(&self, seg: &Segment, r: f64) -> Option<SlabChord> {
        if !crate::math::is_positive_finite(r) {
            return None;
        }
        let (s_foot, h_foot) = seg.local_frame_clamped(self.origin);
        let height = Affine::along(seg, h_foot, self.normal);
        let (alpha, beta) = self.local_coordinates(seg, h_foot);
        let at_origin = [alpha, beta].map(|c| c.to_global(s_foot).at0);
        // A NaN coordinate (an overflowed offset) takes the far route, which gives
        // `None` for it as the near one does.
        if !within_reference_reach([height.at0, alpha.at0, beta.at0], r) {
            return self.slab_chord_far(seg, r, s_foot, [height, alpha, beta], at_origin);
        }
        self.slab_chord_at(seg, r, s_foot, [height, alpha, beta], at_origin)
    }

    /// The slab chord with the coordinates `[height, α, β]` referred to `s_ref`, and
    /// `α(0)`, `β(0)` as [`SlabChord::alpha`] and [`SlabChord::beta`] give them.
    #[inline(always)]
    fn slab_chord_at(
        &self,
        seg: &Segment,
        r: f64,
        s_ref: f64,
        [height, alpha, beta]: [Affine; 3],
        at_origin: [f64; 2],
    ) -> Option<SlabChord> {
        let [(h0, h1), (a0, a1), (b0, b1)] = slab_ranges(r);
        let local = seg.clip(s_ref, [(height, h0, h1), (alpha, a0, a1), (beta, b0, b1)])?;
        Some(SlabChord::new(local, [alpha, beta], at_origin))
    }

    /// [`slab_chord`](Self::slab_chord) from a foot where a coordinate is far outside
    /// its range: referred to the middle of the narrowest constraint's crossing
    /// (clamped into the segment). The chord, if any, lies within that crossing, so
    /// there every coordinate is within about twice its range (a wider constraint
    /// changes by less than its own width across the narrowest one); carried there
    /// from the foot as `c + rate Δs`, a coordinate keeps only the foot's rounding
    /// `ε |c|`, which moves the chord but not its length. `None` when a far coordinate
    /// is constant along the segment (to f64 range): the chord is then empty.
    #[cold]
    #[inline(never)]
    fn slab_chord_far(
        &self,
        seg: &Segment,
        r: f64,
        s_foot: f64,
        coords: [Affine; 3],
        at_origin: [f64; 2],
    ) -> Option<SlabChord> {
        let mut narrowest: Option<(f64, f64)> = None;
        for (c, (lo, hi)) in coords.iter().zip(slab_ranges(r)) {
            // Exact for these ranges.
            let (m, w) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            let inv = 1.0 / c.rate;
            if !inv.is_finite() {
                if !((c.at0 - m).abs() <= w) {
                    return None;
                }
                continue;
            }
            let half = w * inv.abs();
            if narrowest.is_none_or(|(h, _)| half < h) {
                narrowest = Some((half, (m - c.at0) * inv));
            }
        }
        let s_ref = narrowest.map_or(s_foot, |(_, shift)| seg.clamp(s_foot + shift));
        let coords = coords.map(|c| c.shifted(s_ref - s_foot));
        self.slab_chord_at(seg, r, s_ref, coords, at_origin)
    }

    /// The slab of half-width `r` seen from the point `o`: the coordinates `(h, α, β)`
    /// of `o`, precomputed for the many segments that start there (a pinhole camera's
    /// rays), and whether [`Viewpoint::slab_chord`] may use them. The viewpoint borrows
    /// the parallelogram, so it cannot be applied to another one.
    ///
    /// # Numerics
    ///
    /// `(o − p) · (n̂, dual_a, dual_b)`, each rounded to about `ε |o − p|` times its
    /// gradient, as [`slab_chord`](Self::slab_chord) forms them at a segment's origin. A
    /// non-finite `o` or an `r` that is not positive and finite gives a viewpoint
    /// whose queries are `slab_chord`'s.
    ///
    /// ```
    /// use glam::DVec3;
    /// use photon_kernels::geometry::{Parallelogram, Segment};
    /// let square = Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
    /// let camera = DVec3::new(0.25, 0.5, 1.0);
    /// let view = square.viewpoint(camera, 0.125);
    /// let ray = Segment::new(camera, DVec3::NEG_Z, 0.0, 4.0).unwrap();
    /// let c = view.slab_chord(&ray).unwrap().chord;
    /// assert_eq!((c.s_minus, c.s_plus), (0.875, 1.125));
    /// ```
    #[inline]
    #[must_use]
    pub fn viewpoint(&self, o: DVec3, r: f64) -> Viewpoint<'_> {
        let q = o - self.origin;
        let (height, plane) = (q.dot(self.normal), self.plane_dots(q).lanes());
        // The condition under which `slab_chord`'s foot-referenced form measures from
        // its foot.
        let near = within_reference_reach([height, plane[0], plane[1]], r);
        Viewpoint {
            frame: self,
            origin: o,
            height,
            plane,
            r,
            near: near && crate::math::is_positive_finite(r),
        }
    }
}

/// A parallelogram's coordinates `(h, α, β)` at one point and the slab's half-width,
/// from [`Parallelogram::viewpoint`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewpoint<'a> {
    frame: &'a Parallelogram,
    origin: DVec3,
    /// `h` there.
    height: f64,
    /// `α` and `β` there.
    plane: [f64; 2],
    r: f64,
    /// Whether every coordinate there is within 1024 half-widths of its range (and
    /// `r` is positive and finite).
    near: bool,
}

impl Viewpoint<'_> {
    /// [`Parallelogram::slab_chord`] (with the viewpoint's `r`) for a segment that
    /// starts at the viewpoint's point, with the coordinates there precomputed: per
    /// segment the rates along `w_c` (the height's, and `α`'s and `β`'s as a pair),
    /// their reciprocals (the pair's in one paired division) and the clipping, after
    /// an early `None` for a segment that ends before the slab's faces or starts
    /// beyond them (the height's rate and reciprocal only). The same chord as
    /// `slab_chord` to within the error terms below.
    ///
    /// # Numerics
    ///
    /// The chord is measured from the segment's origin `o` (`s_ref = 0`) where every
    /// coordinate there is within 1024 half-widths of its range, the condition under
    /// which `slab_chord`, where it cannot use the plane's crossing, measures from its
    /// foot point: an end on a face carries the same terms as there (below `2^10 ε` of
    /// the constraint's crossing length, plus the coordinate's rounding at `o`, about
    /// `ε |o − p|` times its gradient, over its rate) and its own rounding in `s`,
    /// `ε s`, which the first terms bound up to the plane's size (`|∇c| / |rate| ≥ 1`
    /// and `s ≤ |o − p|` plus the plane's extent). This is cheaper per segment than
    /// `slab_chord`'s crossing reference (which needs a clamp, two multiply-adds and
    /// a reach test per segment) and less accurate: the two faces of the height are
    /// each rounded at `ε s`, so a chord between them has its length to about
    /// `ε s / (2r / |w_c·n̂|)` relative rather than `slab_chord`'s few ulp.
    /// Elsewhere — a camera more than 1024 `r` from the plane, a plane small beside its
    /// distance, a segment that does not start at `o` bit for bit, a non-positive `r` —
    /// this is `slab_chord` itself.
    #[inline(always)]
    #[must_use]
    pub fn slab_chord(&self, seg: &Segment) -> Option<SlabChord> {
        let (f, r) = (self.frame, self.r);
        if !(self.near && same_point(seg.origin, self.origin)) {
            return f.slab_chord_elsewhere(seg, r);
        }
        let height = Affine::starting(seg, self.height, f.normal);
        let (at, rate) = (Pair::load(&self.plane), f.plane_dots(seg.dir));
        let inv = 1.0 / height.rate;
        if !(inv.abs() < f64::INFINITY) {
            // Parallel to the plane (to f64 range): all or nothing, by the clip's careful
            // path.
            let [alpha, beta] = plane_affines(at, rate);
            return f.slab_chord_at(seg, r, 0.0, [height, alpha, beta], self.plane);
        }
        // The slab's faces first: a segment that ends before the slab (a camera ray
        // stopped by a surface in front of the plane) or starts beyond it has no
        // chord, and a renderer meets many. The rest clips within these crossings.
        let [(h0, h1), ..] = slab_ranges(r);
        let window = crossings(height, h0, h1, inv);
        if window.0 > seg.s_max || window.1 < seg.s_min {
            return None;
        }
        let inv_ab = Pair::splat(1.0) / rate;
        let local = if clippable_pair(at, inv_ab) {
            seg.clip_plane(0.0, window, at, inv_ab)
        } else {
            seg.clip_careful(0.0, window, in_parallelogram(plane_affines(at, rate)))
        }?;
        Some(SlabChord::new(local, plane_affines(at, rate), self.plane))
    }
}

/// Whether `a` and `b` are the same point bit for bit (so `−0.0` differs from `0.0`,
/// and a NaN is its own bits), by one integer test instead of three float compares.
#[inline(always)]
fn same_point(a: DVec3, b: DVec3) -> bool {
    let diff = |x: f64, y: f64| x.to_bits() ^ y.to_bits();
    (diff(a.x, b.x) | diff(a.y, b.y) | diff(a.z, b.z)) == 0
}

/// Whether a point with slab coordinates `[h, α, β]` may serve as a slab chord's
/// reference: every coordinate within 1024 half-widths of its range (`|h| ≤ 1024 r`,
/// `|α − ½|, |β − ½| ≤ 512`; NaN fails). Referred to a point where a coordinate `c` is
/// farther outside its range (`|c − m| ≫ w`), the chord's ends `(m ± w − c)/rate` are
/// rounded to the ulp of `c / rate`, a relative error `ε |c − m| / w` of the length (all
/// of it once `w < ε |c|`).
#[inline(always)]
fn within_reference_reach([h, alpha, beta]: [f64; 3], r: f64) -> bool {
    within_plane_reach(Pair::new(alpha, beta)) && h.abs() <= SLAB_REREFERENCE * r
}

/// The part of [`within_reference_reach`] on `α` and `β`, as a pair.
#[inline(always)]
fn within_plane_reach(alpha_beta: Pair) -> bool {
    // `|c − ½| ≤ 512` exactly: `c − ½` is exact for `c` near the bounds.
    let reach = 0.5 * SLAB_REREFERENCE;
    alpha_beta.all_within(0.5 - reach, 0.5 + reach)
}

/// `α` and `β` with their range [`PLANE_RANGE`], as clip constraints.
#[inline(always)]
fn in_parallelogram([alpha, beta]: [Affine; 2]) -> [(Affine, f64, f64); 2] {
    let (lo, hi) = PLANE_RANGE;
    [(alpha, lo, hi), (beta, lo, hi)]
}

/// The range of `α` and of `β` on the parallelogram.
const PLANE_RANGE: (f64, f64) = (0.0, 1.0);

/// The slab chord's constraints on `[height, α, β]` as `(lo, hi)`: `|h| ≤ r` and
/// `α, β ∈ [0, 1]`.
#[inline(always)]
fn slab_ranges(r: f64) -> [(f64, f64); 3] {
    [(-r, r), PLANE_RANGE, PLANE_RANGE]
}

/// A parallelepiped `p + α a + β b + γ d`, `α, β, γ ∈ [0, 1]`, with `1/det[a, b, d]`
/// precomputed; the face normals `b × d, d × a, a × b` (the dual frame times `det`) are
/// formed per query (104 bytes instead of 176).
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::geometry::{Parallelepiped, Segment};
/// let cube = Parallelepiped::new(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z).unwrap();
/// let ray = Segment::new(DVec3::new(-1.0, 0.5, 0.5), DVec3::X, 0.0, 3.0).unwrap();
/// let c = cube.chord(&ray).unwrap().chord;
/// assert_eq!((c.s_minus, c.s_plus), (1.0, 2.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parallelepiped {
    origin: DVec3,
    edges: [DVec3; 3],
    inv_det: f64,
}

/// The chord of a segment through a parallelepiped, with the local coordinates
/// `(α, β, γ)` of `y(s)` (affine in `s`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxChord {
    /// The overlap with the segment.
    pub chord: Chord,
    /// `α(s)`, `β(s)`, `γ(s)`.
    pub coords: [Affine; 3],
    /// The chord in the local parameter `σ = s − s_ref`, `s_ref` where the segment
    /// crosses a face plane (full relative accuracy of its length; for a nearly flat
    /// box, the same rounding of `det` as [`Parallelepiped::volume`]).
    pub local: LocalChord,
    /// `α(σ)`, `β(σ)`, `γ(σ)`.
    pub local_coords: [Affine; 3],
}

impl Parallelepiped {
    /// Builds the dual frame `(b × d, d × a, a × b) / det[a, b, d]`.
    ///
    /// # Numerics
    ///
    /// `None` for non-finite input or when
    /// `|det[a, b, d]| ≤ DEGENERACY_THRESHOLD · |a| |b| |d|` (the edges nearly
    /// coplanar, or one of zero length).
    #[must_use]
    pub fn new(origin: DVec3, a: DVec3, b: DVec3, d: DVec3) -> Option<Self> {
        if !(origin.is_finite() && a.is_finite() && b.is_finite() && d.is_finite()) {
            return None;
        }
        let normals = face_normals([a, b, d]);
        // det = e_m · n_m for every m; the dot product of an edge with a normal nearly
        // perpendicular to it cancels (a·(b × d) with a ≈ d), so take the m whose edge
        // is most nearly along its normal.
        let det = [a, b, d]
            .into_iter()
            .zip(normals)
            .map(|(e, n)| (e.dot(n), e.abs().max_element() * n.abs().max_element()))
            .fold((0.0, -1.0), |best, (dot, scale)| {
                let cosine = dot.abs() / scale;
                if cosine > best.1 { (dot, cosine) } else { best }
            })
            .0;
        let scale = crate::math::length(a) * crate::math::length(b) * crate::math::length(d);
        if !(det.abs() > DEGENERACY_THRESHOLD * scale && scale > 0.0 && scale.is_finite()) {
            return None;
        }
        let inv_det = 1.0 / det;
        let finite = inv_det.is_finite() && normals.iter().all(|n| (*n * inv_det).is_finite());
        finite.then_some(Self {
            origin,
            edges: [a, b, d],
            inv_det,
        })
    }

    /// The dual frame `(b × d, d × a, a × b) / det[a, b, d]`: `α = (x − p)·dual[0]`, ….
    #[inline]
    fn duals(&self) -> [DVec3; 3] {
        face_normals(self.edges).map(|n| n * self.inv_det)
    }

    /// The corner `p`.
    #[inline]
    #[must_use]
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The edge vectors `[a, b, d]`.
    #[inline]
    #[must_use]
    pub fn edges(&self) -> [DVec3; 3] {
        self.edges
    }

    /// The eight corners `p + i a + j b + k d`, `i, j, k ∈ {0, 1}` (bit 0 of the index
    /// selects `a`, bit 1 `b`, bit 2 `d`): what a renderer bounds the box by.
    #[inline]
    #[must_use]
    pub fn corners(&self) -> [DVec3; 8] {
        let [a, b, d] = self.edges;
        core::array::from_fn(|k| {
            let bit = |i: usize| ((k >> i) & 1) as f64;
            self.origin + a * bit(0) + b * bit(1) + d * bit(2)
        })
    }

    /// The volume `|det[a, b, d]|` (to an ulp: the frame stores the reciprocal).
    #[inline]
    #[must_use]
    pub fn volume(&self) -> f64 {
        1.0 / self.inv_det.abs()
    }

    /// The local coordinates `(α, β, γ)` of a point.
    ///
    /// # Numerics
    ///
    /// Cramer's rule, `(x − p)·n_m / det`: for a nearly flat box each coordinate is
    /// uncertain by about `ε |x − p| |n_m| / |det|`, the amplification that
    /// [`chord`](Self::chord)'s `# Numerics` explains and avoids for chords.
    #[inline]
    #[must_use]
    pub fn coordinates(&self, x: DVec3) -> [f64; 3] {
        let q = x - self.origin;
        self.duals().map(|g| q.dot(g))
    }

    /// The chord of `seg` through the parallelepiped.
    ///
    /// The coordinates along the segment are read off where it crosses a face plane,
    /// not at a point inside the box: the plane `c_i = v` of the pair `i` that it meets
    /// most steeply (`n_i = e_j × e_k`, `(i, j, k)` cyclic; `v` on its entry side). There
    /// `c_i = v` exactly, and the other two are that face's own plane coordinates,
    /// `c_j = −[q, w_c, e_k] / (w_c·n_i)` and `c_k = [q, w_c, e_j] / (w_c·n_i)` with
    /// `q = y − p − v e_i` for a point `y` of the line (the triple products do not
    /// depend on which); the rates are `(w_c·n_m)/det`. A pair whose `w_c·n_m` is
    /// within its rounding bound (`16 ε |e_j|_∞ |e_k|_∞`, a segment parallel to it) is
    /// never chosen, and a coordinate whose face formula is less accurate than Cramer's
    /// rule (a segment grazing the chosen faces) is read by Cramer's rule instead.
    ///
    /// # Numerics
    ///
    /// `None` for an empty chord. A ray parallel to a pair of faces gives all of its
    /// range or nothing.
    ///
    /// For a nearly flat box the dual vectors `n_m/det` are long, and a coordinate
    /// computed from a point's offset, `(y − p)·n_m/det`, is uncertain by
    /// `ε |y − p| |n_m| / |det|` (a rounding of the offset moves the point across the
    /// thin box), independently for each `m`; the difference of two face crossings, the
    /// chord length, would lose as much relative to itself. A face's plane coordinates
    /// have no such amplification, and the only error left in common, that of the
    /// plane crossing's parameter, shifts every coordinate's line along the segment
    /// alike. So each difference of two crossings is `det` times a quantity
    /// accurate to a few ulp; the chord length carries the same rounding of `det` as
    /// [`volume`](Self::volume), and `length / volume` (what an estimator divides)
    /// stays accurate however flat the box, whether thin in one edge or flat because
    /// two edges are nearly parallel: the cancelling normals are formed from error-free
    /// products and `det` from its best-conditioned form (test
    /// `flat_box_chord_leaving_through_the_cancelling_pair`: 2.7e-11 relative where
    /// the conditioning allows 2.4e-9).
    #[inline]
    #[must_use]
    pub fn chord(&self, seg: &Segment) -> Option<BoxChord> {
        // The offset from the corner p at the segment point nearest it (clamped into the
        // segment: a box much larger than the segment is resolved where the segment is).
        let (s_ref, h) = seg.local_frame_clamped(self.origin);
        // Any normal that cancels formed from error-free products: the crossing σ_i
        // moves with an error of n_i while the face formulas do not, and Cramer's rule is
        // taken for a coordinate exactly where its |n_m| is small.
        let normals = face_normals(self.edges);
        let rates = normals.map(|n| seg.dir.dot(n));
        // Anchor at the face crossing only where it lies on the segment: a crossing far
        // outside it (a box 1e25 long beside a short segment) would put the reference
        // where the segment's own parameters no longer resolve, so there the
        // coordinates are read at the segment point nearest the corner instead.
        let on_segment = |sigma: f64| {
            let s = s_ref + sigma;
            s >= seg.s_min && s <= seg.s_max
        };
        let (local_coords, sigma) = self
            .face_coordinates(h, seg.dir, &normals, &rates)
            .filter(|&(_, sigma)| on_segment(sigma))
            .unwrap_or_else(|| {
                (
                    normals.map(|n| Affine::along(seg, h, n * self.inv_det)),
                    0.0,
                )
            });
        let [ca, cb, cd] = local_coords;
        let local = seg.clip(
            s_ref + sigma,
            [(ca, 0.0, 1.0), (cb, 0.0, 1.0), (cd, 0.0, 1.0)],
        )?;
        Some(BoxChord {
            chord: local.global,
            coords: local_coords.map(|c| c.to_global(local.s_ref)),
            local,
            local_coords,
        })
    }

    /// The coordinates along the segment (direction `w`, offset `h` from the corner `p`
    /// at σ = 0) as functions of `σ − σ_i`, where `σ_i` is its crossing of the
    /// entry-side plane of the pair it meets most steeply; and `σ_i`. `None` where they
    /// are not finite (a segment parallel to every face, to f64 range).
    #[inline(always)]
    fn face_coordinates(
        &self,
        h: DVec3,
        w: DVec3,
        normals: &[DVec3; 3],
        rates: &[f64; 3],
    ) -> Option<([Affine; 3], f64)> {
        // The pair with the largest |w·n_m| |cos θ_m|. A large |w·n_m| = |det|/ℓ_m puts
        // the plane's crossing within the pair's slab length ℓ_m along the segment of
        // the chord (the shortest ℓ_m is at most √3 (|a| + |b| + |d|)), so the other
        // coordinates are small there and their subtraction from the face values costs
        // ε ℓ_m; a large |cos θ_m| (to a factor √3: the max-norm of n_m) makes the
        // crossing's parameter, whose error shifts the whole chord, accurate.
        //
        // A rate at the level of its own rounding is no crossing at all: `n_m` is formed
        // with an error of about `ε |e_j| |e_k|`, so a segment parallel to the pair
        // (`w·n_m = 0` exactly) reads `w·n_m` of that size, and the face formulas below
        // are then 0/0 (noise over noise: a point on the box's edge line read `α = 0`
        // for 0.0898, a fuzz finding). Such a pair is never chosen. The bound is the
        // worst case `16 ε |e_j|_∞ |e_k|_∞` of the cross and dot products; some pair
        // always clears it, since `Σ_m (w·n_m) e_m = det · w` gives a pair with
        // `|w·n_m| ≥ D |e_j| |e_k| / 3` where `D > DEGENERACY_THRESHOLD ≫ 48 ε` is the
        // normalised determinant.
        let [ea, eb, ed] = self.edges.map(|e| e.abs().max_element());
        let inf_norms = [ea, eb, ed];
        let normal_norms = normals.map(|n| n.abs().max_element());
        let bound = 16.0 * f64::EPSILON;
        let noise = [bound * eb * ed, bound * ed * ea, bound * ea * eb];
        let score = [0, 1, 2].map(|m| {
            let r = rates[m].abs();
            if r > noise[m] {
                r * (r / normal_norms[m])
            } else {
                0.0
            }
        });
        let i = if score[1] > score[0] {
            if score[2] > score[1] { 2 } else { 1 }
        } else if score[2] > score[0] {
            2
        } else {
            0
        };
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        // Entering through c_i = 0 (the plane through p) if c_i grows along the segment,
        // else through c_i = 1 (through p + e_i).
        let grows = rates[i] * self.inv_det >= 0.0;
        let (v, q) = if grows {
            (0.0, h)
        } else {
            (1.0, h - self.edges[i])
        };
        let inv = 1.0 / rates[i];
        let sigma = -q.dot(normals[i]) * inv;
        let m = q.cross(w);
        // The face formulas project the point's rounding (ε |q|, normal to the face)
        // along `w` into the face, which multiplies it by `1/cos θ_i`: a segment grazing
        // the thin pair's faces of a box that is thin in one edge only lost 1e-11 of
        // `α` (a fuzz finding) where Cramer's rule, `(y − p)·n_m / det`, errs by
        // `ε |q| |n_m| / |det|`, a few ulp for the two coordinates along the box's
        // long edges. So each coordinate takes the route of the smaller bound: the face
        // formula for `c_j` errs by `ε |q| |e_k| / |w·n_i|`, Cramer's by
        // `ε |q| |n_j| / |det|` (max-norms; either route is exact in exact arithmetic).
        let inv_slab = (rates[i] * self.inv_det).abs();
        let face = |c: usize, e: usize| inf_norms[e] <= normal_norms[c] * inv_slab;
        let cramer = |c: usize| (h.dot(normals[c]) + sigma * rates[c]) * self.inv_det;
        let mut at0 = [v; 3];
        at0[j] = if face(j, k) {
            -m.dot(self.edges[k]) * inv
        } else {
            cramer(j)
        };
        at0[k] = if face(k, j) {
            m.dot(self.edges[j]) * inv
        } else {
            cramer(k)
        };
        let finite = sigma.is_finite() && at0.iter().all(|c| c.is_finite());
        finite.then(|| {
            (
                [0, 1, 2].map(|m| Affine {
                    at0: at0[m],
                    rate: rates[m] * self.inv_det,
                }),
                sigma,
            )
        })
    }
}

/// The face normals `b × d, d × a, a × b` of the edges `[a, b, d]`, each within 64 ulp
/// of its own length (a few ulp where it cancels).
///
/// A cross product of two nearly (anti)parallel edges cancels: formed plainly it errs
/// by about `ε |e_j| |e_k|`, which relative to `|e_j × e_k|` is `ε / sin θ`, and a face
/// crossing computed from it moves by as much (`Parallelepiped::chord` read a
/// coordinate 3e-6 off for an allowed 1e-7 with edges 3.8e-6 rad from antiparallel, a
/// fuzz finding). So each is formed by [`cross_product`].
#[inline(always)]
fn face_normals([a, b, d]: [DVec3; 3]) -> [DVec3; 3] {
    let plain = [b.cross(d), d.cross(a), a.cross(b)];
    let [na, nb, nd] = [a, b, d].map(|e| e.abs().max_element());
    let [ma, mb, md] = plain.map(|n| n.abs().max_element());
    if cancels(ma, nb * nd) || cancels(mb, nd * na) || cancels(md, na * nb) {
        face_normals_careful([a, b, d])
    } else {
        plain
    }
}

/// [`face_normals`] with each normal through [`cross_product`].
#[cold]
#[inline(never)]
fn face_normals_careful([a, b, d]: [DVec3; 3]) -> [DVec3; 3] {
    [(b, d), (d, a), (a, b)].map(|(u, v)| cross_product(u, v))
}

/// `u × v` to a few ulp of its own length: plainly, or where it cancels (its max-norm
/// below 1/64 of the product of the factors', an angle below about 1.5°) from
/// error-free products.
#[inline(always)]
fn cross_product(u: DVec3, v: DVec3) -> DVec3 {
    let n = u.cross(v);
    if cancels(
        n.abs().max_element(),
        u.abs().max_element() * v.abs().max_element(),
    ) {
        cross_cancelled(u, v, n)
    } else {
        n
    }
}

/// Whether a cross product of max-norm `n_max` cancels, for factors whose max-norms
/// multiply to `scale`: below 1/64 of it (an angle below about 1.5°), where its plain
/// rounding `ε · scale` exceeds 64 ulp of its own.
#[inline(always)]
fn cancels(n_max: f64, scale: f64) -> bool {
    n_max * 64.0 < scale
}

/// `u × v` by [`difference_of_products`](crate::math::difference_of_products) per component, for a cross product
/// that cancels; the plain one `n` where that is not finite (components beyond
/// `2^995`).
#[cold]
#[inline(never)]
fn cross_cancelled(u: DVec3, v: DVec3, n: DVec3) -> DVec3 {
    use crate::math::difference_of_products as dop;
    let accurate = DVec3::new(
        dop(u.y, v.z, u.z, v.y),
        dop(u.z, v.x, u.x, v.z),
        dop(u.x, v.y, u.y, v.x),
    );
    if accurate.is_finite() { accurate } else { n }
}

/// The chord of `seg` through the ball of radius `r` around `centre`.
///
/// `s = −(q·w_c) ± √(r² − |q − (q·w_c) w_c|²)`, `q = o − centre`: the discriminant
/// from the perpendicular offset (Haines et al., *Ray Tracing Gems* ch. 7) rather than
/// `(q·w)² − (q·q − r²)`, which cancels for distant origins.
///
/// # Numerics
///
/// `None` for an empty chord, non-finite input, or `r` not positive.
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::geometry::{ball_chord, Segment};
/// let seg = Segment::new(DVec3::new(-5.0, 0.0, 0.0), DVec3::X, 0.0, 10.0).unwrap();
/// let c = ball_chord(&seg, DVec3::ZERO, 1.0).unwrap();
/// assert_eq!((c.s_minus, c.s_plus), (4.0, 6.0));
/// ```
#[inline]
#[must_use]
pub fn ball_chord(seg: &Segment, centre: DVec3, r: f64) -> Option<Chord> {
    ball_chord_local(seg, centre, r).map(|c| c.global)
}

/// [`ball_chord`] in the local parameter `σ = s − s_ref` of the foot of the
/// perpendicular from the centre: `σ ∈ [−√disc, √disc]` before clipping, so the length
/// keeps full relative accuracy for a distant ball.
///
/// # Numerics
///
/// As [`ball_chord`].
#[inline]
#[must_use]
pub fn ball_chord_local(seg: &Segment, centre: DVec3, r: f64) -> Option<LocalChord> {
    if !(centre.is_finite() && r > 0.0 && r.is_finite()) {
        return None;
    }
    let (s_ref, perp) = seg.local_frame(centre);
    let disc = r * r - perp.length_squared();
    if !(disc >= 0.0) {
        return None;
    }
    let half = crate::math::sqrt(disc);
    // Refer the chord to the segment point nearest the foot, so that a segment far
    // shorter than its distance to the foot keeps its own length exactly.
    let s_near = s_ref.clamp(seg.s_min, seg.s_max);
    let radial = Affine {
        at0: s_near - s_ref,
        rate: 1.0,
    };
    seg.clip(s_near, [(radial, -half, half)])
}

/// The chord of `seg` through the finite cylinder of radius `r` around the beam
/// `origin + t w`, `t ∈ [0, length]` (`w` unit): the support of a beam's 2D blur.
///
/// # Numerics
///
/// The radial quadratic is solved around its vertex `s_c`, with the discriminant from
/// the perpendicular offset at `s_c`, as in [`ball_chord`]. A segment parallel to the
/// axis (to within 1.5e-154 rad, where `|w_c × w|²` would be subnormal) is inside for
/// all of its range or not at all (by its radial distance near the cylinder's middle);
/// the caps
/// are tested like any slab. `None` for an empty chord, non-finite input, a non-unit
/// `w` (beyond `1e-9`), `r` not positive or a negative `length`.
#[inline]
#[must_use]
pub fn cylinder_chord(
    seg: &Segment,
    origin: DVec3,
    w: DVec3,
    length: f64,
    r: f64,
) -> Option<Chord> {
    if !(origin.is_finite()
        && w.is_finite()
        && (w.length_squared() - 1.0).abs() <= 1e-9
        && length >= 0.0
        && length.is_finite()
        && r > 0.0
        && r.is_finite())
    {
        return None;
    }
    // The offset from the axis origin at the segment point nearest it (clamped into the
    // segment, so that a long axis is resolved where the segment is).
    let (s_ref, h) = seg.local_frame_clamped(origin);
    let axial = Affine::along(seg, h, w);
    let q_perp = h - w * axial.at0;
    let w_perp = seg.dir - w * axial.rate;
    let a = w_perp.length_squared();
    if !(a >= f64::MIN_POSITIVE) {
        // Parallel to the axis, or so nearly (|w_c × w| < 1.5e-154) that `a` would be
        // subnormal: the radial distance is taken as constant (it changes by less than
        // 1.5e-154 of the segment's length).
        return if q_perp.length_squared() <= r * r {
            seg.clip(s_ref, [(axial, 0.0, length)]).map(|c| c.global)
        } else {
            None
        };
    }
    let sigma_c = -q_perp.dot(w_perp) / a;
    let disc = r * r - (q_perp + w_perp * sigma_c).length_squared();
    if !(disc >= 0.0) {
        return None;
    }
    // √disc / √a, not √(disc / a): the quotient overflows for huge radii at small tilts.
    let half = crate::math::sqrt(disc) / crate::math::sqrt(a);
    // The radial constraint `|σ − σ_c| ≤ half`, as an affine coordinate.
    let radial = Affine {
        at0: -sigma_c,
        rate: 1.0,
    };
    seg.clip(s_ref, [(radial, -half, half), (axial, 0.0, length)])
        .map(|c| c.global)
}

/// Closest approach of a segment's line and a beam's line `x_b + t w_b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// The distance between the two lines at closest approach.
    pub distance: f64,
    /// The segment parameter of the closest point (not clamped to the segment).
    pub s: f64,
    /// The beam parameter of the closest point (not clamped to the beam).
    pub t: f64,
    /// `|w_c × w_b|`, the sine of the angle between the lines (the B-B1D Jacobian).
    pub sin_theta: f64,
}

/// Closest approach of the line of `seg` and the line `x_b + t w_b` (`w_b` unit).
///
/// With `n = w_c × w_b` and `q = x_b − o`: `s = (q × w_b)·n / |n|²`,
/// `t = (q × w_c)·n / |n|²`, `distance = |q·n| / |n|` (Goldman, *Graphics Gems* I,
/// "Intersection of two lines in three-space"). The cross-product form has no
/// `1 − (w_c·w_b)²` cancellation.
///
/// # Numerics
///
/// `None` for non-finite input, non-unit `w_b` (beyond 1e-9), or when
/// `|n| ≤ DEGENERACY_THRESHOLD` (lines parallel to 1e-12 rad: the closest point is then
/// not defined to f64 precision). The parameters are those of the infinite lines; range
/// checks are the caller's.
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::geometry::{closest_approach, Segment};
/// let seg = Segment::new(DVec3::ZERO, DVec3::X, 0.0, 10.0).unwrap();
/// let a = closest_approach(&seg, DVec3::new(3.0, -1.0, 2.0), DVec3::Y).unwrap();
/// assert_eq!((a.s, a.t, a.distance), (3.0, 1.0, 2.0));
/// ```
#[inline]
#[must_use]
pub fn closest_approach(seg: &Segment, x_b: DVec3, w_b: DVec3) -> Option<Approach> {
    if !(x_b.is_finite() && w_b.is_finite() && (w_b.length_squared() - 1.0).abs() <= 1e-9) {
        return None;
    }
    let n = seg.dir.cross(w_b);
    let nn = n.length_squared();
    let sin_theta = crate::math::sqrt(nn);
    if !(sin_theta > DEGENERACY_THRESHOLD) {
        return None;
    }
    let q = x_b - seg.origin;
    let inv = 1.0 / nn;
    Some(Approach {
        distance: q.dot(n).abs() / sin_theta,
        s: q.cross(w_b).dot(n) * inv,
        t: q.cross(seg.dir).dot(n) * inv,
        sin_theta,
    })
}

/// Distance from the point `x` to the segment, and the (clamped) parameter of the
/// nearest point.
///
/// # Numerics
///
/// `None` for non-finite `x`. The perpendicular is formed in the segment's frame,
/// `q − (q·w_c) w_c` with `q = x − o`.
///
/// ```
/// use glam::DVec3;
/// use photon_kernels::geometry::{point_segment_distance, Segment};
/// let seg = Segment::new(DVec3::ZERO, DVec3::X, 0.0, 1.0).unwrap();
/// assert_eq!(point_segment_distance(&seg, DVec3::new(0.5, 3.0, 4.0)), Some((5.0, 0.5)));
/// assert_eq!(point_segment_distance(&seg, DVec3::new(4.0, 4.0, 0.0)), Some((5.0, 1.0)));
/// ```
#[inline]
#[must_use]
pub fn point_segment_distance(seg: &Segment, x: DVec3) -> Option<(f64, f64)> {
    if !x.is_finite() {
        return None;
    }
    let q = x - seg.origin;
    let s = q.dot(seg.dir).clamp(seg.s_min, seg.s_max);
    let distance = (q - seg.dir * s).length();
    distance.is_finite().then_some((distance, s))
}

/// Two unit vectors completing the unit `n` to a right-handed orthonormal basis
/// `(t1, t2, n)`.
///
/// Duff et al. 2017, *Building an Orthonormal Basis, Revisited*, JCGT 6(1): branchless
/// but for the sign, no singularity at `n_z = −1`.
///
/// # Numerics
///
/// `n` is assumed unit and not checked: otherwise `t1`, `t2` are in general neither unit
/// nor orthogonal to `n`. The one division, by `sign(n_z) + n_z` (`−0.0` takes the sign
/// −1), never divides by ~0: its magnitude is `1 + |n_z| ≥ 1`. NaN in gives NaN out.
#[inline]
#[must_use]
pub fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat box (`d` 1e-6 rad from `a`, generically rotated, so that `n_b = d × a`
    /// cancels) crossed by a ray that enters through a δ face and leaves through the
    /// β = 1 face: the exit is read by Cramer's rule with `n_b`, which must then be
    /// formed carefully. Expected by exact rational arithmetic (Python `fractions`) on
    /// these f64 inputs: the chord `[0.9999996867908048, 1.000000174005108]`, length
    /// 4.872143033550713e-7, `det` −4.999999999816073e-7, `length / volume`
    /// 0.9744286067459873. Its conditioning, measured the same way (20 perturbations of
    /// every input component by up to ε relative, each solved exactly): `length /
    /// volume` moves by at most 2.4e-9 relative, κ ≈ 1.1e7. Allowed: 64 ε κ = 1.6e-7.
    ///
    /// Found in the session-4 review (older than it: 59be894 gave the same): the chord
    /// was 7.7e-5 off, 3e11 ε. Two causes, both needed: the box's determinant
    /// `a·(b × d)` cancels when `a ≈ d` (now the best conditioned of `e_m·n_m`), and the
    /// β exit was read by Cramer's rule with the plain cancelling `n_b` (now re-formed
    /// like the chosen pair's). With both: 2.7e-11.
    #[test]
    fn flat_box_chord_leaving_through_the_cancelling_pair() {
        let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let p = v(0.1, 0.2, 0.3);
        let a = v(-0.3566425243013265, 0.45983937684029086, 0.8132366552038284);
        let b = v(0.2191192621974397, -0.34321082756235266, 0.2901604328264188);
        let d = v(-0.3566433493787842, 0.45983881348133077, 0.8132366119155998);
        let o = v(0.7694876120298213, 0.869534274848493, 0.9528106238521974);
        let w = v(-0.664354133848341, -0.7368416109932764, 0.1252917600940067);
        let boxed = Parallelepiped::new(p, a, b, d).expect("normalised determinant 1e-6");
        let seg = Segment::new(o, w, 0.0, 2.0).unwrap();
        let c = boxed.chord(&seg).expect("exactly a chord").local.span;
        // Exact: det = −4.999999999816073e-7, length / volume = 0.9744286067459873.
        let want = 0.9744286067459873;
        let got = c.length() / boxed.volume();
        let rel = (got - want).abs() / want;
        assert!(
            rel <= 64.0 * f64::EPSILON * 1.1e7,
            "length {:e} / volume {:e} = {got}, {rel:e} relative",
            c.length(),
            boxed.volume()
        );
    }

    /// A cancelling cross product to the last bit. Derived by hand: with
    /// `x = y' = 1 + 2⁻³⁰`, `y = 1`, `x' = 1 + 2⁻²⁹ + 2⁻⁵²` (all exact in f64), the z
    /// component `x y' − y x' = (1 + 2⁻²⁹ + 2⁻⁶⁰) − (1 + 2⁻²⁹ + 2⁻⁵²) = 2⁻⁶⁰ − 2⁻⁵²`,
    /// exact in f64; the plain product rounds `x y'` to `1 + 2⁻²⁹` and is 2⁻⁸ off.
    #[test]
    fn cross_product_of_nearly_parallel_edges_is_exact_here() {
        let x = 1.0 + 2f64.powi(-30);
        let u = DVec3::new(x, 1.0, 0.0);
        let v = DVec3::new(1.0 + 2f64.powi(-29) + 2f64.powi(-52), x, 0.0);
        let want = 2f64.powi(-60) - 2f64.powi(-52);
        assert_eq!(cross_product(u, v), DVec3::new(0.0, 0.0, want));
        assert_ne!(u.cross(v).z, want, "the plain product should cancel here");
        // Swapped factors: the opposite normal, as exactly.
        assert_eq!(cross_product(v, u), DVec3::new(0.0, 0.0, -want));
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::new(0.3, -0.5, 0.1).normalize(),
            DVec3::new(0.0, 1e-20, -1.0),
        ] {
            let n = n.normalize();
            let (t1, t2) = orthonormal_basis(n);
            assert!((t1.length() - 1.0).abs() < 1e-15 && (t2.length() - 1.0).abs() < 1e-15);
            assert!(t1.dot(t2).abs() < 1e-15 && t1.dot(n).abs() < 1e-15 && t2.dot(n).abs() < 1e-15);
            assert!((t1.cross(t2) - n).length() < 1e-15);
        }
    }

    #[test]
    fn parallel_ray_is_all_or_nothing() {
        let plane = Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
        let inside = Segment::new(DVec3::new(-1.0, 0.5, 0.05), DVec3::X, 0.0, 3.0).unwrap();
        let c = plane.slab_chord(&inside, 0.1).unwrap().chord;
        assert_eq!((c.s_minus, c.s_plus), (1.0, 2.0));
        let outside = Segment::new(DVec3::new(-1.0, 0.5, 0.15), DVec3::X, 0.0, 3.0).unwrap();
        assert!(plane.slab_chord(&outside, 0.1).is_none());
        assert!(plane.hit(&inside).is_none());
    }

    #[test]
    fn degenerate_frames_are_refused() {
        assert!(Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::X * 2.0).is_none());
        assert!(Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::ZERO).is_none());
        assert!(
            Parallelepiped::new(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X + DVec3::Y).is_none()
        );
        let tilt = 1e-9;
        let b = DVec3::new(1.0, tilt, 0.0);
        let plane = Parallelogram::new(DVec3::ZERO, DVec3::X, b).unwrap();
        assert!((plane.area() - tilt).abs() < 1e-16 * 10.0);
    }

    /// `Viewpoint::slab_chord` is `slab_chord` itself, bit for bit, where it must not use
    /// its viewpoint: another origin, a camera beyond 1024 `r` of the plane or 512
    /// plane widths off it; `None` for a bad `r` either way. On the unit square seen
    /// from `(0.25, 0.5, 1)` along `−z` (exact in binary) both give `[1 − r, 1 + r]`.
    #[test]
    fn viewpoint_falls_back_where_it_cannot_serve() {
        let plane = Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
        let o = DVec3::new(0.25, 0.5, 1.0);
        let seg = Segment::new(o, DVec3::NEG_Z, 0.0, 4.0).unwrap();
        let r = 0.125;
        let near = plane.viewpoint(o, r).slab_chord(&seg).unwrap();
        assert_eq!((near.chord.s_minus, near.chord.s_plus), (0.875, 1.125));
        assert_eq!(near.chord, plane.slab_chord(&seg, r).unwrap().chord);
        let tilted = DVec3::new(0.3, 0.1, -1.0).normalize();
        let far_side = DVec3::new(900.0, 0.5, 1.0);
        let to_plane = (DVec3::new(0.5, 0.5, 0.0) - far_side).normalize();
        assert!(
            plane
                .slab_chord(&Segment::new(far_side, to_plane, 0.0, 1000.0).unwrap(), r)
                .is_some()
        );
        // The use condition itself (a private field: this is the module's own test):
        // 1024 r = 128 above the plane, 512 widths beside it.
        let high = |z: f64| plane.viewpoint(DVec3::new(0.25, 0.5, z), r).near;
        assert!(high(127.9) && high(-127.9) && !high(128.1) && !high(-128.1));
        let beside = |x: f64| plane.viewpoint(DVec3::new(x, 0.5, 1.0), r).near;
        assert!(beside(512.4) && beside(-511.4) && !beside(512.6) && !beside(-511.6));
        let above = DVec3::new(0.3, 0.4, 200.0);
        let down = (DVec3::new(0.6, 0.55, 0.0) - above).normalize();
        let cases = [
            (DVec3::new(0.25, 0.5, 1.5), seg),
            (above, Segment::new(above, down, 0.0, 400.0).unwrap()),
            (o, Segment::new(o, tilted, 0.0, 4.0).unwrap()),
            (
                far_side,
                Segment::new(far_side, to_plane, 0.0, 1000.0).unwrap(),
            ),
        ];
        for (view_at, seg) in cases {
            let view = plane.viewpoint(view_at, r);
            let want = plane.slab_chord(&seg, r);
            assert!(want.is_some(), "from {view_at}: the cases cross the slab");
            if view_at == seg.origin && view.near {
                // Near and matching: the viewpoint is used, the chords agree closely.
                let (a, b) = (want.unwrap().chord, view.slab_chord(&seg).unwrap().chord);
                assert!(
                    (a.s_minus - b.s_minus).abs() < 1e-15 && (a.s_plus - b.s_plus).abs() < 1e-15
                );
            } else {
                assert_eq!(view.slab_chord(&seg), want, "from {view_at}");
            }
            for bad in [0.0, -r, f64::NAN, f64::INFINITY] {
                assert_eq!(plane.viewpoint(view_at, bad).slab_chord(&seg), None);
            }
        }
        let nan = plane.viewpoint(DVec3::new(f64::NAN, 0.0, 1.0), r);
        assert_eq!(nan.slab_chord(&seg), plane.slab_chord(&seg, r));
        // Segments that stop before the slab ([0.875, 1.125] along −z) or start
        // beyond it have no chord (the viewpoint's early exit); ones that reach into it
        // by a little do.
        let view = plane.viewpoint(o, r);
        for (s_min, s_max, some) in [
            (0.0, 0.87, false),
            (1.13, 4.0, false),
            (0.0, 0.88, true),
            (1.12, 4.0, true),
        ] {
            let part = Segment::new(o, DVec3::NEG_Z, s_min, s_max).unwrap();
            let got = view.slab_chord(&part);
            assert_eq!(got.is_some(), some, "[{s_min}, {s_max}]");
            assert_eq!(got.is_some(), plane.slab_chord(&part, r).is_some());
        }
    }

    /// A chord between the slab's two faces keeps its length to a few ulp where the
    /// plane's corner is far from the crossing: measured from the crossing, its ends
    /// are `±r / |w_c·n̂|` about it. The expected value is the closed form `2r / |w_z|`
    /// for the plane `z = 0` (one rounding). From the corner's foot (here the
    /// segment's origin, clamped), the ends `(1 ∓ r) / 0.8` are each rounded at the
    /// ulp of 1.25, about 400 ε of this chord.
    #[test]
    fn slab_chord_length_is_exact_far_from_the_corner() {
        let plane = Parallelogram::new(DVec3::ZERO, DVec3::X * 1000.0, DVec3::Y * 1000.0).unwrap();
        let r = 1e-3;
        let dir = DVec3::new(0.48, 0.36, -0.8);
        let seg = Segment::new(DVec3::new(900.0, 900.0, 1.0), dir, 0.0, 10.0).unwrap();
        let c = plane.slab_chord(&seg, r).unwrap();
        let want = 2.0 * r / dir.z.abs();
        let err = (c.local.span.length() - want).abs() / want;
        assert!(err <= 4.0 * f64::EPSILON, "relative error {err:e}");
        assert!((c.chord.length() - want).abs() <= 1e-12 * want);
    }

    /// A segment on the slab's face and parallel to the plane (`w_c·n̂` = +0, −0, or
    /// so small that its reciprocal overflows) lies in the slab: the viewpoint gives
    /// `slab_chord`'s chord, not its early `None` (a review found `0 · ∞` in the face's
    /// crossing taking that exit). Expected ends by hand on the unit square from
    /// `(0.25, 0.5, −r)`: along `+x` until `α = 1`, at `s = 0.75`; along
    /// `(−0.6, −0.8, −0)` until `α = 0`, at `s = 0.25/0.6`.
    #[test]
    fn viewpoint_on_the_slab_face_parallel_to_the_plane() {
        let plane = Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
        let r = 0.125;
        let o = DVec3::new(0.25, 0.5, -r);
        for (dir, end) in [
            (DVec3::X, 0.75),
            (DVec3::new(-0.6, -0.8, -0.0), 0.25 / 0.6),
            (DVec3::new(1.0, 0.0, 1e-310), 0.75),
        ] {
            let seg = Segment::new(o, dir, 0.0, 4.0).unwrap();
            let want = plane
                .slab_chord(&seg, r)
                .expect("the segment lies in the slab");
            assert_eq!((want.chord.s_minus, want.chord.s_plus), (0.0, end), "{dir}");
            assert_eq!(
                plane.viewpoint(o, r).slab_chord(&seg).map(|c| c.chord),
                Some(want.chord)
            );
        }
    }

    #[test]
    fn cylinder_chord_of_crossing_ray() {
        let seg = Segment::new(DVec3::new(0.5, -2.0, 0.0), DVec3::Y, 0.0, 4.0).unwrap();
        let c = cylinder_chord(&seg, DVec3::ZERO, DVec3::X, 1.0, 0.5).unwrap();
        assert!((c.s_minus - 1.5).abs() < 1e-15 && (c.s_plus - 2.5).abs() < 1e-15);
        // Along the axis, inside the radius: clipped by the caps.
        let along = Segment::new(DVec3::new(-1.0, 0.1, 0.0), DVec3::X, 0.0, 4.0).unwrap();
        let c = cylinder_chord(&along, DVec3::ZERO, DVec3::X, 1.0, 0.5).unwrap();
        assert_eq!((c.s_minus, c.s_plus), (1.0, 2.0));
    }
}
