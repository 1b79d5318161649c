//! `photon-verify report`: error against run time, the project's main job.
//!
//! Every selected estimator renders every scene and image component for K seeds; each
//! run is one progressive render to the largest time budget, and its error against the
//! reference is taken at the first pass boundary past each budget (the time recorded is
//! the actual time). Photon counts per pass are set by a pilot so that one pass takes
//! about a quarter of the smallest budget (or fixed with `--photons`); blur radii are
//! fixed (`--radius`, default 1/100 of the scene's diagonal), so blurred estimators
//! converge to their blurred value and their curves flatten at its bias.
//!
//! The output directory gets `runs.csv` (every measurement), `index.html` and
//! `report.md` (the same content), SVG plots, images at equal time with false-colour
//! error images, the control-variate figure and the anisotropic comparison.

pub mod figures;
pub mod metrics;
pub mod page;
pub mod reference;

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use clap::{Args, ValueEnum};
use glam::DVec3;

use crate::commands::{EstimatorArgs, parse_resolution, settings};
use crate::integrator::Estimator;
use crate::output::Image;
use crate::render::{self, Budget, DEFAULT_MAX_PRIMITIVES, RenderOptions};
use crate::scene::{self, Scene};
use metrics::{Errors, Metric};
use reference::{Component, Effort, Key, Reference};

/// The estimators a report compares by default: every one, and `qb1d` also without the
/// control variate (the supplement's comparison).
pub const DEFAULT_ESTIMATORS: &str = "pt,pp3d,pb2d,pb3d,bb1d,qb0d,qb1d,qb1d-naive,vp0d,vb";

/// The scene of the anisotropic comparison (supplement Fig. 2), and what it compares:
/// beams against unblurred planes.
pub const ANISOTROPIC: (&str, [&str; 2]) = ("cornell-fog-hg", ["bb1d", "qb0d"]);

/// What the budgets count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BudgetUnit {
    /// Wall-clock seconds (the equal-time comparison).
    Seconds,
    /// Passes (deterministic for a seed: what the tests use).
    Passes,
}

/// `report`.
#[derive(Debug, Args, Clone)]
pub struct ReportArgs {
    /// Built-in scene names or TOML files (default: cornell-fog).
    pub scenes: Vec<String>,
    /// Budgets, ascending: seconds (or passes with `--budget-unit passes`).
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,1,2,4")]
    pub budgets: Vec<f64>,
    /// What the budgets count.
    #[arg(long, value_enum, default_value_t = BudgetUnit::Seconds)]
    pub budget_unit: BudgetUnit,
    /// Estimators (`NAME` or `NAME-naive` for naive chord sampling).
    #[arg(long, value_delimiter = ',', default_value = DEFAULT_ESTIMATORS)]
    pub estimators: Vec<String>,
    /// Independent seeds per estimator and budget.
    #[arg(long, default_value_t = 2)]
    pub seeds: u64,
    /// Image components: `volume`, `full`.
    #[arg(long, value_delimiter = ',', default_value = "volume,full")]
    pub components: Vec<String>,
    /// Image size `WxH` for every scene.
    #[arg(long, default_value = "128x128")]
    pub resolution: String,
    /// Photon paths per pass (default: set by a pilot pass so one pass takes about a
    /// quarter of the smallest budget; 1000 with `--budget-unit passes`).
    #[arg(long)]
    pub photons: Option<u64>,
    /// Blur radius (default: 1/100 of each scene's bounding-box diagonal).
    #[arg(long)]
    pub radius: Option<f64>,
    /// The net relMSE for the time-to-error table.
    #[arg(long, default_value_t = 0.1)]
    pub target_relmse: f64,
    /// A missing reference is rendered by `pt` until its own expected relMSE is this ...
    #[arg(long, default_value_t = 2e-4)]
    pub reference_relmse: f64,
    /// ... or for at most this many seconds.
    #[arg(long, default_value_t = 600.0)]
    pub reference_time: f64,
    /// Skip the anisotropic comparison on cornell-fog-hg.
    #[arg(long)]
    pub no_anisotropic: bool,
    /// Output directory.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// First seed (seeds are `seed, seed + 1, ...`).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// One measurement: a run's error at one budget.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Scene name.
    pub scene: String,
    /// Component.
    pub component: Component,
    /// Estimator label (`qb1d-naive` for naive chord sampling).
    pub estimator: String,
    /// Seed.
    pub seed: u64,
    /// The budget (seconds or passes).
    pub budget: f64,
    /// Actual wall-clock seconds at the snapshot.
    pub seconds: f64,
    /// Passes at the snapshot.
    pub passes: u64,
    /// Photon paths per pass.
    pub photons: u64,
    /// Blur radius.
    pub radius: f64,
    /// Errors against the reference.
    pub errors: Errors,
    /// relMSE minus the reference's own expected relMSE (see [`metrics`]).
    pub relmse_net: f64,
    /// Image mean over reference mean ([`Metric::mean_ratio`]).
    pub mean_ratio: f64,
}

impl Row {
    /// The CSV header.
    pub const HEADER: &'static str = "scene,component,estimator,seed,budget,seconds,passes,photons_per_pass,radius,rmse,relmse,relmse_net,efficiency,mean_ratio";

    /// Efficiency `1 / (relMSE_net × seconds)` (NaN where the net error is not positive).
    pub fn efficiency(&self) -> f64 {
        metrics::efficiency(self.relmse_net, self.seconds)
    }

    /// One CSV line (no newline).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{:.6},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
            self.scene,
            self.component.name(),
            self.estimator,
            self.seed,
            self.budget,
            self.seconds,
            self.passes,
            self.photons,
            self.radius,
            self.errors.rmse,
            self.errors.relmse,
            self.relmse_net,
            self.efficiency(),
            self.mean_ratio
        )
    }

    /// Parses a line written by [`csv`](Self::csv).
    pub fn parse_csv(line: &str) -> Result<Row, String> {
        let f: Vec<&str> = line.split(',').collect();
        let bad = |what: &str| format!("CSV line `{line}`: bad {what}");
        if f.len() != 14 {
            return Err(bad("field count"));
        }
        let num = |i: usize, what: &str| f[i].parse::<f64>().map_err(|_| bad(what));
        Ok(Row {
            scene: f[0].to_string(),
            component: Component::parse(f[1])?,
            estimator: f[2].to_string(),
            seed: f[3].parse().map_err(|_| bad("seed"))?,
            budget: num(4, "budget")?,
            seconds: num(5, "seconds")?,
            passes: f[6].parse().map_err(|_| bad("passes"))?,
            photons: f[7].parse().map_err(|_| bad("photons_per_pass"))?,
            radius: num(8, "radius")?,
            errors: Errors {
                rmse: num(9, "rmse")?,
                relmse: num(10, "relmse")?,
            },
            relmse_net: num(11, "relmse_net")?,
            mean_ratio: num(13, "mean_ratio")?,
        })
    }
}

/// An estimator label: the renderer's name and whether chord sampling is naive.
fn parse_label(label: &str) -> Result<(Estimator, bool), String> {
    let (name, naive) = match label.strip_suffix("-naive") {
        Some(n) => (n, true),
        None => (label, false),
    };
    let e = Estimator::parse(name)?;
    if naive && !matches!(e, Estimator::Qb1d | Estimator::Vb) {
        return Err(format!(
            "`{label}`: only qb1d and vb have a control variate to turn off"
        ));
    }
    Ok((e, naive))
}

/// Whether an estimator label is unblurred (its image converges to the reference).
pub fn unblurred(label: &str) -> bool {
    parse_label(label).is_ok_and(|(e, _)| e.blur_dimension() == 0)
}

/// One scene, component and set of estimators to run.
#[derive(Clone, Debug)]
struct Job {
    scene: String,
    component: Component,
    labels: Vec<String>,
}

/// The final image of a run (the first seed's), for the figures.
#[derive(Clone, Debug)]
pub struct Final {
    /// Mean image.
    pub image: Image,
    /// Per-pixel variance of the mean.
    pub variance: Vec<DVec3>,
    /// Seconds.
    pub seconds: f64,
    /// Passes.
    pub passes: u64,
}

/// Everything a report shows.
#[derive(Debug)]
pub struct Results {
    /// The arguments.
    pub args: ReportArgs,
    /// Every measurement.
    pub rows: Vec<Row>,
    /// References by (scene, component).
    pub references: Vec<(String, Component, Reference)>,
    /// First-seed final images by (scene, component, estimator).
    pub finals: HashMap<(String, Component, String), Final>,
    /// Scenes of the main comparison (without the anisotropic extra).
    pub scenes: Vec<String>,
    /// Whether the run was interrupted (what is shown is what completed).
    pub interrupted: bool,
    /// Wall-clock seconds of the whole report.
    pub seconds: f64,
}

/// Runs `report`: renders, measures and writes everything to `args.out`.
pub fn report(args: ReportArgs) -> Result<PathBuf, String> {
    let stop = crate::commands::stop_flag();
    let results = run(args, &stop)?;
    let index = page::write(&results)?;
    if results.interrupted {
        eprintln!("interrupted: the report shows the runs that completed");
    }
    Ok(index)
}

fn validate(args: &ReportArgs) -> Result<(), String> {
    if args.budgets.is_empty() {
        return Err("--budgets: give at least one".into());
    }
    if args.budgets.iter().any(|b| !(*b > 0.0 && b.is_finite())) {
        return Err(format!(
            "--budgets must be positive, got {:?}",
            args.budgets
        ));
    }
    if args.budgets.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("--budgets must ascend, got {:?}", args.budgets));
    }
    if args.budget_unit == BudgetUnit::Passes && args.budgets.iter().any(|b| b.fract() != 0.0) {
        return Err("--budgets: passes must be whole numbers".into());
    }
    if args.seeds == 0 {
        return Err("--seeds must be at least 1".into());
    }
    if !(args.target_relmse > 0.0) || !(args.reference_relmse > 0.0) || !(args.reference_time > 0.0)
    {
        return Err(
            "--target-relmse, --reference-relmse and --reference-time must be positive".into(),
        );
    }
    for l in &args.estimators {
        parse_label(l)?;
    }
    parse_resolution(&args.resolution)?;
    Ok(())
}

/// Renders and measures everything (no files but the CSV and the references).
pub fn run(mut args: ReportArgs, stop: &AtomicBool) -> Result<Results, String> {
    if args.scenes.is_empty() {
        args.scenes.push(scene::DEFAULT_SCENE.to_string());
    }
    validate(&args)?;
    let resolution = parse_resolution(&args.resolution)?;
    let components = args
        .components
        .iter()
        .map(|c| Component::parse(c))
        .collect::<Result<Vec<_>, _>>()?;
    let mut jobs: Vec<Job> = Vec::new();
    for s in &args.scenes {
        for &c in &components {
            jobs.push(Job {
                scene: s.clone(),
                component: c,
                labels: args.estimators.clone(),
            });
        }
    }
    let (aniso_scene, aniso_labels) = ANISOTROPIC;
    if !args.no_anisotropic
        && args.scenes.iter().any(|s| s == scene::DEFAULT_SCENE)
        && !args.scenes.iter().any(|s| s == aniso_scene)
    {
        jobs.push(Job {
            scene: aniso_scene.into(),
            component: Component::Volume,
            labels: aniso_labels.iter().map(|s| s.to_string()).collect(),
        });
    }

    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let csv_path = args.out.join("runs.csv");
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(&csv_path)
            .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?,
    );
    writeln!(csv, "{}", Row::HEADER).map_err(|e| e.to_string())?;

    let start = Instant::now();
    let max_budget = *args.budgets.last().unwrap_or(&1.0);
    let runs: u64 = jobs.iter().map(|j| j.labels.len() as u64).sum::<u64>() * args.seeds;
    let bar = progress_bar(args.quiet, runs);

    let mut results = Results {
        args: args.clone(),
        rows: Vec::new(),
        references: Vec::new(),
        finals: HashMap::new(),
        scenes: args.scenes.clone(),
        interrupted: false,
        seconds: 0.0,
    };
    'jobs: for job in &jobs {
        let mut scene = Scene::load(&job.scene).map_err(|e| e.to_string())?;
        scene.set_resolution(resolution[0], resolution[1]);
        let reference =
            match obtain_reference(&args, &job.scene, job.component, resolution, &bar, stop) {
                Ok(r) => r,
                Err(_) if stop.load(Ordering::Relaxed) => break,
                Err(e) => return Err(e),
            };
        let metric = Metric::new(reference.image.pixels.clone());
        let own = metric.expected(&reference.variance).relmse;
        results
            .references
            .push((scene.name.clone(), job.component, reference));
        for label in &job.labels {
            let (estimator, naive) = parse_label(label)?;
            let base = EstimatorArgs {
                estimator: estimator.name().into(),
                photons: args.photons.unwrap_or(1000),
                radius: args.radius,
                alpha: 1.0,
                no_cv: naive,
                orders: None,
                volume_only: job.component == Component::Volume,
                seed: args.seed,
                smooth_kernel: false,
                max_depth: reference::MAX_DEPTH,
            };
            let mut settings = settings(&scene, &base)?;
            if estimator != Estimator::Pt
                && args.photons.is_none()
                && args.budget_unit == BudgetUnit::Seconds
            {
                bar.set_message(format!(
                    "{} {} {label}: pilot",
                    scene.name,
                    job.component.name()
                ));
                settings.photons =
                    match pilot_photons(&scene, &settings, args.budgets[0] / 4.0, stop) {
                        Ok(p) => p,
                        Err(_) if stop.load(Ordering::Relaxed) => break 'jobs,
                        Err(e) => return Err(e),
                    };
            }
            for k in 0..args.seeds {
                bar.set_message(format!(
                    "{} {} {label} seed {}",
                    scene.name,
                    job.component.name(),
                    k + 1
                ));
                let mut s = settings;
                s.seed = args.seed + k;
                let options = RenderOptions {
                    budget: match args.budget_unit {
                        BudgetUnit::Seconds => Budget::Seconds(max_budget),
                        BudgetUnit::Passes => Budget::Passes(max_budget as u64),
                    },
                    max_primitives: DEFAULT_MAX_PRIMITIVES,
                    quiet: true,
                };
                let mut next = 0usize;
                let mut rows = Vec::new();
                let rendered = render::render_observed(&scene, &s, &options, stop, |p| {
                    let at = match args.budget_unit {
                        BudgetUnit::Seconds => p.seconds,
                        BudgetUnit::Passes => p.passes as f64,
                    };
                    if next < args.budgets.len() && at >= args.budgets[next] {
                        let mean = p.mean();
                        let errors = metric.errors(&mean);
                        let mean_ratio = metric.mean_ratio(&mean);
                        while next < args.budgets.len() && at >= args.budgets[next] {
                            rows.push(Row {
                                scene: scene.name.clone(),
                                component: job.component,
                                estimator: label.clone(),
                                seed: s.seed,
                                budget: args.budgets[next],
                                seconds: p.seconds,
                                passes: p.passes,
                                photons: if estimator == Estimator::Pt {
                                    0
                                } else {
                                    s.photons
                                },
                                radius: s.radius,
                                errors,
                                relmse_net: errors.relmse - own,
                                mean_ratio,
                            });
                            next += 1;
                        }
                    }
                    next < args.budgets.len()
                });
                let rendered = match rendered {
                    Ok(r) => r,
                    Err(_) if stop.load(Ordering::Relaxed) => break 'jobs,
                    Err(e) => return Err(format!("{} {label}: {e}", scene.name)),
                };
                if rendered.summary.interrupted
                    && (next < args.budgets.len() || rendered.summary.partial_pass.is_some())
                {
                    // A partial run would bias the curves toward short budgets: keep
                    // only the budgets it completed, then stop.
                    push_rows(&mut csv, &mut results.rows, rows)?;
                    break 'jobs;
                }
                push_rows(&mut csv, &mut results.rows, rows)?;
                if k == 0 {
                    results.finals.insert(
                        (scene.name.clone(), job.component, label.clone()),
                        Final {
                            image: rendered.image,
                            variance: rendered.variance,
                            seconds: rendered.summary.seconds,
                            passes: rendered.summary.passes,
                        },
                    );
                }
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    results.interrupted = stop.load(Ordering::Relaxed);
    results.seconds = start.elapsed().as_secs_f64();
    Ok(results)
}

fn push_rows(csv: &mut impl Write, all: &mut Vec<Row>, rows: Vec<Row>) -> Result<(), String> {
    for r in rows {
        writeln!(csv, "{}", r.csv()).map_err(|e| format!("cannot write runs.csv: {e}"))?;
        all.push(r);
    }
    csv.flush()
        .map_err(|e| format!("cannot write runs.csv: {e}"))
}

/// Photon paths per pass so that one pass takes about `seconds`: one pilot pass of 100
/// paths, scaled, within `[16, 10⁶]`.
fn pilot_photons(
    scene: &Scene,
    settings: &crate::integrator::Settings,
    seconds: f64,
    stop: &AtomicBool,
) -> Result<u64, String> {
    const PILOT: u64 = 100;
    let pilot = crate::integrator::Settings {
        photons: PILOT,
        // A seed of its own, so the pilot's photons are not one of the runs'.
        seed: settings.seed ^ 0x7069_6c6f_7400_0000,
        ..*settings
    };
    let options = RenderOptions {
        budget: Budget::Passes(1),
        max_primitives: DEFAULT_MAX_PRIMITIVES,
        quiet: true,
    };
    let summary = render::render(scene, &pilot, &options, stop)?.summary;
    if summary.partial_pass.is_some() {
        return Err("interrupted during the pilot pass".into());
    }
    let t = summary.seconds;
    let scaled = PILOT as f64 * seconds / t.max(1e-6);
    Ok(scaled.round().clamp(16.0, 1e6) as u64)
}

fn obtain_reference(
    args: &ReportArgs,
    scene_arg: &str,
    component: Component,
    resolution: [u32; 2],
    bar: &indicatif::ProgressBar,
    stop: &AtomicBool,
) -> Result<Reference, String> {
    let key = Key::new(scene_arg, component, resolution)?;
    let cache = args.out.join("references");
    if let Some(r) = reference::find(&key, &[reference::shipped_dir(), cache.clone()])? {
        return Ok(r);
    }
    bar.set_message(format!(
        "{} {}: reference (pt to relMSE {:e}, at most {} s)",
        key.scene,
        component.name(),
        args.reference_relmse,
        args.reference_time
    ));
    let effort = Effort {
        relmse: args.reference_relmse,
        seconds: args.reference_time,
        quiet: true,
    };
    reference::render_reference(scene_arg, &key, effort, &cache, stop)
}

fn progress_bar(quiet: bool, runs: u64) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(runs);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} runs  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

/// `reference`: renders (or refreshes) references into a directory.
#[derive(Debug, Args, Clone)]
pub struct ReferenceArgs {
    /// Built-in scene names or TOML files (default: cornell-fog).
    pub scenes: Vec<String>,
    /// Image size `WxH`.
    #[arg(long, default_value = "128x128")]
    pub resolution: String,
    /// Image components: `volume`, `full`.
    #[arg(long, value_delimiter = ',', default_value = "volume,full")]
    pub components: Vec<String>,
    /// Render until the reference's own expected relMSE is this ...
    #[arg(long, default_value_t = 2e-4)]
    pub relmse: f64,
    /// ... or for at most this many seconds.
    #[arg(long, default_value_t = 600.0)]
    pub time: f64,
    /// Output directory (the shipped references live in `verify/references`).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `reference`.
pub fn references(mut args: ReferenceArgs) -> Result<Vec<PathBuf>, String> {
    if args.scenes.is_empty() {
        args.scenes.push(scene::DEFAULT_SCENE.to_string());
    }
    let resolution = parse_resolution(&args.resolution)?;
    if !(args.relmse > 0.0 && args.time > 0.0) {
        return Err("--relmse and --time must be positive".into());
    }
    let stop = crate::commands::stop_flag();
    let mut written = Vec::new();
    for s in &args.scenes {
        for c in &args.components {
            let key = Key::new(s, Component::parse(c)?, resolution)?;
            let effort = Effort {
                relmse: args.relmse,
                seconds: args.time,
                quiet: args.quiet,
            };
            let r = reference::render_reference(s, &key, effort, &args.out, &stop)?;
            if !args.quiet {
                eprintln!(
                    "{}: {} passes in {:.1} s, own relMSE {:.3e}",
                    r.path.display(),
                    r.info.passes,
                    r.info.seconds,
                    r.info.relmse
                );
            }
            written.push(r.path);
        }
    }
    Ok(written)
}

/// The directory a figure of `results` is written to, created.
fn subdir(out: &Path, name: &str) -> Result<PathBuf, String> {
    let d = out.join(name);
    std::fs::create_dir_all(&d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips() {
        let row = Row {
            scene: "cornell-fog".into(),
            component: Component::Full,
            estimator: "qb1d-naive".into(),
            seed: 3,
            budget: 0.5,
            seconds: 0.612,
            passes: 7,
            photons: 123,
            radius: 0.0173,
            errors: Errors {
                rmse: 0.25,
                relmse: 0.0625,
            },
            relmse_net: 0.0600,
            mean_ratio: 0.97,
        };
        let back = Row::parse_csv(&row.csv()).unwrap();
        assert_eq!(back, row);
        assert!(Row::parse_csv("a,b").is_err());
    }

    #[test]
    fn labels() {
        assert_eq!(parse_label("qb1d-naive"), Ok((Estimator::Qb1d, true)));
        assert_eq!(parse_label("vb"), Ok((Estimator::Vb, false)));
        assert!(parse_label("bb1d-naive").is_err());
        assert!(
            parse_label("nope")
                .unwrap_err()
                .contains("valid estimators")
        );
        assert!(unblurred("qb0d") && unblurred("pt") && !unblurred("qb1d-naive"));
    }
}
