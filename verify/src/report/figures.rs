//! The report's pictures: tone-mapped images at a shared exposure, false-colour maps,
//! and log-log plots of error against time (SVG, plotters).

use std::path::Path;

use glam::DVec3;
use plotters::prelude::*;

use crate::output::save_rgb8;

/// A sequential colour map from dark blue through magenta and orange to pale yellow,
/// monotone in lightness, for `t` in `[0, 1]` (clamped; NaN maps to 0).
pub fn colour_map(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.02, 0.02, 0.10],
        [0.25, 0.05, 0.45],
        [0.70, 0.15, 0.45],
        [0.97, 0.55, 0.15],
        [0.99, 0.98, 0.70],
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    core::array::from_fn(|c| ((a[c] + (b[c] - a[c]) * f) * 255.0 + 0.5) as u8)
}

/// The range `[lo, hi]` a false-colour map spans.
#[derive(Clone, Copy, Debug)]
pub struct LogRange {
    /// Value mapped to the darkest colour (and everything below it).
    pub lo: f64,
    /// Value mapped to the lightest colour (and everything above it).
    pub hi: f64,
}

impl LogRange {
    /// The position of `v` on a log scale from `lo` to `hi`, in `[0, 1]`.
    pub fn position(&self, v: f64) -> f64 {
        if !(v > self.lo) {
            return 0.0;
        }
        ((v / self.lo).ln() / (self.hi / self.lo).ln()).clamp(0.0, 1.0)
    }

    /// The range from the `q`-th to the `1 − q`-th quantile of the positive finite
    /// values of all `maps` (shared, so that maps compare), widened to at least a
    /// factor 10.
    pub fn spanning(maps: &[&[f64]], q: f64) -> Self {
        let mut all: Vec<f64> = maps
            .iter()
            .flat_map(|m| m.iter().copied())
            .filter(|v| *v > 0.0 && v.is_finite())
            .collect();
        if all.is_empty() {
            return Self { lo: 1e-3, hi: 1.0 };
        }
        all.sort_by(f64::total_cmp);
        let at = |p: f64| all[((all.len() - 1) as f64 * p).round() as usize];
        let (lo, hi) = (at(q), at(1.0 - q));
        let hi = hi.max(lo * 10.0);
        Self { lo, hi }
    }
}

/// Writes a per-pixel map as a false-colour PNG on the log scale `range`.
pub fn write_false_colour(
    values: &[f64],
    width: u32,
    height: u32,
    range: LogRange,
    path: &Path,
) -> Result<(), String> {
    let bytes: Vec<u8> = values
        .iter()
        .flat_map(|v| colour_map(range.position(*v)))
        .collect();
    save_rgb8(path, width, height, &bytes)
}

/// Writes the colour bar of [`colour_map`] as a 256 × 16 PNG.
pub fn write_colour_bar(path: &Path) -> Result<(), String> {
    let row: Vec<u8> = (0..256)
        .flat_map(|i| colour_map(i as f64 / 255.0))
        .collect();
    save_rgb8(path, 256, 16, &row.repeat(16))
}

/// Mean of the three channels per pixel.
pub fn channel_mean(pixels: &[DVec3]) -> Vec<f64> {
    pixels.iter().map(|p| (p.x + p.y + p.z) / 3.0).collect()
}

/// One curve of a plot: points `(time, error, error low, error high)`.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Index into the palette.
    pub colour: usize,
    /// The points, sorted by time.
    pub points: Vec<[f64; 4]>,
}

/// Distinct colours for up to ten curves (then they repeat).
pub fn palette(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (0, 0, 0),
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (23, 190, 207),
    ];
    let (r, g, b) = P[i % P.len()];
    RGBColor(r, g, b)
}

/// Writes a log-log SVG plot of error against time, one curve per estimator with error
/// bars, and a dashed horizontal line at `floor` (the reference's own error) if given.
pub fn plot_error_against_time(
    path: &Path,
    title: &str,
    y_label: &str,
    curves: &[Curve],
    floor: Option<f64>,
) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    let positive = |v: f64| v > 0.0 && v.is_finite();
    let xs = curves.iter().flat_map(|c| c.points.iter().map(|p| p[0]));
    let ys = curves
        .iter()
        .flat_map(|c| c.points.iter().flat_map(|p| [p[1], p[2], p[3]]))
        .chain(floor);
    let (x0, x1) = bounds(xs.filter(|v| positive(*v))).unwrap_or((0.1, 10.0));
    let (y0, y1) = bounds(ys.filter(|v| positive(*v))).unwrap_or((1e-3, 1.0));
    let (x0, x1) = (x0 / 1.3, x1 * 1.3);
    let (y0, y1) = (y0 / 1.5, y1 * 1.5);

    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .draw()
        .map_err(|e| fail(&e))?;
    for c in curves {
        let colour = palette(c.colour);
        let pts: Vec<[f64; 4]> = c
            .points
            .iter()
            .copied()
            .filter(|p| positive(p[0]) && positive(p[1]))
            .collect();
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p[0], p[1])),
                colour.stroke_width(2),
            ))
            .map_err(|e| fail(&e))?
            .label(c.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(
                pts.iter()
                    .map(|p| Circle::new((p[0], p[1]), 3, colour.filled())),
            )
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(
                pts.iter().filter(|p| positive(p[2])).map(|p| {
                    ErrorBar::new_vertical(p[0], p[2], p[1], p[3], colour.stroke_width(1), 6)
                }),
            )
            .map_err(|e| fail(&e))?;
    }
    if let Some(f) = floor.filter(|f| positive(*f)) {
        chart
            .draw_series(DashedLineSeries::new(
                [(x0, f), (x1, f)],
                6,
                4,
                palette(8).stroke_width(1),
            ))
            .map_err(|e| fail(&e))?
            .label("reference's own error")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], palette(8)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_ends_and_monotone_lightness() {
        assert_eq!(colour_map(0.0), [5, 5, 26]);
        assert_eq!(colour_map(1.0), [252, 250, 179]);
        assert_eq!(colour_map(f64::NAN), colour_map(0.0));
        // Lightness (sum of channels) rises along the map.
        let light = |t: f64| colour_map(t).iter().map(|&c| c as u32).sum::<u32>();
        for i in 0..100 {
            assert!(light(i as f64 / 100.0) <= light((i + 1) as f64 / 100.0));
        }
    }

    #[test]
    fn log_range_positions() {
        let r = LogRange { lo: 1e-3, hi: 1.0 };
        assert_eq!(r.position(1e-4), 0.0);
        assert!((r.position(1e-2) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(r.position(10.0), 1.0);
        assert_eq!(r.position(f64::NAN), 0.0);
    }
}
