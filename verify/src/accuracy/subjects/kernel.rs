//! `kernel`: the normalised box and Epanechnikov kernels in 1, 2 and 3 dimensions.

use photon_kernels::kernel::Kernel;

use super::super::generate::{Gen, logspace};
use super::super::oracle::R;
use super::super::{Case, Measure, Regime, Row, Subject};

const ROWS: &[Row] = &[Row {
    output: "K1, K2, K3",
    indices: &[0, 1, 2],
    measure: Measure::Cond,
}];

fn eval(k: Kernel, x: &[f64]) -> Option<Vec<f64>> {
    Some(vec![
        k.k1(x[0], x[1])?,
        k.k2(x[0], x[1])?,
        k.k3(x[0], x[1])?,
    ])
}

/// `c_n / r^n · profile(q)` with the constants written out: box `1/(2r)`, `1/(πr²)`,
/// `3/(4πr³)`; Epanechnikov `3/(4r)`, `2/(πr²)`, `15/(8πr³)` times `1 − q²`; 0 outside.
fn oracle(epanechnikov: bool, x: &[R]) -> Vec<R> {
    let (d, r) = (x[0].abs(), &x[1]);
    if d > *r {
        return vec![R::c(0.0), R::c(0.0), R::c(0.0)];
    }
    let pi = R::pi();
    let profile = if epanechnikov {
        1.0 - (&d / r).sq()
    } else {
        R::c(1.0)
    };
    let c = if epanechnikov {
        [R::c(0.75), 2.0 / &pi, 15.0 / (8.0 * &pi)]
    } else {
        [R::c(0.5), 1.0 / &pi, 3.0 / (4.0 * &pi)]
    };
    let r2 = r.sq();
    let r3 = &r2 * r;
    vec![
        &c[0] * &profile / r,
        &c[1] * &profile / &r2,
        &c[2] * &profile / &r3,
    ]
}

static BOX: Subject = Subject {
    name: "kernel box",
    inputs: "d r",
    rows: ROWS,
    eval: |x| eval(Kernel::Box, x),
    oracle: |x| Some(oracle(false, x)),
};

static EPANECHNIKOV: Subject = Subject {
    name: "kernel Epanechnikov",
    inputs: "d r",
    rows: ROWS,
    eval: |x| eval(Kernel::Epanechnikov, x),
    oracle: |x| Some(oracle(true, x)),
};

fn typical(g: &mut Gen) -> Vec<Vec<f64>> {
    (0..96)
        .map(|_| {
            let r = g.log_range(1e-3, 1e3);
            vec![g.sign() * g.u01() * r, r]
        })
        .collect()
}

fn edge(g: &mut Gen) -> Vec<Vec<f64>> {
    let mut q: Vec<f64> = (1..=8)
        .map(|k| 1.0 - f64::from(k) * 2f64.powi(-53))
        .collect();
    q.extend((1..=15).map(|j| 1.0 - 10f64.powi(-j)));
    q.extend([0.0, 1.0, 1e-300, 1e-8]);
    let mut v = Vec::new();
    for r in logspace(1e-90, 1e90, 7) {
        for &q in &q {
            v.push(vec![g.sign() * q * r, r]);
        }
    }
    v
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            subject: &BOX,
            regime: Regime::Typical,
            generate: typical,
        },
        Case {
            subject: &BOX,
            regime: Regime::KernelEdge,
            generate: edge,
        },
        Case {
            subject: &EPANECHNIKOV,
            regime: Regime::Typical,
            generate: typical,
        },
        Case {
            subject: &EPANECHNIKOV,
            regime: Regime::KernelEdge,
            generate: edge,
        },
    ]
}
