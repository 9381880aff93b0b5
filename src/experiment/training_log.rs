//! A run's `progress.csv`, read by column name (columns may be added or reordered by
//! newer versions of `train`; only the ones named here are needed), and the rule that
//! picks the "best by training log" checkpoint.
//!
//! The rule (docs/results.md, docs/experiments.md): take the training episodes in the
//! order they ended; find the 5 consecutive episodes with the highest mean success rate
//! (the first such window on ties); the chosen checkpoint is the first numbered one
//! written at or after the iteration in which the window's last episode ended
//! (`iter-NNNNNN.ckpt`, every `run.checkpoint_every` iterations). `progress.csv` has one
//! row per iteration holding the mean success of the episodes that ended in it, so an
//! iteration in which k episodes ended counts as k episodes with that mean: exact when
//! k = 1 (the agent-step batches of docs/results.md's runs, a few dozen env steps each), an
//! approximation when several episodes end in one iteration (2000-env-step batches end
//! about two 1000-step episodes each), as `progress.csv` keeps no per-episode values. A
//! run with fewer than 5 episodes uses all of them; a run with none has no best.

use std::path::Path;

use super::{read_file, ExperimentError};

/// Episodes in the window of the best-checkpoint rule.
pub const BEST_WINDOW: usize = 5;

/// One row of `progress.csv`, the columns the experiment needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LogRow {
    pub iteration: u64,
    pub env_steps: u64,
    /// Episodes finished so far (cumulative).
    pub episodes: u64,
    /// Mean success of the episodes that ended in this iteration (0 if none did: the
    /// cell is empty, or 0 in older files; only rows whose `episodes` grew are read).
    pub success_rate: f64,
    pub safety: f64,
    pub efficiency: f64,
    /// Env steps per second of this iteration, when the column exists.
    pub steps_per_second: Option<f64>,
}

/// The parsed `progress.csv`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrainingLog {
    pub rows: Vec<LogRow>,
}

impl TrainingLog {
    /// Parses a `progress.csv` text by its header. Required columns: `iteration`,
    /// `env_steps`, `episodes`, `success_rate`; `safety`, `efficiency`,
    /// `steps_per_second` are read when present. A last line without its newline that
    /// does not parse (a write cut short) is ignored; any other bad line is an error.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ExperimentError> {
        let fail = |reason: String| ExperimentError::Read {
            path: origin.to_path_buf(),
            reason,
        };
        let mut lines = text.lines();
        let header: Vec<&str> = lines
            .next()
            .ok_or_else(|| fail("empty file (no header)".into()))?
            .trim()
            .split(',')
            .map(str::trim)
            .collect();
        let col = |name: &str| header.iter().position(|h| *h == name);
        let need = |name: &str| col(name).ok_or_else(|| fail(format!("no `{name}` column")));
        let (it, steps, eps, succ) = (
            need("iteration")?,
            need("env_steps")?,
            need("episodes")?,
            need("success_rate")?,
        );
        let (safety, eff, sps) = (col("safety"), col("efficiency"), col("steps_per_second"));
        let all: Vec<&str> = lines.collect();
        let cut_short = !text.ends_with('\n');
        let mut rows = Vec::new();
        for (n, line) in all.iter().enumerate() {
            // A last line without its newline was cut short by a kill: any prefix of a row
            // (`..,235,` or `..,23` for 235 episodes) may parse, so it is never a row.
            if line.trim().is_empty() || (cut_short && n + 1 == all.len()) {
                continue;
            }
            let f: Vec<&str> = line.trim().split(',').collect();
            let u = |i: usize| f.get(i).and_then(|v| v.trim().parse::<u64>().ok());
            let x = |i: usize| f.get(i).and_then(|v| v.trim().parse::<f64>().ok());
            // An episode mean's cell is empty in an iteration in which no episode ended.
            let episode_mean = |i: usize| match f.get(i).map(|v| v.trim()) {
                Some("") => Some(0.0),
                _ => x(i),
            };
            let row = (|| {
                Some(LogRow {
                    iteration: u(it)?,
                    env_steps: u(steps)?,
                    episodes: u(eps)?,
                    success_rate: episode_mean(succ)?,
                    safety: safety.and_then(episode_mean).unwrap_or(0.0),
                    efficiency: eff.and_then(episode_mean).unwrap_or(0.0),
                    steps_per_second: sps.and_then(x),
                })
            })();
            match row {
                Some(r) => rows.push(r),
                None => return Err(fail(format!("line {} is not a progress row", n + 2))),
            }
        }
        Ok(Self { rows })
    }

    /// Reads `RUN/progress.csv`.
    pub fn read(path: &Path) -> Result<Self, ExperimentError> {
        Self::parse(&read_file(path)?, path)
    }

    /// Env steps of the last row (0 without rows).
    pub fn env_steps(&self) -> u64 {
        self.rows.last().map_or(0, |r| r.env_steps)
    }

    /// The training episodes in the order they ended: (iteration, env steps, success).
    pub fn episodes(&self) -> Vec<(u64, u64, f64)> {
        let mut out = Vec::new();
        let mut before = 0;
        for r in &self.rows {
            let k = r.episodes.saturating_sub(before);
            before = before.max(r.episodes);
            for _ in 0..k {
                out.push((r.iteration, r.env_steps, r.success_rate));
            }
        }
        out
    }

    /// The best window of the rule: (its mean success, the iteration its last episode
    /// ended in). `None` without episodes.
    pub fn best_window(&self) -> Option<(f64, u64)> {
        let eps = self.episodes();
        if eps.is_empty() {
            return None;
        }
        let w = BEST_WINDOW.min(eps.len());
        let mut best: Option<(f64, u64)> = None;
        for end in w..=eps.len() {
            let mean = eps[end - w..end].iter().map(|e| e.2).sum::<f64>() / w as f64;
            // Strictly greater (with a tolerance for the sums' rounding): the first wins ties.
            if best.is_none_or(|(b, _)| mean > b + 1e-12) {
                best = Some((mean, eps[end - 1].0));
            }
        }
        best
    }

    /// The iteration of the checkpoint the rule picks, with checkpoints every
    /// `checkpoint_every` iterations: the first multiple at or after the window's end.
    /// `None` without episodes, without numbered checkpoints (`checkpoint_every` 0), or
    /// when the run stopped before that checkpoint was written.
    pub fn best_checkpoint_iteration(&self, checkpoint_every: u64) -> Option<u64> {
        let (_, end) = self.best_window()?;
        if checkpoint_every == 0 {
            return None;
        }
        let at = end.div_ceil(checkpoint_every) * checkpoint_every;
        let last = self.rows.last()?.iteration;
        (at <= last).then_some(at)
    }

    /// The highest mean training success over [`BEST_WINDOW`] consecutive episodes (the
    /// kind of number the reference tables give: a maximum of training success).
    pub fn max_training_success(&self) -> Option<f64> {
        self.best_window().map(|(m, _)| m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(rows: &[(u64, u64, f64)]) -> TrainingLog {
        let mut text = String::from("iteration,env_steps,episodes,success_rate,extra\n");
        for (i, &(it, eps, s)) in rows.iter().enumerate() {
            text.push_str(&format!("{it},{},{eps},{s},x\n", 10 * (i + 1)));
        }
        TrainingLog::parse(&text, Path::new("p.csv")).unwrap()
    }

    #[test]
    fn columns_are_found_by_name_in_any_order() {
        let text = "kl_coef,success_rate,episodes,iteration,env_steps,steps_per_second\n\
                    0.2,0.5,1,1,34,120.5\n0.3,0.0,1,2,68,130\n";
        let l = TrainingLog::parse(text, Path::new("p.csv")).unwrap();
        assert_eq!(l.rows.len(), 2);
        assert_eq!(l.rows[0].success_rate, 0.5);
        assert_eq!(l.rows[1].env_steps, 68);
        assert_eq!(l.rows[1].steps_per_second, Some(130.0));
        let err = TrainingLog::parse("iteration,env_steps\n", Path::new("p.csv")).unwrap_err();
        assert!(err.to_string().contains("`episodes`"), "{err}");
        let err = TrainingLog::parse(&format!("{text}x,y\n"), Path::new("p.csv")).unwrap_err();
        assert!(err.to_string().contains("line 4"), "{err}");
        // A last line cut short by a kill is not a row, and not an error.
        let l = TrainingLog::parse(&format!("{text}0.1,0.2,"), Path::new("p.csv")).unwrap();
        assert_eq!(l.rows.len(), 2);
        // Also when the cut leaves something that parses as a row.
        let torn = text
            .lines()
            .nth(2)
            .unwrap()
            .rsplit_once(',')
            .unwrap()
            .0
            .to_string();
        let l = TrainingLog::parse(&format!("{text}{torn}"), Path::new("p.csv")).unwrap();
        assert_eq!(l.rows.len(), 2, "{torn}");
        // An iteration that ended no episode has an empty success cell.
        let l = TrainingLog::parse(&format!("{text}0.3,,1,3,102,125\n"), Path::new("p.csv"));
        assert_eq!(l.unwrap().rows[2].success_rate, 0.0);
    }

    #[test]
    fn the_best_window_is_the_first_highest_mean_of_five_episodes() {
        // Episodes end at iterations 3, 5, 7, ... with successes
        // 0.1 0.2 0.9 0.9 0.9 0.9 0.9 0.0 (two windows of 0.9 x 5 tie at... no: only one).
        let successes = [0.1, 0.2, 0.9, 0.9, 0.9, 0.9, 0.9, 0.0];
        let mut rows = Vec::new();
        let mut eps = 0;
        for (k, s) in successes.iter().enumerate() {
            let it = 3 + 2 * k as u64;
            rows.push((it - 1, eps, 0.0)); // an iteration with no episode ending
            eps += 1;
            rows.push((it, eps, *s));
        }
        let l = log(&rows);
        let (mean, end) = l.best_window().unwrap();
        assert!((mean - 0.9).abs() < 1e-12);
        // The window is episodes 3..=7 (1-based), the 7th ended at iteration 3 + 2 * 6 = 15.
        assert_eq!(end, 15);
        assert_eq!(l.best_checkpoint_iteration(5), Some(15));
        assert_eq!(l.best_checkpoint_iteration(4), Some(16));
        assert_eq!(l.best_checkpoint_iteration(50), None, "run ended at 18");
        assert_eq!(l.best_checkpoint_iteration(0), None);
        // Two episodes ending in one iteration count twice.
        let l = log(&[(1, 2, 0.5), (2, 3, 1.0)]);
        assert_eq!(l.episodes().len(), 3);
        assert!((l.max_training_success().unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(log(&[(1, 0, 0.0)]).best_window(), None);
    }
}
