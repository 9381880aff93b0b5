//! `experiment report`: `report.md` and its pictures, from the cells' own files only
//! (each run folder's `config.toml`, `progress.csv` and `eval-*.json`; the plan names the
//! cells). Same files in, same bytes out: no clock, no absolute path, fixed order and
//! number formats.
//!
//! Numbers: per cell, the evaluation's means over its episodes; per scenario and policy,
//! the mean and the sample standard deviation (n - 1; the mean alone with one seed) of
//! those over the seeds. "best" is the checkpoint the training-log rule picks
//! ([`super::training_log`]); "training max" is that rule's window mean, the kind of
//! number the MetaDrive reference is.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::cell::{best_checkpoint, best_existing};
use super::figures::{self, Band, RadarPanel};
use super::plan::{Cell, CellKind, Plan};
use super::reference::{self, interval_reference, reference_text};
use super::training_log::{TrainingLog, BEST_WINDOW};
use super::{read_file, write_file, ExperimentError};
use crate::env::factory::scenario_kind_of;
use crate::learn::run::RunConfig;

/// Which evaluation the figures (radar, ablation, interval table) show.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FigureCheckpoint {
    #[default]
    Last,
    Best,
}

/// Means of one evaluation (one agent count).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub agents: Option<usize>,
    pub episodes: usize,
    pub success: f64,
    pub safety: f64,
    pub efficiency: f64,
}

/// An `eval-*.json` file: its checkpoint (`None`: a baseline) and its results.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalFile {
    pub checkpoint: Option<String>,
    pub seed: u64,
    pub episodes: usize,
    pub results: Vec<Metrics>,
}

impl EvalFile {
    pub fn read(path: &Path) -> Result<Self, ExperimentError> {
        let text = read_file(path)?;
        let fail = |reason: String| ExperimentError::Read {
            path: path.to_path_buf(),
            reason,
        };
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| fail(format!("not JSON: {e}")))?;
        let mean = |r: &serde_json::Value, k: &str| {
            r[k]["mean"]
                .as_f64()
                .ok_or_else(|| fail(format!("no {k}.mean in a result")))
        };
        let results = v["results"]
            .as_array()
            .ok_or_else(|| fail("no `results` array".into()))?
            .iter()
            .map(|r| {
                Ok(Metrics {
                    agents: r["agents"].as_u64().map(|a| a as usize),
                    episodes: r["episodes"].as_u64().unwrap_or(0) as usize,
                    success: mean(r, "success_rate")?,
                    safety: mean(r, "safety")?,
                    efficiency: mean(r, "efficiency")?,
                })
            })
            .collect::<Result<Vec<_>, ExperimentError>>()?;
        Ok(Self {
            checkpoint: v["checkpoint"].as_str().map(str::to_string),
            seed: v["seed"].as_u64().unwrap_or(0),
            episodes: v["episodes"].as_u64().unwrap_or(0) as usize,
            results,
        })
    }
}

/// Everything the report uses of one cell.
#[derive(Debug, Clone, Default)]
struct CellData {
    order_interval: Option<usize>,
    train_agents: Option<usize>,
    log: Option<TrainingLog>,
    last: Option<Metrics>,
    /// The best checkpoint's iteration (`None`: the best is the last) and its evaluation.
    best: Option<(Option<u64>, Metrics)>,
    baseline: Option<Metrics>,
    generalisation: Vec<Metrics>,
    /// What is missing, for the notes.
    missing: Vec<String>,
}

fn relative(path: &Path, base: &Path) -> String {
    path.strip_prefix(base)
        .unwrap_or(path)
        .display()
        .to_string()
}

/// The eval file of `run` for `seed` written for a baseline (checkpoint null).
fn baseline_eval(run: &Path, seed: u64) -> Option<EvalFile> {
    let suffix = format!("-s{seed}.json");
    let mut names: Vec<String> = std::fs::read_dir(run)
        .ok()?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("eval-") && n.ends_with(&suffix))
        .collect();
    names.sort();
    names
        .iter()
        .filter_map(|n| EvalFile::read(&run.join(n)).ok())
        .find(|f| f.checkpoint.is_none())
}

fn read_cell(cell: &Cell) -> CellData {
    let run = &cell.run_dir;
    let mut d = CellData::default();
    match RunConfig::from_file(&run.join("config.toml")) {
        Ok(c) => {
            d.order_interval = Some(c.learn.traco.order_interval);
            d.train_agents = c.env.agents;
        }
        Err(_) => {
            d.missing.push("config.toml".into());
            return d;
        }
    }
    let main = |f: &EvalFile| {
        (f.episodes == cell.eval_episodes)
            .then(|| f.results.first().copied())
            .flatten()
    };
    match &cell.kind {
        CellKind::Train { .. } => {
            match TrainingLog::read(&run.join("progress.csv")) {
                Ok(l) if l.env_steps() >= cell.steps => d.log = Some(l),
                Ok(l) => {
                    d.missing.push(format!(
                        "training ({} of {} env steps)",
                        l.env_steps(),
                        cell.steps
                    ));
                    return d;
                }
                Err(_) => {
                    d.missing.push("progress.csv".into());
                    return d;
                }
            }
            let last = run.join(format!("eval-last-s{}.json", cell.eval_seed));
            d.last = EvalFile::read(&last).ok().as_ref().and_then(main);
            if d.last.is_none() {
                d.missing.push(relative(&last, run));
            }
            if cell.eval_best {
                match best_for_report(run, cell.eval_seed) {
                    Ok(Some((it, _))) => {
                        let p = run.join(format!("eval-iter-{it:06}-s{}.json", cell.eval_seed));
                        match EvalFile::read(&p).ok().as_ref().and_then(main) {
                            Some(m) => d.best = Some((Some(it), m)),
                            None => d.missing.push(relative(&p, run)),
                        }
                    }
                    Ok(None) => d.best = d.last.map(|m| (None, m)),
                    Err(_) => d.missing.push("best checkpoint".into()),
                }
            }
            if let Some(g) = &cell.generalisation {
                let p = run.join(format!("eval-last-s{}.json", g.seed));
                match EvalFile::read(&p) {
                    Ok(f) if f.episodes == g.episodes => d.generalisation = f.results,
                    _ => d.missing.push(relative(&p, run)),
                }
            }
        }
        CellKind::Baseline { .. } => {
            d.baseline = baseline_eval(run, cell.eval_seed).as_ref().and_then(main);
            if d.baseline.is_none() {
                d.missing
                    .push(format!("baseline eval (seed {})", cell.eval_seed));
            }
            if let Some(g) = &cell.generalisation {
                match baseline_eval(run, g.seed) {
                    Some(f) if f.episodes == g.episodes => d.generalisation = f.results,
                    _ => d
                        .missing
                        .push(format!("generalisation eval (seed {})", g.seed)),
                }
            }
        }
    }
    d
}

fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Mean and sample standard deviation (n - 1; 0 for one value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedStat {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

impl SeedStat {
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Self { mean, std, n })
    }

    /// `mean ± std`; the mean alone for one value (no spread to show).
    fn show(s: Option<Self>, p: usize) -> String {
        match s {
            Some(s) if s.n == 1 => format!("{:.p$}", s.mean),
            Some(s) => format!("{:.p$} ± {:.p$}", s.mean, s.std),
            None => "n/a".into(),
        }
    }
}

/// The three metrics over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Triple {
    success: SeedStat,
    safety: SeedStat,
    efficiency: SeedStat,
}

fn triple(ms: &[Metrics]) -> Option<Triple> {
    Some(Triple {
        success: SeedStat::of(&ms.iter().map(|m| m.success).collect::<Vec<_>>())?,
        safety: SeedStat::of(&ms.iter().map(|m| m.safety).collect::<Vec<_>>())?,
        efficiency: SeedStat::of(&ms.iter().map(|m| m.efficiency).collect::<Vec<_>>())?,
    })
}

/// One policy (algorithm, variant or baseline) on one scenario: its cells over the seeds.
struct Group<'a> {
    variant: String,
    label: String,
    algorithm: Option<String>,
    baseline: Option<String>,
    colour: usize,
    cells: Vec<(&'a Cell, &'a CellData)>,
}

impl Group<'_> {
    fn last(&self) -> Vec<Metrics> {
        self.cells
            .iter()
            .filter_map(|(_, d)| d.last.or(d.baseline))
            .collect()
    }
    fn best(&self) -> Vec<Metrics> {
        self.cells
            .iter()
            .filter_map(|(_, d)| d.best.map(|b| b.1).or(d.baseline))
            .collect()
    }
    fn chosen(&self, which: FigureCheckpoint) -> Vec<Metrics> {
        match which {
            FigureCheckpoint::Last => self.last(),
            FigureCheckpoint::Best => self.best(),
        }
    }
}

/// The best-by-training-log checkpoint's iteration for the report: from the checkpoints
/// when the run folder has them; in a folder copied without its checkpoints (results kept
/// in the repository), the rule's iteration or the next multiple of `checkpoint_every`
/// that has an evaluation file of `seed`, which was made from that checkpoint.
fn best_for_report(run: &Path, seed: u64) -> Result<Option<(u64, PathBuf)>, ExperimentError> {
    if run.join("checkpoints").is_dir() {
        best_checkpoint(run)
    } else {
        best_existing(run, |it| {
            run.join(format!("eval-iter-{it:06}-s{seed}.json"))
        })
    }
}

/// Writes the report of the experiment in `plan.dir` into `out`: `report.md` and the
/// PNGs. Returns the path of `report.md`.
pub fn write_report(
    plan: &Plan,
    out: &Path,
    figures_from: FigureCheckpoint,
) -> Result<PathBuf, ExperimentError> {
    std::fs::create_dir_all(out).map_err(|source| ExperimentError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let md = render(plan, out, figures_from, "")?;
    let path = out.join("report.md");
    write_file(&path, md.as_bytes())?;
    Ok(path)
}

/// Renders `report.md` (drawing the pictures into `out`); image links get `link_prefix`.
pub fn render(
    plan: &Plan,
    out: &Path,
    figures_from: FigureCheckpoint,
    link_prefix: &str,
) -> Result<String, ExperimentError> {
    let data: Vec<CellData> = plan.cells.iter().map(read_cell).collect();
    let by_id: BTreeMap<&str, &CellData> = plan
        .cells
        .iter()
        .zip(&data)
        .map(|(c, d)| (c.id.as_str(), d))
        .collect();

    // Scenarios and variants in plan order; colours by variant across the report.
    let mut scenarios: Vec<(&str, &str)> = Vec::new();
    let mut variants: Vec<&str> = Vec::new();
    for c in &plan.cells {
        if !scenarios.iter().any(|(s, _)| *s == c.scenario) {
            scenarios.push((&c.scenario, &c.net));
        }
        if !variants.contains(&c.variant.as_str()) {
            variants.push(&c.variant);
        }
    }
    let groups_of = |scenario: &str| -> Vec<Group<'_>> {
        let mut groups: Vec<Group> = Vec::new();
        for c in plan.cells.iter().filter(|c| c.scenario == scenario) {
            let d = by_id[c.id.as_str()];
            match groups.iter_mut().find(|g| g.variant == c.variant) {
                Some(g) => g.cells.push((c, d)),
                None => groups.push(Group {
                    variant: c.variant.clone(),
                    label: c.label.clone(),
                    algorithm: match &c.kind {
                        CellKind::Train { algorithm, .. } => Some(algorithm.clone()),
                        CellKind::Baseline { .. } => None,
                    },
                    baseline: match &c.kind {
                        CellKind::Baseline { baseline, .. } => Some(baseline.clone()),
                        CellKind::Train { .. } => None,
                    },
                    colour: variants.iter().position(|v| *v == c.variant).unwrap_or(0),
                    cells: vec![(c, d)],
                }),
            }
        }
        groups
    };
    let link = |name: &str| format!("{link_prefix}{name}");

    let mut md = String::new();
    let done = data.iter().filter(|d| d.missing.is_empty()).count();
    let _ = writeln!(md, "# Experiment `{}`\n", plan.name);
    let seeds: Vec<String> = {
        let mut s: Vec<u64> = plan.cells.iter().map(|c| c.seed).collect();
        s.sort_unstable();
        s.dedup();
        s.iter().map(u64::to_string).collect()
    };
    let steps: Vec<String> = {
        let mut s: Vec<u64> = plan
            .cells
            .iter()
            .filter(|c| !c.is_baseline())
            .map(|c| c.steps)
            .collect();
        s.sort_unstable();
        s.dedup();
        s.iter().map(u64::to_string).collect()
    };
    if let Some(c) = plan.cells.first() {
        let _ = writeln!(
            md,
            "{} cells ({} complete): {} x {} x seeds {}; {} env steps per training cell; \
             evaluation: deterministic policy, {} from seed {}.\n",
            plan.cells.len(),
            done,
            count(scenarios.len(), "scenario", "scenarios"),
            count(variants.len(), "policy", "policies"),
            seeds.join(", "),
            if steps.is_empty() {
                "-".to_string()
            } else {
                steps.join(" / ")
            },
            count(c.eval_episodes, "episode", "episodes"),
            c.eval_seed
        );
    }
    md.push_str("Each cell is a run folder made by these commands (the first cell's; the others differ in names and flags, all are in `plan.json`):\n\n");
    if let Some(c) = plan.cells.iter().find(|c| !c.is_baseline()) {
        let _ = writeln!(
            md,
            "    traco-sumo {}",
            c.train_command().unwrap_or_default().join(" ")
        );
        let _ = writeln!(md, "    traco-sumo {}", c.eval_command(None).join(" "));
        if c.eval_best {
            let _ = writeln!(
                md,
                "    traco-sumo {}    # best by training log",
                c.eval_command(Some(&c.run_dir.join("checkpoints/iter-NNNNNN.ckpt")))
                    .join(" ")
            );
        }
        if let Some(g) = c.generalisation_command(&[]) {
            let _ = writeln!(md, "    traco-sumo {}", g.join(" "));
        }
    }
    if let Some(c) = plan.cells.iter().find(|c| c.is_baseline()) {
        let _ = writeln!(
            md,
            "    traco-sumo {}    # baseline: a run folder with config.toml only",
            c.baseline_eval_command(&["--baseline".into(), c.variant.clone()])
                .join(" ")
        );
    }
    md.push('\n');

    // Per scenario: the table and the learning curves.
    for (scenario, net) in &scenarios {
        let kind = scenario_kind_of(net).or_else(|| scenario_kind_of(scenario));
        let groups = groups_of(scenario);
        let _ = writeln!(md, "## {scenario} (`{net}`)\n");
        md.push_str("| policy | seeds | checkpoint | success | safety | efficiency | training max success (5 episodes) | reference |\n");
        md.push_str("|---|---|---|---|---|---|---|---|\n");
        for g in &groups {
            let total = g.cells.len();
            let reference = reference_text(
                kind,
                g.algorithm
                    .as_deref()
                    .or(g.baseline.as_deref())
                    .unwrap_or(""),
            );
            let row =
                |md: &mut String, which: &str, ms: &[Metrics], train_max: &str, reference: &str| {
                    let t = triple(ms);
                    let _ = writeln!(
                        md,
                        "| {} | {}/{} | {} | {} | {} | {} | {} | {} |",
                        g.label,
                        ms.len(),
                        total,
                        which,
                        SeedStat::show(t.map(|t| t.success), 3),
                        SeedStat::show(t.map(|t| t.safety), 3),
                        SeedStat::show(t.map(|t| t.efficiency), 4),
                        train_max,
                        reference
                    );
                };
            if g.baseline.is_some() {
                row(&mut md, "-", &g.last(), "-", &reference);
                continue;
            }
            let maxes: Vec<f64> = g
                .cells
                .iter()
                .filter_map(|(_, d)| d.log.as_ref().and_then(TrainingLog::max_training_success))
                .collect();
            let train_max = SeedStat::show(SeedStat::of(&maxes), 3);
            row(&mut md, "last", &g.last(), &train_max, &reference);
            if g.cells.iter().any(|(c, _)| c.eval_best) {
                let its: Vec<String> = g
                    .cells
                    .iter()
                    .filter_map(|(c, d)| {
                        d.best.map(|(it, _)| match it {
                            Some(i) => format!("s{}: {i}", c.seed),
                            None => format!("s{}: last", c.seed),
                        })
                    })
                    .collect();
                let which = if its.is_empty() {
                    "best".to_string()
                } else {
                    format!("best ({})", its.join(", "))
                };
                row(&mut md, &which, &g.best(), "", "");
            }
        }
        md.push('\n');

        // Learning curves with a band over seeds.
        let bands: Vec<Band> = groups
            .iter()
            .filter(|g| g.baseline.is_none())
            .filter_map(|g| {
                let logs: Vec<&TrainingLog> =
                    g.cells.iter().filter_map(|(_, d)| d.log.as_ref()).collect();
                let points = seed_band(&logs, g.cells.first().map_or(1, |(c, _)| c.steps));
                (!points.is_empty()).then(|| Band {
                    label: format!("{} ({} seeds)", g.label, logs.len()),
                    colour: g.colour,
                    points,
                })
            })
            .collect();
        if !bands.is_empty() {
            let file = format!("learning-{scenario}.png");
            figures::band_chart(
                &out.join(&file),
                &format!("{scenario}: training success rate, mean and ± std over seeds"),
                "environment steps",
                "success rate (training episodes)",
                Some((0.0, 1.0)),
                &bands,
                None,
            )?;
            let _ = writeln!(md, "![learning curves on {scenario}]({})\n", link(&file));
        } else if groups
            .iter()
            .filter(|g| g.baseline.is_none())
            .any(|g| g.cells.iter().any(|(_, d)| d.log.is_some()))
        {
            // Say why the figure is missing when finished runs' logs are there: runs shorter
            // than their first episode (unfinished or missing runs are in the notes).
            let _ = writeln!(
                md,
                "No learning curve on {scenario}: no training episode ended in these runs' logs.\n"
            );
        }
    }

    // Radar (Fig. 4).
    let mut panels = Vec::new();
    for (scenario, _) in &scenarios {
        let groups = groups_of(scenario);
        let rows: Vec<(String, usize, Triple)> = groups
            .iter()
            .filter(|g| g.baseline.is_none())
            .filter_map(|g| triple(&g.chosen(figures_from)).map(|t| (g.label.clone(), g.colour, t)))
            .collect();
        if rows.is_empty() {
            continue;
        }
        let emax = rows
            .iter()
            .map(|r| r.2.efficiency.mean.abs())
            .fold(0.0f64, f64::max);
        panels.push(RadarPanel {
            title: scenario.to_string(),
            axes: vec!["success".into(), "safety".into(), "efficiency".into()],
            series: rows
                .iter()
                .map(|(l, c, t)| {
                    let eff = if emax > 0.0 {
                        0.5 + 0.5 * t.efficiency.mean / emax
                    } else {
                        0.5
                    };
                    (l.clone(), *c, vec![t.success.mean, t.safety.mean, eff])
                })
                .collect(),
        });
    }
    let which = match figures_from {
        FigureCheckpoint::Last => "last",
        FigureCheckpoint::Best => "best-by-training-log",
    };
    if !panels.is_empty() {
        figures::radar(
            &out.join("radar.png"),
            &format!("success, safety, efficiency ({which} checkpoints)"),
            &panels,
        )?;
        let _ = writeln!(
            md,
            "## Success, safety and efficiency (paper Fig. 4)\n\n{which} checkpoints, means over \
             seeds. Success and safety are drawn as they are (shares in [0, 1]); efficiency, \
             which can be negative, is drawn as 0.5 + 0.5 x efficiency / (the largest |efficiency| \
             on that scenario), so the middle ring is zero; its values are in the tables above.\n\n\
             ![radar chart]({})\n",
            link("radar.png")
        );
    }

    // Generalisation (Fig. 6).
    let mut gen_md = String::new();
    for (scenario, _) in &scenarios {
        let groups = groups_of(scenario);
        let mut counts: Vec<usize> = groups
            .iter()
            .flat_map(|g| {
                g.cells
                    .iter()
                    .flat_map(|(_, d)| d.generalisation.iter().filter_map(|m| m.agents))
            })
            .collect();
        counts.sort_unstable();
        counts.dedup();
        if counts.is_empty() {
            continue;
        }
        let mut bands = Vec::new();
        let _ = writeln!(gen_md, "### {scenario}\n");
        let header: Vec<String> = counts.iter().map(|a| format!("{a} agents")).collect();
        let _ = writeln!(gen_md, "| policy | seeds | {} |", header.join(" | "));
        let _ = writeln!(gen_md, "|---|---|{}", "---|".repeat(counts.len()));
        let mut train_agents = None;
        for g in &groups {
            let mut cols = Vec::new();
            let mut points = Vec::new();
            let mut n = 0;
            for &a in &counts {
                let vals: Vec<f64> = g
                    .cells
                    .iter()
                    .filter_map(|(_, d)| {
                        d.generalisation
                            .iter()
                            .find(|m| m.agents == Some(a))
                            .map(|m| m.success)
                    })
                    .collect();
                n = n.max(vals.len());
                let s = SeedStat::of(&vals);
                cols.push(SeedStat::show(s, 3));
                if let Some(s) = s {
                    points.push((
                        a as f64,
                        s.mean,
                        (s.mean - s.std).max(0.0),
                        (s.mean + s.std).min(1.0),
                    ));
                }
            }
            if n == 0 {
                continue;
            }
            if train_agents.is_none() {
                train_agents = g
                    .cells
                    .iter()
                    .find_map(|(c, d)| d.train_agents.or(c.agents));
            }
            let _ = writeln!(gen_md, "| {} | {n} | {} |", g.label, cols.join(" | "));
            bands.push(Band {
                label: g.label.clone(),
                colour: g.colour,
                points,
            });
        }
        gen_md.push('\n');
        let file = format!("generalisation-{scenario}.png");
        figures::band_chart(
            &out.join(&file),
            &format!("{scenario}: success rate over agent counts (last checkpoint)"),
            "agents at evaluation",
            "success rate",
            Some((0.0, 1.0)),
            &bands,
            train_agents.map(|a| a as f64),
        )?;
        if let Some(a) = train_agents {
            let _ = writeln!(gen_md, "Trained with {a} agents (grey line).\n");
        }
        let _ = writeln!(gen_md, "![generalisation on {scenario}]({})\n", link(&file));
    }
    if !gen_md.is_empty() {
        md.push_str("## Generalisation over agent counts (paper Fig. 6)\n\nLast checkpoint evaluated at other numbers of agents; success mean ± std over seeds.\n\n");
        md.push_str(&gen_md);
    }

    // Ablation (Fig. 7): traco against traco-nocaf.
    let mut bars = Vec::new();
    let mut abl_md = String::new();
    for (scenario, _) in &scenarios {
        let groups = groups_of(scenario);
        let pick = |v: &str| groups.iter().find(|g| g.variant == v);
        let (Some(with), Some(without)) = (pick("traco"), pick("traco-nocaf")) else {
            continue;
        };
        let mut group_bars = Vec::new();
        for g in [with, without] {
            if let Some(t) = triple(&g.chosen(figures_from)) {
                let _ = writeln!(
                    abl_md,
                    "| {scenario} | {} | {} | {} | {} | {} |",
                    g.label,
                    t.success.n,
                    SeedStat::show(Some(t.success), 3),
                    SeedStat::show(Some(t.safety), 3),
                    SeedStat::show(Some(t.efficiency), 4)
                );
                group_bars.push((g.label.clone(), g.colour, t.success.mean, t.success.std));
            }
        }
        if !group_bars.is_empty() {
            bars.push((scenario.to_string(), group_bars));
        }
    }
    if !bars.is_empty() {
        figures::grouped_bars(
            &out.join("ablation.png"),
            &format!("TraCo with and without the counterfactual advantage ({which} checkpoints)"),
            "success rate (mean ± std over seeds)",
            &bars,
        )?;
        let _ = writeln!(
            md,
            "## Ablation: the counterfactual advantage (paper Fig. 7)\n\n{which} checkpoints.\n\n\
             | scenario | policy | seeds | success | safety | efficiency |\n|---|---|---|---|---|---|\n{abl_md}\n\
             ![ablation]({})\n",
            link("ablation.png")
        );
    }

    // Order interval (Table 1): TraCo cells grouped by their run config's order interval.
    let mut intervals: BTreeMap<usize, ()> = BTreeMap::new();
    for (c, d) in plan.cells.iter().zip(&data) {
        if matches!(&c.kind, CellKind::Train { algorithm, .. } if algorithm == "traco") {
            if let Some(k) = d.order_interval {
                intervals.insert(k, ());
            }
        }
    }
    if intervals.len() > 1 {
        let _ = writeln!(
            md,
            "## Order interval (paper Table 1)\n\nTraCo cells by `learn.traco.order_interval` \
             (k: an order is held for k steps), read from each run's config.toml; {which} \
             checkpoints, mean ± std over seeds.\n\n\
             | TraCo/k | scenario | seeds | success | efficiency | safety | paper Table 1 (success, efficiency, safety) |\n\
             |---|---|---|---|---|---|---|"
        );
        for &k in intervals.keys() {
            for (scenario, net) in &scenarios {
                let kind = scenario_kind_of(net).or_else(|| scenario_kind_of(scenario));
                let ms: Vec<Metrics> = plan
                    .cells
                    .iter()
                    .zip(&data)
                    .filter(|(c, d)| {
                        c.scenario == *scenario
                            && matches!(&c.kind, CellKind::Train { algorithm, .. } if algorithm == "traco")
                            && d.order_interval == Some(k)
                    })
                    .filter_map(|(_, d)| match figures_from {
                        FigureCheckpoint::Last => d.last,
                        FigureCheckpoint::Best => d.best.map(|b| b.1),
                    })
                    .collect();
                let paper =
                    kind.and_then(|kd| interval_reference(kd, k))
                        .map_or("-".to_string(), |r| {
                            format!(
                                "{:.2} ± {:.2}, {:.2}, {:.2}",
                                r.success,
                                r.success_std.unwrap_or(0.0),
                                r.efficiency.unwrap_or(0.0),
                                r.safety.unwrap_or(0.0)
                            )
                        });
                let t = triple(&ms);
                let _ = writeln!(
                    md,
                    "| TraCo/{k} | {scenario} | {} | {} | {} | {} | {paper} |",
                    ms.len(),
                    SeedStat::show(t.map(|t| t.success), 3),
                    SeedStat::show(t.map(|t| t.efficiency), 4),
                    SeedStat::show(t.map(|t| t.safety), 3)
                );
            }
        }
        md.push('\n');
    }

    // What is missing.
    let incomplete: Vec<String> = plan
        .cells
        .iter()
        .zip(&data)
        .filter(|(_, d)| !d.missing.is_empty())
        .map(|(c, d)| format!("- `{}`: no {}", c.id, d.missing.join(", no ")))
        .collect();
    if !incomplete.is_empty() {
        let _ = writeln!(
            md,
            "## Incomplete cells\n\n{} of {} cells lack results; the tables leave them out (the \
             seeds column counts the cells that have them). Rerun `traco-sumo experiment run` to \
             complete them.\n\n{}\n",
            incomplete.len(),
            plan.cells.len(),
            incomplete.join("\n")
        );
    }

    let _ = writeln!(
        md,
        "## How the numbers are made\n\n\
         - success, safety, efficiency: `traco-sumo eval` of a checkpoint's deterministic policy \
         (the mean action), means over the evaluation episodes; per policy, mean ± sample std \
         (n - 1) of those means over the seeds (the mean alone with one seed). A baseline is \
         evaluated once per scenario: it does not learn, and every cell sees the same episodes.\n\
         - last: `checkpoints/last.ckpt` after the full budget. best: the checkpoint picked from \
         the training log alone, not by evaluation: the {BEST_WINDOW} consecutive training \
         episodes with the highest mean success rate, then the first numbered checkpoint at or \
         after the iteration in which the last of them ended (`s<seed>: <iteration>`; `last` when \
         no numbered checkpoint follows).\n\
         - training max success: that window's mean (stochastic policy, training episodes), the \
         kind of number the MetaDrive reference is.\n\
         - learning curves: per seed, the training success of the episodes ending in each of 40 \
         equal spans of environment steps (carried over spans where none ended); the line is the \
         mean over seeds, the band ± one std.\n\n{}",
        reference::FOOTNOTES
    );
    Ok(md)
}

/// Per seed, the training success in 40 equal spans of env steps up to `steps` (the mean
/// of the episodes that ended in the span, carried forward over spans without any); then
/// per span the mean over seeds and mean ± std, clamped to [0, 1].
fn seed_band(logs: &[&TrainingLog], steps: u64) -> Vec<(f64, f64, f64, f64)> {
    const SPANS: usize = 40;
    let width = (steps.max(1) as f64) / SPANS as f64;
    let per_seed: Vec<Vec<Option<f64>>> = logs
        .iter()
        .map(|log| {
            let mut sums = vec![(0.0f64, 0u64); SPANS];
            let mut before = 0;
            for r in &log.rows {
                let k = r.episodes.saturating_sub(before);
                before = before.max(r.episodes);
                if k == 0 {
                    continue;
                }
                let i = ((r.env_steps as f64 / width) as usize).min(SPANS - 1);
                sums[i].0 += r.success_rate * k as f64;
                sums[i].1 += k;
            }
            let mut carried = None;
            sums.iter()
                .map(|&(s, n)| {
                    if n > 0 {
                        carried = Some(s / n as f64);
                    }
                    carried
                })
                .collect()
        })
        .collect();
    (0..SPANS)
        .filter_map(|i| {
            let vals: Vec<f64> = per_seed.iter().filter_map(|v| v[i]).collect();
            let s = SeedStat::of(&vals)?;
            Some((
                (i as f64 + 0.5) * width,
                s.mean,
                (s.mean - s.std).max(0.0),
                (s.mean + s.std).min(1.0),
            ))
        })
        .collect()
}

/// Puts `body` into `file` between `<!-- experiment NAME -->` and
/// `<!-- /experiment NAME -->` (replacing what was there, or appending both markers).
pub fn splice_into(file: &Path, name: &str, body: &str) -> Result<(), ExperimentError> {
    let begin = format!("<!-- experiment {name} -->");
    let end = format!("<!-- /experiment {name} -->");
    let old = if file.exists() {
        read_file(file)?
    } else {
        String::new()
    };
    let section = format!("{begin}\n{body}{end}");
    let new = match (old.find(&begin), old.find(&end)) {
        (Some(b), Some(e)) if e > b => {
            format!("{}{}{}", &old[..b], section, &old[e + end.len()..])
        }
        _ => {
            let mut s = old.clone();
            if !s.is_empty() && !s.ends_with("\n\n") {
                s.push_str(if s.ends_with('\n') { "\n" } else { "\n\n" });
            }
            s.push_str(&section);
            s.push('\n');
            s
        }
    };
    write_file(file, new.as_bytes())
}

/// The path of `target` relative to the folder `from` (both made absolute first).
pub fn relative_path(target: &Path, from: &Path) -> PathBuf {
    let abs = |p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| {
            std::env::current_dir()
                .map(|d| d.join(p))
                .unwrap_or_else(|_| p.to_path_buf())
        })
    };
    let (t, f) = (abs(target), abs(from));
    let tc: Vec<_> = t.components().collect();
    let fc: Vec<_> = f.components().collect();
    let common = tc.iter().zip(&fc).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..fc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_stats_use_the_sample_std() {
        let s = SeedStat::of(&[0.2, 0.4]).unwrap();
        assert!((s.mean - 0.3).abs() < 1e-12);
        assert!((s.std - 0.02f64.sqrt()).abs() < 1e-12);
        assert_eq!(SeedStat::of(&[0.5]).unwrap().std, 0.0);
        assert!(SeedStat::of(&[]).is_none());
    }

    #[test]
    fn splice_replaces_only_its_section() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("r.md");
        std::fs::write(&f, "# Results\n\nold text\n").unwrap();
        splice_into(&f, "small", "one\n").unwrap();
        splice_into(&f, "small", "two\n").unwrap();
        let text = std::fs::read_to_string(&f).unwrap();
        assert_eq!(
            text,
            "# Results\n\nold text\n\n<!-- experiment small -->\ntwo\n<!-- /experiment small -->\n"
        );
    }

    #[test]
    fn relative_paths_climb_and_descend() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("docs");
        let b = dir.path().join("exp/report");
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        assert_eq!(relative_path(&b, &a), Path::new("../exp/report"));
    }
}
