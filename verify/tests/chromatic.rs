//! Chromatic (RGB) media: every colour channel of the renderer's estimate against its
//! own reference, computed with that channel's coefficients alone.
//!
//! A chromatic medium is rendered one channel per path (`photon::path_channel`, the
//! integrator's `Media`): nothing a grey medium exercises checks that each primitive
//! is evaluated with its own channel's medium, that the camera transmittance is taken
//! per channel, or that `vp0d`'s shared camera distance is re-weighted per channel.
//!
//! 1. **Single scattering** in an infinite RGB medium (`infinite-point` with RGB
//!    coefficients) along probe rays: `pt` and `bb1d`, each channel against the closed
//!    form of that channel (the same quadrature as `render.rs` section 3).
//! 2. **Unbiased estimators against `pt`** in the fenced `cornell-fog` with an RGB
//!    medium (fenced as in `render.rs` section 1, for `pt`'s variance): `qb0d` at
//!    orders 2 and 3, `vp0d` and `vb` at order 3, each channel's image mean against
//!    `pt`'s, within `5 √(se_a² + se_b²)`.
//! 3. **The full image and the volume component** (surfaces seen through the medium,
//!    whose paths from the camera carry one channel each, and the camera
//!    transmittance per channel, also into a second medium interval): `pt` in the RGB
//!    `cornell-fog` with its fog in two boxes against `pt` in three grey ones, each
//!    with one channel's coefficients (the grey renderer draws no channel and is
//!    checked by `render.rs`), channel by channel.
//!
//! Each also shows it can fail: an estimate compared with the reference of another
//! channel must be rejected. Each channel carries a third of the paths, so the errors
//! are about `√3` of the grey tests' at the same counts.

#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod support_render;
#[allow(dead_code)]
#[path = "../../tests/support/tolerance.rs"]
mod tolerance;

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use photon_verify::integrator::Estimator;
use photon_verify::render::{Budget, probe};
use photon_verify::scene::{Light, Scene, builtin_text};
use support_render::{
    PointInMedium, Stat, bound_by, channel_stats, fence, probe_stat, scaled, settings, z, z_exact,
};
use tolerance::RENDER_SIGMA;

use Estimator::{Bb1d, Pt, Qb0d, Vb, Vp0d};

/// The built-in scene `name` with its scalar `sigma_s`, `sigma_a` replaced by RGB ones.
fn with_rgb_medium(name: &str, sigma_s: [f64; 3], sigma_a: [f64; 3]) -> String {
    let text = builtin_text(name).expect("a built-in scene");
    let mut replaced = [0; 2];
    let lines: Vec<String> = text
        .lines()
        .map(|line| {
            for (k, (key, value)) in [("sigma_s", sigma_s), ("sigma_a", sigma_a)]
                .into_iter()
                .enumerate()
            {
                if line.starts_with(&format!("{key} =")) {
                    replaced[k] += 1;
                    return format!("{key} = {value:?}");
                }
            }
            line.to_string()
        })
        .collect();
    assert_eq!(replaced, [1, 1], "{name}: one sigma_s and one sigma_a line");
    lines.join("\n") + "\n"
}

/// `(pass, line)` of one comparison of channel `c` with the reference `reference.1`
/// (named `reference.0`).
fn check(label: &str, c: usize, est: Stat, reference: (&str, Stat)) -> (bool, String) {
    let zk = z(est, reference.1);
    (
        zk.abs() < RENDER_SIGMA,
        format!(
            "{label} channel {c}: {est} vs {} {}: z = {zk:+.2}",
            reference.0, reference.1
        ),
    )
}

/// Prints the comparisons and asserts that they all passed (`ok`) and that every wrong
/// variant (`swapped`: the z of a channel against the farthest channel's reference,
/// `against` naming it) was rejected.
fn conclude(lines: &mut Vec<String>, ok: bool, swapped: &[f64], against: &str) {
    lines.push(format!(
        "against the farthest channel's {against}: z = {swapped:+.1?}"
    ));
    eprintln!("{}", lines.join("\n"));
    assert!(ok, "off the reference:\n{}", lines.join("\n"));
    assert!(
        swapped.iter().all(|zk| zk.abs() > RENDER_SIGMA),
        "channels not told apart: {swapped:?}"
    );
}

/// The channel whose value is farthest from channel `c`'s: the wrong variant of a
/// comparison (two channels can come close on one statistic).
fn farthest(values: [f64; 3], c: usize) -> usize {
    (0..3)
        .max_by(|&a, &b| {
            (values[a] - values[c])
                .abs()
                .total_cmp(&(values[b] - values[c]).abs())
        })
        .expect("three channels")
}

// --- 1. Single scattering per channel ---

/// The channels' coefficients: extinctions 0.5, 0.2 and 1.0, albedos 0.8, 0.75, 0.7.
const POINT_SIGMA_S: [f64; 3] = [0.4, 0.15, 0.7];
const POINT_SIGMA_A: [f64; 3] = [0.1, 0.05, 0.3];

#[test]
fn single_scattering_matches_each_channels_closed_form() {
    let text = with_rgb_medium("infinite-point", POINT_SIGMA_S, POINT_SIGMA_A);
    let scene = Scene::from_text(&text, "infinite-point (RGB medium)", None).expect("loads");
    let m = scene.medium.expect("a medium");
    assert!(!m.is_grey() && !m.bounded && m.g == 0.0);
    let light = match scene.lights[..] {
        [
            Light::Point {
                position,
                intensity,
            },
        ] if intensity == DVec3::ONE => position,
        _ => panic!("infinite-point should have one white point light of intensity 1"),
    };
    let exact = |c: usize| PointInMedium {
        light,
        intensity: 1.0,
        sigma_s: POINT_SIGMA_S[c],
        sigma_t: POINT_SIGMA_S[c] + POINT_SIGMA_A[c],
    };
    // Two of render.rs's probe rays: passing the light at h = 0.1 and 1.
    let rays = [
        (DVec3::new(0.1, 0.0, -3.0), DVec3::Z, 0.1),
        (DVec3::new(1.0, 0.0, 0.5), DVec3::NEG_Z, 1.0),
    ];
    let stop = AtomicBool::new(false);
    let (mut lines, mut failures) = (Vec::new(), Vec::new());
    for (i, &(o, w, h)) in rays.iter().enumerate() {
        let l: [f64; 3] = std::array::from_fn(|c| exact(c).single_scatter(o, w));
        // As in render.rs: beams of radius h/20 (blur bias ≈ 1e-3 relative).
        // bb1d's 600 passes: channel 0 against channel 1 on ray 1 differ by 5.6 of its
        // standard errors at 200, too close to the threshold for the wrong variant.
        for (e, passes, samples) in [(Pt, scaled(3000, 4), 64), (Bb1d, scaled(600, 4), 1)] {
            let s = settings(e, 1000, h / 20.0, (1, 1), 401 + i as u64);
            let res = probe(&scene, &s, o, w, Budget::Passes(passes), samples, &stop)
                .expect("probe runs");
            for c in 0..3 {
                let stat = probe_stat(&res, c);
                let zk = z_exact(stat, l[c]);
                // The wrong variant: the closed form of the channel farthest from this
                // one's (two channels can agree on one ray).
                let d = farthest(l, c);
                let other = z_exact(stat, l[d]);
                let line = format!(
                    "ray {i} channel {c}: {} {stat} vs closed form {:.6e}: z = {zk:+.2}; \
                     vs channel {d}'s: z = {other:+.1}",
                    e.name(),
                    l[c],
                );
                if !(zk.abs() < RENDER_SIGMA && other.abs() > RENDER_SIGMA) {
                    failures.push(line.clone());
                }
                lines.push(line);
            }
        }
    }
    eprintln!("{}", lines.join("\n"));
    assert!(
        failures.is_empty(),
        "off the closed form (or not telling channels apart):\n{}",
        failures.join("\n")
    );
}

// --- 2. Planes and volumes against pt, per channel ---

/// Extinctions 2.0, 0.7 and 0.4, albedos 0.9, 0.86 and 0.5: the channels' means differ
/// by far more than the errors, and `vp0d`'s camera-distance weights differ between
/// channels by factors up to `e^{1.6 s}`.
const FOG_SIGMA_S: [f64; 3] = [1.8, 0.6, 0.2];
const FOG_SIGMA_A: [f64; 3] = [0.2, 0.1, 0.2];

#[test]
fn planes_and_volumes_agree_with_pt_in_each_channel() {
    let text = with_rgb_medium("cornell-fog", FOG_SIGMA_S, FOG_SIGMA_A);
    let scene = fence(
        &text,
        "cornell-fog (RGB)",
        [-0.1, -0.1, -0.1],
        [1.1, 0.9, 1.1],
        16,
    );
    assert!(scene.medium.is_some_and(|m| !m.is_grey()));
    // Beams carry the light whose camera vertex follows a surface (render.rs: radius
    // 0.005 keeps their bias far below the errors).
    let r = 0.005;
    let pt: Vec<[Stat; 3]> = [2, 3]
        .iter()
        .map(|&order| {
            channel_stats(
                &scene,
                &settings(Pt, 0, r, (order, order), 501),
                0,
                scaled(4096, 4),
            )
        })
        .collect();
    let (mut ok, mut lines) = (true, Vec::new());
    let mut qb0d_order_2 = None;
    for (e, order, passes) in [
        (Qb0d, 2, scaled(64, 4)),
        (Qb0d, 3, scaled(64, 4)),
        (Vp0d, 3, scaled(64, 4)),
        (Vb, 3, scaled(32, 4)),
    ] {
        let s = settings(e, 1000, r, (order, order), 502);
        let est = channel_stats(&scene, &s, 0, passes);
        for c in 0..3 {
            let (pass, line) = check(
                &format!("{} order {order}", e.name()),
                c,
                est[c],
                ("pt", pt[order as usize - 2][c]),
            );
            ok &= pass;
            lines.push(line);
        }
        if (e, order) == (Qb0d, 2) {
            qb0d_order_2 = Some(est);
        }
    }
    // The wrong variant: qb0d's channel c against pt's farthest channel.
    let est = qb0d_order_2.expect("rendered");
    let means = pt[0].map(|p| p.mean);
    let swapped: Vec<f64> = (0..3)
        .map(|c| z(est[c], pt[0][farthest(means, c)]))
        .collect();
    conclude(&mut lines, ok, &swapped, "pt (qb0d order 2)");
}

// --- 3. The full image against grey renders of each channel ---

/// An OBJ of two closed boxes, `[lo, hi]` split at `z ∈ (z0, z1)` into two parts (faces
/// wound outwards): a medium boundary that a camera ray looking along `z` crosses
/// twice, so that its second medium interval is seen through the first.
fn two_boxes(lo: [f64; 3], hi: [f64; 3], (z0, z1): (f64, f64)) -> String {
    let mut obj = String::new();
    // Corner k of a box: bit 0 picks x, bit 1 y, bit 2 z.
    let faces = [
        [1, 5, 7],
        [1, 7, 3],
        [2, 4, 8],
        [2, 8, 6],
        [1, 2, 6],
        [1, 6, 5],
        [3, 7, 8],
        [3, 8, 4],
        [1, 3, 4],
        [1, 4, 2],
        [5, 6, 8],
        [5, 8, 7],
    ];
    for (part, (za, zb)) in [(lo[2], z0), (z1, hi[2])].into_iter().enumerate() {
        for k in 0..8 {
            let pick = |bit: usize, a: f64, b: f64| if (k >> bit) & 1 == 1 { b } else { a };
            let (x, y, z) = (
                pick(0, lo[0], hi[0]),
                pick(1, lo[1], hi[1]),
                pick(2, za, zb),
            );
            obj += &format!("v {x} {y} {z}\n");
        }
        for f in faces {
            let [a, b, c] = f.map(|i| i + 8 * part);
            obj += &format!("f {a} {b} {c}\n");
        }
    }
    obj
}

/// `pt` in an RGB medium against `pt` in grey media of each channel's coefficients,
/// channel by channel: the full image (the surface component, whose paths from the
/// camera carry one channel each, and the camera transmittance per channel) and the
/// volume component alone. The fog is two boxes one behind the other, so a camera
/// ray's second medium interval is weighted by the first one's transmittance, per
/// channel.
#[test]
fn the_full_image_of_each_channel_is_the_grey_image_of_its_medium() {
    let dir = support_render::scratch("chromatic");
    let mesh = dir.join("two-boxes.obj");
    std::fs::write(
        &mesh,
        two_boxes([-0.1, -0.1, -0.1], [1.1, 0.9, 1.1], (0.4, 0.6)),
    )
    .expect("write mesh");
    let fenced = |text: &str| {
        let geometry = format!("type = \"obj\"\npath = {mesh:?}");
        let scene = bound_by(text, "cornell-fog (two fog boxes)", &geometry, 16);
        // A ray through the box's middle crosses the fog twice.
        let inside = |z: f64| scene.in_medium(DVec3::new(0.5, 0.5, z));
        assert!(
            inside(0.2) && !inside(0.5) && inside(0.8),
            "two fog boxes along z"
        );
        scene
    };
    let rgb = fenced(&with_rgb_medium("cornell-fog", FOG_SIGMA_S, FOG_SIGMA_A));
    let greys: Vec<Scene> = (0..3)
        .map(|c| {
            let text = with_rgb_medium("cornell-fog", [FOG_SIGMA_S[c]; 3], [FOG_SIGMA_A[c]; 3]);
            let scene = fenced(&text);
            assert!(scene.medium.is_some_and(|m| m.is_grey()));
            scene
        })
        .collect();
    let passes = scaled(1024, 4);
    let (mut ok, mut lines, mut swapped) = (true, Vec::new(), Vec::new());
    // The full image, and the volume component alone, where the far box's light, seen
    // through the near one, is a larger share.
    for (k, volume_only) in [false, true].into_iter().enumerate() {
        let mut s = settings(Pt, 0, 0.005, (0, u32::MAX), 601 + 10 * k as u64);
        s.volume_only = volume_only;
        let est = channel_stats(&rgb, &s, 0, passes);
        let mut grey = Vec::new();
        for (c, scene) in greys.iter().enumerate() {
            s.seed = 602 + 10 * k as u64 + c as u64;
            let reference = channel_stats(scene, &s, 0, passes)[c];
            let label = format!("volume only {volume_only}, RGB medium");
            let (pass, line) = check(&label, c, est[c], ("grey medium", reference));
            ok &= pass;
            lines.push(line);
            grey.push(reference);
        }
        // The wrong variant: channel c against the grey render farthest from it.
        let means = [0, 1, 2].map(|c: usize| grey[c].mean);
        swapped.extend((0..3).map(|c| z(est[c], grey[farthest(means, c)])));
    }
    conclude(&mut lines, ok, &swapped, "grey render");
}

// --- 4. The command line ---

/// Every photon estimator renders an RGB medium from the command line (the renderer
/// refused it before), and a pass too small to give each channel a path is refused.
#[test]
fn the_command_line_renders_rgb_media_and_refuses_too_few_photons() {
    let dir = support_render::scratch("chromatic");
    let scene = dir.join("rgb-fog.toml");
    std::fs::write(
        &scene,
        with_rgb_medium("cornell-fog", FOG_SIGMA_S, FOG_SIGMA_A),
    )
    .expect("write scene");
    let scene = scene.to_string_lossy();
    for e in ["pp3d", "pb2d", "pb3d", "bb1d", "qb0d", "qb1d", "vp0d", "vb"] {
        let out_path = dir.join(e);
        let out = support_render::cli(&[
            "render",
            &scene,
            "--estimator",
            e,
            "--photons",
            "30",
            "--passes",
            "1",
            "--resolution",
            "8x8",
            "--quiet",
            "--out",
            &out_path.to_string_lossy(),
        ]);
        assert!(
            out.status.success(),
            "{e}: {}",
            support_render::stderr(&out)
        );
        let exr = photon_verify::output::Image::read_exr(&out_path.with_extension("exr"))
            .expect("the EXR reads back");
        assert!(exr.pixels.iter().all(|p| p.is_finite()), "{e}");
    }
    let out = support_render::cli(&[
        "render",
        &scene,
        "--estimator",
        "qb1d",
        "--photons",
        "2",
        "--passes",
        "1",
        "--quiet",
        "--out",
        &dir.join("few").to_string_lossy(),
    ]);
    let msg = support_render::stderr(&out);
    assert!(
        !out.status.success() && msg.contains("at least 3 photon paths"),
        "{msg}"
    );
}
