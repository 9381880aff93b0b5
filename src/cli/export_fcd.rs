//! `traco-sumo export-fcd`: a run's deterministic policy in sumo, written by SUMO as an FCD
//! trace, plus a per-vehicle outcome file.

use std::path::{Path, PathBuf};

use clap::Args;
use traco_sumo::replay::export::{export_fcd, ExportOptions, TraceSink};
use traco_sumo::replay::RolloutSpec;

/// Export FCD traces of a trained policy (with a per-vehicle outcome file).
#[derive(Debug, Args)]
pub struct ExportFcdArgs {
    /// The run folder.
    #[arg(long)]
    pub run: PathBuf,
    /// The trace (`.xml`), or `-` for stdout (all messages go to stderr).
    #[arg(long)]
    pub out: PathBuf,
    /// The outcome file, `.csv` or `.json` (default: the trace's name with
    /// `.outcomes.csv`; with `--out -`: RUN/fcd-s<SEED>.outcomes.csv).
    #[arg(long)]
    pub outcomes: Option<PathBuf>,
    /// Episodes, all in one trace.
    #[arg(long, default_value_t = 1)]
    pub episodes: usize,
    /// Seed of the first episode (episode n uses seed + n).
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u64,
    /// Number of agents (default: the run's).
    #[arg(long)]
    pub agents: Option<usize>,
    /// The checkpoint (default: RUN/checkpoints/last.ckpt).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// The SUMO binary (default: $SUMO_BINARY, else sumo).
    #[arg(long)]
    pub sumo_binary: Option<PathBuf>,
}

/// `trace.fcd.xml` -> `trace.outcomes.csv`.
fn default_outcomes(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "trace".into());
    let stem = name
        .trim_end_matches(".xml")
        .trim_end_matches(".fcd")
        .to_string();
    out.with_file_name(format!("{stem}.outcomes.csv"))
}

pub fn run(args: ExportFcdArgs) -> anyhow::Result<()> {
    let to_stdout = args.out.as_os_str() == "-";
    let outcomes = match (&args.outcomes, to_stdout) {
        (Some(p), _) => p.clone(),
        (None, true) => args.run.join(format!("fcd-s{}.outcomes.csv", args.seed)),
        (None, false) => default_outcomes(&args.out),
    };
    let options = ExportOptions {
        rollout: RolloutSpec {
            run: args.run,
            checkpoint: args.checkpoint,
            seed: args.seed,
            agents: args.agents,
            episodes: args.episodes,
        },
        out: if to_stdout {
            TraceSink::Stdout
        } else {
            TraceSink::File(args.out.clone())
        },
        outcomes: outcomes.clone(),
        sumo_binary: args.sumo_binary,
    };
    let report = export_fcd(&options)?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "exported {} episode(s) of {} ({}): {} timesteps, {} vehicles, {} records; {} steps at {:.1} steps/s",
        report.episodes.len(),
        report.checkpoint.display(),
        report.algorithm.as_str(),
        report.timesteps,
        report.vehicles,
        report.records,
        report.steps,
        report.steps_per_second
    );
    if !to_stdout {
        eprintln!("wrote {}", args.out.display());
    }
    eprintln!(
        "wrote {} ({} vehicles)",
        outcomes.display(),
        report.outcome_rows
    );
    Ok(())
}
