//! Each outcome forced on purpose on real SUMO, plus respawn, a killed SUMO and the lidar
//! against hand-computed geometry.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use traco_sumo::env::api::{Action, AgentId, Outcome, ParallelEnv, StepResult};
use traco_sumo::env::observation::ObservationLayout;
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};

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

#[test]
fn full_throttle_to_the_end_succeeds() {
    let dir = tempfile::tempdir().unwrap();
    let mut env = SumoEnv::new(line_scenario(dir.path(), 1)).unwrap();
    env.reset(1).unwrap();
    let id = env.agents()[0].clone();
    let (o, r, res) = run_until_done(&mut env, &id, |_| [1.0, 0.0], 400);
    assert_eq!(o, Outcome::Success);
    assert_eq!(r, 10.0);
    assert!(res.terminations[&id]);
    assert!(
        !env.agents().contains(&id),
        "a successful agent leaves at once"
    );
    assert_eq!(env.core().num_lingering(), 0);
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

#[test]
fn rushing_through_the_toll_block_is_a_violation() {
    let mut c = SumoEnvConfig::for_net("sumo_nets/tollgate.net.xml");
    c.num_agents = Some(1);
    let mut env = SumoEnv::new(c).unwrap();
    // Straight ahead, a car on a lane that leads into a booth hits it (a crash, as it
    // should); the others pass the block in about 1 s and violate the 3 s rule.
    let mut violations = 0;
    for seed in 0..8 {
        env.reset(seed).unwrap();
        let id = env.agents()[0].clone();
        let (o, r, _) = run_until_done(&mut env, &id, |_| [1.0, 0.0], 400);
        assert!(
            matches!(o, Outcome::TollViolation | Outcome::Crash),
            "seed {seed}: {o:?}"
        );
        assert_eq!(r, -10.0);
        if o == Outcome::TollViolation {
            violations += 1;
            break;
        }
    }
    assert!(violations > 0, "no seed gave a toll violation");
    let m = {
        // The episode is over (one agent, respawn on, but keep stepping until it ends).
        while !env.agents().is_empty() {
            let a = all(&env, |_| [1.0, 0.0]);
            env.step(&a).unwrap();
        }
        env.last_episode_metrics().cloned()
    };
    assert!(m.is_some_and(|m| m.toll_violations >= 1));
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
        let (c_r, c_f) = (rear.body.center(), front.body.center());
        let half_len = 4.515 / 2.0;
        let half_w = 1.852 / 2.0;
        // Road along +x: the forward ray from the rear car's centre meets the front car's
        // rear face when the lateral offset is inside its half width.
        if (c_f.y - c_r.y).abs() >= half_w - 0.05 {
            continue;
        }
        let gap = (c_f.x - half_len) - c_r.x;
        let expected = (gap / range).min(1.0) as f32;
        let a = all(&env, |_| [-1.0, 0.0]);
        let r = env.step(&a).unwrap();
        let got = r.observations[&ids[0]][lidar.start];
        assert!(
            (got - expected).abs() < 1e-3,
            "seed {seed}: ray 0 reads {got}, gap {gap} m / {range} m = {expected}"
        );
        // And the front car's backward ray (ray 36 of 72) sees the rear car's front face.
        let back = r.observations[&ids[1]][lidar.start + 36];
        let gap_back = (c_f.x - half_len) - (c_r.x + half_len) + half_len;
        assert!((back - (gap_back / range).min(1.0) as f32).abs() < 1e-3);
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} seeds put the cars in line");
    let _ = PathBuf::new();
}
