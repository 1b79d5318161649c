//! The renderer's subcommands: `render`, `probe`, `scenes`, `export`.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;
use glam::DVec3;
use photon_kernels::kernel::Kernel;

use crate::integrator::{Estimator, Settings};
use crate::photon::Orders;
use crate::render::{self, Budget, DEFAULT_MAX_PRIMITIVES, RenderOptions};
use crate::scene::{self, Scene};

/// Settings shared by `render` and `probe`.
#[derive(Debug, Args, Clone)]
pub struct EstimatorArgs {
    /// Estimator: pt, pp3d, pb2d, pb3d, bb1d, qb0d, qb1d, vp0d, vb.
    #[arg(long, default_value = "qb1d")]
    pub estimator: String,
    /// Photon paths per pass.
    #[arg(long, default_value_t = 1000)]
    pub photons: u64,
    /// Blur radius of the first pass, in scene units (default: 1/100 of the scene's
    /// bounding-box diagonal).
    #[arg(long)]
    pub radius: Option<f64>,
    /// Progressive radius reduction α in (0, 1); 1 keeps the radius fixed.
    #[arg(long, default_value_t = 1.0)]
    pub alpha: f64,
    /// Naive sampling of chord integrals instead of the control variate.
    #[arg(long)]
    pub no_cv: bool,
    /// Medium-scattering orders: `K`, `K..` or `K..L` (inclusive).
    #[arg(long)]
    pub orders: Option<String>,
    /// Only light whose last scattering before the camera is in the medium.
    #[arg(long)]
    pub volume_only: bool,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Smooth (Epanechnikov) kernels instead of box kernels for the blurred point and
    /// beam estimators.
    #[arg(long)]
    pub smooth_kernel: bool,
    /// Path length limit.
    #[arg(long, default_value_t = 256)]
    pub max_depth: u32,
}

/// `render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A built-in scene name or a TOML file (default: cornell-fog).
    pub scene: Option<String>,
    /// The estimator settings.
    #[command(flatten)]
    pub est: EstimatorArgs,
    /// Render whole passes until this many seconds have passed.
    #[arg(long, conflicts_with = "passes")]
    pub time: Option<f64>,
    /// Render exactly this many passes.
    #[arg(long)]
    pub passes: Option<u64>,
    /// Output path; `.exr`, `.png` and `.json` are written beside it.
    #[arg(long, default_value = "render")]
    pub out: PathBuf,
    /// The most photon primitives one pass may build.
    #[arg(long, default_value_t = DEFAULT_MAX_PRIMITIVES)]
    pub max_primitives: u64,
    /// Override the image width and height.
    #[arg(long, value_name = "WxH")]
    pub resolution: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// `probe`.
#[derive(Debug, Args)]
pub struct ProbeArgs {
    /// A built-in scene name or a TOML file (default: cornell-fog).
    pub scene: Option<String>,
    /// Ray origin `x,y,z` (a leading minus sign is a coordinate, not an option).
    #[arg(long, allow_hyphen_values = true)]
    pub origin: String,
    /// Ray direction `x,y,z` (normalised).
    #[arg(long, allow_hyphen_values = true)]
    pub dir: String,
    /// Only the medium up to this distance along the ray.
    #[arg(long)]
    pub max_dist: Option<f64>,
    /// The estimator settings.
    #[command(flatten)]
    pub est: EstimatorArgs,
    /// Seconds to spend (whole passes, at least two).
    #[arg(long, default_value_t = 5.0)]
    pub time: f64,
    /// Camera samples of the ray per pass.
    #[arg(long, default_value_t = 64)]
    pub samples: u64,
    /// No progress spinner.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_vec(s: &str, what: &str) -> Result<DVec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("{what}: `{s}` is not x,y,z"))
        })
        .collect::<Result<_, _>>()?;
    match parts[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("{what}: `{s}` is not three finite numbers x,y,z")),
    }
}

/// Parses `K`, `K..` or `K..L`.
pub fn parse_orders(s: &str) -> Result<Orders, String> {
    let bad = || format!("--orders: `{s}` is not K, K.. or K..L");
    let num = |t: &str| t.trim().parse::<u32>().map_err(|_| bad());
    let orders = match s.split_once("..") {
        None => {
            let k = num(s)?;
            Orders { min: k, max: k }
        }
        Some((a, "")) => Orders {
            min: num(a)?,
            max: u32::MAX,
        },
        Some((a, b)) => Orders {
            min: num(a)?,
            max: num(b)?,
        },
    };
    if orders.min > orders.max {
        Err(bad())
    } else {
        Ok(orders)
    }
}

/// The settings for a scene from the arguments.
pub fn settings(scene: &Scene, a: &EstimatorArgs) -> Result<Settings, String> {
    let estimator = Estimator::parse(&a.estimator)?;
    let radius = match a.radius {
        Some(r) if r > 0.0 && r.is_finite() => r,
        Some(r) => return Err(format!("--radius must be positive, got {r}")),
        None => default_radius(scene),
    };
    if !(a.alpha > 0.0 && a.alpha <= 1.0) {
        return Err(format!("--alpha must be in (0, 1], got {}", a.alpha));
    }
    let orders = match &a.orders {
        Some(s) => parse_orders(s)?,
        None => Orders::ALL,
    };
    if estimator != Estimator::Pt {
        crate::photon::check_paths(scene, a.photons).map_err(|e| format!("--photons: {e}"))?;
    }
    Ok(Settings {
        estimator,
        photons: a.photons,
        radius,
        alpha: a.alpha,
        control_variate: !a.no_cv,
        orders,
        volume_only: a.volume_only,
        seed: a.seed,
        kernel: if a.smooth_kernel {
            Kernel::Epanechnikov
        } else {
            Kernel::Box
        },
        max_depth: a.max_depth,
    })
}

/// 1/100 of the scene's bounding-box diagonal (or of the camera's distance to the
/// nearest light when the scene is a bare medium).
pub fn default_radius(scene: &Scene) -> f64 {
    let diag = scene.bounds().map_or(0.0, |(lo, hi)| (hi - lo).length());
    let scale = if diag > 0.0 {
        diag
    } else {
        scene.bounds().map_or(1.0, |(lo, hi)| {
            ((lo + hi) * 0.5 - scene.camera.position).length().max(1e-6)
        })
    };
    0.01 * scale
}

/// A stop flag raised by Ctrl-C (installed once per process).
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // If a handler cannot be installed (another library owns SIGINT), Ctrl-C simply
        // ends the process as usual; say so rather than pretend.
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed)) {
            eprintln!("warning: Ctrl-C will not save a partial render ({e})");
        }
        flag
    })
    .clone()
}

/// Parses `--resolution WxH`, sides in `1..=16384`.
pub fn parse_resolution(s: &str) -> Result<[u32; 2], String> {
    s.split_once('x')
        .and_then(|(w, h)| Some([w.parse::<u32>().ok()?, h.parse::<u32>().ok()?]))
        .filter(|r| r.iter().all(|v| (1..=16384).contains(v)))
        .ok_or_else(|| format!("--resolution: `{s}` is not WxH with sides in 1..=16384"))
}

/// Runs `render`.
pub fn render(args: RenderArgs) -> Result<(), String> {
    let name = args.scene.as_deref().unwrap_or(scene::DEFAULT_SCENE);
    let mut scene = Scene::load(name).map_err(|e| e.to_string())?;
    if let Some(res) = &args.resolution {
        let [w, h] = parse_resolution(res)?;
        scene.set_resolution(w, h);
    }
    let settings = settings(&scene, &args.est)?;
    let budget = match (args.time, args.passes) {
        (Some(t), _) if t > 0.0 && t.is_finite() => Budget::Seconds(t),
        (Some(t), _) => return Err(format!("--time must be positive, got {t}")),
        (None, Some(p)) if p > 0 => Budget::Passes(p),
        (None, Some(_)) => return Err("--passes must be at least 1".into()),
        (None, None) => Budget::Passes(1),
    };
    let options = RenderOptions {
        budget,
        max_primitives: args.max_primitives,
        quiet: args.quiet,
    };
    let stop = stop_flag();
    let rendered = render::render(&scene, &settings, &options, &stop)?;
    let paths = render::write_outputs(&rendered, &args.out)?;
    if !args.quiet {
        let s = &rendered.summary;
        let note = match (s.interrupted, s.partial_pass) {
            (_, Some([done, all])) => {
                format!(
                    " (interrupted in the first pass: {done} of {all} pixels rendered, the rest black)"
                )
            }
            (true, None) => " (interrupted: completed passes kept)".to_string(),
            (false, None) => String::new(),
        };
        eprintln!(
            "{}: {} passes of {} in {:.2} s{note}; wrote {}, {}, {}",
            s.scene,
            s.passes,
            s.estimator,
            s.seconds,
            paths[0].display(),
            paths[1].display(),
            paths[2].display()
        );
    }
    Ok(())
}

/// Runs `probe`, printing JSON.
pub fn probe(args: ProbeArgs) -> Result<(), String> {
    let name = args.scene.as_deref().unwrap_or(scene::DEFAULT_SCENE);
    let mut scene = Scene::load(name).map_err(|e| e.to_string())?;
    let settings = settings(&scene, &args.est)?;
    let origin = parse_vec(&args.origin, "--origin")?;
    let dir = parse_vec(&args.dir, "--dir")?;
    if let Some(d) = args.max_dist {
        if !(d > 0.0) {
            return Err(format!("--max-dist must be positive, got {d}"));
        }
        scene.clip_distance = Some(d);
    }
    let stop = stop_flag();
    let bar = render::DelayedBar::new(
        args.quiet,
        args.time.ceil() as u64,
        "{spinner} [{elapsed_precise}] probe",
    );
    let result = render::probe(
        &scene,
        &settings,
        origin,
        dir,
        Budget::Seconds(args.time),
        args.samples.max(1),
        &stop,
    )?;
    bar.finish();
    println!(
        "{}",
        serde_json::to_string_pretty(&result).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// Runs `scenes`.
pub fn scenes() {
    for (name, about, _) in scene::BUILTIN {
        let default = if *name == scene::DEFAULT_SCENE {
            " (default)"
        } else {
            ""
        };
        println!("{name:16} {about}{default}");
    }
}

/// Runs `export NAME [--out FILE]`.
pub fn export(name: &str, out: Option<PathBuf>) -> Result<(), String> {
    let text = scene::builtin_text(name).ok_or_else(|| {
        let names: Vec<_> = scene::BUILTIN.iter().map(|(n, _, _)| *n).collect();
        format!(
            "no built-in scene `{name}` (built-ins: {})",
            names.join(", ")
        )
    })?;
    match out {
        Some(path) => {
            std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
