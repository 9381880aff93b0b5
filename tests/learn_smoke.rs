//! Every algorithm runs a few training iterations on the synthetic track (variable
//! population, mid-rollout terminations and truncations) with finite diagnostics, and
//! evaluates deterministically.

use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

#[test]
fn every_algorithm_trains_a_few_iterations() {
    for algo in AlgorithmName::ALL {
        let mut config = LearnConfig {
            algorithm: algo,
            seed: 3,
            ..Default::default()
        };
        config.network.hidden = vec![32, 32];
        config.ppo.train_batch = 256;
        config.ppo.batch_unit = BatchUnit::AgentSteps;
        config.ppo.minibatch = 128;
        config.ppo.epochs = 2;
        config.traco.order_interval = 2;
        let mut trainer =
            Trainer::new(SyntheticTrack::new(SyntheticConfig::default()), config).unwrap();
        let mut seen = 0;
        let rows = trainer.train(3, &mut |_| seen += 1).unwrap();
        assert_eq!(seen, 3);
        let last = rows.last().unwrap();
        assert!(last.agent_steps >= 3 * 256, "{algo}: {last:?}");
        for r in &rows {
            for (name, v) in [
                ("policy_loss", r.policy_loss),
                ("value_loss", r.value_loss),
                ("approx_kl", r.approx_kl),
                ("aux_loss", r.aux_loss),
                ("entropy", r.entropy),
            ] {
                assert!(v.is_finite(), "{algo}: {name} = {v}");
            }
            assert!(r.value_loss > 0.0, "{algo}: critic untrained");
        }
        match algo {
            AlgorithmName::Traco | AlgorithmName::Copo => {
                assert!(
                    rows.iter().all(|r| r.aux_loss != 0.0),
                    "{algo}: aux loss not computed"
                )
            }
            AlgorithmName::TracoNocaf | AlgorithmName::Ippo | AlgorithmName::Mfpo => {
                assert!(rows.iter().all(|r| r.aux_loss == 0.0), "{algo}")
            }
        }
        let eval = trainer.evaluate(2, 500).unwrap();
        assert_eq!(eval.len(), 2);
        assert!(eval.iter().all(|e| e.spawned > 0 && e.length > 0));
        eprintln!("{algo}: {}", last.csv_line());
    }
}
