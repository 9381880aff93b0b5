//! `traco-sumo bench train`: training speed with learning included. The measuring is
//! `Trainer::bench` in the library; this file builds the trainers and prints, per
//! algorithm, a human line and a JSON line, then the speed ratios to the first algorithm.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use traco_sumo::env::factory::build_envs;
use traco_sumo::learn::checkpoint;
use traco_sumo::learn::trainer::{TrainTimings, Trainer};
use traco_sumo::learn::AlgorithmName;

use super::train::ConfigArgs;

/// Measure agent steps/s with learning, the alive-agent mean, the sampling/update split,
/// and the projected time for 1 M environment steps.
#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Several algorithms measured one after the other in this run (comma-separated,
    /// e.g. `ippo,traco`), with their speed ratios to the first; instead of --algo.
    #[arg(long, value_delimiter = ',', conflicts_with = "algo")]
    pub algos: Vec<String>,
    /// Start from a run's checkpoint (its weights and learner config) instead of fresh
    /// weights, for a policy that keeps more agents alive than the first iterations do;
    /// repeat for several algorithms (each checkpoint serves the algorithm it was trained
    /// with).
    #[arg(long)]
    pub checkpoint: Vec<PathBuf>,
    /// Untimed warm-up iterations before measuring.
    #[arg(long, default_value_t = 1)]
    pub warmup: u64,
}

/// Environment steps the projection is for.
const PROJECTED_STEPS: u64 = 1_000_000;
/// Environment steps measured when `--steps` is absent.
const DEFAULT_STEPS: u64 = 2_000;

pub fn run_bench_train(mut args: BenchTrainArgs) -> anyhow::Result<()> {
    let steps = *args.config.steps.get_or_insert(DEFAULT_STEPS);
    let base = args.config.resolve()?;
    let algorithms: Vec<AlgorithmName> = if args.algos.is_empty() {
        vec![base.learn.algorithm]
    } else {
        args.algos
            .iter()
            .map(|a| a.parse::<AlgorithmName>())
            .collect::<Result<_, _>>()?
    };
    // Which checkpoint serves which algorithm.
    let mut checkpoints = Vec::new();
    for path in &args.checkpoint {
        let algo = checkpoint::load(path)
            .and_then(|c| c.meta.config())
            .with_context(|| format!("bench train: checkpoint {}", path.display()))?
            .algorithm;
        if !algorithms.contains(&algo) {
            anyhow::bail!(
                "bench train: checkpoint {} is of {algo}, which is not measured (--algo / --algos)",
                path.display()
            );
        }
        if checkpoints.iter().any(|(a, _)| *a == algo) {
            anyhow::bail!("bench train: two checkpoints of {algo} given");
        }
        checkpoints.push((algo, path.clone()));
    }
    let spec = base.env_spec();
    let mut measured: Vec<(AlgorithmName, TrainTimings)> = Vec::new();
    for algo in algorithms {
        let envs = build_envs(&spec, base.run.envs)?;
        let from = checkpoints.iter().find(|(a, _)| *a == algo).map(|(_, p)| p);
        let mut trainer = match from {
            Some(path) => Trainer::resume_with_envs(envs, path)?,
            None => {
                let mut learn = base.learn.clone();
                learn.algorithm = algo;
                Trainer::with_envs(envs, learn)?
            }
        };
        let overlap = trainer.config().overlap;
        eprintln!(
            "bench train: {algo} on {}, {} env(s), {}, {}, {} warm-up iteration(s), then {steps} \
             env steps (OpenBLAS kernel: {})",
            spec.source.short_name(),
            base.run.envs,
            match from {
                Some(p) => format!("weights of {}", p.display()),
                None => "fresh weights".to_string(),
            },
            if overlap {
                "sampling overlapped with updates"
            } else {
                "sampling then updates"
            },
            args.warmup,
            traco_sumo::learn::blas::kernel_report()
        );
        let t = trainer.bench(args.warmup, steps, &mut |_| {})?;
        let alive = t.agent_steps as f64 / t.env_steps.max(1) as f64;
        let projected = t.projected_seconds(PROJECTED_STEPS);
        println!(
            "bench train {algo} on {}: {:.0} agent steps/s, {:.1} env steps/s (learning included), \
             {alive:.1} agents alive per env step; sampling {:.0}% / updates {:.0}% of their sum{}; \
             1M env steps in {:.1} h at this agent count",
            spec.source.short_name(),
            t.agent_steps_per_second(),
            t.env_steps_per_second(),
            100.0 * t.sampling_share(),
            100.0 * (1.0 - t.sampling_share()),
            if overlap { " (overlapped)" } else { "" },
            projected / 3600.0
        );
        println!(
            "{}",
            serde_json::json!({
                "bench": "train",
                "algorithm": algo.as_str(),
                "env": spec.source.short_name(),
                "envs": base.run.envs,
                "agents": base.env.agents,
                "checkpoint": from.map(|p| p.display().to_string()),
                "overlap": overlap,
                "iterations": t.iterations,
                "env_steps": t.env_steps,
                "agent_steps": t.agent_steps,
                "alive_agents_mean": alive,
                "seconds": t.total_seconds(),
                "sampling_seconds": t.sampling.as_secs_f64(),
                "update_seconds": t.updating.as_secs_f64(),
                "sampling_share": t.sampling_share(),
                "agent_steps_per_second": t.agent_steps_per_second(),
                "env_steps_per_second": t.env_steps_per_second(),
                "projected_seconds_1m_env_steps": projected,
                "openblas_kernel": traco_sumo::learn::blas::current_kernel(),
            })
        );
        measured.push((algo, t));
    }
    if let [(first, base_t), rest @ ..] = measured.as_slice() {
        for (algo, t) in rest {
            println!(
                "bench train ratio: {algo} / {first} = {:.2} in agent steps/s",
                t.agent_steps_per_second() / base_t.agent_steps_per_second().max(1e-9)
            );
        }
    }
    Ok(())
}
