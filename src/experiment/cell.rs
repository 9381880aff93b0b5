//! The per-cell entry point (`traco-sumo experiment cell EXP --id CELL`), used alike by the
//! local runner and by each task of a SLURM array: it makes the cell's run folder with the
//! ordinary `train` and `eval` commands (it runs the `traco-sumo` binary itself), skips
//! every step already done, and resumes an interrupted training.
//!
//! Why killing it at any point loses nothing and does nothing twice:
//! - one process at a time per cell: an exclusive lock (`fcntl`) on `EXP/state/<cell>.lock`,
//!   released by the kernel when the holder dies (a local runner and a SLURM task can
//!   never both run a cell);
//! - the commands it starts die with it (`PR_SET_PDEATHSIG`), so no orphan keeps training
//!   while a rerun starts the cell again;
//! - `train` writes checkpoints atomically and resumes from `last.ckpt`, dropping the
//!   progress rows written after it; a run killed before its first checkpoint has trained
//!   nothing, and its folder is started afresh;
//! - `eval` writes its JSON atomically; the state file (written atomically after each step)
//!   records a step only after its command succeeded, so a killed step is simply rerun, and
//!   a rerun of a finished `train --resume` is a no-op.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write as _;
use std::os::unix::io::AsRawFd;
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use super::plan::{Cell, CellKind, ExperimentDir};
use super::training_log::TrainingLog;
use super::{read_file, write_file, ExperimentError};
use crate::learn::run::RunConfig;

/// What a cell's entry point has finished (`EXP/state/<cell>.json`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CellState {
    /// [`Cell::train_identity`] of the run in the folder, set before its first command (a
    /// folder started before cell configs named their algorithm keeps the identity of then
    /// until its cell runs again: [`Cell::is_same_training`]).
    pub identity: Option<String>,
    /// The step budget `train` last finished (`None`: not finished yet).
    pub trained_steps: Option<u64>,
    /// Finished evaluations: step name (`last`, `best`, `baseline`, `generalisation`) ->
    /// what was evaluated (checkpoint, episodes, seeds, training budget). A step whose key
    /// changed (more training, another checkpoint, other eval settings) is run again.
    pub evals: BTreeMap<String, String>,
    /// The eval JSON each step wrote, relative to the run folder.
    pub eval_files: BTreeMap<String, String>,
    /// What the cell is doing or did last: `train`, `eval last`, ..., `done`, `failed`.
    pub phase: String,
    /// Set when all steps are done for the cell as planned.
    pub done: bool,
    /// The error of the last attempt, if it failed.
    pub error: Option<String>,
    /// The process running the cell, and since when (Unix seconds).
    pub pid: Option<u32>,
    pub since: Option<u64>,
    /// The host running it (a SLURM node, or this machine).
    pub host: Option<String>,
}

impl CellState {
    /// Reads a state file; a missing one is the empty state.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        if !path.exists() {
            return Ok(Self::default());
        }
        let text = read_file(path)?;
        serde_json::from_str(&text).map_err(|e| ExperimentError::Read {
            path: path.to_path_buf(),
            reason: format!("not a cell state file: {e}"),
        })
    }

    fn save(&self, path: &Path) -> Result<(), ExperimentError> {
        let json = serde_json::to_string_pretty(self).expect("state serialises");
        write_file(path, json.as_bytes())
    }
}

/// An exclusive POSIX record lock (`fcntl(F_SETLK)`) on a cell's lock file, held until
/// drop or the process's death. POSIX locks rather than `flock`: they work on the network
/// file systems clusters share, and [`CellLock::is_held`] can test one (`F_GETLK`) without
/// taking it, so a progress view never makes a starting cell see its lock as busy. (A
/// process must not test a lock it holds itself: closing the tested descriptor would
/// release its own lock; only runners and status views test.)
pub struct CellLock {
    _file: File,
}

fn whole_file_lock(kind: libc::c_short) -> libc::flock {
    // SAFETY: a plain C struct; all-zero is a valid value, the fields are set below.
    let mut fl: libc::flock = unsafe { std::mem::zeroed() };
    fl.l_type = kind;
    fl.l_whence = libc::SEEK_SET as libc::c_short;
    fl.l_start = 0;
    fl.l_len = 0;
    fl
}

impl CellLock {
    /// Takes the lock without waiting; `Ok(None)` if another process holds it.
    pub fn try_acquire(path: &Path) -> Result<Option<Self>, ExperimentError> {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|source| ExperimentError::Write {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(path)
            .map_err(|source| ExperimentError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        let fl = whole_file_lock(libc::F_WRLCK as libc::c_short);
        // SAFETY: fcntl on a descriptor we own with a valid flock struct.
        let rc = unsafe { libc::fcntl(file.as_raw_fd(), libc::F_SETLK, &fl) };
        if rc == 0 {
            return Ok(Some(Self { _file: file }));
        }
        let err = std::io::Error::last_os_error();
        match err.raw_os_error() {
            Some(libc::EACCES) | Some(libc::EAGAIN) => Ok(None),
            _ => Err(ExperimentError::Write {
                path: path.to_path_buf(),
                source: err,
            }),
        }
    }

    /// Whether another process holds the lock now (tested, not taken).
    pub fn is_held(path: &Path) -> bool {
        let Ok(file) = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
        else {
            return false;
        };
        let mut fl = whole_file_lock(libc::F_WRLCK as libc::c_short);
        // SAFETY: fcntl on a descriptor we own with a valid flock struct.
        let rc = unsafe { libc::fcntl(file.as_raw_fd(), libc::F_GETLK, &mut fl) };
        rc == 0 && fl.l_type != libc::F_UNLCK as libc::c_short
    }
}

/// Makes `command` receive SIGTERM when the thread that spawned it dies, so a killed
/// runner or cell process leaves no command running on its own.
pub fn die_with_parent(command: &mut Command) {
    let parent = std::process::id();
    // SAFETY: only async-signal-safe calls (prctl, getppid, raise) between fork and exec.
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The parent may have died before prctl took effect.
            if libc::getppid() as u32 != parent {
                libc::raise(libc::SIGTERM);
            }
            Ok(())
        });
    }
}

fn unix_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "localhost".into())
}

/// The `eval` flags of a baseline: `--baseline NAME` where the binary has it, else the
/// older `--random` for `random` (and a clear error for any other name).
pub fn baseline_flags(bin: &Path, baseline: &str) -> Result<Vec<String>, String> {
    let help = Command::new(bin)
        .args(["eval", "--help"])
        .output()
        .map_err(|e| format!("cannot run {} eval --help: {e}", bin.display()))?;
    let text = String::from_utf8_lossy(&help.stdout);
    if text.contains("--baseline") {
        Ok(vec!["--baseline".into(), baseline.to_string()])
    } else if baseline == "random" {
        Ok(vec!["--random".into()])
    } else {
        Err(format!(
            "baseline {baseline:?} needs `eval --baseline`, which this traco-sumo ({}) does not \
             have; it only knows `--random`",
            bin.display()
        ))
    }
}

/// Runs one cell to completion (see the module doc). `bin` is the `traco-sumo` binary the
/// commands run with.
pub struct CellRunner<'a> {
    exp: ExperimentDir,
    cell: &'a Cell,
    bin: PathBuf,
    state_path: PathBuf,
    state: CellState,
    log_path: PathBuf,
    log: File,
}

/// How a cell's run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellOutcome {
    /// Every step was already done: nothing ran.
    AlreadyDone,
    /// Steps ran and all are done now.
    Finished,
}

impl<'a> CellRunner<'a> {
    /// Runs `cell` of the experiment in `exp`: takes its lock ([`ExperimentError::CellBusy`]
    /// if another process has it), then every step not yet done.
    pub fn run(exp: &Path, cell: &'a Cell, bin: &Path) -> Result<CellOutcome, ExperimentError> {
        let dir = ExperimentDir::new(exp);
        let lock_path = dir.lock_path(&cell.id);
        let Some(_lock) = CellLock::try_acquire(&lock_path)? else {
            return Err(ExperimentError::CellBusy {
                cell: cell.id.clone(),
                lock: lock_path,
            });
        };
        if let CellKind::Train {
            end_at_horizon: None,
            ..
        } = &cell.kind
        {
            return Err(ExperimentError::Cell {
                cell: cell.id.clone(),
                message: format!(
                    "{} was written before plans recorded each cell's episode end; run \
                     `traco-sumo experiment run GRID --out {}` (or `experiment submit`) once to \
                     plan it again",
                    dir.plan_path().display(),
                    exp.display()
                ),
            });
        }
        let state_path = dir.state_path(&cell.id);
        let state = CellState::load(&state_path)?;
        if state.done && !Self::needs_work(cell, &state) {
            return Ok(CellOutcome::AlreadyDone);
        }
        let log_path = dir.log_path(&cell.id);
        if let Some(p) = log_path.parent() {
            std::fs::create_dir_all(p).map_err(|source| ExperimentError::Write {
                path: p.to_path_buf(),
                source,
            })?;
        }
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(|source| ExperimentError::Write {
                path: log_path.clone(),
                source,
            })?;
        let mut runner = CellRunner {
            exp: dir,
            cell,
            bin: bin.to_path_buf(),
            state_path,
            state,
            log_path,
            log,
        };
        runner.state.pid = Some(std::process::id());
        runner.state.since = Some(unix_now());
        runner.state.host = Some(host_name());
        runner.state.error = None;
        match runner.steps() {
            Ok(()) => {
                runner.state.done = true;
                runner.state.phase = "done".into();
                runner.state.pid = None;
                runner.save()?;
                Ok(CellOutcome::Finished)
            }
            Err(e) => {
                runner.state.done = false;
                runner.state.phase = "failed".into();
                runner.state.error = Some(e.to_string());
                runner.state.pid = None;
                let _ = writeln!(runner.log, "# failed: {e}");
                runner.save()?;
                Err(e)
            }
        }
    }

    /// Whether a state marked done still lacks a step the cell now asks for (a raised step
    /// budget, other eval settings, an eval file deleted).
    pub fn needs_work(cell: &Cell, state: &CellState) -> bool {
        if !state
            .identity
            .as_deref()
            .is_some_and(|was| cell.is_same_training(was))
        {
            return true;
        }
        let file_gone = |step: &str| {
            state
                .eval_files
                .get(step)
                .is_none_or(|f| !cell.run_dir.join(f).is_file())
        };
        match &cell.kind {
            CellKind::Train { .. } => {
                state.trained_steps != Some(cell.steps)
                    || state.evals.get("last") != Some(&last_key(cell))
                    || file_gone("last")
                    || cell.generalisation.is_some()
                        && (state.evals.get("generalisation") != Some(&generalisation_key(cell))
                            || file_gone("generalisation"))
                    || cell.eval_best && (!state.evals.contains_key("best") || file_gone("best"))
            }
            CellKind::Baseline { .. } => {
                state.evals.get("baseline") != Some(&baseline_key(cell))
                    || file_gone("baseline")
                    || cell.generalisation.is_some()
                        && (state.evals.get("generalisation") != Some(&generalisation_key(cell))
                            || file_gone("generalisation"))
            }
        }
    }

    fn save(&self) -> Result<(), ExperimentError> {
        self.state.save(&self.state_path)
    }

    fn phase(&mut self, phase: &str) -> Result<(), ExperimentError> {
        self.state.phase = phase.to_string();
        let _ = writeln!(self.log, "# {} {}: {phase}", self.cell.id, unix_now());
        self.save()
    }

    fn fail(&self, message: String) -> ExperimentError {
        ExperimentError::Cell {
            cell: self.cell.id.clone(),
            message,
        }
    }

    fn steps(&mut self) -> Result<(), ExperimentError> {
        let identity = self.cell.train_identity();
        let run = &self.cell.run_dir;
        let has_run = run.join("config.toml").is_file();
        match &self.state.identity {
            Some(was) if !self.cell.is_same_training(was) && has_run => {
                return Err(ExperimentError::CellChanged {
                    cell: self.cell.id.clone(),
                    run: run.clone(),
                    was: was.clone(),
                    now: identity,
                })
            }
            None if has_run => {
                return Err(self.fail(format!(
                    "{} already holds a run that this experiment did not start (no state file \
                     {}); move it away or choose another --out",
                    run.display(),
                    self.state_path.display()
                )))
            }
            _ => {}
        }
        let same_training = self
            .state
            .identity
            .as_deref()
            .is_some_and(|was| self.cell.is_same_training(was));
        if same_training {
            // The same training (perhaps under the identity it had before cell configs
            // named their algorithm): what was done counts; the current identity is kept.
            self.state.identity = Some(identity);
        } else {
            // A new identity: nothing of an earlier one counts.
            self.state = CellState {
                identity: Some(identity),
                pid: self.state.pid,
                since: self.state.since,
                host: self.state.host.clone(),
                ..CellState::default()
            };
        }
        self.state.done = false;
        self.save()?;
        match &self.cell.kind {
            CellKind::Train { .. } => self.train_steps(),
            CellKind::Baseline { baseline, config } => {
                let (baseline, config) = (baseline.clone(), config.clone());
                self.baseline_steps(&baseline, &config)
            }
        }
    }

    fn train_steps(&mut self) -> Result<(), ExperimentError> {
        let cell = self.cell;
        let run = cell.run_dir.clone();
        let last = run.join("checkpoints").join("last.ckpt");
        if self.state.trained_steps != Some(cell.steps) || !last.is_file() {
            self.phase("train")?;
            self.state.trained_steps = None;
            if run.join("config.toml").is_file() && !last.is_file() {
                self.clear_untrained_run()?;
            }
            let cmd = if last.is_file() {
                cell.resume_command()
            } else {
                cell.train_command().expect("a training cell")
            };
            self.command(&cmd)?;
            let log = TrainingLog::read(&run.join("progress.csv"))?;
            if log.env_steps() < cell.steps {
                return Err(self.fail(format!(
                    "train finished at {} env steps, short of the {} asked",
                    log.env_steps(),
                    cell.steps
                )));
            }
            self.state.trained_steps = Some(cell.steps);
            self.save()?;
        }

        let last_file = format!("eval-last-s{}.json", cell.eval_seed);
        if self.eval_pending("last", &last_key(cell)) {
            self.phase("eval last")?;
            self.command(&cell.eval_command(None))?;
            self.record_eval("last", last_key(cell), &last_file)?;
        }

        if cell.eval_best {
            match best_checkpoint(&run)? {
                Some((iteration, path)) => {
                    let key = format!(
                        "iter-{iteration:06} episodes={} seed={} trained={} {EVAL_END}",
                        cell.eval_episodes, cell.eval_seed, cell.steps
                    );
                    if self.eval_pending("best", &key) {
                        self.phase(&format!("eval best (iter-{iteration:06})"))?;
                        self.command(&cell.eval_command(Some(&path)))?;
                        let file = format!("eval-iter-{iteration:06}-s{}.json", cell.eval_seed);
                        self.record_eval("best", key, &file)?;
                    }
                }
                None => {
                    // No numbered checkpoint after the best window: the best is the last.
                    let key = format!("last trained={}", cell.steps);
                    self.state.evals.insert("best".into(), key);
                    self.state
                        .eval_files
                        .insert("best".into(), last_file.clone());
                    self.save()?;
                }
            }
        }

        if cell.generalisation.is_some() {
            let key = generalisation_key(cell);
            if self.eval_pending("generalisation", &key) {
                self.phase("generalisation")?;
                let cmd = cell
                    .generalisation_command(&[])
                    .expect("has generalisation");
                self.command(&cmd)?;
                let seed = cell.generalisation.as_ref().map_or(0, |g| g.seed);
                self.record_eval("generalisation", key, &format!("eval-last-s{seed}.json"))?;
            }
        }
        Ok(())
    }

    fn baseline_steps(&mut self, baseline: &str, config: &str) -> Result<(), ExperimentError> {
        let cell = self.cell;
        let run = cell.run_dir.clone();
        let config_path = run.join("config.toml");
        if std::fs::read_to_string(&config_path).ok().as_deref() != Some(config) {
            write_file(&config_path, config.as_bytes())?;
        }
        let flags = baseline_flags(&self.bin, baseline).map_err(|m| self.fail(m))?;
        let key = baseline_key(cell);
        if self.eval_pending("baseline", &key) {
            self.phase(&format!("eval {baseline}"))?;
            let out = self.command(&cell.baseline_eval_command(&flags))?;
            let file = written_json(&out, &run).ok_or_else(|| {
                self.fail("eval printed no `wrote ....json` line; cannot find its result".into())
            })?;
            self.record_eval("baseline", key, &file)?;
        }
        if cell.generalisation.is_some() {
            let key = generalisation_key(cell);
            if self.eval_pending("generalisation", &key) {
                self.phase("generalisation")?;
                let cmd = cell
                    .generalisation_command(&flags)
                    .expect("has generalisation");
                let out = self.command(&cmd)?;
                let file = written_json(&out, &run)
                    .ok_or_else(|| self.fail("eval printed no `wrote ....json` line".into()))?;
                self.record_eval("generalisation", key, &file)?;
            }
        }
        Ok(())
    }

    fn eval_pending(&self, step: &str, key: &str) -> bool {
        self.state.evals.get(step).map(String::as_str) != Some(key)
            || self
                .state
                .eval_files
                .get(step)
                .is_none_or(|f| !self.cell.run_dir.join(f).is_file())
    }

    fn record_eval(&mut self, step: &str, key: String, file: &str) -> Result<(), ExperimentError> {
        if !self.cell.run_dir.join(file).is_file() {
            return Err(self.fail(format!(
                "eval succeeded but {} is missing",
                self.cell.run_dir.join(file).display()
            )));
        }
        self.state.evals.insert(step.into(), key);
        self.state.eval_files.insert(step.into(), file.into());
        self.save()
    }

    /// A run folder whose `train` was killed before its first checkpoint: it holds the
    /// config and the progress header, no training. Remove those so `train --out` can
    /// start it; anything else in the folder stops the cell.
    fn clear_untrained_run(&mut self) -> Result<(), ExperimentError> {
        let run = &self.cell.run_dir;
        let ckpts = run.join("checkpoints");
        let has_ckpt = std::fs::read_dir(&ckpts)
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().ends_with(".ckpt"));
        if has_ckpt {
            return Err(self.fail(format!(
                "{} has numbered checkpoints but no last.ckpt; inspect it by hand",
                ckpts.display()
            )));
        }
        let _ = writeln!(
            self.log,
            "# {}: interrupted before its first checkpoint (nothing trained); starting afresh",
            run.display()
        );
        for f in ["config.toml", "progress.csv", "learning_curve.png"] {
            let p = run.join(f);
            if p.exists() {
                std::fs::remove_file(&p).map_err(|source| ExperimentError::Write {
                    path: p.clone(),
                    source,
                })?;
            }
        }
        Ok(())
    }

    /// Runs `traco-sumo ARGS`, its stderr and stdout appended to the cell's log; returns
    /// its stdout.
    fn command(&mut self, args: &[String]) -> Result<String, ExperimentError> {
        let shown = format!("traco-sumo {}", args.join(" "));
        let _ = writeln!(self.log, "$ {shown}");
        let _ = self.log.flush();
        let stderr = self
            .log
            .try_clone()
            .map_err(|source| ExperimentError::Write {
                path: self.log_path.clone(),
                source,
            })?;
        let mut command = Command::new(&self.bin);
        command
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(stderr));
        die_with_parent(&mut command);
        let child = command.spawn().map_err(|source| ExperimentError::Spawn {
            cell: self.cell.id.clone(),
            command: shown.clone(),
            source,
        })?;
        let output = child
            .wait_with_output()
            .map_err(|source| ExperimentError::Spawn {
                cell: self.cell.id.clone(),
                command: shown.clone(),
                source,
            })?;
        let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
        let _ = self.log.write_all(stdout.as_bytes());
        let _ = self.log.flush();
        if !output.status.success() {
            return Err(ExperimentError::CommandFailed {
                cell: self.cell.id.clone(),
                command: shown,
                status: output.status.to_string(),
                log: self.log_path.clone(),
            });
        }
        let _ = &self.exp;
        Ok(stdout)
    }
}

/// The episode end of a cell's evaluations, in its eval keys: `eval`'s default, the
/// reference's since commit d8911bd. An eval recorded without it may have run under the end
/// its run trained with (before d8911bd), so it is made again.
const EVAL_END: &str = "end=reference";

fn last_key(cell: &Cell) -> String {
    format!(
        "last episodes={} seed={} trained={} {EVAL_END}",
        cell.eval_episodes, cell.eval_seed, cell.steps
    )
}

fn baseline_key(cell: &Cell) -> String {
    format!(
        "{} episodes={} seed={} {EVAL_END}",
        cell.variant, cell.eval_episodes, cell.eval_seed
    )
}

fn generalisation_key(cell: &Cell) -> String {
    let g = cell.generalisation.as_ref();
    format!(
        "agents={:?} episodes={} seed={} trained={} {EVAL_END}",
        g.map(|g| &g.agents),
        g.map_or(0, |g| g.episodes),
        g.map_or(0, |g| g.seed),
        if cell.is_baseline() { 0 } else { cell.steps }
    )
}

/// The eval JSON an `eval` run printed (`wrote RUN/eval-....json`), relative to `run`.
fn written_json(stdout: &str, run: &Path) -> Option<String> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("wrote "))
        .map(str::trim)
        .filter(|p| p.ends_with(".json"))
        .filter_map(|p| {
            let p = Path::new(p);
            p.strip_prefix(run)
                .ok()
                .map(|r| r.display().to_string())
                .or_else(|| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        })
        .next_back()
}

/// The checkpoint the training-log rule picks in a run folder (iteration and path): the
/// rule's numbered checkpoint if it exists, else the next numbered one that does (pruned
/// by `keep_checkpoints`); `None` if there is none after the window (the best is then the
/// last checkpoint).
pub fn best_checkpoint(run: &Path) -> Result<Option<(u64, PathBuf)>, ExperimentError> {
    best_existing(run, |it| {
        run.join("checkpoints").join(format!("iter-{it:06}.ckpt"))
    })
}

/// The training-log rule's iteration in `run`, or the next multiple of `checkpoint_every`
/// up to the last iteration, whose `file_of(iteration)` exists (with that file).
pub fn best_existing(
    run: &Path,
    file_of: impl Fn(u64) -> PathBuf,
) -> Result<Option<(u64, PathBuf)>, ExperimentError> {
    let config =
        RunConfig::from_file(&run.join("config.toml")).map_err(|e| ExperimentError::Read {
            path: run.join("config.toml"),
            reason: e.to_string(),
        })?;
    let log = TrainingLog::read(&run.join("progress.csv"))?;
    let every = config.run.checkpoint_every;
    let Some(at) = log.best_checkpoint_iteration(every) else {
        return Ok(None);
    };
    let last = log.rows.last().map_or(0, |r| r.iteration);
    let mut it = at;
    while it <= last {
        let p = file_of(it);
        if p.is_file() {
            return Ok(Some((it, p)));
        }
        it += every;
    }
    Ok(None)
}
