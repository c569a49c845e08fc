//! SVG plots for the pipelines (plotters, SVG backend only: no fonts or system libraries).

use std::path::Path;

use anyhow::Context;
use plotters::prelude::*;

use crate::output::write_atomic;

/// One named line of a [`LineChart`].
pub(crate) struct Series<'a> {
    /// Legend label.
    pub(crate) name: String,
    /// Points (x, y) in plot units.
    pub(crate) points: &'a [(f64, f64)],
}

/// A line chart with optional logarithmic axes.
pub(crate) struct LineChart<'a> {
    /// Title above the plot.
    pub(crate) title: &'a str,
    /// X-axis label, with unit.
    pub(crate) x_label: &'a str,
    /// Y-axis label, with unit.
    pub(crate) y_label: &'a str,
    /// Logarithmic x axis (non-positive x values are dropped).
    pub(crate) log_x: bool,
    /// Logarithmic y axis (non-positive y values are dropped).
    pub(crate) log_y: bool,
    /// The lines.
    pub(crate) series: Vec<Series<'a>>,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn finite_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    if hi <= lo {
        return if log { (lo / 2.0, lo * 2.0) } else { (lo - 0.5, hi + 0.5) };
    }
    if log {
        (lo, hi)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

impl LineChart<'_> {
    /// Renders the chart to an SVG file, written atomically.
    pub(crate) fn write_svg(&self, path: &Path) -> anyhow::Result<()> {
        let keep = |&(x, y): &(f64, f64)| {
            x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0)
        };
        let all = || self.series.iter().flat_map(|s| s.points.iter().copied().filter(keep));
        let (x0, x1) = finite_range(all().map(|p| p.0), self.log_x);
        let (y0, y1) = finite_range(all().map(|p| p.1), self.log_y);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
            root.fill(&WHITE).context("drawing SVG background")?;
            let mut builder = ChartBuilder::on(&root);
            builder
                .caption(self.title, ("sans-serif", 22))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(80);
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut chart = $chart.context("building chart axes")?;
                    chart
                        .configure_mesh()
                        .x_desc(self.x_label)
                        .y_desc(self.y_label)
                        .draw()
                        .context("drawing chart mesh")?;
                    for (idx, series) in self.series.iter().enumerate() {
                        let color = PALETTE[idx % PALETTE.len()];
                        chart
                            .draw_series(LineSeries::new(
                                series.points.iter().copied().filter(keep),
                                color.stroke_width(2),
                            ))
                            .context("drawing series")?
                            .label(series.name.clone())
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                            });
                    }
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.8))
                        .border_style(BLACK)
                        .draw()
                        .context("drawing legend")?;
                }};
            }
            match (self.log_x, self.log_y) {
                (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)),
                (true, false) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)),
                (false, true) => draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())),
                (true, true) => {
                    draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()))
                }
            }
            root.present().context("finishing SVG")?;
        }
        write_atomic(path, svg.as_bytes())
    }
}

/// A vertical bar chart of named values (e.g. Sobol total-effect indices).
pub(crate) struct BarChart<'a> {
    /// Title above the plot.
    pub(crate) title: &'a str,
    /// Y-axis label, with unit.
    pub(crate) y_label: &'a str,
    /// Bar labels, left to right.
    pub(crate) labels: &'a [String],
    /// One or more groups of bar heights (same length as `labels`), drawn side by side.
    pub(crate) groups: Vec<(String, &'a [f64])>,
}

impl BarChart<'_> {
    /// Renders the chart to an SVG file, written atomically.
    pub(crate) fn write_svg(&self, path: &Path) -> anyhow::Result<()> {
        let n_bars = self.labels.len().max(1);
        let n_groups = self.groups.len().max(1);
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for v in self.groups.iter().flat_map(|g| g.1.iter()).filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if hi <= lo {
            hi = lo + 1.0;
        }
        let pad = 0.05 * (hi - lo);
        let mut svg = String::new();
        {
            let width = (120 + 40 * n_bars as u32).max(700);
            let root = SVGBackend::with_string(&mut svg, (width, 600)).into_drawing_area();
            root.fill(&WHITE).context("drawing SVG background")?;
            let mut chart = ChartBuilder::on(&root)
                .caption(self.title, ("sans-serif", 22))
                .margin(15)
                .x_label_area_size(160)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..n_bars as f64, (lo - pad.min(lo.abs()))..(hi + pad))
                .context("building chart axes")?;
            let labels = self.labels;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n_bars)
                .x_label_formatter(&|x| {
                    let idx = x.floor() as usize;
                    labels.get(idx).cloned().unwrap_or_default()
                })
                .x_label_style(("sans-serif", 12).into_font().transform(FontTransform::Rotate90))
                .y_desc(self.y_label)
                .draw()
                .context("drawing chart mesh")?;
            let bar_width = 0.8 / n_groups as f64;
            for (group_idx, (name, values)) in self.groups.iter().enumerate() {
                let color = PALETTE[group_idx % PALETTE.len()];
                chart
                    .draw_series(values.iter().enumerate().filter(|(_, v)| v.is_finite()).map(
                        |(bar_idx, v)| {
                            let x0 = bar_idx as f64 + 0.1 + group_idx as f64 * bar_width;
                            Rectangle::new([(x0, 0.0), (x0 + bar_width, *v)], color.filled())
                        },
                    ))
                    .context("drawing bars")?
                    .label(name.clone())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 15, y + 5)], color.filled())
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .context("drawing legend")?;
            root.present().context("finishing SVG")?;
        }
        write_atomic(path, svg.as_bytes())
    }
}
