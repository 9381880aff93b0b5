//! `traco-sumo bench-train` (to become `bench train`): training speed with learning
//! included. The measuring is `Trainer::bench` in the library; this file only builds the
//! trainer and prints a human line and a JSON line.

use clap::Args;
use traco_sumo::env::factory::build_envs;
use traco_sumo::learn::trainer::Trainer;

use super::train::ConfigArgs;

/// Measure agent steps/s with learning, the sampling/update split, and the projected
/// time for 1 M environment steps.
#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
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
    let config = args.config.resolve()?;
    let spec = config.env_spec();
    let envs = build_envs(&spec, config.run.envs)?;
    let mut trainer = Trainer::with_envs(envs, config.learn.clone())?;
    eprintln!(
        "bench train: {} on {}, {} env(s), {} warm-up iteration(s), then {steps} env steps \
         (OpenBLAS kernel: {})",
        config.learn.algorithm,
        spec.source.short_name(),
        config.run.envs,
        args.warmup,
        traco_sumo::learn::blas::current_kernel().unwrap_or_else(|| "none".into())
    );
    let t = trainer.bench(args.warmup, steps, &mut |_| {})?;
    let projected = t.projected_seconds(PROJECTED_STEPS);
    println!(
        "bench train {} on {}: {:.0} agent steps/s, {:.1} env steps/s (learning included); \
         {:.0}% sampling, {:.0}% updates; 1M env steps in {:.1} h",
        config.learn.algorithm,
        spec.source.short_name(),
        t.agent_steps_per_second(),
        t.env_steps_per_second(),
        100.0 * t.sampling_share(),
        100.0 * (1.0 - t.sampling_share()),
        projected / 3600.0
    );
    println!(
        "{}",
        serde_json::json!({
            "bench": "train",
            "algorithm": config.learn.algorithm.as_str(),
            "env": spec.source.short_name(),
            "envs": config.run.envs,
            "agents": config.env.agents,
            "iterations": t.iterations,
            "env_steps": t.env_steps,
            "agent_steps": t.agent_steps,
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
    Ok(())
}
