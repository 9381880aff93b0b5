//! [`SumoEnv`]: the multi-agent environment on a real SUMO process (PettingZoo-style parallel
//! API), gluing the TraCI client, the scenario and the simulator-independent core.
//!
//! One environment step is **one TraCI round trip**: every setter (speeds, lateral moves,
//! removals, the adds of agents born in the previous step) and the simulation step go in one
//! message; the reply carries the subscribed vehicle variables and the step's colliding ids.
//! Outcomes, rewards, observations (lidar), neighbourhoods and the population are computed in
//! Rust from those values. See README "Environment" for the rules.
//!
//! The core ([`SumoCore`]) is async so that [`VecEnv`](crate::env::vec_env::VecEnv) can step
//! several instances concurrently on one thread; [`SumoEnv`] wraps one core in its own
//! current-thread runtime for the synchronous [`ParallelEnv`] API.

pub mod agent;
pub mod config;
pub mod control;
pub mod spawn;
pub mod world;

use std::collections::{BTreeMap, HashSet};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use config::SumoEnvConfig;

use crate::env::api::{
    Action, AgentId, AgentInfo, DriverGauge, Observation, Outcome, ParallelEnv, ResetOutput,
    StepResult,
};
use crate::env::geometry::OrientedRect;
use crate::env::inspect::Perception;
use crate::env::lidar::{Lidar, LidarScene, LineDetector};
use crate::env::metrics::EpisodeMetrics;
use crate::env::neighbourhood::{AgentPose, NeighbourFinder};
use crate::env::observation::{
    EdgeSensing, LaneSensing, ObservationBuilder, ObservationInputs, ObservationLayout,
    ObservationScales, MAX_LIDAR_FRAMES,
};
use crate::env::outcome::{
    detect_outcome, is_success, DestinationStatus, OutcomeInputs, OutcomeRules, RoadBounds,
};
use crate::env::population::{Departure, Population, PopulationConfig};
use crate::env::reward::{step_reward, RewardConfig, RewardInputs};
use crate::env::EnvError;
use crate::scenario::{sumo_files, Scenario};
use crate::traci::constants::vehicle_var as vv;
use crate::traci::{
    simulation, Batch, Color, Domain, LaunchOptions, MoveToXY, RemoveReason, TraciClient,
    TraciError, VehicleSpec,
};

use agent::Agent;
use control::Control;
use spawn::{SpawnPoint, Spawner};
use world::World;

/// Vehicle variables subscribed for every agent. Not the road id: subscribing to it in the
/// message that adds and places the car (before its first step) makes SUMO 1.15 quit
/// without a word; the edge is the lane's edge in the network instead.
const AGENT_VARS: [u8; 8] = [
    vv::POSITION,
    vv::SPEED,
    vv::ANGLE,
    vv::LANE_ID,
    vv::LANE_INDEX,
    vv::LANE_POSITION,
    vv::LATERAL_LANE_POSITION,
    vv::LATERAL_SPEED,
];
/// Speed mode 32: every safety check off (TRACI.md §4).
const SPEED_MODE_ALL_OFF: i32 = 32;
/// Lane change mode 0: SUMO makes no lane or sub-lane change of its own.
const LANE_CHANGE_MODE_NONE: i32 = 0;
/// keepRoute bits for moveToXY: 1 stay on the route + 2 exact position (may leave the road).
const KEEP_ROUTE_EXACT: i8 = 3;

/// Where the time of the steps went, accumulated since the core was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTimings {
    pub steps: u64,
    /// Building the batch, the round trip to SUMO and decoding the reply.
    pub sumo: Duration,
    /// Lidar, detectors and the composition of observations.
    pub observation: Duration,
    /// Everything else (state updates, outcomes, rewards, population, neighbours).
    pub rest: Duration,
}

/// A command a caller adds to the next step's message (replay: colours, the GUI view).
///
/// Queued with [`SumoCore::queue_command`]; it travels in the same message as the step's
/// setters and `simulationStep` (after the adds of newborn agents, so a newborn can be
/// coloured in the step it enters SUMO): no extra round trip. Commands naming an agent
/// that is no longer in SUMO are dropped. Their replies are not checked (a GUI command on
/// plain `sumo` fails without harm).
#[derive(Debug, Clone, PartialEq)]
pub enum StepCommand {
    /// `vehicle.setColor` of an agent's car.
    SetColor { agent: AgentId, color: Color },
    /// `gui.trackVehicle`: the view follows the agent's car (`None`: stop tracking).
    TrackVehicle {
        view: String,
        agent: Option<AgentId>,
    },
    /// `vehicle.remove` of an agent's car: SUMO drops it where it is, as it drops a car it
    /// loses (fault injection in tests).
    Remove { agent: AgentId },
    /// `gui.screenshot` of a view, written by SUMO at the end of the step.
    Screenshot {
        view: String,
        path: String,
        width: i32,
        height: i32,
    },
}

/// The async environment core: one SUMO process, one episode at a time.
pub struct SumoCore {
    config: SumoEnvConfig,
    scenario: Scenario,
    world: World,
    spawner: Spawner,
    builder: ObservationBuilder,
    lidar: Lidar,
    side: Option<LineDetector>,
    lane_lines: Option<LineDetector>,
    control: Control,
    rules: OutcomeRules,
    reward: RewardConfig,
    finder: NeighbourFinder,
    population: Population,
    num_agents: usize,
    additional: String,
    /// Holds the generated additional file of a network that has none.
    _generated_dir: Option<tempfile::TempDir>,
    client: Option<TraciClient>,
    batch: Batch,
    rng: ChaCha8Rng,
    /// Active agents (born agents not yet in SUMO included), by id.
    active: BTreeMap<AgentId, Agent>,
    /// Finished agents still standing (crash, out of road) until their removal.
    lingering: BTreeMap<AgentId, Agent>,
    /// Vehicles to remove from SUMO in the next message.
    to_remove: Vec<AgentId>,
    /// Vehicles to stop (speed 0) in the next message.
    to_stop: Vec<AgentId>,
    /// Caller commands for the next message.
    queued: Vec<StepCommand>,
    /// SUMO arguments of the next resets, after `extra_sumo_args`.
    episode_args: Vec<String>,
    collisions: HashSet<String>,
    episode_step: u64,
    running: bool,
    seed: u64,
    /// The running episode's counts (seed and length are filled in when it ends).
    tally: EpisodeMetrics,
    last_metrics: Option<EpisodeMetrics>,
    timings: StepTimings,
    scratch_obs: Vec<f32>,
    scratch_lidar: Vec<f32>,
    /// The previous lidar scans of the agent being observed (reused allocation).
    scratch_history: Vec<f32>,
    scratch_side: Vec<f32>,
    scratch_lane: Vec<f32>,
}

impl std::fmt::Debug for SumoCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SumoCore")
            .field("net", &self.config.net)
            .field("episode_step", &self.episode_step)
            .field("active", &self.active.len())
            .finish_non_exhaustive()
    }
}

impl SumoCore {
    /// Loads the scenario and prepares everything; SUMO starts at the first reset.
    pub fn new(config: SumoEnvConfig) -> Result<SumoCore, EnvError> {
        let mut scenario = Scenario::load(&config.net, config.scenario_config.as_deref())?;
        if let Some(horizon) = config.horizon {
            if horizon < 2 {
                return Err(EnvError::InvalidConfig {
                    field: "horizon",
                    value: horizon.to_string(),
                    reason: "an episode needs at least 2 steps",
                });
            }
            scenario.horizon = horizon;
        }
        // Any count from 1 to the number of spawn slots works (generalisation sweeps use
        // counts above and below the scenario's).
        let num_agents = config.num_agents.unwrap_or(scenario.agents);
        if num_agents == 0 {
            return Err(EnvError::config("num_agents", 0, "must be at least 1"));
        }
        if num_agents > scenario.slot_count() {
            return Err(EnvError::NotEnoughSpawnSlots {
                requested: num_agents,
                available: scenario.slot_count(),
            });
        }
        let world = World::new(&scenario)?;
        let spawner = Spawner::new(&scenario)?;
        if !(1..=MAX_LIDAR_FRAMES).contains(&config.lidar_frames) {
            return Err(EnvError::config(
                "lidar_frames",
                config.lidar_frames,
                "must be 1 (the reference) to 8",
            ));
        }
        let builder = ObservationBuilder::new(
            ObservationLayout::for_scenario(scenario.kind).with_lidar_frames(config.lidar_frames),
            ObservationScales::default(),
        );
        let layout = *builder.layout();
        let lidar = Lidar::new(layout.lidar)?;
        let side = match layout.edge_sensing {
            EdgeSensing::SideDetector(c) => Some(LineDetector::new(c)?),
            EdgeSensing::Distances => None,
        };
        let lane_lines = match layout.lane_sensing {
            LaneSensing::LaneLineDetector(c) => Some(LineDetector::new(c)?),
            LaneSensing::LateralOffset => None,
        };
        let control = Control {
            max_acceleration: positive("max_acceleration", config.max_acceleration)?,
            max_deceleration: positive("max_deceleration", config.max_deceleration)?,
            max_lateral_speed: positive("max_lateral_speed", config.max_lateral_speed)?,
            max_speed: scenario.vehicle.max_speed,
            dt: scenario.step_length,
        };
        let rules = OutcomeRules {
            horizon: scenario.horizon as u64,
            max_agent_steps: config.max_agent_steps,
            end_at_horizon: config.end_at_horizon,
            ..OutcomeRules::default()
        };
        let mut reward = RewardConfig::for_scenario(scenario.kind);
        reward.speed_scale = scenario.vehicle.max_speed;
        config.reward.apply(&mut reward)?;
        if let (Some(t), Some(zone)) = (reward.toll.as_mut(), scenario.toll.as_ref()) {
            t.speed_limit = zone.speed_limit;
            t.max_speed = scenario.vehicle.max_speed;
        }
        let population = Population::new(PopulationConfig {
            num_agents,
            horizon: scenario.horizon as u64,
            delay_done_steps: config.delay_done_steps,
            respawn: config.respawn,
        })?;
        let finder = NeighbourFinder::new(config.neighbour_radius)?;
        let mut generated_dir = None;
        let additional = match &config.additional {
            Some(p) => p.display().to_string(),
            None => {
                let name = config
                    .net
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or("");
                let stem = name.trim_end_matches(".xml").trim_end_matches(".net");
                let add = config.net.with_file_name(format!("{stem}.add.xml"));
                if add.exists() {
                    add.display().to_string()
                } else {
                    // A network without its additional file (any generic net): write the
                    // agents' vType (and zone polygons) into a private folder.
                    let dir = tempfile::tempdir().map_err(|e| EnvError::Io {
                        path: std::env::temp_dir(),
                        error: e,
                    })?;
                    sumo_files::write_additional(dir.path(), "agents", &scenario)?;
                    let path = dir.path().join("agents.add.xml").display().to_string();
                    generated_dir = Some(dir);
                    path
                }
            }
        };
        Ok(SumoCore {
            scratch_lidar: vec![1.0; lidar.num_rays()],
            scratch_history: Vec::new(),
            scratch_side: vec![1.0; side.as_ref().map_or(0, |d| d.num_rays())],
            scratch_lane: vec![1.0; lane_lines.as_ref().map_or(0, |d| d.num_rays())],
            scratch_obs: Vec::with_capacity(builder.size()),
            config,
            scenario,
            world,
            spawner,
            builder,
            lidar,
            side,
            lane_lines,
            control,
            rules,
            reward,
            finder,
            population,
            num_agents,
            additional,
            _generated_dir: generated_dir,
            client: None,
            batch: Batch::new(),
            rng: ChaCha8Rng::seed_from_u64(0),
            active: BTreeMap::new(),
            lingering: BTreeMap::new(),
            to_remove: Vec::new(),
            to_stop: Vec::new(),
            queued: Vec::new(),
            episode_args: Vec::new(),
            collisions: HashSet::new(),
            episode_step: 0,
            running: false,
            seed: 0,
            tally: EpisodeMetrics::default(),
            last_metrics: None,
            timings: StepTimings::default(),
        })
    }

    /// The resolved scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Values per observation.
    pub fn observation_size(&self) -> usize {
        self.builder.size()
    }

    /// How the ego speed and lidar are read from an observation and what actions do to them.
    pub fn driver_gauge(&self) -> DriverGauge {
        DriverGauge {
            index: self.builder.layout().speed_index(),
            max_speed: self.scenario.vehicle.max_speed,
            lidar_start: self.builder.layout().lidar_start(),
            lidar: self.builder.layout().lidar,
            vehicle_length: self.scenario.vehicle.length,
            vehicle_width: self.scenario.vehicle.width,
            max_acceleration: self.control.max_acceleration,
            max_deceleration: self.control.max_deceleration,
            dt: self.control.dt,
        }
    }

    /// What active agent `id` perceives now (its last observation, rebuilt as rays over the
    /// scene); `None` for an agent not acting.
    pub fn perception(&self, id: &AgentId) -> Option<Result<Perception, EnvError>> {
        let agent = self.active.get(id)?;
        let others = self
            .active
            .iter()
            .map(|(i, a)| (i, a, false))
            .chain(self.lingering.iter().map(|(i, a)| (i, a, true)))
            .filter(|(i, a, _)| *i != id && a.pending.is_none() && !a.vanished)
            .map(|(_, a, finished)| (*a.body.rect(), finished))
            .collect();
        let plan = &self.world.routes[agent.route.0][agent.route.1];
        let k = (agent.route_index + usize::from(agent.on_internal)).min(plan.checkpoints.len());
        let end = (k + self.builder.layout().navigation_checkpoints).min(plan.checkpoints.len());
        Some(Perception::from_observation(
            id.clone(),
            self.episode_step,
            *agent.body.rect(),
            self.builder.layout(),
            agent.last_observation.clone(),
            others,
            self.world.obstacles.clone(),
            self.world.road_edges.clone(),
            plan.checkpoints[k..end]
                .iter()
                .map(|c| c.position)
                .collect(),
        ))
    }

    /// The scenario's static geometry (lanes, road boundaries, routes).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The target population (`num_agents`, or the scenario's count).
    pub fn num_agents(&self) -> usize {
        self.num_agents
    }

    /// The agents that must act in the next step.
    pub fn agents(&self) -> Vec<AgentId> {
        self.active.keys().cloned().collect()
    }

    /// True while an episode runs (some agent is left to act).
    pub fn is_running(&self) -> bool {
        self.running
    }

    /// Steps of the current episode so far.
    pub fn episode_step(&self) -> u64 {
        self.episode_step
    }

    /// Metrics of the last finished episode.
    pub fn last_episode_metrics(&self) -> Option<&EpisodeMetrics> {
        self.last_metrics.as_ref()
    }

    /// Accumulated step timings.
    pub fn timings(&self) -> StepTimings {
        self.timings
    }

    /// The pid of the SUMO process, while one runs.
    pub fn sumo_pid(&self) -> Option<u32> {
        self.client
            .as_ref()
            .and_then(|c| c.process())
            .map(|p| p.pid())
    }

    /// Finished agents still standing in the scene.
    pub fn num_lingering(&self) -> usize {
        self.population.lingering().count()
    }

    /// The agent's SUMO state as last read (tests, debugging).
    pub fn agent(&self, id: &AgentId) -> Option<&Agent> {
        self.active.get(id).or_else(|| self.lingering.get(id))
    }

    /// SUMO's command line (without the binary and `--remote-port`).
    pub fn sumo_args(&self, seed: u64) -> Vec<String> {
        let mut args: Vec<String> = vec!["-n".into(), self.config.net.display().to_string()];
        args.extend(["-a".into(), self.additional.clone()]);
        args.extend([
            "--step-length".into(),
            self.scenario.step_length.to_string(),
        ]);
        // The same options as the scenario's .sumocfg (one list in scenario::sumo_files).
        for (_, opt, value) in sumo_files::SIM_OPTIONS
            .iter()
            .filter(|(_, o, _)| *o != "step-length")
        {
            args.push(format!("--{opt}"));
            args.push((*value).to_owned());
        }
        args.extend([
            "--seed".into(),
            (seed % i32::MAX as u64).to_string(),
            "--no-step-log".into(),
            "--no-warnings".into(),
            // No schema lookups on the web when SUMO_HOME is unset (TRACI.md §8.8).
            "--xml-validation".into(),
            "never".into(),
        ]);
        if self.config.gui {
            // Here too (not only at launch): a TraCI `load` takes the whole command line.
            args.extend(["--start".into(), "--quit-on-end".into()]);
        }
        args.extend(self.config.extra_sumo_args.iter().cloned());
        args.extend(self.episode_args.iter().cloned());
        args
    }

    /// SUMO arguments for the following resets, appended after `extra_sumo_args` (replacing
    /// the previous ones). Because a reset may reuse the process with TraCI `load`, which
    /// restarts every output file, per-episode outputs need per-episode names: e.g.
    /// `["--fcd-output", "episode-3.fcd.xml"]` before the reset of episode 3. An option must
    /// not appear in both lists (SUMO refuses an option given twice).
    pub fn set_episode_args(&mut self, args: Vec<String>) {
        self.episode_args = args;
    }

    /// Queues a command for the next step's message (see [`StepCommand`]).
    pub fn queue_command(&mut self, command: StepCommand) {
        self.queued.push(command);
    }

    /// Ends the simulation with TraCI `close` and waits (bounded) for SUMO to exit, so
    /// SUMO finishes its output files (an FCD trace gets its closing tag). The next reset
    /// starts a new SUMO.
    pub async fn close(&mut self) -> Result<(), EnvError> {
        self.running = false;
        self.active.clear();
        self.lingering.clear();
        self.queued.clear();
        match self.client.take() {
            Some(client) => Ok(client.close().await?),
            None => Ok(()),
        }
    }

    async fn ensure_sumo(&mut self, seed: u64) -> Result<(), EnvError> {
        let args = self.sumo_args(seed);
        if let Some(client) = self.client.as_mut() {
            // Fast path: restart the simulation inside the running SUMO (about 10 ms).
            self.batch.clear();
            self.batch.load(&args);
            let ok = match client.execute(&mut self.batch).await {
                Ok(reply) => reply.check().is_ok(),
                Err(_) => false,
            };
            if ok {
                return Ok(());
            }
            self.client = None;
        }
        let mut options = LaunchOptions::new(args);
        options.binary = self.config.sumo_binary.clone();
        options.gui = self.config.gui;
        options.read_timeout = Duration::from_secs_f64(self.config.traci_timeout_s.max(0.1));
        self.client = Some(TraciClient::launch(&options).await?);
        Ok(())
    }

    /// Starts an episode: (re)starts SUMO, adds the routes, draws `num_agents` spawn slots.
    /// The agents enter SUMO with the first step's message; their first observations are
    /// computed from their exact spawn poses.
    pub async fn reset(&mut self, seed: u64) -> Result<ResetOutput, EnvError> {
        self.finish_episode_metrics();
        self.ensure_sumo(seed).await?;
        self.batch.clear();
        for plan in self.world.routes.iter().flatten() {
            self.batch.route_add(&plan.id, &plan.edges);
        }
        self.batch
            .simulation_subscribe(&[simulation::COLLIDING_IDS.id, simulation::ARRIVED_IDS.id]);
        let client = self.client.as_mut().ok_or(EnvError::NoEpisode)?;
        match client.execute(&mut self.batch).await {
            Ok(reply) => reply.check()?,
            Err(e) => {
                self.client = None;
                return Err(e.into());
            }
        }
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.seed = seed;
        self.population.reset();
        self.active.clear();
        self.lingering.clear();
        self.to_remove.clear();
        self.to_stop.clear();
        // Commands for the last episode's agents must not reach this one's (ids are reused).
        self.queued.clear();
        self.tally = EpisodeMetrics::default();
        self.episode_step = 0;
        let mut points = self
            .spawner
            .draw_reset(self.num_agents, &self.world, &mut self.rng)?;
        self.spawn_order(&mut points);
        for p in points {
            self.spawn_agent(p)?;
        }
        self.running = !self.active.is_empty();
        let mut observations = BTreeMap::new();
        let mut infos = BTreeMap::new();
        let ids = self.agents();
        self.observe(&ids, &mut observations, &mut infos)?;
        Ok((observations, infos))
    }

    /// A new agent at `p`, added to SUMO with the next message. In the parking lot a car is
    /// spawned only where the rules allow (SCENARIOS.md): a car in a space only if nobody
    /// holds that space, a car from outside only if some space is free for it (its
    /// destination). Returns false when the point cannot be used now.
    fn spawn_agent(&mut self, p: SpawnPoint) -> Result<bool, EnvError> {
        let slot = &self.spawner.slots[p.slot];
        let road = slot.road;
        let taken = self.taken_spaces();
        if slot.space.as_ref().is_some_and(|own| taken.contains(own)) {
            return Ok(false);
        }
        let dests = &self.scenario.spawn_roads[road].destinations;
        // Only destinations this lane leads to: a car in a lane without a connection to its
        // next edge is stopped by SUMO at the junction's mouth (lane changing is ours, and
        // off), where the cars behind it ran into it.
        let free: Vec<usize> = slot
            .destinations
            .iter()
            .copied()
            .filter(
                |&d| match self.spawner.space_of_destination(&dests[d].edge) {
                    Some(s) => !taken.contains(s) && slot.space.as_deref() != Some(s),
                    None => true,
                },
            )
            .collect();
        if free.is_empty() {
            // Every destination is a space someone holds: no car comes from here now.
            return Ok(false);
        }
        let dest = free[self.rng.gen_range(0..free.len())];
        let body = self.spawner.body(&p)?;
        let id = self.population.spawn();
        self.tally.record_spawn();
        let spaces = (
            slot.space.clone(),
            self.spawner
                .space_of_destination(&dests[dest].edge)
                .map(str::to_owned),
        );
        let agent = Agent::born(
            id.clone(),
            (road, dest),
            body,
            p,
            spaces,
            self.scenario.toll.as_ref(),
        );
        self.active.insert(id, agent);
        Ok(true)
    }

    /// Parking spaces held now: the destinations of active agents, and the spaces cars were
    /// spawned in while they still stand there (lingering ones included: they stand still).
    fn taken_spaces(&self) -> HashSet<String> {
        let mut taken: HashSet<String> = self
            .active
            .values()
            .filter_map(|a| a.destination_space.clone())
            .collect();
        for a in self.active.values().chain(self.lingering.values()) {
            if let Some(s) = &a.start_space {
                if a.road_id == self.scenario.spawn_roads[a.route.0].edge {
                    taken.insert(s.clone());
                }
            }
        }
        taken
    }

    /// Spawn points in the order they are used: cars in parking spaces first, so a car from
    /// outside is never sent to a space somebody is spawned in at the same moment.
    fn spawn_order(&self, points: &mut [SpawnPoint]) {
        points.sort_by_key(|p| self.spawner.slots[p.slot].space.is_none());
    }

    /// One environment step; see the module docs.
    pub async fn step(
        &mut self,
        actions: &BTreeMap<AgentId, Action>,
    ) -> Result<StepResult, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        for (id, a) in actions {
            if !self.active.contains_key(id) {
                return Err(EnvError::UnknownAgent(id.0.clone()));
            }
            if !a.iter().all(|v| v.is_finite()) {
                return Err(EnvError::config(
                    "action",
                    format!("{id}: {a:?}"),
                    "must be finite",
                ));
            }
        }
        if let Some(id) = self.active.keys().find(|id| !actions.contains_key(*id)) {
            return Err(EnvError::MissingAction(id.clone()));
        }
        let t0 = Instant::now();
        self.build_batch(actions);
        let result = match self.client.as_mut() {
            Some(client) => client.execute(&mut self.batch).await.map(|_| ()),
            None => Err(TraciError::Closed),
        };
        let t1 = Instant::now();
        self.timings.sumo += t1 - t0;
        self.timings.steps += 1;
        match result {
            Ok(()) => {}
            Err(TraciError::InvalidBatch(m)) => return Err(TraciError::InvalidBatch(m).into()),
            Err(e) => {
                tracing::warn!("SUMO lost mid-episode: {e}");
                return Ok(self.simulator_lost(actions));
            }
        }
        self.episode_step += 1;
        let obs_time = self.after_step(actions)?;
        self.timings.observation += obs_time.1;
        self.timings.rest += t1.elapsed().saturating_sub(obs_time.1);
        Ok(obs_time.0)
    }

    /// Queues this step's commands: removals, stops, the newborns' adds, every agent's control.
    fn build_batch(&mut self, actions: &BTreeMap<AgentId, Action>) {
        let b = &mut self.batch;
        b.clear();
        for id in self.to_remove.drain(..) {
            b.vehicle_remove(&id.0, RemoveReason::Vaporized);
        }
        for id in self.to_stop.drain(..) {
            b.vehicle_set_speed(&id.0, 0.0);
            b.vehicle_change_sublane(&id.0, 0.0);
        }
        let type_id = &self.scenario.vehicle.id;
        for (id, agent) in self.active.iter_mut() {
            if let Some(p) = agent.pending.take() {
                let plan = &self.world.routes[agent.route.0][agent.route.1];
                let mut spec = VehicleSpec::on_route(&plan.id);
                spec.type_id = type_id.clone();
                spec.depart_lane = p.lane_index.to_string();
                spec.depart_pos = format!("{:.3}", p.lane_position);
                b.vehicle_add(&id.0, &spec);
                // moveToXY right after add inserts the car now, exactly at the slot.
                b.vehicle_move_to_xy(
                    &id.0,
                    &MoveToXY {
                        edge_id: p.edge.clone(),
                        lane_index: p.lane_index as i32,
                        x: p.front.x,
                        y: p.front.y,
                        angle: p.angle_deg,
                        keep_route: KEEP_ROUTE_EXACT,
                    },
                );
                b.vehicle_set_speed_mode(&id.0, SPEED_MODE_ALL_OFF);
                b.vehicle_set_lane_change_mode(&id.0, LANE_CHANGE_MODE_NONE);
                b.subscribe(Domain::Vehicle, &id.0, &AGENT_VARS);
            }
            let action = actions.get(id).copied().unwrap_or([0.0, 0.0]);
            let bounds = agent.road_bounds(&self.world);
            let cmd = self.control.command(
                action,
                agent.speed,
                agent.body.rect(),
                agent.body.front(),
                bounds,
            );
            agent.last_action = control::clip(action);
            agent.commanded_speed = cmd.speed;
            b.vehicle_set_speed(&id.0, cmd.speed);
            match cmd.exit_to {
                Some(p) => {
                    b.vehicle_move_to_xy(
                        &id.0,
                        &MoveToXY {
                            edge_id: String::new(),
                            lane_index: -1,
                            x: p.x,
                            y: p.y,
                            angle: crate::env::geometry::heading_to_navigational(
                                agent.body.heading(),
                            ),
                            keep_route: KEEP_ROUTE_EXACT,
                        },
                    );
                }
                None if cmd.lateral != 0.0 => {
                    b.vehicle_change_sublane(&id.0, cmd.lateral);
                }
                None => {}
            }
        }
        for command in self.queued.drain(..) {
            let in_sumo =
                |id: &AgentId| self.active.contains_key(id) || self.lingering.contains_key(id);
            match command {
                StepCommand::SetColor { agent, color } if in_sumo(&agent) => {
                    b.vehicle_set_color(&agent.0, color);
                }
                StepCommand::Remove { agent } if in_sumo(&agent) => {
                    b.vehicle_remove(&agent.0, RemoveReason::Vaporized);
                }
                StepCommand::Remove { .. } => {}
                StepCommand::TrackVehicle { view, agent } => match agent {
                    Some(a) if in_sumo(&a) => {
                        b.gui_track_vehicle(&view, &a.0);
                    }
                    Some(_) => {}
                    None => {
                        b.gui_track_vehicle(&view, "");
                    }
                },
                StepCommand::Screenshot {
                    view,
                    path,
                    width,
                    height,
                } => {
                    b.gui_screenshot(&view, &path, width, height);
                }
                StepCommand::SetColor { .. } => {}
            }
        }
        b.simulation_step();
    }

    /// Reads the step's results and computes outcomes, rewards, the population and
    /// observations. Returns the result and the time spent on observations.
    fn after_step(
        &mut self,
        actions: &BTreeMap<AgentId, Action>,
    ) -> Result<(StepResult, Duration), EnvError> {
        let store = match self.client.as_ref() {
            Some(c) => c.subscriptions(),
            None => return Err(EnvError::NoEpisode),
        };
        self.collisions.clear();
        if let Ok(Some(ids)) = store.get(simulation::COLLIDING_IDS, "") {
            self.collisions.extend(ids);
        }
        let dt = self.scenario.step_length;
        for agent in self.active.values_mut().chain(self.lingering.values_mut()) {
            agent.read(store, &self.world, dt);
        }
        // Crashes are body contacts, wherever they happen (MetaDrive's are physical
        // contacts). SUMO's list above stays a second source, but it misses contacts on
        // junctions whose internal lanes are not foes of each other.
        let bodies: Vec<(&AgentId, &OrientedRect)> = self
            .active
            .iter()
            .chain(self.lingering.iter())
            .filter(|(_, a)| a.pending.is_none() && !a.vanished)
            .map(|(id, a)| (id, a.body.rect()))
            .collect();
        for (id, _) in crate::env::geometry::overlapping_pairs(bodies.iter().map(|(_, r)| *r))
            .into_iter()
            .flat_map(|(i, j)| [bodies[i], bodies[j]])
        {
            self.collisions.insert(id.0.clone());
        }
        let mut res = StepResult::default();
        let mut finished: Vec<(AgentId, Outcome)> = Vec::new();
        let step = self.episode_step;
        for (id, agent) in self.active.iter_mut() {
            agent.steps += 1;
            let inside = self.world.in_toll_block(&agent.body.center());
            let toll = agent.toll.as_mut().map(|t| t.update(step, inside));
            let plan = &self.world.routes[agent.route.0][agent.route.1];
            let final_edge = plan.edges.last().map(String::as_str).unwrap_or("");
            let road = agent.road_bounds(&self.world);
            let dest_road = self.world.edges.get(final_edge).map(|e| RoadBounds {
                left: &e.left,
                right: &e.right,
            });
            let remaining = self
                .world
                .lanes
                .get(&agent.lane_id)
                .map_or(f64::INFINITY, |l| l.length - agent.lane_pos);
            let inputs = OutcomeInputs {
                body: &agent.body,
                road,
                off_network: agent.off_network,
                destination: DestinationStatus {
                    on_final_edge: agent.road_id == final_edge,
                    remaining_on_final_lane: remaining,
                    road: dest_road,
                },
                collided: self.collisions.contains(&id.0),
                obstacles: &self.world.obstacles,
                toll,
                episode_step: step,
                agent_steps: agent.steps,
            };
            let outcome = if agent.vanished {
                // SUMO dropped the car. Only the 5 m rule, on its last known state, makes
                // that a success; anywhere else (removed mid-edge, teleported) the
                // simulator lost it.
                Some(if is_success(&self.rules, &inputs) {
                    Outcome::Success
                } else {
                    Outcome::SimulatorLost
                })
            } else {
                detect_outcome(&self.rules, &inputs)
            };
            let r = step_reward(
                &self.reward,
                &RewardInputs {
                    progress: agent.progress,
                    speed: agent.speed,
                    in_toll_block: inside,
                    in_junction: agent.on_internal,
                },
                outcome,
            );
            res.rewards.insert(id.clone(), r);
            res.terminations
                .insert(id.clone(), outcome.is_some_and(|o| !o.is_truncation()));
            res.truncations
                .insert(id.clone(), outcome.is_some_and(Outcome::is_truncation));
            if let Some(o) = outcome {
                finished.push((id.clone(), o));
            }
        }
        for id in self.population.tick() {
            if self.lingering.remove(&id).is_some_and(|a| !a.vanished) {
                self.to_remove.push(id);
            }
        }
        // Observations of everyone who acted, before the finished leave (their final ones).
        let acted: Vec<AgentId> = actions.keys().cloned().collect();
        let mut outcomes = BTreeMap::new();
        for (id, o) in finished {
            self.tally.record_outcome(o);
            let departure = self.population.finish(&id, o)?;
            outcomes.insert(id.clone(), o);
            if let Some(agent) = self.active.remove(&id) {
                match departure {
                    Departure::AfterSteps(_) if !agent.vanished => {
                        self.to_stop.push(id.clone());
                        self.lingering.insert(id.clone(), agent);
                    }
                    _ => {
                        if !agent.vanished {
                            self.to_remove.push(id.clone());
                        }
                        // Kept until the observations below are built.
                        self.lingering.insert(id.clone(), agent);
                    }
                }
            }
        }
        // Respawns into free first slots.
        let quota = self.population.spawn_quota(step);
        if quota > 0 {
            let bodies: Vec<OrientedRect> = self
                .active
                .values()
                .chain(self.lingering.values())
                .map(|a| *a.body.rect())
                .collect();
            let taken = self.taken_spaces();
            let mut points = self.spawner.draw_respawn(
                quota,
                &bodies,
                |s| taken.contains(s),
                &self.world,
                &mut self.rng,
            );
            self.spawn_order(&mut points);
            for p in points {
                self.spawn_agent(p)?;
            }
        }
        let t_obs = Instant::now();
        let mut ids = acted;
        ids.extend(
            self.active
                .keys()
                .filter(|id| !actions.contains_key(*id))
                .cloned(),
        );
        self.observe(&ids, &mut res.observations, &mut res.infos)?;
        let obs_time = t_obs.elapsed();
        for (id, o) in outcomes {
            if let Some(info) = res.infos.get_mut(&id) {
                info.outcome = Some(o);
            }
            // Removed-at-once agents leave the scene now that their final view is built.
            if !self.population.lingering().any(|l| *l == id) {
                self.lingering.remove(&id);
            }
        }
        if self.active.is_empty() {
            self.running = false;
            self.finish_episode_metrics();
        }
        Ok((res, obs_time))
    }

    /// Observations and infos (with neighbours) of `ids` (active or just finished agents).
    fn observe(
        &mut self,
        ids: &[AgentId],
        observations: &mut BTreeMap<AgentId, Observation>,
        infos: &mut BTreeMap<AgentId, AgentInfo>,
    ) -> Result<(), EnvError> {
        // Every car in the scene, for the lidar: active agents first, then lingering ones.
        let rects: Vec<OrientedRect> = self
            .active
            .values()
            .chain(self.lingering.values())
            .map(|a| *a.body.rect())
            .collect();
        let poses: Vec<AgentPose> = self
            .active
            .iter()
            .map(|(id, a)| AgentPose {
                id: id.clone(),
                position: a.body.center(),
                heading: a.body.heading(),
            })
            .collect();
        for id in ids {
            let Some(agent) = self.active.get(id).or_else(|| self.lingering.get(id)) else {
                continue;
            };
            let ego_index = self.active.keys().position(|i| i == id).or_else(|| {
                self.lingering
                    .keys()
                    .position(|i| i == id)
                    .map(|k| self.active.len() + k)
            });
            let centre = agent.body.center();
            let heading = agent.body.heading();
            // The lidar sees vehicles (standing ones included) and fixed obstacles only, as
            // MetaDrive's: road borders would hide crossing traffic behind the line between
            // a road's two directions. Borders reach the agent through the edge distances
            // or the side detector.
            let lidar_scene = LidarScene {
                vehicles: &rects,
                obstacles: &self.world.obstacles,
                boundaries: &[],
            };
            self.lidar.scan_into(
                centre,
                heading,
                &lidar_scene,
                ego_index,
                &mut self.scratch_lidar,
            )?;
            if let Some(d) = &self.side {
                d.scan_into(
                    centre,
                    heading,
                    &self.world.road_edges,
                    &mut self.scratch_side,
                )?;
            }
            if let Some(d) = &self.lane_lines {
                d.scan_into(
                    centre,
                    heading,
                    &self.world.lane_lines,
                    &mut self.scratch_lane,
                )?;
            }
            let plan = &self.world.routes[agent.route.0][agent.route.1];
            let k =
                (agent.route_index + usize::from(agent.on_internal)).min(plan.checkpoints.len());
            let nav_end =
                (k + self.builder.layout().navigation_checkpoints).min(plan.checkpoints.len());
            let ego = agent.ego_state(
                &self.world,
                self.scenario.vehicle.max_speed,
                self.control.max_lateral_speed,
            );
            let toll = agent.toll.as_ref().map(|t| t.flags()).unwrap_or_default();
            // The previous scans come from the agent's last observation: its scan, then its
            // own history less the oldest scan. A newborn's first observation repeats its
            // first scan (it has seen nothing before; "nothing there" would read as cars
            // that appeared).
            let layout = self.builder.layout();
            let history_len = layout.previous_lidar_values();
            let mut previous = std::mem::take(&mut self.scratch_history);
            previous.clear();
            if history_len > 0 {
                let last = &agent.last_observation;
                if last.len() == layout.size() {
                    let (scan, rays) = (layout.lidar_start(), layout.lidar.num_rays);
                    let tail = layout.size() - history_len;
                    previous.extend_from_slice(&last[scan..scan + rays]);
                    previous.extend_from_slice(&last[tail..tail + history_len - rays]);
                } else {
                    while previous.len() < history_len {
                        previous.extend_from_slice(&self.scratch_lidar);
                    }
                }
            }
            self.builder.compose_into(
                &ObservationInputs {
                    ego: &ego,
                    frame: agent.body.frame(),
                    navigation: &plan.checkpoints[k..nav_end],
                    lidar: &self.scratch_lidar,
                    previous_lidar: &previous,
                    side_detector: &self.scratch_side,
                    lane_line_detector: &self.scratch_lane,
                    toll,
                },
                &mut self.scratch_obs,
            )?;
            observations.insert(id.clone(), self.scratch_obs.clone());
            if let Some(a) = self.active.get_mut(id) {
                a.last_observation.clone_from(&self.scratch_obs);
            }
            self.scratch_history = previous;
            let mut info = AgentInfo::default();
            match poses.iter().position(|p| p.id == *id) {
                Some(i) => self.finder.neighbours_of(&poses, i, &mut info.neighbours),
                None => {
                    // An agent that finished in this step: its final view's neighbours are
                    // the live agents around it (team critics bootstrap from them).
                    let mut with_ego = poses.clone();
                    with_ego.push(AgentPose {
                        id: id.clone(),
                        position: centre,
                        heading,
                    });
                    let ego = with_ego.len() - 1;
                    self.finder
                        .neighbours_of(&with_ego, ego, &mut info.neighbours);
                }
            }
            infos.insert(id.clone(), info);
        }
        Ok(())
    }

    /// SUMO died or hung: every live agent is truncated with `SimulatorLost` (last
    /// observation, reward 0); the next reset starts a new SUMO.
    fn simulator_lost(&mut self, actions: &BTreeMap<AgentId, Action>) -> StepResult {
        self.client = None;
        let mut res = StepResult::default();
        for id in actions.keys() {
            let obs = self
                .active
                .get(id)
                .map(|a| a.last_observation.clone())
                .unwrap_or_else(|| vec![0.0; self.builder.size()]);
            res.observations.insert(id.clone(), obs);
            res.rewards.insert(id.clone(), 0.0);
            res.terminations.insert(id.clone(), false);
            res.truncations.insert(id.clone(), true);
            res.infos.insert(
                id.clone(),
                AgentInfo {
                    outcome: Some(Outcome::SimulatorLost),
                    neighbours: Vec::new(),
                },
            );
            self.tally.record_outcome(Outcome::SimulatorLost);
            let _ = self.population.finish(id, Outcome::SimulatorLost);
        }
        self.active.clear();
        self.lingering.clear();
        self.running = false;
        self.finish_episode_metrics();
        res
    }

    fn finish_episode_metrics(&mut self) {
        if self.tally.spawned == 0 {
            return;
        }
        self.last_metrics = Some(EpisodeMetrics {
            seed: self.seed,
            length: self.episode_step as usize,
            ..std::mem::take(&mut self.tally)
        });
    }
}

fn positive(field: &'static str, v: f64) -> Result<f64, EnvError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(EnvError::config(field, v, "must be a positive number"))
    }
}

/// The synchronous environment: one [`SumoCore`] on its own current-thread tokio runtime.
///
/// ```no_run
/// use std::collections::BTreeMap;
/// use traco_sumo::env::api::ParallelEnv;
/// use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};
/// let mut env = SumoEnv::new(SumoEnvConfig::for_net("sumo_nets/tollgate.net.xml")).unwrap();
/// let (obs, _infos) = env.reset(0).unwrap();
/// let actions: BTreeMap<_, _> = obs.keys().map(|id| (id.clone(), [1.0, 0.0])).collect();
/// let step = env.step(&actions).unwrap();
/// ```
pub struct SumoEnv {
    core: SumoCore,
    runtime: tokio::runtime::Runtime,
}

impl std::fmt::Debug for SumoEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.core.fmt(f)
    }
}

impl SumoEnv {
    /// Loads the scenario; SUMO starts at the first reset.
    pub fn new(config: SumoEnvConfig) -> Result<SumoEnv, EnvError> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| EnvError::Io {
                path: "tokio runtime".into(),
                error: e,
            })?;
        Ok(SumoEnv {
            core: SumoCore::new(config)?,
            runtime,
        })
    }

    /// The async core.
    pub fn core(&self) -> &SumoCore {
        &self.core
    }

    /// Metrics of the last finished episode.
    pub fn last_episode_metrics(&self) -> Option<&EpisodeMetrics> {
        self.core.last_episode_metrics()
    }

    /// The pid of the SUMO process, while one runs.
    pub fn sumo_pid(&self) -> Option<u32> {
        self.core.sumo_pid()
    }

    /// See [`SumoCore::set_episode_args`].
    pub fn set_episode_args(&mut self, args: Vec<String>) {
        self.core.set_episode_args(args);
    }

    /// See [`SumoCore::queue_command`].
    pub fn queue_command(&mut self, command: StepCommand) {
        self.core.queue_command(command);
    }

    /// See [`SumoCore::close`].
    pub fn close(&mut self) -> Result<(), EnvError> {
        self.runtime.block_on(self.core.close())
    }
}

impl ParallelEnv for SumoEnv {
    type Error = EnvError;

    fn observation_size(&self) -> usize {
        self.core.observation_size()
    }

    fn reset(&mut self, seed: u64) -> Result<ResetOutput, EnvError> {
        self.runtime.block_on(self.core.reset(seed))
    }

    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, EnvError> {
        self.runtime.block_on(self.core.step(actions))
    }

    fn agents(&self) -> Vec<AgentId> {
        self.core.agents()
    }
}
