//! Each outcome forced on purpose on real SUMO, plus respawn, a killed SUMO and the lidar
//! against hand-computed geometry.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use traco_sumo::env::api::{Action, AgentId, Outcome, ParallelEnv, StepResult};
use traco_sumo::env::metrics::EpisodeMetrics;
use traco_sumo::env::observation::ObservationLayout;
use traco_sumo::env::sumo::{StepCommand, SumoEnv, SumoEnvConfig};

/// A straight 200 m two-way road along +x with one 3.5 m lane per direction, and a
/// scenario config spawning `agents` agents on the eastbound lane, going to its end.
fn line_scenario(dir: &Path, agents: usize) -> SumoEnvConfig {
    let net = dir.join("line.net.xml");
    let status = std::process::Command::new("netgenerate")
        .args(["--grid", "--grid.x-number", "2", "--grid.y-number", "1"])
        .args([
            "--grid.x-length",
            "200",
            "-L",
            "1",
            "--default.lanewidth",
            "3.5",
        ])
        .args(["--no-turnarounds", "true", "-o"])
        .arg(&net)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let cfg = dir.join("line.toml");
    std::fs::write(
        &cfg,
        format!("scenario = \"generic\"\nagents = {agents}\n\n[[spawn]]\nedge = \"A0B0\"\ndestinations = [\"A0B0\"]\n"),
    )
    .unwrap();
    let mut c = SumoEnvConfig::for_net(net);
    c.scenario_config = Some(cfg);
    c
}

fn all(env: &SumoEnv, f: impl Fn(&AgentId) -> Action) -> BTreeMap<AgentId, Action> {
    env.agents().iter().map(|id| (id.clone(), f(id))).collect()
}

/// Steps with `policy` until `id` finishes; returns its outcome, last reward and the result.
fn run_until_done(
    env: &mut SumoEnv,
    id: &AgentId,
    policy: impl Fn(&AgentId) -> Action,
    max_steps: usize,
) -> (Outcome, f32, StepResult) {
    for _ in 0..max_steps {
        let actions = all(env, &policy);
        let r = env.step(&actions).unwrap();
        if let Some(o) = r.infos.get(id).and_then(|i| i.outcome) {
            return (o, r.rewards[id], r);
        }
    }
    panic!("{id} did not finish in {max_steps} steps");
}

fn ids_by_x(env: &SumoEnv) -> Vec<AgentId> {
    let mut ids = env.agents();
    ids.sort_by(|a, b| {
        let x = |id: &AgentId| env.core().agent(id).unwrap().body.center().x;
        x(a).total_cmp(&x(b))
    });
    ids
}

#[test]
fn rear_car_at_full_throttle_crashes_into_the_front_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = SumoEnv::new(line_scenario(dir.path(), 2)).unwrap();
    env.reset(5).unwrap();
    let ids = ids_by_x(&env);
    let (rear, front) = (ids[0].clone(), ids[1].clone());
    let f = front.clone();
    let (o, r, res) = run_until_done(
        &mut env,
        &rear,
        move |id| if *id == f { [-1.0, 0.0] } else { [1.0, 0.0] },
        400,
    );
    assert_eq!(o, Outcome::Crash);
    assert_eq!(r, -10.0);
    assert!(res.terminations[&rear] && !res.truncations[&rear]);
    // SUMO lists both parties of a collision.
    assert_eq!(res.infos[&front].outcome, Some(Outcome::Crash));
    assert_eq!(
        env.core().num_lingering(),
        2,
        "crashed cars stand for 25 steps"
    );
}

/// `reward.crash_penalty` (`[env.reward]` in a run config) replaces the reference's 10.
#[test]
fn the_crash_penalty_is_configurable() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = line_scenario(dir.path(), 2);
    config.reward.crash_penalty = Some(30.0);
    let mut env = SumoEnv::new(config).unwrap();
    env.reset(5).unwrap();
    let ids = ids_by_x(&env);
    let (rear, front) = (ids[0].clone(), ids[1].clone());
    let (o, r, _) = run_until_done(
        &mut env,
        &rear,
        move |id| {
            if *id == front {
                [-1.0, 0.0]
            } else {
                [1.0, 0.0]
            }
        },
        400,
    );
    assert_eq!((o, r), (Outcome::Crash, -30.0));
    // A negative penalty would be a reward: refused before any SUMO starts.
    let mut config = line_scenario(dir.path(), 2);
    config.reward.crash_penalty = Some(-1.0);
    let err = SumoEnv::new(config).unwrap_err().to_string();
    assert!(err.contains("reward.crash_penalty"), "{err}");
}

/// Metres from the agent's front bumper to the end of its lane, from SUMO's own report of
/// its lane and lane position (the raw TraCI values) and the net's lane length.
fn remaining_on_lane(env: &SumoEnv, id: &AgentId) -> f64 {
    let agent = env.core().agent(id).unwrap();
    let lane = &env.core().world().lanes[&agent.lane_id];
    lane.length - agent.lane_pos
}

#[test]
fn full_throttle_to_the_end_succeeds() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = SumoEnv::new(line_scenario(dir.path(), 1)).unwrap();
    env.reset(1).unwrap();
    let id = env.agents()[0].clone();
    let dt = env.core().scenario().step_length;
    let top_speed = env.core().scenario().vehicle.max_speed;
    // The 5 m rule itself: the success comes in the step the front bumper passes 5 m
    // before the end of the final lane, while SUMO still drives the car; not later, when
    // SUMO makes the car arrive and drops it at the lane's end.
    let mut before = f64::NAN;
    let mut outcome = None;
    for _ in 0..400 {
        before = remaining_on_lane(&env, &id);
        let r = env.step(&all(&env, |_| [1.0, 0.0])).unwrap();
        if let Some(o) = r.infos[&id].outcome {
            outcome = Some((o, r.rewards[&id], r.terminations[&id]));
            break;
        }
    }
    let (o, r, terminated) = outcome.expect("the agent finished");
    assert_eq!(o, Outcome::Success);
    assert_eq!(r, 10.0);
    assert!(terminated);
    assert!(
        before > 5.0 && before <= 5.0 + top_speed * dt + 1e-6,
        "{before:.3} m before the end of the lane one step before the success"
    );
    assert!(
        !env.agents().contains(&id),
        "a successful agent leaves at once"
    );
    assert_eq!(env.core().num_lingering(), 0);
}

/// A car SUMO drops mid-edge (here by `vehicle.remove`, as SUMO drops a car it loses) is
/// lost by the simulator, not a success, although it vanished on its final edge.
#[test]
fn a_car_removed_mid_edge_is_lost_not_a_success() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = line_scenario(dir.path(), 1);
    c.respawn = false;
    let mut env = SumoEnv::new(c).unwrap();
    env.reset(1).unwrap();
    let id = env.agents()[0].clone();
    for _ in 0..20 {
        let r = env.step(&all(&env, |_| [1.0, 0.0])).unwrap();
        assert_eq!(r.infos[&id].outcome, None);
    }
    let agent = env.core().agent(&id).unwrap();
    let final_edge = agent.road_id.clone();
    assert!(
        remaining_on_lane(&env, &id) > 50.0,
        "mid-edge: {:.1} m to go",
        remaining_on_lane(&env, &id)
    );
    env.queue_command(StepCommand::Remove { agent: id.clone() });
    let r = env.step(&all(&env, |_| [1.0, 0.0])).unwrap();
    assert!(env.core().agent(&id).is_none_or(|a| a.vanished));
    assert_eq!(
        r.infos[&id].outcome,
        Some(Outcome::SimulatorLost),
        "a car removed on its final edge {final_edge}"
    );
    assert!(r.truncations[&id] && !r.terminations[&id]);
    // No success reward (the dense part of the step's reward stays).
    assert!(r.rewards[&id] < 10.0, "reward {}", r.rewards[&id]);
    let m = env.last_episode_metrics().expect("the only agent is gone");
    assert_eq!((m.successes, m.truncated), (0, 1));
}

#[test]
fn steering_right_leaves_the_road() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = SumoEnv::new(line_scenario(dir.path(), 1)).unwrap();
    env.reset(2).unwrap();
    let id = env.agents()[0].clone();
    let (o, r, _) = run_until_done(&mut env, &id, |_| [0.3, -1.0], 300);
    assert_eq!(o, Outcome::OutOfRoad);
    assert_eq!(r, -10.0);
}

/// A scripted tollgate driver for one agent. It works in the frame of the toll block the
/// agent drives towards (`s` along the direction of travel from the block's centre, `lat`
/// to its left), steers onto the centre line of the open toll lane in line with its approach
/// road, and holds `cruise` m/s, or `crawl` m/s from `CRAWL_LEAD` metres before the block
/// until it has left it.
struct TollDrive {
    centre: (f64, f64),
    forward: (f64, f64),
    half_length: f64,
    toll_edge: String,
    /// Lateral offset of the open lane's centre line.
    target_lat: f64,
    cruise: f64,
    crawl: Option<f64>,
    control: SumoEnvConfig,
    dt: f64,
}

/// Metres before the block where the crawl starts: braking from `cruise` to `crawl` at the
/// default 4.5 m/s² takes under 7 m, so the whole block is crossed at the crawl speed.
const CRAWL_LEAD: f64 = 12.0;

impl TollDrive {
    /// The drive for `id` just after a reset.
    fn new(env: &SumoEnv, id: &AgentId, control: &SumoEnvConfig, cruise: f64) -> TollDrive {
        let scenario = env.core().scenario();
        let agent = env.core().agent(id).unwrap();
        let heading = agent.body.heading();
        let toll = scenario
            .toll
            .as_ref()
            .expect("the tollgate has a toll zone");
        // The block of the agent's direction: its heading points the way the agent drives.
        let k = (0..toll.areas.len())
            .find(|&k| (toll.areas[k].heading - heading).cos() > 0.9)
            .expect("a toll block in the agent's direction");
        let area = &toll.areas[k];
        let mut drive = TollDrive {
            centre: (area.centre.x, area.centre.y),
            forward: (area.heading.cos(), area.heading.sin()),
            half_length: area.length / 2.0,
            toll_edge: toll.edges[k].clone(),
            target_lat: 0.0,
            cruise,
            crawl: None,
            control: control.clone(),
            dt: scenario.step_length,
        };
        let spawn_edge = &scenario.spawn_roads[agent.route.0].edge;
        let approach = scenario.network.edge(spawn_edge).unwrap();
        let mid = |l: &traco_sumo::scenario::net::Lane| {
            let p = l.shape[l.shape.len() / 2];
            drive.frame(p.x, p.y).1
        };
        let road_lat = approach.lanes.iter().map(mid).sum::<f64>() / approach.lanes.len() as f64;
        let edge = scenario.network.edge(&drive.toll_edge).unwrap();
        let open: Vec<f64> = edge
            .lanes
            .iter()
            .filter(|l| l.allows_cars())
            .map(mid)
            .collect();
        assert!(
            open.len() < edge.lanes.len(),
            "booths close some of the toll lanes"
        );
        // The open lane nearest the approach road's middle: reachable without leaving
        // the (narrower) approach road.
        drive.target_lat = open
            .into_iter()
            .min_by(|a, b| (a - road_lat).abs().total_cmp(&(b - road_lat).abs()))
            .unwrap();
        drive
    }

    /// (along, left) coordinates of a point in the block's frame.
    fn frame(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.centre.0, y - self.centre.1);
        let (fx, fy) = self.forward;
        (dx * fx + dy * fy, -dx * fy + dy * fx)
    }

    /// Metres the agent's centre is right of the open lane's centre line (+) or left (-).
    fn lat_error(&self, agent: &traco_sumo::env::sumo::agent::Agent) -> f64 {
        let c = agent.body.center();
        self.target_lat - self.frame(c.x, c.y).1
    }

    fn action(&self, agent: &traco_sumo::env::sumo::agent::Agent) -> Action {
        let c = agent.body.center();
        let s = self.frame(c.x, c.y).0;
        let lat_error = self.lat_error(agent);
        let before_block = s < -self.half_length;
        let speed = if before_block && lat_error.abs() > ALIGNED {
            // SUMO moves a car sideways far slower than it drives (see ALIGN_SPEED): roll
            // slowly until it is on the open lane, so it never reaches a booth off-centre.
            ALIGN_SPEED.min(self.cruise)
        } else {
            match self.crawl {
                Some(v) if s > -self.half_length - CRAWL_LEAD && s <= self.half_length => v,
                _ => self.cruise,
            }
        };
        // Inverses of the env's action scaling (src/env/sumo/control.rs): the largest
        // action that does not overshoot the wanted speed or lateral offset.
        let dv = speed - agent.speed;
        let lon = if dv >= 0.0 {
            dv / (self.control.max_acceleration * self.dt)
        } else {
            dv / (self.control.max_deceleration * self.dt)
        };
        // Sideways at most STEER_RATIO of the forward speed: SUMO turns the car along its
        // motion, and a steeper move swings the rear out across a lane border or a booth.
        let lateral_speed =
            (lat_error / self.dt).clamp(-STEER_RATIO * agent.speed, STEER_RATIO * agent.speed);
        let steer = lateral_speed / self.control.max_lateral_speed;
        [lon.clamp(-1.0, 1.0) as f32, steer.clamp(-1.0, 1.0) as f32]
    }
}

/// Lateral distance from the open lane's centre line that counts as on it, m: the booths
/// leave 0.82 m on either side of a centred car (3.5 m lane, 1.852 m car).
const ALIGNED: f64 = 0.15;
/// Speed while still moving onto the open lane, m/s: with [`STEER_RATIO`] the car moves
/// 0.8 m/s sideways, so a 3.5 m lane change takes under 5 s, under 20 m: about the room
/// between the approach road's last spawn slots and the block (the tests check that the car
/// only ever drove on open toll lanes).
const ALIGN_SPEED: f64 = 4.0;
/// Largest sideways speed as a share of the forward speed (a heading of about 11 degrees).
const STEER_RATIO: f64 = 0.2;

/// One tollgate agent, no respawn: the episode is that agent's drive.
fn lone_tollgate_agent() -> (SumoEnv, SumoEnvConfig) {
    let mut c = SumoEnvConfig::for_net("sumo_nets/tollgate.net.xml");
    c.num_agents = Some(1);
    c.respawn = false;
    (SumoEnv::new(c.clone()).unwrap(), c)
}

/// What a scripted drive saw: outcome, final reward, steps the centre was in the toll block
/// (by the env's tracker) and the lanes driven inside the block.
struct TollRun {
    outcome: Outcome,
    reward: f32,
    steps_inside: u32,
    block_lanes: BTreeSet<String>,
}

fn drive_through_the_toll(env: &mut SumoEnv, drive: &TollDrive, id: &AgentId) -> TollRun {
    let mut block_lanes = BTreeSet::new();
    let mut steps_inside = 0;
    for _ in 0..1000 {
        let a = all(env, |i| drive.action(env.core().agent(i).unwrap()));
        let r = env.step(&a).unwrap();
        // The state SUMO reported this step; a successful car is gone at once, so the
        // tracker's count is kept from the steps before.
        if let Some(agent) = env.core().agent(id) {
            if agent.road_id == drive.toll_edge {
                block_lanes.insert(agent.lane_id.clone());
            }
            steps_inside = agent.toll.as_ref().unwrap().steps_inside();
        }
        if let Some(outcome) = r.infos[id].outcome {
            return TollRun {
                outcome,
                reward: r.rewards[id],
                steps_inside,
                block_lanes,
            };
        }
    }
    panic!("{id} did not finish in 1000 steps");
}

/// Steps on with the drive until the episode is over (the failed car lingers first).
fn finish_episode(env: &mut SumoEnv, drive: &TollDrive) -> EpisodeMetrics {
    while !env.agents().is_empty() {
        let a = all(env, |i| drive.action(env.core().agent(i).unwrap()));
        env.step(&a).unwrap();
    }
    env.last_episode_metrics()
        .cloned()
        .expect("the episode ended")
}

/// True when every lane driven in the block is open to cars (no booth on it): the drive's
/// only possible fault is then its speed.
fn only_open_lanes(env: &SumoEnv, run: &TollRun) -> bool {
    let net = &env.core().scenario().network;
    !run.block_lanes.is_empty()
        && run
            .block_lanes
            .iter()
            .all(|lane| net.lane(lane).is_some_and(|l| l.allows_cars()))
}

/// The drive used open toll lanes only, and its episode counted `(spawned, successes,
/// toll violations)` once it was over.
fn check_lanes_and_episode(
    env: &mut SumoEnv,
    drive: &TollDrive,
    run: &TollRun,
    seed: u64,
    counts: (usize, usize, usize),
) {
    assert!(
        only_open_lanes(env, run),
        "seed {seed}: {:?}",
        run.block_lanes
    );
    let m = finish_episode(env, drive);
    assert_eq!(
        (m.spawned, m.successes, m.toll_violations),
        counts,
        "seed {seed}"
    );
}

/// Seeds whose spawns cover both directions and at least one lane change (both checked).
const TOLL_SEEDS: std::ops::Range<u64> = 0..4;

#[test]
fn rushing_through_an_open_toll_lane_is_a_violation() {
    let (mut env, control) = lone_tollgate_agent();
    let min_stay = env.core().scenario().toll.as_ref().unwrap().min_stay_steps;
    let top_speed = env.core().scenario().vehicle.max_speed;
    let mut blocks = BTreeSet::new();
    let mut widest_move: f64 = 0.0;
    for seed in TOLL_SEEDS {
        env.reset(seed).unwrap();
        let id = env.agents()[0].clone();
        // Full throttle (up to the car's top speed) once on the open lane's centre line.
        let drive = TollDrive::new(&env, &id, &control, top_speed);
        blocks.insert(drive.toll_edge.clone());
        widest_move = widest_move.max(drive.lat_error(env.core().agent(&id).unwrap()).abs());
        let run = drive_through_the_toll(&mut env, &drive, &id);
        assert_eq!(
            run.outcome,
            Outcome::TollViolation,
            "seed {seed}: {} steps in the block on {:?}",
            run.steps_inside,
            run.block_lanes
        );
        assert_eq!(run.reward, -10.0, "seed {seed}");
        assert!(
            run.steps_inside >= 1 && run.steps_inside < min_stay,
            "seed {seed}: {} steps inside",
            run.steps_inside
        );
        check_lanes_and_episode(&mut env, &drive, &run, seed, (1, 0, 1));
    }
    assert_eq!(blocks.len(), 2, "both directions driven: {blocks:?}");
    // Some car started a lane away from the open lane: the steering was needed and worked.
    assert!(widest_move > 2.0, "largest lateral move {widest_move:.2} m");
}

#[test]
fn crawling_through_the_toll_block_is_no_violation() {
    let (mut env, control) = lone_tollgate_agent();
    let toll = env.core().scenario().toll.clone().unwrap();
    for seed in TOLL_SEEDS {
        env.reset(seed).unwrap();
        let id = env.agents()[0].clone();
        let mut drive = TollDrive::new(&env, &id, &control, 8.0);
        // Under the toll speed limit: 10 m at 2 m/s is 50 steps, over the 30 required.
        drive.crawl = Some(2.0);
        assert!(drive.crawl.unwrap() < toll.speed_limit);
        let run = drive_through_the_toll(&mut env, &drive, &id);
        assert_eq!(
            run.outcome,
            Outcome::Success,
            "seed {seed}: {} steps in the block on {:?}",
            run.steps_inside,
            run.block_lanes
        );
        assert_eq!(run.reward, 10.0, "seed {seed}");
        assert!(
            run.steps_inside >= toll.min_stay_steps,
            "seed {seed}: only {} steps inside",
            run.steps_inside
        );
        check_lanes_and_episode(&mut env, &drive, &run, seed, (1, 1, 0));
    }
}

#[test]
fn respawn_keeps_the_population() {
    let mut c = SumoEnvConfig::for_net("sumo_nets/tollgate.net.xml");
    c.num_agents = Some(12);
    let mut env = SumoEnv::new(c).unwrap();
    env.reset(3).unwrap();
    let mut newborns = 0;
    for step in 0..150 {
        // Everyone veers hard: many leave the road, and the population refills.
        let a = all(&env, |id| {
            let k = id.0.trim_start_matches("agent").parse::<u32>().unwrap_or(0);
            [1.0, if (k + step) % 2 == 0 { 1.0 } else { -1.0 }]
        });
        let acted: Vec<AgentId> = a.keys().cloned().collect();
        let r = env.step(&a).unwrap();
        newborns += r
            .observations
            .keys()
            .filter(|id| !acted.contains(id))
            .count();
        let live = env.agents().len() + env.core().num_lingering();
        assert!(live <= 12, "step {step}: {live} agents in the scene");
    }
    assert!(newborns > 0, "nobody respawned");
    assert!(env.agents().len() + env.core().num_lingering() >= 6);
}

#[test]
fn a_killed_sumo_truncates_the_episode_and_reset_recovers() {
    let mut c = SumoEnvConfig::for_net("sumo_nets/intersection.net.xml");
    c.num_agents = Some(5);
    c.traci_timeout_s = 5.0;
    let mut env = SumoEnv::new(c).unwrap();
    env.reset(0).unwrap();
    for _ in 0..5 {
        let a = all(&env, |_| [0.5, 0.0]);
        env.step(&a).unwrap();
    }
    let pid = env.sumo_pid().expect("SUMO runs");
    let killed = std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let a = all(&env, |_| [0.5, 0.0]);
    let r = env.step(&a).unwrap();
    for id in a.keys() {
        assert!(r.truncations[id] && !r.terminations[id]);
        assert_eq!(r.infos[id].outcome, Some(Outcome::SimulatorLost));
        assert_eq!(r.rewards[id], 0.0);
    }
    assert!(env.agents().is_empty());
    assert!(env.last_episode_metrics().is_some_and(|m| m.truncated == 5));
    // The next reset starts a new SUMO.
    let (obs, _) = env.reset(0).unwrap();
    assert_eq!(obs.len(), 5);
    assert_ne!(env.sumo_pid(), Some(pid));
    let a = all(&env, |_| [0.5, 0.0]);
    let r = env.step(&a).unwrap();
    assert!(r
        .infos
        .values()
        .all(|i| i.outcome != Some(Outcome::SimulatorLost)));
}

#[test]
fn forward_lidar_ray_reads_the_gap_to_the_car_ahead() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = SumoEnv::new(line_scenario(dir.path(), 2)).unwrap();
    let layout = ObservationLayout::for_scenario(env.core().scenario().kind);
    let lidar = layout
        .sections()
        .into_iter()
        .find(|s| s.name == "lidar")
        .unwrap()
        .range;
    let range = layout.lidar.range;
    let mut checked = 0;
    for seed in 0..20u64 {
        let (obs, _) = env.reset(seed).unwrap();
        // Two steps standing still, so the reading comes from SUMO's reported positions.
        for _ in 0..2 {
            let a = all(&env, |_| [-1.0, 0.0]);
            let r = env.step(&a).unwrap();
            assert_eq!(r.observations.len(), 2);
        }
        let _ = obs;
        let ids = ids_by_x(&env);
        let rear = env.core().agent(&ids[0]).unwrap();
        let front = env.core().agent(&ids[1]).unwrap();
        // The expected gaps come from SUMO's raw report (lane, position of the front
        // bumper along the lane, lateral offset) and the vType's size, not from the bodies
        // the env rebuilt and the lidar scans. One straight lane along +x: lane positions
        // are x distances, lateral offsets are y distances.
        assert_eq!(rear.lane_id, front.lane_id);
        let vtype = &env.core().scenario().vehicle;
        let (length, half_w) = (vtype.length, vtype.width / 2.0);
        if (front.pos_lat - rear.pos_lat).abs() >= half_w - 0.05 {
            continue;
        }
        // Ray 0 leaves the rear car's centre (half a length behind its front bumper) and
        // meets the front car's rear face (a length behind its front bumper).
        let gap = (front.lane_pos - length) - (rear.lane_pos - length / 2.0);
        let expected = (gap / range).min(1.0) as f32;
        // And the front car's backward ray (ray 36 of 72) from its centre meets the rear
        // car's front bumper.
        let gap_back = (front.lane_pos - length / 2.0) - rear.lane_pos;
        let a = all(&env, |_| [-1.0, 0.0]);
        let r = env.step(&a).unwrap();
        let got = r.observations[&ids[0]][lidar.start];
        assert!(
            (got - expected).abs() < 1e-3,
            "seed {seed}: ray 0 reads {got}, gap {gap} m / {range} m = {expected}"
        );
        let back = r.observations[&ids[1]][lidar.start + 36];
        assert!(
            (back - (gap_back / range).min(1.0) as f32).abs() < 1e-3,
            "seed {seed}: ray 36 reads {back}, gap {gap_back} m"
        );
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} seeds put the cars in line");
    let _ = PathBuf::new();
}

/// A full lateral action moves the car `max_lateral_speed x dt` sideways in every step (the
/// spec's control), not less: SUMO's own lateral limits of the vType must not act. With
/// SUMO's defaults (lcAccelLat 1 m/s^2) the car moved 0.04 m per step instead of 0.1 m.
///
/// On the bottleneck's 4-lane entry road, away from its outer lanes: a sideways move turns
/// the car (SUMO reports the heading of its motion), so near a road border the swinging
/// rear would leave the road.
#[test]
fn a_full_lateral_action_moves_the_car_its_whole_step_sideways() {
    let mut c = SumoEnvConfig::for_net("sumo_nets/bottleneck.net.xml");
    c.num_agents = Some(1);
    let per_step = c.max_lateral_speed * 0.1;
    let mut env = SumoEnv::new(c).unwrap();
    let mut checked = 0;
    for seed in 0..8 {
        env.reset(seed).unwrap();
        let id = env.agents()[0].clone();
        let lane = env.core().agent(&id).unwrap().lane_index;
        if !(1..=2).contains(&lane) {
            continue; // an outer lane
        }
        for _ in 0..15 {
            env.step(&all(&env, |_| [1.0, 0.0])).unwrap();
        }
        let pos_lat = |env: &SumoEnv| env.core().agent(&id).unwrap().pos_lat;
        for direction in [1.0f32, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0] {
            let before = pos_lat(&env);
            let r = env.step(&all(&env, |_| [0.0, direction])).unwrap();
            assert!(
                r.infos[&id].outcome.is_none(),
                "seed {seed}: {:?}",
                r.infos[&id].outcome
            );
            let moved = pos_lat(&env) - before;
            let want = f64::from(direction) * per_step;
            assert!(
                (moved - want).abs() < 0.01,
                "seed {seed}, lateral action {direction}: moved {moved:.4} m, expected {want:.4} m"
            );
        }
        checked += 1;
    }
    assert!(
        checked >= 2,
        "only {checked} seed(s) spawned on a middle lane"
    );
}

/// After the horizon the agents on the road drive on until they finish (the reference's
/// episode end), or until their own step limit; `end_at_horizon` truncates them at the
/// horizon instead. One car on the 200 m line at a gentle throttle needs about 145 steps.
#[test]
fn agents_drive_on_past_the_horizon_unless_end_at_horizon() {
    let dir = tempfile::tempdir().unwrap();
    let finish = |end_at_horizon: bool, max_agent_steps: u64| {
        let mut c = line_scenario(dir.path(), 1);
        // 60 steps: the episode's cap (5 horizons) lies past the car's 145 steps.
        c.horizon = Some(60);
        c.end_at_horizon = end_at_horizon;
        c.max_agent_steps = max_agent_steps;
        let mut env = SumoEnv::new(c).unwrap();
        env.reset(1).unwrap();
        let id = env.agents()[0].clone();
        let (outcome, _, r) = run_until_done(&mut env, &id, |_| [0.3, 0.0], 2000);
        let steps = env.core().episode_step();
        // Respawns stop at the horizon: nobody replaces the finished car.
        assert!(
            r.observations.keys().all(|k| *k == id),
            "{:?}",
            r.observations.keys()
        );
        assert!(env.agents().is_empty());
        let m = env.last_episode_metrics().unwrap().clone();
        (outcome, steps, m)
    };
    let (o, steps, m) = finish(false, 1000);
    assert_eq!(o, Outcome::Success);
    assert!(steps > 100, "succeeded at step {steps}");
    assert_eq!((m.spawned, m.successes, m.truncated), (1, 1, 0));
    let (o, steps, m) = finish(true, 1000);
    assert_eq!((o, steps), (Outcome::Horizon, 60));
    assert_eq!((m.spawned, m.successes, m.truncated), (1, 0, 1));
    // The agent's own limit still truncates it past the horizon.
    let (o, steps, _) = finish(false, 100);
    assert_eq!((o, steps), (Outcome::Horizon, 100));
}

/// `reward.junction_standstill_penalty`: a lone car that stops inside the intersection's
/// junction is charged it for every step it stands there, and not before it is inside.
#[test]
fn standing_inside_the_junction_costs_the_standstill_penalty() {
    let mut c = SumoEnvConfig::for_net("sumo_nets/intersection.net.xml");
    c.num_agents = Some(1);
    c.respawn = false;
    c.reward.junction_standstill_penalty = Some(1.0);
    let mut env = SumoEnv::new(c).unwrap();
    env.reset(3).unwrap();
    let id = env.agents()[0].clone();
    let (mut standing_inside, mut outside) = (0, 0);
    for _ in 0..600 {
        let agent = env.core().agent(&id).unwrap();
        let (inside, speed) = (agent.on_internal, agent.speed);
        // About 3 m/s on the approach, full brake once inside the junction.
        let throttle = if inside {
            -1.0
        } else {
            (3.0 - speed).clamp(-1.0, 1.0)
        };
        let r = env.step(&all(&env, |_| [throttle as f32, 0.0])).unwrap();
        assert!(
            r.infos[&id].outcome.is_none(),
            "the car finished: {:?}",
            r.infos[&id]
        );
        let agent = env.core().agent(&id).unwrap();
        if agent.on_internal && agent.speed < 0.5 {
            // progress + 0.1 x speed / 22.2 - 1: below -0.9 at under 0.5 m/s.
            assert!(
                r.rewards[&id] < -0.9,
                "reward {} at {} m/s",
                r.rewards[&id],
                agent.speed
            );
            standing_inside += 1;
            if standing_inside == 20 {
                break;
            }
        } else {
            assert!(
                r.rewards[&id] >= 0.0,
                "reward {} outside or moving",
                r.rewards[&id]
            );
            outside += 1;
        }
    }
    assert_eq!(
        standing_inside, 20,
        "the car never stood inside the junction"
    );
    assert!(outside > 10, "the car started inside the junction");
}
