//! The report's pages: the measurements summarised, the figures written, and the same
//! content as `index.html` and `report.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::figures::{self, Curve, LogRange};
use super::metrics::{self, Metric, Reach};
use super::reference::Component;
use super::{ANISOTROPIC, BudgetUnit, Results, Row, subdir, unblurred};

/// One estimator's curve at one scene and component, averaged over seeds per budget.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    /// The budget.
    pub budget: f64,
    /// Mean seconds.
    pub seconds: f64,
    /// Mean passes.
    pub passes: f64,
    /// Mean and standard error (across seeds) of relMSE.
    pub relmse: (f64, f64),
    /// Mean net relMSE (the reference's own error subtracted).
    pub relmse_net: f64,
    /// Mean RMSE.
    pub rmse: f64,
    /// Mean and standard error of the image mean over the reference mean.
    pub mean_ratio: (f64, f64),
    /// Seeds measured.
    pub seeds: usize,
}

impl Point {
    /// Efficiency of the seed mean: `1 / (relMSE_net × seconds)`.
    pub fn efficiency(&self) -> f64 {
        metrics::efficiency(self.relmse_net, self.seconds)
    }
}

/// The rows of one scene, component and estimator.
pub fn rows_of<'a>(
    rows: &'a [Row],
    scene: &'a str,
    component: Component,
    label: &'a str,
) -> impl Iterator<Item = &'a Row> + 'a {
    rows.iter()
        .filter(move |r| r.scene == scene && r.component == component && r.estimator == label)
}

/// The seed-averaged curve of one scene, component and estimator, by budget.
pub fn curve(rows: &[Row], scene: &str, component: Component, label: &str) -> Vec<Point> {
    let mut budgets: Vec<f64> = rows_of(rows, scene, component, label)
        .map(|r| r.budget)
        .collect();
    budgets.sort_by(f64::total_cmp);
    budgets.dedup();
    budgets
        .into_iter()
        .map(|b| {
            let at: Vec<&Row> = rows_of(rows, scene, component, label)
                .filter(|r| r.budget == b)
                .collect();
            let mean =
                |f: &dyn Fn(&Row) -> f64| at.iter().map(|r| f(r)).sum::<f64>() / at.len() as f64;
            let rel: Vec<f64> = at.iter().map(|r| r.errors.relmse).collect();
            Point {
                budget: b,
                seconds: mean(&|r| r.seconds),
                passes: mean(&|r| r.passes as f64),
                relmse: metrics::mean_and_standard_error(&rel),
                relmse_net: mean(&|r| r.relmse_net),
                rmse: mean(&|r| r.errors.rmse),
                mean_ratio: metrics::mean_and_standard_error(
                    &at.iter().map(|r| r.mean_ratio).collect::<Vec<_>>(),
                ),
                seeds: at.len(),
            }
        })
        .collect()
}

/// The log-log slope of the seed-mean net relMSE against work (seconds, or passes when
/// the budgets count passes) over the budgets from `from` up, with its jackknife
/// standard error over seeds (leave one seed out): `(slope, standard error)`. A per-pass
/// error with a heavy tail (a beam nearly parallel to a camera ray) makes per-seed
/// slopes erratic; the mean over seeds at each budget is what converges at the Monte
/// Carlo rate, `E[relMSE_n] ∝ 1/n`.
pub fn pooled_slope(
    rows: &[Row],
    scene: &str,
    component: Component,
    label: &str,
    unit: BudgetUnit,
    from: f64,
) -> Option<(f64, f64)> {
    let mut seeds: Vec<u64> = rows_of(rows, scene, component, label)
        .map(|r| r.seed)
        .collect();
    seeds.sort_unstable();
    seeds.dedup();
    let fit = |keep: &dyn Fn(u64) -> bool| {
        let mut budgets: Vec<f64> = rows_of(rows, scene, component, label)
            .filter(|r| r.budget >= from)
            .map(|r| r.budget)
            .collect();
        budgets.sort_by(f64::total_cmp);
        budgets.dedup();
        let pts: Vec<(f64, f64)> = budgets
            .iter()
            .map(|&b| {
                let at: Vec<&Row> = rows_of(rows, scene, component, label)
                    .filter(|r| r.budget == b && keep(r.seed))
                    .collect();
                let n = at.len() as f64;
                let x = at
                    .iter()
                    .map(|r| match unit {
                        BudgetUnit::Seconds => r.seconds,
                        BudgetUnit::Passes => r.passes as f64,
                    })
                    .sum::<f64>()
                    / n;
                (x, at.iter().map(|r| r.relmse_net).sum::<f64>() / n)
            })
            .collect();
        metrics::log_log_fit(&pts).map(|(_, b)| b)
    };
    let all = fit(&|_| true)?;
    if seeds.len() < 2 {
        return Some((all, f64::NAN));
    }
    let loo: Vec<f64> = seeds.iter().filter_map(|&s| fit(&|t| t != s)).collect();
    let k = loo.len() as f64;
    let m = loo.iter().sum::<f64>() / k;
    let se = ((k - 1.0) / k * loo.iter().map(|v| (v - m).powi(2)).sum::<f64>()).sqrt();
    Some((all, se))
}

/// The estimators measured for a scene and component, in the order of the arguments.
fn labels_of(results: &Results, scene: &str, component: Component) -> Vec<String> {
    let mut seen: Vec<String> = Vec::new();
    for r in results
        .rows
        .iter()
        .filter(|r| r.scene == scene && r.component == component)
    {
        if !seen.contains(&r.estimator) {
            seen.push(r.estimator.clone());
        }
    }
    seen
}

/// A block of the page.
enum Block {
    Heading(u8, String),
    Para(String),
    /// Header row, then rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// Images with captions, in a row.
    Figures(Vec<(String, String)>),
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn to_html(title: &str, blocks: &[Block]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
body{{font-family:system-ui,sans-serif;max-width:1280px;margin:2em auto;padding:0 1em;color:#222}}\
table{{border-collapse:collapse;margin:0.6em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}\
th{{background:#f3f3f3}}td:first-child,th:first-child{{text-align:left}}\
.figs{{display:flex;flex-wrap:wrap;gap:10px}}figure{{margin:0}}figcaption{{font-size:0.8em;max-width:260px}}\
img.px{{image-rendering:pixelated;width:256px}}\
</style></head><body>\n",
        html_escape(title)
    );
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(h, "<h{l}>{}</h{l}>", html_escape(t));
            }
            Block::Para(t) => {
                let _ = writeln!(h, "<p>{}</p>", html_escape(t));
            }
            Block::Table(head, rows) => {
                h.push_str("<table><tr>");
                for c in head {
                    let _ = write!(h, "<th>{}</th>", html_escape(c));
                }
                h.push_str("</tr>\n");
                for r in rows {
                    h.push_str("<tr>");
                    for c in r {
                        let _ = write!(h, "<td>{}</td>", html_escape(c));
                    }
                    h.push_str("</tr>\n");
                }
                h.push_str("</table>\n");
            }
            Block::Figures(figs) => {
                h.push_str("<div class=\"figs\">\n");
                for (src, cap) in figs {
                    let class = if src.ends_with(".png") {
                        " class=\"px\""
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        h,
                        "<figure><img src=\"{src}\"{class} alt=\"{c}\"><figcaption>{c}</figcaption></figure>",
                        c = html_escape(cap)
                    );
                }
                h.push_str("</div>\n");
            }
        }
    }
    h.push_str("</body></html>\n");
    h
}

fn to_markdown(title: &str, blocks: &[Block]) -> String {
    let mut m = format!("# {title}\n\n");
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(m, "{} {t}\n", "#".repeat(*l as usize));
            }
            Block::Para(t) => {
                let _ = writeln!(m, "{t}\n");
            }
            Block::Table(head, rows) => {
                let _ = writeln!(m, "| {} |", head.join(" | "));
                let _ = writeln!(m, "|{}", "---|".repeat(head.len()));
                for r in rows {
                    let _ = writeln!(m, "| {} |", r.join(" | "));
                }
                m.push('\n');
            }
            Block::Figures(figs) => {
                for (src, cap) in figs {
                    let _ = writeln!(m, "![{cap}]({src})");
                }
                m.push('\n');
                let caps: Vec<&str> = figs.iter().map(|(_, c)| c.as_str()).collect();
                let _ = writeln!(m, "*{}*\n", caps.join(" · "));
            }
        }
    }
    m
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "—".into()
    }
}

fn secs(v: f64) -> String {
    if !v.is_finite() {
        "—".into()
    } else if v < 10.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.1}")
    }
}

/// The CPU model from `/proc/cpuinfo`.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Today's UTC date and time, `YYYY-MM-DD hh:mm`.
fn utc_now() -> String {
    let s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (s.div_euclid(86_400), s.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (proleptic Gregorian, 400-year eras).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60
    )
}

fn git_commit() -> String {
    std::process::Command::new("git")
        .args([
            "-C",
            env!("CARGO_MANIFEST_DIR"),
            "rev-parse",
            "--short",
            "HEAD",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

fn reach_note(r: Option<(f64, Reach)>) -> String {
    match r {
        None => "not reached".into(),
        Some((t, Reach::Interpolated)) => secs(t),
        Some((t, Reach::Below)) => format!("{} (extrapolated, rate −1)", secs(t)),
        Some((t, Reach::Beyond)) => format!("{} (extrapolated, rate −1)", secs(t)),
    }
}

/// Time for `label` to reach the target net relMSE at a scene and component.
pub fn time_to_target(
    results: &Results,
    scene: &str,
    c: Component,
    label: &str,
) -> Option<(f64, Reach)> {
    let pts: Vec<(f64, f64)> = curve(&results.rows, scene, c, label)
        .iter()
        .map(|p| (p.seconds, p.relmse_net))
        .collect();
    metrics::time_to_error(&pts, results.args.target_relmse)
}

/// Writes every figure and both pages; returns the path of `index.html`.
pub fn write(results: &Results) -> Result<PathBuf, String> {
    let out = &results.args.out;
    let img_dir = subdir(out, "images")?;
    let plot_dir = subdir(out, "plots")?;
    figures::write_colour_bar(&img_dir.join("colour-bar.png"))?;
    let a = &results.args;
    let unit = match a.budget_unit {
        BudgetUnit::Seconds => "s",
        BudgetUnit::Passes => "passes",
    };
    let mut blocks = vec![
        Block::Para(format!(
            "Scenes {} at {} pixels; estimators {}; budgets {} {unit}; {} seed(s) each; \
             report took {:.0} s{}.",
            results.scenes.join(", "),
            a.resolution,
            a.estimators.join(", "),
            a.budgets
                .iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            a.seeds,
            results.seconds,
            if results.interrupted {
                " (interrupted: only completed runs are shown)"
            } else {
                ""
            }
        )),
        Block::Para(format!(
            "Machine: {}, {} rayon threads; {}; photon-kernels commit {}; \
             command: photon-verify {}.",
            cpu_model(),
            rayon::current_num_threads(),
            utc_now(),
            git_commit(),
            std::env::args().skip(1).collect::<Vec<_>>().join(" ")
        )),
        Block::Para(
            "Error is relMSE = mean over pixels and channels of (x − r)² / (r² + ε), \
             ε = (0.01 · mean reference)², against a path-traced reference; the net relMSE \
             subtracts the reference's own expected relMSE (its per-pixel variance), which \
             makes it an unbiased estimate of the error against the true image. \
             Efficiency = 1 / (net relMSE × seconds). Each run is one progressive render, \
             measured at the first pass boundary past each budget; error bars are ± one \
             standard error across seeds. Blur radii are fixed, so blurred estimators \
             (pp3d, pb2d, pb3d, bb1d, qb1d) flatten at their bias; the unblurred ones (pt, \
             qb0d, vp0d, vb) fall at the Monte Carlo rate, slope −1 in a log-log plot of \
             relMSE against time (apart from the beam-carried light that directly follows a \
             surface or the light, blurred in every photon estimator)."
                .into(),
        ),
    ];

    // Headline: time to error, and planes with the control variate against beams.
    let mut pairs: Vec<(String, Component)> = Vec::new();
    for r in &results.rows {
        if !pairs
            .iter()
            .any(|(s, c)| *s == r.scene && *c == r.component)
        {
            pairs.push((r.scene.clone(), r.component));
        }
    }
    blocks.push(Block::Heading(
        2,
        format!("Time to reach net relMSE {:e} (seconds)", a.target_relmse),
    ));
    let mut all_labels: Vec<String> = Vec::new();
    for (s, c) in &pairs {
        for l in labels_of(results, s, *c) {
            if !all_labels.contains(&l) {
                all_labels.push(l);
            }
        }
    }
    let mut head = vec!["estimator".to_string()];
    head.extend(pairs.iter().map(|(s, c)| format!("{s} ({})", c.name())));
    let rows: Vec<Vec<String>> = all_labels
        .iter()
        .map(|l| {
            let mut row = vec![l.clone()];
            row.extend(pairs.iter().map(|(s, c)| {
                if labels_of(results, s, *c).contains(l) {
                    reach_note(time_to_target(results, s, *c, l))
                } else {
                    "".into()
                }
            }));
            row
        })
        .collect();
    blocks.push(Block::Table(head, rows));
    blocks.push(Block::Para(
        "Interpolated (log-log) between the budgets that bracket the target; outside them, \
         extrapolated from the nearest budget at the Monte Carlo rate, error ∝ 1/time, which \
         is optimistic for the blurred estimators (their bias does not fall)."
            .into(),
    ));
    let mut ratios = Vec::new();
    for (s, c) in &pairs {
        let labels = labels_of(results, s, *c);
        if labels.iter().any(|l| l == "qb1d") && labels.iter().any(|l| l == "bb1d") {
            let tq = time_to_target(results, s, *c, "qb1d").map(|t| t.0);
            let tb = time_to_target(results, s, *c, "bb1d").map(|t| t.0);
            let (pq, pb) = (
                curve(&results.rows, s, *c, "qb1d").last().copied(),
                curve(&results.rows, s, *c, "bb1d").last().copied(),
            );
            let eff = match (pq, pb) {
                (Some(q), Some(b)) => q.efficiency() / b.efficiency(),
                _ => f64::NAN,
            };
            ratios.push(vec![
                format!("{s} ({})", c.name()),
                match (tq, tb) {
                    (Some(q), Some(b)) => format!("{:.2}", b / q),
                    _ => "—".into(),
                },
                if eff.is_finite() {
                    format!("{eff:.2}")
                } else {
                    "—".into()
                },
            ]);
        }
    }
    if !ratios.is_empty() {
        blocks.push(Block::Para(
            "Planes with the control variate (qb1d) against beams (bb1d): the ratio of their \
             times to the target error, and of their efficiencies at the largest budget \
             (above 1: planes are better)."
                .into(),
        ));
        blocks.push(Block::Table(
            vec![
                "scene".into(),
                "time(bb1d) / time(qb1d)".into(),
                "efficiency(qb1d) / efficiency(bb1d)".into(),
            ],
            ratios,
        ));
    }

    for (scene, c) in &pairs {
        section(results, scene, *c, &img_dir, &plot_dir, &mut blocks)?;
    }
    cv_figure(results, &img_dir, &mut blocks)?;
    anisotropic(results, &mut blocks);
    references_table(results, &mut blocks);
    blocks.push(Block::Para(
        "Every measurement is in runs.csv (one row per run and budget).".into(),
    ));

    let title = "photon-verify: error against run time";
    let index = out.join("index.html");
    std::fs::write(&index, to_html(title, &blocks))
        .map_err(|e| format!("cannot write {}: {e}", index.display()))?;
    let md = out.join("report.md");
    std::fs::write(&md, to_markdown(title, &blocks))
        .map_err(|e| format!("cannot write {}: {e}", md.display()))?;
    Ok(index)
}

fn file_stem(scene: &str, c: Component) -> String {
    format!("{scene}-{}", c.name())
}

/// Error range of the false-colour error images: relative error 0.1 % to 100 %.
const ERROR_RANGE: LogRange = LogRange { lo: 1e-3, hi: 1.0 };

fn section(
    results: &Results,
    scene: &str,
    c: Component,
    img_dir: &Path,
    plot_dir: &Path,
    blocks: &mut Vec<Block>,
) -> Result<(), String> {
    let Some((_, _, reference)) = results
        .references
        .iter()
        .find(|(s, rc, _)| s == scene && *rc == c)
    else {
        return Ok(());
    };
    let labels = labels_of(results, scene, c);
    let stem = file_stem(scene, c);
    blocks.push(Block::Heading(
        2,
        format!(
            "{scene}, {} image",
            match c {
                Component::Volume => "volume-only",
                Component::Full => "full",
            }
        ),
    ));
    let curves: Vec<Curve> = labels
        .iter()
        .enumerate()
        .map(|(i, l)| Curve {
            label: l.clone(),
            colour: i,
            points: curve(&results.rows, scene, c, l)
                .iter()
                .map(|p| {
                    let (m, se) = p.relmse;
                    [p.seconds, m, (m - se).max(m * 0.01), m + se]
                })
                .collect(),
        })
        .collect();
    let plot = format!("{stem}.svg");
    figures::plot_error_against_time(
        &plot_dir.join(&plot),
        &format!("{scene} ({}): relMSE against time", c.name()),
        "relMSE",
        &curves,
        Some(reference.info.relmse),
    )?;
    blocks.push(Block::Figures(vec![(
        format!("plots/{plot}"),
        "relMSE against wall-clock time, log-log; dashed: the reference's own expected relMSE"
            .into(),
    )]));
    let mut rows = Vec::new();
    for l in &labels {
        let pts = curve(&results.rows, scene, c, l);
        let Some(last) = pts.last() else { continue };
        let budgets = &results.args.budgets;
        let from = budgets[1.min(budgets.len() - 1)];
        let slope = pooled_slope(&results.rows, scene, c, l, results.args.budget_unit, from);
        let photons = rows_of(&results.rows, scene, c, l)
            .map(|r| r.photons)
            .next()
            .unwrap_or(0);
        rows.push(vec![
            l.clone(),
            if unblurred(l) { "no" } else { "yes" }.into(),
            if photons == 0 {
                "—".into()
            } else {
                photons.to_string()
            },
            format!("{:.1}", last.passes),
            secs(last.seconds),
            format!("{} ± {}", sci(last.relmse.0), sci(last.relmse.1)),
            sci(last.relmse_net),
            sci(last.rmse),
            format!("{:.3} ± {:.3}", last.mean_ratio.0, last.mean_ratio.1),
            sci(last.efficiency()),
            match slope {
                Some((m, se)) if se.is_finite() => format!("{m:.2} ± {se:.2}"),
                Some((m, _)) => format!("{m:.2}"),
                None => "—".into(),
            },
            reach_note(time_to_target(results, scene, c, l)),
        ]);
    }
    blocks.push(Block::Para(format!(
        "At the largest budget ({}), mean over seeds:",
        results
            .args
            .budgets
            .last()
            .map_or(String::new(), |b| b.to_string())
    )));
    blocks.push(Block::Table(
        [
            "estimator",
            "blurred",
            "photons/pass",
            "passes",
            "seconds",
            "relMSE",
            "net relMSE",
            "RMSE",
            "mean / reference mean",
            "efficiency",
            "slope of log net relMSE (from the 2nd budget)",
            "time to target (s)",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));

    // Images at equal time with their error images, at the reference's exposure.
    let metric = Metric::new(reference.image.pixels.clone());
    let exposure = reference.image.exposure();
    let ref_png = format!("{stem}-reference.png");
    reference
        .image
        .write_png_exposed(exposure, &img_dir.join(&ref_png))?;
    let mut figs = vec![(
        format!("images/{ref_png}"),
        format!(
            "reference: pt, {} passes, own relMSE {}",
            reference.info.passes,
            sci(reference.info.relmse)
        ),
    )];
    for l in &labels {
        let Some(f) = results.finals.get(&(scene.to_string(), c, l.clone())) else {
            continue;
        };
        let png = format!("{stem}-{l}.png");
        let err_png = format!("{stem}-{l}-error.png");
        f.image.write_png_exposed(exposure, &img_dir.join(&png))?;
        let map = metric.relative_error_map(&f.image.pixels);
        figures::write_false_colour(
            &map,
            f.image.width,
            f.image.height,
            ERROR_RANGE,
            &img_dir.join(&err_png),
        )?;
        let e = metric.errors(&f.image.pixels);
        figs.push((
            format!("images/{png}"),
            format!(
                "{l}: {} s, {} passes, relMSE {}",
                secs(f.seconds),
                f.passes,
                sci(e.relmse)
            ),
        ));
        figs.push((format!("images/{err_png}"), format!("{l}: relative error")));
    }
    blocks.push(Block::Para(
        "At equal time (the largest budget, first seed), at the reference's exposure; beside \
         each, its per-pixel relative error of luminance |x − r| / (r + √ε) on a log colour \
         scale from 0.1 % (dark) to 100 % (light):"
            .into(),
    ));
    blocks.push(Block::Figures(figs));
    blocks.push(Block::Figures(vec![(
        "images/colour-bar.png".into(),
        "colour scale: 0.1 % … 100 % (log)".into(),
    )]));
    Ok(())
}

/// The supplement's control-variate figure: per-pixel variance of `qb1d` with naive
/// chord sampling beside the control variate's, equal time, volume-only, first scene.
fn cv_figure(results: &Results, img_dir: &Path, blocks: &mut Vec<Block>) -> Result<(), String> {
    let Some(scene) = results.scenes.first() else {
        return Ok(());
    };
    let key = |l: &str| (scene.clone(), Component::Volume, l.to_string());
    let (Some(cv), Some(naive)) = (
        results.finals.get(&key("qb1d")),
        results.finals.get(&key("qb1d-naive")),
    ) else {
        return Ok(());
    };
    let (vc, vn) = (
        figures::channel_mean(&cv.variance),
        figures::channel_mean(&naive.variance),
    );
    let range = LogRange::spanning(&[&vc, &vn], 0.01);
    let (w, h) = (cv.image.width, cv.image.height);
    figures::write_false_colour(&vn, w, h, range, &img_dir.join("cv-variance-naive.png"))?;
    figures::write_false_colour(
        &vc,
        w,
        h,
        range,
        &img_dir.join("cv-variance-control-variate.png"),
    )?;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (mn, mc) = (mean(&vn), mean(&vc));
    // Per pass: the variance of one pass's image, `passes × variance of the mean`.
    let (pn, pc) = (mn * naive.passes as f64, mc * cv.passes as f64);
    blocks.push(Block::Heading(
        2,
        "The control variate (supplement figure)".into(),
    ));
    blocks.push(Block::Para(format!(
        "{scene}, volume-only, qb1d at equal time: per-pixel variance of the mean image with \
         naive chord sampling ({} passes) beside the control variate ({} passes), one log \
         colour scale from {} to {}. Mean variance of the mean: naive {}, control variate {} \
         (ratio {:.2}); per pass: naive {}, control variate {} (ratio {:.2}). The variance \
         includes the photons' own (which chord sampling cannot change), so the ratio is \
         smaller than for the chord integral alone (tests/unbiased.rs measures that).",
        naive.passes,
        cv.passes,
        sci(range.lo),
        sci(range.hi),
        sci(mn),
        sci(mc),
        mn / mc,
        sci(pn),
        sci(pc),
        pn / pc
    )));
    blocks.push(Block::Figures(vec![
        (
            "images/cv-variance-naive.png".into(),
            "qb1d, naive chord sampling: variance".into(),
        ),
        (
            "images/cv-variance-control-variate.png".into(),
            "qb1d, control variate: variance".into(),
        ),
        ("images/colour-bar.png".into(), "colour scale (log)".into()),
    ]));
    Ok(())
}

/// Beams against unblurred planes at equal time in the anisotropic scene.
fn anisotropic(results: &Results, blocks: &mut Vec<Block>) {
    let (scene, [beams, planes]) = ANISOTROPIC;
    let c = Component::Volume;
    let (pb, pq) = (
        curve(&results.rows, scene, c, beams),
        curve(&results.rows, scene, c, planes),
    );
    let (Some(b), Some(q)) = (pb.last(), pq.last()) else {
        return;
    };
    let stem = file_stem(scene, c);
    blocks.push(Block::Heading(
        2,
        "Anisotropic medium, g = 0.9 (supplement Fig. 2)".into(),
    ));
    blocks.push(Block::Para(format!(
        "{scene}, volume-only, equal time: beams ({beams}) reach relMSE {} ± {} in {} s, \
         unblurred planes ({planes}) {} ± {} in {} s: planes' error is {:.2}× the beams'. \
         Net relMSE {} against {}.",
        sci(b.relmse.0),
        sci(b.relmse.1),
        secs(b.seconds),
        sci(q.relmse.0),
        sci(q.relmse.1),
        secs(q.seconds),
        q.relmse.0 / b.relmse.0,
        sci(b.relmse_net),
        sci(q.relmse_net)
    )));
    let figs = [
        (
            format!("images/{stem}-reference.png"),
            "reference (pt)".to_string(),
        ),
        (format!("images/{stem}-{beams}.png"), beams.to_string()),
        (
            format!("images/{stem}-{beams}-error.png"),
            format!("{beams}: relative error"),
        ),
        (format!("images/{stem}-{planes}.png"), planes.to_string()),
        (
            format!("images/{stem}-{planes}-error.png"),
            format!("{planes}: relative error"),
        ),
    ];
    blocks.push(Block::Figures(figs.to_vec()));
}

fn references_table(results: &Results, blocks: &mut Vec<Block>) {
    blocks.push(Block::Heading(2, "References".into()));
    let rows = results
        .references
        .iter()
        .map(|(s, c, r)| {
            vec![
                format!("{s} ({})", c.name()),
                r.info.passes.to_string(),
                secs(r.info.seconds),
                sci(r.info.relmse),
                r.path.display().to_string(),
                r.info.command.clone(),
            ]
        })
        .collect();
    blocks.push(Block::Table(
        [
            "reference",
            "pt passes",
            "seconds",
            "own relMSE",
            "file",
            "regenerate with",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
}
