//! Spawn slots and destinations, taken from the resolved scenario.
//!
//! The scenario already cut each spawn road into 8 m slots (and gave each parking space its
//! one slot), so the environment uses those slots as they are instead of re-cutting the roads
//! with `env::population::SpawnPlan` (whose single entrance length would give the 8 m parking
//! spaces no slot). The rules are the reference's: reset draws `n` distinct slots at random
//! with the car jittered inside its slot; respawn uses only the first slot of each lane, and
//! only when no vehicle body overlaps it. In the parking lot nobody spawns into a space that
//! is someone's destination, and nobody is sent to a space that is taken.

use std::collections::HashMap;

use rand::Rng;

use crate::env::geometry::{heading_to_navigational, OrientedRect, Point2, VehicleBody};
use crate::env::EnvError;
use crate::scenario::Scenario;

use super::world::World;

/// One slot, flattened over the spawn roads.
#[derive(Debug, Clone)]
pub struct Slot {
    pub road: usize,
    pub edge: String,
    pub lane: String,
    pub lane_index: u32,
    pub row: usize,
    pub start: f64,
    pub end: f64,
    pub area: OrientedRect,
    /// The parking space this slot lies in, if any.
    pub space: Option<String>,
    /// The road's destinations (indices) a car starting here reaches by following lanes;
    /// all of them when none is (the net then needs a lane change on every route). Our
    /// agents drive with SUMO's lane changing off, so a car sent elsewhere would stand at
    /// the end of its lane until it steers into another one.
    pub destinations: Vec<usize>,
}

/// Where one new agent goes.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnPoint {
    pub slot: usize,
    pub edge: String,
    pub lane: String,
    pub lane_index: u32,
    /// Front-bumper lane position, m.
    pub lane_position: f64,
    pub lateral_offset: f64,
    pub front: Point2<f64>,
    pub angle_deg: f64,
}

/// The spawn slots and the destination rule of a scenario.
#[derive(Debug, Clone)]
pub struct Spawner {
    pub slots: Vec<Slot>,
    vehicle_length: f64,
    vehicle_width: f64,
    /// Destination edge -> parking space entered by it.
    space_of_edge: HashMap<String, String>,
}

impl Spawner {
    /// The slots of `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Spawner, EnvError> {
        let mut slots = Vec::new();
        for (r, road) in scenario.spawn_roads.iter().enumerate() {
            let all: Vec<usize> = (0..road.destinations.len()).collect();
            for s in &road.slots {
                let reachable: Vec<usize> = all
                    .iter()
                    .copied()
                    .filter(|&d| {
                        let edges = &road.destinations[d].route.edges;
                        scenario.network.lane_follows_route(edges, s.lane_index)
                    })
                    .collect();
                let area = OrientedRect::new(
                    Point2::new(s.rect.centre.x, s.rect.centre.y),
                    s.rect.heading,
                    s.rect.length,
                    s.rect.width,
                )?;
                slots.push(Slot {
                    road: r,
                    edge: road.edge.clone(),
                    lane: s.lane.clone(),
                    lane_index: s.lane_index,
                    row: s.row,
                    start: s.start,
                    end: s.end,
                    area,
                    space: road.parking_space.clone(),
                    destinations: if reachable.is_empty() {
                        all.clone()
                    } else {
                        reachable
                    },
                });
            }
        }
        let space_of_edge = scenario
            .parking_spaces
            .iter()
            .map(|p| (p.enter_edge.clone(), p.id.clone()))
            .collect();
        Ok(Spawner {
            slots,
            vehicle_length: scenario.vehicle.length,
            vehicle_width: scenario.vehicle.width,
            space_of_edge,
        })
    }

    /// The parking space a destination edge leads into.
    pub fn space_of_destination(&self, edge: &str) -> Option<&str> {
        self.space_of_edge.get(edge).map(String::as_str)
    }

    /// `n` distinct slots for a reset.
    pub fn draw_reset<R: Rng>(
        &self,
        n: usize,
        world: &World,
        rng: &mut R,
    ) -> Result<Vec<SpawnPoint>, EnvError> {
        if n > self.slots.len() {
            return Err(EnvError::NotEnoughSpawnSlots {
                requested: n,
                available: self.slots.len(),
            });
        }
        let picked = rand::seq::index::sample(rng, self.slots.len(), n);
        Ok(picked
            .iter()
            .filter_map(|i| self.place(i, world, rng))
            .collect())
    }

    /// Up to `max` free first-row slots, not in a `taken` parking space.
    pub fn draw_respawn<R: Rng>(
        &self,
        max: usize,
        bodies: &[OrientedRect],
        taken: impl Fn(&str) -> bool,
        world: &World,
        rng: &mut R,
    ) -> Vec<SpawnPoint> {
        if max == 0 {
            return Vec::new();
        }
        let free: Vec<usize> = (0..self.slots.len())
            .filter(|&i| {
                let s = &self.slots[i];
                s.row == 0
                    && !s.space.as_deref().is_some_and(&taken)
                    && !bodies.iter().any(|b| b.overlaps(&s.area))
            })
            .collect();
        let n = max.min(free.len());
        let picked = rand::seq::index::sample(rng, free.len(), n);
        picked
            .iter()
            .filter_map(|i| self.place(free[i], world, rng))
            .collect()
    }

    /// A jittered position inside slot `i`: the whole car inside the slot lengthwise (the
    /// front bumper in `[start + length, end]`) and inside its lane sideways (±0.5 m at most).
    fn place<R: Rng>(&self, i: usize, world: &World, rng: &mut R) -> Option<SpawnPoint> {
        let slot = &self.slots[i];
        let lane = world.lanes.get(&slot.lane)?;
        let lo = (slot.start + self.vehicle_length).min(slot.end);
        let lane_position = if slot.end > lo {
            rng.gen_range(lo..=slot.end)
        } else {
            slot.end
        };
        let room = ((lane.width - self.vehicle_width) / 2.0).clamp(0.0, 0.5);
        let lateral_offset = if room > 0.0 {
            rng.gen_range(-room..=room)
        } else {
            0.0
        };
        let (centre, dir) = lane.point_at(lane_position);
        let left = nalgebra::Vector2::new(-dir.y, dir.x);
        Some(SpawnPoint {
            slot: i,
            edge: slot.edge.clone(),
            lane: slot.lane.clone(),
            lane_index: slot.lane_index,
            lane_position,
            lateral_offset,
            front: centre + left * lateral_offset,
            angle_deg: heading_to_navigational(dir.y.atan2(dir.x)),
        })
    }

    /// The body of a car at `p`.
    pub fn body(&self, p: &SpawnPoint) -> Result<VehicleBody, EnvError> {
        Ok(VehicleBody::from_sumo(
            p.front.x,
            p.front.y,
            p.angle_deg,
            self.vehicle_length,
            self.vehicle_width,
        )?)
    }
}
