//! Acting and updating see the same inputs: for every algorithm, the PPO ratio
//! pi_new(a) / pi_old(a) is exactly 1 on the first minibatch of every update, since the
//! weights have not moved yet. An input that differs between the step and the update (a
//! held TraCo order issued by an older coordinator or recomputed from another state, a
//! CoPO LCF other than the one the agent acted with, behaviour log-probabilities out of
//! line with their steps) shows as a ratio away from 1.
//!
//! Each update here is a single minibatch (one epoch, a minibatch as large as the batch),
//! so the update's KL diagnostics are those of its first minibatch; the learning rate is
//! not zero, so the weights move between updates and later updates check that acting used
//! the current weights. That holds with `learn.overlap` off (collect, then update); with it
//! on, a batch is collected by the weights from before the previous update, so only the
//! first update sees ratio 1 and every later one sees the lag (the last test).

mod learning;

use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

fn config(algorithm: AlgorithmName) -> LearnConfig {
    let mut c = LearnConfig {
        algorithm,
        seed: 7,
        ..Default::default()
    };
    c.network.hidden = vec![32, 32];
    c.ppo.learning_rate = 3e-3;
    c.ppo.train_batch = 300;
    c.ppo.batch_unit = BatchUnit::AgentSteps;
    // One minibatch per update (a batch of 300 to 300 + one step's agents makes
    // round(n / 300) = 1 slice): the update's diagnostics are its first minibatch's.
    c.ppo.minibatch = 300;
    c.ppo.epochs = 1;
    // Orders held over several steps and across rollout boundaries.
    c.traco.order_interval = 3;
    c.overlap = false;
    c
}

/// Trains `iterations` with `k` envs side by side; asserts every update's first (only)
/// minibatch had ratio 1, and that the weights moved between updates.
fn check(algorithm: AlgorithmName, k: usize, iterations: u64) {
    let envs = (0..k)
        .map(|_| SyntheticTrack::new(SyntheticConfig::default()))
        .collect();
    let mut trainer = {
        let _guard = learning::TORCH_RNG
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        Trainer::with_envs(envs, config(algorithm)).unwrap()
    };
    let before = learning::snapshot(trainer.learner.as_ref());
    let rows = trainer.train(iterations, &mut |_| {}).unwrap();
    let moved = learning::changed_groups(&before, &learning::snapshot(trainer.learner.as_ref()));
    assert_eq!(moved.get("actor"), Some(&true), "{algorithm}: {moved:?}");
    for r in &rows {
        let what = format!("{algorithm}, {k} env(s), update {}", r.iteration);
        // The exact KL between the behaviour Gaussians and the update's has no noise floor
        // (identical inputs give identical means: 0): 1e-10 catches a policy mean off by
        // 1e-5 standard deviations. (r - 1) - ln r, about (ln r)^2 / 2, carries f32
        // rounding noise of ~1e-7 per sample: 1e-8 on the mean still catches |ln r| ~ 1e-4.
        let seen = format!("KL {:e}, approx KL {:e}", r.kl, r.approx_kl);
        assert!(r.kl.abs() < 1e-10, "{what}: {seen} on the first minibatch");
        assert!(
            r.approx_kl.abs() < 1e-8,
            "{what}: {seen} on the first minibatch"
        );
        assert_eq!(r.clip_fraction, 0.0, "{what}");
    }
}

#[test]
fn ippo_and_mfpo_ratio_is_one_on_the_first_minibatch() {
    for algorithm in [AlgorithmName::Ippo, AlgorithmName::Mfpo] {
        check(algorithm, 1, 4);
    }
}

#[test]
fn copo_ratio_is_one_on_the_first_minibatch() {
    check(AlgorithmName::Copo, 1, 4);
    check(AlgorithmName::Copo, 2, 3);
}

#[test]
fn traco_ratio_is_one_on_the_first_minibatch() {
    check(AlgorithmName::Traco, 1, 4);
    check(AlgorithmName::Traco, 2, 3);
}

#[test]
fn traco_nocaf_ratio_is_one_on_the_first_minibatch() {
    check(AlgorithmName::TracoNocaf, 1, 4);
}

/// Overlapped sampling: the first update trains on a batch of the initial weights (ratio
/// 1), each later one on a batch collected while the previous update ran, by the weights
/// from before it, so its first minibatch already differs from the behaviour policy; the
/// rows count only the batches trained on.
#[test]
fn with_overlap_later_updates_train_on_a_batch_one_update_behind() {
    for algorithm in [AlgorithmName::Ippo, AlgorithmName::Traco] {
        let mut c = config(algorithm);
        c.overlap = true;
        let mut trainer = {
            let _guard = learning::TORCH_RNG
                .lock()
                .unwrap_or_else(|e| e.into_inner());
            Trainer::new(SyntheticTrack::new(SyntheticConfig::default()), c).unwrap()
        };
        let rows = trainer.train(4, &mut |_| {}).unwrap();
        assert!(
            rows[0].kl.abs() < 1e-10,
            "{algorithm}: first update KL {:e}",
            rows[0].kl
        );
        for r in &rows[1..] {
            assert!(
                r.kl > 1e-8,
                "{algorithm}, update {}: KL {:e}: the batch was not one update behind",
                r.iteration,
                r.kl
            );
        }
        // Four batches trained on (a fifth is in flight and not counted).
        let trained: u64 = rows.last().unwrap().agent_steps;
        assert!(
            (4 * 300..5 * 300).contains(&trained),
            "{algorithm}: {trained} agent-steps counted"
        );
    }
}
