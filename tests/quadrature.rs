//! Every closed form of the crate against numerical quadrature or an independent
//! geometric construction, over property-generated configurations.
//!
//! Routes, by section:
//!
//! 1. `chord_integral`, `affine_chord_integral`: double-exponential (DE) quadrature of
//!    `e^{-(c0 + c1 s)}` split into pieces of optical depth ≤ 1.
//! 2. Chords of balls, cylinders, prisms (thickened parallelograms), parallelepipeds and
//!    the ray–parallelogram crossing: membership predicates written from each shape's
//!    definition (`support::quad`), endpoints by bisection on them, lengths by dense
//!    sampling, crossings by Cramer's rule.
//! 3. Kernel normalisation: DE of `K_n` times the radial measure, split at the support
//!    radius.
//! 4. Phase normalisation and mean cosine: DE over `1 ∓ cos`, split geometrically
//!    towards the forward (backward) peak.
//! 5. Q-B1D: against a genuinely 3D integral (an orthographic family of camera segments
//!    integrated over their offsets equals a volume integral over the prism), and, per
//!    segment, against split quadrature of `Tr` times the indicator of the prism.
//! 6. Q-B1D → Q-B0D as `r → 0`, against the hand-derived ratio `sinh(x)/x`.
//!
//! Every tolerance is in `support::tolerance`, section "Closed forms against
//! quadrature". With `PHOTON_QUAD_REPORT=1` each test prints its running maximum of
//! error / tolerance (the last line per name is the achieved accuracy);
//! `PHOTON_TESTS_HEAVY=1` runs 16 times the cases.

mod support;

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::Mutex;

use glam::DVec3;
use photon_kernels::control_variate::ChordSampling;
use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb0d, qb1d};
use photon_kernels::geometry::{
    Parallelepiped, Parallelogram, Segment, ball_chord, cylinder_chord,
};
use photon_kernels::kernel::Kernel;
use photon_kernels::phase::{HenyeyGreenstein, INV_4PI, Isotropic, Phase};
use photon_kernels::transmittance::{affine_chord_integral, chord_integral};
use proptest::prelude::*;

use support::quad::{self, Endpoint, Polytope, Region, bits, config, log_uniform, vbits};
use support::tolerance as tol;

const EPS: f64 = f64::EPSILON;

/// Running maxima of `error / tolerance` and of `error` per check, printed on each new
/// maximum when `PHOTON_QUAD_REPORT=1`: the achieved accuracy of the run (errors are
/// relative where the check is relative, in the check's units otherwise).
fn report(name: &str, err: f64, tolerance: f64) {
    static MAX: Mutex<BTreeMap<String, (f64, f64)>> = Mutex::new(BTreeMap::new());
    if std::env::var("PHOTON_QUAD_REPORT").is_err() {
        return;
    }
    let ratio = err / tolerance.max(f64::MIN_POSITIVE);
    let mut m = MAX.lock().unwrap();
    let e = m.entry(name.to_string()).or_insert((0.0, 0.0));
    if ratio > e.0 || err > e.1 {
        e.0 = e.0.max(ratio);
        e.1 = e.1.max(err);
        eprintln!(
            "QUAD_REPORT {name}: max error/tolerance {:.3e}, max error {:.3e}",
            e.0, e.1
        );
    }
}

// =====================================================================================
// 1. Chord integrals
// =====================================================================================

/// `∫_{s0}^{s1} e^{-(c0 + c1 s)} ds` by split DE quadrature. The integrand is largest
/// at the heavy end `s_h` (`s0` for `c1 ≥ 0`, else `s1`); there it is `e^{-e_h}`,
/// `e_h = c0 + c1 s_h`, and it falls off as `e^{-|c1| u}` with the distance `u` from that
/// end, so
///
/// `∫ = e^{-e_h} ∫_0^Δ e^{-|c1| u} du`,
///
/// the second factor by DE over `u` cut into pieces of optical depth 1
/// (`quad::depth_breaks`). Integrating in `u` rather than `s` keeps the nodes exact
/// relative to `Δ`: nodes `s` far from 0 would carry an absolute rounding `ε |s|`, an
/// integrand error `ε |c1 s|` that has nothing to do with the routine. `e^{-e_h}` is the
/// integrand's value at one point (an input to both routes, not part of the closed form
/// under test).
fn affine_reference(c0: f64, c1: f64, s0: f64, s1: f64) -> f64 {
    let heavy = if c1 >= 0.0 { s0 } else { s1 };
    let k = c1.abs();
    let f = |u: f64| (-(k * u)).exp();
    let delta = s1 - s0;
    let breaks = quad::depth_breaks(0.0, delta, k);
    quad::de_pieces(&f, &breaks, tol::QUAD_TARGET_REL) * (-(c0 + c1 * heavy)).exp()
}

fn check_affine(c0: f64, c1: f64, s0: f64, s1: f64) -> Result<(), TestCaseError> {
    let got = affine_chord_integral(c0, c1, s0, s1);
    let want = affine_reference(c0, c1, s0, s1);
    let got = got.ok_or_else(|| {
        TestCaseError::fail(format!(
            "affine_chord_integral(c0 = {}, c1 = {}, s0 = {}, s1 = {}) = None, quadrature {want:e}",
            bits(c0),
            bits(c1),
            bits(s0),
            bits(s1)
        ))
    })?;
    let rel = (got - want).abs() / want;
    let t = tol::CHORD_QUAD_REL;
    report("affine_chord_integral (rel)", rel, t);
    prop_assert!(
        rel <= t,
        "affine_chord_integral(c0 = {}, c1 = {}, s0 = {}, s1 = {}) = {} vs quadrature {}: rel {rel:e} > {t:e}",
        bits(c0),
        bits(c1),
        bits(s0),
        bits(s1),
        bits(got),
        bits(want)
    );
    Ok(())
}

proptest! {
    #![proptest_config(config(512))]

    /// σ_t log-uniform over 18 decades via the optical depth τ = σ_t Δ ∈ [1e-14, 1e4]
    /// and Δ ∈ [1e-6, 1e3]; `s0` up to an optical depth of 600 (the integral stays a
    /// normal number).
    #[test]
    fn chord_integral_matches_quadrature(
        tau in log_uniform(1e-14, 1e4),
        delta in log_uniform(1e-6, 1e3),
        start in 0.0..1.0f64,
    ) {
        let sigma = tau / delta;
        let s0 = start * (600.0 / sigma).min(1e4);
        let s1 = s0 + delta;
        let got = chord_integral(sigma, s0, s1).unwrap();
        let want = affine_reference(0.0, sigma, s0, s1);
        let rel = (got - want).abs() / want;
        let t = tol::CHORD_QUAD_REL;
        report("chord_integral (rel)", rel, t);
        prop_assert!(
            rel <= t,
            "chord_integral(σ = {}, {}, {}) = {} vs quadrature {}: rel {rel:e} > {t:e}",
            bits(sigma), bits(s0), bits(s1), bits(got), bits(want)
        );
    }

    /// `c1` of both signs with `|c1| Δ ∈ [1e-14, 1e4]`, `c0` chosen so the largest
    /// integrand value is `e^{-e_max}`, `e_max ∈ [-300, 300]`; `s0` of either sign.
    #[test]
    fn affine_chord_integral_matches_quadrature(
        tau in log_uniform(1e-14, 1e4),
        delta in log_uniform(1e-6, 1e3),
        negative in any::<bool>(),
        offset in -1.0..1.0f64,
        e_max in -300.0..300.0f64,
    ) {
        let c1 = if negative { -tau / delta } else { tau / delta };
        let s0 = offset * delta.max(1.0) * 10.0;
        let s1 = s0 + delta;
        let heavy = if c1 >= 0.0 { s0 } else { s1 };
        let c0 = e_max - c1 * heavy;
        check_affine(c0, c1, s0, s1)?;
    }

    /// σ_t = 0 gives exactly Δ; c1 = 0 gives Δ e^{-c0} to the rounding of one product
    /// and one `exp` (the reference is the same product, with std's `exp`).
    #[test]
    fn zero_rate_is_exact(
        s0 in 0.0..1e3f64,
        delta in log_uniform(1e-300, 1e6),
        c0 in -700.0..700.0f64,
    ) {
        let s1 = s0 + delta;
        prop_assert_eq!(chord_integral(0.0, s0, s1), Some(s1 - s0), "s0 = {}, s1 = {}", bits(s0), bits(s1));
        let got = affine_chord_integral(c0, 0.0, s0, s1).unwrap();
        let want = (s1 - s0) * (-c0).exp();
        prop_assert!(
            (got - want).abs() <= tol::CHORD_C1_ZERO_REL * want,
            "c0 = {}, s0 = {}, s1 = {}: {} vs {}", bits(c0), bits(s0), bits(s1), bits(got), bits(want)
        );
    }
}

/// Hand-picked extremes of `c1 Δ`: subnormal, the 1e-16 where `1 - e^{-x}` loses every
/// digit, the 700 where `e^{-x}` nears underflow, and 1e4; both signs.
#[test]
fn affine_chord_integral_extremes() {
    for &x in &[5e-324, 1e-300, 1e-16, 1e-8, 0.5, 1.0, 30.0, 700.0, 1e4] {
        for &sign in &[1.0, -1.0] {
            for &(s0, delta) in &[(0.0, 1.0), (2.5, 1e-3), (-7.0, 40.0)] {
                let c1 = sign * x / delta;
                let heavy = if c1 >= 0.0 { s0 } else { s0 + delta };
                let c0 = -c1 * heavy;
                check_affine(c0, c1, s0, s0 + delta).unwrap();
            }
        }
    }
}

// =====================================================================================
// 2. Chords against brute-force membership
// =====================================================================================

/// Dense samples along each segment for the length check.
const DENSE: usize = 4096;

/// Compares a routine's chord with the inside interval of an independent predicate.
///
/// The predicate's interval is found by bisection from an inside seed (the first of
/// `seeds`, the routine's midpoint, or a dense sample that is inside); each endpoint
/// tolerance is the bisection width plus the zero shift of every nearly active
/// constraint for an error `CHORD_ENDPOINT_ULPS · ε · (magnitudes)` in it, i.e. the
/// conditioning of that endpoint (`err / |g'|`, or `√(2 err / g'')` at a tangency). The
/// length must also agree with the dense-sample count to `2h` plus those tolerances.
fn check_chord(
    region: &dyn Region,
    seg: &Segment,
    got: Option<(f64, f64)>,
    seeds: &[f64],
    what: &str,
) -> Result<(), TestCaseError> {
    let (o, w, s_min, s_max) = (seg.origin(), seg.dir(), seg.s_min(), seg.s_max());
    let k = tol::CHORD_ENDPOINT_ULPS * EPS;
    let ctx = || {
        format!(
            "{what}: o = {}, w = {}, s ∈ [{}, {}], routine {got:?}",
            vbits(o),
            vbits(w),
            bits(s_min),
            bits(s_max)
        )
    };
    let (dense_len, h) = quad::dense_length(region, o, w, s_min, s_max, DENSE);
    let mut candidates: Vec<f64> = seeds.to_vec();
    if let Some((a, b)) = got {
        candidates.push(0.5 * (a + b));
    }
    if dense_len > 0.0 {
        let first = (0..DENSE)
            .map(|i| s_min + (i as f64 + 0.5) * h)
            .find(|&s| region.inside(o, w, s))
            .unwrap();
        candidates.push(first);
    }
    let seed = candidates
        .into_iter()
        .find(|&s| s >= s_min && s <= s_max && region.inside(o, w, s));
    match seed {
        None => {
            // Nothing inside that we can find: the routine may only report a chord that
            // is within its endpoints' conditioning of empty.
            if let Some((a, b)) = got {
                let slack = quad::endpoint_tolerance(region, o, w, a, 0.0, k)
                    + quad::endpoint_tolerance(region, o, w, b, 0.0, k);
                prop_assert!(
                    b - a <= slack,
                    "{}: predicate finds no inside point, chord length {:e} > {slack:e}",
                    ctx(),
                    b - a
                );
            }
        }
        Some(seed) => {
            let (lo, hi): (Endpoint, Endpoint) =
                quad::inside_interval(region, o, w, s_min, s_max, seed, k);
            let true_len = hi.s - lo.s;
            match got {
                None => prop_assert!(
                    true_len <= lo.tol + hi.tol,
                    "{}: routine None, predicate chord [{}, {}] (tol {:e}, {:e})",
                    ctx(),
                    bits(lo.s),
                    bits(hi.s),
                    lo.tol,
                    hi.tol
                ),
                Some((a, b)) => {
                    let ea = (a - lo.s).abs();
                    let eb = (b - hi.s).abs();
                    report(
                        &format!("{what} endpoints vs own tolerance"),
                        (ea / lo.tol.max(f64::MIN_POSITIVE))
                            .max(eb / hi.tol.max(f64::MIN_POSITIVE)),
                        1.0,
                    );
                    prop_assert!(
                        ea <= lo.tol && eb <= hi.tol,
                        "{}: predicate chord [{}, {}], errors {ea:e} (tol {:e}), {eb:e} (tol {:e})",
                        ctx(),
                        bits(lo.s),
                        bits(hi.s),
                        lo.tol,
                        hi.tol
                    );
                }
            }
            let len = got.map_or(0.0, |(a, b)| b - a);
            let slack = 2.0 * h + lo.tol + hi.tol;
            prop_assert!(
                (len - dense_len).abs() <= slack,
                "{}: length {len:e} vs dense count {dense_len:e} (slack {slack:e})",
                ctx()
            );
        }
    }
    Ok(())
}

/// A geometric scale: 1 near the origin, or features of 1e-3 at coordinates 1e6.
fn frame_scale(far: bool, centre_dir: DVec3) -> (DVec3, f64) {
    if far {
        (centre_dir * 1.3e6, 1e-3)
    } else {
        (centre_dir * 0.7, 1.0)
    }
}

/// A direction at angle `theta` (signed) from the plane ⟂ `n`, around the in-plane
/// unit direction `u`: grazing for tiny `theta`.
fn grazing(u: DVec3, n: DVec3, theta: f64) -> DVec3 {
    (u * theta.cos() + n * theta.sin()).normalize()
}

proptest! {
    #![proptest_config(config(256))]

    /// Balls: impact parameter from the centre (inside, near-tangent down to
    /// `1 - 1e-14` of `r`, or missing), segment ends anywhere around the ball.
    #[test]
    fn ball_chord_matches_predicate(
        far in any::<bool>(),
        cdir in quad::unit_vector(),
        w in quad::unit_vector(),
        r_rel in log_uniform(1e-2, 1e2),
        impact in prop_oneof![0.0..1.2f64, log_uniform(1e-14, 1e-1).prop_map(|e| 1.0 - e)],
        phi in 0.0..(2.0 * PI),
        t0 in 0.0..4.0f64,
        back in 0.0..1.2f64,
        fwd in prop_oneof![log_uniform(1e-6, 1e-1), 0.0..4.0f64],
    ) {
        let (c, scale) = frame_scale(far, cdir);
        let r = r_rel * scale;
        let (e1, e2) = quad::perpendicular_pair(w);
        let closest = c + (e1 * phi.cos() + e2 * phi.sin()) * (impact * r);
        let o = closest - w * (t0 * r);
        let (s_min, s_max) = (back * t0 * r, ((t0 + fwd) * r).max(back * t0 * r));
        let seg = Segment::new(o, w, s_min, s_max).unwrap();
        let got = ball_chord(&seg, c, r).map(|ch| (ch.s_minus, ch.s_plus));
        let region = quad::Ball { c, r };
        check_chord(&region, &seg, got, &[t0 * r], "ball_chord")?;
    }

    /// Cylinders: random or nearly axial rays (angle to the axis down to 1e-9), rays
    /// exactly along the axis (the parallel branch), entering through the side or caps.
    #[test]
    fn cylinder_chord_matches_predicate(
        far in any::<bool>(),
        cdir in quad::unit_vector(),
        axis in quad::unit_vector(),
        len_rel in log_uniform(1e-2, 1e2),
        r_rel in log_uniform(1e-2, 1e1),
        t_frac in -0.2..1.2f64,
        rho in 0.0..1.2f64,
        phi in 0.0..(2.0 * PI),
        dir_kind in 0..3u8,
        wrand in quad::unit_vector(),
        theta in log_uniform(1e-9, 1.0),
        psi in 0.0..(2.0 * PI),
        t0 in 0.0..2.0f64,
        back in 0.0..1.0f64,
        fwd in 0.0..2.0f64,
    ) {
        let (c, scale) = frame_scale(far, cdir);
        let (len, r) = (len_rel * scale, r_rel * scale);
        let (e1, e2) = quad::perpendicular_pair(axis);
        let x0 = c + axis * (t_frac * len) + (e1 * phi.cos() + e2 * phi.sin()) * (rho * r);
        let w = match dir_kind {
            0 => wrand,
            1 => grazing(axis, e1 * psi.cos() + e2 * psi.sin(), theta),
            _ => axis,
        };
        let d = len + 2.0 * r;
        let o = x0 - w * (t0 * d);
        let (s_min, s_max) = (back * t0 * d, (t0 + fwd) * d);
        let seg = Segment::new(o, w, s_min, s_max).unwrap();
        let got = cylinder_chord(&seg, c, axis, len, r).map(|ch| (ch.s_minus, ch.s_plus));
        let region = quad::Cylinder { c, axis, len, r };
        check_chord(&region, &seg, got, &[t0 * d], "cylinder_chord")?;
    }

    /// Rays exactly along an axis that is exactly unit (`w_c × w = 0`): the parallel
    /// branch, inside the radius for all of the range or nowhere, clipped by the caps.
    #[test]
    fn cylinder_chord_parallel_rays(
        axis_pick in 0..4usize,
        len in log_uniform(1e-2, 1e2),
        r in log_uniform(1e-2, 1e1),
        rho in prop_oneof![0.0..0.95f64, 1.05..1.5f64],
        phi in 0.0..(2.0 * PI),
        t_frac in -0.5..1.5f64,
        back in 0.0..2.0f64,
        fwd in 0.0..2.0f64,
        reverse in any::<bool>(),
    ) {
        let axis = [DVec3::X, DVec3::Y, DVec3::Z, DVec3::NEG_Z][axis_pick];
        let c = DVec3::new(0.5, -0.25, 2.0);
        let (e1, e2) = quad::perpendicular_pair(axis);
        let x0 = c + axis * (t_frac * len) + (e1 * phi.cos() + e2 * phi.sin()) * (rho * r);
        let w = if reverse { -axis } else { axis };
        let o = x0 - w * (back * len);
        let seg = Segment::new(o, w, 0.0, (back + fwd) * len).unwrap();
        let got = cylinder_chord(&seg, c, axis, len, r);
        if rho > 1.0 {
            prop_assert!(got.is_none(), "axial ray at {} r from the axis got {got:?}", bits(rho));
        }
        let region = quad::Cylinder { c, axis, len, r };
        check_chord(&region, &seg, got.map(|ch| (ch.s_minus, ch.s_plus)), &[back * len], "cylinder_chord parallel")?;
    }

    /// Prisms (`Parallelogram::slab_chord`): edges at angles down to 1e-9 rad, slab
    /// half-widths from 1e-6 of the edges, rays grazing the plane down to 1e-9 rad; the
    /// foot-point coordinates `α(s)`, `β(s)` checked against Cramer's rule too.
    #[test]
    fn slab_chord_matches_predicate(
        far in any::<bool>(),
        cdir in quad::unit_vector(),
        wa in quad::unit_vector(),
        up in quad::unit_vector(),
        edge_angle in log_uniform(1e-9, PI / 2.0),
        ta in log_uniform(1e-2, 1.0),
        tb in log_uniform(1e-2, 1.0),
        r_rel in log_uniform(1e-6, 1.0),
        coords in (-0.2..1.2f64, -0.2..1.2f64, -1.2..1.2f64),
        dir_kind in 0..2u8,
        wrand in quad::unit_vector(),
        theta in log_uniform(1e-9, 1.0),
        theta_neg in any::<bool>(),
        psi in 0.0..(2.0 * PI),
        t0 in 0.0..2.0f64,
        back in 0.0..1.0f64,
        fwd in 0.0..2.0f64,
    ) {
        let (p, scale) = frame_scale(far, cdir);
        let (e1, e2) = quad::perpendicular_pair(wa);
        let side = (e1 * up.dot(e1) + e2 * up.dot(e2)).try_normalize().unwrap_or(e1);
        let wb = wa * edge_angle.cos() + side * edge_angle.sin();
        let (a, b) = (wa * (ta * scale), wb * (tb * scale));
        let r = r_rel * scale;
        let Some(plane) = Parallelogram::new(p, a, b) else {
            return Err(TestCaseError::fail(format!("Parallelogram::new refused edges at {edge_angle:e} rad")));
        };
        let region = Polytope::prism(p, a, b, r);
        let n = region.cols[2];
        let x0 = p + a * coords.0 + b * coords.1 + n * (coords.2 * r);
        let w = if dir_kind == 0 {
            wrand
        } else {
            let (u1, u2) = quad::perpendicular_pair(n);
            grazing(u1 * psi.cos() + u2 * psi.sin(), n, if theta_neg { -theta } else { theta })
        };
        let d = (ta + tb) * scale + 2.0 * r;
        let o = x0 - w * (t0 * d);
        let (s_min, s_max) = (back * t0 * d, (t0 + fwd) * d);
        let seg = Segment::new(o, w, s_min, s_max).unwrap();
        let got = plane.slab_chord(&seg, r);
        check_chord(&region, &seg, got.map(|c| (c.chord.s_minus, c.chord.s_plus)), &[t0 * d], "slab_chord")?;
        // The same chord from the segment's origin as a precomputed viewpoint.
        let viewed = plane.viewpoint(o, r).slab_chord(&seg);
        check_chord(&region, &seg, viewed.map(|c| (c.chord.s_minus, c.chord.s_plus)), &[t0 * d], "Viewpoint::slab_chord")?;
        if let Some(sc) = got {
            let s = sc.chord.lerp(0.5);
            let want = region.coords(seg.at(s));
            let cons = region.constraints(o, w, s);
            for (i, (name, aff)) in [("alpha", sc.alpha()), ("beta", sc.beta())].into_iter().enumerate() {
                let err = (aff.at(s) - want[i]).abs();
                let t = 2.0 * tol::CHORD_ENDPOINT_ULPS * EPS * cons[2 * i].err;
                prop_assert!(err <= t, "slab_chord {name}({}) = {} vs Cramer {}: {err:e} > {t:e}; o = {}, w = {}",
                    bits(s), bits(aff.at(s)), bits(want[i]), vbits(o), vbits(w));
            }
        }
    }

    /// Rays parallel to the slab's faces (`w · n̂` exactly 0): the chord is all of what
    /// the side faces allow or nothing, decided by the constant height.
    #[test]
    fn slab_chord_parallel_rays(
        ta in log_uniform(1e-2, 1.0),
        tb in log_uniform(1e-2, 1.0),
        edge_angle in 1e-3..(PI - 1e-3),
        r in log_uniform(1e-6, 1.0),
        coords in (-0.2..1.2f64, -0.2..1.2f64),
        height in prop_oneof![-0.95..0.95f64, 1.05..1.5f64, -1.5..-1.05f64],
        phi in 0.0..(2.0 * PI),
        t0 in 0.0..3.0f64,
        fwd in 0.0..3.0f64,
        axis_ray in any::<bool>(),
    ) {
        let p = DVec3::new(0.25, -0.5, 0.125);
        let (a, b) = (DVec3::X * ta, DVec3::new(edge_angle.cos(), edge_angle.sin(), 0.0) * tb);
        let plane = Parallelogram::new(p, a, b).unwrap();
        let region = Polytope::prism(p, a, b, r);
        let w = if axis_ray { DVec3::X } else { DVec3::new(phi.cos(), phi.sin(), 0.0) };
        let x0 = p + a * coords.0 + b * coords.1 + DVec3::Z * (height * r);
        let o = x0 - w * t0;
        let seg = Segment::new(o, w, 0.0, t0 + fwd).unwrap();
        let viewed = plane.viewpoint(o, r).slab_chord(&seg);
        for (got, name) in [(plane.slab_chord(&seg, r), "slab_chord parallel"), (viewed, "Viewpoint::slab_chord parallel")] {
            if height.abs() > 1.0 {
                prop_assert!(got.is_none(), "{name}: ray outside the slab (h = {} r) got {got:?}", bits(height));
            }
            check_chord(&region, &seg, got.map(|c| (c.chord.s_minus, c.chord.s_plus)), &[t0], name)?;
        }
    }

    /// Parallelepipeds: random edges, the third edge nearly coplanar with the first two
    /// (down to 1e-9 rad), random and grazing rays.
    #[test]
    fn parallelepiped_chord_matches_predicate(
        far in any::<bool>(),
        cdir in quad::unit_vector(),
        ea in quad::unit_vector(),
        eb in quad::unit_vector(),
        ed in quad::unit_vector(),
        flat in prop_oneof![Just(None), log_uniform(1e-9, 1.0).prop_map(Some)],
        lens in (log_uniform(1e-2, 1.0), log_uniform(1e-2, 1.0), log_uniform(1e-2, 1.0)),
        coords in (-0.2..1.2f64, -0.2..1.2f64, -0.2..1.2f64),
        wrand in quad::unit_vector(),
        t0 in 0.0..2.0f64,
        back in 0.0..1.0f64,
        fwd in 0.0..2.0f64,
    ) {
        let (p, scale) = frame_scale(far, cdir);
        let n_ab = ea.cross(eb);
        prop_assume!(n_ab.length() > 1e-3);
        let n_ab = n_ab.normalize();
        let ed = match flat {
            None => ed,
            Some(angle) => {
                let inplane = (ed - n_ab * ed.dot(n_ab)).try_normalize().unwrap_or(ea);
                inplane * angle.cos() + n_ab * angle.sin()
            }
        };
        let (a, b, d) = (ea * (lens.0 * scale), eb * (lens.1 * scale), ed * (lens.2 * scale));
        let Some(vol) = Parallelepiped::new(p, a, b, d) else {
            return Err(TestCaseError::fail(format!("Parallelepiped::new refused {flat:?}")));
        };
        let region = Polytope::parallelepiped(p, a, b, d);
        let x0 = p + a * coords.0 + b * coords.1 + d * coords.2;
        let w = wrand;
        let diam = (lens.0 + lens.1 + lens.2) * scale;
        let o = x0 - w * (t0 * diam);
        let seg = Segment::new(o, w, back * t0 * diam, (t0 + fwd) * diam).unwrap();
        let got = vol.chord(&seg);
        check_chord(&region, &seg, got.map(|c| (c.chord.s_minus, c.chord.s_plus)), &[t0 * diam], "Parallelepiped::chord")?;
        if let Some(bc) = got {
            let s = bc.chord.lerp(0.5);
            let want = region.coords(seg.at(s));
            let cons = region.constraints(o, w, s);
            for i in 0..3 {
                let err = (bc.coords[i].at(s) - want[i]).abs();
                let t = 2.0 * tol::CHORD_ENDPOINT_ULPS * EPS * cons[2 * i].err;
                prop_assert!(err <= t, "Parallelepiped coords[{i}]({}) = {} vs Cramer {}: {err:e} > {t:e}",
                    bits(s), bits(bc.coords[i].at(s)), bits(want[i]));
            }
        }
    }

    /// Axis-aligned boxes with rays in a coordinate plane or along an axis: rates
    /// exactly 0, all-or-nothing per pair of faces.
    #[test]
    fn parallelepiped_parallel_rays(
        lens in (log_uniform(1e-2, 1.0), log_uniform(1e-2, 1.0), log_uniform(1e-2, 1.0)),
        coords in (-0.2..1.2f64, -0.2..1.2f64, prop_oneof![0.05..0.95f64, 1.05..1.5f64, -0.5..-0.05f64]),
        phi in 0.0..(2.0 * PI),
        axis_ray in any::<bool>(),
        t0 in 0.0..3.0f64,
        fwd in 0.0..3.0f64,
    ) {
        let p = DVec3::new(-0.375, 0.75, 1.5);
        let (a, b, d) = (DVec3::X * lens.0, DVec3::Y * lens.1, DVec3::Z * lens.2);
        let vol = Parallelepiped::new(p, a, b, d).unwrap();
        let region = Polytope::parallelepiped(p, a, b, d);
        let w = if axis_ray { DVec3::X } else { DVec3::new(phi.cos(), phi.sin(), 0.0) };
        let x0 = p + a * coords.0 + b * coords.1 + d * coords.2;
        let o = x0 - w * t0;
        let seg = Segment::new(o, w, 0.0, t0 + fwd).unwrap();
        let got = vol.chord(&seg);
        if !(0.0..=1.0).contains(&coords.2) {
            prop_assert!(got.is_none(), "ray parallel to the γ faces outside them got {got:?}");
        }
        check_chord(&region, &seg, got.map(|c| (c.chord.s_minus, c.chord.s_plus)), &[t0], "Parallelepiped parallel")?;
    }

    /// `Parallelogram::hit` against Cramer's rule on `[a, b, −w] (α, β, s) = o − p`,
    /// with grazing rays down to 1e-9 rad and edges at angles down to 1e-9 rad.
    #[test]
    fn plane_hit_matches_cramer(
        far in any::<bool>(),
        cdir in quad::unit_vector(),
        wa in quad::unit_vector(),
        up in quad::unit_vector(),
        edge_angle in log_uniform(1e-9, PI / 2.0),
        ta in log_uniform(1e-2, 1.0),
        tb in log_uniform(1e-2, 1.0),
        coords in (-0.2..1.2f64, -0.2..1.2f64),
        dir_kind in 0..2u8,
        wrand in quad::unit_vector(),
        theta in log_uniform(1e-9, 1.0),
        psi in 0.0..(2.0 * PI),
        t0 in 0.0..2.0f64,
        back in 0.0..1.2f64,
        fwd in -0.2..2.0f64,
    ) {
        let (p, scale) = frame_scale(far, cdir);
        let (e1, e2) = quad::perpendicular_pair(wa);
        let side = (e1 * up.dot(e1) + e2 * up.dot(e2)).try_normalize().unwrap_or(e1);
        let wb = wa * edge_angle.cos() + side * edge_angle.sin();
        let (a, b) = (wa * (ta * scale), wb * (tb * scale));
        let plane = Parallelogram::new(p, a, b).unwrap();
        let n = a.cross(b).normalize();
        let w = if dir_kind == 0 {
            wrand
        } else {
            let (u1, u2) = quad::perpendicular_pair(n);
            grazing(u1 * psi.cos() + u2 * psi.sin(), n, theta)
        };
        let x0 = p + a * coords.0 + b * coords.1;
        let d = (ta + tb) * scale;
        let o = x0 - w * (t0 * d);
        let (s_min, s_max) = (back * t0 * d, ((t0 + fwd) * d).max(back * t0 * d));
        let seg = Segment::new(o, w, s_min, s_max).unwrap();
        let cols = [a, b, -w];
        let Some(x) = quad::solve3(cols, o - p) else { return Ok(()) };
        let duals = quad::dual_norms(cols);
        // Componentwise residual magnitude, plus the crate frame's documented
        // accuracy (normal and duals to ε |a||b|/|a × b|) applied to o − p.
        let frame_cond = a.length() * b.length() / a.cross(b).length();
        let resid = o.length() + p.length() + x[0].abs() * a.length() + x[1].abs() * b.length() + x[2].abs()
            + frame_cond * ((o - p).length() + x[2].abs());
        let err = duals.map(|dn| tol::CHORD_ENDPOINT_ULPS * EPS * dn * resid);
        let margins = [
            (x[0], err[0]), (1.0 - x[0], err[0]),
            (x[1], err[1]), (1.0 - x[1], err[1]),
            (x[2] - s_min, err[2]), (s_max - x[2], err[2]),
        ];
        let clearly_in = margins.iter().all(|&(m, e)| m > e);
        let clearly_out = margins.iter().any(|&(m, e)| m < -e);
        let got = plane.hit(&seg);
        let ctx = format!("o = {}, w = {}, p = {}, a = {}, b = {}, s ∈ [{}, {}]; Cramer (α, β, s) = ({}, {}, {}), err {err:?}",
            vbits(o), vbits(w), vbits(p), vbits(a), vbits(b), bits(s_min), bits(s_max), bits(x[0]), bits(x[1]), bits(x[2]));
        if clearly_in {
            prop_assert!(got.is_some(), "hit missed: {ctx}");
        }
        if clearly_out {
            prop_assert!(got.is_none(), "hit outside reported {got:?}: {ctx}");
        }
        if let Some(hit) = got {
            let e = [(hit.alpha - x[0]).abs(), (hit.beta - x[1]).abs(), (hit.s - x[2]).abs()];
            report("Parallelogram::hit vs own tolerance", (0..3).map(|i| e[i] / err[i]).fold(0.0, f64::max), 1.0);
            prop_assert!(e[0] <= err[0] && e[1] <= err[1] && e[2] <= err[2], "hit {hit:?} errors {e:?}: {ctx}");
        }
    }
}

/// A ray in the slab's top face, at exactly `h = r`: the support is closed, so the
/// chord is the side faces' `[1, 2]` (hand-derived: `x ∈ [0, 1]` from `x = s − 1`).
#[test]
fn slab_chord_on_the_face_is_inside() {
    let plane = Parallelogram::new(DVec3::ZERO, DVec3::X, DVec3::Y).unwrap();
    let seg = Segment::new(DVec3::new(-1.0, 0.5, 0.5), DVec3::X, 0.0, 3.0).unwrap();
    let c = plane.slab_chord(&seg, 0.5).unwrap().chord;
    assert_eq!((c.s_minus, c.s_plus), (1.0, 2.0));
}

// =====================================================================================
// 3. Kernel normalisation
// =====================================================================================

/// `∫ K1 dx`, `∫ K2 2πρ dρ`, `∫ K3 4πρ² dρ` over `[0, r]` (K1 over `[-r, r]`), split at
/// the support radius `r`, where the box kernel jumps (the definition: support
/// `d ≤ r`); the mass beyond `r` is integrated separately and must be 0.
fn kernel_masses(kernel: Kernel, r: f64) -> [(f64, f64); 3] {
    let k1 = |x: f64| kernel.k1(x, r).unwrap();
    let k2 = |x: f64| kernel.k2(x, r).unwrap() * 2.0 * PI * x;
    let k3 = |x: f64| kernel.k3(x, r).unwrap() * 4.0 * PI * x * x;
    let rel = tol::QUAD_TARGET_REL;
    [
        (
            quad::de(&k1, -r, r, rel),
            quad::de_raw(&k1, r, 3.0 * r, 0.0) + quad::de_raw(&k1, -3.0 * r, -r, 0.0),
        ),
        (
            quad::de(&k2, 0.0, r, rel),
            quad::de_raw(&k2, r, 3.0 * r, 0.0),
        ),
        (
            quad::de(&k3, 0.0, r, rel),
            quad::de_raw(&k3, r, 3.0 * r, 0.0),
        ),
    ]
}

proptest! {
    #![proptest_config(config(128))]

    /// Radii log-uniform over 24 decades.
    #[test]
    fn kernels_are_normalised(r in log_uniform(1e-12, 1e12)) {
        for kernel in [Kernel::Box, Kernel::Epanechnikov] {
            for (dim, (mass, outside)) in kernel_masses(kernel, r).into_iter().enumerate() {
                report("kernel mass (rel)", (mass - 1.0).abs(), tol::KERNEL_MASS_REL);
                prop_assert!((mass - 1.0).abs() <= tol::KERNEL_MASS_REL,
                    "{kernel:?} K{}: mass {} at r = {}", dim + 1, bits(mass), bits(r));
                prop_assert!(outside == 0.0, "{kernel:?} K{}: mass {outside:e} beyond r = {}", dim + 1, bits(r));
            }
            // The closed support: d = r is inside, d = r (1 + 2ε) outside.
            let beyond = r * (1.0 + 2.0 * EPS);
            prop_assert!(kernel.k3(beyond, r) == Some(0.0) && kernel.k1(-beyond, r) == Some(0.0));
            if kernel == Kernel::Box {
                prop_assert!(kernel.k2(r, r).unwrap() > 0.0);
            }
        }
    }
}

// =====================================================================================
// 4. Phase normalisation and mean cosine
// =====================================================================================

/// Breakpoints in `x = 1 ∓ cos ∈ [0, 2]` (distance from the peak): `0`, then
/// `w 2^k` from `w = (1 − |g|)²/8` (the HG peak width in `x` is `(1−|g|)²/(2|g|)`) up to 2.
/// On `[x, 2x]` the denominator `(1−|g|)² + 2|g| x` changes by at most a factor 2 and its
/// zero, at `x < 0`, is at least the piece's length away: DE converges fast there.
fn peak_breaks(g: f64) -> Vec<f64> {
    let mut out = vec![0.0, 2.0];
    let mut x = (1.0 - g.abs()).powi(2) / 8.0;
    while x < 2.0 {
        out.push(x);
        x *= 2.0;
    }
    out
}

/// `(∫ 2π f dcos, ∫ 2π cos f dcos)` of `eval(cos)`, integrated in `x = 1 ∓ cos` over
/// `peak_breaks`, with `cos = 1 ∓ x` formed at each node.
fn phase_moments(phase: &impl Phase, g: f64) -> (f64, f64) {
    let sign = if g >= 0.0 { 1.0 } else { -1.0 };
    let cos = |x: f64| sign * (1.0 - x);
    let f0 = |x: f64| 2.0 * PI * phase.eval(cos(x)).unwrap();
    let f1 = |x: f64| 2.0 * PI * cos(x) * phase.eval(cos(x)).unwrap();
    let breaks = peak_breaks(g);
    (
        quad::de_pieces(&f0, &breaks, tol::QUAD_TARGET_REL),
        quad::de_pieces(&f1, &breaks, tol::QUAD_TARGET_REL),
    )
}

fn check_hg(g: f64) -> Result<(), TestCaseError> {
    let hg = HenyeyGreenstein::new(g).unwrap();
    // `eval(cos)`: cos = 1 ∓ x rounds by ≤ ε/2 where f_p's relative sensitivity to cos
    // is ≤ 3|g| / (1 − |g|)²; that conditioning is part of the tolerance.
    let (mass, mean) = phase_moments(&hg, g);
    let cond = tol::PHASE_COS_ROUNDING_ULPS * EPS * g.abs() / (1.0 - g.abs()).powi(2);
    let t_mass = tol::PHASE_MASS_REL + cond;
    report("HG eval mass", (mass - 1.0).abs(), t_mass);
    prop_assert!(
        (mass - 1.0).abs() <= t_mass,
        "HG g = {}: ∫2π f = {} (tol {t_mass:e})",
        bits(g),
        bits(mass)
    );
    let t_mean = tol::PHASE_MEAN_ABS + cond;
    report("HG eval mean cosine (abs)", (mean - g).abs(), t_mean);
    prop_assert!(
        (mean - g).abs() <= t_mean,
        "HG g = {}: ∫2π cos f = {} (tol {t_mean:e})",
        bits(g),
        bits(mean)
    );

    // `eval_one_minus_cos(x)` takes x exactly for g ≥ 0: normalisation, and the first
    // moment of x, `∫ 2π (1 − cos) f = 1 − g`, which resolves `1 − g` to relative
    // accuracy even at g = 0.9999. For g < 0 the peak is at cos = −1 and the argument
    // `1 − cos = 2 − x` rounds by ≤ ε/2 like `cos` above: the mass then has the same
    // conditioning term, and the moment's error is ≤ ∫ 2π f x · 1.5|g| ε / d ≤ 0.75 ε
    // absolute (x/d ≤ 1/(2|g|)), i.e. relative `PHASE_COS_ROUNDING_ULPS ε / (2 (1 − |g|))`.
    let back = g < 0.0;
    let (cond_mass, cond_moment) = if back {
        (
            cond,
            tol::PHASE_COS_ROUNDING_ULPS * EPS / (2.0 * (1.0 - g.abs())),
        )
    } else {
        (0.0, 0.0)
    };
    let f = |x: f64| {
        hg.eval_one_minus_cos(if back { 2.0 - x } else { x })
            .unwrap()
    };
    let breaks = peak_breaks(g);
    let mass = quad::de_pieces(&|x: f64| 2.0 * PI * f(x), &breaks, tol::QUAD_TARGET_REL);
    let moment = quad::de_pieces(&|x: f64| 2.0 * PI * x * f(x), &breaks, tol::QUAD_TARGET_REL);
    let want = 1.0 - g.abs();
    let t_mass = tol::PHASE_MASS_REL + cond_mass;
    report(
        if back {
            "HG eval_one_minus_cos mass, g < 0"
        } else {
            "HG eval_one_minus_cos mass, g ≥ 0"
        },
        (mass - 1.0).abs(),
        t_mass,
    );
    prop_assert!(
        (mass - 1.0).abs() <= t_mass,
        "HG g = {}: ∫2π f(1−cos) = {} (tol {t_mass:e})",
        bits(g),
        bits(mass)
    );
    let rel = (moment - want).abs() / want;
    let t_moment = tol::PHASE_MOMENT_REL + cond_moment;
    report(
        if back {
            "HG 1 - |mean cosine| (rel), g < 0"
        } else {
            "HG 1 - mean cosine (rel), g ≥ 0"
        },
        rel,
        t_moment,
    );
    prop_assert!(
        rel <= t_moment,
        "HG g = {}: ∫2π (1∓cos) f = {} vs 1 − |g| = {}",
        bits(g),
        bits(moment),
        bits(want)
    );
    Ok(())
}

proptest! {
    #![proptest_config(config(128))]

    /// `1 − |g|` log-uniform down to 1e-4 and `|g|` log-uniform down to 1e-12, both signs.
    #[test]
    fn hg_is_normalised_with_mean_g(
        m in prop_oneof![log_uniform(1e-4, 1.0).prop_map(|x| 1.0 - x), log_uniform(1e-12, 0.9999)],
        negative in any::<bool>(),
    ) {
        check_hg(if negative { -m } else { m })?;
    }
}

/// The named points of the sweep: ±0.9999, ±1e-9, 0 and a few in between.
#[test]
fn hg_named_points() {
    for &g in &[
        0.9999, -0.9999, 0.999, -0.99, 0.9, -0.5, 0.3, 1e-9, -1e-9, 0.0,
    ] {
        check_hg(g).unwrap();
    }
}

#[test]
fn isotropic_is_normalised_with_mean_zero() {
    let (mass, mean) = phase_moments(&Isotropic, 0.0);
    assert!((mass - 1.0).abs() <= tol::PHASE_MASS_REL, "{}", bits(mass));
    assert!(mean.abs() <= tol::PHASE_MEAN_ABS, "{}", bits(mean));
    assert_eq!(Isotropic.eval(0.3), Some(INV_4PI));
}

// =====================================================================================
// 5. Q-B1D against a 3D integral
// =====================================================================================
//
// An orthographic camera: segments `y(s) = o + x t1 + y t2 + s w_c`, `s ∈ [0, S]`, with
// `(t1, t2, w_c)` orthonormal, one per offset `(x, y)`. With the visibility always 1 the
// control variate is the analytic chord integral, so per segment
//
//   Q(x, y) = C / (2r J) ∫ 1[y(s) ∈ P] Tr(s) T ds,   C = σ_s² f_p(w_b · −w_c) Φ,
//   J = |w_a × w_b|,
//
// P the prism `p + α a + β b + h n̂`, `α, β ∈ [0, 1]`, `|h| ≤ r`, and `T` the edges'
// throughput `e^{−(k_a t_a α + k_b t_b β)}` (1 for short edges). The map
// `(x, y, s) ↦ X = o + x t1 + y t2 + s w_c` is an isometry (Jacobian 1), so
//
//   ∫∫ Q dx dy = C / (2r J) ∫_P Tr(s(X)) T dV,   s(X) = (X − o) · w_c,
//
// and with `X = p + α a + β b + h n̂`, `dV = |det[a, b, n̂]| dα dβ dh = |a × b| dα dβ dh`:
//
//   ∫∫ Q dx dy = C / (2r J) ∫_0^1 ∫_0^1 ∫_{−r}^{r} Tr(s(X)) T(α, β) |a × b| dh dβ dα.
//
// The left side is a 2D quadrature of `qb1d` values: `Q` is continuous with kinks where
// the line of sight crosses the projection of a prism edge, so the outer integral over
// `x` is split at the projected vertices and the inner one over `y` at the crossings of
// the projected edges (computed here from the vertices, not by the crate). The right
// side is a nested 3D quadrature of a smooth integrand.

/// A photon plane and medium for the Q-B1D tests.
struct PlaneCase {
    medium: Medium<HenyeyGreenstein>,
    plane: PhotonPlane,
    g: f64,
    p: DVec3,
    a: DVec3,
    b: DVec3,
    decay: [f64; 2],
    weight: f64,
}

impl PlaneCase {
    #[allow(clippy::too_many_arguments)]
    fn new(
        p: DVec3,
        wa: DVec3,
        wb: DVec3,
        lens: (f64, f64),
        sigma_t: f64,
        albedo: f64,
        g: f64,
        long: (bool, bool),
        weight: f64,
    ) -> Option<Self> {
        let sigma_s = sigma_t * albedo;
        let medium = Medium::new(sigma_s, sigma_t - sigma_s, HenyeyGreenstein::new(g)?)?;
        let st = medium.sigma_t();
        let ea = if long.0 {
            Edge::long(wa, lens.0, st)
        } else {
            Edge::short(wa, lens.0)
        };
        let eb = if long.1 {
            Edge::long(wb, lens.1, st)
        } else {
            Edge::short(wb, lens.1)
        };
        let plane = PhotonPlane::new(p, ea, eb, weight)?;
        Some(Self {
            medium,
            plane,
            g,
            p,
            a: wa * lens.0,
            b: wb * lens.1,
            decay: [ea.decay, eb.decay],
            weight,
        })
    }

    /// `C / (2r J)` from the test's own HG formula and `J = |a × b| / (|a| |b|)`, with
    /// the relative conditioning of the phase value (`QB1D_PHASE_ULPS`).
    fn prefactor(&self, w_c: DVec3, r: f64) -> (f64, f64) {
        let s = self.medium.sigma_s();
        let (g, cos) = (self.g, -self.b.normalize().dot(w_c));
        let f = quad::hg_reference(g, cos);
        let d = 1.0 + g * g - 2.0 * g * cos;
        let cond = tol::QB1D_PHASE_ULPS * EPS * (1.0 + g * g + 2.0 * (g * cos).abs()) / d;
        let j = self.a.cross(self.b).length() / (self.a.length() * self.b.length());
        (s * s * f * self.weight / (2.0 * r * j), cond)
    }

    /// The edge exponent `k_a |a| α + k_b |b| β`.
    fn edge_exponent(&self, alpha: f64, beta: f64) -> f64 {
        self.decay[0] * self.a.length() * alpha + self.decay[1] * self.b.length() * beta
    }

    fn qb1d_value(&self, seg: &Segment, r: f64) -> f64 {
        qb1d(
            &self.medium,
            &self.plane,
            seg,
            r,
            &[0.5],
            ChordSampling::ControlVariate,
            |_, _, _| true,
        )
        .map_or(0.0, |c| c.value)
    }
}

/// Pieces per unit of optical depth spanned: keeps each piece's exponential variation
/// below e² in the 2D and 3D quadratures.
fn depth_pieces(depth: f64) -> usize {
    (depth / 2.0).ceil().clamp(1.0, 16.0) as usize
}

/// `∫∫ Q dx dy` over the orthographic family, split at the projected prism edges.
fn family_integral(case: &PlaneCase, w_c: DVec3, r: f64) -> f64 {
    let prism = Polytope::prism(case.p, case.a, case.b, r);
    let verts = prism.vertices();
    let centre = case.p + (case.a + case.b) * 0.5;
    let diam = case.a.length() + case.b.length() + 2.0 * r;
    let o = centre - w_c * (2.0 * diam);
    let s_max = 4.0 * diam;
    let (t1, t2) = quad::perpendicular_pair(w_c);
    let proj: Vec<(f64, f64)> = verts
        .iter()
        .map(|v| ((*v - o).dot(t1), (*v - o).dot(t2)))
        .collect();
    let edges = Polytope::edges();
    let sub = depth_pieces(case.medium.sigma_t() * diam);
    let q = |x: f64, y: f64| {
        let seg = Segment::new(o + t1 * x + t2 * y, w_c, 0.0, s_max).unwrap();
        case.qb1d_value(&seg, r)
    };
    let inner = |x: f64| {
        let mut ys: Vec<f64> = Vec::new();
        for &(i, j) in &edges {
            let ((x1, y1), (x2, y2)) = (proj[i], proj[j]);
            if (x1 - x) * (x2 - x) <= 0.0 && x1 != x2 {
                ys.push(y1 + (x - x1) / (x2 - x1) * (y2 - y1));
            }
        }
        if ys.len() < 2 {
            return 0.0;
        }
        ys.sort_by(f64::total_cmp);
        let mut breaks = Vec::new();
        for wnd in ys.windows(2) {
            breaks.extend(quad::uniform_breaks(wnd[0], wnd[1], sub));
        }
        quad::de_pieces(&|y: f64| q(x, y), &breaks, tol::QUAD_TARGET_REL)
    };
    let mut xs: Vec<f64> = proj.iter().map(|v| v.0).collect();
    xs.sort_by(f64::total_cmp);
    let mut breaks = Vec::new();
    for wnd in xs.windows(2) {
        breaks.extend(quad::uniform_breaks(wnd[0], wnd[1], sub));
    }
    quad::de_pieces(&inner, &breaks, tol::QUAD_TARGET_REL)
}

/// `C/(2rJ) ∫∫∫ Tr(s(X)) T |a × b| dh dβ dα` by nested DE.
fn prism_integral(case: &PlaneCase, w_c: DVec3, r: f64) -> f64 {
    let diam = case.a.length() + case.b.length() + 2.0 * r;
    let centre = case.p + (case.a + case.b) * 0.5;
    let o = centre - w_c * (2.0 * diam);
    let n = case.a.cross(case.b).normalize();
    let sigma = case.medium.sigma_t();
    let s_p = (case.p - o).dot(w_c);
    let (ra, rb, rn) = (case.a.dot(w_c), case.b.dot(w_c), n.dot(w_c));
    let rel = tol::QUAD_TARGET_REL;
    let ka = sigma * ra.abs() + case.decay[0] * case.a.length();
    let kb = sigma * rb.abs() + case.decay[1] * case.b.length();
    let (na, nb, nh) = (
        depth_pieces(ka),
        depth_pieces(kb),
        depth_pieces(sigma * rn.abs() * 2.0 * r),
    );
    let f_h = |alpha: f64, beta: f64| {
        let base = s_p + alpha * ra + beta * rb;
        let te = case.edge_exponent(alpha, beta);
        quad::de_pieces(
            &move |h: f64| (-(sigma * (base + h * rn) + te)).exp(),
            &quad::uniform_breaks(-r, r, nh),
            rel,
        )
    };
    let f_b = |alpha: f64| {
        quad::de_pieces(
            &|beta: f64| f_h(alpha, beta),
            &quad::uniform_breaks(0.0, 1.0, nb),
            rel,
        )
    };
    let volume = quad::de_pieces(&f_b, &quad::uniform_breaks(0.0, 1.0, na), rel);
    case.prefactor(w_c, r).0 * volume * case.a.cross(case.b).length()
}

/// A plane case from generated numbers.
#[allow(clippy::too_many_arguments)]
fn plane_case(
    wa: DVec3,
    up: DVec3,
    edge_angle: f64,
    lens: (f64, f64),
    depth: f64,
    albedo: f64,
    g: f64,
    long: (bool, bool),
) -> PlaneCase {
    let (e1, e2) = quad::perpendicular_pair(wa);
    let side = (e1 * up.dot(e1) + e2 * up.dot(e2))
        .try_normalize()
        .unwrap_or(e1);
    let wb = (wa * edge_angle.cos() + side * edge_angle.sin()).normalize();
    let diam = lens.0 + lens.1;
    let p = DVec3::new(0.3, -1.1, 0.7);
    PlaneCase::new(p, wa, wb, lens, depth / diam, albedo, g, long, 0.8).unwrap()
}

proptest! {
    #![proptest_config(config(12))]

    /// Short edges (the brief), σ_t over 6 decades of optical depth, HG phase, camera
    /// directions down to 1e-2 rad from the plane.
    #[test]
    fn qb1d_family_equals_prism_integral(
        wa in quad::unit_vector(),
        up in quad::unit_vector(),
        edge_angle in log_uniform(1e-2, PI / 2.0),
        lens in (log_uniform(0.2, 2.0), log_uniform(0.2, 2.0)),
        depth in log_uniform(1e-6, 5.0),
        albedo in 0.1..1.0f64,
        g in -0.9..0.9f64,
        r_rel in log_uniform(1e-2, 0.5),
        wc_kind in 0..2u8,
        wrand in quad::unit_vector(),
        theta in log_uniform(1e-2, 1.0),
        psi in 0.0..(2.0 * PI),
        long in (Just(false), Just(false)),
    ) {
        let case = plane_case(wa, up, edge_angle, lens, depth, albedo, g, long);
        check_family(&case, r_rel, wc_kind, wrand, theta, psi)?;
    }
}

proptest! {
    #![proptest_config(config(6))]

    /// The same with long edges: `T(α, β)` inside both integrals.
    #[test]
    fn qb1d_family_equals_prism_integral_long_edges(
        wa in quad::unit_vector(),
        up in quad::unit_vector(),
        edge_angle in log_uniform(1e-2, PI / 2.0),
        lens in (log_uniform(0.2, 2.0), log_uniform(0.2, 2.0)),
        depth in log_uniform(1e-3, 3.0),
        albedo in 0.1..1.0f64,
        g in -0.9..0.9f64,
        r_rel in log_uniform(1e-2, 0.5),
        wrand in quad::unit_vector(),
        long in (any::<bool>(), any::<bool>()),
    ) {
        let case = plane_case(wa, up, edge_angle, lens, depth, albedo, g, long);
        check_family(&case, r_rel, 0, wrand, 1.0, 0.0)?;
    }
}

fn check_family(
    case: &PlaneCase,
    r_rel: f64,
    wc_kind: u8,
    wrand: DVec3,
    theta: f64,
    psi: f64,
) -> Result<(), TestCaseError> {
    let r = r_rel * case.a.length().min(case.b.length());
    let n = case.a.cross(case.b).normalize();
    let w_c = if wc_kind == 0 {
        wrand
    } else {
        let (u1, u2) = quad::perpendicular_pair(n);
        grazing(u1 * psi.cos() + u2 * psi.sin(), n, theta)
    };
    let lhs = family_integral(case, w_c, r);
    let rhs = prism_integral(case, w_c, r);
    let rel = (lhs - rhs).abs() / rhs;
    let t = tol::QB1D_FAMILY_REL + case.prefactor(w_c, r).1;
    report("qb1d family vs prism (rel)", rel, t);
    prop_assert!(
        rel <= t,
        "∫∫ qb1d = {} vs prism integral {}: rel {rel:e}; p = {}, a = {}, b = {}, r = {}, w_c = {}, σ_t = {}, decay {:?}",
        bits(lhs),
        bits(rhs),
        vbits(case.p),
        vbits(case.a),
        vbits(case.b),
        bits(r),
        vbits(w_c),
        bits(case.medium.sigma_t()),
        case.decay
    );
    Ok(())
}

proptest! {
    #![proptest_config(config(256))]

    /// One segment: `qb1d = C/(2rJ) ∫ Tr(s) T(s) 1[y(s) ∈ P] ds`, the indicator from the
    /// test's Cramer solve (endpoints by bisection), the integral by quadrature split
    /// at those endpoints and by optical depth. Grazing rays down to 1e-9 rad.
    #[test]
    fn qb1d_single_segment(
        wa in quad::unit_vector(),
        up in quad::unit_vector(),
        edge_angle in log_uniform(1e-3, PI / 2.0),
        lens in (log_uniform(0.05, 2.0), log_uniform(0.05, 2.0)),
        depth in log_uniform(1e-8, 50.0),
        albedo in 0.1..1.0f64,
        g in -0.9..0.9f64,
        long in (any::<bool>(), any::<bool>()),
        r_rel in log_uniform(1e-4, 1.0),
        coords in (0.05..0.95f64, 0.05..0.95f64, -0.9..0.9f64),
        wc_kind in 0..2u8,
        wrand in quad::unit_vector(),
        theta in log_uniform(1e-9, 1.0),
        psi in 0.0..(2.0 * PI),
        t0 in 0.0..3.0f64,
        fwd in 0.0..3.0f64,
    ) {
        let case = plane_case(wa, up, edge_angle, lens, depth, albedo, g, long);
        let r = r_rel * case.a.length().min(case.b.length());
        let prism = Polytope::prism(case.p, case.a, case.b, r);
        let n = prism.cols[2];
        let w = if wc_kind == 0 {
            wrand
        } else {
            let (u1, u2) = quad::perpendicular_pair(n);
            grazing(u1 * psi.cos() + u2 * psi.sin(), n, theta)
        };
        let diam = case.a.length() + case.b.length() + 2.0 * r;
        let x0 = case.p + case.a * coords.0 + case.b * coords.1 + n * (coords.2 * r);
        let o = x0 - w * (t0 * diam);
        let seg = Segment::new(o, w, 0.0, (t0 + fwd) * diam).unwrap();
        let got = case.qb1d_value(&seg, r);
        let k = tol::CHORD_ENDPOINT_ULPS * EPS;
        let (lo, hi) = quad::inside_interval(&prism, o, w, 0.0, seg.s_max(), t0 * diam, k);
        // Exponent along the chord: σ_t s + k_a |a| α(s) + k_b |b| β(s), α, β affine in
        // s by the Cramer solve of the direction.
        let sigma = case.medium.sigma_t();
        let x_at0 = prism.coords(o);
        let dx = quad::solve3(prism.cols, w).unwrap();
        let exponent = |s: f64| sigma * s + case.edge_exponent(x_at0[0] + dx[0] * s, x_at0[1] + dx[1] * s);
        let rate = sigma + case.edge_exponent(dx[0], dx[1]);
        let e_ref = exponent(lo.s).min(exponent(hi.s));
        let f = |s: f64| (-(exponent(s) - e_ref)).exp();
        let integral = quad::de_pieces(&f, &quad::depth_breaks(lo.s, hi.s, rate), tol::QUAD_TARGET_REL);
        let (pre, phase_cond) = case.prefactor(w, r);
        let pre = pre * (-e_ref).exp();
        let want = pre * integral;
        // Endpoint uncertainty moves the integral by f(end) · tol; the exponent is
        // evaluated by both routes with an absolute error ε · its magnitude.
        let ends = pre * (f(lo.s) * lo.tol + f(hi.s) * hi.tol);
        let mag = sigma * hi.s.abs() + exponent(hi.s).abs().max(exponent(lo.s).abs()) + rate.abs() * hi.s.abs();
        let t = want * (tol::QB1D_SEGMENT_REL + phase_cond + tol::CHORD_EXPONENT_ULPS * EPS * mag) + ends;
        report("qb1d single segment (rel)", (got - want).abs() / want, t / want);
        prop_assert!(
            (got - want).abs() <= t,
            "qb1d = {} vs C ∫ Tr T 1[P] = {} (tol {t:e}); o = {}, w = {}, p = {}, a = {}, b = {}, r = {}, σ_t = {}, decay {:?}, chord [{}, {}]",
            bits(got), bits(want), vbits(o), vbits(w), vbits(case.p), vbits(case.a), vbits(case.b), bits(r),
            bits(sigma), case.decay, bits(lo.s), bits(hi.s)
        );
    }
}

// =====================================================================================
// 6. Q-B1D → Q-B0D as r → 0
// =====================================================================================
//
// For a ray crossing the plane at `s*` in its interior, with the whole chord inside the
// side faces, the chord is `[s* − δ, s* + δ]`, `δ = r / |w_c · n̂|`, and the integrand is
// `e^{−(c0 + c1 s)}` with `c1 = σ_t + k_a |a| α' + k_b |b| β'`. Then
//
//   qb1d / qb0d = [C/(2rJ) · e^{−(c0 + c1 s*)} 2δ sinh(c1 δ)/(c1 δ)] / [C e^{−(c0 + c1 s*)} / (J |w_c · n̂|)]
//               = sinh(c1 δ) / (c1 δ) = 1 + (c1 δ)²/6 + …,
//
// so the relative difference is O(r²) — and it is asserted both against that closed form
// and to shrink at least linearly along r_k = r_0 4^{−k}.

/// `sinh(x)/x` by its series for small `x` (no cancellation), directly otherwise.
fn sinhc(x: f64) -> f64 {
    let x = x.abs();
    if x < 1e-2 {
        let x2 = x * x;
        1.0 + x2 / 6.0 * (1.0 + x2 / 20.0 * (1.0 + x2 / 42.0))
    } else {
        x.sinh() / x
    }
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn qb1d_tends_to_qb0d(
        wa in quad::unit_vector(),
        up in quad::unit_vector(),
        edge_angle in log_uniform(1e-2, PI / 2.0),
        lens in (log_uniform(0.1, 2.0), log_uniform(0.1, 2.0)),
        depth in log_uniform(1e-4, 20.0),
        albedo in 0.1..1.0f64,
        g in -0.9..0.9f64,
        long in (any::<bool>(), any::<bool>()),
        hit in (0.2..0.8f64, 0.2..0.8f64),
        wrand in quad::unit_vector(),
        t0 in 0.5..3.0f64,
    ) {
        let case = plane_case(wa, up, edge_angle, lens, depth, albedo, g, long);
        let n = case.a.cross(case.b).normalize();
        let cosn = wrand.dot(n).abs();
        prop_assume!(cosn > 1e-2);
        let w = wrand;
        let x_hit = case.p + case.a * hit.0 + case.b * hit.1;
        let o = x_hit - w * t0;
        let cols = [case.a, case.b, n];
        let dx = quad::solve3(cols, w).unwrap();
        let lateral = dx[0].abs().max(dx[1].abs());
        // Keep the chord inside the side faces: |α'| δ, |β'| δ ≤ 0.1.
        let r0 = (0.1 * cosn / lateral).min(0.05 * case.a.length().min(case.b.length()));
        let seg = Segment::new(o, w, 0.0, t0 + 2.0 * r0 / cosn + 1.0).unwrap();
        let b0 = qb0d(&case.medium, &case.plane, &seg, |_, _, _| true).unwrap().value;
        let c1 = case.medium.sigma_t() + case.edge_exponent(dx[0], dx[1]);
        let mut first: Option<(f64, f64, f64)> = None;
        for k in 0..8 {
            let r = r0 * 0.25f64.powi(k);
            let delta = r / cosn;
            let ratio = case.qb1d_value(&seg, r) / b0;
            let want = sinhc(c1 * delta);
            // Rounding floor: exponents of magnitude |c1| s* in both estimators, and the
            // chord endpoints, each rounded at ε (|o − p| + s*), over the length 2δ.
            let floor = tol::QB1D_LIMIT_ULPS * EPS
                * (1.0 + c1.abs() * (t0 + delta) + (o - case.p).length().max(t0) / delta);
            report("qb1d/qb0d vs sinh(x)/x (rel)", (ratio - want).abs() / want, floor);
            prop_assert!(
                (ratio - want).abs() <= floor * want,
                "r = {}: qb1d/qb0d = {} vs sinh(c1 δ)/(c1 δ) = {} (c1 = {}, δ = {}); o = {}, w = {}",
                bits(r), bits(ratio), bits(want), bits(c1), bits(delta), vbits(o), vbits(w)
            );
            let rel = (ratio - 1.0).abs();
            match first {
                None => first = Some((r, rel, floor)),
                Some((r_0, rel_0, floor_0)) => {
                    let bound = rel_0 * (r / r_0) + floor + floor_0;
                    prop_assert!(rel <= bound,
                        "|qb1d/qb0d − 1| = {rel:e} at r = {} not ≤ O(r) bound {bound:e} from {rel_0:e} at r = {}",
                        bits(r), bits(r_0));
                }
            }
        }
    }
}
