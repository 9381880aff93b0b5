//! What one agent perceives at one step, as geometry and as a picture: for people debugging
//! their own nets and policies (`traco-sumo env inspect`).
//!
//! Everything is rebuilt from the agent's observation vector and its pose, so the picture
//! shows what the policy was given: each lidar or detector ray is drawn from the ego's
//! centre to the distance its reading says, red where it hit something.

use std::path::Path;

use plotters::prelude::*;

use crate::env::api::AgentId;
use crate::env::geometry::{OrientedRect, Point2, Polyline, Vector2};
use crate::env::observation::{EdgeSensing, LaneSensing, LayoutSection, ObservationLayout};
use crate::env::EnvError;
use crate::scenario::{self, draw::paint_network, Scenario};

/// One ray as the observation reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub from: Point2<f64>,
    pub to: Point2<f64>,
    /// The reading is below 1: the ray met something within its range.
    pub hit: bool,
}

/// The scene around one agent and what its observation says about it.
#[derive(Debug, Clone)]
pub struct Perception {
    pub agent: AgentId,
    pub episode_step: u64,
    pub body: OrientedRect,
    /// The other cars in the scene, with `true` for finished ones still standing.
    pub others: Vec<(OrientedRect, bool)>,
    pub obstacles: Vec<OrientedRect>,
    pub lidar: Vec<Ray>,
    /// The side detector's rays (against road borders), if the layout has one.
    pub side: Vec<Ray>,
    /// The lane-line detector's rays, if the layout has one.
    pub lane_lines: Vec<Ray>,
    /// The road borders the side detector (and the edge distances) use.
    pub borders: Vec<Polyline>,
    /// The next route checkpoints the navigation section describes.
    pub checkpoints: Vec<Point2<f64>>,
    pub observation: Vec<f32>,
    pub sections: Vec<LayoutSection>,
}

impl Perception {
    /// Rebuilds the rays of `layout`'s lidar and detectors from `observation`, cast from
    /// `body`'s centre along its heading (ray 0 ahead, counter-clockwise, as the lidar).
    #[allow(clippy::too_many_arguments)]
    pub fn from_observation(
        agent: AgentId,
        episode_step: u64,
        body: OrientedRect,
        layout: &ObservationLayout,
        observation: Vec<f32>,
        others: Vec<(OrientedRect, bool)>,
        obstacles: Vec<OrientedRect>,
        borders: Vec<Polyline>,
        checkpoints: Vec<Point2<f64>>,
    ) -> Result<Self, EnvError> {
        if observation.len() != layout.size() {
            return Err(EnvError::SizeMismatch {
                what: "observation",
                got: observation.len(),
                expected: layout.size(),
            });
        }
        let sections = layout.sections();
        let section = |name: &str| {
            sections
                .iter()
                .find(|s| s.name == name)
                .map(|s| s.range.clone())
        };
        let rays = |name: &str, range: f64| -> Vec<Ray> {
            let Some(r) = section(name) else {
                return Vec::new();
            };
            let n = r.len();
            let centre = body.center();
            observation[r]
                .iter()
                .enumerate()
                .map(|(i, &reading)| {
                    let a = body.heading() + i as f64 * std::f64::consts::TAU / n as f64;
                    let d = reading.clamp(0.0, 1.0) as f64 * range;
                    Ray {
                        from: centre,
                        to: centre + Vector2::new(a.cos(), a.sin()) * d,
                        hit: reading < 1.0,
                    }
                })
                .collect()
        };
        let side = match layout.edge_sensing {
            EdgeSensing::SideDetector(c) => rays("side detector", c.range),
            EdgeSensing::Distances => Vec::new(),
        };
        let lane_lines = match layout.lane_sensing {
            LaneSensing::LaneLineDetector(c) => rays("lane-line detector", c.range),
            LaneSensing::LateralOffset => Vec::new(),
        };
        Ok(Perception {
            lidar: rays("lidar", layout.lidar.range),
            side,
            lane_lines,
            agent,
            episode_step,
            body,
            others,
            obstacles,
            borders,
            checkpoints,
            observation,
            sections,
        })
    }

    /// The observation section by section, one line each (name: values).
    pub fn describe(&self) -> String {
        let mut out = format!(
            "agent {} at step {} ({} values)\n",
            self.agent,
            self.episode_step,
            self.observation.len()
        );
        for s in &self.sections {
            let values: Vec<String> = self.observation[s.range.clone()]
                .iter()
                .map(|v| format!("{v:.3}"))
                .collect();
            out.push_str(&format!("  {:<42} {}\n", s.name, values.join(" ")));
        }
        out
    }
}

const OTHER: RGBColor = RGBColor(40, 90, 200);
const FINISHED: RGBColor = RGBColor(150, 150, 150);
const EGO: RGBColor = RGBColor(240, 140, 0);
const RAY: RGBColor = RGBColor(90, 190, 90);
const HIT: RGBColor = RGBColor(220, 30, 30);
const SIDE: RGBColor = RGBColor(150, 60, 200);
const LANE: RGBColor = RGBColor(0, 190, 200);
const BORDER: RGBColor = RGBColor(250, 210, 0);
const CHECKPOINT: RGBColor = RGBColor(30, 60, 230);
const BOOTH: RGBColor = RGBColor(210, 30, 30);

/// Draws `p` over `scenario`'s network to a square PNG of `size` pixels showing `extent`
/// metres around the agent.
pub fn draw_png(
    scenario: &Scenario,
    p: &Perception,
    out: &Path,
    size: u32,
    extent: f64,
) -> Result<(), EnvError> {
    let fail = |e: String| EnvError::Draw {
        path: out.to_owned(),
        message: e,
    };
    let centre = p.body.center();
    let scale = size as f64 / extent;
    let px = |q: Point2<f64>| {
        (
            (size as f64 / 2.0 + (q.x - centre.x) * scale).round() as i32,
            (size as f64 / 2.0 - (q.y - centre.y) * scale).round() as i32,
        )
    };
    let sp = |q: scenario::Point| px(Point2::new(q.x, q.y));
    let area = BitMapBackend::new(out, (size, size)).into_drawing_area();
    let rect =
        |r: &OrientedRect| -> Vec<(i32, i32)> { r.corners().iter().map(|c| px(*c)).collect() };
    let line = |l: &Polyline| -> Vec<(i32, i32)> { l.points().iter().map(|c| px(*c)).collect() };
    let result = (|| {
        area.fill(&scenario::draw::BACKGROUND)?;
        paint_network(&area, &scenario.network, sp)?;
        for b in &p.borders {
            area.draw(&PathElement::new(line(b), BORDER.stroke_width(2)))?;
        }
        for o in &p.obstacles {
            area.draw(&Polygon::new(rect(o), BOOTH.filled()))?;
        }
        for (r, finished) in &p.others {
            let c = if *finished { FINISHED } else { OTHER };
            area.draw(&Polygon::new(rect(r), c.filled()))?;
        }
        for (rays, colour) in [(&p.lidar, RAY), (&p.side, SIDE), (&p.lane_lines, LANE)] {
            for r in rays {
                let c = if r.hit && colour == RAY { HIT } else { colour };
                area.draw(&PathElement::new(vec![px(r.from), px(r.to)], c.mix(0.8)))?;
                if r.hit {
                    area.draw(&Circle::new(px(r.to), 2, c.filled()))?;
                }
            }
        }
        area.draw(&Polygon::new(rect(&p.body), EGO.filled()))?;
        for (k, c) in p.checkpoints.iter().enumerate() {
            area.draw(&Circle::new(
                px(*c),
                6 - k as i32,
                CHECKPOINT.stroke_width(2),
            ))?;
        }
        let font = ("sans-serif", 16).into_font().color(&BLACK);
        let _ = area.draw_text(
            &format!(
                "{}: agent {}, step {} (lidar red = hit; side detector violet; lane lines cyan; borders yellow)",
                scenario.kind.name(),
                p.agent,
                p.episode_step
            ),
            &font,
            (8, 8),
        );
        area.present()
    })();
    result.map_err(|e| fail(e.to_string()))
}
