//! The `traco-sumo` command line: one file per subcommand; this module only parses and
//! dispatches.

mod bench;
mod bench_train;
#[cfg(test)]
mod doc_commands;
mod env;
mod eval;
mod experiment;
mod export_fcd;
mod fcd_summary;
mod net_arg;
mod nets;
mod replay;
mod train;

use clap::{Parser, Subcommand};

/// Multi-agent reinforcement learning on the SUMO traffic simulator.
#[derive(Debug, Parser)]
#[command(name = "traco-sumo", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Measure performance (e.g. `bench traci`).
    Bench(bench::Bench),
    /// Generate, draw or describe SUMO networks (the four scenarios and any other).
    Nets(nets::NetsArgs),
    /// Summarise an FCD trace: per-vehicle table, CSV, JSON, trajectory and time-space pictures.
    FcdSummary(fcd_summary::FcdSummaryArgs),
    /// Train a learner on a scenario, writing a run folder (or continue one: --resume).
    Train(train::TrainArgs),
    /// Evaluate a run's policy or a scripted baseline: metrics table, JSON, sweep curve.
    Eval(eval::EvalArgs),
    /// Replay a run's policy live in sumo-gui: coloured cars, tracking, screenshots.
    Replay(replay::ReplayArgs),
    /// Export a run's policy as an FCD trace written by SUMO, with a per-vehicle outcome file.
    ExportFcd(export_fcd::ExportFcdArgs),
    /// Look inside the environment: `env inspect` draws what one agent perceives.
    Env(env::EnvArgs),
    /// Run a grid of scenarios x algorithms x seeds (here or on SLURM) and report it
    /// (docs/experiments.md).
    Experiment(experiment::ExperimentArgs),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Bench(b) => bench::run(b),
        Command::Nets(args) => nets::run(args),
        Command::FcdSummary(args) => fcd_summary::run(args),
        Command::Train(args) => train::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Replay(args) => replay::run(args),
        Command::ExportFcd(args) => export_fcd::run(args),
        Command::Env(args) => env::run(args),
        Command::Experiment(args) => experiment::run(args),
    }
}
