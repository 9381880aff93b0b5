//! The per-vehicle outcome file beside an FCD trace (and the replay's tally).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::Serialize;

use super::ReplayError;
use crate::env::api::{AgentId, Outcome};
use crate::learn::collector::ObservedStep;

/// One agent's car in one episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleOutcome {
    /// The vehicle id in the exported trace: `e<episode>_<agent id>` (unique across episodes).
    pub vehicle_id: String,
    /// The agent id inside its episode (the SUMO vehicle id during the run).
    pub agent_id: String,
    pub episode: u64,
    /// The episode's reset seed.
    pub seed: u64,
    /// `success`, `crash`, `out_of_road`, `toll_violation`, `horizon`, `simulator_lost`;
    /// empty if the run stopped before the agent finished (never, with whole episodes).
    pub outcome: String,
    /// Episode step at which the agent appeared (0: at the reset).
    pub spawn_step: u64,
    /// Episode step at which it finished.
    pub end_step: Option<u64>,
    /// First and last time of the car in the trace (trace time, after the episode offsets);
    /// empty for a car that never reached SUMO or when no trace was written.
    pub first_time: Option<f64>,
    pub last_time: Option<f64>,
}

/// Records every agent's spawn and outcome, episode by episode.
#[derive(Debug, Default)]
pub struct OutcomeLog {
    rows: Vec<VehicleOutcome>,
    /// Row index of each agent of the current episode.
    open: BTreeMap<AgentId, usize>,
}

/// The trace's vehicle id of `agent` in `episode`.
pub fn vehicle_id(episode: u64, agent: &str) -> String {
    format!("e{episode}_{agent}")
}

/// snake_case name of an outcome, as in the outcome file.
pub fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Success => "success",
        Outcome::Crash => "crash",
        Outcome::OutOfRoad => "out_of_road",
        Outcome::TollViolation => "toll_violation",
        Outcome::Horizon => "horizon",
        Outcome::SimulatorLost => "simulator_lost",
    }
}

impl OutcomeLog {
    /// The agents of a new episode's reset.
    pub fn episode_started(&mut self, episode: u64, seed: u64, agents: &[AgentId]) {
        self.open.clear();
        for a in agents {
            self.open_row(episode, seed, a, 0);
        }
    }

    fn open_row(&mut self, episode: u64, seed: u64, agent: &AgentId, step: u64) {
        self.open.insert(agent.clone(), self.rows.len());
        self.rows.push(VehicleOutcome {
            vehicle_id: vehicle_id(episode, &agent.0),
            agent_id: agent.0.clone(),
            episode,
            seed,
            outcome: String::new(),
            spawn_step: step,
            end_step: None,
            first_time: None,
            last_time: None,
        });
    }

    /// Outcomes and newborns of a step.
    pub fn after_step(&mut self, step: &ObservedStep<'_>) {
        for (id, o) in step.finished {
            if let Some(&i) = self.open.get(id) {
                self.rows[i].outcome = outcome_name(*o).to_string();
                self.rows[i].end_step = Some(step.episode_step);
            }
        }
        for id in step.born {
            self.open_row(step.episode, step.seed, id, step.episode_step);
        }
    }

    pub fn rows(&self) -> &[VehicleOutcome] {
        &self.rows
    }

    pub fn rows_mut(&mut self) -> &mut [VehicleOutcome] {
        &mut self.rows
    }

    /// Count of rows per outcome name.
    pub fn counts(&self) -> BTreeMap<String, usize> {
        let mut m = BTreeMap::new();
        for r in &self.rows {
            *m.entry(r.outcome.clone()).or_insert(0) += 1;
        }
        m
    }

    /// Writes the rows as CSV (`.csv`) or a JSON array (any other extension), atomically.
    pub fn write(&self, path: &Path) -> Result<(), ReplayError> {
        let is_json = path.extension().is_some_and(|e| e == "json");
        let mut out = Vec::new();
        if is_json {
            serde_json::to_writer_pretty(&mut out, &self.rows).expect("rows serialise");
            out.push(b'\n');
        } else {
            out.extend_from_slice(
                b"vehicle_id,agent_id,episode,seed,outcome,spawn_step,end_step,first_time,last_time\n",
            );
            let opt = |v: Option<f64>| v.map(|t| format!("{t:.2}")).unwrap_or_default();
            for r in &self.rows {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{}",
                    r.vehicle_id,
                    r.agent_id,
                    r.episode,
                    r.seed,
                    r.outcome,
                    r.spawn_step,
                    r.end_step.map(|s| s.to_string()).unwrap_or_default(),
                    opt(r.first_time),
                    opt(r.last_time)
                );
            }
        }
        crate::learn::checkpoint::write_atomically(path, &out).map_err(|e| ReplayError::io(path, e))
    }
}
