//! [`VecEnv`]: K SUMO environments (each its own SUMO process and port) stepped
//! concurrently on one current-thread tokio runtime: the K round trips overlap, so K SUMOs
//! use K cores while the Rust side stays single-threaded.
//!
//! Instance k resets with `seed + k` (and `seed + k + K * episode` after each auto-reset),
//! so every instance is deterministic on its own. With `auto_reset` an instance whose
//! episode ended is reset inside the same `step`; its next observations are in
//! [`VecStep::reset`].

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
                source: e,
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
        for (k, r) in results.into_iter().enumerate() {
            let result = r?;
            let reset = if self.auto_reset && !self.envs[k].is_running() {
                self.episodes[k] += 1;
                let s = self.episode_seed(k);
                Some(self.runtime.block_on(self.envs[k].reset(s))?)
            } else {
                None
            };
            out.push(VecStep { result, reset });
        }
        Ok(out)
    }
}
