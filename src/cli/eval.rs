//! `traco-sumo eval`: evaluate a run's policy (deterministic: the policy mean; or, with
//! `--stochastic`, acting as in training) or a scripted baseline (random, idle, cruise:V,
//! yield:V), on a run's environment, on a run's environment with another net, or on a net
//! alone; print a table, write JSON, and with several `--agents` the generalisation curve
//! (CSV and PNG).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use traco_sumo::env::factory::{self, build_envs};
use traco_sumo::learn::checkpoint::write_atomically;
use traco_sumo::learn::collector::{EpisodeObserver, ObservedStep, ObserverResult};
use traco_sumo::learn::eval::{evaluate_baseline, evaluate_checkpoint, Baseline, EvalReport};
use traco_sumo::learn::plot::{generalisation_curve, GeneralisationPoint};
use traco_sumo::learn::run::{RunConfig, RunDir};
use traco_sumo::learn::ActMode;

use super::net_arg;
use super::train::ConfigArgs;

/// Evaluate a trained policy or a scripted baseline.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The run folder (its environment, its last checkpoint, and where the JSON goes).
    #[arg(long, required_unless_present = "net")]
    pub run: Option<PathBuf>,
    /// Evaluate on this network instead of the run's: with --run, the run's policy and
    /// environment settings on another net (its scenario spec is kept on the run's own net
    /// and on a net of the same scenario, a file named as the scenario such as an older
    /// version of it, and dropped otherwise; the net's
    /// observation layout must be the run's: the intersection, the parking lot and any
    /// other net share one, the bottleneck and the tollgate have their own); without --run,
    /// a baseline on the net alone.
    #[arg(long)]
    pub net: Option<String>,
    /// Agent counts to evaluate at, e.g. `10,20,30,40` (default: the run's).
    #[arg(long, value_delimiter = ',')]
    pub agents: Vec<usize>,
    /// Episodes per agent count.
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Seed of the first episode (episode n uses seed + n); the default keeps evaluation
    /// episodes apart from training ones (training uses learn.seed + n).
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u64,
    /// The checkpoint to evaluate (default: RUN/checkpoints/last.ckpt).
    #[arg(long, conflicts_with_all = ["baseline", "random"])]
    pub checkpoint: Option<PathBuf>,
    /// Evaluate a scripted baseline instead: `random` (uniform actions), `idle` (stand
    /// still), `cruise:V` (hold V m/s, no lateral action) or `yield:V` (cruise:V that stops
    /// for what its lidar sees in its path).
    #[arg(long, value_name = "NAME")]
    pub baseline: Option<String>,
    /// Same as `--baseline random`.
    #[arg(long, hide = true, conflicts_with = "baseline")]
    pub random: bool,
    /// Where to write the JSON report (default: RUN/eval-<what>-s<seed>.json; with --run
    /// and --net, RUN/eval-<what>-on-<net's file name>-s<seed>.json; with --net alone,
    /// ./eval-<baseline>-s<seed>.json; a default file that holds an evaluation on another
    /// net is refused, not replaced).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The episode end of the evaluation episodes, whatever end the run trained with
    /// (`[env] end_at_horizon`): `reference` (MetaDrive's: respawns stop at the horizon, the
    /// agents still driving go on until they finish or reach their own step limit), the
    /// rule of every reference number, or `horizon` (every agent still driving is cut at the
    /// horizon: the evaluations made before 2026-12-22).
    #[arg(long, value_enum, default_value = "reference")]
    pub end: EpisodeEnd,
    /// Act as in training instead of with the policy mean: sampled actions (seeded with
    /// --seed, so reproducible) and each learner's training-time draws (TraCo's order
    /// dropout, CoPO's LCFs). The kind of policy MetaDrive's training success rates
    /// measure; the protocol's evaluations are deterministic. The JSON's `policy` says
    /// `stochastic` and its default name gets `-stochastic`.
    #[arg(long, conflicts_with_all = ["baseline", "random"])]
    pub stochastic: bool,
}

/// The episode-end rules `eval --end` chooses between.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EpisodeEnd {
    Reference,
    Horizon,
}

impl EpisodeEnd {
    fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Horizon => "horizon",
        }
    }
}

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.episodes > 0, "--episodes must be >= 1");
    anyhow::ensure!(
        args.agents.iter().all(|&a| a > 0),
        "--agents values must be >= 1"
    );
    let baseline: Option<Baseline> = match (&args.baseline, args.random) {
        (Some(name), _) => Some(name.parse()?),
        (None, true) => Some(Baseline::Random),
        (None, false) => None,
    };
    let dir = args.run.as_deref().map(RunDir::open).transpose()?;
    let config = match (&dir, &args.net) {
        (Some(d), None) => d.read_config()?,
        (Some(d), Some(net)) => on_another_net(d.read_config()?, net)?,
        (None, Some(net)) => {
            anyhow::ensure!(
                baseline.is_some(),
                "--net without --run evaluates a baseline: add --baseline NAME ({})",
                Baseline::NAMES
            );
            ConfigArgs {
                net: Some(net.clone()),
                ..Default::default()
            }
            .resolve()?
        }
        (None, None) => anyhow::bail!("give --run RUN or --net NET"),
    };
    let checkpoint = match (&baseline, &dir) {
        (Some(_), _) => None,
        (None, Some(dir)) => Some(match &args.checkpoint {
            Some(c) if c.is_file() => c.clone(),
            Some(c) => anyhow::bail!("checkpoint {} does not exist", c.display()),
            None => dir.require_last_checkpoint()?,
        }),
        (None, None) => unreachable!("--net requires a baseline (checked above)"),
    };
    let tag = match (&checkpoint, &baseline) {
        (_, Some(b)) => b.to_string().replace(':', "-"),
        (Some(c), None) => c
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "checkpoint".into()),
        (None, None) => "checkpoint".into(),
    };
    let mode = if args.stochastic {
        ActMode::Sample
    } else {
        ActMode::Deterministic
    };
    let tag = if args.stochastic {
        format!("{tag}-stochastic")
    } else {
        tag
    };
    // The run's own evaluations keep their names; one on another net says which.
    let file_tag = match (&dir, &config.env.net) {
        (Some(_), Some(net)) if args.net.is_some() => {
            format!("{tag}-on-{}", factory::net_stem(Path::new(net)))
        }
        _ => tag.clone(),
    };
    let out_dir = dir
        .as_ref()
        .map_or_else(|| PathBuf::from("."), |d| d.root().to_path_buf());
    let json_path = match &args.out {
        Some(out) => out.clone(),
        None => {
            let path = out_dir.join(format!("eval-{file_tag}-s{}.json", args.seed));
            refuse_to_replace_another_nets_report(&path, &serde_json::json!(config.env.net))?;
            path
        }
    };
    let counts: Vec<Option<usize>> = if args.agents.is_empty() {
        vec![None]
    } else {
        args.agents.iter().copied().map(Some).collect()
    };
    let mut reports = Vec::new();
    for agents in counts {
        let mut spec = config.evaluation_env_spec();
        spec.end_at_horizon = args.end == EpisodeEnd::Horizon;
        if agents.is_some() {
            spec.agents = agents;
        }
        let shown = agents.or(config.env.agents);
        eprintln!(
            "evaluating {tag} on {} with {} agents, {} episodes, {} episode end",
            spec.source.short_name(),
            shown.map_or("the scenario's".to_string(), |a| a.to_string()),
            args.episodes,
            args.end.name()
        );
        let mut env = build_envs(&spec, 1)?.remove(0);
        let mut progress = EvalProgress::new(args.episodes);
        let report = match (&checkpoint, baseline) {
            (_, Some(b)) => {
                let gauge = env.driver_gauge();
                evaluate_baseline(
                    &mut env,
                    b,
                    gauge,
                    shown,
                    args.episodes,
                    args.seed,
                    &mut progress,
                )?
            }
            (Some(c), None) => evaluate_checkpoint(
                &mut env,
                c,
                shown,
                args.episodes,
                args.seed,
                mode,
                &mut progress,
            )?,
            (None, None) => unreachable!("a checkpoint or a baseline"),
        };
        reports.push(report);
    }
    print!("{}", EvalReport::table(&reports));

    let json = serde_json::json!({
        "run": dir.as_ref().map(|d| d.root()),
        "net": config.env.net,
        "checkpoint": checkpoint,
        "seed": args.seed,
        "episodes": args.episodes,
        "episode_end": args.end.name(),
        "results": reports,
    });
    write_atomically(
        &json_path,
        serde_json::to_string_pretty(&json)
            .expect("reports serialise")
            .as_bytes(),
    )
    .with_context(|| format!("writing {}", json_path.display()))?;
    println!("wrote {}", json_path.display());

    if reports.len() > 1 {
        let points: Vec<GeneralisationPoint> = reports
            .iter()
            .map(|r| GeneralisationPoint {
                agents: r.agents.unwrap_or(0),
                success_rate: r.success_rate.mean,
                safety: r.safety.mean,
                efficiency: r.efficiency.mean,
            })
            .collect();
        let stem = format!("generalization-{file_tag}-s{}", args.seed);
        let csv_path = out_dir.join(format!("{stem}.csv"));
        let mut csv = String::from(
            "agents,episodes,success_rate,success_std,safety,safety_std,efficiency,efficiency_std\n",
        );
        for r in &reports {
            csv.push_str(&format!(
                "{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}\n",
                r.agents.unwrap_or(0),
                r.episodes,
                r.success_rate.mean,
                r.success_rate.std,
                r.safety.mean,
                r.safety.std,
                r.efficiency.mean,
                r.efficiency.std
            ));
        }
        write_atomically(&csv_path, csv.as_bytes())
            .with_context(|| format!("writing {}", csv_path.display()))?;
        let png_path = out_dir.join(format!("{stem}.png"));
        let title = format!(
            "{tag} ({}) on {}",
            reports[0].algorithm,
            config.env_spec().source.short_name()
        );
        generalisation_curve(&png_path, &title, &points)?;
        println!("wrote {}", csv_path.display());
        println!("wrote {}", png_path.display());
    }
    Ok(())
}

/// `eval --run R --net N`: the run's config with N as its net, keeping or dropping the run's
/// scenario spec by [`keeps_scenario_spec`] (said on stderr when dropped).
fn on_another_net(mut config: RunConfig, net: &str) -> anyhow::Result<RunConfig> {
    let recorded = net_arg::record(net)?;
    if !keeps_scenario_spec(config.env.net.as_deref(), &recorded) {
        if let Some(spec) = config.env.scenario.take() {
            let instead = match factory::scenario_kind_of(&recorded) {
                Some(kind) => format!("the {} scenario's built-in one", kind.name()),
                None if recorded == factory::SYNTHETIC => "none (the synthetic track)".into(),
                None => "the generic one".into(),
            };
            eprintln!(
                "scenario spec: the run's {} is for its own net, not {recorded}: {instead} instead",
                spec.display()
            );
        }
    }
    config.env.net = Some(recorded);
    Ok(config)
}

/// Whether a run's scenario spec (spawn edges, destinations: written for its net's edges)
/// still applies on `net`: on the run's own net, and on another net of the same scenario
/// (its file named as the scenario, e.g. a scenario's net kept from before a change in
/// `docs/results/nets/`), whose edges are the scenario's. Any other net gets its own.
fn keeps_scenario_spec(run_net: Option<&str>, net: &str) -> bool {
    let kind = factory::scenario_kind_of(net);
    run_net == Some(net) || (kind.is_some() && kind == run_net.and_then(factory::scenario_kind_of))
}

/// A default report path that holds an evaluation on another net (two nets with one file
/// name, e.g. a scenario's net and its kept older version) is refused, not overwritten.
fn refuse_to_replace_another_nets_report(
    path: &Path,
    net: &serde_json::Value,
) -> anyhow::Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let theirs = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("net").cloned())
        .unwrap_or(serde_json::Value::Null);
    anyhow::ensure!(
        &theirs == net,
        "{} holds an evaluation on net {theirs}, this one is on {net}: pass --out to keep both",
        path.display()
    );
    Ok(())
}

/// A progress line on stderr: at each episode's end and every few seconds in between.
struct EvalProgress {
    episodes: usize,
    started: Instant,
    last_line: Instant,
    env_steps: u64,
    finished_episodes: usize,
}

impl EvalProgress {
    const EVERY: Duration = Duration::from_secs(5);

    fn new(episodes: usize) -> Self {
        let now = Instant::now();
        EvalProgress {
            episodes,
            started: now,
            last_line: now,
            env_steps: 0,
            finished_episodes: 0,
        }
    }
}

impl<E> EpisodeObserver<E> for EvalProgress {
    fn after_step(&mut self, _env: &mut E, step: &ObservedStep<'_>) -> ObserverResult {
        self.env_steps += 1;
        if step.episode_done {
            self.finished_episodes += 1;
        }
        if step.episode_done || self.last_line.elapsed() >= Self::EVERY {
            self.last_line = Instant::now();
            let rate = self.env_steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            eprintln!(
                "  episode {}/{} done, step {} of episode {}, {rate:.0} env steps/s",
                self.finished_episodes,
                self.episodes,
                step.episode_step,
                step.episode + 1
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::keeps_scenario_spec;

    #[test]
    fn a_runs_scenario_spec_stays_on_its_own_scenario_only() {
        let run = Some("/work/main/sumo_nets/intersection.net.xml");
        // An older version of the scenario's net, or the bundled one by name: its edges.
        assert!(keeps_scenario_spec(
            run,
            "/work/main/docs/results/nets/intersection-keyhole/intersection.net.xml"
        ));
        assert!(keeps_scenario_spec(run, "intersection"));
        // Another scenario, a net of the user's, the synthetic track: not its edges.
        assert!(!keeps_scenario_spec(run, "parking"));
        assert!(!keeps_scenario_spec(run, "/home/me/town.net.xml"));
        assert!(!keeps_scenario_spec(run, "synthetic"));
        // A run on a net of the user's keeps its spec on that net, and nowhere else.
        let own = Some("/home/me/town.net.xml");
        assert!(keeps_scenario_spec(own, "/home/me/town.net.xml"));
        assert!(!keeps_scenario_spec(own, "/home/me/town-v2.net.xml"));
        assert!(!keeps_scenario_spec(own, "intersection"));
        assert!(!keeps_scenario_spec(None, "intersection"));
    }
}
