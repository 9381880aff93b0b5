//! Two SUMO instances stepped concurrently, each deterministic.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::{Action, AgentId};
use traco_sumo::env::sumo::SumoEnvConfig;
use traco_sumo::env::vec_env::VecEnv;

/// Per instance, per step: the observations and rewards.
type Trajectories = Vec<Vec<(BTreeMap<AgentId, Vec<f32>>, BTreeMap<AgentId, f32>)>>;

fn run() -> Trajectories {
    let mut c = SumoEnvConfig::for_net("sumo_nets/intersection.net.xml");
    c.num_agents = Some(8);
    let mut v = VecEnv::new(&c, 2, true).unwrap();
    let resets = v.reset(10).unwrap();
    assert_ne!(resets[0].0, resets[1].0, "instances use different seeds");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut trace = vec![Vec::new(), Vec::new()];
    for _ in 0..40 {
        let actions: Vec<BTreeMap<AgentId, Action>> = v
            .envs()
            .iter()
            .map(|e| {
                e.agents()
                    .into_iter()
                    .map(|id| (id, [rng.gen_range(-1.0..=1.0), rng.gen_range(-1.0..=1.0)]))
                    .collect()
            })
            .collect();
        for (k, s) in v.step(&actions).unwrap().into_iter().enumerate() {
            trace[k].push((s.result.observations, s.result.rewards));
        }
    }
    trace
}

#[test]
fn two_instances_are_each_deterministic() {
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    assert_eq!(a[0].len(), 40);
}

/// Actions that depend only on the instance and its agents (not on the order in which the
/// instances are served), so lock-step and pipelined runs must give the same trajectories.
fn policy(k: usize, ids: Vec<AgentId>, step: usize) -> BTreeMap<AgentId, Action> {
    ids.into_iter()
        .enumerate()
        .map(|(i, id)| {
            let phase = (k * 7 + i * 3 + step) as f32;
            (id, [0.8 * (phase * 0.37).sin(), 0.5 * (phase * 0.21).cos()])
        })
        .collect()
}

type Trace = Vec<Vec<BTreeMap<AgentId, f32>>>;

fn vec_env() -> VecEnv {
    let mut c = SumoEnvConfig::for_net("sumo_nets/intersection.net.xml");
    c.num_agents = Some(8);
    c.horizon = Some(30);
    c.end_at_horizon = true;
    VecEnv::new(&c, 2, true).unwrap()
}

#[test]
fn pipelined_run_gives_the_lockstep_trajectories() {
    let steps = 45; // past the 30-step horizon: auto-resets happen in both schedules
    let mut lock = vec_env();
    lock.reset(4).unwrap();
    let mut a: Trace = vec![Vec::new(), Vec::new()];
    let mut resets_a = 0;
    for step in 0..steps {
        let actions: Vec<_> = lock
            .envs()
            .iter()
            .enumerate()
            .map(|(k, e)| policy(k, e.agents(), step))
            .collect();
        for (k, s) in lock.step(&actions).unwrap().into_iter().enumerate() {
            resets_a += usize::from(s.reset.is_some());
            a[k].push(s.result.rewards);
        }
    }
    let mut pipe = vec_env();
    pipe.reset(4).unwrap();
    let mut b: Trace = vec![Vec::new(), Vec::new()];
    let mut resets_b = 0;
    let done = pipe
        .run_pipelined(steps as u64, |k, env, last| {
            if let Some(s) = last {
                resets_b += usize::from(s.reset.is_some());
                b[k].push(s.result.rewards.clone());
            }
            policy(k, env.agents(), b[k].len())
        })
        .unwrap();
    assert_eq!(done, vec![steps as u64; 2]);
    assert!(resets_a >= 2, "{resets_a} auto-resets");
    assert_eq!(resets_a, resets_b);
    assert_eq!(a, b);
}
