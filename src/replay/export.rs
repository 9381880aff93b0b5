//! FCD export: the deterministic policy rolled out in plain `sumo`, which writes the trace
//! itself (`--fcd-output`), plus a per-vehicle outcome file.
//!
//! A reset may reuse the SUMO process with TraCI `load`, and `load` restarts every output
//! file; so each episode gets its own `--fcd-output` (a per-episode SUMO option, set before
//! its reset) in a private folder. At the end SUMO is closed with TraCI `close` (it
//! finishes the last file), and the episode files are merged, streaming line by line, into
//! **one trace**: vehicle ids become `e<episode>_<agent>` (agent ids restart every episode)
//! and the times of episode k+1 continue after episode k (offset by its last time plus one
//! step), so the trace reads as one simulation. Nothing is held in memory but one line and
//! the per-vehicle first/last times.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::outcomes::vehicle_id;
use super::{load, roll_out, OutcomeLog, Progress, ReplayError, RolloutSpec};
use crate::env::api::AgentId;
use crate::env::sumo::SumoEnv;
use crate::learn::collector::{EpisodeObserver, ObservedStep, ObserverResult};
use crate::learn::metrics::EpisodeMetrics;
use crate::learn::AlgorithmName;

/// The FCD attributes requested from SUMO (posLat must be asked for; checked on 1.15).
pub const FCD_ATTRIBUTES: &str =
    "x,y,angle,speed,pos,lane,posLat,acceleration,accelerationLat,signals,odometer";

/// Where the merged trace goes.
#[derive(Debug, Clone, PartialEq)]
pub enum TraceSink {
    /// A file, written to a temporary sibling and renamed when complete.
    File(PathBuf),
    /// Standard output (the finished trace is streamed; messages go to stderr).
    Stdout,
}

/// Options of an export.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    pub rollout: RolloutSpec,
    pub out: TraceSink,
    /// The outcome file (`.csv`, or `.json` for a JSON array).
    pub outcomes: PathBuf,
    /// The SUMO binary; `None` = `$SUMO_BINARY`, else `sumo`.
    pub sumo_binary: Option<PathBuf>,
}

/// What an export wrote.
#[derive(Debug, Clone)]
pub struct ExportReport {
    pub algorithm: AlgorithmName,
    pub checkpoint: PathBuf,
    pub episodes: Vec<EpisodeMetrics>,
    /// Timesteps, vehicle records and distinct vehicles in the merged trace.
    pub timesteps: u64,
    pub records: u64,
    pub vehicles: usize,
    pub outcome_rows: usize,
    pub steps: u64,
    pub steps_per_second: f64,
    /// Episode files SUMO did not finish (see [`MergeStats::warnings`]).
    pub warnings: Vec<String>,
}

/// Runs the export; see the module docs.
pub fn export_fcd(options: &ExportOptions) -> Result<ExportReport, ReplayError> {
    // The destinations first: an export can take minutes, and its end is no time to learn
    // that the output cannot be written.
    let trace_file = match &options.out {
        TraceSink::File(p) => {
            let name = p.display().to_string();
            if name.ends_with(".gz") {
                return Err(ReplayError::Invalid(format!(
                    "{name}: write a plain .xml trace (gzip it afterwards if needed)"
                )));
            }
            Some(writable_destination(p)?)
        }
        TraceSink::Stdout => None,
    };
    drop(writable_destination(&options.outcomes)?);
    let (_dir, run_config, checkpoint, mut env_config) = options.rollout.resolve()?;
    let work = tempfile::Builder::new()
        .prefix("traco-fcd-")
        .tempdir()
        .map_err(|e| ReplayError::io(&std::env::temp_dir(), e))?;
    env_config.sumo_binary = options.sumo_binary.clone();
    if let Some(o) = env_config
        .extra_sumo_args
        .iter()
        .find(|a| a.starts_with("--fcd-output"))
    {
        return Err(ReplayError::Invalid(format!(
            "the env's extra SUMO arguments already set {o}"
        )));
    }
    let (mut env, mut policy) = load(&checkpoint, env_config, run_config)?;
    let mut observer = ExportObserver {
        dir: work.path().to_path_buf(),
        files: Vec::new(),
        log: OutcomeLog::default(),
        progress: Progress::new("export-fcd"),
        episode: 0,
        seed: 0,
    };
    let rolled = roll_out(
        &mut env,
        &mut policy,
        options.rollout.episodes,
        options.rollout.seed,
        &mut observer,
    );
    // Close SUMO (TraCI close) so that it finishes the last episode's file, even after an
    // error, then report the error.
    let closed = env.close();
    let episodes = rolled?;
    closed?;
    let step_length = env.core().scenario().step_length;

    let mut times: HashMap<String, (f64, f64)> = HashMap::new();
    let stats = match &options.out {
        TraceSink::Stdout => {
            let stdout = std::io::stdout();
            let mut w = BufWriter::new(stdout.lock());
            let s = merge_traces(&observer.files, step_length, &mut w, &mut times)?;
            w.flush()
                .map_err(|e| ReplayError::io(Path::new("<stdout>"), e))?;
            s
        }
        TraceSink::File(path) => {
            let tmp = trace_file.expect("a file sink has its temporary file");
            let mut w = BufWriter::new(tmp.as_file());
            let s = merge_traces(&observer.files, step_length, &mut w, &mut times)?;
            w.flush().map_err(|e| ReplayError::io(path, e))?;
            drop(w);
            tmp.as_file()
                .sync_all()
                .map_err(|e| ReplayError::io(path, e))?;
            tmp.persist(path)
                .map_err(|e| ReplayError::io(path, e.error))?;
            s
        }
    };
    for row in observer.log.rows_mut() {
        if let Some(&(first, last)) = times.get(&row.vehicle_id) {
            row.first_time = Some(first);
            row.last_time = Some(last);
        }
    }
    let missing: Vec<&String> = times
        .keys()
        .filter(|id| !observer.log.rows().iter().any(|r| &r.vehicle_id == *id))
        .collect();
    if !missing.is_empty() {
        return Err(ReplayError::Invalid(format!(
            "{} vehicles in the trace are not agents (e.g. {}); the outcome file would not cover them",
            missing.len(),
            missing[0]
        )));
    }
    observer.log.write(&options.outcomes)?;
    Ok(ExportReport {
        algorithm: policy.algorithm,
        checkpoint,
        episodes,
        timesteps: stats.timesteps,
        records: stats.records,
        vehicles: times.len(),
        outcome_rows: observer.log.rows().len(),
        steps: observer.progress.steps,
        steps_per_second: observer.progress.steps_per_second(),
        warnings: stats.warnings,
    })
}

/// Checks that `path` can be written before any work: it is a regular file or does not
/// exist yet, and its folder (created if missing) takes a new file. Returns that new file,
/// a temporary sibling of `path` to be renamed over it once complete.
fn writable_destination(path: &Path) -> Result<tempfile::NamedTempFile, ReplayError> {
    let fail = |reason: String| ReplayError::Destination {
        path: path.to_path_buf(),
        reason,
    };
    // The OS error, without the temporary file's name that tempfile adds.
    let plain = |e: std::io::Error| {
        let text = e.to_string();
        text.split(" at path ")
            .next()
            .unwrap_or_default()
            .to_string()
    };
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() {
            let what = if meta.is_dir() {
                "a folder"
            } else {
                "not a regular file"
            };
            return Err(fail(format!("it is {what}; give a file name")));
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // A file where a folder should be: say so, not create_dir_all's "File exists".
    if let Some(file) = dir.ancestors().find(|a| a.exists()).filter(|a| !a.is_dir()) {
        return Err(fail(format!("{} is a file, not a folder", file.display())));
    }
    std::fs::create_dir_all(&dir).map_err(|e| {
        fail(format!(
            "cannot create its folder {}: {}",
            dir.display(),
            plain(e)
        ))
    })?;
    tempfile::NamedTempFile::new_in(&dir).map_err(|e| {
        fail(format!(
            "its folder {} does not take new files ({})",
            dir.display(),
            plain(e)
        ))
    })
}

struct ExportObserver {
    dir: PathBuf,
    files: Vec<(u64, PathBuf)>,
    log: OutcomeLog,
    progress: Progress,
    episode: u64,
    seed: u64,
}

impl EpisodeObserver<SumoEnv> for ExportObserver {
    fn before_reset(&mut self, env: &mut SumoEnv, episode: u64, seed: u64) -> ObserverResult {
        self.episode = episode;
        self.seed = seed;
        let file = self.dir.join(format!("episode-{episode:04}.fcd.xml"));
        env.set_episode_args(vec![
            "--fcd-output".into(),
            file.display().to_string(),
            "--fcd-output.attributes".into(),
            FCD_ATTRIBUTES.into(),
        ]);
        self.files.push((episode, file));
        Ok(())
    }

    fn episode_started(&mut self, _env: &mut SumoEnv, agents: &[AgentId]) -> ObserverResult {
        self.log.episode_started(self.episode, self.seed, agents);
        Ok(())
    }

    fn after_step(&mut self, _env: &mut SumoEnv, step: &ObservedStep<'_>) -> ObserverResult {
        self.log.after_step(step);
        self.progress
            .step(step.episode, step.episode_step, step.alive.len());
        Ok(())
    }
}

/// Counts of a merged trace.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeStats {
    pub timesteps: u64,
    pub records: u64,
    /// Episode files SUMO did not finish (it died): their complete timesteps were kept.
    pub warnings: Vec<String>,
}

/// Merges per-episode FCD files (as SUMO writes them: one element per line) into one
/// trace on `out`; see the module docs. `times` receives each vehicle's first and last
/// (merged) time. A file cut short (SUMO died mid-episode) keeps its complete timesteps,
/// with a warning in the stats.
pub fn merge_traces(
    files: &[(u64, PathBuf)],
    step_length: f64,
    out: &mut impl Write,
    times: &mut HashMap<String, (f64, f64)>,
) -> Result<MergeStats, ReplayError> {
    let mut stats = MergeStats::default();
    let mut offset = 0.0f64;
    let write_err = |e| ReplayError::io(Path::new("<trace output>"), e);
    for (k, (episode, path)) in files.iter().enumerate() {
        let f = std::fs::File::open(path).map_err(|e| ReplayError::io(path, e))?;
        let reader = BufReader::with_capacity(1 << 16, f);
        let mut in_body = false;
        let mut closed = false;
        let mut last_time: Option<f64> = None;
        let mut pending_time: Option<f64> = None;
        let mut current = 0.0f64;
        // The current timestep, written out only once complete (memory: one timestep).
        let mut pending = String::new();
        let mut pending_ids: Vec<String> = Vec::new();
        let trace_err = |line: usize, reason: String| ReplayError::Trace {
            path: path.clone(),
            line,
            reason,
        };
        for (n, line) in reader.lines().enumerate() {
            let line = line.map_err(|e| ReplayError::io(path, e))?;
            let t = line.trim_start();
            if !in_body {
                // The header (XML declaration, SUMO's config comment, the root) of the
                // first file only.
                if k == 0 {
                    if t.starts_with("<fcd-export") && t.trim_end().ends_with("/>") {
                        // An empty trace: open the root instead of closing it.
                        let open = line.trim_end().trim_end_matches("/>").to_string() + ">";
                        writeln!(out, "{open}").map_err(write_err)?;
                    } else {
                        writeln!(out, "{line}").map_err(write_err)?;
                    }
                }
                if t.starts_with("<fcd-export") {
                    in_body = true;
                    if t.trim_end().ends_with("/>") {
                        closed = true;
                        break;
                    }
                }
                continue;
            }
            if t.starts_with("</fcd-export") {
                closed = true;
                break;
            }
            if let Some(rest) = t.strip_prefix("<timestep time=\"") {
                let end = rest
                    .find('"')
                    .ok_or_else(|| trace_err(n + 1, "unterminated time".into()))?;
                let raw = &rest[..end];
                let time: f64 = raw
                    .parse()
                    .map_err(|_| trace_err(n + 1, format!("time {raw:?} is not a number")))?;
                current = time + offset;
                let decimals = raw.split('.').nth(1).map_or(0, str::len).max(2);
                let indent = &line[..line.len() - t.len()];
                pending.clear();
                pending_ids.clear();
                let _ = writeln!(
                    pending,
                    "{indent}<timestep time=\"{current:.decimals$}\"{}",
                    &rest[end + 1..]
                );
                pending_time = Some(time);
                if t.trim_end().ends_with("/>") {
                    flush(&mut pending, &mut pending_ids, out, times, current)?;
                    last_time = pending_time;
                    stats.timesteps += 1;
                }
            } else if let Some(rest) = t.strip_prefix("<vehicle id=\"") {
                let end = rest
                    .find('"')
                    .ok_or_else(|| trace_err(n + 1, "unterminated vehicle id".into()))?;
                let id = vehicle_id(*episode, &rest[..end]);
                let indent = &line[..line.len() - t.len()];
                let _ = writeln!(pending, "{indent}<vehicle id=\"{id}\"{}", &rest[end + 1..]);
                pending_ids.push(id);
            } else if t.starts_with("</timestep") {
                pending.push_str(&line);
                pending.push('\n');
                stats.records += pending_ids.len() as u64;
                flush(&mut pending, &mut pending_ids, out, times, current)?;
                last_time = pending_time;
                stats.timesteps += 1;
            } else {
                pending.push_str(&line);
                pending.push('\n');
            }
        }
        if !closed {
            // SUMO died or was killed before finishing this file: keep its complete
            // timesteps, drop the cut one, and say so.
            stats.warnings.push(format!(
                "{} ends early (SUMO did not finish it): kept its timesteps up to t = {}",
                path.display(),
                last_time.map_or("-".to_string(), |t| format!("{t:.2}"))
            ));
        }
        pending.clear();
        pending_ids.clear();
        if let Some(t) = last_time {
            offset += t + step_length;
        }
    }
    writeln!(out, "</fcd-export>").map_err(write_err)?;
    Ok(stats)
}

/// Writes a complete timestep and records its vehicles' times.
fn flush(
    pending: &mut String,
    ids: &mut Vec<String>,
    out: &mut impl Write,
    times: &mut HashMap<String, (f64, f64)>,
    time: f64,
) -> Result<(), ReplayError> {
    out.write_all(pending.as_bytes())
        .map_err(|e| ReplayError::io(Path::new("<trace output>"), e))?;
    for id in ids.drain(..) {
        times
            .entry(id)
            .and_modify(|e| e.1 = time)
            .or_insert((time, time));
    }
    pending.clear();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(body: &str) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- cfg -->\n<fcd-export xmlns:xsi=\"x\">\n{body}</fcd-export>\n"
        )
    }

    #[test]
    fn merge_renames_vehicles_and_offsets_times() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.xml");
        let b = dir.path().join("b.xml");
        std::fs::write(
            &a,
            trace("    <timestep time=\"0.00\">\n        <vehicle id=\"a0\" x=\"1\"/>\n    </timestep>\n    <timestep time=\"0.10\">\n        <vehicle id=\"a0\" x=\"2\"/>\n    </timestep>\n"),
        )
        .unwrap();
        std::fs::write(
            &b,
            trace("    <timestep time=\"0.00\">\n        <vehicle id=\"a0\" x=\"3\"/>\n        <vehicle id=\"a1\" x=\"4\"/>\n    </timestep>\n"),
        )
        .unwrap();
        let mut out = Vec::new();
        let mut times = HashMap::new();
        let s = merge_traces(&[(0, a), (1, b)], 0.1, &mut out, &mut times).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(
            s,
            MergeStats {
                timesteps: 3,
                records: 4,
                warnings: vec![]
            }
        );
        assert_eq!(text.matches("<fcd-export").count(), 1);
        assert_eq!(text.matches("</fcd-export>").count(), 1);
        assert!(text.contains("<timestep time=\"0.20\">"), "{text}");
        assert!(text.contains("<vehicle id=\"e1_a1\" x=\"4\"/>"), "{text}");
        assert_eq!(times["e0_a0"], (0.0, 0.1));
        assert!((times["e1_a0"].0 - 0.2).abs() < 1e-9);
    }

    #[test]
    fn a_cut_episode_file_keeps_its_complete_timesteps() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.xml");
        std::fs::write(
            &a,
            "<fcd-export>\n    <timestep time=\"0.00\">\n        <vehicle id=\"x\"/>\n    </timestep>\n    <timestep time=\"0.10\">\n        <vehicle id=\"x\"/>\n        <vehicle id=\"y\"/>\n",
        )
        .unwrap();
        let mut out = Vec::new();
        let mut times = HashMap::new();
        let s = merge_traces(&[(0, a)], 0.1, &mut out, &mut times).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!((s.timesteps, s.records), (1, 1));
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        assert!(s.warnings[0].contains("ends early"), "{:?}", s.warnings);
        assert!(!text.contains("0.10") && !text.contains("e0_y"), "{text}");
        assert!(text.trim_end().ends_with("</fcd-export>"), "{text}");
        assert_eq!(times.len(), 1);
    }
}
