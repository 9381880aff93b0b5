//! Every algorithm runs a few training iterations on the synthetic track (variable
//! population, mid-rollout terminations and truncations) with finite diagnostics, moves
//! every parameter group it trains (actor, each critic, coordinator, V_tot, Q_tot, CoPO's
//! LCF mean and spread), and evaluates deterministically; and every algorithm, trained a
//! little longer, beats its initial policy and the best constant action.

mod learning;

use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

/// The parameter groups (see `learning::group_of`) an algorithm's `update()` trains, and
/// those it must leave alone: TraCo-nocaf has no counterfactual advantage, so its Q_tot is
/// not trained.
fn parameter_groups(algo: AlgorithmName) -> (&'static [&'static str], &'static [&'static str]) {
    match algo {
        AlgorithmName::Ippo | AlgorithmName::Mfpo => (&["actor", "critic"], &[]),
        AlgorithmName::Copo => (
            &[
                "actor",
                "critic",
                "critic_nei",
                "critic_global",
                "lcf.mu",
                "lcf.log_sigma",
            ],
            &[],
        ),
        AlgorithmName::Traco => (&["coordinator", "actor", "critic", "v_tot", "q_tot"], &[]),
        AlgorithmName::TracoNocaf => (&["coordinator", "actor", "critic", "v_tot"], &["q_tot"]),
    }
}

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
        let mut trainer = {
            let _guard = learning::TORCH_RNG
                .lock()
                .unwrap_or_else(|e| e.into_inner());
            Trainer::new(SyntheticTrack::new(SyntheticConfig::default()), config).unwrap()
        };
        let before = learning::snapshot(trainer.learner.as_ref());
        let mut seen = 0;
        let rows = trainer.train(3, &mut |_| seen += 1).unwrap();
        // Every parameter group the algorithm trains moved; the one it must not train did not.
        let changed =
            learning::changed_groups(&before, &learning::snapshot(trainer.learner.as_ref()));
        let (trained, untrained) = parameter_groups(algo);
        for group in trained {
            assert_eq!(
                changed.get(*group),
                Some(&true),
                "{algo}: parameter group {group} did not change in 3 updates ({changed:?})"
            );
        }
        for group in untrained {
            assert_eq!(
                changed.get(*group),
                Some(&false),
                "{algo}: parameter group {group} changed ({changed:?})"
            );
        }
        // No group goes unchecked.
        for group in changed.keys() {
            assert!(
                trained.contains(&group.as_str()) || untrained.contains(&group.as_str()),
                "{algo}: parameter group {group} is not checked"
            );
        }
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
        // The team diagnostics exist where the algorithm has the part they measure, and
        // are finite; elsewhere the cells stay empty.
        let finite = |x: Option<f64>| x.is_some_and(f64::is_finite);
        for r in &rows {
            let t = &r.team;
            let expected = match algo {
                AlgorithmName::Traco => [true, true, true, true, true, true],
                AlgorithmName::TracoNocaf => [true, false, false, false, false, false],
                AlgorithmName::Copo => [true, false, false, true, false, false],
                AlgorithmName::Ippo | AlgorithmName::Mfpo => [false; 6],
            };
            let measured = [
                t.team_explained_variance,
                t.q_explained_variance,
                t.team_advantage_scale,
                t.team_advantage_corr,
                t.team_advantage_agreement,
                t.team_q_agreement,
            ];
            // The failure column is TraCo's alone (and empty in a batch without failures).
            if algo != AlgorithmName::Traco {
                assert_eq!(t.team_advantage_at_failures, None, "{algo}");
            }
            for (k, (m, e)) in measured.iter().zip(expected).enumerate() {
                assert_eq!(m.is_some(), e, "{algo}: team column {k} = {m:?}");
                assert!(m.is_none() || finite(*m), "{algo}: team column {k} = {m:?}");
            }
        }
        if algo == AlgorithmName::Traco {
            assert!(
                rows.iter().any(|r| r.team.team_advantage_scale > Some(0.0)),
                "traco: the counterfactual term never moved the advantage"
            );
        }
        let eval = trainer.evaluate(2, 500).unwrap();
        assert_eq!(eval.len(), 2);
        assert!(eval.iter().all(|e| e.spawned > 0 && e.length > 0));
        eprintln!("{algo}: {}", last.csv_line());
    }
}

/// The IPPO test's run (`tests/learn_ippo.rs`) for another algorithm: seed 1, 12 iterations
/// of 1024 agent-steps, hidden [64, 64], lr 1e-3, minibatch 256.
fn improvement_run(algorithm: AlgorithmName) -> learning::Improvement {
    let mut config = LearnConfig {
        algorithm,
        seed: 1,
        ..Default::default()
    };
    config.network.hidden = vec![64, 64];
    config.ppo.learning_rate = 1e-3;
    config.ppo.train_batch = 1024;
    config.ppo.batch_unit = BatchUnit::AgentSteps;
    config.ppo.minibatch = 256;
    learning::train_on_the_track(config, 12)
}

/// The trained deterministic policy clearly beats the initial one (success rate and reward
/// per agent) and the best constant action on the same episodes.
fn assert_improves(algorithm: AlgorithmName) {
    let run = improvement_run(algorithm);
    let (before, after) = (&run.before, &run.after);
    assert!(
        after.success_rate >= before.success_rate + 0.3,
        "{algorithm}: success rate {:.2} -> {:.2}",
        before.success_rate,
        after.success_rate
    );
    assert!(
        after.reward_per_agent > before.reward_per_agent + 2.0,
        "{algorithm}: reward per agent {:.2} -> {:.2}",
        before.reward_per_agent,
        after.reward_per_agent
    );
    let (action, constant) = &run.constant;
    assert!(
        after.success_rate >= constant.success_rate + 0.25,
        "{algorithm}: trained {:.2} vs the constant action {action:?} {:.2}",
        after.success_rate,
        constant.success_rate
    );
}

#[test]
fn mfpo_improves_and_beats_the_best_constant_action() {
    assert_improves(AlgorithmName::Mfpo);
}

#[test]
fn copo_improves_and_beats_the_best_constant_action() {
    assert_improves(AlgorithmName::Copo);
}

#[test]
fn traco_improves_and_beats_the_best_constant_action() {
    assert_improves(AlgorithmName::Traco);
}

#[test]
fn traco_nocaf_improves_and_beats_the_best_constant_action() {
    assert_improves(AlgorithmName::TracoNocaf);
}
