//! Per-episode metrics, their JSON and CSV forms, and mean and std over episodes.
//!
//! - success rate = successes / agents spawned in the episode;
//! - safety = share of spawned agents that did not crash (the paper's non-collision rate);
//! - efficiency = (N_success - N_failure) / T, where failures are crashes, out of road and toll
//!   violations (truncated agents are neither), and T is the episode length in steps
//!   ([`EpisodeMetrics::efficiency`]). The reference normalises by a fixed 1000 steps:
//!   [`EpisodeMetrics::efficiency_with`] and [`EfficiencyNorm::FixedSteps`].
//!
//! Out-of-road counts leave toll violations out (they are counted on their own);
//! [`EpisodeMetrics::out_of_road_total`] adds them, as the reference counts them.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::env::api::Outcome;
use crate::env::error::EnvError;

/// What efficiency is divided by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EfficiencyNorm {
    /// The episode's own length in steps.
    #[default]
    EpisodeLength,
    /// A fixed number of steps (the reference uses 1000).
    FixedSteps(u64),
}

/// What happened in one episode, counted from the agents' [`Outcome`]s: the one metrics
/// type of the environment (`SumoEnv::last_episode_metrics`), the learner's collector and
/// evaluation (`learn::metrics` re-exports it). The rates are methods, so a count and a
/// rate can never disagree; the CSV row adds them ([`EpisodeMetrics::CSV_HEADER`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// The seed the episode was reset with.
    pub seed: u64,
    /// Environment steps the episode lasted (T).
    pub length: usize,
    /// Agents that appeared in the episode.
    pub spawned: usize,
    pub successes: usize,
    pub crashes: usize,
    /// Left the road (toll violations not included; see [`EpisodeMetrics::out_of_road_total`]).
    pub out_of_road: usize,
    pub toll_violations: usize,
    /// Agents truncated: at their own step limit, at the episode's cap (the horizon under the
    /// old end), or by a lost simulator.
    pub truncated: usize,
    /// Sum of all agents' rewards.
    pub total_reward: f64,
}

impl EpisodeMetrics {
    /// The CSV header matching [`EpisodeMetrics::to_csv_row`]: the fields, then the rates.
    pub const CSV_HEADER: &'static str = "seed,length,spawned,successes,crashes,out_of_road,toll_violations,truncated,total_reward,success_rate,safety,efficiency";

    /// An agent entered the episode.
    pub fn record_spawn(&mut self) {
        self.spawned += 1;
    }

    /// Counts one finished agent.
    pub fn record_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Success => self.successes += 1,
            Outcome::Crash => self.crashes += 1,
            Outcome::OutOfRoad => self.out_of_road += 1,
            Outcome::TollViolation => self.toll_violations += 1,
            Outcome::Horizon | Outcome::SimulatorLost => self.truncated += 1,
        }
    }

    /// Agents that reached their destination / agents spawned (0 with nobody spawned).
    pub fn success_rate(&self) -> f64 {
        ratio(self.successes, self.spawned)
    }

    /// Share of spawned agents that did not crash (the paper's non-collision rate; 1 with
    /// nobody spawned: nobody crashed).
    pub fn safety(&self) -> f64 {
        if self.spawned == 0 {
            return 1.0;
        }
        1.0 - ratio(self.crashes, self.spawned)
    }

    /// Failures: crashes, out of road, toll violations (truncations are neither success
    /// nor failure).
    pub fn failures(&self) -> usize {
        self.crashes + self.out_of_road + self.toll_violations
    }

    /// Out of road including toll violations, as the reference counts them.
    pub fn out_of_road_total(&self) -> usize {
        self.out_of_road + self.toll_violations
    }

    /// (N_success - N_failure) / T, T the episode length in steps (0 for an empty episode).
    pub fn efficiency(&self) -> f64 {
        self.efficiency_with(EfficiencyNorm::EpisodeLength)
    }

    /// (N_success - N_failure) / T with T as `norm` says (the reference: a fixed 1000).
    pub fn efficiency_with(&self, norm: EfficiencyNorm) -> f64 {
        let t = match norm {
            EfficiencyNorm::EpisodeLength => self.length as u64,
            EfficiencyNorm::FixedSteps(n) => n,
        };
        if t == 0 {
            return 0.0;
        }
        (self.successes as f64 - self.failures() as f64) / t as f64
    }

    /// Mean reward per spawned agent.
    pub fn reward_per_agent(&self) -> f64 {
        if self.spawned == 0 {
            0.0
        } else {
            self.total_reward / self.spawned as f64
        }
    }

    /// One CSV line (no newline).
    pub fn to_csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.seed,
            self.length,
            self.spawned,
            self.successes,
            self.crashes,
            self.out_of_road,
            self.toll_violations,
            self.truncated,
            self.total_reward,
            self.success_rate(),
            self.safety(),
            self.efficiency()
        )
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// Writes `rows` as a pretty JSON array.
pub fn write_json<W: Write>(mut w: W, rows: &[EpisodeMetrics]) -> Result<(), EnvError> {
    serde_json::to_writer_pretty(&mut w, rows).map_err(|e| EnvError::Serialise(e.to_string()))?;
    w.write_all(b"\n")
        .map_err(|e| EnvError::Serialise(e.to_string()))
}

/// Writes `rows` as CSV with a header line.
pub fn write_csv<W: Write>(mut w: W, rows: &[EpisodeMetrics]) -> std::io::Result<()> {
    writeln!(w, "{}", EpisodeMetrics::CSV_HEADER)?;
    for r in rows {
        writeln!(w, "{}", r.to_csv_row())?;
    }
    Ok(())
}

/// Writes through a temporary file in the same directory and renames it into place, so a
/// crash or full disk never leaves a half-written file under `path`.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), EnvError> {
    let io = |error| EnvError::Io {
        path: path.to_path_buf(),
        error,
    };
    let mut tmp_name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        write(&mut f)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Saves `rows` as JSON at `path`, atomically.
pub fn save_json(path: &Path, rows: &[EpisodeMetrics]) -> Result<(), EnvError> {
    let body = serde_json::to_vec_pretty(rows).map_err(|e| EnvError::Serialise(e.to_string()))?;
    write_atomically(path, |f| f.write_all(&body))
}

/// Saves `rows` as CSV at `path`, atomically.
pub fn save_csv(path: &Path, rows: &[EpisodeMetrics]) -> Result<(), EnvError> {
    write_atomically(path, |f| write_csv(f, rows))
}

/// Mean and standard deviation of one metric over episodes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MeanStd {
    pub mean: f64,
    /// Population standard deviation (numpy's default, ddof = 0).
    pub std: f64,
    pub n: u64,
}

/// Welford's running mean and variance: stable, one pass, no stored samples.
#[derive(Debug, Clone, Copy, Default)]
struct RunningStat {
    n: u64,
    mean: f64,
    m2: f64,
}

impl RunningStat {
    fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    fn get(&self) -> MeanStd {
        MeanStd {
            mean: self.mean,
            std: if self.n == 0 {
                0.0
            } else {
                (self.m2 / self.n as f64).max(0.0).sqrt()
            },
            n: self.n,
        }
    }
}

/// Mean and std of the headline metrics over episodes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MetricsSummary {
    pub episodes: u64,
    pub success_rate: MeanStd,
    pub safety: MeanStd,
    pub efficiency: MeanStd,
    pub crashes: MeanStd,
    pub out_of_road: MeanStd,
}

/// Collects episodes and summarises them.
#[derive(Debug, Clone, Default)]
pub struct MetricsAggregator {
    success_rate: RunningStat,
    safety: RunningStat,
    efficiency: RunningStat,
    crashes: RunningStat,
    out_of_road: RunningStat,
}

impl MetricsAggregator {
    /// An empty aggregator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one episode.
    pub fn push(&mut self, m: &EpisodeMetrics) {
        self.success_rate.push(m.success_rate());
        self.safety.push(m.safety());
        self.efficiency.push(m.efficiency());
        self.crashes.push(m.crashes as f64);
        self.out_of_road.push(m.out_of_road_total() as f64);
    }

    /// The summary so far.
    pub fn summary(&self) -> MetricsSummary {
        MetricsSummary {
            episodes: self.success_rate.n,
            success_rate: self.success_rate.get(),
            safety: self.safety.get(),
            efficiency: self.efficiency.get(),
            crashes: self.crashes.get(),
            out_of_road: self.out_of_road.get(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(outcomes: &[Outcome], spawned: usize, length: usize) -> EpisodeMetrics {
        let mut m = EpisodeMetrics {
            seed: 42,
            length,
            ..Default::default()
        };
        for _ in 0..spawned {
            m.record_spawn();
        }
        for &o in outcomes {
            m.record_outcome(o);
        }
        m
    }

    #[test]
    fn episode_metrics_by_hand() {
        use Outcome::*;
        let m = episode(
            &[
                Success,
                Success,
                Success,
                Crash,
                OutOfRoad,
                TollViolation,
                Horizon,
                Horizon,
            ],
            10,
            500,
        );
        assert_eq!(m.success_rate(), 0.3);
        assert_eq!(m.safety(), 0.9);
        assert_eq!((m.out_of_road, m.out_of_road_total()), (1, 2));
        assert_eq!(m.toll_violations, 1);
        assert_eq!(m.truncated, 2);
        assert_eq!(m.failures(), 3);
        // (3 - 3) / 500
        assert_eq!(m.efficiency(), 0.0);
        let m = episode(&[Success, Success, Success, Success, Crash], 5, 600);
        assert!((m.efficiency() - 3.0 / 600.0).abs() < 1e-12);
        let fixed = m.efficiency_with(EfficiencyNorm::FixedSteps(1000));
        assert!((fixed - 0.003).abs() < 1e-12);
        let m = EpisodeMetrics {
            total_reward: 12.5,
            ..m
        };
        assert_eq!(m.reward_per_agent(), 2.5);
    }

    #[test]
    fn empty_episode_has_no_nan() {
        let m = EpisodeMetrics::default();
        assert_eq!(
            (
                m.success_rate(),
                m.safety(),
                m.efficiency(),
                m.reward_per_agent()
            ),
            (0.0, 1.0, 0.0, 0.0)
        );
        assert_eq!(m.efficiency_with(EfficiencyNorm::FixedSteps(0)), 0.0);
    }

    #[test]
    fn csv_and_json_round_trip() {
        let rows = vec![
            episode(&[Outcome::Success, Outcome::Crash], 4, 100),
            episode(&[Outcome::Success, Outcome::Crash], 4, 200),
        ];
        let mut csv = Vec::new();
        write_csv(&mut csv, &rows).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], EpisodeMetrics::CSV_HEADER);
        assert_eq!(lines[1], "42,100,4,1,1,0,0,0,0,0.25,0.75,0");
        // The header names are the serde field names, in order, then the three rates.
        let json = serde_json::to_value(&rows[0]).unwrap();
        let mut keys: Vec<String> = json.as_object().unwrap().keys().cloned().collect();
        keys.extend(["success_rate", "safety", "efficiency"].map(String::from));
        let mut header: Vec<String> = EpisodeMetrics::CSV_HEADER
            .split(',')
            .map(String::from)
            .collect();
        header.sort();
        keys.sort();
        assert_eq!(header, keys);
        assert_eq!(lines[1].split(',').count(), header.len());
        let mut buf = Vec::new();
        write_json(&mut buf, &rows).unwrap();
        let back: Vec<EpisodeMetrics> = serde_json::from_slice(&buf).unwrap();
        assert_eq!(back, rows);
    }

    #[test]
    fn files_are_written_and_bad_paths_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let rows = vec![episode(&[Outcome::Success], 1, 100)];
        let json = dir.path().join("m.json");
        save_json(&json, &rows).unwrap();
        let back: Vec<EpisodeMetrics> =
            serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        assert_eq!(back, rows);
        let csv = dir.path().join("m.csv");
        save_csv(&csv, &rows).unwrap();
        assert!(std::fs::read_to_string(&csv).unwrap().starts_with("seed,"));
        assert!(!dir.path().join("m.csv.tmp").exists());
        let err = save_csv(&dir.path().join("missing/dir/m.csv"), &rows).unwrap_err();
        assert!(matches!(err, EnvError::Io { .. }));
    }

    #[test]
    fn aggregator_mean_and_population_std() {
        let mut a = MetricsAggregator::new();
        for (s, spawned) in [(1usize, 4usize), (3, 4)] {
            let outcomes: Vec<Outcome> = (0..s).map(|_| Outcome::Success).collect();
            a.push(&episode(&outcomes, spawned, 100));
        }
        let s = a.summary();
        assert_eq!(s.episodes, 2);
        // success rates 0.25 and 0.75: mean 0.5, population std 0.25.
        assert!((s.success_rate.mean - 0.5).abs() < 1e-12);
        assert!((s.success_rate.std - 0.25).abs() < 1e-12);
        assert_eq!(s.safety.std, 0.0);
        assert_eq!(
            MetricsAggregator::new().summary().success_rate,
            MeanStd::default()
        );
        // Toll violations count as out of road here, as in the reference.
        let mut a = MetricsAggregator::new();
        a.push(&episode(
            &[Outcome::OutOfRoad, Outcome::TollViolation],
            2,
            10,
        ));
        assert_eq!(a.summary().out_of_road.mean, 2.0);
    }
}
