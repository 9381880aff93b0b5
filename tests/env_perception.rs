//! What an agent perceives and what counts as a crash or a road exit, on the real
//! intersection and parking nets: the lidar sees crossing and oncoming traffic (no road
//! border hides it), two cars that meet inside the junction crash (a body contact, though
//! SUMO's junction has no foe links there), and a car that follows its lane never leaves
//! the road, U-turns included.

use std::collections::BTreeMap;
use std::path::Path;

use traco_sumo::env::api::{Action, AgentId, Outcome, ParallelEnv};
use traco_sumo::env::geometry::wrap_angle;
use traco_sumo::env::observation::ObservationLayout;
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};

const NET: &str = "sumo_nets/intersection.net.xml";
/// The agents' vType (sumo_nets/*.add.xml).
const CAR_LENGTH: f64 = 4.515;
const CAR_WIDTH: f64 = 1.852;
/// Lane position of a front bumper 10 m before the junction mouth (arms are 60 m long).
const BEFORE_MOUTH: f64 = 50.0;

/// The intersection with two agents: one spawned on each of `roads`, each going to its
/// destination (`(spawn edge, destination edge)`).
fn two_agents(dir: &Path, roads: [(&str, &str); 2]) -> SumoEnv {
    let mut text = String::from("scenario = \"intersection\"\nagents = 2\nhorizon = 600\n");
    for (edge, dest) in roads {
        text.push_str(&format!(
            "\n[[spawn]]\nedge = \"{edge}\"\ndestinations = [\"{dest}\"]\n"
        ));
    }
    let cfg = dir.join("two.toml");
    std::fs::write(&cfg, text).unwrap();
    let mut c = SumoEnvConfig::for_net(NET);
    c.scenario_config = Some(cfg);
    c.respawn = false;
    SumoEnv::new(c).unwrap()
}

/// What each agent does: stop with its front bumper at a lane position, or hold a speed.
#[derive(Debug, Clone, Copy)]
enum Drive {
    StopAt(f64),
    Hold(f64),
}

fn actions(env: &SumoEnv, plan: &BTreeMap<AgentId, Drive>) -> BTreeMap<AgentId, Action> {
    let gauge = env.core().driver_gauge();
    env.agents()
        .into_iter()
        .map(|id| {
            let a = env.core().agent(&id).unwrap();
            let target = match plan.get(&id).copied().unwrap_or(Drive::Hold(0.0)) {
                Drive::Hold(v) => v,
                Drive::StopAt(pos) => {
                    let left = (pos - a.lane_pos).max(0.0);
                    (2.0 * 1.5 * left).sqrt().min(6.0)
                }
            };
            (id, [gauge.action_from(a.speed, target), 0.0])
        })
        .collect()
}

/// The two agents of a fresh episode, by spawn edge, if they spawned on different roads in
/// the same lane index and before `BEFORE_MOUTH - 5`.
fn placed(env: &SumoEnv, first: &str, second: &str) -> Option<(AgentId, AgentId)> {
    let ids = env.agents();
    let on = |edge: &str| {
        ids.iter()
            .find(|id| env.core().agent(id).unwrap().road_id == edge)
            .cloned()
    };
    let (a, b) = (on(first)?, on(second)?);
    let (x, y) = (env.core().agent(&a).unwrap(), env.core().agent(&b).unwrap());
    (x.lane_index == y.lane_index
        && x.lane_pos < BEFORE_MOUTH - 5.0
        && y.lane_pos < BEFORE_MOUTH - 5.0)
        .then_some((a, b))
}

/// Drives agent `a` to a standstill with its front at lane position `pos_a`, `b` at `pos_b`.
fn stop_both(env: &mut SumoEnv, a: &AgentId, pos_a: f64, b: &AgentId, pos_b: f64) {
    let plan: BTreeMap<AgentId, Drive> = [
        (a.clone(), Drive::StopAt(pos_a)),
        (b.clone(), Drive::StopAt(pos_b)),
    ]
    .into();
    for _ in 0..400 {
        let r = env.step(&actions(env, &plan)).unwrap();
        assert!(r.infos.values().all(|i| i.outcome.is_none()), "{r:?}");
        let still = |id: &AgentId, pos: f64| {
            let x = env.core().agent(id).unwrap();
            x.speed < 0.01 && (x.lane_pos - pos).abs() < 0.5
        };
        if still(a, pos_a) && still(b, pos_b) {
            return;
        }
    }
    panic!("the agents did not stop at {pos_a} and {pos_b}");
}

/// Centre of a car from SUMO's raw values: its front-bumper position and navigational angle
/// (TraCI), and the vType length.
fn centre_of(env: &SumoEnv, id: &AgentId) -> (f64, f64) {
    let front = env.core().agent(id).unwrap().body.front();
    let h = env.core().agent(id).unwrap().body.heading();
    (
        front.x - h.cos() * CAR_LENGTH / 2.0,
        front.y - h.sin() * CAR_LENGTH / 2.0,
    )
}

/// The ego's lidar ray pointing at `other`'s centre, and the distance between the centres.
fn ray_towards(env: &SumoEnv, ego: &AgentId, other: &AgentId) -> (usize, f64) {
    let layout = ObservationLayout::for_scenario(env.core().scenario().kind);
    let (ex, ey) = centre_of(env, ego);
    let (ox, oy) = centre_of(env, other);
    let heading = env.core().agent(ego).unwrap().body.heading();
    let bearing = wrap_angle((oy - ey).atan2(ox - ex) - heading);
    let step = std::f64::consts::TAU / layout.lidar.num_rays as f64;
    let ray =
        (bearing.rem_euclid(std::f64::consts::TAU) / step).round() as usize % layout.lidar.num_rays;
    (ray, ((ox - ex).powi(2) + (oy - ey).powi(2)).sqrt())
}

/// Asserts that `obs`'s lidar ray `ray` reads a hit between the far body's near face and
/// its centre, `centres` metres away.
fn assert_seen(env: &SumoEnv, obs: &[f32], ray: usize, centres: f64, what: &str) {
    let layout = ObservationLayout::for_scenario(env.core().scenario().kind);
    let lidar = layout
        .sections()
        .into_iter()
        .find(|s| s.name == "lidar")
        .unwrap()
        .range;
    let range = layout.lidar.range;
    let got = obs[lidar.start + ray] as f64 * range;
    let reach = (CAR_LENGTH.powi(2) + CAR_WIDTH.powi(2)).sqrt() / 2.0;
    assert!(
        got <= centres + 1e-6 && got >= centres - reach - 1e-6,
        "{what}: ray {ray} reads {got:.2} m, the centres are {centres:.2} m apart"
    );
}

#[test]
fn the_lidar_sees_a_car_standing_on_a_crossing_arm() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = two_agents(dir.path(), [("e_in", "w_out"), ("s_in", "n_out")]);
    for seed in 0..80 {
        env.reset(seed).unwrap();
        let Some((ego, other)) = placed(&env, "e_in", "s_in") else {
            continue;
        };
        // The inner lanes put the two cars within the lidar's 40 m; outer lanes do not.
        if env.core().agent(&ego).unwrap().lane_index != 1 {
            continue;
        }
        // The ego 10 m before its mouth, the crossing car 5 m before its own: their bodies
        // are 35-38 m apart. (With both 10 m out they are 39-41 m apart, at the edge of
        // the lidar's 40 m.)
        stop_both(&mut env, &ego, BEFORE_MOUTH, &other, BEFORE_MOUTH + 5.0);
        let r = env.step(&actions(&env, &BTreeMap::new())).unwrap();
        let (ray, centres) = ray_towards(&env, &ego, &other);
        assert!(centres > 35.0 && centres < 39.0, "{centres}");
        assert_seen(&env, &r.observations[&ego], ray, centres, "crossing car");
        return;
    }
    panic!("no seed put both cars on the inner lanes of the east and south arms");
}

#[test]
fn the_lidar_sees_oncoming_traffic_across_the_centre_line() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = two_agents(dir.path(), [("e_in", "w_out"), ("w_in", "e_out")]);
    for seed in 0..80 {
        env.reset(seed).unwrap();
        let Some((ego, other)) = placed(&env, "e_in", "w_in") else {
            continue;
        };
        let plan: BTreeMap<AgentId, Drive> = [
            (ego.clone(), Drive::StopAt(BEFORE_MOUTH)),
            (other.clone(), Drive::Hold(6.0)),
        ]
        .into();
        for _ in 0..600 {
            let r = env.step(&actions(&env, &plan)).unwrap();
            assert!(r.infos.values().all(|i| i.outcome.is_none()), "{r:?}");
            let o = env.core().agent(&other).unwrap();
            // The oncoming car on the other direction of the ego's own road, level with it
            // or a little past it.
            if o.road_id == "e_out" && o.body.center().x > 15.0 {
                let (ray, centres) = ray_towards(&env, &ego, &other);
                assert!(centres < 30.0, "{centres}");
                assert_seen(&env, &r.observations[&ego], ray, centres, "oncoming car");
                return;
            }
        }
        panic!("seed {seed}: the oncoming car never reached e_out");
    }
    panic!("no seed put the cars on the east and west arms");
}

/// Two cars released at the same moment from the same distance to their crossing point
/// meet inside the junction: their bodies touch there, and both crash in that step.
#[test]
fn cars_that_meet_inside_the_junction_crash() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = two_agents(dir.path(), [("e_in", "w_out"), ("n_in", "s_out")]);
    for seed in 0..80 {
        env.reset(seed).unwrap();
        let Some((a, b)) = placed(&env, "e_in", "n_in") else {
            continue;
        };
        // Stop each where its front is 24 m from the point where the two paths cross (the
        // arms are not symmetric for a crossing, traffic keeps right), then release both at
        // once with the same speed profile: they reach it together. e_in runs westwards
        // from x = 77, n_in southwards from y = 77 (60 m lanes); the paths cross at the
        // x of the northern car's lane and the y of the eastern car's lane.
        const TO_CROSSING: f64 = 24.0;
        let x_b = env.core().agent(&b).unwrap().body.center().x;
        let y_a = env.core().agent(&a).unwrap().body.center().y;
        stop_both(
            &mut env,
            &a,
            77.0 - x_b - TO_CROSSING,
            &b,
            77.0 - y_a - TO_CROSSING,
        );
        let plan: BTreeMap<AgentId, Drive> =
            [(a.clone(), Drive::Hold(5.0)), (b.clone(), Drive::Hold(5.0))].into();
        for _ in 0..200 {
            let before: Vec<String> = [&a, &b]
                .iter()
                .map(|id| env.core().agent(id).unwrap().road_id.clone())
                .collect();
            let r = env.step(&actions(&env, &plan)).unwrap();
            let outcome = |id: &AgentId| r.infos.get(id).and_then(|i| i.outcome);
            if outcome(&a).is_some() || outcome(&b).is_some() {
                assert_eq!(outcome(&a), Some(Outcome::Crash), "{r:?}");
                assert_eq!(outcome(&b), Some(Outcome::Crash), "{r:?}");
                assert!(
                    before.iter().all(|road| road.starts_with(':')),
                    "the crash happened inside the junction: {before:?}"
                );
                return;
            }
        }
        panic!("seed {seed}: the cars drove through each other");
    }
    panic!("no seed put the cars on the east and north arms in the same lane");
}

/// A car that holds a speed and never steers follows SUMO's path through every turn, the
/// U-turns included, and is never out of road: a full episode on the intersection and on
/// the parking lot.
#[test]
fn following_the_lane_is_never_out_of_road() {
    for (net, speed) in [(NET, 4.0), ("sumo_nets/parking.net.xml", 3.0)] {
        let mut env = SumoEnv::new(SumoEnvConfig::for_net(net)).unwrap();
        let gauge = env.core().driver_gauge();
        let (mut obs, _) = env.reset(1_000_000).unwrap();
        let mut outcomes: std::collections::HashMap<Outcome, usize> = Default::default();
        let mut turns = 0;
        while env.core().is_running() {
            let acts: BTreeMap<AgentId, Action> = env
                .agents()
                .into_iter()
                .map(|id| {
                    let a = [gauge.action_towards(&obs[&id], speed), 0.0];
                    (id, a)
                })
                .collect();
            for id in acts.keys() {
                let a = env.core().agent(id).unwrap();
                if a.on_internal {
                    turns += 1;
                }
            }
            let r = env.step(&acts).unwrap();
            for info in r.infos.values() {
                if let Some(o) = info.outcome {
                    *outcomes.entry(o).or_default() += 1;
                }
            }
            obs = r.observations;
        }
        assert_eq!(
            outcomes.get(&Outcome::OutOfRoad),
            None,
            "{net}: {outcomes:?}"
        );
        assert!(
            outcomes.get(&Outcome::Success).copied().unwrap_or(0) > 5,
            "{net}: {outcomes:?}"
        );
        assert!(
            turns > 100,
            "{net}: only {turns} agent-steps inside junctions"
        );
    }
}

/// Every agent starts in a lane that leads to its destination, at reset and at respawn: a
/// car in the other lane would be stopped by SUMO at the junction's mouth (no connection,
/// lane changing off), and the cars behind it ran into it.
#[test]
fn agents_start_in_a_lane_that_leads_to_their_destination() {
    let scenario = traco_sumo::scenario::Scenario::load(Path::new(NET), None).unwrap();
    let mut env = SumoEnv::new(SumoEnvConfig::for_net(NET)).unwrap();
    let mut checked = std::collections::HashSet::new();
    let (mut wrong, mut right) = (0, 0);
    for seed in [1_000_000, 1_000_001] {
        env.reset(seed).unwrap();
        // 200 steps at full throttle: the reset's agents and the first respawns.
        for _ in 0..200 {
            for id in env.agents() {
                if !checked.insert((seed, id.clone())) {
                    continue;
                }
                let a = env.core().agent(&id).unwrap();
                let road = &scenario.spawn_roads[a.route.0];
                let edges = &road.destinations[a.route.1].route.edges;
                if scenario
                    .network
                    .lane_follows_route(edges, a.lane_index as u32)
                {
                    right += 1;
                } else {
                    wrong += 1;
                }
            }
            if !env.core().is_running() {
                break;
            }
            let full_throttle: BTreeMap<AgentId, Action> = env
                .agents()
                .into_iter()
                .map(|id| (id, [1.0, 0.0]))
                .collect();
            env.step(&full_throttle).unwrap();
        }
    }
    assert!(right > 60, "only {right} agents checked");
    assert_eq!(
        wrong,
        0,
        "{wrong} of {} agents in a lane that does not lead to their destination",
        wrong + right
    );
}

/// `lidar_frames = 3`: the observation carries the current scan and the two previous steps'
/// (newest first) at its end; a newborn's history repeats its first scan.
#[test]
fn lidar_frames_stack_the_previous_scans() {
    let mut c = SumoEnvConfig::for_net(NET);
    c.lidar_frames = 3;
    let mut env = SumoEnv::new(c).unwrap();
    let layout = ObservationLayout::for_scenario(traco_sumo::scenario::ScenarioKind::Intersection)
        .with_lidar_frames(3);
    assert_eq!(env.observation_size(), 91 + 2 * 72);
    assert_eq!(layout.size(), env.observation_size());
    let (start, rays) = (layout.lidar_start(), 72);
    let scan = |o: &[f32], k: usize| -> Vec<f32> {
        if k == 0 {
            o[start..start + rays].to_vec()
        } else {
            o[91 + (k - 1) * rays..91 + k * rays].to_vec()
        }
    };
    let (mut last, _) = env.reset(5).unwrap();
    for o in last.values() {
        assert_eq!(scan(o, 1), scan(o, 0));
        assert_eq!(scan(o, 2), scan(o, 0));
    }
    let mut changed = 0;
    let mut compared = 0;
    for _ in 0..20 {
        let plan: BTreeMap<AgentId, Drive> = env
            .agents()
            .into_iter()
            .map(|id| (id, Drive::Hold(6.0)))
            .collect();
        let step = env.step(&actions(&env, &plan)).unwrap();
        for (id, o) in &step.observations {
            let Some(before) = last.get(id) else {
                // Born in this step: its history is its first scan.
                assert_eq!(scan(o, 1), scan(o, 0), "{id:?}");
                continue;
            };
            assert_eq!(scan(o, 1), scan(before, 0), "{id:?}");
            assert_eq!(scan(o, 2), scan(before, 1), "{id:?}");
            compared += 1;
            changed += usize::from(scan(o, 0) != scan(before, 0));
        }
        last = step.observations;
    }
    // The cars move, so the scans change from step to step (else the test compares nothing).
    assert!(
        compared > 100 && changed > compared / 4,
        "{changed} of {compared}"
    );

    let mut c = SumoEnvConfig::for_net(NET);
    c.lidar_frames = 0;
    let err = SumoEnv::new(c).unwrap_err().to_string();
    assert!(err.contains("lidar_frames"), "{err}");
}
