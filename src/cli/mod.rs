//! The `traco-sumo` command line: one file per subcommand; this module only parses and
//! dispatches.

mod bench;
mod fcd_summary;
mod nets;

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
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Bench(b) => bench::run(b),
        Command::Nets(args) => nets::run(args),
        Command::FcdSummary(args) => fcd_summary::run(args),
    }
}
