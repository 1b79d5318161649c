//! Helpers of `tests/quadrature.rs`: split double-exponential quadrature, a 3×3 Cramer
//! solver, membership predicates of the chord routines' primitives written from their
//! definitions (not from `photon_kernels::geometry`), bisection of chord endpoints on
//! those predicates, and the test's own Henyey–Greenstein formula.
//!
//! Nothing here calls the crate: these are the independent routes the quadrature tests
//! compare the crate against.

// `!(x > y)` is also true for NaN: the idiom (as in the crate) by which an empty or
// invalid interval is refused in one test.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use glam::DVec3;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// f64 machine epsilon.
pub const EPS: f64 = f64::EPSILON;

/// The proptest configuration of the quadrature tests: `cases` cases (times 16 with
/// `PHOTON_TESTS_HEAVY=1`), a fixed seed so CI runs the same inputs every time, no
/// regression files, and bounded shrinking (each case costs up to ~1e6 integrand calls).
pub fn config(cases: u32) -> ProptestConfig {
    let heavy = std::env::var("PHOTON_TESTS_HEAVY").is_ok_and(|v| v == "1");
    ProptestConfig {
        cases: if heavy { cases * 16 } else { cases },
        rng_seed: RngSeed::Fixed(0x9e37_79b9_7f4a_7c15),
        failure_persistence: None,
        max_shrink_iters: 64,
        ..ProptestConfig::default()
    }
}

/// `x` in decimal and as its bit pattern, so a failure can be replayed exactly.
pub fn bits(x: f64) -> String {
    format!("{x:e} ({:#018x})", x.to_bits())
}

/// A vector in decimal and as bit patterns.
pub fn vbits(v: DVec3) -> String {
    format!("[{}, {}, {}]", bits(v.x), bits(v.y), bits(v.z))
}

/// Log-uniform on `[lo, hi]` (`0 < lo < hi`).
pub fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..=hi.ln()).prop_map(f64::exp)
}

/// A uniformly distributed unit vector from two numbers in `[0, 1]`.
pub fn unit_from(u: f64, v: f64) -> DVec3 {
    let z = 1.0 - 2.0 * u;
    let rho = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * v;
    DVec3::new(rho * phi.cos(), rho * phi.sin(), z)
}

/// A uniformly distributed unit vector.
pub fn unit_vector() -> impl Strategy<Value = DVec3> {
    (0.0..=1.0f64, 0.0..1.0f64).prop_map(|(u, v)| unit_from(u, v))
}

/// Two unit vectors orthogonal to the unit `n` and to each other, by Gram–Schmidt
/// against the coordinate axis least aligned with `n` (the test's own basis; the crate
/// uses Duff et al.'s).
pub fn perpendicular_pair(n: DVec3) -> (DVec3, DVec3) {
    let axis = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        DVec3::X
    } else if n.y.abs() <= n.z.abs() {
        DVec3::Y
    } else {
        DVec3::Z
    };
    let t1 = (axis - n * n.dot(axis)).normalize();
    let t2 = n.cross(t1).normalize();
    (t1, t2)
}

// --- Quadrature ---

/// `∫_a^b f` by the double-exponential rule on one piece that the caller knows to be
/// smooth on the closed interval, asking for an absolute error `rel` times a rough
/// magnitude of the piece (its length times the mean of three interior samples).
/// Returns 0 for `b ≤ a`.
///
/// The crate's DE rule truncates its transformed domain at `|t| = 3`, which drops
/// `1 − tanh(π/2 · sinh 3) ≈ 4e-14` of the interval at each end: an error of that
/// relative size whenever `f` does not vanish at the ends. So the chord `L` through
/// `(a, f(a))`, `(b, f(b))` is integrated exactly, `(b − a)(f(a) + f(b))/2`, and DE
/// integrates `f − L`, which vanishes at both ends (the dropped slivers then carry
/// `O(4e-14 · |f'| (b − a))` of an already small remainder).
pub fn de(f: &dyn Fn(f64) -> f64, a: f64, b: f64, rel: f64) -> f64 {
    if !(b > a) {
        return 0.0;
    }
    let len = b - a;
    let rough =
        len * (f(a + 0.25 * len).abs() + f(a + 0.5 * len).abs() + f(a + 0.75 * len).abs()) / 3.0;
    let target = (rel * rough).max(f64::MIN_POSITIVE);
    let (fa, fb) = (f(a), f(b));
    let slope = (fb - fa) / len;
    let rest = |x: f64| f(x) - (fa + slope * (x - a));
    0.5 * len * (fa + fb) + quadrature::double_exponential::integrate(rest, a, b, target).integral
}

/// Plain DE without the endpoint chord, for a piece whose end values are not the
/// limits of the integrand inside (a closed support evaluated just outside it).
pub fn de_raw(f: &dyn Fn(f64) -> f64, a: f64, b: f64, abs_err: f64) -> f64 {
    if !(b > a) {
        return 0.0;
    }
    quadrature::double_exponential::integrate(f, a, b, abs_err).integral
}

/// `∫ f` over `[breaks[0], breaks[last]]`, one [`de`] per consecutive pair of
/// breakpoints. The breakpoints are sorted and deduplicated here; the caller puts one
/// at every discontinuity or kink of `f`.
pub fn de_pieces(f: &dyn Fn(f64) -> f64, breaks: &[f64], rel: f64) -> f64 {
    let mut b: Vec<f64> = breaks.to_vec();
    b.sort_by(f64::total_cmp);
    b.dedup();
    b.windows(2).map(|w| de(f, w[0], w[1], rel)).sum()
}

/// Breakpoints of `[a, b]` for an integrand `∝ e^{-rate·s}`: pieces of optical depth
/// 1 from the end where the integrand is largest, for 60 pieces, then one last piece
/// where the integrand is below `e^{-60}` of its maximum (its quadrature error is then
/// bounded by its whole value, `≤ e^{-60} · rate · (b − a)` relative to the integral,
/// 1e-22 at an optical depth of 1e4). `rate` may have either sign.
pub fn depth_breaks(a: f64, b: f64, rate: f64) -> Vec<f64> {
    let mut out = vec![a, b];
    let k = rate.abs();
    if !(k * (b - a) > 1.0) {
        return out;
    }
    let step = 1.0 / k;
    for i in 1..=60 {
        let x = i as f64 * step;
        if x >= b - a {
            break;
        }
        out.push(if rate > 0.0 { a + x } else { b - x });
    }
    out
}

/// `n` equal pieces of `[a, b]` as breakpoints.
pub fn uniform_breaks(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| {
            if i == n {
                b
            } else {
                a + (b - a) * (i as f64 / n as f64)
            }
        })
        .collect()
}

// --- Linear algebra ---

/// `det[c0, c1, c2]` of three column vectors, by cofactor expansion along the first
/// row, written out in scalars.
pub fn det3(c0: DVec3, c1: DVec3, c2: DVec3) -> f64 {
    c0.x * (c1.y * c2.z - c2.y * c1.z) - c1.x * (c0.y * c2.z - c2.y * c0.z)
        + c2.x * (c0.y * c1.z - c1.y * c0.z)
}

/// The solution `x` of `Σ_i x_i cols[i] = rhs` by Cramer's rule; `None` if the
/// determinant is exactly zero.
///
/// Cramer's rule alone is not backward stable for ill-conditioned columns (nearly
/// parallel edges); one step of iterative refinement with the residual in f64 makes
/// the solution componentwise backward stable (Skeel 1980), so its forward error is
/// bounded by the dual-vector norms times the residual magnitude ([`dual_norms`]).
pub fn solve3(cols: [DVec3; 3], rhs: DVec3) -> Option<[f64; 3]> {
    let d = det3(cols[0], cols[1], cols[2]);
    if d == 0.0 {
        return None;
    }
    let cramer = |r: DVec3| {
        [
            det3(r, cols[1], cols[2]) / d,
            det3(cols[0], r, cols[2]) / d,
            det3(cols[0], cols[1], r) / d,
        ]
    };
    let x = cramer(rhs);
    let resid = rhs - (cols[0] * x[0] + cols[1] * x[1] + cols[2] * x[2]);
    let dx = cramer(resid);
    Some([x[0] + dx[0], x[1] + dx[1], x[2] + dx[2]])
}

/// The norms of the rows of the inverse of `[cols]` (the dual vectors
/// `cols[j] × cols[k] / det`): how much each solution component moves per unit of
/// residual. They turn a backward error into a forward error bound.
pub fn dual_norms(cols: [DVec3; 3]) -> [f64; 3] {
    let d = det3(cols[0], cols[1], cols[2]).abs();
    [
        cols[1].cross(cols[2]).length() / d,
        cols[2].cross(cols[0]).length() / d,
        cols[0].cross(cols[1]).length() / d,
    ]
}

// --- Membership predicates along a segment ---

/// One scalar constraint `g(s) ≤ 0` of a convex region, evaluated at a point of a
/// segment, with what the endpoint tolerance needs.
#[derive(Clone, Copy, Debug)]
pub struct Constraint {
    /// The value; inside where `g ≤ 0`.
    pub g: f64,
    /// `dg/ds`.
    pub dg: f64,
    /// A bound on `|d²g/ds²|` near here (0 for a plane).
    pub curv: f64,
    /// A bound on the absolute rounding error of `g` as evaluated here, in units of
    /// `K ε` (the caller multiplies by its ulp factor `K`).
    pub err: f64,
}

impl Constraint {
    /// How far in `s` the zero of `g` can move for an error `k·err` in `g`: first order
    /// `k err / |g'|`, or second order `√(2 k err / |g''|)` at a tangency, whichever is
    /// smaller.
    pub fn shift(&self, k: f64) -> f64 {
        let e = k * self.err;
        let first = if self.dg != 0.0 {
            e / self.dg.abs()
        } else {
            f64::INFINITY
        };
        let second = if self.curv > 0.0 {
            (2.0 * e / self.curv).sqrt()
        } else {
            f64::INFINITY
        };
        first.min(second)
    }
}

/// A convex region described by constraints along the segment `o + s w`, each
/// evaluated in global coordinates (`y = o + s w` first), as a user would.
pub trait Region {
    /// Every constraint at parameter `s`.
    fn constraints(&self, o: DVec3, w: DVec3, s: f64) -> Vec<Constraint>;

    /// Whether `o + s w` is in the (closed) region.
    fn inside(&self, o: DVec3, w: DVec3, s: f64) -> bool {
        self.constraints(o, w, s).iter().all(|c| c.g <= 0.0)
    }
}

/// The closed ball `|y − c| ≤ r`.
pub struct Ball {
    /// Centre.
    pub c: DVec3,
    /// Radius.
    pub r: f64,
}

impl Region for Ball {
    fn constraints(&self, o: DVec3, w: DVec3, s: f64) -> Vec<Constraint> {
        let d = (o + w * s) - self.c;
        let len = d.length();
        let dg = if len > 0.0 { d.dot(w) / len } else { 0.0 };
        vec![Constraint {
            g: len - self.r,
            dg,
            curv: 1.0 / self.r,
            err: o.length() + self.c.length() + s.abs() + self.r,
        }]
    }
}

/// The finite cylinder `|(y − c) × w| ≤ r`, `0 ≤ (y − c)·w ≤ L`.
pub struct Cylinder {
    /// Centre of the first cap.
    pub c: DVec3,
    /// Unit axis.
    pub axis: DVec3,
    /// Length.
    pub len: f64,
    /// Radius.
    pub r: f64,
}

impl Region for Cylinder {
    fn constraints(&self, o: DVec3, w: DVec3, s: f64) -> Vec<Constraint> {
        let d = (o + w * s) - self.c;
        let u = d.cross(self.axis);
        let du = w.cross(self.axis);
        let ulen = u.length();
        let err = o.length() + self.c.length() + s.abs() + self.r + self.len;
        let t = d.dot(self.axis);
        let dt = w.dot(self.axis);
        vec![
            Constraint {
                g: ulen - self.r,
                dg: if ulen > 0.0 { u.dot(du) / ulen } else { 0.0 },
                curv: du.length_squared() / self.r,
                err,
            },
            Constraint {
                g: -t,
                dg: -dt,
                curv: 0.0,
                err,
            },
            Constraint {
                g: t - self.len,
                dg: dt,
                curv: 0.0,
                err,
            },
        ]
    }
}

/// The parallelepiped `{p + Σ x_i cols[i] : x_i ∈ [lo_i, hi_i]}`, coordinates by
/// Cramer's rule. The thickened parallelogram (prism) is `cols = [a, b, n̂]` with
/// bounds `[0,1], [0,1], [−r, r]`; a photon volume is `[a, b, d]` with `[0, 1]³`.
pub struct Polytope {
    /// Corner.
    pub p: DVec3,
    /// Edge columns.
    pub cols: [DVec3; 3],
    /// Coordinate bounds.
    pub bounds: [(f64, f64); 3],
    /// `1 /` the normalised volume of the crate's frame (`|a||b|/|a × b|` for a prism,
    /// `|a||b||d|/|det|` for a parallelepiped): the crate's normal and dual vectors are
    /// documented accurate to about `ε ×` this (`Parallelogram::new`), and it applies
    /// them to `o − p`, so its coordinates carry an error `‖dual‖ (|o − p| + |s|) ε ×`
    /// this on top of the componentwise conditioning.
    pub frame_cond: f64,
}

impl Polytope {
    /// The prism `p + α a + β b + h n̂`, `α, β ∈ [0, 1]`, `|h| ≤ r`, with `n̂` the test's
    /// own normalised `a × b`.
    pub fn prism(p: DVec3, a: DVec3, b: DVec3, r: f64) -> Self {
        let n = a.cross(b).normalize();
        Self {
            p,
            cols: [a, b, n],
            bounds: [(0.0, 1.0), (0.0, 1.0), (-r, r)],
            frame_cond: a.length() * b.length() / a.cross(b).length(),
        }
    }

    /// The parallelepiped `p + α a + β b + γ d`, `α, β, γ ∈ [0, 1]`.
    pub fn parallelepiped(p: DVec3, a: DVec3, b: DVec3, d: DVec3) -> Self {
        Self {
            p,
            cols: [a, b, d],
            bounds: [(0.0, 1.0); 3],
            frame_cond: a.length() * b.length() * d.length() / det3(a, b, d).abs(),
        }
    }

    /// The local coordinates of a point.
    pub fn coords(&self, y: DVec3) -> [f64; 3] {
        solve3(self.cols, y - self.p).expect("non-degenerate polytope")
    }

    /// The eight vertices.
    pub fn vertices(&self) -> [DVec3; 8] {
        let mut v = [DVec3::ZERO; 8];
        for (i, out) in v.iter_mut().enumerate() {
            let mut x = self.p;
            for (k, col) in self.cols.iter().enumerate() {
                let (lo, hi) = self.bounds[k];
                x += *col * if (i >> k) & 1 == 1 { hi } else { lo };
            }
            *out = x;
        }
        v
    }

    /// The twelve edges as vertex index pairs (indices differ in one bit).
    pub fn edges() -> Vec<(usize, usize)> {
        let mut e = Vec::new();
        for i in 0..8usize {
            for k in 0..3 {
                let j = i ^ (1 << k);
                if i < j {
                    e.push((i, j));
                }
            }
        }
        e
    }
}

impl Region for Polytope {
    fn constraints(&self, o: DVec3, w: DVec3, s: f64) -> Vec<Constraint> {
        let y = o + w * s;
        let x = self.coords(y);
        let dx = solve3(self.cols, w).expect("non-degenerate polytope");
        let duals = dual_norms(self.cols);
        // Backward error of the solve: residual ≤ ε (|y| + |p| + Σ |x_i| |col_i|),
        // forward error per coordinate that times the dual norm.
        let resid = o.length()
            + s.abs()
            + self.p.length()
            + (0..3)
                .map(|i| x[i].abs() * self.cols[i].length())
                .sum::<f64>()
            + self.frame_cond * ((o - self.p).length() + s.abs());
        let mut out = Vec::with_capacity(6);
        for i in 0..3 {
            let (lo, hi) = self.bounds[i];
            let err = duals[i] * resid;
            out.push(Constraint {
                g: lo - x[i],
                dg: -dx[i],
                curv: 0.0,
                err,
            });
            out.push(Constraint {
                g: x[i] - hi,
                dg: dx[i],
                curv: 0.0,
                err,
            });
        }
        out
    }
}

// --- Chord endpoints by bisection ---

/// An endpoint of the inside interval found by bisection: the inside side of the final
/// bracket, the bracket width, and the tolerance of the comparison with a routine.
#[derive(Clone, Copy, Debug)]
pub struct Endpoint {
    /// The parameter (inside side of the bracket).
    pub s: f64,
    /// How far the routine's endpoint may be from `s`: the bracket width plus the
    /// largest zero shift of any constraint nearly active here.
    pub tol: f64,
}

/// The largest zero shift of the constraints nearly active at `s` (those whose value
/// is within their own error, or within the bracket width times their slope, of 0).
pub fn endpoint_tolerance(
    region: &dyn Region,
    o: DVec3,
    w: DVec3,
    s: f64,
    width: f64,
    k: f64,
) -> f64 {
    let mut worst = 0.0f64;
    for c in region.constraints(o, w, s) {
        let slack = 2.0 * k * c.err + c.dg.abs() * width + 0.5 * c.curv * width * width;
        if c.g >= -slack {
            worst = worst.max(c.shift(k));
        }
    }
    width + worst
}

/// Bisects between an inside parameter and an outside one (in either order) until
/// the two are adjacent floats; returns the inside side and the bracket width.
pub fn bisect(region: &dyn Region, o: DVec3, w: DVec3, s_in: f64, s_out: f64) -> (f64, f64) {
    let (mut a, mut b) = (s_in, s_out);
    for _ in 0..2000 {
        let m = 0.5 * (a + b);
        if m == a || m == b {
            break;
        }
        if region.inside(o, w, m) {
            a = m;
        } else {
            b = m;
        }
    }
    (a, (b - a).abs())
}

/// The inside interval of the segment `o + s w`, `s ∈ [s_min, s_max]`, that contains
/// the inside seed `s_seed`, with endpoint tolerances for a routine's chord (`k` the
/// ulp factor of the constraints' errors). A segment end that is inside is the
/// endpoint exactly (width 0).
pub fn inside_interval(
    region: &dyn Region,
    o: DVec3,
    w: DVec3,
    s_min: f64,
    s_max: f64,
    s_seed: f64,
    k: f64,
) -> (Endpoint, Endpoint) {
    let lower = if region.inside(o, w, s_min) {
        (s_min, 0.0)
    } else {
        bisect(region, o, w, s_seed, s_min)
    };
    let upper = if region.inside(o, w, s_max) {
        (s_max, 0.0)
    } else {
        bisect(region, o, w, s_seed, s_max)
    };
    (
        Endpoint {
            s: lower.0,
            tol: endpoint_tolerance(region, o, w, lower.0, lower.1, k),
        },
        Endpoint {
            s: upper.0,
            tol: endpoint_tolerance(region, o, w, upper.0, upper.1, k),
        },
    )
}

/// The length of the inside set estimated by `n` midpoint samples of the segment:
/// `count · h`, `h = (s_max − s_min)/n`. For an interval it is within `2h` of the
/// length (each end contributes at most one misclassified cell).
pub fn dense_length(
    region: &dyn Region,
    o: DVec3,
    w: DVec3,
    s_min: f64,
    s_max: f64,
    n: usize,
) -> (f64, f64) {
    let h = (s_max - s_min) / n as f64;
    let count = (0..n)
        .filter(|&i| region.inside(o, w, s_min + (i as f64 + 0.5) * h))
        .count();
    (count as f64 * h, h)
}

// --- Phase function, written from its definition ---

/// Henyey–Greenstein `(1 − g²) / (4π (1 + g² − 2g cos)^{3/2})`, evaluated directly
/// (for moderate `|g|`, where this is well conditioned).
pub fn hg_reference(g: f64, cos: f64) -> f64 {
    let d = 1.0 + g * g - 2.0 * g * cos;
    (1.0 - g * g) / (4.0 * std::f64::consts::PI * d * d.sqrt())
}
