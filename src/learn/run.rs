//! Training runs on disk: the run config (TOML: `[run]`, `[env]`, `[learn]`), the run
//! folder ([`RunDir`]), the `progress.csv` writer ([`ProgressWriter`]) and a
//! [`TrainSession`] that ties a [`Trainer`] to its folder (rows, checkpoints, plot).
//!
//! Run folder layout:
//!
//! ```text
//! RUN/config.toml                resolved config (run + env + learn), written atomically
//! RUN/progress.csv               one row per iteration, flushed after each
//! RUN/train.lock                 locked by the running trainer, which wrote its pid in it
//! RUN/learning_curve.png         success rate and mean reward vs env steps (atomic)
//! RUN/checkpoints/last.ckpt      the latest checkpoint (atomic)
//! RUN/checkpoints/iter-NNNNNN.ckpt  every `run.checkpoint_every` iterations
//! RUN/eval-*.json, generalization-*.{csv,png}   written by `eval`
//! ```

use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::checkpoint::write_atomically;
use super::metrics::ProgressRow;
use super::plot;
use super::trainer::Trainer;
use super::{LearnConfig, LearnError};
use crate::env::api::ParallelEnv;
use crate::env::factory::{EnvSource, EnvSpec};
use crate::env::reward::RewardOverrides;
use crate::scenario::ScenarioKind;

/// Errors of run configs and run folders. Each message is complete in itself (no
/// [`source`](std::error::Error::source) chain), so printing it once says it all.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot read config {path}: {error}")]
    ConfigRead {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The TOML does not parse or does not fit the schema; `key` is the offending key
    /// (dotted, e.g. `learn.ppo.train_batch`) when it could be located.
    #[error("config {origin}: key `{key}`: {message}")]
    ConfigKey {
        origin: String,
        key: String,
        message: String,
    },
    #[error("config {origin}: {message}")]
    ConfigParse { origin: String, message: String },
    #[error(
        "run folder {0} already holds a run with checkpoints; use --resume {0} to continue it \
         or choose another --out"
    )]
    RunExists(PathBuf),
    /// Another trainer holds the folder's lock file.
    #[error(
        "run folder {path} is in use by another trainer ({holder}); wait for it to finish, \
         stop it, or choose another folder"
    )]
    Locked { path: PathBuf, holder: String },
    #[error("run folder {0} does not exist")]
    RunMissing(PathBuf),
    #[error("{path} is not a run folder: {what} is missing")]
    NotARun { path: PathBuf, what: String },
    #[error("cannot write {path}: {error}")]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("cannot read {path}: {reason}")]
    Read { path: PathBuf, reason: String },
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error("cannot draw {path}: {message}")]
    Plot { path: PathBuf, message: String },
}

/// Run-level settings (`[run]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSettings {
    /// Train until this many environment steps (summed over the envs) are done.
    pub steps: u64,
    /// Environments stepped side by side (K); the batch is split evenly between them.
    pub envs: usize,
    /// Write a numbered checkpoint every this many iterations (0: only `last.ckpt`, which
    /// is written after every iteration).
    pub checkpoint_every: u64,
    /// Keep at most this many numbered checkpoints, the newest (0: keep all).
    pub keep_checkpoints: usize,
    /// Redraw the learning curve every this many iterations (and at the end).
    pub plot_every: u64,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            steps: 1_000_000,
            envs: 1,
            checkpoint_every: 50,
            keep_checkpoints: 0,
            plot_every: 5,
        }
    }
}

/// Environment settings (`[env]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct EnvSettings {
    /// A `.net.xml` path, or `synthetic` for the synthetic test track.
    pub net: Option<String>,
    /// A scenario spec (TOML, `configs/scenarios/`); default: built in for the four
    /// scenarios, generic for any other net.
    pub scenario: Option<PathBuf>,
    /// Number of agents; default: the scenario's (CoPO's 20/40/10/30).
    pub agents: Option<usize>,
    /// Episode horizon in steps; default: the scenario's (1000).
    pub horizon: Option<usize>,
    /// `[env.reward]`: changes to the scenario's reward (`crash_penalty`, ...; SUMO nets
    /// only). Left out of `config.toml` when empty.
    #[serde(skip_serializing_if = "RewardOverrides::is_empty")]
    pub reward: RewardOverrides,
    /// Lidar scans per observation (1, the reference, to 8: the current one and the
    /// previous steps'; SUMO nets only). Left out of `config.toml` when unset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lidar_frames: Option<usize>,
    /// Truncate every agent still driving at the horizon (the rule of every run before
    /// 2026-12-22); by default the agents on the road at the horizon drive on until they
    /// finish, as in the reference. Left out of `config.toml` when false.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub end_at_horizon: bool,
}

/// A whole run config: `[run]`, `[env]` and `[learn]` (the learner's [`LearnConfig`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    pub run: RunSettings,
    pub env: EnvSettings,
    pub learn: LearnConfig,
}

/// The shipped run configs, one per scenario (`configs/<name>.toml`), built in so
/// `train --net sumo_nets/tollgate.net.xml` needs no `--config`.
pub fn builtin_config_text(kind: ScenarioKind) -> Option<&'static str> {
    Some(match kind {
        ScenarioKind::Bottleneck => include_str!("../../configs/bottleneck.toml"),
        ScenarioKind::Tollgate => include_str!("../../configs/tollgate.toml"),
        ScenarioKind::Parking => include_str!("../../configs/parking.toml"),
        ScenarioKind::Intersection => include_str!("../../configs/intersection.toml"),
        _ => return None,
    })
}

/// The dotted key at byte `offset` of a TOML text: the last `[section]` header before
/// it plus the key on its line.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = &text[..offset.min(text.len())];
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line = text[line_start..].lines().next().unwrap_or("");
    let key = line.split('=').next()?.trim();
    let section = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    if key.is_empty() || key.starts_with('[') {
        return section;
    }
    Some(match section {
        Some(s) => format!("{s}.{key}"),
        None => key.to_string(),
    })
}

impl RunConfig {
    /// Parses a run config; `origin` (a file name) is named in every error.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, RunError> {
        toml::from_str(text).map_err(|e| {
            let message = e.message().to_string();
            match e.span().and_then(|s| key_at(text, s.start)) {
                Some(key) => RunError::ConfigKey {
                    origin: origin.to_string(),
                    key,
                    message,
                },
                None => RunError::ConfigParse {
                    origin: origin.to_string(),
                    message: e.to_string(),
                },
            }
        })
    }

    /// Reads and parses a run config file.
    pub fn from_file(path: &Path) -> Result<Self, RunError> {
        let text = std::fs::read_to_string(path).map_err(|error| RunError::ConfigRead {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The built-in config of one of the four scenarios.
    pub fn builtin(kind: ScenarioKind) -> Option<Self> {
        let text = builtin_config_text(kind)?;
        Some(
            Self::from_toml_str(text, &format!("configs/{}.toml", kind.name()))
                .expect("shipped configs parse (tested)"),
        )
    }

    /// Validates every value (`origin` is named in errors); returns the resolved config.
    pub fn resolve(mut self, origin: &str) -> Result<Self, RunError> {
        let invalid = |key: &str, message: String| RunError::ConfigKey {
            origin: origin.to_string(),
            key: key.to_string(),
            message,
        };
        if self.run.envs == 0 {
            return Err(invalid("run.envs", "must be >= 1".into()));
        }
        if self.run.steps == 0 {
            return Err(invalid("run.steps", "must be >= 1".into()));
        }
        if self.run.plot_every == 0 {
            return Err(invalid("run.plot_every", "must be >= 1".into()));
        }
        if self.env.net.as_deref().is_none_or(str::is_empty) {
            return Err(invalid(
                "env.net",
                "no environment: pass --net or set env.net (a .net.xml path or `synthetic`)".into(),
            ));
        }
        if self.env.agents == Some(0) {
            return Err(invalid("env.agents", "must be >= 1".into()));
        }
        self.learn = match self.learn.resolve() {
            Ok(l) => l,
            Err(LearnError::Config(msg)) => {
                let key = msg.split_whitespace().next().unwrap_or("learn").to_string();
                return Err(invalid(&format!("learn.{key}"), msg));
            }
            Err(e) => return Err(e.into()),
        };
        Ok(self)
    }

    /// The environment this config asks for.
    pub fn env_spec(&self) -> EnvSpec {
        EnvSpec {
            source: EnvSource::from_net(
                self.env.net.as_deref().unwrap_or_default(),
                self.env.scenario.clone(),
            ),
            agents: self.env.agents,
            horizon: self.env.horizon,
            reward: self.env.reward,
            lidar_frames: self.env.lidar_frames,
            end_at_horizon: self.env.end_at_horizon,
            seed: self.learn.seed,
        }
    }

    /// The environment the run's policy is evaluated on (`eval`, `replay`, `export-fcd`): the
    /// run's, under the reference's episode end whatever end it trained with
    /// (`[env] end_at_horizon` is a training setting), so that evaluations compare with the
    /// reference's numbers.
    pub fn evaluation_env_spec(&self) -> EnvSpec {
        EnvSpec {
            end_at_horizon: false,
            ..self.env_spec()
        }
    }

    /// The config as TOML (the run folder's `config.toml`).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a RunConfig always serialises")
    }
}

/// A run folder (layout in the module doc).
#[derive(Debug, Clone)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    /// Creates a run folder (and its parents) for a new run. Fails if it already holds a
    /// run with a checkpoint; a run that stopped before its first checkpoint (only
    /// `config.toml` and `progress.csv`, see [`RunDir::is_unfinished`]) is started over by
    /// [`TrainSession::start`]. An unwritable folder fails here or at
    /// [`RunDir::write_config`].
    pub fn create(root: &Path) -> Result<Self, RunError> {
        let dir = Self {
            root: root.to_path_buf(),
        };
        if dir.has_checkpoints() {
            return Err(RunError::RunExists(root.to_path_buf()));
        }
        std::fs::create_dir_all(dir.checkpoints_dir()).map_err(|source| RunError::Write {
            path: dir.checkpoints_dir(),
            error: source,
        })?;
        Ok(dir)
    }

    /// Whether any checkpoint (`last.ckpt` or a numbered one) is in the folder.
    pub fn has_checkpoints(&self) -> bool {
        self.last_checkpoint_path().is_file() || !self.numbered_checkpoints().is_empty()
    }

    /// Whether the folder holds a run that stopped before its first checkpoint (SUMO
    /// rejected the net, the trainer was killed, the disk was full): `config.toml` or
    /// `progress.csv`, but no checkpoint. Nothing in it can be resumed; training it starts
    /// it over.
    pub fn is_unfinished(&self) -> bool {
        (self.config_path().is_file() || self.progress_path().is_file()) && !self.has_checkpoints()
    }

    /// `RUN/train.lock`: held (flock) by the trainer of this folder, with its pid inside.
    pub fn lock_path(&self) -> PathBuf {
        self.root.join("train.lock")
    }

    /// Takes the folder's lock, or fails naming the trainer that holds it. The kernel
    /// releases it when the holder exits, however it exits (kill -9 included), so a lock
    /// is never stale.
    pub fn lock(&self) -> Result<RunLock, RunError> {
        let path = self.lock_path();
        let write_err = |source| RunError::Write {
            path: path.clone(),
            error: source,
        };
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(write_err)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let pid = std::fs::read_to_string(&path).unwrap_or_default();
                let holder = match pid.trim() {
                    "" => "its pid is not written yet".to_string(),
                    pid => format!("pid {pid}"),
                };
                return Err(RunError::Locked {
                    path: self.root.clone(),
                    holder,
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(write_err(e)),
        }
        file.set_len(0)
            .and_then(|_| writeln!(file, "{}", std::process::id()))
            .and_then(|_| file.flush())
            .map_err(write_err)?;
        Ok(RunLock { file })
    }

    /// Opens an existing run folder (it must hold `config.toml`).
    pub fn open(root: &Path) -> Result<Self, RunError> {
        if !root.is_dir() {
            return Err(RunError::RunMissing(root.to_path_buf()));
        }
        let dir = Self {
            root: root.to_path_buf(),
        };
        if !dir.config_path().is_file() {
            return Err(RunError::NotARun {
                path: root.to_path_buf(),
                what: "config.toml".into(),
            });
        }
        Ok(dir)
    }

    pub fn root(&self) -> &Path {
        &self.root
    }
    pub fn config_path(&self) -> PathBuf {
        self.root.join("config.toml")
    }
    pub fn progress_path(&self) -> PathBuf {
        self.root.join("progress.csv")
    }
    pub fn curve_path(&self) -> PathBuf {
        self.root.join("learning_curve.png")
    }
    pub fn checkpoints_dir(&self) -> PathBuf {
        self.root.join("checkpoints")
    }
    pub fn last_checkpoint_path(&self) -> PathBuf {
        self.checkpoints_dir().join("last.ckpt")
    }
    /// `checkpoints/iter-NNNNNN.ckpt`.
    pub fn numbered_checkpoint_path(&self, iteration: u64) -> PathBuf {
        self.checkpoints_dir()
            .join(format!("iter-{iteration:06}.ckpt"))
    }

    /// The last checkpoint, which must exist.
    pub fn require_last_checkpoint(&self) -> Result<PathBuf, RunError> {
        let p = self.last_checkpoint_path();
        if p.is_file() {
            Ok(p)
        } else {
            Err(RunError::NotARun {
                path: self.root.clone(),
                what: "checkpoints/last.ckpt (no training iteration finished)".into(),
            })
        }
    }

    /// Writes the resolved config atomically.
    pub fn write_config(&self, config: &RunConfig) -> Result<(), RunError> {
        let path = self.config_path();
        write_atomically(&path, config.to_toml_string().as_bytes())
            .map_err(|error| RunError::Write { path, error })
    }

    /// Reads the run's resolved config.
    pub fn read_config(&self) -> Result<RunConfig, RunError> {
        let path = self.config_path();
        RunConfig::from_file(&path)?.resolve(&path.display().to_string())
    }

    /// Numbered checkpoints, oldest first.
    pub fn numbered_checkpoints(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = std::fs::read_dir(self.checkpoints_dir())
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("iter-") && n.ends_with(".ckpt"))
            })
            .collect();
        out.sort();
        out
    }

    /// Deletes the oldest numbered checkpoints beyond `keep` (0: keep all).
    pub fn prune_checkpoints(&self, keep: usize) -> Result<(), RunError> {
        if keep == 0 {
            return Ok(());
        }
        let all = self.numbered_checkpoints();
        for p in &all[..all.len().saturating_sub(keep)] {
            std::fs::remove_file(p).map_err(|source| RunError::Write {
                path: p.clone(),
                error: source,
            })?;
        }
        Ok(())
    }
}

/// A run folder's lock (see [`RunDir::lock`]); dropping it empties the file and releases it.
#[derive(Debug)]
pub struct RunLock {
    file: std::fs::File,
}

impl Drop for RunLock {
    fn drop(&mut self) {
        // Still locked here: no other trainer can have written its pid yet.
        let _ = self.file.set_len(0);
        let _ = self.file.unlock();
    }
}

/// Parses one `progress.csv` line written by [`ProgressRow::csv_line`].
pub fn parse_progress_line(line: &str) -> Option<ProgressRow> {
    let f: Vec<&str> = line.trim().split(',').collect();
    let columns = ProgressRow::CSV_HEADER.split(',').count();
    // Rows of older versions: without the team columns, or with only some of them (a
    // missing cell reads as empty).
    if f.len() != ProgressRow::CSV_COLUMNS_BEFORE_TEAM
        && !(ProgressRow::CSV_COLUMNS_BEFORE_AGREEMENT..=columns).contains(&f.len())
    {
        return None;
    }
    let u = |i: usize| f[i].parse::<u64>().ok();
    let x = |i: usize| f[i].parse::<f64>().ok();
    // An optional cell (the episode means, the team columns): absent (an older row) or
    // empty is None, anything else must parse.
    let t = |i: usize| -> Option<Option<f64>> {
        match f.get(i) {
            None | Some(&"") => Some(None),
            Some(s) => s.parse::<f64>().ok().map(Some),
        }
    };
    Some(ProgressRow {
        iteration: u(0)?,
        env_steps: u(1)?,
        agent_steps: u(2)?,
        episodes: u(3)?,
        success_rate: t(4)?,
        safety: t(5)?,
        efficiency: t(6)?,
        mean_reward: x(7)?,
        policy_loss: x(8)?,
        value_loss: x(9)?,
        entropy: x(10)?,
        aux_loss: x(11)?,
        approx_kl: x(12)?,
        clip_fraction: x(13)?,
        kl: x(14)?,
        kl_coeff: x(15)?,
        explained_variance: x(16)?,
        steps_per_second: x(17)?,
        team: crate::learn::TeamStats {
            team_explained_variance: t(18)?,
            q_explained_variance: t(19)?,
            team_advantage_scale: t(20)?,
            team_advantage_corr: t(21)?,
            team_advantage_agreement: t(22)?,
            team_advantage_at_failures: t(23)?,
            team_q_agreement: t(24)?,
        },
    })
}

/// Appends rows to `progress.csv`, flushing after each, and keeps them for the plot.
pub struct ProgressWriter {
    path: PathBuf,
    file: std::fs::File,
    rows: Vec<ProgressRow>,
}

impl ProgressWriter {
    /// A new `progress.csv` with its header.
    pub fn create(path: &Path) -> Result<Self, RunError> {
        Self::with_rows(path, Vec::new())
    }

    /// Continues a `progress.csv` at a checkpoint of `iteration`: rows after it (written
    /// after the checkpoint by a run that was then interrupted) are dropped, so the file
    /// matches the resumed state. So is a torn last line (the trainer was killed or the
    /// disk filled up while appending it): a row is appended before its iteration's
    /// checkpoint is written, so a torn row is always past the checkpoint. A bad line
    /// anywhere else is an error. The file is rewritten atomically first.
    pub fn resume(path: &Path, iteration: u64) -> Result<Self, RunError> {
        let text = std::fs::read_to_string(path).map_err(|e| RunError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let lines: Vec<(usize, &str)> = text
            .lines()
            .enumerate()
            .skip(1)
            .filter(|(_, l)| !l.trim().is_empty())
            .collect();
        let mut rows = Vec::new();
        for (k, &(n, line)) in lines.iter().enumerate() {
            let Some(row) = parse_progress_line(line) else {
                if k + 1 == lines.len() {
                    break;
                }
                return Err(RunError::Read {
                    path: path.to_path_buf(),
                    reason: format!("line {} is not a progress row", n + 1),
                });
            };
            if row.iteration <= iteration {
                rows.push(row);
            }
        }
        Self::with_rows(path, rows)
    }

    fn with_rows(path: &Path, rows: Vec<ProgressRow>) -> Result<Self, RunError> {
        let write_err = |source| RunError::Write {
            path: path.to_path_buf(),
            error: source,
        };
        let mut text = format!("{}\n", ProgressRow::CSV_HEADER);
        for r in &rows {
            text.push_str(&r.csv_line());
            text.push('\n');
        }
        write_atomically(path, text.as_bytes()).map_err(write_err)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(write_err)?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            rows,
        })
    }

    /// Appends one row and flushes it to the OS.
    pub fn append(&mut self, row: &ProgressRow) -> Result<(), RunError> {
        writeln!(self.file, "{}", row.csv_line())
            .and_then(|_| self.file.flush())
            .map_err(|source| RunError::Write {
                path: self.path.clone(),
                error: source,
            })?;
        self.rows.push(row.clone());
        Ok(())
    }

    /// Every row so far (resumed ones included).
    pub fn rows(&self) -> &[ProgressRow] {
        &self.rows
    }
}

/// A trainer bound to its run folder: each [`TrainSession::iterate`] trains one
/// iteration, appends the row, writes `last.ckpt` (and a numbered checkpoint every
/// `run.checkpoint_every`) and redraws the learning curve every `run.plot_every`.
pub struct TrainSession<E: ParallelEnv> {
    pub trainer: Trainer<E>,
    pub dir: RunDir,
    pub config: RunConfig,
    progress: ProgressWriter,
    /// Held while the session lives: one trainer per folder.
    _lock: RunLock,
}

impl<E: ParallelEnv + Send> TrainSession<E> {
    /// Starts a new run in `dir` (which [`RunDir::create`] made), under the folder's lock:
    /// writes `config.toml` and the `progress.csv` header before any training, so an
    /// unwritable folder fails at once. A run there that stopped before its first
    /// checkpoint is replaced (its stale learning curve removed).
    pub fn start(dir: RunDir, config: RunConfig, envs: Vec<E>) -> Result<Self, RunError> {
        let lock = dir.lock()?;
        Self::start_locked(dir, lock, config, envs)
    }

    /// [`TrainSession::start`] with the folder's lock already taken (by [`RunDir::lock`]),
    /// e.g. to say what the folder holds before building the envs.
    pub fn start_locked(
        dir: RunDir,
        lock: RunLock,
        config: RunConfig,
        envs: Vec<E>,
    ) -> Result<Self, RunError> {
        // Checked again under the lock: another trainer may have checkpointed meanwhile.
        if dir.has_checkpoints() {
            return Err(RunError::RunExists(dir.root.clone()));
        }
        Self::start_over(dir, lock, config, envs)
    }

    fn start_over(
        dir: RunDir,
        lock: RunLock,
        config: RunConfig,
        envs: Vec<E>,
    ) -> Result<Self, RunError> {
        let curve = dir.curve_path();
        if curve.is_file() {
            std::fs::remove_file(&curve).map_err(|source| RunError::Write {
                path: curve.clone(),
                error: source,
            })?;
        }
        dir.write_config(&config)?;
        let progress = ProgressWriter::create(&dir.progress_path())?;
        let trainer = Trainer::with_envs(envs, config.learn.clone())?;
        Ok(Self {
            trainer,
            dir,
            config,
            progress,
            _lock: lock,
        })
    }

    /// Resumes a run from `checkpoints/last.ckpt`, under the folder's lock. `config` is the
    /// run's config (possibly with a raised `run.steps`); the learner config comes from the
    /// checkpoint. A run that stopped before its first checkpoint
    /// ([`RunDir::is_unfinished`]) has nothing to resume: it starts over with `config`.
    pub fn resume(dir: RunDir, config: RunConfig, envs: Vec<E>) -> Result<Self, RunError> {
        let lock = dir.lock()?;
        Self::resume_locked(dir, lock, config, envs)
    }

    /// [`TrainSession::resume`] with the folder's lock already taken.
    pub fn resume_locked(
        dir: RunDir,
        lock: RunLock,
        config: RunConfig,
        envs: Vec<E>,
    ) -> Result<Self, RunError> {
        if dir.is_unfinished() {
            return Self::start_over(dir, lock, config, envs);
        }
        let ckpt = dir.require_last_checkpoint()?;
        let trainer = Trainer::resume_with_envs(envs, &ckpt)?;
        let progress = ProgressWriter::resume(&dir.progress_path(), trainer.iteration())?;
        dir.write_config(&config)?;
        Ok(Self {
            trainer,
            dir,
            config,
            progress,
            _lock: lock,
        })
    }

    /// Environment steps done (summed over the envs).
    pub fn env_steps(&self) -> u64 {
        self.trainer.counters().env_steps
    }

    /// Whether `run.steps` is reached.
    pub fn finished(&self) -> bool {
        self.env_steps() >= self.config.run.steps
    }

    /// The rows so far.
    pub fn rows(&self) -> &[ProgressRow] {
        self.progress.rows()
    }

    /// One iteration with its bookkeeping (see the type doc).
    pub fn iterate(&mut self) -> Result<ProgressRow, RunError> {
        let row = self.trainer.iterate()?;
        self.progress.append(&row)?;
        self.trainer
            .save_checkpoint(&self.dir.last_checkpoint_path())?;
        let every = self.config.run.checkpoint_every;
        if every > 0 && row.iteration % every == 0 {
            self.trainer
                .save_checkpoint(&self.dir.numbered_checkpoint_path(row.iteration))?;
            self.dir
                .prune_checkpoints(self.config.run.keep_checkpoints)?;
        }
        if row.iteration % self.config.run.plot_every == 0 || self.finished() {
            self.plot()?;
        }
        Ok(row)
    }

    /// Redraws `learning_curve.png`.
    pub fn plot(&self) -> Result<(), RunError> {
        let title = format!(
            "{} on {}",
            self.config.learn.algorithm,
            self.config.env_spec().source.short_name()
        );
        plot::learning_curve(&self.dir.curve_path(), &title, self.progress.rows())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_at_names_the_section_and_key() {
        let text = "[run]\nsteps = 5\n[learn.ppo]\ntrain_batch = \"x\"\n";
        let off = text.find("\"x\"").unwrap();
        assert_eq!(key_at(text, off).as_deref(), Some("learn.ppo.train_batch"));
        assert_eq!(key_at(text, 7).as_deref(), Some("run.steps"));
    }

    #[test]
    fn progress_lines_round_trip() {
        let row = ProgressRow {
            iteration: 3,
            env_steps: 300,
            success_rate: Some(0.25),
            ..Default::default()
        };
        let back = parse_progress_line(&row.csv_line()).unwrap();
        assert_eq!(back.iteration, 3);
        assert_eq!(back.env_steps, 300);
        assert_eq!(back.success_rate, Some(0.25));
        // No episode ended: empty cells, not a 0 that reads as a failed episode.
        let idle = ProgressRow::default();
        assert!(
            idle.csv_line().starts_with("0,0,0,0,,,,"),
            "{}",
            idle.csv_line()
        );
        assert_eq!(parse_progress_line(&idle.csv_line()), Some(idle));
        assert_eq!(back.team, crate::learn::TeamStats::default());
        let team = crate::learn::TeamStats {
            team_explained_variance: Some(0.5),
            q_explained_variance: Some(-0.25),
            team_advantage_scale: None,
            team_advantage_corr: Some(0.125),
            team_advantage_agreement: Some(-0.5),
            team_advantage_at_failures: Some(1.5),
            team_q_agreement: Some(0.75),
        };
        let row = ProgressRow { team, ..row };
        assert_eq!(parse_progress_line(&row.csv_line()).unwrap().team, team);
        // A row written before the team columns existed still parses (a run resumed
        // across the change), with no team values; a bad team cell does not.
        let old = row.csv_line();
        let old: Vec<&str> = old
            .split(',')
            .take(ProgressRow::CSV_COLUMNS_BEFORE_TEAM)
            .collect();
        let back = parse_progress_line(&old.join(",")).unwrap();
        assert_eq!((back.iteration, back.team), (3, Default::default()));
        assert!(parse_progress_line(&format!("{},x,,,", old.join(","))).is_none());
        // Rows written before the agreement column, with it but before the failure column
        // (commit 33d2cad), and before the Q_tot reference: the columns they have, the
        // rest empty.
        let line = row.csv_line();
        let cells: Vec<&str> = line.split(',').collect();
        let before_agreement = crate::learn::TeamStats {
            team_advantage_agreement: None,
            team_advantage_at_failures: None,
            team_q_agreement: None,
            ..team
        };
        let before_failures = crate::learn::TeamStats {
            team_advantage_at_failures: None,
            team_q_agreement: None,
            ..team
        };
        let before_q_agreement = crate::learn::TeamStats {
            team_q_agreement: None,
            ..team
        };
        for (columns, expected) in [
            (ProgressRow::CSV_COLUMNS_BEFORE_AGREEMENT, before_agreement),
            (
                ProgressRow::CSV_COLUMNS_BEFORE_AGREEMENT + 1,
                before_failures,
            ),
            (
                ProgressRow::CSV_COLUMNS_BEFORE_Q_AGREEMENT,
                before_q_agreement,
            ),
        ] {
            let back = parse_progress_line(&cells[..columns].join(",")).unwrap();
            assert_eq!(back.team, expected, "{columns} columns");
        }
    }
}
