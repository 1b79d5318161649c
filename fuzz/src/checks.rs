//! The invariants that the fuzz targets assert, shared with the main crate's
//! `tests/fuzz_replay.rs` (which compiles this file with `#[path]`), so the committed
//! corpus and every regression replay under `cargo test` through exactly these checks.
//!
//! This file may depend only on `photon_kernels`, `glam`, `arbitrary` and `std`.
//!
//! # How an input is built
//!
//! Each target takes a structured input derived with `arbitrary`. Every float is a
//! [`Num`]: a raw `f64` (NaN, ±∞, subnormals, anything) or a value built from small
//! integers, powers of two or ten, so exact and degenerate cases (a ray along an edge,
//! a corner hit, parallel edges) come up often. Directions are [`DirGen`]s: an axis or
//! grid diagonal, a free vector, or one of the primitive's own directions tilted by
//! `2^-k` (`k < 64`, or exactly 0), which reaches grazing rays and nearly parallel
//! edges on both sides of [`DEGENERACY_THRESHOLD`]. Points are [`PointGen`]s: free, or
//! given in the primitive's own coordinates and moved back along the ray, so that
//! segments hit faces, edges and corners.
//!
//! # How a chord is judged
//!
//! Every chord routine is compared with an independently written membership
//! predicate (its own coordinates, its own formulas) evaluated at sample points of the
//! segment. Each coordinate of a sample gets an error bound from the conditioning of
//! the geometry (see [`coord_tol`]); a sample is *inside* when every constraint holds
//! with that margin, *outside* when one fails by more than it, and in the *band*
//! otherwise, where either answer is right. Then:
//!
//! - the chord lies in the segment: `s_min ≤ s− ≤ s+ ≤ s_max`, all finite;
//! - no sample in the chord is outside, no sample of the segment off the chord is
//!   inside (samples: a uniform grid over the segment and over the chord, the chord's
//!   ends, and points from an independent solve of the same chord, so a tiny chord is
//!   not missed);
//! - the reversed segment (`o' = o + (s_min + s_max) w`, `w' = −w`, same range) is
//!   judged the same way, with the other's chord mapped over as extra samples, so the
//!   two chords are mirror images up to the band.
//!
//! Constructors must return `None` exactly where their documented degeneracy test
//! fails, except within a band of [`tolerance::FUZZ_DEGENERACY_BAND_ULPS`] ε around
//! the threshold and outside the magnitude range [`tolerance::FUZZ_MIN_MAGNITUDE`] to
//! [`tolerance::FUZZ_MAX_MAGNITUDE`], where products of lengths leave the normal f64
//! range and either answer is accepted.

// `!(x <= y)` is true for NaN as well: the idiom (as in the crate) by which a check
// treats a NaN bound or value as "cannot judge" or "violated" on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::fmt::Debug;

use arbitrary::Arbitrary;
use glam::DVec3;
use photon_kernels::Chord;
use photon_kernels::geometry::{
    self, DEGENERACY_THRESHOLD, Parallelepiped, Parallelogram, Segment, ball_chord,
    closest_approach, cylinder_chord, point_segment_distance,
};

/// The test suite's one tolerance table, shared by path so fuzz targets and replay use
/// the same constants.
#[path = "../../tests/support/tolerance.rs"]
#[allow(dead_code)]
pub mod tolerance;

use tolerance::{
    EPS, FUZZ_COORD_ULPS, FUZZ_DEGENERACY_BAND_ULPS, FUZZ_MAX_MAGNITUDE, FUZZ_MIN_MAGNITUDE,
};

// ------------------------------------------------------------------------------------
// Input generators
// ------------------------------------------------------------------------------------

/// A float of a fuzz input.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub enum Num {
    /// Any bit pattern.
    Raw(f64),
    /// A small integer, exact.
    Int(i8),
    /// `m · 2^e`, exact.
    Dyadic(i16, i8),
    /// `m · 10^(e mod 64)`.
    Decimal(i16, i8),
    /// `u / 65536` in `[0, 1)`, exact.
    Unit(u16),
}

impl Num {
    /// The value.
    #[must_use]
    pub fn get(self) -> f64 {
        match self {
            Num::Raw(x) => x,
            Num::Int(i) => f64::from(i),
            Num::Dyadic(m, e) => f64::from(m) * 2f64.powi(i32::from(e)),
            Num::Decimal(m, e) => f64::from(m) * 10f64.powi(i32::from(e) % 64),
            Num::Unit(u) => f64::from(u) / 65536.0,
        }
    }

    /// `|value|`.
    #[must_use]
    pub fn abs(self) -> f64 {
        self.get().abs()
    }
}

/// Three [`Num`]s.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct V3 {
    /// x
    pub x: Num,
    /// y
    pub y: Num,
    /// z
    pub z: Num,
}

impl V3 {
    /// The vector.
    #[must_use]
    pub fn get(self) -> DVec3 {
        DVec3::new(self.x.get(), self.y.get(), self.z.get())
    }
}

/// A direction.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub enum DirGen {
    /// One of the 26 directions to the neighbours of a cubic grid point.
    Axis(u8),
    /// A free vector, normalised (zero or non-finite stays invalid).
    Free(V3),
    /// A reference direction of the primitive (`reference` picks which and its sign),
    /// mixed with the next reference by `mix`, then tilted by the angle `2^-tilt_log2`
    /// (exactly 0 for `tilt_log2 ≥ 64`) towards `toward`.
    Near {
        /// Which reference; bit 7 flips its sign.
        reference: u8,
        /// Weight of the next reference.
        mix: Num,
        /// The tilt is `2^-tilt_log2`.
        tilt_log2: u8,
        /// Direction of the tilt (made orthogonal to the base).
        toward: V3,
    },
}

/// Normalises, or returns the input unchanged (so an invalid vector stays invalid).
fn normalise(v: DVec3) -> DVec3 {
    let n = v.length();
    if n > 0.0 && n.is_finite() { v / n } else { v }
}

impl DirGen {
    /// The direction, given the primitive's reference directions (any length).
    #[must_use]
    pub fn get(self, refs: &[DVec3]) -> DVec3 {
        match self {
            DirGen::Axis(k) => {
                let k = i32::from(k % 26);
                let k = if k >= 13 { k + 1 } else { k }; // skip the centre
                let v = DVec3::new(
                    f64::from(k % 3 - 1),
                    f64::from((k / 3) % 3 - 1),
                    f64::from(k / 9 - 1),
                );
                normalise(v)
            }
            DirGen::Free(v) => normalise(v.get()),
            DirGen::Near {
                reference,
                mix,
                tilt_log2,
                toward,
            } => {
                let pick = |i: usize| {
                    if refs.is_empty() {
                        DVec3::X
                    } else {
                        normalise(refs[i % refs.len()])
                    }
                };
                let i = usize::from(reference & 0x7f);
                let sign = if reference & 0x80 != 0 { -1.0 } else { 1.0 };
                let mut base = pick(i);
                let m = mix.get();
                if m.is_finite() && m != 0.0 && refs.len() > 1 {
                    base = normalise(base + pick(i + 1) * m);
                }
                base = sign * base;
                if tilt_log2 >= 64 {
                    return base;
                }
                let tilt = 2f64.powi(-i32::from(tilt_log2));
                let t = toward.get();
                let mut perp = normalise(t - base * t.dot(base));
                if !(perp.is_finite() && (perp.length_squared() - 1.0).abs() < 1e-6) {
                    perp = geometry::orthonormal_basis(base).0;
                }
                normalise(base + perp * tilt)
            }
        }
    }
}

/// A point.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub enum PointGen {
    /// Free coordinates.
    Free(V3),
    /// `frame origin + Σ c_i frame_i − back · w`: given in the primitive's coordinates,
    /// then moved back along the segment direction `w`.
    Local {
        /// Coordinates in the primitive's frame.
        c: [Num; 3],
        /// Distance moved back along the ray.
        back: Num,
    },
}

impl PointGen {
    /// The point, for a frame `(origin, axes)` and the segment direction `w`.
    #[must_use]
    pub fn get(self, origin: DVec3, axes: [DVec3; 3], w: DVec3) -> DVec3 {
        match self {
            PointGen::Free(v) => v.get(),
            PointGen::Local { c, back } => {
                origin + axes[0] * c[0].get() + axes[1] * c[1].get() + axes[2] * c[2].get()
                    - w * back.get()
            }
        }
    }
}

/// A camera segment, generated relative to a primitive.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct SegGen {
    /// The origin `o`.
    pub origin: PointGen,
    /// The direction `w_c`.
    pub dir: DirGen,
    /// `s_min = |s_min|`.
    pub s_min: Num,
    /// `s_max = s_min + |len|`.
    pub len: Num,
}

impl SegGen {
    /// The concrete segment.
    #[must_use]
    pub fn get(self, origin: DVec3, axes: [DVec3; 3], refs: &[DVec3]) -> SegCase {
        let w = self.dir.get(refs);
        let o = self.origin.get(origin, axes, w);
        let s_min = self.s_min.abs();
        SegCase {
            o,
            w,
            s_min,
            s_max: s_min + self.len.abs(),
        }
    }
}

// ------------------------------------------------------------------------------------
// Concrete cases: what a check runs on, printed as literals when it fails
// ------------------------------------------------------------------------------------

/// Formats a vector as a Rust literal (f64 `Debug` round-trips exactly).
#[must_use]
pub fn lit(v: DVec3) -> String {
    format!("DVec3::new({:?}, {:?}, {:?})", v.x, v.y, v.z)
}

/// The hex bits of a vector, for reports.
#[must_use]
pub fn bits(v: DVec3) -> String {
    format!(
        "[{:#018x}, {:#018x}, {:#018x}]",
        v.x.to_bits(),
        v.y.to_bits(),
        v.z.to_bits()
    )
}

/// A camera segment `o + s w`, `s ∈ [s_min, s_max]`, as plain numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegCase {
    /// origin
    pub o: DVec3,
    /// unit direction
    pub w: DVec3,
    /// first parameter
    pub s_min: f64,
    /// last parameter
    pub s_max: f64,
}

impl SegCase {
    /// `Segment::new`, with its documented acceptance test checked.
    #[must_use]
    pub fn segment(&self) -> Option<Segment> {
        let seg = Segment::new(self.o, self.w, self.s_min, self.s_max);
        let valid = self.o.is_finite()
            && self.w.is_finite()
            && self.s_min.is_finite()
            && self.s_max.is_finite()
            && 0.0 <= self.s_min
            && self.s_min <= self.s_max
            && (self.w.length_squared() - 1.0).abs() <= 1e-9;
        assert_eq!(
            seg.is_some(),
            valid,
            "Segment::new acceptance differs from its documentation: {self:?}"
        );
        seg
    }

    /// `|w·w − 1|`: `Segment::new` accepts directions unit to 1e-9, and a routine that
    /// assumes a unit `w` (a projection `q·w`, a sine `|w × w_b|`) then errs by this,
    /// relative. The generators reach such directions: normalising a vector of
    /// magnitude 1e-160 squares into subnormals (a fuzz case had `|w| − 1 = 1.1e-13`).
    #[must_use]
    pub fn unit_err(&self) -> f64 {
        (self.w.length_squared() - 1.0).abs()
    }

    /// The reversed segment: `o' = o + (s_min + s_max) w`, `w' = −w`, same range; the
    /// point at `s'` is the original's at `s_min + s_max − s'` (up to the rounding of
    /// `o'`). `None` if `o'` is not finite.
    #[must_use]
    pub fn reversed(&self) -> Option<SegCase> {
        let o = self.o + self.w * (self.s_min + self.s_max);
        o.is_finite().then_some(SegCase {
            o,
            w: -self.w,
            s_min: self.s_min,
            s_max: self.s_max,
        })
    }

    /// `s_min + s_max`, which maps a parameter to the reversed segment's.
    #[must_use]
    pub fn mirror(&self, s: f64) -> f64 {
        (self.s_min + self.s_max) - s
    }

    /// The sample parameters: a uniform grid over the segment, one over `chord`, the
    /// chord's ends, and `extra` (clamped into the segment; non-finite ones dropped).
    fn samples(&self, chord: Option<Chord>, extra: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(40);
        let grid = |a: f64, b: f64, n: u32, out: &mut Vec<f64>| {
            for i in 0..=n {
                let t = f64::from(i) / f64::from(n);
                let s = (a + (b - a) * t).clamp(a, b);
                if s.is_finite() {
                    out.push(s);
                }
            }
        };
        grid(self.s_min, self.s_max, 16, &mut out);
        if let Some(c) = chord {
            grid(c.s_minus, c.s_plus, 8, &mut out);
        }
        for &s in extra {
            if s.is_finite() {
                out.push(s.clamp(self.s_min, self.s_max));
            }
        }
        out
    }
}

// ------------------------------------------------------------------------------------
// Membership classification
// ------------------------------------------------------------------------------------

/// Where a sample point is relative to a primitive, by the independent predicate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Member {
    /// Every constraint holds with its error margin.
    Inside,
    /// Within the error margin of a boundary: either answer is right.
    Band,
    /// Some constraint fails by more than its margin.
    Outside,
}

/// One constraint `lo ≤ value ≤ hi` with the error bound `tol` of `value`.
#[derive(Clone, Copy, Debug)]
pub struct Constraint {
    /// The independently computed coordinate.
    pub value: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Error bound of `value` (and of the routine's own evaluation of it).
    pub tol: f64,
}

/// Classifies a point from its constraints. A NaN value or a non-finite bound leaves
/// that constraint undecided (band): the predicate cannot judge there.
#[must_use]
pub fn classify(constraints: &[Constraint]) -> Member {
    let mut m = Member::Inside;
    for c in constraints {
        if c.value.is_nan() || !c.tol.is_finite() {
            m = Member::Band;
            continue;
        }
        if !(c.value >= c.lo - c.tol && c.value <= c.hi + c.tol) {
            return Member::Outside;
        }
        // Strict: a point exactly on a face is in the band even with a zero bound
        // (an exact corner hit by a ray in the plane is legitimately refused).
        if !(c.value > c.lo + c.tol && c.value < c.hi - c.tol) {
            m = Member::Band;
        }
    }
    m
}

/// The error bound of a primitive coordinate computed at a point.
///
/// `x_scale` is the size of the point in the primitive's frame (`|o − p| + |s|`: the
/// subtraction `o − p` is one rounding, `o + s w` another); `edge` the length of the
/// edge the coordinate is measured along (1 for a distance); `cond` the normalised
/// sine (plane) or determinant (volume) of the frame; `value` the coordinate.
///
/// Derivation: the frame's cross products carry an absolute error of a few ε times the
/// product of the lengths, so their relative error is `ε / cond`. A coordinate
/// `x · g` with such a gradient `g` (`|g| ≤ 1/(edge · cond)`) then errs by
/// `ε |x| / (edge · cond)` from the gradient's absolute error, plus `ε |value| / cond`
/// from the normalisation, plus ε of each term. Both the routine and the predicate make
/// errors of this size; [`tolerance::FUZZ_COORD_ULPS`] covers their sum.
#[must_use]
pub fn coord_tol(x_scale: f64, edge: f64, cond: f64, value: f64) -> f64 {
    let inv = 1.0 / cond;
    FUZZ_COORD_ULPS * EPS * (x_scale / edge * (1.0 + inv) + value.abs() * (1.0 + inv))
}

/// Whether `x` is in the magnitude range where the agreement checks apply.
#[must_use]
pub fn in_range(x: f64) -> bool {
    x.is_finite() && (FUZZ_MIN_MAGNITUDE..=FUZZ_MAX_MAGNITUDE).contains(&x)
}

/// Whether a segment whose origin is `q` from the primitive is in the range where the
/// agreement checks apply: `|q|` zero or at least the minimum magnitude, and
/// `|q| + s_max` at most the maximum.
#[must_use]
pub fn segment_in_range(q: DVec3, seg: &SegCase) -> bool {
    // The largest component, not `length()`, whose square would underflow.
    let m = q.abs().max_element();
    (m == 0.0 || in_range(m)) && m + seg.s_max <= FUZZ_MAX_MAGNITUDE
}

/// `|a − b| ≤ tol`, false if `a` (the routine's value) is not finite, true if the
/// bound is NaN or infinite (the predicate cannot judge).
fn close(a: f64, b: f64, tol: f64) -> bool {
    a.is_finite() && !((a - b).abs() > tol)
}

/// Checks a chord against the predicate: inside the segment, no sample in the chord
/// outside, no sample off it inside.
fn check_chord<C: Debug>(
    what: &str,
    case: &C,
    seg: &SegCase,
    chord: Option<Chord>,
    member: &dyn Fn(f64) -> Member,
    extra: &[f64],
    judge: bool,
) {
    if let Some(c) = chord {
        assert!(
            c.s_minus.is_finite()
                && c.s_plus.is_finite()
                && seg.s_min <= c.s_minus
                && c.s_minus <= c.s_plus
                && c.s_plus <= seg.s_max,
            "{what}: chord [{:?}, {:?}] not inside the segment [{:?}, {:?}]\n{case:?}",
            c.s_minus,
            c.s_plus,
            seg.s_min,
            seg.s_max
        );
    }
    if !judge {
        return;
    }
    for s in seg.samples(chord, extra) {
        let on = chord.is_some_and(|c| c.s_minus <= s && s <= c.s_plus);
        let m = member(s);
        if on {
            assert!(
                m != Member::Outside,
                "{what}: s = {s:?} is in the chord {chord:?} but outside by the predicate\n{case:?}"
            );
        } else {
            assert!(
                m != Member::Inside,
                "{what}: s = {s:?} is off the chord {chord:?} but inside by the predicate\n{case:?}"
            );
        }
    }
}

/// The mirrored chord of `chord` under `seg.mirror`, as samples for the reversed
/// segment: its ends and midpoint.
fn mirrored_samples(seg: &SegCase, chord: Option<Chord>, own: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = own.iter().map(|&s| seg.mirror(s)).collect();
    if let Some(c) = chord {
        v.push(seg.mirror(c.s_minus));
        v.push(seg.mirror(c.s_plus));
        v.push(seg.mirror(0.5 * (c.s_minus + c.s_plus)));
    }
    v
}

/// Extra samples from an independent interval `[a, b]`: its ends, midpoint and
/// quarter points.
fn interval_samples(a: f64, b: f64) -> Vec<f64> {
    if !(a <= b) {
        return Vec::new();
    }
    vec![a, b, 0.5 * (a + b), a + 0.25 * (b - a), a + 0.75 * (b - a)]
}

// ------------------------------------------------------------------------------------
// Parallelogram: constructor, hit, slab chord
// ------------------------------------------------------------------------------------

/// An independent parallelogram frame on the unit edge directions `â`, `b̂`:
/// `c = â × b̂` (`|c|` the sine), coordinates by
/// `α = (x × b̂)·c / (|c|² |a|)`, `β = (â × x)·c / (|c|² |b|)`, `h = x·c / |c|`.
/// (The routine uses dual vectors of the unnormalised edges; normalising first keeps
/// the predicate's products clear of underflow for tiny or huge edges.)
#[derive(Clone, Copy, Debug)]
struct PlaneFrame {
    ua: DVec3,
    ub: DVec3,
    c: DVec3,
    cc: f64,
    c_len: f64,
    sin: f64,
    la: f64,
    lb: f64,
    /// `|a × b| = sin |a| |b|`.
    area: f64,
}

impl PlaneFrame {
    fn new(a: DVec3, b: DVec3) -> Self {
        let (la, lb) = (a.length(), b.length());
        let (ua, ub) = (a / la, b / lb);
        let c = ua.cross(ub);
        let cc = c.dot(c);
        let c_len = cc.sqrt();
        PlaneFrame {
            ua,
            ub,
            c,
            cc,
            c_len,
            sin: c_len,
            la,
            lb,
            area: c_len * la * lb,
        }
    }

    /// `(α, β, h)` of the local point `x`.
    fn coords(&self, x: DVec3) -> (f64, f64, f64) {
        (
            x.cross(self.ub).dot(self.c) / self.cc / self.la,
            self.ua.cross(x).dot(self.c) / self.cc / self.lb,
            x.dot(self.c) / self.c_len,
        )
    }

    /// Error bounds of `(α, β, h)` at a point of size `x_scale`.
    ///
    /// The routine evaluates each coordinate as `c(0) + rate · s` from the segment's
    /// origin `q`, so its error scales with `|c(0)|` and `|rate · s|` too, not only
    /// with `|c(s)|`: the value passed to [`coord_tol`] is `|c(s)| + 2|c(0)|`, which
    /// bounds all three. (Without it a far origin with nearly parallel edges failed:
    /// `α(0) ~ |q| / (|a| sin)` carries `ε / sin` relative error into the chord.)
    fn tols(&self, q: DVec3, x_scale: f64, c: (f64, f64, f64)) -> (f64, f64, f64) {
        let c0 = self.coords(q);
        let (al, be, h) = (
            c.0.abs() + 2.0 * c0.0.abs(),
            c.1.abs() + 2.0 * c0.1.abs(),
            c.2.abs() + 2.0 * c0.2.abs(),
        );
        // A point off the plane by `h` adds `ε |h| / (|edge| sin²)`: the dual vectors'
        // error is mostly along the normal (an in-plane error of the normal, `ε / sin`,
        // tilts `b × n̂`), and is `ε / sin` relative to their size `1 / (|edge| sin)`.
        // Exact arithmetic on a fuzz case with sin = 6e-5 and |h| ~ 1 showed both
        // routes off by ~1e-8 = ε / sin²; without this term the bound was 1.4e-9.
        let off = FUZZ_COORD_ULPS * EPS * h / (self.sin * self.sin);
        (
            coord_tol(x_scale, self.la, self.sin, al) + off / self.la,
            coord_tol(x_scale, self.lb, self.sin, be) + off / self.lb,
            coord_tol(x_scale, 1.0, self.sin, h),
        )
    }

    /// Whether the frame is in the range where the predicate and the routine's
    /// degeneracy test are both meaningful (see the module docs).
    fn in_range(&self) -> bool {
        let p = self.la * self.lb;
        in_range(self.la)
            && in_range(self.lb)
            && in_range(p)
            && in_range(p * self.sin)
            && in_range(1.0 / (self.la * self.sin))
            && in_range(1.0 / (self.lb * self.sin))
    }

    /// The error bound of `w · n̂` for a unit `w`.
    fn rate_tol(&self) -> f64 {
        FUZZ_COORD_ULPS * EPS * (1.0 + 1.0 / self.sin)
    }
}

/// Input of the `parallelogram_hit` and `parallelogram_slab` targets.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct PlaneInput {
    /// Corner.
    pub p: V3,
    /// Direction of edge `a`.
    pub dir_a: DirGen,
    /// Length of edge `a`.
    pub len_a: Num,
    /// Direction of edge `b`, relative to `a`.
    pub dir_b: DirGen,
    /// Length of edge `b`.
    pub len_b: Num,
    /// The segment, relative to the frame `(a, b, n̂)`.
    pub seg: SegGen,
    /// Slab half-width.
    pub r: Num,
}

/// A parallelogram `p + α a + β b` with a segment and a slab half-width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneCase {
    /// Corner.
    pub p: DVec3,
    /// Edge `a`.
    pub a: DVec3,
    /// Edge `b`.
    pub b: DVec3,
    /// The segment.
    pub seg: SegCase,
    /// Slab half-width.
    pub r: f64,
}

impl PlaneInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> PlaneCase {
        let p = self.p.get();
        let a = self.dir_a.get(&[]) * self.len_a.abs();
        let b = self.dir_b.get(&[a]) * self.len_b.abs();
        let n = normalise(a.cross(b));
        let seg = self.seg.get(p, [a, b, n], &[a, b, n]);
        PlaneCase {
            p,
            a,
            b,
            seg,
            r: self.r.abs(),
        }
    }
}

/// `Parallelogram::new` returns `None` exactly where its documented test fails, up to
/// the band; a built frame has a unit normal orthogonal to both edges.
fn check_parallelogram_new(case: &PlaneCase) -> Option<Parallelogram> {
    let plane = Parallelogram::new(case.p, case.a, case.b);
    let finite = case.p.is_finite() && case.a.is_finite() && case.b.is_finite();
    if !finite {
        assert!(
            plane.is_none(),
            "Parallelogram::new accepted non-finite input\n{case:?}"
        );
        return None;
    }
    let f = PlaneFrame::new(case.a, case.b);
    let band = FUZZ_DEGENERACY_BAND_ULPS * EPS;
    if f.in_range() && f.sin > DEGENERACY_THRESHOLD + band {
        assert!(
            plane.is_some(),
            "Parallelogram::new refused edges with sin = {:e} > threshold\n{case:?}",
            f.sin
        );
    }
    if f.sin.is_finite()
        && f.sin < DEGENERACY_THRESHOLD - band
        && in_range(f.la)
        && in_range(f.lb)
        && in_range(f.la * f.lb)
    {
        assert!(
            plane.is_none(),
            "Parallelogram::new accepted edges with sin = {:e} < threshold\n{case:?}",
            f.sin
        );
    }
    if let Some(pl) = plane
        && f.in_range()
    {
        let n = pl.normal();
        let tol = FUZZ_COORD_ULPS * EPS * (1.0 + 1.0 / f.sin);
        assert!(
            (n.length() - 1.0).abs() <= FUZZ_COORD_ULPS * EPS
                && n.dot(f.ua).abs() <= tol
                && n.dot(f.ub).abs() <= tol
                && n.dot(f.c) > 0.0,
            "Parallelogram normal {} is not the unit a × b\n{case:?}",
            lit(n)
        );
        assert!(
            close(pl.area(), f.area, FUZZ_COORD_ULPS * EPS * f.la * f.lb),
            "Parallelogram area {:?} differs from |a × b| = {:?}\n{case:?}",
            pl.area(),
            f.area
        );
    }
    plane
}

/// Scale of the local point at `s`: `|o − p| + |s|`, at least the minimum magnitude
/// (below it products underflow and the errors are absolute, not relative).
fn x_scale(q: DVec3, s: f64) -> f64 {
    (q.length() + s.abs()).max(FUZZ_MIN_MAGNITUDE)
}

/// The independent crossing of a segment with the parallelogram's plane:
/// `(s, α(s), β(s), δs)` with `δs` the uncertainty of `s` (the height's error bound
/// over its rate).
fn plane_crossing(f: &PlaneFrame, q: DVec3, seg: &SegCase) -> Option<(f64, f64, f64, f64)> {
    let h0 = q.dot(f.c) / f.c_len;
    let rate = seg.w.dot(f.c) / f.c_len;
    let s = -h0 / rate;
    // Within its error bound of 0 the routine's rate may be exactly 0, where it
    // refuses by its documentation (a ray in the plane's direction).
    if !s.is_finite() || !(rate.abs() > f.rate_tol()) {
        return None;
    }
    let x = q + seg.w * s;
    let (al, be, h) = f.coords(x);
    let (_, _, th) = f.tols(q, x_scale(q, s), (al, be, h));
    Some((s, al, be, th / rate.abs()))
}

/// `Parallelogram::hit` of one segment: the crossing is in the segment and the
/// parallelogram and agrees with the independent solve; a miss has no independent
/// crossing deep inside. Returns the hit and its `δs`.
fn check_hit_one(
    case: &PlaneCase,
    plane: &Parallelogram,
    f: &PlaneFrame,
    sc: &SegCase,
) -> Option<(geometry::PlaneHit, f64)> {
    let seg = sc.segment()?;
    let hit = plane.hit(&seg);
    let q = sc.o - case.p;
    if let Some(h) = hit {
        assert!(
            sc.s_min <= h.s
                && h.s <= sc.s_max
                && (0.0..=1.0).contains(&h.alpha)
                && (0.0..=1.0).contains(&h.beta),
            "hit {h:?} outside the segment or the parallelogram\n{case:?}"
        );
    }
    if !(f.in_range() && segment_in_range(q, sc)) {
        return None;
    }
    let crossing = plane_crossing(f, q, sc);
    if let Some(h) = hit {
        let x = q + sc.w * h.s;
        let c = f.coords(x);
        let (ta, tb, th) = f.tols(q, x_scale(q, h.s), c);
        assert!(
            close(0.0, c.2, th),
            "hit {h:?}: the point is {:e} off the plane (bound {th:e})\n{case:?}",
            c.2
        );
        assert!(
            close(h.alpha, c.0, ta) && close(h.beta, c.1, tb),
            "hit {h:?}: independent coordinates ({:?}, {:?}) differ beyond ({ta:e}, {tb:e})\n{case:?}",
            c.0,
            c.1
        );
        let ds = crossing.map_or(f64::INFINITY, |c| c.3);
        return Some((h, ds));
    }
    if let Some((s, al, be, ds)) = crossing {
        let x = q + sc.w * s;
        // Deep inside for every crossing parameter in s ± δs: a grazing ray's crossing
        // moves by δs, and α, β with it (a fuzz case had δs = 0.6 and α = 1e-70
        // changing by 6e-67 per unit s).
        let deep_at = |t: f64| {
            let c = f.coords(q + sc.w * t);
            let (ta, tb, _) = f.tols(q, x_scale(q, t), c);
            c.0 > ta && c.0 < 1.0 - ta && c.1 > tb && c.1 < 1.0 - tb
        };
        let deep = s > sc.s_min + ds
            && s < sc.s_max - ds
            && deep_at(s)
            && deep_at(s - ds)
            && deep_at(s + ds)
            && x.is_finite();
        assert!(
            !deep,
            "hit missed the crossing s = {s:?} (±{ds:e}), α = {al:?}, β = {be:?}\n{case:?}"
        );
    }
    None
}

/// Target `parallelogram_hit`: the constructor's degeneracy test, the hit against an
/// independent solve, and the reversed segment's hit as its mirror image.
pub fn check_parallelogram_hit(case: &PlaneCase) {
    let Some(plane) = check_parallelogram_new(case) else {
        return;
    };
    let f = PlaneFrame::new(case.a, case.b);
    let forward = check_hit_one(case, &plane, &f, &case.seg);
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    let backward = check_hit_one(case, &plane, &f, &rev);
    if let (Some((h, ds)), Some((g, dg))) = (forward, backward) {
        // Both hit: the same point, up to both solves' errors and the rounding of o'.
        let q = case.seg.o - case.p;
        let x = q + case.seg.w * h.s;
        let (ta, tb, _) = f.tols(q, x_scale(q, h.s) + rev.o.length(), (h.alpha, h.beta, 0.0));
        let shift = FUZZ_COORD_ULPS * EPS * (case.seg.o.length() + rev.o.length() + case.seg.s_max);
        let ds_total = ds + dg + shift / (case.seg.w.dot(f.c) / f.c_len).abs();
        // Where the crossing parameter is uncertain by δs, the plane coordinates of the
        // two crossings may differ by up to δs times their rate, ≤ δs / (|edge| sin).
        let (ta, tb) = (
            2.0 * ta + ds_total / (f.la * f.sin),
            2.0 * tb + ds_total / (f.lb * f.sin),
        );
        assert!(
            close(case.seg.mirror(g.s), h.s, ds_total)
                && close(h.alpha, g.alpha, ta)
                && close(h.beta, g.beta, tb),
            "reversed segment's hit {g:?} is not the mirror of {h:?} (δs {ds_total:e}) at {}\n{case:?}",
            lit(x)
        );
    }
}

/// The independent membership of the local point `x` in the slab `|h| ≤ r` over the
/// parallelogram.
fn slab_member(f: &PlaneFrame, q: DVec3, w: DVec3, r: f64, s: f64) -> Member {
    let x = q + w * s;
    let c = f.coords(x);
    let (ta, tb, th) = f.tols(q, x_scale(q, s), c);
    classify(&[
        Constraint {
            value: c.0,
            lo: 0.0,
            hi: 1.0,
            tol: ta,
        },
        Constraint {
            value: c.1,
            lo: 0.0,
            hi: 1.0,
            tol: tb,
        },
        Constraint {
            value: c.2,
            lo: -r,
            hi: r,
            tol: th,
        },
    ])
}

/// An independent slab chord on the infinite line: the intersection of the three
/// coordinate intervals, each solved in `s` from the coordinate's values at `s = 0`
/// and `s = 1` (not from the routine's gradients).
fn slab_interval(f: &PlaneFrame, q: DVec3, w: DVec3, r: f64) -> (f64, f64) {
    let c0 = f.coords(q);
    let c1 = f.coords(q + w);
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    for (v0, v1, a, b) in [
        (c0.0, c1.0, 0.0, 1.0),
        (c0.1, c1.1, 0.0, 1.0),
        (c0.2, c1.2, -r, r),
    ] {
        let rate = v1 - v0;
        if rate != 0.0 {
            let (x, y) = ((a - v0) / rate, (b - v0) / rate);
            lo = lo.max(x.min(y));
            hi = hi.min(x.max(y));
        }
    }
    (lo, hi)
}

fn check_slab_one(
    case: &PlaneCase,
    plane: &Parallelogram,
    f: &PlaneFrame,
    sc: &SegCase,
    extra: &[f64],
) -> Option<Option<Chord>> {
    let seg = sc.segment()?;
    let slab = plane.slab_chord(&seg, case.r);
    // The same chord from the segment's origin as a viewpoint (a pinhole camera's).
    let viewed = plane.viewpoint(seg.origin(), case.r).slab_chord(&seg);
    if !(case.r > 0.0 && case.r.is_finite()) {
        assert!(
            slab.is_none() && viewed.is_none(),
            "slab_chord or Viewpoint::slab_chord accepted r = {:?}\n{case:?}",
            case.r
        );
        return None;
    }
    let q = sc.o - case.p;
    let judge = f.in_range() && segment_in_range(q, sc) && case.r <= FUZZ_MAX_MAGNITUDE;
    if let Some(sl) = slab
        && judge
    {
        // The foot-point coordinates it returns agree with the predicate's.
        for s in [sl.chord.s_minus, sl.chord.s_plus, sl.chord.lerp(0.5)] {
            let c = f.coords(q + sc.w * s);
            let (ta, tb, _) = f.tols(q, x_scale(q, s), c);
            assert!(
                close(sl.alpha().at(s), c.0, ta) && close(sl.beta().at(s), c.1, tb),
                "slab_chord's α(s), β(s) = ({:?}, {:?}) at s = {s:?} differ from ({:?}, {:?}) beyond ({ta:e}, {tb:e})\n{case:?}",
                sl.alpha().at(s),
                sl.beta().at(s),
                c.0,
                c.1
            );
        }
    }
    let chord = slab.map(|s| s.chord);
    let (lo, hi) = slab_interval(f, q, sc.w, case.r);
    let mut samples = interval_samples(lo.max(sc.s_min), hi.min(sc.s_max));
    samples.extend_from_slice(extra);
    check_chord(
        "slab_chord",
        case,
        sc,
        chord,
        &|s| slab_member(f, q, sc.w, case.r, s),
        &samples,
        judge,
    );
    check_chord(
        "Viewpoint::slab_chord",
        case,
        sc,
        viewed.map(|s| s.chord),
        &|s| slab_member(f, q, sc.w, case.r, s),
        &samples,
        judge,
    );
    Some(chord)
}

/// Target `parallelogram_slab`: `slab_chord` against the predicate, forward and
/// reversed, each with the other's chord as extra samples.
pub fn check_parallelogram_slab(case: &PlaneCase) {
    let Some(plane) = check_parallelogram_new(case) else {
        return;
    };
    let f = PlaneFrame::new(case.a, case.b);
    let Some(forward) = check_slab_one(case, &plane, &f, &case.seg, &[]) else {
        return;
    };
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    let back = check_slab_one(
        case,
        &plane,
        &f,
        &rev,
        &mirrored_samples(&case.seg, forward, &[]),
    );
    if let Some(back) = back {
        check_slab_one(
            case,
            &plane,
            &f,
            &case.seg,
            &mirrored_samples(&case.seg, back, &[]),
        );
    }
}

// ------------------------------------------------------------------------------------
// Parallelepiped
// ------------------------------------------------------------------------------------

/// An independent parallelepiped frame on the unit edge directions: normalised
/// determinant `D = (ê_a × ê_b)·ê_d` (the routine uses `a·(b × d)` of the raw
/// edges), coordinates by Cramer's rule, `α = x·(ê_b × ê_d) / (D |a|)` and so on.
#[derive(Clone, Copy, Debug)]
struct BoxFrame {
    cross: [DVec3; 3],
    det: f64,
    len: [f64; 3],
    d_norm: f64,
}

impl BoxFrame {
    fn new(a: DVec3, b: DVec3, d: DVec3) -> Self {
        let len = [a.length(), b.length(), d.length()];
        let (ua, ub, ud) = (a / len[0], b / len[1], d / len[2]);
        let ab = ua.cross(ub);
        let det_n = ab.dot(ud);
        BoxFrame {
            cross: [ub.cross(ud), ud.cross(ua), ab],
            det: det_n * len[0] * len[1] * len[2],
            len,
            d_norm: det_n.abs(),
        }
    }

    fn coords(&self, x: DVec3) -> [f64; 3] {
        let det_n = if self.det < 0.0 {
            -self.d_norm
        } else {
            self.d_norm
        };
        [0, 1, 2].map(|k| self.cross[k].dot(x) / det_n / self.len[k])
    }

    /// As [`PlaneFrame::tols`]: the value is `|c(s)| + 2|c(0)|`.
    fn tols(&self, q: DVec3, x_scale: f64, c: [f64; 3]) -> [f64; 3] {
        let c0 = self.coords(q);
        [0, 1, 2].map(|k| {
            coord_tol(
                x_scale,
                self.len[k],
                self.d_norm,
                c[k].abs() + 2.0 * c0[k].abs(),
            )
        })
    }

    fn in_range(&self) -> bool {
        let p = self.len[0] * self.len[1] * self.len[2];
        self.len
            .iter()
            .all(|&l| in_range(l) && in_range(1.0 / (l * self.d_norm)))
            && (0..3).all(|k| in_range(self.cross[k].length() * p / self.len[k]))
            && in_range(p)
            && in_range(p * self.d_norm)
    }

    fn member(&self, q: DVec3, w: DVec3, s: f64) -> Member {
        let c = self.coords(q + w * s);
        let t = self.tols(q, x_scale(q, s), c);
        classify(&[0, 1, 2].map(|k| Constraint {
            value: c[k],
            lo: 0.0,
            hi: 1.0,
            tol: t[k],
        }))
    }

    fn interval(&self, q: DVec3, w: DVec3) -> (f64, f64) {
        let c0 = self.coords(q);
        let c1 = self.coords(q + w);
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        for k in 0..3 {
            let rate = c1[k] - c0[k];
            if rate != 0.0 {
                let (x, y) = (-c0[k] / rate, (1.0 - c0[k]) / rate);
                lo = lo.max(x.min(y));
                hi = hi.min(x.max(y));
            }
        }
        (lo, hi)
    }
}

/// Input of the `parallelepiped_chord` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct BoxInput {
    /// Corner.
    pub p: V3,
    /// Edge directions, each relative to the previous ones.
    pub dirs: [DirGen; 3],
    /// Edge lengths.
    pub lens: [Num; 3],
    /// The segment, relative to the edges.
    pub seg: SegGen,
}

/// A parallelepiped `p + α a + β b + γ d` and a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxCase {
    /// Corner.
    pub p: DVec3,
    /// Edges `[a, b, d]`.
    pub e: [DVec3; 3],
    /// The segment.
    pub seg: SegCase,
}

impl BoxInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> BoxCase {
        let p = self.p.get();
        let a = self.dirs[0].get(&[]) * self.lens[0].abs();
        let b = self.dirs[1].get(&[a]) * self.lens[1].abs();
        let d = self.dirs[2].get(&[a, b]) * self.lens[2].abs();
        let e = [a, b, d];
        BoxCase {
            p,
            e,
            seg: self.seg.get(p, e, &e),
        }
    }
}

fn check_parallelepiped_new(case: &BoxCase) -> Option<Parallelepiped> {
    let [a, b, d] = case.e;
    let vol = Parallelepiped::new(case.p, a, b, d);
    if !(case.p.is_finite() && case.e.iter().all(|v| v.is_finite())) {
        assert!(
            vol.is_none(),
            "Parallelepiped::new accepted non-finite input\n{case:?}"
        );
        return None;
    }
    let f = BoxFrame::new(a, b, d);
    let band = FUZZ_DEGENERACY_BAND_ULPS * EPS;
    if f.in_range() && f.d_norm > DEGENERACY_THRESHOLD + band {
        assert!(
            vol.is_some(),
            "Parallelepiped::new refused edges with normalised det {:e} > threshold\n{case:?}",
            f.d_norm
        );
    }
    if f.d_norm.is_finite()
        && f.d_norm < DEGENERACY_THRESHOLD - band
        && f.len.iter().all(|&l| in_range(l))
        && in_range(f.len[0] * f.len[1] * f.len[2])
    {
        assert!(
            vol.is_none(),
            "Parallelepiped::new accepted edges with normalised det {:e} < threshold\n{case:?}",
            f.d_norm
        );
    }
    if let Some(v) = vol
        && f.in_range()
    {
        let p = f.len[0] * f.len[1] * f.len[2];
        assert!(
            close(v.volume(), f.det.abs(), FUZZ_COORD_ULPS * EPS * p),
            "Parallelepiped volume {:?} differs from |det| = {:?}\n{case:?}",
            v.volume(),
            f.det.abs()
        );
    }
    vol
}

fn check_box_one(
    case: &BoxCase,
    vol: &Parallelepiped,
    f: &BoxFrame,
    sc: &SegCase,
    extra: &[f64],
) -> Option<Option<Chord>> {
    let seg = sc.segment()?;
    let bc = vol.chord(&seg);
    let q = sc.o - case.p;
    let judge = f.in_range() && segment_in_range(q, sc);
    if let Some(bc) = bc
        && judge
    {
        for s in [bc.chord.s_minus, bc.chord.s_plus, bc.chord.lerp(0.5)] {
            let c = f.coords(q + sc.w * s);
            let t = f.tols(q, x_scale(q, s), c);
            for k in 0..3 {
                assert!(
                    close(bc.coords[k].at(s), c[k], t[k]),
                    "Parallelepiped::chord coordinate {k} = {:?} at s = {s:?} differs from {:?} beyond {:e}\n{case:?}",
                    bc.coords[k].at(s),
                    c[k],
                    t[k]
                );
            }
        }
    }
    let chord = bc.map(|b| b.chord);
    let (lo, hi) = f.interval(q, sc.w);
    let mut samples = interval_samples(lo.max(sc.s_min), hi.min(sc.s_max));
    samples.extend_from_slice(extra);
    check_chord(
        "Parallelepiped::chord",
        case,
        sc,
        chord,
        &|s| f.member(q, sc.w, s),
        &samples,
        judge,
    );
    Some(chord)
}

/// Target `parallelepiped_chord`: the constructor's degeneracy test and the chord
/// against the predicate, forward and reversed.
pub fn check_parallelepiped_chord(case: &BoxCase) {
    let Some(vol) = check_parallelepiped_new(case) else {
        return;
    };
    let [a, b, d] = case.e;
    let f = BoxFrame::new(a, b, d);
    let Some(forward) = check_box_one(case, &vol, &f, &case.seg, &[]) else {
        return;
    };
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    if let Some(back) = check_box_one(
        case,
        &vol,
        &f,
        &rev,
        &mirrored_samples(&case.seg, forward, &[]),
    ) {
        check_box_one(
            case,
            &vol,
            &f,
            &case.seg,
            &mirrored_samples(&case.seg, back, &[]),
        );
    }
}

// ------------------------------------------------------------------------------------
// Ball
// ------------------------------------------------------------------------------------

/// Input of the `ball_chord` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct BallInput {
    /// Centre.
    pub centre: V3,
    /// Radius.
    pub r: Num,
    /// The segment, in units of `r` around the centre.
    pub seg: SegGen,
}

/// A ball and a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallCase {
    /// Centre.
    pub centre: DVec3,
    /// Radius (passed as is: may be negative, zero, non-finite).
    pub r: f64,
    /// The segment.
    pub seg: SegCase,
}

impl BallInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> BallCase {
        let centre = self.centre.get();
        let r = self.r.get();
        let u = r.abs();
        let axes = [DVec3::X * u, DVec3::Y * u, DVec3::Z * u];
        BallCase {
            centre,
            r,
            seg: self.seg.get(centre, axes, &[DVec3::X, DVec3::Y, DVec3::Z]),
        }
    }
}

/// `|v|`, scaled by its largest component so the squares neither underflow nor
/// overflow. (Scaling by the radius instead overflowed for a point 1e136 from a
/// cylinder of radius 1e-96, a check bug the fuzzer found.)
fn scaled_length(v: DVec3) -> f64 {
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        (v / m).length() * m
    } else {
        v.length()
    }
}

/// The independent ball predicate: `|x − c| ≤ r`, with error bound
/// `K ε (|o − c| + |s| + r)` (the distance of a point of that size, and the routine's
/// endpoint error: see the derivation at [`cylinder_member`]).
fn ball_member(q: DVec3, w: DVec3, r: f64, s: f64) -> Member {
    let d = scaled_length(q + w * s);
    // `ball_chord` projects with `q·w`, assuming a unit `w`: its ends move by
    // `|w·w − 1| · X` for a direction unit only to that.
    let unit_err = (w.length_squared() - 1.0).abs();
    classify(&[Constraint {
        value: d,
        lo: f64::NEG_INFINITY,
        hi: r,
        tol: FUZZ_COORD_ULPS * EPS * (x_scale(q, s) + r) + unit_err * x_scale(q, s),
    }])
}

fn check_ball_one(case: &BallCase, sc: &SegCase, extra: &[f64]) -> Option<Option<Chord>> {
    let seg = sc.segment()?;
    judge_ball_chord(case, sc, ball_chord(&seg, case.centre, case.r), extra)
}

/// The ball check applied to a given `chord` (the routine's, or a deliberately wrong
/// one: `tests/fuzz_replay.rs` shows the check rejects those).
pub fn judge_ball_chord(
    case: &BallCase,
    sc: &SegCase,
    chord: Option<Chord>,
    extra: &[f64],
) -> Option<Option<Chord>> {
    if !(case.centre.is_finite() && case.r > 0.0 && case.r.is_finite()) {
        assert!(
            chord.is_none(),
            "ball_chord accepted invalid input\n{case:?}"
        );
        return None;
    }
    let q = sc.o - case.centre;
    // Independent chord: the nearest point of the line, and the half-length from the
    // scaled form r √((1 − p/r)(1 + p/r)), which neither overflows nor underflows.
    let mid = -q.dot(sc.w);
    let p = (q + sc.w * mid).length() / case.r;
    let half = case.r * ((1.0 - p) * (1.0 + p)).max(0.0).sqrt();
    let mut samples = vec![mid];
    if p <= 1.0 {
        samples.extend(interval_samples(
            (mid - half).max(sc.s_min),
            (mid + half).min(sc.s_max),
        ));
    }
    samples.extend_from_slice(extra);
    check_chord(
        "ball_chord",
        case,
        sc,
        chord,
        &|s| ball_member(q, sc.w, case.r, s),
        &samples,
        in_range(case.r) && segment_in_range(q, sc),
    );
    Some(chord)
}

/// Target `ball_chord`: the chord against `|x − c| ≤ r`, forward and reversed.
pub fn check_ball_chord(case: &BallCase) {
    let Some(forward) = check_ball_one(case, &case.seg, &[]) else {
        return;
    };
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    if let Some(back) = check_ball_one(case, &rev, &mirrored_samples(&case.seg, forward, &[])) {
        check_ball_one(case, &case.seg, &mirrored_samples(&case.seg, back, &[]));
    }
}

// ------------------------------------------------------------------------------------
// Cylinder
// ------------------------------------------------------------------------------------

/// Input of the `cylinder_chord` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct CylinderInput {
    /// Beam origin.
    pub origin: V3,
    /// Beam direction.
    pub w: DirGen,
    /// Beam length.
    pub length: Num,
    /// Radius.
    pub r: Num,
    /// The segment, relative to the beam (axes `L w`, `r u1`, `r u2`).
    pub seg: SegGen,
}

/// A finite cylinder around a beam, and a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderCase {
    /// Beam origin.
    pub origin: DVec3,
    /// Unit beam direction.
    pub w: DVec3,
    /// Beam length (as is).
    pub length: f64,
    /// Radius (as is).
    pub r: f64,
    /// The segment.
    pub seg: SegCase,
}

impl CylinderInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> CylinderCase {
        let origin = self.origin.get();
        let w = self.w.get(&[]);
        let length = self.length.get();
        let r = self.r.get();
        let (u1, u2) = if w.is_finite() && w.length_squared() > 0.5 {
            geometry::orthonormal_basis(w)
        } else {
            (DVec3::Y, DVec3::Z)
        };
        let axes = [w * length.abs(), u1 * r.abs(), u2 * r.abs()];
        CylinderCase {
            origin,
            w,
            length,
            r,
            seg: self.seg.get(origin, axes, &[w, u1, u2]),
        }
    }
}

/// The independent cylinder predicate: axial `t = x·w ∈ [0, L]` and radial
/// `|x − t w| ≤ r`.
///
/// Error bounds: `t` is one dot product of a point of size `X = |o − x_b| + |s|`,
/// `K ε X`. The radius errs by `K ε (X + r)` *without* a `1/sin` factor for nearly
/// axial rays: the routine solves the radial quadratic of its own computed `w⊥`
/// consistently, and with the vertex `s_c` off by `δ` the endpoint's squared radius
/// is `r² + 2 a δ h`, `a δ h ≤ ε |q⊥| r` (`h` the half-length), so the radius at the
/// computed endpoint errs by `ε |q⊥|`; the model `w⊥` itself errs by `ε`, moving a
/// point at `s` by `ε |s|`. The ball is the special case `w⊥ = w_c`.
fn cylinder_member(c: &CylinderCase, q: DVec3, w_c: DVec3, s: f64) -> Member {
    let x = q + w_c * s;
    let t = x.dot(c.w);
    let radial = scaled_length(x - c.w * t);
    let xs = x_scale(q, s);
    classify(&[
        Constraint {
            value: t,
            lo: 0.0,
            hi: c.length,
            tol: FUZZ_COORD_ULPS * EPS * (xs + c.length),
        },
        Constraint {
            value: radial,
            lo: f64::NEG_INFINITY,
            hi: c.r,
            tol: FUZZ_COORD_ULPS * EPS * (xs + c.r),
        },
    ])
}

/// An independent cylinder chord on the line, by the textbook quadratic
/// `A s² + 2B s + C = 0` of `|x⊥|² = r²` (only to place samples: it cancels for
/// grazing rays, which the predicate, not this, judges).
fn cylinder_interval(c: &CylinderCase, q: DVec3, w_c: DVec3) -> (f64, f64) {
    let cos = w_c.dot(c.w);
    let aa = 1.0 - cos * cos;
    let qa = q.dot(c.w);
    let bb = q.dot(w_c) - qa * cos;
    let cc = q.dot(q) - qa * qa - c.r * c.r;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    if aa > 0.0 {
        let disc = bb * bb - aa * cc;
        if disc < 0.0 {
            return (1.0, 0.0);
        }
        let root = disc.sqrt();
        lo = (-bb - root) / aa;
        hi = (-bb + root) / aa;
    }
    if cos != 0.0 {
        let (x, y) = (-qa / cos, (c.length - qa) / cos);
        lo = lo.max(x.min(y));
        hi = hi.min(x.max(y));
    }
    (lo, hi)
}

fn check_cylinder_one(case: &CylinderCase, sc: &SegCase, extra: &[f64]) -> Option<Option<Chord>> {
    let seg = sc.segment()?;
    let chord = cylinder_chord(&seg, case.origin, case.w, case.length, case.r);
    let valid = case.origin.is_finite()
        && case.w.is_finite()
        && (case.w.length_squared() - 1.0).abs() <= 1e-9
        && case.length >= 0.0
        && case.length.is_finite()
        && case.r > 0.0
        && case.r.is_finite();
    if !valid {
        assert!(
            chord.is_none(),
            "cylinder_chord accepted invalid input\n{case:?}"
        );
        return None;
    }
    let q = sc.o - case.origin;
    let (lo, hi) = cylinder_interval(case, q, sc.w);
    let mut samples = interval_samples(lo.max(sc.s_min), hi.min(sc.s_max));
    // The point of the line nearest the axis.
    let cos = sc.w.dot(case.w);
    let aa = 1.0 - cos * cos;
    if aa > 0.0 {
        samples.push(-(q.dot(sc.w) - q.dot(case.w) * cos) / aa);
    }
    samples.extend_from_slice(extra);
    check_chord(
        "cylinder_chord",
        case,
        sc,
        chord,
        &|s| cylinder_member(case, q, sc.w, s),
        &samples,
        in_range(case.r) && case.length <= FUZZ_MAX_MAGNITUDE && segment_in_range(q, sc),
    );
    Some(chord)
}

/// Target `cylinder_chord`: the chord against the axial and radial predicate, forward
/// and reversed.
pub fn check_cylinder_chord(case: &CylinderCase) {
    let Some(forward) = check_cylinder_one(case, &case.seg, &[]) else {
        return;
    };
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    if let Some(back) = check_cylinder_one(case, &rev, &mirrored_samples(&case.seg, forward, &[])) {
        check_cylinder_one(case, &case.seg, &mirrored_samples(&case.seg, back, &[]));
    }
}

// ------------------------------------------------------------------------------------
// Closest approach of two lines
// ------------------------------------------------------------------------------------

/// Input of the `closest_approach` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct ApproachInput {
    /// The segment (free frame).
    pub seg: SegGen,
    /// Beam origin, relative to the segment's origin and direction.
    pub x_b: PointGen,
    /// Beam direction, relative to the segment's.
    pub w_b: DirGen,
}

/// A segment and a beam line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproachCase {
    /// The segment.
    pub seg: SegCase,
    /// Beam origin.
    pub x_b: DVec3,
    /// Beam direction.
    pub w_b: DVec3,
}

impl ApproachInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> ApproachCase {
        let seg = self
            .seg
            .get(DVec3::ZERO, [DVec3::X, DVec3::Y, DVec3::Z], &[DVec3::X]);
        let w_b = self.w_b.get(&[seg.w, DVec3::X]);
        let (u1, u2) = if seg.w.is_finite() && seg.w.length_squared() > 0.5 {
            geometry::orthonormal_basis(seg.w)
        } else {
            (DVec3::Y, DVec3::Z)
        };
        let x_b = self.x_b.get(seg.o, [seg.w, u1, u2], w_b);
        ApproachCase { seg, x_b, w_b }
    }
}

/// The approach of one segment: `None` exactly for parallel lines (up to the band),
/// else a difference vector orthogonal to both lines whose length is the distance.
/// Returns `(approach, tolerance)`.
fn check_approach_one(case: &ApproachCase, sc: &SegCase) -> Option<(geometry::Approach, f64)> {
    let seg = sc.segment()?;
    let a = closest_approach(&seg, case.x_b, case.w_b);
    let valid = case.x_b.is_finite()
        && case.w_b.is_finite()
        && (case.w_b.length_squared() - 1.0).abs() <= 1e-9;
    if !valid {
        assert!(
            a.is_none(),
            "closest_approach accepted invalid input\n{case:?}"
        );
        return None;
    }
    // sin θ by the half-angle route |w_c − w_b| |w_c + w_b| / 2, not a cross product.
    // (The half-angle identity holds for unit vectors: normalise first.)
    let (wc, wb) = (sc.w.normalize(), case.w_b.normalize());
    let sin = 0.5 * (wc - wb).length() * (wc + wb).length();
    let band = FUZZ_DEGENERACY_BAND_ULPS * EPS;
    // The routine's `|w_c × w_b|` is the sine times `|w_c| |w_b|`.
    let stretch = sc.unit_err() + (case.w_b.length_squared() - 1.0).abs();
    if sin > DEGENERACY_THRESHOLD + band {
        assert!(
            a.is_some(),
            "closest_approach refused lines with sin θ = {sin:e}\n{case:?}"
        );
    }
    if sin < DEGENERACY_THRESHOLD - band {
        assert!(
            a.is_none(),
            "closest_approach accepted lines with sin θ = {sin:e}\n{case:?}"
        );
    }
    let a = a?;
    let q = case.x_b - sc.o;
    if !segment_in_range(q, sc) {
        return None;
    }
    assert!(
        a.distance.is_finite() && a.distance >= 0.0 && a.s.is_finite() && a.t.is_finite(),
        "closest_approach returned non-finite or negative values {a:?}\n{case:?}"
    );
    assert!(
        close(a.sin_theta, sin, band + stretch * sin),
        "closest_approach sin θ {:?} differs from {sin:?}\n{case:?}",
        a.sin_theta
    );
    // The difference of the two closest points, in the segment's frame.
    let diff = sc.w * a.s - (q + case.w_b * a.t);
    let tol = FUZZ_COORD_ULPS
        * EPS
        * (q.length() + a.s.abs() + a.t.abs()).max(FUZZ_MIN_MAGNITUDE)
        * (1.0 + 1.0 / sin);
    assert!(
        close(diff.dot(sc.w), 0.0, tol)
            && close(diff.dot(case.w_b), 0.0, tol)
            && close(scaled_length(diff), a.distance, tol),
        "closest_approach {a:?}: difference {} not orthogonal to both lines or not of length distance (bound {tol:e})\n{case:?}",
        lit(diff)
    );
    Some((a, tol))
}

/// Target `closest_approach`: the result against orthogonality, and the reversed
/// segment giving the same distance and beam parameter and the mirrored `s`.
pub fn check_closest_approach(case: &ApproachCase) {
    let Some((a, tol)) = check_approach_one(case, &case.seg) else {
        return;
    };
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    let Some((b, tol_b)) = check_approach_one(case, &rev) else {
        return;
    };
    let shift = FUZZ_COORD_ULPS * EPS * (case.seg.o.length() + rev.o.length()) / a.sin_theta;
    let t = tol + tol_b + shift;
    assert!(
        close(a.distance, b.distance, t)
            && close(case.seg.mirror(b.s), a.s, t)
            && close(a.t, b.t, t),
        "reversed segment's approach {b:?} is not the mirror of {a:?} (bound {t:e})\n{case:?}"
    );
}

// ------------------------------------------------------------------------------------
// Point–segment distance
// ------------------------------------------------------------------------------------

/// Input of the `point_segment_distance` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct PointDistInput {
    /// The segment.
    pub seg: SegGen,
    /// The point, relative to the segment's origin and direction.
    pub x: PointGen,
}

/// A segment and a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointDistCase {
    /// The segment.
    pub seg: SegCase,
    /// The point.
    pub x: DVec3,
}

impl PointDistInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> PointDistCase {
        let seg = self
            .seg
            .get(DVec3::ZERO, [DVec3::X, DVec3::Y, DVec3::Z], &[DVec3::X]);
        let (u1, u2) = if seg.w.is_finite() && seg.w.length_squared() > 0.5 {
            geometry::orthonormal_basis(seg.w)
        } else {
            (DVec3::Y, DVec3::Z)
        };
        let x = self.x.get(seg.o, [seg.w, u1, u2], -seg.w);
        PointDistCase { seg, x }
    }
}

fn check_point_one(case: &PointDistCase, sc: &SegCase) -> Option<(f64, f64, f64)> {
    let seg = sc.segment()?;
    let r = point_segment_distance(&seg, case.x);
    if !case.x.is_finite() {
        assert!(
            r.is_none(),
            "point_segment_distance accepted a non-finite point\n{case:?}"
        );
        return None;
    }
    let q = case.x - sc.o;
    let judge = segment_in_range(q, sc);
    if judge {
        assert!(
            r.is_some(),
            "point_segment_distance refused a finite case\n{case:?}"
        );
    }
    let (d, s) = r?;
    assert!(
        d.is_finite() && d >= 0.0 && sc.s_min <= s && s <= sc.s_max,
        "point_segment_distance returned ({d:?}, {s:?}) outside its range\n{case:?}"
    );
    if !judge {
        return None;
    }
    // The routine forms the distance with `length()`, whose squares underflow below
    // ~1e-154: distances below the minimum magnitude are not judged (absolute floor).
    // The routine projects with `q·w`: for a direction unit only to `|w·w − 1|` the
    // parameter and the gradient below err by that times `|q|`.
    let tol = FUZZ_COORD_ULPS * EPS * x_scale(q, s)
        + FUZZ_MIN_MAGNITUDE
        + 2.0 * sc.unit_err() * (q.length() + s.abs());
    let at = |t: f64| scaled_length(q - sc.w * t);
    assert!(
        close(d, at(s), tol),
        "point_segment_distance: distance {d:?} is not |x − y(s)| = {:?}\n{case:?}",
        at(s)
    );
    // Brute force: no sample of the segment is nearer than the answer.
    for i in 0..=32 {
        let t = (sc.s_min + (sc.s_max - sc.s_min) * f64::from(i) / 32.0).clamp(sc.s_min, sc.s_max);
        let tol_t = FUZZ_COORD_ULPS * EPS * (x_scale(q, s) + t.abs()) + tol;
        assert!(
            !(d > at(t) + tol_t),
            "point_segment_distance {d:?} at s = {s:?} exceeds the distance {:?} at s = {t:?}\n{case:?}",
            at(t)
        );
    }
    // Optimality: the residual is orthogonal at an interior answer, points outward at
    // a clamped one.
    let g = (q - sc.w * s).dot(sc.w);
    let ok = if s > sc.s_min && s < sc.s_max {
        g.abs() <= tol
    } else if s == sc.s_min && s == sc.s_max {
        true
    } else if s == sc.s_min {
        g <= tol
    } else {
        g >= -tol
    };
    assert!(
        ok,
        "point_segment_distance: s = {s:?} is not the nearest parameter (gradient {g:e})\n{case:?}"
    );
    Some((d, s, tol))
}

/// Target `point_segment_distance`: the answer against brute-force sampling and
/// optimality; the reversed segment gives the same distance at the mirrored `s`.
pub fn check_point_segment_distance(case: &PointDistCase) {
    let Some((d, s, tol)) = check_point_one(case, &case.seg) else {
        return;
    };
    let Some(rev) = case.seg.reversed() else {
        return;
    };
    let Some((d2, s2, tol2)) = check_point_one(case, &rev) else {
        return;
    };
    let shift = FUZZ_COORD_ULPS * EPS * (case.seg.o.length() + rev.o.length() + case.seg.s_max);
    assert!(
        close(d, d2, tol + tol2 + shift),
        "reversed segment's distance {d2:?} (s = {s2:?}) differs from {d:?} (s = {s:?})\n{case:?}"
    );
    // The parameter itself is ill-conditioned (a point nearly abeam a long segment
    // moves its foot a long way for a small change); only the distance is compared.
}

// ------------------------------------------------------------------------------------
// Estimators: shared pieces
// ------------------------------------------------------------------------------------

use photon_kernels::control_variate::ChordSampling;
use photon_kernels::estimator::{
    self as est, Contribution, Edge, Medium, PhotonBeam, PhotonPlane, PhotonPoint, PhotonVolume,
};
use photon_kernels::kernel::Kernel;
use photon_kernels::phase::{HenyeyGreenstein, Isotropic};
use std::cell::RefCell;
use tolerance::{FUZZ_FACTOR_MAGNITUDE, FUZZ_VALUE_MAX_REL, FUZZ_VALUE_ULPS};

/// `1 / (4π)`, written out here rather than taken from the crate.
const ISO: f64 = 0.25 / std::f64::consts::PI;

/// A medium: coefficients and, if `hg` is given and valid, a Henyey–Greenstein phase.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct MediumGen {
    /// `σ_s` (passed as is).
    pub sigma_s: Num,
    /// `σ_a` (passed as is).
    pub sigma_a: Num,
    /// The HG mean cosine, `None` for isotropic.
    pub hg: Option<Num>,
}

/// A medium as plain numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MediumCase {
    /// `σ_s`
    pub sigma_s: f64,
    /// `σ_a`
    pub sigma_a: f64,
    /// HG `g`, or `None` for isotropic.
    pub g: Option<f64>,
}

impl MediumGen {
    /// The concrete medium.
    #[must_use]
    pub fn case(&self) -> MediumCase {
        MediumCase {
            sigma_s: self.sigma_s.get(),
            sigma_a: self.sigma_a.get(),
            g: self.hg.map(Num::get),
        }
    }
}

/// A visibility answer pattern: bit `i mod 64` of `mask` answers the `i`-th query.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub enum VisGen {
    /// Everything visible.
    All,
    /// Nothing visible.
    Nothing,
    /// By bit pattern.
    Mask(u64),
}

impl VisGen {
    fn answer(self, i: usize) -> bool {
        match self {
            VisGen::All => true,
            VisGen::Nothing => false,
            VisGen::Mask(m) => m >> (i % 64) & 1 == 1,
        }
    }
}

/// A uniform number: mostly valid, sometimes anything.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub enum UGen {
    /// `k / 65536`.
    Frac(u16),
    /// Any value (may be outside `[0, 1)`).
    Any(Num),
}

impl UGen {
    fn get(self) -> f64 {
        match self {
            UGen::Frac(k) => f64::from(k) / 65536.0,
            UGen::Any(n) => n.get(),
        }
    }
}

/// One photon edge.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct EdgeGen {
    /// Direction, relative to the previous edges.
    pub dir: DirGen,
    /// Length (passed as is).
    pub length: Num,
    /// Decay `k`; `None` for a short edge.
    pub decay: Option<Num>,
}

impl EdgeGen {
    fn get(self, refs: &[DVec3]) -> Edge {
        Edge {
            dir: self.dir.get(refs),
            length: self.length.get(),
            decay: self.decay.map_or(0.0, Num::get),
        }
    }
}

/// Calls the estimator with the medium's phase function, or returns `None` for an
/// invalid medium after checking `Medium::new` refused it by its documentation.
fn with_medium<R>(
    m: &MediumCase,
    iso: impl FnOnce(&Medium<Isotropic>) -> R,
    hg: impl FnOnce(&Medium<HenyeyGreenstein>) -> R,
) -> Option<(R, bool)> {
    let valid = m.sigma_s >= 0.0 && m.sigma_a >= 0.0 && (m.sigma_s + m.sigma_a).is_finite();
    match m.g.and_then(HenyeyGreenstein::new) {
        None => {
            let med = Medium::new(m.sigma_s, m.sigma_a, Isotropic);
            assert_eq!(med.is_some(), valid, "Medium::new acceptance: {m:?}");
            Some((iso(&med?), true))
        }
        Some(p) => {
            let med = Medium::new(m.sigma_s, m.sigma_a, p);
            assert_eq!(med.is_some(), valid, "Medium::new acceptance: {m:?}");
            Some((hg(&med?), false))
        }
    }
}

/// Totality of a contribution: finite value, non-negative where `non_negative`,
/// chord inside the segment.
fn check_contribution<C: Debug>(
    what: &str,
    case: &C,
    c: &Contribution,
    seg: &SegCase,
    non_negative: bool,
    judge: bool,
) {
    assert!(
        c.value.is_finite() && (!non_negative || c.value >= 0.0),
        "{what}: value {:?} is not finite{}\n{case:?}",
        c.value,
        if non_negative {
            " and non-negative"
        } else {
            ""
        }
    );
    assert!(
        c.chord.s_minus.is_finite()
            && seg.s_min <= c.chord.s_minus
            && c.chord.s_minus <= c.chord.s_plus
            && c.chord.s_plus <= seg.s_max,
        "{what}: chord {:?} is not inside the segment\n{case:?}",
        c.chord
    );
    // The Jacobian only in range: the routines form it from squared edge lengths,
    // which underflow for edges below ~1e-154 (then it is +∞ and the value 0).
    assert!(
        !judge || (c.jacobian.is_finite() && c.jacobian > 0.0),
        "{what}: Jacobian {:?} not finite and positive\n{case:?}",
        c.jacobian
    );
}

/// `|got − want| ≤ rel · |want|` (+ the smallest normal, for underflowed values), or
/// `want` is too large to judge (overflow: the routine may return `None` or anything
/// finite there).
/// Whether every factor of a value is zero or within [`tolerance::FUZZ_FACTOR_MAGNITUDE`]
/// of 1, so that no product of a few of them under- or overflows in either route; the
/// value checks apply only then (the order of multiplication is the routine's choice:
/// `K3 · ∫Tr` of a ball of radius 1e42 over a chord of 1e-202 underflows before `Φ =
/// 4e291` multiplies it back, a fuzz case that is no renderer's).
fn factors_ok(factors: &[f64]) -> bool {
    factors.iter().all(|&f| {
        f == 0.0 || (f.abs() >= 1.0 / FUZZ_FACTOR_MAGNITUDE && f.abs() <= FUZZ_FACTOR_MAGNITUDE)
    })
}

fn value_close(got: f64, want: f64, rel: f64) -> bool {
    value_close_abs(got, want, rel, f64::MIN_POSITIVE)
}

/// [`value_close`] with an absolute allowance `abs` beside the relative one.
fn value_close_abs(got: f64, want: f64, rel: f64, abs: f64) -> bool {
    // Beyond this the exponent is uncertain by more than the value's own scale (a
    // decay of 1e83 times a coordinate error of 1e-16 moves `exp` by e^{1e67}): the
    // value is ill-conditioned and only its finiteness is asserted.
    if !(want.abs() < FUZZ_MAX_MAGNITUDE) || !(rel <= FUZZ_VALUE_MAX_REL) {
        return got.is_finite();
    }
    got.is_finite() && !((got - want).abs() > rel * want.abs() + abs)
}

/// The naive chord estimate `Δ/N Σ T(s_i)` over the visible samples' exponents
/// `E(s_i)` (`T = e^{−E}`), times `prefactor`, and the absolute error it may carry
/// beside the relative one. The crate, like this sum, forms each term before the
/// prefactor multiplies it (as it documents): a term whose exponent exceeds 708 is
/// subnormal and rounded to its absolute resolution, 2^-1074, once in `exp` here and
/// there, and once per later product or quotient of the crate's that stays subnormal
/// (`Δ ·`, `/ N`), each then scaled by the factors after it.
fn naive_estimate(
    exponents: impl Iterator<Item = f64>,
    prefactor: f64,
    length: f64,
    n: usize,
) -> (f64, f64) {
    let (mut sum, mut terms) = (0.0, 0.0);
    for e in exponents {
        sum += (-e).exp();
        terms += 1.0;
    }
    let n = n as f64;
    let value = sum * prefactor * length / n;
    let subnormal = f64::from_bits(1) * prefactor * (terms + 2.0 + terms * length / n);
    (value, subnormal + f64::MIN_POSITIVE)
}

/// `∫_{s0}^{s1} exp(−E(s)) ds` for an affine `E` with `E(s0) = e0`, `E(s1) = e1`,
/// written independently of the crate: `Δ e^{−(e0+e1)/2} sinh(x/2)/(x/2)`,
/// `x = e1 − e0`, with the Taylor series of `sinh(y)/y` for `|y| < 1/4` (12 terms,
/// remainder below ε) and the exponential difference otherwise (a relative error of a
/// few ε when `|x| ≥ 1/2`).
fn exp_affine_integral(e0: f64, e1: f64, s0: f64, s1: f64) -> f64 {
    let delta = s1 - s0;
    let x = e1 - e0;
    let y = 0.5 * x;
    if y.abs() < 0.25 {
        let mut term = 1.0;
        let mut sum = 1.0;
        for k in 1..12 {
            term *= y * y / f64::from((2 * k) * (2 * k + 1));
            sum += term;
        }
        delta * (-(0.5 * (e0 + e1))).exp() * sum
    } else {
        // Factor out the larger of the two exponentials.
        let lo = e0.min(e1);
        delta * (-lo).exp() * (1.0 - (-(x.abs())).exp()) / x.abs()
    }
}

/// The candidate ends `(s, error, source)` within error of the chosen end `end`: their
/// largest error, and whether all of them come from the end's own source (constraint).
fn contenders<T: PartialEq>(cands: &[(f64, f64, T)], end: &(f64, f64, T)) -> (f64, bool) {
    let near: Vec<_> = cands
        .iter()
        .filter(|c| (c.0 - end.0).abs() <= c.1 + end.1)
        .collect();
    let err = near.iter().map(|c| c.1).fold(0.0, f64::max);
    (err, near.iter().all(|c| c.2 == end.2))
}

/// The relative error bound of a value whose exponent is `sum of |terms|` and which
/// carries `extra` relative error from its Jacobian: `K ε (1 + Σ|terms|) + extra`.
fn value_rel(exponent_terms: f64, extra: f64) -> f64 {
    FUZZ_VALUE_ULPS * EPS * (1.0 + exponent_terms) + extra
}

/// One constraint `lo ≤ a + rate · σ ≤ hi` of a chord in a local parameter `σ`: the
/// coordinate `a` at `σ = 0` with absolute error `a_err`, its rate with absolute error
/// `rate_err`.
#[derive(Clone, Copy, Debug)]
pub struct LocalConstraint {
    /// The coordinate at `σ = 0`.
    pub a: f64,
    /// Its absolute error bound.
    pub a_err: f64,
    /// Its rate along the segment.
    pub rate: f64,
    /// The rate's absolute error bound.
    pub rate_err: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// The check's own chord in `σ = s − s_c` (see [`local_chord_ref`]).
#[derive(Clone, Copy, Debug)]
pub struct LocalRef {
    /// The chord `[lo, hi]` in `σ` (`hi ≥ lo`; `hi = lo` if the constraints are
    /// disjoint).
    pub lo: f64,
    /// Its upper end.
    pub hi: f64,
    /// Error bound of the length `hi − lo` (`∞` where it is not determined).
    pub len_err: f64,
    /// Error bound of the position of either end.
    pub pos_err: f64,
    /// The finest length that ends computed from a coordinate at a rounded point can
    /// carry (`2 ε a_err/|rate|` of the constraint giving both ends; 0 where `len_err`
    /// already exceeds it). Not an error of the problem: `len_err` can be far smaller
    /// where this reference happened to evaluate the coordinate near its faces.
    pub resolution: f64,
    /// A nearly parallel constraint is within error of its bound on the chord: the
    /// true chord is some sub-interval of `[lo, hi]` (a constraint only shrinks it),
    /// so a value over it is only bounded above.
    pub partial: bool,
}

impl LocalRef {
    /// `hi − lo`.
    #[must_use]
    pub fn length(&self) -> f64 {
        self.hi - self.lo
    }

    fn lerp(&self, u: f64) -> f64 {
        self.lo + (self.hi - self.lo) * u
    }
}

/// The chord of the segment through the constraints, in the local parameter
/// `σ = s − s_c` about a point `s_c` near it, written independently of the crate's
/// `LocalChord`, with an error bound for its **length** derived from the chord's
/// conditioning.
///
/// Why local: a chord at `s ≈ 71` of length 1e-14, or at `s ≈ 49` of length 4e-68,
/// has global ends `s±` that are the local ends rounded to the ulp of `s`, so
/// `s+ − s−` is off by up to `ε (|s−| + |s+|)` — all of the length. The crate's
/// kernels integrate over the local span; the reference must be as resolved.
///
/// The bound. A face crossing of constraint `k` is `σ = (bound − a)/rate`; `a` errs by
/// `a_err` (the rounding of the point `q + w s_c` and of the dual vectors, i.e. the
/// coordinate tolerance of the predicate at `s_c`), `rate` by `ρ = rate_err/|rate|`
/// relative, so the crossing errs by `a_err/|rate| + 2ρ|σ|` (`ρ < 1/2`; for larger `ρ`
/// it is undetermined) plus a few ε of `|σ|`. A segment end `s_min − s_c` is one
/// rounding. Then:
///
/// - both ends are the two faces of one constraint, and no other candidate end is
///   within error of either: the shared `a` cancels, the length `(hi − lo)/|rate|`
///   errs only by `2ρ` relative plus the rounding of `hi − a` and `lo − a` (the slab
///   of Q-B1D: `2r/|w·n̂|` whatever `s`). That is the problem's conditioning, not
///   what a routine can represent: see `resolution` below;
/// - otherwise the length errs by the sum of its ends' errors, each end's error being
///   the largest among the candidates within error of it (the max/min picking the end
///   is 1-Lipschitz, so a near tie can only pass that error on). A face crossing
///   against a segment end or another pair's face is then uncertain by the position's
///   rounding over the rate, `ε X / |rate|`: a chord of the size of that uncertainty
///   (a segment running along an edge of the box) has an undetermined length, and no
///   value is compared there.
///
/// A constraint whose rate is within `2 rate_err` of 0 binds nowhere on the chord of
/// the others if `a` is inside by more than `a_err + (|rate| + rate_err) max|σ|`
/// there; else (in the band: a segment through a corner, along an edge, on a face)
/// a tilt by the rate's error may move its crossing anywhere along the chord, and the
/// true chord is only known to lie inside the others' (`partial`: the value is then
/// bounded above only).
#[must_use]
pub fn local_chord_ref(seg: &SegCase, s_c: f64, cons: &[LocalConstraint]) -> LocalRef {
    const NONE: usize = usize::MAX;
    let k_eps = FUZZ_COORD_ULPS * EPS;
    let undetermined = LocalRef {
        lo: 0.0,
        hi: 0.0,
        len_err: f64::INFINITY,
        pos_err: f64::INFINITY,
        resolution: f64::INFINITY,
        partial: true,
    };
    // (σ, error, constraint index) of every candidate lower and upper end.
    let (first, last) = (seg.s_min - s_c, seg.s_max - s_c);
    let mut lower = vec![(first, k_eps * first.abs(), NONE)];
    let mut upper = vec![(last, k_eps * last.abs(), NONE)];
    // How far from `σ = 0` the nearly parallel constraints certainly hold.
    let mut reach = f64::INFINITY;
    for (k, c) in cons.iter().enumerate() {
        let rho = c.rate_err / c.rate.abs();
        if !(rho < 0.5) {
            // The true rate may be 0 or of either sign, `|rate| + rate_err` at most:
            // the faces are crossed at `|σ| ≥ (margin − a_err)/(|rate| + rate_err)` if
            // at all; checked against the chord of the other constraints below.
            let margin = (c.a - c.lo).min(c.hi - c.a) - c.a_err;
            if margin > 0.0 {
                reach = reach.min(margin / (c.rate.abs() + c.rate_err));
            } else if c.lo - c.a_err <= c.a && c.a <= c.hi + c.a_err {
                // In the band: it may cut the chord anywhere, or not at all.
                reach = 0.0;
            } else {
                return undetermined;
            }
            continue;
        }
        let inv = 1.0 / c.rate;
        let (x, y) = ((c.lo - c.a) * inv, (c.hi - c.a) * inv);
        let err = |s: f64| c.a_err * inv.abs() + (2.0 * rho + k_eps) * s.abs();
        let (l, u) = if x <= y { (x, y) } else { (y, x) };
        lower.push((l, err(l), k));
        upper.push((u, err(u), k));
    }
    let pick = |cands: &[(f64, f64, usize)], better: fn(f64, f64) -> bool| {
        let mut best = cands[0];
        for &c in &cands[1..] {
            if better(c.0, best.0) {
                best = c;
            }
        }
        best
    };
    let lo = pick(&lower, |a, b| a > b);
    let hi = pick(&upper, |a, b| a < b);
    let partial = !(reach > (lo.0.abs() + lo.1).max(hi.0.abs() + hi.1));
    // The candidates within error of an end: their largest error, and whether the
    // end's constraint is the only one among them.
    let (e_lo, lo_alone) = contenders(&lower, &lo);
    let (e_hi, hi_alone) = contenders(&upper, &hi);
    let len = (hi.0 - lo.0).max(0.0);
    let (len_err, resolution) = if lo.2 != NONE && lo.2 == hi.2 && lo_alone && hi_alone {
        let c = cons[lo.2];
        let inv = 1.0 / c.rate.abs();
        // The resolution: both ends `(lo − a)/rate`, `(hi − a)/rate` come from one
        // coordinate `a` at a rounded point of the segment, and at any f64 point near
        // the chord `a` is off by up to `a_err` (the point's rounding through the
        // frame), so the ends round to `ε a_err/|rate|` each, whatever the reference:
        // the length's relative resolution is `2 ε a_err/(hi − lo)`, `a_err` counted
        // in widths of the pair. `slab_chord` documents the same limit for its slab,
        // `ε δ / r`. (This reference may do better by luck: at its `s_c` the
        // coordinate of a 1e-76 wide plane edge computed as exactly 0.)
        let resolution = 2.0 * EPS * c.a_err * inv;
        (
            len * 2.0 * (c.rate_err * inv)
                + k_eps * inv * ((c.hi - c.a).abs() + (c.lo - c.a).abs()),
            if resolution.is_nan() {
                f64::INFINITY
            } else {
                resolution
            },
        )
    } else {
        // Each end already errs by at least its `a_err/|rate|`, 1/ε times the above.
        (e_lo + e_hi + k_eps * (lo.0.abs() + hi.0.abs()), 0.0)
    };
    LocalRef {
        lo: lo.0,
        hi: lo.0 + len,
        len_err: if len_err.is_nan() {
            f64::INFINITY
        } else {
            len_err
        },
        pos_err: e_lo.max(e_hi),
        resolution,
        partial,
    }
}

// ------------------------------------------------------------------------------------
// P-B3D
// ------------------------------------------------------------------------------------

/// Input of the `pb3d` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct Pb3dInput {
    /// Medium.
    pub medium: MediumGen,
    /// Photon position (free) and incoming direction.
    pub position: V3,
    /// Incoming direction.
    pub dir: DirGen,
    /// Weight Φ.
    pub weight: Num,
    /// Blur radius.
    pub r: Num,
    /// Segment relative to the ball.
    pub seg: SegGen,
}

/// A P-B3D case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pb3dCase {
    /// Medium.
    pub medium: MediumCase,
    /// Photon position.
    pub position: DVec3,
    /// Photon direction.
    pub dir: DVec3,
    /// Weight.
    pub weight: f64,
    /// Radius.
    pub r: f64,
    /// Segment.
    pub seg: SegCase,
}

impl Pb3dInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> Pb3dCase {
        let position = self.position.get();
        let r = self.r.get();
        let u = r.abs();
        let dir = self.dir.get(&[]);
        Pb3dCase {
            medium: self.medium.case(),
            position,
            dir,
            weight: self.weight.get(),
            r,
            seg: self
                .seg
                .get(position, [DVec3::X * u, DVec3::Y * u, DVec3::Z * u], &[dir]),
        }
    }
}

/// The check's own chord of the segment through the ball `|x − c| ≤ r` in
/// `σ = s − s_c`, `s_c` the foot of the perpendicular from the centre clamped into
/// the segment, with an error bound for its length from the chord's conditioning
/// (the ball's counterpart of [`local_chord_ref`]; `q = o − c`).
///
/// Why local: the 19 `pb3d` artifacts that failed on 6d1188c..32906b3 all compared the
/// kernel with the integral over the **global** chord `s+ − s−`, whose ends are
/// rounded to the ulp of `s`: a ball of `r = 2e-24` crossed at `s ≈ 0.87` has global
/// length 0 (reference 0, kernel 5.78e43, mpmath 5.78e43), one of `r = 1.5e-5` grazed
/// at `s ≈ 0.016` a global length off by 1.1e-11 (kernel within 7e-17 of mpmath).
///
/// The bound. The perpendicular `p = q + w s_f` (`s_f = −q·w`) errs by
/// `δx = K ε (|q| + |s_f| + r) + |w·w − 1| |s_f|` (the rounding of `o − c`, of the
/// dot product and of a direction unit only to `|w·w − 1|`), and so do `|p|` and
/// `s_f`. The half-chord `h = √((r − |p|)(r + |p|))` then errs by
/// `δ(h²)/h`, `δ(h²) = 2 |p| δx + K ε r²`: the grazing conditioning, `r δx / h²`
/// relative (a ball of `r = 61` grazed at 1.04e-13 from its surface: `o − c` alone
/// rounds the gap by 3%, and the kernel is off 2% from mpmath, as is any f64 route
/// from `o − c`). An end on the sphere is at `(s_f − s_c) ± h`, error
/// `δx + K ε |s_f − s_c| + δh`; an end at the segment's end `s_min − s_c` carries
/// one rounding. Both ends on the sphere, no segment end within error: the foot's
/// error cancels and the length errs by `2 δh` (+ K ε h); otherwise by the sum of
/// the ends' errors, each the largest among the candidates within error of it (as in
/// [`local_chord_ref`]).
#[must_use]
pub fn ball_local_ref(seg: &SegCase, q: DVec3, r: f64) -> (f64, LocalRef) {
    let k_eps = FUZZ_COORD_ULPS * EPS;
    let s_f = -q.dot(seg.w);
    let s_c = s_f.clamp(seg.s_min, seg.s_max);
    let d = scaled_length(q + seg.w * s_f);
    let dx = k_eps * (x_scale(q, s_f) + r) + seg.unit_err() * s_f.abs();
    let h = ((r - d) * (r + d)).max(0.0).sqrt();
    let dh = (2.0 * d * dx + k_eps * r * r) / h;
    let foot = s_f - s_c;
    let e_sphere = dx + k_eps * (foot.abs() + h) + dh;
    let (first, last) = (seg.s_min - s_c, seg.s_max - s_c);
    let lower = [
        (first, k_eps * first.abs(), false),
        (foot - h, e_sphere, true),
    ];
    let upper = [
        (last, k_eps * last.abs(), false),
        (foot + h, e_sphere, true),
    ];
    let lo = if lower[1].0 > lower[0].0 {
        lower[1]
    } else {
        lower[0]
    };
    let hi = if upper[1].0 < upper[0].0 {
        upper[1]
    } else {
        upper[0]
    };
    let (e_lo, lo_alone) = contenders(&lower, &lo);
    let (e_hi, hi_alone) = contenders(&upper, &hi);
    let len_err = if lo.2 && hi.2 && lo_alone && hi_alone {
        2.0 * dh + k_eps * h
    } else {
        e_lo + e_hi
    };
    let hi_end = hi.0.max(lo.0);
    (
        s_c,
        LocalRef {
            lo: lo.0,
            hi: hi_end,
            len_err: if len_err.is_nan() {
                f64::INFINITY
            } else {
                len_err
            },
            pos_err: e_lo.max(e_hi),
            resolution: 0.0,
            partial: false,
        },
    )
}

/// Target `pb3d`: `Some` exactly where the ball chord is, the chord is the ball
/// chord, the value finite and non-negative, and for an isotropic medium equal to
/// `(1/4π) (σ_s/σ_t) Φ · 3/(4π r³) · ∫ Tr` by the independent integral.
pub fn check_pb3d(case: &Pb3dCase) {
    let Some(seg) = case.seg.segment() else {
        return;
    };
    let photon = PhotonPoint::new(case.position, case.dir, case.weight);
    let valid = case.position.is_finite()
        && case.dir.is_finite()
        && (case.dir.length_squared() - 1.0).abs() <= 1e-9
        && case.weight >= 0.0
        && case.weight.is_finite();
    assert_eq!(
        photon.is_some(),
        valid,
        "PhotonPoint::new acceptance\n{case:?}"
    );
    let Some(photon) = photon else {
        return;
    };
    let Some((c, iso)) = with_medium(
        &case.medium,
        |m| est::pb3d(m, &photon, &seg, case.r),
        |m| est::pb3d(m, &photon, &seg, case.r),
    ) else {
        return;
    };
    let chord = ball_chord(&seg, case.position, case.r);
    let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
    let albedo = if sigma_t > 0.0 {
        case.medium.sigma_s / sigma_t
    } else {
        0.0
    };
    let kernel = 3.0 / (4.0 * std::f64::consts::PI * case.r * case.r * case.r);
    let integral = chord.map(|ch| {
        exp_affine_integral(
            sigma_t * ch.s_minus,
            sigma_t * ch.s_plus,
            ch.s_minus,
            ch.s_plus,
        )
    });
    let want = integral.map(|i| ISO * albedo * case.weight * kernel * i);
    let judge = factors_ok(&[case.weight, kernel, integral.unwrap_or(0.0), albedo])
        && in_range(case.r)
        && segment_in_range(case.seg.o - case.position, &case.seg);
    match (c, chord) {
        (Some(c), Some(ch)) => {
            check_contribution("pb3d", case, &c, &case.seg, true, judge);
            assert_eq!(c.chord, ch, "pb3d chord is not the ball chord\n{case:?}");
            // The value over the check's own local chord (`ball_local_ref`), not the
            // global `s+ − s−`; its bound adds the local length's relative error and
            // the ends' position error through the exponent's rate `σ_t`.
            let (s_c, lr) = ball_local_ref(&case.seg, case.seg.o - case.position, case.r);
            let (e0, e1) = (sigma_t * (s_c + lr.lo), sigma_t * (s_c + lr.hi));
            let local = exp_affine_integral(e0, e1, lr.lo, lr.hi);
            let want = ISO * albedo * case.weight * kernel * local;
            let rel = value_rel(e0.abs() + e1.abs(), 0.0)
                + lr.len_err / lr.length()
                + sigma_t * (2.0 * lr.pos_err + lr.len_err);
            if iso && judge && factors_ok(&[local, lr.length()]) {
                assert!(
                    value_close(c.value, want, rel),
                    "pb3d value {:?} differs from {want:?} (rel bound {rel:e})\n{case:?}",
                    c.value
                );
            }
        }
        (Some(c), None) => panic!("pb3d returned {c:?} where the ball chord is empty\n{case:?}"),
        (None, Some(_)) => {
            // Only an overflowing value may be refused.
            // `None` ("no contribution") is accepted where the value is exactly 0, as
            // for qb1d (a one-point chord times σ_s = 6.5e286 was refused as NaN).
            if iso && judge {
                let w = want.unwrap_or(f64::NAN);
                assert!(
                    !(w.abs() < FUZZ_MAX_MAGNITUDE) || w == 0.0,
                    "pb3d refused a chord with finite value {w:?}\n{case:?}"
                );
            }
        }
        (None, None) => {}
    }
}

// ------------------------------------------------------------------------------------
// B-B1D
// ------------------------------------------------------------------------------------

/// Input of the `bb1d` target.
#[derive(Arbitrary, Clone, Copy, Debug, PartialEq)]
pub struct Bb1dInput {
    /// Medium.
    pub medium: MediumGen,
    /// The camera segment.
    pub seg: SegGen,
    /// Beam origin relative to the segment.
    pub origin: PointGen,
    /// Beam edge, relative to the segment direction.
    pub edge: EdgeGen,
    /// Weight.
    pub weight: Num,
    /// Epanechnikov (true) or box kernel.
    pub epanechnikov: bool,
    /// Kernel radius.
    pub r: Num,
}

/// A B-B1D case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bb1dCase {
    /// Medium.
    pub medium: MediumCase,
    /// Segment.
    pub seg: SegCase,
    /// Beam origin.
    pub origin: DVec3,
    /// Beam edge.
    pub edge: Edge,
    /// Weight.
    pub weight: f64,
    /// Kernel.
    pub kernel: Kernel,
    /// Radius.
    pub r: f64,
}

impl Bb1dInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> Bb1dCase {
        let seg = self
            .seg
            .get(DVec3::ZERO, [DVec3::X, DVec3::Y, DVec3::Z], &[DVec3::X]);
        let edge = self.edge.get(&[seg.w, DVec3::X]);
        let (u1, u2) = if seg.w.is_finite() && seg.w.length_squared() > 0.5 {
            geometry::orthonormal_basis(seg.w)
        } else {
            (DVec3::Y, DVec3::Z)
        };
        Bb1dCase {
            medium: self.medium.case(),
            seg,
            origin: self.origin.get(seg.o, [seg.w, u1, u2], edge.dir),
            edge,
            weight: self.weight.get(),
            kernel: if self.epanechnikov {
                Kernel::Epanechnikov
            } else {
                Kernel::Box
            },
            r: self.r.get(),
        }
    }
}

/// Target `bb1d`: `Some` exactly where the closest points fall on both (up to the
/// band of their error), the value finite and non-negative, and for an isotropic
/// medium equal to `K1(d) σ_s (1/4π) e^{−σ_t s*} e^{−k t*} Φ / sin θ` evaluated here from
/// the closest approach.
pub fn check_bb1d(case: &Bb1dCase) {
    let Some(seg) = case.seg.segment() else {
        return;
    };
    let e = case.edge;
    let beam = PhotonBeam::new(case.origin, e, case.weight);
    let valid = case.origin.is_finite()
        && e.dir.is_finite()
        && (e.dir.length_squared() - 1.0).abs() <= 1e-9
        && e.length >= 0.0
        && e.length.is_finite()
        && e.decay.is_finite()
        && case.weight >= 0.0
        && case.weight.is_finite();
    assert_eq!(
        beam.is_some(),
        valid,
        "PhotonBeam::new acceptance\n{case:?}"
    );
    let Some(beam) = beam else {
        return;
    };
    let Some((c, iso)) = with_medium(
        &case.medium,
        |m| est::bb1d(m, &beam, &seg, case.kernel, case.r),
        |m| est::bb1d(m, &beam, &seg, case.kernel, case.r),
    ) else {
        return;
    };
    if let Some(c) = &c {
        check_contribution("bb1d", case, c, &case.seg, true, true);
    }
    let Some(a) = closest_approach(&seg, case.origin, e.dir) else {
        assert!(
            c.is_none(),
            "bb1d returned {c:?} for parallel lines\n{case:?}"
        );
        return;
    };
    let q = case.origin - case.seg.o;
    if !(segment_in_range(q, &case.seg) && in_range(case.r) && e.length <= FUZZ_MAX_MAGNITUDE) {
        return;
    }
    // The closest points' parameter error (see check_approach_one).
    let tol = FUZZ_COORD_ULPS
        * EPS
        * (q.length() + a.s.abs() + a.t.abs()).max(FUZZ_MIN_MAGNITUDE)
        * (1.0 + 1.0 / a.sin_theta);
    let inside = a.s > case.seg.s_min + tol
        && a.s < case.seg.s_max - tol
        && a.t > tol
        && a.t < e.length - tol
        && a.distance < case.r - tol;
    let outside = a.s < case.seg.s_min - tol
        || a.s > case.seg.s_max + tol
        || a.t < -tol
        || a.t > e.length + tol;
    let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
    let qd = a.distance / case.r;
    let k1 = match case.kernel {
        Kernel::Box => 0.5 / case.r,
        Kernel::Epanechnikov => 0.75 / case.r * (1.0 - qd) * (1.0 + qd),
    };
    let exponent = sigma_t * a.s + e.decay * a.t;
    let want = k1 * case.medium.sigma_s * ISO * (-exponent).exp() * case.weight / a.sin_theta;
    // The routine multiplies Tr(s*) and e^{−k t*} separately: both must be in range.
    let judge = factors_ok(&[
        k1,
        case.medium.sigma_s,
        (-sigma_t * a.s).exp(),
        (-e.decay * a.t).exp(),
        case.weight,
        a.sin_theta,
    ]);
    match &c {
        Some(c) => {
            assert!(
                !outside,
                "bb1d returned {c:?} with the closest points off the segment or beam {a:?}\n{case:?}"
            );
            // Exactly the approach's point and Jacobian.
            assert!(
                c.chord.s_minus == a.s && c.chord.s_plus == a.s && c.jacobian == a.sin_theta,
                "bb1d chord or Jacobian {c:?} is not the closest approach {a:?}\n{case:?}"
            );
            if iso && inside && judge {
                // The exponent's error: its terms' rounding and the parameters' error.
                // `sin θ` carries `|w·w − 1|` of both directions (see check_approach_one).
                let stretch = case.seg.unit_err() + (e.dir.length_squared() - 1.0).abs();
                let rel = value_rel(
                    sigma_t * a.s.abs() + (e.decay * a.t).abs(),
                    (sigma_t + e.decay.abs()) * tol + stretch,
                );
                assert!(
                    value_close(c.value, want, rel),
                    "bb1d value {:?} differs from {want:?} (rel bound {rel:e})\n{case:?}",
                    c.value
                );
            }
        }
        None => {
            if inside && iso && judge {
                assert!(
                    !(want.abs() < FUZZ_MAX_MAGNITUDE),
                    "bb1d refused closest points inside both, {a:?}, with finite value {want:?}\n{case:?}"
                );
            }
        }
    }
}

// ------------------------------------------------------------------------------------
// Photon planes: Q-B0D and Q-B1D
// ------------------------------------------------------------------------------------

/// Input of the `qb0d` and `qb1d` targets.
#[derive(Arbitrary, Clone, Debug, PartialEq)]
pub struct PlaneEstInput {
    /// Medium.
    pub medium: MediumGen,
    /// Corner.
    pub p: V3,
    /// Edge a.
    pub a: EdgeGen,
    /// Edge b, relative to a.
    pub b: EdgeGen,
    /// Weight.
    pub weight: Num,
    /// Segment relative to the plane.
    pub seg: SegGen,
    /// Slab half-width (Q-B1D).
    pub r: Num,
    /// Uniform numbers (Q-B1D; at most 8 used).
    pub u: Vec<UGen>,
    /// Control variate (true) or naive.
    pub cv: bool,
    /// Visibility answers.
    pub vis: VisGen,
}

/// A photon-plane estimator case.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneEstCase {
    /// Medium.
    pub medium: MediumCase,
    /// Corner.
    pub p: DVec3,
    /// Edge a.
    pub a: Edge,
    /// Edge b.
    pub b: Edge,
    /// Weight.
    pub weight: f64,
    /// Segment.
    pub seg: SegCase,
    /// Slab half-width.
    pub r: f64,
    /// Uniform numbers.
    pub u: Vec<f64>,
    /// Control variate or naive.
    pub sampling: ChordSampling,
    /// Visibility answers.
    pub vis: VisGen,
}

impl PlaneEstInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> PlaneEstCase {
        let p = self.p.get();
        let a = self.a.get(&[]);
        let b = self.b.get(&[a.dir]);
        let (va, vb) = (a.dir * a.length, b.dir * b.length);
        let n = normalise(va.cross(vb));
        PlaneEstCase {
            medium: self.medium.case(),
            p,
            a,
            b,
            weight: self.weight.get(),
            seg: self.seg.get(p, [va, vb, n], &[va, vb, n]),
            r: self.r.abs(),
            u: self.u.iter().take(8).map(|u| u.get()).collect(),
            sampling: if self.cv {
                ChordSampling::ControlVariate
            } else {
                ChordSampling::Naive
            },
            vis: self.vis,
        }
    }
}

impl PlaneEstCase {
    fn plane(&self) -> Option<PhotonPlane> {
        let plane = PhotonPlane::new(self.p, self.a, self.b, self.weight);
        let valid = primitive_edge_ok(&self.a)
            && primitive_edge_ok(&self.b)
            && self.weight >= 0.0
            && self.weight.is_finite();
        if !valid {
            assert!(
                plane.is_none(),
                "PhotonPlane::new accepted invalid input\n{self:?}"
            );
            return None;
        }
        // Otherwise it is Parallelogram::new's decision, fuzzed by parallelogram_*,
        // and (documented) a refusal where Φ / |w_a × w_b| overflows: judged here from
        // the unit directions' own cross product, away from the overflow threshold.
        let frame = Parallelogram::new(
            self.p,
            self.a.dir * self.a.length,
            self.b.dir * self.b.length,
        );
        // In logarithms, so that the judgement itself cannot overflow; within 1 % of
        // the threshold either answer is right.
        let log_ratio = self.weight.ln() - self.a.dir.cross(self.b.dir).length().ln();
        let log_max = f64::MAX.ln();
        if frame.is_some() && !(log_ratio < log_max - 0.01) {
            assert!(
                log_ratio < log_max + 0.01 || plane.is_none(),
                "PhotonPlane::new accepted ln(Φ / |w_a × w_b|) = {log_ratio} > ln(f64::MAX)\n{self:?}"
            );
            return plane;
        }
        assert_eq!(
            plane.is_some(),
            frame.is_some(),
            "PhotonPlane::new disagrees with Parallelogram::new\n{self:?}"
        );
        plane
    }
}

/// The edge contract of `PhotonPlane::new` and `PhotonVolume::new`, written out here
/// rather than taken from the crate: a finite unit direction (to 1e-9), a finite decay,
/// and a non-negative length whose square is a normal number (about 1.5e-154 to
/// 1.3e154; 0 is refused too, as a degenerate primitive would be).
fn primitive_edge_ok(e: &Edge) -> bool {
    e.dir.is_finite()
        && (e.dir.length_squared() - 1.0).abs() <= 1e-9
        && e.decay.is_finite()
        && e.length >= 0.0
        && (f64::MIN_POSITIVE..=f64::MAX).contains(&(e.length * e.length))
}

/// The shadow-ray queries an estimator made.
type Queries = Vec<(DVec3, DVec3, f64)>;

/// Checks one plane shadow ray: from a point of edge `a` along `w_b`, no longer than
/// `t_b`, ending at the plane point `end` (within `tol`).
fn check_plane_query<C: Debug>(
    case: &C,
    what: &str,
    qr: (DVec3, DVec3, f64),
    pe: &PlaneEstCase,
    end: DVec3,
    tol: f64,
) {
    let (o, w, t) = qr;
    let wb = pe.b.dir;
    // The frame rebuilds its edges from the normal and dual vectors, which carry
    // ε / sin (the documented accuracy of a near-degenerate plane's normal): a fuzz
    // case with sin = 1e-11 had the shadow ray 1.2e-6 off w_b and its length off alike.
    let sin = PlaneFrame::new(pe.a.dir * pe.a.length, wb * pe.b.length).sin;
    let dir_tol = FUZZ_COORD_ULPS * EPS * (1.0 + 1.0 / sin);
    assert!(
        o.is_finite()
            && w.is_finite()
            && t.is_finite()
            && t >= 0.0
            && t <= pe.b.length * (1.0 + dir_tol),
        "{what}: shadow ray ({}, {}, {t:?}) not finite or longer than edge b\n{case:?}",
        lit(o),
        lit(w)
    );
    assert!(
        (w - wb).length() <= dir_tol,
        "{what}: shadow ray direction {} is not w_b = {}\n{case:?}",
        lit(w),
        lit(wb)
    );
    let got = o + w * t;
    assert!(
        !((got - end).length() > tol),
        "{what}: shadow ray ends at {} instead of the plane point {} (bound {tol:e})\n{case:?}",
        lit(got),
        lit(end)
    );
}

/// Target `qb0d`: `Some` exactly where `Parallelogram::hit` is, one shadow ray from
/// edge `a` along `w_b` that ends at the crossing, value 0 when occluded, and for an
/// isotropic medium `σ_s² (1/4π) e^{−σ_t s − k_a t_a α − k_b t_b β} Φ / (sin_ab |w_c·n̂|)`
/// with the Jacobian from the independent frame.
pub fn check_qb0d(case: &PlaneEstCase) {
    let Some(seg) = case.seg.segment() else {
        return;
    };
    let Some(plane) = case.plane() else {
        return;
    };
    let queries: RefCell<Queries> = RefCell::new(Vec::new());
    let vis = case.vis;
    let Some((c, iso)) = with_medium(
        &case.medium,
        |m| {
            est::qb0d(m, &plane, &seg, |o, w, t| {
                let mut qs = queries.borrow_mut();
                qs.push((o, w, t));
                vis.answer(qs.len() - 1)
            })
        },
        |m| {
            est::qb0d(m, &plane, &seg, |o, w, t| {
                let mut qs = queries.borrow_mut();
                qs.push((o, w, t));
                vis.answer(qs.len() - 1)
            })
        },
    ) else {
        return;
    };
    let queries = queries.into_inner();
    let hit = plane.frame().hit(&seg);
    let (va, vb) = (case.a.dir * case.a.length, case.b.dir * case.b.length);
    let f = PlaneFrame::new(va, vb);
    let q = case.seg.o - case.p;
    match (c, hit) {
        (None, None) => assert!(
            queries.is_empty(),
            "qb0d queried visibility for a miss\n{case:?}"
        ),
        (Some(c), None) => panic!("qb0d returned {c:?} for a miss\n{case:?}"),
        (None, Some(h)) => {
            // Only an overflow may be refused: a Jacobian near 0 (grazing ray), or a
            // growing edge throughput (negative decay).
            let j = f.sin * (case.seg.w.dot(f.c) / f.c_len).abs();
            let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
            let exponent = sigma_t * h.s
                + case.a.decay * case.a.length * h.alpha
                + case.b.decay * case.b.length * h.beta;
            let t = (-exponent).exp();
            if iso
                && case.vis.answer(0)
                && f.in_range()
                && factors_ok(&[
                    case.medium.sigma_s,
                    case.weight,
                    1.0 / j,
                    t,
                    case.a.decay * case.a.length,
                    case.b.decay * case.b.length,
                ])
            {
                panic!("qb0d refused the hit {h:?} (Jacobian {j:e}, throughput {t:e})\n{case:?}");
            }
        }
        (Some(c), Some(h)) => {
            check_contribution("qb0d", case, &c, &case.seg, true, f.in_range());
            assert!(
                c.chord.s_minus == h.s
                    && c.chord.s_plus == h.s
                    && c.shadow_rays == 1
                    && queries.len() == 1,
                "qb0d chord {c:?} is not the hit {h:?}, or not one shadow ray ({} queries)\n{case:?}",
                queries.len()
            );
            let judge = f.in_range() && segment_in_range(q, &case.seg);
            if judge {
                let x = q + case.seg.w * h.s;
                let (ta, tb, _) = f.tols(q, x_scale(q, h.s), f.coords(x));
                let tol = ta * f.la
                    + tb * f.lb
                    + FUZZ_COORD_ULPS * EPS * (case.p.length() + x.length() + f.la + f.lb);
                check_plane_query(
                    case,
                    "qb0d",
                    queries[0],
                    case,
                    case.seg.o + case.seg.w * h.s,
                    tol,
                );
            }
            if !case.vis.answer(0) {
                assert!(
                    c.value == 0.0,
                    "qb0d: occluded crossing has value {:?}\n{case:?}",
                    c.value
                );
                return;
            }
            if iso && judge {
                let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
                let rate = (case.seg.w.dot(f.c) / f.c_len).abs();
                let ok = factors_ok(&[
                    case.medium.sigma_s,
                    case.weight,
                    1.0 / (f.sin * rate),
                    (-(sigma_t * h.s
                        + case.a.decay * case.a.length * h.alpha
                        + case.b.decay * case.b.length * h.beta))
                        .exp(),
                ]);
                if !ok {
                    return;
                }
                let j = f.sin * rate;
                let ka = case.a.decay * case.a.length;
                let kb = case.b.decay * case.b.length;
                let exponent = sigma_t * h.s + ka * h.alpha + kb * h.beta;
                let want = case.medium.sigma_s.powi(2) * ISO * (-exponent).exp() * case.weight / j;
                // The Jacobian's relative error: ε/sin from the cross product, and the
                // rate's error bound over the rate.
                let rel = value_rel(
                    (sigma_t * h.s).abs() + ka.abs() + kb.abs(),
                    FUZZ_COORD_ULPS * EPS / f.sin + f.rate_tol() / rate,
                );
                assert!(
                    value_close(c.value, want, rel),
                    "qb0d value {:?} differs from {want:?} (rel bound {rel:e})\n{case:?}",
                    c.value
                );
            }
        }
    }
}

/// Target `qb1d`: `Some` exactly where the slab chord is (with valid `u`), the chord
/// is the slab chord, one shadow ray per sample ending at the foot point of the
/// sample on the plane (within `r` of the sample), the naive value non-negative, and
/// with everything visible the control variate equal to the independent closed form
/// `σ_s² (1/4π) Φ / (2r sin_ab) ∫ e^{−σ_t s − k_a t_a α(s) − k_b t_b β(s)} ds` (isotropic)
/// and never below… the occluded estimate never above it.
pub fn check_qb1d(case: &PlaneEstCase) {
    check_qb1d_route(case, false);
    check_qb1d_route(case, true);
}

/// [`check_qb1d`] for `qb1d` itself or (`from_view`) for `qb1d_from` with the plane
/// viewed from the segment's origin, whose chord must then be `Viewpoint::slab_chord`'s.
fn check_qb1d_route(case: &PlaneEstCase, from_view: bool) {
    let Some(seg) = case.seg.segment() else {
        return;
    };
    let Some(plane) = case.plane() else {
        return;
    };
    let queries: RefCell<Queries> = RefCell::new(Vec::new());
    let vis = case.vis;
    let (r, u, sampling) = (case.r, &case.u[..], case.sampling);
    let name = if from_view { "qb1d_from" } else { "qb1d" };
    let view = plane.view_from(seg.origin(), r);
    let record = |o, w, t| {
        let mut qs = queries.borrow_mut();
        qs.push((o, w, t));
        vis.answer(qs.len() - 1)
    };
    let Some((c, iso)) = with_medium(
        &case.medium,
        |m| match from_view {
            true => est::qb1d_from(m, &view, &seg, u, sampling, record),
            false => est::qb1d(m, &plane, &seg, r, u, sampling, record),
        },
        |m| match from_view {
            true => est::qb1d_from(m, &view, &seg, u, sampling, record),
            false => est::qb1d(m, &plane, &seg, r, u, sampling, record),
        },
    ) else {
        return;
    };
    let queries = queries.into_inner();
    let u_ok = !u.is_empty() && u.iter().all(|u| (0.0..1.0).contains(u));
    let slab = match from_view {
        true => plane.frame().viewpoint(seg.origin(), r).slab_chord(&seg),
        false => plane.frame().slab_chord(&seg, r),
    };
    let Some(c) = c else {
        if let (Some(sl), true) = (slab, u_ok) {
            // Only an overflow may be refused.
            let f = PlaneFrame::new(case.a.dir * case.a.length, case.b.dir * case.b.length);
            let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
            let bound = case.medium.sigma_s.powi(2) * ISO * case.weight / (2.0 * r * f.sin)
                * sl.chord.length()
                * (-(sigma_t * sl.chord.s_minus)
                    + (case.a.decay.abs() * case.a.length + case.b.decay.abs() * case.b.length)
                        * 2.0)
                    .exp();
            let ok = factors_ok(&[
                case.medium.sigma_s,
                case.weight,
                1.0 / (2.0 * r * f.sin),
                sl.chord.length(),
                bound,
            ]);
            // `None` ("no contribution") is accepted where the value is exactly 0 (a
            // one-point chord, or σ_s = 0): a fuzz case had an intermediate overflow at
            // the local reference turn 0 into NaN, which the routine refuses.
            assert!(
                !(bound < 1e-3 * FUZZ_MAX_MAGNITUDE) || bound == 0.0 || !f.in_range() || !ok,
                "{name} refused the slab chord {sl:?} (value bound {bound:e})\n{case:?}"
            );
        }
        return;
    };
    let Some(sl) = slab else {
        panic!("{name} returned {c:?} where the slab chord is empty\n{case:?}");
    };
    assert!(u_ok, "{name} accepted u = {u:?}\n{case:?}");
    let f = PlaneFrame::new(case.a.dir * case.a.length, case.b.dir * case.b.length);
    check_contribution(
        name,
        case,
        &c,
        &case.seg,
        sampling == ChordSampling::Naive,
        f.in_range(),
    );
    assert!(
        c.chord == sl.chord && c.shadow_rays as usize == u.len() && queries.len() == u.len(),
        "{name} chord {c:?} is not the slab chord {sl:?}, or not one shadow ray per sample ({} queries)\n{case:?}",
        queries.len()
    );
    let (va, vb) = (case.a.dir * case.a.length, case.b.dir * case.b.length);
    let f = PlaneFrame::new(va, vb);
    let q = case.seg.o - case.p;
    let judge = f.in_range() && segment_in_range(q, &case.seg) && r <= FUZZ_MAX_MAGNITUDE;
    if judge {
        for (i, &ui) in u.iter().enumerate() {
            let s = sl.chord.lerp(ui);
            let x = q + case.seg.w * s;
            let co = f.coords(x);
            let (ta, tb, th) = f.tols(q, x_scale(q, s), co);
            // The foot point of the sample, clamped into the parallelogram as the
            // routine clamps α, β: within r (plus errors) of the sample.
            let (al, be) = (co.0.clamp(0.0, 1.0), co.1.clamp(0.0, 1.0));
            let foot = case.p + va * al + vb * be;
            let reach = r
                + th
                + ta * f.la
                + tb * f.lb
                + FUZZ_COORD_ULPS * EPS * (case.p.length() + x.length() + f.la + f.lb);
            check_plane_query(
                case,
                name,
                queries[i],
                case,
                foot,
                reach + (foot - (case.p + x)).length(),
            );
            let (o, w, t) = queries[i];
            let end = o + w * t;
            assert!(
                !((end - (case.p + x)).length()
                    > reach + (co.0 - al).abs() * f.la + (co.1 - be).abs() * f.lb),
                "{name}: shadow ray {i} ends {:e} from its sample at s = {s:?} (slab half-width {r:e})\n{case:?}",
                (end - (case.p + x)).length()
            );
        }
    }
    if !(iso && judge) {
        return;
    }
    // The independent closed form with everything visible.
    let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
    let (ka, kb) = (case.a.decay * case.a.length, case.b.decay * case.b.length);
    let prefactor = case.medium.sigma_s.powi(2) * ISO * case.weight / (2.0 * r * f.sin);
    if !factors_ok(&[case.medium.sigma_s, case.weight, 1.0 / (2.0 * r * f.sin)]) {
        return;
    }
    let all_visible = (0..u.len()).all(|i| vis.answer(i));
    // The reference over the check's own local chord (see `local_chord_ref`): the
    // prism `0 ≤ α, β ≤ 1`, `|h| ≤ r` in `σ = s − s_c` about the chord's midpoint,
    // the exponent affine in `σ`. The global `s+ − s−` is not used: it carries the
    // ulps of `s±` (a slab of `r = 2e-68` at `s = 49` has global length 0).
    let s_c = sl.chord.lerp(0.5);
    let co_c = f.coords(q + case.seg.w * s_c);
    let (ta, tb, th) = f.tols(q, x_scale(q, s_c), co_c);
    let cw = f.coords(case.seg.w);
    let unit = case.seg.unit_err();
    let (ra_err, rb_err) = (
        coord_tol(1.0, f.la, f.sin, cw.0) + unit * cw.0.abs(),
        coord_tol(1.0, f.lb, f.sin, cw.1) + unit * cw.1.abs(),
    );
    let unit_slab = |a: f64, a_err: f64, rate: f64, rate_err: f64| LocalConstraint {
        a,
        a_err,
        rate,
        rate_err,
        lo: 0.0,
        hi: 1.0,
    };
    let lr = local_chord_ref(
        &case.seg,
        s_c,
        &[
            unit_slab(co_c.0, ta, cw.0, ra_err),
            unit_slab(co_c.1, tb, cw.1, rb_err),
            LocalConstraint {
                a: co_c.2,
                a_err: th,
                rate: cw.2,
                rate_err: f.rate_tol() + unit,
                lo: -r,
                hi: r,
            },
        ],
    );
    let e_c = sigma_t * s_c + ka * co_c.0 + kb * co_c.1;
    let rate_e = sigma_t + ka * cw.0 + kb * cw.1;
    let (e0, e1) = (e_c + rate_e * lr.lo, e_c + rate_e * lr.hi);
    let integral = exp_affine_integral(e0, e1, lr.lo, lr.hi);
    let full = prefactor * integral;
    // The bound is the problem's conditioning: the exponent's terms on the chord (as
    // before), plus the local length's relative error, the ends' position error
    // through the exponent's rate, and the rates' errors over the chord's σ; and the
    // length's resolution (`LocalRef::resolution`): a chord limited by one pair whose
    // coordinate, at any f64 point of the segment near it, is rounded by more than
    // about `10⁻³/(2ε)` of the pair's width is below what f64 ends computed from that
    // coordinate can carry, and no value is compared. The 12 such fuzz crashes (of
    // 439 artifacts): plane edges 1e-76..1e-33 wide crossed where the point's
    // rounding is 1e21..1e64 widths; regressions `qb1d/narrow-edge-below-resolution*`.
    let rel = value_rel(
        e0.abs() + e1.abs(),
        FUZZ_COORD_ULPS * EPS / f.sin + ka.abs() * ta + kb.abs() * tb,
    ) + (lr.len_err + lr.resolution) / lr.length()
        + rate_e.abs() * (2.0 * lr.pos_err + lr.len_err)
        + (ka.abs() * ra_err + kb.abs() * rb_err) * (lr.lo.abs() + lr.hi.abs());
    if !(rel <= FUZZ_VALUE_MAX_REL)
        || !factors_ok(&[integral, (-e0).exp(), (-e1).exp(), lr.length()])
    {
        return;
    }
    // A partial chord bounds the value above: the closed form over it (control
    // variate), or its length times the largest `T Tr` on it (naive).
    let upper = match sampling {
        ChordSampling::ControlVariate => full,
        ChordSampling::Naive => prefactor * lr.length() * (-e0.min(e1)).exp(),
    };
    match sampling {
        _ if lr.partial => assert!(
            !(c.value > upper * (1.0 + rel) + f64::MIN_POSITIVE) || !(upper < FUZZ_MAX_MAGNITUDE),
            "{name} {:?} exceeds {upper:?}, its bound over the chord that contains the true one (rel bound {rel:e})\n{case:?}",
            c.value
        ),
        ChordSampling::ControlVariate if all_visible => assert!(
            value_close(c.value, full, rel),
            "{name} control variate, all visible: {:?} differs from the closed form {full:?} (rel bound {rel:e})\n{case:?}",
            c.value
        ),
        ChordSampling::ControlVariate => assert!(
            !(c.value > full * (1.0 + rel) + f64::MIN_POSITIVE)
                || !(full.abs() < FUZZ_MAX_MAGNITUDE),
            "{name} control variate with occlusion {:?} exceeds the unoccluded {full:?}\n{case:?}",
            c.value
        ),
        ChordSampling::Naive => {
            // Naive: Δ/N Σ V_i T(s_i), each term by the independent exponent.
            let exponents = u
                .iter()
                .enumerate()
                .filter(|&(i, _)| vis.answer(i))
                .map(|(_, &ui)| e_c + rate_e * lr.lerp(ui));
            let (want, abs) = naive_estimate(exponents, prefactor, lr.length(), u.len());
            let rel = rel + value_rel(e0.abs().max(e1.abs()), 0.0);
            assert!(
                value_close_abs(c.value, want, rel, abs),
                "{name} naive {:?} differs from {want:?} (rel bound {rel:e}, abs {abs:e})\n{case:?}",
                c.value
            );
        }
    }
}

// ------------------------------------------------------------------------------------
// Photon volumes: V-B (and V-P0D at the chord's samples)
// ------------------------------------------------------------------------------------

/// Input of the `vb` target.
#[derive(Arbitrary, Clone, Debug, PartialEq)]
pub struct VolumeEstInput {
    /// Medium.
    pub medium: MediumGen,
    /// Corner.
    pub p: V3,
    /// Edges a, b, d (each relative to the previous).
    pub e: [EdgeGen; 3],
    /// Weight.
    pub weight: Num,
    /// Segment relative to the volume.
    pub seg: SegGen,
    /// Uniform numbers (at most 8 used).
    pub u: Vec<UGen>,
    /// Control variate (true) or naive.
    pub cv: bool,
    /// Visibility answers.
    pub vis: VisGen,
}

/// A photon-volume estimator case.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeEstCase {
    /// Medium.
    pub medium: MediumCase,
    /// Corner.
    pub p: DVec3,
    /// Edges.
    pub e: [Edge; 3],
    /// Weight.
    pub weight: f64,
    /// Segment.
    pub seg: SegCase,
    /// Uniform numbers.
    pub u: Vec<f64>,
    /// Control variate or naive.
    pub sampling: ChordSampling,
    /// Visibility answers.
    pub vis: VisGen,
}

impl VolumeEstInput {
    /// The concrete case.
    #[must_use]
    pub fn case(&self) -> VolumeEstCase {
        let p = self.p.get();
        let a = self.e[0].get(&[]);
        let b = self.e[1].get(&[a.dir]);
        let d = self.e[2].get(&[a.dir, b.dir]);
        let v = [a, b, d].map(|e| e.dir * e.length);
        VolumeEstCase {
            medium: self.medium.case(),
            p,
            e: [a, b, d],
            weight: self.weight.get(),
            seg: self.seg.get(p, v, &v),
            u: self.u.iter().take(8).map(|u| u.get()).collect(),
            sampling: if self.cv {
                ChordSampling::ControlVariate
            } else {
                ChordSampling::Naive
            },
            vis: self.vis,
        }
    }
}

/// Target `vb`: `Some` exactly where the box chord is (with valid `u`), the chord is
/// the box chord, at most two shadow rays per sample — along `w_b` from edge `a`,
/// then along `w_d`, the second ending at the sample point — the naive value
/// non-negative, and with everything visible the control variate equal to the
/// independent closed form `σ_s³ (1/4π) Φ / D ∫ e^{−σ_t s − Σ k_i t_i c_i(s)} ds`
/// (isotropic). `vp0d` at each sample, with camera weight 1, agrees with the same
/// integrand.
pub fn check_vb(case: &VolumeEstCase) {
    let Some(seg) = case.seg.segment() else {
        return;
    };
    let vol = PhotonVolume::new(case.p, case.e[0], case.e[1], case.e[2], case.weight);
    let v = case.e.map(|e| e.dir * e.length);
    if !(case.e.iter().all(primitive_edge_ok) && case.weight >= 0.0 && case.weight.is_finite()) {
        assert!(
            vol.is_none(),
            "PhotonVolume::new accepted invalid input\n{case:?}"
        );
        return;
    }
    let frame = Parallelepiped::new(case.p, v[0], v[1], v[2]);
    assert_eq!(
        vol.is_some(),
        frame.is_some(),
        "PhotonVolume::new disagrees with Parallelepiped::new\n{case:?}"
    );
    let Some(vol) = vol else {
        return;
    };
    let queries: RefCell<Queries> = RefCell::new(Vec::new());
    let vis = case.vis;
    let (u, sampling) = (&case.u[..], case.sampling);
    let Some((c, iso)) = with_medium(
        &case.medium,
        |m| {
            est::vb(m, &vol, &seg, u, sampling, |o, w, t| {
                let mut qs = queries.borrow_mut();
                qs.push((o, w, t));
                vis.answer(qs.len() - 1)
            })
        },
        |m| {
            est::vb(m, &vol, &seg, u, sampling, |o, w, t| {
                let mut qs = queries.borrow_mut();
                qs.push((o, w, t));
                vis.answer(qs.len() - 1)
            })
        },
    ) else {
        return;
    };
    let queries = queries.into_inner();
    let u_ok = !u.is_empty() && u.iter().all(|u| (0.0..1.0).contains(u));
    let bc = vol.frame().chord(&seg);
    let f = BoxFrame::new(v[0], v[1], v[2]);
    let q = case.seg.o - case.p;
    let judge = f.in_range() && segment_in_range(q, &case.seg);
    let sigma_t = case.medium.sigma_s + case.medium.sigma_a;
    let k = case.e.map(|e| e.decay * e.length);
    let prefactor = case.medium.sigma_s.powi(3) * ISO * case.weight / f.d_norm;
    let Some(c) = c else {
        if let (Some(b), true, true) = (bc, u_ok, judge) {
            let bound = prefactor
                * b.chord.length()
                * (-(sigma_t * b.chord.s_minus) + 2.0 * k.iter().map(|x| x.abs()).sum::<f64>())
                    .exp();
            let ok = factors_ok(&[
                case.medium.sigma_s,
                case.weight,
                1.0 / f.d_norm,
                b.chord.length(),
                bound,
            ]);
            // As for qb1d, `None` is accepted for an exactly-zero value.
            assert!(
                !(bound < 1e-3 * FUZZ_MAX_MAGNITUDE) || bound == 0.0 || !ok,
                "vb refused the box chord {b:?} (value bound {bound:e})\n{case:?}"
            );
        }
        return;
    };
    let Some(b) = bc else {
        panic!("vb returned {c:?} where the box chord is empty\n{case:?}");
    };
    assert!(u_ok, "vb accepted u = {u:?}\n{case:?}");
    check_contribution(
        "vb",
        case,
        &c,
        &case.seg,
        sampling == ChordSampling::Naive,
        f.in_range(),
    );
    assert!(
        c.chord == b.chord
            && c.shadow_rays as usize == queries.len()
            && queries.len() <= 2 * u.len()
            && queries.len() >= u.len(),
        "vb chord {c:?} is not the box chord {b:?}, or shadow-ray count wrong ({} queries)\n{case:?}",
        queries.len()
    );
    // Walk the queries sample by sample: one, or two if the first was visible.
    let mut qi = 0;
    let mut visible_i = Vec::with_capacity(u.len());
    for &ui in u {
        let s = b.chord.lerp(ui);
        let first = qi;
        let seen_first = vis.answer(qi);
        qi += 1;
        let seen = seen_first && {
            qi += 1;
            vis.answer(qi - 1)
        };
        visible_i.push(seen);
        if !judge || qi > queries.len() {
            continue;
        }
        let x = q + case.seg.w * s;
        let co = f.coords(x);
        let t = f.tols(q, x_scale(q, s), co);
        let cl = co.map(|c| c.clamp(0.0, 1.0));
        let slack: f64 = (0..3)
            .map(|k| (t[k] + (co[k] - cl[k]).abs()) * f.len[k])
            .sum::<f64>()
            + FUZZ_COORD_ULPS * EPS * (case.p.length() + x.length() + f.len.iter().sum::<f64>());
        let (o1, w1, t1) = queries[first];
        assert!(
            (w1 - case.e[1].dir).length() <= FUZZ_COORD_ULPS * EPS
                && t1 >= 0.0
                && t1 <= case.e[1].length * (1.0 + 4.0 * EPS),
            "vb: first leg ({}, {}, {t1:?}) is not along w_b within t_b\n{case:?}",
            lit(o1),
            lit(w1)
        );
        let on_ab = case.p + v[0] * cl[0] + v[1] * cl[1];
        assert!(
            !((o1 + w1 * t1 - on_ab).length() > slack),
            "vb: first leg ends at {} instead of {} (bound {slack:e})\n{case:?}",
            lit(o1 + w1 * t1),
            lit(on_ab)
        );
        if seen_first {
            let (o2, w2, t2) = queries[first + 1];
            assert!(
                (w2 - case.e[2].dir).length() <= FUZZ_COORD_ULPS * EPS
                    && t2 >= 0.0
                    && t2 <= case.e[2].length * (1.0 + 4.0 * EPS),
                "vb: second leg ({}, {}, {t2:?}) is not along w_d within t_d\n{case:?}",
                lit(o2),
                lit(w2)
            );
            assert!(
                !((o2 + w2 * t2 - (case.p + x)).length() > slack),
                "vb: second leg ends at {} instead of the sample {} (bound {slack:e})\n{case:?}",
                lit(o2 + w2 * t2),
                lit(case.p + x)
            );
        }
    }
    if !(iso && judge) {
        return;
    }
    let exponent_at = |s: f64| {
        let co = f.coords(q + case.seg.w * s);
        sigma_t * s + k[0] * co[0] + k[1] * co[1] + k[2] * co[2]
    };
    let (s0, s1) = (b.chord.s_minus, b.chord.s_plus);
    let (e0, e1) = (exponent_at(s0), exponent_at(s1));
    let integral = exp_affine_integral(e0, e1, s0, s1);
    if !factors_ok(&[
        case.medium.sigma_s,
        case.weight,
        1.0 / f.d_norm,
        integral,
        (-e0).exp(),
        (-e1).exp(),
    ]) {
        return;
    }
    let t0 = f.tols(q, x_scale(q, s0), f.coords(q + case.seg.w * s0));
    let rel = value_rel(
        e0.abs() + e1.abs(),
        FUZZ_COORD_ULPS * EPS / f.d_norm + (0..3).map(|i| k[i].abs() * t0[i]).sum::<f64>(),
    );
    if !(rel <= FUZZ_VALUE_MAX_REL) {
        return;
    }
    let all_visible = visible_i.iter().all(|&v| v);
    // The control variate and naive references over the check's own local chord (see
    // `local_chord_ref`): the three slabs `0 ≤ coordinate ≤ 1` in `σ = s − s_c` about
    // the chord's midpoint, the exponent affine in `σ`. (`integral` and `rel` above, over
    // the global chord, stay the gate and V-P0D's bound; the comparisons use these.)
    let s_c = b.chord.lerp(0.5);
    let co_c = f.coords(q + case.seg.w * s_c);
    let t_c = f.tols(q, x_scale(q, s_c), co_c);
    let cw = f.coords(case.seg.w);
    let unit = case.seg.unit_err();
    let rate_err =
        [0, 1, 2].map(|i| coord_tol(1.0, f.len[i], f.d_norm, cw[i]) + unit * cw[i].abs());
    let lr = local_chord_ref(
        &case.seg,
        s_c,
        &[0, 1, 2].map(|i| LocalConstraint {
            a: co_c[i],
            a_err: t_c[i],
            rate: cw[i],
            rate_err: rate_err[i],
            lo: 0.0,
            hi: 1.0,
        }),
    );
    let e_c = sigma_t * s_c + (0..3).map(|i| k[i] * co_c[i]).sum::<f64>();
    let rate_e = sigma_t + (0..3).map(|i| k[i] * cw[i]).sum::<f64>();
    let (l0, l1) = (e_c + rate_e * lr.lo, e_c + rate_e * lr.hi);
    let local_integral = exp_affine_integral(l0, l1, lr.lo, lr.hi);
    let full_l = prefactor * local_integral;
    // As for qb1d: the exponent's terms, the local length's relative error, the ends'
    // position error through the exponent's rate, the rates' errors over σ.
    let rel_l = value_rel(
        l0.abs() + l1.abs(),
        FUZZ_COORD_ULPS * EPS / f.d_norm + (0..3).map(|i| k[i].abs() * t_c[i]).sum::<f64>(),
    ) + lr.len_err / lr.length()
        + rate_e.abs() * (2.0 * lr.pos_err + lr.len_err)
        + (0..3).map(|i| k[i].abs() * rate_err[i]).sum::<f64>() * (lr.lo.abs() + lr.hi.abs());
    let judge_value = rel_l <= FUZZ_VALUE_MAX_REL
        && factors_ok(&[local_integral, (-l0).exp(), (-l1).exp(), lr.length()]);
    let upper = match sampling {
        ChordSampling::ControlVariate => full_l,
        ChordSampling::Naive => prefactor * lr.length() * (-l0.min(l1)).exp(),
    };
    match sampling {
        _ if !judge_value => {}
        // As for qb1d: a partial chord bounds the value above.
        _ if lr.partial => assert!(
            !(c.value > upper * (1.0 + rel_l) + f64::MIN_POSITIVE) || !(upper < FUZZ_MAX_MAGNITUDE),
            "vb {:?} exceeds {upper:?}, its bound over the chord that contains the true one (rel bound {rel_l:e})\n{case:?}",
            c.value
        ),
        ChordSampling::ControlVariate if all_visible => assert!(
            value_close(c.value, full_l, rel_l),
            "vb control variate, all visible: {:?} differs from the closed form {full_l:?} (rel bound {rel_l:e})\n{case:?}",
            c.value
        ),
        ChordSampling::ControlVariate => assert!(
            !(c.value > full_l * (1.0 + rel_l) + f64::MIN_POSITIVE)
                || !(full_l.abs() < FUZZ_MAX_MAGNITUDE),
            "vb control variate with occlusion {:?} exceeds the unoccluded {full_l:?}\n{case:?}",
            c.value
        ),
        ChordSampling::Naive => {
            let exponents = u
                .iter()
                .zip(&visible_i)
                .filter(|&(_, &v)| v)
                .map(|(&ui, _)| e_c + rate_e * lr.lerp(ui));
            // Relative only: vb's check does not yet allow the subnormal terms'
            // absolute error that qb1d's does (and the crate documents for both).
            let (want, _) = naive_estimate(exponents, prefactor, lr.length(), u.len());
            let rel = rel_l + value_rel(l0.abs().max(l1.abs()), 0.0);
            assert!(
                value_close(c.value, want, rel),
                "vb naive {:?} differs from {want:?} (rel bound {rel:e})\n{case:?}",
                c.value
            );
        }
    }
    // V-P0D at the chord's midpoint, camera weight 1, everything visible.
    let s = b.chord.lerp(0.5);
    let m = Medium::new(case.medium.sigma_s, case.medium.sigma_a, Isotropic).unwrap();
    let p0 = est::vp0d(&m, &vol, &seg, (s, 1.0), |_, _, _| true);
    // V-P0D reads the coordinates of the world point `o + s w` (minus `p`), not of the
    // local `(o − p) + s w`: its coordinates carry ε (|o| + |p|) / |edge|, so the
    // predicate's point scale and the value's exponent error use the world size.
    // (A fuzz case at o = p = (61, 61, 61), s = 5e-14 put the sample 10% off in its
    // coordinates, as the ulp of 61 is 7e-15.)
    let xg = case.seg.o.length() + case.p.length() + s.abs() + q.length();
    let co = f.coords(q + case.seg.w * s);
    let tg = f.tols(q, xg, co);
    let member = classify(&[0, 1, 2].map(|k| Constraint {
        value: co[k],
        lo: 0.0,
        hi: 1.0,
        tol: tg[k],
    }));
    let rel = rel + (0..3).map(|i| k[i].abs() * tg[i]).sum::<f64>();
    match p0 {
        Some(p0) => {
            check_contribution("vp0d", case, &p0, &case.seg, true, f.in_range());
            assert!(
                member != Member::Outside,
                "vp0d accepted s = {s:?} outside the volume\n{case:?}"
            );
            // V-P0D leaves Tr(s) to the camera weight (1 here): the edge throughput only.
            let want = prefactor * (-(exponent_at(s) - sigma_t * s)).exp();
            assert!(
                member != Member::Inside || value_close(p0.value, want, rel),
                "vp0d value {:?} differs from {want:?} (rel bound {rel:e})\n{case:?}",
                p0.value
            );
        }
        None => {
            // Only an overflowing value (a growing edge throughput) may be refused.
            let t = (-(exponent_at(s) - sigma_t * s)).exp();
            assert!(
                member != Member::Inside
                    || !factors_ok(&[prefactor, t])
                    || !(prefactor * t < 1e-3 * FUZZ_MAX_MAGNITUDE),
                "vp0d refused s = {s:?} inside the volume\n{case:?}"
            );
        }
    }
}

// ------------------------------------------------------------------------------------
// Dispatch by target name, for the replay test
// ------------------------------------------------------------------------------------

/// Decodes `data` as libfuzzer-sys does for a typed target (`arbitrary_take_rest`;
/// an undecodable input is skipped, as the fuzzer skips it) and runs the check.
fn run<T: for<'a> Arbitrary<'a>>(data: &[u8], check: impl Fn(&T)) {
    if let Ok(input) = T::arbitrary_take_rest(arbitrary::Unstructured::new(data)) {
        check(&input);
    }
}

/// Every fuzz target, by the name of its `fuzz_targets/NAME.rs`.
pub const TARGETS: [&str; 12] = [
    "parallelogram_hit",
    "parallelogram_slab",
    "parallelepiped_chord",
    "ball_chord",
    "cylinder_chord",
    "closest_approach",
    "point_segment_distance",
    "pb3d",
    "bb1d",
    "qb0d",
    "qb1d",
    "vb",
];

/// Runs the check of target `name` on the raw fuzz input `data`; panics on an
/// invariant violation, returns `false` for an unknown target.
pub fn run_target(name: &str, data: &[u8]) -> bool {
    match name {
        "parallelogram_hit" => run(data, |i: &PlaneInput| check_parallelogram_hit(&i.case())),
        "parallelogram_slab" => run(data, |i: &PlaneInput| check_parallelogram_slab(&i.case())),
        "parallelepiped_chord" => run(data, |i: &BoxInput| check_parallelepiped_chord(&i.case())),
        "ball_chord" => run(data, |i: &BallInput| check_ball_chord(&i.case())),
        "cylinder_chord" => run(data, |i: &CylinderInput| check_cylinder_chord(&i.case())),
        "closest_approach" => run(data, |i: &ApproachInput| check_closest_approach(&i.case())),
        "point_segment_distance" => {
            run(data, |i: &PointDistInput| {
                check_point_segment_distance(&i.case())
            });
        }
        "pb3d" => run(data, |i: &Pb3dInput| check_pb3d(&i.case())),
        "bb1d" => run(data, |i: &Bb1dInput| check_bb1d(&i.case())),
        "qb0d" => run(data, |i: &PlaneEstInput| check_qb0d(&i.case())),
        "qb1d" => run(data, |i: &PlaneEstInput| check_qb1d(&i.case())),
        "vb" => run(data, |i: &VolumeEstInput| check_vb(&i.case())),
        _ => return false,
    }
    true
}
