//! Learning curves and the generalisation curve as PNG (plotters), written atomically:
//! drawn into a hidden temporary file beside the target, then renamed over it.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::metrics::ProgressRow;
use super::run::RunError;

const SIZE: (u32, u32) = (900, 700);

/// One series: a name, a colour and its (x, y) points.
type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

fn tmp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plot.png".into());
    path.with_file_name(format!(".{name}.tmp.png"))
}

/// Draws into a temporary PNG and renames it over `path`; text needs a system font, so
/// a failure with labels is retried without any text.
fn draw_atomically(
    path: &Path,
    draw: impl Fn(&Path, bool) -> Result<(), String>,
) -> Result<(), RunError> {
    let tmp = tmp_path(path);
    let result = draw(&tmp, true)
        .or_else(|_| draw(&tmp, false))
        .and_then(|_| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|message| RunError::Plot {
        path: path.to_path_buf(),
        message,
    })
}

fn bounds(points: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = points.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if (hi - lo).abs() < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    x_label: &str,
    y_range: Option<(f64, f64)>,
    series: &[Series],
    text: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let xs = series.iter().flat_map(|s| s.2.iter().map(|p| p.0));
    let (x0, x1) = bounds(xs);
    let (y0, y1) =
        y_range.unwrap_or_else(|| bounds(series.iter().flat_map(|s| s.2.iter().map(|p| p.1))));
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .x_label_area_size(if text { 40 } else { 5 });
    builder.y_label_area_size(if text { 60 } else { 5 });
    if text {
        builder.caption(caption, ("sans-serif", 20));
    }
    let mut chart = builder
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc(x_label);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    for (name, colour, points) in series {
        let colour = *colour;
        let drawn = chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
        if text {
            drawn
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
        }
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(|e| e.to_string())?;
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// `learning_curve.png`: success rate (top; iterations in which episodes finished) and
/// mean reward per agent-step (bottom) against environment steps.
pub fn learning_curve(path: &Path, title: &str, rows: &[ProgressRow]) -> Result<(), RunError> {
    // Success is a mean over the episodes that finished in an iteration: iterations
    // where none finished have no value and are left out.
    let success: Vec<(f64, f64)> = ProgressRow::with_ended_episodes(rows)
        .filter_map(|r| Some((r.env_steps as f64, r.success_rate?)))
        .collect();
    let reward: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.env_steps as f64, r.mean_reward))
        .collect();
    draw_atomically(path, |tmp, text| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, bottom) = root.split_vertically(SIZE.1 / 2);
        panel(
            &top,
            &format!("{title}: success rate"),
            "environment steps",
            Some((0.0, 1.0)),
            &[("success rate", BLUE, success.clone())],
            text,
        )?;
        panel(
            &bottom,
            "mean reward per agent-step",
            "environment steps",
            None,
            &[("mean reward", RED, reward.clone())],
            text,
        )?;
        root.present().map_err(|e| e.to_string())
    })
}

/// One point of the generalisation curve (paper Fig. 6): metrics at an agent count.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GeneralisationPoint {
    pub agents: usize,
    pub success_rate: f64,
    pub safety: f64,
    pub efficiency: f64,
}

/// `generalization-*.png`: success rate and safety (top) and efficiency (bottom) against
/// the number of agents.
pub fn generalisation_curve(
    path: &Path,
    title: &str,
    points: &[GeneralisationPoint],
) -> Result<(), RunError> {
    let at = |f: fn(&GeneralisationPoint) -> f64| -> Vec<(f64, f64)> {
        points.iter().map(|p| (p.agents as f64, f(p))).collect()
    };
    draw_atomically(path, |tmp, text| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, bottom) = root.split_vertically(SIZE.1 / 2);
        panel(
            &top,
            &format!("{title}: generalisation over agent counts"),
            "agents",
            Some((0.0, 1.0)),
            &[
                ("success rate", BLUE, at(|p| p.success_rate)),
                ("safety", GREEN, at(|p| p.safety)),
            ],
            text,
        )?;
        panel(
            &bottom,
            "efficiency",
            "agents",
            None,
            &[("efficiency", RED, at(|p| p.efficiency))],
            text,
        )?;
        root.present().map_err(|e| e.to_string())
    })
}
