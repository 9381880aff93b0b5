//! `traco-sumo bench env`: environment steps/s on K SUMO instances, and where the time goes.
//!
//! Besides the wall-clock rates, the run reads the kernel's scheduler statistics
//! (`/proc/<pid>/schedstat`: time on a CPU and time spent runnable but waiting for one) of
//! every SUMO process and of the thread that runs the environments. On a machine shared with
//! other jobs the wall-clock rate says little about scaling; the CPU time per step and the
//! run-queue wait say what the work costs and how much the other jobs took away.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::api::{Action, AgentId};
use crate::env::sumo::{SumoCore, SumoEnvConfig};
use crate::env::vec_env::VecEnv;
use crate::env::EnvError;

/// The actions the benchmark sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BenchPolicy {
    /// Longitudinal uniform in [-0.2, 1], lateral uniform in [-0.3, 0.3]: many agents leave
    /// the road or crash, so fewer than `num_agents` are alive on average.
    Random,
    /// Accelerate gently (30% of the maximum) up to [`STRAIGHT_SPEED`], no lateral motion:
    /// agents stay in their lane, so more of them live longer.
    Straight,
}

/// The cruise speed of [`BenchPolicy::Straight`], m/s: the toll plaza's speed limit, so the
/// cars also stay the required 30 steps inside its 10 m toll block.
pub const STRAIGHT_SPEED: f64 = 3.0;

impl std::str::FromStr for BenchPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "random" => Ok(BenchPolicy::Random),
            "straight" => Ok(BenchPolicy::Straight),
            other => Err(format!(
                "unknown policy '{other}': expected 'random' or 'straight'"
            )),
        }
    }
}

impl std::fmt::Display for BenchPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BenchPolicy::Random => "random",
            BenchPolicy::Straight => "straight",
        })
    }
}

/// How the K instances are stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BenchSchedule {
    /// [`VecEnv::step`]: all K together, so a caller can act on all observations at once.
    Lockstep,
    /// [`VecEnv::run_pipelined`]: each instance's next request goes out as soon as its reply
    /// is processed.
    Pipelined,
}

impl std::str::FromStr for BenchSchedule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lockstep" => Ok(BenchSchedule::Lockstep),
            "pipelined" => Ok(BenchSchedule::Pipelined),
            other => Err(format!(
                "unknown schedule '{other}': expected 'lockstep' or 'pipelined'"
            )),
        }
    }
}

impl std::fmt::Display for BenchSchedule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BenchSchedule::Lockstep => "lockstep",
            BenchSchedule::Pipelined => "pipelined",
        })
    }
}

/// What to run.
#[derive(Debug, Clone)]
pub struct EnvBenchConfig {
    pub net: PathBuf,
    pub envs: usize,
    pub steps: u64,
    pub num_agents: Option<usize>,
    pub sumo_binary: Option<PathBuf>,
    pub policy: BenchPolicy,
    pub schedule: BenchSchedule,
}

/// Where one instance's step time went, in microseconds per step of that instance.
#[derive(Debug, Clone, serde::Serialize)]
pub struct InstanceSplit {
    /// Building the batch, the round trip (waiting for SUMO) and decoding the reply.
    pub sumo_round_trip_us: f64,
    /// Lidar, detectors and the composition of observations.
    pub observation_us: f64,
    /// Outcomes, rewards, population, neighbours.
    pub rest_us: f64,
    /// CPU time of this instance's SUMO process (None: not measurable, or SUMO restarted).
    pub sumo_cpu_us: Option<f64>,
    /// Time this SUMO was runnable but waited for a CPU (taken by other processes).
    pub sumo_runqueue_us: Option<f64>,
}

/// What one run measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EnvBenchResult {
    pub net: String,
    pub envs: usize,
    pub policy: BenchPolicy,
    pub schedule: BenchSchedule,
    /// The target population per instance (`--num-agents` or the scenario's).
    pub num_agents: usize,
    /// Steps per instance.
    pub steps: u64,
    /// Instance-steps per second (all instances together).
    pub env_steps_per_s: f64,
    /// Agent-steps per second (all instances together).
    pub agent_steps_per_s: f64,
    /// Agents acting per instance-step (the live population), on average.
    pub mean_agents: f64,
    /// Shares of the summed per-instance step time.
    pub sumo_share: f64,
    pub observation_share: f64,
    pub rest_share: f64,
    pub episodes_finished: u64,
    /// Wall time of one vector step (all K instances), microseconds.
    pub wall_us_per_vec_step: f64,
    /// CPU time of the thread running the environments (and the action sampling) per
    /// vector step, microseconds (None off Linux).
    pub env_thread_cpu_us: Option<f64>,
    /// Time that thread was runnable but waited for a CPU, per vector step.
    pub env_thread_runqueue_us: Option<f64>,
    /// Sum over the instances of their step time (round trip + observations + rest) per
    /// wall time: 1.0 means the instances ran one after the other, K means fully overlapped.
    pub concurrency: f64,
    pub per_instance: Vec<InstanceSplit>,
}

/// `(time on a CPU, time runnable waiting for one)` from a schedstat file.
fn schedstat(path: &str) -> Option<(Duration, Duration)> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut fields = text.split_whitespace().map(|f| f.parse::<u64>().ok());
    let cpu = fields.next()??;
    let wait = fields.next()??;
    Some((Duration::from_nanos(cpu), Duration::from_nanos(wait)))
}

fn sumo_schedstat(env: &SumoCore) -> Option<(u32, Duration, Duration)> {
    let pid = env.sumo_pid()?;
    let (cpu, wait) = schedstat(&format!("/proc/{pid}/schedstat"))?;
    Some((pid, cpu, wait))
}

fn actions_for(
    env: &SumoCore,
    policy: BenchPolicy,
    rng: &mut ChaCha8Rng,
) -> BTreeMap<AgentId, Action> {
    env.agents()
        .into_iter()
        .map(|id| {
            let a = match policy {
                BenchPolicy::Random => [rng.gen_range(-0.2..=1.0), rng.gen_range(-0.3..=0.3)],
                BenchPolicy::Straight => {
                    let v = env.agent(&id).map_or(0.0, |a| a.speed);
                    [if v < STRAIGHT_SPEED { 0.3 } else { -0.1 }, 0.0]
                }
            };
            (id, a)
        })
        .collect()
}

/// Runs `steps` steps of `policy` on `envs` instances (auto-reset on), on `schedule`.
pub fn run(config: &EnvBenchConfig) -> Result<EnvBenchResult, EnvError> {
    let mut c = SumoEnvConfig::for_net(&config.net);
    c.num_agents = config.num_agents;
    c.sumo_binary = config.sumo_binary.clone();
    let mut v = VecEnv::new(&c, config.envs, true)?;
    v.reset(0)?;
    let num_agents = v.envs()[0].num_agents();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut agent_steps = 0u64;
    let mut episodes = 0u64;
    let before: Vec<_> = v.envs().iter().map(|e| e.timings()).collect();
    let sumo_before: Vec<_> = v.envs().iter().map(sumo_schedstat).collect();
    let thread_before = schedstat("/proc/thread-self/schedstat");
    let t0 = Instant::now();
    match config.schedule {
        BenchSchedule::Lockstep => {
            for _ in 0..config.steps {
                let actions: Vec<BTreeMap<AgentId, Action>> = v
                    .envs()
                    .iter()
                    .map(|e| actions_for(e, config.policy, &mut rng))
                    .collect();
                agent_steps += actions.iter().map(|a| a.len() as u64).sum::<u64>();
                for s in v.step(&actions)? {
                    episodes += u64::from(s.reset.is_some());
                }
            }
        }
        BenchSchedule::Pipelined => {
            v.run_pipelined(config.steps, |_, env, last| {
                if let Some(s) = last {
                    agent_steps += s.result.rewards.len() as u64;
                    episodes += u64::from(s.reset.is_some());
                }
                actions_for(env, config.policy, &mut rng)
            })?;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let thread_after = schedstat("/proc/thread-self/schedstat");
    let steps = config.steps.max(1) as f64;
    let us = |d: Duration| d.as_secs_f64() * 1e6 / steps;
    let (mut sumo, mut obs, mut rest) = (0.0, 0.0, 0.0);
    let mut per_instance = Vec::new();
    for ((e, b), sb) in v.envs().iter().zip(before).zip(sumo_before) {
        let t = e.timings();
        let (ds, dobs, drest) = (
            t.sumo - b.sumo,
            t.observation - b.observation,
            t.rest - b.rest,
        );
        sumo += ds.as_secs_f64();
        obs += dobs.as_secs_f64();
        rest += drest.as_secs_f64();
        // Only comparable when the same SUMO process ran the whole time.
        let cpu = match (sb, sumo_schedstat(e)) {
            (Some((p0, c0, w0)), Some((p1, c1, w1))) if p0 == p1 => Some((c1 - c0, w1 - w0)),
            _ => None,
        };
        per_instance.push(InstanceSplit {
            sumo_round_trip_us: us(ds),
            observation_us: us(dobs),
            rest_us: us(drest),
            sumo_cpu_us: cpu.map(|c| us(c.0)),
            sumo_runqueue_us: cpu.map(|c| us(c.1)),
        });
    }
    let thread = match (thread_before, thread_after) {
        (Some((c0, w0)), Some((c1, w1))) => Some((c1 - c0, w1 - w0)),
        _ => None,
    };
    let total = (sumo + obs + rest).max(1e-12);
    let concurrency = total / wall.max(1e-12);
    let env_steps = config.steps * config.envs as u64;
    Ok(EnvBenchResult {
        net: config.net.display().to_string(),
        envs: config.envs,
        policy: config.policy,
        schedule: config.schedule,
        num_agents,
        steps: config.steps,
        env_steps_per_s: env_steps as f64 / wall,
        agent_steps_per_s: agent_steps as f64 / wall,
        mean_agents: agent_steps as f64 / env_steps.max(1) as f64,
        sumo_share: sumo / total,
        observation_share: obs / total,
        rest_share: rest / total,
        episodes_finished: episodes,
        wall_us_per_vec_step: wall * 1e6 / steps,
        env_thread_cpu_us: thread.map(|t| us(t.0)),
        env_thread_runqueue_us: thread.map(|t| us(t.1)),
        concurrency,
        per_instance,
    })
}
