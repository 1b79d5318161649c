//! `estimator`: the values of Q-B0D, Q-B1D, B-B1D, P-B3D and V-B, with visibility
//! always true (so the chord estimators return their analytic integral exactly) and
//! Henyey–Greenstein media.

use glam::DVec3;
use photon_kernels::control_variate::ChordSampling;
use photon_kernels::estimator::{
    Edge, Medium, PhotonBeam, PhotonPlane, PhotonPoint, PhotonVolume, bb1d, pb3d, qb0d, qb1d,
    qb1d_from, vb,
};
use photon_kernels::geometry::Segment;
use photon_kernels::kernel::Kernel;
use photon_kernels::phase::HenyeyGreenstein;

use super::super::generate::{
    BallScene, BoxKind, BoxScene, Far, Gen, LineScene, PlaneKind, PlaneScene, Ray, frame_around,
    logspace,
};
use super::super::oracle::{R, V3, det};
use super::super::{Case, Measure, Regime, Row, Subject};
use super::{Flat, In, ORay, exp_integral, hg};

const ROWS: &[Row] = &[Row {
    output: "value",
    indices: &[0],
    measure: Measure::Cond,
}];

/// Samples per estimator case.
const N: usize = 64;

fn medium(r: &mut In<'_, f64>) -> Option<Medium<HenyeyGreenstein>> {
    let (s, a, g) = (r.f(), r.f(), r.f());
    Medium::new(s, a, HenyeyGreenstein::new(g)?)
}

fn edge(r: &mut In<'_, f64>) -> Edge {
    Edge {
        dir: r.v3(),
        length: r.f(),
        decay: r.f(),
    }
}

fn segment(r: &mut In<'_, f64>) -> Option<Segment> {
    let (o, w) = (r.v3(), r.v3());
    let (lo, hi) = (r.f(), r.f());
    Segment::new(o, w, lo, hi)
}

/// `(σ_s, σ_t, g)` of the oracle; `σ_t = σ_s + σ_a` exactly.
fn o_medium(r: &mut In<'_, R>) -> (R, R, R) {
    let (s, a, g) = (r.f(), r.f(), r.f());
    let t = &s + &a;
    (s, t, g)
}

/// An edge `(w, t, k)` of the oracle.
struct OEdge {
    w: V3,
    t: R,
    k: R,
}

impl OEdge {
    fn read(r: &mut In<'_, R>) -> Self {
        Self {
            w: r.v3(),
            t: r.f(),
            k: r.f(),
        }
    }
    fn vector(&self) -> V3 {
        self.w.scale(&self.t)
    }
    /// `k t`: the decay per unit of the edge's coordinate.
    fn rate(&self) -> R {
        &self.k * &self.t
    }
}

fn neg(v: &V3) -> V3 {
    V3::new(-&v.x, -&v.y, -&v.z)
}

static QB0D: Subject = Subject {
    name: "qb0d",
    inputs: "sigma_s sigma_a g p:3 w_a:3 t_a k_a w_b:3 t_b k_b phi o:3 w:3 s_min s_max",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let m = medium(&mut r)?;
        let (p, a, b) = (r.v3(), edge(&mut r), edge(&mut r));
        let plane = PhotonPlane::new(p, a, b, r.f())?;
        let seg = segment(&mut r)?;
        Some(vec![qb0d(&m, &plane, &seg, |_, _, _| true)?.value])
    },
    // σ_s² f_p(w_b·−w) e^{−(σ_t s + k_a t_a α + k_b t_b β)} Φ / |det[w_a, w_b, w]|.
    oracle: |x| {
        let mut r = In::new(x);
        let (ss, st, g) = o_medium(&mut r);
        let (p, a, b) = (r.v3(), OEdge::read(&mut r), OEdge::read(&mut r));
        let phi = r.f();
        let ray = ORay::read(&mut r);
        let (s, al, be) = super::plane_hit(&p, &a.vector(), &b.vector(), &ray)?;
        let fp = hg(&g, &neg(&b.w).dot(&ray.w));
        let expo = &st * &s + a.rate() * &al + b.rate() * &be;
        let jac = det(&a.w, &b.w, &ray.w).abs();
        Some(vec![ss.sq() * fp * (-expo).exp() * phi / jac])
    },
};

// σ_s² f_p Φ / (2r |w_a × w_b|) · ∫ e^{−(σ_t s + k_a t_a α(s) + k_b t_b β(s))} ds
// over the slab chord.
const QB1D_ORACLE: fn(&[R]) -> Option<Vec<R>> = |x| {
    let mut r = In::new(x);
    let (ss, st, g) = o_medium(&mut r);
    let (p, a, b) = (r.v3(), OEdge::read(&mut r), OEdge::read(&mut r));
    let phi = r.f();
    let ray = ORay::read(&mut r);
    let rr = r.f();
    let ((s0, s1), [al, be]) = super::slab_chord(&p, &a.vector(), &b.vector(), &ray, &rr)?;
    let c0 = a.rate() * &al.0 + b.rate() * &be.0;
    let c1 = &st + a.rate() * &al.1 + b.rate() * &be.1;
    let integral = exp_integral(&c0, &c1, &s0, &s1);
    let fp = hg(&g, &neg(&b.w).dot(&ray.w));
    let jac = a.w.cross(&b.w).length();
    Some(vec![ss.sq() * fp * phi * integral / (2.0 * rr * jac)])
};

/// `qb1d`, or (`from_view`) `qb1d_from` with the plane viewed from the segment's
/// origin, on one input vector.
fn qb1d_eval(x: &[f64], from_view: bool) -> Option<Vec<f64>> {
    let mut r = In::new(x);
    let m = medium(&mut r)?;
    let (p, a, b) = (r.v3(), edge(&mut r), edge(&mut r));
    let plane = PhotonPlane::new(p, a, b, r.f())?;
    let seg = segment(&mut r)?;
    let (radius, u, cv) = (r.f(), [0.5], ChordSampling::ControlVariate);
    let c = if from_view {
        let view = plane.view_from(seg.origin(), radius);
        qb1d_from(&m, &view, &seg, &u, cv, |_, _, _| true)
    } else {
        qb1d(&m, &plane, &seg, radius, &u, cv, |_, _, _| true)
    }?;
    Some(vec![c.value])
}

/// The inputs of `qb1d` and `qb1d_from`, which share [`qb1d_eval`] and the oracle.
const QB1D_INPUTS: &str =
    "sigma_s sigma_a g p:3 w_a:3 t_a k_a w_b:3 t_b k_b phi o:3 w:3 s_min s_max r";

static QB1D: Subject = Subject {
    name: "qb1d",
    inputs: QB1D_INPUTS,
    rows: ROWS,
    eval: |x| qb1d_eval(x, false),
    oracle: QB1D_ORACLE,
};

/// `qb1d_from` with the plane viewed from the segment's origin: what a renderer with a
/// pinhole camera calls. The same integral as `qb1d` (its oracle).
static QB1D_FROM: Subject = Subject {
    name: "qb1d_from",
    inputs: QB1D_INPUTS,
    rows: ROWS,
    eval: |x| qb1d_eval(x, true),
    oracle: QB1D_ORACLE,
};

static BB1D: Subject = Subject {
    name: "bb1d (Epanechnikov)",
    inputs: "sigma_s sigma_a g x_b:3 w_b:3 t_b k_b phi o:3 w:3 s_min s_max r",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let m = medium(&mut r)?;
        let (xb, e) = (r.v3(), edge(&mut r));
        let beam = PhotonBeam::new(xb, e, r.f())?;
        let seg = segment(&mut r)?;
        let c = bb1d(&m, &beam, &seg, Kernel::Epanechnikov, r.f())?;
        Some(vec![c.value])
    },
    // K1(d) σ_s f_p(w_b·−w) e^{−σ_t s*} e^{−k t*} Φ / |w_b × w|, closest points from the
    // normal equations.
    oracle: |x| {
        let mut r = In::new(x);
        let (ss, st, g) = o_medium(&mut r);
        let (xb, e) = (r.v3(), OEdge::read(&mut r));
        let phi = r.f();
        let ray = ORay::read(&mut r);
        let rr = r.f();
        let (d, s, t) = super::geometry::closest(&ray, &xb, &e.w)?;
        let inside = s >= ray.s_min && s <= ray.s_max && t >= 0.0 && t <= e.t;
        if !inside {
            return None;
        }
        let k1 = if d > rr {
            R::c(0.0)
        } else {
            0.75 / &rr * (1.0 - (&d / &rr).sq())
        };
        let fp = hg(&g, &neg(&e.w).dot(&ray.w));
        let decay = (-(&st * &s + &e.k * &t)).exp();
        let jac = e.w.cross(&ray.w).length();
        Some(vec![k1 * ss * fp * decay * phi / jac])
    },
};

static PB3D: Subject = Subject {
    name: "pb3d",
    inputs: "sigma_s sigma_a g x:3 w_p:3 phi o:3 w:3 s_min s_max r",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let m = medium(&mut r)?;
        let photon = PhotonPoint::new(r.v3(), r.v3(), r.f())?;
        let seg = segment(&mut r)?;
        Some(vec![pb3d(&m, &photon, &seg, r.f())?.value])
    },
    // f_p(w_p·−w) σ_s/σ_t Φ · 3/(4π r³) · ∫ e^{−σ_t s} ds over the ball chord.
    oracle: |x| {
        let mut r = In::new(x);
        let (ss, st, g) = o_medium(&mut r);
        let (xp, wp, phi) = (r.v3(), r.v3(), r.f());
        let ray = ORay::read(&mut r);
        let rr = r.f();
        let (s0, s1) = super::ball_chord(&ray, &xp, &rr)?;
        let integral = exp_integral(&R::c(0.0), &st, &s0, &s1);
        let fp = hg(&g, &neg(&wp).dot(&ray.w));
        let k3 = 3.0 / (4.0 * R::pi() * rr.sq() * &rr);
        Some(vec![fp * (&ss / &st) * phi * k3 * integral])
    },
};

static VB: Subject = Subject {
    name: "vb",
    inputs: "sigma_s sigma_a g p:3 w_a:3 t_a k_a w_b:3 t_b k_b w_d:3 t_d k_d phi o:3 w:3 s_min s_max",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let m = medium(&mut r)?;
        let p = r.v3();
        let (a, b, d) = (edge(&mut r), edge(&mut r), edge(&mut r));
        let volume = PhotonVolume::new(p, a, b, d, r.f())?;
        let seg = segment(&mut r)?;
        let c = vb(
            &m,
            &volume,
            &seg,
            &[0.5],
            ChordSampling::ControlVariate,
            |_, _, _| true,
        )?;
        Some(vec![c.value])
    },
    // σ_s³ f_p(w_d·−w) Φ / |det[w_a, w_b, w_d]| · ∫ e^{−(σ_t s + Σ k_i t_i c_i(s))} ds.
    oracle: |x| {
        let mut r = In::new(x);
        let (ss, st, g) = o_medium(&mut r);
        let p = r.v3();
        let e = [
            OEdge::read(&mut r),
            OEdge::read(&mut r),
            OEdge::read(&mut r),
        ];
        let phi = r.f();
        let ray = ORay::read(&mut r);
        let vecs = [e[0].vector(), e[1].vector(), e[2].vector()];
        let ((s0, s1), c) = super::box_chord(&p, &vecs, &ray)?;
        let mut c0 = R::c(0.0);
        let mut c1 = st.clone();
        for (ei, ci) in e.iter().zip(&c) {
            c0 = c0 + ei.rate() * &ci.0;
            c1 = c1 + ei.rate() * &ci.1;
        }
        let integral = exp_integral(&c0, &c1, &s0, &s1);
        let fp = hg(&g, &neg(&e[2].w).dot(&ray.w));
        let jac = det(&e[0].w, &e[1].w, &e[2].w).abs();
        Some(vec![ss.sq() * &ss * fp * phi * integral / jac])
    },
};

/// A medium `(σ_s, σ_a, g)`.
#[derive(Clone, Copy)]
struct Med {
    s: f64,
    a: f64,
    g: f64,
}

impl Med {
    fn typical(g: &mut Gen) -> Self {
        let a = if g.chance(0.3) {
            0.0
        } else {
            g.range(0.0, 1.0)
        };
        Self {
            s: g.range(0.1, 2.0),
            a,
            g: g.range(-0.9, 0.9),
        }
    }

    /// The same albedo and phase with `σ_t = tau` (scenes have unit size).
    fn with_sigma_t(self, g: &mut Gen, tau: f64) -> Self {
        let s = tau * g.range(0.3, 1.0);
        Self {
            s,
            a: (tau - s).max(0.0),
            g: self.g,
        }
    }

    fn scaled(self, k: f64) -> Self {
        Self {
            s: self.s * k,
            a: self.a * k,
            g: self.g,
        }
    }

    fn sigma_t(&self) -> f64 {
        self.s + self.a
    }

    fn flat(&self) -> Flat {
        Flat::default().f(self.s).f(self.a).f(self.g)
    }
}

/// A forward-peaked `g`: ±(1 − 10⁻ᵏ) for `k = 1..=4` in turn, or random in
/// `[0.9, 0.9999]`.
fn forward_g(g: &mut Gen, i: usize) -> f64 {
    let sign = g.sign();
    if i.is_multiple_of(2) {
        sign * (1.0 - 10f64.powi(-(((i / 2) % 4 + 1) as i32)))
    } else {
        sign * g.range(0.9, 0.9999)
    }
}

/// A direction at angle `psi` from `axis`, with its component along the unit `n` at
/// least `0.3 sin psi` (so that a ray near an in-plane `axis` still crosses the plane
/// at an angle of order `psi`).
fn near(g: &mut Gen, axis: DVec3, n: DVec3, psi: f64) -> DVec3 {
    let t = n.cross(axis).normalize();
    let chi = g.range(0.3, std::f64::consts::PI - 0.3);
    (axis * psi.cos() + (t * chi.cos() + n * chi.sin()) * psi.sin()).normalize()
}

/// The parameter of the stiff regime for sample `i`.
fn stiff(regime: Regime, i: usize) -> f64 {
    let grid = |lo: f64, hi: f64| logspace(lo, hi, N)[i];
    match regime {
        Regime::SmallDepth => grid(1e-12, 1e-6),
        Regime::HugeDepth => grid(1.0, 1e4),
        Regime::ForwardPhase => grid(1e-7, 1e-2),
        _ => grid(1e-9, 1e-3),
    }
}

/// Adjusts a scene to the medium regime: `σ_t` for the depth regimes (the camera
/// moved to within an optical depth of 20 of its target for huge depths), the
/// medium scaled for far scenes.
fn depth(g: &mut Gen, regime: Regime, i: usize, m: Med, ray: &mut Ray) -> Med {
    match regime {
        Regime::SmallDepth => m.with_sigma_t(g, stiff(regime, i)),
        Regime::HugeDepth => {
            let m = m.with_sigma_t(g, stiff(regime, i));
            *ray = ray.closer(g.range(0.2, 1.0) * ray.at.min(20.0 / m.sigma_t()));
            m
        }
        _ => m,
    }
}

/// An edge's decay: short (0) or long (`σ_t`), at random.
fn decay(g: &mut Gen, m: &Med) -> f64 {
    if g.chance(0.5) { m.sigma_t() } else { 0.0 }
}

fn plane_inputs(g: &mut Gen, regime: Regime, blurred: bool) -> Vec<Vec<f64>> {
    (0..N)
        .map(|i| {
            let kind = match regime {
                Regime::Grazing => PlaneKind::Grazing(stiff(regime, i)),
                Regime::ParallelEdges => PlaneKind::ParallelEdges(stiff(regime, i)),
                _ => PlaneKind::Typical,
            };
            let mut s = PlaneScene::new(g, kind, !blurred);
            let mut m = Med::typical(g);
            if regime == Regime::ForwardPhase {
                m.g = forward_g(g, i);
                let wb = s.b.normalize();
                let n = s.a.cross(s.b).normalize();
                let w = -near(g, wb, n, stiff(regime, i)) * m.g.signum();
                s.ray = s.ray.aimed(w);
            }
            m = depth(g, regime, i, m, &mut s.ray);
            if regime == Regime::Far {
                let f = Far::new(g);
                s = s.far(&f);
                m = m.scaled(1.0 / (f.back + f.k));
            }
            let (la, lb) = (s.a.length(), s.b.length());
            let mut flat = m
                .flat()
                .v(s.p)
                .v(s.a / la)
                .f(la)
                .f(decay(g, &m))
                .v(s.b / lb)
                .f(lb)
                .f(decay(g, &m))
                .f(g.range(0.1, 10.0))
                .ray(&s.ray);
            if blurred {
                flat = flat.f(s.r);
            }
            flat.0
        })
        .collect()
}

fn beam_inputs(g: &mut Gen, regime: Regime) -> Vec<Vec<f64>> {
    (0..N)
        .map(|i| {
            let mut m = Med::typical(g);
            let r = g.log_range(0.01, 0.3);
            let d = r * g.range(0.0, 0.8);
            let mut s = match regime {
                Regime::ParallelLines => LineScene::new(g, Some(stiff(regime, i)), d, None),
                Regime::ForwardPhase => {
                    m.g = forward_g(g, i);
                    LineScene::new(g, Some(stiff(regime, i)), d, Some(m.g.signum()))
                }
                _ => LineScene::new(g, None, d, None),
            };
            let mut r = r;
            m = depth(g, regime, i, m, &mut s.ray);
            if regime == Regime::Far {
                let f = Far::new(g);
                s = s.far(&f);
                r = f.len(r);
                m = m.scaled(1.0 / (f.back + f.k));
            }
            m.flat()
                .v(s.xb)
                .v(s.wb)
                .f(s.length)
                .f(decay(g, &m))
                .f(g.range(0.1, 10.0))
                .ray(&s.ray)
                .f(r)
                .0
        })
        .collect()
}

fn point_inputs(g: &mut Gen, regime: Regime) -> Vec<Vec<f64>> {
    (0..N)
        .map(|i| {
            let mut m = Med::typical(g);
            let r = g.log_range(0.01, 1.0);
            let offset = if regime == Regime::Tangent {
                1.0 - 10f64.powi(-((i % 12) as i32 + 1))
            } else {
                g.range(0.0, 0.9)
            };
            let mut s = BallScene::new(g, offset, r);
            let mut wp = g.unit();
            if regime == Regime::ForwardPhase {
                m.g = forward_g(g, i);
                let axis = -s.ray.w * m.g.signum();
                let [e1, _, _] = frame_around(axis);
                wp = near(g, axis, e1, stiff(regime, i));
            }
            m = depth(g, regime, i, m, &mut s.ray);
            if regime == Regime::Far {
                let f = Far::new(g);
                s = s.far(&f);
                m = m.scaled(1.0 / (f.back + f.k));
            }
            m.flat()
                .v(s.c)
                .v(wp)
                .f(g.range(0.1, 10.0))
                .ray(&s.ray)
                .f(s.r)
                .0
        })
        .collect()
}

fn volume_inputs(g: &mut Gen, regime: Regime) -> Vec<Vec<f64>> {
    (0..N)
        .map(|i| {
            let kind = match regime {
                Regime::Grazing => BoxKind::Grazing(stiff(regime, i)),
                Regime::Degenerate => BoxKind::Degenerate(stiff(regime, i)),
                _ => BoxKind::Typical,
            };
            let mut s = BoxScene::new(g, kind);
            let mut m = Med::typical(g);
            if regime == Regime::ForwardPhase {
                m.g = forward_g(g, i);
                let axis = -s.e[2].normalize() * m.g.signum();
                let [e1, _, _] = frame_around(axis);
                s.ray = s.ray.aimed(near(g, axis, e1, stiff(regime, i)));
            }
            m = depth(g, regime, i, m, &mut s.ray);
            if regime == Regime::Far {
                let f = Far::new(g);
                s = s.far(&f);
                m = m.scaled(1.0 / (f.back + f.k));
            }
            let mut flat = m.flat().v(s.p);
            for e in s.e {
                let l = e.length();
                flat = flat.v(e / l).f(l).f(decay(g, &m));
            }
            flat.f(g.range(0.1, 10.0)).ray(&s.ray).0
        })
        .collect()
}

pub fn cases() -> Vec<Case> {
    use Regime::*;
    let mut v = Vec::new();
    macro_rules! case {
        ($subject:expr, $regime:expr, $f:expr) => {
            v.push(Case {
                subject: &$subject,
                regime: $regime,
                generate: $f,
            })
        };
    }
    // The plane estimators' regimes (`blurred`: with a slab half-width).
    macro_rules! plane_cases {
        ($subject:expr, $blurred:expr) => {
            case!($subject, Typical, |g| plane_inputs(g, Typical, $blurred));
            case!($subject, SmallDepth, |g| plane_inputs(
                g, SmallDepth, $blurred
            ));
            case!($subject, HugeDepth, |g| plane_inputs(
                g, HugeDepth, $blurred
            ));
            case!($subject, Grazing, |g| plane_inputs(g, Grazing, $blurred));
            case!($subject, ParallelEdges, |g| plane_inputs(
                g,
                ParallelEdges,
                $blurred
            ));
            case!($subject, ForwardPhase, |g| plane_inputs(
                g,
                ForwardPhase,
                $blurred
            ));
            case!($subject, Far, |g| plane_inputs(g, Far, $blurred));
        };
    }
    plane_cases!(QB0D, false);
    plane_cases!(QB1D, true);
    plane_cases!(QB1D_FROM, true);
    case!(BB1D, Typical, |g| beam_inputs(g, Typical));
    case!(BB1D, SmallDepth, |g| beam_inputs(g, SmallDepth));
    case!(BB1D, HugeDepth, |g| beam_inputs(g, HugeDepth));
    case!(BB1D, ParallelLines, |g| beam_inputs(g, ParallelLines));
    case!(BB1D, ForwardPhase, |g| beam_inputs(g, ForwardPhase));
    case!(BB1D, Far, |g| beam_inputs(g, Far));
    case!(PB3D, Typical, |g| point_inputs(g, Typical));
    case!(PB3D, SmallDepth, |g| point_inputs(g, SmallDepth));
    case!(PB3D, HugeDepth, |g| point_inputs(g, HugeDepth));
    case!(PB3D, ForwardPhase, |g| point_inputs(g, ForwardPhase));
    case!(PB3D, Tangent, |g| point_inputs(g, Tangent));
    case!(PB3D, Far, |g| point_inputs(g, Far));
    case!(VB, Typical, |g| volume_inputs(g, Typical));
    case!(VB, SmallDepth, |g| volume_inputs(g, SmallDepth));
    case!(VB, HugeDepth, |g| volume_inputs(g, HugeDepth));
    case!(VB, Grazing, |g| volume_inputs(g, Grazing));
    case!(VB, Degenerate, |g| volume_inputs(g, Degenerate));
    case!(VB, ForwardPhase, |g| volume_inputs(g, ForwardPhase));
    case!(VB, Far, |g| volume_inputs(g, Far));
    v
}
