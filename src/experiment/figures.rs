//! The report's pictures, drawn with the project's plotting stack (plotters, PNG) the way
//! `learn::plot` draws a run's curves: into a hidden temporary file, then renamed over the
//! target; a drawing that fails with text (no system font) is redone without text. The
//! same data give the same bytes.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::ExperimentError;

const SIZE: (u32, u32) = (1000, 700);

/// Colours by series index (a variant keeps its colour across the report's pictures).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A line with a band: (x, mean, low, high) points, and its colour index.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub label: String,
    pub colour: usize,
    pub points: Vec<(f64, f64, f64, f64)>,
}

fn draw_atomically(
    path: &Path,
    draw: impl Fn(&Path, bool) -> Result<(), String>,
) -> Result<(), ExperimentError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "figure.png".into());
    let tmp: PathBuf = path.with_file_name(format!(".{name}.tmp.png"));
    let result = draw(&tmp, true)
        .or_else(|_| draw(&tmp, false))
        .and_then(|_| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|message| ExperimentError::Plot {
        path: path.to_path_buf(),
        message,
    })
}

fn e<T: std::fmt::Display>(err: T) -> String {
    err.to_string()
}

fn range(values: impl Iterator<Item = f64>, pad_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if pad_zero {
        lo = lo.min(0.0);
    }
    if (hi - lo).abs() < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * 0.05;
    lo -= pad;
    hi += pad;
    (lo, hi)
}

/// Lines with shaded bands against x; `y` fixes the y range (else from the data);
/// `marker` draws a grey vertical line (the training agent count of Fig. 6).
pub fn band_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    y: Option<(f64, f64)>,
    bands: &[Band],
    marker: Option<f64>,
) -> Result<(), ExperimentError> {
    let (x0, x1) = range(
        bands.iter().flat_map(|b| b.points.iter().map(|p| p.0)),
        false,
    );
    let (y0, y1) = y.unwrap_or_else(|| {
        range(
            bands
                .iter()
                .flat_map(|b| b.points.iter().flat_map(|p| [p.2, p.3])),
            false,
        )
    });
    draw_atomically(path, |tmp, text| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let mut builder = framed(&root, title, text, 45);
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc(x_label).y_desc(y_label);
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(e)?;
        if let Some(m) = marker {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(m, y0), (m, y1)],
                    RGBColor(150, 150, 150).stroke_width(2),
                )))
                .map_err(e)?;
        }
        for b in bands {
            let c = colour(b.colour);
            if b.points.len() > 1 {
                let mut poly: Vec<(f64, f64)> = b.points.iter().map(|p| (p.0, p.3)).collect();
                poly.extend(b.points.iter().rev().map(|p| (p.0, p.2)));
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))
                    .map_err(e)?;
            }
            let drawn = chart
                .draw_series(LineSeries::new(
                    b.points.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(2),
                ))
                .map_err(e)?;
            if text {
                drawn
                    .label(b.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
            }
            chart
                .draw_series(
                    b.points
                        .iter()
                        .map(|p| Circle::new((p.0, p.1), 2, c.filled())),
                )
                .map_err(e)?;
        }
        if text && !bands.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(e)?;
        }
        root.present().map_err(e)
    })
}

/// One radar panel: a scenario, its axis names and one polygon per policy (values in
/// [0, 1], already normalised).
#[derive(Debug, Clone, PartialEq)]
pub struct RadarPanel {
    pub title: String,
    pub axes: Vec<String>,
    /// (label, colour index, one value per axis)
    pub series: Vec<(String, usize, Vec<f64>)>,
}

/// Radar charts (paper Fig. 4), one panel per scenario, side by side in a grid.
pub fn radar(path: &Path, title: &str, panels: &[RadarPanel]) -> Result<(), ExperimentError> {
    let n = panels.len().max(1);
    let cols = n.min(2);
    let rows = n.div_ceil(cols);
    let size = (620 * cols as u32, 600 * rows as u32 + 50);
    draw_atomically(path, |tmp, text| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let body = if text {
            root.titled(title, ("sans-serif", 24)).map_err(e)?
        } else {
            root.clone()
        };
        let areas = body.split_evenly((rows, cols));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let mut builder = ChartBuilder::on(area);
            builder.margin(20);
            if text {
                builder.caption(&panel.title, ("sans-serif", 20));
            }
            let mut chart = builder
                .build_cartesian_2d(-1.45f64..1.45f64, -1.3f64..1.3f64)
                .map_err(e)?;
            let k = panel.axes.len().max(3);
            let angle = |i: usize| {
                std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI * i as f64 / k as f64
            };
            let at = |i: usize, r: f64| (r * angle(i).cos(), r * angle(i).sin());
            let grey = RGBColor(190, 190, 190);
            for ring in [0.25, 0.5, 0.75, 1.0] {
                let mut pts: Vec<(f64, f64)> = (0..k).map(|i| at(i, ring)).collect();
                pts.push(pts[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(pts, grey)))
                    .map_err(e)?;
            }
            for i in 0..k {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(0.0, 0.0), at(i, 1.0)],
                        grey,
                    )))
                    .map_err(e)?;
                if text {
                    if let Some(name) = panel.axes.get(i) {
                        let (x, y) = at(i, 1.12);
                        chart
                            .draw_series(std::iter::once(Text::new(
                                name.clone(),
                                (x - 0.2, y + 0.05),
                                ("sans-serif", 16),
                            )))
                            .map_err(e)?;
                    }
                }
            }
            for (label, c, values) in &panel.series {
                let c = colour(*c);
                let mut pts: Vec<(f64, f64)> = values
                    .iter()
                    .enumerate()
                    .map(|(i, v)| at(i, v.clamp(0.0, 1.0)))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                pts.push(pts[0]);
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        pts.clone(),
                        c.mix(0.12).filled(),
                    )))
                    .map_err(e)?;
                let drawn = chart
                    .draw_series(std::iter::once(PathElement::new(pts, c.stroke_width(2))))
                    .map_err(e)?;
                if text {
                    drawn
                        .label(label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
                }
            }
            if text && !panel.series.is_empty() {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 13))
                    .draw()
                    .map_err(e)?;
            }
        }
        root.present().map_err(e)
    })
}

/// One bar: label, colour index, mean, std.
pub type Bar = (String, usize, f64, f64);

/// Grouped bars with error bars (paper Fig. 7): per group (scenario), one bar per policy.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(String, Vec<Bar>)],
) -> Result<(), ExperimentError> {
    let g = groups.len().max(1) as f64;
    let (lo, hi) = groups
        .iter()
        .flat_map(|(_, bars)| bars.iter().flat_map(|b| [b.2 - b.3, b.2 + b.3]))
        .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    // Bars start at zero; all-zero bars still get a [0, 1] axis.
    let (y0, y1) = if hi - lo < 1e-12 {
        (0.0, 1.0)
    } else {
        (
            lo - (hi - lo) * 0.05 * f64::from(u8::from(lo < 0.0)),
            hi + (hi - lo) * 0.15,
        )
    };
    draw_atomically(path, |tmp, text| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let mut builder = framed(&root, title, text, 20);
        let mut chart = builder.build_cartesian_2d(0.0..g, y0..y1).map_err(e)?;
        let mut mesh = chart.configure_mesh();
        mesh.disable_x_mesh().x_labels(0);
        if text {
            mesh.y_desc(y_label);
        } else {
            mesh.y_labels(0);
        }
        mesh.draw().map_err(e)?;
        let mut legend_done = Vec::new();
        for (gi, (name, bars)) in groups.iter().enumerate() {
            let n = bars.len().max(1) as f64;
            let w = 0.8 / n;
            for (j, (label, c, mean, std)) in bars.iter().enumerate() {
                let x0 = gi as f64 + 0.1 + j as f64 * w;
                let x1 = x0 + w * 0.9;
                let col = colour(*c);
                let drawn = chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, 0.0), (x1, *mean)],
                        col.filled(),
                    )))
                    .map_err(e)?;
                if text && !legend_done.contains(label) {
                    legend_done.push(label.clone());
                    drawn.label(label.as_str()).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.filled())
                    });
                }
                let xm = (x0 + x1) / 2.0;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(xm, mean - std), (xm, mean + std)],
                        BLACK.stroke_width(2),
                    )))
                    .map_err(e)?;
            }
            if text {
                chart
                    .draw_series(std::iter::once(Text::new(
                        name.clone(),
                        (gi as f64 + 0.1, y1 - (y1 - y0) * 0.03),
                        ("sans-serif", 16),
                    )))
                    .map_err(e)?;
            }
        }
        if text && !legend_done.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(e)?;
        }
        root.present().map_err(e)
    })
}

/// A single chart's frame: margins, label areas (narrow when the picture has no text) and
/// the title.
fn framed<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    text: bool,
    x_label_area: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(16)
        .x_label_area_size(if text { x_label_area } else { 5 })
        .y_label_area_size(if text { 65 } else { 5 });
    if text {
        builder.caption(title, ("sans-serif", 22));
    }
    builder
}
