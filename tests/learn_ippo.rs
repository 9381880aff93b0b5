//! IPPO learns on the synthetic track: the deterministic policy after a short seeded run
//! clearly beats the initial policy (success rate and reward per agent) and the best
//! constant action (the track's crosswinds blow both ways, so only a policy that reads its
//! observation brings most agents home).
//!
//! Seeded run: `cargo test --test learn_ippo -- --nocapture` (seed 1, 12 iterations of 1024
//! agent-steps, hidden [64, 64], lr 1e-3, minibatch 256).

mod learning;

use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

#[test]
fn ippo_beats_its_initial_policy_and_the_best_constant_action() {
    let mut config = LearnConfig {
        algorithm: AlgorithmName::Ippo,
        seed: 1,
        ..Default::default()
    };
    config.network.hidden = vec![64, 64];
    config.ppo.learning_rate = 1e-3;
    config.ppo.train_batch = 1024;
    config.ppo.batch_unit = BatchUnit::AgentSteps;
    config.ppo.minibatch = 256;
    let run = learning::train_on_the_track(config, 12);
    let (before, after) = (&run.before, &run.after);
    assert!(
        after.success_rate >= before.success_rate + 0.3,
        "success rate {:.2} -> {:.2}",
        before.success_rate,
        after.success_rate
    );
    assert!(after.reward_per_agent > before.reward_per_agent + 2.0);
    let (action, constant) = &run.constant;
    assert!(
        after.success_rate >= constant.success_rate + 0.25,
        "trained {:.2} vs the constant action {action:?} {:.2}",
        after.success_rate,
        constant.success_rate
    );
}
