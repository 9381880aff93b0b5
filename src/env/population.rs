//! Who is in the episode: spawn slots, the reset and respawn draws, agent ids, and the
//! lifecycle rules (delay_done, respawn quota).
//!
//! Spawn slots follow the reference: each spawn road minus a 10 m entrance is cut into 8 m
//! long slots, one row per lane. Reset draws `num_agents` distinct slots at random and jitters
//! each car inside its slot; respawn uses only the first slot of each lane (the one nearest
//! the road's start) and only when no vehicle body overlaps it.
//!
//! Lifecycle, per environment step, in this order:
//! 1. [`Population::tick`] ages the agents that are already done and lingering, and returns
//!    those whose time is up (remove them from SUMO now);
//! 2. [`Population::finish`] for every agent that finished in this step;
//! 3. [`Population::spawn_quota`] says how many new agents may enter, [`Population::spawn`]
//!    gives each an id.

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::Point2;
use rand::Rng;

use crate::env::api::{AgentId, Outcome};
use crate::env::error::EnvError;
use crate::env::geometry::{heading_to_navigational, OrientedRect, Polyline, VehicleBody};

/// One lane of a spawn road, as read from the network.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnLane {
    /// SUMO's lane index (0 = rightmost).
    pub index: u32,
    /// SUMO's lane length, m (lane positions run from 0 to this).
    pub length: f64,
    /// Lane width, m.
    pub width: f64,
    /// The lane's centre line, in the direction of travel.
    pub shape: Polyline,
}

/// A road agents spawn on.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnRoad {
    /// SUMO edge id.
    pub edge: String,
    pub lanes: Vec<SpawnLane>,
}

/// Slot sizes and the jitter inside a slot.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpawnConfig {
    /// Length at the road's start kept free of slots, m (10).
    pub entrance_length: f64,
    /// Slot length along the lane, m (8).
    pub slot_length: f64,
    /// Vehicle length, m (4.515); the whole car stays inside its slot.
    pub vehicle_length: f64,
    /// Vehicle width, m (1.852).
    pub vehicle_width: f64,
    /// Largest lateral jitter either way, m; capped so the car stays inside its lane.
    pub lateral_jitter: f64,
}

impl Default for SpawnConfig {
    fn default() -> Self {
        SpawnConfig {
            entrance_length: 10.0,
            slot_length: 8.0,
            vehicle_length: 4.515,
            vehicle_width: 1.852,
            lateral_jitter: 0.5,
        }
    }
}

/// A slot: a stretch `[start, end]` of lane positions on one lane.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnSlot {
    /// Index in [`SpawnPlan::slots`].
    pub id: usize,
    pub edge: String,
    pub lane_index: u32,
    /// 0 for the slot nearest the road's start (the only one respawn uses).
    pub slot_in_lane: usize,
    /// Lane positions, m.
    pub start: f64,
    pub end: f64,
    /// The slot's area in world coordinates, for the free check.
    pub area: OrientedRect,
    lane: usize,
    road: usize,
}

/// Where one new agent goes.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnPoint {
    /// The slot drawn.
    pub slot: usize,
    pub edge: String,
    pub lane_index: u32,
    /// Lane position of the front bumper (SUMO's departPos), m.
    pub lane_position: f64,
    /// Offset from the lane centre, m, + = left (SUMO's departPosLat).
    pub lateral_offset: f64,
    /// The front-bumper centre in world coordinates (for moveToXY).
    pub front: Point2<f64>,
    /// Navigational angle, degrees (for moveToXY).
    pub angle_deg: f64,
}

/// All spawn slots of a scenario.
#[derive(Debug, Clone)]
pub struct SpawnPlan {
    config: SpawnConfig,
    roads: Vec<SpawnRoad>,
    slots: Vec<SpawnSlot>,
}

fn positive(field: &'static str, v: f64) -> Result<f64, EnvError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(EnvError::config(
            field,
            v,
            "must be a positive number of metres",
        ))
    }
}

impl SpawnPlan {
    /// Cuts the roads into slots. A lane too short for one slot simply has none.
    pub fn new(roads: Vec<SpawnRoad>, config: SpawnConfig) -> Result<Self, EnvError> {
        positive("spawn.slot_length", config.slot_length)?;
        positive("spawn.vehicle_length", config.vehicle_length)?;
        positive("spawn.vehicle_width", config.vehicle_width)?;
        if !(config.entrance_length.is_finite() && config.entrance_length >= 0.0) {
            return Err(EnvError::config(
                "spawn.entrance_length",
                config.entrance_length,
                "must be 0 or more metres",
            ));
        }
        if !(config.lateral_jitter.is_finite() && config.lateral_jitter >= 0.0) {
            return Err(EnvError::config(
                "spawn.lateral_jitter",
                config.lateral_jitter,
                "must be 0 or more metres",
            ));
        }
        if config.vehicle_length > config.slot_length {
            return Err(EnvError::config(
                "spawn.slot_length",
                config.slot_length,
                "must be at least the vehicle length",
            ));
        }
        let mut slots = Vec::new();
        for (r, road) in roads.iter().enumerate() {
            for (l, lane) in road.lanes.iter().enumerate() {
                positive("spawn lane length", lane.length)?;
                positive("spawn lane width", lane.width)?;
                let usable = lane.length - config.entrance_length;
                let count = if usable > 0.0 {
                    (usable / config.slot_length + 1e-9).floor() as usize
                } else {
                    0
                };
                for k in 0..count {
                    let start = config.entrance_length + k as f64 * config.slot_length;
                    let end = start + config.slot_length;
                    let (mid, dir) = lane_point(lane, (start + end) / 2.0);
                    let area =
                        OrientedRect::new(mid, dir.y.atan2(dir.x), config.slot_length, lane.width)?;
                    slots.push(SpawnSlot {
                        id: slots.len(),
                        edge: road.edge.clone(),
                        lane_index: lane.index,
                        slot_in_lane: k,
                        start,
                        end,
                        area,
                        lane: l,
                        road: r,
                    });
                }
            }
        }
        Ok(SpawnPlan {
            config,
            roads,
            slots,
        })
    }

    /// All slots, road by road, lane by lane, nearest the start first.
    pub fn slots(&self) -> &[SpawnSlot] {
        &self.slots
    }

    /// The first slot of every lane: the respawn candidates.
    pub fn first_slots(&self) -> impl Iterator<Item = &SpawnSlot> {
        self.slots.iter().filter(|s| s.slot_in_lane == 0)
    }

    /// True when no body overlaps the slot.
    pub fn is_free(&self, slot: &SpawnSlot, bodies: &[OrientedRect]) -> bool {
        !bodies.iter().any(|b| b.overlaps(&slot.area))
    }

    /// Draws `n` distinct slots for a reset, each with a jittered position.
    pub fn draw_reset<R: Rng>(&self, n: usize, rng: &mut R) -> Result<Vec<SpawnPoint>, EnvError> {
        self.draw_reset_where(n, |_| true, rng)
    }

    /// Like [`SpawnPlan::draw_reset`] among the slots `allowed` accepts (the parking lot keeps
    /// agents out of spaces that are someone's destination).
    pub fn draw_reset_where<R: Rng>(
        &self,
        n: usize,
        allowed: impl Fn(&SpawnSlot) -> bool,
        rng: &mut R,
    ) -> Result<Vec<SpawnPoint>, EnvError> {
        let candidates: Vec<&SpawnSlot> = self.slots.iter().filter(|s| allowed(s)).collect();
        if n > candidates.len() {
            return Err(EnvError::NotEnoughSpawnSlots {
                requested: n,
                available: candidates.len(),
            });
        }
        let picked = rand::seq::index::sample(rng, candidates.len(), n);
        Ok(picked
            .iter()
            .map(|i| self.place(candidates[i], rng))
            .collect())
    }

    /// Draws up to `max` distinct free first slots for respawns. `bodies` are all vehicles in
    /// the simulation now (agents and lingering obstacles).
    pub fn draw_respawn<R: Rng>(
        &self,
        max: usize,
        bodies: &[OrientedRect],
        rng: &mut R,
    ) -> Vec<SpawnPoint> {
        let free: Vec<&SpawnSlot> = self
            .first_slots()
            .filter(|s| self.is_free(s, bodies))
            .collect();
        let n = max.min(free.len());
        let picked = rand::seq::index::sample(rng, free.len(), n);
        picked.iter().map(|i| self.place(free[i], rng)).collect()
    }

    /// A jittered position inside `slot`: the whole car inside the slot lengthwise, and inside
    /// its lane sideways.
    fn place<R: Rng>(&self, slot: &SpawnSlot, rng: &mut R) -> SpawnPoint {
        let lane = &self.roads[slot.road].lanes[slot.lane];
        let c = &self.config;
        let lo = slot.start + c.vehicle_length;
        let lane_position = if slot.end > lo {
            rng.gen_range(lo..=slot.end)
        } else {
            slot.end
        };
        let room = ((lane.width - c.vehicle_width) / 2.0).max(0.0);
        let jitter = c.lateral_jitter.min(room);
        let lateral_offset = if jitter > 0.0 {
            rng.gen_range(-jitter..=jitter)
        } else {
            0.0
        };
        let (centre, dir) = lane_point(lane, lane_position);
        let left = nalgebra::Vector2::new(-dir.y, dir.x);
        SpawnPoint {
            slot: slot.id,
            edge: slot.edge.clone(),
            lane_index: slot.lane_index,
            lane_position,
            lateral_offset,
            front: centre + left * lateral_offset,
            angle_deg: heading_to_navigational(dir.y.atan2(dir.x)),
        }
    }
}

impl SpawnPoint {
    /// The body a car of `length` x `width` has at this point.
    pub fn body(&self, length: f64, width: f64) -> Result<VehicleBody, EnvError> {
        Ok(VehicleBody::from_sumo(
            self.front.x,
            self.front.y,
            self.angle_deg,
            length,
            width,
        )?)
    }
}

/// The world point at lane position `pos`: SUMO scales lane positions onto the shape when the
/// lane's length differs from its shape's length.
fn lane_point(lane: &SpawnLane, pos: f64) -> (Point2<f64>, nalgebra::Vector2<f64>) {
    let scale = lane.shape.length() / lane.length;
    lane.shape.point_at(pos * scale)
}

/// Hands out agent ids `agent0`, `agent1`, ... ; never the same one twice in an episode.
#[derive(Debug, Clone, Default)]
pub struct AgentIdAllocator {
    next: u64,
}

impl AgentIdAllocator {
    /// Starts at `agent0`.
    pub fn new() -> Self {
        Self::default()
    }

    /// The next id.
    pub fn next_id(&mut self) -> AgentId {
        let id = AgentId(format!("agent{}", self.next));
        self.next += 1;
        id
    }

    /// How many ids were handed out.
    pub fn issued(&self) -> u64 {
        self.next
    }
}

/// Population rules.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PopulationConfig {
    /// Agents kept in the scene (active + lingering).
    pub num_agents: usize,
    /// No respawn at or after this episode step (1000).
    pub horizon: u64,
    /// Steps a finished agent stays in the scene as a standing obstacle (25). Applies to
    /// every outcome except success and a lost simulator, as MetaDrive's agent manager does
    /// (it skips delay_done only for successes).
    pub delay_done_steps: u32,
    /// New agents replace finished ones.
    pub respawn: bool,
}

impl Default for PopulationConfig {
    fn default() -> Self {
        PopulationConfig {
            num_agents: 20,
            horizon: 1000,
            delay_done_steps: 25,
            respawn: true,
        }
    }
}

/// When a finished agent's vehicle leaves the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Departure {
    /// Remove it now.
    Now,
    /// Keep it standing (speed 0) for this many steps; [`Population::tick`] says when to remove it.
    AfterSteps(u32),
}

/// Active and lingering agents of one episode.
#[derive(Debug, Clone)]
pub struct Population {
    config: PopulationConfig,
    ids: AgentIdAllocator,
    active: BTreeSet<AgentId>,
    /// Finished agents still standing, with the steps they have left.
    lingering: BTreeMap<AgentId, u32>,
}

impl Population {
    /// An empty population.
    pub fn new(config: PopulationConfig) -> Result<Self, EnvError> {
        if config.num_agents == 0 {
            return Err(EnvError::config("num_agents", 0, "must be at least 1"));
        }
        Ok(Population {
            config,
            ids: AgentIdAllocator::new(),
            active: BTreeSet::new(),
            lingering: BTreeMap::new(),
        })
    }

    /// The config.
    pub fn config(&self) -> &PopulationConfig {
        &self.config
    }

    /// Starts a new episode: nobody in the scene, ids start again at `agent0`.
    pub fn reset(&mut self) {
        self.ids = AgentIdAllocator::new();
        self.active.clear();
        self.lingering.clear();
    }

    /// A new active agent.
    pub fn spawn(&mut self) -> AgentId {
        let id = self.ids.next_id();
        self.active.insert(id.clone());
        id
    }

    /// Agent `id` finished with `outcome`; says when its vehicle must leave.
    pub fn finish(&mut self, id: &AgentId, outcome: Outcome) -> Result<Departure, EnvError> {
        if !self.active.remove(id) {
            return Err(EnvError::UnknownAgent(id.0.clone()));
        }
        let lingers = !matches!(outcome, Outcome::Success | Outcome::SimulatorLost)
            && self.config.delay_done_steps > 0;
        if lingers {
            self.lingering
                .insert(id.clone(), self.config.delay_done_steps);
            Ok(Departure::AfterSteps(self.config.delay_done_steps))
        } else {
            Ok(Departure::Now)
        }
    }

    /// Advances the lingering agents by one step; returns those to remove from the simulation
    /// now, in id order. Call once per step, before [`Population::finish`] for that step.
    pub fn tick(&mut self) -> Vec<AgentId> {
        let mut gone = Vec::new();
        self.lingering.retain(|id, left| {
            *left = left.saturating_sub(1);
            if *left == 0 {
                gone.push(id.clone());
                false
            } else {
                true
            }
        });
        gone
    }

    /// How many agents may spawn after episode step `episode_step`: the rule "a new agent
    /// spawns whenever active + lingering < num_agents, until the horizon".
    pub fn spawn_quota(&self, episode_step: u64) -> usize {
        if !self.config.respawn || episode_step >= self.config.horizon {
            return 0;
        }
        self.config
            .num_agents
            .saturating_sub(self.active.len() + self.lingering.len())
    }

    /// Active agents, in id order.
    pub fn active(&self) -> impl Iterator<Item = &AgentId> {
        self.active.iter()
    }

    /// Number of active agents.
    pub fn num_active(&self) -> usize {
        self.active.len()
    }

    /// Finished agents still standing in the scene.
    pub fn lingering(&self) -> impl Iterator<Item = &AgentId> {
        self.lingering.keys()
    }

    /// True when `id` is active.
    pub fn is_active(&self, id: &AgentId) -> bool {
        self.active.contains(id)
    }

    /// Agents spawned in this episode so far.
    pub fn spawned(&self) -> u64 {
        self.ids.issued()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// A road along +x with `lanes` lanes of 3.5 m, lane 0 rightmost at y = 0.
    fn road(edge: &str, length: f64, lanes: u32) -> SpawnRoad {
        road_at(edge, length, lanes, 0.0)
    }

    /// Like `road`, shifted by `y0` metres north.
    fn road_at(edge: &str, length: f64, lanes: u32, y0: f64) -> SpawnRoad {
        SpawnRoad {
            edge: edge.into(),
            lanes: (0..lanes)
                .map(|i| SpawnLane {
                    index: i,
                    length,
                    width: 3.5,
                    shape: Polyline::from_xy(&[
                        (0.0, y0 + 3.5 * i as f64),
                        (length, y0 + 3.5 * i as f64),
                    ])
                    .unwrap(),
                })
                .collect(),
        }
    }

    #[test]
    fn slot_counts() {
        // 60 m - 10 m entrance = 50 m -> 6 slots of 8 m per lane; 4 lanes.
        let plan = SpawnPlan::new(vec![road("a", 60.0, 4)], SpawnConfig::default()).unwrap();
        assert_eq!(plan.slots().len(), 24);
        assert_eq!(plan.first_slots().count(), 4);
        let s = &plan.slots()[1];
        assert_eq!((s.slot_in_lane, s.start, s.end), (1, 18.0, 26.0));
        // Exactly 18 m -> one slot; 17.9 m -> none; 70 m -> 7 per lane.
        let plan = SpawnPlan::new(
            vec![road("a", 18.0, 1), road("b", 17.9, 2), road("c", 70.0, 3)],
            SpawnConfig::default(),
        )
        .unwrap();
        assert_eq!(plan.slots().len(), 1 + 3 * 7);
        assert!(plan.slots().iter().enumerate().all(|(i, s)| s.id == i));
    }

    #[test]
    fn bad_config_is_an_error() {
        let bad = SpawnConfig {
            slot_length: 4.0,
            ..SpawnConfig::default()
        };
        assert!(SpawnPlan::new(vec![road("a", 60.0, 1)], bad).is_err());
        let bad = SpawnConfig {
            entrance_length: f64::NAN,
            ..SpawnConfig::default()
        };
        assert!(SpawnPlan::new(vec![road("a", 60.0, 1)], bad).is_err());
        let mut r = road("a", 60.0, 1);
        r.lanes[0].length = f64::NAN;
        assert!(SpawnPlan::new(vec![r], SpawnConfig::default()).is_err());
        assert!(Population::new(PopulationConfig {
            num_agents: 0,
            ..Default::default()
        })
        .is_err());
    }

    #[test]
    fn reset_draws_are_deterministic_distinct_and_inside_their_slots() {
        let plan = SpawnPlan::new(
            vec![road("a", 60.0, 4), road_at("b", 60.0, 4, 100.0)],
            SpawnConfig::default(),
        )
        .unwrap();
        let draw = |seed| {
            plan.draw_reset(20, &mut ChaCha8Rng::seed_from_u64(seed))
                .unwrap()
        };
        let a = draw(7);
        assert_eq!(a, draw(7));
        assert_ne!(a, draw(8));
        let slots: BTreeSet<usize> = a.iter().map(|p| p.slot).collect();
        assert_eq!(slots.len(), 20);
        for p in &a {
            let s = &plan.slots()[p.slot];
            assert!(p.lane_position - 4.515 >= s.start - 1e-9 && p.lane_position <= s.end + 1e-9);
            assert!(p.lateral_offset.abs() <= 0.5);
            // World position: the lane runs along +x at y = y0 + 3.5 * index.
            let y0 = if p.edge == "b" { 100.0 } else { 0.0 };
            assert!((p.front.x - p.lane_position).abs() < 1e-9);
            assert!((p.front.y - (y0 + 3.5 * p.lane_index as f64 + p.lateral_offset)).abs() < 1e-9);
            assert!((p.angle_deg - 90.0).abs() < 1e-9);
        }
        // Bodies of distinct slots never overlap.
        let bodies: Vec<OrientedRect> = a
            .iter()
            .map(|p| *p.body(4.515, 1.852).unwrap().rect())
            .collect();
        for i in 0..bodies.len() {
            for j in i + 1..bodies.len() {
                assert!(!bodies[i].overlaps(&bodies[j]), "{i} {j}");
            }
        }
        let err = plan
            .draw_reset(49, &mut ChaCha8Rng::seed_from_u64(0))
            .unwrap_err();
        assert!(matches!(
            err,
            EnvError::NotEnoughSpawnSlots {
                requested: 49,
                available: 48
            }
        ));
        let only_b = plan
            .draw_reset_where(10, |s| s.edge == "b", &mut ChaCha8Rng::seed_from_u64(0))
            .unwrap();
        assert!(only_b.iter().all(|p| p.edge == "b"));
    }

    #[test]
    fn respawn_uses_only_free_first_slots() {
        let plan = SpawnPlan::new(vec![road("a", 60.0, 3)], SpawnConfig::default()).unwrap();
        // A car standing in lane 1's first slot (lane positions 10..18, y = 3.5).
        let blocker = *VehicleBody::from_sumo(16.0, 3.5, 90.0, 4.515, 1.852)
            .unwrap()
            .rect();
        // A car in lane 2's second slot does not block lane 2's first slot.
        let elsewhere = *VehicleBody::from_sumo(25.0, 7.0, 90.0, 4.515, 1.852)
            .unwrap()
            .rect();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let pts = plan.draw_respawn(5, &[blocker, elsewhere], &mut rng);
        let lanes: BTreeSet<u32> = pts.iter().map(|p| p.lane_index).collect();
        assert_eq!(lanes, BTreeSet::from([0, 2]));
        assert!(pts.iter().all(|p| plan.slots()[p.slot].slot_in_lane == 0));
        assert_eq!(plan.draw_respawn(1, &[], &mut rng).len(), 1);
        assert!(plan.draw_respawn(0, &[], &mut rng).is_empty());
    }

    #[test]
    fn ids_are_unique_and_never_reused() {
        let mut p = Population::new(PopulationConfig {
            num_agents: 2,
            ..Default::default()
        })
        .unwrap();
        let a = p.spawn();
        let b = p.spawn();
        assert_eq!((a.0.as_str(), b.0.as_str()), ("agent0", "agent1"));
        p.finish(&a, Outcome::Success).unwrap();
        assert_eq!(p.spawn().0, "agent2");
        assert!(p.finish(&a, Outcome::Crash).is_err());
        assert_eq!(p.spawned(), 3);
        p.reset();
        assert_eq!(p.spawn().0, "agent0");
    }

    #[test]
    fn delay_done_and_spawn_quota() {
        let mut p = Population::new(PopulationConfig {
            num_agents: 3,
            horizon: 100,
            delay_done_steps: 25,
            respawn: true,
        })
        .unwrap();
        let ids: Vec<AgentId> = (0..3).map(|_| p.spawn()).collect();
        assert_eq!(p.spawn_quota(0), 0);
        assert_eq!(p.finish(&ids[0], Outcome::Success).unwrap(), Departure::Now);
        assert_eq!(
            p.finish(&ids[1], Outcome::Crash).unwrap(),
            Departure::AfterSteps(25)
        );
        // The success frees a place at once; the crashed car still takes one.
        assert_eq!(p.spawn_quota(10), 1);
        for _ in 0..24 {
            assert!(p.tick().is_empty());
        }
        assert_eq!(p.lingering().count(), 1);
        assert_eq!(p.tick(), vec![ids[1].clone()]);
        assert_eq!(p.spawn_quota(35), 2);
        // No respawn at or after the horizon.
        assert_eq!(p.spawn_quota(100), 0);
        let mut q = Population::new(PopulationConfig {
            respawn: false,
            ..*p.config()
        })
        .unwrap();
        q.spawn();
        assert_eq!(q.spawn_quota(0), 0);
    }
}
