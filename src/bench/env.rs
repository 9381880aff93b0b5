//! `traco-sumo bench env`: environment steps/s with random actions on K SUMO instances, and
//! where the time goes (SUMO + TraCI round trip, observations/lidar, the rest).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::api::{Action, AgentId};
use crate::env::sumo::SumoEnvConfig;
use crate::env::vec_env::VecEnv;
use crate::env::EnvError;

/// What to run.
#[derive(Debug, Clone)]
pub struct EnvBenchConfig {
    pub net: PathBuf,
    pub envs: usize,
    pub steps: u64,
    pub num_agents: Option<usize>,
    pub sumo_binary: Option<PathBuf>,
}

/// What one run measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EnvBenchResult {
    pub net: String,
    pub envs: usize,
    /// Steps per instance.
    pub steps: u64,
    /// Instance-steps per second (all instances together).
    pub env_steps_per_s: f64,
    /// Agent-steps per second (all instances together).
    pub agent_steps_per_s: f64,
    pub mean_agents: f64,
    /// Shares of the per-instance step time.
    pub sumo_share: f64,
    pub observation_share: f64,
    pub rest_share: f64,
    pub episodes_finished: u64,
}

/// Runs `steps` steps of random actions on `envs` instances (auto-reset on).
pub fn run(config: &EnvBenchConfig) -> Result<EnvBenchResult, EnvError> {
    let mut c = SumoEnvConfig::for_net(&config.net);
    c.num_agents = config.num_agents;
    c.sumo_binary = config.sumo_binary.clone();
    let mut v = VecEnv::new(&c, config.envs, true)?;
    v.reset(0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut agent_steps = 0u64;
    let mut episodes = 0u64;
    let before: Vec<_> = v.envs().iter().map(|e| e.timings()).collect();
    let t0 = Instant::now();
    for _ in 0..config.steps {
        let actions: Vec<BTreeMap<AgentId, Action>> = v
            .envs()
            .iter()
            .map(|e| {
                e.agents()
                    .into_iter()
                    .map(|id| (id, [rng.gen_range(-0.2..=1.0), rng.gen_range(-0.3..=0.3)]))
                    .collect()
            })
            .collect();
        agent_steps += actions.iter().map(|a| a.len() as u64).sum::<u64>();
        for s in v.step(&actions)? {
            episodes += u64::from(s.reset.is_some());
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let (mut sumo, mut obs, mut rest) = (0.0, 0.0, 0.0);
    for (e, b) in v.envs().iter().zip(before) {
        let t = e.timings();
        sumo += (t.sumo - b.sumo).as_secs_f64();
        obs += (t.observation - b.observation).as_secs_f64();
        rest += (t.rest - b.rest).as_secs_f64();
    }
    let total = (sumo + obs + rest).max(1e-12);
    let env_steps = config.steps * config.envs as u64;
    Ok(EnvBenchResult {
        net: config.net.display().to_string(),
        envs: config.envs,
        steps: config.steps,
        env_steps_per_s: env_steps as f64 / wall,
        agent_steps_per_s: agent_steps as f64 / wall,
        mean_agents: agent_steps as f64 / env_steps as f64,
        sumo_share: sumo / total,
        observation_share: obs / total,
        rest_share: rest / total,
        episodes_finished: episodes,
    })
}
