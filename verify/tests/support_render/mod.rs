//! Helpers of `verify/tests/render.rs` and `chromatic.rs`: render settings, per-pass
//! region and channel means with their standard errors, z-scores, the closed form of single scattering from a point
//! light in an infinite medium (by split double-exponential quadrature), and the
//! command-line runner.
//!
//! Nothing here estimates radiance: the closed form is this file's own derivation, and
//! the statistics only summarise what the renderer returns.

// Each helper is used by some tests only.
#![allow(dead_code)]

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

use glam::DVec3;
use photon_kernels::kernel::Kernel;
use photon_verify::integrator::{Estimator, Pass, Settings};
use photon_verify::photon::Orders;
use photon_verify::sampling::Rng;
use photon_verify::scene::Scene;

/// `PHOTON_TESTS_HEAVY=1` selects the long versions.
pub fn heavy() -> bool {
    std::env::var("PHOTON_TESTS_HEAVY").is_ok_and(|v| v == "1")
}

/// `n` in the default run, `n * factor` in the heavy one.
pub fn scaled(n: u64, factor: u64) -> u64 {
    if heavy() { n * factor } else { n }
}

/// A built-in scene at `side × side` pixels.
pub fn scene(name: &str, side: u32) -> Scene {
    let mut s = Scene::load(name).unwrap_or_else(|e| panic!("built-in scene {name}: {e}"));
    s.set_resolution(side, side);
    s
}

/// A built-in scene with its medium bounded by the box `[min, max]` (a convex,
/// index-matched boundary named `fog`), at `side × side` pixels.
pub fn fenced(name: &str, min: [f64; 3], max: [f64; 3], side: u32) -> Scene {
    let text = photon_verify::scene::builtin_text(name).expect("a built-in scene");
    fence(text, name, min, max, side)
}

/// The scene of `text` (named `name` in messages) with its medium bounded by the box
/// `[min, max]`, as [`fenced`].
pub fn fence(text: &str, name: &str, min: [f64; 3], max: [f64; 3], side: u32) -> Scene {
    bound_by(
        text,
        name,
        &format!("type = \"box\"\nmin = {min:?}\nmax = {max:?}"),
        side,
    )
}

/// The scene of `text` with its medium bounded by a shape named `fog` of the given
/// geometry lines (`type = …` and its keys), at `side × side` pixels.
pub fn bound_by(text: &str, name: &str, geometry: &str, side: u32) -> Scene {
    assert!(text.contains("[medium]\n"), "{name} has a [medium] table");
    let text = text.replacen("[medium]\n", "[medium]\nbounded_by = \"fog\"\n", 1)
        + &format!("\n[[shape]]\nname = \"fog\"\n{geometry}\n");
    let mut s = Scene::from_text(&text, &format!("{name} (fenced)"), None)
        .unwrap_or_else(|e| panic!("fenced {name}: {e}"));
    assert!(s.medium.is_some_and(|m| m.bounded));
    s.set_resolution(side, side);
    s
}

/// Volume-only settings: box kernel, fixed radius (`α = 1`), control variate on,
/// path length 256, orders `lo..=hi`.
pub fn settings(
    estimator: Estimator,
    photons: u64,
    radius: f64,
    (lo, hi): (u32, u32),
    seed: u64,
) -> Settings {
    Settings {
        estimator,
        photons,
        radius,
        alpha: 1.0,
        control_variate: true,
        orders: Orders { min: lo, max: hi },
        volume_only: true,
        seed,
        kernel: Kernel::Box,
        max_depth: 256,
    }
}

/// Mean and standard error of `n` independent samples.
#[derive(Clone, Copy, Debug)]
pub struct Stat {
    /// Sample mean.
    pub mean: f64,
    /// Standard error of the mean, `s/√n`.
    pub se: f64,
    /// Samples.
    pub n: usize,
}

impl Stat {
    /// From samples (at least two).
    pub fn of(samples: &[f64]) -> Self {
        let n = samples.len();
        assert!(n >= 2, "a standard error needs two samples");
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
        Self {
            mean,
            se: (var / n as f64).sqrt(),
            n,
        }
    }

    /// Times a constant (a deliberately wrong variant).
    pub fn times(self, k: f64) -> Self {
        Self {
            mean: self.mean * k,
            se: self.se * k.abs(),
            n: self.n,
        }
    }
}

impl std::fmt::Display for Stat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.5e} ± {:.2e} (n = {})", self.mean, self.se, self.n)
    }
}

/// Channel `c` of a probe's radiance as a statistic over its passes.
pub fn probe_stat(res: &photon_verify::render::ProbeResult, c: usize) -> Stat {
    Stat {
        mean: res.radiance[c],
        se: res.standard_error[c],
        n: res.passes as usize,
    }
}

/// `(a − b) / √(se_a² + se_b²)`.
pub fn z(a: Stat, b: Stat) -> f64 {
    (a.mean - b.mean) / (a.se * a.se + b.se * b.se).sqrt()
}

/// `(a − exact) / se_a`.
pub fn z_exact(a: Stat, exact: f64) -> f64 {
    (a.mean - exact) / a.se
}

/// A partition of (part of) the image into named regions: `region(x, y)` is the
/// region of pixel `(x, y)`, `None` for pixels in none.
pub struct Regions<'a> {
    /// Names, for messages.
    pub names: &'a [&'a str],
    /// The region of a pixel.
    pub of: &'a (dyn Fn(u32, u32) -> Option<usize> + Sync),
}

/// The statistic of one pass: the mean over each region of the channel mean of the
/// pixels. Returns, per region, the mean and standard error over `passes` independent
/// passes `first..first + passes`.
pub fn region_stats(
    scene: &Scene,
    settings: &Settings,
    first: u64,
    passes: u64,
    regions: &Regions,
) -> Vec<Stat> {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let k = regions.names.len();
    pass_stats(scene, settings, first, passes, |image| {
        let mut sum = vec![0.0; k];
        let mut count = vec![0u32; k];
        for y in 0..h {
            for x in 0..w {
                if let Some(r) = (regions.of)(x, y) {
                    let c = image[(y * w + x) as usize];
                    sum[r] += (c.x + c.y + c.z) / 3.0;
                    count[r] += 1;
                }
            }
        }
        (0..k)
            .map(|r| {
                assert!(count[r] > 0, "region {} is empty", regions.names[r]);
                sum[r] / f64::from(count[r])
            })
            .collect()
    })
}

/// The statistic of one pass: the image mean of each colour channel, over `passes`
/// independent passes `first..first + passes`.
pub fn channel_stats(scene: &Scene, settings: &Settings, first: u64, passes: u64) -> [Stat; 3] {
    let stats = pass_stats(scene, settings, first, passes, |image| {
        let mean = image.iter().sum::<DVec3>() / image.len() as f64;
        mean.to_array().to_vec()
    });
    [stats[0], stats[1], stats[2]]
}

/// The mean and standard error of each of `statistic`'s values over the images of
/// passes `first..first + passes`.
fn pass_stats(
    scene: &Scene,
    settings: &Settings,
    first: u64,
    passes: u64,
    statistic: impl Fn(&[DVec3]) -> Vec<f64>,
) -> Vec<Stat> {
    let stop = AtomicBool::new(false);
    let mut per_value: Vec<Vec<f64>> = Vec::new();
    for p in first..first + passes {
        let image = Pass::new(scene, settings, p).render(&stop).image;
        let values = statistic(&image);
        per_value.resize_with(values.len(), || Vec::with_capacity(passes as usize));
        for (all, v) in per_value.iter_mut().zip(values) {
            all.push(v);
        }
    }
    per_value.iter().map(|v| Stat::of(v)).collect()
}

/// The statistic of one pass over a pixel rectangle `[x0, x1) × [y0, y1)` (pixel
/// units): the mean of `n²` camera rays stratified over it (one uniform point in each
/// cell of an `n × n` grid), each through [`Pass::radiance`], channel mean. Its
/// expectation is the rectangle's mean pixel value under uniform jitter, as in
/// [`region_stats`], but one photon map serves many camera rays. Returns the mean and
/// standard error over passes `first..first + passes`.
pub fn rect_stat(
    scene: &Scene,
    settings: &Settings,
    first: u64,
    passes: u64,
    [x0, y0, x1, y1]: [f64; 4],
    n: u64,
) -> Stat {
    use rayon::prelude::*;
    let cam = scene.camera;
    let inside = scene.in_medium(cam.position);
    let samples: Vec<f64> = (first..first + passes)
        .map(|p| {
            let pass = Pass::new(scene, settings, p);
            let values: Vec<f64> = (0..n * n)
                .into_par_iter()
                .map(|i| {
                    let mut rng = Rng::new(settings.seed, 2 + 2 * p, i);
                    let [jx, jy] = rng.pair();
                    let x = x0 + (x1 - x0) * (((i % n) as f64 + jx) / n as f64);
                    let y = y0 + (y1 - y0) * (((i / n) as f64 + jy) / n as f64);
                    let c = pass.radiance(cam.position, cam.direction(x, y), inside, &mut rng);
                    (c.x + c.y + c.z) / 3.0
                })
                .collect();
            values.iter().sum::<f64>() / values.len() as f64
        })
        .collect();
    Stat::of(&samples)
}

// --- Closed form: single scattering from an isotropic point light ---

/// An isotropic point light of intensity `intensity` at `light` in an infinite medium
/// with isotropic phase `1/(4π)`.
#[derive(Clone, Copy, Debug)]
pub struct PointInMedium {
    /// Light position.
    pub light: DVec3,
    /// Radiant intensity (W/sr).
    pub intensity: f64,
    /// Scattering coefficient.
    pub sigma_s: f64,
    /// Extinction coefficient.
    pub sigma_t: f64,
}

/// Double-exponential quadrature of `f` on `[a, b]` to an absolute target.
fn de(f: impl Fn(f64) -> f64, a: f64, b: f64, target: f64) -> f64 {
    quadrature::double_exponential::integrate(f, a, b, target).integral
}

impl PointInMedium {
    /// The single-scattered radiance arriving at `o` from `−w` (the ray `o + s w`, `w`
    /// unit, `s ∈ [0, ∞)`):
    ///
    /// `L = ∫_0^∞ σ_s (1/4π) I e^{−σ_t (s + d(s))} / d(s)² ds`, `d(s) = |o + s w − x_l|`.
    ///
    /// With `s*` the closest approach and `h` the distance there, `s − s* = h tan θ`
    /// gives `ds / d² = dθ / h` and `d = h sec θ`, so (the substitution of Sun et al.
    /// 2005, who tabulate the remaining integral as a special function)
    ///
    /// `L = σ_s I / (4π h) · e^{−σ_t s*} ∫_{θ0}^{π/2} e^{−σ_t h (tan θ + sec θ)} dθ`,
    /// `θ0 = atan(−s*/h)`,
    ///
    /// a bounded, smooth integrand with the `1/d²` peak removed; `tan θ + sec θ` is
    /// formed as `cos θ / (1 − sin θ)` for `θ < 0`, where the two terms cancel. Split at
    /// `θ = 0` (the closest approach) and integrated by double-exponential quadrature.
    pub fn single_scatter(&self, o: DVec3, w: DVec3) -> f64 {
        let rel = o - self.light;
        let s_star = -rel.dot(w);
        let h = (rel + w * s_star).length();
        let theta0 = (-s_star).atan2(h);
        let st = self.sigma_t;
        let f = move |t: f64| {
            let (sin, cos) = t.sin_cos();
            let q = if t < 0.0 {
                cos / (1.0 - sin)
            } else {
                (1.0 + sin) / cos
            };
            if q.is_finite() {
                (-st * (s_star + h * q)).exp()
            } else {
                0.0
            }
        };
        let target = 1e-15;
        let mut integral = 0.0;
        if theta0 < 0.0 {
            integral += de(f, theta0, 0.0, target);
        }
        integral += de(f, theta0.max(0.0), FRAC_PI_2, target);
        self.sigma_s * self.intensity / (4.0 * PI * h) * integral
    }

    /// The same integral by a second route, to check the substitution: quadrature in
    /// `s` itself, split at `s*` into geometric pieces `s* ± h 2^k` (each of which
    /// holds a smooth part of the `1/d²` peak), up to where `σ_t (s + d) > 60`.
    pub fn single_scatter_direct(&self, o: DVec3, w: DVec3) -> f64 {
        let rel = o - self.light;
        let s_star = -rel.dot(w);
        let h = (rel + w * s_star).length();
        let (ss, st, i) = (self.sigma_s, self.sigma_t, self.intensity);
        let f = |s: f64| {
            let d2 = (rel + w * s).length_squared();
            ss / (4.0 * PI) * i * (-st * (s + d2.sqrt())).exp() / d2
        };
        let end = 60.0 / st + s_star.max(0.0);
        let mut cuts = vec![0.0, end];
        let mut step = h;
        while step < end {
            for c in [s_star - step, s_star + step] {
                if c > 0.0 && c < end {
                    cuts.push(c);
                }
            }
            step *= 2.0;
        }
        if s_star > 0.0 && s_star < end {
            cuts.push(s_star);
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts.windows(2)
            .map(|p| {
                let scale = f(0.5 * (p[0] + p[1])) * (p[1] - p[0]);
                de(f, p[0], p[1], 1e-15 * scale.max(1e-300))
            })
            .sum()
    }

    /// The mean of [`single_scatter`](Self::single_scatter) over the square of pixel
    /// half-side `a` (in the camera's tangent-plane units `u, v`, where a ray's angle
    /// from the view axis is `atan(tan_half_fov · √(u² + v²))`) centred on the light's
    /// image, for a camera at distance `dist` looking straight at the light: the
    /// expectation of that image region's mean under uniform pixel jitter.
    ///
    /// The radiance depends on the angle alone, so in polar coordinates `(ρ, φ)` about
    /// the centre the square's mean is `(2/a²) ∫_0^{a√2} G(ρ) ρ Φ(ρ) dρ`, with `Φ(ρ) = π/4`
    /// for `ρ ≤ a` and `π/4 − acos(a/ρ)` beyond (the angle of the square's eighth inside
    /// the circle of radius `ρ`); `G ρ` stays bounded at the centre, where `G ~ 1/h`.
    pub fn centred_square_mean(&self, dist: f64, tan_half_fov: f64, a: f64) -> f64 {
        let o = self.light - DVec3::Z * dist;
        let g = |rho: f64| {
            let psi = (tan_half_fov * rho).atan();
            let w = DVec3::new(psi.sin(), 0.0, psi.cos());
            self.single_scatter(o, w)
        };
        let inner = de(|rho| g(rho) * rho * FRAC_PI_4, 0.0, a, 1e-13 * a * a);
        let outer = de(
            |rho| g(rho) * rho * (FRAC_PI_4 - (a / rho).min(1.0).acos()),
            a,
            a * std::f64::consts::SQRT_2,
            1e-13 * a * a,
        );
        2.0 / (a * a) * (inner + outer)
    }
}

// --- The command line ---

/// A scratch directory for this test binary's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("render-tests")
        .join(name);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// Runs `photon-verify` with `args`.
pub fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_photon-verify"))
        .args(args)
        .output()
        .expect("photon-verify runs")
}

/// Runs `photon-verify` with `args`, killing it (this child, by its handle) if it has
/// not finished within `seconds`.
pub fn cli_within(args: &[&str], seconds: f64) -> Result<Output, String> {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_photon-verify"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("photon-verify starts");
    let start = std::time::Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return Ok(child.wait_with_output().expect("output"));
        }
        if start.elapsed().as_secs_f64() > seconds {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "photon-verify {} did not finish in {seconds} s",
                args.join(" ")
            ));
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// Stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}
