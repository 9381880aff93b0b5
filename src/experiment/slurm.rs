//! SLURM: an sbatch array script with one task per unfinished cell, each task running the
//! cell through the same entry point as the local runner
//! (`traco-sumo experiment cell EXP --index $SLURM_ARRAY_TASK_ID`), and its submission.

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

/// `0-3,5,7-9` for the indices 0 1 2 3 5 7 8 9 (sorted, deduplicated).
pub fn array_spec(indices: &[usize]) -> String {
    let mut v = indices.to_vec();
    v.sort_unstable();
    v.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let start = v[i];
        let mut end = start;
        while i + 1 < v.len() && v[i + 1] == end + 1 {
            i += 1;
            end = v[i];
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    parts.join(",")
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
    let mut array = array_spec(indices);
    if let Some(k) = options.max_parallel {
        array.push_str(&format!("%{k}"));
    }
    let mut s = format!(
        "#!/bin/bash\n\
         # Written by `traco-sumo experiment submit`: one array task per unfinished cell of\n\
         # experiment {name}; task i runs cell i of {plan} (the order of `experiment run`)\n\
         # through the same entry point as the local runner. Finished cells are skipped, an\n\
         # interrupted one resumes; resubmitting is safe.\n",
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
    s.push_str(&format!(
        "set -euo pipefail\nexec {} experiment cell {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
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
    fn array_specs_compress_runs() {
        assert_eq!(array_spec(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3,5,7-9");
        assert_eq!(array_spec(&[4]), "4");
        assert_eq!(array_spec(&[2, 1, 1]), "1-2");
    }

    #[test]
    fn quoting_leaves_plain_paths_alone() {
        assert_eq!(quote("/a/b-c_d.e"), "/a/b-c_d.e");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}
