//! Replays the fuzz inputs through the fuzz checks, so CI needs no fuzzer.
//!
//! `fuzz/src/checks.rs` (the fuzz crate's library, which every target calls) is
//! compiled here by path: the same invariants, the same tolerance table
//! (`tests/support/tolerance.rs`, which checks.rs includes by path too). For each
//! target in `checks::TARGETS` two tests replay every file of
//!
//! - `fuzz/regressions/<target>/`: each crash the fuzzer found, minimised
//!   (`cargo fuzz tmin`). A file that still fails is a crate bug not fixed yet (the
//!   report that came with it names the inputs); a file from a check that was too
//!   strict passes since the check was corrected.
//! - `fuzz/corpus-min/<target>/`: a few dozen inputs chosen by `libFuzzer -merge=1`
//!   from the full corpus, covering the branches the fuzzer reached.
//!
//! Below them, every crash is also written out as a literal-value test, so it reads
//! without the fuzz input format; each says what was found and whether it was the
//! crate or the check.

#[path = "../fuzz/src/checks.rs"]
#[allow(dead_code)]
mod checks;

use std::panic;
use std::path::{Path, PathBuf};

use glam::DVec3;
use photon_kernels::geometry::{Segment, cylinder_chord};

use checks::{CylinderCase, PlaneCase, SegCase};

/// Replays every file of `fuzz/<dir>/<target>/` through the target's check and fails
/// with the list of files whose check panicked.
fn replay(dir: &str, target: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz")
        .join(dir)
        .join(target);
    replay_root(&root, dir, target);
}

/// Replays every file of `root` through `target`'s check.
fn replay_root(root: &Path, dir: &str, target: &str) {
    let mut files: Vec<PathBuf> = match std::fs::read_dir(root) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect(),
        Err(_) => return, // no inputs for this target (yet)
    };
    files.sort();
    let mut failed = Vec::new();
    for file in &files {
        let data = std::fs::read(file).unwrap();
        let outcome = panic::catch_unwind(|| {
            assert!(checks::run_target(target, &data), "unknown target {target}");
        });
        if outcome.is_err() {
            failed.push(file.display().to_string());
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} inputs of {dir}/{target} fail their check (messages above):\n{}",
        failed.len(),
        files.len(),
        failed.join("\n")
    );
}

/// Opt-in: `PHOTON_FUZZ_ARTIFACTS=DIR cargo test --test fuzz_replay -- --ignored
/// artifacts` replays `DIR/<target>/*` (a fuzzer's `artifacts/` directory, which is
/// not committed) for every target, to re-triage crashes after a fix.
#[test]
#[ignore = "opt-in: set PHOTON_FUZZ_ARTIFACTS to a fuzz artifacts directory"]
fn artifacts() {
    let dir = std::env::var("PHOTON_FUZZ_ARTIFACTS").expect("PHOTON_FUZZ_ARTIFACTS is not set");
    let failed: Vec<&str> = checks::TARGETS
        .into_iter()
        .filter(|target| {
            let root = Path::new(&dir).join(target);
            panic::catch_unwind(|| replay_root(&root, "artifacts", target)).is_err()
        })
        .collect();
    assert!(
        failed.is_empty(),
        "targets with failing artifacts: {failed:?}"
    );
}

macro_rules! replay_tests {
    ($($target:ident),* $(,)?) => {
        mod regressions {
            $(#[test] fn $target() { super::replay("regressions", stringify!($target)); })*
        }
        mod corpus {
            $(#[test] fn $target() { super::replay("corpus-min", stringify!($target)); })*
        }
        #[test]
        fn every_target_is_replayed() {
            let listed = [$(stringify!($target)),*];
            assert_eq!(listed.len(), checks::TARGETS.len());
            for t in checks::TARGETS {
                assert!(listed.contains(&t), "target {t} has no replay test");
            }
        }
    };
}

replay_tests!(
    parallelogram_hit,
    parallelogram_slab,
    parallelepiped_chord,
    ball_chord,
    cylinder_chord,
    closest_approach,
    point_segment_distance,
    pb3d,
    bb1d,
    qb0d,
    qb1d,
    vb,
);

// ------------------------------------------------------------------------------------
// Crate bugs the fuzzer found (these fail until src/ is fixed; the first three pass
// since commit 189aebe)
// ------------------------------------------------------------------------------------

/// `cylinder_chord` for a segment nearly parallel to the axis with a large
/// radius-to-tilt ratio: found by the `cylinder_chord` target in a 30-second smoke run.
///
/// The routine's half-length is `√(disc / a)`, `a = |w⊥|²`; with `r / |w⊥| > 1e154`
/// the quotient overflows to +∞, the radial constraint vanishes and the chord becomes
/// the whole axial range. Here `|w⊥| = 1.16e-103`, `r = 1.634e69`, and the segment's
/// radial distance is `1.6340899438724717e69 − 78`, outside `r` by 3.8e60 (relative
/// 2.4e-9, a million times the predicate's bound): the chord must be `None`.
#[test]
fn cylinder_chord_nearly_axial_large_radius_fuzz_case() {
    let case = CylinderCase {
        origin: DVec3::new(78.0, 78.0, 78.0),
        w: DVec3::new(-1.1647471931911443e-103, 0.0, 1.0),
        length: 78.0,
        r: 1.6340899438686316e69,
        seg: SegCase {
            o: DVec3::new(1.6340899438724717e69, 78.0, 78.0),
            w: DVec3::new(0.0, 0.0, 1.0),
            s_min: 0.9999847412109375,
            s_max: 0.9999847412109375,
        },
    };
    checks::check_cylinder_chord(&case);
}

/// The minimised crash of the 10-minute `cylinder_chord` run
/// (`fuzz/regressions/cylinder_chord/nearly-axial-disc-over-a-overflow`): a
/// one-point segment at `(95, 95, 95)` tilted 9.3e-161 from the axis `x̂` through
/// `(0.175, 0.827, 78)`, radius 95. By hand its radial distance is
/// `√((95 − 0.827)² + (95 − 78)²) = 95.69 > 95`; observed: `Some([0, 0])`.
#[test]
fn cylinder_chord_nearly_axial_minimised_crash() {
    checks::check_cylinder_chord(&CylinderCase {
        origin: DVec3::new(0.17498779296875, 0.827392578125, 78.0),
        w: DVec3::new(1.0, 0.0, 0.0),
        length: 95.0,
        r: 95.0,
        seg: SegCase {
            o: DVec3::new(95.0, 95.0, 95.0),
            w: DVec3::new(1.0, 9.320520618356811e-161, 0.0),
            s_min: 0.0,
            s_max: 0.0,
        },
    });
}

/// The same bug at unit scale: axis `(1e-160, 0, 1)` (unit to the last bit), radius 1,
/// length 1; the segment `(2, 0, −1) + s ẑ`, `s ∈ [0, 3]`, stays at radial distance
/// 2 − O(1e-160) from the axis (by hand: the offset `(2, 0, ·)` is orthogonal to the
/// axis up to 1e-160), so it never enters the cylinder. Observed: `Some([1, 2])`, the
/// axial range; `a = 1e-320` makes `disc / a = +∞`.
#[test]
fn cylinder_chord_nearly_axial_unit_radius() {
    let seg = Segment::new(DVec3::new(2.0, 0.0, -1.0), DVec3::Z, 0.0, 3.0).unwrap();
    let chord = cylinder_chord(&seg, DVec3::ZERO, DVec3::new(1e-160, 0.0, 1.0), 1.0, 1.0);
    assert_eq!(
        chord, None,
        "the segment is at distance 2 from an axis of radius 1"
    );
}

/// The fix of the bug above (commit 189aebe: segments within 1e-12 rad of the axis take
/// the parallel branch, radial distance held constant) drops chords where the tilt
/// times the segment's extent is comparable to the radius. Found by reading the fix
/// and confirmed with the fuzz check. Axis `ẑ` through the origin, length 1e13,
/// radius 1; segment `(0.5, 0, 0) + s (5e-13, 0, 1)`, `s ∈ [0, 1e13]` (the direction
/// is unit to 1e-25). By hand its radial distance is `0.5 + 5e-13 s`, at most 1 for
/// `s ≤ 1e12`, and its axial coordinate `s` is in `[0, 1e13]`: the chord is
/// `[0, 1e12]`. Observed: `None` (the constant radial distance is taken at the
/// segment's point nearest the axis centre, `s ≈ 5e12`, where it is 3).
#[test]
fn cylinder_chord_nearly_axial_long_segment() {
    let w_c = DVec3::new(5e-13, 0.0, 1.0);
    let seg = Segment::new(DVec3::new(0.5, 0.0, 0.0), w_c, 0.0, 1e13).unwrap();
    let chord = cylinder_chord(&seg, DVec3::ZERO, DVec3::Z, 1e13, 1.0);
    let c = chord.expect("the segment runs inside the cylinder for s in [0, 1e12]");
    assert!(
        c.s_minus == 0.0 && (c.s_plus - 1e12).abs() <= 1e-6 * 1e12,
        "chord {c:?}, expected [0, 1e12]"
    );
    checks::check_cylinder_chord(&CylinderCase {
        origin: DVec3::ZERO,
        w: DVec3::Z,
        length: 1e13,
        r: 1.0,
        seg: SegCase {
            o: DVec3::new(0.5, 0.0, 0.0),
            w: w_c,
            s_min: 0.0,
            s_max: 1e13,
        },
    });
}

/// The overflow of `disc / a` remains after 189aebe for radii above ~1.3e142 (tilts of
/// at least 1e-12 keep `a ≥ 1e-24`, so `r² / a` overflows once `r > 1.3e142`; inside
/// the fuzz checks' range). Axis `ẑ` through the origin, length 1, radius 1e145;
/// segment `(2e145, 0, −1) + s (1e-11, 0, 1)`, `s ∈ [0, 3]`. By hand its radial
/// distance is `2e145 + 1e-11 s ≥ 2e145 > r`: no chord. Observed: `Some([0, 3])`.
#[test]
fn cylinder_chord_huge_radius_overflow() {
    let seg = Segment::new(
        DVec3::new(2e145, 0.0, -1.0),
        DVec3::new(1e-11, 0.0, 1.0),
        0.0,
        3.0,
    )
    .unwrap();
    let chord = cylinder_chord(&seg, DVec3::ZERO, DVec3::Z, 1.0, 1e145);
    assert_eq!(
        chord, None,
        "the segment is 2e145 from an axis of radius 1e145"
    );
}

/// `qb1d` referred its chord to the plane's centre, `s_ref ≈ 8e39` away along edge `b`
/// (length 1.65e40, running along the ray), where positions carry ~1e24 of rounding:
/// it reported a chord and then lost its value. Minimised from the `qb1d` run
/// (`fuzz/regressions/qb1d/far-local-reference-naive`). Since the frame keeps the
/// corner `p` and refers queries to the segment point nearest it (clamped into the
/// segment), the geometry is resolved where the segment is. By hand: the plane's unit
/// normal is `n̂ = w_a × w_b = (1, −2, 1)/√6` (the edges are orthogonal unit vectors),
/// the ray runs along `w_b`, so its height above the plane is constant,
/// `(o − p)·n̂ = (−72 − 2·1.28198… + 71.00002)/√6 ≈ −1.455`, beyond the slab's
/// `r = 0.19`: no chord, no contribution.
#[test]
fn qb1d_far_local_reference_resolves_the_slab() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    let (sigma_s, sigma_a, weight, r) = (48.0, 72.0, 72.0, 0.1913909912109375);
    let a_dir = DVec3::new(-0.7071067811865475, 0.0, 0.7071067811865475);
    let b_dir = DVec3::new(
        -0.5773502691896258,
        -0.5773502691896258,
        -0.5773502691896258,
    );
    let a = Edge::short(a_dir, 72.0);
    let b = Edge::short(b_dir, 1.6525713066466281e40);
    let p = DVec3::new(72.0, -1.0, 0.9999847412109375);
    let o = DVec3::new(0.0, 0.281982421875, 72.0);
    let plane = PhotonPlane::new(p, a, b, weight).unwrap();
    let seg = Segment::new(o, b_dir, 0.0, 72.0).unwrap();
    let medium = Medium::new(sigma_s, sigma_a, Isotropic).unwrap();
    // The height by hand, with the normal (1, −2, 1)/√6 written out, not from the crate.
    let q = o - p;
    let height = (q.x - 2.0 * q.y + q.z) / 6f64.sqrt();
    assert!(height.abs() > 1.4 && height.abs() > r, "height {height}");
    let c = qb1d(
        &medium,
        &plane,
        &seg,
        r,
        &[0.0],
        ChordSampling::Naive,
        |_, _, _| true,
    );
    assert_eq!(
        c, None,
        "a ray {height} from the plane is outside the slab of half-width {r}"
    );
}

/// The same issue for the control variate with everything visible (the value is then
/// the closed form): minimised from the `qb1d` run
/// (`fuzz/regressions/qb1d/far-local-reference-cv`), judged by the fuzz check's
/// independent closed form (the minimiser turned it into a naive estimate). Observed:
/// 0 (expected 1.78e-27).
#[test]
fn qb1d_value_lost_far_local_reference_2() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::Edge;
    checks::check_qb1d(&checks::PlaneEstCase {
        medium: checks::MediumCase {
            sigma_s: 72.0,
            sigma_a: 3.589457673292305e-289,
            g: None,
        },
        p: DVec3::new(0.9842987060546875, 0.9842987060546875, 72.0),
        a: Edge::short(
            DVec3::new(-0.7071067811865475, 0.0, 0.7071067811865475),
            64.0,
        ),
        b: Edge::short(
            DVec3::new(
                -0.5773502691896258,
                -0.5773502691896258,
                -0.5773502691896258,
            ),
            1.6525713055012686e40,
        ),
        weight: 72.0,
        seg: SegCase {
            o: DVec3::new(48.0, 0.9842987060546875, 0.9999847412109375),
            w: DVec3::new(0.5773502691896257, 0.5773502691896257, 0.5773502691896257),
            s_min: 0.9842987060546875,
            s_max: 1.701934814453125,
        },
        r: 0.99609375,
        u: vec![0.0],
        sampling: ChordSampling::Naive,
        vis: checks::VisGen::All,
    });
}

/// The same issue in `vb` (its 10-minute run crashed 342 times; 240 of those have an edge
/// more than 1e15 times another, and every one examined has the box's local
/// reference far from the chord). Minimised (`fuzz/regressions/vb/far-local-reference`):
/// box corner `p = (71, 71, 71)`, edges `a = 4.3e25 (−1, −1, −1)/√3`,
/// `b = 44 (−1, −1, 1)/√3`, `d = 71 (1, −1, 1)/√3`; segment `(95, 95, 95) + s (1, 1, 1)/√3`,
/// `s ∈ [95, 190]`. By hand `y(s) − p = (24 + s/√3)(1, 1, 1) = −(24√3 + s)/|a| · a`,
/// so `α = −(24√3 + s)/4.3e25 < 0`, `β = γ = 0`: the segment never enters the box
/// (it runs away from it along `−a`). Observed (working tree of 08:15): the box chord
/// is `[95, 190]` (`Parallelepiped::chord` reads `α ≈ 1.1e-16` at `s = 95`, the
/// rounding of `α` at a reference 1e25 away) and `vb` returns a contribution.
#[test]
fn parallelepiped_chord_far_local_reference() {
    use photon_kernels::geometry::Parallelepiped;
    let third = 0.5773502691896258;
    let a = DVec3::new(-third, -third, -third) * 4.308451060646121e25;
    let b = DVec3::new(-third, -third, third) * 44.0;
    let d = DVec3::new(third, -third, third) * 71.0;
    let bx = Parallelepiped::new(DVec3::new(71.0, 71.0, 71.0), a, b, d).unwrap();
    let w = DVec3::new(0.5773502691896257, 0.5773502691896257, 0.5773502691896257);
    let seg = Segment::new(DVec3::new(95.0, 95.0, 95.0), w, 95.0, 190.0).unwrap();
    let chord = bx.chord(&seg).map(|c| c.chord);
    assert_eq!(
        chord, None,
        "the segment runs away from the box along -a (alpha < 0)"
    );
}

/// `vb` on the same box and segment: no chord, so no contribution.
#[test]
fn vb_far_local_reference() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonVolume, vb};
    use photon_kernels::phase::Isotropic;
    let third = 0.5773502691896258;
    let vol = PhotonVolume::new(
        DVec3::new(71.0, 71.0, 71.0),
        Edge::short(DVec3::new(-third, -third, -third), 4.308451060646121e25),
        Edge {
            dir: DVec3::new(-third, -third, third),
            length: 44.0,
            decay: 71.0,
        },
        Edge::short(DVec3::new(third, -third, third), 71.0),
        0.7215576171875,
    )
    .unwrap();
    let w = DVec3::new(0.5773502691896257, 0.5773502691896257, 0.5773502691896257);
    let seg = Segment::new(DVec3::new(95.0, 95.0, 95.0), w, 95.0, 190.0).unwrap();
    let medium = Medium::new(0.9999847412109375, 0.0, Isotropic).unwrap();
    let c = vb(
        &medium,
        &vol,
        &seg,
        &[0.0],
        ChordSampling::Naive,
        |_, _, _| true,
    );
    assert_eq!(c, None, "the segment never enters the volume");
}

/// `pb3d` with a segment much shorter than its distance to the ball centre's
/// projection: the chord is taken in the local parameter `σ = s − s_ref`, `s_ref` the
/// centre's projection (≈ −58 here), and its length `Δ = 2.1e-15` drowns in the
/// rounding of `σ ≈ 58` (ε·58 = 1.3e-14). Found by the `pb3d` run (522 crashes; the
/// ones examined are this issue or its mirror, a far reference). By hand: the
/// segment `(93, 93, 93) + s w`, `s ∈ [2.1075e-15, 4.215e-15]`, lies inside the ball of
/// radius 93 around `(0.3647, 93, 93)` (its origin is 92.64 from the centre, its
/// length 2e-15), so the chord is the whole segment and
/// `value = (1/4π) (σ_s/σ_t) Φ · 3/(4π r³) · ∫ e^{−σ_t s} ds` with the integral
/// `Δ e^{−σ_t s̄}`, `Δ = 2.1075e-15` exactly, `σ_t s̄ ≈ 3e-13`. Observed: 3.4 × that.
#[test]
fn pb3d_short_segment_far_local_reference() {
    use photon_kernels::estimator::{Medium, PhotonPoint, pb3d};
    use photon_kernels::phase::Isotropic;
    let (sigma_s, sigma_a, weight, r) = (36.0, 64.0, 93.0, 93.0);
    let centre = DVec3::new(0.3647003173828125, 93.0, 93.0);
    let photon = PhotonPoint::new(
        centre,
        DVec3::new(0.649714512105111, 0.44711536316910866, 0.6147836243575244),
        weight,
    )
    .unwrap();
    let w = DVec3::new(0.6300633701219953, 0.4539166214857385, 0.6300633701219953);
    let (s0, s1) = (2.1075e-15, 4.215e-15);
    let seg = Segment::new(DVec3::new(93.0, 93.0, 93.0), w, s0, s1).unwrap();
    let medium = Medium::new(sigma_s, sigma_a, Isotropic).unwrap();
    let c = pb3d(&medium, &photon, &seg, r).expect("the segment is inside the ball");
    let pi = std::f64::consts::PI;
    let sigma_t = sigma_s + sigma_a;
    let want = 0.25 / pi * (sigma_s / sigma_t) * weight * 3.0 / (4.0 * pi * r * r * r)
        * (s1 - s0)
        * (-sigma_t * 0.5 * (s0 + s1)).exp();
    assert!(
        (c.value - want).abs() <= 1e-9 * want,
        "pb3d {:?}, expected {want:?} (chord {:?})",
        c.value,
        c.chord
    );
}

/// `cylinder_chord` on bcc89e9 refers the segment to the axis' centre
/// `origin + w L/2`, so the radial offset carries `ε L/2` of rounding: for a long beam
/// (`L/r > 1/ε`) the chord is wrong. Found by the 120-second rerun of `cylinder_chord`
/// (582 crashes; the ones examined have `L/r` above 1e16 or tiny radii next to unit
/// offsets), minimised as `fuzz/regressions/cylinder_chord/long-axis-centre-reference`
/// (there with the axis origin `(7.8e-308, 44, 6.6e-96)`). Axis through `(0, 44, 0)` along `(0, −1, 1)/√2`,
/// length 3.7e19, radius 0.83; the point `(0.175, 0, 0)`. By hand `q = (0.175, −44, 0)`,
/// `q·w = 31.11` (inside the axial range), `q⊥ = (0.175, −22, −22)`, `|q⊥| = 31.1 > r`:
/// outside. Observed: `Some([0, 0])`.
#[test]
fn cylinder_chord_long_axis_centre_reference() {
    let w = DVec3::new(0.0, -0.7071067811865475, 0.7071067811865475);
    let seg = Segment::new(
        DVec3::new(0.17510986328125, 0.0, 0.0),
        DVec3::new(
            -0.5773502691896258,
            -0.5773502691896258,
            -0.5773502691896258,
        ),
        0.0,
        0.0,
    )
    .unwrap();
    let chord = cylinder_chord(
        &seg,
        DVec3::new(0.0, 44.0, 0.0),
        w,
        3.689348817104142e19,
        0.8274383544921875,
    );
    assert_eq!(
        chord, None,
        "the point is 31 from the axis of a cylinder of radius 0.83"
    );
}

/// `Parallelepiped::chord` on bcc89e9 for a box with one edge of 1.5e-41 next to edges
/// of ~40 and ~55: its `α(s)` reads 0.0 where the Cramer's-rule predicate of the fuzz
/// check gives 0.0898 (bound 4e-14). Found by the 120-second rerun of
/// `parallelepiped_chord`, kept as
/// `fuzz/regressions/parallelepiped_chord/thin-box-coordinate`. The segment's
/// direction is exactly parallel to `a`, so `w·(d×a)` is rounding noise (5.7e-14 for
/// a bound of 4e-12); the chord took that pair's "crossing" (0/noise) and read the
/// other coordinates off face formulas that are 0/0 there. Fixed: a pair whose rate
/// is below its rounding bound is never chosen (99 of the 124 artifacts were this
/// class; the other 25 are `parallelepiped_chord_grazing_thin_pair`).
#[test]
fn parallelepiped_chord_thin_box_coordinate() {
    checks::check_parallelepiped_chord(&checks::BoxCase {
        p: DVec3::new(6.515775311e-314, 0.0703277587890625, 0.0),
        e: [
            DVec3::new(
                -23.094010767585033,
                -23.094010767585033,
                -23.094010767585033,
            ),
            DVec3::new(1.0763231810367086e-41, 0.0, -1.0763231810367086e-41),
            DVec3::new(52.26409535330143, 17.10461302471683, 0.9468633352831171),
        ],
        seg: SegCase {
            o: DVec3::new(-2.074500143261308, -2.0041723844722457, -2.074500143261308),
            w: DVec3::new(
                -0.5773502691896258,
                -0.5773502691896258,
                -0.5773502691896258,
            ),
            s_min: 0.0,
            s_max: 0.0,
        },
    });
}

/// `Parallelepiped::chord` on 1e39c24 for a box thin in `b` (1.5e-54 beside edges of
/// 57 and 0.88), crossed by a segment that grazes the thin pair's faces (its direction
/// is the diagonal of `a` tilted by ~4e-6): the face formulas read `α` there with error
/// `ε |q| |d| / |w·(d×a)|`, 8e-12, where the Cramer's-rule predicate of the fuzz check
/// (error a few ulp, since `α`'s dual vector is short) gives 0.87841796875 (bound
/// 1.7e-13). Minimised from one of the 25 crashes of this class among the 124 artifacts
/// of the 120-second rerun on bcc89e9; kept as
/// `fuzz/regressions/parallelepiped_chord/grazing-thin-pair`. Fixed by taking, per
/// coordinate, the route (face formula or Cramer) of the smaller error bound.
#[test]
fn parallelepiped_chord_grazing_thin_pair() {
    checks::check_parallelepiped_chord(&checks::BoxCase {
        p: DVec3::new(0.0, 0.9015655517578125, 0.926055908203125),
        e: [
            DVec3::new(
                -32.908965343808674,
                -32.908965343808674,
                -32.908965343808674,
            ),
            DVec3::new(0.0, 0.0, -1.4649999999999997e-54),
            DVec3::new(0.0, -0.6211353024192378, -0.6211353024192378),
        ],
        seg: SegCase {
            o: DVec3::new(-28.90782649097256, -28.006260939214748, -27.981770582769435),
            w: DVec3::new(
                -0.5773472606285457,
                -0.5773510753258113,
                -0.5773524716019183,
            ),
            s_min: 0.0,
            s_max: 0.0,
        },
    });
}

// ------------------------------------------------------------------------------------
// Check bugs the fuzzer found (the check was corrected; these pin the correction)
// ------------------------------------------------------------------------------------

/// A grazing ray whose crossing is uncertain by δs = 0.6 while `α = 1e-70` changes
/// by 6e-67 per unit `s`: the check called the crossing "deep inside" at its own `s`
/// and flagged `hit`'s `None`; exact rational arithmetic gives `α = 5.8e-71`, so the
/// crossing is on the edge to within the uncertainty. Corrected: deep inside must
/// hold over `s ± δs` (fuzz/regressions/parallelogram_hit/).
#[test]
fn hit_grazing_crossing_near_an_edge() {
    checks::check_parallelogram_hit(&PlaneCase {
        p: DVec3::new(-1.722, -1.722, -1.722),
        a: DVec3::new(
            -1.2176378772032348e66,
            1.2176378772032348e66,
            -4.771638044480921e50,
        ),
        b: DVec3::new(156.40035561789358, -15.799644382106386, 70.30035561784447),
        seg: SegCase {
            o: DVec3::new(8.010898801952271e-17, 0.0, 0.0),
            w: DVec3::new(
                -0.5773502691896258,
                -0.5773502691896258,
                -0.5773502691896258,
            ),
            s_min: 5.562687713215045e-309,
            s_max: 1.993854295441009e81,
        },
        r: 0.0,
    });
}

/// The second crash of the first `parallelogram_hit` run: `β = 3.7e-102` at a
/// crossing uncertain by 5.6e-34, the same check bug as above.
#[test]
fn hit_grazing_crossing_near_an_edge_2() {
    checks::check_parallelogram_hit(&PlaneCase {
        p: DVec3::new(0.003173828125, 0.9999847412109375, 3.573698481364e-312),
        a: DVec3::new(
            -4.938241971448005e-29,
            -4.938241971448005e-29,
            4.938241971448005e-29,
        ),
        b: DVec3::new(-9.216643376092333e48, -1.0996858406386655e56, 1.7341e64),
        seg: SegCase {
            o: DVec3::new(0.003173828125, 0.9999847412109375, 4.938166619855423e-29),
            w: DVec3::new(
                -0.5773502691896258,
                -0.5773502691896258,
                -0.5773502691896258,
            ),
            s_min: 1.13434433580134e-309,
            s_max: 0.0038909912109375,
        },
        r: 0.0,
    });
}

/// A ray lying in the plane through its corner: `w·n̂` is 0 to rounding, and `hit`
/// refuses by its documentation. The check (with zero tolerances at `x = 0`) had
/// called the corner "deep inside"; corrected: no judgement where the rate is within
/// its error of 0, and a point exactly on a face is in the band.
#[test]
fn hit_ray_in_plane_through_corner() {
    let p = DVec3::new(0.003173828125, 0.9999847412109375, -4.2766429973085204e-29);
    checks::check_parallelogram_hit(&PlaneCase {
        p,
        a: DVec3::new(0.4756341257344971, 0.0, 0.6956553539654209),
        b: DVec3::new(
            -0.9941971635445357,
            -0.9941971635445357,
            -0.9941971635445357,
        ),
        seg: SegCase {
            o: p,
            w: DVec3::new(
                -0.5773502691896258,
                -0.5773502691896258,
                -0.5773502691896258,
            ),
            s_min: 0.0,
            s_max: 0.0,
        },
        r: 0.0,
    });
}

/// Nearly antiparallel edges (sin = 6.1e-5) and a point 1 off the plane: exact
/// rational arithmetic showed the routine and the predicate both off by ~1e-8 in `α`
/// (ε / sin²), beyond the first bound 1.4e-9. Corrected: the off-plane term
/// `ε |h| / (|edge| sin²)` in `PlaneFrame::tols`.
#[test]
fn slab_nearly_antiparallel_edges_off_plane() {
    checks::check_parallelogram_slab(&PlaneCase {
        p: DVec3::new(0.0, 6.84470962353995e-310, 0.8125),
        a: DVec3::new(0.7070959915933287, 0.0, -0.7070959915933287),
        b: DVec3::new(-0.7070607521501339, 3.523812612599309e-5, 0.707131228402386),
        seg: SegCase {
            o: DVec3::new(0.1969745603273993, -1.393761021991033, 2.0094669263488276),
            w: DVec3::new(0.21130596393970139, 0.5773209466185582, -0.7887016636212741),
            s_min: 0.9999847412109375,
            s_max: 1.999969482421875,
        },
        r: 0.9999847412109375,
    });
}

/// A point 2.2e68 along a segment from a cylinder of radius 6.6e-96
/// (`fuzz/regressions/cylinder_chord/check-bug-radius-scaling-overflow`, one of 10
/// such crashes of the first 10-minute run): the predicate scaled the radial offset
/// by `r` before squaring, which overflowed (1e164² = ∞) and called the sample
/// outside. Corrected: `scaled_length` scales by the largest component.
#[test]
fn cylinder_tiny_radius_far_point() {
    checks::check_cylinder_chord(&CylinderCase {
        origin: DVec3::new(
            0.1321258544921875,
            0.1321258544921875,
            4.722067288273029e-96,
        ),
        w: DVec3::new(0.0, -0.7071067811865475, 0.7071067811865475),
        length: 3.7976520952315724e68,
        r: 6.625948529278447e-96,
        seg: SegCase {
            o: DVec3::new(
                0.1321258544921875,
                -2.2219579024113607e68,
                2.2219579024113607e68,
            ),
            w: DVec3::new(0.0, -1.0, 0.0),
            s_min: 3.7976520952315724e68,
            s_max: 6.617424284822678e95,
        },
    });
}

/// Lines 1e-162 apart (`fuzz/regressions/closest_approach/check-bug-length-underflow`):
/// the check measured the difference of the closest points with `length()`, whose
/// squares (1e-324) underflow, and found 0 instead of the routine's correct
/// 1.08e-162. Corrected with `scaled_length`.
#[test]
fn approach_of_lines_1e162_apart() {
    let v = 4.1806722779836574e-178;
    checks::check_closest_approach(&checks::ApproachCase {
        seg: SegCase {
            o: DVec3::new(v, v, v),
            w: DVec3::new(0.0, -0.7071067811865475, -0.7071067811865475),
            s_min: v,
            s_max: 8.361344555967315e-178,
        },
        x_b: DVec3::new(v, 8.848579959288165e-150, 0.0),
        w_b: DVec3::new(
            -1.2111661901468826e-13,
            0.9999732324015141,
            0.007316726075735021,
        ),
    });
}

/// Exactly parallel lines whose beam direction is unit only to 6.4e-12
/// (`fuzz/regressions/closest_approach/check-bug-half-angle-nonunit`): the routine
/// rightly refuses (`w_c × w_b = 0`), but the check's half-angle sine
/// `|w_c − w_b| |w_c + w_b| / 2`, an identity for unit vectors only, gave 6.4e-12 and
/// demanded an answer. Corrected: normalise before the half-angle route.
#[test]
fn approach_parallel_lines_non_unit_direction() {
    checks::check_closest_approach(&checks::ApproachCase {
        seg: SegCase {
            o: DVec3::new(0.0, 96.0, 96.0),
            w: DVec3::new(-1.0, -0.0, -0.0),
            s_min: 2047550.8221239664,
            s_max: 2.4672000000000002e36,
        },
        x_b: DVec3::new(96.0, 96.0, 96.0),
        w_b: DVec3::new(-0.999999999993614, 0.0, 0.0),
    });
}

/// A segment direction unit only to 1.1e-13 (accepted: `Segment::new` allows 1e-9)
/// (`fuzz/regressions/point_segment_distance/check-bug-nonunit-direction`): the
/// routine's `s = q·w` is then off the true foot `q·w/|w|²` by 2.3e-13 relative, and
/// the check's optimality test, which had no term for it, failed by 6× its bound.
/// Corrected: bounds carry `|w·w − 1| (|q| + |s|)` (`SegCase::unit_err`).
#[test]
fn point_distance_non_unit_direction() {
    let big = 2.4766840631462445e39;
    checks::check_point_segment_distance(&checks::PointDistCase {
        seg: SegCase {
            o: DVec3::new(0.0, 0.0, -3.4303270131565103e25),
            w: DVec3::new(0.0, 0.0, 1.0000000000001137),
            s_min: big,
            s_max: 4.953368126292489e39,
        },
        x: DVec3::new(big, big, big),
    });
}

/// Q-B1D of a thin slab (`r = 2.2e-68`) pierced perpendicularly through the plane's
/// corner at `s = 49` (`fuzz/regressions/qb1d/corner-pierced-thin-slab`, one of the 36
/// `vb`/`qb1d` crashes of the second session's reruns). The check compared with the
/// global chord `[49 − r, 49 + r]`, which rounds to `[49, 49]` (closed form 0); the
/// kernel integrates the local span `[−r, r]`. By hand: both edges have `y = 0`, so
/// the plane is `y = 0`, `n̂ = ±ŷ`, `|w·n̂| = 1`; the ray `(72, −49, 72) + s ŷ` meets it
/// at `s = 49` exactly, at the corner `p`; the normalised sine of `a = (−c, 0, −c)`,
/// `b = (1, 0, 0)` is `|a × b|/(|a||b|) = c/(c√2) = 1/√2`. The chord is `[49 − r,
/// 49 + r]`, on which `e^{−σ_t s}` is constant to 1e-68, so the value (any sampling,
/// everything visible) is `σ_s² (1/4π) Φ/(2r/√2) · 2r e^{−49 σ_t} = σ_s² Φ √2
/// e^{−49 σ_t}/(4π)` = 6.5143985161827225e21 (mpmath, 40 digits). The kernel is right;
/// the check was wrong. (With `α = β = 0` exactly and rates 0 the corner is on the
/// chord's boundary, so the corrected check only bounds this value from above.)
#[test]
fn qb1d_corner_pierced_thin_slab_hand_value() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    let (sigma_s, sigma_a) = (0.8117523193359375, 2.53e-321);
    let (weight, r) = (1.6525713061078766e40, 2.245966157650839e-68);
    let c = 0.7071067811865475;
    let plane = PhotonPlane::new(
        DVec3::new(72.0, 0.0, 72.0),
        Edge::short(DVec3::new(-c, 0.0, -c), 28.0),
        Edge::short(DVec3::X, 0.3906097412109375),
        weight,
    )
    .unwrap();
    let seg = Segment::new(
        DVec3::new(72.0, -49.0, 72.0),
        DVec3::Y,
        0.2827606201171875,
        8.738266939901992e25,
    )
    .unwrap();
    let medium = Medium::new(sigma_s, sigma_a, Isotropic).unwrap();
    let sigma_t = sigma_s + sigma_a;
    let want = sigma_s * sigma_s * weight * std::f64::consts::SQRT_2 * (-49.0 * sigma_t).exp()
        / (4.0 * std::f64::consts::PI);
    // The fuzz checks' value bound for an exponent of 49 σ_t ≈ 40.
    let tol = checks::tolerance::FUZZ_VALUE_ULPS * checks::tolerance::EPS * (1.0 + 49.0 * sigma_t);
    for (u, sampling) in [
        (
            &[0.2116851806640625, 0.0008697509765625][..],
            ChordSampling::Naive,
        ),
        (
            &[0.2116851806640625, 0.9999847412109375][..],
            ChordSampling::ControlVariate,
        ),
    ] {
        let got = qb1d(&medium, &plane, &seg, r, u, sampling, |_, _, _| true)
            .expect("the ray crosses the slab");
        assert!(
            (got.value - want).abs() <= tol * want,
            "qb1d {sampling:?}: {:?}, expected {want:?} (chord {:?})",
            got.value,
            got.chord
        );
    }
}

/// The check's local chord reference (`checks::local_chord_ref`), by hand. A slab
/// `|h| ≤ r`, `r = 2^-200`, crossed perpendicularly at `s = 49` (`h = σ` about
/// `s_c = 49`): the chord is `[−r, r]` exactly, its length known to `2ρ + 64ε`
/// (1.4e-14) relative though `a` carries 1e-14 absolute (the two faces share it), while the global ends `49 ± r`
/// both round to 49. Clipped by the segment's end at `s = 49` the length `r` is
/// uncertain by `a`'s error over the rate (`≥ 1e-14`, far above `r`). A coordinate
/// constant along the segment and exactly on its bound leaves only an upper bound
/// (`partial`).
#[test]
fn local_chord_reference_by_hand() {
    let r = 2f64.powi(-200);
    let seg = |s_max: f64| SegCase {
        o: DVec3::ZERO,
        w: DVec3::X,
        s_min: 0.0,
        s_max,
    };
    let slab = checks::LocalConstraint {
        a: 0.0,
        a_err: 1e-14,
        rate: 1.0,
        rate_err: 1e-16,
        lo: -r,
        hi: r,
    };
    let full = checks::local_chord_ref(&seg(100.0), 49.0, &[slab]);
    assert!(
        full.lo == -r && full.hi == r && !full.partial && full.len_err <= 1e-13 * 2.0 * r,
        "{full:?}"
    );
    assert_eq!((49.0 + r) - (49.0 - r), 0.0, "the global length is lost");
    let clipped = checks::local_chord_ref(&seg(49.0), 49.0, &[slab]);
    assert!(
        clipped.lo == -r && clipped.hi == 0.0 && clipped.len_err >= 1e-14,
        "{clipped:?}"
    );
    let on_face = checks::LocalConstraint {
        a: 0.0,
        a_err: 1e-18,
        rate: 0.0,
        rate_err: 1e-20,
        lo: 0.0,
        hi: 1.0,
    };
    let grazing = checks::local_chord_ref(&seg(100.0), 49.0, &[slab, on_face]);
    assert!(
        grazing.partial && grazing.lo == -r && grazing.hi == r,
        "{grazing:?}"
    );
}

// ------------------------------------------------------------------------------------
// The checks can fail
// ------------------------------------------------------------------------------------

/// The ball check accepts the exact chord of a unit ball, `[4, 6]` for the segment
/// `(−5, 0, 0) + s x̂`, `s ∈ [0, 10]` (by hand), and rejects chords that are wrong by
/// far more than its bound: shifted by 1e-6, shortened at one end, missing, or spilling
/// out of the segment.
#[test]
fn ball_check_rejects_wrong_chords() {
    use photon_kernels::Chord;
    let sc = SegCase {
        o: DVec3::new(-5.0, 0.0, 0.0),
        w: DVec3::X,
        s_min: 0.0,
        s_max: 10.0,
    };
    let case = checks::BallCase {
        centre: DVec3::ZERO,
        r: 1.0,
        seg: sc,
    };
    let chord = |a: f64, b: f64| {
        Some(Chord {
            s_minus: a,
            s_plus: b,
        })
    };
    checks::judge_ball_chord(&case, &sc, chord(4.0, 6.0), &[]);
    for wrong in [
        chord(4.0 + 1e-6, 6.0 + 1e-6),
        chord(4.0, 5.5),
        None,
        chord(-1.0, 6.0),
    ] {
        let rejected = std::panic::catch_unwind(|| {
            checks::judge_ball_chord(&case, &sc, wrong, &[]);
        })
        .is_err();
        assert!(
            rejected,
            "the ball check accepted the wrong chord {wrong:?}"
        );
    }
}

/// Found by the 300-second `qb1d` rerun once the check compared with its own local
/// chord (24 of its 27 crashes: "naive 0.0 differs"; the old global-chord check had
/// compared 0 with 0), fixed by referring a slab chord to the plane crossing when the
/// foot of the perpendicular from the plane's corner lies outside the slab. Before,
/// a thin slab crossed away from that foot had its span `(±r − h(s_ref))/(w·n̂)`
/// rounded to the ulp of `h(s_ref)/(w·n̂)` and lost its length once `r < ε |h(s_ref)|`.
/// By hand: the plane `y = 0` (edges `10 x̂`, `10 ẑ`, sine 1, corner at the origin),
/// the ray `(0, −1, 0) + s (1, 1, 0)/√2` crosses it at `s = √2` with `|w·n̂| = 1/√2`;
/// the chord has length `2r √2`, so with `σ_s = 1`, `σ_a = 0`, `Φ = 1`, everything
/// visible, any sampling, the value is `(1/4π) Φ/(2r) · 2r√2 e^{−√2} =
/// √2 e^{−√2}/(4π) = 0.02736024534274465` for every small `r`. Observed before the fix:
/// 0.0268 (r = 1e-15), 0.0322 (1e-16), 0.0 (r ≤ 1e-17).
///
/// The limit that remains: the reference is a double, within half an ulp of the true
/// crossing, so the height there is known to `δ ≈ ε (|o − p| + |s w|)` (here ≈ 2.2e-16)
/// and the chord's ends `(±r − h)/(w·n̂)` to `ε δ/|w·n̂|`: the length's relative error is
/// about `ε δ / r`, a few ε while `r ≳ δ`, and 2e-12 at `r = 1e-20` (a chord 10⁴ times
/// shorter than the ulp of its own position). Checked against that bound below.
#[test]
fn qb1d_thin_slab_crossed_away_from_reference() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    let plane = PhotonPlane::new(
        DVec3::ZERO,
        Edge::short(DVec3::X, 10.0),
        Edge::short(DVec3::Z, 10.0),
        1.0,
    )
    .unwrap();
    let w = DVec3::new(1.0, 1.0, 0.0) / 2f64.sqrt();
    let seg = Segment::new(DVec3::new(0.0, -1.0, 0.0), w, 0.0, 3.0).unwrap();
    let medium = Medium::new(1.0, 0.0, Isotropic).unwrap();
    let want =
        std::f64::consts::SQRT_2 * (-std::f64::consts::SQRT_2).exp() / (4.0 * std::f64::consts::PI);
    // The fuzz checks' value bound for an exponent of √2; the O(r) terms are far below.
    let tol = checks::tolerance::FUZZ_VALUE_ULPS
        * checks::tolerance::EPS
        * (1.0 + std::f64::consts::SQRT_2);
    for r in [1e-15, 1e-16, 1e-17, 1e-20] {
        // δ: the height at the crossing is computed from |o − p| = 1 and |s w| = √2.
        let delta = checks::tolerance::EPS * (1.0 + std::f64::consts::SQRT_2);
        let bound = tol + 4.0 * checks::tolerance::EPS * delta / r;
        for sampling in [ChordSampling::Naive, ChordSampling::ControlVariate] {
            let c = qb1d(&medium, &plane, &seg, r, &[0.5], sampling, |_, _, _| true)
                .expect("the ray crosses the slab");
            assert!(
                (c.value - want).abs() <= bound * want,
                "qb1d r = {r:e} {sampling:?}: {:?}, expected {want:?} (chord {:?})",
                c.value,
                c.chord
            );
        }
    }
}

// ------------------------------------------------------------------------------------
// qb1d artifacts triage (fuzz-followup): 439 files of the earlier runs, 17 failing
// ------------------------------------------------------------------------------------

/// The resolution of a chord given by the two faces of one pair
/// (`checks::LocalRef::resolution`), by hand. A pair `0 ≤ a + 1e76 σ ≤ 1` (a plane
/// edge 1e-76 wide in `σ`) at `a = 0`, `ρ = 1e-16`: the chord is `[0, 1/1e76]` and its
/// length is known to `2ρ + 64ε` relative whatever `a`'s error, since both faces
/// share `a` (and `a_err/rate` stays far inside the segment `σ ∈ [−50, 50]`). But
/// ends computed from a coordinate off by `a_err` round to `ε a_err/1e76` each: for
/// `a_err = 1e-6` that is 2.2e-98, far below the length; for `a_err = 1e62` (the
/// coordinate's rounding 1e62 widths, as for the plane edge 1.4e-76 wide crossed at
/// `|x| ~ 70` of `regressions/qb1d/narrow-edge-below-resolution`, 1.5e64) it is
/// 2.2e-30, 10⁴⁶ times the length, and the value check must not compare (12 of the 17
/// failing `qb1d` artifacts; the check was wrong).
#[test]
fn local_chord_resolution_by_hand() {
    let seg = SegCase {
        o: DVec3::ZERO,
        w: DVec3::X,
        s_min: 0.0,
        s_max: 100.0,
    };
    let pair = |a_err: f64| checks::LocalConstraint {
        a: 0.0,
        a_err,
        rate: 1e76,
        rate_err: 1e60,
        lo: 0.0,
        hi: 1.0,
    };
    let fine = checks::local_chord_ref(&seg, 50.0, &[pair(1e-6)]);
    let coarse = checks::local_chord_ref(&seg, 50.0, &[pair(1e62)]);
    let width = 1.0 / 1e76;
    for lr in [fine, coarse] {
        assert!(
            lr.lo == 0.0 && lr.hi == width && !lr.partial && lr.len_err <= 1e-13 * width,
            "{lr:?}"
        );
    }
    let eps = checks::tolerance::EPS;
    for (lr, want) in [(fine, 2.0 * eps * 1e-82), (coarse, 2.0 * eps * 1e-14)] {
        assert!(
            (lr.resolution - want).abs() <= 1e-3 * want,
            "{lr:?}, want {want:e}"
        );
    }
    assert!(fine.resolution / fine.length() < 1e-15, "{fine:?}");
    assert!(
        coarse.resolution / coarse.length() > checks::tolerance::FUZZ_VALUE_MAX_REL,
        "{coarse:?}"
    );
}

/// **Crate** (fixed in 32906b3; 3 of the 17 failing `qb1d` artifacts, `crash-2e0d0cab…`,
/// `crash-8515eb5f…`, `crash-b884b55e…`): `Parallelogram::slab_chord` refers the
/// chord to the foot of the perpendicular from the corner (or to the plane crossing),
/// and a chord limited by a **narrow edge** crossed away from that reference has its
/// ends `(face − α(s_ref))/rate` rounded to the ulp of `α(s_ref)/rate`: the length
/// loses `ε |α(s_ref)|` relative (`ε |β(s_ref)|` for edge `b`), all of it once the
/// edge is narrower than `ε` times its distance from the reference — the edge
/// counterpart of the thin-slab bug fixed by referring to the plane crossing. The
/// fuzz cases: off by 3.2e-5 and 7.0e-3, and 0 for a non-zero value, against the
/// mpmath chord and value (100 digits) where the check's bound was 6.5e-11..7.8e-10.
///
/// By hand: the plane `y = 0` with edges `10 x̂` and `t ẑ` (sine 1, corner at the
/// origin), the ray `(0, 0, −1) + s (1, 0, 1)/√2`, `r = 1`: `z ∈ [0, t]` for
/// `s ∈ [√2, √2 (1 + t)]`, so `Δ = √2 t`, and `h = 0`, `α ≈ 0.1` on it. With `σ_s = 1`,
/// `σ_a = 0`, `Φ = 1`, everything visible, the value is `(1/4π) Φ/(2r) ∫ e^{−s} ds =
/// √2 t e^{−√2}/(8π) (1 + O(t))`. The foot of the perpendicular from the corner is at
/// `s = 1/√2`, where `β = −0.5/t`. The bound: the value checks' `64 ε (1 + √2)`, the
/// resolution of ends computed from `β` at a rounded point near the chord (`z` to
/// `δ = ε (1 + √2)`, so `2 ε δ/t` relative, doubled), and `2t` for the `O(t)` terms.
/// Observed before the fix: 1.3961387336123896e-17 for 1.3680122671372326e-17 at `t = 1e-15` (2.1 %),
/// value 0 at `t = 1e-17` and `1e-20`, both samplings.
#[test]
fn qb1d_narrow_edge_crossed_away_from_reference() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    use std::f64::consts::{PI, SQRT_2};
    let eps = checks::tolerance::EPS;
    let seg = Segment::new(
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(1.0, 0.0, 1.0) / SQRT_2,
        0.0,
        3.0,
    )
    .unwrap();
    let medium = Medium::new(1.0, 0.0, Isotropic).unwrap();
    let mut wrong = Vec::new();
    for t in [1e-15, 1e-17, 1e-20] {
        let plane = PhotonPlane::new(
            DVec3::ZERO,
            Edge::short(DVec3::X, 10.0),
            Edge::short(DVec3::Z, t),
            1.0,
        )
        .unwrap();
        let want = SQRT_2 * t * (-SQRT_2).exp() / (8.0 * PI);
        let delta = eps * (1.0 + SQRT_2);
        let bound = checks::tolerance::FUZZ_VALUE_ULPS * eps * (1.0 + SQRT_2)
            + 4.0 * eps * delta / t
            + 2.0 * t;
        for sampling in [ChordSampling::Naive, ChordSampling::ControlVariate] {
            let c = qb1d(&medium, &plane, &seg, 1.0, &[0.5], sampling, |_, _, _| true)
                .expect("the ray crosses the plane's strip");
            // NaN is wrong too.
            let close = (c.value - want).abs() <= bound * want;
            if !close {
                wrong.push(format!(
                    "t = {t:e} {sampling:?}: {:?}, expected {want:?} (chord {:?})",
                    c.value, c.chord
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "qb1d:\n{}", wrong.join("\n"));
}

/// **Crate** (fixed in 32906b3; the one "qb1d refused the slab chord" artifact of the 17,
/// `crash-990444c1…`): `PhotonPlane::area_jacobian` forms `1/(area √(|dual_b|²
/// |dual_a|²))`, and the product of the two squares overflows once
/// `|a| |b| sin² < 7.5e-155`, although the Jacobian `sin` and every length are in
/// range: the Jacobian is 0 and the value `x/0` is refused. The fuzz case: edges 49
/// and 2.8e-136 at a sine of 1.455e-11 (squares 6.0e292 and 2.0e18), so Q-B1D
/// returned `None` for a chord the crate itself found, value about 3e-74.
///
/// By hand: edges `x̂` and `1e-134 (1, 1e-11, 0)` (that direction is unit to
/// 5e-23): `|w_a × w_b| = 1e-11`. The ray `(−1, 0, 0) + s x̂` lies on the edge
/// `β = 0` (edges inclusive), `h = 0`, `α = s − 1`: chord `[1, 2]`; with `σ_s = 1`,
/// `σ_a = 0`, `Φ = 1`, `r = 1`, control variate, all visible, the value is
/// `(1/4π) Φ/(2r · 1e-11) (e^{−1} − e^{−2})`. Bounds: 64 ε for the Jacobian's few
/// products (`FUZZ_COORD_ULPS`, `a = x̂` so no cancellation), and the value checks'
/// `64 ε (1 + 3)` plus that. Observed before the fix: Jacobian 0, `qb1d` `None`.
#[test]
fn photon_plane_area_jacobian_tiny_nearly_parallel_edge() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    use std::f64::consts::PI;
    let eps = checks::tolerance::EPS;
    let plane = PhotonPlane::new(
        DVec3::ZERO,
        Edge::short(DVec3::X, 1.0),
        Edge::short(DVec3::new(1.0, 1e-11, 0.0), 1e-134),
        1.0,
    )
    .expect("sine 1e-11 is above the degeneracy threshold");
    let jac_tol = checks::tolerance::FUZZ_COORD_ULPS * eps;
    let j = plane.area_jacobian();
    assert!(
        (j - 1e-11).abs() <= jac_tol * 1e-11,
        "area_jacobian {j:?}, expected 1e-11"
    );
    let seg = Segment::new(DVec3::new(-1.0, 0.0, 0.0), DVec3::X, 0.0, 3.0).unwrap();
    let medium = Medium::new(1.0, 0.0, Isotropic).unwrap();
    let want = ((-1f64).exp() - (-2f64).exp()) / (8.0 * PI * 1e-11);
    let tol = checks::tolerance::FUZZ_VALUE_ULPS * eps * 4.0 + jac_tol;
    let c = qb1d(
        &medium,
        &plane,
        &seg,
        1.0,
        &[0.5],
        ChordSampling::ControlVariate,
        |_, _, _| true,
    )
    .expect("the ray runs along the plane's edge inside the slab");
    assert!(
        (c.value - want).abs() <= tol * want,
        "qb1d {:?}, expected {want:?} (chord {:?})",
        c.value,
        c.chord
    );
}

/// **Crate** (fixed in 32906b3; every crash of the 10-minute `qb1d` run of this session, none
/// among the 439 older artifacts, so introduced with the plane-crossing reference of
/// c628867/0c4c1cd): a segment exactly parallel to the plane (`w·n̂ = 0` in f64) and
/// beyond `1024 r` from it is referred to its "crossing" `s_foot − h/0 = ±∞`, clamped
/// to an end. When that end is far (`s_max = 1e20`), `y(s_max) − p` rounds by
/// `ε s_max`, which swamps the height: it reads `h = 0`, the all-or-nothing test for a
/// constant coordinate passes, and the chord is the segment's whole range (the
/// comment "the chord is empty anyway" does not hold). In the fuzz cases the shadow
/// rays then end 50..4e66 from their samples, far beyond `r`.
///
/// By hand: edges `x̂` and `1e21 (0, 1, 1)/√2`, corner at the origin, normal
/// `(0, −1, 1)/√2`; the ray `(0.5, 1, 0) + s (0, 1, 1)/√2` runs parallel to the plane
/// (along `b`) at `h = −1/√2` for every `s`, and `r = 1e-6`: the slab is never
/// reached, so `slab_chord` and `qb1d` must be `None`. Observed before the fix: the chord
/// `[0, 1e20]` and a value of about `1/(8π r) = 4e4`.
#[test]
fn slab_chord_parallel_segment_far_end_reference() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    let c = std::f64::consts::FRAC_1_SQRT_2;
    let plane = PhotonPlane::new(
        DVec3::ZERO,
        Edge::short(DVec3::X, 1.0),
        Edge::short(DVec3::new(0.0, c, c), 1e21),
        1.0,
    )
    .unwrap();
    let seg = Segment::new(DVec3::new(0.5, 1.0, 0.0), DVec3::new(0.0, c, c), 0.0, 1e20).unwrap();
    let r = 1e-6;
    let chord = plane.frame().slab_chord(&seg, r).map(|sl| sl.chord);
    assert!(
        chord.is_none(),
        "slab chord {chord:?} of a segment 0.71 from the plane"
    );
    let medium = Medium::new(1.0, 0.0, Isotropic).unwrap();
    let q = qb1d(
        &medium,
        &plane,
        &seg,
        r,
        &[0.5],
        ChordSampling::ControlVariate,
        |_, _, _| true,
    );
    assert!(q.is_none(), "qb1d {q:?} for a segment 0.71 from the plane");
}

/// **Check** bug (fixed): the 19 `pb3d` artifacts that still failed on 6d1188c and
/// 32906b3 (of 523) compared the kernel with the integral over the **global** chord
/// `s+ − s−`, whose ends are rounded to the ulp of `s`; the kernel integrates the local
/// span. Minimised as `fuzz/regressions/pb3d/tiny-ball-global-length-rounded`: a ball of
/// `r = 1.0387860255978937e-13` (bits `0x3d3d3d3dff040404`) around `(61, 61, 61)`, the
/// segment `(61, 61, 0) + s ẑ`, `s ∈ [61, 65]`, starts at the centre's foot, so the
/// chord is `s ∈ [61, 61 + r]`, but `61 + r` rounds to 15 ulps of 61 (1.066e-13): the
/// old reference was 2.6% high. The check now builds its own local chord
/// (`checks::ball_local_ref`), and here finds the length undetermined (see below).
///
/// By hand (σ_s = 0.4080810546875, σ_a = 0, Φ = 61): `value = (1/4π) Φ 3/(4π r³) ∫`,
/// `∫ = e^{−61σ} (1 − e^{−σr})/σ = e^{−61σ} r (1 − σr/2)` to O((σr)²) = 1e-27
/// (`61σ` is exact in f64). mpmath at 100 digits: 1660010370041997.96; kernel
/// 1660010370041998.2.
#[test]
fn pb3d_tiny_ball_global_length_rounded_hand_value() {
    use photon_kernels::estimator::{Medium, PhotonPoint, pb3d};
    use photon_kernels::phase::Isotropic;
    use std::f64::consts::PI;
    let (sigma, weight, r) = (0.4080810546875, 61.0, 1.0387860255978937e-13);
    let centre = DVec3::new(61.0, 61.0, 61.0);
    let photon = PhotonPoint::new(centre, DVec3::Z, weight).unwrap();
    let sc = SegCase {
        o: DVec3::new(61.0, 61.0, 0.0),
        w: DVec3::Z,
        s_min: 61.0,
        s_max: 65.0,
    };
    let seg = sc.segment().unwrap();
    let medium = Medium::new(sigma, 0.0, Isotropic).unwrap();
    let c = pb3d(&medium, &photon, &seg, r).expect("the segment starts at the centre");
    let want = 0.25 / PI * weight * 3.0 / (4.0 * PI * r * r)
        * (-61.0 * sigma).exp()
        * (1.0 - 0.5 * sigma * r);
    let eps = checks::tolerance::EPS;
    let tol = checks::tolerance::FUZZ_VALUE_ULPS * eps * (1.0 + 61.0 * sigma);
    assert!(
        (c.value - want).abs() <= tol * want,
        "pb3d {:?}, expected {want:?} (chord {:?})",
        c.value,
        c.chord
    );
    // The check's own chord: `σ ∈ [0, r]` about `s_c = 61`, length `r` exactly. Its
    // length bound exceeds `r`: one end is the segment's start, the other the sphere at
    // the foot `−q·w`, which f64 gives only to `K ε (|q| + |s_f|)` = 1.7e-12 in general
    // (exact here by luck), so the fuzz check does not compare this value; this test
    // does, by hand.
    let (s_c, lr) = checks::ball_local_ref(&sc, sc.o - centre, r);
    assert_eq!(
        (s_c, lr.lo, lr.hi),
        (61.0, 0.0, r),
        "check's local chord {lr:?}"
    );
    assert!(lr.len_err > r, "{lr:?}");
    // The global chord is the one that cannot carry it.
    assert!((c.chord.length() - r).abs() > 0.02 * r, "{:?}", c.chord);
}

/// **Check** bug (fixed): 6 of the 19 `pb3d` artifacts also lacked the chord's
/// conditioning in the value bound. Minimised as
/// `fuzz/regressions/pb3d/grazing-ball-conditioning`: the chord runs from the segment's
/// start `s_min = 0.015625` to the sphere, whose crossing is computed from `o − c`,
/// rounded by `ε |o − c|`, so the end errs by `K ε (|q| + |s_f| + r)` absolute, over a
/// chord of 2.16e-5 (relative 2e-11; the old bound was 1.5e-14). The kernel is
/// 1.7e-13 from mpmath (100 digits, the quadratic `|q + s w|² = r²` with `w` as given,
/// `∫ e^{−σ_t s}` by `expm1`): 2623323754.3871486021. The check's bound (see
/// `checks::ball_local_ref`) now includes that term; the unminimised artifacts'
/// grazing cases (a 1.04e-13 gap to a ball of `r = 61`, kernel 2% from mpmath) are
/// beyond `FUZZ_VALUE_MAX_REL` and not compared (`grazing-ball-gap-rounded`).
#[test]
fn pb3d_grazing_ball_chord_within_conditioning() {
    use photon_kernels::estimator::{Medium, PhotonPoint, pb3d};
    use photon_kernels::phase::Isotropic;
    let centre = DVec3::new(111.0, 0.0, 0.0);
    let photon = PhotonPoint::new(centre, DVec3::X, 47.0).unwrap();
    let c = std::f64::consts::FRAC_1_SQRT_2;
    let o = DVec3::new(111.01104854345604, 0.0, 0.01106380201227166);
    let w = DVec3::new(-c, 0.0, -c);
    let seg = Segment::new(o, w, 0.015625, 0.01568603515625).unwrap();
    let r = 1.52587890625e-5;
    let medium = Medium::new(0.99615478515625, 1.0, Isotropic).unwrap();
    let got = pb3d(&medium, &photon, &seg, r).expect("the segment enters the ball");
    let want = 2_623_323_754.387_148_6; // mpmath, 100 digits: 2623323754.3871486021
    let q = o - centre;
    let len = 2.15792e-5; // mpmath: the chord's length (6 digits suffice for a bound)
    let x_err = checks::tolerance::FUZZ_COORD_ULPS
        * checks::tolerance::EPS
        * (q.length() + q.dot(w).abs() + r);
    assert!(
        (got.value - want).abs() <= x_err / len * want,
        "pb3d {:?}, expected {want:?} within {:e}",
        got.value,
        x_err / len
    );
}

/// **Crate** (fixed; 2 crashes of the 420-second `parallelepiped_chord` run on 32906b3,
/// `crash-ce8abec7…` and `crash-4e9712bf…`): `Parallelepiped::chord` anchored the
/// coordinates at the crossing `σ_i = −q·n_i / (w·n_i)` of the chosen pair and read the
/// other two there by the face formula `∓(q × w)·e_k / (w·n_i)`, which gives them at
/// the **exact** crossing. With `n_i = e_j × e_k` the plain cross product of two nearly
/// (anti)parallel edges, its rounding (`ε |e_j| |e_k|`, here 2.6e5 times `ε |n_i|`) moved
/// `σ_i` by up to `ε |q| |e_j| |e_k| / |w·n_i|` while the face values did not move.
/// Here `b ≈ −d` (sine 3.8e-6), `a` 2e-14 long, normalised determinant 1.33e-7: the
/// α pair is chosen, and `σ_i` came out 9.8e-13 late — so late that the old chord
/// (around s = 9.6e-13) was spurious: exactly, the segment's α-slab crossing is
/// `s ∈ [−2.297e-14, −2.175e-14]`, before `s_min = 2.08e-14`, and the chord is empty.
/// Fixed by forming the chosen pair's normal, where it cancels, from error-free
/// products (`cross_cancelled`; `face_normals` for the determinant and the fallback). Expected values: exact rational arithmetic (Python `fractions`)
/// on the f64 inputs, each coordinate `(x − p)·n_m / det` with `n_m`, `det` exact.
#[test]
fn parallelepiped_chord_crossing_from_cancelled_normal() {
    use photon_kernels::geometry::Parallelepiped;
    let p = DVec3::new(0.0, 0.9997100830078125, 0.9999847412109375);
    let a = DVec3::new(
        -1.4720548970741545e-14,
        1.0407570225060865e-14,
        1.0410429578572947e-14,
    );
    let b = DVec3::new(
        0.21061905829478958,
        -0.9355233107624342,
        -0.13655128534039676,
    );
    let d = DVec3::new(-0.2106160638285855, 0.9355242682875081, 0.1365493439291475);
    let o = DVec3::new(0.20400828859701997, 0.09355035028243736, 0.8677194360027838);
    let w = DVec3::new(0.0, -0.7071067811865475, 0.7071067811865475);
    let vol = Parallelepiped::new(p, a, b, d).expect("normalised determinant 1.33e-7");
    // The fuzz input: the exact chord is empty.
    let seg = Segment::new(o, w, 2.0818e-14, 0.07344055175783332).unwrap();
    let got = vol.chord(&seg);
    assert!(
        got.is_none(),
        "exactly no chord (α-slab at s < −2.17e-14), got {got:?}"
    );
    // The same line from 1e-13 further back (o − 1e-13 w, rounded): now it crosses the
    // box near its edge, exactly for s ∈ [7.822739e-14, 7.826652e-14]. β along it,
    // at s = 7.824695797926414e-14: 0.9686126709590445 exactly; the old σ_i moved
    // every coordinate line by its rate (β: 3.1e6) times the error of σ_i.
    let seg = Segment::new(o - w * 1e-13, w, 0.0, 0.07344055175783332).unwrap();
    let bc = vol.chord(&seg).expect("exactly a chord of 3.9e-17");
    let s = 7.824695797926414e-14;
    let want = 0.9686126709590445;
    let d_norm = 1.332e-7; // |det| / (|a| |b| |d|), exactly as above
    let tol = checks::tolerance::FUZZ_COORD_ULPS * checks::tolerance::EPS * (o - p).length()
        / (b.length() * d_norm);
    let got = bc.coords[1].at(s);
    assert!(
        (got - want).abs() <= tol,
        "β({s:?}) = {got:?}, expected {want:?} within {tol:e} (chord {:?})",
        bc.chord
    );
}

/// Fuzz (`qb1d`, session 5): an edge shorter than 1e-154 made `|b|` square into 0, so
/// `Parallelogram::new`'s degeneracy test `|a × b| > 1e-12 |a| |b|` passed any area —
/// here two edges along exactly opposite directions (2.5e151 and 2.8e-173 long), whose
/// rounded vectors span an area 1.6e-18 of `|a| |b|` (by hand: `|a| |b| ≈ 7.2e-22`, the
/// area printed 9.4e-40). Route: the unit directions are exact negatives, so the true
/// sine is 0 and the plane is degenerate; `PhotonPlane::new` must refuse it too. And an
/// edge of 6e-154 beside one of 56, at an angle whose sine is about 1.16e-10 (the
/// directions' plain cross product, which does not cancel here), squared `|dual_b|`
/// into overflow: the plane must be accepted with `|w_a × w_b|` that sine to 1e-12 and
/// `Φ` recovered to an ulp or two.
#[test]
fn plane_edges_below_the_square_root_of_the_smallest_normal() {
    use photon_kernels::estimator::{Edge, PhotonPlane};
    use photon_kernels::geometry::Parallelogram;
    let dir = DVec3::new(0.7067935902593528, 0.7067935902593528, 0.029759730116183276);
    let (a, b) = (
        Edge::long(dir, 2.5369168941916664e151, 95.0),
        Edge::short(-dir, 2.841321139066013e-173),
    );
    let p = DVec3::new(-2.2270908784867436e289, 72.0, 6.610285226614103e40);
    assert_eq!(
        Parallelogram::new(p, a.dir * a.length, b.dir * b.length),
        None
    );
    assert_eq!(PhotonPlane::new(p, a, b, 1.0), None);

    let wa = DVec3::new(-3.1554436208840472e-81, -9.383874849578821e-79, -1.0);
    let wb = DVec3::new(1.1641532182693481e-10, 3.154491925841242e-64, 1.0);
    let weight = 6.013470016999068e-154;
    let plane = PhotonPlane::new(
        DVec3::new(-15549.0, -3.17678814184052e-277, -5.8488837314994395e-33),
        Edge::short(wa, 56.0),
        Edge::short(wb, 6.013470016999068e-154),
        weight,
    )
    .expect("a plane of sine 1.16e-10 is not degenerate");
    let sine = wa.cross(wb).length();
    assert!(
        (plane.area_jacobian() / sine - 1.0).abs() < 1e-12,
        "{} vs {sine}",
        plane.area_jacobian()
    );
    assert!(
        (plane.weight() / weight - 1.0).abs() < 4.0 * f64::EPSILON,
        "{}",
        plane.weight()
    );
}

/// Fuzz (`qb1d`, session 8; `fuzz/regressions/qb1d/huge-extinction-reference-far-into-chord`):
/// a crate bug. With `σ_t = 2e301` and the slab chord referred to the plane's crossing
/// `s_ref = 1.86e42`, the exponent `σ_t s_ref` at the reference overflowed to ∞ while the
/// chord starts at `s = 0`, where it is 0: `∞ + σ_t σ` gave NaN, and `qb1d` returned
/// `None` for a finite value. Fixed by referring such a chord to its own start; and
/// `∫ e^{−σ_t s} ds = (1 − e^{−τ}) / σ_t` is now formed without `τ = σ_t Δ` (which
/// overflows here and gave 0).
///
/// Route: every sample visible, so the control variate is its analytic term
/// `σ_s² / 4π · Φ / (2r |w_a × w_b|) · (1 − e^{−σ_t L}) / σ_t`, with `e^{−σ_t L} = 0` in
/// f64 (`σ_t L` ≈ 6e343) and the sine from glam's cross product; the naive estimate
/// with samples at `u = 0.506` (where `e^{−σ_t s} = 0`) and `u = 0` (where it is 1) is
/// `(L / 2)(0 + 1)` times the same factor. `L` comes by Cramer's rule (glam's `DMat3`
/// inverse of `[a, b, n̂]`, not the crate's dual frame): the coordinates of `y(s)` are
/// affine in `s`, all in range at `s = 0`, and the chord ends where the first leaves
/// its range. The only roundings are a few products: 1e-13 relative.
#[test]
fn qb1d_huge_extinction_with_the_reference_far_into_the_chord() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    let (sigma_s, sigma_a) = (0.4960784912109375, 2.0421693454608858e301);
    let medium = Medium::new(sigma_s, sigma_a, Isotropic).unwrap();
    let len = 2.7547559014084573e42;
    let (wa, wb) = (
        DVec3::X,
        DVec3::new(1.43324e-319, -0.895827974595362, 0.44440099002181727),
    );
    let weight = 3.143001134408302e38;
    let plane = PhotonPlane::new(
        DVec3::new(len, 6.4139158963422694e32, -1.0),
        Edge::short(wa, len),
        Edge::short(wb, len),
        weight,
    )
    .expect("a plane of sine 1");
    let o = DVec3::new(
        4.110738424350587e42,
        -2.467749743574585e42,
        1.2241975697968386e42,
    );
    let w = DVec3::new(0.4472135954999579, 0.8012528989364737, -0.3974843291827957);
    let seg = Segment::new(o, w, 0.0, 2.0421690979766875e301).unwrap();
    let r = 2.7525440660234712e42;
    let u = [0.5058746337890625, 0.0];
    let vis = |_: DVec3, _: DVec3, _: f64| true;
    let slab = plane
        .frame()
        .slab_chord(&seg, r)
        .expect("the segment starts in the slab");
    assert_eq!(slab.chord.s_minus, 0.0);
    let (a, b) = (wa * len, wb * len);
    let n = a.cross(b).normalize();
    let to_local = glam::DMat3::from_cols(a, b, n).inverse();
    let (c0, rate) = (to_local * (o - plane.frame().origin()), to_local * w);
    let ranges = [(0.0, 1.0), (0.0, 1.0), (-r, r)];
    let mut chord_end = seg.s_max();
    for ((c, k), (lo, hi)) in c0.to_array().into_iter().zip(rate.to_array()).zip(ranges) {
        assert!(
            lo <= c && c <= hi,
            "y(0) lies in the slab: {c} in [{lo}, {hi}]"
        );
        // A rate of 0 (to rounding) never leaves its range.
        if k != 0.0 {
            let leaves = if k > 0.0 { (hi - c) / k } else { (lo - c) / k };
            chord_end = chord_end.min(leaves);
        }
    }
    let factor = sigma_s * sigma_s / (4.0 * core::f64::consts::PI) * weight
        / (2.0 * r * wa.cross(wb).length());
    let sigma_t = sigma_s + sigma_a;
    let cases = [
        (ChordSampling::ControlVariate, factor / sigma_t),
        (ChordSampling::Naive, factor * chord_end / 2.0),
    ];
    for (sampling, want) in cases {
        let got = qb1d(&medium, &plane, &seg, r, &u, sampling, vis)
            .unwrap_or_else(|| panic!("{sampling:?}: refused a value of {want:e}"));
        assert!(
            (got.value / want - 1.0).abs() < 1e-13,
            "{sampling:?}: {} against {want:e}",
            got.value
        );
    }
}

/// Fuzz (`qb1d`, session 10; `fuzz/regressions/qb1d/naive-subnormal-throughput-huge-weight`):
/// a **check** bug. A long edge (`k_b t_b = 5329`) puts the throughput at the naive
/// sample at `e^{−742}` ≈ 1e-322, subnormal, before the weight (8e21) lifts the value to
/// 1e-303. The crate and the check each round that subnormal term to its absolute
/// resolution, 2^-1074 (13.2 resolutions to 13: both 1.6 % below the true value), and
/// differed by 3e-4 relative; the check now allows that absolute error, which the
/// crate documents.
///
/// Route: the plane coordinates by Cramer's rule (glam's `DMat3` inverse of `[a, b, n̂]`),
/// the chord where they leave `[0, 1]² × [−r, r]`, and the value
/// `σ_s²/(4π) · Φ/(2r |w_a × w_b|) · L · e^{−(σ_t s + k_b t_b β(s))}` at `s = s₋ + u L`,
/// formed as one exponential of the sum of the logarithms, so nothing is subnormal. The
/// crate's value must agree to 1e-9 plus the subnormal term's resolution times the
/// factors after it.
#[test]
fn qb1d_naive_subnormal_throughput_under_a_huge_weight() {
    use photon_kernels::control_variate::ChordSampling;
    use photon_kernels::estimator::{Edge, Medium, PhotonPlane, qb1d};
    use photon_kernels::phase::Isotropic;
    let (sigma_s, sigma_a) = (0.188232421875, 4.011028501008291e-301);
    let medium = Medium::new(sigma_s, sigma_a, Isotropic).unwrap();
    let h = core::f64::consts::FRAC_1_SQRT_2;
    let (wa, wb) = (DVec3::new(-h, 0.0, -h), DVec3::new(0.0, -h, -h));
    let (ta, tb, kb) = (48.0, 73.0, 73.0);
    let origin = DVec3::new(2.57893475597754e-57, 54.0, 56.0);
    let weight = 7.997240016705394e21;
    let plane = PhotonPlane::new(
        origin,
        Edge::short(wa, ta),
        Edge {
            dir: wb,
            length: tb,
            decay: kb,
        },
        weight,
    )
    .expect("a plane");
    let o = DVec3::new(31.754264805429422, 85.75426480542941, 87.75426480542941);
    let w = DVec3::new(
        -0.5773502691896258,
        -0.5773502691896258,
        -0.5773502691896258,
    );
    let seg = Segment::new(o, w, 1.4115478515497445e-76, 1.1278055297238748e45).unwrap();
    let (r, u) = (73.0, 0.2077789306640625);
    let got = qb1d(
        &medium,
        &plane,
        &seg,
        r,
        &[u],
        ChordSampling::Naive,
        |_, _, _| true,
    )
    .expect("the segment crosses the slab");
    let (a, b) = (wa * ta, wb * tb);
    let n = a.cross(b).normalize();
    let to_local = glam::DMat3::from_cols(a, b, n).inverse();
    let (c0, rate) = (to_local * (o - origin), to_local * w);
    let (mut lo, mut hi) = (seg.s_min(), seg.s_max());
    for ((c, k), (min, max)) in
        c0.to_array()
            .into_iter()
            .zip(rate.to_array())
            .zip([(0.0, 1.0), (0.0, 1.0), (-r, r)])
    {
        let (s0, s1) = ((min - c) / k, (max - c) / k);
        lo = lo.max(s0.min(s1));
        hi = hi.min(s0.max(s1));
    }
    assert!(lo < hi, "a chord [{lo}, {hi}]");
    let len = hi - lo;
    let s = lo + u * len;
    let exponent = medium.sigma_t() * s + kb * tb * (c0.y + rate.y * s);
    let ln_factors = (sigma_s * sigma_s / (4.0 * core::f64::consts::PI)).ln() + weight.ln()
        - (2.0 * r * wa.cross(wb).length()).ln()
        + len.ln();
    let want = (ln_factors - exponent).exp();
    // The term's resolution, 2^-1074, times the factors after it: `L · prefactor` for
    // its rounding in `exp`, `prefactor` for each of `· L` and `/ N` (as the check
    // allows). Here the term is 13.2 resolutions and comes out as 13: 1.6 % low.
    let prefactor = (ln_factors - len.ln()).exp();
    let subnormal = f64::from_bits(1) * prefactor * (len + 2.0);
    assert!(
        exponent > 708.0,
        "the term is subnormal: exponent {exponent}"
    );
    assert!(
        (got.value - want).abs() <= 1e-9 * want + subnormal,
        "qb1d {:e}, expected {want:e} (subnormal allowance {subnormal:e})",
        got.value
    );
}
