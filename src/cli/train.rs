//! `traco-sumo train`: train a learner, writing a run folder (see `traco_sumo::learn::run`).

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use traco_sumo::env::factory::{self, build_envs};
use traco_sumo::learn::metrics::{ProgressRow, TeamCriticWatch};
use traco_sumo::learn::run::{RunConfig, RunDir, TrainSession};
use traco_sumo::learn::{AlgorithmName, LearnConfig};

use super::net_arg;

/// Settings shared by `train` and `bench train`: which config, and what overrides it.
#[derive(Debug, Args, Clone, Default)]
pub struct ConfigArgs {
    /// The network: a bundled scenario by name (bottleneck, tollgate, parking,
    /// intersection; `tollgate.net.xml` works too), a .net.xml path (an existing file wins
    /// over a bundled name), or `synthetic` for the synthetic test track.
    #[arg(long)]
    pub net: Option<String>,
    /// Algorithm: ippo, mfpo, copo, traco or traco-nocaf.
    #[arg(long)]
    pub algo: Option<String>,
    /// A run config (TOML with [run], [env], [learn]); default: configs/<scenario>.toml
    /// (built in) for the four scenarios, built-in defaults otherwise.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Environment steps to train for (overrides run.steps).
    #[arg(long, value_parser = at_least_one::<u64>)]
    pub steps: Option<u64>,
    /// Seed (overrides learn.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Environments stepped side by side (overrides run.envs).
    #[arg(long, value_parser = at_least_one::<usize>)]
    pub envs: Option<usize>,
    /// Number of agents (overrides env.agents).
    #[arg(long, value_parser = at_least_one::<usize>)]
    pub agents: Option<usize>,
}

/// A count flag: 0 is refused by the flag's own name, not later as a config key.
fn at_least_one<T>(s: &str) -> Result<T, String>
where
    T: std::str::FromStr<Err = std::num::ParseIntError> + PartialEq + From<u8>,
{
    match s.parse::<T>() {
        Ok(n) if n == T::from(0) => Err("must be at least 1".to_string()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

impl ConfigArgs {
    /// The config file (or built-in config) with the flags applied, resolved. The net is
    /// resolved too (a file, or a bundled scenario: see `net_arg`), said on stderr, and
    /// recorded in the config in a form that works from any folder.
    pub fn resolve(&self) -> anyhow::Result<RunConfig> {
        let (mut config, origin) = match &self.config {
            Some(path) => (RunConfig::from_file(path)?, path.display().to_string()),
            None => match self.net.as_deref().and_then(factory::scenario_kind_of) {
                Some(kind) => {
                    let mut config =
                        RunConfig::builtin(kind).expect("the four scenarios have configs");
                    // Its `configs/scenarios/<name>.toml` is the built-in spec: do not look
                    // for that file relative to the working folder.
                    config.env.scenario = None;
                    (config, format!("configs/{}.toml (built in)", kind.name()))
                }
                None => (RunConfig::default(), "built-in defaults".to_string()),
            },
        };
        if let Some(net) = &self.net {
            if config.env.net.as_deref() != Some(net.as_str()) {
                // Another net: the config's scenario spec belonged to its own net.
                config.env.scenario = None;
                config.env.net = Some(net.clone());
            }
        }
        if let Some(net) = &config.env.net {
            config.env.net = Some(net_arg::record(net)?);
        }
        // A relative scenario spec is read from the working folder: recorded absolute, so the
        // run folder's config works from any folder, as its net does.
        if let Some(spec) = config.env.scenario.as_ref().filter(|p| p.is_relative()) {
            if let Ok(absolute) = std::fs::canonicalize(spec) {
                config.env.scenario = Some(absolute);
            }
        }
        if let Some(algo) = &self.algo {
            config.learn.algorithm = algo.parse::<AlgorithmName>()?;
        }
        if let Some(steps) = self.steps {
            config.run.steps = steps;
        }
        if let Some(seed) = self.seed {
            config.learn.seed = seed;
        }
        if let Some(envs) = self.envs {
            config.run.envs = envs;
        }
        if let Some(agents) = self.agents {
            config.env.agents = Some(agents);
        }
        Ok(config.resolve(&origin)?)
    }
}

/// Train a learner on a scenario (or continue a run with --resume).
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// The run folder; default runs/<scenario>-<algo>-s<seed>-<UTC timestamp>.
    #[arg(long, conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint (only --steps may change).
    #[arg(long, conflicts_with_all = ["net", "algo", "config", "seed", "envs", "agents"])]
    pub resume: Option<PathBuf>,
}

pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    let mut session = match &args.resume {
        Some(run) => resume(run, args.config.steps)?,
        None => start(&args)?,
    };
    let root = session.dir.root().to_path_buf();
    // The kernel is said because it changes the rounding: a run is reproduced bit for bit
    // only with the kernel it trained with (docs/benchmarks.md).
    eprintln!(
        "training {} on {} in {} ({} of {} env steps done), OpenBLAS kernel {}",
        session.config.learn.algorithm,
        session.config.env_spec().source.short_name(),
        root.display(),
        session.env_steps(),
        session.config.run.steps,
        traco_sumo::learn::blas::kernel_report()
    );
    let mut progress = Progress::new(session.config.run.steps, session.env_steps());
    let mut team_watch = team_critic_watch(&session.config.learn);
    while !session.finished() {
        let row = session
            .iterate()
            .with_context(|| format!("training run {}", root.display()))?;
        progress.update(&row);
        if let Some((watch, hint)) = &mut team_watch {
            if let Some(warning) = watch.observe(&row) {
                progress.note(&format!("warning: {warning}{hint}"));
            }
        }
    }
    progress.finish();
    session.plot()?;
    let last = session.rows().last().cloned().unwrap_or_default();
    // The last iteration that ended an episode: one that ended none has no value.
    let success = match ProgressRow::with_ended_episodes(session.rows())
        .last()
        .and_then(|r| r.success_rate)
    {
        Some(s) => format!("{s:.3}"),
        None => "-".to_string(),
    };
    println!(
        "run {}: {} iterations, {} env steps, {} episodes, last success rate {success}",
        root.display(),
        last.iteration,
        last.env_steps,
        last.episodes,
    );
    Ok(())
}

/// A watch on the team critic for the learners whose advantage uses it (TraCo's A^D, CoPO's
/// neighbourhood advantage), with what to try when it fits nothing.
fn team_critic_watch(learn: &LearnConfig) -> Option<(TeamCriticWatch, &'static str)> {
    let hint = match learn.algorithm {
        AlgorithmName::Traco if !learn.traco.team_value_norm => {
            "; `[learn.traco] team_value_norm = true` standardises its targets \
             (docs/learners.md, \"team critic's target scale\")"
        }
        AlgorithmName::Traco | AlgorithmName::Copo => "",
        _ => return None,
    };
    Some((TeamCriticWatch::default(), hint))
}

fn start(args: &TrainArgs) -> anyhow::Result<TrainSession<factory::AnyEnv>> {
    let config = args.config.resolve()?;
    // Build the envs before touching the disk: a bad net leaves no half-made run folder.
    let envs = build_envs(&config.env_spec(), config.run.envs)?;
    let out = match &args.out {
        Some(o) => o.clone(),
        None => default_run_dir(&config),
    };
    let dir = RunDir::create(&out)?;
    let lock = dir.lock()?;
    if dir.is_unfinished() {
        eprintln!(
            "note: {} holds a run that stopped before its first checkpoint; starting it over",
            out.display()
        );
    }
    Ok(TrainSession::start_locked(dir, lock, config, envs)?)
}

fn resume(run: &Path, steps: Option<u64>) -> anyhow::Result<TrainSession<factory::AnyEnv>> {
    let dir = RunDir::open(run)?;
    let lock = dir.lock()?;
    let mut config = dir.read_config()?;
    if dir.is_unfinished() {
        eprintln!(
            "note: {} stopped before its first checkpoint; nothing to resume, starting it over",
            run.display()
        );
    } else {
        dir.require_last_checkpoint()?;
    }
    if let Some(steps) = steps {
        config.run.steps = steps;
    }
    let envs = build_envs(&config.env_spec(), config.run.envs)?;
    Ok(TrainSession::resume_locked(dir, lock, config, envs)?)
}

fn default_run_dir(config: &RunConfig) -> PathBuf {
    PathBuf::from("runs").join(format!(
        "{}-{}-s{}-{}",
        config.env_spec().source.short_name(),
        config.learn.algorithm,
        config.learn.seed,
        utc_timestamp()
    ))
}

/// `YYYYmmdd-HHMMSS` in UTC.
fn utc_timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// A bar with steps/s and the success rate on a terminal; a plain line every 10 s
/// (and at the first and last iteration) otherwise.
pub struct Progress {
    bar: Option<ProgressBar>,
    total: u64,
    start: Instant,
    start_steps: u64,
    last_line: Option<Instant>,
    /// The success rate of the latest iteration in which episodes ended: most iterations
    /// end no episode, and their rows have no value.
    recent_success: Option<f64>,
}

impl Progress {
    /// A bar up to `total` env steps, `done` of them already run.
    pub fn new(total: u64, done: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} env steps ({eta}) {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_position(done);
            bar
        });
        Self {
            bar,
            total,
            start: Instant::now(),
            start_steps: done,
            last_line: None,
            recent_success: None,
        }
    }

    pub fn update(&mut self, row: &ProgressRow) {
        let rate = (row.env_steps.saturating_sub(self.start_steps)) as f64
            / self.start.elapsed().as_secs_f64().max(1e-9);
        self.recent_success = row.success_rate.or(self.recent_success);
        let success = match self.recent_success {
            Some(r) => format!("{r:.3}"),
            None => "-".to_string(),
        };
        let msg = format!(
            "{rate:.0} steps/s | success {success} (last episodes) | reward {:.3}",
            row.mean_reward
        );
        match &self.bar {
            Some(bar) => {
                bar.set_position(row.env_steps.min(self.total));
                bar.set_message(msg);
            }
            None => {
                let due = self
                    .last_line
                    .is_none_or(|t| t.elapsed() >= Duration::from_secs(10));
                if due || row.env_steps >= self.total {
                    eprintln!(
                        "iteration {} | {}/{} env steps | {} episodes | {msg}",
                        row.iteration, row.env_steps, self.total, row.episodes
                    );
                    self.last_line = Some(Instant::now());
                }
            }
        }
    }

    /// A line said beside the bar (above it on a terminal).
    pub fn note(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
