//! One agent's state as read from SUMO each step, and what the observation needs from it.

use crate::env::api::{Action, AgentId};
use crate::env::geometry::{is_valid_coordinate, wrap_angle, VehicleBody};
use crate::env::observation::EgoState;
use crate::env::outcome::{RoadBounds, TollTracker};
use crate::scenario::TollZone;
use crate::traci::{vehicle, Domain, SubscriptionStore};

use super::spawn::SpawnPoint;
use super::world::World;

/// An agent's last known state. Values SUMO reports as INVALID (off the road) or not at all
/// (the car vanished) never overwrite a valid body: the flags say what happened.
#[derive(Debug, Clone)]
pub struct Agent {
    pub id: AgentId,
    /// (spawn road, destination) into `World::routes`.
    pub route: (usize, usize),
    pub body: VehicleBody,
    pub speed: f64,
    pub lateral_speed: f64,
    pub yaw_rate: f64,
    pub lane_id: String,
    pub lane_index: i32,
    pub lane_pos: f64,
    pub pos_lat: f64,
    pub road_id: String,
    /// Index into the route's edges of the last normal edge driven on.
    pub route_index: usize,
    /// On a junction's internal lane (road id starting with ':').
    pub on_internal: bool,
    /// SUMO has no lane for the car (it left the road) or its position is INVALID.
    pub off_network: bool,
    /// SUMO no longer reports the car (arrived, or removed by SUMO).
    pub vanished: bool,
    /// Metres along the route in the last step.
    pub progress: f64,
    /// Steps lived.
    pub steps: u64,
    pub last_action: Action,
    /// The speed sent with the last step.
    pub commanded_speed: f64,
    pub toll: Option<TollTracker>,
    /// Set until the car is added to SUMO (with the next message).
    pub pending: Option<SpawnPoint>,
    /// The parking space the agent was spawned in (it holds it while it stands on the
    /// space's leave edge, its spawn edge).
    pub start_space: Option<String>,
    /// The parking space its destination edge enters (held while the agent is active).
    pub destination_space: Option<String>,
    pub last_observation: Vec<f32>,
}

impl Agent {
    /// A newborn at spawn point `p`, standing still.
    pub fn born(
        id: AgentId,
        route: (usize, usize),
        body: VehicleBody,
        p: SpawnPoint,
        spaces: (Option<String>, Option<String>),
        toll: Option<&TollZone>,
    ) -> Agent {
        Agent {
            id,
            route,
            body,
            speed: 0.0,
            lateral_speed: 0.0,
            yaw_rate: 0.0,
            lane_id: p.lane.clone(),
            lane_index: p.lane_index as i32,
            lane_pos: p.lane_position,
            pos_lat: p.lateral_offset,
            road_id: p.edge.clone(),
            route_index: 0,
            on_internal: false,
            off_network: false,
            vanished: false,
            progress: 0.0,
            steps: 0,
            last_action: [0.0, 0.0],
            commanded_speed: 0.0,
            toll: toll.map(|t| TollTracker::new(t.min_stay_steps)),
            pending: Some(p),
            start_space: spaces.0,
            destination_space: spaces.1,
            last_observation: Vec::new(),
        }
    }

    /// Updates from the step's subscription results.
    pub fn read(&mut self, store: &SubscriptionStore, world: &World, dt: f64) {
        let Some(view) = store.object(Domain::Vehicle, &self.id.0) else {
            self.vanished = true;
            return;
        };
        let (Ok(Some(pos)), Ok(Some(angle)), Ok(Some(speed))) = (
            view.get(vehicle::POSITION),
            view.get(vehicle::ANGLE),
            view.get(vehicle::SPEED),
        ) else {
            // An error block: SUMO no longer knows the car.
            self.vanished = true;
            return;
        };
        let lane_id = view
            .get(vehicle::LANE_ID)
            .ok()
            .flatten()
            .unwrap_or_default();
        let road_id = world
            .lanes
            .get(&lane_id)
            .map(|l| l.edge.clone())
            .unwrap_or_default();
        let lane_pos = view
            .get(vehicle::LANE_POSITION)
            .ok()
            .flatten()
            .unwrap_or(f64::NAN);
        let pos_lat = view
            .get(vehicle::LATERAL_LANE_POSITION)
            .ok()
            .flatten()
            .unwrap_or(f64::NAN);
        self.lateral_speed = view
            .get(vehicle::LATERAL_SPEED)
            .ok()
            .flatten()
            .filter(|v| is_valid_coordinate(*v))
            .unwrap_or(0.0);
        self.lane_index = view.get(vehicle::LANE_INDEX).ok().flatten().unwrap_or(-1);
        let speed = if is_valid_coordinate(speed) {
            speed.max(0.0)
        } else {
            0.0
        };
        let old_heading = self.body.heading();
        match VehicleBody::from_sumo(
            pos.x,
            pos.y,
            angle,
            2.0 * self.body.rect().half_length(),
            2.0 * self.body.rect().half_width(),
        ) {
            Ok(body) => {
                self.body = body;
                self.off_network = lane_id.is_empty();
            }
            Err(_) => self.off_network = true,
        }
        self.yaw_rate = wrap_angle(self.body.heading() - old_heading) / dt;
        // Cars follow their route (SUMO cannot leave it), so progress along the route is the
        // distance driven: the lane-position change while on the same lane, else speed x dt.
        self.progress = if lane_id == self.lane_id
            && lane_pos.is_finite()
            && self.lane_pos.is_finite()
            && lane_pos >= self.lane_pos
        {
            lane_pos - self.lane_pos
        } else {
            speed * dt
        };
        self.speed = speed;
        self.lane_pos = if is_valid_coordinate(lane_pos) {
            lane_pos
        } else {
            f64::NAN
        };
        self.pos_lat = if is_valid_coordinate(pos_lat) {
            pos_lat
        } else {
            0.0
        };
        self.on_internal = road_id.starts_with(':');
        if !self.on_internal && !road_id.is_empty() {
            let edges = &world.routes[self.route.0][self.route.1].edges;
            if let Some(k) = edges[self.route_index.min(edges.len())..]
                .iter()
                .position(|e| *e == road_id)
            {
                self.route_index += k;
            }
        }
        self.lane_id = lane_id;
        self.road_id = road_id;
    }

    /// The outer boundaries of the edge the car is on (`None` on junctions and off the road).
    pub fn road_bounds<'w>(&self, world: &'w World) -> Option<RoadBounds<'w>> {
        if self.on_internal || self.off_network {
            return None;
        }
        world.edges.get(&self.road_id).map(|e| RoadBounds {
            left: &e.left,
            right: &e.right,
        })
    }

    /// The ego part of the observation.
    pub fn ego_state(&self, world: &World, max_speed: f64, max_lateral_speed: f64) -> EgoState {
        let centre = self.body.center();
        let lane = world.lanes.get(&self.lane_id);
        let heading_error = lane
            .map(|l| wrap_angle(self.body.heading() - l.heading_near(&centre)))
            .unwrap_or(0.0);
        let lane_width = lane.map_or(3.5, |l| l.width);
        let (left, right) = match self.road_bounds(world) {
            Some(b) => b.edge_distances(&centre),
            None if lane.is_some() => (
                lane_width / 2.0 - self.pos_lat,
                lane_width / 2.0 + self.pos_lat,
            ),
            None => (0.0, 0.0),
        };
        EgoState {
            speed: self.speed,
            max_speed,
            heading_error,
            lateral_speed: self.lateral_speed,
            max_lateral_speed,
            last_action: self.last_action,
            yaw_rate: self.yaw_rate,
            lateral_offset: self.pos_lat,
            lane_width,
            left_edge_distance: left,
            right_edge_distance: right,
        }
    }
}
