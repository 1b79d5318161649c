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
/// pass (`pt` at 2048×1024 on one thread: about 15 CPU-s on the 2-core machine this was
/// written on) is interrupted once the process has used 0.3 s of CPU time, so that its
/// handler is installed and rows are under way whatever the machine's speed. The
/// sidecar must mark it interrupted and partial with a whole number of rows (`pt`
/// renders by rows), fewer than all, and the EXR must hold light in exactly that many
/// rows (every row of `cornell-fog` sees fog) and black in the others.
#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_in_the_first_pass_writes_the_pixels_rendered() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let (w, h) = (2048u64, 1024u64);
    let out = scratch("interrupt").join("partial");
    for ext in ["exr", "png", "json"] {
        let _ = std::fs::remove_file(out.with_extension(ext));
    }
    let out_arg = out.to_str().expect("a UTF-8 path");
    let resolution = format!("{w}x{h}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_photon-verify"))
        .args([
            "render",
            "cornell-fog",
            "--estimator",
            "pt",
            "--resolution",
            &resolution,
        ])
        .args(["--passes", "1", "--quiet", "--out", out_arg])
        .env("RAYON_NUM_THREADS", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("photon-verify starts");
    let pid = child.id();
    let start = Instant::now();
    while photon_verify::render::cpu_seconds_of(pid).is_some_and(|t| t < 0.3)
        && start.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        child.try_wait().expect("wait").is_none(),
        "the pass ended before it was interrupted"
    );
    let status = Command::new("sh")
        .args(["-c", &format!("kill -INT {pid}")])
        .status()
        .expect("sh runs");
    assert!(status.success(), "SIGINT sent");
    let output = child.wait_with_output().expect("photon-verify ends");
    assert!(output.status.success(), "{}", stderr(&output));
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
    assert_eq!(all, w * h);
    assert!(0 < done && done < all, "{done} of {all}");
    assert_eq!(done % w, 0, "whole rows: {done}");
    assert!(out.with_extension("png").is_file(), "png written");
    let image =
        photon_verify::output::Image::read_exr(&out.with_extension("exr")).expect("the EXR");
    let lit_rows = image
        .pixels
        .chunks(w as usize)
        .filter(|row| row.iter().any(|p| *p != glam::DVec3::ZERO))
        .count() as u64;
    assert_eq!(lit_rows, done / w, "rows with light against rows rendered");
}
