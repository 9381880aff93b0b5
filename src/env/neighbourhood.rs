//! Each agent's neighbourhood: the other agents within a radius (40 m by default), nearest
//! first with ties broken by id, and their positions in the ego's frame (x forward, y left).
//!
//! A plain O(n^2) pass: for 40 agents that is 1560 distance checks, cheaper than building a
//! spatial index. Candidate lists reuse one scratch buffer; the only allocations are the
//! result vectors.

use std::collections::BTreeMap;

use nalgebra::Point2;

use crate::env::api::{AgentId, Neighbour};
use crate::env::error::EnvError;
use crate::env::geometry::{is_valid_coordinate, EgoFrame};

/// The reference neighbourhood radius, metres.
pub const DEFAULT_NEIGHBOUR_RADIUS: f64 = 40.0;

/// Where an agent is: body centre and heading (radians, counter-clockwise from east).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentPose {
    pub id: AgentId,
    pub position: Point2<f64>,
    pub heading: f64,
}

impl AgentPose {
    fn is_valid(&self) -> bool {
        is_valid_coordinate(self.position.x)
            && is_valid_coordinate(self.position.y)
            && is_valid_coordinate(self.heading)
    }
}

/// Finds neighbourhoods; keeps a scratch buffer between calls.
#[derive(Debug, Clone)]
pub struct NeighbourFinder {
    radius: f64,
    scratch: Vec<(f64, usize)>,
}

impl NeighbourFinder {
    /// A finder with `radius` metres.
    pub fn new(radius: f64) -> Result<Self, EnvError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(EnvError::config(
                "neighbour_radius",
                radius,
                "must be a positive number of metres",
            ));
        }
        Ok(NeighbourFinder {
            radius,
            scratch: Vec::new(),
        })
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The neighbours of `poses[ego]` into `out` (cleared first). Agents with invalid poses
    /// (SUMO's INVALID, NaN) neither have nor are neighbours.
    pub fn neighbours_of(&mut self, poses: &[AgentPose], ego: usize, out: &mut Vec<Neighbour>) {
        out.clear();
        let Some(me) = poses.get(ego).filter(|p| p.is_valid()) else {
            return;
        };
        self.scratch.clear();
        let r2 = self.radius * self.radius;
        for (j, other) in poses.iter().enumerate() {
            if j == ego || !other.is_valid() {
                continue;
            }
            let d2 = (other.position - me.position).norm_squared();
            if d2 <= r2 {
                self.scratch.push((d2.sqrt(), j));
            }
        }
        self.scratch.sort_unstable_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then_with(|| poses[a.1].id.cmp(&poses[b.1].id))
        });
        let frame = EgoFrame::new(me.position, me.heading);
        out.extend(self.scratch.iter().map(|&(d, j)| {
            let p = frame.to_local(&poses[j].position);
            Neighbour {
                id: poses[j].id.clone(),
                relative_position: [p.x as f32, p.y as f32],
                distance: d as f32,
            }
        }));
    }

    /// Every agent's neighbours, keyed by id.
    pub fn all(&mut self, poses: &[AgentPose]) -> BTreeMap<AgentId, Vec<Neighbour>> {
        let mut result = BTreeMap::new();
        for i in 0..poses.len() {
            let mut v = Vec::new();
            self.neighbours_of(poses, i, &mut v);
            result.insert(poses[i].id.clone(), v);
        }
        result
    }
}

impl Default for NeighbourFinder {
    fn default() -> Self {
        NeighbourFinder {
            radius: DEFAULT_NEIGHBOUR_RADIUS,
            scratch: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn pose(id: &str, x: f64, y: f64, heading: f64) -> AgentPose {
        AgentPose {
            id: AgentId(id.into()),
            position: Point2::new(x, y),
            heading,
        }
    }

    #[test]
    fn nearest_first_ties_by_id_and_radius() {
        let poses = vec![
            pose("agent0", 0.0, 0.0, FRAC_PI_2),
            pose("agent3", 10.0, 0.0, 0.0),
            pose("agent1", -10.0, 0.0, 0.0),
            pose("agent2", 0.0, 5.0, 0.0),
            pose("agent4", 0.0, 40.0, 0.0),
            pose("agent5", 0.0, -40.1, 0.0),
        ];
        let mut f = NeighbourFinder::default();
        let mut out = Vec::new();
        f.neighbours_of(&poses, 0, &mut out);
        let ids: Vec<&str> = out.iter().map(|n| n.id.0.as_str()).collect();
        // agent1 and agent3 tie at 10 m: id order. agent4 at exactly 40 m is in, agent5 out.
        assert_eq!(ids, ["agent2", "agent1", "agent3", "agent4"]);
        // Ego faces north: agent2 (north) is ahead, agent3 (east) is to the right.
        assert!(
            (out[0].relative_position[0] - 5.0).abs() < 1e-5
                && out[0].relative_position[1].abs() < 1e-5
        );
        assert!((out[2].relative_position[1] + 10.0).abs() < 1e-5);
        assert_eq!(out[0].distance, 5.0);
    }

    #[test]
    fn invalid_poses_are_left_out_and_all_is_keyed_by_id() {
        let poses = vec![
            pose("agent0", 0.0, 0.0, 0.0),
            pose("agent1", -1073741824.0, 0.0, 0.0),
            pose("agent2", f64::NAN, 0.0, 0.0),
            pose("agent3", 3.0, 4.0, 0.0),
        ];
        let mut f = NeighbourFinder::new(40.0).unwrap();
        let all = f.all(&poses);
        assert_eq!(all.len(), 4);
        assert_eq!(all[&AgentId("agent0".into())].len(), 1);
        assert!(all[&AgentId("agent1".into())].is_empty());
        assert_eq!(all[&AgentId("agent3".into())][0].id.0, "agent0");
        assert!(NeighbourFinder::new(f64::NAN).is_err());
        // Out-of-range ego index: empty, no panic.
        let mut out = vec![];
        f.neighbours_of(&poses, 99, &mut out);
        assert!(out.is_empty());
    }
}
