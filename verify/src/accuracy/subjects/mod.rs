//! The kernels under test, one file per module of `photon-kernels`, and the exact
//! formulas their oracles share.
//!
//! Every oracle here is the *textbook* formula — difference of exponentials, the
//! quadratic formula, Cramer's rule, the classical inversion of the Henyey–Greenstein
//! cdf — evaluated in 256-bit arithmetic from the f64 inputs, so it shares no
//! rearrangement (and no rounding) with the kernels it checks.

mod estimator;
mod geometry;
mod jacobian;
mod kernel;
mod phase;
mod transmittance;

use glam::DVec3;

use super::Case;
use super::oracle::{R, V3, det};

/// Every case, in table order.
pub fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    v.extend(transmittance::cases());
    v.extend(phase::cases());
    v.extend(kernel::cases());
    v.extend(geometry::cases());
    v.extend(jacobian::cases());
    v.extend(estimator::cases());
    v
}

/// Reads flat inputs in order.
pub struct In<'a, T> {
    x: &'a [T],
    i: usize,
}

impl<'a, T: Clone> In<'a, T> {
    pub fn new(x: &'a [T]) -> Self {
        Self { x, i: 0 }
    }

    /// The next scalar.
    pub fn f(&mut self) -> T {
        self.i += 1;
        self.x[self.i - 1].clone()
    }
}

impl In<'_, f64> {
    /// The next vector.
    pub fn v3(&mut self) -> DVec3 {
        DVec3::new(self.f(), self.f(), self.f())
    }
}

impl In<'_, R> {
    /// The next vector.
    pub fn v3(&mut self) -> V3 {
        V3::new(self.f(), self.f(), self.f())
    }
}

/// Flattens scalars and vectors into one input list.
#[derive(Default)]
pub struct Flat(pub Vec<f64>);

impl Flat {
    pub fn f(mut self, x: f64) -> Self {
        self.0.push(x);
        self
    }
    pub fn v(mut self, v: DVec3) -> Self {
        self.0.extend(v.to_array());
        self
    }
    pub fn ray(mut self, r: &super::generate::Ray) -> Self {
        self.0.extend(r.flat());
        self
    }
}

/// A camera segment in the oracle.
pub struct ORay {
    pub o: V3,
    pub w: V3,
    pub s_min: R,
    pub s_max: R,
}

impl ORay {
    pub fn read(r: &mut In<'_, R>) -> Self {
        Self {
            o: r.v3(),
            w: r.v3(),
            s_min: r.f(),
            s_max: r.f(),
        }
    }
}

/// `∫_{s0}^{s1} e^{−(c0 + c1 s)} ds = (e^{−(c0 + c1 s0)} − e^{−(c0 + c1 s1)}) / c1`, the
/// difference of exponentials (for `c1 = 0`: `(s1 − s0) e^{−c0}`). At 256 bits the
/// cancellation of a small `c1 (s1 − s0)` costs at most ~40 of them in this suite.
pub fn exp_integral(c0: &R, c1: &R, s0: &R, s1: &R) -> R {
    if c1.is_zero() {
        return (s1 - s0) * (-c0).exp();
    }
    ((-(c0 + c1 * s0)).exp() - (-(c0 + c1 * s1)).exp()) / c1
}

/// Henyey–Greenstein `(1 − g²) / (4π (1 + g² − 2g cos)^{3/2})`, as printed, with
/// `cos` clamped to `[−1, 1]` as the kernel documents.
pub fn hg(g: &R, cos: &R) -> R {
    let cos = cos.clone().max(R::c(-1.0)).min(R::c(1.0));
    let d = 1.0 + g.sq() - 2.0 * g * &cos;
    let root = d.sqrt().expect("1 + g² − 2g cos ≥ (1 − |g|)² > 0");
    (1.0 - g.sq()) / (4.0 * R::pi() * &d * root)
}

/// A chord `(s−, s+)` of the oracle.
pub type OChord = (R, R);

/// An affine coordinate `(c0, c1)` along the segment.
pub type OAffine = (R, R);

/// Whether `0 ≤ v ≤ 1`.
fn in_unit(v: &R) -> bool {
    !v.is_negative() && *v <= 1.0
}

/// Intersects the segment's range with the constraints `lo ≤ c0 + c1 s ≤ hi`. A
/// constraint with `c1 = 0` is all or nothing.
pub fn clip(ray: &ORay, constraints: &[(R, R, f64, f64)]) -> Option<(R, R)> {
    let (mut s0, mut s1) = (ray.s_min.clone(), ray.s_max.clone());
    for (c0, c1, lo, hi) in constraints {
        if c1.is_zero() {
            if !(*c0 >= *lo && *c0 <= *hi) {
                return None;
            }
            continue;
        }
        let a = (*lo - c0) / c1;
        let b = (*hi - c0) / c1;
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        s0 = s0.max(a);
        s1 = s1.min(b);
    }
    (s0 <= s1).then_some((s0, s1))
}

/// The plane frame of `a, b`: unit normal and the dual vectors (`α = (x − p)·da`):
/// the rows of the inverse of `[a b n̂]`, by Cramer's rule.
pub fn plane_frame(a: &V3, b: &V3) -> (V3, V3, V3) {
    let n = a.cross(b);
    let nn = n.length();
    let n_hat = n.scale(&(1.0 / &nn));
    let d = det(a, b, &n_hat);
    let inv = 1.0 / d;
    let da = b.cross(&n_hat).scale(&inv);
    let db = n_hat.cross(a).scale(&inv);
    (n_hat, da, db)
}

/// `c(s) = (o + s w − p) · grad` as `(c0, c1)`.
pub fn affine(ray: &ORay, p: &V3, grad: &V3) -> (R, R) {
    (ray.o.sub(p).dot(grad), ray.w.dot(grad))
}

/// The chord of the segment through the parallelogram `p + αa + βb` thickened by `±r`
/// along its unit normal, with the affine `α(s)`, `β(s)`.
pub fn slab_chord(p: &V3, a: &V3, b: &V3, ray: &ORay, r: &R) -> Option<(OChord, [OAffine; 2])> {
    let (n, da, db) = plane_frame(a, b);
    let h = affine(ray, p, &n);
    let al = affine(ray, p, &da);
    let be = affine(ray, p, &db);
    // |h| ≤ r as −1 ≤ h/r ≤ 1.
    let hs = (&h.0 / r, &h.1 / r);
    let chord = clip(
        ray,
        &[
            (hs.0, hs.1, -1.0, 1.0),
            (al.0.clone(), al.1.clone(), 0.0, 1.0),
            (be.0.clone(), be.1.clone(), 0.0, 1.0),
        ],
    )?;
    Some((chord, [al, be]))
}

/// Where the segment crosses the plane of `p, a, b`, by Cramer's rule on
/// `o + s w = p + α a + β b`: `(s, α, β)`, `None` outside `[0, 1]²` or the range.
pub fn plane_hit(p: &V3, a: &V3, b: &V3, ray: &ORay) -> Option<(R, R, R)> {
    // [a b −w] (α β s)ᵀ = o − p.
    let q = ray.o.sub(p);
    let mw = V3::new(-&ray.w.x, -&ray.w.y, -&ray.w.z);
    let d = det(a, b, &mw);
    if d.is_zero() {
        return None;
    }
    let alpha = det(&q, b, &mw) / &d;
    let beta = det(a, &q, &mw) / &d;
    let s = det(a, b, &q) / &d;
    let inside = in_unit(&alpha) && in_unit(&beta);
    (inside && s >= ray.s_min && s <= ray.s_max).then_some((s, alpha, beta))
}

/// The chord through the parallelepiped `p + αa + βb + γd` and the affine local
/// coordinates, the dual frame by Cramer's rule.
pub fn box_chord(p: &V3, e: &[V3; 3], ray: &ORay) -> Option<(OChord, [OAffine; 3])> {
    let dt = det(&e[0], &e[1], &e[2]);
    if dt.is_zero() {
        return None;
    }
    let inv = 1.0 / dt;
    let duals = [
        e[1].cross(&e[2]).scale(&inv),
        e[2].cross(&e[0]).scale(&inv),
        e[0].cross(&e[1]).scale(&inv),
    ];
    let c = duals.map(|g| affine(ray, p, &g));
    let chord = clip(
        ray,
        &[
            (c[0].0.clone(), c[0].1.clone(), 0.0, 1.0),
            (c[1].0.clone(), c[1].1.clone(), 0.0, 1.0),
            (c[2].0.clone(), c[2].1.clone(), 0.0, 1.0),
        ],
    )?;
    Some((chord, c))
}

/// The chord through the ball: the quadratic formula for `|o + s w − c|² = r²`,
/// `s = (−B ± √(B² − A C)) / A`, clipped to the range.
pub fn ball_chord(ray: &ORay, c: &V3, r: &R) -> Option<(R, R)> {
    let q = ray.o.sub(c);
    let a = ray.w.length_squared();
    let b = q.dot(&ray.w);
    let cc = q.length_squared() - r.sq();
    let disc = b.sq() - &a * &cc;
    if disc.is_negative() {
        return None;
    }
    let root = disc.sqrt()?;
    let lo = (-&b - &root) / &a;
    let hi = (-&b + &root) / &a;
    let s0 = lo.max(ray.s_min.clone());
    let s1 = hi.min(ray.s_max.clone());
    (s0 <= s1).then_some((s0, s1))
}

/// The chord through the cylinder of radius `r` around `x + t u`, `t ∈ [0, len]`:
/// the quadratic formula for the radial distance (components perpendicular to `u`),
/// the caps as a slab in `t`.
pub fn cylinder_chord(ray: &ORay, x: &V3, u: &V3, len: &R, r: &R) -> Option<(R, R)> {
    let q = ray.o.sub(x);
    let perp = |v: &V3| v.sub(&u.scale(&v.dot(u)));
    let (qp, wp) = (perp(&q), perp(&ray.w));
    let a = wp.length_squared();
    // Caps: 0 ≤ (q + s w)·u ≤ len.
    let axial = (q.dot(u) / len, ray.w.dot(u) / len);
    if a.is_zero() {
        if qp.length_squared() > r.sq() {
            return None;
        }
        return clip(ray, &[(axial.0, axial.1, 0.0, 1.0)]);
    }
    let b = qp.dot(&wp);
    let cc = qp.length_squared() - r.sq();
    let disc = b.sq() - &a * &cc;
    if disc.is_negative() {
        return None;
    }
    let root = disc.sqrt()?;
    let lo = (-&b - &root) / &a;
    let hi = (-&b + &root) / &a;
    let (s0, s1) = clip(ray, &[(axial.0, axial.1, 0.0, 1.0)])?;
    let (s0, s1) = (s0.max(lo), s1.min(hi));
    (s0 <= s1).then_some((s0, s1))
}
