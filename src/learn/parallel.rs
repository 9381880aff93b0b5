//! Collecting from K environments at once.
//!
//! Each env runs on a worker thread of its own; the learner stays on the caller's thread.
//! The envs are served round-robin: when env k's step is back, its collector records it,
//! the learner decides env k's next actions and they go out at once, then env k + 1 is
//! served. So while the learner works for one env (and records its step), the others' SUMO
//! processes simulate and their workers compute observations: K SUMO instances really run
//! side by side instead of one after the other.
//!
//! The order of the learner's calls (and so of its random draws) is fixed by the
//! round-robin, so a run is as deterministic as with one env.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::mpsc;

use rand_chacha::ChaCha8Rng;

use super::buffer::Rollout;
use super::collector::{BatchSize, PendingStep, RolloutCollector};
use super::metrics::EpisodeMetrics;
use super::{ActMode, LearnError, Learner};
use crate::env::api::{Action, AgentId, ParallelEnv, ResetOutput, StepResult};

/// What the caller's thread asks of a worker.
enum Job {
    Reset(u64),
    Step(BTreeMap<AgentId, Action>),
}

/// A worker's answer, with the env's live agents after the job.
enum Reply<E: ParallelEnv> {
    Reset(Result<ResetOutput, E::Error>, Vec<AgentId>),
    Step(Result<StepResult, E::Error>, Vec<AgentId>),
}

/// The caller's end of one worker.
struct Port<E: ParallelEnv> {
    jobs: mpsc::Sender<Job>,
    replies: mpsc::Receiver<Reply<E>>,
}

impl<E: ParallelEnv> Port<E> {
    fn send(&self, job: Job) -> Result<(), LearnError> {
        self.jobs.send(job).map_err(|_| worker_gone())
    }

    fn receive(&self) -> Result<Reply<E>, LearnError> {
        self.replies.recv().map_err(|_| worker_gone())
    }
}

fn worker_gone() -> LearnError {
    LearnError::EnvContract("an environment worker thread ended unexpectedly".into())
}

fn env_error<X: std::error::Error + Send + Sync + 'static>(e: X) -> LearnError {
    LearnError::Env(Box::new(e))
}

/// Serves `env` until the caller hangs up.
fn work<E: ParallelEnv>(env: &mut E, jobs: mpsc::Receiver<Job>, replies: mpsc::Sender<Reply<E>>) {
    for job in jobs {
        let reply = match job {
            Job::Reset(seed) => {
                let r = env.reset(seed);
                Reply::Reset(r, env.agents())
            }
            Job::Step(actions) => {
                let r = env.step(&actions);
                Reply::Step(r, env.agents())
            }
        };
        if replies.send(reply).is_err() {
            break;
        }
    }
}

/// Collects `per_env` steps (see [`BatchSize`]) from every env, all envs in
/// flight at once (see the module docs). `collectors[k]` keeps env k's episodes; returns
/// one rollout per env, in env order, and the episodes that finished.
pub fn collect_side_by_side<E: ParallelEnv + Send>(
    envs: &mut [E],
    collectors: &mut [RolloutCollector],
    learner: &mut dyn Learner,
    per_env: BatchSize,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Rollout>, Vec<EpisodeMetrics>), LearnError> {
    if envs.len() != collectors.len() {
        return Err(LearnError::EnvContract(format!(
            "{} environments but {} collectors",
            envs.len(),
            collectors.len()
        )));
    }
    let k = envs.len();
    let mut live: Vec<Vec<AgentId>> = envs.iter().map(|e| e.agents()).collect();
    std::thread::scope(|scope| {
        let mut ports = Vec::with_capacity(k);
        for env in envs.iter_mut() {
            let (job_tx, job_rx) = mpsc::channel::<Job>();
            let (reply_tx, reply_rx) = mpsc::channel::<Reply<E>>();
            scope.spawn(move || work(env, job_rx, reply_tx));
            ports.push(Port {
                jobs: job_tx,
                replies: reply_rx,
            });
        }
        let mut rollouts: Vec<Rollout> = (0..k).map(|_| Rollout::default()).collect();
        let mut finished = Vec::new();
        let mut collected = vec![0usize; k];
        let mut pending: Vec<Option<PendingStep>> = (0..k).map(|_| None).collect();

        // Resets env i when its episode is over, decides its next step and sends it.
        let launch = |i: usize,
                      collector: &mut RolloutCollector,
                      learner: &mut dyn Learner,
                      rng: &mut ChaCha8Rng,
                      live: &mut Vec<AgentId>|
         -> Result<PendingStep, LearnError> {
            if collector.needs_reset() {
                let seed = collector.next_episode_seed();
                ports[i].send(Job::Reset(seed))?;
                match ports[i].receive()? {
                    Reply::Reset(r, agents) => {
                        let (obs, infos) = r.map_err(env_error)?;
                        collector.begin_episode(learner, seed, &obs, &infos)?;
                        *live = agents;
                    }
                    Reply::Step(..) => return Err(worker_gone()),
                }
            }
            let step = collector.decide(live.clone(), learner, ActMode::Sample, rng)?;
            ports[i].send(Job::Step(step.actions.clone()))?;
            Ok(step)
        };

        for i in 0..k {
            pending[i] = Some(launch(i, &mut collectors[i], learner, rng, &mut live[i])?);
        }
        while pending.iter().any(Option::is_some) {
            for i in 0..k {
                let Some(step) = pending[i].take() else {
                    continue;
                };
                let (result, agents) = match ports[i].receive()? {
                    Reply::Step(r, agents) => (r.map_err(env_error)?, agents),
                    Reply::Reset(..) => return Err(worker_gone()),
                };
                let alive: BTreeSet<AgentId> = agents.iter().cloned().collect();
                live[i] = agents;
                let done = collectors[i].complete(
                    step,
                    result,
                    alive,
                    learner,
                    Some(&mut rollouts[i]),
                    &mut finished,
                )?;
                rollouts[i].env_steps += 1;
                collected[i] += done.agent_steps;
                if !per_env.is_full(rollouts[i].env_steps, collected[i]) {
                    pending[i] = Some(launch(i, &mut collectors[i], learner, rng, &mut live[i])?);
                }
            }
        }
        for (c, r) in collectors.iter_mut().zip(rollouts.iter_mut()) {
            c.close_open_trajectories(r)?;
        }
        // Dropping the ports ends the workers; the scope joins them.
        drop(ports);
        Ok((rollouts, finished))
    })
}
