//! `traco-sumo env inspect`: a picture of what one agent perceives at one step (the net, the
//! cars, the ego's lidar rays and detectors), and its observation section by section.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};
use traco_sumo::env::api::AgentId;
use traco_sumo::env::factory::{build_envs, AnyEnv};
use traco_sumo::env::inspect::{draw_png, Perception};
use traco_sumo::learn::collector::{EpisodeObserver, ObservedStep, ObserverResult};
use traco_sumo::learn::eval::{load_policy, Baseline, ScriptedPolicy};
use traco_sumo::learn::run::RunDir;
use traco_sumo::learn::trainer::evaluate;
use traco_sumo::learn::{ActMode, LearnConfig, Learner};

use super::train::ConfigArgs;

/// Look inside the environment.
#[derive(Debug, Args)]
pub struct EnvArgs {
    #[command(subcommand)]
    pub command: EnvCommand,
}

#[derive(Debug, Subcommand)]
pub enum EnvCommand {
    /// Draw what one agent perceives at one step: the net, the cars, the ego's lidar rays
    /// (red where they hit), its side and lane-line detectors and the road borders they
    /// see, its next route checkpoints; print its observation section by section.
    Inspect(InspectArgs),
}

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The network (a path or a bundled scenario's name); default: the run's.
    #[arg(long, required_unless_present = "run")]
    pub net: Option<String>,
    /// Drive the agents with this run's policy (its last checkpoint, or --checkpoint).
    #[arg(long)]
    pub run: Option<PathBuf>,
    /// The checkpoint to drive with (default: RUN/checkpoints/last.ckpt).
    #[arg(long, requires = "run")]
    pub checkpoint: Option<PathBuf>,
    /// Drive the agents with a scripted baseline instead (random, idle, cruise:V, yield:V).
    #[arg(long, conflicts_with = "run", default_value = "cruise:4")]
    pub baseline: String,
    /// The episode's seed.
    #[arg(long, default_value_t = 1_000_000)]
    pub seed: u64,
    /// Steps to drive before the picture (0: the first observation).
    #[arg(long, default_value_t = 0)]
    pub step: u64,
    /// The agent to look at (e.g. agent3); default: the first one alive at that step.
    #[arg(long)]
    pub agent: Option<String>,
    /// The PNG to write.
    #[arg(long, default_value = "view.png")]
    pub out: PathBuf,
    /// Metres shown around the agent (the picture is square).
    #[arg(long, default_value_t = 90.0)]
    pub extent: f64,
    /// Picture size in pixels.
    #[arg(long, default_value_t = 900)]
    pub size: u32,
}

pub fn run(args: EnvArgs) -> anyhow::Result<()> {
    match args.command {
        EnvCommand::Inspect(a) => inspect(a),
    }
}

fn inspect(args: InspectArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.extent > 0.0 && args.size >= 64,
        "--extent must be > 0 and --size >= 64"
    );
    let dir = args.run.as_deref().map(RunDir::open).transpose()?;
    let config = match &dir {
        Some(d) => {
            let mut c = d.read_config()?;
            if let Some(net) = &args.net {
                c.env.net = Some(net.clone());
                c.env.scenario = None;
            }
            c
        }
        None => ConfigArgs {
            net: args.net.clone(),
            ..Default::default()
        }
        .resolve()?,
    };
    let mut env = build_envs(&config.env_spec(), 1)?.remove(0);
    let mut learner: Box<dyn Learner> = match &dir {
        Some(d) => {
            let path = match &args.checkpoint {
                Some(c) => c.clone(),
                None => d.require_last_checkpoint()?,
            };
            load_policy(
                &path,
                traco_sumo::env::api::ParallelEnv::observation_size(&env),
            )?
        }
        None => {
            let b: Baseline = args.baseline.parse()?;
            Box::new(ScriptedPolicy::new(b, env.driver_gauge())?)
        }
    };
    let mut view = Inspector {
        at_step: args.step,
        agent: args.agent.clone().map(AgentId),
        seen: None,
        looked: false,
    };
    let radius = LearnConfig::default().neighbourhood.radius;
    evaluate(
        &mut env,
        learner.as_mut(),
        1,
        args.seed,
        radius,
        ActMode::Deterministic,
        &mut view,
    )?;
    let perception = match view.seen {
        Some(p) => p?,
        None => anyhow::bail!(
            "the episode ended before step {} (or agent {} was not alive then)",
            args.step,
            args.agent.as_deref().unwrap_or("any")
        ),
    };
    let AnyEnv::Sumo(sumo) = &env else {
        anyhow::bail!("env inspect needs a SUMO network");
    };
    draw_png(
        sumo.core().scenario(),
        &perception,
        &args.out,
        args.size,
        args.extent,
    )
    .with_context(|| format!("drawing {}", args.out.display()))?;
    print!("{}", perception.describe());
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Takes the agent's perception after `at_step` steps (or at the reset for 0).
struct Inspector {
    at_step: u64,
    agent: Option<AgentId>,
    seen: Option<Result<Perception, traco_sumo::env::EnvError>>,
    /// The step came (whether or not the agent was alive then).
    looked: bool,
}

impl Inspector {
    fn look(&mut self, env: &AnyEnv) {
        let AnyEnv::Sumo(sumo) = env else {
            self.looked = true;
            return;
        };
        let core = sumo.core();
        let id = match &self.agent {
            Some(a) => a.clone(),
            None => match core.agents().into_iter().next() {
                Some(a) => a,
                None => {
                    self.looked = true;
                    return;
                }
            },
        };
        self.seen = core.perception(&id);
        self.looked = true;
    }
}

impl EpisodeObserver<AnyEnv> for Inspector {
    fn episode_started(&mut self, env: &mut AnyEnv, _agents: &[AgentId]) -> ObserverResult {
        if self.at_step == 0 {
            self.look(env);
        }
        Ok(())
    }

    fn after_step(&mut self, env: &mut AnyEnv, step: &ObservedStep<'_>) -> ObserverResult {
        if step.episode_step == self.at_step {
            self.look(env);
        }
        Ok(())
    }

    fn done(&self) -> bool {
        self.looked
    }
}
