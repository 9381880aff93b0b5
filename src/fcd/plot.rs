//! Pictures of a trace, fed one timestep at a time with bounded memory:
//!
//! - [`TrajectoryRecorder`]: each vehicle's recent path, its colour fading with age and a
//!   black dot at its newest position, over the network's lanes (as in the TraCo paper's
//!   Fig. 5). A bounded ring of points per vehicle.
//! - [`TimeSpaceRecorder`]: a time-space diagram of one road (x = time, y = `pos` along
//!   the lane, colour = speed). Only that road's points, decimated beyond a cap.

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::error::FcdError;
use super::parse::Timestep;
use crate::scenario::draw::{paint_network, BACKGROUND};
use crate::scenario::{Network, Point};

const HEADER: u32 = 36;
const PADDING: u32 = 16;

/// Which part of each trajectory the picture shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrailOptions {
    /// Seconds of history drawn behind each vehicle's newest point.
    pub tail: f64,
    /// Points kept per vehicle (older ones are dropped, closer ones thinned).
    pub max_points: usize,
    /// Draw the trails ending at this time (vehicles seen within `tail` before it);
    /// `None`: each vehicle's trail ends at its last position.
    pub at: Option<f64>,
}

impl Default for TrailOptions {
    fn default() -> Self {
        TrailOptions {
            tail: 10.0,
            max_points: 100,
            at: None,
        }
    }
}

/// (time, x, y).
type TrailPoint = (f64, f64, f64);

/// Keeps the recent points of every vehicle for the trajectory picture.
#[derive(Debug, Clone)]
pub struct TrajectoryRecorder {
    options: TrailOptions,
    /// (time, x, y), oldest first, at most `max_points + 1`.
    trails: BTreeMap<String, VecDeque<TrailPoint>>,
    last_prune: f64,
}

impl TrajectoryRecorder {
    pub fn new(options: TrailOptions) -> Self {
        let options = TrailOptions {
            tail: if options.tail.is_finite() && options.tail > 0.0 {
                options.tail
            } else {
                TrailOptions::default().tail
            },
            max_points: options.max_points.max(2),
            ..options
        };
        TrajectoryRecorder {
            options,
            trails: BTreeMap::new(),
            last_prune: f64::NEG_INFINITY,
        }
    }

    /// Vehicles with a trail so far.
    pub fn vehicles(&self) -> usize {
        self.trails.len()
    }

    /// Adds the vehicles of one timestep (ignored after `at`).
    pub fn observe(&mut self, step: &Timestep) {
        if self.options.at.is_some_and(|at| step.time > at) {
            return;
        }
        let tail = self.options.tail;
        let spacing = tail / self.options.max_points as f64;
        for v in step.vehicles() {
            let (Some(x), Some(y)) = (v.x, v.y) else {
                continue;
            };
            let trail = match self.trails.get_mut(&v.id) {
                Some(t) => t,
                None => self.trails.entry(v.id.clone()).or_default(),
            };
            if let Some(&(last, _, _)) = trail.back() {
                // Thin closer points so the ring spans the whole tail.
                if step.time - last < spacing - 1e-9 {
                    continue;
                }
            }
            trail.push_back((step.time, x, y));
            while trail
                .front()
                .is_some_and(|&(t, _, _)| t < step.time - tail - 1e-9)
                || trail.len() > self.options.max_points + 1
            {
                trail.pop_front();
            }
        }
        // With a fixed end time, vehicles gone for longer than the tail cannot show.
        if self.options.at.is_some() && step.time - self.last_prune > tail {
            let horizon = step.time - tail;
            self.trails
                .retain(|_, t| t.back().is_some_and(|&(last, _, _)| last >= horizon));
            self.last_prune = step.time;
        }
    }

    /// The trails to draw: points within the tail before each one's end.
    fn visible(&self) -> Vec<(f64, Vec<TrailPoint>)> {
        let tail = self.options.tail;
        self.trails
            .values()
            .filter_map(|trail| {
                let newest = trail.back()?.0;
                let end = self.options.at.unwrap_or(newest);
                if newest < end - tail - 1e-9 {
                    return None;
                }
                let pts: Vec<_> = trail
                    .iter()
                    .copied()
                    .filter(|&(t, _, _)| t >= end - tail - 1e-9 && t <= end + 1e-9)
                    .collect();
                (!pts.is_empty()).then_some((end, pts))
            })
            .collect()
    }

    /// Renders the trails (over `net`'s lanes when given) to a PNG `width` pixels wide.
    pub fn render_png(
        &self,
        net: Option<&Network>,
        out: &Path,
        width: u32,
    ) -> Result<(), FcdError> {
        let fail = |m: String| FcdError::Draw {
            path: out.to_owned(),
            message: m,
        };
        let trails = self.visible();
        let mut bounds = net.and_then(|n| n.bounds());
        for (_, pts) in &trails {
            for &(_, x, y) in pts {
                let (lo, hi) = bounds.get_or_insert((Point { x, y }, Point { x, y }));
                lo.x = lo.x.min(x);
                lo.y = lo.y.min(y);
                hi.x = hi.x.max(x);
                hi.y = hi.y.max(y);
            }
        }
        let (lo, hi) = bounds.ok_or_else(|| fail("no vehicle positions and no network".into()))?;
        let width = width.clamp(200, 8000);
        let dx = (hi.x - lo.x).max(1.0);
        let dy = (hi.y - lo.y).max(1.0);
        let max_height = 2 * width;
        let scale = ((width - 2 * PADDING) as f64 / dx)
            .min((max_height - 2 * PADDING - HEADER) as f64 / dy);
        let w = ((dx * scale).ceil() as u32 + 2 * PADDING).max(200);
        let h = (dy * scale).ceil() as u32 + 2 * PADDING + HEADER;
        let px = |p: Point| {
            (
                (PADDING as f64 + (p.x - lo.x) * scale).round() as i32,
                ((PADDING + HEADER) as f64 + (hi.y - p.y) * scale).round() as i32,
            )
        };
        let area = BitMapBackend::new(out, (w, h)).into_drawing_area();
        let draw = || -> Result<(), String> {
            area.fill(&BACKGROUND).map_err(|e| e.to_string())?;
            if let Some(net) = net {
                paint_network(&area, net, px).map_err(|e| e.to_string())?;
            }
            let tail = self.options.tail;
            let stroke = ((scale * 0.6).round() as u32).clamp(2, 6);
            for (i, (end, pts)) in trails.iter().enumerate() {
                // Golden-ratio hues keep neighbouring vehicles apart.
                let hue = (i as f64 * 0.618_034).fract();
                let colour = HSLColor(hue, 0.85, 0.55);
                for pair in pts.windows(2) {
                    let age = end - 0.5 * (pair[0].0 + pair[1].0);
                    let alpha = 0.12 + 0.88 * (1.0 - age / tail).clamp(0.0, 1.0);
                    let seg = vec![
                        px(Point {
                            x: pair[0].1,
                            y: pair[0].2,
                        }),
                        px(Point {
                            x: pair[1].1,
                            y: pair[1].2,
                        }),
                    ];
                    area.draw(&PathElement::new(
                        seg,
                        colour.mix(alpha).stroke_width(stroke),
                    ))
                    .map_err(|e| e.to_string())?;
                }
                if let Some(&(_, x, y)) = pts.last() {
                    area.draw(&Circle::new(
                        px(Point { x, y }),
                        stroke as i32 + 1,
                        BLACK.filled(),
                    ))
                    .map_err(|e| e.to_string())?;
                }
            }
            let title = match self.options.at {
                Some(at) => format!(
                    "{} vehicles: the last {} s of each trajectory up to t = {at} s (brighter = newer)",
                    trails.len(),
                    self.options.tail
                ),
                None => format!(
                    "{} vehicles: the last {} s of each trajectory, up to its last position (brighter = newer)",
                    trails.len(),
                    self.options.tail
                ),
            };
            // Text needs a system font; without one the picture is still drawn.
            let _ = area.draw_text(
                &title,
                &("sans-serif", 16).into_font().color(&BLACK),
                (PADDING as i32, 10),
            );
            Ok(())
        };
        draw().map_err(&fail)?;
        area.present().map_err(|e| fail(e.to_string()))
    }
}

/// Collects one road's (time, pos, speed) points for a time-space diagram.
#[derive(Debug, Clone)]
pub struct TimeSpaceRecorder {
    edge: String,
    cap: usize,
    /// Keep every `stride`-th point; doubles each time the cap is hit.
    stride: u64,
    seen: u64,
    points: Vec<[f32; 3]>,
}

impl TimeSpaceRecorder {
    /// Records `edge` (an edge id; all its lanes), keeping at most about `cap` points.
    pub fn new(edge: impl Into<String>, cap: usize) -> Self {
        TimeSpaceRecorder {
            edge: edge.into(),
            cap: cap.max(16),
            stride: 1,
            seen: 0,
            points: Vec::new(),
        }
    }

    pub fn edge(&self) -> &str {
        &self.edge
    }

    /// Vehicle records seen on the road (before decimation).
    pub fn observations(&self) -> u64 {
        self.seen
    }

    /// Points kept.
    pub fn points(&self) -> usize {
        self.points.len()
    }

    pub fn observe(&mut self, step: &Timestep) {
        for v in step.vehicles() {
            if v.edge_id() != Some(self.edge.as_str()) {
                continue;
            }
            let (Some(pos), Some(speed)) = (v.pos, v.speed) else {
                continue;
            };
            self.seen += 1;
            if !self.seen.is_multiple_of(self.stride) {
                continue;
            }
            self.points
                .push([step.time as f32, pos as f32, speed as f32]);
            if self.points.len() > self.cap {
                let mut i = 0;
                self.points.retain(|_| {
                    i += 1;
                    i % 2 == 0
                });
                self.stride *= 2;
            }
        }
    }

    /// Renders the diagram to a PNG of `size` pixels.
    pub fn render_png(&self, out: &Path, size: (u32, u32)) -> Result<(), FcdError> {
        let fail = |m: String| FcdError::Draw {
            path: out.to_owned(),
            message: m,
        };
        if self.points.is_empty() {
            return Err(fail(format!(
                "no vehicle with pos and speed on edge '{}'",
                self.edge
            )));
        }
        let size = (size.0.clamp(300, 8000), size.1.clamp(200, 8000));
        let area = BitMapBackend::new(out, size).into_drawing_area();
        // Axis labels need a system font: without one, draw the diagram bare.
        if let Err(e) = self.paint(&area, true) {
            tracing::warn!("time-space diagram without labels: {e}");
            self.paint(&area, false).map_err(&fail)?;
        }
        area.present().map_err(|e| fail(e.to_string()))
    }

    fn paint(&self, root: &DrawingArea<BitMapBackend, Shift>, labels: bool) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Display| e.to_string();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (t0, t1, p1, v1) = self.points.iter().fold(
            (f32::INFINITY, f32::NEG_INFINITY, 0f32, 0f32),
            |(a, b, p, v), q| (a.min(q[0]), b.max(q[0]), p.max(q[1]), v.max(q[2])),
        );
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
        let p1 = p1.max(1.0);
        let v1 = v1.max(0.1);
        let (plot, bar) = root.split_horizontally(root.dim_in_pixel().0.saturating_sub(90));
        let mut builder = ChartBuilder::on(&plot);
        builder.margin(12);
        if labels {
            builder
                .caption(
                    format!(
                        "time-space diagram of edge '{}' ({} of {} records)",
                        self.edge,
                        self.points.len(),
                        self.seen
                    ),
                    ("sans-serif", 18),
                )
                .x_label_area_size(40)
                .y_label_area_size(60);
        }
        let mut chart = builder
            .build_cartesian_2d(t0 as f64..t1 as f64, 0f64..p1 as f64 * 1.02)
            .map_err(|e| err(&e))?;
        if labels {
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc("position along the lane [m]")
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| err(&e))?;
        }
        let radius = if self.points.len() > 20_000 { 1 } else { 2 };
        chart
            .draw_series(self.points.iter().map(|q| {
                Circle::new(
                    (q[0] as f64, q[1] as f64),
                    radius,
                    speed_colour(q[2] as f64 / v1 as f64).filled(),
                )
            }))
            .map_err(|e| err(&e))?;
        // The colour bar: slow (red) at the bottom, fast (green) at the top.
        let (bw, bh) = bar.dim_in_pixel();
        let (top, bottom) = (40i32, bh as i32 - 50);
        let steps = 60;
        for i in 0..steps {
            let f = i as f64 / (steps - 1) as f64;
            let y0 = bottom - ((bottom - top) as f64 * (i + 1) as f64 / steps as f64) as i32;
            let y1 = bottom - ((bottom - top) as f64 * i as f64 / steps as f64) as i32;
            bar.draw(&Rectangle::new(
                [(10, y0), (30, y1)],
                speed_colour(f).filled(),
            ))
            .map_err(|e| err(&e))?;
        }
        if labels && bw > 40 {
            let font = ("sans-serif", 13).into_font().color(&BLACK);
            for (f, y) in [(1.0, top), (0.5, (top + bottom) / 2), (0.0, bottom - 10)] {
                bar.draw_text(&format!("{:.1}", f * v1 as f64), &font, (34, y))
                    .map_err(|e| err(&e))?;
            }
            bar.draw_text("m/s", &font, (10, bottom + 10))
                .map_err(|e| err(&e))?;
        }
        Ok(())
    }
}

/// Red (stopped) through yellow to green (the road's top speed), `f` in [0, 1].
fn speed_colour(f: f64) -> RGBColor {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let lerp = |a: u8, b: u8, t: f64| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    if f < 0.5 {
        let t = f / 0.5;
        RGBColor(lerp(200, 245, t), lerp(20, 200, t), lerp(20, 0, t))
    } else {
        let t = (f - 0.5) / 0.5;
        RGBColor(lerp(245, 20, t), lerp(200, 150, t), lerp(0, 60, t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fcd::parse::{FcdObject, ObjectKind};

    fn step(time: f64, xs: &[(&str, f64)]) -> Timestep {
        Timestep {
            time,
            objects: xs
                .iter()
                .map(|(id, x)| FcdObject {
                    kind: Some(ObjectKind::Vehicle),
                    id: (*id).into(),
                    x: Some(*x),
                    y: Some(0.0),
                    pos: Some(*x),
                    speed: Some(1.0),
                    lane: Some("r_0".into()),
                    ..FcdObject::default()
                })
                .collect(),
        }
    }

    #[test]
    fn trails_stay_bounded_and_cover_the_tail() {
        let mut rec = TrajectoryRecorder::new(TrailOptions {
            tail: 5.0,
            max_points: 10,
            at: None,
        });
        for i in 0..1000 {
            rec.observe(&step(i as f64 * 0.1, &[("a", i as f64)]));
        }
        let trail = &rec.trails["a"];
        assert!(trail.len() <= 11, "{}", trail.len());
        let span = trail.back().unwrap().0 - trail.front().unwrap().0;
        assert!((4.4..=5.0 + 1e-9).contains(&span), "span {span}");
    }

    #[test]
    fn a_fixed_end_time_drops_vehicles_gone_before_the_tail() {
        let mut rec = TrajectoryRecorder::new(TrailOptions {
            tail: 2.0,
            max_points: 10,
            at: Some(10.0),
        });
        for i in 0..=200 {
            let t = i as f64 * 0.1;
            let mut cars = vec![("late", t)];
            if t < 5.0 {
                cars.push(("early", t));
            }
            rec.observe(&step(t, &cars));
        }
        let visible = rec.visible();
        assert_eq!(visible.len(), 1);
        let (end, pts) = &visible[0];
        assert_eq!(*end, 10.0);
        assert!(pts.iter().all(|p| p.0 >= 8.0 - 1e-9 && p.0 <= 10.0 + 1e-9));
    }

    #[test]
    fn time_space_points_are_decimated_under_the_cap() {
        let mut rec = TimeSpaceRecorder::new("r", 100);
        for i in 0..10_000 {
            rec.observe(&step(i as f64, &[("a", 1.0), ("b", 2.0)]));
            rec.observe(&Timestep {
                time: i as f64,
                objects: vec![],
            });
        }
        assert_eq!(rec.observations(), 20_000);
        assert!(
            rec.points() <= 100 && rec.points() >= 50,
            "{}",
            rec.points()
        );
    }
}
