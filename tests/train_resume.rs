//! Resume semantics: a run checkpointed after N iterations and resumed for N more gives the
//! same rows and weights as a run of 2N iterations that abandons its episodes at N (which
//! is what a resume does: a simulator's mid-episode state cannot be saved), for one env and
//! for K envs side by side; with overlapped sampling (`learn.overlap`, the batch in flight
//! is dropped at N by both) and without.

use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::metrics::ProgressRow;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

fn config(algorithm: AlgorithmName) -> LearnConfig {
    let mut c = LearnConfig {
        algorithm,
        seed: 11,
        ..Default::default()
    };
    c.network.hidden = vec![16, 16];
    c.ppo.train_batch = 128;
    c.ppo.batch_unit = BatchUnit::AgentSteps;
    c.ppo.minibatch = 64;
    c.ppo.epochs = 2;
    c
}

fn envs(k: usize) -> Vec<SyntheticTrack> {
    (0..k)
        .map(|_| SyntheticTrack::new(SyntheticConfig::default()))
        .collect()
}

/// Rows without the wall-clock column.
fn strip(rows: &[ProgressRow]) -> Vec<ProgressRow> {
    rows.iter()
        .cloned()
        .map(|mut r| {
            r.steps_per_second = 0.0;
            r
        })
        .collect()
}

fn weights(t: &Trainer<SyntheticTrack>) -> Vec<(String, Vec<f32>)> {
    let mut v: Vec<(String, Vec<f32>)> = t
        .learner
        .model()
        .vs
        .variables()
        .into_iter()
        .map(|(n, t)| {
            let flat = t.flatten(0, -1);
            (n, Vec::<f32>::from(&flat))
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

/// Network initialisation draws from libtorch's process-global RNG (seeded when a learner
/// is built), so trainers built on parallel test threads would race: serialise them.
static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn check(algorithm: AlgorithmName, k: usize) {
    for overlap in [false, true] {
        check_mode(algorithm, k, overlap);
    }
}

fn check_mode(algorithm: AlgorithmName, k: usize, overlap: bool) {
    const N: u64 = 3;
    let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("last.ckpt");
    let config = |algorithm| LearnConfig {
        overlap,
        ..config(algorithm)
    };

    let mut straight = Trainer::with_envs(envs(k), config(algorithm)).unwrap();
    let mut rows_a = straight.train(N, &mut |_| {}).unwrap();
    straight.abandon_episodes();
    rows_a.extend(straight.train(N, &mut |_| {}).unwrap());

    let mut first = Trainer::with_envs(envs(k), config(algorithm)).unwrap();
    let mut rows_b = first.train(N, &mut |_| {}).unwrap();
    first.save_checkpoint(&ckpt).unwrap();
    drop(first);
    let mut resumed = Trainer::resume_with_envs(envs(k), &ckpt).unwrap();
    assert_eq!(resumed.iteration(), N);
    rows_b.extend(resumed.train(N, &mut |_| {}).unwrap());

    assert_eq!(rows_b.len() as u64, 2 * N);
    assert_eq!(rows_b.last().unwrap().iteration, 2 * N);
    assert_eq!(
        strip(&rows_a),
        strip(&rows_b),
        "{algorithm}, {k} env(s), overlap {overlap}: rows"
    );
    assert_eq!(
        weights(&straight),
        weights(&resumed),
        "{algorithm}, {k} env(s), overlap {overlap}: weights"
    );
    assert_eq!(straight.checkpoint_meta(), resumed.checkpoint_meta());
}

#[test]
fn resume_matches_an_uninterrupted_run_for_every_algorithm() {
    for algorithm in AlgorithmName::ALL {
        check(algorithm, 1);
    }
}

#[test]
fn resume_matches_with_several_envs() {
    check(AlgorithmName::Traco, 3);
    check(AlgorithmName::Copo, 2);
}

#[test]
fn resume_refuses_another_env_count() {
    let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("last.ckpt");
    let mut t = Trainer::with_envs(envs(2), config(AlgorithmName::Ippo)).unwrap();
    t.train(1, &mut |_| {}).unwrap();
    t.save_checkpoint(&ckpt).unwrap();
    let err = Trainer::resume_with_envs(envs(1), &ckpt).err().unwrap();
    assert!(err.to_string().contains("2 environment(s)"), "{err}");
}

#[test]
fn several_envs_share_the_batch_and_count_all_steps() {
    let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("last.ckpt");
    let mut one = Trainer::with_envs(envs(1), config(AlgorithmName::Ippo)).unwrap();
    let mut three = Trainer::with_envs(envs(3), config(AlgorithmName::Ippo)).unwrap();
    let r1 = one.iterate().unwrap();
    let r3 = three.iterate().unwrap();
    assert!(r1.agent_steps >= 128 && r3.agent_steps >= 128);
    assert_eq!(three.env_count(), 3);
    // Each env took its own share, ceil(128 / 3) = 43 agent-steps in whole env steps (at
    // most one step's 6 agents more), in an episode of its own; the checkpoint keeps the
    // counters per env, and they add up to the row's totals.
    let per_env = three.checkpoint_meta().env_counters;
    assert_eq!(per_env.len(), 3);
    for (k, c) in per_env.iter().enumerate() {
        assert!(
            (43..43 + 6).contains(&c.agent_steps),
            "env {k}: {} agent-steps",
            c.agent_steps
        );
        assert!(c.env_steps >= 43 / 6, "env {k}: {c:?}");
        assert_eq!(c.episodes_started, 1, "env {k}: {c:?}");
    }
    let sum = |f: fn(&traco_sumo::learn::collector::CollectorCounters) -> u64| {
        per_env.iter().map(f).sum::<u64>()
    };
    assert_eq!(sum(|c| c.agent_steps), r3.agent_steps);
    assert_eq!(sum(|c| c.env_steps), r3.env_steps);
    three.save_checkpoint(&ckpt).unwrap();
    let saved = traco_sumo::learn::checkpoint::load(&ckpt).unwrap().meta;
    assert_eq!(
        saved.env_counters, per_env,
        "the file holds the per-env counters"
    );
    // A resume gives each env its own counters back, and each goes on from them.
    drop(three);
    let mut resumed = Trainer::resume_with_envs(envs(3), &ckpt).unwrap();
    assert_eq!(resumed.checkpoint_meta().env_counters, per_env);
    resumed.iterate().unwrap();
    for (k, (after, before)) in resumed
        .checkpoint_meta()
        .env_counters
        .iter()
        .zip(&per_env)
        .enumerate()
    {
        assert!(after.agent_steps >= before.agent_steps + 43, "env {k}");
        // The resume abandoned the episode in progress: a new one started.
        assert_eq!(
            after.episodes_started,
            before.episodes_started + 1,
            "env {k}"
        );
    }
    let t = resumed.timings();
    assert_eq!(t.iterations, 1);
    assert!(t.sampling.as_nanos() > 0 && t.updating.as_nanos() > 0);
}
