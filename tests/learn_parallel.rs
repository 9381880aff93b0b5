//! K envs side by side (`learn::parallel`): an env that fails on its worker thread stops the
//! iteration with that env's error (no hang, no panic), and the trainer stays usable for a
//! clean error report; K side-by-side runs are reproducible.

use std::collections::BTreeMap;

use traco_sumo::env::api::{Action, AgentId, ParallelEnv, ResetOutput, StepResult};
use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticError, SyntheticTrack};
use traco_sumo::learn::config::BatchUnit;
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{AlgorithmName, LearnConfig};

#[derive(Debug, thiserror::Error)]
enum FlakyError {
    #[error("the simulator of env {0} broke at its step {1}")]
    Broke(usize, u64),
    #[error(transparent)]
    Inner(#[from] SyntheticError),
}

/// The synthetic track, failing at step `fail_at` (never with `None`).
struct Flaky {
    inner: SyntheticTrack,
    index: usize,
    steps: u64,
    fail_at: Option<u64>,
}

impl Flaky {
    fn new(index: usize, fail_at: Option<u64>) -> Self {
        Self {
            inner: SyntheticTrack::new(SyntheticConfig::default()),
            index,
            steps: 0,
            fail_at,
        }
    }
}

impl ParallelEnv for Flaky {
    type Error = FlakyError;

    fn observation_size(&self) -> usize {
        self.inner.observation_size()
    }

    fn reset(&mut self, seed: u64) -> Result<ResetOutput, FlakyError> {
        Ok(self.inner.reset(seed)?)
    }

    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, FlakyError> {
        self.steps += 1;
        if Some(self.steps) == self.fail_at {
            return Err(FlakyError::Broke(self.index, self.steps));
        }
        Ok(self.inner.step(actions)?)
    }

    fn agents(&self) -> Vec<AgentId> {
        self.inner.agents()
    }
}

fn config() -> LearnConfig {
    let mut c = LearnConfig {
        algorithm: AlgorithmName::Traco,
        seed: 3,
        ..Default::default()
    };
    c.network.hidden = vec![16, 16];
    c.ppo.train_batch = 96;
    c.ppo.batch_unit = BatchUnit::AgentSteps;
    c.ppo.minibatch = 48;
    c.ppo.epochs = 1;
    c
}

/// libtorch's global RNG seeds the networks: trainers built on parallel test threads race.
static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn an_env_failing_on_its_worker_stops_the_iteration_with_its_error() {
    let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let envs = vec![
        Flaky::new(0, None),
        Flaky::new(1, Some(25)),
        Flaky::new(2, None),
    ];
    let mut t = Trainer::with_envs(envs, config()).unwrap();
    let mut ok_rows = 0;
    let err = loop {
        match t.iterate() {
            Ok(_) => ok_rows += 1,
            Err(e) => break e,
        }
        assert!(ok_rows < 100, "the failing env never failed");
    };
    let msg = format!("{err}");
    assert!(
        msg.contains("env 1 broke at its step 25"),
        "the error names the env and step: {msg}"
    );
}

#[test]
fn side_by_side_runs_are_reproducible() {
    let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let run = || {
        let envs = (0..3).map(|i| Flaky::new(i, None)).collect();
        let mut t = Trainer::with_envs(envs, config()).unwrap();
        t.train(4, &mut |_| {})
            .unwrap()
            .into_iter()
            .map(|mut r| {
                r.steps_per_second = 0.0;
                r
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    assert!(a.last().unwrap().env_steps > 0);
}
