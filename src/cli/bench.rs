//! `traco-sumo bench`: performance measurements against a baseline measured in the same run.

use super::bench_train;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use traco_sumo::bench::traci::{self, TraciBenchConfig};

/// Run a benchmark.
#[derive(Debug, Args)]
pub struct Bench {
    #[command(subcommand)]
    pub which: Which,
}

#[derive(Debug, Subcommand)]
pub enum Which {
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
