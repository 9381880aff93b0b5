//! Live replay in `sumo-gui`: the deterministic policy drives the cars, coloured by outcome
//! or by TraCo's order, optionally followed by the view, optionally recorded as numbered
//! PNG screenshots (one per step, `frame-000000.png`, ... for a video).
//!
//! Colours, tracking and screenshots are [`StepCommand`]s queued on the env, so they ride
//! in the step's own TraCI message: a replay step is one round trip, as in training.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::colors::{order_color, outcome_color, ColorBy, LIVE};
use super::{load, roll_out, OutcomeLog, Progress, ReplayError, RolloutSpec};
use crate::env::api::AgentId;
use crate::env::sumo::{StepCommand, SumoEnv};
use crate::learn::collector::{EpisodeObserver, ObservedStep, ObserverResult};
use crate::learn::metrics::EpisodeMetrics;
use crate::learn::{AlgorithmName, Decision};
use crate::traci::gui::DEFAULT_VIEW;
use crate::traci::Color;

/// sumo-gui view settings for nets whose `.sumocfg` names none: cars in the colour TraCI
/// gives them (vehicleMode 0), drawn as simple shapes (not the default triangles) and
/// 1.5x enlarged so they read at the zoom that shows a whole scenario.
pub const DEFAULT_VIEW_SETTINGS: &str = r#"<viewsettings>
    <scheme name="traco-replay">
        <vehicles vehicleMode="0" vehicleQuality="2" vehicle_minSize="1" vehicle_exaggeration="1.5" showBlinker="1"/>
    </scheme>
</viewsettings>
"#;

/// Options of a live replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    pub rollout: RolloutSpec,
    /// sumo-gui's `--delay`, milliseconds per step.
    pub delay_ms: u32,
    pub color_by: ColorBy,
    /// The agent id whose car the view follows (e.g. `a3`), in every episode.
    pub track: Option<String>,
    /// Save a screenshot per step into this folder.
    pub record: Option<PathBuf>,
    /// The GUI binary; `None` = `$SUMO_BINARY`, else `sumo-gui`.
    pub sumo_gui: Option<PathBuf>,
    /// sumo-gui's window size (also the screenshots' size).
    pub window_size: (u32, u32),
}

/// What a replay did.
#[derive(Debug, Clone)]
pub struct ReplayReport {
    pub algorithm: AlgorithmName,
    pub checkpoint: PathBuf,
    /// The colouring actually used (`Order` falls back to `Outcome` without a coordinator).
    pub color_by: ColorBy,
    pub episodes: Vec<EpisodeMetrics>,
    pub outcome_counts: BTreeMap<String, usize>,
    pub steps: u64,
    pub steps_per_second: f64,
    /// Screenshots requested (files SUMO was asked to write), in order.
    pub frames: Vec<PathBuf>,
    /// Whether the tracked agent was ever seen.
    pub tracked_seen: bool,
}

/// The algorithms whose decisions carry a coordinator order z in their context.
pub fn has_orders(algorithm: AlgorithmName) -> bool {
    matches!(algorithm, AlgorithmName::Traco | AlgorithmName::TracoNocaf)
}

/// The `.sumocfg` beside a net (`x.net.xml` -> `x.sumocfg`) if it names a
/// `gui-settings-file`: that file's path (resolved against the sumocfg's folder).
pub fn gui_settings_of(net: &Path) -> Option<PathBuf> {
    let name = net.file_name()?.to_str()?;
    let stem = name.trim_end_matches(".xml").trim_end_matches(".net");
    let cfg = net.with_file_name(format!("{stem}.sumocfg"));
    let text = std::fs::read_to_string(&cfg).ok()?;
    let at = text.find("<gui-settings-file")?;
    let rest = &text[at..];
    let v = rest.find("value=\"")? + 7;
    let end = rest[v..].find('"')?;
    let file = &rest[v..v + end];
    let path = cfg.parent().unwrap_or(Path::new(".")).join(file);
    path.is_file().then_some(path)
}

/// Runs the replay; see the module docs.
pub fn replay(options: &ReplayOptions) -> Result<ReplayReport, ReplayError> {
    let (_dir, run_config, checkpoint, mut env_config) = options.rollout.resolve()?;
    let (w, h) = options.window_size;
    if w < 64 || h < 64 {
        return Err(ReplayError::Invalid(format!(
            "window size {w}x{h} is too small (>= 64x64)"
        )));
    }
    if let Some(dir) = &options.record {
        std::fs::create_dir_all(dir).map_err(|e| ReplayError::io(dir, e))?;
    }
    env_config.gui = true;
    env_config.sumo_binary = options.sumo_gui.clone();
    let mut args = vec![
        "--delay".to_string(),
        options.delay_ms.to_string(),
        "--window-size".to_string(),
        format!("{w},{h}"),
    ];
    // The scenario's own view settings, else ours (kept until sumo-gui has quit).
    let view_dir = tempfile::tempdir().map_err(|e| ReplayError::io(&std::env::temp_dir(), e))?;
    let settings = match gui_settings_of(&env_config.net) {
        Some(s) => s,
        None => {
            let p = view_dir.path().join("view.xml");
            std::fs::write(&p, DEFAULT_VIEW_SETTINGS).map_err(|e| ReplayError::io(&p, e))?;
            p
        }
    };
    args.extend(["-g".to_string(), settings.display().to_string()]);
    env_config.extra_sumo_args.extend(args);
    let (mut env, mut policy) = load(&checkpoint, env_config, run_config)?;
    let mut color_by = options.color_by;
    if color_by == ColorBy::Order && !has_orders(policy.algorithm) {
        eprintln!(
            "note: {} has no coordinator orders; colouring by outcome instead",
            policy.algorithm.as_str()
        );
        color_by = ColorBy::Outcome;
    }
    let record = match &options.record {
        Some(d) => Some(d.canonicalize().map_err(|e| ReplayError::io(d, e))?),
        None => None,
    };
    let mut observer = LiveObserver {
        color_by,
        track: options.track.clone().map(AgentId),
        record,
        log: OutcomeLog::default(),
        colors: BTreeMap::new(),
        in_sumo: BTreeSet::new(),
        tracking: false,
        tracked_seen: false,
        frames: Vec::new(),
        screenshot_size: (w.min(i32::MAX as u32) as i32, h.min(i32::MAX as u32) as i32),
        progress: Progress::new("replay"),
        episode: 0,
        seed: 0,
    };
    let episodes = roll_out(
        &mut env,
        &mut policy,
        options.rollout.episodes,
        options.rollout.seed,
        &mut observer,
    )?;
    // TraCI close: sumo-gui writes the last screenshot and quits (--quit-on-end).
    env.close()?;
    drop(view_dir);
    Ok(ReplayReport {
        algorithm: policy.algorithm,
        checkpoint,
        color_by,
        episodes,
        outcome_counts: observer.log.counts(),
        steps: observer.progress.steps,
        steps_per_second: observer.progress.steps_per_second(),
        frames: observer.frames,
        tracked_seen: observer.tracked_seen,
    })
}

struct LiveObserver {
    color_by: ColorBy,
    track: Option<AgentId>,
    record: Option<PathBuf>,
    log: OutcomeLog,
    /// The colour last sent per agent (only changes are sent).
    colors: BTreeMap<AgentId, Color>,
    /// Agents that have taken a step (their car is in SUMO).
    in_sumo: BTreeSet<AgentId>,
    tracking: bool,
    tracked_seen: bool,
    frames: Vec<PathBuf>,
    /// Width and height of every screenshot (the window size).
    screenshot_size: (i32, i32),
    progress: Progress,
    episode: u64,
    seed: u64,
}

impl LiveObserver {
    fn set_color(&mut self, env: &mut SumoEnv, agent: &AgentId, color: Color) {
        if self.colors.get(agent) != Some(&color) {
            self.colors.insert(agent.clone(), color);
            env.queue_command(StepCommand::SetColor {
                agent: agent.clone(),
                color,
            });
        }
    }
}

impl EpisodeObserver<SumoEnv> for LiveObserver {
    fn before_reset(&mut self, _env: &mut SumoEnv, episode: u64, seed: u64) -> ObserverResult {
        self.episode = episode;
        self.seed = seed;
        Ok(())
    }

    fn episode_started(&mut self, _env: &mut SumoEnv, agents: &[AgentId]) -> ObserverResult {
        self.log.episode_started(self.episode, self.seed, agents);
        self.colors.clear();
        self.in_sumo.clear();
        self.tracking = false;
        Ok(())
    }

    fn before_step(
        &mut self,
        env: &mut SumoEnv,
        acting: &[AgentId],
        decisions: &[Decision],
    ) -> ObserverResult {
        for (id, d) in acting.iter().zip(decisions) {
            let color = match self.color_by {
                ColorBy::Order => order_color(&d.context.extra).unwrap_or(LIVE),
                ColorBy::Outcome => LIVE,
            };
            self.set_color(env, id, color);
        }
        if let Some(t) = &self.track {
            // Track once the car is in SUMO (it enters with its first step's message).
            if !self.tracking && self.in_sumo.contains(t) {
                env.queue_command(StepCommand::TrackVehicle {
                    view: DEFAULT_VIEW.to_string(),
                    agent: Some(t.clone()),
                });
                self.tracking = true;
                self.tracked_seen = true;
            }
        }
        if let Some(dir) = &self.record {
            let path = dir.join(format!("frame-{:06}.png", self.frames.len()));
            // The window's size, not the view's current one (-1): the first step can come
            // before sumo-gui has laid out its window, and then the view is 1x1 pixels.
            let (width, height) = self.screenshot_size;
            env.queue_command(StepCommand::Screenshot {
                view: DEFAULT_VIEW.to_string(),
                path: path.display().to_string(),
                width,
                height,
            });
            self.frames.push(path);
        }
        self.in_sumo.extend(acting.iter().cloned());
        Ok(())
    }

    fn after_step(&mut self, env: &mut SumoEnv, step: &ObservedStep<'_>) -> ObserverResult {
        self.log.after_step(step);
        for (id, o) in step.finished {
            // Crashed and out-of-road cars stand for a while: they show the colour.
            self.set_color(env, id, outcome_color(*o));
            if self.track.as_ref() == Some(id) {
                self.tracking = false;
            }
        }
        self.progress
            .step(step.episode, step.episode_step, step.alive.len());
        Ok(())
    }
}
