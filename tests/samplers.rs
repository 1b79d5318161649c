//! The samplers against their densities.
//!
//! Chi-square goodness of fit (harness in `support/chi2.rs`; expected counts from
//! quadrature of the density, never from the sampler) for
//!
//! - `Phase::sample` (Henyey–Greenstein at several `g`, isotropic) around non-axis-aligned
//!   incoming directions, binned in `(cos θ, φ)` of a frame built here, density per unit
//!   `(cos, φ)` = `f_p(cos)` from `eval`;
//! - `Phase::sample_cos`, density `2π f_p(cos)` on `[-1, 1]`;
//! - `transmittance::sample_free_flight`, density `σ_t e^{-σ_t t}` on `[0, ∞)`;
//! - `transmittance::sample_chord`, the truncated exponential on `[s0, s1]`;
//!
//! and the sample–pdf–cdf round trips of the same routines. The chi-square tests form one
//! Šidák family of [`SUITE_TESTS`] tests at family-wise `CHI2_ALPHA_FAMILY`; the
//! `harness_*` tests show the harness rejects wrong densities and biased samplers.

mod support;

use core::f64::consts::{PI, TAU};

use glam::DVec3;
use photon_kernels::phase::{HenyeyGreenstein, INV_4PI, Isotropic, Phase};
use photon_kernels::random::uniform;
use photon_kernels::transmittance::{
    free_flight_cdf, sample_chord, sample_free_flight, transmittance,
};
use rand_pcg::Pcg64Mcg;
use support::chi2::{Chi2Outcome, Chi2Test, assert_all_accepted, sample_count};
use support::tolerance::{
    CHORD_CDF_INVERSE_REL, CHORD_WEIGHT_REL, EPS, FREE_FLIGHT_CDF_INVERSE_REL, HG_HAND_ULPS,
    KS_TABLE_P_ABS, SAMPLE_COS_PYTHAGORAS, SAMPLED_DIR_UNIT,
};

/// Henyey–Greenstein mean cosines of the chi-square tests (isotropic comes on top).
const HG_G: [f64; 6] = [-0.9, 0.0, 0.3, 0.9, 0.99, 0.999];
/// Incoming directions (normalised before use): a generic one, one near `-z` (where a
/// naive Frisvad basis is singular), one just below the `z = 0` plane (where the sign
/// branch of the Duff et al. basis switches).
const W_IN: [[f64; 3]; 3] = [[0.3, -0.4, 0.5], [0.02, -0.01, -1.0], [0.6, -0.8, -1e-3]];
/// Extinction coefficients of the free-flight tests.
const FREE_FLIGHT_SIGMA: [f64; 4] = [1e-3, 0.5, 4.0, 1e3];
/// Optical depths `σ_t (s1 - s0)` of the chord tests.
const CHORD_DEPTH: [f64; 3] = [1e-6, 1.0, 30.0];
/// The chord of the chord tests.
const CHORD: (f64, f64) = (0.5, 2.5);

/// Number of chi-square tests expected to accept, the Šidák family `m`: directions for
/// each phase function and incoming direction, `sample_cos` for each phase function,
/// free flights, chords, and the harness's own calibration test.
const SUITE_TESTS: usize = (HG_G.len() + 1) * W_IN.len()
    + (HG_G.len() + 1)
    + FREE_FLIGHT_SIGMA.len()
    + CHORD_DEPTH.len()
    + 1;

/// Samples per chi-square test (×10 with `PHOTON_TESTS_HEAVY=1`).
const SAMPLES: usize = 1_000_000;
/// `cos θ` cells; `φ` cells of the direction tests.
const COS_CELLS: usize = 24;
const PHI_CELLS: usize = 16;

/// Cell edges in `cos θ` on `[-1, 1]`, ascending. With a peak (`g ≠ 0`) they are
/// geometric in the distance `a = 1 ∓ cos` from it, from `a0 = 0.1 (1 - |g|)²` (the
/// HG peak has width `~(1 - |g|)²` in `a`) to 2, after a first cell `[0, a0]`, so that the
/// expected counts stay within a few decades of each other; uniform without a peak.
fn cos_edges(g: f64, cells: usize) -> Vec<f64> {
    if g == 0.0 {
        return (0..=cells)
            .map(|i| -1.0 + 2.0 * i as f64 / cells as f64)
            .collect();
    }
    let a0 = 0.1 * (1.0 - g.abs()).powi(2);
    let ratio = (2.0 / a0).powf(1.0 / (cells - 1) as f64);
    let mut a: Vec<f64> = core::iter::once(0.0)
        .chain((0..cells).map(|i| a0 * ratio.powi(i as i32)))
        .collect();
    a[cells] = 2.0;
    if g > 0.0 {
        a.iter().rev().map(|&a| 1.0 - a).collect()
    } else {
        a.iter().map(|&a| -1.0 + a).collect()
    }
}

fn uniform_edges(lo: f64, hi: f64, cells: usize) -> Vec<f64> {
    let mut e: Vec<f64> = (0..=cells)
        .map(|i| lo + (hi - lo) * i as f64 / cells as f64)
        .collect();
    e[cells] = hi;
    e
}

/// An orthonormal frame `(t1, t2, n)` built independently of the crate's
/// `orthonormal_basis`: Gram–Schmidt of the coordinate axis least aligned with `n`. It
/// differs from the crate's frame by a rotation about `n`, which leaves a uniform `φ`
/// uniform.
struct Frame {
    t1: DVec3,
    t2: DVec3,
    n: DVec3,
}

impl Frame {
    fn new(n: DVec3) -> Self {
        let m = n.abs();
        let axis = if m.x <= m.y && m.x <= m.z {
            DVec3::X
        } else if m.y <= m.z {
            DVec3::Y
        } else {
            DVec3::Z
        };
        let t1 = (axis - n * n.dot(axis)).normalize();
        Self {
            t1,
            t2: n.cross(t1),
            n,
        }
    }

    /// `(cos θ, φ)` of `w`, `φ ∈ [0, 2π]`. `cos` is the same dot product as the crate's
    /// `pdf(w_in, w_out)` takes.
    fn coords(&self, w: DVec3) -> (f64, f64) {
        let mut phi = w.dot(self.t2).atan2(w.dot(self.t1));
        if phi < 0.0 {
            phi += TAU;
        }
        (self.n.dot(w), phi)
    }
}

fn w_in(i: usize) -> DVec3 {
    DVec3::from_array(W_IN[i]).normalize()
}

fn direction_test<P: Phase>(name: &str, phase: P, g: f64, w_index: usize) -> Chi2Outcome {
    let w = w_in(w_index);
    let frame = Frame::new(w);
    Chi2Test::new(name, SAMPLES, SUITE_TESTS).run_2d(
        &cos_edges(g, COS_CELLS),
        &uniform_edges(0.0, TAU, PHI_CELLS),
        |rng| {
            let u = [uniform(rng), uniform(rng)];
            let (c, phi) = frame.coords(phase.sample(w, u)?);
            Some([c, phi])
        },
        |c, _phi| phase.eval(c).unwrap(),
    )
}

fn hg(g: f64) -> HenyeyGreenstein {
    HenyeyGreenstein::new(g).unwrap()
}

#[test]
fn hg_directions_fit_eval() {
    let mut outcomes = Vec::new();
    for &g in &HG_G {
        for k in 0..W_IN.len() {
            outcomes.push(direction_test(&format!("hg_dir_g{g}_w{k}"), hg(g), g, k));
        }
    }
    assert_all_accepted(&outcomes);
}

#[test]
fn isotropic_directions_fit_eval() {
    let outcomes: Vec<_> = (0..W_IN.len())
        .map(|k| direction_test(&format!("iso_dir_w{k}"), Isotropic, 0.0, k))
        .collect();
    assert_all_accepted(&outcomes);
}

fn cos_test<P: Phase>(name: &str, phase: P, g: f64) -> Chi2Outcome {
    Chi2Test::new(name, SAMPLES, SUITE_TESTS).run_1d(
        &cos_edges(g, 2 * COS_CELLS),
        |rng| phase.sample_cos(uniform(rng)).map(|(c, _)| c),
        |c| TAU * phase.eval(c).unwrap(),
    )
}

#[test]
fn sample_cos_fits_eval() {
    let mut outcomes: Vec<_> = HG_G
        .iter()
        .map(|&g| cos_test(&format!("hg_cos_g{g}"), hg(g), g))
        .collect();
    outcomes.push(cos_test("iso_cos", Isotropic, 0.0));
    assert_all_accepted(&outcomes);
}

/// Edges `t = τ/σ` for optical depths `τ = 0, 0.25, …, 10`, then the tail `[10/σ, ∞)`.
fn free_flight_edges(sigma: f64) -> Vec<f64> {
    let mut e: Vec<f64> = (0..=40).map(|i| 0.25 * i as f64 / sigma).collect();
    e.push(f64::INFINITY);
    e
}

fn free_flight_test(name: &str, sampled_sigma: f64, pdf_sigma: f64) -> Chi2Outcome {
    Chi2Test::new(name, SAMPLES, SUITE_TESTS).run_1d(
        &free_flight_edges(pdf_sigma),
        |rng| sample_free_flight(sampled_sigma, uniform(rng)),
        // Hand-written density of the exponential distribution.
        |t| pdf_sigma * (-pdf_sigma * t).exp(),
    )
}

#[test]
fn free_flight_fits_exponential() {
    let outcomes: Vec<_> = FREE_FLIGHT_SIGMA
        .iter()
        .map(|&s| free_flight_test(&format!("free_flight_sigma{s}"), s, s))
        .collect();
    assert_all_accepted(&outcomes);
}

/// Chord cells: uniform for an optical depth up to 1; otherwise uniform in optical depth
/// `0, 0.5, …, 15` from `s0`, then the rest of the chord as one cell.
fn chord_edges(tau: f64) -> Vec<f64> {
    let (s0, s1) = CHORD;
    if tau <= 1.0 {
        return uniform_edges(s0, s1, 32);
    }
    let sigma = tau / (s1 - s0);
    let mut e: Vec<f64> = (0..=30).map(|i| s0 + 0.5 * i as f64 / sigma).collect();
    if e[30] < s1 {
        e.push(s1);
    } else {
        e[30] = s1;
    }
    e
}

#[test]
fn chord_fits_truncated_exponential() {
    let (s0, s1) = CHORD;
    let outcomes: Vec<_> = CHORD_DEPTH
        .iter()
        .map(|&tau| {
            let sigma = tau / (s1 - s0);
            // Hand-written: σ e^{-σ(s-s0)} / (1 - e^{-τ}), normalised on [s0, s1].
            let norm = -(-tau).exp_m1();
            Chi2Test::new(format!("chord_tau{tau}"), SAMPLES, SUITE_TESTS).run_1d(
                &chord_edges(tau),
                |rng| sample_chord(sigma, s0, s1, uniform(rng)).map(|(s, _)| s),
                |s| sigma * (-sigma * (s - s0)).exp() / norm,
            )
        })
        .collect();
    assert_all_accepted(&outcomes);
}

// --- The harness can fail --------------------------------------------------------------

#[test]
fn harness_rejects_hg_with_wrong_g() {
    // Sampled at g = 0.3, tested against the density of g = 0.31.
    let wrong = hg(0.31);
    let w = w_in(0);
    let frame = Frame::new(w);
    Chi2Test::new("harness_wrong_g", SAMPLES, SUITE_TESTS)
        .run_2d(
            &cos_edges(0.3, COS_CELLS),
            &uniform_edges(0.0, TAU, PHI_CELLS),
            |rng| {
                let (c, phi) = frame.coords(hg(0.3).sample(w, [uniform(rng), uniform(rng)])?);
                Some([c, phi])
            },
            |c, _| wrong.eval(c).unwrap(),
        )
        .assert_rejected();
}

#[test]
fn harness_rejects_biased_free_flight() {
    // Sampler 1% off in σ_t.
    free_flight_test("harness_biased_free_flight", 1.01, 1.0).assert_rejected();
}

#[test]
fn harness_rejects_phi_bias() {
    // A sampler whose φ is squeezed by 1% toward 0 (cos exact): only the 2D test sees it.
    let w = w_in(0);
    let frame = Frame::new(w);
    Chi2Test::new("harness_phi_bias", SAMPLES, SUITE_TESTS)
        .run_2d(
            &cos_edges(0.9, COS_CELLS),
            &uniform_edges(0.0, TAU, PHI_CELLS),
            |rng| {
                let (c, phi) = frame.coords(hg(0.9).sample(w, [uniform(rng), uniform(rng)])?);
                Some([c, 0.99 * phi])
            },
            |c, _| hg(0.9).eval(c).unwrap(),
        )
        .assert_rejected();
}

#[test]
fn harness_rejects_outside_samples_and_unnormalised_pdf() {
    // One refused draw in a million is enough to reject.
    let mut n = 0usize;
    let o = Chi2Test::new("harness_outside", SAMPLES, SUITE_TESTS).run_1d(
        &cos_edges(0.0, 16),
        |rng| {
            n += 1;
            let c = Isotropic.sample_cos(uniform(rng)).map(|(c, _)| c);
            if n == 1000 { None } else { c }
        },
        |_| 0.5,
    );
    assert_eq!(o.outside, 1);
    assert!(
        o.reasons.iter().any(|r| r.contains("outside")),
        "{:?}",
        o.reasons
    );
    o.assert_rejected();
    // A density 1e-6 too heavy: the p-value cannot see it, the mass check does.
    let o = Chi2Test::new("harness_mass", 10_000, SUITE_TESTS).run_1d(
        &cos_edges(0.0, 16),
        |rng| Isotropic.sample_cos(uniform(rng)).map(|(c, _)| c),
        |_| 0.5 * (1.0 + 1e-6),
    );
    assert!(
        o.reasons.iter().any(|r| r.contains("integrates to")),
        "{:?}",
        o.reasons
    );
    o.assert_rejected();
}

/// Kolmogorov's limiting distribution `P(√n D > x) = 2 Σ_{k≥1} (-1)^{k-1} e^{-2k²x²}`,
/// with Stephens' finite-`n` correction `x = D (√n + 0.12 + 0.11/√n)`.
fn kolmogorov_p_value(d: f64, n: usize) -> f64 {
    let rn = (n as f64).sqrt();
    let x = d * (rn + 0.12 + 0.11 / rn);
    let mut sum = 0.0;
    for k in 1..=100 {
        let k = k as f64;
        let sign = if k % 2.0 == 1.0 { 1.0 } else { -1.0 };
        sum += sign * (-2.0 * k * k * x * x).exp();
    }
    (2.0 * sum).clamp(0.0, 1.0)
}

#[test]
fn harness_p_values_are_uniform_under_the_null() {
    // Calibration of the whole harness (quadrature, pooling, statistic, Q): for a correct
    // sampler its p-values are uniform on [0, 1]. 400 independent runs of 1e4 free
    // flights each (the tail cells are pooled), Kolmogorov–Smirnov against U(0, 1),
    // rejected at the same per-test α (this test is one of the SUITE_TESTS).
    let runs = sample_count(400);
    let mut p: Vec<f64> = (0..runs)
        .map(|k| {
            Chi2Test::new(format!("calibration{k}"), 10_000, SUITE_TESTS)
                .run_1d(
                    &free_flight_edges(1.0),
                    |rng| sample_free_flight(1.0, uniform(rng)),
                    |t| (-t).exp(),
                )
                .p_value
        })
        .collect();
    p.sort_by(f64::total_cmp);
    let n = p.len() as f64;
    let d = p
        .iter()
        .enumerate()
        .map(|(i, &p)| (p - i as f64 / n).max((i + 1) as f64 / n - p))
        .fold(0.0, f64::max);
    // The Kolmogorov series against its table (large n, so the correction vanishes).
    for (x, want) in [(1.3581, 0.05), (1.6276, 0.01)] {
        let got = kolmogorov_p_value(x / 1e6, 1_000_000_000_000);
        assert!((got - want).abs() <= KS_TABLE_P_ABS, "K({x}) = {got}");
    }
    let p_ks = kolmogorov_p_value(d, p.len());
    let alpha = support::chi2::sidak_alpha(support::tolerance::CHI2_ALPHA_FAMILY, SUITE_TESTS);
    println!("calibration: {runs} p-values, KS D = {d:.4}, p = {p_ks:.4e}, α = {alpha:.4e}");
    assert!(
        p_ks >= alpha,
        "harness p-values are not uniform: D = {d}, p = {p_ks:e}"
    );
}

// --- Sample / pdf / cdf round trips ---------------------------------------------------

/// Textbook HG `(1 - g²) / (4π (1 + g² - 2g cos)^{3/2})` and the cancellation factor
/// `κ = (1 + g² + 2|g cos|) / (1 + g² - 2g cos)` of its denominator as written. The
/// numerator is taken as `(1 - g)(1 + g)`, which does not cancel at `|g| → 1`.
fn hg_textbook(g: f64, c: f64) -> (f64, f64) {
    let d = 1.0 + g * g - 2.0 * g * c;
    (
        (1.0 - g) * (1.0 + g) / (4.0 * PI * d.powf(1.5)),
        (1.0 + g * g + 2.0 * (g * c).abs()) / d,
    )
}

#[test]
fn sampled_directions_are_unit_and_pdf_is_their_density() {
    // Per g, the worst |‖w_out‖ - 1| and |pdf - textbook| with their inputs; all g are
    // checked before the test fails, so one failing g does not hide the others.
    let gs = [-0.9999, -0.9, 0.0, 1e-9, 0.3, 0.9, 0.99, 0.999, 0.9999];
    let mut rng = Pcg64Mcg::new(0x5a3b_1e55);
    let n = sample_count(20_000);
    let mut failures = Vec::new();
    for &g in &gs {
        let p = hg(g);
        let (mut worst_unit, mut worst_hand) = ((0.0f64, String::new()), (0.0f64, String::new()));
        for k in 0..W_IN.len() {
            let w = w_in(k);
            for _ in 0..n {
                let u = [uniform(&mut rng), uniform(&mut rng)];
                let out = p.sample(w, u).unwrap();
                let unit = (out.length() - 1.0).abs();
                if unit > worst_unit.0 {
                    worst_unit = (
                        unit,
                        format!("w_in={w}, u={u:?} ({:#018x})", u[0].to_bits()),
                    );
                }
                let c = w.dot(out);
                // The trait's contract: pdf is eval at the same dot product, bit for bit.
                assert_eq!(p.pdf(w, out), p.eval(c), "g={g}, u={u:?}");
                let (hand, kappa) = hg_textbook(g, c);
                let got = p.pdf(w, out).unwrap();
                let rel = ((got - hand) / hand).abs() / (EPS * (1.0 + kappa));
                if rel > worst_hand.0 {
                    worst_hand = (
                        rel,
                        format!(
                            "cos={c} ({:#018x}): pdf {got:e}, textbook {hand:e}",
                            c.to_bits()
                        ),
                    );
                }
            }
        }
        println!(
            "directions g={g}: max |‖w‖-1| = {:.1} ε, max |pdf - textbook| = {:.2} ε(1+κ)",
            worst_unit.0 / EPS,
            worst_hand.0
        );
        if worst_unit.0 > SAMPLED_DIR_UNIT {
            failures.push(format!(
                "g={g} ({:#018x}): |‖w‖-1| = {:.1} ε at {}",
                g.to_bits(),
                worst_unit.0 / EPS,
                worst_unit.1
            ));
        }
        if worst_hand.0 > HG_HAND_ULPS {
            failures.push(format!(
                "g={g}: {:.2} ε(1+κ) at {}",
                worst_hand.0, worst_hand.1
            ));
        }
    }
    for k in 0..W_IN.len() {
        let w = w_in(k);
        for _ in 0..n {
            let u = [uniform(&mut rng), uniform(&mut rng)];
            let out = Isotropic.sample(w, u).unwrap();
            let unit = (out.length() - 1.0).abs();
            if unit > SAMPLED_DIR_UNIT {
                failures.push(format!(
                    "isotropic: |‖w‖-1| = {:.1} ε at u={u:?}",
                    unit / EPS
                ));
            }
            assert_eq!(Isotropic.pdf(w, out), Isotropic.eval(w.dot(out)));
        }
    }
    let hand = 1.0 / (4.0 * PI);
    assert!(((INV_4PI - hand) / hand).abs() <= HG_HAND_ULPS * EPS);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `u`: both ends (0, tiny, 1 - 2^-k) and seeded uniform numbers.
fn u_grid(rng: &mut Pcg64Mcg, random: usize) -> Vec<f64> {
    let mut u = vec![0.0, f64::MIN_POSITIVE, 1e-300, 1e-150];
    u.extend((1..=300).map(|i| 10f64.powf(-(i as f64) * 0.5)));
    u.extend((1..=53).map(|k| 1.0 - 2f64.powi(-k)));
    u.extend((0..random).map(|_| uniform(rng)));
    u
}

#[test]
fn sample_cos_cos_and_sin_agree() {
    // Per g, the worst |cos² + sin² - 1| with its input; all g before failing.
    let mut rng = Pcg64Mcg::new(0x0c05_5111);
    let us = u_grid(&mut rng, sample_count(20_000));
    let gs = [
        -0.9999, -0.999, -0.9, -0.5, 0.0, 1e-9, 0.3, 0.9, 0.99, 0.999, 0.9999,
    ];
    let mut failures = Vec::new();
    let mut check = |name: String, sample: &dyn Fn(f64) -> Option<(f64, f64)>| {
        let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for &u in &us {
            let (c, s) = sample(u).unwrap();
            assert!(
                (-1.0..=1.0).contains(&c) && s >= 0.0,
                "{name}, u={u:e}: ({c}, {s})"
            );
            let err = (c * c + s * s - 1.0).abs();
            if err > worst.0 {
                worst = (err, u, c, s);
            }
        }
        println!(
            "sample_cos {name}: max |cos²+sin²-1| = {:.1} ε",
            worst.0 / EPS
        );
        if worst.0 > SAMPLE_COS_PYTHAGORAS {
            let (err, u, c, s) = worst;
            failures.push(format!(
                "{name}: |cos²+sin²-1| = {:.1} ε at u={u:e} ({:#018x}): cos={c:e}, sin={s:e}",
                err / EPS,
                u.to_bits()
            ));
        }
    };
    for &g in &gs {
        let p = hg(g);
        check(format!("g={g} ({:#018x})", g.to_bits()), &|u| {
            p.sample_cos(u)
        });
    }
    check("isotropic".into(), &|u| Isotropic.sample_cos(u));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn free_flight_cdf_inverts_sample() {
    // Inverse consistency: P(ℓ ≤ ℓ(u)) = u. σ and u keep ℓ a normal float.
    let mut rng = Pcg64Mcg::new(0x000f_1ee7);
    let us = u_grid(&mut rng, sample_count(20_000));
    let mut worst = 0.0f64;
    for &sigma in &[1e-100, 1e-3, 0.5, 1.0, 1e3, 1e100] {
        for &u in us.iter().filter(|&&u| u == 0.0 || u >= 1e-150) {
            let l = sample_free_flight(sigma, u).unwrap();
            let cdf = free_flight_cdf(sigma, l).unwrap();
            let err = if u == 0.0 { cdf } else { ((cdf - u) / u).abs() };
            assert!(
                err <= FREE_FLIGHT_CDF_INVERSE_REL,
                "σ={sigma:e}, u={u:e} ({:#018x}): ℓ={l:e}, cdf={cdf:e}",
                u.to_bits()
            );
            worst = worst.max(err);
            // Survival is the transmittance: 1 - cdf, checked where neither cancels.
            if (0.5..0.75).contains(&u) {
                let tr = transmittance(sigma, l).unwrap();
                assert!(((tr - (1.0 - u)) / (1.0 - u)).abs() <= FREE_FLIGHT_CDF_INVERSE_REL);
            }
        }
    }
    println!(
        "free flight: max |cdf(ℓ(u)) - u| / u = {:.2} ε",
        worst / EPS
    );
}

#[test]
fn free_flight_sample_is_finite_or_none() {
    // Totality (lib.rs): a finite accepted input gives a finite length. The smallest
    // positive σ_t the sampler accepts makes -ln(1-u)/σ_t overflow.
    for &sigma in &[f64::MIN_POSITIVE, 1e-310, 5e-324] {
        for &u in &[0.5, 1.0 - f64::EPSILON / 2.0] {
            if let Some(l) = sample_free_flight(sigma, u) {
                assert!(
                    l.is_finite(),
                    "sample_free_flight({sigma:e} = {:#018x}, {u} = {:#018x}) = {l}",
                    sigma.to_bits(),
                    u.to_bits()
                );
            }
        }
    }
}

#[test]
fn chord_sample_inverts_its_cdf_and_weight_is_closed_form() {
    // From s0 = 0, so that s - s0 is exact: cdf(s) = (1 - e^{-σ s}) / (1 - e^{-τ}).
    let mut rng = Pcg64Mcg::new(0x000c_40ed);
    let us = u_grid(&mut rng, sample_count(20_000));
    let mut worst = 0.0f64;
    let s1 = 2.0;
    for &tau in &[1e-12, 1e-6, 1.0, 30.0, 1e3] {
        let sigma = tau / s1;
        // u ≥ 1e-150 keeps u τ a normal float (a subnormal product has lost its digits).
        for &u in us.iter().filter(|&&u| u == 0.0 || u >= 1e-150) {
            let (s, _) = sample_chord(sigma, 0.0, s1, u).unwrap();
            assert!((0.0..=s1).contains(&s));
            let cdf = (-sigma * s).exp_m1() / (-tau).exp_m1();
            let err = if u == 0.0 { cdf } else { ((cdf - u) / u).abs() };
            assert!(
                err <= CHORD_CDF_INVERSE_REL,
                "τ={tau:e}, u={u:e} ({:#018x}): s={s:e}, cdf={cdf:e}",
                u.to_bits()
            );
            worst = worst.max(err);
        }
    }
    // The weight Tr(s)/p(s) = e^{-σ s0} (1 - e^{-τ}) / σ, the same for every s.
    let (s0, s1) = CHORD;
    for &tau in &CHORD_DEPTH {
        let sigma = tau / (s1 - s0);
        let hand = (-sigma * s0).exp() * -(-tau).exp_m1() / sigma;
        for &u in &us[..400] {
            let (s, weight) = sample_chord(sigma, s0, s1, u).unwrap();
            assert!((s0..=s1).contains(&s));
            assert!(
                ((weight - hand) / hand).abs() <= CHORD_WEIGHT_REL,
                "τ={tau}: weight {weight:e}, hand {hand:e}"
            );
        }
    }
    println!("chord: max |cdf(s(u)) - u| / u = {:.2} ε", worst / EPS);
}
