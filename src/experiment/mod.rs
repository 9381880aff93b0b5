//! Experiments: a grid of scenarios x algorithms x seeds, each cell an ordinary run folder
//! made by the same `traco-sumo train` and `traco-sumo eval` commands a user would type,
//! run locally or as a SLURM array, and one report over the whole grid.
//!
//! - [`grid`]: the grid file (TOML) and its expansion into a [`plan::Plan`] of cells.
//! - [`plan`]: cells, their commands, and the experiment folder's layout.
//! - [`training_log`]: `progress.csv` read by column name, and the best-checkpoint rule.
//! - [`cell`]: the per-cell entry point (`experiment cell`): train, resume, evaluate,
//!   skip what is done; a lock per cell so no two processes run the same cell.
//! - [`status`]: what every cell is doing, read from the folder (the progress view).
//! - [`report`]: `report.md` and the figures, from the cells' own files only.
//! - [`figures`]: the PNGs (learning curves with seed bands, radar, generalisation, ablation).
//! - [`reference`]: the published numbers printed beside ours.
//! - [`slurm`]: the sbatch array script and its submission.
//!
//! Experiment folder layout:
//!
//! ```text
//! EXP/grid.toml                 the grid file as last run or submitted
//! EXP/plan.json                 the expanded cells and their commands (index order)
//! EXP/configs/<scenario>-<variant>.toml   run configs of cells with overrides (--config)
//! EXP/runs/<cell>/              one ordinary run folder per cell
//! EXP/state/<cell>.json         what the cell's entry point has finished; <cell>.lock
//! EXP/logs/<cell>.log           the commands run for the cell and their output
//! EXP/slurm/                    the sbatch script, job ids, SLURM's own output
//! EXP/report/                   report.md and its pictures (`experiment report`)
//! ```

pub mod cell;
pub mod figures;
pub mod grid;
pub mod plan;
pub mod reference;
pub mod report;
pub mod slurm;
pub mod status;
pub mod training_log;

use std::path::PathBuf;

/// Errors of experiments: the grid file, the experiment folder, a cell's commands.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error("cannot read grid file {path}")]
    GridRead {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The grid file does not parse or does not fit the schema.
    #[error("grid file {origin}: {message}")]
    GridParse { origin: String, message: String },
    /// A value of the grid file is invalid; `key` names it (dotted).
    #[error("grid file {origin}: `{key}`: {message}")]
    GridInvalid {
        origin: String,
        key: String,
        message: String,
    },
    #[error("{path} is not an experiment folder: {what} is missing (run `traco-sumo experiment run GRID.toml --out {path}` first)")]
    NotAnExperiment { path: PathBuf, what: String },
    #[error("experiment {dir} has no cell {cell}; its cells are listed in {dir}/plan.json")]
    NoSuchCell { dir: PathBuf, cell: String },
    #[error("cannot write {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read {path}: {reason}")]
    Read { path: PathBuf, reason: String },
    /// Another process holds the cell's lock (a local runner or a SLURM task).
    #[error("cell {cell} is being run by another process (lock {lock} is held)")]
    CellBusy { cell: String, lock: PathBuf },
    /// The cell's run folder was trained with another command or config than the grid
    /// now asks for: continuing it would mix two experiments.
    #[error(
        "cell {cell} was started with another train command or config than the grid now \
         gives:\n  was: {was}\n  now: {now}{why}\nchoose another --out for the changed grid, or \
         delete {run} to start the cell afresh",
        why = plan::why_changed(.was)
    )]
    CellChanged {
        cell: String,
        run: PathBuf,
        was: String,
        now: String,
    },
    /// A command of the cell failed; its output is in the cell's log.
    #[error("cell {cell}: `{command}` failed ({status}); its output is in {log}")]
    CommandFailed {
        cell: String,
        command: String,
        status: String,
        log: PathBuf,
    },
    #[error("cell {cell}: cannot start `{command}`")]
    Spawn {
        cell: String,
        command: String,
        #[source]
        source: std::io::Error,
    },
    /// The training run is finished but its files say something unexpected.
    #[error("cell {cell}: {message}")]
    Cell { cell: String, message: String },
    #[error("cannot draw {path}: {message}")]
    Plot { path: PathBuf, message: String },
    #[error("SLURM: {0}")]
    Slurm(String),
}

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename), creating parents.
pub(crate) fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    let err = |source| ExperimentError::Write {
        path: path.to_path_buf(),
        source,
    };
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent).map_err(err)?;
        }
    }
    crate::learn::checkpoint::write_atomically(path, bytes).map_err(err)
}

/// Reads a file to a string with an [`ExperimentError::Read`] naming it.
pub(crate) fn read_file(path: &std::path::Path) -> Result<String, ExperimentError> {
    std::fs::read_to_string(path).map_err(|e| ExperimentError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}
