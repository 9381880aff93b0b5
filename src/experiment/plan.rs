//! The expanded grid: one [`Cell`] per scenario, algorithm (or variant, or baseline) and
//! seed, with the exact `traco-sumo` commands that make its run folder, and the experiment
//! folder's layout ([`ExperimentDir`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::grid::{GeneralisationSettings, Grid, ScenarioEntry};
use super::{read_file, write_file, ExperimentError};

/// What a cell does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum CellKind {
    /// `train`, then `eval` of the last (and the best) checkpoint.
    Train {
        /// `train --algo`.
        algorithm: String,
        /// `train --config`, if any.
        config: Option<PathBuf>,
        /// That config's text (to notice a grid that changed under a started cell).
        config_text: Option<String>,
        /// The fingerprint of that text as grids wrote it before cell configs named the
        /// cell's algorithm (the base config's `learn.algorithm` kept, `--algo` deciding),
        /// when it differs: a folder started then is the same training and resumes.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        config_hash_with_base_algorithm: Option<u64>,
        /// The episode end the cell trains with (`[env] end_at_horizon` resolved): part of
        /// the identity, since a config that does not name it trains with the code's
        /// default, which changed once (commit 7b83058). `None` in a `plan.json` written
        /// before plans recorded it: such a cell is not run (re-plan from the grid).
        #[serde(default)]
        end_at_horizon: Option<bool>,
    },
    /// `eval --baseline NAME` in a run folder holding only `config.toml`.
    Baseline {
        /// `random`, `idle`, `cruise:V`, ...
        baseline: String,
        /// The run folder's `config.toml` (resolved, as `train` writes it).
        config: String,
    },
}

/// The generalisation evaluation of one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneralisationEval {
    pub agents: Vec<usize>,
    pub episodes: usize,
    pub seed: u64,
}

/// One cell of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// `<scenario>-<variant>-s<seed>`: the run folder's name.
    pub id: String,
    pub scenario: String,
    /// The algorithm, variant or baseline name as the grid spells it (baselines slugged).
    pub variant: String,
    /// The name shown in the report.
    pub label: String,
    pub seed: u64,
    /// `train --net`, as the grid gives it.
    pub net: String,
    pub agents: Option<usize>,
    pub envs: Option<usize>,
    pub steps: u64,
    pub kind: CellKind,
    /// `EXP/runs/<id>`.
    pub run_dir: PathBuf,
    pub eval_episodes: usize,
    pub eval_seed: u64,
    /// Also evaluate the checkpoint the training log picks.
    pub eval_best: bool,
    pub generalisation: Option<GeneralisationEval>,
}

impl Cell {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        exp_dir: &Path,
        scenario: &str,
        variant: &str,
        label: &str,
        seed: u64,
        kind: CellKind,
        entry: &ScenarioEntry,
        steps: u64,
        grid: &Grid,
        generalisation: Option<&GeneralisationSettings>,
    ) -> Self {
        let id = format!("{scenario}-{variant}-s{seed}");
        Self {
            run_dir: exp_dir.join("runs").join(&id),
            id,
            scenario: scenario.to_string(),
            variant: variant.to_string(),
            label: label.to_string(),
            seed,
            net: entry.net.clone(),
            agents: entry.agents,
            envs: grid.envs,
            steps,
            kind,
            eval_episodes: grid.eval.episodes,
            eval_seed: grid.eval.seed,
            eval_best: grid.eval.best,
            generalisation: generalisation.map(|g| GeneralisationEval {
                agents: entry
                    .generalisation_agents
                    .clone()
                    .unwrap_or_else(|| g.agents.clone()),
                episodes: g.episodes.unwrap_or(grid.eval.episodes),
                seed: g.seed,
            }),
        }
    }

    pub fn is_baseline(&self) -> bool {
        matches!(self.kind, CellKind::Baseline { .. })
    }

    fn run(&self) -> String {
        self.run_dir.display().to_string()
    }

    /// `train ... --out RUN` for a fresh start (`None` for a baseline cell).
    pub fn train_command(&self) -> Option<Vec<String>> {
        let CellKind::Train {
            algorithm, config, ..
        } = &self.kind
        else {
            return None;
        };
        let mut c = vec!["train".to_string()];
        if let Some(cfg) = config {
            c.extend(["--config".into(), cfg.display().to_string()]);
        }
        c.extend([
            "--net".into(),
            self.net.clone(),
            "--algo".into(),
            algorithm.clone(),
            "--steps".into(),
            self.steps.to_string(),
            "--seed".into(),
            self.seed.to_string(),
        ]);
        if let Some(a) = self.agents {
            c.extend(["--agents".into(), a.to_string()]);
        }
        if let Some(e) = self.envs {
            c.extend(["--envs".into(), e.to_string()]);
        }
        c.extend(["--out".into(), self.run()]);
        Some(c)
    }

    /// `train --resume RUN --steps S`: continues an interrupted run (or, finished, does
    /// nothing but redraw its curve).
    pub fn resume_command(&self) -> Vec<String> {
        vec![
            "train".into(),
            "--resume".into(),
            self.run(),
            "--steps".into(),
            self.steps.to_string(),
        ]
    }

    /// What identifies the training, independent of how the folders are spelled: net,
    /// algorithm, seed, agents, envs, the config's text and the episode end it trains with
    /// (the step budget may grow: the cell then resumes).
    pub fn train_identity(&self) -> String {
        let config_hash = match &self.kind {
            CellKind::Train { config_text, .. } => config_text.as_deref().map(config_hash),
            CellKind::Baseline { .. } => None,
        };
        self.identity_with(config_hash)
    }

    /// Whether a state file's identity is this cell's training: [`Cell::train_identity`], or
    /// the identity the same training had before cell configs named their algorithm.
    pub fn is_same_training(&self, identity: &str) -> bool {
        if identity == self.train_identity() {
            return true;
        }
        match &self.kind {
            CellKind::Train {
                config_hash_with_base_algorithm: Some(h),
                ..
            } => identity == self.identity_with(Some(*h)),
            _ => false,
        }
    }

    /// The identity with `config_hash` as a training cell's config fingerprint.
    fn identity_with(&self, config_hash: Option<u64>) -> String {
        let mut s = format!("--net {} --seed {}", self.net, self.seed);
        if let Some(a) = self.agents {
            s.push_str(&format!(" --agents {a}"));
        }
        if let Some(e) = self.envs {
            s.push_str(&format!(" --envs {e}"));
        }
        match &self.kind {
            CellKind::Train {
                algorithm,
                end_at_horizon,
                ..
            } => {
                let config = match config_hash {
                    Some(h) => format!("config {h:016x}"),
                    None => "built-in config".to_string(),
                };
                let end = match end_at_horizon {
                    Some(true) => "horizon",
                    Some(false) => "reference",
                    None => "unknown",
                };
                format!("train --algo {algorithm} {s} [{config}] [end {end}]")
            }
            CellKind::Baseline { baseline, config } => {
                // `eval` scores under the reference's end whatever the config says, so the
                // end's line is left out here too.
                format!(
                    "baseline {baseline} {s} [config {:016x}]",
                    self::config_hash(config)
                )
            }
        }
    }

    /// `eval --run RUN --episodes E --seed S [--checkpoint C]` for a training cell.
    pub fn eval_command(&self, checkpoint: Option<&Path>) -> Vec<String> {
        let mut c = vec![
            "eval".into(),
            "--run".into(),
            self.run(),
            "--episodes".into(),
            self.eval_episodes.to_string(),
            "--seed".into(),
            self.eval_seed.to_string(),
        ];
        if let Some(ck) = checkpoint {
            c.extend(["--checkpoint".into(), ck.display().to_string()]);
        }
        c
    }

    /// The generalisation evaluation of the last checkpoint (or of the baseline).
    pub fn generalisation_command(&self, baseline_flags: &[String]) -> Option<Vec<String>> {
        let g = self.generalisation.as_ref()?;
        let agents: Vec<String> = g.agents.iter().map(usize::to_string).collect();
        let mut c = vec![
            "eval".into(),
            "--run".into(),
            self.run(),
            "--episodes".into(),
            g.episodes.to_string(),
            "--seed".into(),
            g.seed.to_string(),
            "--agents".into(),
            agents.join(","),
        ];
        c.extend(baseline_flags.iter().cloned());
        Some(c)
    }

    /// `eval --run RUN --episodes E --seed S` plus the baseline's flags.
    pub fn baseline_eval_command(&self, baseline_flags: &[String]) -> Vec<String> {
        let mut c = self.eval_command(None);
        c.extend(baseline_flags.iter().cloned());
        c
    }
}

/// A training identity written before identities named the episode end (commit 7b83058
/// made the reference's end the default without changing any config text, so such an
/// identity does not tell which end its run trained with): never the same training as a
/// cell of now.
pub fn predates_episode_end(identity: &str) -> bool {
    identity.starts_with("train ") && !identity.contains(" [end ")
}

/// What a changed cell's message adds about its identity of then (empty, or why an
/// identity that predates the episode end cannot match).
pub fn why_changed(was: &str) -> &'static str {
    if predates_episode_end(was) {
        "\n  (the identity of then predates identities naming the episode end, commit 7b83058: \
         which end its run trained with is unknown, so it is not continued)"
    } else {
        ""
    }
}

/// The fingerprint of a config's text in an identity: the text without its
/// `end_at_horizon` line (and without an `[env]` header that line leaves empty), since a
/// training identity names the end itself (`[end ...]`). So a config that comes to name the
/// end its cells trained with anyway (the tollgate's built-in since it names the old end)
/// keeps their identity.
pub fn config_hash(text: &str) -> u64 {
    let mut lines: Vec<&str> = text
        .split_inclusive('\n')
        .filter(|line| line.split('=').next().unwrap_or_default().trim() != "end_at_horizon")
        .collect();
    // An `[env]` table left empty goes with the blank line that separated it from its
    // neighbour, as TOML writes a table that is not there.
    if let Some(i) = lines.iter().position(|l| l.trim() == "[env]") {
        let next = lines.get(i + 1).map(|l| l.trim());
        if next.is_none_or(|n| n.is_empty() || n.starts_with('[')) {
            let mut from = i;
            let mut to = i + 1;
            if next == Some("") {
                to += 1;
            } else if i > 0 && lines[i - 1].trim().is_empty() {
                from -= 1;
            }
            lines.drain(from..to.min(lines.len()));
        }
    }
    fnv1a(lines.concat().as_bytes())
}

/// FNV-1a, 64 bits: a stable fingerprint of config texts in state files.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The expanded grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub name: String,
    /// The experiment folder, as given.
    pub dir: PathBuf,
    pub cells: Vec<Cell>,
    /// The cell configs to write (`EXP/configs/*.toml`) and their text.
    pub configs: Vec<(PathBuf, String)>,
}

impl Plan {
    /// Writes `grid.toml` (the grid's text), `plan.json` and the cell configs.
    pub fn write(&self, grid_text: &str) -> Result<(), ExperimentError> {
        let dir = ExperimentDir::new(&self.dir);
        write_file(&dir.grid_path(), grid_text.as_bytes())?;
        for (path, text) in &self.configs {
            if std::fs::read_to_string(path).ok().as_deref() != Some(text.as_str()) {
                write_file(path, text.as_bytes())?;
            }
        }
        let json = serde_json::to_string_pretty(self).expect("a plan serialises");
        write_file(&dir.plan_path(), json.as_bytes())
    }

    /// Reads `EXP/plan.json`.
    pub fn load(exp: &Path) -> Result<Self, ExperimentError> {
        let dir = ExperimentDir::new(exp);
        let path = dir.plan_path();
        if !path.is_file() {
            return Err(ExperimentError::NotAnExperiment {
                path: exp.to_path_buf(),
                what: "plan.json".into(),
            });
        }
        let text = read_file(&path)?;
        let mut plan: Plan = serde_json::from_str(&text).map_err(|e| ExperimentError::Read {
            path,
            reason: e.to_string(),
        })?;
        // The folder as given now (another spelling, or another working folder): the
        // cells' paths under it follow.
        if plan.dir != exp {
            let old = plan.dir.clone();
            let rebase = |p: &mut PathBuf| {
                if let Ok(rest) = p.strip_prefix(&old) {
                    *p = exp.join(rest);
                }
            };
            for c in &mut plan.cells {
                rebase(&mut c.run_dir);
                if let CellKind::Train {
                    config: Some(cfg), ..
                } = &mut c.kind
                {
                    rebase(cfg);
                }
            }
            for (p, _) in &mut plan.configs {
                rebase(p);
            }
            plan.dir = exp.to_path_buf();
        }
        Ok(plan)
    }

    pub fn cell(&self, id: &str) -> Result<&Cell, ExperimentError> {
        self.cells
            .iter()
            .find(|c| c.id == id)
            .ok_or_else(|| ExperimentError::NoSuchCell {
                dir: self.dir.clone(),
                cell: id.to_string(),
            })
    }
}

/// The experiment folder (layout in the module doc of [`crate::experiment`]).
#[derive(Debug, Clone)]
pub struct ExperimentDir {
    root: PathBuf,
}

impl ExperimentDir {
    pub fn new(root: &Path) -> Self {
        Self {
            root: root.to_path_buf(),
        }
    }
    pub fn root(&self) -> &Path {
        &self.root
    }
    pub fn grid_path(&self) -> PathBuf {
        self.root.join("grid.toml")
    }
    pub fn plan_path(&self) -> PathBuf {
        self.root.join("plan.json")
    }
    pub fn state_path(&self, cell: &str) -> PathBuf {
        self.root.join("state").join(format!("{cell}.json"))
    }
    pub fn lock_path(&self, cell: &str) -> PathBuf {
        self.root.join("state").join(format!("{cell}.lock"))
    }
    pub fn log_path(&self, cell: &str) -> PathBuf {
        self.root.join("logs").join(format!("{cell}.log"))
    }
    pub fn slurm_dir(&self) -> PathBuf {
        self.root.join("slurm")
    }
    pub fn report_dir(&self) -> PathBuf {
        self.root.join("report")
    }
}
