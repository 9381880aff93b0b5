//! The grid file: which scenarios, algorithms (and variants of them), baselines and seeds,
//! the budget, the evaluation, and config overrides. Parsed by serde with unknown keys
//! refused, then [`Grid::plan`] checks every value and expands the cells.
//!
//! ```toml
//! name = "small"                  # the default experiment folder: experiments/<name>
//! steps = 20000                   # train --steps
//! seeds = [0, 1]                  # train --seed, one cell per seed
//! algorithms = ["ippo", "traco"]  # algorithm or [[variant]] names, for every scenario
//! baselines = ["random"]          # optional evaluation-only cells (eval --baseline)
//!
//! [eval]
//! episodes = 5                    # eval --episodes
//! seed = 1000000                  # eval --seed (the first episode's)
//!
//! [generalisation]                # optional: eval --agents over these counts (Fig. 6)
//! agents = [10, 20, 30, 40]
//!
//! [overrides.learn.ppo]           # merged into every cell's run config (--config)
//! epochs = 5
//!
//! [[scenario]]
//! net = "sumo_nets/intersection.net.xml"   # a path or a bundled net name, passed unchanged
//!
//! [[variant]]                     # a named algorithm with its own overrides
//! name = "traco-k2"
//! algorithm = "traco"
//! overrides = { learn = { traco = { order_interval = 2 } } }
//! ```

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::plan::{config_hash, Cell, CellKind, Plan};
use super::ExperimentError;
use crate::env::factory::{net_stem, scenario_kind_of, SYNTHETIC};
use crate::learn::run::{builtin_config_text, RunConfig};
use crate::learn::AlgorithmName;

/// A whole grid file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// The experiment's name: its default folder is `experiments/<name>`, and the report's
    /// title. Letters, digits, `.`, `_` and `-`.
    pub name: String,
    /// A line or two on what the grid is for (printed at the top of the report).
    #[serde(default)]
    pub description: Option<String>,
    /// Environment steps each training cell trains for (`train --steps`).
    pub steps: u64,
    /// Training seeds (`train --seed`): one cell per scenario, algorithm and seed.
    pub seeds: Vec<u64>,
    /// Algorithms (`ippo`, `mfpo`, `copo`, `traco`, `traco-nocaf`) or [[variant]] names
    /// trained on every scenario that gives no list of its own.
    #[serde(default)]
    pub algorithms: Vec<String>,
    /// Evaluation-only cells (`eval --baseline NAME`: `random`, `idle`, `cruise:V`, `yield:V`), one
    /// per scenario (with the first seed as SUMO's): a baseline does not learn, and every
    /// cell is evaluated on the same episodes, so more seeds would repeat the same numbers.
    #[serde(default)]
    pub baselines: Vec<String>,
    /// Environments stepped side by side per training cell (`train --envs`).
    #[serde(default)]
    pub envs: Option<usize>,
    /// Evaluation of every cell.
    #[serde(default)]
    pub eval: EvalSettings,
    /// The generalisation evaluation (`eval --agents`), if wanted.
    #[serde(default)]
    pub generalisation: Option<GeneralisationSettings>,
    /// Run-config TOML merged into every cell's config (tables merge key by key, other
    /// values replace): e.g. `[overrides.learn.ppo] epochs = 3`.
    #[serde(default)]
    pub overrides: Option<toml::Table>,
    /// The scenarios (`[[scenario]]`).
    #[serde(rename = "scenario", default)]
    pub scenarios: Vec<ScenarioEntry>,
    /// Named algorithm variants (`[[variant]]`).
    #[serde(rename = "variant", default)]
    pub variants: Vec<VariantEntry>,
}

/// `[eval]`: how every cell is evaluated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalSettings {
    /// Episodes per evaluation (`eval --episodes`).
    pub episodes: usize,
    /// Seed of the first evaluation episode (`eval --seed`); the same for every cell.
    pub seed: u64,
    /// Also evaluate the checkpoint the training log picks (docs/experiments.md, "best by
    /// training log"), besides the last one.
    pub best: bool,
}

impl Default for EvalSettings {
    fn default() -> Self {
        Self {
            episodes: 10,
            seed: 1_000_000,
            best: true,
        }
    }
}

/// `[generalisation]`: the last checkpoint evaluated at other agent counts (paper Fig. 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralisationSettings {
    /// Agent counts (`eval --agents a,b,c`).
    pub agents: Vec<usize>,
    /// Episodes per agent count (default: `[eval] episodes`).
    #[serde(default)]
    pub episodes: Option<usize>,
    /// Seed of the first episode; its own (default 2000000), so these evaluations' files
    /// (`eval-last-s2000000.json`, `generalization-last-s2000000.*`) do not overwrite the
    /// main evaluation's.
    #[serde(default = "default_generalisation_seed")]
    pub seed: u64,
    /// Only these algorithms / variants / baselines (default: every one).
    #[serde(default)]
    pub algorithms: Vec<String>,
    /// Only these scenarios (default: every one).
    #[serde(default)]
    pub scenarios: Vec<String>,
}

fn default_generalisation_seed() -> u64 {
    2_000_000
}

/// `[[scenario]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioEntry {
    /// The scenario's name in cell names and the report (default: the net's file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// `train --net`: a `.net.xml` path (relative to the folder the experiment is run
    /// from), a bundled net's name, or `synthetic`; passed to the CLI unchanged.
    pub net: String,
    /// `train --config`: the run config the cell configs start from (default: the
    /// scenario's built-in config for the four scenarios, built-in defaults otherwise).
    #[serde(default)]
    pub config: Option<PathBuf>,
    /// `train --agents` (default: the config's).
    #[serde(default)]
    pub agents: Option<usize>,
    /// `train --steps` for this scenario (default: the grid's `steps`).
    #[serde(default)]
    pub steps: Option<u64>,
    /// The algorithms / variants trained here (default: the grid's `algorithms`).
    #[serde(default)]
    pub algorithms: Option<Vec<String>>,
    /// The baselines evaluated here (default: the grid's `baselines`).
    #[serde(default)]
    pub baselines: Option<Vec<String>>,
    /// Overrides for this scenario's cells, merged after the grid's.
    #[serde(default)]
    pub overrides: Option<toml::Table>,
    /// The agent counts of the generalisation evaluation here (default:
    /// `[generalisation] agents`).
    #[serde(default)]
    pub generalisation_agents: Option<Vec<usize>>,
}

/// `[[variant]]`: an algorithm under a name of its own, with overrides (the interval grid's
/// `traco-k2` is `traco` with `learn.traco.order_interval = 2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantEntry {
    pub name: String,
    /// `train --algo`.
    pub algorithm: String,
    /// Its label in the report (default: the name).
    #[serde(default)]
    pub label: Option<String>,
    /// Overrides merged after the grid's and the scenario's.
    #[serde(default)]
    pub overrides: Option<toml::Table>,
}

/// Names in cell ids and file names: letters, digits, `.`, `_`, `-`.
pub fn is_plain_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
}

/// A baseline name as it appears in a cell id (`cruise:5` -> `cruise-5`).
pub fn baseline_slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Merges `over` into `base`: tables key by key (recursively), anything else replaces.
pub fn merge_toml(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_toml(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

impl Grid {
    /// Parses a grid text; `origin` (its file name) is named in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ExperimentError> {
        toml::from_str(text).map_err(|e| ExperimentError::GridParse {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// Reads and parses a grid file.
    pub fn from_file(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::GridRead {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every value and expands the cells, seed by seed (so a partly run grid has
    /// every algorithm at its first seeds), then scenario, then baselines before the
    /// trained algorithms. `exp_dir` is the experiment folder the cells' paths go under.
    pub fn plan(&self, origin: &str, exp_dir: &Path) -> Result<Plan, ExperimentError> {
        let invalid = |key: &str, message: String| ExperimentError::GridInvalid {
            origin: origin.to_string(),
            key: key.to_string(),
            message,
        };
        if !is_plain_name(&self.name) {
            return Err(invalid(
                "name",
                format!(
                    "{:?}: use letters, digits, `.`, `_` and `-` only",
                    self.name
                ),
            ));
        }
        if self.steps == 0 {
            return Err(invalid("steps", "must be >= 1".into()));
        }
        if self.seeds.is_empty() {
            return Err(invalid("seeds", "name at least one seed".into()));
        }
        let mut seen = BTreeSet::new();
        for s in &self.seeds {
            if !seen.insert(*s) {
                return Err(invalid("seeds", format!("seed {s} appears twice")));
            }
        }
        if self.eval.episodes == 0 {
            return Err(invalid("eval.episodes", "must be >= 1".into()));
        }
        if self.envs == Some(0) {
            return Err(invalid("envs", "must be >= 1".into()));
        }
        if self.scenarios.is_empty() {
            return Err(invalid("scenario", "name at least one [[scenario]]".into()));
        }

        // Variants: unique names that are not algorithm names, known algorithms.
        let mut variant_names = BTreeSet::new();
        for (i, v) in self.variants.iter().enumerate() {
            let key = format!("variant[{i}]");
            if !is_plain_name(&v.name) {
                return Err(invalid(
                    &format!("{key}.name"),
                    format!("{:?}: use letters, digits, `.`, `_` and `-`", v.name),
                ));
            }
            if v.name.parse::<AlgorithmName>().is_ok() {
                return Err(invalid(
                    &format!("{key}.name"),
                    format!(
                        "{:?} is an algorithm's name; give the variant its own",
                        v.name
                    ),
                ));
            }
            if !variant_names.insert(v.name.clone()) {
                return Err(invalid(
                    &format!("{key}.name"),
                    format!("variant {:?} appears twice", v.name),
                ));
            }
            v.algorithm
                .parse::<AlgorithmName>()
                .map_err(|e| invalid(&format!("{key}.algorithm"), e.to_string()))?;
        }

        let mut scenario_names = BTreeSet::new();
        let mut scenarios = Vec::new();
        for (i, s) in self.scenarios.iter().enumerate() {
            let key = format!("scenario[{i}]");
            if s.net.trim().is_empty() {
                return Err(invalid(&format!("{key}.net"), "must not be empty".into()));
            }
            let name = match &s.name {
                Some(n) => n.clone(),
                None if s.net == SYNTHETIC => SYNTHETIC.to_string(),
                None => net_stem(Path::new(&s.net)),
            };
            if !is_plain_name(&name) {
                return Err(invalid(
                    &format!("{key}.name"),
                    format!("{name:?}: use letters, digits, `.`, `_` and `-`"),
                ));
            }
            if !scenario_names.insert(name.clone()) {
                return Err(invalid(
                    &format!("{key}.name"),
                    format!("two scenarios are called {name:?}; give one a `name`"),
                ));
            }
            if s.agents == Some(0) {
                return Err(invalid(&format!("{key}.agents"), "must be >= 1".into()));
            }
            if s.generalisation_agents
                .as_ref()
                .is_some_and(|a| a.is_empty() || a.contains(&0))
            {
                return Err(invalid(
                    &format!("{key}.generalisation_agents"),
                    "name one or more agent counts, each >= 1".into(),
                ));
            }
            if s.steps == Some(0) {
                return Err(invalid(&format!("{key}.steps"), "must be >= 1".into()));
            }
            let algorithms = s
                .algorithms
                .clone()
                .unwrap_or_else(|| self.algorithms.clone());
            let baselines = s
                .baselines
                .clone()
                .unwrap_or_else(|| self.baselines.clone());
            if algorithms.is_empty() && baselines.is_empty() {
                return Err(invalid(
                    &format!("{key}.algorithms"),
                    format!("scenario {name:?} has no algorithm and no baseline"),
                ));
            }
            let mut seen = BTreeSet::new();
            for a in &algorithms {
                if !seen.insert(a.clone()) {
                    return Err(invalid(
                        "algorithms",
                        format!("{a:?} appears twice for scenario {name:?}"),
                    ));
                }
                if a.parse::<AlgorithmName>().is_err() && !variant_names.contains(a) {
                    return Err(invalid(
                        "algorithms",
                        format!(
                            "unknown algorithm or variant {a:?}; expected one of ippo, mfpo, \
                             copo, traco, traco-nocaf or a [[variant]] name"
                        ),
                    ));
                }
            }
            for b in &baselines {
                if b.trim().is_empty() || !seen.insert(baseline_slug(b)) {
                    return Err(invalid(
                        "baselines",
                        format!("baseline {b:?} is empty or named twice for scenario {name:?}"),
                    ));
                }
            }
            scenarios.push((name, s, algorithms, baselines));
        }

        if let Some(g) = &self.generalisation {
            if g.agents.is_empty() || g.agents.contains(&0) {
                return Err(invalid(
                    "generalisation.agents",
                    "name one or more agent counts, each >= 1".into(),
                ));
            }
            if g.episodes == Some(0) {
                return Err(invalid("generalisation.episodes", "must be >= 1".into()));
            }
            if g.seed == self.eval.seed {
                return Err(invalid(
                    "generalisation.seed",
                    "must differ from eval.seed (the two evaluations would write the same files)"
                        .into(),
                ));
            }
            for s in &g.scenarios {
                if !scenario_names.contains(s) {
                    return Err(invalid(
                        "generalisation.scenarios",
                        format!("no scenario is called {s:?}"),
                    ));
                }
            }
        }

        let mut cells = Vec::new();
        let mut configs = Vec::new();
        for &seed in &self.seeds {
            for (scenario, entry, algorithms, baselines) in &scenarios {
                let steps = entry.steps.unwrap_or(self.steps);
                let generalise = |variant: &str| {
                    self.generalisation.as_ref().filter(|g| {
                        (g.algorithms.is_empty() || g.algorithms.iter().any(|a| a == variant))
                            && (g.scenarios.is_empty() || g.scenarios.contains(scenario))
                    })
                };
                // Baselines do not learn: with the same evaluation episodes every training
                // seed would give the same numbers, so each is evaluated once per scenario.
                let baselines: &[String] = if seed == self.seeds[0] {
                    baselines
                } else {
                    &[]
                };
                for b in baselines {
                    let variant = baseline_slug(b);
                    let config =
                        self.cell_config(origin, entry, None, None, exp_dir, scenario, &variant)?;
                    let config = baseline_run_config(config.table, entry, seed, origin)?;
                    cells.push(Cell::new(
                        exp_dir,
                        scenario,
                        &variant,
                        b,
                        seed,
                        CellKind::Baseline {
                            baseline: b.clone(),
                            config,
                        },
                        entry,
                        steps,
                        self,
                        generalise(b),
                    ));
                }
                for a in algorithms {
                    let variant = self.variants.iter().find(|v| &v.name == a);
                    let algorithm = variant.map_or(a.as_str(), |v| v.algorithm.as_str());
                    let label = variant
                        .and_then(|v| v.label.clone())
                        .unwrap_or_else(|| a.clone());
                    let config = self.cell_config(
                        origin,
                        entry,
                        variant,
                        Some(algorithm),
                        exp_dir,
                        scenario,
                        a,
                    )?;
                    let config_path = config.path.clone();
                    if let Some(path) = &config.path {
                        if !configs.iter().any(|(p, _)| p == path) {
                            configs.push((path.clone(), config.text.clone().unwrap_or_default()));
                        }
                    }
                    cells.push(Cell::new(
                        exp_dir,
                        scenario,
                        a,
                        &label,
                        seed,
                        CellKind::Train {
                            algorithm: algorithm.to_string(),
                            config: config_path.or_else(|| entry.config.clone()),
                            config_text: config.text,
                            config_hash_with_base_algorithm: config
                                .text_with_base_algorithm
                                .as_deref()
                                .map(config_hash),
                            end_at_horizon: Some(config.end_at_horizon),
                        },
                        entry,
                        steps,
                        self,
                        generalise(a),
                    ));
                }
            }
        }
        Ok(Plan {
            name: self.name.clone(),
            dir: exp_dir.to_path_buf(),
            cells,
            configs,
        })
    }

    /// The run config text of a cell: the scenario's base config with the grid's, the
    /// scenario's and the variant's overrides merged in, and a training cell's `algorithm`
    /// (so the file trains what the cell trains when used on its own, without the cell's
    /// `--algo`). `path` is set when there are overrides (the cell then trains with
    /// `--config path`); `text` is the config the cell runs with either way when it can be
    /// known (for baselines, and to detect a changed grid). The merged config is checked
    /// here, so a bad override fails before any cell runs.
    #[allow(clippy::too_many_arguments)]
    fn cell_config(
        &self,
        origin: &str,
        entry: &ScenarioEntry,
        variant: Option<&VariantEntry>,
        algorithm: Option<&str>,
        exp_dir: &Path,
        scenario: &str,
        variant_name: &str,
    ) -> Result<CellConfig, ExperimentError> {
        let layers: Vec<&toml::Table> = [
            self.overrides.as_ref(),
            entry.overrides.as_ref(),
            variant.and_then(|v| v.overrides.as_ref()),
        ]
        .into_iter()
        .flatten()
        .collect();
        let (base_text, base_origin) = match &entry.config {
            Some(path) => (
                std::fs::read_to_string(path).map_err(|source| ExperimentError::GridRead {
                    path: path.clone(),
                    source,
                })?,
                path.display().to_string(),
            ),
            None => match scenario_kind_of(&entry.net).and_then(builtin_config_text) {
                Some(text) => (text.to_string(), "built-in scenario config".to_string()),
                None => (String::new(), "built-in defaults".to_string()),
            },
        };
        let mut table: toml::Table =
            toml::from_str(&base_text).map_err(|e| ExperimentError::GridParse {
                origin: base_origin.clone(),
                message: e.to_string().trim_end().to_string(),
            })?;
        for layer in &layers {
            if matches!(layer.get("learn"), Some(toml::Value::Table(l)) if l.contains_key("algorithm"))
            {
                return Err(ExperimentError::GridInvalid {
                    origin: origin.to_string(),
                    key: "overrides.learn.algorithm".into(),
                    message: "a cell's algorithm is its `algorithms` entry (or its variant's \
                              `algorithm`), not an override"
                        .into(),
                });
            }
            merge_toml(&mut table, layer);
        }
        // The text grids wrote before the algorithm went into the cell config (the base
        // config's line kept, `--algo` deciding): folders started then are the same
        // training, and still resume.
        let body_with_base_algorithm = toml::to_string(&table).expect("a TOML table serialises");
        if let (Some(algorithm), false) = (algorithm, layers.is_empty()) {
            // Only a written cell config gets it: without overrides the cell trains with
            // the user's own config file (or none), which `--algo` overrides.
            let learn = table
                .entry("learn")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(learn) = learn {
                learn.insert(
                    "algorithm".into(),
                    toml::Value::String(algorithm.to_string()),
                );
            }
        }
        // Check the merged config as `train` will see it (net and algorithm from the flags).
        let mut check = table.clone();
        let env = check
            .entry("env")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(env) = env {
            env.insert("net".into(), toml::Value::String(entry.net.clone()));
        }
        let text = toml::to_string(&check).expect("a TOML table serialises");
        let context = format!(
            "{origin}: scenario {scenario}, {variant_name} (config from {base_origin} + overrides)"
        );
        let mut config = RunConfig::from_toml_str(&text, &context).map_err(|e| {
            ExperimentError::GridInvalid {
                origin: origin.to_string(),
                key: "overrides".into(),
                message: e.to_string(),
            }
        })?;
        if let Some(algorithm) = algorithm {
            config.learn.algorithm = algorithm.parse().expect("checked above");
        }
        let end_at_horizon = config.env.end_at_horizon;
        config
            .resolve(&context)
            .map_err(|e| ExperimentError::GridInvalid {
                origin: origin.to_string(),
                key: "overrides".into(),
                message: e.to_string(),
            })?;
        if layers.is_empty() {
            return Ok(CellConfig {
                path: None,
                text: entry.config.as_ref().map(|_| base_text),
                text_with_base_algorithm: None,
                table,
                end_at_horizon,
            });
        }
        let header = format!(
            "# Run config of the {scenario} {variant_name} cells of experiment {}: {} with \
             the grid's overrides.\n# Written by `traco-sumo experiment`; the cells train \
             with `--config` this file.\n",
            self.name, base_origin
        );
        let body = toml::to_string(&table).expect("a TOML table serialises");
        let file = format!("{scenario}-{variant_name}.toml");
        Ok(CellConfig {
            path: Some(exp_dir.join("configs").join(file)),
            text: Some(format!("{header}{body}")),
            text_with_base_algorithm: (body_with_base_algorithm != body)
                .then(|| format!("{header}{body_with_base_algorithm}")),
            table,
            end_at_horizon,
        })
    }
}

struct CellConfig {
    path: Option<PathBuf>,
    text: Option<String>,
    /// `text` as grids wrote it before cell configs named the cell's algorithm, when it
    /// differs.
    text_with_base_algorithm: Option<String>,
    /// The merged config (base + overrides), before the flags.
    table: toml::Table,
    /// The episode end the cell trains with (`[env] end_at_horizon`, resolved).
    end_at_horizon: bool,
}

/// The `config.toml` of a baseline cell's run folder: the merged config with what the
/// flags of a training cell would set (`--net`, `--seed`, `--agents`), resolved and
/// written the way `train` writes its own, so `eval --run` builds the same environment
/// the scenario's trained cells use.
fn baseline_run_config(
    mut table: toml::Table,
    entry: &ScenarioEntry,
    seed: u64,
    origin: &str,
) -> Result<String, ExperimentError> {
    let env = table
        .entry("env")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(env) = env {
        // As `train --net`: another net than the config's drops the config's scenario spec.
        if env.get("net").and_then(toml::Value::as_str) != Some(entry.net.as_str()) {
            env.remove("scenario");
            env.insert("net".into(), toml::Value::String(entry.net.clone()));
        }
        if let Some(a) = entry.agents {
            env.insert("agents".into(), toml::Value::Integer(a as i64));
        }
    }
    let learn = table
        .entry("learn")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(learn) = learn {
        learn.insert("seed".into(), toml::Value::Integer(seed as i64));
    }
    let text = toml::to_string(&table).expect("a TOML table serialises");
    let config = RunConfig::from_toml_str(&text, origin)
        .and_then(|c| c.resolve(origin))
        .map_err(|e| ExperimentError::GridInvalid {
            origin: origin.to_string(),
            key: "baselines".into(),
            message: e.to_string(),
        })?;
    Ok(config.to_toml_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: &str = r#"
name = "t"
steps = 100
seeds = [0, 1]
algorithms = ["ippo", "traco-k2"]
baselines = ["random"]

[eval]
episodes = 2

[overrides.learn.ppo]
epochs = 2

[[scenario]]
net = "synthetic"

[[variant]]
name = "traco-k2"
algorithm = "traco"
label = "TraCo/2"
overrides = { learn = { traco = { order_interval = 2 } } }
"#;

    #[test]
    fn cells_expand_seed_by_seed_with_their_configs() {
        let grid = Grid::from_toml_str(GRID, "t.toml").unwrap();
        let plan = grid.plan("t.toml", Path::new("exp")).unwrap();
        let ids: Vec<&str> = plan.cells.iter().map(|c| c.id.as_str()).collect();
        assert_eq!(
            ids,
            [
                "synthetic-random-s0",
                "synthetic-ippo-s0",
                "synthetic-traco-k2-s0",
                "synthetic-ippo-s1",
                "synthetic-traco-k2-s1"
            ]
        );
        assert_eq!(plan.configs.len(), 2, "{:?}", plan.configs);
        let (path, text) = &plan.configs[1];
        assert_eq!(path, Path::new("exp/configs/synthetic-traco-k2.toml"));
        assert!(
            text.contains("order_interval = 2") && text.contains("epochs = 2"),
            "{text}"
        );
        let k2 = &plan.cells[2];
        assert_eq!(k2.label, "TraCo/2");
        let train = k2.train_command().unwrap();
        assert_eq!(
            train.join(" "),
            "train --config exp/configs/synthetic-traco-k2.toml --net synthetic --algo traco \
             --steps 100 --seed 0 --out exp/runs/synthetic-traco-k2-s0"
        );
    }

    #[test]
    fn bad_grids_name_the_key() {
        let cases = [
            ("algorithms = [\"dqn\"]", "dqn"),
            ("seeds = []", "seeds"),
            ("[overrides.learn.ppo]\nclip = 2.0", "ppo.clip"),
            ("[overrides.learn]\nalgorithmm = 1", "algorithmm"),
            ("[eval]\nepisodes = 0", "eval.episodes"),
            ("[generalisation]\nagents = []", "generalisation.agents"),
            (
                "[overrides.learn]\nalgorithm = \"traco\"",
                "overrides.learn.algorithm",
            ),
        ];
        for (extra, needle) in cases {
            let mut text = String::from("name = \"t\"\nsteps = 10\nseeds = [0]\n");
            if !extra.starts_with("algorithms") {
                text.push_str("algorithms = [\"ippo\"]\n");
            }
            if extra.starts_with("seeds") {
                text = text.replace("seeds = [0]\n", "");
            }
            text.push_str(extra);
            text.push_str("\n[[scenario]]\nnet = \"synthetic\"\n");
            let err = Grid::from_toml_str(&text, "g.toml")
                .and_then(|g| g.plan("g.toml", Path::new("e")))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(needle) && err.contains("g.toml"),
                "{extra}: {err}"
            );
        }
    }

    #[test]
    fn cell_configs_name_their_algorithm_only_when_written() {
        let config_of = |plan: &Plan, cell: &str| match &plan.cell(cell).unwrap().kind {
            CellKind::Train {
                config,
                config_text,
                config_hash_with_base_algorithm,
                ..
            } => (
                config.clone(),
                config_text.clone(),
                *config_hash_with_base_algorithm,
            ),
            CellKind::Baseline { .. } => panic!("{cell} is a baseline"),
        };
        // The synthetic scenario's base config is empty (no `[learn]` table): each written
        // cell config gets one naming its algorithm, a variant's too.
        let plan = Grid::from_toml_str(GRID, "t.toml")
            .unwrap()
            .plan("t.toml", Path::new("exp"))
            .unwrap();
        for (cell, algorithm) in [
            ("synthetic-ippo-s0", "ippo"),
            ("synthetic-traco-k2-s1", "traco"),
        ] {
            let (path, text, earlier) = config_of(&plan, cell);
            let text = text.unwrap();
            let config = RunConfig::from_toml_str(&text, cell).unwrap();
            assert_eq!(config.learn.algorithm.as_str(), algorithm, "{text}");
            assert!(path.is_some());
            // The text of then had no `[learn]` table of its own (only its sub-tables):
            // another text, whose fingerprint is kept.
            let then = text.replace(&format!("[learn]\nalgorithm = \"{algorithm}\"\n\n"), "");
            assert_ne!(then, text);
            assert_eq!(earlier, Some(config_hash(&then)), "{text}");
        }
        // No overrides: no cell config, nothing to name, nothing of then to match.
        let bare = "name = \"b\"\nsteps = 10\nseeds = [0]\nalgorithms = [\"copo\"]\n\
                    [[scenario]]\nnet = \"synthetic\"\n";
        let plan = Grid::from_toml_str(bare, "b.toml")
            .unwrap()
            .plan("b.toml", Path::new("exp"))
            .unwrap();
        assert!(plan.configs.is_empty());
        assert_eq!(config_of(&plan, "synthetic-copo-s0"), (None, None, None));
        let cell = plan.cell("synthetic-copo-s0").unwrap();
        assert!(cell.is_same_training(&cell.train_identity()));
        assert!(!cell.is_same_training(&cell.train_identity().replace("copo", "ippo")));
    }

    #[test]
    fn the_episode_end_is_the_identitys_own_part() {
        let cell_of = |env: &str| {
            let text = if env.is_empty() {
                GRID.to_string()
            } else {
                GRID.replace(
                    "[overrides.learn.ppo]",
                    &format!("[overrides.env]\n{env}\n[overrides.learn.ppo]"),
                )
            };
            let plan = Grid::from_toml_str(&text, "t.toml")
                .unwrap()
                .plan("t.toml", Path::new("exp"))
                .unwrap();
            plan.cell("synthetic-ippo-s0").unwrap().clone()
        };
        let identity_of = |env: &str| cell_of(env).train_identity();
        let default = identity_of("");
        assert!(default.ends_with(" [end reference]"), "{default}");
        // Naming the default end is the same training; the other end is another one, whose
        // config fingerprint (the text without the end's line) is the same.
        assert_eq!(identity_of("end_at_horizon = false"), default);
        let horizon = identity_of("end_at_horizon = true");
        assert_eq!(
            horizon,
            default.replace(" [end reference]", " [end horizon]"),
            "{default}"
        );
        let cell = cell_of("");
        assert!(cell.is_same_training(&default));
        assert!(!cell.is_same_training(&horizon));
        // An identity of before the end was named fits neither end.
        let then = default.replace(" [end reference]", "");
        assert!(!cell.is_same_training(&then));
        assert!(super::super::plan::why_changed(&then).contains("unknown"));
        assert_eq!(super::super::plan::why_changed(&default), "");
    }

    #[test]
    fn a_cell_planned_before_plans_recorded_the_end_is_not_run() {
        let plan = Grid::from_toml_str(GRID, "t.toml")
            .unwrap()
            .plan("t.toml", Path::new("exp"))
            .unwrap();
        // A plan.json of before: its training cells lack the field.
        let mut json: serde_json::Value = serde_json::to_value(&plan).unwrap();
        for cell in json["cells"].as_array_mut().unwrap() {
            cell["kind"]
                .as_object_mut()
                .unwrap()
                .remove("end_at_horizon");
        }
        let old: Plan = serde_json::from_value(json).unwrap();
        let cell = old.cell("synthetic-ippo-s0").unwrap();
        assert!(cell.train_identity().ends_with(" [end unknown]"));
        assert!(!cell.is_same_training(&plan.cell("synthetic-ippo-s0").unwrap().train_identity()));
        let exp = tempfile::tempdir().unwrap();
        let err = super::super::cell::CellRunner::run(exp.path(), cell, Path::new("/bin/false"))
            .expect_err("refused")
            .to_string();
        assert!(err.contains("plan it again"), "{err}");
        // Nothing was started: no state file.
        assert!(!exp.path().join("state/synthetic-ippo-s0.json").exists());
    }

    #[test]
    fn the_config_fingerprint_is_the_text_without_the_end() {
        use super::super::plan::{config_hash, fnv1a};
        // Wherever `[env]` falls, and whether the end's line is its only entry or not, the
        // fingerprint is that of the text TOML writes without the key.
        for body in [
            "[env]\nend_at_horizon = true\n\n[learn]\nalgorithm = \"ippo\"\n",
            "[a]\nx = 1\n\n[env]\nend_at_horizon = true\n\n[learn]\ny = 2\n",
            "[a]\nx = 1\n\n[env]\nend_at_horizon = false\n",
            "[env]\nagents = 4\nend_at_horizon = true\nhorizon = 9\n\n[learn]\ny = 2\n",
        ] {
            let mut table: toml::Table = toml::from_str(body).unwrap();
            assert_eq!(
                toml::to_string(&table).unwrap(),
                body,
                "the body is TOML's own"
            );
            let env = table.get_mut("env").unwrap().as_table_mut().unwrap();
            env.remove("end_at_horizon");
            if env.is_empty() {
                table.remove("env");
            }
            let without = toml::to_string(&table).unwrap();
            let header = "# a header line\n";
            assert_eq!(
                config_hash(&format!("{header}{body}")),
                fnv1a(format!("{header}{without}").as_bytes()),
                "{body:?} -> {without:?}"
            );
        }
    }

    #[test]
    fn overrides_merge_tables_and_replace_values() {
        let mut base: toml::Table = toml::from_str("[a]\nx = 1\ny = [1]\n[b]\nz = 1\n").unwrap();
        let over: toml::Table = toml::from_str("[a]\ny = [2]\nw = 3\n").unwrap();
        merge_toml(&mut base, &over);
        assert_eq!(
            toml::to_string(&base).unwrap(),
            "[a]\nw = 3\nx = 1\ny = [2]\n\n[b]\nz = 1\n"
        );
    }
}
