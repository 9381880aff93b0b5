//! Episode metrics (SCENARIOS.md "Metrics") and the `progress.csv` row.
//!
//! [`EpisodeMetrics`] is the environment's type ([`crate::env::metrics`]), re-exported here
//! for the learner's collector, evaluation and summaries.

use serde::Serialize;

pub use crate::env::metrics::EpisodeMetrics;

/// Means over several episodes.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MetricsSummary {
    pub episodes: usize,
    pub success_rate: f64,
    pub safety: f64,
    pub efficiency: f64,
    pub reward_per_agent: f64,
}

impl MetricsSummary {
    /// Means of the per-episode metrics (all zero, safety included, with no episode).
    pub fn of(episodes: &[EpisodeMetrics]) -> Self {
        let n = episodes.len();
        if n == 0 {
            return Self::default();
        }
        let mean = |f: fn(&EpisodeMetrics) -> f64| episodes.iter().map(f).sum::<f64>() / n as f64;
        Self {
            episodes: n,
            success_rate: mean(EpisodeMetrics::success_rate),
            safety: mean(EpisodeMetrics::safety),
            efficiency: mean(EpisodeMetrics::efficiency),
            reward_per_agent: mean(EpisodeMetrics::reward_per_agent),
        }
    }
}

/// One row of `progress.csv`, written after every training iteration.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ProgressRow {
    pub iteration: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Agent-steps so far.
    pub agent_steps: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Means over the episodes that finished during this iteration; `None` (an empty
    /// cell in `progress.csv`) when none did: a 0 there would read as a failed episode.
    pub success_rate: Option<f64>,
    pub safety: Option<f64>,
    pub efficiency: Option<f64>,
    /// Mean reward per agent-step in this iteration's rollout.
    pub mean_reward: f64,
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub aux_loss: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
    /// KL(old || new) of the action distributions in the last epoch (what the penalty
    /// controls), the penalty coefficient used, and the critic's explained variance.
    pub kl: f64,
    pub kl_coeff: f64,
    pub explained_variance: f64,
    /// Environment steps per second over this iteration (collection + update).
    pub steps_per_second: f64,
    /// The team diagnostics of the update ([`crate::learn::TeamStats`]): empty cells where
    /// the algorithm has no such part, and in rows written before these columns existed.
    pub team: crate::learn::TeamStats,
}

impl ProgressRow {
    /// The rows in which an episode ended (the `episodes` count grew), in order: the only
    /// rows whose success rate, safety and efficiency measure something. The others leave
    /// those cells empty; older files logged 0 there, so the rule is the episode count,
    /// which reads both.
    pub fn with_ended_episodes(rows: &[ProgressRow]) -> impl Iterator<Item = &ProgressRow> {
        rows.iter()
            .scan(0, |seen, row| {
                let ended = row.episodes > *seen;
                *seen = (*seen).max(row.episodes);
                Some((ended, row))
            })
            .filter_map(|(ended, row)| ended.then_some(row))
    }

    /// The CSV header, matching [`ProgressRow::csv_line`].
    pub const CSV_HEADER: &'static str = "iteration,env_steps,agent_steps,episodes,success_rate,safety,efficiency,mean_reward,policy_loss,value_loss,entropy,aux_loss,approx_kl,clip_fraction,kl,kl_coeff,explained_variance,steps_per_second,team_explained_variance,q_explained_variance,team_advantage_scale,team_advantage_corr,team_advantage_agreement,team_advantage_at_failures,team_q_agreement";

    /// The number of columns of rows written before the team diagnostics existed (such
    /// rows still parse, with empty team columns).
    pub const CSV_COLUMNS_BEFORE_TEAM: usize = 18;

    /// The number of columns of rows written before `team_advantage_agreement` and
    /// `team_advantage_at_failures` existed.
    pub const CSV_COLUMNS_BEFORE_AGREEMENT: usize = 22;

    /// The number of columns of rows written before `team_q_agreement` existed.
    pub const CSV_COLUMNS_BEFORE_Q_AGREEMENT: usize = 24;

    /// The row as one CSV line (no newline).
    pub fn csv_line(&self) -> String {
        let cell = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.6}"));
        let t = &self.team;
        format!(
            "{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.2},{},{},{},{},{},{},{}",
            self.iteration,
            self.env_steps,
            self.agent_steps,
            self.episodes,
            cell(self.success_rate),
            cell(self.safety),
            cell(self.efficiency),
            self.mean_reward,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.aux_loss,
            self.approx_kl,
            self.clip_fraction,
            self.kl,
            self.kl_coeff,
            self.explained_variance,
            self.steps_per_second,
            cell(t.team_explained_variance),
            cell(t.q_explained_variance),
            cell(t.team_advantage_scale),
            cell(t.team_advantage_corr),
            cell(t.team_advantage_agreement),
            cell(t.team_advantage_at_failures),
            cell(t.team_q_agreement),
        )
    }
}

/// Watches the team critic's fit in the progress rows (TraCo's V_tot; CoPO's
/// neighbourhood critic): a critic whose explained variance stays at 0 outputs a constant,
/// so the team terms built on it (A^D, eq. 12; CoPO's neighbourhood advantage) are noise,
/// while success and reward look like any other run's. It happened unnoticed: TraCo with
/// raw team targets at gamma 0.999 on the intersection fitted nothing (explained variance
/// at most 0.06 after 25k steps, 2 runs of 200k; docs/results.md).
/// [`TeamCriticWatch::observe`] says so once per `train` process (a resumed run watches
/// anew).
#[derive(Debug, Default)]
pub struct TeamCriticWatch {
    /// Consecutive rows whose team explained variance was below [`Self::FLOOR`].
    below: u64,
    /// Env steps at the first row of the current run of such rows.
    since_env_steps: u64,
    warned: bool,
}

impl TeamCriticWatch {
    /// An explained variance under this is a critic that fits nothing.
    pub const FLOOR: f64 = 0.01;
    /// Rows in a row below the floor before the watch speaks: at 500 env steps per
    /// iteration 25k steps, longer than a critic that works takes to fit (a few
    /// iterations; raw TraCo targets at gamma 0.99 took 40-80k steps and are warned about).
    pub const ROWS: u64 = 50;

    /// `Some(the warning)` the first time [`Self::ROWS`] consecutive rows have had a team
    /// explained variance below [`Self::FLOOR`]; `None` otherwise (rows without a team
    /// critic never count).
    pub fn observe(&mut self, row: &ProgressRow) -> Option<String> {
        match row.team.team_explained_variance {
            Some(ev) if ev < Self::FLOOR => {
                if self.below == 0 {
                    self.since_env_steps = row.env_steps;
                }
                self.below += 1;
            }
            _ => self.below = 0,
        }
        if self.warned || self.below < Self::ROWS {
            return None;
        }
        self.warned = true;
        Some(format!(
            "the team critic explains nothing of its returns (explained variance below {} in \
             every one of the {} iterations since env step {}, column \
             team_explained_variance of progress.csv): the team advantage built on it is noise \
             while it lasts (a critic may still fit later)",
            Self::FLOOR,
            self.below,
            self.since_env_steps
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::api::Outcome;
    use crate::learn::TeamStats;

    #[test]
    fn the_summary_success_skips_rows_without_an_ended_episode() {
        let row = |episodes, success_rate| ProgressRow {
            episodes,
            success_rate,
            ..ProgressRow::default()
        };
        let last = |rows: &[ProgressRow]| {
            ProgressRow::with_ended_episodes(rows)
                .last()
                .and_then(|r| r.success_rate)
        };
        assert_eq!(last(&[row(0, None)]), None);
        // Rows as `train` writes them now (no value without an ended episode) and as older
        // files hold them (0 there): the same rows count.
        for idle in [None, Some(0.0)] {
            let rows = [
                row(0, idle),
                row(1, Some(0.25)),
                row(1, idle),
                row(2, Some(0.5)),
                row(2, idle),
            ];
            assert_eq!(last(&rows), Some(0.5));
            let ended: Vec<u64> = ProgressRow::with_ended_episodes(&rows)
                .map(|r| r.episodes)
                .collect();
            assert_eq!(ended, [1, 2]);
        }
    }

    #[test]
    fn metrics_follow_the_definitions() {
        let mut m = EpisodeMetrics {
            length: 100,
            spawned: 10,
            ..Default::default()
        };
        for o in [Outcome::Success; 6] {
            m.record_outcome(o);
        }
        m.record_outcome(Outcome::Crash);
        m.record_outcome(Outcome::OutOfRoad);
        m.record_outcome(Outcome::Horizon);
        m.record_outcome(Outcome::Horizon);
        assert_eq!(m.success_rate(), 0.6);
        assert!((m.safety() - 0.9).abs() < 1e-12);
        assert!((m.efficiency() - 0.04).abs() < 1e-12);
        let header_cols = ProgressRow::CSV_HEADER.split(',').count();
        assert_eq!(
            ProgressRow::default().csv_line().split(',').count(),
            header_cols
        );
    }

    #[test]
    fn the_team_critic_watch_speaks_once_after_a_run_of_flat_rows() {
        let row = |env_steps, ev| ProgressRow {
            env_steps,
            team: TeamStats {
                team_explained_variance: ev,
                ..TeamStats::default()
            },
            ..ProgressRow::default()
        };
        let rows = TeamCriticWatch::ROWS;
        // No team critic (IPPO, MFPO): never.
        let mut w = TeamCriticWatch::default();
        assert!((0..3 * rows).all(|i| w.observe(&row(i, None)).is_none()));
        // A critic that fits now and then: a good row restarts the count.
        let mut w = TeamCriticWatch::default();
        for i in 0..3 * rows {
            let ev = if i % rows == rows - 1 { 0.5 } else { 0.0 };
            assert!(w.observe(&row(i, Some(ev))).is_none(), "row {i}");
        }
        // One that fits nothing: said at the ROWS-th flat row, with where it started, once.
        let mut w = TeamCriticWatch::default();
        assert!(w.observe(&row(0, Some(0.6))).is_none());
        let said: Vec<(u64, String)> = (1..=3 * rows)
            .filter_map(|i| w.observe(&row(i * 500, Some(-0.002))).map(|m| (i, m)))
            .collect();
        assert_eq!(said.len(), 1, "{said:?}");
        assert_eq!(said[0].0, rows);
        assert!(said[0].1.contains("since env step 500"), "{}", said[0].1);
        assert!(!said[0].1.contains("  "), "one line: {}", said[0].1);
    }
}
