//! What every cell of an experiment is doing, read from the experiment folder alone (state
//! files, locks, the running cells' `progress.csv` and logs), so the same view serves the
//! local runner and a grid running as a SLURM array.

use std::io::{Read as _, Seek as _, SeekFrom};
use std::path::Path;

use super::cell::{CellLock, CellRunner, CellState};
use super::plan::{Cell, ExperimentDir, Plan};
use super::training_log::TrainingLog;

/// The state of one cell.
#[derive(Debug, Clone, PartialEq)]
pub enum CellStatus {
    /// Nothing done yet, nobody on it.
    Pending,
    /// A process holds the cell's lock.
    Running {
        phase: String,
        /// Training progress: env steps done of the budget.
        env_steps: u64,
        total: u64,
        /// The latest speed the cell reported (training rows, or eval's progress lines).
        steps_per_second: Option<f64>,
        host: Option<String>,
    },
    /// Started before, nobody on it now (killed, or a failed attempt): the next run
    /// continues it.
    Interrupted {
        phase: String,
    },
    Failed {
        error: String,
    },
    Done,
}

impl CellStatus {
    pub fn is_done(&self) -> bool {
        matches!(self, CellStatus::Done)
    }
    pub fn is_running(&self) -> bool {
        matches!(self, CellStatus::Running { .. })
    }
}

/// Every cell's status, in plan order.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub cells: Vec<(String, CellStatus)>,
}

impl Snapshot {
    /// Reads the state of every cell of `plan`.
    pub fn of(plan: &Plan) -> Self {
        let dir = ExperimentDir::new(&plan.dir);
        Self {
            cells: plan
                .cells
                .iter()
                .map(|c| (c.id.clone(), cell_status(&dir, c)))
                .collect(),
        }
    }

    /// (done, running, failed, left): left counts pending and interrupted cells.
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut n = (0, 0, 0, 0);
        for (_, s) in &self.cells {
            match s {
                CellStatus::Done => n.0 += 1,
                CellStatus::Running { .. } => n.1 += 1,
                CellStatus::Failed { .. } => n.2 += 1,
                CellStatus::Pending | CellStatus::Interrupted { .. } => n.3 += 1,
            }
        }
        n
    }

    /// One line: `cells: 3 done, 2 running, 7 left (1 failed)`.
    pub fn summary(&self) -> String {
        let (done, running, failed, left) = self.counts();
        let mut s = format!(
            "cells: {done} done, {running} running, {left} left of {}",
            self.cells.len()
        );
        if failed > 0 {
            s.push_str(&format!(" ({failed} failed)"));
        }
        s
    }

    /// One line per running cell: `intersection-ippo-s0  train  4096/20000 env steps  212 steps/s`.
    pub fn running_lines(&self) -> Vec<String> {
        self.cells
            .iter()
            .filter_map(|(id, s)| match s {
                CellStatus::Running {
                    phase,
                    env_steps,
                    total,
                    steps_per_second,
                    host,
                } => {
                    let speed = steps_per_second.map_or("-".to_string(), |v| format!("{v:.0}"));
                    let mut line = if phase == "train" {
                        format!("{id}  train  {env_steps}/{total} env steps  {speed} steps/s")
                    } else {
                        format!("{id}  {phase}  {speed} env steps/s")
                    };
                    if let Some(h) = host {
                        line.push_str(&format!("  on {h}"));
                    }
                    Some(line)
                }
                _ => None,
            })
            .collect()
    }
}

fn cell_status(dir: &ExperimentDir, cell: &Cell) -> CellStatus {
    let state = CellState::load(&dir.state_path(&cell.id)).unwrap_or_default();
    if CellLock::is_held(&dir.lock_path(&cell.id)) {
        let log = TrainingLog::read(&cell.run_dir.join("progress.csv")).unwrap_or_default();
        let speed = if state.phase == "train" {
            // The mean of the latest few iterations' own speed.
            let recent: Vec<f64> = log
                .rows
                .iter()
                .rev()
                .take(5)
                .filter_map(|r| r.steps_per_second)
                .collect();
            (!recent.is_empty()).then(|| recent.iter().sum::<f64>() / recent.len() as f64)
        } else {
            eval_speed(&dir.log_path(&cell.id))
        };
        return CellStatus::Running {
            phase: if state.phase.is_empty() {
                "starting".into()
            } else {
                state.phase.clone()
            },
            env_steps: log.env_steps(),
            total: cell.steps,
            steps_per_second: speed,
            host: state.host.clone(),
        };
    }
    if state.done && !CellRunner::needs_work(cell, &state) {
        return CellStatus::Done;
    }
    if let Some(error) = &state.error {
        return CellStatus::Failed {
            error: error.clone(),
        };
    }
    if state.identity.is_some() {
        return CellStatus::Interrupted {
            phase: state.phase.clone(),
        };
    }
    CellStatus::Pending
}

/// The speed in the latest `..., N env steps/s` line of a cell's log (eval's progress).
fn eval_speed(log: &Path) -> Option<f64> {
    let mut f = std::fs::File::open(log).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut tail = String::new();
    let mut bytes = Vec::new();
    f.read_to_end(&mut bytes).ok()?;
    tail.push_str(&String::from_utf8_lossy(&bytes));
    tail.lines().rev().find_map(|l| {
        let before = l
            .split(" env steps/s")
            .next()
            .filter(|_| l.contains(" env steps/s"))?;
        before.rsplit([' ', ',']).next()?.parse::<f64>().ok()
    })
}
