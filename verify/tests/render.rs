//! The renderer on small images: the estimators against each other and against a
//! closed form, determinism across thread counts, and the messages of bad inputs.
//!
//! 1. **Unbiased estimators against `pt`**: the statistic of a pass is the image mean
//!    of the volume component of one medium-scattering order; `K` independent passes
//!    give a mean and standard error; `qb0d` (orders 2, 3), `vb` and `vp0d` (order 3;
//!    their order 2 is `qb0d`'s, bit for bit) must agree with the path tracer within
//!    `5 √(se_a² + se_b²)`, on `cornell-fog` and `infinite-point` with the fog kept
//!    away from the light (why: `pt` has infinite variance otherwise, see the
//!    section). Order 1 is carried by blurred beams in all three (see 2). Deliberately
//!    wrong variants must be rejected. On the unbounded `infinite-point`, volumes
//!    against planes.
//! 2. **Blurred estimators converge** (`infinite-point`): the mean over the 2×2 pixels
//!    around the light's image, where blur lowers the peak, at decreasing radii:
//!    significantly low at the largest radius, never rising above the exact value,
//!    never falling as the radius shrinks, and within errors at the smallest radius.
//!    Order 1 against the closed form, order 2 against `qb0d`.
//! 3. **Single scattering against its closed form** along three probe rays.
//! 4. **Thread-count independence**: a pass in a 1-thread and a 2-thread pool.
//! 5. **Bad inputs**: scene-file errors, unknown names, non-physical media, the
//!    primitive budget, and the files `render` writes.
//!
//! `PHOTON_TESTS_HEAVY=1` runs 32² images and four times the passes.

// `!(|z| < 5)` also fails a NaN z: the idiom of the crate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod support_render;
#[allow(dead_code)]
#[path = "../../tests/support/tolerance.rs"]
mod tolerance;

use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

use glam::DVec3;
use photon_verify::integrator::{Estimator, Pass, Settings};
use photon_verify::render::{Budget, probe};
use photon_verify::scene::{Light, Scene};
use support_render::{
    PointInMedium, Regions, Stat, cli, cli_within, fenced, heavy, probe_stat, rect_stat,
    region_stats, scaled, scene, scratch, settings, stderr, z, z_exact,
};
use tolerance::{RENDER_CLOSED_FORM_ROUTES_REL, RENDER_SIGMA};

use Estimator::{Bb1d, Pb2d, Pp3d, Pt, Qb0d, Qb1d, Vb, Vp0d};

/// Image side: 16² by default, 32² heavy.
fn side() -> u32 {
    if heavy() { 32 } else { 16 }
}

// --- 1. Unbiased estimators against the path tracer ---
//
// Why not the built-in scenes as they are: in `cornell-fog` and `infinite-point` a
// medium vertex can come arbitrarily close to the light, where `pt`'s next-event
// weight grows as `1/d²`; its second moment diverges (tail `P(X > x) ~ x^{-3/2}` for
// both the point and the area light), at every order, whatever image region is taken
// (at orders ≥ 2 the vertex near the light is a later one). The mean converges, but
// the standard error of the passes is no error bar: over 300 replicates of 1024
// passes, `(mean − grand mean)/se` reached −6.1, −4.9, −4.9 (`infinite-point`, order
// 3) and −4.9, −4.4 (`cornell-fog`, order 2), where a normal would stay above ≈ −2.9;
// and an 8192-pass `pt` mean was 4% below a 60000-pass one (z = −3.6). A 5σ test
// against it would fail ~1% of the time per comparison (3 of those 300 below −4.9).
//
// So the medium is kept away from the light instead, the path-space version of
// "restrict to a region away from the light": each scene with its fog bounded by a
// convex box (an index-matched boundary) that stops short of the light, `cornell-fog`
// 0.098 below its ceiling light and `infinite-point` in the half-space z < −0.25 (to
// ±20, optical depth 10, around the camera). Every next-event weight is then bounded;
// over 100 replicates of 512 passes the same ratio stayed in [−3.3, 2.7] (cornell) and
// [−2.0, 2.3] (point). The built-in `infinite-point` itself is checked without `pt`:
// volumes against planes, which have no such tail.

/// Radius of the beams that carry, in every estimator, the light whose camera vertex
/// follows a surface directly (`cornell-fog` only; `infinite-point` has no surfaces):
/// their bias is confined to a layer of thickness ~r at the walls, a fraction ≲ r/1 =
/// 5e-3 of the box, times that light's share: an estimate, well below the 1%
/// standard errors compared.
const UNBLURRED_BEAM_RADIUS: f64 = 0.005;

/// Photon paths per pass of the photon estimators.
const PHOTONS: u64 = 1000;

/// A deliberately wrong variant: an estimate scaled by this (a 20% normalisation error;
/// the 5σ resolution of the comparisons is 3–5% of the mean in cornell-fog and ~7% in
/// the point scene).
const WRONG_SCALE: f64 = 1.2;

/// A built-in scene with its fog kept away from the light (see above).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fenced {
    CornellFog,
    InfinitePoint,
}

impl Fenced {
    fn name(self) -> &'static str {
        match self {
            Fenced::CornellFog => "fenced cornell-fog",
            Fenced::InfinitePoint => "fenced infinite-point",
        }
    }

    fn scene(self) -> Scene {
        match self {
            Fenced::CornellFog => {
                fenced("cornell-fog", [-0.1, -0.1, -0.1], [1.1, 0.9, 1.1], side())
            }
            Fenced::InfinitePoint => fenced(
                "infinite-point",
                [-20.0, -20.0, -20.0],
                [20.0, 20.0, -0.25],
                side(),
            ),
        }
    }

    /// Passes of a photon estimator: its per-pass spread is 5–7% of the mean in
    /// cornell-fog, 15–20% in the point scene, where passes are cheap; `vb`, the
    /// costliest per pass, gets half, and `vp0d` in the point scene twice.
    fn passes(self, e: Estimator) -> u64 {
        match (self, e) {
            (Fenced::CornellFog, Vb) => scaled(32, 4),
            (Fenced::CornellFog, _) => scaled(64, 4),
            (Fenced::InfinitePoint, Vb) => scaled(128, 4),
            (Fenced::InfinitePoint, Vp0d) => scaled(512, 4),
            (Fenced::InfinitePoint, _) => scaled(256, 4),
        }
    }

    /// `pt` at orders 2 and 3 over 4096 passes (per-pass spread 17–30%: 0.3–0.5%),
    /// rendered once for the tests that share it.
    fn pt(self) -> &'static [Stat; 2] {
        static CACHE: [OnceLock<[Stat; 2]>; 2] = [OnceLock::new(), OnceLock::new()];
        CACHE[self as usize].get_or_init(|| {
            let scene = self.scene();
            [2, 3].map(|order| {
                let s = settings(Pt, 0, UNBLURRED_BEAM_RADIUS, (order, order), 101);
                image_stat(&scene, &s, scaled(4096, 4))
            })
        })
    }
}

/// The statistic of section 1: the image mean of each pass, over `passes` passes.
fn image_stat(scene: &Scene, s: &Settings, passes: u64) -> Stat {
    let image = Regions {
        names: &["image"],
        of: &|_, _| Some(0),
    };
    region_stats(scene, s, 0, passes, &image)[0]
}

/// Estimator `e`'s order-`order` image mean on `scene`, with its z against `reference`;
/// a line for the log, and whether `|z| < 5`.
fn compare(
    label: &str,
    scene: &Scene,
    e: Estimator,
    order: u32,
    passes: u64,
    reference: (&str, Stat),
) -> (Stat, String, bool) {
    let t = std::time::Instant::now();
    let s = settings(e, PHOTONS, UNBLURRED_BEAM_RADIUS, (order, order), 102);
    let est = image_stat(scene, &s, passes);
    let zk = z(est, reference.1);
    let line = format!(
        "{label} order {order}: {} {est} vs {} {}: z = {zk:+.2} ({:.2} s)",
        e.name(),
        reference.0,
        reference.1,
        t.elapsed().as_secs_f64()
    );
    (est, line, zk.abs() < RENDER_SIGMA)
}

/// `qb0d` against `pt` at orders 2 and 3, on the image mean of each pass.
///
/// At order 2 `vb` and `vp0d` carry the light with the same photon planes as `qb0d`
/// (planes on segments leaving the light or a surface, the only ones of order 2) and
/// the same random numbers, so their order-2 passes are `qb0d`'s bit for bit: checked
/// on one pass instead of compared again.
///
/// Comparisons in section 1: here 2 per scene; [`volumes_agree_with_pt`] 2 per scene;
/// the unbounded check 2: 10 in all. False alarm: the Student tail at 5 with ≥ 31
/// degrees of freedom is ≤ 2.2e-5 per comparison (≤ 4.9e-6 with ≥ 63), ≤ 2e-4 for the
/// 10 (Bonferroni).
fn planes_agree_with_pt(f: Fenced) {
    let scene = f.scene();
    let pt = f.pt();
    let mut lines = Vec::new();
    let mut ok = true;
    let mut qb0d = Vec::new();
    for (k, order) in [2, 3].into_iter().enumerate() {
        let (est, line, pass) =
            compare(f.name(), &scene, Qb0d, order, f.passes(Qb0d), ("pt", pt[k]));
        ok &= pass;
        lines.push(line);
        qb0d.push(est);
    }
    // The comparison can fail: qb0d's order 2 is not pt's order 3, and qb0d's order 3
    // scaled by WRONG_SCALE is not pt's order 3.
    let swapped = z(qb0d[0], pt[1]);
    let scaled = z(qb0d[1].times(WRONG_SCALE), pt[1]);
    lines.push(format!(
        "{}: wrong variants: qb0d order 2 vs pt order 3 z = {swapped:+.1}, \
         qb0d order 3 ×{WRONG_SCALE} vs pt z = {scaled:+.1}",
        f.name()
    ));
    eprintln!("{}", lines.join("\n"));
    assert!(ok, "qb0d off pt:\n{}", lines.join("\n"));
    assert!(
        swapped.abs() > RENDER_SIGMA && scaled.abs() > RENDER_SIGMA,
        "{}: wrong variants not rejected: order 2 vs 3 z = {swapped:.2}, \
         ×{WRONG_SCALE} z = {scaled:.2}",
        f.name()
    );

    // Order 2 of vb and vp0d is qb0d's, bit for bit (see above).
    let stop = AtomicBool::new(false);
    let bits = |e: Estimator| -> Vec<[u64; 3]> {
        let s = settings(e, PHOTONS, UNBLURRED_BEAM_RADIUS, (2, 2), 102);
        let img = Pass::new(&scene, &s, 0).render(&stop).image;
        img.iter().map(|p| p.to_array().map(f64::to_bits)).collect()
    };
    let qb0d_bits = bits(Qb0d);
    for e in [Vb, Vp0d] {
        assert!(
            bits(e) == qb0d_bits,
            "{}: order 2 of {} is no longer qb0d's; compare it with pt",
            f.name(),
            e.name()
        );
    }
}

/// `vb` and `vp0d` against `pt` at order 3 (their own primitives, photon volumes).
///
/// When first written both were ~6% high in both fenced scenes (z ≈ +5 to +6.5)
/// while `qb0d` agreed with `pt`: a photon volume counted paths whose middle vertex
/// `x_a + β b` lies outside a bounded medium. Its visibility legs now stop at medium
/// boundaries (`Scene::occluded_or_leaves`, 7eef27a), and the test passes.
fn volumes_agree_with_pt(f: Fenced) {
    let scene = f.scene();
    let pt = f.pt()[1];
    let mut lines = Vec::new();
    let mut ok = true;
    for e in [Vb, Vp0d] {
        let (_, line, pass) = compare(f.name(), &scene, e, 3, f.passes(e), ("pt", pt));
        ok &= pass;
        lines.push(line);
    }
    eprintln!("{}", lines.join("\n"));
    assert!(ok, "photon volumes off pt:\n{}", lines.join("\n"));
}

#[test]
fn planes_agree_with_pt_in_fenced_cornell_fog() {
    planes_agree_with_pt(Fenced::CornellFog);
}

#[test]
fn planes_agree_with_pt_in_fenced_infinite_point() {
    planes_agree_with_pt(Fenced::InfinitePoint);
}

#[test]
fn volumes_agree_with_pt_in_fenced_cornell_fog() {
    volumes_agree_with_pt(Fenced::CornellFog);
}

#[test]
fn volumes_agree_with_pt_in_fenced_infinite_point() {
    volumes_agree_with_pt(Fenced::InfinitePoint);
}

/// The built-in `infinite-point` (unbounded medium) without `pt`: `vb` and `vp0d`
/// against `qb0d` at order 3, 64 passes each (per-pass spread ~12%).
#[test]
fn volumes_agree_with_planes_in_infinite_point() {
    let scene = scene("infinite-point", side());
    let passes = scaled(64, 4);
    let s = settings(Qb0d, PHOTONS, UNBLURRED_BEAM_RADIUS, (3, 3), 111);
    let planes = image_stat(&scene, &s, passes);
    let mut lines = Vec::new();
    let mut ok = true;
    for e in [Vb, Vp0d] {
        let (_, line, pass) = compare("infinite-point", &scene, e, 3, passes, ("qb0d", planes));
        ok &= pass;
        lines.push(line);
    }
    eprintln!("{}", lines.join("\n"));
    assert!(
        ok,
        "photon volumes off photon planes:\n{}",
        lines.join("\n")
    );
}

// --- 3 (and the reference of 2). The closed form ---

/// `infinite-point` as its TOML file states it (`verify/scenes/infinite-point.toml`),
/// checked against the loaded scene so that an edit of the file shows here.
fn infinite_point() -> (Scene, PointInMedium) {
    let scene = Scene::load("infinite-point").expect("built-in");
    let m = scene.medium.expect("a medium");
    let exact = PointInMedium {
        light: DVec3::ZERO,
        intensity: 1.0,
        sigma_s: 0.4,
        sigma_t: 0.5,
    };
    assert!(!m.bounded && m.g == 0.0 && m.is_grey());
    assert_eq!((m.sigma_s.x, m.sigma_t().x), (exact.sigma_s, exact.sigma_t));
    match scene.lights[..] {
        [
            Light::Point {
                position,
                intensity,
            },
        ] => assert_eq!((position, intensity.x), (exact.light, exact.intensity)),
        _ => panic!("infinite-point should have one point light"),
    }
    assert_eq!(scene.camera.position, DVec3::new(0.0, 0.0, -3.0));
    (scene, exact)
}

#[test]
fn single_scattering_matches_closed_form_along_probe_rays() {
    let (scene, exact) = infinite_point();
    // Rays passing the light at h = 0.1, 0.3 and 1 (closest approach 3, 2 and 0.5
    // along the ray); the radiance spans a factor ~20.
    let rays = [
        (DVec3::new(0.1, 0.0, -3.0), DVec3::Z, 0.1),
        (DVec3::new(0.0, 0.3, -2.0), DVec3::Z, 0.3),
        (DVec3::new(1.0, 0.0, 0.5), DVec3::NEG_Z, 1.0),
    ];
    let stop = AtomicBool::new(false);
    let mut lines = Vec::new();
    let mut failures = Vec::new();
    for (i, &(o, w, h)) in rays.iter().enumerate() {
        let l = exact.single_scatter(o, w);
        let l2 = exact.single_scatter_direct(o, w);
        assert!(
            ((l - l2) / l).abs() < RENDER_CLOSED_FORM_ROUTES_REL,
            "closed form routes disagree at ray {i}: θ route {l:e}, s route {l2:e}"
        );
        // pt: the camera vertex ∝ Tr on the ray, a next-event connection. bb1d: beams
        // of radius h/20, whose blur bias r²/(3h²) ≈ 1e-3 relative is far below the
        // errors. bb1d is deterministic given the photons: one camera sample a pass.
        for (e, passes, samples, r) in [
            (Pt, scaled(4000, 4), 64, h / 20.0),
            (Bb1d, scaled(200, 4), 1, h / 20.0),
        ] {
            let s = settings(e, 1000, r, (1, 1), 301 + i as u64);
            let res = probe(&scene, &s, o, w, Budget::Passes(passes), samples, &stop)
                .expect("probe runs");
            let stat = probe_stat(&res, 0);
            let zk = z_exact(stat, l);
            let line = format!(
                "ray {i} (h = {h}): {} {stat} vs closed form {l:.6e}: z = {zk:+.2} ({:.2} s)",
                e.name(),
                res.seconds
            );
            if !(zk.abs() < RENDER_SIGMA) {
                failures.push(line.clone());
            }
            lines.push(line);
        }
    }
    eprintln!("{}", lines.join("\n"));
    assert!(
        failures.is_empty(),
        "probes off the closed form:\n{}",
        failures.join("\n")
    );
}

// --- 2. Blurred estimators converge as the radius shrinks ---

/// One blurred estimator at decreasing radii against a reference, on the peak region.
///
/// The bias of a blurred estimate of a peaked radiance is negative at the peak (the
/// blur spreads it out) and shrinks with the radius; so, with `m_k` the region mean at
/// radius `r_k` and `σ` the combined standard errors:
/// - `m_0 < ref − 5σ` (the statistic resolves blur at all: the test can fail);
/// - `m_k < ref + 5σ` for every `k` (no bias of the wrong sign);
/// - `m_{k+1} > m_k − 5σ` (the bias does not grow as the radius shrinks);
/// - `|m_last − ref| < 5σ`.
///
/// The radii of one sweep share the seed, hence the photon paths: their estimates are
/// positively correlated, so the step check (which assumes independence) is
/// conservative, and the radii do not give independent evidence.
fn converges(label: &str, steps: &[(f64, Stat)], reference: Stat, failures: &mut Vec<String>) {
    let mut check = |ok: bool, what: String| {
        if !ok {
            failures.push(format!("{label}: {what}"));
        }
    };
    let (r0, first) = steps[0];
    let z0 = z(first, reference);
    check(
        z0 < -RENDER_SIGMA,
        format!("at r = {r0} not significantly below the reference (z = {z0:.2})"),
    );
    for &(r, m) in steps {
        let zk = z(m, reference);
        check(
            zk < RENDER_SIGMA,
            format!("above the reference at r = {r} (z = {zk:.2})"),
        );
    }
    for p in steps.windows(2) {
        let ((ra, a), (rb, b)) = (p[0], p[1]);
        let zk = z(b, a);
        check(
            zk > -RENDER_SIGMA,
            format!("falls from r = {ra} to r = {rb} (z = {zk:.2})"),
        );
    }
    let (rl, last) = steps[steps.len() - 1];
    let zl = z(last, reference);
    check(
        zl.abs() < RENDER_SIGMA,
        format!("off the reference at the smallest radius {rl} (z = {zl:.2})"),
    );
}

/// The 2×2 pixels around the light's image, in pixel units `[x0, y0, x1, y1]`.
fn peak_rect(side: u32) -> [f64; 4] {
    let c = f64::from(side / 2);
    [c - 1.0, c - 1.0, c + 1.0, c + 1.0]
}

/// The radii of a sweep, given for 16² images. The heavy run's 32² pixels are half as
/// wide, so the radii are halved with them (the bias depends on `r` over the region's
/// size), and one more halving is appended: its four times the passes resolve twice
/// smaller a bias, and the bias of the last radius shrinks by ~4 (measured `O(r²)`).
fn heavy_radii(radii: &[f64]) -> Vec<f64> {
    let k = 16.0 / f64::from(side());
    let mut v: Vec<f64> = radii.iter().map(|r| r * k).collect();
    if heavy() {
        v.push(v[v.len() - 1] * 0.5);
    }
    v
}

/// Camera rays per pass over the peak region: a 16 × 16 stratified grid.
const PEAK_GRID: u64 = 16;

/// Each blurred estimator at its radii (largest first) and photon count, at `order`,
/// on the peak region, checked by [`converges`] against `reference`.
fn blurred_sweep(
    order: u32,
    reference: Stat,
    sweeps: &[(Estimator, u64, &[f64])],
    seed: u64,
) -> (Vec<String>, Vec<String>) {
    let side = side();
    let scene = scene("infinite-point", side);
    let passes = scaled(32, 4);
    let mut failures = Vec::new();
    let mut lines = Vec::new();
    for &(e, photons, radii) in sweeps {
        let t = std::time::Instant::now();
        let radii = heavy_radii(radii);
        let steps: Vec<(f64, Stat)> = radii
            .iter()
            .map(|&r| {
                let s = settings(e, photons, r, (order, order), seed);
                (
                    r,
                    rect_stat(&scene, &s, 0, passes, peak_rect(side), PEAK_GRID),
                )
            })
            .collect();
        for (r, m) in &steps {
            lines.push(format!(
                "order {order} {} r = {r}: {m}, z = {:+.2}",
                e.name(),
                z(*m, reference)
            ));
        }
        lines.push(format!("  ({:.2} s)", t.elapsed().as_secs_f64()));
        converges(
            &format!("order {order} {}", e.name()),
            &steps,
            reference,
            &mut failures,
        );
    }
    (lines, failures)
}

#[test]
fn blurred_estimators_converge_to_closed_form_at_order_1() {
    let (_, exact) = infinite_point();
    // The region mean's expectation under uniform jitter: the closed form averaged over
    // the 2×2 pixels (half-side 2/side in tangent-plane units; vertical fov 45°).
    let tan_half = 22.5f64.to_radians().tan();
    let reference = Stat {
        mean: exact.centred_square_mean(3.0, tan_half, 2.0 / f64::from(side())),
        se: 0.0,
        n: 0,
    };
    // qb0d's order 1 is its beams (bb1d at the plane estimators' radius): the same
    // consistency, through the estimator's own needs.
    let (lines, failures) = blurred_sweep(
        1,
        reference,
        &[
            (Bb1d, 1000, &[0.4, 0.2, 0.1, 0.05]),
            (Qb0d, 1000, &[0.4, 0.1, 0.05]),
            (Pb2d, 1000, &[0.4, 0.2, 0.1, 0.05]),
            (Pp3d, 4000, &[0.4, 0.2, 0.1]),
        ],
        401,
    );
    eprintln!(
        "order 1 peak reference (closed form): {:.6e}\n{}",
        reference.mean,
        lines.join("\n")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn blurred_estimators_converge_to_qb0d_at_order_2() {
    let side = side();
    let scene = scene("infinite-point", side);
    let reference = rect_stat(
        &scene,
        &settings(Qb0d, 1000, 0.01, (2, 2), 501),
        0,
        scaled(128, 4),
        peak_rect(side),
        PEAK_GRID,
    );
    let (lines, failures) = blurred_sweep(
        2,
        reference,
        &[
            (Bb1d, 1000, &[0.4, 0.2, 0.1, 0.05]),
            (Pb2d, 1000, &[0.4, 0.2, 0.1, 0.05]),
            (Pp3d, 8000, &[0.8, 0.4, 0.2, 0.1]),
            (Qb1d, 1000, &[0.4, 0.2, 0.1, 0.05]),
        ],
        502,
    );
    eprintln!(
        "order 2 peak reference (qb0d): {reference}\n{}",
        lines.join("\n")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// --- 4. Thread-count independence ---

#[test]
fn a_pass_does_not_depend_on_the_thread_count() {
    let scene = scene("cornell-fog", 16);
    for e in [Qb1d, Pt] {
        let mut s = settings(e, 2000, 0.02, (1, u32::MAX), 601);
        s.volume_only = false;
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            pool.install(|| {
                let pass = Pass::new(&scene, &s, 3);
                let counts = pass.primitive_counts();
                let out = pass.render(&AtomicBool::new(false));
                assert!(out.is_complete(), "the whole pass renders");
                (out.image, counts, out.stats.segments, out.stats.evaluations)
            })
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.1, two.1, "{}: primitive counts differ", e.name());
        assert_eq!(
            (one.2, one.3),
            (two.2, two.3),
            "{}: segment/evaluation counters differ",
            e.name()
        );
        assert!(
            one.0.iter().any(|p| *p != DVec3::ZERO),
            "{}: a black image",
            e.name()
        );
        let differing: Vec<usize> = (0..one.0.len())
            .filter(|&i| {
                one.0[i].to_array().map(f64::to_bits) != two.0[i].to_array().map(f64::to_bits)
            })
            .collect();
        assert!(
            differing.is_empty(),
            "{}: {} pixels differ between 1 and 2 threads, first {:?}: {:?} vs {:?}",
            e.name(),
            differing.len(),
            differing.first(),
            differing.first().map(|&i| one.0[i]),
            differing.first().map(|&i| two.0[i]),
        );
    }
}

/// A camera at `x = −0.0` renders bit for bit as one at `+0.0` (route: they are the same
/// point). Each camera segment must start at the camera's own point for the planes'
/// views of it to serve it; `o + d · 0` gave `+0.0` for `−0.0`, and those segments fell
/// back to the general chord, a few ulp apart.
#[test]
fn a_camera_at_minus_zero_renders_as_at_plus_zero() {
    let s = settings(Qb1d, 500, 0.02, (1, u32::MAX), 602);
    let run = |x: f64| {
        let mut scene = scene("cornell-fog", 16);
        scene.camera.position.x = x;
        let pass = Pass::new(&scene, &s, 0);
        pass.render(&AtomicBool::new(false)).image
    };
    let (plus, minus) = (run(0.0), run(-0.0));
    assert!(plus.iter().any(|p| *p != DVec3::ZERO), "a black image");
    let differing = plus
        .iter()
        .zip(&minus)
        .filter(|(a, b)| a.to_array().map(f64::to_bits) != b.to_array().map(f64::to_bits))
        .count();
    assert_eq!(
        differing, 0,
        "{differing} pixels differ between x = +0.0 and −0.0"
    );
}

// --- 5. Bad inputs ---

/// A small valid scene file; `{camera}` and `{medium}` are replaced by the test.
const SCENE_TEMPLATE: &str = "name = \"t\"

[camera]
position = [0.0, 0.0, -3.0]
look_at = [0.0, 0.0, 0.0]
{camera}
resolution = [8, 8]

[medium]
{medium}

[[light]]
type = \"point\"
position = [0.0, 0.0, 0.0]
intensity = [1.0, 1.0, 1.0]
";

/// [`SCENE_TEMPLATE`] with its camera and medium tables filled in.
fn scene_text(camera: &str, medium: &str) -> String {
    SCENE_TEMPLATE
        .replace("{camera}", camera)
        .replace("{medium}", medium)
}

/// Writes the template with its holes filled to `dir/name` and loads it.
fn load_variant(name: &str, camera: &str, medium: &str) -> (String, Result<Scene, String>) {
    let path = scratch("scenes").join(name);
    let text = scene_text(camera, medium);
    std::fs::write(&path, text).expect("write scene");
    let path = path.to_string_lossy().into_owned();
    let loaded = Scene::load(&path).map_err(|e| e.to_string());
    (path, loaded)
}

const GOOD_CAMERA: &str = "fov = 40.0";
const GOOD_MEDIUM: &str = "sigma_s = 0.4\nsigma_a = 0.1";

#[test]
fn the_template_scene_loads() {
    // The variants below differ from this one only in the line they break.
    let (_, loaded) = load_variant("good.toml", GOOD_CAMERA, GOOD_MEDIUM);
    assert!(loaded.is_ok(), "{:?}", loaded.err());
}

#[test]
fn a_typo_in_a_key_names_file_line_and_field() {
    // Line 6 of the file is the camera hole.
    let (path, loaded) = load_variant("typo.toml", "fvo = 40.0", GOOD_MEDIUM);
    let msg = loaded.err().expect("refused");
    assert!(msg.starts_with(&format!("{path}:6:")), "{msg}");
    assert!(msg.contains("fvo"), "{msg}");
}

#[test]
fn a_typo_in_a_shape_key_names_file_line_and_field() {
    // Shapes are parsed through a flattened geometry table, whose error toml places at
    // the table (line 18); the loader narrows it to the key's own line, 24.
    let path = scratch("scenes").join("shape-typo.toml");
    let text = scene_text(GOOD_CAMERA, GOOD_MEDIUM)
        + "\n[[shape]]\nname = \"floor\"\ntype = \"quad\"\norigin = [0.0, -1.0, 0.0]\n\
           edge_a = [0.0, 0.0, 1.0]\nedge_b = [1.0, 0.0, 0.0]\nalbdo = [0.5, 0.5, 0.5]\n";
    assert_eq!(text.lines().nth(23), Some("albdo = [0.5, 0.5, 0.5]"));
    let (msg, line) = refusal(&path, &text);
    assert_eq!(line, Some(24), "{msg}");
    assert!(msg.contains("albdo"), "{msg}");
}

/// Writes `text` to `path` and loads it, which must fail: the message and the line it
/// names after `path:`.
fn refusal(path: &std::path::Path, text: &str) -> (String, Option<usize>) {
    std::fs::write(path, text).expect("write scene");
    let path = path.to_string_lossy().into_owned();
    let msg = Scene::load(&path).err().expect("refused").to_string();
    let line = msg
        .strip_prefix(&format!("{path}:"))
        .and_then(|rest| rest.split(':').next())
        .and_then(|l| l.parse().ok());
    (msg, line)
}

/// Every built-in scene loads (`searchlight`'s spot light did not: a `Spanned` field
/// inside the internally tagged light enum), as does what `export` writes of it.
#[test]
fn every_built_in_scene_loads() {
    for (name, _, _) in photon_verify::scene::BUILTIN {
        let scene = Scene::load(name);
        assert!(
            scene.is_ok(),
            "{name}: {}",
            scene.err().map(|e| e.to_string()).unwrap_or_default()
        );
        let out = cli(&["export", name]);
        assert!(out.status.success(), "export {name}: {}", stderr(&out));
        let path = scratch("scenes").join(format!("exported-{name}.toml"));
        std::fs::write(&path, &out.stdout).expect("write scene");
        let again = Scene::load(&path.to_string_lossy());
        assert!(again.is_ok(), "{name} as a file: {:?}", again.err());
    }
}

#[test]
fn a_spot_light_cone_out_of_range_names_file_line_and_field() {
    // The light's table starts at line 18; the key is at line 22, where the message
    // must point (the light's keys keep no spans: the loader finds the key in it).
    let path = scratch("scenes").join("spot-cone.toml");
    let text = scene_text(GOOD_CAMERA, GOOD_MEDIUM)
        + "\n[[light]]\ntype = \"spot\"\nposition = [0.0, 1.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\n\
           cone_angle = 120.0\nintensity = [1.0, 1.0, 1.0]\n";
    assert_eq!(text.lines().nth(21), Some("cone_angle = 120.0"));
    let (msg, line) = refusal(&path, &text);
    assert_eq!(line, Some(22), "{msg}");
    assert!(msg.contains("cone_angle") && msg.contains("120"), "{msg}");
}

/// Errors found after parsing, in tables whose keys keep no spans, name the key's line:
/// a sphere's radius (the shapes' flattened geometry, found by the shape's index,
/// also under a spaced and commented header) and a spot light's zero direction (the
/// third light).
#[test]
fn checks_after_parsing_name_the_keys_line() {
    let light =
        "\n[[light]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n";
    let cases = [
        (
            "radius.toml",
            scene_text(GOOD_CAMERA, GOOD_MEDIUM)
                + "\n[[shape]]\nname = \"ball\"\ntype = \"sphere\"\ncentre = [0.0, 0.0, 2.0]\nradius = -0.5\n",
            "radius = -0.5",
            "ball.radius",
        ),
        (
            "direction.toml",
            scene_text(GOOD_CAMERA, GOOD_MEDIUM)
                + light
                + "\n[[light]]\ntype = \"spot\"\nposition = [0.0, 1.0, 0.0]\ndirection = [0.0, 0.0, 0.0]\n\
                   cone_angle = 30.0\nintensity = [1.0, 1.0, 1.0]\n",
            "direction = [0.0, 0.0, 0.0]",
            "light[2].direction",
        ),
        (
            // The second of three unnamed shapes, its header spaced and commented.
            "header.toml",
            scene_text(GOOD_CAMERA, GOOD_MEDIUM)
                + "\n[[shape]]\ntype = \"sphere\"\ncentre = [0.0, 0.0, 2.0]\nradius = 0.5\n\
                   \n[[ shape ]] # the bad one\ntype = \"sphere\"\ncentre = [0.0, 0.0, 2.0]\nradius = 0.0\n\
                   \n[[shape]]\ntype = \"sphere\"\ncentre = [0.0, 0.0, 2.0]\nradius = -1.0\n",
            "radius = 0.0",
            "shape[1].radius",
        ),
    ];
    for (name, text, key_line, field) in cases {
        let want = text
            .lines()
            .position(|l| l == key_line)
            .expect("the key's line")
            + 1;
        let (msg, line) = refusal(&scratch("scenes").join(name), &text);
        assert_eq!(line, Some(want), "{name}: {msg}");
        assert!(msg.contains(field), "{name}: {msg}");
    }
}

#[test]
fn a_sphere_shape_loads() {
    let path = scratch("scenes").join("sphere.toml");
    let text = scene_text(GOOD_CAMERA, GOOD_MEDIUM)
        + "\n[[shape]]\nname = \"ball\"\ntype = \"sphere\"\ncentre = [0.0, 0.0, 2.0]\nradius = 0.5\n";
    std::fs::write(&path, &text).expect("write scene");
    let scene = Scene::load(&path.to_string_lossy());
    assert!(
        scene.is_ok(),
        "{}",
        scene.err().map(|e| e.to_string()).unwrap_or_default()
    );
}

#[test]
fn a_wrong_type_names_file_line_and_field() {
    let (path, loaded) = load_variant("type.toml", "fov = \"wide\"", GOOD_MEDIUM);
    let msg = loaded.err().expect("refused");
    assert!(msg.starts_with(&format!("{path}:6:")), "{msg}");
    assert!(
        msg.contains("fov"),
        "the message should name the field `fov`: {msg}"
    );
}

#[test]
fn a_missing_obj_mesh_names_its_path() {
    let dir = scratch("scenes");
    let path = dir.join("mesh.toml");
    let text = scene_text(GOOD_CAMERA, GOOD_MEDIUM)
        + "\n[[shape]]\nname = \"bunny\"\ntype = \"obj\"\npath = \"meshes/no-such-bunny.obj\"\n";
    std::fs::write(&path, text).expect("write scene");
    let msg = Scene::load(&path.to_string_lossy())
        .err()
        .expect("refused")
        .to_string();
    let mesh = dir.join("meshes/no-such-bunny.obj");
    assert!(msg.contains(&*mesh.to_string_lossy()), "{msg}");
    assert!(msg.contains("bunny.path"), "{msg}");
}

#[test]
fn non_physical_media_are_refused_with_the_reason() {
    for (name, medium, field, reason) in [
        (
            "neg-s.toml",
            "sigma_s = -0.4\nsigma_a = 0.1",
            "medium.sigma_s",
            "≥ 0",
        ),
        (
            "neg-a.toml",
            "sigma_s = 0.4\nsigma_a = [0.1, -0.1, 0.1]",
            "medium.sigma_a",
            "≥ 0",
        ),
        (
            "g-one.toml",
            "sigma_s = 0.4\nsigma_a = 0.1\ng = 1.0",
            "medium.g",
            "|g| < 1",
        ),
        (
            "g-big.toml",
            "sigma_s = 0.4\nsigma_a = 0.1\ng = -1.5",
            "medium.g",
            "|g| < 1",
        ),
    ] {
        let (path, loaded) = load_variant(name, GOOD_CAMERA, medium);
        let msg = loaded.err().unwrap_or_else(|| panic!("{name} accepted"));
        assert!(msg.starts_with(&path), "{msg}");
        assert!(msg.contains(field) && msg.contains("non-physical"), "{msg}");
        assert!(msg.contains(reason), "{msg}");
    }
}

#[test]
fn an_unknown_estimator_lists_the_valid_ones() {
    let out = cli(&["render", "infinite-point", "--estimator", "nope", "--quiet"]);
    let err = stderr(&out);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("valid estimators"), "{err}");
    for (_, n) in Estimator::ALL {
        assert!(err.contains(n), "{n} missing: {err}");
    }
}

/// Negative coordinates are values, not options: `--dir -0.1,0,1` probes that ray
/// (clap took `-0.1,0,1` for an unknown flag before `allow_hyphen_values`).
#[test]
fn probe_takes_negative_coordinates() {
    let out = cli(&[
        "probe",
        "infinite-point",
        "--origin",
        "-0.5,0,0",
        "--dir",
        "-0.1,0,1",
        "--estimator",
        "pt",
        "--time",
        "0.2",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(text.contains("\"radiance\""), "{text}");
}

#[test]
fn a_small_primitive_budget_gives_the_budget_message() {
    let dir = scratch("budget");
    let out_path = dir.join("never");
    let out = cli(&[
        "render",
        "cornell-fog",
        "--estimator",
        "qb1d",
        "--max-primitives",
        "10",
        "--resolution",
        "8x8",
        "--quiet",
        "--out",
        &out_path.to_string_lossy(),
    ]);
    let err = stderr(&out);
    // Exit code 2 is the renderer's own error; a panic would be 101.
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("primitive budget exceeded"), "{err}");
    assert!(err.contains("--max-primitives 10"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out_path.with_extension("exr").exists());
}

#[test]
fn a_progressive_photon_render_finishes() {
    // α < 1 shrinks the radius pass by pass; two passes of 8×8 take well under a second.
    let out_path = scratch("progressive").join("p");
    let out = cli_within(
        &[
            "render",
            "infinite-point",
            "--estimator",
            "bb1d",
            "--alpha",
            "0.5",
            "--photons",
            "100",
            "--passes",
            "2",
            "--resolution",
            "8x8",
            "--quiet",
            "--out",
            &out_path.to_string_lossy(),
        ],
        20.0,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(out.status.success(), "{}", stderr(&out));
    let json = std::fs::read_to_string(out_path.with_extension("json")).expect("JSON written");
    let json: serde_json::Value = serde_json::from_str(&json).expect("the JSON parses");
    // Knaus & Zwicker 2011: r_{i+1}^d = r_i^d (i + α)/(i + 1) from pass i = 1, so the
    // second pass of a 1D blur has r_0 (1 + α)/2 = 0.75 r_0.
    let [r0, r1] = [0, 1].map(|i| json["radius"][i].as_f64().expect("radius"));
    assert!((r1 - r0 * 0.75).abs() <= 1e-12 * r0, "radii {r0}, {r1}");
    assert!(out_path.with_extension("exr").exists() && out_path.with_extension("png").exists());
}

#[test]
fn exporting_an_unknown_scene_lists_the_built_ins() {
    let out = cli(&["export", "no-such-scene"]);
    let err = stderr(&out);
    assert!(!out.status.success(), "{err}");
    for n in [
        "cornell-fog",
        "cornell-fog-hg",
        "searchlight",
        "blinds",
        "infinite-point",
    ] {
        assert!(err.contains(n), "{n} missing: {err}");
    }
}

#[test]
fn render_writes_exr_png_and_json() {
    // pt: a photon estimator's render is `a_progressive_photon_render_finishes`.
    let dir = scratch("outputs");
    let out_path = dir.join("small");
    for ext in ["exr", "png", "json"] {
        let _ = std::fs::remove_file(out_path.with_extension(ext));
    }
    let out = cli(&[
        "render",
        "infinite-point",
        "--estimator",
        "pt",
        "--passes",
        "2",
        "--resolution",
        "12x8",
        "--orders",
        "1..2",
        "--quiet",
        "--out",
        &out_path.to_string_lossy(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let exr = photon_verify::output::Image::read_exr(&out_path.with_extension("exr"))
        .expect("the EXR reads back");
    assert_eq!((exr.width, exr.height), (12, 8));
    assert!(exr.pixels.iter().all(|p| p.is_finite()));
    assert!(exr.pixels.iter().any(|p| p.x > 0.0), "a black render");
    let png = image::open(out_path.with_extension("png")).expect("the PNG reads back");
    assert_eq!((png.width(), png.height()), (12, 8));
    let text = std::fs::read_to_string(out_path.with_extension("json")).expect("JSON written");
    let json: serde_json::Value = serde_json::from_str(&text).expect("the JSON parses");
    for key in [
        "scene",
        "estimator",
        "photons_per_pass",
        "radius",
        "orders",
        "passes",
        "seconds",
        "threads",
        "resolution",
        "totals",
        "primitives_per_pass",
        "budget",
    ] {
        assert!(json.get(key).is_some(), "key `{key}` missing: {text}");
    }
    assert_eq!(json["scene"], "infinite-point");
    assert_eq!(json["estimator"], "pt");
    assert_eq!(json["passes"], 2);
    assert_eq!(json["photons_per_pass"], 0);
    assert_eq!(json["resolution"], serde_json::json!([12, 8]));
    assert_eq!(json["orders"], serde_json::json!([1, 2]));
}

// --- 6. Ray queries just ahead of their origin ---

/// Rays that reach cornell-fog's right wall (the quad `x = 0`, `y, z ∈ [0, 1]`) less
/// than 1e-4 from their origin: the closest-hit query finds it, a shadow ray through it
/// is blocked, and the same ray turned away from the wall is not. Expected by hand: the
/// ray from `(x0, 0.65, 0.39)` along `(−1, 0.3, 0.2)` (normalised) meets `x = 0` at
/// distance `x0 |(−1, 0.3, 0.2)|` (below 1.1e-4 for every `x0` here), at `y, z` inside
/// the quad; nothing else lies within 1e-3 of the origin. (`obvhs` 0.4's wide BVH culls
/// boxes the ray leaves before `t = 1e-4` whatever the ray's `tmin`: these rays were
/// missed.)
#[test]
fn rays_meet_a_wall_just_ahead_of_their_origin() {
    let s = scene("cornell-fog", 4);
    let toward = DVec3::new(-1.0, 0.3, 0.2).normalize();
    for x0 in [1e-9, 1e-7, 9e-6, 5e-5, 9e-5] {
        let p = DVec3::new(x0, 0.65, 0.39);
        let hit = s.first_hit(p, toward, 1.0, None);
        let Some(h) = hit else {
            panic!("x0 = {x0:e}: the closest-hit query misses the wall");
        };
        let expected = x0 * DVec3::new(-1.0, 0.3, 0.2).length();
        assert!(
            h.t > 0.0 && h.t < 2.0 * expected,
            "x0 = {x0:e}: hit at {} instead of about {expected:e}",
            h.t
        );
        assert_eq!(
            s.triangles[h.triangle as usize].normal.x.abs(),
            1.0,
            "x0 = {x0:e}: the hit is not on the wall x = 0"
        );
        assert!(
            s.occluded_or_leaves(p, toward, 1e-3),
            "x0 = {x0:e}: a shadow ray through the wall is not blocked"
        );
        assert!(
            !s.occluded_or_leaves(p, -toward, 1e-3),
            "x0 = {x0:e}: a shadow ray away from the wall is blocked"
        );
    }
}

/// A plane's shadow rays tested against its listed blockers alone are blocked exactly
/// when the same rays through the scene's BVH are (route: the BVH query, a different
/// algorithm over every triangle), and a plane listed as touching nothing has no
/// blocked ray: 64 random points on every plane of one pass, in cornell-fog and in
/// blinds (many slats across the planes). The same for the list read in the plane's
/// own coordinates (`InPlaneBlockers`, what the renderer uses).
#[test]
fn plane_blocker_lists_agree_with_the_bvh() {
    use photon_verify::photon::{self, Blockers, ShadowTest, TraceSettings};
    use photon_verify::sampling::Rng;
    for name in ["cornell-fog", "blinds"] {
        let s = scene(name, 4);
        let trace = TraceSettings {
            paths: 300,
            needs: Qb1d.needs(),
            orders: photon_verify::photon::Orders::ALL,
            seed: 7,
            pass: 0,
            max_depth: 64,
        };
        let map = photon::trace(&s, &trace);
        let store = &map.planes;
        let mut rng = Rng::new(7, 99, 0);
        let (mut listed, mut blocked, mut free, mut in_plane_blocked) = (0u64, 0u64, 0u64, 0u64);
        for (i, q) in store.planes.iter().enumerate() {
            let blockers = store.blockers(i as u32);
            let f = q.frame();
            let (a, b) = (f.edge_a(), f.edge_b());
            let len_b = b.length();
            for _ in 0..64 {
                let [alpha, beta] = rng.pair();
                let (o, w, t) = (f.origin() + a * alpha, b / len_b, beta * len_b);
                let bvh = s.occluded_or_leaves(o, w, t);
                match blockers {
                    Blockers::None => free += 1,
                    Blockers::Triangles(_) => listed += 1,
                    Blockers::Scene => {}
                }
                let list = !blockers.visible(&s, o, w, t);
                blocked += u64::from(bvh);
                assert_eq!(
                    list, bvh,
                    "{name}: plane {i}, ray from {o:?} along {w:?} for {t}: list {list}, BVH {bvh}"
                );
                if let Blockers::Triangles(_) = blockers {
                    let ShadowTest::InPlane(list) = store.shadow_test(i as u32, q) else {
                        panic!("{name}: plane {i}'s list is not read in the plane");
                    };
                    let in_plane = !list.visible(o, t);
                    in_plane_blocked += u64::from(in_plane);
                    assert_eq!(
                        in_plane, bvh,
                        "{name}: plane {i}, (α, β) = ({alpha}, {beta}): in-plane {in_plane}, BVH {bvh}"
                    );
                }
            }
        }
        // The comparison means something only if both kinds occur.
        assert!(
            listed > 0 && blocked > 0 && free > 0 && in_plane_blocked > 0,
            "{name}: {listed} listed, {blocked} blocked ({in_plane_blocked} in the plane), {free} free"
        );
    }
}
