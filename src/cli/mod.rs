//! The `traco-sumo` command line: one file per subcommand; this module only parses and
//! dispatches.

mod bench_train;
mod eval;
mod nets;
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
    /// Generate, draw or describe SUMO networks (the four scenarios and any other).
    Nets(nets::NetsArgs),
    /// Train a learner on a scenario, writing a run folder (or continue one: --resume).
    Train(train::TrainArgs),
    /// Evaluate a run's policy (or a random baseline): metrics table, JSON, sweep curve.
    Eval(eval::EvalArgs),
    /// Training speed with learning included (temporary name; becomes `bench train`).
    BenchTrain(bench_train::BenchTrainArgs),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Nets(args) => nets::run(args),
        Command::Train(args) => train::run(args),
        Command::Eval(args) => eval::run(args),
        Command::BenchTrain(args) => bench_train::run_bench_train(args),
    }
}
