//! Unbiasedness, by statistics: every estimator that claims no bias, against the exact
//! value of the integral it estimates.
//!
//! Each family draws random configurations from a fixed seed — directions, edge
//! lengths, `σ_t` over 1e-3..1e2 per unit of chord, camera segments that cross, graze
//! (`|w_c · n̂|` down to 1e-4), pass within 1e-7 of an edge, start or end inside, or
//! miss — and occluders that make visibility a non-trivial function of the sample
//! (intervals of `s` for the bare control variate; walls, solid half-spaces and finite
//! rectangles cutting the photon plane or volume for the estimators). For each, the
//! fixed-seed mean of `N` estimates must satisfy `|mean − exact| < 5 σ̂/√N` (plus a
//! deterministic floor of ~1e-10 relative, `support::scenes::floor`), and each family's
//! z-scores must have `mean z² ≤ 1 + 6√(2/M)`.
//!
//! The exact values never come from the crate: the integrand is written out from the
//! `DESIGN.md` table in `support/scenes.rs` (coordinates by Cramer's rule, chords by
//! clipping them), the visibility discontinuities along `s` are located from the
//! occluders' geometry (`Occluder::cuts`, roots of affine and quadratic functions), and
//! the pieces are integrated by `quadrature::double_exponential`.
//!
//! | family | estimates | exact value |
//! |---|---|---|
//! | `control_variate[_affine]`, `naive[_affine]` | `∫ V T ds`, 1–5 uniform samples | quadrature over the visible pieces |
//! | `qb1d` (both samplings) | Q-B1D, one chord sample | `σ_s² f_p Φ/(2r J) ∫ V T Tr` |
//! | `vb` (both samplings) | V-B, one chord sample | `σ_s³ f_p Φ/J ∫ V T Tr` |
//! | `vp0d` | V-P0D at `sample_chord` points | the V-B integral |
//! | `qb0d` | Q-B0D over random planes (`w_b` uniform, `ℓ_b` free flight) | double-scattering integral over `(t_1, s)` |
//! | `pb3d` | deterministic | `f_p σ_s/σ_t Φ / V_r ∫ Tr` |
//!
//! Also: the control variate is exact when nothing is occluded; its variance against
//! naive sampling (run with `--nocapture` for the table); and deliberately biased
//! variants must fail the same check (the test has power).
//!
//! ## When the 5σ rule is valid
//!
//! It rests on the normal approximation of a mean of `N` draws, so the configurations
//! are kept where that holds: occluders are redrawn until the occluded share of the
//! sampling measure is in `[P_MIN, 1 − P_MIN]` (or, less often, exactly 0 or 1), so each
//! side gets ≥ 80 draws; `N` is raised per configuration until `|skew|/√N ≤ 0.05`
//! with the single-sample skewness computed exactly by quadrature (`clt_samples`;
//! estimates that are rare spikes, e.g. V-P0D where the edge throughput grows along the
//! chord while `sample_chord` favours its start, would otherwise pass or fail by luck),
//! skipping the few that would need more than 20 `N`. A configuration whose samples are
//! all equal, or whose `σ̂/√N` is below the deterministic floor, is checked against the
//! floor alone and left out of the z-score distribution.
//!
//! At the default sizes the file makes ~1.1e3 mean checks and 112 variance checks at
//! 5σ (normal two-sided tail 5.7e-7 each, ≲ 2× that with the skewness allowance): a
//! family-wise false-alarm rate of ~1e-3; the nine `mean z²` checks (M = 24 to 107) add
//! ≲ 3e-5.
//!
//! Default sizes keep the file at a few seconds of CPU; `PHOTON_TESTS_HEAVY=1` runs 4×
//! the configurations with 10× the samples (about two minutes).

mod support;

use core::f64::consts::PI;

use glam::DVec3;
use photon_kernels::control_variate::{
    ChordSampling, control_variate, control_variate_affine, naive, naive_affine,
};
use photon_kernels::estimator::{
    Edge, Medium, PhotonPlane, PhotonPoint, pb3d, qb0d, qb1d, vb, vp0d,
};
use photon_kernels::geometry::{Affine, Chord, Segment};
use photon_kernels::phase::{HenyeyGreenstein, Isotropic};
use photon_kernels::transmittance::{affine_chord_integral, chord_integral, sample_chord};
use support::scenes::{
    Approach, ChordReference, Draw, Fog, Ledger, Lin, Line, Occluder, PhaseChoice, Pieces,
    PlaneScene, Summary, VolumeScene, blocked, clt_samples, configs, floor, hv, hx, panels, passes,
    perpendicular, piece_value, quad, samples, skewness, sphere, visibility,
};
use support::tolerance::{
    UNBIASED_ENDPOINT_REL, UNBIASED_FLOOR_REL, UNBIASED_QB0D_REFINE_REL, UNBIASED_SIGMA,
};

/// Occluders are redrawn until the occluded share of the sampling measure is 0, 1 or in
/// `[P_MIN, 1 − P_MIN]`: with `N ≥ 4000` samples each side then gets ≥ 80 draws on
/// average, so `σ̂` is estimated from both and the mean is close to normal.
const P_MIN: f64 = 0.02;

/// Runs `$body` with `$m` bound to the crate's medium for the scene's `Fog`.
macro_rules! with_medium {
    ($fog:expr, $m:ident => $body:expr) => {{
        let fog: &Fog = &$fog;
        match fog.phase {
            PhaseChoice::Iso => {
                let $m = &Medium::new(fog.sigma_s, fog.sigma_a, Isotropic).unwrap();
                $body
            }
            PhaseChoice::Hg(g) => {
                let $m = &Medium::new(fog.sigma_s, fog.sigma_a, HenyeyGreenstein::new(g).unwrap())
                    .unwrap();
                $body
            }
        }
    }};
}

// ------------------------------------------------------------------------------------
// The bare control variate

/// A chord, an integrand `exp(−(c0 + c1 s))`, occluding intervals of `s`, and how many
/// uniforms each estimate takes.
#[derive(Clone, Debug)]
struct IntervalCase {
    chord: Chord,
    exponent: Lin,
    intervals: Vec<(f64, f64)>,
    k: usize,
}

impl IntervalCase {
    /// `affine = false`: `c0 = 0`, `c1 = σ_t ≥ 0` (camera transmittance alone).
    fn random(d: &mut Draw, affine: bool) -> Self {
        let len = d.log_range(1e-2, 10.0);
        let tau = d.log_range(1e-3, 1e2);
        let rate = tau / len;
        // Optical depth ≤ 5 before the chord, so values stay far from underflow.
        let s_minus = d.range(0.0, 3.0).min(d.range(0.0, 5.0) / rate);
        let chord = Chord {
            s_minus,
            s_plus: s_minus + len,
        };
        let exponent = if affine {
            let c1 = rate * d.range(-1.0, 1.0);
            Lin {
                c0: d.range(-5.0, 5.0) - c1 * s_minus,
                c1,
            }
        } else {
            Lin { c0: 0.0, c1: rate }
        };
        let k = [1, 1, 2, 5][d.below(4)];
        let mut case = Self {
            chord,
            exponent,
            intervals: Vec::new(),
            k,
        };
        for _ in 0..30 {
            let count = [0, 1, 2, 3][d.below(4)];
            case.intervals = (0..count)
                .map(|_| {
                    let c = d.range(s_minus - 0.2 * len, s_minus + 1.2 * len);
                    let w = len * d.log_range(0.02, 0.5);
                    (c - 0.5 * w, c + 0.5 * w)
                })
                .collect();
            let f = case.reference().occluded_fraction;
            if f == 0.0 || f == 1.0 || (P_MIN..=1.0 - P_MIN).contains(&f) {
                break;
            }
            case.intervals.clear();
        }
        case
    }

    fn visible(&self, s: f64) -> bool {
        !self.intervals.iter().any(|&(a, b)| a <= s && s <= b)
    }

    fn reference(&self) -> ChordReference {
        let cuts: Vec<f64> = self.intervals.iter().flat_map(|&(a, b)| [a, b]).collect();
        ChordReference::new(
            self.chord.s_minus,
            self.chord.s_plus,
            self.exponent,
            self.chord.length(),
            &cuts,
            |s| self.visible(s),
        )
    }

    fn affine(&self) -> Affine {
        Affine {
            at0: self.exponent.c0,
            rate: self.exponent.c1,
        }
    }

    fn floor(&self, reference: &ChordReference) -> f64 {
        floor(
            1.0,
            reference.peak,
            self.chord.length(),
            self.chord.s_plus.max(1.0),
        )
    }

    fn describe(&self) -> String {
        let iv: Vec<String> = self
            .intervals
            .iter()
            .map(|&(a, b)| format!("[{}, {}]", hx(a), hx(b)))
            .collect();
        format!(
            "chord [{}, {}], exponent c0 {} c1 {}, k {}, intervals [{}]",
            hx(self.chord.s_minus),
            hx(self.chord.s_plus),
            hx(self.exponent.c0),
            hx(self.exponent.c1),
            self.k,
            iv.join(", ")
        )
    }
}

/// `N` estimates of one interval case by one of the four chord estimators.
fn interval_samples(case: &IntervalCase, which: Which, n: usize, d: &mut Draw) -> Summary {
    let mut s = Summary::default();
    let mut u = vec![0.0; case.k];
    for _ in 0..n {
        u.iter_mut().for_each(|x| *x = d.u());
        let vis = |s: f64| case.visible(s);
        let est = match which {
            Which::Cv => control_variate(case.exponent.c1, case.chord, &u, vis),
            Which::Naive => naive(case.exponent.c1, case.chord, &u, vis),
            Which::CvAffine => control_variate_affine(case.affine(), case.chord, &u, vis),
            Which::NaiveAffine => naive_affine(case.affine(), case.chord, &u, vis),
        };
        s.push(est.expect("finite estimate").value);
    }
    s
}

/// The skewness of one uniform-sample estimate of `∫ V T` over `[lo, hi]`,
/// `T = exp(−e(s))`: the control variate `∫T − Δ T (1 − V)` or naive `Δ T V`.
#[allow(clippy::too_many_arguments)]
fn chord_skew(
    lo: f64,
    hi: f64,
    cuts: &[f64],
    visible: impl Fn(f64) -> bool,
    e: Lin,
    feature: f64,
    cv: bool,
    analytic: f64,
) -> f64 {
    let len = hi - lo;
    let x = |s: f64, v: bool| {
        let t = len * (-e.at(s)).exp();
        match (cv, v) {
            (true, true) => analytic,
            (true, false) => analytic - t,
            (false, true) => t,
            (false, false) => 0.0,
        }
    };
    skewness(lo, hi, cuts, visible, |_| 1.0 / len, x, e.c1, feature)
}

#[derive(Clone, Copy, Debug)]
enum Which {
    Cv,
    Naive,
    CvAffine,
    NaiveAffine,
}

/// `control_variate`, `naive` (T = Tr) and their affine forms are unbiased for
/// `∫ V T` with occluding intervals; the reference is quadrature over the visible pieces.
#[test]
fn control_variate_is_unbiased() {
    let mut draw = Draw::new(0x5eed_c0de_0001);
    let n = samples(4000);
    let mut ledgers = [
        (Which::Cv, Ledger::new("control_variate")),
        (Which::Naive, Ledger::new("naive")),
        (Which::CvAffine, Ledger::new("control_variate_affine")),
        (Which::NaiveAffine, Ledger::new("naive_affine")),
    ];
    let (mut partial, mut skipped) = (0, 0);
    for i in 0..configs(100) {
        for affine in [false, true] {
            let case = IntervalCase::random(&mut draw, affine);
            let reference = case.reference();
            let f = reference.occluded_fraction;
            partial += usize::from(f > 0.0 && f < 1.0);
            for (which, ledger) in ledgers.iter_mut() {
                if matches!(which, Which::CvAffine | Which::NaiveAffine) != affine {
                    continue;
                }
                let cv = matches!(which, Which::Cv | Which::CvAffine);
                let cuts: Vec<f64> = case.intervals.iter().flat_map(|&(a, b)| [a, b]).collect();
                let skew = chord_skew(
                    case.chord.s_minus,
                    case.chord.s_plus,
                    &cuts,
                    |s| case.visible(s),
                    case.exponent,
                    case.chord.length(),
                    cv,
                    reference.total,
                ) / (case.k as f64).sqrt();
                let Some(n) = clt_samples(skew, n) else {
                    skipped += 1;
                    continue;
                };
                let s = interval_samples(&case, *which, n, &mut draw.fork());
                if matches!(which, Which::Cv | Which::CvAffine) && f == 0.0 {
                    // Nothing occluded: every estimate is the analytic value.
                    assert!(
                        s.is_constant(),
                        "control variate varies with nothing occluded: {}",
                        case.describe()
                    );
                }
                ledger.check(&s, reference.visible, case.floor(&reference), || {
                    format!("config {i} {which:?}: {}", case.describe())
                });
            }
        }
    }
    println!(
        "control variate families: {partial} configurations partially occluded, \
         {skipped} estimator runs skipped (skewness needs N > 20 × {n})"
    );
    for (_, l) in ledgers {
        l.finish();
    }
}

/// With visibility 1 the control-variate estimate is the analytic value exactly, and
/// that is `chord_integral` / `affine_chord_integral` (`==`, every optical depth from
/// 1e-12 to 1e4 and σ_t = 0).
#[test]
fn control_variate_is_exact_when_visible() {
    let mut d = Draw::new(0x5eed_c0de_0002);
    for _ in 0..2000 {
        let len = d.log_range(1e-6, 1e3);
        let tau = if d.coin(0.05) {
            0.0
        } else {
            d.log_range(1e-12, 1e4)
        };
        let sigma = tau / len;
        let s0 = d
            .range(0.0, 10.0)
            .min(d.range(0.0, 50.0) / sigma.max(1e-300));
        let chord = Chord {
            s_minus: s0,
            s_plus: s0 + len,
        };
        let u: Vec<f64> = (0..1 + d.below(4)).map(|_| d.u()).collect();
        let cv = control_variate(sigma, chord, &u, |_| true).unwrap();
        let closed = chord_integral(sigma, chord.s_minus, chord.s_plus).unwrap();
        assert!(
            cv.value == cv.analytic && cv.value == closed,
            "σ_t {} chord [{}, {}]: value {} analytic {} chord_integral {}",
            hx(sigma),
            hx(chord.s_minus),
            hx(chord.s_plus),
            hx(cv.value),
            hx(cv.analytic),
            hx(closed)
        );
        if sigma == 0.0 {
            assert_eq!(cv.value, chord.length());
        }
        // |c1| Δ ≤ 500: the integrand stays within f64 range over the chord.
        let c1 = sigma.min(500.0 / len) * d.range(-1.0, 1.0);
        let c0 = d.range(-20.0, 20.0) - c1 * s0;
        let ex = Affine { at0: c0, rate: c1 };
        let cva = control_variate_affine(ex, chord, &u, |_| true).unwrap();
        let closed = affine_chord_integral(c0, c1, chord.s_minus, chord.s_plus).unwrap();
        assert!(
            cva.value == cva.analytic && cva.value == closed,
            "c0 {} c1 {} chord [{}, {}]: value {} affine_chord_integral {}",
            hx(c0),
            hx(c1),
            hx(chord.s_minus),
            hx(chord.s_plus),
            hx(cva.value),
            hx(closed)
        );
    }
}

/// `Var_cv / Var_n` for a chord of optical depth `τ` (uniform sampling, `T = e^{−τu}`
/// on `u ∈ [0, 1]`) whose occluded part is the front interval `[0, w]` carrying the
/// share `q` of `∫T`: `1 − e^{−τw} = q (1 − e^{−τ})`, and `E[T^k O] = (1 − e^{−kτw})/(kτ)`.
fn worst_ratio(tau: f64, q: f64) -> f64 {
    let e_t = -(-tau).exp_m1() / tau;
    let e_t2 = -(-2.0 * tau).exp_m1() / (2.0 * tau);
    let tw = -(-q * -(-tau).exp_m1()).ln_1p();
    let e_to = q * e_t;
    let e_t2o = -(-2.0 * tw).exp_m1() / (2.0 * tau);
    (e_t2o - e_to * e_to) / ((e_t2 - e_t2o) - (e_t - e_to) * (e_t - e_to))
}

/// The control variate's variance against naive uniform sampling of the same
/// integral, both measured, both against their exact values by quadrature.
///
/// With `s` uniform on the chord (`Δ` its length, `O = 1 − V`), one-sample estimates
/// are `X_cv = ∫T − Δ T(s) O(s)` and `X_n = Δ T(s) V(s)`, so
/// `Var_cv = Δ ∫ T² O − (∫ T O)²` and `Var_n = Δ ∫ T² V − (∫ T V)²`, and
/// `Var_n − Var_cv = Δ² (Var T − 2 Cov(T, T O))`. Hence:
///
/// - fully visible: `Var_cv = 0`;
/// - `T` constant (optically thin chord): the two estimators are the same function of
///   `s`, ratio → 1 — the control variate gains nothing;
/// - for a given visible share `m = ∫TV / ∫T`, the ratio grows with `∫T²O`, so it is
///   largest when the occluded part sits where `T` is largest (the chord's start;
///   bathtub principle). That worst case has a closed form ([`worst_ratio`]): with
///   `m ≥ 0.95` the ratio is < 1 for every placement once `τ ≳ 0.7` (0.74 at τ = 1),
///   with `m ≥ 0.90` once `τ ≳ 1.5` (0.75 at τ = 2); for thinner chords it can exceed
///   1 (1.16 at m = 0.95, τ = 0.3).
///
/// Asserted: those worst-case numbers; `Var_cv` exactly 0 when fully visible; each
/// measured variance within 5 standard errors of its exact value; the measured ratio
/// < 1 wherever `m ≥ 0.95, τ ≥ 1` or `m ≥ 0.90, τ ≥ 2`.
#[test]
fn control_variate_variance_against_naive() {
    // The worst placement, in closed form.
    // The worst placement, in closed form: below 1 over τ ∈ [τ_min, 1e3], and at τ_min
    // the value quoted above.
    for &(m, tau_min, at_min) in &[(0.95, 1.0, 0.75), (0.90, 2.0, 0.76)] {
        assert!(worst_ratio(tau_min, 1.0 - m) < at_min, "m {m}");
        for i in 0..=60 {
            let tau = tau_min * 10f64.powf(i as f64 / 20.0);
            assert!(worst_ratio(tau, 1.0 - m) < 1.0, "m {m} τ {tau}");
        }
    }
    assert!(worst_ratio(0.3, 0.05) > 1.15);

    let mut d = Draw::new(0x5eed_c0de_0003);
    let n = samples(20_000);
    let mut lines = Vec::new();
    let mut asserted = 0;
    for &tau in &[1e-3, 0.1, 0.5, 1.0, 3.0, 10.0, 100.0] {
        for &target in &[0.0, 0.02, 0.05, 0.1] {
            for rep in 0..2 {
                let len = d.log_range(0.1, 3.0);
                // Optical depth ≤ 1 before the chord.
                let s_minus = d.range(0.0, 1.0).min(len / tau);
                let chord = Chord {
                    s_minus,
                    s_plus: s_minus + len,
                };
                let count = 1 + d.below(3);
                let intervals: Vec<(f64, f64)> = (0..count)
                    .map(|_| {
                        let w = target * len / count as f64;
                        let a = d.range(chord.s_minus, chord.s_plus - w);
                        (a, a + w)
                    })
                    .collect();
                let case = IntervalCase {
                    chord,
                    exponent: Lin {
                        c0: 0.0,
                        c1: tau / len,
                    },
                    intervals: if target > 0.0 { intervals } else { Vec::new() },
                    k: 1,
                };
                let r = case.reference();
                let sigma = case.exponent.c1;
                let mut cv = Summary::default();
                let mut nv = Summary::default();
                let mut g = d.fork();
                for _ in 0..n {
                    let u = [g.u()];
                    let vis = |s: f64| case.visible(s);
                    let e_cv = control_variate(sigma, chord, &u, vis).unwrap();
                    cv.push(e_cv.value);
                    nv.push(naive(sigma, chord, &u, vis).unwrap().value);
                    if target == 0.0 {
                        assert_eq!(e_cv.value, e_cv.analytic);
                    }
                }
                let occ = r.total - r.visible;
                let occ_sq = r.total_sq - r.visible_sq;
                let exact_cv = (len * occ_sq - occ * occ).max(0.0);
                let exact_n = (len * r.visible_sq - r.visible * r.visible).max(0.0);
                let share = r.visible / r.total;
                let ratio = cv.variance() / nv.variance();
                lines.push(format!(
                    "τ {tau:>7}  occluded length {:>5.3}  visible share of ∫T {:>6.4}  Var_cv/Var_n measured {:>7.4} exact {:>7.4}",
                    r.occluded_fraction,
                    share,
                    ratio,
                    exact_cv / exact_n
                ));
                let label = || format!("τ {tau} target {target} rep {rep}: {}", case.describe());
                if target == 0.0 {
                    assert!(cv.is_constant() && cv.variance() == 0.0, "{}", label());
                    assert!(nv.variance() > 0.0, "{}", label());
                }
                for (name, m, e) in [("cv", &cv, exact_cv), ("naive", &nv, exact_n)] {
                    let tol = UNBIASED_SIGMA * m.variance_std_err()
                        + UNBIASED_FLOOR_REL * r.peak * r.peak * len * len;
                    assert!(
                        (m.variance() - e).abs() <= tol,
                        "{name} variance {} against exact {} (tol {tol:e}): {}",
                        m.variance(),
                        e,
                        label()
                    );
                }
                if (share >= 0.95 && tau >= 1.0) || (share >= 0.90 && tau >= 2.0) {
                    asserted += 1;
                    assert!(
                        ratio < 1.0,
                        "control variate not better (ratio {ratio}): {}",
                        label()
                    );
                }
            }
        }
    }
    println!("control variate vs naive, one uniform sample per estimate, N = {n}:");
    for l in &lines {
        println!("  {l}");
    }
    println!(
        "  ratio < 1 asserted on {asserted} of {} configurations",
        lines.len()
    );
}

// ------------------------------------------------------------------------------------
// Q-B1D, V-B, V-P0D

/// Q-B1D's chord integral, by the control variate and naively, against
/// `σ_s² f_p Φ/(2r|w_a×w_b|) ∫ V T Tr` over the slab chord.
#[test]
fn qb1d_is_unbiased() {
    let mut draw = Draw::new(0x5eed_c0de_0004);
    let n = samples(4000);
    let mut cv_ledger = Ledger::new("qb1d control variate");
    let mut naive_ledger = Ledger::new("qb1d naive");
    let (mut misses, mut partial, mut skipped) = (0, 0, 0);
    for i in 0..configs(150) {
        let scene = PlaneScene::random(&mut draw, P_MIN);
        let reference = scene.reference();
        let pref = scene.prefactor();
        let (exact, fl) = match (&reference, scene.chord()) {
            (Some(r), Some((lo, hi))) => {
                partial += usize::from(r.occluded_fraction > 0.0 && r.occluded_fraction < 1.0);
                (
                    pref * r.visible,
                    floor(pref, r.peak, hi - lo, scene.s_max.max(1.0)),
                )
            }
            _ => {
                misses += 1;
                (0.0, 0.0)
            }
        };
        let plane = scene.plane();
        let seg = scene.segment();
        let cuts = scene.cuts(&scene.occluders);
        for (sampling, ledger) in [
            (ChordSampling::ControlVariate, &mut cv_ledger),
            (ChordSampling::Naive, &mut naive_ledger),
        ] {
            let skew = match (&reference, scene.chord()) {
                (Some(r), Some((lo, hi))) => chord_skew(
                    lo,
                    hi,
                    &cuts,
                    |s| scene.visible_at(&scene.occluders, s),
                    scene.exponent(),
                    scene.a.length.min(scene.b.length),
                    sampling == ChordSampling::ControlVariate,
                    r.total,
                ),
                _ => 0.0,
            };
            let Some(n) = clt_samples(skew, n) else {
                skipped += 1;
                continue;
            };
            let mut g = draw.fork();
            let mut s = Summary::default();
            with_medium!(scene.fog, m => {
                for _ in 0..n {
                    let u = [g.u()];
                    let c = qb1d(m, &plane, &seg, scene.r, &u, sampling, visibility(&scene.occluders));
                    s.push(c.map_or(0.0, |c| c.value));
                }
            });
            if sampling == ChordSampling::ControlVariate
                && reference
                    .as_ref()
                    .is_some_and(|r| r.occluded_fraction == 0.0)
            {
                assert!(
                    s.is_constant(),
                    "config {i}: control variate varies with nothing occluded: {}",
                    scene.describe()
                );
            }
            ledger.check(&s, exact, fl, || {
                format!("config {i} {sampling:?}: {}", scene.describe())
            });
        }
    }
    println!(
        "qb1d: {misses} misses, {partial} partially occluded chords, {skipped} runs skipped (skewness)"
    );
    cv_ledger.finish();
    naive_ledger.finish();
}

/// V-B's chord integral, both samplings, against `σ_s³ f_p Φ/|det| ∫ V T Tr`; the
/// visibility has two legs per sample.
#[test]
fn vb_is_unbiased() {
    let mut draw = Draw::new(0x5eed_c0de_0005);
    let n = samples(4000);
    let mut cv_ledger = Ledger::new("vb control variate");
    let mut naive_ledger = Ledger::new("vb naive");
    let (mut misses, mut partial, mut skipped) = (0, 0, 0);
    for i in 0..configs(150) {
        let scene = VolumeScene::random(&mut draw, P_MIN);
        let reference = scene.reference();
        let pref = scene.prefactor();
        let (exact, fl) = match (&reference, scene.chord()) {
            (Some(r), Some((lo, hi))) => {
                partial += usize::from(r.occluded_fraction > 0.0 && r.occluded_fraction < 1.0);
                (
                    pref * r.visible,
                    floor(pref, r.peak, hi - lo, scene.s_max.max(1.0)),
                )
            }
            _ => {
                misses += 1;
                (0.0, 0.0)
            }
        };
        let volume = scene.volume();
        let seg = scene.segment();
        let cuts = scene.cuts(&scene.occluders);
        for (sampling, ledger) in [
            (ChordSampling::ControlVariate, &mut cv_ledger),
            (ChordSampling::Naive, &mut naive_ledger),
        ] {
            let skew = match (&reference, scene.chord()) {
                (Some(r), Some((lo, hi))) => chord_skew(
                    lo,
                    hi,
                    &cuts,
                    |s| scene.visible_at(&scene.occluders, s),
                    scene.exponent(),
                    scene.feature(),
                    sampling == ChordSampling::ControlVariate,
                    r.total,
                ),
                _ => 0.0,
            };
            let Some(n) = clt_samples(skew, n) else {
                skipped += 1;
                continue;
            };
            let mut g = draw.fork();
            let mut s = Summary::default();
            with_medium!(scene.fog, m => {
                for _ in 0..n {
                    let u = [g.u()];
                    let c = vb(m, &volume, &seg, &u, sampling, visibility(&scene.occluders));
                    s.push(c.map_or(0.0, |c| c.value));
                }
            });
            if sampling == ChordSampling::ControlVariate
                && reference
                    .as_ref()
                    .is_some_and(|r| r.occluded_fraction == 0.0)
            {
                assert!(
                    s.is_constant(),
                    "config {i}: control variate varies with nothing occluded: {}",
                    scene.describe()
                );
            }
            ledger.check(&s, exact, fl, || {
                format!("config {i} {sampling:?}: {}", scene.describe())
            });
        }
    }
    println!(
        "vb: {misses} misses, {partial} partially occluded chords, {skipped} runs skipped (skewness)"
    );
    cv_ledger.finish();
    naive_ledger.finish();
}

/// The interval V-P0D's camera points are drawn on, and the probability that a draw
/// lands on a visible point of the volume.
fn vp0d_interval(scene: &VolumeScene, lo: f64, hi: f64, whole: bool) -> Option<(f64, f64, f64)> {
    let (a, b) = if whole {
        (scene.s_min, scene.s_max)
    } else {
        (lo, hi)
    };
    let sigma = scene.fog.sigma_t();
    let tr = Lin { c0: 0.0, c1: sigma };
    let mass = ChordReference::new(a, b, tr, b - a, &[], |_| true).total;
    let mut cuts = Vec::new();
    for (p, q) in scene.legs() {
        for o in &scene.occluders {
            o.cuts(p, q, &mut cuts);
        }
    }
    let seen = ChordReference::new(lo, hi, tr, hi - lo, &cuts, |s| {
        scene.visible_at(&scene.occluders, s)
    })
    .visible;
    let p = seen / mass;
    (p == 0.0 || p == 1.0 || (P_MIN..=1.0 - P_MIN).contains(&p)).then_some((a, b, p))
}

/// V-P0D with camera points from `sample_chord`, on the volume's chord or the whole
/// segment: `E = ∫_chord σ_s³ f_p Φ T V Tr / |det| ds`, the V-B integral.
#[test]
fn vp0d_is_unbiased() {
    let mut draw = Draw::new(0x5eed_c0de_0006);
    let n = samples(20_000);
    let mut ledger = Ledger::new("vp0d (sample_chord camera points)");
    let (mut whole_count, mut dropped, mut skipped) = (0, 0, 0);
    let mut i = 0;
    while ledger.count() < configs(120) {
        i += 1;
        let mut scene = VolumeScene::random(&mut draw, P_MIN);
        let Some((lo, hi)) = scene.chord() else {
            continue;
        };
        let whole = draw.coin(0.3);
        let interval = vp0d_interval(&scene, lo, hi, whole)
            .or_else(|| vp0d_interval(&scene, lo, hi, false))
            .or_else(|| {
                dropped += 1;
                scene.occluders.clear();
                vp0d_interval(&scene, lo, hi, false)
            });
        let Some((a, b, _)) = interval else {
            continue;
        };
        // The estimate is `W T_e(s) V(s)` (times constants) inside the chord, 0 outside,
        // for `s` drawn with pdf `Tr/W` on `[a, b]`; `T_e` the edges' throughput.
        let sigma = scene.fog.sigma_t();
        let w_mass =
            ChordReference::new(a, b, Lin { c0: 0.0, c1: sigma }, b - a, &[], |_| true).total;
        let e = scene.exponent();
        let mut cuts = scene.cuts(&scene.occluders);
        cuts.extend([lo, hi]);
        let skew = skewness(
            a,
            b,
            &cuts,
            |s| (lo..=hi).contains(&s) && scene.visible_at(&scene.occluders, s),
            |s| (-sigma * s).exp() / w_mass,
            |s, v| {
                if v {
                    w_mass * (-(e.at(s) - sigma * s)).exp()
                } else {
                    0.0
                }
            },
            e.c1.abs() + sigma,
            scene.feature(),
        );
        let Some(n) = clt_samples(skew, n) else {
            skipped += 1;
            continue;
        };
        whole_count += usize::from(a != lo || b != hi);
        let r = scene.reference().unwrap();
        let pref = scene.prefactor();
        let volume = scene.volume();
        let seg = scene.segment();
        let mut g = draw.fork();
        let mut s = Summary::default();
        with_medium!(scene.fog, m => {
            for _ in 0..n {
                let camera = sample_chord(m.sigma_t(), a, b, g.u()).unwrap();
                let c = vp0d(m, &volume, &seg, camera, visibility(&scene.occluders));
                s.push(c.map_or(0.0, |c| c.value));
            }
        });
        ledger.check(
            &s,
            pref * r.visible,
            floor(pref, r.peak, hi - lo, scene.s_max.max(1.0)),
            || {
                format!(
                    "config {i} interval [{}, {}]: {}",
                    hx(a),
                    hx(b),
                    scene.describe()
                )
            },
        );
    }
    println!(
        "vp0d: {whole_count} sampled on the whole segment, {dropped} with occluders dropped \
         (draw probability of a visible point outside [P_MIN, 1 − P_MIN]), {skipped} skipped \
         (skewness)"
    );
    ledger.finish();
}

// ------------------------------------------------------------------------------------
// Q-B0D over random planes

/// A photon path prefix for Q-B0D: vertex `x`, first segment `w_a` of length `t_a`
/// (decay `k_a`), a camera segment at line distance ≥ 0.4 from it, occluders between.
/// The second edge is random: `w_b` uniform on the sphere, and either short with
/// `ℓ_b ~ σ_t e^{−σ_t ℓ}` or long (length 1e3, decay `σ_t`).
#[derive(Clone, Debug)]
struct QB0DScene {
    x: DVec3,
    w_a: DVec3,
    t_a: f64,
    k_a: f64,
    short_b: bool,
    weight: f64,
    fog: Fog,
    o: DVec3,
    w_c: DVec3,
    s_min: f64,
    s_max: f64,
    occluders: Vec<Occluder>,
    /// Distance between the line of `a` and the camera line.
    gap: f64,
}

/// Samples of the Q-B0D pilot run.
const PILOT: usize = 2000;

/// Length of a long second edge: more than any `t_2` of the scenes.
const LONG_B: f64 = 1e3;

impl QB0DScene {
    fn random(d: &mut Draw) -> Self {
        let x = d.cube(0.5);
        let w_a = d.dir();
        let t_a = d.range(0.5, 2.0);
        let w_c = loop {
            let w = d.dir();
            if w.dot(w_a).abs() < 0.8 {
                break w;
            }
        };
        let n = w_a.cross(w_c).normalize();
        let gap = d.range(0.4, 1.2);
        let p = x + w_a * (t_a * d.range(0.2, 0.8)) + n * (gap * d.sign());
        let s_p = d.range(0.5, 2.0);
        let o = p - w_c * s_p;
        let s_min = s_p * d.range(0.0, 0.8);
        let s_max = (s_p + d.range(-0.3, 2.0)).max(s_min + 0.2);
        let sigma_t = d.log_range(1e-3, 10.0);
        let short_b = sigma_t <= 3.0 && d.coin(0.6);
        let fog = Fog::random(d, sigma_t, 0.6);
        let k_a = match d.below(3) {
            0 => 0.0,
            1 => sigma_t,
            _ => sigma_t * d.range(-0.5, 1.0),
        };
        let mut scene = Self {
            x,
            w_a,
            t_a,
            k_a,
            short_b,
            weight: d.range(0.5, 2.0),
            fog,
            o,
            w_c,
            s_min,
            s_max,
            occluders: Vec::new(),
            gap,
        };
        scene.draw_occluders(d);
        scene
    }

    /// 0–2 occluders through points between edge `a` and the camera segment; at most
    /// one rectangle (the reference's cuts in `t_1` do not cover two rectangles'
    /// moving cuts crossing each other).
    fn draw_occluders(&mut self, d: &mut Draw) {
        self.occluders.clear();
        let count = [0, 1, 1, 2][d.below(4)];
        while self.occluders.len() < count {
            let x1 = self.x + self.w_a * (self.t_a * d.u());
            let y = self.o + self.w_c * d.range(self.s_min, self.s_max);
            let p = x1.lerp(y, d.range(0.2, 0.8));
            let occ = Occluder::random(d, p, self.gap * 2.0);
            let is_rect = |o: &Occluder| matches!(o, Occluder::Rect { .. });
            if !(is_rect(&occ) && self.occluders.iter().any(is_rect)) {
                self.occluders.push(occ);
            }
        }
    }

    fn describe(&self) -> String {
        format!(
            "x {}, w_a {}, t_a {}, k_a {}, short_b {}, weight {}, {}, o {}, w_c {}, s [{}, {}], occluders {:?}",
            hv(self.x),
            hv(self.w_a),
            hx(self.t_a),
            hx(self.k_a),
            self.short_b,
            hx(self.weight),
            self.fog.describe(),
            hv(self.o),
            hv(self.w_c),
            hx(self.s_min),
            hx(self.s_max),
            self.occluders
        )
    }

    /// The expectation of one Q-B0D sample over the random second edge.
    ///
    /// A sample weights `qb0d` by `f_p(w_a · w_b) / p(w_b)`, `p = 1/(4π)` (qb0d assumes
    /// the phase-sampled direction, whose ratio is 1). For given `w_b` the camera line
    /// crosses the plane spanned by `w_a`, `w_b` through `x` at `x_1 + t_2 w_b = y(s)`,
    /// `x_1 = x + t_1 w_a`; the crossing is on the parallelogram iff `t_1 ∈ [0, t_a]`,
    /// `s ∈ [s_min, s_max]` and `t_2 ∈ [0, ℓ_b]`, the last with probability `Tr(t_2)`
    /// for a short edge (for a long one `T = e^{−σ_t t_2}` instead: the same factor).
    /// Changing variables from `w_b` to `(t_1, s)`: `r = y(s) − x_1`,
    /// `dω = |(∂r/∂t_1 × ∂r/∂s) · ŵ| / t_2² dt_1 ds = |(w_a × w_b) · w_c| / t_2² dt_1 ds`,
    /// which cancels qb0d's Jacobian. So
    ///
    /// `E = Φ σ_s² ∫_0^{t_a} dt_1 e^{−k_a t_1} ∫_{s_min}^{s_max} ds
    ///      f_p(w_a · ŵ) f_p(ŵ · −w_c) e^{−σ_t (t_2 + s)} V(t_1, s) / t_2²`,
    ///
    /// the double-scattering integral of the path `x → x_1 → y(s) → camera`. It is
    /// finite because the camera line stays `gap ≥ 0.4` from the line of `a`.
    ///
    /// Integrated by nested double-exponential quadrature, split in `t_1` at
    /// [`Occluder::vertex_cuts`] and in `s` at [`Occluder::cuts`], so both levels
    /// integrate smooth functions; `refine` multiplies the panel counts.
    fn expectation(&self, refine: usize) -> f64 {
        let sigma = self.fog.sigma_t();
        let a_line = Line {
            at0: self.x,
            rate: self.w_a,
        };
        let cam = Line {
            at0: self.o,
            rate: self.w_c,
        };
        let mut fixed = vec![self.s_min, self.s_max];
        for occ in &self.occluders {
            occ.fixed_cut(self.o, self.w_c, &mut fixed);
        }
        let mut outer_cuts = Vec::new();
        for occ in &self.occluders {
            occ.vertex_cuts(a_line, self.o, self.w_c, &fixed, &mut outer_cuts);
        }
        let feature = 2.0 * self.gap;
        let inner = |t1: f64| -> f64 {
            let x1 = a_line.at(t1);
            let mut cuts = Vec::new();
            for occ in &self.occluders {
                occ.cuts(Line::fixed(x1), cam, &mut cuts);
            }
            let f = |s: f64| {
                let r = cam.at(s) - x1;
                let t2 = r.length();
                let w = r / t2;
                self.fog.phase.value(self.w_a.dot(w))
                    * self.fog.phase.value(-w.dot(self.w_c))
                    * (-sigma * (t2 + s)).exp()
                    / (t2 * t2)
            };
            Pieces::new(self.s_min, self.s_max, &cuts)
                .iter()
                .map(|(lo, hi)| {
                    let seen = piece_value(lo, hi, |s| !blocked(&self.occluders, x1, cam.at(s)));
                    if seen {
                        quad(f, lo, hi, refine * panels(hi - lo, 2.0 * sigma, feature))
                    } else {
                        0.0
                    }
                })
                .sum::<f64>()
                * (-self.k_a * t1).exp()
        };
        let outer: f64 = Pieces::new(0.0, self.t_a, &outer_cuts)
            .iter()
            .map(|(lo, hi)| {
                quad(
                    inner,
                    lo,
                    hi,
                    refine * panels(hi - lo, sigma + self.k_a.abs(), feature),
                )
            })
            .sum();
        self.weight * self.fog.sigma_s * self.fog.sigma_s * outer
    }

    /// One estimate: a random second edge, then `qb0d` weighted by the phase ratio.
    /// `biased` multiplies by the Jacobian qb0d divides by (the power check).
    fn sample<P: photon_kernels::phase::Phase>(
        &self,
        medium: &Medium<P>,
        seg: &Segment,
        g: &mut Draw,
        biased: bool,
    ) -> f64 {
        let w_b = sphere(g.u(), g.u());
        let ratio = 4.0 * PI * self.fog.phase.value(self.w_a.dot(w_b));
        let b = if self.short_b {
            let l = -(1.0 - g.u()).ln() / self.fog.sigma_t();
            Edge::short(w_b, l)
        } else {
            Edge::long(w_b, LONG_B, self.fog.sigma_t())
        };
        let a = Edge {
            dir: self.w_a,
            length: self.t_a,
            decay: self.k_a,
        };
        let Some(plane) = PhotonPlane::new(self.x, a, b, self.weight * ratio) else {
            return 0.0;
        };
        qb0d(medium, &plane, seg, visibility(&self.occluders)).map_or(0.0, |c| {
            if biased {
                c.value * c.jacobian
            } else {
                c.value
            }
        })
    }
}

/// Q-B0D is unbiased over the photon's own randomness: averaging over random second
/// edges (`w_b` uniform with the phase ratio, `ℓ_b` free flight or a long edge) gives
/// the double-scattering integral (derivation in `QB0DScene::expectation`). Dropping
/// the Jacobian must fail the same check.
#[test]
fn qb0d_is_unbiased_over_random_planes() {
    let mut draw = Draw::new(0x5eed_c0de_0007);
    let n = samples(100_000);
    let mut ledger = Ledger::new("qb0d (random second edge)");
    let mut worst_refine = 0.0f64;
    let (mut with_hits, mut detected) = (0, 0);
    for i in 0..configs(24) {
        let mut scene = QB0DScene::random(&mut draw);
        // A pilot run, independent of the test's samples, redraws occluders that hide
        // (nearly) every hit: at least 1% of the samples must be non-zero, so that the
        // test's N samples hold ≥ 1000 of them.
        let seg = Segment::new(scene.o, scene.w_c, scene.s_min, scene.s_max).unwrap();
        for _ in 0..20 {
            let mut g = draw.fork();
            let hits = with_medium!(scene.fog, m => (0..PILOT)
                .filter(|_| scene.sample(m, &seg, &mut g, false) != 0.0)
                .count());
            if hits * 100 >= PILOT {
                break;
            }
            scene.draw_occluders(&mut draw);
        }
        let exact = scene.expectation(1);
        let finer = scene.expectation(2);
        let refine = (exact - finer).abs();
        worst_refine = worst_refine.max(refine / finer.abs().max(f64::MIN_POSITIVE));
        assert!(
            refine <= UNBIASED_QB0D_REFINE_REL * finer.abs(),
            "config {i}: reference not converged ({exact} vs {finer}): {}",
            scene.describe()
        );
        let mut g = draw.fork();
        let mut s = Summary::default();
        let mut biased = Summary::default();
        with_medium!(scene.fog, m => {
            for _ in 0..n {
                s.push(scene.sample(m, &seg, &mut g, false));
            }
            let mut g = draw.fork();
            for _ in 0..n {
                biased.push(scene.sample(m, &seg, &mut g, true));
            }
        });
        let fl = UNBIASED_FLOOR_REL * exact.abs();
        if exact != 0.0 {
            with_hits += 1;
            detected += usize::from(!passes(&biased, exact, fl));
        }
        ledger.check(&s, exact, fl, || {
            format!("config {i}: {}", scene.describe())
        });
    }
    println!(
        "qb0d: reference refinement changes it by ≤ {worst_refine:e} relative; \
         without the Jacobian detected on {detected} of {with_hits} configurations with hits"
    );
    // Power: a Jacobian error of the size of the ray's obliquity must be seen on most.
    assert!(
        2 * detected >= with_hits && detected > 0,
        "qb0d without its Jacobian detected on only {detected} of {with_hits}"
    );
    ledger.finish();
}

// ------------------------------------------------------------------------------------
// P-B3D

/// P-B3D is deterministic: `f_p(w·−w_c) σ_s/σ_t Φ · 3/(4π r³) · ∫ Tr` over the ball
/// chord, the chord half-width `√(r² − d²)` from the perpendicular distance `d` the
/// segment was built with, the integral by quadrature.
#[test]
fn pb3d_matches_its_chord_integral() {
    let mut d = Draw::new(0x5eed_c0de_0008);
    let mut worst = 0.0f64;
    let (mut misses, mut clipped, mut grazing) = (0, 0, 0);
    for i in 0..configs(500) {
        let c = d.cube(1.0);
        let w = d.dir();
        let r = d.log_range(0.01, 1.0);
        let w_c = d.dir();
        let kind = d.below(4);
        let rho = match kind {
            0 | 1 => d.range(0.0, 0.99),
            2 => 1.0 - d.log_range(1e-6, 1e-2),
            _ => d.range(1.01, 3.0),
        };
        grazing += usize::from(kind == 2);
        let e = perpendicular(w_c);
        let phi = d.range(0.0, 2.0 * PI);
        let e = e * phi.cos() + w_c.cross(e) * phi.sin();
        let foot = c + e * (rho * r);
        let half = if rho < 1.0 {
            r * ((1.0 - rho) * (1.0 + rho)).sqrt()
        } else {
            0.0
        };
        let tau = d.log_range(1e-3, 1e2);
        let sigma_t = tau / (2.0 * half).max(r);
        let s_foot = half + (d.range(0.0, 5.0) / sigma_t).min(d.range(0.05, 3.0));
        let o = foot - w_c * s_foot;
        let (mut s_min, mut s_max) = (0.0, s_foot + half + d.range(0.0, 2.0));
        if kind == 1 {
            // Start or end inside the ball.
            clipped += 1;
            if d.coin(0.5) {
                s_min = s_foot + half * d.range(-0.9, 0.9);
            } else {
                s_max = s_foot + half * d.range(-0.9, 0.9);
            }
        }
        let fog = Fog::random(&mut d, sigma_t, 0.9);
        let weight = d.range(0.5, 2.0);
        let photon = PhotonPoint::new(c, w, weight).unwrap();
        let seg = Segment::new(o, w_c, s_min, s_max).unwrap();
        let got = with_medium!(fog, m => pb3d(m, &photon, &seg, r));
        let label = || {
            format!(
                "config {i}: centre {}, dir {}, r {}, weight {}, {}, segment o {} w_c {} s [{}, {}]",
                hv(c),
                hv(w),
                hx(r),
                hx(weight),
                fog.describe(),
                hv(o),
                hv(w_c),
                hx(s_min),
                hx(s_max)
            )
        };
        let (lo, hi) = ((s_foot - half).max(s_min), (s_foot + half).min(s_max));
        if rho >= 1.0 {
            misses += 1;
            assert!(got.is_none(), "pb3d hit a ball it misses: {}", label());
            continue;
        }
        let pref = fog.phase.value(-w.dot(w_c)) * fog.sigma_s / fog.sigma_t() * weight * 3.0
            / (4.0 * PI * r * r * r);
        let tr = |s: f64| (-fog.sigma_t() * s).exp();
        let exact = pref * quad(tr, lo, hi, panels(hi - lo, fog.sigma_t(), hi - lo));
        let got = got.unwrap_or_else(|| panic!("pb3d misses a ball it crosses: {}", label()));
        let peak = tr(lo);
        let fl = floor(pref, peak, hi - lo, s_max.max(1.0));
        let err = (got.value - exact).abs();
        worst = worst.max(err / exact);
        assert!(
            err <= fl,
            "pb3d {} against {} (error {err:e}, allowed {fl:e}): {}",
            hx(got.value),
            hx(exact),
            label()
        );
    }
    println!(
        "pb3d: {} configurations ({misses} misses, {clipped} clipped, {grazing} grazing), worst relative error {worst:e} (allowed {UNBIASED_FLOOR_REL:e} + endpoint term {UNBIASED_ENDPOINT_REL:e} · extent)",
        configs(500)
    );
}

// ------------------------------------------------------------------------------------
// Power

/// Deliberately biased variants fail the same 5σ check on occluded configurations,
/// while the real estimators pass it there.
///
/// - the control variate without its correction term (the analytic value alone);
/// - the correction without `1/p` (missing the chord length `Δ ≠ 1`);
/// - Q-B1D with the supplement's first simplification, the edge throughput frozen at
///   the chord's centre, on a plane with long edges (the crate integrates it exactly);
/// - V-P0D with camera points uniform on the chord but `sample_chord`'s weight (a
///   sampler and pdf that do not match).
#[test]
fn biased_variants_fail() {
    let n = samples(4000);

    // The bare control variate: T = Tr, 30% of the chord occluded.
    let case = IntervalCase {
        chord: Chord {
            s_minus: 0.5,
            s_plus: 3.5,
        },
        exponent: Lin { c0: 0.0, c1: 0.8 },
        intervals: vec![(1.0, 1.6), (2.5, 2.8)],
        k: 1,
    };
    let r = case.reference();
    let fl = case.floor(&r);
    let mut d = Draw::new(0x5eed_c0de_0009);
    let (mut good, mut no_correction, mut no_pdf) =
        (Summary::default(), Summary::default(), Summary::default());
    for _ in 0..n {
        let u = [d.u()];
        let e = control_variate(0.8, case.chord, &u, |s| case.visible(s)).unwrap();
        good.push(e.value);
        no_correction.push(e.analytic);
        no_pdf.push(e.analytic - (e.analytic - e.value) / case.chord.length());
    }
    let z = |s: &Summary| (s.mean() - r.visible) / s.std_err();
    assert!(
        passes(&good, r.visible, fl),
        "control variate fails: z {}",
        z(&good)
    );
    assert!(
        !passes(&no_correction, r.visible, fl),
        "analytic alone passes"
    );
    assert!(
        !passes(&no_pdf, r.visible, fl),
        "correction without 1/p passes: z {}",
        z(&no_pdf)
    );
    println!(
        "power: control variate z {:.2}; without correction: mean {} vs exact {}; without 1/p: z {:.1}",
        z(&good),
        no_correction.mean(),
        r.visible,
        z(&no_pdf)
    );

    // Q-B1D, long edges, a ray grazing the plane along its diagonal: the edge optical
    // depth changes by ~4 along the chord; a wall hides part of it.
    let sigma_t = 1.5;
    let scene = PlaneScene {
        x: DVec3::ZERO,
        a: Edge::long(DVec3::X, 2.0, sigma_t),
        b: Edge::long(DVec3::Y, 2.0, sigma_t),
        weight: 1.0,
        fog: Fog {
            sigma_s: 1.0,
            sigma_a: 0.5,
            phase: PhaseChoice::Iso,
        },
        r: 0.05,
        o: DVec3::new(1.0, 1.0, 0.0) - DVec3::new(1.0, 1.0, 0.0707).normalize() * 2.0,
        w_c: DVec3::new(1.0, 1.0, 0.0707).normalize(),
        s_min: 0.0,
        s_max: 5.0,
        approach: Approach::Graze,
        occluders: vec![Occluder::Wall {
            n: DVec3::new(1.0, -0.3, 0.0).normalize(),
            c: 1.2,
        }],
    };
    let r = scene.reference().unwrap();
    assert!(r.occluded_fraction > 0.05 && r.occluded_fraction < 0.95);
    let (lo, hi) = scene.chord().unwrap();
    let pref = scene.prefactor();
    let exact = pref * r.visible;
    let fl = floor(pref, r.peak, hi - lo, 5.0);
    let [al, be, _] = scene.coords();
    let mid = 0.5 * (lo + hi);
    let frozen = (-(sigma_t * 2.0 * al.at(mid) + sigma_t * 2.0 * be.at(mid))).exp();
    let plane = scene.plane();
    let seg = scene.segment();
    let medium = Medium::new(1.0, 0.5, Isotropic).unwrap();
    let chord = Chord {
        s_minus: lo,
        s_plus: hi,
    };
    let (mut good, mut centre) = (Summary::default(), Summary::default());
    for _ in 0..n {
        let u = [d.u()];
        let c = qb1d(
            &medium,
            &plane,
            &seg,
            scene.r,
            &u,
            ChordSampling::ControlVariate,
            visibility(&scene.occluders),
        )
        .unwrap();
        good.push(c.value);
        let e = control_variate(sigma_t, chord, &u, |s| {
            scene.visible_at(&scene.occluders, s)
        })
        .unwrap();
        centre.push(pref * frozen * e.value);
    }
    let z = |s: &Summary| (s.mean() - exact) / s.std_err();
    assert!(passes(&good, exact, fl), "qb1d fails: z {}", z(&good));
    assert!(
        !passes(&centre, exact, fl),
        "centre-frozen throughput passes: z {}",
        z(&centre)
    );
    println!(
        "power: qb1d z {:.2}; centre-frozen edge throughput z {:.1} (relative bias {:.3})",
        z(&good),
        z(&centre),
        centre.mean() / exact - 1.0
    );

    // V-P0D: uniform camera points with the exponential sampler's weight, τ = 3.
    let mut v = Draw::new(0x5eed_c0de_000a);
    let scene = loop {
        let mut s = VolumeScene::random(&mut v, P_MIN);
        if let Some((lo, hi)) = s.chord()
            && s.approach == Approach::Cross
            && hi - lo > 0.3
        {
            s.fog.sigma_a = 3.0 / (hi - lo) - s.fog.sigma_s;
            if s.fog.sigma_a >= 0.0 {
                s.occluders.clear();
                break s;
            }
        }
    };
    let (lo, hi) = scene.chord().unwrap();
    let r = scene.reference().unwrap();
    let pref = scene.prefactor();
    let exact = pref * r.visible;
    let fl = floor(pref, r.peak, hi - lo, scene.s_max.max(1.0));
    let volume = scene.volume();
    let seg = scene.segment();
    let (mut good, mut mismatched) = (Summary::default(), Summary::default());
    with_medium!(scene.fog, m => {
        for _ in 0..n {
            let u = v.u();
            let camera = sample_chord(m.sigma_t(), lo, hi, u).unwrap();
            good.push(vp0d(m, &volume, &seg, camera, |_, _, _| true).map_or(0.0, |c| c.value));
            let uniform_s = (lo + u * (hi - lo)).min(hi);
            mismatched.push(
                vp0d(m, &volume, &seg, (uniform_s, camera.1), |_, _, _| true)
                    .map_or(0.0, |c| c.value),
            );
        }
    });
    let z = |s: &Summary| (s.mean() - exact) / s.std_err();
    assert!(passes(&good, exact, fl), "vp0d fails: z {}", z(&good));
    assert!(
        !passes(&mismatched, exact, fl),
        "vp0d with a mismatched pdf passes: z {}",
        z(&mismatched)
    );
    println!(
        "power: vp0d z {:.2}; uniform points with sample_chord's weight z {:.1}",
        z(&good),
        z(&mismatched)
    );
}
