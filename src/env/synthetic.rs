//! **A test fixture, not the product**: a small synthetic multi-agent track that implements
//! [`ParallelEnv`], so the learners can be built and tested before the SUMO environment
//! exists (and without SUMO processes in learner unit tests).
//!
//! Agents drive along a straight 2-D strip (x forward, y left) from x ~ 0 to the goal at
//! `x = length`. Each step an agent's action `[longitudinal, lateral]` in [-1, 1] changes
//! its speed by `accel * a0` (clamped to `[0, max_speed]`) and moves it sideways by
//! `lateral_step * a1 + drift`, where `drift` is the agent's own crosswind, drawn at its
//! spawn uniformly in `[-max_drift, max_drift]` and shown in its observation. It finishes with
//! - `Success` (+10) on reaching the goal,
//! - `OutOfRoad` (-10) when `|y| > half_width`,
//! - `Crash` (-10, both agents) when two agents come closer than `crash_distance`,
//! - `Horizon` (a truncation) at the per-agent step limit or the episode horizon;
//!
//! otherwise its reward is `0.1 x progress + 0.01 x speed / max_speed` (the reference
//! reward's shape, SCENARIOS.md). A new agent spawns at a free start slot whenever fewer
//! than `num_agents` are alive, until `respawn_until`; so the population varies and agents
//! start and finish at different steps. Neighbours are the agents within `radius`.
//!
//! The task is easy but not trivial, and it needs the observation: a random policy dawdles
//! and drifts off the road; no constant action succeeds for most agents, because the
//! crosswinds blow both ways (with `max_drift` 0.3 the best constant action brings about
//! half of them home); a policy that accelerates and steers against its own crosswind
//! succeeds, so learning is measurable and a learner that ignores its observation is not
//! enough.
//!
//! Observation (7 values in [0, 1]): x / length, (y + half_width) / road width,
//! speed / max_speed, distance to the nearest neighbour / radius, its relative x and y
//! (mapped from [-radius, radius]), and the crosswind (mapped from [-max_drift, max_drift];
//! 0.5 when `max_drift` is 0).

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::api::{
    Action, AgentId, AgentInfo, Neighbour, Observation, Outcome, ParallelEnv, StepResult,
};

/// Parameters of the synthetic track.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticConfig {
    /// Target number of live agents.
    pub num_agents: usize,
    /// Distance from start to goal, metres.
    pub length: f32,
    /// The road is `|y| <= half_width`.
    pub half_width: f32,
    /// Speed limit, metres per step.
    pub max_speed: f32,
    /// Speed change per step at full longitudinal action.
    pub accel: f32,
    /// Sideways move per step at full lateral action.
    pub lateral_step: f32,
    /// Largest crosswind: each agent drifts sideways by its own constant `drift` per step,
    /// drawn uniformly in `[-max_drift, max_drift]` at spawn (0 turns the wind off).
    pub max_drift: f32,
    /// Two agents closer than this crash.
    pub crash_distance: f32,
    /// Neighbourhood radius reported in `AgentInfo::neighbours`.
    pub radius: f32,
    /// Episode horizon in steps.
    pub horizon: usize,
    /// No spawns from this step on.
    pub respawn_until: usize,
    /// An agent is truncated after this many steps.
    pub agent_step_limit: usize,
}

impl Default for SyntheticConfig {
    fn default() -> Self {
        Self {
            num_agents: 6,
            length: 40.0,
            half_width: 3.0,
            max_speed: 2.0,
            accel: 0.5,
            lateral_step: 0.5,
            max_drift: 0.3,
            crash_distance: 1.0,
            radius: 40.0,
            horizon: 120,
            respawn_until: 90,
            agent_step_limit: 60,
        }
    }
}

/// Errors: the learner broke the protocol.
#[derive(Debug, thiserror::Error)]
pub enum SyntheticError {
    #[error("no action for live agent {0}")]
    MissingAction(AgentId),
    #[error("action for unknown or finished agent {0}")]
    UnknownAgent(AgentId),
    #[error("action {1:?} of agent {0} is not finite or outside [-1, 1]")]
    BadAction(AgentId, Action),
    #[error("step called before reset or after the episode ended")]
    NotRunning,
}

#[derive(Debug, Clone)]
struct Car {
    x: f32,
    y: f32,
    speed: f32,
    /// Sideways drift per step (the agent's crosswind).
    drift: f32,
    age: usize,
}

/// The synthetic track environment (see the module doc).
#[derive(Debug)]
pub struct SyntheticTrack {
    pub config: SyntheticConfig,
    rng: ChaCha8Rng,
    cars: BTreeMap<AgentId, Car>,
    next_id: usize,
    t: usize,
    running: bool,
}

const LANES: [f32; 3] = [-2.0, 0.0, 2.0];

impl SyntheticTrack {
    pub fn new(config: SyntheticConfig) -> Self {
        Self {
            config,
            rng: ChaCha8Rng::seed_from_u64(0),
            cars: BTreeMap::new(),
            next_id: 0,
            t: 0,
            running: false,
        }
    }

    fn spawn(&mut self, x: f32, y: f32) -> AgentId {
        let id = AgentId(format!("agent{}", self.next_id));
        self.next_id += 1;
        let w = self.config.max_drift;
        let drift = if w > 0.0 {
            self.rng.gen_range(-w..=w)
        } else {
            0.0
        };
        self.cars.insert(
            id.clone(),
            Car {
                x,
                y,
                speed: 0.5,
                drift,
                age: 0,
            },
        );
        id
    }

    fn free(&self, x: f32, y: f32, gap: f32) -> bool {
        self.cars
            .values()
            .all(|c| ((c.x - x).powi(2) + (c.y - y).powi(2)).sqrt() >= gap)
    }

    fn respawn(&mut self) {
        for &y in &LANES {
            if self.cars.len() >= self.config.num_agents {
                break;
            }
            if self.free(0.0, y, 3.0) {
                self.spawn(0.0, y);
            }
        }
    }

    fn neighbours(&self, id: &AgentId) -> Vec<Neighbour> {
        let me = &self.cars[id];
        let mut out: Vec<Neighbour> = self
            .cars
            .iter()
            .filter(|(other, _)| *other != id)
            .filter_map(|(other, c)| {
                let rel = [c.x - me.x, c.y - me.y];
                let distance = (rel[0] * rel[0] + rel[1] * rel[1]).sqrt();
                (distance <= self.config.radius).then(|| Neighbour {
                    id: other.clone(),
                    relative_position: rel,
                    distance,
                })
            })
            .collect();
        out.sort_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then_with(|| a.id.cmp(&b.id))
        });
        out
    }

    fn observe(&self, id: &AgentId, neighbours: &[Neighbour]) -> Observation {
        let c = &self.config;
        let me = &self.cars[id];
        let unit = |v: f32| v.clamp(0.0, 1.0);
        let (d, dx, dy) = neighbours
            .first()
            .map(|n| (n.distance, n.relative_position[0], n.relative_position[1]))
            .unwrap_or((c.radius, c.radius, 0.0));
        vec![
            unit(me.x / c.length),
            unit((me.y + c.half_width) / (2.0 * c.half_width)),
            unit(me.speed / c.max_speed),
            unit(d / c.radius),
            unit((dx / c.radius + 1.0) / 2.0),
            unit((dy / c.radius + 1.0) / 2.0),
            if c.max_drift > 0.0 {
                unit((me.drift / c.max_drift + 1.0) / 2.0)
            } else {
                0.5
            },
        ]
    }

    fn snapshot(&self) -> (BTreeMap<AgentId, Observation>, BTreeMap<AgentId, AgentInfo>) {
        let mut obs = BTreeMap::new();
        let mut infos = BTreeMap::new();
        for id in self.cars.keys() {
            let neighbours = self.neighbours(id);
            obs.insert(id.clone(), self.observe(id, &neighbours));
            infos.insert(
                id.clone(),
                AgentInfo {
                    outcome: None,
                    neighbours,
                },
            );
        }
        (obs, infos)
    }
}

impl ParallelEnv for SyntheticTrack {
    type Error = SyntheticError;

    fn observation_size(&self) -> usize {
        7
    }

    fn reset(
        &mut self,
        seed: u64,
    ) -> Result<(BTreeMap<AgentId, Observation>, BTreeMap<AgentId, AgentInfo>), Self::Error> {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.cars.clear();
        self.next_id = 0;
        self.t = 0;
        self.running = true;
        let mut tries = 0;
        while self.cars.len() < self.config.num_agents && tries < 1000 {
            tries += 1;
            let x = self.rng.gen_range(0.0..self.config.length / 2.0);
            let y = LANES[self.rng.gen_range(0..LANES.len())] + self.rng.gen_range(-0.3..0.3);
            if self.free(x, y, 3.0) {
                self.spawn(x, y);
            }
        }
        Ok(self.snapshot())
    }

    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, Self::Error> {
        if !self.running {
            return Err(SyntheticError::NotRunning);
        }
        for (id, a) in actions {
            if !self.cars.contains_key(id) {
                return Err(SyntheticError::UnknownAgent(id.clone()));
            }
            if !a.iter().all(|v| v.is_finite() && (-1.0..=1.0).contains(v)) {
                return Err(SyntheticError::BadAction(id.clone(), *a));
            }
        }
        if let Some(id) = self.cars.keys().find(|id| !actions.contains_key(*id)) {
            return Err(SyntheticError::MissingAction(id.clone()));
        }
        let c = self.config.clone();
        let mut res = StepResult::default();
        let mut outcome: BTreeMap<AgentId, Outcome> = BTreeMap::new();
        for (id, car) in self.cars.iter_mut() {
            let a = actions[id];
            car.speed = (car.speed + c.accel * a[0]).clamp(0.0, c.max_speed);
            let before = car.x;
            car.x += car.speed;
            car.y += c.lateral_step * a[1] + car.drift;
            car.age += 1;
            let progress = car.x.min(c.length) - before;
            res.rewards
                .insert(id.clone(), 0.1 * progress + 0.01 * car.speed / c.max_speed);
        }
        let ids: Vec<AgentId> = self.cars.keys().cloned().collect();
        for (i, a) in ids.iter().enumerate() {
            for b in &ids[i + 1..] {
                let (p, q) = (&self.cars[a], &self.cars[b]);
                if ((p.x - q.x).powi(2) + (p.y - q.y).powi(2)).sqrt() < c.crash_distance {
                    outcome.insert(a.clone(), Outcome::Crash);
                    outcome.insert(b.clone(), Outcome::Crash);
                }
            }
        }
        self.t += 1;
        for (id, car) in &self.cars {
            if outcome.contains_key(id) {
                continue;
            }
            if car.x >= c.length {
                outcome.insert(id.clone(), Outcome::Success);
            } else if car.y.abs() > c.half_width {
                outcome.insert(id.clone(), Outcome::OutOfRoad);
            } else if car.age >= c.agent_step_limit || self.t >= c.horizon {
                outcome.insert(id.clone(), Outcome::Horizon);
            }
        }
        for (id, o) in &outcome {
            match o {
                Outcome::Success => {
                    res.rewards.insert(id.clone(), 10.0);
                }
                Outcome::Crash | Outcome::OutOfRoad => {
                    res.rewards.insert(id.clone(), -10.0);
                }
                _ => {}
            }
        }
        // Observations and neighbours of everyone who acted, before the finished leave.
        let (obs, mut infos) = self.snapshot();
        for id in &ids {
            let o = outcome.get(id).copied();
            res.terminations
                .insert(id.clone(), o.is_some_and(|o| !o.is_truncation()));
            res.truncations
                .insert(id.clone(), o.is_some_and(Outcome::is_truncation));
            if let Some(info) = infos.get_mut(id) {
                info.outcome = o;
            }
        }
        res.observations = obs;
        res.infos = infos;
        for id in outcome.keys() {
            self.cars.remove(id);
        }
        if self.t < c.respawn_until {
            self.respawn();
            let (obs, infos) = self.snapshot();
            for (id, o) in obs {
                if !res.observations.contains_key(&id) {
                    res.observations.insert(id.clone(), o);
                    res.infos.insert(id.clone(), infos[&id].clone());
                }
            }
        }
        if self.cars.is_empty() {
            self.running = false;
        }
        Ok(res)
    }

    fn agents(&self) -> Vec<AgentId> {
        self.cars.keys().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs one episode with `policy`; returns (spawned, successes).
    fn run(policy: impl Fn(&Observation, &mut ChaCha8Rng) -> Action, seed: u64) -> (usize, usize) {
        let mut env = SyntheticTrack::new(SyntheticConfig::default());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut obs, _) = env.reset(seed).unwrap();
        let mut spawned: std::collections::BTreeSet<AgentId> = obs.keys().cloned().collect();
        let mut successes = 0;
        let mut steps = 0;
        while !env.agents().is_empty() {
            let actions = env
                .agents()
                .into_iter()
                .map(|id| {
                    let a = policy(&obs[&id], &mut rng);
                    (id, a)
                })
                .collect();
            let r = env.step(&actions).unwrap();
            successes += r
                .infos
                .values()
                .filter(|i| i.outcome == Some(Outcome::Success))
                .count();
            for (id, done) in r.terminations.iter().chain(&r.truncations) {
                if *done {
                    assert!(
                        !env.agents().contains(id),
                        "finished agent {id} is still alive"
                    );
                }
            }
            obs = r.observations;
            spawned.extend(obs.keys().cloned());
            assert!(env.agents().iter().all(|id| obs.contains_key(id)));
            assert!(obs.values().flatten().all(|v| (0.0..=1.0).contains(v)));
            steps += 1;
            assert!(steps <= 120, "episode exceeded the horizon");
        }
        (spawned.len(), successes)
    }

    /// The lateral action that cancels the agent's crosswind, read from its observation.
    fn against_the_wind(o: &Observation) -> f32 {
        let c = SyntheticConfig::default();
        let drift = c.max_drift * (2.0 * o[6] - 1.0);
        (-drift / c.lateral_step).clamp(-1.0, 1.0)
    }

    /// Success rate (successes / spawned) over seeds 0..5.
    fn success_rate(policy: impl Fn(&Observation, &mut ChaCha8Rng) -> Action) -> f64 {
        let (mut spawned, mut successes) = (0, 0);
        for seed in 0..5 {
            let (n, s) = run(&policy, seed);
            spawned += n;
            successes += s;
        }
        successes as f64 / spawned as f64
    }

    #[test]
    fn a_driving_policy_beats_random_and_the_population_varies() {
        let random = |_: &Observation, rng: &mut ChaCha8Rng| {
            [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)]
        };
        let drive = |o: &Observation, _: &mut ChaCha8Rng| [1.0, against_the_wind(o)];
        let (mut rn, mut dn) = (0, 0);
        for seed in 0..5 {
            rn += run(random, seed).0;
            dn += run(drive, seed).0;
        }
        assert!(rn > 5 * 6 && dn > 5 * 6, "agents respawn");
        let (r, d) = (success_rate(random), success_rate(drive));
        assert!(d > r + 0.4, "driving {d:.2} vs random {r:.2}");
    }

    /// No constant action solves the track (the crosswinds blow both ways), while full
    /// throttle steering against the observed wind brings nearly every agent home: a
    /// learner that ignores its observation cannot pass the learning tests.
    #[test]
    fn the_track_needs_the_observation() {
        let mut best = (f64::MIN, [0.0f32; 2]);
        for a0 in [0.0f32, 0.5, 1.0] {
            for k in -10..=10 {
                let a = [a0, k as f32 / 10.0];
                let rate = success_rate(|_, _| a);
                if rate > best.0 {
                    best = (rate, a);
                }
            }
        }
        let steer = success_rate(|o, _| [1.0, against_the_wind(o)]);
        eprintln!(
            "best constant action {:?}: {:.2}; steering against the wind: {steer:.2}",
            best.1, best.0
        );
        assert!(
            best.0 < 0.7,
            "the constant action {:?} succeeds {:.2}",
            best.1,
            best.0
        );
        assert!(steer > 0.9, "steering against the wind succeeds {steer:.2}");
        assert!(steer > best.0 + 0.3, "{steer:.2} vs {:.2}", best.0);
    }

    #[test]
    fn bad_actions_are_errors() {
        let mut env = SyntheticTrack::new(SyntheticConfig::default());
        assert!(matches!(
            env.step(&BTreeMap::new()),
            Err(SyntheticError::NotRunning)
        ));
        env.reset(1).unwrap();
        assert!(matches!(
            env.step(&BTreeMap::new()),
            Err(SyntheticError::MissingAction(_))
        ));
        let mut a: BTreeMap<AgentId, Action> = env
            .agents()
            .into_iter()
            .map(|id| (id, [0.0, 0.0]))
            .collect();
        a.insert(AgentId("nobody".into()), [0.0, 0.0]);
        assert!(matches!(env.step(&a), Err(SyntheticError::UnknownAgent(_))));
    }
}
