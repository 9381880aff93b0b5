//! IPPO learns on the synthetic track: the deterministic policy after a short seeded run
//! clearly beats the initial policy (success rate and reward per agent).
//!
//! Seeded run: `cargo test --test learn_ippo` (seed 1, 12 iterations of 1024 agent-steps).

use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::metrics::MetricsSummary;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

#[test]
fn ippo_improves_over_its_initial_policy() {
    let mut config = LearnConfig {
        algorithm: AlgorithmName::Ippo,
        seed: 1,
        ..Default::default()
    };
    config.network.hidden = vec![64, 64];
    config.ppo.learning_rate = 1e-3;
    config.ppo.minibatch = 256;
    let mut trainer =
        Trainer::new(SyntheticTrack::new(SyntheticConfig::default()), config).unwrap();
    let before = MetricsSummary::of(&trainer.evaluate(10, 1000).unwrap());
    let mut rows = Vec::new();
    trainer.train(12, &mut |r| rows.push(r.clone())).unwrap();
    let after = MetricsSummary::of(&trainer.evaluate(10, 1000).unwrap());
    for r in &rows {
        eprintln!("{}", r.csv_line());
    }
    eprintln!("before {before:?}\nafter  {after:?}");
    assert!(rows
        .iter()
        .all(|r| r.approx_kl.is_finite() && r.value_loss.is_finite()));
    assert!(
        after.success_rate >= before.success_rate + 0.3,
        "success rate {:.2} -> {:.2}",
        before.success_rate,
        after.success_rate
    );
    assert!(after.reward_per_agent > before.reward_per_agent + 2.0);
}
