//! Checkpoints: a round trip gives identical actions and optimiser state; failed writes
//! leave the previous checkpoint intact; a resumed run continues the counters.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::ParallelEnv;
use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::buffer::{AgentState, NeighbourState};
use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{checkpoint, ActMode, AlgorithmName, LearnConfig, LearnError};

fn small_config(algorithm: AlgorithmName) -> LearnConfig {
    let mut c = LearnConfig {
        algorithm,
        seed: 5,
        ..Default::default()
    };
    c.network.hidden = vec![32, 32];
    c.ppo.train_batch = 256;
    c.ppo.batch_unit = BatchUnit::AgentSteps;
    c.ppo.minibatch = 128;
    c.ppo.epochs = 2;
    c
}

fn states(env: &mut SyntheticTrack) -> Vec<(traco_sumo::env::api::AgentId, AgentState)> {
    let (obs, infos) = env.reset(77).unwrap();
    obs.iter()
        .map(|(id, o)| {
            let neighbours = infos[id]
                .neighbours
                .iter()
                .map(|n| NeighbourState {
                    id: n.id.clone(),
                    obs: obs[&n.id].clone(),
                    relative_position: n.relative_position,
                    distance: n.distance,
                    last_action: [0.1, -0.1],
                })
                .collect();
            (
                id.clone(),
                AgentState {
                    obs: o.clone(),
                    neighbours,
                },
            )
        })
        .collect()
}

#[test]
fn checkpoint_round_trip_gives_identical_actions_for_every_algorithm() {
    let dir = tempfile::tempdir().unwrap();
    for algo in AlgorithmName::ALL {
        let env = SyntheticTrack::new(SyntheticConfig::default());
        let mut trainer = Trainer::new(env, small_config(algo)).unwrap();
        trainer.train(1, &mut |_| {}).unwrap();
        let path = dir.path().join(format!("{algo}.ckpt"));
        trainer.save_checkpoint(&path).unwrap();

        let mut resumed =
            Trainer::resume(SyntheticTrack::new(SyntheticConfig::default()), &path).unwrap();
        assert_eq!(resumed.iteration(), 1);
        assert_eq!(
            resumed.checkpoint_meta(),
            trainer.checkpoint_meta(),
            "{algo}: meta"
        );

        let mut env = SyntheticTrack::new(SyntheticConfig::default());
        let s = states(&mut env);
        let views: Vec<_> = s.iter().map(|(id, st)| (id, st)).collect();
        // Per-agent memory (held orders, LCFs) belongs to the episodes in progress, which a
        // resume abandons: compare the policies from a fresh episode.
        trainer.learner.episode_reset();
        for mode in [ActMode::Deterministic, ActMode::Sample] {
            let a = trainer
                .learner
                .act(&views, mode, &mut ChaCha8Rng::seed_from_u64(9))
                .unwrap();
            let b = resumed
                .learner
                .act(&views, mode, &mut ChaCha8Rng::seed_from_u64(9))
                .unwrap();
            assert_eq!(a, b, "{algo} {mode:?}: actions differ after the round trip");
            trainer.learner.episode_reset();
            resumed.learner.episode_reset();
        }
        // Weights and Adam moments are identical, tensor by tensor.
        let original: BTreeMap<String, tch::Tensor> = checkpoint::load(&path)
            .unwrap()
            .tensors
            .into_iter()
            .collect();
        let resaved = dir.path().join("again.ckpt");
        resumed.save_checkpoint(&resaved).unwrap();
        let again = checkpoint::load(&resaved).unwrap().tensors;
        assert_eq!(original.len(), again.len());
        for (name, t) in &original {
            assert!(t.equal(&again[name]), "{algo}: tensor {name} changed");
        }
        assert!(original
            .keys()
            .any(|k| k.starts_with("opt.main.") && k.ends_with(".m")));
        assert!(original.keys().any(|k| k.starts_with("var.actor.")));
    }
}

#[test]
fn failed_writes_leave_the_previous_checkpoint_intact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let mut trainer = Trainer::new(
        SyntheticTrack::new(SyntheticConfig::default()),
        small_config(AlgorithmName::Ippo),
    )
    .unwrap();
    trainer.save_checkpoint(&path).unwrap();
    let before = std::fs::read(&path).unwrap();

    // The temporary file cannot be created (a folder stands in its place).
    std::fs::create_dir(dir.path().join(".run.ckpt.tmp")).unwrap();
    trainer.train(1, &mut |_| {}).unwrap();
    let err = trainer.save_checkpoint(&path).unwrap_err();
    assert!(matches!(err, LearnError::CheckpointWrite { .. }), "{err}");
    assert!(err.to_string().contains("intact"), "{err}");
    assert_eq!(
        std::fs::read(&path).unwrap(),
        before,
        "previous checkpoint changed"
    );

    // An unwritable (missing) folder.
    let err = trainer
        .save_checkpoint(&dir.path().join("no/such/dir/x.ckpt"))
        .unwrap_err();
    assert!(matches!(err, LearnError::CheckpointWrite { .. }));

    // A corrupt file is a clear read error, not a panic.
    let bad = dir.path().join("bad.ckpt");
    std::fs::write(&bad, &before[..before.len() / 2]).unwrap();
    assert!(matches!(
        checkpoint::load(&bad),
        Err(LearnError::CheckpointRead { .. })
    ));
    std::fs::write(&bad, b"hello").unwrap();
    assert!(matches!(
        checkpoint::load(&bad),
        Err(LearnError::CheckpointRead { .. })
    ));
}
