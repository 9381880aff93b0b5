//! Per-episode metrics, their JSON and CSV forms, and mean and std over episodes.
//!
//! - success rate = successes / agents spawned in the episode;
//! - safety = share of spawned agents that did not crash (the paper's non-collision rate);
//! - efficiency = (N_success - N_failure) / T, where failures are crashes, out of road and toll
//!   violations (truncated agents are neither), and T is the episode length in steps by
//!   default. The reference normalises by a fixed 1000 steps: [`EfficiencyNorm::FixedSteps`].
//!
//! Out-of-road counts include toll violations, as in the reference; they are also counted
//! on their own.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::env::api::Outcome;
use crate::env::error::EnvError;

/// Counts gathered while an episode runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EpisodeTally {
    pub spawned: u64,
    pub successes: u64,
    pub crashes: u64,
    /// Left the road (toll violations not included here).
    pub out_of_road: u64,
    pub toll_violations: u64,
    /// Horizon or simulator lost.
    pub truncated: u64,
}

impl EpisodeTally {
    /// An agent entered the episode.
    pub fn record_spawn(&mut self) {
        self.spawned += 1;
    }

    /// An agent finished with `outcome`.
    pub fn record_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Success => self.successes += 1,
            Outcome::Crash => self.crashes += 1,
            Outcome::OutOfRoad => self.out_of_road += 1,
            Outcome::TollViolation => self.toll_violations += 1,
            Outcome::Horizon | Outcome::SimulatorLost => self.truncated += 1,
        }
    }

    /// Crashes, out of road and toll violations.
    pub fn failures(&self) -> u64 {
        self.crashes + self.out_of_road + self.toll_violations
    }
}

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

/// One episode's metrics; also the CSV row (the fields in [`EpisodeMetrics::CSV_HEADER`] order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    pub episode: u64,
    pub seed: u64,
    /// Episode length, steps.
    pub length: u64,
    pub spawned: u64,
    pub successes: u64,
    pub crashes: u64,
    /// Out of road including toll violations.
    pub out_of_road: u64,
    pub toll_violations: u64,
    pub truncated: u64,
    pub success_rate: f64,
    pub safety: f64,
    pub efficiency: f64,
}

impl EpisodeMetrics {
    /// The CSV header matching [`EpisodeMetrics::to_csv_row`].
    pub const CSV_HEADER: &'static str = "episode,seed,length,spawned,successes,crashes,out_of_road,toll_violations,truncated,success_rate,safety,efficiency";

    /// Metrics from an episode's tally. With nobody spawned the success rate is 0 and safety
    /// 1 (nobody crashed); with a zero length efficiency is 0: no NaN reaches a log.
    pub fn from_tally(
        episode: u64,
        seed: u64,
        length: u64,
        tally: &EpisodeTally,
        norm: EfficiencyNorm,
    ) -> Self {
        let spawned = tally.spawned as f64;
        let (success_rate, safety) = if tally.spawned == 0 {
            (0.0, 1.0)
        } else {
            (
                tally.successes as f64 / spawned,
                1.0 - tally.crashes as f64 / spawned,
            )
        };
        let t = match norm {
            EfficiencyNorm::EpisodeLength => length,
            EfficiencyNorm::FixedSteps(n) => n,
        };
        let efficiency = if t == 0 {
            0.0
        } else {
            (tally.successes as f64 - tally.failures() as f64) / t as f64
        };
        EpisodeMetrics {
            episode,
            seed,
            length,
            spawned: tally.spawned,
            successes: tally.successes,
            crashes: tally.crashes,
            out_of_road: tally.out_of_road + tally.toll_violations,
            toll_violations: tally.toll_violations,
            truncated: tally.truncated,
            success_rate,
            safety,
            efficiency,
        }
    }

    /// One CSV line (no newline).
    pub fn to_csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.episode,
            self.seed,
            self.length,
            self.spawned,
            self.successes,
            self.crashes,
            self.out_of_road,
            self.toll_violations,
            self.truncated,
            self.success_rate,
            self.safety,
            self.efficiency
        )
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
        self.success_rate.push(m.success_rate);
        self.safety.push(m.safety);
        self.efficiency.push(m.efficiency);
        self.crashes.push(m.crashes as f64);
        self.out_of_road.push(m.out_of_road as f64);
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

    fn tally(outcomes: &[Outcome], spawned: u64) -> EpisodeTally {
        let mut t = EpisodeTally::default();
        for _ in 0..spawned {
            t.record_spawn();
        }
        for &o in outcomes {
            t.record_outcome(o);
        }
        t
    }

    #[test]
    fn episode_metrics_by_hand() {
        use Outcome::*;
        let t = tally(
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
        );
        let m = EpisodeMetrics::from_tally(3, 42, 500, &t, EfficiencyNorm::EpisodeLength);
        assert_eq!(m.success_rate, 0.3);
        assert_eq!(m.safety, 0.9);
        assert_eq!(m.out_of_road, 2);
        assert_eq!(m.toll_violations, 1);
        assert_eq!(m.truncated, 2);
        // (3 - 3) / 500
        assert_eq!(m.efficiency, 0.0);
        let t = tally(&[Success, Success, Success, Success, Crash], 5);
        let m = EpisodeMetrics::from_tally(0, 0, 600, &t, EfficiencyNorm::EpisodeLength);
        assert!((m.efficiency - 3.0 / 600.0).abs() < 1e-12);
        let m = EpisodeMetrics::from_tally(0, 0, 600, &t, EfficiencyNorm::FixedSteps(1000));
        assert!((m.efficiency - 0.003).abs() < 1e-12);
    }

    #[test]
    fn empty_episode_has_no_nan() {
        let m = EpisodeMetrics::from_tally(
            0,
            0,
            0,
            &EpisodeTally::default(),
            EfficiencyNorm::EpisodeLength,
        );
        assert_eq!((m.success_rate, m.safety, m.efficiency), (0.0, 1.0, 0.0));
    }

    #[test]
    fn csv_and_json_round_trip() {
        let t = tally(&[Outcome::Success, Outcome::Crash], 4);
        let rows = vec![
            EpisodeMetrics::from_tally(0, 1, 100, &t, EfficiencyNorm::EpisodeLength),
            EpisodeMetrics::from_tally(1, 2, 200, &t, EfficiencyNorm::EpisodeLength),
        ];
        let mut csv = Vec::new();
        write_csv(&mut csv, &rows).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], EpisodeMetrics::CSV_HEADER);
        assert_eq!(lines[1], "0,1,100,4,1,1,0,0,0,0.25,0.75,0");
        // The header names are the serde field names, in order.
        let json = serde_json::to_value(&rows[0]).unwrap();
        let keys: Vec<String> = json.as_object().unwrap().keys().cloned().collect();
        let mut header: Vec<String> = EpisodeMetrics::CSV_HEADER
            .split(',')
            .map(String::from)
            .collect();
        assert_eq!(header.len(), keys.len());
        header.sort();
        let mut keys = keys;
        keys.sort();
        assert_eq!(header, keys);
        let mut buf = Vec::new();
        write_json(&mut buf, &rows).unwrap();
        let back: Vec<EpisodeMetrics> = serde_json::from_slice(&buf).unwrap();
        assert_eq!(back, rows);
    }

    #[test]
    fn files_are_written_and_bad_paths_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let rows = vec![EpisodeMetrics::from_tally(
            0,
            1,
            100,
            &tally(&[Outcome::Success], 1),
            EfficiencyNorm::EpisodeLength,
        )];
        let json = dir.path().join("m.json");
        save_json(&json, &rows).unwrap();
        let back: Vec<EpisodeMetrics> =
            serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        assert_eq!(back, rows);
        let csv = dir.path().join("m.csv");
        save_csv(&csv, &rows).unwrap();
        assert!(std::fs::read_to_string(&csv)
            .unwrap()
            .starts_with("episode,"));
        assert!(!dir.path().join("m.csv.tmp").exists());
        let err = save_csv(&dir.path().join("missing/dir/m.csv"), &rows).unwrap_err();
        assert!(matches!(err, EnvError::Io { .. }));
    }

    #[test]
    fn aggregator_mean_and_population_std() {
        let mut a = MetricsAggregator::new();
        for (s, spawned) in [(1u64, 4u64), (3, 4)] {
            let outcomes: Vec<Outcome> = (0..s).map(|_| Outcome::Success).collect();
            a.push(&EpisodeMetrics::from_tally(
                0,
                0,
                100,
                &tally(&outcomes, spawned),
                EfficiencyNorm::EpisodeLength,
            ));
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
    }
}
