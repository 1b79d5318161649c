//! The render driver: passes until a time or pass budget, a progress bar, a primitive
//! budget, interruption that keeps what is done, and the outputs (EXR, PNG, JSON).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::integrator::{Estimator, Pass, PassStats, Settings};
use crate::output::Image;
use crate::sampling::Rng;
use crate::scene::Scene;

/// How long to render.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Budget {
    /// Whole passes until this many seconds have elapsed (at least one pass).
    Seconds(f64),
    /// Exactly this many passes.
    Passes(u64),
}

/// Options beyond the estimator's settings.
#[derive(Clone, Copy, Debug)]
pub struct RenderOptions {
    /// The budget.
    pub budget: Budget,
    /// The most photon primitives one pass may build.
    pub max_primitives: u64,
    /// No progress bar.
    pub quiet: bool,
}

/// The default primitive budget: about 10 GiB of primitives and BVH nodes or camera
/// views at ~200 bytes each, well inside a 24 GiB machine beside the camera grid (at
/// most [`MAX_GRID_ENTRIES`](crate::query::MAX_GRID_ENTRIES) entries, about 4 GiB).
pub const DEFAULT_MAX_PRIMITIVES: u64 = 50_000_000;

/// What a render produced.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The mean over passes.
    pub image: Image,
    /// Per-pixel variance of the pass images divided by the pass count: the squared
    /// standard error of each pixel of `image` (0 with one pass).
    pub variance: Vec<DVec3>,
    /// Summary for the JSON sidecar.
    pub summary: Summary,
}

/// The JSON sidecar.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Estimator name.
    pub estimator: &'static str,
    /// Photon paths per pass.
    pub photons_per_pass: u64,
    /// Blur radius of the first and the last pass.
    pub radius: [f64; 2],
    /// Progressive `α`.
    pub alpha: f64,
    /// Control variate on.
    pub control_variate: bool,
    /// Orders rendered.
    pub orders: [u32; 2],
    /// Volume component only.
    pub volume_only: bool,
    /// Seed.
    pub seed: u64,
    /// The budget asked for.
    pub budget: Budget,
    /// Passes completed.
    pub passes: u64,
    /// Whether the render was interrupted. What is written is the completed passes, or,
    /// where the first pass was stopped, the pixels it rendered ([`Self::partial_pass`]).
    pub interrupted: bool,
    /// Photon-primitive contributions formed with the isotropic phase function's
    /// constant `1/4π`, folded in at compile time, instead of a phase evaluation: all of
    /// them ([`PassStats::contributions`], those of value above 0) in an isotropic
    /// medium, none under Henyey–Greenstein. A lower bound: queries that were
    /// occluded or outside the kernel skip the phase under either.
    pub phase_evaluations_skipped: u64,
    /// Where the render was stopped during its first pass: the pixels that pass
    /// rendered, out of all (the others are black). A pass stopped after others were
    /// completed is dropped instead, so that every pixel has the same passes.
    pub partial_pass: Option<[u64; 2]>,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Threads used.
    pub threads: usize,
    /// Image size.
    pub resolution: [u32; 2],
    /// Summed counters over passes.
    pub totals: PassStats,
    /// Primitives by kind per pass (mean): points, beams, planes, volumes.
    pub primitives_per_pass: [f64; 4],
    /// Bytes per primitive by kind, as stored (with power and flags).
    pub bytes_per_primitive: [usize; 4],
    /// Fraction of planes (volumes) that were degenerate and fell back to a beam (plane).
    pub fallback_fraction: f64,
    /// Peak resident memory of the process, bytes (Linux `VmHWM`), if known.
    pub peak_memory_bytes: Option<u64>,
    /// Photon paths traced per second of tracing and building.
    pub photon_paths_per_second: f64,
    /// Camera-segment queries per second of rendering.
    pub segment_queries_per_second: f64,
    /// CPU seconds of the process during the render (user and system, all threads),
    /// if known.
    pub cpu_seconds: Option<f64>,
    /// The host's speed before and after the render: nanoseconds per `libm::exp` call
    /// ([`exp_ns`]), the kernel benches' baseline. On a shared machine it varies with
    /// load by a factor of two or more; CPU seconds of two runs compare in units of it.
    pub exp_ns: [f64; 2],
}

/// The running state of a render after a pass, shown to an observer.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// Passes completed.
    pub passes: u64,
    /// Seconds since the first pass started.
    pub seconds: f64,
    /// Per-pixel sum of the pass images (the mean is `sum / passes`).
    pub sum: &'a [DVec3],
    /// Per-pixel sum of the squared pass images.
    pub sum_sq: &'a [DVec3],
}

impl Progress<'_> {
    /// The mean image so far.
    pub fn mean(&self) -> Vec<DVec3> {
        let k = self.passes as f64;
        self.sum.iter().map(|s| *s / k).collect()
    }

    /// Per-pixel variance of the pass images divided by the pass count: the squared
    /// standard error of each pixel of [`mean`](Self::mean) (0 with one pass).
    pub fn variance_of_mean(&self) -> Vec<DVec3> {
        let k = self.passes as f64;
        if self.passes < 2 {
            return vec![DVec3::ZERO; self.sum.len()];
        }
        self.sum
            .iter()
            .zip(self.sum_sq)
            .map(|(s, q)| ((*q - *s * *s / k) / (k - 1.0)).max(DVec3::ZERO) / k)
            .collect()
    }
}

/// Renders `scene` with `settings` until the budget is spent or `stop` is raised.
pub fn render(
    scene: &Scene,
    settings: &Settings,
    options: &RenderOptions,
    stop: &AtomicBool,
) -> Result<Rendered, String> {
    render_observed(scene, settings, options, stop, |_| true)
}

/// [`render`], calling `observe` after every pass; it returns `false` to end the render
/// there (as if the budget were spent). The time `observe` takes counts against the
/// budget, so it should be short.
pub fn render_observed(
    scene: &Scene,
    settings: &Settings,
    options: &RenderOptions,
    stop: &AtomicBool,
    mut observe: impl FnMut(Progress<'_>) -> bool,
) -> Result<Rendered, String> {
    check_budget(scene, settings, options.max_primitives)?;
    let cam = scene.camera;
    let n = (cam.width * cam.height) as usize;
    let mut sum = vec![DVec3::ZERO; n];
    let mut sum_sq = vec![DVec3::ZERO; n];
    let mut totals = PassStats::default();
    let mut passes = 0u64;
    let exp_before = exp_ns();
    let cpu_before = cpu_seconds();
    let start = Instant::now();
    let bar = progress(options);
    let mut last_radius = settings.radius;
    // The time at the end of the last pass: what the observer saw is what ends the
    // render, so an observer waiting for the budget's last second is always called.
    let mut elapsed = 0.0;
    // A first pass stopped part-way: what it rendered is written if nothing else is.
    let mut partial = None;
    loop {
        let done = match options.budget {
            Budget::Passes(k) => passes >= k,
            Budget::Seconds(s) => passes > 0 && elapsed >= s,
        };
        if done || stop.load(Ordering::Relaxed) {
            break;
        }
        let pass = Pass::new(scene, settings, passes);
        let total: u64 = pass.primitive_counts().iter().sum();
        if total > options.max_primitives {
            return Err(primitive_budget_message(total, options.max_primitives));
        }
        last_radius = pass.radius();
        let out = pass.render(stop);
        if !out.is_complete() {
            if passes == 0 && out.rendered > 0 {
                partial = Some(out);
            }
            break;
        }
        let (image, stats) = (out.image, out.stats);
        for ((s, q), p) in sum.iter_mut().zip(sum_sq.iter_mut()).zip(&image) {
            *s += *p;
            *q += *p * *p;
        }
        if stats.grids_over_cap > 0 && totals.grids_over_cap == 0 {
            bar.suspend(|| {
                eprintln!(
                    "photon-verify: pass {}: {} primitive kinds would need more than {} camera-grid entries; \
                     their camera rays query the BVH instead (slower, the same estimate)",
                    passes + 1,
                    stats.grids_over_cap,
                    crate::query::MAX_GRID_ENTRIES
                )
            });
        }
        accumulate(&mut totals, &stats);
        passes += 1;
        elapsed = start.elapsed().as_secs_f64();
        let more = observe(Progress {
            passes,
            seconds: elapsed,
            sum: &sum,
            sum_sq: &sum_sq,
        });
        match options.budget {
            Budget::Passes(k) => bar.set_position(passes * 100 / k.max(1)),
            Budget::Seconds(s) => bar.set_position((elapsed / s * 100.0).min(100.0) as u64),
        }
        if !more {
            break;
        }
    }
    bar.finish();
    let partial_pass = partial.as_ref().map(|p| [p.rendered as u64, n as u64]);
    let (mean, variance) = match partial {
        Some(p) => {
            accumulate(&mut totals, &p.stats);
            (p.image, vec![DVec3::ZERO; n])
        }
        None if passes == 0 => {
            return Err(
                "interrupted before the first pass rendered a pixel: nothing to write".into(),
            );
        }
        None => {
            let done = Progress {
                passes,
                seconds: elapsed,
                sum: &sum,
                sum_sq: &sum_sq,
            };
            (done.mean(), done.variance_of_mean())
        }
    };
    // The per-pass counts of a partial first pass are its own.
    let k = passes.max(1) as f64;
    let seconds = start.elapsed().as_secs_f64();
    let planes_built = totals.trace.planes_and_volumes
        + totals.trace.plane_fallbacks
        + totals.trace.volume_fallbacks;
    let summary = Summary {
        scene: scene.name.clone(),
        estimator: settings.estimator.name(),
        photons_per_pass: if settings.estimator == Estimator::Pt {
            0
        } else {
            settings.photons
        },
        radius: [settings.radius, last_radius],
        alpha: settings.alpha,
        control_variate: settings.control_variate,
        orders: [settings.orders.min, settings.orders.max],
        volume_only: settings.volume_only,
        seed: settings.seed,
        budget: options.budget,
        passes,
        interrupted: stop.load(Ordering::Relaxed),
        partial_pass,
        phase_evaluations_skipped: match scene.medium {
            Some(m) if m.hg().is_none() => totals.contributions,
            _ => 0,
        },
        seconds,
        threads: rayon::current_num_threads(),
        resolution: [cam.width, cam.height],
        totals,
        primitives_per_pass: totals.primitives.map(|c| c as f64 / k),
        bytes_per_primitive: crate::photon::BYTES_PER_PRIMITIVE,
        fallback_fraction: if planes_built > 0 {
            (totals.trace.plane_fallbacks + totals.trace.volume_fallbacks) as f64
                / planes_built as f64
        } else {
            0.0
        },
        peak_memory_bytes: peak_memory(),
        photon_paths_per_second: if totals.build_seconds > 0.0 {
            totals.trace.paths as f64 / totals.build_seconds
        } else {
            0.0
        },
        segment_queries_per_second: if totals.render_seconds > 0.0 {
            totals.segments as f64 / totals.render_seconds
        } else {
            0.0
        },
        // Whole ticks of 1/100 s, so the difference is rounded to them.
        cpu_seconds: cpu_seconds()
            .zip(cpu_before)
            .map(|(now, then)| ((now - then) * 100.0).round() / 100.0),
        exp_ns: [exp_before, exp_ns()],
    };
    Ok(Rendered {
        image: Image {
            width: cam.width,
            height: cam.height,
            pixels: mean,
        },
        variance,
        summary,
    })
}

/// Refuses a render whose first pass would exceed the primitive budget, from a pilot of
/// at most 1000 photon paths, before any large allocation.
fn check_budget(scene: &Scene, settings: &Settings, max: u64) -> Result<(), String> {
    if settings.estimator == Estimator::Pt || settings.photons == 0 {
        return Ok(());
    }
    let pilot_paths = settings.photons.min(1000);
    let pilot = Settings {
        photons: pilot_paths,
        ..*settings
    };
    // Pass 0's own photons (the first `pilot_paths` of them): a typical pass.
    let counts = Pass::new(scene, &pilot, 0).primitive_counts();
    let per_path = counts.iter().sum::<u64>() as f64 / pilot_paths as f64;
    let projected = (per_path * settings.photons as f64).ceil() as u64;
    if projected > max {
        Err(primitive_budget_message(projected, max))
    } else {
        Ok(())
    }
}

fn primitive_budget_message(n: u64, max: u64) -> String {
    format!(
        "primitive budget exceeded: one pass would build about {n} photon primitives, more than --max-primitives {max}; \
         lower --photons or raise --max-primitives (each primitive costs ~200 bytes with its BVH)"
    )
}

fn accumulate(t: &mut PassStats, s: &PassStats) {
    t.trace.add(&s.trace);
    t.segments += s.segments;
    t.evaluations += s.evaluations;
    t.contributions += s.contributions;
    t.shadow_rays += s.shadow_rays;
    t.shadow_rays_skipped += s.shadow_rays_skipped;
    for (a, b) in t.primitives.iter_mut().zip(s.primitives) {
        *a += b;
    }
    t.grids_over_cap += s.grids_over_cap;
    t.build_seconds += s.build_seconds;
    t.render_seconds += s.render_seconds;
}

/// A progress bar that appears only once its task has run for a second (never with
/// `quiet`), and then ticks on its own, so a long pass shows that it is alive. It
/// dereferences to the [`indicatif::ProgressBar`] it draws.
pub struct DelayedBar {
    bar: indicatif::ProgressBar,
    /// Dropped to tell the thread that would reveal the bar that the task has ended.
    done: Option<std::sync::mpsc::Sender<()>>,
    reveal: Option<std::thread::JoinHandle<()>>,
}

impl DelayedBar {
    /// A bar of `len` steps drawn with `template` (indicatif's syntax).
    pub fn new(quiet: bool, len: u64, template: &str) -> Self {
        use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
        use std::time::Duration;
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        if quiet {
            return Self {
                bar,
                done: None,
                reveal: None,
            };
        }
        let (done, ended) = std::sync::mpsc::channel::<()>();
        let shown = bar.clone();
        let reveal = std::thread::spawn(move || {
            // A timeout means the task is still running; a dropped sender, that it ended.
            if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                ended.recv_timeout(Duration::from_secs(1))
            {
                shown.set_draw_target(ProgressDrawTarget::stderr());
                shown.enable_steady_tick(Duration::from_millis(200));
            }
        });
        Self {
            bar,
            done: Some(done),
            reveal: Some(reveal),
        }
    }

    /// Ends the bar and clears it from the terminal (as dropping it does, on any path).
    pub fn finish(self) {}
}

impl Drop for DelayedBar {
    fn drop(&mut self) {
        drop(self.done.take());
        if let Some(thread) = self.reveal.take() {
            // The thread only waits and sets the draw target: it cannot panic.
            let _ = thread.join();
        }
        self.bar.finish_and_clear();
    }
}

impl std::ops::Deref for DelayedBar {
    type Target = indicatif::ProgressBar;

    fn deref(&self) -> &Self::Target {
        &self.bar
    }
}

fn progress(options: &RenderOptions) -> DelayedBar {
    DelayedBar::new(
        options.quiet,
        100,
        "{spinner} [{elapsed_precise}] {bar:40} {percent}%",
    )
}

/// CPU seconds of this process so far, user and system, from `/proc/self/stat` (fields
/// 14 and 15, in clock ticks of 1/100 s, Linux's `USER_HZ` on every architecture).
pub fn cpu_seconds() -> Option<f64> {
    cpu_seconds_at("/proc/self/stat")
}

/// [`cpu_seconds`] of the process `pid` (a child, say).
pub fn cpu_seconds_of(pid: u32) -> Option<f64> {
    cpu_seconds_at(&format!("/proc/{pid}/stat"))
}

fn cpu_seconds_at(path: &str) -> Option<f64> {
    let stat = std::fs::read_to_string(path).ok()?;
    // The command name (field 2) is parenthesised and may hold spaces: count from the
    // last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace().skip(11);
    let user: u64 = fields.next()?.parse().ok()?;
    let system: u64 = fields.next()?.parse().ok()?;
    Some((user + system) as f64 / 100.0)
}

/// Nanoseconds per `libm::exp` call on this machine now: the fastest of 100 passes over
/// 1024 arguments in `[−4, 0)` (as the kernel benches' baseline), about 1 ms in all.
pub fn exp_ns() -> f64 {
    let args: Vec<f64> = (0..1024)
        .map(|i| -4.0 * (i as f64 + 0.5) / 1024.0)
        .collect();
    let mut best = f64::INFINITY;
    for _ in 0..100 {
        let start = Instant::now();
        for &x in &args {
            std::hint::black_box(libm::exp(std::hint::black_box(x)));
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / args.len() as f64);
    }
    best
}

/// Peak resident set size from `/proc/self/status` (`VmHWM`), in bytes.
pub fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Writes `OUT.exr`, `OUT.png` and `OUT.json` for a render to `out` (its extension, if
/// any, is replaced). Returns the three paths.
pub fn write_outputs(rendered: &Rendered, out: &Path) -> Result<[PathBuf; 3], String> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let exr = out.with_extension("exr");
    let png = out.with_extension("png");
    let json = out.with_extension("json");
    rendered.image.write_exr(&exr)?;
    rendered.image.write_png(&png)?;
    let text = serde_json::to_string_pretty(&rendered.summary).map_err(|e| e.to_string())?;
    std::fs::write(&json, text + "\n")
        .map_err(|e| format!("cannot write {}: {e}", json.display()))?;
    Ok([exr, png, json])
}

/// The radiance along one ray, with its standard error from independent passes.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeResult {
    /// Mean radiance per channel.
    pub radiance: [f64; 3],
    /// Standard error per channel.
    pub standard_error: [f64; 3],
    /// Passes.
    pub passes: u64,
    /// Camera samples per pass.
    pub samples_per_pass: u64,
    /// Seconds.
    pub seconds: f64,
    /// Estimator.
    pub estimator: &'static str,
}

/// Estimates the radiance arriving at `origin` along `−dir` (the ray `origin + t dir`),
/// with `samples` camera samples per pass, until the budget is spent.
pub fn probe(
    scene: &Scene,
    settings: &Settings,
    origin: DVec3,
    dir: DVec3,
    budget: Budget,
    samples: u64,
    stop: &AtomicBool,
) -> Result<ProbeResult, String> {
    let dir = dir.try_normalize().ok_or("--dir must be non-zero")?;
    let inside = scene.in_medium(origin);
    let start = Instant::now();
    let (mut sum, mut sum_sq, mut passes) = (DVec3::ZERO, DVec3::ZERO, 0u64);
    loop {
        let done = match budget {
            Budget::Passes(k) => passes >= k,
            Budget::Seconds(s) => passes >= 2 && start.elapsed().as_secs_f64() >= s,
        };
        if done || stop.load(Ordering::Relaxed) {
            break;
        }
        let pass = Pass::new(scene, settings, passes);
        let mut acc = DVec3::ZERO;
        for i in 0..samples {
            let mut rng = Rng::new(settings.seed, crate::integrator::camera_stream(passes), i);
            acc += pass.radiance(origin, dir, inside, &mut rng);
        }
        let mean = acc / samples as f64;
        sum += mean;
        sum_sq += mean * mean;
        passes += 1;
    }
    if passes < 2 {
        return Err("a probe needs at least two passes for its standard error".into());
    }
    let k = passes as f64;
    let mean = sum / k;
    let var = ((sum_sq - sum * mean) / (k - 1.0)).max(DVec3::ZERO) / k;
    Ok(ProbeResult {
        radiance: mean.to_array(),
        standard_error: [var.x.sqrt(), var.y.sqrt(), var.z.sqrt()],
        passes,
        samples_per_pass: samples,
        seconds: start.elapsed().as_secs_f64(),
        estimator: settings.estimator.name(),
    })
}
