//! Two SUMO instances stepped concurrently, each deterministic.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::{Action, AgentId};
use traco_sumo::env::sumo::SumoEnvConfig;
use traco_sumo::env::vec_env::VecEnv;

fn run() -> Vec<Vec<(BTreeMap<AgentId, Vec<f32>>, BTreeMap<AgentId, f32>)>> {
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
