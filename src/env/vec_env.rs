//! [`VecEnv`]: K SUMO environments (each its own SUMO process and port) stepped
//! concurrently on one current-thread tokio runtime: the K round trips overlap, so K SUMOs
//! use K cores while the Rust side stays single-threaded.
//!
//! [`VecEnv::step`] is lock-step: the K requests go out together, each reply is processed as
//! it arrives (while the other SUMOs still compute), and the call returns when all K are
//! done, so the caller can act on all observations at once (batched inference).
//! [`VecEnv::run_pipelined`] drops the lock-step: as soon as one instance's reply is
//! processed, the policy gives that instance's next actions and its next request goes out,
//! so no SUMO waits for the slowest instance or for the others' observation work.
//!
//! Instance k resets with `seed + k` (and `seed + k + K * episode` after each auto-reset),
//! so every instance is deterministic on its own. With `auto_reset` an instance whose
//! episode ended is reset inside the same `step`; its next observations are in
//! [`VecStep::reset`].

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::future::Future;
use std::pin::Pin;
use std::task::{Context, Poll};

use crate::env::api::{Action, AgentId, ResetOutput, StepResult};
use crate::env::sumo::{SumoCore, SumoEnvConfig};
use crate::env::EnvError;

/// One instance's step.
#[derive(Debug)]
pub struct VecStep {
    pub result: StepResult,
    /// Set when the episode ended and the instance was reset (auto-reset).
    pub reset: Option<ResetOutput>,
}

/// K environments stepped side by side.
pub struct VecEnv {
    envs: Vec<SumoCore>,
    seed: u64,
    episodes: Vec<u64>,
    auto_reset: bool,
    runtime: tokio::runtime::Runtime,
}

/// Polls every future until all are done (the K steps interleave at their awaits).
async fn join_all<F: Future>(futures: Vec<F>) -> Vec<F::Output> {
    let mut futures: Vec<Pin<Box<F>>> = futures.into_iter().map(Box::pin).collect();
    let mut out: Vec<Option<F::Output>> = futures.iter().map(|_| None).collect();
    std::future::poll_fn(|cx: &mut Context<'_>| {
        let mut pending = false;
        for (f, o) in futures.iter_mut().zip(out.iter_mut()) {
            if o.is_none() {
                match f.as_mut().poll(cx) {
                    Poll::Ready(v) => *o = Some(v),
                    Poll::Pending => pending = true,
                }
            }
        }
        if pending {
            Poll::Pending
        } else {
            Poll::Ready(())
        }
    })
    .await;
    out.into_iter().flatten().collect()
}

impl VecEnv {
    /// `k` instances of `config`.
    pub fn new(config: &SumoEnvConfig, k: usize, auto_reset: bool) -> Result<VecEnv, EnvError> {
        if k == 0 {
            return Err(EnvError::config("envs", 0, "must be at least 1"));
        }
        let envs = (0..k)
            .map(|_| SumoCore::new(config.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| EnvError::Io {
                path: "tokio runtime".into(),
                error: e,
            })?;
        Ok(VecEnv {
            episodes: vec![0; k],
            envs,
            seed: 0,
            auto_reset,
            runtime,
        })
    }

    /// Number of instances.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false (at least one instance).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The instances (agents, metrics, timings).
    pub fn envs(&self) -> &[SumoCore] {
        &self.envs
    }

    fn episode_seed(&self, k: usize) -> u64 {
        let n = self.envs.len() as u64;
        self.seed
            .wrapping_add(k as u64)
            .wrapping_add(n.wrapping_mul(self.episodes[k]))
    }

    /// Resets every instance, instance k with `seed + k`.
    pub fn reset(&mut self, seed: u64) -> Result<Vec<ResetOutput>, EnvError> {
        self.seed = seed;
        self.episodes.iter_mut().for_each(|e| *e = 0);
        let seeds: Vec<u64> = (0..self.envs.len()).map(|k| self.episode_seed(k)).collect();
        let futures = self
            .envs
            .iter_mut()
            .zip(seeds)
            .map(|(env, s)| env.reset(s))
            .collect();
        self.runtime
            .block_on(join_all(futures))
            .into_iter()
            .collect()
    }

    /// Steps every instance with its actions (`actions[k]`), concurrently.
    pub fn step(
        &mut self,
        actions: &[BTreeMap<AgentId, Action>],
    ) -> Result<Vec<VecStep>, EnvError> {
        if actions.len() != self.envs.len() {
            return Err(EnvError::SizeMismatch {
                what: "actions per instance",
                expected: self.envs.len(),
                got: actions.len(),
            });
        }
        let futures = self
            .envs
            .iter_mut()
            .zip(actions)
            .map(|(env, a)| env.step(a))
            .collect();
        let results = self.runtime.block_on(join_all(futures));
        let mut out = Vec::with_capacity(results.len());
        for r in results {
            out.push(VecStep {
                result: r?,
                reset: None,
            });
        }
        if self.auto_reset {
            // The instances whose episode ended are reset together: their `load` round
            // trips overlap instead of each keeping the others waiting.
            let ended: Vec<usize> = (0..self.envs.len())
                .filter(|&k| !self.envs[k].is_running())
                .collect();
            if !ended.is_empty() {
                let mut seeds = Vec::with_capacity(ended.len());
                for &k in &ended {
                    self.episodes[k] += 1;
                    seeds.push(self.episode_seed(k));
                }
                let futures = self
                    .envs
                    .iter_mut()
                    .enumerate()
                    .filter(|(k, _)| ended.contains(k))
                    .zip(seeds)
                    .map(|((_, env), s)| env.reset(s))
                    .collect();
                let resets = self.runtime.block_on(join_all(futures));
                for (k, r) in ended.into_iter().zip(resets) {
                    out[k].reset = Some(r?);
                }
            }
        }
        Ok(out)
    }

    /// Runs up to `steps` steps on every instance without lock-step (see the module docs).
    /// `policy(k, env, last)` gives instance k's next actions: first with `last = None`
    /// (after the reset), then after each of its steps with that step's result. An instance
    /// without auto-reset stops when its episode ends. Returns the steps each instance ran.
    ///
    /// The instances run interleaved on one thread; `policy` is never called re-entrantly.
    pub fn run_pipelined<F>(&mut self, steps: u64, policy: F) -> Result<Vec<u64>, EnvError>
    where
        F: FnMut(usize, &SumoCore, Option<&VecStep>) -> BTreeMap<AgentId, Action>,
    {
        let policy = RefCell::new(policy);
        let (seed, n, auto_reset) = (self.seed, self.envs.len() as u64, self.auto_reset);
        let futures = self
            .envs
            .iter_mut()
            .zip(self.episodes.iter_mut())
            .enumerate()
            .map(|(k, (env, episode))| {
                let policy = &policy;
                async move {
                    // The borrow is never held across an await, so it cannot clash.
                    let mut actions = (policy.borrow_mut())(k, &*env, None);
                    let mut done = 0;
                    while done < steps && env.is_running() {
                        let result = env.step(&actions).await?;
                        done += 1;
                        let reset = if auto_reset && !env.is_running() {
                            *episode += 1;
                            let s = seed
                                .wrapping_add(k as u64)
                                .wrapping_add(n.wrapping_mul(*episode));
                            Some(env.reset(s).await?)
                        } else {
                            None
                        };
                        let step = VecStep { result, reset };
                        actions = (policy.borrow_mut())(k, &*env, Some(&step));
                    }
                    Ok::<u64, EnvError>(done)
                }
            })
            .collect();
        self.runtime
            .block_on(join_all(futures))
            .into_iter()
            .collect()
    }
}
