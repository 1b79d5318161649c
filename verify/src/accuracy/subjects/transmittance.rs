//! `transmittance`: `Tr`, the chord integrals, the free-flight and chord samplers.

use photon_kernels::transmittance as t;

use super::super::generate::{Gen, logspace, walk_to_one};
use super::super::oracle::R;
use super::super::{Case, Measure, Regime, Row, Subject};
use super::{In, exp_integral};

const VALUE_COND: &[Row] = &[Row {
    output: "value",
    indices: &[0],
    measure: Measure::Cond,
}];

static TRANSMITTANCE: Subject = Subject {
    name: "transmittance",
    inputs: "sigma_t t",
    rows: VALUE_COND,
    eval: |x| t::transmittance(x[0], x[1]).map(|v| vec![v]),
    // exp(−σ t)
    oracle: |x| Some(vec![(-(&x[0] * &x[1])).exp()]),
};

static CHORD_INTEGRAL: Subject = Subject {
    name: "chord_integral",
    inputs: "sigma_t s0 s1",
    rows: VALUE_COND,
    eval: |x| t::chord_integral(x[0], x[1], x[2]).map(|v| vec![v]),
    // (e^{−σ s0} − e^{−σ s1}) / σ
    oracle: |x| Some(vec![exp_integral(&R::c(0.0), &x[0], &x[1], &x[2])]),
};

static AFFINE_CHORD_INTEGRAL: Subject = Subject {
    name: "affine_chord_integral",
    inputs: "c0 c1 s0 s1",
    rows: VALUE_COND,
    eval: |x| t::affine_chord_integral(x[0], x[1], x[2], x[3]).map(|v| vec![v]),
    oracle: |x| Some(vec![exp_integral(&x[0], &x[1], &x[2], &x[3])]),
};

static SAMPLE_FREE_FLIGHT: Subject = Subject {
    name: "sample_free_flight",
    inputs: "sigma_t u",
    rows: &[Row {
        output: "ℓ",
        indices: &[0],
        measure: Measure::Rel,
    }],
    eval: |x| t::sample_free_flight(x[0], x[1]).map(|v| vec![v]),
    // −ln(1 − u) / σ
    oracle: |x| Some(vec![-(1.0 - &x[1]).ln()? / &x[0]]),
};

static SAMPLE_CHORD: Subject = Subject {
    name: "sample_chord",
    inputs: "sigma_t s0 s1 u",
    // cond: near u → 1 at large depth the offset is ill-conditioned in u (κ up to 1e14):
    // rounding u·expm1(−τ) is a relative change of u of order ε.
    rows: &[Row {
        output: "s",
        indices: &[0],
        measure: Measure::Cond,
    }],
    eval: |x| t::sample_chord(x[0], x[1], x[2], x[3]).map(|(s, _)| vec![s]),
    // The inverse cdf of e^{−σ s} on [s0, s1]: s0 − ln(1 − u (1 − e^{−σ Δ})) / σ.
    oracle: |x| {
        let mut r = In::new(x);
        let (sigma, s0, s1, u) = (r.f(), r.f(), r.f(), r.f());
        let delta = &s1 - &s0;
        if sigma.is_zero() {
            return Some(vec![&s0 + &u * &delta]);
        }
        let f = 1.0 - (-(&sigma * &delta)).exp();
        Some(vec![&s0 - (1.0 - &u * &f).ln()? / &sigma])
    },
};

/// A chord `(σ, s0, s1)` with optical depths `τ0 = σ s0`, `τΔ = σ (s1 − s0)`.
fn chord(sigma: f64, tau0: f64, tau_delta: f64) -> (f64, f64, f64) {
    let s0 = tau0 / sigma;
    (sigma, s0, s0 + tau_delta / sigma)
}

/// Thin media (small σ, ordinary lengths) and short chords (ordinary σ, tiny Δ).
fn small_chords(g: &mut Gen) -> Vec<(f64, f64, f64)> {
    let mut v = Vec::new();
    for tau in logspace(1e-12, 1e-6, 48) {
        // Thin medium: σ tiny, the chord of length 0.1..2 from s0 ∈ {0, [0, 2]}.
        let delta = g.range(0.1, 2.0);
        let s0 = if g.chance(0.3) {
            0.0
        } else {
            g.range(0.0, 2.0)
        };
        let sigma = tau / delta;
        v.push((sigma, s0, s0 + delta));
        // Short chord: σ ordinary, Δ tiny, starting at 0 or at an optical depth ≤ 5.
        let sigma = g.log_range(1e-2, 1e2);
        let tau0 = if g.chance(0.3) {
            0.0
        } else {
            g.range(0.0, 5.0)
        };
        v.push(chord(sigma, tau0, tau));
    }
    v
}

fn huge_chords(g: &mut Gen) -> Vec<(f64, f64, f64)> {
    logspace(1.0, 1e4, 96)
        .into_iter()
        .map(|tau| {
            let sigma = g.log_range(1e-2, 1e3);
            let tau0 = if g.chance(0.4) {
                0.0
            } else {
                g.range(0.0, 700.0)
            };
            chord(sigma, tau0, tau)
        })
        .collect()
}

fn typical_chords(g: &mut Gen) -> Vec<(f64, f64, f64)> {
    (0..96)
        .map(|_| {
            let sigma = g.log_range(1e-2, 1e2);
            let tau0 = if g.chance(0.25) {
                0.0
            } else {
                g.range(0.0, 5.0)
            };
            chord(sigma, tau0, g.log_range(1e-2, 10.0))
        })
        .collect()
}

fn flat3(v: Vec<(f64, f64, f64)>) -> Vec<Vec<f64>> {
    v.into_iter().map(|(a, b, c)| vec![a, b, c]).collect()
}

/// Uniforms for the samplers: random, plus 0 and the walk to 1.
fn uniforms(g: &mut Gen, n: usize) -> Vec<f64> {
    let mut u: Vec<f64> = (0..n).map(|_| g.u01()).collect();
    u.push(0.0);
    u.extend(walk_to_one(4));
    u
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            subject: &TRANSMITTANCE,
            regime: Regime::Typical,
            generate: |g| {
                (0..96)
                    .map(|_| {
                        let sigma = g.log_range(1e-3, 1e3);
                        vec![sigma, g.log_range(1e-2, 10.0) / sigma]
                    })
                    .collect()
            },
        },
        Case {
            subject: &TRANSMITTANCE,
            regime: Regime::SmallDepth,
            generate: |g| {
                logspace(1e-12, 1e-6, 96)
                    .into_iter()
                    .map(|tau| {
                        let sigma = g.log_range(1e-3, 1e3);
                        vec![sigma, tau / sigma]
                    })
                    .collect()
            },
        },
        Case {
            subject: &TRANSMITTANCE,
            regime: Regime::HugeDepth,
            generate: |g| {
                logspace(1.0, 1e4, 96)
                    .into_iter()
                    .map(|tau| {
                        let sigma = g.log_range(1e-3, 1e3);
                        vec![sigma, tau / sigma]
                    })
                    .collect()
            },
        },
        Case {
            subject: &CHORD_INTEGRAL,
            regime: Regime::Typical,
            generate: |g| flat3(typical_chords(g)),
        },
        Case {
            subject: &CHORD_INTEGRAL,
            regime: Regime::SmallDepth,
            generate: |g| flat3(small_chords(g)),
        },
        Case {
            subject: &CHORD_INTEGRAL,
            regime: Regime::HugeDepth,
            generate: |g| flat3(huge_chords(g)),
        },
        Case {
            subject: &AFFINE_CHORD_INTEGRAL,
            regime: Regime::Typical,
            generate: |g| {
                (0..96)
                    .map(|_| {
                        let c1 = g.sign() * g.log_range(1e-2, 10.0);
                        let s0 = g.range(-2.0, 2.0);
                        vec![g.range(-3.0, 3.0), c1, s0, s0 + g.range(0.1, 3.0)]
                    })
                    .collect()
            },
        },
        Case {
            subject: &AFFINE_CHORD_INTEGRAL,
            regime: Regime::SmallDepth,
            generate: |g| {
                logspace(1e-12, 1e-6, 96)
                    .into_iter()
                    .map(|tau| {
                        let delta = g.range(0.1, 2.0);
                        let s0 = g.range(-1.0, 1.0);
                        let c1 = g.sign() * tau / delta;
                        vec![g.range(-2.0, 2.0), c1, s0, s0 + delta]
                    })
                    .collect()
            },
        },
        Case {
            subject: &AFFINE_CHORD_INTEGRAL,
            regime: Regime::HugeDepth,
            generate: |g| {
                // |c1| Δ up to 1e4, c0 chosen so that the exponent at the chord's larger
                // end is in [−5, 5]: the result is representable, c0 + c1 s cancels.
                logspace(1.0, 1e4, 96)
                    .into_iter()
                    .map(|tau| {
                        let delta = g.log_range(0.01, 10.0);
                        let s0 = g.range(-2.0, 2.0);
                        let s1 = s0 + delta;
                        let c1 = g.sign() * tau / delta;
                        let start = if c1 >= 0.0 { s0 } else { s1 };
                        vec![-c1 * start + g.range(-5.0, 5.0), c1, s0, s1]
                    })
                    .collect()
            },
        },
        Case {
            subject: &SAMPLE_FREE_FLIGHT,
            regime: Regime::Typical,
            generate: |g| {
                (0..96)
                    .map(|_| vec![g.log_range(1e-3, 1e3), g.u01()])
                    .collect()
            },
        },
        Case {
            subject: &SAMPLE_FREE_FLIGHT,
            regime: Regime::SmallDepth,
            generate: |g| {
                let mut v: Vec<Vec<f64>> = logspace(1e-12, 1e-6, 96)
                    .into_iter()
                    .map(|u| vec![g.log_range(1e-3, 1e3), u])
                    .collect();
                v.push(vec![1.0, 0.0]);
                v
            },
        },
        Case {
            subject: &SAMPLE_FREE_FLIGHT,
            regime: Regime::HugeDepth,
            generate: |g| {
                walk_to_one(48)
                    .into_iter()
                    .map(|u| vec![g.log_range(1e-3, 1e3), u])
                    .collect()
            },
        },
        Case {
            subject: &SAMPLE_CHORD,
            regime: Regime::Typical,
            generate: |g| {
                let chords = typical_chords(g);
                with_uniforms(g, chords)
            },
        },
        Case {
            subject: &SAMPLE_CHORD,
            regime: Regime::SmallDepth,
            generate: |g| {
                let mut chords = small_chords(g);
                // σ = 0 exactly: the uniform limit.
                chords.push((0.0, 0.5, 2.0));
                with_uniforms(g, chords)
            },
        },
        Case {
            subject: &SAMPLE_CHORD,
            regime: Regime::HugeDepth,
            generate: |g| {
                let chords = huge_chords(g);
                with_uniforms(g, chords)
            },
        },
    ]
}

/// Each chord with a random uniform; every eighth chord also with the edge uniforms.
fn with_uniforms(g: &mut Gen, chords: Vec<(f64, f64, f64)>) -> Vec<Vec<f64>> {
    let mut v = Vec::new();
    for (i, (s, a, b)) in chords.into_iter().enumerate() {
        v.push(vec![s, a, b, g.u01()]);
        if i % 8 == 0 {
            for u in uniforms(g, 0) {
                v.push(vec![s, a, b, u]);
            }
        }
    }
    v
}
