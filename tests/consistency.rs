//! Consistency of the estimators: every Jacobian and kernel normalisation at once, and
//! the convergence of the blurred estimators as the radius shrinks.
//!
//! # 1. The same integral two ways
//!
//! An orthographic camera is the family of parallel segments
//! `o(x, y) = O + x t1 + y t2`, direction `w_c`, with `(t1, t2, w_c)` orthonormal. The
//! map `(x, y, s) ↦ O + x t1 + y t2 + s w_c` is a rigid motion (Jacobian 1), so the
//! integral of one primitive's contribution over a window of the `(x, y)` plane that
//! contains the primitive's footprint becomes an integral over the primitive's own
//! parameters. Each test below derives that identity for its estimator. The two sides
//! are computed by unrelated routes:
//!
//! - the *window side* calls the estimator on the segments of the window, by stratified
//!   Monte Carlo: `n × n` cells (`n × n × n` in `(x, y, s)` for camera points), two
//!   independent jittered samples per cell, so that the variance of the estimate is
//!   estimated without bias from the pair differences. The integrand is discontinuous
//!   at the footprint's boundary, which stratification handles without the `O(h)`
//!   boundary bias of a grid rule: the estimate is unbiased and the test bound is
//!   `5σ` plus the reference's own error;
//! - the *primitive side* is nested double-exponential quadrature
//!   (`quadrature::double_exponential`) of the integrand written in the primitive's
//!   parameters, or a closed form derived by hand; the nesting itself is checked
//!   against closed forms in [`nested_quadrature_matches_closed_forms`].
//!
//! Every test also asserts that its standard error is below
//! `CONSISTENCY_MC_RESOLUTION` of the value, so that a 1% error in a Jacobian or a
//! normalisation could not pass.
//!
//! # 2. Convergence as `r → 0`
//!
//! The blurred estimators' expectations over a smooth photon distribution are computed
//! deterministically, by Gauss–Legendre quadrature over the photon distribution in
//! coordinates centred on the camera point or ray (so that the kernel's support is a
//! coordinate box and the quadrature sees no discontinuity), and compared with the
//! unblurred value in closed form. The bias is fitted against `r` on a log–log scale;
//! the fitted order must match the prediction of the kernel's order, and the leading
//! coefficient must match the hand-derived `(μ₂/2) · (Laplacian across the blur)`.
//!
//! `PHOTON_TESTS_HEAVY=1` refines every grid and adds radii.

mod support;

use std::f64::consts::PI;

use glam::DVec3;
use photon_kernels::control_variate::ChordSampling;
use photon_kernels::estimator::{
    Edge, Medium, PhotonBeam, PhotonPlane, PhotonPoint, PhotonVolume, bb1d, pb2d, pb3d, pp3d, qb0d,
    qb1d, vb, vp0d,
};
use photon_kernels::geometry::Segment;
use photon_kernels::kernel::Kernel;
use photon_kernels::phase::{HenyeyGreenstein, Isotropic};
use quadrature::double_exponential;
use rand_core::Rng;
use rand_pcg::Pcg64Mcg;

use support::tolerance::{
    CONSISTENCY_DE_TARGET, CONSISTENCY_LEADING_COEFF_REL, CONSISTENCY_MC_RESOLUTION,
    CONSISTENCY_MC_SIGMAS, CONSISTENCY_ORDER_MARGIN, CONSISTENCY_QB1D_CHORD_ULPS,
    CONSISTENCY_REFERENCE_REL,
};

// ---------------------------------------------------------------------------------------
// Shared helpers
// ---------------------------------------------------------------------------------------

/// `PHOTON_TESTS_HEAVY=1` selects the long version.
fn heavy() -> bool {
    std::env::var("PHOTON_TESTS_HEAVY").is_ok_and(|v| v == "1")
}

/// Cells per side of the 2D window grid.
fn cells_2d() -> usize {
    if heavy() { 1536 } else { 512 }
}

/// Cells per side of the 3D `(x, y, s)` grid, `factor` times the base.
fn cells_3d(factor: usize) -> usize {
    factor * if heavy() { 160 } else { 64 }
}

/// Photon weight `Φ` of every primitive.
const PHI: f64 = 0.7;

/// Each side of a window extends past the footprint's bounding box by this fraction of
/// the box's extent, so that the window strictly contains the support.
const WINDOW_PAD: f64 = 0.08;

/// A uniform number in `[0, 1)` from the top 53 bits.
fn u01(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniformly distributed unit vector (rejection from the cube).
fn unit(rng: &mut Pcg64Mcg) -> DVec3 {
    loop {
        let v = DVec3::new(u01(rng), u01(rng), u01(rng)) * 2.0 - DVec3::ONE;
        let l2 = v.length_squared();
        if l2 > 1e-2 && l2 <= 1.0 {
            return v / l2.sqrt();
        }
    }
}

/// A random unit vector perpendicular to the unit `w`.
fn perpendicular(w: DVec3, rng: &mut Pcg64Mcg) -> DVec3 {
    loop {
        let v = unit(rng);
        let p = v - w * v.dot(w);
        if p.length_squared() > 1e-2 {
            return p.normalize();
        }
    }
}

/// A random unit vector making at least `min_angle` with the line of `w`.
fn away_from(w: DVec3, min_angle: f64, rng: &mut Pcg64Mcg) -> DVec3 {
    loop {
        let v = unit(rng);
        if v.cross(w).length() >= min_angle.sin() {
            return v;
        }
    }
}

/// A random unit vector with `|v · n| ≥ min_cos`: not within `acos(min_cos)` of the
/// plane perpendicular to `n`.
fn not_within(n: DVec3, min_cos: f64, rng: &mut Pcg64Mcg) -> DVec3 {
    loop {
        let v = unit(rng);
        if v.dot(n).abs() >= min_cos {
            return v;
        }
    }
}

/// The unit vector at `angle` from the unit `w` towards the unit `p ⟂ w`.
fn tilt(w: DVec3, p: DVec3, angle: f64) -> DVec3 {
    (w * angle.cos() + p * angle.sin()).normalize()
}

/// The medium of a case, with the camera-vertex phase written out by hand.
#[derive(Clone, Copy, Debug)]
struct Fog {
    sigma_s: f64,
    sigma_a: f64,
    /// `None`: isotropic; `Some(g)`: Henyey–Greenstein.
    g: Option<f64>,
}

impl Fog {
    const fn new(sigma_s: f64, sigma_a: f64, g: Option<f64>) -> Self {
        Self {
            sigma_s,
            sigma_a,
            g,
        }
    }

    fn sigma_t(&self) -> f64 {
        self.sigma_s + self.sigma_a
    }

    fn albedo(&self) -> f64 {
        self.sigma_s / self.sigma_t()
    }

    /// `f_p(w · −w_c)`: `1/(4π)`, or `(1 − g²) / (4π (1 + g² − 2g cos)^{3/2})`.
    fn camera_phase(&self, w: DVec3, w_c: DVec3) -> f64 {
        let cos = -w.dot(w_c);
        match self.g {
            None => 0.25 / PI,
            Some(g) => (1.0 - g * g) / (4.0 * PI * (1.0 + g * g - 2.0 * g * cos).powf(1.5)),
        }
    }
}

/// Runs `$body` with `$m` bound to the crate's `Medium` for `$fog`, isotropic or HG.
macro_rules! with_medium {
    ($fog:expr, |$m:ident| $body:expr) => {{
        let fog: Fog = $fog;
        match fog.g {
            None => {
                let $m = Medium::new(fog.sigma_s, fog.sigma_a, Isotropic).unwrap();
                $body
            }
            Some(g) => {
                let phase = HenyeyGreenstein::new(g).unwrap();
                let $m = Medium::new(fog.sigma_s, fog.sigma_a, phase).unwrap();
                $body
            }
        }
    }};
}

/// An orthographic camera: segments `O + x t1 + y t2 + s w_c`, `s ∈ [0, s_max]`.
#[derive(Clone, Copy, Debug)]
struct Camera {
    origin: DVec3,
    t1: DVec3,
    t2: DVec3,
    w: DVec3,
    s_max: f64,
}

impl Camera {
    /// Looking along `w` at the ball of `radius` around `centre`, with `t1` the part of
    /// `hint` perpendicular to `w`. Every segment starts one unit before the ball and
    /// ends one unit after it.
    fn new(w: DVec3, hint: DVec3, centre: DVec3, radius: f64) -> Self {
        let t1 = (hint - w * hint.dot(w)).normalize();
        let t2 = w.cross(t1);
        Self {
            origin: centre - w * (radius + 1.0),
            t1,
            t2,
            w,
            s_max: 2.0 * radius + 2.0,
        }
    }

    fn segment(&self, x: f64, y: f64) -> Segment {
        Segment::new(
            self.origin + self.t1 * x + self.t2 * y,
            self.w,
            0.0,
            self.s_max,
        )
        .unwrap()
    }

    /// Camera coordinates `(x, y, s)` of a point.
    fn coords(&self, p: DVec3) -> [f64; 3] {
        let q = p - self.origin;
        [q.dot(self.t1), q.dot(self.t2), q.dot(self.w)]
    }

    /// The camera distance `s` of a point.
    fn depth(&self, p: DVec3) -> f64 {
        (p - self.origin).dot(self.w)
    }

    /// The padded bounding box, in camera coordinates, of points that span a support.
    fn bounds(&self, points: &[DVec3]) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &p in points {
            let c = self.coords(p);
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        for k in 0..3 {
            let pad = WINDOW_PAD * (hi[k] - lo[k]);
            lo[k] -= pad;
            hi[k] += pad;
        }
        (lo, hi)
    }
}

/// A Monte Carlo estimate with its estimated standard error.
#[derive(Clone, Copy, Debug)]
struct Mc {
    value: f64,
    std_err: f64,
}

/// `∫∫ f dx dy` over `[lo, hi]` (first two coordinates) by `n × n` strata with two
/// jittered samples each: the cell's term is `A (f1 + f2)/2`, its variance is estimated
/// without bias by `A² (f1 − f2)² / 4`.
fn stratified_2d(
    rng: &mut Pcg64Mcg,
    lo: [f64; 3],
    hi: [f64; 3],
    n: usize,
    mut f: impl FnMut(f64, f64) -> f64,
) -> Mc {
    let dx = (hi[0] - lo[0]) / n as f64;
    let dy = (hi[1] - lo[1]) / n as f64;
    let (mut sum, mut var) = (0.0, 0.0);
    for i in 0..n {
        let x0 = lo[0] + i as f64 * dx;
        for j in 0..n {
            let y0 = lo[1] + j as f64 * dy;
            let f1 = f(x0 + u01(rng) * dx, y0 + u01(rng) * dy);
            let f2 = f(x0 + u01(rng) * dx, y0 + u01(rng) * dy);
            sum += 0.5 * (f1 + f2);
            var += 0.25 * (f1 - f2) * (f1 - f2);
        }
    }
    let area = dx * dy;
    Mc {
        value: sum * area,
        std_err: var.sqrt() * area,
    }
}

/// `∫∫∫ f dx dy ds` over `[lo, hi]` by `n³` strata with two jittered samples each.
fn stratified_3d(
    rng: &mut Pcg64Mcg,
    lo: [f64; 3],
    hi: [f64; 3],
    n: usize,
    mut f: impl FnMut(f64, f64, f64) -> f64,
) -> Mc {
    let d = [0, 1, 2].map(|k| (hi[k] - lo[k]) / n as f64);
    let (mut sum, mut var) = (0.0, 0.0);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let c = [i, j, k].map(|m| m as f64);
                let mut sample = |rng: &mut Pcg64Mcg| {
                    let p = [0, 1, 2].map(|a| lo[a] + (c[a] + u01(rng)) * d[a]);
                    f(p[0], p[1], p[2])
                };
                let f1 = sample(rng);
                let f2 = sample(rng);
                sum += 0.5 * (f1 + f2);
                var += 0.25 * (f1 - f2) * (f1 - f2);
            }
        }
    }
    let vol = d[0] * d[1] * d[2];
    Mc {
        value: sum * vol,
        std_err: var.sqrt() * vol,
    }
}

/// `∫_a^b f` by double-exponential quadrature, to `CONSISTENCY_DE_TARGET` times
/// `(b − a) · max |f|` over the ends and the middle. The integrands here are positive
/// exponentials of affine functions (or such times polynomials), whose integral is at
/// least `(b − a) max|f| / (1 + optical depth)`, so the target is relative up to that
/// factor (≤ 30 here). Nested calls make multi-dimensional rules.
fn de(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let scale = f(a).abs().max(f(b).abs()).max(f(0.5 * (a + b)).abs()) * (b - a).abs();
    if scale == 0.0 {
        return 0.0;
    }
    double_exponential::integrate(f, a, b, CONSISTENCY_DE_TARGET * scale).integral
}

/// `(1 − e^{−x}) / x`, 1 at `x = 0`, by `expm1` (no cancellation for small `|x|`).
fn one_minus_exp_over(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x }
}

/// The `n`-point Gauss–Legendre rule on `[−1, 1]`: Newton's iteration on `P_n` from the
/// Chebyshev-like first guesses, the three-term recurrence for `P_n` and `P_n'`, and the
/// weights `2 / ((1 − x²) P_n'(x)²)`.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let legendre = |x: f64| {
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let k = k as f64;
            let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
            p0 = p1;
            p1 = p2;
        }
        // P_n and P_n' = n (x P_n − P_{n−1}) / (x² − 1).
        (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
    };
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, dp) = legendre(x);
                let dx = p / dp;
                x -= dx;
                if dx.abs() <= 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre(x);
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// The nodes and weights of a Gauss–Legendre rule mapped to `[a, b]`, composite over
/// `panels` equal panels.
fn gl_nodes(rule: &[(f64, f64)], a: f64, b: f64, panels: usize) -> Vec<(f64, f64)> {
    let h = (b - a) / panels as f64;
    (0..panels)
        .flat_map(|p| {
            let mid = a + (p as f64 + 0.5) * h;
            rule.iter()
                .map(move |&(x, w)| (mid + 0.5 * h * x, 0.5 * h * w))
        })
        .collect()
}

/// Checks `window ≈ exact`: the Monte Carlo error bar must be sharp enough to resolve
/// `CONSISTENCY_MC_RESOLUTION`, and the difference within `5σ` plus the reference's
/// error. Prints the row for the report.
fn assert_identity(label: &str, window: Mc, exact: f64) {
    let diff = window.value - exact;
    let rel_se = window.std_err / exact.abs();
    eprintln!(
        "{label:<58} exact {exact:<13.6e} window {:<13.6e} rel.err {:>9.2e} z {:>6.2} rel.σ {:.1e}",
        window.value,
        diff / exact,
        diff / window.std_err,
        rel_se
    );
    assert!(
        exact.is_finite() && exact > 0.0,
        "{label}: reference {exact} not positive"
    );
    assert!(
        rel_se <= CONSISTENCY_MC_RESOLUTION,
        "{label}: relative standard error {rel_se:e} too large to resolve the identity"
    );
    let bound = CONSISTENCY_MC_SIGMAS * window.std_err + CONSISTENCY_REFERENCE_REL * exact;
    assert!(
        diff.abs() <= bound,
        "{label}: window integral {:e} vs primitive integral {exact:e} \
         ({exact:?}, bits {:#018x}): |diff| {:e} > bound {bound:e} (5σ, σ = {:e})",
        window.value,
        exact.to_bits(),
        diff.abs(),
        window.std_err
    );
}

/// The value of a contribution, 0 where the estimator reports none.
fn value_of(c: Option<photon_kernels::estimator::Contribution>) -> f64 {
    c.map_or(0.0, |c| c.value)
}

/// An edge, short or long in a medium of `sigma_t`.
fn edge(dir: DVec3, length: f64, long: bool, sigma_t: f64) -> Edge {
    if long {
        Edge::long(dir, length, sigma_t)
    } else {
        Edge::short(dir, length)
    }
}

// ---------------------------------------------------------------------------------------
// Validation of the reference routes themselves
// ---------------------------------------------------------------------------------------

/// The nested double-exponential rule that every primitive side uses, against closed
/// forms by hand: `∫_0^1 e^{−c x} dx = (1 − e^{−c})/c`, the product of three such for the
/// triple integral of `e^{−(c1 x + c2 y + c3 z)}`, and the ball integral
/// `∫_{−r}^{r} π (r² − z²) e^{−σ z} dz = 4π (κ cosh κ − sinh κ) / σ³`, `κ = σ r` (by
/// parts twice).
#[test]
fn nested_quadrature_matches_closed_forms() {
    for &c in &[-3.0, -1e-3, 0.0, 1e-6, 0.7, 5.0, 22.0] {
        let q = de(|x| (-c * x).exp(), 0.0, 1.0);
        let exact = one_minus_exp_over(c);
        assert!(
            (q - exact).abs() <= CONSISTENCY_REFERENCE_REL * exact,
            "1D: c = {c}: {q} vs {exact}"
        );
    }
    for &(c1, c2, c3) in &[(0.3, -0.8, 2.0), (20.0, 1e-3, -1.0), (7.0, 7.0, 7.0)] {
        let q = de(
            |x| {
                de(
                    |y| de(|z| (-(c1 * x + c2 * y + c3 * z)).exp(), 0.0, 1.0),
                    0.0,
                    1.0,
                )
            },
            0.0,
            1.0,
        );
        let exact = one_minus_exp_over(c1) * one_minus_exp_over(c2) * one_minus_exp_over(c3);
        assert!(
            (q - exact).abs() <= CONSISTENCY_REFERENCE_REL * exact,
            "3D: {c1} {c2} {c3}: {q} vs {exact}"
        );
    }
    for &(sigma, r) in &[(0.5, 0.3), (10.0, 0.5), (2.0, 0.01)] {
        let q = de(|z| PI * (r * r - z * z) * (-sigma * z).exp(), -r, r);
        let k: f64 = sigma * r;
        let exact = 4.0 * PI * (k * k.cosh() - k.sinh()) / (sigma * sigma * sigma);
        // The closed form cancels like κ² for small κ; the comparison is at κ ≥ 0.02,
        // where it keeps 12 digits.
        assert!(
            (q - exact).abs() <= CONSISTENCY_REFERENCE_REL * exact,
            "ball: σ = {sigma}, r = {r}: {q} vs {exact}"
        );
    }
}

/// The Gauss–Legendre generator: weights sum to 2, monomials up to degree `2n − 1` are
/// integrated exactly (`∫ x^k = 2/(k+1)` for even `k`, 0 for odd), and `∫ e^x = e − 1/e`.
#[test]
fn gauss_legendre_is_exact_for_polynomials() {
    for n in [1, 2, 5, 12, 16, 24] {
        let rule = gauss_legendre(n);
        for k in 0..2 * n {
            let q: f64 = rule.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
            let exact = if k % 2 == 0 {
                2.0 / (k as f64 + 1.0)
            } else {
                0.0
            };
            assert!(
                (q - exact).abs() <= CONSISTENCY_REFERENCE_REL,
                "n = {n}, k = {k}: {q} vs {exact}"
            );
        }
    }
    let q: f64 = gauss_legendre(16).iter().map(|&(x, w)| w * x.exp()).sum();
    let exact = 1f64.exp() - (-1f64).exp();
    assert!((q - exact).abs() <= CONSISTENCY_REFERENCE_REL * exact);
}

// ---------------------------------------------------------------------------------------
// 1. The same integral two ways
// ---------------------------------------------------------------------------------------

/// B-B1D. In the image plane let `u` run along the projected beam and `v` along
/// `n̂ = (w_c × w_b)/|w_c × w_b|` (perpendicular to `w_c`, so in the image plane, and
/// to the projected beam). The segment at `(u, v)` passes the beam's line closest at
/// `t* = u / sinθ` (a step `dt` projects to `sinθ dt`), at distance `d = |v|`, and at
/// `s* = s(t*)`, the camera distance of the beam point itself (the common
/// perpendicular `n̂` is perpendicular to `w_c`). The footprint is the rectangle
/// `[0, L sinθ] × [−r, r]`, so
/// `∫∫ bb1d dx dy = ∫ du ∫ dv K1(v) σ_s f_p Tr(s(u/sinθ)) e^{−k u/sinθ} Φ / sinθ
///               = σ_s f_p Φ ∫_0^L Tr(s(t)) e^{−k t} dt`
/// by `∫ K1 = 1` and `du = sinθ dt`.
#[test]
fn bb1d_window_integral_equals_beam_integral() {
    #[derive(Clone, Copy, Debug)]
    struct Case {
        fog: Fog,
        origin: DVec3,
        dir: DVec3,
        length: f64,
        long: bool,
        w_c: DVec3,
        hint: DVec3,
        r: f64,
    }
    let mut rng = Pcg64Mcg::new(0x0bb1_d001);
    let mut cases: Vec<(&str, Case)> = Vec::new();
    let mut generic = |label, fog, long, length, r, rng: &mut Pcg64Mcg| {
        let dir = unit(rng);
        let w_c = away_from(dir, 0.3, rng);
        let hint = unit(rng);
        let origin = DVec3::new(0.1, -0.2, 0.3);
        cases.push((
            label,
            Case {
                fog,
                origin,
                dir,
                length,
                long,
                w_c,
                hint,
                r,
            },
        ));
    };
    generic(
        "B-B1D short, iso, σt=0.5",
        Fog::new(0.3, 0.2, None),
        false,
        1.5,
        0.15,
        &mut rng,
    );
    generic(
        "B-B1D long, HG 0.9, σt=1e-3",
        Fog::new(6e-4, 4e-4, Some(0.9)),
        true,
        2.0,
        0.1,
        &mut rng,
    );
    generic(
        "B-B1D long, HG -0.5, σt=10",
        Fog::new(7.0, 3.0, Some(-0.5)),
        true,
        1.0,
        0.2,
        &mut rng,
    );
    generic(
        "B-B1D short, HG 0.3, σt=2",
        Fog::new(1.5, 0.5, Some(0.3)),
        false,
        1.0,
        0.05,
        &mut rng,
    );
    for (label, anti, fog, long) in [
        (
            "B-B1D grazing 1e-3 rad, long, σt=1",
            false,
            Fog::new(0.6, 0.4, None),
            true,
        ),
        (
            "B-B1D anti-grazing 1e-3 rad, short, HG 0.7",
            true,
            Fog::new(0.6, 0.4, Some(0.7)),
            false,
        ),
    ] {
        let dir = unit(&mut rng);
        let p = perpendicular(dir, &mut rng);
        let axis = if anti { -dir } else { dir };
        let w_c = tilt(axis, p, 1e-3);
        cases.push((
            label,
            Case {
                fog,
                origin: DVec3::new(-0.3, 0.2, 0.1),
                dir,
                length: 1.0,
                long,
                w_c,
                // Align t1 with the projected beam: the footprint is 1e-3 × 2r.
                hint: dir,
                r: 0.1,
            },
        ));
    }
    for (label, case) in cases {
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            let label = format!("{label}, {kernel:?}");
            with_medium!(case.fog, |medium| {
                let c = case;
                let sigma_t = c.fog.sigma_t();
                let e = edge(c.dir, c.length, c.long, sigma_t);
                let beam = PhotonBeam::new(c.origin, e, PHI).unwrap();
                let end = c.origin + c.dir * c.length;
                let cam = Camera::new(c.w_c, c.hint, 0.5 * (c.origin + end), 0.5 * c.length + c.r);
                let n = c.w_c.cross(c.dir).normalize() * c.r;
                let (lo, hi) = cam.bounds(&[c.origin + n, c.origin - n, end + n, end - n]);
                let window = stratified_2d(&mut rng, lo, hi, cells_2d(), |x, y| {
                    value_of(bb1d(&medium, &beam, &cam.segment(x, y), kernel, c.r))
                });
                let s0 = cam.depth(c.origin);
                let mu = c.dir.dot(c.w_c);
                let along = de(
                    |t| (-(sigma_t * (s0 + mu * t) + e.decay * t)).exp(),
                    0.0,
                    c.length,
                );
                let exact = c.fog.sigma_s * c.fog.camera_phase(c.dir, c.w_c) * PHI * along;
                assert_identity(&label, window, exact);
            });
        }
    }
}

/// The plane cases shared by Q-B0D and Q-B1D.
#[derive(Clone, Copy, Debug)]
struct PlaneCase {
    fog: Fog,
    origin: DVec3,
    a: (DVec3, f64, bool),
    b: (DVec3, f64, bool),
    w_c: DVec3,
    hint: DVec3,
}

impl PlaneCase {
    fn edges(&self) -> (Edge, Edge) {
        let st = self.fog.sigma_t();
        (
            edge(self.a.0, self.a.1, self.a.2, st),
            edge(self.b.0, self.b.1, self.b.2, st),
        )
    }

    /// The hint that aligns `t1` with the longer projected edge (for thin footprints).
    fn aligned(mut self) -> Self {
        let proj = |v: DVec3| v - self.w_c * v.dot(self.w_c);
        let (pa, pb) = (proj(self.a.0 * self.a.1), proj(self.b.0 * self.b.1));
        self.hint = if pa.length() >= pb.length() { pa } else { pb };
        self
    }
}

fn plane_cases(rng: &mut Pcg64Mcg) -> Vec<(&'static str, PlaneCase)> {
    let origin = DVec3::new(0.2, 0.1, -0.3);
    let mut cases = Vec::new();
    for (label, fog, la, lb) in [
        (
            "short-short, iso, σt=0.5",
            Fog::new(0.3, 0.2, None),
            false,
            false,
        ),
        (
            "long a, short b, HG 0.5, σt=10",
            Fog::new(7.0, 3.0, Some(0.5)),
            true,
            false,
        ),
        (
            "long-long, HG -0.3, σt=1e-3",
            Fog::new(6e-4, 4e-4, Some(-0.3)),
            true,
            true,
        ),
    ] {
        let w_a = unit(rng);
        let w_b = away_from(w_a, 0.4, rng);
        let w_c = not_within(w_a.cross(w_b).normalize(), 0.2, rng);
        cases.push((
            label,
            PlaneCase {
                fog,
                origin,
                a: (w_a, 1.0, la),
                b: (w_b, 0.7, lb),
                w_c,
                hint: unit(rng),
            },
        ));
    }
    // Edges 1e-3 rad apart: the footprint is a sliver, the window aligned with it.
    let w_a = unit(rng);
    let w_b = tilt(w_a, perpendicular(w_a, rng), 1e-3);
    let w_c = away_from(w_a, 0.5, rng);
    cases.push((
        "edges 1e-3 rad apart, HG 0.9, σt=1.5",
        PlaneCase {
            fog: Fog::new(1.0, 0.5, Some(0.9)),
            origin,
            a: (w_a, 1.0, false),
            b: (w_b, 0.8, false),
            w_c,
            hint: w_a,
        }
        .aligned(),
    ));
    // A camera grazing the plane at 1e-3 rad.
    let w_a = unit(rng);
    let w_b = away_from(w_a, 0.6, rng);
    let n = w_a.cross(w_b).normalize();
    let in_plane = perpendicular(n, rng);
    cases.push((
        "camera 1e-3 rad from the plane, long a, σt=1",
        PlaneCase {
            fog: Fog::new(0.5, 0.5, None),
            origin,
            a: (w_a, 1.0, true),
            b: (w_b, 0.6, false),
            w_c: tilt(in_plane, n, 1e-3),
            hint: w_a,
        }
        .aligned(),
    ));
    cases
}

/// Q-B0D. The footprint is the projection `x(α, β)` of the parallelogram, with
/// `dx dy = |det[P a, P b]| dα dβ = t_a t_b |(w_a × w_b) · w_c| dα dβ` (`P` the
/// projection along `w_c`; the 2×2 determinant of the projected edges is the triple
/// product). Each segment of the footprint crosses the plane once, so
/// `∫∫ qb0d dx dy = σ_s² f_p(w_b·−w_c) Φ t_a t_b ∫∫ Tr(s(α, β)) T(α, β) dα dβ`.
#[test]
fn qb0d_window_integral_equals_plane_integral() {
    let mut rng = Pcg64Mcg::new(0x0ab0_d001);
    for (label, c) in plane_cases(&mut rng) {
        let label = format!("Q-B0D {label}");
        with_medium!(c.fog, |medium| {
            let (ea, eb) = c.edges();
            let plane = PhotonPlane::new(c.origin, ea, eb, PHI).unwrap();
            let (a, b) = (ea.dir * ea.length, eb.dir * eb.length);
            let corners = [c.origin, c.origin + a, c.origin + b, c.origin + a + b];
            let cam = Camera::new(
                c.w_c,
                c.hint,
                c.origin + 0.5 * (a + b),
                0.5 * (a.length() + b.length()),
            );
            let (lo, hi) = cam.bounds(&corners);
            let window = stratified_2d(&mut rng, lo, hi, cells_2d(), |x, y| {
                value_of(qb0d(&medium, &plane, &cam.segment(x, y), |_, _, _| true))
            });
            let st = c.fog.sigma_t();
            let s0 = cam.depth(c.origin);
            let (sa, sb) = (a.dot(c.w_c), b.dot(c.w_c));
            let (ka, kb) = (ea.decay * ea.length, eb.decay * eb.length);
            let integral = de(
                |al| {
                    de(
                        |be| (-(st * (s0 + al * sa + be * sb) + ka * al + kb * be)).exp(),
                        0.0,
                        1.0,
                    )
                },
                0.0,
                1.0,
            );
            let s2 = c.fog.sigma_s * c.fog.sigma_s;
            let exact =
                s2 * c.fog.camera_phase(eb.dir, c.w_c) * PHI * ea.length * eb.length * integral;
            assert_identity(&label, window, exact);
        });
    }
}

/// Q-B1D. The segment at `(x, y)` gives `σ_s² f_p Φ / (2r |w_a × w_b|) ∫ T Tr ds` over
/// its chord through the prism `{p + α a + β b + h n̂ : |h| ≤ r}`, with `T` at the foot
/// point `(α, β)`. The window integral of a chord integral is the volume integral over
/// the prism, whose volume element is `|a × b| dα dβ dh = t_a t_b |w_a × w_b| dα dβ dh`:
/// `∫∫ qb1d dx dy = σ_s² f_p Φ t_a t_b / (2r) ∫∫∫_{−r}^{r} T(α, β) Tr(s(α, β, h)) dh dα dβ`.
/// With all visible, the control variate returns the analytic chord integral; one case
/// uses naive sampling with a random `u` per sample (still unbiased, so the same bound).
#[test]
fn qb1d_window_integral_equals_prism_integral() {
    let mut rng = Pcg64Mcg::new(0x0ab1_d001);
    let radii = [0.05, 0.1, 0.02, 0.05, 0.1];
    for (i, (label, c)) in plane_cases(&mut rng).into_iter().enumerate() {
        let r = radii[i];
        for sampling in [ChordSampling::ControlVariate, ChordSampling::Naive] {
            if sampling == ChordSampling::Naive && i != 1 {
                continue;
            }
            let label = format!("Q-B1D {label}, r={r}, {sampling:?}");
            with_medium!(c.fog, |medium| {
                let (ea, eb) = c.edges();
                let plane = PhotonPlane::new(c.origin, ea, eb, PHI).unwrap();
                let (a, b) = (ea.dir * ea.length, eb.dir * eb.length);
                let n = a.cross(b).normalize();
                let mut corners = Vec::new();
                for p in [c.origin, c.origin + a, c.origin + b, c.origin + a + b] {
                    corners.push(p + n * r);
                    corners.push(p - n * r);
                }
                let cam = Camera::new(
                    c.w_c,
                    c.hint,
                    c.origin + 0.5 * (a + b),
                    0.5 * (a.length() + b.length()) + r,
                );
                let (lo, hi) = cam.bounds(&corners);
                // The chord sample of naive sampling comes from a second stream; the
                // control variate is exact with all visible, whatever `u`.
                let mut chord_rng = Pcg64Mcg::new(0x0ab1_d0ff);
                let window = stratified_2d(&mut rng, lo, hi, cells_2d(), |x, y| {
                    let u = [u01(&mut chord_rng)];
                    value_of(qb1d(
                        &medium,
                        &plane,
                        &cam.segment(x, y),
                        r,
                        &u,
                        sampling,
                        |_, _, _| true,
                    ))
                });
                let st = c.fog.sigma_t();
                let s0 = cam.depth(c.origin);
                let (sa, sb, sn) = (a.dot(c.w_c), b.dot(c.w_c), n.dot(c.w_c));
                let (ka, kb) = (ea.decay * ea.length, eb.decay * eb.length);
                let integral = de(
                    |al| {
                        de(
                            |be| {
                                de(
                                    |h| {
                                        (-(st * (s0 + al * sa + be * sb + h * sn)
                                            + ka * al
                                            + kb * be))
                                            .exp()
                                    },
                                    -r,
                                    r,
                                )
                            },
                            0.0,
                            1.0,
                        )
                    },
                    0.0,
                    1.0,
                );
                let s2 = c.fog.sigma_s * c.fog.sigma_s;
                let exact = s2 * c.fog.camera_phase(eb.dir, c.w_c) * PHI * ea.length * eb.length
                    / (2.0 * r)
                    * integral;
                assert_identity(&label, window, exact);
            });
        }
    }
}

/// The volume cases shared by V-B and V-P0D.
#[derive(Clone, Copy, Debug)]
struct VolumeCase {
    fog: Fog,
    origin: DVec3,
    edges: [(DVec3, f64, bool); 3],
    w_c: DVec3,
    hint: DVec3,
}

impl VolumeCase {
    fn edges(&self) -> [Edge; 3] {
        let st = self.fog.sigma_t();
        self.edges.map(|(d, l, long)| edge(d, l, long, st))
    }

    fn corners(&self) -> Vec<DVec3> {
        let [a, b, d] = self.edges().map(|e| e.dir * e.length);
        let mut out = Vec::new();
        for i in 0..8 {
            let f = |bit: usize| ((i >> bit) & 1) as f64;
            out.push(self.origin + a * f(0) + b * f(1) + d * f(2));
        }
        out
    }

    /// `σ_s³ f_p(w_d·−w_c) Φ t_a t_b t_d ∫∫∫ Tr(s(α, β, γ)) T dα dβ dγ`, by nested
    /// quadrature, for the camera `cam`.
    fn primitive_integral(&self, cam: &Camera) -> f64 {
        let e = self.edges();
        let [a, b, d] = e.map(|e| e.dir * e.length);
        let st = self.fog.sigma_t();
        let s0 = cam.depth(self.origin);
        let (sa, sb, sd) = (a.dot(self.w_c), b.dot(self.w_c), d.dot(self.w_c));
        let k = e.map(|e| e.decay * e.length);
        let integral = de(
            |al| {
                de(
                    |be| {
                        de(
                            |ga| {
                                (-(st * (s0 + al * sa + be * sb + ga * sd)
                                    + k[0] * al
                                    + k[1] * be
                                    + k[2] * ga))
                                    .exp()
                            },
                            0.0,
                            1.0,
                        )
                    },
                    0.0,
                    1.0,
                )
            },
            0.0,
            1.0,
        );
        let s3 = self.fog.sigma_s.powi(3);
        let lengths = e[0].length * e[1].length * e[2].length;
        s3 * self.fog.camera_phase(e[2].dir, self.w_c) * PHI * lengths * integral
    }

    fn camera(&self) -> Camera {
        let corners = self.corners();
        let centre = corners.iter().copied().sum::<DVec3>() / 8.0;
        let radius = corners
            .iter()
            .map(|&p| (p - centre).length())
            .fold(0.0, f64::max);
        Camera::new(self.w_c, self.hint, centre, radius)
    }
}

fn volume_cases(rng: &mut Pcg64Mcg, with_flat: bool) -> Vec<(&'static str, VolumeCase)> {
    let origin = DVec3::new(-0.1, 0.3, 0.2);
    let mut cases = Vec::new();
    for (label, fog, long) in [
        ("short³, iso, σt=0.5", Fog::new(0.3, 0.2, None), [false; 3]),
        (
            "long a, HG 0.6, σt=10",
            Fog::new(7.0, 3.0, Some(0.6)),
            [true, false, false],
        ),
        (
            "long³, HG -0.4, σt=1e-3",
            Fog::new(6e-4, 4e-4, Some(-0.4)),
            [true; 3],
        ),
    ] {
        let w_a = unit(rng);
        let w_b = away_from(w_a, 0.5, rng);
        let w_d = not_within(w_a.cross(w_b).normalize(), 0.3, rng);
        cases.push((
            label,
            VolumeCase {
                fog,
                origin,
                edges: [
                    (w_a, 0.8, long[0]),
                    (w_b, 0.6, long[1]),
                    (w_d, 0.7, long[2]),
                ],
                w_c: unit(rng),
                hint: unit(rng),
            },
        ));
    }
    // A camera grazing the a–b face at 1e-3 rad.
    let w_a = unit(rng);
    let w_b = away_from(w_a, 0.6, rng);
    let n = w_a.cross(w_b).normalize();
    let w_d = (n + perpendicular(n, rng) * 0.5).normalize();
    cases.push((
        "camera 1e-3 rad from the a-b face, HG 0.8, σt=2",
        VolumeCase {
            fog: Fog::new(1.2, 0.8, Some(0.8)),
            origin,
            edges: [(w_a, 0.7, false), (w_b, 0.9, true), (w_d, 0.5, false)],
            w_c: tilt(perpendicular(n, rng), n, 1e-3),
            hint: unit(rng),
        },
    ));
    if with_flat {
        // d 1e-3 rad out of the a–b plane: |det| ≈ 1e-3 |w_a × w_b|.
        let w_a = unit(rng);
        let w_b = away_from(w_a, 0.6, rng);
        let n = w_a.cross(w_b).normalize();
        let w_d = tilt(perpendicular(n, rng), n, 1e-3);
        cases.push((
            "d 1e-3 rad out of the a-b plane, iso, σt=1",
            VolumeCase {
                fog: Fog::new(0.7, 0.3, None),
                origin,
                edges: [(w_a, 0.8, false), (w_b, 0.7, false), (w_d, 0.6, true)],
                w_c: away_from(n, 0.3, rng),
                hint: w_a,
            },
        ));
    }
    cases
}

/// V-B. The window integral of the chord integral is the volume integral over the
/// parallelepiped, volume element `|det[a, b, d]| dα dβ dγ = t_a t_b t_d |det| dα dβ dγ`:
/// `∫∫ vb dx dy = σ_s³ f_p(w_d·−w_c) Φ t_a t_b t_d ∫∫∫ Tr T dα dβ dγ`.
#[test]
fn vb_window_integral_equals_volume_integral() {
    let mut rng = Pcg64Mcg::new(0x0bb0_0001);
    for (label, c) in volume_cases(&mut rng, true) {
        let label = format!("V-B {label}");
        with_medium!(c.fog, |medium| {
            let [ea, eb, ed] = c.edges();
            let volume = PhotonVolume::new(c.origin, ea, eb, ed, PHI).unwrap();
            let cam = c.camera();
            let (lo, hi) = cam.bounds(&c.corners());
            let window = stratified_2d(&mut rng, lo, hi, cells_2d(), |x, y| {
                let seg = cam.segment(x, y);
                value_of(vb(
                    &medium,
                    &volume,
                    &seg,
                    &[0.5],
                    ChordSampling::ControlVariate,
                    |_, _, _| true,
                ))
            });
            assert_identity(&label, window, c.primitive_integral(&cam));
        });
    }
}

/// V-P0D with camera points: `vp0d` at `(s, Tr(s))` (the weight `Tr(s)/p(s)` for the
/// uniform `s` of the strata, whose `1/p` is in the cell volume) integrated over
/// `(x, y, s)` is the same volume integral as V-B's. The bounding box of a
/// parallelepiped in `(x, y, s)` is sparsely filled, so this test takes twice the cells
/// per side; the flat (`det ≈ 1e-3`) volume is left out, its box is a thousand times
/// its volume. (Sampling `s` proportionally to the integrand's decay along `w_c` was
/// tried and is worse: it squeezes the late chords into thin slivers of `τ`.)
#[test]
fn vp0d_window_integral_equals_volume_integral() {
    let mut rng = Pcg64Mcg::new(0x0bb0_0002);
    for (label, c) in volume_cases(&mut rng, false) {
        let label = format!("V-P0D {label}");
        with_medium!(c.fog, |medium| {
            let [ea, eb, ed] = c.edges();
            let volume = PhotonVolume::new(c.origin, ea, eb, ed, PHI).unwrap();
            let cam = c.camera();
            let (lo, hi) = cam.bounds(&c.corners());
            let st = c.fog.sigma_t();
            let window = stratified_3d(&mut rng, lo, hi, cells_3d(2), |x, y, s| {
                let seg = cam.segment(x, y);
                value_of(vp0d(
                    &medium,
                    &volume,
                    &seg,
                    (s, (-st * s).exp()),
                    |_, _, _| true,
                ))
            });
            assert_identity(&label, window, c.primitive_integral(&cam));
        });
    }
}

/// The point cases shared by P-B2D, P-B3D and P-P3D.
fn point_cases(rng: &mut Pcg64Mcg) -> Vec<(&'static str, Fog, DVec3, DVec3, f64)> {
    let mut out = Vec::new();
    for (label, fog, r) in [
        ("iso, σt=0.5, r=0.1", Fog::new(0.3, 0.2, None), 0.1),
        (
            "HG 0.9, σt=1e-3, r=0.3",
            Fog::new(6e-4, 4e-4, Some(0.9)),
            0.3,
        ),
        ("HG -0.6, σt=10, r=0.2", Fog::new(7.0, 3.0, Some(-0.6)), 0.2),
        ("HG 0.4, σt=3, r=0.05", Fog::new(2.0, 1.0, Some(0.4)), 0.05),
    ] {
        out.push((label, fog, unit(rng), unit(rng), r));
    }
    out
}

/// P-B2D. The segment at `(x, y)` has its foot point at the photon's own camera distance
/// `s_p` for every `(x, y)`, and `d` is the image-plane distance to the projected
/// photon, so `∫∫ pb2d dx dy = f_p σ_s/σ_t Φ Tr(s_p) ∫ K2 = f_p σ_s/σ_t Φ Tr(s_p)`.
#[test]
fn pb2d_window_integral_equals_point_weight() {
    let mut rng = Pcg64Mcg::new(0x0fb2_d001);
    for (label, fog, dir, w_c, r) in point_cases(&mut rng) {
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            let label = format!("P-B2D {label}, {kernel:?}");
            with_medium!(fog, |medium| {
                let p = DVec3::new(0.3, -0.1, 0.2);
                let photon = PhotonPoint::new(p, dir, PHI).unwrap();
                let cam = Camera::new(w_c, unit(&mut rng), p, r);
                let (lo, hi) =
                    cam.bounds(&[p + cam.t1 * r + cam.t2 * r, p - cam.t1 * r - cam.t2 * r]);
                let window = stratified_2d(&mut rng, lo, hi, cells_2d(), |x, y| {
                    value_of(pb2d(&medium, &photon, &cam.segment(x, y), kernel, r))
                });
                let exact = fog.camera_phase(dir, w_c)
                    * fog.albedo()
                    * PHI
                    * (-fog.sigma_t() * cam.depth(p)).exp();
                assert_identity(&label, window, exact);
            });
        }
    }
}

/// P-B3D. The window integral of the ball chord integral is the ball's volume integral:
/// `∫∫ pb3d dx dy = f_p σ_s/σ_t Φ (1/V_r) ∫_ball Tr = f_p σ_s/σ_t Φ (1/V_r)
/// ∫_{−r}^{r} π (r² − z²) e^{−σ_t (s_p + z)} dz` (slices of the ball along `w_c`).
#[test]
fn pb3d_window_integral_equals_ball_integral() {
    let mut rng = Pcg64Mcg::new(0x0fb3_d001);
    for (label, fog, dir, w_c, r) in point_cases(&mut rng) {
        let label = format!("P-B3D {label}");
        with_medium!(fog, |medium| {
            let p = DVec3::new(-0.2, 0.4, 0.1);
            let photon = PhotonPoint::new(p, dir, PHI).unwrap();
            let cam = Camera::new(w_c, unit(&mut rng), p, r);
            let (lo, hi) = cam.bounds(&[p + cam.t1 * r + cam.t2 * r, p - cam.t1 * r - cam.t2 * r]);
            let window = stratified_2d(&mut rng, lo, hi, cells_2d(), |x, y| {
                value_of(pb3d(&medium, &photon, &cam.segment(x, y), r))
            });
            let (st, sp) = (fog.sigma_t(), cam.depth(p));
            let ball = de(|z| PI * (r * r - z * z) * (-st * (sp + z)).exp(), -r, r);
            let exact = fog.camera_phase(dir, w_c) * fog.albedo() * PHI * ball
                / (4.0 / 3.0 * PI * r.powi(3));
            assert_identity(&label, window, exact);
        });
    }
}

/// The integral of the 3D kernel over the slice of its ball at height `z`, derived by
/// hand: box `3/(4πr³) · π(r² − z²)`; Epanechnikov
/// `15/(8πr³) ∫_0^{√(r²−z²)} (1 − (z² + ρ²)/r²) 2πρ dρ = 15/(8πr³) · π (r² − z²)² / (2r²)`.
fn kernel_slice(kernel: Kernel, r: f64, z: f64) -> f64 {
    let w = r * r - z * z;
    match kernel {
        Kernel::Box => 0.75 / (PI * r.powi(3)) * PI * w,
        Kernel::Epanechnikov => 1.875 / (PI * r.powi(3)) * PI * w * w / (2.0 * r * r),
    }
}

/// The hand-derived slices integrate to 1 (`∫ (r² − z²) = 4r³/3`,
/// `∫ (r² − z²)² = 16 r⁵/15`), by quadrature.
#[test]
fn kernel_slices_integrate_to_one() {
    for kernel in [Kernel::Box, Kernel::Epanechnikov] {
        for r in [0.05, 0.3, 2.0] {
            let q = de(|z| kernel_slice(kernel, r, z), -r, r);
            assert!(
                (q - 1.0).abs() <= CONSISTENCY_REFERENCE_REL,
                "{kernel:?} r={r}: {q}"
            );
        }
    }
}

/// P-P3D with camera points: `pp3d` at `(s, Tr(s))` (the weight `Tr(s)/p(s)` for the
/// uniform `s` of the strata, whose `1/p` is in the cell volume) integrated over
/// `(x, y, s)` is
/// `f_p σ_s/σ_t Φ ∫ K3(|x − p|) Tr(s(x)) d³x
///  = f_p σ_s/σ_t Φ ∫_{−r}^{r} slice_K(z) e^{−σ_t (s_p + z)} dz`.
#[test]
fn pp3d_camera_volume_integral_equals_kernel_integral() {
    let mut rng = Pcg64Mcg::new(0x0ff3_d001);
    for (label, fog, dir, w_c, r) in point_cases(&mut rng) {
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            let label = format!("P-P3D {label}, {kernel:?}");
            with_medium!(fog, |medium| {
                let p = DVec3::new(0.1, 0.1, -0.4);
                let photon = PhotonPoint::new(p, dir, PHI).unwrap();
                let cam = Camera::new(w_c, unit(&mut rng), p, r);
                let diag = (cam.t1 + cam.t2 + cam.w) * r;
                let (lo, hi) = cam.bounds(&[p + diag, p - diag]);
                let st = fog.sigma_t();
                let window = stratified_3d(&mut rng, lo, hi, cells_3d(1), |x, y, s| {
                    let seg = cam.segment(x, y);
                    value_of(pp3d(
                        &medium,
                        &photon,
                        &seg,
                        (s, (-st * s).exp()),
                        kernel,
                        r,
                    ))
                });
                let sp = cam.depth(p);
                let ball = de(
                    |z| kernel_slice(kernel, r, z) * (-st * (sp + z)).exp(),
                    -r,
                    r,
                );
                let exact = fog.camera_phase(dir, w_c) * fog.albedo() * PHI * ball;
                assert_identity(&label, window, exact);
            });
        }
    }
}

// ---------------------------------------------------------------------------------------
// 2. Convergence as r → 0
// ---------------------------------------------------------------------------------------

/// Radii `r0 · 2^{−k}`, six of them (nine when heavy).
fn radii(r0: f64) -> Vec<f64> {
    let count = if heavy() { 9 } else { 6 };
    (0..count).map(|k| r0 * 0.5f64.powi(k)).collect()
}

/// Least-squares slope of `ln |bias|` against `ln r`.
fn fitted_order(radii: &[f64], bias: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = radii
        .iter()
        .zip(bias)
        .map(|(r, b)| (r.ln(), b.abs().ln()))
        .collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// Asserts the fitted order, that the bias keeps one sign, and (when given) that the
/// bias at the smallest radius matches the hand-derived leading term.
fn assert_order(label: &str, radii: &[f64], bias: &[f64], predicted: f64, leading: Option<&[f64]>) {
    let order = fitted_order(radii, bias);
    eprintln!("{label}: fitted order {order:.4} (predicted {predicted})");
    for (k, (r, b)) in radii.iter().zip(bias).enumerate() {
        match leading {
            Some(l) => eprintln!(
                "    r {r:<10.4e} bias {b:<12.5e} bias/leading term {:.6}",
                b / l[k]
            ),
            None => eprintln!("    r {r:<10.4e} bias {b:<12.5e}"),
        }
    }
    assert!(
        bias.iter()
            .all(|b| b.is_finite() && *b != 0.0 && b.signum() == bias[0].signum()),
        "{label}: bias changes sign or vanishes: {bias:?}"
    );
    assert!(
        (order - predicted).abs() <= CONSISTENCY_ORDER_MARGIN,
        "{label}: fitted order {order} vs predicted {predicted} (radii {radii:?}, bias {bias:?})"
    );
    if let Some(lead) = leading {
        let k = radii.len() - 1;
        let ratio = bias[k] / lead[k];
        assert!(
            (ratio - 1.0).abs() <= CONSISTENCY_LEADING_COEFF_REL,
            "{label}: bias {} at r = {} vs leading term {} (ratio {ratio})",
            bias[k],
            radii[k],
            lead[k]
        );
    }
}

/// The per-axis second moment `μ₂ = ∫ x_1² K_n(x) dx` of a kernel in `dim` dimensions,
/// by hand: box `r²/3, r²/4, r²/5`; Epanechnikov `r²/5, r²/6, r²/7` (e.g. 3D box:
/// `3/(4πr³) · 4π r⁵/15`).
fn second_moment(kernel: Kernel, dim: u32, r: f64) -> f64 {
    let base = match kernel {
        Kernel::Box => 2.0,
        Kernel::Epanechnikov => 4.0,
    };
    r * r / (base + dim as f64)
}

/// A smooth photon density `ρ(x) = exp(−½ zᵀ A z)`, `z = x − m`, `A` symmetric positive
/// definite, with its Hessian `H = ρ (A z zᵀ A − A)` by hand.
struct Gaussian3 {
    m: DVec3,
    /// Rows of `A`.
    a: [DVec3; 3],
}

impl Gaussian3 {
    /// `A = Rᵀ diag(λ) R` for the random rotation whose rows are an orthonormal frame.
    fn new(m: DVec3, lambda: [f64; 3], rng: &mut Pcg64Mcg) -> Self {
        let e0 = unit(rng);
        let e1 = perpendicular(e0, rng);
        let e2 = e0.cross(e1);
        let frame = [e0, e1, e2];
        let col = |j: usize| DVec3::new(frame[0][j], frame[1][j], frame[2][j]);
        let mut a = [DVec3::ZERO; 3];
        for (i, row) in a.iter_mut().enumerate() {
            // A_ij = Σ_k λ_k e_k,i e_k,j
            let ci = col(i);
            *row = DVec3::new(
                (0..3).map(|k| lambda[k] * ci[k] * col(0)[k]).sum(),
                (0..3).map(|k| lambda[k] * ci[k] * col(1)[k]).sum(),
                (0..3).map(|k| lambda[k] * ci[k] * col(2)[k]).sum(),
            );
        }
        Self { m, a }
    }

    fn apply(&self, z: DVec3) -> DVec3 {
        DVec3::new(self.a[0].dot(z), self.a[1].dot(z), self.a[2].dot(z))
    }

    fn density(&self, x: DVec3) -> f64 {
        let z = x - self.m;
        (-0.5 * z.dot(self.apply(z))).exp()
    }

    /// `vᵀ H v = ρ ((vᵀ A z)² − vᵀ A v)`.
    fn second_derivative(&self, x: DVec3, v: DVec3) -> f64 {
        let z = x - self.m;
        let az = self.apply(z);
        self.density(x) * (v.dot(az).powi(2) - v.dot(self.apply(v)))
    }
}

/// Three orthonormal vectors with `w` the third.
fn frame_of(w: DVec3) -> (DVec3, DVec3) {
    let helper = if w.x.abs() < 0.6 { DVec3::X } else { DVec3::Y };
    let t1 = (helper - w * helper.dot(w)).normalize();
    (t1, w.cross(t1))
}

/// P-P3D at a camera point `y` over photons of the smooth density `ρ`: the expectation
/// `E_r = ∫ ρ(x) pp3d(x) d³x` by Gauss–Legendre in spherical coordinates around `y`
/// (`ρ'` on `[0, r]`, `cos θ` on `[−1, 1]`, trapezoid in `φ`: the kernel's support is a
/// coordinate box, so the rule is spectrally accurate), against the unblurred
/// `f_p σ_s/σ_t ρ(y)`. Second-order kernels: `E_r/E_0 − 1 = (μ₂/2) ∇²ρ/ρ + O(r⁴)`.
#[test]
fn pp3d_bias_is_second_order() {
    let mut rng = Pcg64Mcg::new(0x0c03_0001);
    let fog = Fog::new(0.4, 0.1, Some(0.3));
    let density = Gaussian3::new(DVec3::new(0.1, -0.2, 0.3), [1.0, 2.5, 0.6], &mut rng);
    // A camera point where the Laplacian is far from zero.
    let y = density.m + DVec3::new(0.5, 0.6, -0.4);
    let w_c = unit(&mut rng);
    let w_p = unit(&mut rng);
    let seg = Segment::new(y - w_c, w_c, 0.0, 2.0).unwrap();
    let laplacian: f64 = [DVec3::X, DVec3::Y, DVec3::Z]
        .iter()
        .map(|&v| density.second_derivative(y, v))
        .sum();
    let exact = fog.camera_phase(w_p, w_c) * fog.albedo() * density.density(y);
    assert!(
        laplacian.abs() > 0.5 * density.density(y),
        "pick y with ∇²ρ ≠ 0"
    );
    let (rule_r, rule_mu) = (gauss_legendre(16), gauss_legendre(16));
    let n_phi = 24;
    let medium = Medium::new(
        fog.sigma_s,
        fog.sigma_a,
        HenyeyGreenstein::new(0.3).unwrap(),
    )
    .unwrap();
    for kernel in [Kernel::Box, Kernel::Epanechnikov] {
        let rs = radii(0.08);
        let mut bias = Vec::new();
        let mut leading = Vec::new();
        for &r in &rs {
            let mut e_r = 0.0;
            for &(rho, w_rho) in &gl_nodes(&rule_r, 0.0, r, 1) {
                for &(mu, w_mu) in &rule_mu {
                    let sin = (1.0 - mu * mu).sqrt();
                    for k in 0..n_phi {
                        let phi = 2.0 * PI * k as f64 / n_phi as f64;
                        let x = y + DVec3::new(sin * phi.cos(), sin * phi.sin(), mu) * rho;
                        let photon = PhotonPoint::new(x, w_p, 1.0).unwrap();
                        let c = value_of(pp3d(&medium, &photon, &seg, (1.0, 1.0), kernel, r));
                        e_r += w_rho
                            * rho
                            * rho
                            * w_mu
                            * (2.0 * PI / n_phi as f64)
                            * density.density(x)
                            * c;
                    }
                }
            }
            bias.push(e_r / exact - 1.0);
            leading.push(0.5 * second_moment(kernel, 3, r) * laplacian / density.density(y));
        }
        assert_order(
            &format!("P-P3D {kernel:?}"),
            &rs,
            &bias,
            2.0,
            Some(&leading),
        );
    }
}

/// P-B2D along a ray through the smooth density: `E_r = ∫ ds ∫_disc ρ pb2d` by
/// composite Gauss–Legendre in `s` and Gauss–Legendre × trapezoid on the disc of radius
/// `r` around the ray, against the exact beam radiance estimate
/// `f_p σ_s/σ_t ∫ ρ(y(s)) Tr(s) ds` on the same `s` nodes. Leading bias
/// `f_p σ_s/σ_t (μ₂/2) ∫ Δ_⊥ρ Tr ds`, `Δ_⊥` the Laplacian across the ray.
#[test]
fn pb2d_bias_is_second_order() {
    let mut rng = Pcg64Mcg::new(0x0c03_0002);
    let fog = Fog::new(0.3, 0.2, None);
    let st = fog.sigma_t();
    let density = Gaussian3::new(DVec3::new(-0.2, 0.1, 0.4), [2.0, 5.0, 3.0], &mut rng);
    let w_c = unit(&mut rng);
    let (t1, t2) = frame_of(w_c);
    let w_p = unit(&mut rng);
    let origin = density.m + t1 * 0.35 - t2 * 0.2 - w_c * 6.0;
    let seg = Segment::new(origin, w_c, 0.0, 12.0).unwrap();
    let s_nodes = gl_nodes(&gauss_legendre(12), 0.0, 12.0, 48);
    let rule_r = gauss_legendre(10);
    let n_phi = 16;
    let scale = fog.camera_phase(w_p, w_c) * fog.albedo();
    let exact: f64 = s_nodes
        .iter()
        .map(|&(s, w)| w * (-st * s).exp() * density.density(seg.at(s)))
        .sum::<f64>()
        * scale;
    let transverse: f64 = s_nodes
        .iter()
        .map(|&(s, w)| {
            let y = seg.at(s);
            w * (-st * s).exp()
                * (density.second_derivative(y, t1) + density.second_derivative(y, t2))
        })
        .sum::<f64>()
        * scale;
    let medium = Medium::new(fog.sigma_s, fog.sigma_a, Isotropic).unwrap();
    for kernel in [Kernel::Box, Kernel::Epanechnikov] {
        let rs = radii(0.08);
        let mut bias = Vec::new();
        let mut leading = Vec::new();
        for &r in &rs {
            let mut e_r = 0.0;
            for &(s, w_s) in &s_nodes {
                let y = seg.at(s);
                for &(rho, w_rho) in &gl_nodes(&rule_r, 0.0, r, 1) {
                    for k in 0..n_phi {
                        let phi = 2.0 * PI * k as f64 / n_phi as f64;
                        let x = y + (t1 * phi.cos() + t2 * phi.sin()) * rho;
                        let photon = PhotonPoint::new(x, w_p, 1.0).unwrap();
                        let c = value_of(pb2d(&medium, &photon, &seg, kernel, r));
                        e_r +=
                            w_s * w_rho * rho * (2.0 * PI / n_phi as f64) * density.density(x) * c;
                    }
                }
            }
            bias.push(e_r / exact - 1.0);
            leading.push(0.5 * second_moment(kernel, 2, r) * transverse / exact);
        }
        assert_order(
            &format!("P-B2D {kernel:?}"),
            &rs,
            &bias,
            2.0,
            Some(&leading),
        );
    }
}

/// B-B1D along a ray through a smooth family of parallel beams: beams along `w_b` from
/// the plane through `P0` perpendicular to it, origins `P0 + u e1 + v e2` with density
/// `q(u, v) = exp(−½ zᵀ B z)`, long (`Tr` along the beam). Their fluence at `y` is
/// `q(u(y), v(y)) e^{−σ_t t(y)}`, so the exact ray integral is
/// `σ_s f_p ∫ q Tr e^{−σ_t t} ds`. The expectation `E_r = ∫∫ q bb1d du dv` is taken in
/// coordinates `(s, d)`: the beam through `y(s) + d n̂` meets the ray closest at `s`,
/// distance `|d|`; `du dv = |J| ds dd` with `J` the 2×2 determinant of the partial
/// derivatives of `(u, v)`, computed here. Leading bias `σ_s f_p (μ₂/2) ∫ ∂²q/∂d² Tr
/// e^{−σ_t t} ds`.
#[test]
fn bb1d_bias_is_second_order() {
    let mut rng = Pcg64Mcg::new(0x0c03_0003);
    let fog = Fog::new(0.4, 0.2, Some(-0.4));
    let st = fog.sigma_t();
    let w_b = unit(&mut rng);
    let (e1, e2) = frame_of(w_b);
    let m = DVec3::new(0.3, 0.2, -0.1);
    let p0 = m - w_b * 8.0;
    let (bm, centre) = ([[3.0, 0.8], [0.8, 1.5]], [0.2, -0.1]);
    let q = |u: f64, v: f64| {
        let z = [u - centre[0], v - centre[1]];
        (-0.5
            * (z[0] * (bm[0][0] * z[0] + bm[0][1] * z[1])
                + z[1] * (bm[1][0] * z[0] + bm[1][1] * z[1])))
            .exp()
    };
    let w_c = away_from(w_b, 0.6, &mut rng);
    let n = w_c.cross(w_b).normalize();
    let origin = m + n * 0.1 - w_c * 6.0;
    let seg = Segment::new(origin, w_c, 0.0, 12.0).unwrap();
    let uv = |x: DVec3| ((x - p0).dot(e1), (x - p0).dot(e2));
    let t_of = |x: DVec3| (x - p0).dot(w_b);
    // ∂(u, v)/∂s and ∂(u, v)/∂d of the beam origin y(s) + d n̂ − t w_b.
    let ds = w_c - w_b * w_c.dot(w_b);
    let jac = (ds.dot(e1) * n.dot(e2) - ds.dot(e2) * n.dot(e1)).abs();
    let mvec = [n.dot(e1), n.dot(e2)];
    let s_nodes = gl_nodes(&gauss_legendre(12), 0.0, 12.0, 48);
    let scale = fog.sigma_s * fog.camera_phase(w_b, w_c);
    let (mut exact, mut curvature) = (0.0, 0.0);
    for &(s, w) in &s_nodes {
        let y = seg.at(s);
        let (u, v) = uv(y);
        let z = [u - centre[0], v - centre[1]];
        let bz = [
            bm[0][0] * z[0] + bm[0][1] * z[1],
            bm[1][0] * z[0] + bm[1][1] * z[1],
        ];
        let mbz = mvec[0] * bz[0] + mvec[1] * bz[1];
        let mbm = mvec[0] * (bm[0][0] * mvec[0] + bm[0][1] * mvec[1])
            + mvec[1] * (bm[1][0] * mvec[0] + bm[1][1] * mvec[1]);
        let weight = w * (-st * s).exp() * (-st * t_of(y)).exp();
        exact += weight * q(u, v);
        curvature += weight * q(u, v) * (mbz * mbz - mbm);
    }
    exact *= scale;
    curvature *= scale;
    let medium = Medium::new(
        fog.sigma_s,
        fog.sigma_a,
        HenyeyGreenstein::new(-0.4).unwrap(),
    )
    .unwrap();
    let rule_d = gauss_legendre(12);
    for kernel in [Kernel::Box, Kernel::Epanechnikov] {
        let rs = radii(0.08);
        let mut bias = Vec::new();
        let mut leading = Vec::new();
        for &r in &rs {
            let mut e_r = 0.0;
            for &(s, w_s) in &s_nodes {
                for &(d, w_d) in &gl_nodes(&rule_d, -r, r, 1) {
                    let x = seg.at(s) + n * d;
                    let xb = x - w_b * t_of(x);
                    let (u, v) = uv(xb);
                    let beam = PhotonBeam::new(xb, Edge::long(w_b, 16.0, st), 1.0).unwrap();
                    let c = value_of(bb1d(&medium, &beam, &seg, kernel, r));
                    e_r += w_s * w_d * jac * q(u, v) * c;
                }
            }
            bias.push(e_r / exact - 1.0);
            leading.push(0.5 * second_moment(kernel, 1, r) * curvature / exact);
        }
        assert_order(
            &format!("B-B1D {kernel:?}"),
            &rs,
            &bias,
            2.0,
            Some(&leading),
        );
    }
}

/// A plane for the Q-B1D → Q-B0D checks, with a camera direction well away from it.
fn convergence_plane(rng: &mut Pcg64Mcg, st: f64) -> (PhotonPlane, DVec3) {
    let w_a = unit(rng);
    let w_b = perpendicular(w_a, rng);
    let normal = w_a.cross(w_b);
    let w_c = tilt(normal, perpendicular(normal, rng), 0.6);
    let plane = PhotonPlane::new(
        DVec3::new(0.1, 0.2, 0.3),
        Edge::long(w_a, 1.0, st),
        Edge::short(w_b, 0.8),
        PHI,
    )
    .unwrap();
    (plane, w_c)
}

/// Q-B1D → Q-B0D for a ray crossing the plane's interior. Away from the edges the chord
/// is the full slab chord `s_0 ± r/|c|`, `c = w_c · n̂`, and the integrand is
/// `e^{−E(s)}` with `E` affine of slope `κ = σ_t + k_a t_a dα/ds + k_b t_b dβ/ds`, so by
/// hand `qb1d / qb0d = sinh(x)/x`, `x = κ r/|c|`: the bias is `x²/6 + O(r⁴)`, order 2.
/// `dα/ds`, `dβ/ds` come from Cramer's rule on `[a b n̂]`. Checked both ways: the ratio
/// against `sinh(x)/x` at every radius (to the rounding of the chord's ends, which is
/// `~ε s` each at the hit distance `s`, so relative `~ε s |c| / (2r)` in Q-B1D), and
/// the fitted order.
#[test]
fn qb1d_interior_bias_is_second_order() {
    let mut rng = Pcg64Mcg::new(0x0c03_0004);
    let fog = Fog::new(0.9, 0.6, Some(0.5));
    let st = fog.sigma_t();
    let (plane, w_c) = convergence_plane(&mut rng, st);
    let medium = Medium::new(
        fog.sigma_s,
        fog.sigma_a,
        HenyeyGreenstein::new(0.5).unwrap(),
    )
    .unwrap();
    let (ea, eb) = (plane.edge_a(), plane.edge_b());
    let (a, b) = (ea.dir * ea.length, eb.dir * eb.length);
    let n = a.cross(b).normalize();
    let det = |x: DVec3, y: DVec3, z: DVec3| x.dot(y.cross(z));
    let d = det(a, b, n);
    let (dalpha, dbeta) = (det(w_c, b, n) / d, det(a, w_c, n) / d);
    let kappa = st + ea.decay * ea.length * dalpha + eb.decay * eb.length * dbeta;
    let c = w_c.dot(n).abs();
    let hit = DVec3::new(0.1, 0.2, 0.3) + a * 0.45 + b * 0.55;
    let seg = Segment::new(hit - w_c * 1.5, w_c, 0.0, 3.0).unwrap();
    let q0 = value_of(qb0d(&medium, &plane, &seg, |_, _, _| true));
    // Six radii in either mode: the bias is known exactly, and below r ≈ 5e-4 the
    // chord's rounding (∝ 1/r) would swamp the bias (∝ r²).
    let rs: Vec<f64> = (0..6).map(|k| 0.02 * 0.5f64.powi(k)).collect();
    let mut bias = Vec::new();
    let mut leading = Vec::new();
    for &r in &rs {
        let q1 = qb1d(
            &medium,
            &plane,
            &seg,
            r,
            &[0.5],
            ChordSampling::ControlVariate,
            |_, _, _| true,
        )
        .unwrap();
        // Interior: the chord is the full slab chord 2r/|c| (not clipped by a side
        // face), up to the rounding of its ends at the hit distance 1.5.
        let full = 2.0 * r / c;
        let rounding = CONSISTENCY_QB1D_CHORD_ULPS * f64::EPSILON * 1.5;
        assert!(
            ((q1.chord.s_plus - q1.chord.s_minus) - full).abs() <= rounding,
            "r = {r}: chord {:?} is not the full slab chord {full}",
            q1.chord
        );
        let b = q1.value / q0 - 1.0;
        let x = kappa * r / c;
        // sinh(x)/x − 1 = x²/6 + x⁴/120 + x⁶/5040 + …, summed to x⁸ (x ≤ 0.1 here).
        let x2 = x * x;
        let exact = x2 / 6.0 * (1.0 + x2 / 20.0 * (1.0 + x2 / 42.0 * (1.0 + x2 / 72.0)));
        // The chord length's rounding is relative `rounding / full` in qb1d.
        assert!(
            (b - exact).abs() <= rounding / full,
            "r = {r}: qb1d/qb0d − 1 = {b:e} vs sinh(x)/x − 1 = {exact:e} (x = {x:e})"
        );
        bias.push(b);
        leading.push(x2 / 6.0);
    }
    assert_order("Q-B1D interior ray", &rs, &bias, 2.0, Some(&leading));
}

/// Q-B1D → Q-B0D across an edge. Along a transect of the image plane that crosses a
/// projected edge of the plane at right angles (orthographic camera), `qb1d` differs
/// from `qb0d` by O(1) in a band of width O(r) around the edge (there the slab chord is
/// clipped by the side face, or passes beside the edge where `qb0d` is 0), and by
/// `O(r²)` elsewhere: the L1 distance `∫ |qb1d − qb0d| dℓ` along the transect is O(r),
/// order 1. (The signed window integral is O(r²): the slab is symmetric in `h`, so the
/// first-order shifts of the footprint cancel; pointwise near an edge there is no rate,
/// the bias is O(1) until `r` is smaller than the distance to the edge.) The midpoint
/// rule on each side of the edge, whose crossing is a cell boundary, sees only kinks:
/// its error is O(h²).
#[test]
fn qb1d_edge_band_l1_is_first_order() {
    let mut rng = Pcg64Mcg::new(0x0c03_0005);
    let fog = Fog::new(0.3, 0.2, None);
    let st = fog.sigma_t();
    let (plane, w_c) = convergence_plane(&mut rng, st);
    let medium = Medium::new(fog.sigma_s, fog.sigma_a, Isotropic).unwrap();
    let (ea, eb) = (plane.edge_a(), plane.edge_b());
    let (a, b) = (ea.dir * ea.length, eb.dir * eb.length);
    let p0 = DVec3::new(0.1, 0.2, 0.3);
    let cam = Camera::new(w_c, a, p0 + 0.5 * (a + b), 1.0);
    // Image coordinates: t1 along the projected edge a; the transect runs along t2
    // through the projection of the middle of edge a, outward (away from b).
    let mid = cam.coords(p0 + a * 0.5);
    let outward = if b.dot(cam.t2) > 0.0 { -1.0 } else { 1.0 };
    let half_len = 0.25;
    // The transect, and the O(r) band, must stay clear of the other three edges.
    let beta_end = 1.2 * half_len / b.dot(cam.t2).abs();
    let alpha_shift = beta_end * b.dot(cam.t1) / a.dot(cam.t1);
    assert!(
        beta_end < 0.9 && alpha_shift.abs() < 0.4,
        "transect too close to another edge: β {beta_end}, α shift {alpha_shift}"
    );
    let n_side = if heavy() { 80_000 } else { 20_000 };
    let h = half_len / n_side as f64;
    let rs = radii(0.02);
    let mut l1 = Vec::new();
    for &r in &rs {
        let mut sum = 0.0;
        for i in 0..2 * n_side {
            let ell = -half_len + (i as f64 + 0.5) * h;
            let seg = cam.segment(mid[0], mid[1] + outward * ell);
            let v0 = value_of(qb0d(&medium, &plane, &seg, |_, _, _| true));
            let v1 = value_of(qb1d(
                &medium,
                &plane,
                &seg,
                r,
                &[0.5],
                ChordSampling::ControlVariate,
                |_, _, _| true,
            ));
            sum += (v1 - v0).abs() * h;
        }
        l1.push(sum);
    }
    assert_order("Q-B1D L1 across an edge", &rs, &l1, 1.0, None);
}

/// P-B3D of a ball of radius 1e6 behind an optical depth of 705, where `K₃ ∫` alone
/// (≈ 2.4e-19 · 6.6e-307) underflows to 0 but the value, with a photon weight of 1e30,
/// is about 6e-297. Route: a segment along `+x` through the ball's centre at
/// `x = 705 + r` in a medium of `σ_t = 1`, so the chord is `[705, 705 + 2r]` and
/// `∫ Tr = e^{−705} (1 − e^{−2r})`; the value is formed as the exponential of the sum
/// of its factors' logarithms, `ln(3/4π) − 3 ln r − 705 + ln(σ_s/σ_t) − ln 4π + ln Φ`.
///
/// And the opposite corner, a documented `None`: a ball of radius 1e9 in a medium of
/// `σ_t = 1e-12` under a photon weight of 1e303, where `f_p σ_s/σ_t Φ ∫` (≈ 1e311)
/// overflows although the value (≈ 2e283) would not; with a weight of 1e297 the same
/// ball keeps its value. Route: `∫ Tr` over the chord `[d, d + 2r]` is
/// `e^{−σ_t d}(1 − e^{−2σ_t r})/σ_t`, `1 − e^{−y}` by `−expm1(−y)` (std), and the value
/// from the sum of the logarithms.
#[test]
fn pb3d_keeps_values_whose_partial_products_leave_the_range() {
    let fog = Medium::new(0.5, 0.5, Isotropic).unwrap();
    let (r, depth, weight) = (1e6, 705.0, 1e30);
    let photon = PhotonPoint::new(DVec3::new(depth + r, 0.0, 0.0), DVec3::Y, weight).unwrap();
    let seg = Segment::new(DVec3::ZERO, DVec3::X, 0.0, 4.0 * r).unwrap();
    let got = pb3d(&fog, &photon, &seg, r).expect("the segment crosses the ball");
    let ln_want =
        (0.75 / PI).ln() - 3.0 * r.ln() - depth + fog.albedo().ln() - (4.0 * PI).ln() + weight.ln();
    let want = ln_want.exp();
    assert!(want > 1e-300, "the value is normal: {want:e}");
    assert!(
        (got.value - want).abs() <= 1e-12 * want,
        "pb3d {:e}, expected {want:e}",
        got.value
    );

    let thin = Medium::new(0.5e-12, 0.5e-12, Isotropic).unwrap();
    let (r, depth) = (1e9, 1.0);
    let seg = Segment::new(DVec3::ZERO, DVec3::X, 0.0, 4.0 * r).unwrap();
    let sigma_t = thin.sigma_t();
    let integral = (-sigma_t * depth).exp() * -(-2.0 * sigma_t * r).exp_m1() / sigma_t;
    for weight in [1e303, 1e297] {
        let photon = PhotonPoint::new(DVec3::new(depth + r, 0.0, 0.0), DVec3::Y, weight).unwrap();
        let got = pb3d(&thin, &photon, &seg, r);
        let scattered = thin.albedo() / (4.0 * PI) * weight;
        if scattered * integral == f64::INFINITY {
            assert!(got.is_none(), "weight {weight:e}: {got:?}");
            continue;
        }
        let got = got.unwrap_or_else(|| panic!("weight {weight:e}: a finite value refused"));
        let ln_want = (0.75 / PI).ln() - 3.0 * r.ln() + integral.ln() + thin.albedo().ln()
            - (4.0 * PI).ln()
            + weight.ln();
        let want = ln_want.exp();
        assert!(
            (got.value - want).abs() <= 1e-12 * want,
            "weight {weight:e}: pb3d {:e}, expected {want:e}",
            got.value
        );
    }
}

/// `vp0d` and `pp3d` refuse an infinite camera weight, as their docs say (non-finite →
/// `None`), also where the value would otherwise be 0: `vp0d` at an occluded point
/// returned `Some` with value 0 for `+∞`, since its guard tested only `weight ≥ 0`.
/// Weight 1 at the same camera point gives `Some`, so the refusal is the weight's.
#[test]
fn camera_weight_infinite_is_refused() {
    let fog = Medium::new(0.5, 0.5, Isotropic).unwrap();
    let volume = PhotonVolume::new(
        DVec3::ZERO,
        Edge::short(DVec3::X, 1.0),
        Edge::short(DVec3::Y, 1.0),
        Edge::short(DVec3::Z, 1.0),
        1.0,
    )
    .unwrap();
    // Along +z through the volume's centre (0.5, 0.5, 0.5), reached at s = 1.5.
    let seg = Segment::new(DVec3::new(0.5, 0.5, -1.0), DVec3::Z, 0.0, 3.0).unwrap();
    let s = 1.5;
    let photon = PhotonPoint::new(seg.at(s), DVec3::X, 1.0).unwrap();
    let occluded = |_: DVec3, _: DVec3, _: f64| false;
    assert!(vp0d(&fog, &volume, &seg, (s, f64::INFINITY), occluded).is_none());
    assert!(pp3d(&fog, &photon, &seg, (s, f64::INFINITY), Kernel::Box, 0.1).is_none());
    let hidden = vp0d(&fog, &volume, &seg, (s, 1.0), occluded).expect("inside the volume");
    assert_eq!(hidden.value, 0.0);
    let seen = pp3d(&fog, &photon, &seg, (s, 1.0), Kernel::Box, 0.1).expect("inside the kernel");
    assert!(seen.value > 0.0);
}

/// The Jacobians and edges of primitives with edges near the ends of the accepted
/// range (1e-150 and 1e150), and the refusal of edges whose squares leave the normal
/// range (1e-160, 1e160), where the queries' lengths `√(v·v)` would be wrong (a 1e-160
/// edge gave the volume Jacobian 6e-6 off, a 1e-163 one ∞ and `vp0d` 0). Route: the
/// Jacobian `|det[w_a, w_b, w_d]|` does not depend on the edges' lengths, so at every
/// scale it must equal glam's determinant of the unit directions, and each edge's
/// length is the one given (both to a few ulp).
#[test]
fn jacobians_and_edges_hold_at_extreme_edge_scales() {
    let (wa, wb, wd) = (
        DVec3::new(0.6, 0.8, 0.0),
        DVec3::new(-0.28, 0.96, 0.0),
        DVec3::new(0.0, 0.6, 0.8),
    );
    let volume = |[la, lb, ld]: [f64; 3]| {
        PhotonVolume::new(
            DVec3::new(0.1, -0.2, 0.3),
            Edge::short(wa, la),
            Edge::short(wb, lb),
            Edge::short(wd, ld),
            1.0,
        )
    };
    let plane = |la: f64, lb: f64| {
        PhotonPlane::new(DVec3::ZERO, Edge::short(wa, la), Edge::short(wb, lb), 1.0)
    };
    let unit = glam::DMat3::from_cols(wa, wb, wd).determinant().abs();
    let close = |got: f64, want: f64| (got - want).abs() <= 8.0 * f64::EPSILON * want;
    for scale in [1e-150_f64, 1e150] {
        for lengths in [
            [scale, 1.0, 1.0],
            [1.0, scale, 1.0],
            [1.0, 1.0, scale],
            [scale, scale, 1.0],
        ] {
            let v = volume(lengths).unwrap_or_else(|| panic!("a volume of edges {lengths:?}"));
            let j = v.jacobian();
            assert!(close(j, unit), "{lengths:?}: jacobian {j:e}, unit {unit:e}");
            for (edge, want) in v.edges().iter().zip(lengths) {
                assert!(close(edge.length, want), "{lengths:?}: edge {edge:?}");
            }
        }
        let p = plane(scale, 1.0).expect("a plane");
        let (a, b) = (p.edge_a(), p.edge_b());
        assert!(
            close(a.length, scale) && close(b.length, 1.0),
            "{a:?} {b:?}"
        );
        assert!((a.dir - wa).length() <= 4.0 * f64::EPSILON, "{a:?}");
    }
    for scale in [1e-160_f64, 1e-163, 1e160] {
        assert!(
            plane(scale, 1.0).is_none() && plane(1.0, scale).is_none(),
            "plane {scale:e}"
        );
        for i in 0..3 {
            let mut lengths = [1.0; 3];
            lengths[i] = scale;
            assert!(volume(lengths).is_none(), "volume {lengths:?}");
        }
    }
}
