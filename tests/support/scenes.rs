//! Random scenes and exact references for the statistical tests (`tests/unbiased.rs`).
//!
//! - [`Draw`]: configurations from a fixed seed (uniforms from `Pcg64Mcg` through the
//!   crate's `random::uniform`).
//! - [`Occluder`]: walls, solid half-spaces and finite rectangles, with the visibility
//!   predicate handed to the estimators *and* the exact places along a camera segment
//!   where that predicate can change ([`Occluder::cuts`]), derived here from the
//!   occluder's geometry.
//! - [`PlaneScene`], [`VolumeScene`]: a photon plane or volume, a medium, a camera
//!   segment that crosses, grazes, clips or misses it, and occluders that cut it; with
//!   the chord, plane/volume coordinates and integrand written out here from the
//!   `DESIGN.md` table (nothing is read back from the crate's geometry).
//! - [`quad`], [`Pieces`]: piecewise double-exponential quadrature between the cuts.
//! - [`Summary`], [`Ledger`]: Monte Carlo means and the `|mean − exact| < 5 σ̂/√N` rule,
//!   with the z-scores of a whole family.

use core::f64::consts::PI;

use glam::DVec3;
use photon_kernels::estimator::{Edge, PhotonPlane, PhotonVolume};
use photon_kernels::geometry::Segment;
use photon_kernels::random::uniform;
use rand_core::Rng;
use rand_pcg::Pcg64Mcg;

use super::tolerance::{
    UNBIASED_CHI2_SIGMA, UNBIASED_ENDPOINT_REL, UNBIASED_FLOOR_REL, UNBIASED_QUAD_REL,
    UNBIASED_SIGMA, UNBIASED_SKEW_ROOT_N,
};

// ------------------------------------------------------------------------------------
// Sizes and seeds

/// `PHOTON_TESTS_HEAVY=1` asks for the long statistical runs.
pub fn heavy() -> bool {
    std::env::var("PHOTON_TESTS_HEAVY").is_ok_and(|v| v == "1")
}

/// Configurations per family: `n`, ×4 when heavy.
pub fn configs(n: usize) -> usize {
    if heavy() { 4 * n } else { n }
}

/// Samples per configuration: `n`, ×10 when heavy.
pub fn samples(n: usize) -> usize {
    if heavy() { 10 * n } else { n }
}

/// A seeded source of uniforms and of the shapes drawn from them.
pub struct Draw(Pcg64Mcg);

impl Draw {
    pub fn new(seed: u128) -> Self {
        Self(Pcg64Mcg::new(seed))
    }

    /// A generator for one configuration's samples, seeded from this one, so that the
    /// samples of configuration `i` do not depend on how many were drawn before it.
    pub fn fork(&mut self) -> Self {
        let hi = self.0.next_u64() as u128;
        let lo = self.0.next_u64() as u128;
        Self::new((hi << 64) | lo)
    }

    /// A uniform in `[0, 1)`.
    pub fn u(&mut self) -> f64 {
        uniform(&mut self.0)
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.u()
    }

    /// Log-uniform in `[lo, hi]`.
    pub fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.u()).exp()
    }

    pub fn below(&mut self, n: usize) -> usize {
        ((self.u() * n as f64) as usize).min(n - 1)
    }

    pub fn coin(&mut self, p: f64) -> bool {
        self.u() < p
    }

    pub fn sign(&mut self) -> f64 {
        if self.coin(0.5) { 1.0 } else { -1.0 }
    }

    /// A direction uniform on the sphere (density `1/(4π)`).
    pub fn dir(&mut self) -> DVec3 {
        sphere(self.u(), self.u())
    }

    /// A point uniform in the cube `[-h, h]³`.
    pub fn cube(&mut self, h: f64) -> DVec3 {
        DVec3::new(self.range(-h, h), self.range(-h, h), self.range(-h, h))
    }
}

/// The uniform-sphere map `z = 1 − 2u₁`, `φ = 2π u₂`: density `1/(4π)` per steradian.
pub fn sphere(u1: f64, u2: f64) -> DVec3 {
    let z = 1.0 - 2.0 * u1;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (2.0 * PI * u2).sin_cos();
    DVec3::new(r * c, r * s, z)
}

/// A unit vector orthogonal to the unit `n`.
pub fn perpendicular(n: DVec3) -> DVec3 {
    let t = if n.x.abs() < 0.6 { DVec3::X } else { DVec3::Y };
    (t - n * t.dot(n)).normalize()
}

/// `a · (b × c)`.
pub fn det3(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.dot(b.cross(c))
}

/// A float with its bits, for replaying a failure.
pub fn hx(x: f64) -> String {
    format!("{x:?} (0x{:016x})", x.to_bits())
}

/// A vector with its bits.
pub fn hv(v: DVec3) -> String {
    format!("[{}, {}, {}]", hx(v.x), hx(v.y), hx(v.z))
}

// ------------------------------------------------------------------------------------
// Affine functions of the segment parameter

/// `c0 + c1 s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lin {
    pub c0: f64,
    pub c1: f64,
}

impl Lin {
    pub fn at(&self, s: f64) -> f64 {
        self.c0 + self.c1 * s
    }

    fn sub(self, o: Lin) -> Lin {
        Lin {
            c0: self.c0 - o.c0,
            c1: self.c1 - o.c1,
        }
    }

    /// Coefficients `[k0, k1, k2]` of the product of two affine functions.
    fn mul(self, o: Lin) -> [f64; 3] {
        [
            self.c0 * o.c0,
            self.c0 * o.c1 + self.c1 * o.c0,
            self.c1 * o.c1,
        ]
    }

    /// Where it vanishes, if anywhere.
    fn root(self, out: &mut Vec<f64>) {
        if self.c1 != 0.0 {
            out.push(-self.c0 / self.c1);
        }
    }
}

/// A point moving affinely with `s`: `at0 + rate s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    pub at0: DVec3,
    pub rate: DVec3,
}

impl Line {
    pub fn fixed(p: DVec3) -> Self {
        Self {
            at0: p,
            rate: DVec3::ZERO,
        }
    }

    pub fn at(&self, s: f64) -> DVec3 {
        self.at0 + self.rate * s
    }

    /// `(p(s) − q) · n` as an affine function.
    fn along(&self, q: DVec3, n: DVec3) -> Lin {
        Lin {
            c0: (self.at0 - q).dot(n),
            c1: self.rate.dot(n),
        }
    }
}

/// The real roots of `k2 s² + k1 s + k0` (the stable pair of formulas); for a negative
/// discriminant the vertex, so that a near-tangency (rounded to no root) still splits
/// the interval there.
fn quadratic_roots([k0, k1, k2]: [f64; 3], out: &mut Vec<f64>) {
    if k2 == 0.0 {
        Lin { c0: k0, c1: k1 }.root(out);
        return;
    }
    let disc = k1 * k1 - 4.0 * k2 * k0;
    if disc < 0.0 {
        out.push(-k1 / (2.0 * k2));
        return;
    }
    let q = -0.5 * (k1 + k1.signum() * disc.sqrt());
    if q != 0.0 {
        out.push(q / k2);
        out.push(k0 / q);
    } else {
        out.push(0.0);
    }
}

// ------------------------------------------------------------------------------------
// Occluders

/// Something that blocks shadow rays. A shadow ray from `o` along unit `w` for `t` is
/// the closed segment `[o, o + t w]`; it is blocked iff that segment crosses the
/// occluder.
#[derive(Clone, Copy, Debug)]
pub enum Occluder {
    /// The thin infinite wall `n · x = c`: blocked iff the endpoints are on strictly
    /// opposite sides.
    Wall { n: DVec3, c: f64 },
    /// The solid half-space `n · x > c`: blocked iff an endpoint is inside (a half-space
    /// and its complement are convex, so a segment meets it iff an endpoint does).
    HalfSpace { n: DVec3, c: f64 },
    /// The thin rectangle `q + x u + y v`, `|x| ≤ hu`, `|y| ≤ hv` (`u`, `v` orthonormal):
    /// blocked iff the endpoints are on strictly opposite sides of its plane and the
    /// crossing point is inside.
    Rect {
        q: DVec3,
        u: DVec3,
        v: DVec3,
        hu: f64,
        hv: f64,
    },
}

impl Occluder {
    /// Whether the shadow ray of the estimators' visibility closure is blocked.
    pub fn blocks(&self, o: DVec3, w: DVec3, t: f64) -> bool {
        self.blocks_segment(o, o + w * t)
    }

    /// Whether the segment `[p0, p1]` is blocked.
    pub fn blocks_segment(&self, p0: DVec3, p1: DVec3) -> bool {
        match *self {
            Occluder::Wall { n, c } => {
                let (f, g) = (n.dot(p0) - c, n.dot(p1) - c);
                f * g < 0.0
            }
            Occluder::HalfSpace { n, c } => n.dot(p0) > c || n.dot(p1) > c,
            Occluder::Rect { q, u, v, hu, hv } => {
                let n = u.cross(v);
                let (f, g) = ((p0 - q).dot(n), (p1 - q).dot(n));
                let opposite_sides = f * g < 0.0;
                if !opposite_sides {
                    return false;
                }
                let hit = p0 + (p1 - p0) * (f / (f - g)) - q;
                hit.dot(u).abs() <= hu && hit.dot(v).abs() <= hv
            }
        }
    }

    /// Every `s` at which `blocks_segment(p0(s), p1(s))` can change, for endpoints
    /// moving affinely with `s` (a superset: extra cuts only split smooth pieces).
    ///
    /// With `f(s) = (p0 − q)·n`, `g(s) = (p1 − q)·n` (affine), the side tests change at
    /// the roots of `f` and `g`. For the rectangle, the crossing point is
    /// `(f p1 − g p0)/(f − g)`, so its coordinate along an axis `e` is
    /// `(f E − g O)/(f − g)` with `E = (p1 − q)·e`, `O = (p0 − q)·e`; it meets the
    /// edge `±h` where the quadratic `f E − g O ∓ h (f − g)` vanishes.
    pub fn cuts(&self, p0: Line, p1: Line, out: &mut Vec<f64>) {
        match *self {
            Occluder::Wall { n, c } | Occluder::HalfSpace { n, c } => {
                let q = n * c;
                p0.along(q, n).root(out);
                p1.along(q, n).root(out);
            }
            Occluder::Rect { q, u, v, hu, hv } => {
                let n = u.cross(v);
                let f = p0.along(q, n);
                let g = p1.along(q, n);
                f.root(out);
                g.root(out);
                for (e, h) in [(u, hu), (v, hv)] {
                    let fe = f.mul(p1.along(q, e));
                    let go = g.mul(p0.along(q, e));
                    let fg = f.sub(g);
                    for sign in [-1.0, 1.0] {
                        quadratic_roots(
                            [
                                fe[0] - go[0] + sign * h * fg.c0,
                                fe[1] - go[1] + sign * h * fg.c1,
                                fe[2] - go[2],
                            ],
                            out,
                        );
                    }
                }
            }
        }
    }

    /// The parameter where the camera line `o + s w` crosses the occluder's plane,
    /// if it does: the one cut in `s` that does not move with the shadow rays' origin.
    pub fn fixed_cut(&self, o: DVec3, w: DVec3, out: &mut Vec<f64>) {
        let (q, n) = match *self {
            Occluder::Wall { n, c } | Occluder::HalfSpace { n, c } => (n * c, n),
            Occluder::Rect { q, u, v, .. } => (q, u.cross(v)),
        };
        Line { at0: o, rate: w }.along(q, n).root(out);
    }

    /// For shadow segments from a vertex `p(t)` moving affinely with `t` to the camera
    /// points `y(s) = o + s w`: every `t` at which the blocked set of `s` can change
    /// shape, so that `t ↦ ∫ (…) V(t, s) ds` is smooth between them. `fixed` lists the
    /// parameters that cuts must not cross unnoticed: the ends of the `s` range and
    /// every occluder's [`fixed_cut`](Self::fixed_cut). (With several occluders, the
    /// moving cuts of two rectangles can also cross each other; callers use at most one
    /// rectangle.)
    ///
    /// For fixed `t` the cuts in `s` (from [`cuts`](Self::cuts) with `p0` fixed) are the
    /// crossing of the camera line with the occluder's plane (fixed) and, for the
    /// rectangle, with the four planes through `p(t)` and an edge line. The blocked
    /// interval changes its form where two of those crossings meet or one meets a fixed
    /// parameter: where the camera line meets the line through `p(t)` and a corner, or
    /// the line through `p(t)` parallel to a pair of opposite edges, or where an edge
    /// plane passes through `y(s_f)` for a fixed `s_f`; and where `p(t)` crosses the
    /// occluder's plane. Each is `det[·] = 0` with `p(t)` in one column: affine in `t`.
    pub fn vertex_cuts(&self, p: Line, o: DVec3, w: DVec3, fixed: &[f64], out: &mut Vec<f64>) {
        // det3(p(t) − a, b, c) = 0.
        let plane_root = |a: DVec3, b: DVec3, c: DVec3, out: &mut Vec<f64>| {
            Lin {
                c0: det3(p.at0 - a, b, c),
                c1: det3(p.rate, b, c),
            }
            .root(out)
        };
        match *self {
            Occluder::Wall { n, c } | Occluder::HalfSpace { n, c } => {
                p.along(n * c, n).root(out);
            }
            Occluder::Rect { q, u, v, hu, hv } => {
                let n = u.cross(v);
                p.along(q, n).root(out);
                let special: Vec<DVec3> = fixed.iter().map(|&s| o + w * s).collect();
                for (su, sv) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                    let corner = q + u * (su * hu) + v * (sv * hv);
                    plane_root(corner, w, o - corner, out);
                }
                let edges = [
                    (q + u * hu, v),
                    (q - u * hu, v),
                    (q + v * hv, u),
                    (q - v * hv, u),
                ];
                for (pe, de) in edges {
                    for &y in &special {
                        plane_root(pe, de, y - pe, out);
                    }
                }
                plane_root(o, v, w, out);
                plane_root(o, u, w, out);
            }
        }
    }

    /// A random occluder whose boundary passes through the point `p` (the plane of a
    /// wall or half-space; an edge of a rectangle), of size about `size`.
    pub fn random(d: &mut Draw, p: DVec3, size: f64) -> Self {
        let n = d.dir();
        match d.below(3) {
            0 => Occluder::Wall { n, c: n.dot(p) },
            1 => Occluder::HalfSpace { n, c: n.dot(p) },
            _ => {
                let u = perpendicular(n);
                let v = n.cross(u);
                let (hu, hv) = (size * d.range(0.1, 0.6), size * d.range(0.1, 0.6));
                Occluder::Rect {
                    q: p + u * (hu * d.sign()) + v * (hv * d.range(-1.0, 1.0)),
                    u,
                    v,
                    hu,
                    hv,
                }
            }
        }
    }

    fn describe(&self) -> String {
        match *self {
            Occluder::Wall { n, c } => format!("Wall {{ n: {}, c: {} }}", hv(n), hx(c)),
            Occluder::HalfSpace { n, c } => {
                format!("HalfSpace {{ n: {}, c: {} }}", hv(n), hx(c))
            }
            Occluder::Rect { q, u, v, hu, hv: h } => format!(
                "Rect {{ q: {}, u: {}, v: {}, hu: {}, hv: {} }}",
                hv(q),
                hv(u),
                hv(v),
                hx(hu),
                hx(h)
            ),
        }
    }
}

/// Whether any occluder blocks the segment.
pub fn blocked(occ: &[Occluder], p0: DVec3, p1: DVec3) -> bool {
    occ.iter().any(|o| o.blocks_segment(p0, p1))
}

/// The estimators' visibility closure over a set of occluders.
pub fn visibility(occ: &[Occluder]) -> impl FnMut(DVec3, DVec3, f64) -> bool + '_ {
    move |o, w, t| !occ.iter().any(|x| x.blocks(o, w, t))
}

// ------------------------------------------------------------------------------------
// Quadrature

/// `∫_a^b f` by double-exponential quadrature on `panels` equal panels, each to a
/// relative target of `UNBIASED_QUAD_REL` of its own size `|f(mid)| · width`.
pub fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let nonempty = b > a;
    if !nonempty {
        return 0.0;
    }
    let panels = panels.max(1);
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|i| {
            let lo = a + h * i as f64;
            let hi = if i + 1 == panels { b } else { lo + h };
            let size = f(0.5 * (lo + hi)).abs() * (hi - lo);
            let target = (UNBIASED_QUAD_REL * size).max(f64::MIN_POSITIVE);
            quadrature::double_exponential::integrate(&f, lo, hi, target).integral
        })
        .sum()
}

/// Panels for a piece of length `len` whose integrand's logarithm changes at `rate`
/// per unit and whose geometry varies on the length `feature`: optical depth and
/// relative length ≤ 1/2 per panel.
pub fn panels(len: f64, rate: f64, feature: f64) -> usize {
    let n = (2.0 * len * rate.abs()).max(2.0 * len / feature).ceil();
    (n as usize).clamp(1, 400)
}

/// The interval `[lo, hi]` split at the cuts inside it.
pub struct Pieces(pub Vec<f64>);

impl Pieces {
    pub fn new(lo: f64, hi: f64, cuts: &[f64]) -> Self {
        let mut b: Vec<f64> = cuts
            .iter()
            .copied()
            .filter(|&c| c.is_finite() && c > lo && c < hi)
            .collect();
        b.push(lo);
        b.push(hi);
        b.sort_by(f64::total_cmp);
        b.dedup();
        Self(b)
    }

    pub fn iter(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.0.windows(2).map(|w| (w[0], w[1]))
    }
}

/// The value a piecewise-constant predicate takes on `(lo, hi)`, read at the midpoint
/// and checked at four more interior points: a missed cut panics here instead of
/// silently corrupting a reference.
pub fn piece_value(lo: f64, hi: f64, pred: impl Fn(f64) -> bool) -> bool {
    let mid = pred(0.5 * (lo + hi));
    // Pieces at rounding level of the cuts (near-tangent roots) are not checked.
    if hi - lo > 1e-9 * (1.0 + lo.abs().max(hi.abs())) {
        for f in [0.02, 0.2, 0.8, 0.98] {
            assert_eq!(
                pred(lo + f * (hi - lo)),
                mid,
                "reference bug: visibility changes inside ({lo:?}, {hi:?}) at fraction {f}"
            );
        }
    }
    mid
}

/// The skewness of a single-sample estimate `x(s, V(s))` with `s ~ pdf` on `[lo, hi]`,
/// `V` piecewise constant between `cuts`: central moments by quadrature over the
/// pieces (`rate`, `feature` as in [`panels`], for the smoothness of `x`).
///
/// The 5σ rule rests on the normal approximation of the mean; its first correction
/// (Edgeworth) is `skew / √N`, large for estimates that are rare spikes (an integrand
/// peaked where its sampling density is small).
#[allow(clippy::too_many_arguments)]
pub fn skewness(
    lo: f64,
    hi: f64,
    cuts: &[f64],
    visible: impl Fn(f64) -> bool,
    pdf: impl Fn(f64) -> f64,
    x: impl Fn(f64, bool) -> f64,
    rate: f64,
    feature: f64,
) -> f64 {
    let pieces: Vec<(f64, f64, bool)> = Pieces::new(lo, hi, cuts)
        .iter()
        .map(|(a, b)| (a, b, piece_value(a, b, &visible)))
        .collect();
    let moment = |k: i32, mu: f64| -> f64 {
        pieces
            .iter()
            .map(|&(a, b, v)| {
                let n = panels(b - a, rate * f64::from(k.max(1)), feature);
                quad(|s| pdf(s) * (x(s, v) - mu).powi(k), a, b, n)
            })
            .sum()
    };
    let mu = moment(1, 0.0);
    let m2 = moment(2, mu);
    // A constant estimate (to rounding) has no skew; NaN cannot occur for finite x.
    let spread = m2 > 1e-24 * mu * mu;
    if !spread {
        return 0.0;
    }
    moment(3, mu) / (m2 * m2.sqrt())
}

/// Samples for a configuration: `n`, raised so that `|skew| / √N ≤ UNBIASED_SKEW_ROOT_N`;
/// `None` if that needs more than 20 `n` (the configuration is then skipped and
/// counted).
pub fn clt_samples(skew: f64, n: usize) -> Option<usize> {
    let need = (skew / UNBIASED_SKEW_ROOT_N).powi(2).ceil();
    if need > 20.0 * n as f64 {
        None
    } else {
        Some(n.max(need as usize))
    }
}

/// `∫ V(s) T(s) ds` over `[lo, hi]`, with `V` piecewise constant between `cuts` and
/// `T = exp(−e(s))` for the affine exponent `e`; also `∫ T` and the occluded length.
pub struct ChordReference {
    /// `∫ V T`.
    pub visible: f64,
    /// `∫ T`.
    pub total: f64,
    /// `∫ V T²`, `∫ T²`, for variances.
    pub visible_sq: f64,
    pub total_sq: f64,
    /// Occluded length / chord length.
    pub occluded_fraction: f64,
    /// `max T` on the chord.
    pub peak: f64,
}

impl ChordReference {
    pub fn new(
        lo: f64,
        hi: f64,
        exponent: Lin,
        feature: f64,
        cuts: &[f64],
        visible: impl Fn(f64) -> bool,
    ) -> Self {
        let t = |s: f64| (-exponent.at(s)).exp();
        let t2 = |s: f64| (-2.0 * exponent.at(s)).exp();
        let mut r = Self {
            visible: 0.0,
            total: 0.0,
            visible_sq: 0.0,
            total_sq: 0.0,
            occluded_fraction: 0.0,
            peak: t(lo).max(t(hi)),
        };
        let mut occluded = 0.0;
        for (a, b) in Pieces::new(lo, hi, cuts).iter() {
            let n = panels(b - a, exponent.c1, feature);
            let (i1, i2) = (quad(t, a, b, n), quad(t2, a, b, n));
            r.total += i1;
            r.total_sq += i2;
            if piece_value(a, b, &visible) {
                r.visible += i1;
                r.visible_sq += i2;
            } else {
                occluded += b - a;
            }
        }
        r.occluded_fraction = if hi > lo { occluded / (hi - lo) } else { 0.0 };
        r
    }
}

// ------------------------------------------------------------------------------------
// Media

/// A phase function chosen at run time; the estimators are generic, so the tests
/// dispatch on this.
#[derive(Clone, Copy, Debug)]
pub enum PhaseChoice {
    Iso,
    Hg(f64),
}

impl PhaseChoice {
    pub fn random(d: &mut Draw, g_max: f64) -> Self {
        if d.coin(0.5) {
            PhaseChoice::Iso
        } else {
            PhaseChoice::Hg(d.range(-g_max, g_max))
        }
    }

    /// `f_p(cos)` from the textbook formulas (`DESIGN.md`, Notation), written here.
    pub fn value(&self, cos: f64) -> f64 {
        match *self {
            PhaseChoice::Iso => 1.0 / (4.0 * PI),
            PhaseChoice::Hg(g) => {
                let d = 1.0 + g * g - 2.0 * g * cos;
                (1.0 - g * g) / (4.0 * PI * d * d.sqrt())
            }
        }
    }
}

/// A homogeneous medium of the scenes.
#[derive(Clone, Copy, Debug)]
pub struct Fog {
    pub sigma_s: f64,
    pub sigma_a: f64,
    pub phase: PhaseChoice,
}

impl Fog {
    /// Extinction `σ_s + σ_a` (the crate's `Medium` adds the same two floats).
    pub fn sigma_t(&self) -> f64 {
        self.sigma_s + self.sigma_a
    }

    pub fn random(d: &mut Draw, sigma_t: f64, g_max: f64) -> Self {
        let albedo = d.range(0.3, 1.0);
        Self {
            sigma_s: albedo * sigma_t,
            sigma_a: (1.0 - albedo) * sigma_t,
            phase: PhaseChoice::random(d, g_max),
        }
    }

    pub fn describe(&self) -> String {
        format!(
            "sigma_s {}, sigma_a {}, phase {:?}",
            hx(self.sigma_s),
            hx(self.sigma_a),
            self.phase
        )
    }
}

// ------------------------------------------------------------------------------------
// Camera segments

/// How a camera segment meets a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Approach {
    /// Through the interior, at a steep angle.
    Cross,
    /// Nearly parallel to the plane or to a pair of faces (`|w_c · n̂|` down to 1e-4).
    Graze,
    /// Through a point within 1e-3..1e-7 of an edge or face.
    Edge,
    /// Not at all, with margin (the line misses, or the segment ends before it).
    Miss,
}

impl Approach {
    pub fn random(d: &mut Draw) -> Self {
        [Self::Cross, Self::Graze, Self::Edge, Self::Miss][d.below(4)]
    }
}

/// Builds a camera segment along `w_c` through `target` whose line meets the
/// primitive on `line_chord` (offsets from `target`, `None` for a line that misses):
/// the camera vertex is placed at optical depth ≤ 5 before the chord, and the segment
/// sometimes starts or ends inside the chord. Returns the segment parts.
pub fn place_segment(
    d: &mut Draw,
    target: DVec3,
    w_c: DVec3,
    line_chord: Option<(f64, f64)>,
    sigma_t: f64,
    miss_by_ending: bool,
) -> (DVec3, f64, f64) {
    match line_chord {
        Some((l0, l1)) => {
            let len = l1 - l0;
            // Distance from the camera vertex to the chord's start.
            let entry = (d.range(0.0, 5.0) / sigma_t).min(d.range(0.2, 3.0));
            let o = target - w_c * (entry - l0);
            if miss_by_ending {
                // The segment stops short of the chord by at least 10% of the entry.
                return (o, 0.0, entry * d.range(0.0, 0.9));
            }
            let s_min = if d.coin(0.15) {
                entry + len * d.range(0.0, 0.5)
            } else {
                entry * d.range(0.0, 1.0)
            };
            let s_max = if d.coin(0.2) {
                entry + len * d.range(0.5, 1.0)
            } else {
                entry + len + d.range(0.0, 2.0)
            };
            (o, s_min, s_max.max(s_min))
        }
        None => {
            let back = d.range(0.5, 3.0);
            (target - w_c * back, 0.0, back + d.range(0.0, 3.0))
        }
    }
}

/// `[lo, hi] ∩ {s : lo_i ≤ c_i(s) ≤ hi_i}`, a clip of affine coordinates written here.
pub fn clip(lo: f64, hi: f64, constraints: &[(Lin, f64, f64)]) -> Option<(f64, f64)> {
    let (mut a, mut b) = (lo, hi);
    for &(c, l, h) in constraints {
        if c.c1 == 0.0 {
            if !(l <= c.c0 && c.c0 <= h) {
                return None;
            }
        } else {
            let (x, y) = ((l - c.c0) / c.c1, (h - c.c0) / c.c1);
            a = a.max(x.min(y));
            b = b.min(x.max(y));
        }
    }
    (a <= b).then_some((a, b))
}

/// A random edge decay for an edge of `length`: short (0), long (`σ_t`) or chromatic
/// (`σ_t · [−0.5, 1]`); capped at an edge optical depth of 20, where a long edge of a
/// dense medium would underflow every value to 0 and test nothing.
pub fn random_decay(d: &mut Draw, sigma_t: f64, length: f64) -> f64 {
    let k = sigma_t.min(20.0 / length);
    match d.below(3) {
        0 => 0.0,
        1 => k,
        _ => k * d.range(-0.5, 1.0),
    }
}

/// A fraction within 1e-3..0.3 of 0 or of 1.
pub fn near_an_end(d: &mut Draw) -> f64 {
    let t = d.log_range(1e-3, 0.3);
    if d.coin(0.5) { t } else { 1.0 - t }
}

/// Draws occluders through points from `anchor` until the occluded fraction of the
/// chord (from `occluded_fraction`) is in `[p_min, 1 − p_min]` (so that `N p_min`
/// samples see each side), at most 30 tries. A draw that leaves the chord fully visible
/// or fully occluded is kept with probability 0.08 (so partial occlusion dominates and
/// the other two still occur); one with a fraction in `(0, p_min)` or `(1 − p_min, 1)`
/// never is. None if all tries fail.
pub fn admissible_occluders(
    d: &mut Draw,
    p_min: f64,
    size: f64,
    mut anchor: impl FnMut(&mut Draw) -> DVec3,
    occluded_fraction: impl Fn(&[Occluder]) -> f64,
) -> Vec<Occluder> {
    for _ in 0..30 {
        let count = [0, 1, 1, 2, 2][d.below(5)];
        let occ: Vec<Occluder> = (0..count)
            .map(|_| {
                let p = anchor(d);
                Occluder::random(d, p, size)
            })
            .collect();
        let f = occluded_fraction(&occ);
        if (p_min..=1.0 - p_min).contains(&f) || ((f == 0.0 || f == 1.0) && d.coin(0.08)) {
            return occ;
        }
    }
    Vec::new()
}

// ------------------------------------------------------------------------------------
// Photon planes

/// A photon plane `x + α A + β B` (`A = t_a w_a`, `B = t_b w_b`), a medium, a camera
/// segment and occluders.
#[derive(Clone, Debug)]
pub struct PlaneScene {
    pub x: DVec3,
    pub a: Edge,
    pub b: Edge,
    pub weight: f64,
    pub fog: Fog,
    pub r: f64,
    pub o: DVec3,
    pub w_c: DVec3,
    pub s_min: f64,
    pub s_max: f64,
    pub approach: Approach,
    pub occluders: Vec<Occluder>,
}

impl PlaneScene {
    fn edge_vectors(&self) -> (DVec3, DVec3) {
        (self.a.dir * self.a.length, self.b.dir * self.b.length)
    }

    /// `(α, β, h)` of the foot point of `y(s)`, affine in `s`, by Cramer's rule on
    /// `y − x = α A + β B + h n̂`.
    pub fn coords(&self) -> [Lin; 3] {
        plane_coords(self.x, self.edge_vectors(), self.o, self.w_c)
    }

    /// The chord of the segment through the slab `|h| ≤ r`, `α, β ∈ [0, 1]`.
    pub fn chord(&self) -> Option<(f64, f64)> {
        let [al, be, h] = self.coords();
        clip(
            self.s_min,
            self.s_max,
            &[(h, -self.r, self.r), (al, 0.0, 1.0), (be, 0.0, 1.0)],
        )
    }

    /// The shadow-ray endpoints along the chord: from `x + α A` to `x + α A + β B`.
    pub fn legs(&self) -> (Line, Line) {
        let (a, b) = self.edge_vectors();
        let [al, be, _] = self.coords();
        let p0 = Line {
            at0: self.x + a * al.c0,
            rate: a * al.c1,
        };
        let p1 = Line {
            at0: p0.at0 + b * be.c0,
            rate: p0.rate + b * be.c1,
        };
        (p0, p1)
    }

    pub fn visible_at(&self, occ: &[Occluder], s: f64) -> bool {
        let (p0, p1) = self.legs();
        !blocked(occ, p0.at(s), p1.at(s))
    }

    /// The exponent of `T(s) Tr(s)`: `k_a t_a α(s) + k_b t_b β(s) + σ_t s`.
    pub fn exponent(&self) -> Lin {
        let [al, be, _] = self.coords();
        let (ka, kb) = (self.a.decay * self.a.length, self.b.decay * self.b.length);
        Lin {
            c0: ka * al.c0 + kb * be.c0,
            c1: ka * al.c1 + kb * be.c1 + self.fog.sigma_t(),
        }
    }

    /// The Q-B1D prefactor `σ_s² f_p(w_b · −w_c) Φ / (2r |w_a × w_b|)` (`DESIGN.md`).
    pub fn prefactor(&self) -> f64 {
        let f = self.fog.phase.value(-self.b.dir.dot(self.w_c));
        self.fog.sigma_s * self.fog.sigma_s * f * self.weight
            / (2.0 * self.r * self.a.dir.cross(self.b.dir).length())
    }

    /// The exact chord integral `∫ V T Tr` with its companions, or `None` off the slab.
    pub fn reference(&self) -> Option<ChordReference> {
        self.reference_with(&self.occluders)
    }

    /// The visibility cuts of the occluders along the segment.
    pub fn cuts(&self, occ: &[Occluder]) -> Vec<f64> {
        let (p0, p1) = self.legs();
        let mut cuts = Vec::new();
        for o in occ {
            o.cuts(p0, p1, &mut cuts);
        }
        cuts
    }

    pub fn reference_with(&self, occ: &[Occluder]) -> Option<ChordReference> {
        let (lo, hi) = self.chord()?;
        let cuts = self.cuts(occ);
        Some(ChordReference::new(
            lo,
            hi,
            self.exponent(),
            self.a.length.min(self.b.length),
            &cuts,
            |s| self.visible_at(occ, s),
        ))
    }

    pub fn plane(&self) -> PhotonPlane {
        PhotonPlane::new(self.x, self.a, self.b, self.weight).expect("valid plane")
    }

    pub fn segment(&self) -> Segment {
        Segment::new(self.o, self.w_c, self.s_min, self.s_max).expect("valid segment")
    }

    pub fn describe(&self) -> String {
        let occ: Vec<String> = self.occluders.iter().map(Occluder::describe).collect();
        format!(
            "{:?}: x {}, a {{ dir {}, len {}, decay {} }}, b {{ dir {}, len {}, decay {} }}, \
             weight {}, {}, r {}, segment o {} w_c {} s [{}, {}], occluders [{}]",
            self.approach,
            hv(self.x),
            hv(self.a.dir),
            hx(self.a.length),
            hx(self.a.decay),
            hv(self.b.dir),
            hx(self.b.length),
            hx(self.b.decay),
            hx(self.weight),
            self.fog.describe(),
            hx(self.r),
            hv(self.o),
            hv(self.w_c),
            hx(self.s_min),
            hx(self.s_max),
            occ.join(", ")
        )
    }

    /// A random scene; `p_min` as in [`admissible_occluders`].
    pub fn random(d: &mut Draw, p_min: f64) -> Self {
        let x = d.cube(1.0);
        let w_a = d.dir();
        let w_b = loop {
            let w = d.dir();
            if w.dot(w_a).abs() < 0.95 {
                break w;
            }
        };
        let (t_a, t_b) = (d.log_range(0.3, 3.0), d.log_range(0.3, 3.0));
        let (a_vec, b_vec) = (w_a * t_a, w_b * t_b);
        let n = a_vec.cross(b_vec).normalize();
        let r = d.log_range(0.01, 0.3);
        let approach = Approach::random(d);
        let (mut alpha, mut beta) = (d.range(0.05, 0.95), d.range(0.05, 0.95));
        match approach {
            Approach::Edge => {
                let eps = d.log_range(1e-7, 1e-3) * d.sign();
                if d.coin(0.5) {
                    alpha = if d.coin(0.5) { eps.abs() } else { 1.0 + eps };
                } else {
                    beta = if d.coin(0.5) { -eps } else { 1.0 - eps.abs() };
                }
            }
            Approach::Miss => alpha = d.range(1.3, 2.0) * d.sign(),
            _ => {}
        }
        let h = r * d.range(-0.9, 0.9);
        let target = x + a_vec * alpha + b_vec * beta + n * h;
        let w_c = match approach {
            Approach::Graze => {
                let cos = d.log_range(1e-4, 3e-2);
                let t = perpendicular(n);
                let phi = d.range(0.0, 2.0 * PI);
                let t = t * phi.cos() + n.cross(t) * phi.sin();
                (n * (cos * d.sign()) + t * (1.0 - cos * cos).sqrt()).normalize()
            }
            _ => loop {
                let w = d.dir();
                if w.dot(n).abs() > 0.3 {
                    break w;
                }
            },
        };
        let [al, be, hh] = plane_coords(x, (a_vec, b_vec), target, w_c);
        let line = clip(-1e6, 1e6, &[(hh, -r, r), (al, 0.0, 1.0), (be, 0.0, 1.0)]);
        let tau = d.log_range(1e-3, 1e2);
        let sigma_t = tau / line.map_or(1.0, |(l0, l1)| (l1 - l0).max(1e-300));
        let miss_by_ending = line.is_some() && approach == Approach::Miss;
        let (o, s_min, s_max) = place_segment(d, target, w_c, line, sigma_t, miss_by_ending);
        let fog = Fog::random(d, sigma_t, 0.9);
        let a = Edge {
            dir: w_a,
            length: t_a,
            decay: random_decay(d, sigma_t, t_a),
        };
        let b = Edge {
            dir: w_b,
            length: t_b,
            decay: random_decay(d, sigma_t, t_b),
        };
        let mut scene = Self {
            x,
            a,
            b,
            weight: d.range(0.5, 2.0),
            fog,
            r,
            o,
            w_c,
            s_min,
            s_max,
            approach,
            occluders: Vec::new(),
        };
        let size = t_a.max(t_b);
        let chord = scene.chord();
        let (p0, p1) = scene.legs();
        scene.occluders = admissible_occluders(
            d,
            p_min,
            size,
            |d| match chord {
                // Mostly on the shadow ray of a chord point, near one of its ends, so
                // that the occluder's boundary cuts the thin bundle of the chord's
                // shadow rays (through their middle it would block all or none);
                // else anywhere on the plane.
                Some((lo, hi)) if d.coin(0.7) => {
                    let s = d.range(lo, hi);
                    p0.at(s).lerp(p1.at(s), near_an_end(d))
                }
                _ => x + a_vec * d.range(0.05, 0.95) + b_vec * d.range(0.05, 0.95),
            },
            |occ| {
                scene
                    .reference_with(occ)
                    .map_or(0.0, |c| c.occluded_fraction)
            },
        );
        scene
    }
}

/// `(α, β, h)` of `o + s w_c − x` in the frame `(A, B, n̂)`, by Cramer's rule.
fn plane_coords(x: DVec3, (a, b): (DVec3, DVec3), o: DVec3, w_c: DVec3) -> [Lin; 3] {
    let n = a.cross(b).normalize();
    let det = det3(a, b, n);
    let q = o - x;
    [
        Lin {
            c0: det3(q, b, n) / det,
            c1: det3(w_c, b, n) / det,
        },
        Lin {
            c0: det3(a, q, n) / det,
            c1: det3(a, w_c, n) / det,
        },
        Lin {
            c0: q.dot(n),
            c1: w_c.dot(n),
        },
    ]
}

// ------------------------------------------------------------------------------------
// Photon volumes

/// A photon volume `x + α A + β B + γ D`, a medium, a camera segment and occluders.
#[derive(Clone, Debug)]
pub struct VolumeScene {
    pub x: DVec3,
    pub edges: [Edge; 3],
    pub weight: f64,
    pub fog: Fog,
    pub o: DVec3,
    pub w_c: DVec3,
    pub s_min: f64,
    pub s_max: f64,
    pub approach: Approach,
    pub occluders: Vec<Occluder>,
}

impl VolumeScene {
    fn vectors(&self) -> [DVec3; 3] {
        self.edges.map(|e| e.dir * e.length)
    }

    /// `(α, β, γ)` of `y(s)`, affine in `s`, by Cramer's rule.
    pub fn coords(&self) -> [Lin; 3] {
        volume_coords(self.x, self.vectors(), self.o, self.w_c)
    }

    pub fn chord(&self) -> Option<(f64, f64)> {
        let c = self.coords();
        clip(
            self.s_min,
            self.s_max,
            &[(c[0], 0.0, 1.0), (c[1], 0.0, 1.0), (c[2], 0.0, 1.0)],
        )
    }

    /// The two shadow legs: `x + αA → x + αA + βB → x + αA + βB + γD`.
    pub fn legs(&self) -> [(Line, Line); 2] {
        let [a, b, dd] = self.vectors();
        let [al, be, ga] = self.coords();
        let p0 = Line {
            at0: self.x + a * al.c0,
            rate: a * al.c1,
        };
        let p1 = Line {
            at0: p0.at0 + b * be.c0,
            rate: p0.rate + b * be.c1,
        };
        let p2 = Line {
            at0: p1.at0 + dd * ga.c0,
            rate: p1.rate + dd * ga.c1,
        };
        [(p0, p1), (p1, p2)]
    }

    pub fn visible_at(&self, occ: &[Occluder], s: f64) -> bool {
        self.legs()
            .iter()
            .all(|(p, q)| !blocked(occ, p.at(s), q.at(s)))
    }

    /// `Σ k_i t_i c_i(s) + σ_t s`.
    pub fn exponent(&self) -> Lin {
        let c = self.coords();
        let mut e = Lin {
            c0: 0.0,
            c1: self.fog.sigma_t(),
        };
        for (edge, c) in self.edges.iter().zip(c) {
            let k = edge.decay * edge.length;
            e.c0 += k * c.c0;
            e.c1 += k * c.c1;
        }
        e
    }

    /// `σ_s³ f_p(w_d · −w_c) Φ / |det[w_a, w_b, w_d]|` (`DESIGN.md`).
    pub fn prefactor(&self) -> f64 {
        let [a, b, dd] = self.edges.map(|e| e.dir);
        let f = self.fog.phase.value(-dd.dot(self.w_c));
        self.fog.sigma_s.powi(3) * f * self.weight / det3(a, b, dd).abs()
    }

    pub fn reference(&self) -> Option<ChordReference> {
        self.reference_with(&self.occluders)
    }

    /// The visibility cuts of the occluders along the segment, both legs.
    pub fn cuts(&self, occ: &[Occluder]) -> Vec<f64> {
        let mut cuts = Vec::new();
        for (p, q) in self.legs() {
            for o in occ {
                o.cuts(p, q, &mut cuts);
            }
        }
        cuts
    }

    /// The shortest edge, the length on which the coordinates vary.
    pub fn feature(&self) -> f64 {
        self.edges.iter().map(|e| e.length).fold(f64::MAX, f64::min)
    }

    pub fn reference_with(&self, occ: &[Occluder]) -> Option<ChordReference> {
        let (lo, hi) = self.chord()?;
        let cuts = self.cuts(occ);
        let feature = self.edges.iter().map(|e| e.length).fold(f64::MAX, f64::min);
        Some(ChordReference::new(
            lo,
            hi,
            self.exponent(),
            feature,
            &cuts,
            |s| self.visible_at(occ, s),
        ))
    }

    pub fn volume(&self) -> PhotonVolume {
        let [a, b, dd] = self.edges;
        PhotonVolume::new(self.x, a, b, dd, self.weight).expect("valid volume")
    }

    pub fn segment(&self) -> Segment {
        Segment::new(self.o, self.w_c, self.s_min, self.s_max).expect("valid segment")
    }

    pub fn describe(&self) -> String {
        let occ: Vec<String> = self.occluders.iter().map(Occluder::describe).collect();
        let edges: Vec<String> = self
            .edges
            .iter()
            .map(|e| {
                format!(
                    "{{ dir {}, len {}, decay {} }}",
                    hv(e.dir),
                    hx(e.length),
                    hx(e.decay)
                )
            })
            .collect();
        format!(
            "{:?}: x {}, edges [{}], weight {}, {}, segment o {} w_c {} s [{}, {}], occluders [{}]",
            self.approach,
            hv(self.x),
            edges.join(", "),
            hx(self.weight),
            self.fog.describe(),
            hv(self.o),
            hv(self.w_c),
            hx(self.s_min),
            hx(self.s_max),
            occ.join(", ")
        )
    }

    pub fn random(d: &mut Draw, p_min: f64) -> Self {
        let x = d.cube(1.0);
        let dirs = loop {
            let w = [d.dir(), d.dir(), d.dir()];
            if det3(w[0], w[1], w[2]).abs() > 0.15 {
                break w;
            }
        };
        let lengths = [
            d.log_range(0.3, 2.0),
            d.log_range(0.3, 2.0),
            d.log_range(0.3, 2.0),
        ];
        let vectors = [0, 1, 2].map(|i| dirs[i] * lengths[i]);
        let approach = Approach::random(d);
        let mut c = [
            d.range(0.05, 0.95),
            d.range(0.05, 0.95),
            d.range(0.05, 0.95),
        ];
        let face = d.below(3);
        match approach {
            Approach::Edge => {
                let eps = d.log_range(1e-7, 1e-3) * d.sign();
                c[face] = if d.coin(0.5) { eps } else { 1.0 + eps };
            }
            Approach::Miss => c[face] = d.range(1.3, 2.0) * d.sign(),
            _ => {}
        }
        let target = x + vectors[0] * c[0] + vectors[1] * c[1] + vectors[2] * c[2];
        // The face normal of the pair `face`: the dual direction.
        let [i, j] = [(face + 1) % 3, (face + 2) % 3];
        let n = vectors[i].cross(vectors[j]).normalize();
        let w_c = match approach {
            Approach::Graze => {
                let cos = d.log_range(1e-4, 3e-2);
                let t = perpendicular(n);
                let phi = d.range(0.0, 2.0 * PI);
                let t = t * phi.cos() + n.cross(t) * phi.sin();
                (n * (cos * d.sign()) + t * (1.0 - cos * cos).sqrt()).normalize()
            }
            _ => d.dir(),
        };
        let cc = volume_coords(x, vectors, target, w_c);
        let line = clip(
            -1e6,
            1e6,
            &[(cc[0], 0.0, 1.0), (cc[1], 0.0, 1.0), (cc[2], 0.0, 1.0)],
        );
        let tau = d.log_range(1e-3, 1e2);
        let sigma_t = tau / line.map_or(1.0, |(l0, l1)| (l1 - l0).max(1e-300));
        let miss_by_ending = line.is_some() && approach == Approach::Miss;
        let (o, s_min, s_max) = place_segment(d, target, w_c, line, sigma_t, miss_by_ending);
        let fog = Fog::random(d, sigma_t, 0.9);
        let edges = [0, 1, 2].map(|i| Edge {
            dir: dirs[i],
            length: lengths[i],
            decay: random_decay(d, sigma_t, lengths[i]),
        });
        let mut scene = Self {
            x,
            edges,
            weight: d.range(0.5, 2.0),
            fog,
            o,
            w_c,
            s_min,
            s_max,
            approach,
            occluders: Vec::new(),
        };
        let size = lengths.iter().copied().fold(0.0, f64::max);
        let chord = scene.chord();
        let legs = scene.legs();
        scene.occluders = admissible_occluders(
            d,
            p_min,
            size,
            |d| match chord {
                // Mostly on a shadow leg of a chord point, near one of its ends (see
                // `PlaneScene::random`); else anywhere in the volume.
                Some((lo, hi)) if d.coin(0.7) => {
                    let s = d.range(lo, hi);
                    let (p, q) = legs[d.below(2)];
                    p.at(s).lerp(q.at(s), near_an_end(d))
                }
                _ => {
                    x + vectors[0] * d.range(0.05, 0.95)
                        + vectors[1] * d.range(0.05, 0.95)
                        + vectors[2] * d.range(0.05, 0.95)
                }
            },
            |occ| {
                scene
                    .reference_with(occ)
                    .map_or(0.0, |c| c.occluded_fraction)
            },
        );
        scene
    }
}

/// `(α, β, γ)` of `o + s w_c − x` in the frame `(A, B, D)`, by Cramer's rule.
fn volume_coords(x: DVec3, [a, b, dd]: [DVec3; 3], o: DVec3, w_c: DVec3) -> [Lin; 3] {
    let det = det3(a, b, dd);
    let q = o - x;
    [
        Lin {
            c0: det3(q, b, dd) / det,
            c1: det3(w_c, b, dd) / det,
        },
        Lin {
            c0: det3(a, q, dd) / det,
            c1: det3(a, w_c, dd) / det,
        },
        Lin {
            c0: det3(a, b, q) / det,
            c1: det3(a, b, w_c) / det,
        },
    ]
}

// ------------------------------------------------------------------------------------
// Monte Carlo summaries and the 5σ rule

/// Monte Carlo samples, with their mean, variance and the standard error of the
/// variance (from the fourth central moment).
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub values: Vec<f64>,
}

impl Summary {
    pub fn push(&mut self, x: f64) {
        self.values.push(x);
    }

    pub fn n(&self) -> usize {
        self.values.len()
    }

    /// The values less the first: exact zeros for a constant summary, and no
    /// cancellation in the moments of a sample with a large common part.
    fn shifted(&self) -> impl Iterator<Item = f64> + '_ {
        let x0 = self.values[0];
        self.values.iter().map(move |x| x - x0)
    }

    pub fn mean(&self) -> f64 {
        self.values[0] + self.shifted().sum::<f64>() / self.n() as f64
    }

    /// The sample variance (`n − 1`).
    pub fn variance(&self) -> f64 {
        let n = self.n() as f64;
        let m = self.shifted().sum::<f64>() / n;
        self.shifted().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    }

    /// `σ̂ / √N`.
    pub fn std_err(&self) -> f64 {
        (self.variance() / self.n() as f64).sqrt()
    }

    /// The standard error of [`variance`](Self::variance): `√((m4 − σ⁴)/N)`.
    pub fn variance_std_err(&self) -> f64 {
        let n = self.n() as f64;
        let m = self.shifted().sum::<f64>() / n;
        let m2 = self.shifted().map(|x| (x - m).powi(2)).sum::<f64>() / n;
        let m4 = self.shifted().map(|x| (x - m).powi(4)).sum::<f64>() / n;
        ((m4 - m2 * m2).max(0.0) / n).sqrt()
    }

    /// Whether every value is the same float.
    pub fn is_constant(&self) -> bool {
        self.values.windows(2).all(|w| w[0] == w[1])
    }
}

/// The deterministic allowance of a comparison whose exact value is `scale · ∫ T`
/// over a chord of length `len` inside a segment of parameter size `extent`, with
/// `peak = max T` on the chord: quadrature and rounding, relative to the integral, plus
/// the chord endpoints, which the crate and this file compute by different roundings.
pub fn floor(scale: f64, peak: f64, len: f64, extent: f64) -> f64 {
    scale.abs() * peak * (UNBIASED_FLOOR_REL * len + UNBIASED_ENDPOINT_REL * extent)
}

/// The rule of every unbiasedness check: `|mean − exact| ≤ 5 σ̂/√N + floor`.
pub fn passes(s: &Summary, exact: f64, floor: f64) -> bool {
    (s.mean() - exact).abs() <= UNBIASED_SIGMA * s.std_err() + floor
}

/// The z-scores of one family of checks, and its failures with their inputs.
pub struct Ledger {
    name: &'static str,
    zs: Vec<f64>,
    zero_spread: usize,
    failures: Vec<String>,
    n_range: (usize, usize),
}

impl Ledger {
    pub fn new(name: &'static str) -> Self {
        Self {
            name,
            zs: Vec::new(),
            zero_spread: 0,
            failures: Vec::new(),
            n_range: (usize::MAX, 0),
        }
    }

    /// Checks one configuration; `inputs` describes it exactly, for a failure report.
    pub fn check(&mut self, s: &Summary, exact: f64, floor: f64, inputs: impl FnOnce() -> String) {
        let se = s.std_err();
        let diff = s.mean() - exact;
        self.n_range = (self.n_range.0.min(s.n()), self.n_range.1.max(s.n()));
        // Identical samples have zero spread; the rounding of their mean would make a
        // meaningless z out of a rounding-level difference.
        //
        // Where the deterministic floor exceeds the standard error (the occluded part
        // carries ~1e-13 of the integral), z measures rounding, not bias: such a
        // configuration is checked but not counted in the z-score distribution.
        if !s.is_constant() && se > floor {
            self.zs.push(diff / se);
        } else {
            self.zero_spread += 1;
        }
        if !passes(s, exact, floor) {
            self.failures.push(format!(
                "mean {} exact {} diff {:e} σ̂/√N {:e} floor {:e} z {:.2} N {}\n    {}",
                hx(s.mean()),
                hx(exact),
                diff,
                se,
                floor,
                diff / se,
                s.n(),
                inputs()
            ));
        }
    }

    pub fn count(&self) -> usize {
        self.zs.len() + self.zero_spread
    }

    /// Prints the z-score distribution and asserts: no configuration outside the 5σ
    /// rule, and `mean z² ≤ 1 + 6 √(2/M)` (the sum of `M` squared z-scores is
    /// `χ²_M` under the null, mean `M`, sd `√(2M)`).
    pub fn finish(self) {
        let m = self.zs.len();
        let max = self.zs.iter().fold(0.0f64, |a, z| a.max(z.abs()));
        let mean_sq = self.zs.iter().map(|z| z * z).sum::<f64>() / m.max(1) as f64;
        println!(
            "{}: {} configurations ({} with z-scores, {} deterministic: zero spread or below the floor), N {}..{}, max |z| {:.2}, mean z² {:.3}",
            self.name,
            m + self.zero_spread,
            m,
            self.zero_spread,
            self.n_range.0,
            self.n_range.1,
            max,
            mean_sq
        );
        assert!(
            self.failures.is_empty(),
            "{}: {} of {} configurations fail |mean − exact| ≤ {}σ̂/√N + floor:\n{}",
            self.name,
            self.failures.len(),
            m + self.zero_spread,
            UNBIASED_SIGMA,
            self.failures.join("\n")
        );
        if m >= 20 {
            let bound = 1.0 + UNBIASED_CHI2_SIGMA * (2.0 / m as f64).sqrt();
            assert!(
                mean_sq <= bound,
                "{}: mean z² {mean_sq} over {m} configurations exceeds {bound}",
                self.name
            );
        }
    }
}
