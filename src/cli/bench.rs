//! `traco-sumo bench`: performance measurements against a baseline measured in the same run.

use super::bench_train;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use traco_sumo::bench::env::{self, EnvBenchConfig};
use traco_sumo::bench::traci::{self, TraciBenchConfig};

/// Run a benchmark.
#[derive(Debug, Args)]
pub struct Bench {
    #[command(subcommand)]
    pub which: Which,
}

#[derive(Debug, Subcommand)]
pub enum Which {
    /// Environment steps/s with random actions on K SUMO instances, and where the time goes.
    Env {
        /// The network (a generated scenario or any .net.xml).
        #[arg(long, default_value = "sumo_nets/tollgate.net.xml")]
        net: PathBuf,
        /// SUMO instances stepped concurrently.
        #[arg(long, default_value_t = 1)]
        envs: usize,
        /// Steps per instance.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Agents per instance (default: the scenario's).
        #[arg(long)]
        num_agents: Option<usize>,
        /// SUMO binary (default: $SUMO_BINARY, else `sumo`).
        #[arg(long)]
        sumo_binary: Option<PathBuf>,
    },
    /// TraCI client steps/s on a 40-vehicle sub-lane workload vs SUMO alone.
    Traci {
        /// Simulation steps per measurement.
        #[arg(long, default_value_t = 2000)]
        steps: u32,
        /// SUMO binary (default: $SUMO_BINARY, else `sumo`).
        #[arg(long)]
        sumo_binary: Option<PathBuf>,
        /// Repetitions of each measurement; the best is reported.
        #[arg(long, default_value_t = 3)]
        repeats: u32,
    },
    /// Agent steps/s of training with learning included, sampling vs update time, and the
    /// projected time for 1 M environment steps.
    Train(bench_train::BenchTrainArgs),
}

pub fn run(bench: Bench) -> anyhow::Result<()> {
    match bench.which {
        Which::Train(args) => bench_train::run_bench_train(args),
        Which::Env {
            net,
            envs,
            steps,
            num_agents,
            sumo_binary,
        } => {
            eprintln!(
                "bench env: {} x {steps} steps, random actions",
                net.display()
            );
            let r = env::run(&EnvBenchConfig {
                net,
                envs,
                steps,
                num_agents,
                sumo_binary,
            })?;
            println!(
                "env: {:.0} env steps/s, {:.0} agent steps/s ({} instance(s), {:.1} agents on average, {} steps each); time: SUMO+TraCI {:.0}%, observations {:.0}%, rest {:.0}%",
                r.env_steps_per_s,
                r.agent_steps_per_s,
                r.envs,
                r.mean_agents,
                r.steps,
                100.0 * r.sumo_share,
                100.0 * r.observation_share,
                100.0 * r.rest_share
            );
            println!(
                "{}",
                serde_json::to_string(&serde_json::json!({ "bench": "env", "result": r }))?
            );
            Ok(())
        }
        Which::Traci {
            steps,
            sumo_binary,
            repeats,
        } => {
            let config = TraciBenchConfig {
                steps,
                sumo_binary,
                repeats,
            };
            eprintln!(
                "bench traci: {steps} steps x {repeats} runs of our client, then of SUMO alone (same net and routes, loading excluded)"
            );
            let r = traci::run(&config)?;
            println!(
                "traci client: {:.0} steps/s, SUMO alone: {:.0} steps/s, ratio {:.2} ({}, {} steps, best of {}, {} vehicle-steps controlled)",
                r.client_steps_per_s,
                r.sumo_alone_steps_per_s,
                r.ratio,
                r.sumo_version,
                r.steps,
                r.repeats,
                r.controlled_vehicle_steps
            );
            println!(
                "{}",
                serde_json::to_string(&serde_json::json!({ "bench": "traci", "result": r }))?
            );
            Ok(())
        }
    }
}
