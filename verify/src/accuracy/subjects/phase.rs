//! `phase`: Henyey–Greenstein value and sampling.

use photon_kernels::phase::{HenyeyGreenstein, Phase};

use super::super::generate::{Gen, logspace, walk_to_one};
use super::super::{Case, Measure, Regime, Row, Subject};
use super::hg;

static HG_EVAL: Subject = Subject {
    name: "HG eval",
    inputs: "g cos",
    rows: &[Row {
        output: "f_p",
        indices: &[0],
        measure: Measure::Rel,
    }],
    eval: |x| HenyeyGreenstein::new(x[0])?.eval(x[1]).map(|v| vec![v]),
    oracle: |x| Some(vec![hg(&x[0], &x[1])]),
};

static HG_EVAL_OMC: Subject = Subject {
    name: "HG eval_one_minus_cos",
    inputs: "g one_minus_cos",
    rows: &[Row {
        output: "f_p",
        indices: &[0],
        measure: Measure::Rel,
    }],
    eval: |x| {
        HenyeyGreenstein::new(x[0])?
            .eval_one_minus_cos(x[1])
            .map(|v| vec![v])
    },
    // The kernel clamps 1 − cos to [0, 2]; hg() clamps cos to [−1, 1], the same.
    oracle: |x| Some(vec![hg(&x[0], &(1.0 - &x[1]))]),
};

/// The rows of `sample_cos`: `cos` (`cond`: it crosses 0), `sin` and `1 − cos`
/// recovered from the outputs without cancellation (`rel`: the kernel documents both
/// outputs as free of cancellation, and `1 ∓ g`, `1 ∓ u` are exact in f64 near the
/// peaks, so full relative accuracy is possible even where κ in `g` is 1e4). `1 − cos`
/// formed by subtracting the returned `cos` from 1 is not a row: the representation
/// of `cos` alone gives it a relative error of up to `ε / (2(1 − cos))`, 100 % as
/// `u → 0`.
const SAMPLE_ROWS: &[Row] = &[
    Row {
        output: "cos",
        indices: &[0],
        measure: Measure::Cond,
    },
    Row {
        output: "sin",
        indices: &[1],
        measure: Measure::Rel,
    },
    Row {
        output: "1−cos as sin²/(1+cos)",
        indices: &[2],
        measure: Measure::Rel,
    },
];

static HG_SAMPLE: Subject = Subject {
    name: "HG sample_cos",
    inputs: "g u",
    rows: SAMPLE_ROWS,
    eval: |x| {
        let (cos, sin) = HenyeyGreenstein::new(x[0])?.sample_cos(x[1])?;
        // What a caller can form from the two outputs: sin²/(1 + cos) has no
        // cancellation for cos ≥ 0; 1 − cos has none for cos < 0.
        let omc = if cos >= 0.0 {
            sin * sin / (1.0 + cos)
        } else {
            1.0 - cos
        };
        Some(vec![cos, sin, omc])
    },
    // The classical inversion cos = (1 + g² − ((1 − g²)/(1 + g − 2gu))²) / (2g),
    // cos = 1 − 2u at g = 0; sin = √(1 − cos²).
    oracle: |x| {
        let (g, u) = (&x[0], &x[1]);
        let cos = if g.is_zero() {
            1.0 - 2.0 * u
        } else {
            let k = (1.0 - g.sq()) / (1.0 + g - 2.0 * g * u);
            (1.0 + g.sq() - k.sq()) / (2.0 * g)
        };
        let sin = (1.0 - cos.sq()).sqrt()?;
        let omc = 1.0 - &cos;
        Some(vec![cos, sin, omc])
    },
};

/// `g` values of the forward regime: ±(1 − 10⁻ᵏ), k = 1..4, and |g| ∈ [0.9, 0.9999].
fn forward_g(g: &mut Gen) -> Vec<f64> {
    let mut v = Vec::new();
    for k in 1..=4 {
        let x = 1.0 - 10f64.powi(-k);
        v.push(x);
        v.push(-x);
    }
    for _ in 0..8 {
        v.push(g.sign() * g.range(0.9, 0.9999));
    }
    v
}

fn weak_g() -> Vec<f64> {
    let mut v = vec![0.0];
    for x in logspace(1e-12, 1e-6, 7) {
        v.push(x);
        v.push(-x);
    }
    v
}

/// `1 − cos` at the peak and beyond: log-spaced over [1e-16, 2], with 0 and 2.
fn omc_grid() -> Vec<f64> {
    let mut v = vec![0.0, 2.0];
    // Clamped: the top of the grid rounds to 2 + 4e-16, outside the domain.
    v.extend(logspace(1e-16, 2.0, 14).into_iter().map(|a| a.min(2.0)));
    v
}

/// Uniforms: random, log-spaced towards 0, the walk to 1.
fn sample_uniforms(g: &mut Gen) -> Vec<f64> {
    let mut u: Vec<f64> = (0..4).map(|_| g.u01()).collect();
    u.push(0.0);
    u.extend(logspace(1e-16, 1e-2, 5));
    u.extend(walk_to_one(1).into_iter().step_by(3));
    u
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            subject: &HG_EVAL,
            regime: Regime::Typical,
            generate: |g| {
                (0..96)
                    .map(|_| vec![g.range(-0.95, 0.95), g.range(-1.0, 1.0)])
                    .collect()
            },
        },
        Case {
            subject: &HG_EVAL,
            regime: Regime::ForwardPhase,
            generate: |g| {
                let mut v = Vec::new();
                for gv in forward_g(g) {
                    for a in omc_grid() {
                        // The peak is at cos = sign(g).
                        let cos = if gv > 0.0 { 1.0 - a } else { a - 1.0 };
                        v.push(vec![gv, cos]);
                    }
                }
                v
            },
        },
        Case {
            subject: &HG_EVAL,
            regime: Regime::WeakPhase,
            generate: |g| {
                let mut v = Vec::new();
                for gv in weak_g() {
                    for c in [-1.0, 1.0, 0.0] {
                        v.push(vec![gv, c]);
                    }
                    for _ in 0..6 {
                        v.push(vec![gv, g.range(-1.0, 1.0)]);
                    }
                }
                v
            },
        },
        Case {
            subject: &HG_EVAL_OMC,
            regime: Regime::Typical,
            generate: |g| {
                (0..96)
                    .map(|_| vec![g.range(-0.95, 0.95), g.range(0.0, 2.0)])
                    .collect()
            },
        },
        Case {
            subject: &HG_EVAL_OMC,
            regime: Regime::ForwardPhase,
            generate: |g| {
                let mut v = Vec::new();
                for gv in forward_g(g) {
                    for a in omc_grid() {
                        v.push(vec![gv, a]);
                    }
                    for a in logspace(1e-300, 1e-17, 4) {
                        v.push(vec![gv, a]);
                    }
                }
                v
            },
        },
        Case {
            subject: &HG_EVAL_OMC,
            regime: Regime::WeakPhase,
            generate: |g| {
                let mut v = Vec::new();
                for gv in weak_g() {
                    for _ in 0..8 {
                        v.push(vec![gv, g.range(0.0, 2.0)]);
                    }
                }
                v
            },
        },
        Case {
            subject: &HG_SAMPLE,
            regime: Regime::Typical,
            generate: |g| {
                (0..96)
                    .map(|_| vec![g.range(-0.95, 0.95), g.u01()])
                    .collect()
            },
        },
        Case {
            subject: &HG_SAMPLE,
            regime: Regime::ForwardPhase,
            generate: |g| {
                let mut v = Vec::new();
                for gv in forward_g(g) {
                    for u in sample_uniforms(g) {
                        v.push(vec![gv, u]);
                    }
                }
                v
            },
        },
        Case {
            subject: &HG_SAMPLE,
            regime: Regime::WeakPhase,
            generate: |g| {
                let mut v = Vec::new();
                for gv in weak_g() {
                    for u in sample_uniforms(g) {
                        v.push(vec![gv, u]);
                    }
                }
                v
            },
        },
    ]
}
