//! The static geometry of a scenario, built once from the network: lane shapes, each road's
//! outer boundaries and lane markings, booths, the toll block, and every route's checkpoints.
//! Per-step code only looks things up here (no allocation, no parsing).

use std::collections::HashMap;

use crate::env::geometry::{OrientedRect, Point2, Polyline, Vector2};
use crate::env::observation::{NavigationTarget, TurnDirection};
use crate::env::EnvError;
use crate::scenario::{self, Scenario};

/// One lane (normal or internal).
#[derive(Debug, Clone)]
pub struct LaneGeom {
    pub shape: Polyline,
    pub width: f64,
    /// SUMO's lane length (lane positions run over it; the shape may be a little longer).
    pub length: f64,
    pub edge: String,
    pub internal: bool,
}

impl LaneGeom {
    /// World point and unit direction at lane position `pos` (scaled onto the shape as SUMO does).
    pub fn point_at(&self, pos: f64) -> (Point2<f64>, Vector2<f64>) {
        let scale = if self.length > 0.0 {
            self.shape.length() / self.length
        } else {
            1.0
        };
        self.shape.point_at(pos * scale)
    }

    /// Heading (radians) of the lane where it passes closest to `p`.
    pub fn heading_near(&self, p: &Point2<f64>) -> f64 {
        let c = self.shape.closest(p);
        let pts = self.shape.points();
        let i = c.segment.min(pts.len().saturating_sub(2));
        let d = pts[i + 1] - pts[i];
        d.y.atan2(d.x)
    }
}

/// A normal edge's outer boundaries in the direction of travel.
#[derive(Debug, Clone)]
pub struct EdgeGeom {
    pub left: Polyline,
    pub right: Polyline,
    /// Middle of the road at its end: the navigation checkpoint of this edge.
    pub end_centre: Point2<f64>,
    pub start_centre: Point2<f64>,
    pub start_heading: f64,
    pub end_heading: f64,
    pub length: f64,
}

/// A route an agent follows, with its checkpoints (one per edge).
#[derive(Debug, Clone)]
pub struct RoutePlan {
    /// SUMO route id (`r<index>`).
    pub id: String,
    pub edges: Vec<String>,
    pub checkpoints: Vec<NavigationTarget>,
}

/// Everything static the environment reads per step.
#[derive(Debug, Clone)]
pub struct World {
    pub lanes: HashMap<String, LaneGeom>,
    pub edges: HashMap<String, EdgeGeom>,
    /// Borders of the drivable area (side detector): the outer boundaries of every normal
    /// edge and each junction's outline between the roads it joins.
    pub road_edges: Vec<Polyline>,
    /// Markings between neighbouring lanes of every normal edge (lane-line detector).
    pub lane_lines: Vec<Polyline>,
    /// Fixed obstacles (toll booths).
    pub obstacles: Vec<OrientedRect>,
    /// Toll block areas.
    pub toll_areas: Vec<scenario::OrientedRect>,
    /// `routes[spawn road][destination]`.
    pub routes: Vec<Vec<RoutePlan>>,
}

fn to_point(p: &scenario::Point) -> Point2<f64> {
    Point2::new(p.x, p.y)
}

/// `points` moved sideways by `d` metres (+ = left), vertex normals averaged.
fn offset(points: &[Point2<f64>], d: f64) -> Vec<Point2<f64>> {
    let n = points.len();
    let seg_normal = |i: usize| {
        let e = points[i + 1] - points[i];
        let len = e.norm();
        if len > 1e-9 {
            Vector2::new(-e.y / len, e.x / len)
        } else {
            Vector2::zeros()
        }
    };
    (0..n)
        .map(|i| {
            let nrm = match (i.checked_sub(1), i + 1 < n) {
                (None, _) => seg_normal(0),
                (Some(p), false) => seg_normal(p),
                (Some(p), true) => {
                    let s = seg_normal(p) + seg_normal(i);
                    if s.norm() > 1e-9 {
                        s.normalize()
                    } else {
                        seg_normal(i)
                    }
                }
            };
            points[i] + nrm * d
        })
        .collect()
}

fn heading(v: Vector2<f64>) -> f64 {
    v.y.atan2(v.x)
}

/// Tolerance for a junction outline's point to lie on a road's end, metres.
const OPENING_TOLERANCE: f64 = 0.1;

/// The parts of each junction's outline that are borders, not openings onto a road: an
/// outline segment is an opening when it lies along the cross-sections (left boundary end
/// to right boundary end) of the edges that meet there. Consecutive border segments are
/// joined into one polyline.
fn junction_borders(scenario: &Scenario, edges: &HashMap<String, EdgeGeom>) -> Vec<Polyline> {
    let mut out = Vec::new();
    for j in &scenario.network.junctions {
        if j.shape.len() < 3 || j.kind == "internal" {
            continue;
        }
        let mut mouths: Vec<crate::env::geometry::Segment> = Vec::new();
        for e in &scenario.network.edges {
            let Some(g) = edges.get(&e.id) else { continue };
            let (l, r) = (g.left.points(), g.right.points());
            if e.to.as_deref() == Some(j.id.as_str()) {
                mouths.push(crate::env::geometry::Segment {
                    a: l[l.len() - 1],
                    b: r[r.len() - 1],
                });
            }
            if e.from.as_deref() == Some(j.id.as_str()) {
                mouths.push(crate::env::geometry::Segment { a: l[0], b: r[0] });
            }
        }
        let on_mouth = |p: &Point2<f64>| {
            mouths
                .iter()
                .any(|m| (m.closest_point(p).0 - p).norm() <= OPENING_TOLERANCE)
        };
        let pts: Vec<Point2<f64>> = j.shape.iter().map(to_point).collect();
        let n = pts.len();
        let is_opening = |i: usize| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            [0.0, 0.25, 0.5, 0.75, 1.0]
                .iter()
                .all(|&t| on_mouth(&(a + (b - a) * t)))
        };
        // Start the walk after an opening, so a border is never split at the wrap-around.
        let start = (0..n).find(|&i| is_opening(i)).map_or(0, |i| i + 1);
        let mut run: Vec<Point2<f64>> = Vec::new();
        for k in 0..n {
            let i = (start + k) % n;
            if is_opening(i) {
                if let Ok(line) = Polyline::new(std::mem::take(&mut run)) {
                    out.push(line);
                }
            } else {
                if run.is_empty() {
                    run.push(pts[i]);
                }
                run.push(pts[(i + 1) % n]);
            }
        }
        if let Ok(line) = Polyline::new(run) {
            out.push(line);
        }
    }
    out
}

impl World {
    /// Builds the geometry of `scenario`; lanes whose shape is degenerate are skipped.
    pub fn new(scenario: &Scenario) -> Result<World, EnvError> {
        let mut lanes = HashMap::new();
        let mut edges = HashMap::new();
        let mut road_edges = Vec::new();
        let mut lane_lines = Vec::new();
        for edge in &scenario.network.edges {
            let internal = edge.is_internal();
            let mut sorted: Vec<_> = edge.lanes.iter().collect();
            sorted.sort_by_key(|l| l.index);
            for lane in &sorted {
                let pts: Vec<Point2<f64>> = lane.shape.iter().map(to_point).collect();
                if let Ok(shape) = Polyline::new(pts) {
                    lanes.insert(
                        lane.id.clone(),
                        LaneGeom {
                            shape,
                            width: lane.width,
                            length: lane.length,
                            edge: edge.id.clone(),
                            internal,
                        },
                    );
                }
            }
            if internal || sorted.is_empty() {
                continue;
            }
            let side = |lane: &scenario::net::Lane, sign: f64| -> Option<Polyline> {
                let pts: Vec<Point2<f64>> = lane.shape.iter().map(to_point).collect();
                if pts.len() < 2 {
                    return None;
                }
                Polyline::new(offset(&pts, sign * lane.width / 2.0)).ok()
            };
            let (first, last) = (sorted[0], sorted[sorted.len() - 1]);
            let (Some(right), Some(left)) = (side(first, -1.0), side(last, 1.0)) else {
                continue;
            };
            for pair in sorted.windows(2) {
                if let Some(line) = side(pair[0], 1.0) {
                    lane_lines.push(line);
                }
            }
            let (l0, r0) = (left.points()[0], right.points()[0]);
            let (l1, r1) = (
                *left.points().last().unwrap_or(&l0),
                *right.points().last().unwrap_or(&r0),
            );
            let (_, d0) = right.point_at(0.0);
            let (_, d1) = right.point_at(right.length());
            edges.insert(
                edge.id.clone(),
                EdgeGeom {
                    end_centre: Point2::from((l1.coords + r1.coords) / 2.0),
                    start_centre: Point2::from((l0.coords + r0.coords) / 2.0),
                    start_heading: heading(d0),
                    end_heading: heading(d1),
                    length: edge.length(),
                    left: left.clone(),
                    right: right.clone(),
                },
            );
            road_edges.push(left);
            road_edges.push(right);
        }
        road_edges.extend(junction_borders(scenario, &edges));
        let mut obstacles = Vec::new();
        for o in &scenario.obstacles {
            obstacles.push(OrientedRect::new(
                to_point(&o.rect.centre),
                o.rect.heading,
                o.rect.length,
                o.rect.width,
            )?);
        }
        let toll_areas = scenario
            .toll
            .as_ref()
            .map(|t| t.areas.clone())
            .unwrap_or_default();
        let mut world = World {
            lanes,
            edges,
            road_edges,
            lane_lines,
            obstacles,
            toll_areas,
            routes: Vec::new(),
        };
        let mut n = 0;
        for road in &scenario.spawn_roads {
            let mut plans = Vec::new();
            for d in &road.destinations {
                let checkpoints = world.checkpoints(&d.route.edges);
                plans.push(RoutePlan {
                    id: format!("r{n}"),
                    edges: d.route.edges.clone(),
                    checkpoints,
                });
                n += 1;
            }
            world.routes.push(plans);
        }
        Ok(world)
    }

    /// One checkpoint per route edge: the middle of the road at the edge's end. The turn is
    /// the heading change from the previous edge's end (through the junction); the curvature
    /// is that of a circular arc joining the two edges (0 when nearly straight).
    fn checkpoints(&self, route: &[String]) -> Vec<NavigationTarget> {
        let mut out = Vec::with_capacity(route.len());
        for (i, id) in route.iter().enumerate() {
            let Some(e) = self.edges.get(id) else {
                continue;
            };
            let (angle, chord) = match i.checked_sub(1).and_then(|p| self.edges.get(&route[p])) {
                Some(prev) => (
                    crate::env::geometry::wrap_angle(e.start_heading - prev.end_heading),
                    (e.start_centre - prev.end_centre).norm(),
                ),
                None => (
                    crate::env::geometry::wrap_angle(e.end_heading - e.start_heading),
                    e.length,
                ),
            };
            let curvature = if angle.abs() > 0.05 && chord > 1e-6 {
                2.0 * (angle.abs() / 2.0).sin() / chord
            } else {
                0.0
            };
            let turn = if angle > 0.3 {
                TurnDirection::Left
            } else if angle < -0.3 {
                TurnDirection::Right
            } else {
                TurnDirection::Straight
            };
            out.push(NavigationTarget {
                position: e.end_centre,
                curvature,
                turn,
                turn_angle: angle,
            });
        }
        out
    }

    /// True when `p` lies in the toll block.
    pub fn in_toll_block(&self, p: &Point2<f64>) -> bool {
        let q = scenario::Point::new(p.x, p.y);
        self.toll_areas.iter().any(|a| a.contains(q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The intersection's junction outline has four openings (one per arm, spanning both
    /// directions) and four borders between them: the 10 m corner arcs.
    #[test]
    fn junction_borders_are_the_corners_between_the_arms() {
        let scenario =
            Scenario::load(std::path::Path::new("sumo_nets/intersection.net.xml"), None).unwrap();
        let world = World::new(&scenario).unwrap();
        let edges = world.edges.clone();
        let borders = junction_borders(&scenario, &edges);
        let at_centre: Vec<&Polyline> = borders
            .iter()
            .filter(|b| {
                b.points()
                    .iter()
                    .all(|p| p.x.abs() <= 17.01 && p.y.abs() <= 17.01)
            })
            .collect();
        assert_eq!(at_centre.len(), 4, "{at_centre:?}");
        for b in at_centre {
            let (a, z) = (b.points()[0], *b.points().last().unwrap());
            // From one arm's road edge (|x| or |y| = 7 at the border 17) to the next one's.
            for p in [a, z] {
                let corner = (p.x.abs() - 7.0).abs() < 0.05 && (p.y.abs() - 17.0).abs() < 0.05
                    || (p.x.abs() - 17.0).abs() < 0.05 && (p.y.abs() - 7.0).abs() < 0.05;
                assert!(corner, "border end {p:?}");
            }
            // Nothing of a border lies in an arm's mouth.
            for p in b.points() {
                assert!(p.x.abs() >= 6.99 && p.y.abs() >= 6.99, "{p:?} in a mouth");
            }
        }
        // And they are part of what the side detector sees.
        assert_eq!(
            world.road_edges.len(),
            2 * world.edges.len() + borders.len()
        );
    }
}
