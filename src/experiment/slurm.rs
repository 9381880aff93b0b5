//! SLURM: an sbatch array script with one task per unfinished cell, each task running its
//! cell through the same entry point as the local runner (`traco-sumo experiment cell EXP
//! --id CELL`), and its submission. The script names its cells itself (task i runs the
//! i-th of its list), so a grid changed and replanned while a job waits in the queue
//! cannot shift its tasks onto other cells.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::plan::{ExperimentDir, Plan};
use super::{write_file, ExperimentError};

/// sbatch settings (each `None` leaves the cluster's default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// `--time`, e.g. `12:00:00`.
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    /// `--mem`, e.g. `4G`.
    pub mem: Option<String>,
    pub account: Option<String>,
    pub qos: Option<String>,
    /// At most this many tasks at once (`--array=...%K`).
    pub max_parallel: Option<usize>,
    /// More `#SBATCH` lines, as given (e.g. `--constraint=avx2`).
    pub extra: Vec<String>,
}

fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-:=+,@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The sbatch script for the cells at `indices` of `plan`. `bin` is the traco-sumo binary
/// (on a file system the nodes see), `workdir` the folder the grid's relative paths are
/// relative to (the tasks start there).
pub fn script(
    plan: &Plan,
    indices: &[usize],
    bin: &Path,
    workdir: &Path,
    options: &SlurmOptions,
) -> String {
    let dir = ExperimentDir::new(&plan.dir);
    let ids: Vec<&str> = indices
        .iter()
        .filter_map(|&i| plan.cells.get(i))
        .map(|c| c.id.as_str())
        .collect();
    let mut array = format!("0-{}", ids.len().saturating_sub(1));
    if let Some(k) = options.max_parallel {
        array.push_str(&format!("%{k}"));
    }
    let mut s = format!(
        "#!/bin/bash\n\
         # Written by `traco-sumo experiment submit`: one array task per unfinished cell of\n\
         # experiment {name} (cells planned in {plan}); task i runs the i-th cell of the list\n\
         # below through the same entry point as the local runner. A finished cell is\n\
         # skipped, an interrupted one resumes, a cell another process runs is left to it:\n\
         # resubmitting is safe.\n",
        name = plan.name,
        plan = dir.plan_path().display()
    );
    let mut line = |k: &str, v: &str| s.push_str(&format!("#SBATCH --{k}={}\n", quote(v)));
    line("job-name", &format!("traco-{}", plan.name));
    line("array", &array);
    line("chdir", &workdir.display().to_string());
    line(
        "output",
        &dir.slurm_dir().join("%A_%a.out").display().to_string(),
    );
    line("ntasks", "1");
    if let Some(p) = &options.partition {
        line("partition", p);
    }
    if let Some(t) = &options.time {
        line("time", t);
    }
    if let Some(c) = options.cpus_per_task {
        line("cpus-per-task", &c.to_string());
    }
    if let Some(m) = &options.mem {
        line("mem", m);
    }
    if let Some(a) = &options.account {
        line("account", a);
    }
    if let Some(q) = &options.qos {
        line("qos", q);
    }
    for x in &options.extra {
        let x = x.trim_start_matches('-');
        s.push_str(&format!("#SBATCH --{x}\n"));
    }
    s.push_str("set -euo pipefail\ncells=(\n");
    for id in &ids {
        s.push_str(&format!("  {}\n", quote(id)));
    }
    s.push_str(&format!(
        ")\nexec {} experiment cell {} --id \"${{cells[$SLURM_ARRAY_TASK_ID]}}\"\n",
        quote(&bin.display().to_string()),
        quote(&plan.dir.display().to_string())
    ));
    s
}

/// Writes the script to `EXP/slurm/cells-<n>.sbatch` (n counts submissions) and returns
/// its path.
pub fn write_script(plan: &Plan, text: &str) -> Result<PathBuf, ExperimentError> {
    let dir = ExperimentDir::new(&plan.dir).slurm_dir();
    let mut n = 1;
    while dir.join(format!("cells-{n}.sbatch")).exists() {
        n += 1;
    }
    let path = dir.join(format!("cells-{n}.sbatch"));
    write_file(&path, text.as_bytes())?;
    Ok(path)
}

/// `sbatch --parsable SCRIPT`: the job id. The id and the script are appended to
/// `EXP/slurm/jobs.txt`.
pub fn submit(plan: &Plan, script: &Path) -> Result<String, ExperimentError> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            ExperimentError::Slurm(format!(
                "cannot run sbatch ({e}); is SLURM installed here? `--dry-run` writes the script \
                 without submitting it"
            ))
        })?;
    if !out.status.success() {
        return Err(ExperimentError::Slurm(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let id = stdout
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    if id.is_empty() {
        return Err(ExperimentError::Slurm(format!(
            "sbatch printed no job id: {stdout:?}"
        )));
    }
    let jobs = ExperimentDir::new(&plan.dir).slurm_dir().join("jobs.txt");
    let mut text = std::fs::read_to_string(&jobs).unwrap_or_default();
    text.push_str(&format!("{id} {}\n", script.display()));
    write_file(&jobs, text.as_bytes())?;
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_lists_its_cells_and_runs_the_cell_entry_point() {
        let text = "name = \"g\"\nsteps = 10\nseeds = [0, 1, 2]\nalgorithms = [\"ippo\"]\n\
                    [[scenario]]\nnet = \"synthetic\"\n";
        let plan = crate::experiment::grid::Grid::from_toml_str(text, "g.toml")
            .unwrap()
            .plan("g.toml", Path::new("exp"))
            .unwrap();
        let options = SlurmOptions {
            partition: Some("gpu".into()),
            max_parallel: Some(4),
            extra: vec!["--constraint=avx2".into()],
            ..Default::default()
        };
        let s = script(
            &plan,
            &[0, 2],
            Path::new("/opt/traco-sumo"),
            Path::new("/work"),
            &options,
        );
        for line in [
            "#SBATCH --array=0-1%4\n",
            "#SBATCH --chdir=/work\n",
            "#SBATCH --output=exp/slurm/%A_%a.out\n",
            "#SBATCH --partition=gpu\n",
            "#SBATCH --constraint=avx2\n",
            "cells=(\n  synthetic-ippo-s0\n  synthetic-ippo-s2\n)\n",
            "exec /opt/traco-sumo experiment cell exp --id \"${cells[$SLURM_ARRAY_TASK_ID]}\"\n",
        ] {
            assert!(s.contains(line), "no {line:?} in\n{s}");
        }
    }

    #[test]
    fn quoting_leaves_plain_paths_alone() {
        assert_eq!(quote("/a/b-c_d.e"), "/a/b-c_d.e");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}
