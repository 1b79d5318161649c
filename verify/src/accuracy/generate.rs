//! Input generators: log-spaced grids, edge walks and seeded random draws, combined
//! into the scenes of each regime.
//!
//! Every case seeds its own generator from its kernel and regime names, so the inputs
//! (and with them the table) are the same on every run of a given build.

use glam::DVec3;
use rand_pcg::Pcg64Mcg;

/// A seeded source of inputs.
pub struct Gen {
    rng: Pcg64Mcg,
}

impl Gen {
    /// A generator seeded from a name (FNV-1a of its bytes).
    #[must_use]
    pub fn new(name: &str) -> Self {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in name.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        Self {
            rng: Pcg64Mcg::new(u128::from(h) | 1),
        }
    }

    /// Uniform in `[0, 1)`.
    pub fn u01(&mut self) -> f64 {
        photon_kernels::random::uniform(&mut self.rng)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.u01()
    }

    /// Log-uniform in `[lo, hi)`, `0 < lo < hi`.
    pub fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.u01()).exp()
    }

    /// `±1` with equal probability.
    pub fn sign(&mut self) -> f64 {
        if self.u01() < 0.5 { -1.0 } else { 1.0 }
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.u01() < p
    }

    /// A uniformly distributed unit vector (normalised in f64).
    pub fn unit(&mut self) -> DVec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let s = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(s * phi.cos(), s * phi.sin(), z).normalize()
    }

    /// A random right-handed orthonormal frame `(e1, e2, e3)`.
    pub fn frame(&mut self) -> [DVec3; 3] {
        let e3 = self.unit();
        let helper = if e3.x.abs() < 0.6 { DVec3::X } else { DVec3::Y };
        let e1 = helper.cross(e3).normalize();
        let e2 = e3.cross(e1).normalize();
        [e1, e2, e3]
    }

    /// The axis frame or a random one, with equal probability: axis-aligned inputs have
    /// exact zero components (the kernels' products are then exact), rotated ones do
    /// not.
    pub fn maybe_rotated_frame(&mut self) -> [DVec3; 3] {
        if self.chance(0.5) {
            [DVec3::X, DVec3::Y, DVec3::Z]
        } else {
            self.frame()
        }
    }

    /// A point uniform in the cube `[-h, h]³`.
    pub fn point(&mut self, h: f64) -> DVec3 {
        DVec3::new(self.range(-h, h), self.range(-h, h), self.range(-h, h))
    }

    /// A unit vector at angle `theta` from the unit `axis`, in a random azimuth.
    pub fn at_angle(&mut self, axis: DVec3, theta: f64) -> DVec3 {
        let [e1, e2, _] = frame_around(axis);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let t = e1 * phi.cos() + e2 * phi.sin();
        (axis * theta.cos() + t * theta.sin()).normalize()
    }

    /// A unit vector making an angle of at least `min_angle` with the line of `axis`.
    pub fn away_from(&mut self, axis: DVec3, min_angle: f64) -> DVec3 {
        loop {
            let w = self.unit();
            if w.cross(axis).length() >= min_angle.sin() {
                return w;
            }
        }
    }
}

/// A right-handed orthonormal frame whose third vector is the unit `n`.
#[must_use]
pub fn frame_around(n: DVec3) -> [DVec3; 3] {
    let helper = if n.x.abs() < 0.6 { DVec3::X } else { DVec3::Y };
    let e1 = helper.cross(n).normalize();
    let e2 = n.cross(e1).normalize();
    [e1, e2, n]
}

/// `n` points log-spaced over `[lo, hi]`, ends included.
#[must_use]
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| {
            if n == 1 {
                lo
            } else {
                10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64)
            }
        })
        .collect()
}

/// The edge walk below 1: `1 − k·2⁻⁵³` for `k = 1..=steps`, then `1 − 10⁻ʲ` for
/// `j = 15, 14, …, 1`: the largest uniforms in `[0, 1)` and a decade walk towards 1.
#[must_use]
pub fn walk_to_one(steps: u32) -> Vec<f64> {
    let mut v: Vec<f64> = (1..=steps)
        .map(|k| 1.0 - f64::from(k) * 2f64.powi(-53))
        .collect();
    v.extend((1..=15).rev().map(|j| 1.0 - 10f64.powi(-j)));
    v
}

/// A camera segment `o + s w`, `s ∈ [s_min, s_max]`.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin.
    pub o: DVec3,
    /// Unit direction.
    pub w: DVec3,
    /// First parameter.
    pub s_min: f64,
    /// Last parameter.
    pub s_max: f64,
    /// The point the segment was aimed through (not an input).
    pub target: DVec3,
    /// The parameter at which it reaches `target` (not an input).
    pub at: f64,
}

impl Ray {
    /// A segment through `target` along `w`, reaching it at `s = at`, its range
    /// `[lo, hi]`.
    #[must_use]
    pub fn through(target: DVec3, w: DVec3, at: f64, lo: f64, hi: f64) -> Self {
        Self {
            o: target - w * at,
            w,
            s_min: lo,
            s_max: hi,
            target,
            at,
        }
    }

    /// The same target, range and distance along a new direction.
    #[must_use]
    pub fn aimed(&self, w: DVec3) -> Self {
        Self::through(self.target, w, self.at, self.s_min, self.s_max)
    }

    /// The camera moved along the ray so that it reaches the target at `at` instead
    /// (range shifted with it, `s_min` kept ≥ 0).
    #[must_use]
    pub fn closer(&self, at: f64) -> Self {
        let shift = self.at - at;
        Self {
            o: self.o + self.w * shift,
            w: self.w,
            s_min: (self.s_min - shift).max(0.0),
            s_max: self.s_max - shift,
            target: self.target,
            at,
        }
    }

    /// The flat inputs `o, w, s_min, s_max`.
    #[must_use]
    pub fn flat(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(8);
        v.extend(self.o.to_array());
        v.extend(self.w.to_array());
        v.push(self.s_min);
        v.push(self.s_max);
        v
    }
}

/// The far-from-origin transform: a local scene of unit size is shrunk by `k = 1e-3`
/// and moved to a centre `c` about 1e6 from the origin (points become `c + k x`, in
/// f64, so they carry the rounding of coordinates at 1e6). With probability one half
/// the camera is also moved back along its ray by a distance `L ∈ [1, 1e6]`, so that
/// segment parameters are large as well.
#[derive(Clone, Copy, Debug)]
pub struct Far {
    /// The centre.
    pub c: DVec3,
    /// The shrink factor.
    pub k: f64,
    /// The camera's extra distance.
    pub back: f64,
}

impl Far {
    /// A random transform.
    pub fn new(g: &mut Gen) -> Self {
        let c = g.unit() * g.range(1e6, 2e6);
        let back = if g.chance(0.5) {
            0.0
        } else {
            g.log_range(1.0, 1e6)
        };
        Self { c, k: 1e-3, back }
    }

    /// A point.
    #[must_use]
    pub fn point(&self, x: DVec3) -> DVec3 {
        self.c + x * self.k
    }

    /// A length or vector.
    #[must_use]
    pub fn len(&self, x: f64) -> f64 {
        x * self.k
    }

    /// A vector.
    #[must_use]
    pub fn vec(&self, x: DVec3) -> DVec3 {
        x * self.k
    }

    /// A camera segment.
    #[must_use]
    pub fn ray(&self, r: &Ray) -> Ray {
        Ray {
            o: self.point(r.o) - r.w * self.back,
            w: r.w,
            s_min: self.back + r.s_min * self.k,
            s_max: self.back + r.s_max * self.k,
            target: self.point(r.target),
            at: self.back + r.at * self.k,
        }
    }
}

/// A parallelogram `p + α a + β b` and a segment through a chosen point near it.
#[derive(Clone, Copy, Debug)]
pub struct PlaneScene {
    /// Corner.
    pub p: DVec3,
    /// Edge vectors.
    pub a: DVec3,
    /// Edge vectors.
    pub b: DVec3,
    /// The segment.
    pub ray: Ray,
    /// A blur half-width.
    pub r: f64,
}

/// How a [`PlaneScene`] is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlaneKind {
    /// Edges at 0.3 rad or more, the ray at 0.2 rad or more to the plane.
    Typical,
    /// The ray at `theta` to the plane.
    Grazing(f64),
    /// The edges at `phi` to each other.
    ParallelEdges(f64),
}

impl PlaneScene {
    /// Draws a scene. The segment passes through `p + α₀ a + β₀ b + h₀ n̂` with
    /// `α₀, β₀ ∈ [0.1, 0.9]`, `|h₀| ≤ r/2` (`h₀ = 0` if `on_plane`), and contains it
    /// with a margin of at least a third of its parameter.
    pub fn new(g: &mut Gen, kind: PlaneKind, on_plane: bool) -> Self {
        let [e1, e2, e3] = g.maybe_rotated_frame();
        let (la, lb) = (g.range(0.5, 2.0), g.range(0.5, 2.0));
        let phi = match kind {
            PlaneKind::ParallelEdges(phi) => phi,
            _ => g.range(0.3, std::f64::consts::PI - 0.3),
        };
        let a = e1 * la;
        let b = (e1 * phi.cos() + e2 * phi.sin()) * lb;
        let n = e3;
        let p = if g.chance(0.5) {
            DVec3::ZERO
        } else {
            g.point(2.0)
        };
        let r = g.log_range(1e-3, 0.2);
        let (alpha, beta) = (g.range(0.1, 0.9), g.range(0.1, 0.9));
        let h = if on_plane {
            0.0
        } else {
            g.range(-0.5, 0.5) * r
        };
        let target = p + a * alpha + b * beta + n * h;
        let w = match kind {
            PlaneKind::Grazing(theta) => {
                let psi = g.range(0.0, std::f64::consts::TAU);
                let t = e1 * psi.cos() + e2 * psi.sin();
                (t * theta.cos() + n * (g.sign() * theta.sin())).normalize()
            }
            _ => g.away_from_plane(n, 0.2),
        };
        let at = g.range(0.5, 3.0);
        let (lo, hi) = if g.chance(0.5) {
            (0.0, at + g.range(0.5, 3.0))
        } else {
            (g.range(0.0, 0.6) * at, at * g.range(1.5, 4.0))
        };
        Self {
            p,
            a,
            b,
            ray: Ray::through(target, w, at, lo, hi),
            r,
        }
    }

    /// The scene moved far from the origin.
    #[must_use]
    pub fn far(&self, f: &Far) -> Self {
        Self {
            p: f.point(self.p),
            a: f.vec(self.a),
            b: f.vec(self.b),
            ray: f.ray(&self.ray),
            r: f.len(self.r),
        }
    }
}

impl Gen {
    /// A unit vector at least `min_angle` away from the plane with unit normal `n`.
    pub fn away_from_plane(&mut self, n: DVec3, min_angle: f64) -> DVec3 {
        loop {
            let w = self.unit();
            if w.dot(n).abs() >= min_angle.sin() {
                return w;
            }
        }
    }
}

/// A parallelepiped `p + α a + β b + γ d` and a segment through a point inside it.
#[derive(Clone, Copy, Debug)]
pub struct BoxScene {
    /// Corner.
    pub p: DVec3,
    /// Edge vectors.
    pub e: [DVec3; 3],
    /// The segment.
    pub ray: Ray,
}

/// How a [`BoxScene`] is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoxKind {
    /// Well-shaped: the third edge at 0.3 rad or more from the plane of the others.
    Typical,
    /// The third edge at `phi` from the plane of the first two.
    Degenerate(f64),
    /// The ray at `theta` to the face spanned by the first two edges.
    Grazing(f64),
}

impl BoxScene {
    /// Draws a scene; the segment passes through an interior point
    /// `α₀, β₀, γ₀ ∈ [0.1, 0.9]` and contains it with a margin.
    pub fn new(g: &mut Gen, kind: BoxKind) -> Self {
        let [e1, e2, e3] = g.maybe_rotated_frame();
        let l = [g.range(0.5, 2.0), g.range(0.5, 2.0), g.range(0.5, 2.0)];
        let phi_ab = g.range(0.5, std::f64::consts::PI - 0.5);
        let a = e1 * l[0];
        let b = (e1 * phi_ab.cos() + e2 * phi_ab.sin()) * l[1];
        let elev = match kind {
            BoxKind::Degenerate(phi) => phi,
            _ => g.range(0.3, std::f64::consts::FRAC_PI_2),
        };
        let psi = g.range(0.0, std::f64::consts::TAU);
        let in_plane = e1 * psi.cos() + e2 * psi.sin();
        let d = (in_plane * elev.cos() + e3 * (g.sign() * elev.sin())).normalize() * l[2];
        let p = if g.chance(0.5) {
            DVec3::ZERO
        } else {
            g.point(2.0)
        };
        let c = [g.range(0.1, 0.9), g.range(0.1, 0.9), g.range(0.1, 0.9)];
        let target = p + a * c[0] + b * c[1] + d * c[2];
        let w = match kind {
            BoxKind::Grazing(theta) => {
                let psi = g.range(0.0, std::f64::consts::TAU);
                let t = e1 * psi.cos() + e2 * psi.sin();
                (t * theta.cos() + e3 * (g.sign() * theta.sin())).normalize()
            }
            _ => g.unit(),
        };
        let at = g.range(0.5, 3.0);
        let (lo, hi) = if g.chance(0.5) {
            (0.0, at + g.range(0.5, 3.0))
        } else {
            (g.range(0.0, 0.6) * at, at * g.range(1.5, 4.0))
        };
        Self {
            p,
            e: [a, b, d],
            ray: Ray::through(target, w, at, lo, hi),
        }
    }

    /// The scene moved far from the origin.
    #[must_use]
    pub fn far(&self, f: &Far) -> Self {
        Self {
            p: f.point(self.p),
            e: self.e.map(|v| f.vec(v)),
            ray: f.ray(&self.ray),
        }
    }
}

/// Two lines: a camera segment and a beam `x_b + t w_b`, with known closest points.
#[derive(Clone, Copy, Debug)]
pub struct LineScene {
    /// The segment.
    pub ray: Ray,
    /// The beam's start.
    pub xb: DVec3,
    /// The beam's unit direction.
    pub wb: DVec3,
    /// A beam length that contains the closest point with a margin.
    pub length: f64,
    /// The distance of closest approach as drawn (before rounding).
    pub distance: f64,
}

impl LineScene {
    /// Draws two lines at angle `theta` (or a random angle ≥ 0.3 rad for `None`) whose
    /// closest points are `s₀ ∈ [0.5, 3]` along the segment and `t₀ ∈ [0.5, 2]` along
    /// the beam, `distance` apart. With `forward = Some(σ)`, the beam is oriented so
    /// that `σ w_b · (−w) > 0` (towards the peak of a phase function with `g` of sign
    /// `σ`); otherwise a small angle is taken parallel or antiparallel at random.
    pub fn new(g: &mut Gen, theta: Option<f64>, distance: f64, forward: Option<f64>) -> Self {
        let [e1, e2, e3] = g.maybe_rotated_frame();
        let w = e1;
        let th = theta.unwrap_or_else(|| g.range(0.3, std::f64::consts::PI - 0.3));
        let flip = match forward {
            Some(sign) => sign > 0.0,
            None => theta.is_some() && g.chance(0.5),
        };
        let th = if flip { std::f64::consts::PI - th } else { th };
        let wb = (e1 * th.cos() + e2 * th.sin()).normalize();
        let s0 = g.range(0.5, 3.0);
        let t0 = g.range(0.5, 2.0);
        let n = e3 * g.sign();
        let xb = w * s0 + n * distance - wb * t0;
        let o = if g.chance(0.5) {
            DVec3::ZERO
        } else {
            g.point(2.0)
        };
        let (lo, hi) = if g.chance(0.5) {
            (0.0, s0 + g.range(0.5, 3.0))
        } else {
            (g.range(0.0, 0.6) * s0, s0 * g.range(1.5, 4.0))
        };
        Self {
            ray: Ray {
                o,
                w,
                s_min: lo,
                s_max: hi,
                target: o + w * s0,
                at: s0,
            },
            xb: xb + o,
            wb,
            length: t0 * g.range(1.5, 3.0),
            distance,
        }
    }

    /// The scene moved far from the origin.
    #[must_use]
    pub fn far(&self, f: &Far) -> Self {
        Self {
            ray: f.ray(&self.ray),
            xb: f.point(self.xb),
            wb: self.wb,
            length: f.len(self.length),
            distance: f.len(self.distance),
        }
    }
}

/// A ball of radius `r` and a segment passing at `offset · r` from its centre,
/// reaching the closest point at `s_c ≥ r + 0.5`, the range containing it with a
/// margin.
#[derive(Clone, Copy, Debug)]
pub struct BallScene {
    /// The segment.
    pub ray: Ray,
    /// The centre.
    pub c: DVec3,
    /// The radius.
    pub r: f64,
}

impl BallScene {
    /// Draws a scene.
    pub fn new(g: &mut Gen, offset: f64, r: f64) -> Self {
        let c = if g.chance(0.5) {
            DVec3::ZERO
        } else {
            g.point(2.0)
        };
        let w = g.unit();
        let [e1, e2, _] = frame_around(w);
        let psi = g.range(0.0, std::f64::consts::TAU);
        let perp = e1 * psi.cos() + e2 * psi.sin();
        let mid = c + perp * (offset * r);
        let at = r + g.range(0.5, 3.0);
        let (lo, hi) = if g.chance(0.5) {
            (0.0, at + r + g.range(0.5, 3.0))
        } else {
            (g.range(0.0, 0.6) * at, at * g.range(1.5, 4.0))
        };
        Self {
            ray: Ray::through(mid, w, at, lo, hi),
            c,
            r,
        }
    }

    /// The scene moved far from the origin.
    #[must_use]
    pub fn far(&self, f: &Far) -> Self {
        Self {
            ray: f.ray(&self.ray),
            c: f.point(self.c),
            r: f.len(self.r),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_reproducible_and_distinct() {
        let (mut a, mut b, mut c) = (Gen::new("x"), Gen::new("x"), Gen::new("y"));
        let (x, y, z) = (a.u01(), b.u01(), c.u01());
        assert_eq!(x, y);
        assert_ne!(x, z);
    }

    #[test]
    fn logspace_hits_its_ends() {
        let v = logspace(1e-12, 1e-6, 7);
        assert_eq!(v.len(), 7);
        assert!((v[0] - 1e-12).abs() < 1e-27 && (v[6] - 1e-6).abs() < 1e-21);
        assert!((v[3] - 1e-9).abs() < 1e-23);
    }

    #[test]
    fn walk_to_one_stays_below_one() {
        assert!(walk_to_one(8).iter().all(|&u| u < 1.0 && u > 0.0));
    }
}
