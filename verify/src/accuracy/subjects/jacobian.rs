//! `jacobian`: the four Jacobians of the estimators.

use glam::DVec3;
use photon_kernels::jacobian;

use super::super::generate::{Gen, logspace};
use super::super::oracle::det;
use super::super::{Case, Measure, Regime, Row, Subject};
use super::{Flat, In};

const ROWS: &[Row] = &[Row {
    output: "J",
    indices: &[0],
    measure: Measure::Cond,
}];

static BEAM_BEAM: Subject = Subject {
    name: "jacobian::beam_beam",
    inputs: "w_b:3 w_c:3",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        Some(vec![jacobian::beam_beam(r.v3(), r.v3())])
    },
    // Lagrange's identity: |a × b| = √(|a|²|b|² − (a·b)²).
    oracle: |x| {
        let mut r = In::new(x);
        let (a, b) = (r.v3(), r.v3());
        Some(vec![
            (a.length_squared() * b.length_squared() - a.dot(&b).sq()).sqrt()?,
        ])
    },
};

static PLANE_RAY: Subject = Subject {
    name: "jacobian::plane_ray",
    inputs: "w_a:3 w_b:3 w_c:3",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        Some(vec![jacobian::plane_ray(r.v3(), r.v3(), r.v3())])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let (a, b, c) = (r.v3(), r.v3(), r.v3());
        // |det[a, b, c]| expanded along c (the kernel expands along a × b).
        Some(vec![det(&c, &a, &b).abs()])
    },
};

static PLANE_AREA: Subject = Subject {
    name: "jacobian::plane_area",
    inputs: "w_a:3 w_b:3",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        Some(vec![jacobian::plane_area(r.v3(), r.v3())])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let (a, b) = (r.v3(), r.v3());
        Some(vec![
            (a.length_squared() * b.length_squared() - a.dot(&b).sq()).sqrt()?,
        ])
    },
};

static VOLUME: Subject = Subject {
    name: "jacobian::volume",
    inputs: "w_a:3 w_b:3 w_c:3",
    rows: ROWS,
    eval: |x| {
        let mut r = In::new(x);
        Some(vec![jacobian::volume(r.v3(), r.v3(), r.v3())])
    },
    oracle: |x| {
        let mut r = In::new(x);
        let (a, b, c) = (r.v3(), r.v3(), r.v3());
        Some(vec![det(&c, &a, &b).abs()])
    },
};

/// A pair of unit vectors at angle `theta` (or its supplement), in the axis frame or a
/// random one.
fn pair(g: &mut Gen, theta: f64) -> (DVec3, DVec3) {
    let [e1, e2, _] = g.maybe_rotated_frame();
    let th = if g.chance(0.5) {
        std::f64::consts::PI - theta
    } else {
        theta
    };
    (e1, (e1 * th.cos() + e2 * th.sin()).normalize())
}

/// A third unit vector at `theta` out of the plane of the first two.
fn out_of_plane(g: &mut Gen, a: DVec3, b: DVec3, theta: f64) -> DVec3 {
    let n = a.cross(b).normalize();
    let t = (a * g.range(-1.0, 1.0) + b * g.range(-1.0, 1.0)).normalize();
    (t * theta.cos() + n * (g.sign() * theta.sin())).normalize()
}

fn typical_pair(g: &mut Gen) -> (DVec3, DVec3) {
    let t = g.range(0.2, std::f64::consts::PI - 0.2);
    pair(g, t)
}

fn two(v: (DVec3, DVec3)) -> Vec<f64> {
    Flat::default().v(v.0).v(v.1).0
}

fn three(a: DVec3, b: DVec3, c: DVec3) -> Vec<f64> {
    Flat::default().v(a).v(b).v(c).0
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            subject: &BEAM_BEAM,
            regime: Regime::Typical,
            generate: |g| (0..128).map(|_| two(typical_pair(g))).collect(),
        },
        Case {
            subject: &BEAM_BEAM,
            regime: Regime::ParallelLines,
            generate: |g| {
                logspace(1e-9, 1e-3, 96)
                    .into_iter()
                    .map(|t| two(pair(g, t)))
                    .collect()
            },
        },
        Case {
            subject: &PLANE_RAY,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let (a, b) = typical_pair(g);
                        let t = g.range(0.2, std::f64::consts::FRAC_PI_2);
                        let c = out_of_plane(g, a, b, t);
                        three(a, b, c)
                    })
                    .collect()
            },
        },
        Case {
            subject: &PLANE_RAY,
            regime: Regime::Grazing,
            generate: |g| {
                logspace(1e-9, 1e-3, 96)
                    .into_iter()
                    .map(|t| {
                        let (a, b) = typical_pair(g);
                        let c = out_of_plane(g, a, b, t);
                        three(a, b, c)
                    })
                    .collect()
            },
        },
        Case {
            subject: &PLANE_RAY,
            regime: Regime::ParallelEdges,
            generate: |g| {
                logspace(1e-9, 1e-3, 96)
                    .into_iter()
                    .map(|t| {
                        let (a, b) = pair(g, t);
                        let u = g.range(0.2, std::f64::consts::FRAC_PI_2);
                        let c = out_of_plane(g, a, b, u);
                        three(a, b, c)
                    })
                    .collect()
            },
        },
        Case {
            subject: &PLANE_AREA,
            regime: Regime::Typical,
            generate: |g| (0..128).map(|_| two(typical_pair(g))).collect(),
        },
        Case {
            subject: &PLANE_AREA,
            regime: Regime::ParallelEdges,
            generate: |g| {
                logspace(1e-9, 1e-3, 96)
                    .into_iter()
                    .map(|t| two(pair(g, t)))
                    .collect()
            },
        },
        Case {
            subject: &VOLUME,
            regime: Regime::Typical,
            generate: |g| {
                (0..128)
                    .map(|_| {
                        let (a, b) = typical_pair(g);
                        let t = g.range(0.3, std::f64::consts::FRAC_PI_2);
                        let c = out_of_plane(g, a, b, t);
                        three(a, b, c)
                    })
                    .collect()
            },
        },
        Case {
            subject: &VOLUME,
            regime: Regime::Degenerate,
            generate: |g| {
                logspace(1e-9, 1e-3, 96)
                    .into_iter()
                    .map(|t| {
                        let (a, b) = typical_pair(g);
                        let c = out_of_plane(g, a, b, t);
                        three(a, b, c)
                    })
                    .collect()
            },
        },
    ]
}
