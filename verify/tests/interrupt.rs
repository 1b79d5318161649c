//! Interrupting a render keeps what it has rendered: the completed passes, or, where
//! the first pass is stopped part-way, the pixels it rendered.

mod support_render;

use std::sync::atomic::{AtomicBool, Ordering};

use photon_verify::integrator::{Estimator, Pass};
use photon_verify::render::{Budget, RenderOptions, render, render_observed};
use support_render::{scene, scratch, settings, stderr};

fn options(budget: Budget) -> RenderOptions {
    RenderOptions {
        budget,
        max_primitives: photon_verify::render::DEFAULT_MAX_PRIMITIVES,
        quiet: true,
    }
}

/// The stop flag raised after the second pass of a 10-minute render, as Ctrl-C would
/// raise it: the render ends there and its image is the mean of exactly those two
/// passes, rendered here on their own (passes are independent of the budget).
#[test]
fn a_stop_after_two_passes_keeps_their_mean() {
    let scene = scene("cornell-fog", 16);
    let s = settings(Estimator::Qb1d, 300, 0.02, (1, u32::MAX), 701);
    let stop = AtomicBool::new(false);
    let rendered = render_observed(&scene, &s, &options(Budget::Seconds(600.0)), &stop, |p| {
        if p.passes == 2 {
            stop.store(true, Ordering::Relaxed);
        }
        true
    })
    .expect("two passes to write");
    let summary = &rendered.summary;
    assert!(summary.interrupted);
    assert_eq!(summary.passes, 2);
    assert_eq!(summary.partial_pass, None);
    let never = AtomicBool::new(false);
    let (a, b) = (
        Pass::new(&scene, &s, 0).render(&never).image,
        Pass::new(&scene, &s, 1).render(&never).image,
    );
    assert!(a.iter().any(|p| p.x > 0.0), "a black pass");
    for (i, ((got, a), b)) in rendered.image.pixels.iter().zip(&a).zip(&b).enumerate() {
        let want = (*a + *b) / 2.0;
        assert_eq!(*got, want, "pixel {i}");
    }
}

/// A stop raised before the first pass gives an error saying nothing was written, and
/// a pass stopped before it starts renders no pixel (and says so).
#[test]
fn a_stop_before_any_pixel_writes_nothing() {
    let scene = scene("cornell-fog", 16);
    let s = settings(Estimator::Qb1d, 300, 0.02, (1, u32::MAX), 702);
    let stop = AtomicBool::new(true);
    let Err(err) = render(&scene, &s, &options(Budget::Passes(3)), &stop) else {
        panic!("a render stopped before it began wrote something");
    };
    assert!(err.contains("nothing to write"), "{err}");
    let out = Pass::new(&scene, &s, 0).render(&stop);
    assert_eq!(out.rendered, 0);
    assert!(!out.is_complete());
    assert!(out.image.iter().all(|p| *p == glam::DVec3::ZERO));
}

/// Ctrl-C (SIGINT) during a long single-pass render writes the rows it rendered. The
/// pass (`pt` at 2048×1024, several seconds on this machine) is interrupted after one
/// second; the sidecar must mark it interrupted and partial, with a whole number of
/// rows rendered (`pt` renders by rows) and fewer than all.
#[cfg(unix)]
#[test]
fn ctrl_c_in_the_first_pass_writes_the_pixels_rendered() {
    use std::process::{Command, Stdio};
    let out = scratch("interrupt").join("partial");
    for ext in ["exr", "png", "json"] {
        let _ = std::fs::remove_file(out.with_extension(ext));
    }
    let out_arg = out.to_str().expect("a UTF-8 path");
    let child = Command::new(env!("CARGO_BIN_EXE_photon-verify"))
        .args([
            "render",
            "cornell-fog",
            "--estimator",
            "pt",
            "--resolution",
            "2048x1024",
            "--passes",
            "1",
            "--quiet",
            "--out",
            out_arg,
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("photon-verify starts");
    std::thread::sleep(std::time::Duration::from_secs(1));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success(), "SIGINT sent");
    let output = child.wait_with_output().expect("photon-verify ends");
    assert!(output.status.success(), "{}", stderr(&output));
    for ext in ["exr", "png"] {
        assert!(out.with_extension(ext).is_file(), "{ext} written");
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.with_extension("json")).expect("the sidecar"),
    )
    .expect("JSON");
    assert_eq!(json["interrupted"], true, "{json}");
    assert_eq!(json["passes"], 0, "{json}");
    let partial = json["partial_pass"].as_array().expect("a partial pass");
    let (done, all) = (
        partial[0].as_u64().expect("pixels"),
        partial[1].as_u64().expect("pixels"),
    );
    assert_eq!(all, 2048 * 1024);
    assert!(0 < done && done < all, "{done} of {all}");
    assert_eq!(done % 2048, 0, "whole rows: {done}");
}
