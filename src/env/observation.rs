//! Composition of one agent's observation vector, every value scaled into [0, 1] and clipped.
//!
//! The layout follows MetaDrive 0.2.5's `LidarStateObservation` (the CoPO/TraCo testbed), in
//! this order:
//!
//! | section | values | scaling |
//! |---|---|---|
//! | road edges | 2 distances (left, right) **or** a side detector (n rays) | distance / 22.5 m; rays: distance / range |
//! | heading error to the lane | 1 | 0.5 + error / 2 pi (0.5 = aligned, > 0.5 = pointing left) |
//! | speed | 1 | speed / max speed |
//! | current lateral command | 1 | (lateral speed / max lateral speed + 1) / 2 |
//! | last longitudinal, last lateral command | 2 | (a + 1) / 2 |
//! | yaw rate | 1 | 0.5 + yaw rate / (2 x 1 rad/s) |
//! | lane position | 1 lateral offset in the lane **or** a lane-line detector (n rays) | offset / lane width + 0.5; rays: distance / range |
//! | navigation | 5 per checkpoint (0 or 2 checkpoints) | see [`NavigationTarget`] |
//! | lidar | n rays | distance / range |
//! | toll flags | 0 or 2: inside the toll block, stayed long enough | 0 / 1 |
//! | previous lidar scans | n rays x (lidar_frames - 1), newest first; none by default | distance / range |
//!
//! Sizes: 91 (intersection, parking lot), 96 (bottleneck), 156 (tollgate), as in the reference.
//! The previous scans are an option beyond the reference (`lidar_frames`): one scan tells
//! where the other cars are, not where they are going, and two tell both.
//! Where the SUMO version differs from MetaDrive's (heading error, yaw rate, curvature), it
//! keeps the reference's size and range but uses a mapping that is monotone and signed.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::env::api::{Action, Observation};
use crate::env::error::EnvError;
use crate::env::geometry::{EgoFrame, Point2};
use crate::env::lidar::LidarConfig;
use crate::env::outcome::TollFlags;

/// The scenario kind decides the layout (the scenario module's kind: one definition).
pub use crate::scenario::ScenarioKind;

/// How the road edges enter the observation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum EdgeSensing {
    /// Two values: lateral distance to the left and the right road edge.
    Distances,
    /// A line detector against the road edges.
    SideDetector(LidarConfig),
}

/// How the position inside the lane enters the observation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LaneSensing {
    /// One value: lateral offset from the lane centre.
    LateralOffset,
    /// A line detector against the lane markings.
    LaneLineDetector(LidarConfig),
}

/// The sections of an observation vector and their sizes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObservationLayout {
    pub edge_sensing: EdgeSensing,
    pub lane_sensing: LaneSensing,
    /// Route checkpoints ahead (5 values each).
    pub navigation_checkpoints: usize,
    pub lidar: LidarConfig,
    /// Whether the 2 toll flags are appended.
    pub toll_flags: bool,
    /// Lidar scans per observation: the current one plus `lidar_frames - 1` previous steps'
    /// (appended at the end, newest first); 1 (the reference) has no history.
    #[serde(default = "one")]
    pub lidar_frames: usize,
}

fn one() -> usize {
    1
}

/// Most lidar scans one observation may stack (`lidar_frames`; the env's error message says 8).
pub const MAX_LIDAR_FRAMES: usize = 8;

/// A named, contiguous part of the observation vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LayoutSection {
    pub name: &'static str,
    pub range: Range<usize>,
}

/// Values per navigation checkpoint.
pub const VALUES_PER_CHECKPOINT: usize = 5;
/// Ego values that every layout has (heading error, speed, lateral command, 2 last commands,
/// yaw rate).
pub const FIXED_EGO_VALUES: usize = 6;

impl ObservationLayout {
    /// The reference layout of a scenario.
    pub fn for_scenario(kind: ScenarioKind) -> Self {
        match kind {
            // Any other network (Generic) uses the intersection-style layout: two edge distances,
            // navigation and a 72 x 40 m lidar fit any road network.
            ScenarioKind::Intersection | ScenarioKind::Parking | ScenarioKind::Generic => {
                ObservationLayout {
                    edge_sensing: EdgeSensing::Distances,
                    lane_sensing: LaneSensing::LateralOffset,
                    navigation_checkpoints: 2,
                    lidar: LidarConfig::default(),
                    toll_flags: false,
                    lidar_frames: 1,
                }
            }
            // MetaDrive's MABottleneck: side_detector and lane_line_detector with 4 lasers
            // each (their range is the MetaDrive default, 50 m).
            ScenarioKind::Bottleneck => ObservationLayout {
                edge_sensing: EdgeSensing::SideDetector(LidarConfig::new(4, 50.0)),
                lane_sensing: LaneSensing::LaneLineDetector(LidarConfig::new(4, 50.0)),
                navigation_checkpoints: 2,
                lidar: LidarConfig::default(),
                toll_flags: false,
                lidar_frames: 1,
            },
            // MetaDrive's MATollgate: side detector 72 x 20 m, lane-line detector 4 x 20 m,
            // lidar 72 x 20 m, no navigation, 2 toll flags.
            ScenarioKind::Tollgate => ObservationLayout {
                edge_sensing: EdgeSensing::SideDetector(LidarConfig::new(72, 20.0)),
                lane_sensing: LaneSensing::LaneLineDetector(LidarConfig::new(4, 20.0)),
                navigation_checkpoints: 0,
                lidar: LidarConfig::new(72, 20.0),
                toll_flags: true,
                lidar_frames: 1,
            },
        }
    }

    /// The same layout with `frames` lidar scans per observation (see `lidar_frames`).
    pub fn with_lidar_frames(self, frames: usize) -> Self {
        ObservationLayout {
            lidar_frames: frames,
            ..self
        }
    }

    /// Values of the previous lidar scans (0 without history).
    pub fn previous_lidar_values(&self) -> usize {
        self.lidar.num_rays * self.lidar_frames.saturating_sub(1)
    }

    /// Number of edge values (2 distances or the side detector's rays).
    pub fn edge_values(&self) -> usize {
        match self.edge_sensing {
            EdgeSensing::Distances => 2,
            EdgeSensing::SideDetector(c) => c.num_rays,
        }
    }

    /// Number of lane values (1 offset or the lane-line detector's rays).
    pub fn lane_values(&self) -> usize {
        match self.lane_sensing {
            LaneSensing::LateralOffset => 1,
            LaneSensing::LaneLineDetector(c) => c.num_rays,
        }
    }

    /// The named sections in order; they tile `0..size()`.
    pub fn sections(&self) -> Vec<LayoutSection> {
        let parts: [(&'static str, usize); 11] = [
            (
                match self.edge_sensing {
                    EdgeSensing::Distances => "road edge distances (left, right)",
                    EdgeSensing::SideDetector(_) => "side detector",
                },
                self.edge_values(),
            ),
            ("heading error to the lane", 1),
            ("speed", 1),
            ("current lateral command", 1),
            ("last longitudinal and lateral commands", 2),
            ("yaw rate", 1),
            (
                match self.lane_sensing {
                    LaneSensing::LateralOffset => "lateral offset in the lane",
                    LaneSensing::LaneLineDetector(_) => "lane-line detector",
                },
                self.lane_values(),
            ),
            (
                "navigation checkpoints",
                VALUES_PER_CHECKPOINT * self.navigation_checkpoints,
            ),
            ("lidar", self.lidar.num_rays),
            (
                "toll flags (inside, stayed long enough)",
                if self.toll_flags { 2 } else { 0 },
            ),
            (
                "previous lidar scans (newest first)",
                self.previous_lidar_values(),
            ),
        ];
        let mut start = 0;
        parts
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|&(name, n)| {
                let s = LayoutSection {
                    name,
                    range: start..start + n,
                };
                start += n;
                s
            })
            .collect()
    }

    /// Index of the speed value (speed / max speed): after the edge values and the
    /// heading error.
    pub fn speed_index(&self) -> usize {
        self.edge_values() + 1
    }

    /// Index of the first lidar reading (ray 0, straight ahead).
    pub fn lidar_start(&self) -> usize {
        FIXED_EGO_VALUES
            + self.edge_values()
            + self.lane_values()
            + VALUES_PER_CHECKPOINT * self.navigation_checkpoints
    }

    /// Total length of the observation vector.
    pub fn size(&self) -> usize {
        FIXED_EGO_VALUES
            + self.edge_values()
            + self.lane_values()
            + VALUES_PER_CHECKPOINT * self.navigation_checkpoints
            + self.lidar.num_rays
            + if self.toll_flags { 2 } else { 0 }
            + self.previous_lidar_values()
    }
}

/// Normalisation constants; the defaults are the reference's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObservationScales {
    /// Road-edge distances are divided by this: MetaDrive's (MAX_LANE_NUM 4 + 1) x
    /// MAX_LANE_WIDTH 4.5 m = 22.5 m.
    pub edge_distance: f64,
    /// Checkpoint vectors are clipped to this length (MetaDrive's NAVI_POINT_DIST, 50 m).
    pub navigation_distance: f64,
    /// Yaw rate that maps to 0 or 1 (rad/s).
    pub max_yaw_rate: f64,
    /// Curvature (1/m) that maps to 1; the default 0.2 is a 5 m radius, tighter than any turn
    /// in the four scenarios (the intersection's is 10 m).
    pub max_curvature: f64,
}

impl Default for ObservationScales {
    fn default() -> Self {
        ObservationScales {
            edge_distance: 22.5,
            navigation_distance: 50.0,
            max_yaw_rate: 1.0,
            max_curvature: 0.2,
        }
    }
}

/// The ego vehicle's own state, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EgoState {
    /// Speed, m/s.
    pub speed: f64,
    /// The vehicle's top speed, m/s (22.2 in the reference).
    pub max_speed: f64,
    /// Ego heading minus the lane's direction, radians; positive = pointing left of the lane.
    pub heading_error: f64,
    /// Current lateral speed (m/s, + = left): the lateral command as it is being carried out.
    pub lateral_speed: f64,
    /// Maximum lateral speed, m/s.
    pub max_lateral_speed: f64,
    /// The previous action, [longitudinal, lateral] in [-1, 1].
    pub last_action: Action,
    /// Yaw rate, rad/s, positive counter-clockwise.
    pub yaw_rate: f64,
    /// Offset of the body centre from the lane centre, m, + = left (SUMO's lateral position).
    pub lateral_offset: f64,
    /// Width of the current lane, m.
    pub lane_width: f64,
    /// Lateral distance from the body centre to the left road edge, m.
    pub left_edge_distance: f64,
    /// Lateral distance from the body centre to the right road edge, m.
    pub right_edge_distance: f64,
}

/// Which way a route checkpoint's lane bends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TurnDirection {
    Left,
    #[default]
    Straight,
    Right,
}

/// A route checkpoint ahead: the end of a lane on the route, in the middle of its road.
///
/// Encoded as 5 values: the vector from the ego's centre to the point, clipped to 50 m and
/// projected on the ego's heading (along) and its left (across), each as (v / 50 + 1) / 2;
/// the curvature of the lane leading there (curvature / max curvature, 0 for straight);
/// the turning direction (0 right, 0.5 straight, 1 left); the lane's signed turning angle
/// ((degrees / 180 + 1) / 2, + = left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavigationTarget {
    /// The checkpoint in world coordinates.
    pub position: Point2<f64>,
    /// Curvature of the lane leading to it, 1/m (0 when straight).
    pub curvature: f64,
    pub turn: TurnDirection,
    /// Heading change along that lane, radians, + = left.
    pub turn_angle: f64,
}

/// Everything one observation is built from. Sensor slices must match the layout's ray counts.
#[derive(Debug, Clone, Copy)]
pub struct ObservationInputs<'a> {
    pub ego: &'a EgoState,
    /// The ego's frame (body centre, heading) for the navigation vectors.
    pub frame: EgoFrame,
    /// The next checkpoints, nearest first. Fewer than the layout wants (at the end of the
    /// route) repeat the last one; none at all read as "here, straight".
    pub navigation: &'a [NavigationTarget],
    /// Lidar readings in [0, 1].
    pub lidar: &'a [f32],
    /// The previous steps' lidar readings, newest first (`previous_lidar_values()` of them;
    /// empty without history).
    pub previous_lidar: &'a [f32],
    /// Side-detector readings (empty when the layout uses edge distances).
    pub side_detector: &'a [f32],
    /// Lane-line-detector readings (empty when the layout uses the lateral offset).
    pub lane_line_detector: &'a [f32],
    /// Toll flags (ignored unless the layout has them).
    pub toll: TollFlags,
}

/// Builds observation vectors for one layout.
#[derive(Debug, Clone)]
pub struct ObservationBuilder {
    layout: ObservationLayout,
    scales: ObservationScales,
}

/// Clips into [0, 1]; NaN (from INVALID inputs) becomes 0 so that no NaN reaches a learner.
#[inline]
fn unit(x: f64) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0) as f32
    }
}

/// Maps a value in [-1, 1] onto [0, 1].
#[inline]
fn centred(x: f64) -> f32 {
    unit((x + 1.0) / 2.0)
}

/// `a / b` with a zero or invalid divisor giving 0 instead of inf or NaN.
#[inline]
fn ratio(a: f64, b: f64) -> f64 {
    if b.is_finite() && b.abs() > 1e-12 {
        a / b
    } else {
        0.0
    }
}

impl ObservationBuilder {
    /// A builder for `layout` with `scales`.
    pub fn new(layout: ObservationLayout, scales: ObservationScales) -> Self {
        ObservationBuilder { layout, scales }
    }

    /// The reference builder of a scenario.
    pub fn for_scenario(kind: ScenarioKind) -> Self {
        Self::new(
            ObservationLayout::for_scenario(kind),
            ObservationScales::default(),
        )
    }

    /// The layout.
    pub fn layout(&self) -> &ObservationLayout {
        &self.layout
    }

    /// Length of the vectors built.
    pub fn size(&self) -> usize {
        self.layout.size()
    }

    /// Builds one observation.
    pub fn compose(&self, inputs: &ObservationInputs<'_>) -> Result<Observation, EnvError> {
        let mut out = Vec::with_capacity(self.size());
        self.compose_into(inputs, &mut out)?;
        Ok(out)
    }

    /// Builds one observation into `out` (cleared first), reusing its allocation.
    pub fn compose_into(
        &self,
        inputs: &ObservationInputs<'_>,
        out: &mut Vec<f32>,
    ) -> Result<(), EnvError> {
        let l = &self.layout;
        let s = &self.scales;
        let e = inputs.ego;
        let expect = |what, expected: usize, got: &[f32]| {
            if got.len() == expected {
                Ok(())
            } else {
                Err(EnvError::SizeMismatch {
                    what,
                    expected,
                    got: got.len(),
                })
            }
        };
        expect("lidar readings", l.lidar.num_rays, inputs.lidar)?;
        expect(
            "previous lidar readings",
            l.previous_lidar_values(),
            inputs.previous_lidar,
        )?;
        let side_rays = match l.edge_sensing {
            EdgeSensing::Distances => 0,
            EdgeSensing::SideDetector(c) => c.num_rays,
        };
        expect("side-detector readings", side_rays, inputs.side_detector)?;
        let lane_rays = match l.lane_sensing {
            LaneSensing::LateralOffset => 0,
            LaneSensing::LaneLineDetector(c) => c.num_rays,
        };
        expect(
            "lane-line-detector readings",
            lane_rays,
            inputs.lane_line_detector,
        )?;

        out.clear();
        out.reserve(self.size());
        match l.edge_sensing {
            EdgeSensing::Distances => {
                out.push(unit(e.left_edge_distance / s.edge_distance));
                out.push(unit(e.right_edge_distance / s.edge_distance));
            }
            EdgeSensing::SideDetector(_) => {
                out.extend(inputs.side_detector.iter().map(|&v| unit(v as f64)))
            }
        }
        let heading_error = crate::env::geometry::wrap_angle(if e.heading_error.is_finite() {
            e.heading_error
        } else {
            0.0
        });
        out.push(unit(0.5 + heading_error / std::f64::consts::TAU));
        out.push(unit(ratio(e.speed, e.max_speed)));
        out.push(centred(ratio(e.lateral_speed, e.max_lateral_speed)));
        out.push(centred(e.last_action[0] as f64));
        out.push(centred(e.last_action[1] as f64));
        out.push(centred(ratio(e.yaw_rate, s.max_yaw_rate)));
        match l.lane_sensing {
            LaneSensing::LateralOffset => {
                out.push(unit(ratio(e.lateral_offset, e.lane_width) + 0.5))
            }
            LaneSensing::LaneLineDetector(_) => {
                out.extend(inputs.lane_line_detector.iter().map(|&v| unit(v as f64)))
            }
        }
        for k in 0..l.navigation_checkpoints {
            let target = inputs.navigation.get(k).or(inputs.navigation.last());
            self.push_checkpoint(&inputs.frame, target, out);
        }
        out.extend(inputs.lidar.iter().map(|&v| unit(v as f64)));
        if l.toll_flags {
            out.push(if inputs.toll.inside { 1.0 } else { 0.0 });
            out.push(if inputs.toll.stayed_long_enough {
                1.0
            } else {
                0.0
            });
        }
        out.extend(inputs.previous_lidar.iter().map(|&v| unit(v as f64)));
        debug_assert_eq!(out.len(), self.size());
        Ok(())
    }

    fn push_checkpoint(
        &self,
        frame: &EgoFrame,
        target: Option<&NavigationTarget>,
        out: &mut Vec<f32>,
    ) {
        let Some(t) = target else {
            // No route left: "the checkpoint is here and the road is straight".
            out.extend_from_slice(&[0.5, 0.5, 0.0, 0.5, 0.5]);
            return;
        };
        let max = self.scales.navigation_distance;
        let local = frame.to_local(&t.position).coords;
        let norm = local.norm();
        // Clip the vector's length, not each component, so its direction survives (as the
        // reference does).
        let v = if norm > max {
            local * (max / norm)
        } else {
            local
        };
        out.push(centred(ratio(v.x, max)));
        out.push(centred(ratio(v.y, max)));
        out.push(unit(ratio(t.curvature.abs(), self.scales.max_curvature)));
        out.push(match t.turn {
            TurnDirection::Right => 0.0,
            TurnDirection::Straight => 0.5,
            TurnDirection::Left => 1.0,
        });
        out.push(centred(t.turn_angle.to_degrees() / 180.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ego() -> EgoState {
        EgoState {
            speed: 11.1,
            max_speed: 22.2,
            heading_error: 0.0,
            lateral_speed: 0.5,
            max_lateral_speed: 1.0,
            last_action: [1.0, -1.0],
            yaw_rate: -0.5,
            lateral_offset: 0.875,
            lane_width: 3.5,
            left_edge_distance: 4.5,
            right_edge_distance: 45.0,
        }
    }

    fn inputs<'a>(
        e: &'a EgoState,
        nav: &'a [NavigationTarget],
        lidar: &'a [f32],
        side: &'a [f32],
        lane: &'a [f32],
    ) -> ObservationInputs<'a> {
        ObservationInputs {
            ego: e,
            frame: EgoFrame::new(Point2::new(0.0, 0.0), 0.0),
            navigation: nav,
            lidar,
            previous_lidar: &[],
            side_detector: side,
            lane_line_detector: lane,
            toll: TollFlags {
                inside: true,
                stayed_long_enough: false,
            },
        }
    }

    #[test]
    fn reference_sizes() {
        assert_eq!(
            ObservationLayout::for_scenario(ScenarioKind::Intersection).size(),
            91
        );
        assert_eq!(
            ObservationLayout::for_scenario(ScenarioKind::Parking).size(),
            91
        );
        assert_eq!(
            ObservationLayout::for_scenario(ScenarioKind::Bottleneck).size(),
            96
        );
        assert_eq!(
            ObservationLayout::for_scenario(ScenarioKind::Tollgate).size(),
            156
        );
        for kind in [
            ScenarioKind::Intersection,
            ScenarioKind::Bottleneck,
            ScenarioKind::Tollgate,
        ] {
            let l = ObservationLayout::for_scenario(kind);
            let sections = l.sections();
            assert_eq!(sections.first().unwrap().range.start, 0);
            assert_eq!(sections.last().unwrap().range.end, l.size());
            for w in sections.windows(2) {
                assert_eq!(w[0].range.end, w[1].range.start);
            }
        }
    }

    #[test]
    fn previous_lidar_scans_go_last_and_keep_the_lidar_start() {
        let base = ObservationLayout::for_scenario(ScenarioKind::Tollgate);
        let l = base.with_lidar_frames(2);
        assert_eq!(l.size(), 156 + 72);
        assert_eq!(l.lidar_start(), base.lidar_start());
        let last = l.sections().pop().unwrap();
        assert_eq!(last.name, "previous lidar scans (newest first)");
        assert_eq!(last.range, 156..228);
        let b = ObservationBuilder::new(l, ObservationScales::default());
        let e = ego();
        let (lidar, side, lane) = (vec![0.25; 72], vec![0.5; 72], vec![0.5; 4]);
        let previous = vec![0.75; 72];
        let mut i = inputs(&e, &[], &lidar, &side, &lane);
        // The history must have one scan's values.
        assert!(b.compose(&i).is_err());
        i.previous_lidar = &previous;
        let o = b.compose(&i).unwrap();
        assert_eq!(o.len(), 228);
        assert!(o[l.lidar_start()..l.lidar_start() + 72]
            .iter()
            .all(|&v| v == 0.25));
        assert_eq!(&o[154..156], &[1.0, 0.0]);
        assert!(o[156..].iter().all(|&v| v == 0.75));
    }

    #[test]
    fn intersection_values_are_scaled_as_documented() {
        let b = ObservationBuilder::for_scenario(ScenarioKind::Intersection);
        let e = ego();
        let nav = [
            // 100 m straight ahead: clipped to 50 m -> along 1, across 0.5.
            NavigationTarget {
                position: Point2::new(100.0, 0.0),
                curvature: 0.0,
                turn: TurnDirection::Straight,
                turn_angle: 0.0,
            },
            // 25 m to the left, a 10 m-radius left turn of 90 degrees.
            NavigationTarget {
                position: Point2::new(0.0, 25.0),
                curvature: 0.1,
                turn: TurnDirection::Left,
                turn_angle: std::f64::consts::FRAC_PI_2,
            },
        ];
        let lidar = vec![0.25; 72];
        let o = b.compose(&inputs(&e, &nav, &lidar, &[], &[])).unwrap();
        assert_eq!(o.len(), 91);
        let expect = [
            0.2, // 4.5 / 22.5
            1.0, // 45 / 22.5 clipped
            0.5, // aligned
            0.5, // 11.1 / 22.2
            0.75, 1.0, 0.0,  // lateral speed 0.5 of 1; last action [1, -1]
            0.25, // yaw -0.5 rad/s
            0.75, // 0.875 / 3.5 + 0.5
            1.0, 0.5, 0.0, 0.5, 0.5, // checkpoint 1
            0.5, 0.75, 0.5, 1.0, 0.75, // checkpoint 2
        ];
        for (i, (got, want)) in o.iter().zip(expect.iter()).enumerate() {
            assert!(
                (got - want).abs() < 1e-6,
                "value {i}: got {got}, want {want}"
            );
        }
        assert!(o[19..].iter().all(|&v| v == 0.25));
    }

    #[test]
    fn missing_checkpoints_repeat_the_last_or_read_neutral() {
        let b = ObservationBuilder::for_scenario(ScenarioKind::Intersection);
        let e = ego();
        let lidar = vec![1.0; 72];
        let one = [NavigationTarget {
            position: Point2::new(10.0, 0.0),
            curvature: 0.0,
            turn: TurnDirection::Straight,
            turn_angle: 0.0,
        }];
        let o = b.compose(&inputs(&e, &one, &lidar, &[], &[])).unwrap();
        assert_eq!(o[9..14], o[14..19]);
        let o = b.compose(&inputs(&e, &[], &lidar, &[], &[])).unwrap();
        assert_eq!(o[9..14], [0.5, 0.5, 0.0, 0.5, 0.5]);
    }

    #[test]
    fn tollgate_has_detectors_and_flags_and_checks_sizes() {
        let b = ObservationBuilder::for_scenario(ScenarioKind::Tollgate);
        let e = ego();
        let lidar = vec![0.5; 72];
        let side = vec![0.1; 72];
        let lane = vec![0.9; 4];
        let o = b.compose(&inputs(&e, &[], &lidar, &side, &lane)).unwrap();
        assert_eq!(o.len(), 156);
        assert!(o[..72].iter().all(|&v| (v - 0.1).abs() < 1e-6));
        assert!(o[78..82].iter().all(|&v| (v - 0.9).abs() < 1e-6));
        assert_eq!(o[154..], [1.0, 0.0]);
        // A 4-ray side scan where 72 are expected is a typed error, not a short vector.
        let err = b
            .compose(&inputs(&e, &[], &lidar, &lane, &lane))
            .unwrap_err();
        assert!(matches!(
            err,
            EnvError::SizeMismatch {
                expected: 72,
                got: 4,
                ..
            }
        ));
    }

    #[test]
    fn invalid_inputs_stay_in_unit_range() {
        let b = ObservationBuilder::for_scenario(ScenarioKind::Bottleneck);
        let e = EgoState {
            speed: f64::NAN,
            max_speed: 0.0,
            heading_error: f64::INFINITY,
            lateral_offset: -1073741824.0,
            lane_width: 0.0,
            yaw_rate: f64::NEG_INFINITY,
            ..ego()
        };
        let nav = [NavigationTarget {
            position: Point2::new(f64::NAN, 1.0),
            curvature: f64::NAN,
            turn: TurnDirection::Right,
            turn_angle: f64::NAN,
        }];
        let lidar = vec![f32::NAN; 72];
        let four = [2.0f32, -1.0, f32::NAN, 0.5];
        let o = b.compose(&inputs(&e, &nav, &lidar, &four, &four)).unwrap();
        assert_eq!(o.len(), 96);
        assert!(o.iter().all(|v| (0.0..=1.0).contains(v)), "{o:?}");
    }

    proptest::proptest! {
        #[test]
        fn any_finite_state_gives_values_in_unit_range(
            speed in -100.0..100.0f64, heading in -10.0..10.0f64, lat in -10.0..10.0f64,
            a0 in -3.0..3.0f32, a1 in -3.0..3.0f32, yaw in -10.0..10.0f64,
            px in -500.0..500.0f64, py in -500.0..500.0f64, curv in -1.0..1.0f64,
        ) {
            let b = ObservationBuilder::for_scenario(ScenarioKind::Intersection);
            let e = EgoState { speed, heading_error: heading, lateral_speed: lat, last_action: [a0, a1], yaw_rate: yaw, lateral_offset: lat, ..ego() };
            let nav = [NavigationTarget { position: Point2::new(px, py), curvature: curv, turn: TurnDirection::Left, turn_angle: heading }];
            let lidar = vec![0.5; 72];
            let o = b.compose(&inputs(&e, &nav, &lidar, &[], &[])).unwrap();
            proptest::prop_assert!(o.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }
}
