//! `geometry`: chords through slabs, parallelepipeds, balls and cylinders; the
//! ray–parallelogram hit; the closest approach of two lines.

use glam::DVec3;
use photon_kernels::geometry::{
    Parallelepiped, Parallelogram, Segment, ball_chord, closest_approach, cylinder_chord,
};

use super::super::generate::{
    BallScene, BoxKind, BoxScene, Far, Gen, LineScene, PlaneKind, PlaneScene, Ray, logspace,
};
use super::super::oracle::{R, V3};
use super::super::{Case, Measure, Regime, Row, Subject};
use super::{Flat, In, ORay};

const CHORD_ROWS: &[Row] = &[Row {
    output: "s−, s+",
    indices: &[0, 1],
    measure: Measure::Cond,
}];

fn segment(r: &mut In<'_, f64>) -> Option<Segment> {
    let (o, w) = (r.v3(), r.v3());
    let (lo, hi) = (r.f(), r.f());
    Segment::new(o, w, lo, hi)
}

static SLAB_CHORD: Subject = Subject {
    name: "slab_chord",
    inputs: "p:3 a:3 b:3 o:3 w:3 s_min s_max r",
    rows: CHORD_ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let (p, a, b) = (r.v3(), r.v3(), r.v3());
        let seg = segment(&mut r)?;
        let c = Parallelogram::new(p, a, b)?.slab_chord(&seg, r.f())?.chord;
        Some(vec![c.s_minus, c.s_plus])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let (p, a, b) = (r.v3(), r.v3(), r.v3());
        let ray = ORay::read(&mut r);
        let ((s0, s1), _) = super::slab_chord(&p, &a, &b, &ray, &r.f())?;
        Some(vec![s0, s1])
    },
};

static BOX_CHORD: Subject = Subject {
    name: "Parallelepiped::chord",
    inputs: "p:3 a:3 b:3 d:3 o:3 w:3 s_min s_max",
    rows: CHORD_ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let (p, a, b, d) = (r.v3(), r.v3(), r.v3(), r.v3());
        let seg = segment(&mut r)?;
        let c = Parallelepiped::new(p, a, b, d)?.chord(&seg)?.chord;
        Some(vec![c.s_minus, c.s_plus])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let p = r.v3();
        let e = [r.v3(), r.v3(), r.v3()];
        let ray = ORay::read(&mut r);
        let ((s0, s1), _) = super::box_chord(&p, &e, &ray)?;
        Some(vec![s0, s1])
    },
};

static BALL_CHORD: Subject = Subject {
    name: "ball_chord",
    inputs: "o:3 w:3 s_min s_max c:3 r",
    rows: CHORD_ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let seg = segment(&mut r)?;
        let c = ball_chord(&seg, r.v3(), r.f())?;
        Some(vec![c.s_minus, c.s_plus])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let ray = ORay::read(&mut r);
        let (s0, s1) = super::ball_chord(&ray, &r.v3(), &r.f())?;
        Some(vec![s0, s1])
    },
};

static CYLINDER_CHORD: Subject = Subject {
    name: "cylinder_chord",
    inputs: "o:3 w:3 s_min s_max x:3 u:3 len r",
    rows: CHORD_ROWS,
    eval: |x| {
        let mut r = In::new(x);
        let seg = segment(&mut r)?;
        let c = cylinder_chord(&seg, r.v3(), r.v3(), r.f(), r.f())?;
        Some(vec![c.s_minus, c.s_plus])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let ray = ORay::read(&mut r);
        let (xb, u, len, rr) = (r.v3(), r.v3(), r.f(), r.f());
        let (s0, s1) = super::cylinder_chord(&ray, &xb, &u, &len, &rr)?;
        Some(vec![s0, s1])
    },
};

static HIT: Subject = Subject {
    name: "Parallelogram::hit",
    inputs: "p:3 a:3 b:3 o:3 w:3 s_min s_max",
    rows: &[
        Row {
            output: "s",
            indices: &[0],
            measure: Measure::Cond,
        },
        Row {
            output: "α, β",
            indices: &[1, 2],
            measure: Measure::Cond,
        },
    ],
    eval: |x| {
        let mut r = In::new(x);
        let (p, a, b) = (r.v3(), r.v3(), r.v3());
        let seg = segment(&mut r)?;
        let h = Parallelogram::new(p, a, b)?.hit(&seg)?;
        Some(vec![h.s, h.alpha, h.beta])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let (p, a, b) = (r.v3(), r.v3(), r.v3());
        let ray = ORay::read(&mut r);
        let (s, al, be) = super::plane_hit(&p, &a, &b, &ray)?;
        Some(vec![s, al, be])
    },
};

static CLOSEST: Subject = Subject {
    name: "closest_approach",
    inputs: "o:3 w:3 s_min s_max x_b:3 w_b:3",
    rows: &[
        Row {
            output: "distance",
            indices: &[0],
            measure: Measure::Cond,
        },
        Row {
            output: "s, t",
            indices: &[1, 2],
            measure: Measure::Cond,
        },
    ],
    eval: |x| {
        let mut r = In::new(x);
        let seg = segment(&mut r)?;
        let a = closest_approach(&seg, r.v3(), r.v3())?;
        Some(vec![a.distance, a.s, a.t])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let ray = ORay::read(&mut r);
        let (xb, wb) = (r.v3(), r.v3());
        let (d, s, t) = closest(&ray, &xb, &wb)?;
        Some(vec![d, s, t])
    },
};

/// Closest points of `o + s w` and `x_b + t w_b` from the normal equations
/// `[w·w  −w·w_b; w·w_b  −w_b·w_b] (s t)ᵀ = (w·q, w_b·q)`, `q = x_b − o` (with the
/// `(w·w)(w_b·w_b) − (w·w_b)²` cancellation the kernel avoids), and the distance of
/// the lines, `|q · (w × w_b)| / |w × w_b|` (the textbook skew-line distance: exactly
/// 0 for exactly coplanar inputs, which the length of the 256-bit difference vector
/// would not be).
pub fn closest(ray: &ORay, xb: &V3, wb: &V3) -> Option<(R, R, R)> {
    let q = xb.sub(&ray.o);
    let a = ray.w.length_squared();
    let b = ray.w.dot(wb);
    let c = wb.length_squared();
    let d = ray.w.dot(&q);
    let e = wb.dot(&q);
    let den = &a * &c - b.sq();
    if den.is_zero() {
        return None;
    }
    let s = (&c * &d - &b * &e) / &den;
    let t = (&b * &d - &a * &e) / &den;
    let n = ray.w.cross(wb);
    Some((q.dot(&n).abs() / n.length(), s, t))
}

fn far_plane(g: &mut Gen, on_plane: bool) -> PlaneScene {
    let s = PlaneScene::new(g, PlaneKind::Typical, on_plane);
    let f = Far::new(g);
    s.far(&f)
}

fn slab_inputs(s: &PlaneScene) -> Vec<f64> {
    Flat::default().v(s.p).v(s.a).v(s.b).ray(&s.ray).f(s.r).0
}

fn hit_inputs(s: &PlaneScene) -> Vec<f64> {
    Flat::default().v(s.p).v(s.a).v(s.b).ray(&s.ray).0
}

fn box_inputs(s: &BoxScene) -> Vec<f64> {
    Flat::default()
        .v(s.p)
        .v(s.e[0])
        .v(s.e[1])
        .v(s.e[2])
        .ray(&s.ray)
        .0
}

/// Angles of the stiff geometric regimes: 96 log-spaced over `[1e-9, 1e-3]`.
fn angles() -> Vec<f64> {
    logspace(1e-9, 1e-3, 96)
}

fn ball_inputs(b: &BallScene) -> Vec<f64> {
    Flat::default().ray(&b.ray).v(b.c).f(b.r).0
}

/// A cylinder and a segment through it. `kind`: `None` typical (the ray at ≥ 0.3 rad
/// to the axis through an interior point), `Some(Ok(θ))` at angle θ to the axis,
/// `Some(Err(k))` passing at `r (1 − 10⁻ᵏ)` from the axis.
fn cylinder_scene(g: &mut Gen, kind: Option<Result<f64, i32>>) -> (Ray, DVec3, DVec3, f64, f64) {
    let [e1, e2, e3] = g.maybe_rotated_frame();
    let u = e3;
    let x = if g.chance(0.5) {
        DVec3::ZERO
    } else {
        g.point(2.0)
    };
    let len = g.range(0.5, 3.0);
    let r = g.log_range(0.01, 0.5);
    let t0 = g.range(0.2, 0.8) * len;
    let psi = g.range(0.0, std::f64::consts::TAU);
    let radial = e1 * psi.cos() + e2 * psi.sin();
    let (target, w) = match kind {
        None => (
            x + u * t0 + radial * (g.range(0.0, 0.9) * r),
            g.away_from(u, 0.3),
        ),
        Some(Ok(theta)) => {
            let axis = u * g.sign();
            (
                x + u * t0 + radial * (g.range(0.0, 0.9) * r),
                g.at_angle(axis, theta),
            )
        }
        Some(Err(k)) => {
            let w = g.away_from(u, 0.3);
            let n = u.cross(w).normalize();
            let rho = r * (1.0 - 10f64.powi(-k));
            (x + u * t0 + n * rho, w)
        }
    };
    let at = g.range(0.5, 3.0);
    let (lo, hi) = if g.chance(0.5) {
        (0.0, at + g.range(0.5, 3.0))
    } else {
        (g.range(0.0, 0.6) * at, at * g.range(1.5, 4.0))
    };
    (Ray::through(target, w, at, lo, hi), x, u, len, r)
}

fn cylinder_inputs(s: (Ray, DVec3, DVec3, f64, f64)) -> Vec<f64> {
    let (ray, x, u, len, r) = s;
    Flat::default().ray(&ray).v(x).v(u).f(len).f(r).0
}

fn line_inputs(s: &LineScene) -> Vec<f64> {
    Flat::default().ray(&s.ray).v(s.xb).v(s.wb).0
}

fn line_distance(g: &mut Gen) -> f64 {
    if g.chance(0.2) {
        0.0
    } else {
        g.log_range(1e-3, 1.0)
    }
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            subject: &SLAB_CHORD,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| slab_inputs(&PlaneScene::new(g, PlaneKind::Typical, false)))
                    .collect()
            },
        },
        Case {
            subject: &SLAB_CHORD,
            regime: Regime::Grazing,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|t| slab_inputs(&PlaneScene::new(g, PlaneKind::Grazing(t), false)))
                    .collect()
            },
        },
        Case {
            subject: &SLAB_CHORD,
            regime: Regime::ParallelEdges,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|p| slab_inputs(&PlaneScene::new(g, PlaneKind::ParallelEdges(p), false)))
                    .collect()
            },
        },
        Case {
            subject: &SLAB_CHORD,
            regime: Regime::Far,
            generate: |g| {
                (0..128)
                    .map(|_| slab_inputs(&far_plane(g, false)))
                    .collect()
            },
        },
        Case {
            subject: &BOX_CHORD,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| box_inputs(&BoxScene::new(g, BoxKind::Typical)))
                    .collect()
            },
        },
        Case {
            subject: &BOX_CHORD,
            regime: Regime::Grazing,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|t| box_inputs(&BoxScene::new(g, BoxKind::Grazing(t))))
                    .collect()
            },
        },
        Case {
            subject: &BOX_CHORD,
            regime: Regime::Degenerate,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|p| box_inputs(&BoxScene::new(g, BoxKind::Degenerate(p))))
                    .collect()
            },
        },
        Case {
            subject: &BOX_CHORD,
            regime: Regime::Far,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let s = BoxScene::new(g, BoxKind::Typical);
                        box_inputs(&s.far(&Far::new(g)))
                    })
                    .collect()
            },
        },
        Case {
            subject: &BALL_CHORD,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let (off, r) = (g.range(0.0, 0.9), g.log_range(0.01, 2.0));
                        ball_inputs(&BallScene::new(g, off, r))
                    })
                    .collect()
            },
        },
        Case {
            subject: &BALL_CHORD,
            regime: Regime::Tangent,
            generate: |g| {
                let mut v = Vec::new();
                for k in 1..=12 {
                    for _ in 0..8 {
                        let r = g.log_range(0.1, 2.0);
                        v.push(ball_inputs(&BallScene::new(g, 1.0 - 10f64.powi(-k), r)));
                    }
                }
                v
            },
        },
        Case {
            subject: &BALL_CHORD,
            regime: Regime::Far,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let (off, r) = (g.range(0.0, 0.9), g.log_range(0.01, 2.0));
                        let b = BallScene::new(g, off, r);
                        ball_inputs(&b.far(&Far::new(g)))
                    })
                    .collect()
            },
        },
        Case {
            subject: &CYLINDER_CHORD,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| cylinder_inputs(cylinder_scene(g, None)))
                    .collect()
            },
        },
        Case {
            subject: &CYLINDER_CHORD,
            regime: Regime::ParallelLines,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|t| cylinder_inputs(cylinder_scene(g, Some(Ok(t)))))
                    .collect()
            },
        },
        Case {
            subject: &CYLINDER_CHORD,
            regime: Regime::Tangent,
            generate: |g| {
                let mut v = Vec::new();
                for k in 1..=12 {
                    for _ in 0..8 {
                        v.push(cylinder_inputs(cylinder_scene(g, Some(Err(k)))));
                    }
                }
                v
            },
        },
        Case {
            subject: &CYLINDER_CHORD,
            regime: Regime::Far,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let (ray, x, u, len, r) = cylinder_scene(g, None);
                        let f = Far::new(g);
                        cylinder_inputs((f.ray(&ray), f.point(x), u, f.len(len), f.len(r)))
                    })
                    .collect()
            },
        },
        Case {
            subject: &HIT,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| hit_inputs(&PlaneScene::new(g, PlaneKind::Typical, true)))
                    .collect()
            },
        },
        Case {
            subject: &HIT,
            regime: Regime::Grazing,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|t| hit_inputs(&PlaneScene::new(g, PlaneKind::Grazing(t), true)))
                    .collect()
            },
        },
        Case {
            subject: &HIT,
            regime: Regime::ParallelEdges,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|p| hit_inputs(&PlaneScene::new(g, PlaneKind::ParallelEdges(p), true)))
                    .collect()
            },
        },
        Case {
            subject: &HIT,
            regime: Regime::Far,
            generate: |g| (0..128).map(|_| hit_inputs(&far_plane(g, true))).collect(),
        },
        Case {
            subject: &CLOSEST,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let d = line_distance(g);
                        line_inputs(&LineScene::new(g, None, d, None))
                    })
                    .collect()
            },
        },
        Case {
            subject: &CLOSEST,
            regime: Regime::ParallelLines,
            generate: |g| {
                angles()
                    .into_iter()
                    .map(|t| {
                        let d = line_distance(g);
                        line_inputs(&LineScene::new(g, Some(t), d, None))
                    })
                    .collect()
            },
        },
        Case {
            subject: &CLOSEST,
            regime: Regime::Far,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let d = line_distance(g);
                        let s = LineScene::new(g, None, d, None);
                        line_inputs(&s.far(&Far::new(g)))
                    })
                    .collect()
            },
        },
    ]
}
