//! `traco-sumo replay`: a run's deterministic policy live in sumo-gui.

use std::path::PathBuf;

use clap::Args;
use traco_sumo::replay::colors::ColorBy;
use traco_sumo::replay::live::{replay, ReplayOptions};
use traco_sumo::replay::RolloutSpec;

/// Replay a trained policy in sumo-gui (coloured cars, optional tracking and recording).
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The run folder.
    #[arg(long)]
    pub run: PathBuf,
    /// The checkpoint (default: RUN/checkpoints/last.ckpt).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Seed of the first episode (episode n uses seed + n).
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u64,
    /// Number of agents (default: the run's).
    #[arg(long)]
    pub agents: Option<usize>,
    /// sumo-gui's delay per step, milliseconds.
    #[arg(long, default_value_t = 50)]
    pub delay: u32,
    /// What the car colours show.
    #[arg(long, value_enum, default_value_t = ColorBy::Outcome)]
    pub color_by: ColorBy,
    /// Make the view follow this agent's car (an agent id such as `a3`).
    #[arg(long)]
    pub track: Option<String>,
    /// Save a screenshot per step as DIR/frame-NNNNNN.png.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Episodes to replay.
    #[arg(long, default_value_t = 1)]
    pub episodes: usize,
    /// sumo-gui's window size, WIDTHxHEIGHT (also the screenshots' size).
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    pub window_size: (u32, u32),
    /// The sumo-gui binary (default: $SUMO_BINARY, else sumo-gui).
    #[arg(long)]
    pub sumo_gui: Option<PathBuf>,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', ','])
        .ok_or_else(|| format!("{s:?}: expected WIDTHxHEIGHT"))?;
    let n = |v: &str| v.trim().parse::<u32>().map_err(|e| format!("{v:?}: {e}"));
    Ok((n(w)?, n(h)?))
}

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    // `DISPLAY=` (set but empty) names no display either.
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        anyhow::bail!(
            "sumo-gui needs an X display and DISPLAY is not set; run under `xvfb-run -a` for a headless replay"
        );
    }
    let options = ReplayOptions {
        rollout: RolloutSpec {
            run: args.run,
            checkpoint: args.checkpoint,
            seed: args.seed,
            agents: args.agents,
            episodes: args.episodes,
        },
        delay_ms: args.delay,
        color_by: args.color_by,
        track: args.track,
        record: args.record.clone(),
        sumo_gui: args.sumo_gui,
        window_size: args.window_size,
    };
    let report = replay(&options)?;
    eprintln!(
        "replayed {} episode(s) of {} ({}), {} steps at {:.1} steps/s; outcomes: {}",
        report.episodes.len(),
        report.checkpoint.display(),
        report.algorithm.as_str(),
        report.steps,
        report.steps_per_second,
        report
            .outcome_counts
            .iter()
            .map(|(k, v)| format!("{}={v}", if k.is_empty() { "unfinished" } else { k }))
            .collect::<Vec<_>>()
            .join(" ")
    );
    if let (Some(t), false) = (&options.track, report.tracked_seen) {
        eprintln!("note: agent {t} never appeared, so the view tracked nothing");
    }
    if let Some(dir) = &args.record {
        eprintln!(
            "{} screenshots in {}; a video: ffmpeg -framerate 10 -i {}/frame-%06d.png -pix_fmt yuv420p replay.mp4",
            report.frames.len(),
            dir.display(),
            dir.display()
        );
    }
    Ok(())
}
