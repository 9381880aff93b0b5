//! A conformance check for any [`ParallelEnv`], in the spirit of PettingZoo's
//! `parallel_api_test`: every scenario runs it in the test suite.
//!
//! What it checks, by running one episode with seeded random actions, twice:
//!
//! - reset: one observation and one info per listed agent, ids unique;
//! - every observation has `observation_size()` values, all finite and in [0, 1];
//! - `rewards`, `terminations` and `truncations` are keyed by exactly the agents that acted;
//!   `observations` and `infos` by the agents that acted plus the agents born in the step
//!   (they need a first observation to act on);
//! - rewards are finite;
//! - an agent that terminated or truncated leaves `agents()` and never comes back, and its
//!   info carries an outcome that agrees (a truncation outcome exactly when truncated);
//!   an agent that goes on stays listed and has no outcome;
//! - a newborn's id was never used before in the episode;
//! - determinism: the second run (same seed, same actions) gives bit-identical results.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::api::{Action, AgentId, Observation, ParallelEnv, ResetOutput, StepResult};

/// How long and with which seeds to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConformanceConfig {
    /// Seed passed to `reset`.
    pub seed: u64,
    /// Seed of the random actions.
    pub action_seed: u64,
    /// Steps per run (fewer if every agent is gone earlier).
    pub max_steps: usize,
}

impl Default for ConformanceConfig {
    fn default() -> Self {
        ConformanceConfig {
            seed: 0,
            action_seed: 1,
            max_steps: 200,
        }
    }
}

/// What a passing run saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ConformanceReport {
    /// Steps run (per run).
    pub steps: usize,
    /// Distinct agents seen.
    pub agents_seen: usize,
    /// Most agents alive at once.
    pub max_live_agents: usize,
    pub terminated: usize,
    pub truncated: usize,
}

/// Where a violation happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Reset,
    /// Step number, from 0.
    Step(usize),
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Phase::Reset => f.write_str("reset"),
            Phase::Step(n) => write!(f, "step {n}"),
        }
    }
}

/// A violation of the parallel API contract, or the environment's own error.
#[derive(Debug, thiserror::Error)]
pub enum ConformanceError<E: std::error::Error + 'static> {
    #[error("the environment returned an error: {0}")]
    Env(E),
    #[error("{phase}: {agent} has {got} observation values, observation_size() says {expected}")]
    ObservationSize {
        phase: Phase,
        agent: AgentId,
        expected: usize,
        got: usize,
    },
    #[error("{phase}: {agent}'s observation value {index} is {value}, outside [0, 1]")]
    ObservationOutOfRange {
        phase: Phase,
        agent: AgentId,
        index: usize,
        value: f32,
    },
    #[error("{phase}: agents() lists {agent} twice")]
    DuplicateAgent { phase: Phase, agent: AgentId },
    #[error("{phase}: {map} is keyed by the wrong agents: missing {missing:?}, unexpected {unexpected:?}")]
    KeyMismatch {
        phase: Phase,
        map: &'static str,
        missing: Vec<AgentId>,
        unexpected: Vec<AgentId>,
    },
    #[error("{phase}: {agent}'s reward is {value}")]
    NonFiniteReward {
        phase: Phase,
        agent: AgentId,
        value: f32,
    },
    #[error("{phase}: {agent} finished earlier (or its id was used before) and is back")]
    Reappeared { phase: Phase, agent: AgentId },
    #[error("{phase}: {agent} finished but agents() still lists it")]
    FinishedStillListed { phase: Phase, agent: AgentId },
    #[error("{phase}: {agent} did not finish but agents() no longer lists it")]
    Vanished { phase: Phase, agent: AgentId },
    #[error("{phase}: agents() lists {agent}, which has no observation to act on")]
    Unannounced { phase: Phase, agent: AgentId },
    #[error("{phase}: {agent}: {detail}")]
    OutcomeMismatch {
        phase: Phase,
        agent: AgentId,
        detail: &'static str,
    },
    #[error("not deterministic: same seed and actions, but at {phase} {detail}")]
    NotDeterministic { phase: Phase, detail: String },
}

/// One run's record, compared between the two runs.
struct Trace {
    reset: ResetOutput,
    steps: Vec<StepResult>,
}

/// Runs the check on `env`; see the module docs for what is checked.
pub fn check_parallel_env<E: ParallelEnv>(
    env: &mut E,
    config: &ConformanceConfig,
) -> Result<ConformanceReport, ConformanceError<E::Error>> {
    let (first, report) = run_once(env, config)?;
    let (second, _) = run_once(env, config)?;
    compare(&first, &second)?;
    Ok(report)
}

fn key_check<V, E: std::error::Error>(
    phase: Phase,
    map: &'static str,
    got: &BTreeMap<AgentId, V>,
    want: &BTreeSet<AgentId>,
) -> Result<(), ConformanceError<E>> {
    let keys: BTreeSet<&AgentId> = got.keys().collect();
    let missing: Vec<AgentId> = want.iter().filter(|a| !keys.contains(a)).cloned().collect();
    let unexpected: Vec<AgentId> = got.keys().filter(|a| !want.contains(*a)).cloned().collect();
    if missing.is_empty() && unexpected.is_empty() {
        Ok(())
    } else {
        Err(ConformanceError::KeyMismatch {
            phase,
            map,
            missing,
            unexpected,
        })
    }
}

fn observation_check<E: std::error::Error>(
    phase: Phase,
    size: usize,
    observations: &BTreeMap<AgentId, Observation>,
) -> Result<(), ConformanceError<E>> {
    for (agent, obs) in observations {
        if obs.len() != size {
            return Err(ConformanceError::ObservationSize {
                phase,
                agent: agent.clone(),
                expected: size,
                got: obs.len(),
            });
        }
        // NaN fails `contains`, so this also rejects NaN.
        if let Some((index, &value)) = obs
            .iter()
            .enumerate()
            .find(|(_, v)| !(0.0..=1.0).contains(*v))
        {
            return Err(ConformanceError::ObservationOutOfRange {
                phase,
                agent: agent.clone(),
                index,
                value,
            });
        }
    }
    Ok(())
}

fn listed<E: std::error::Error>(
    phase: Phase,
    agents: Vec<AgentId>,
) -> Result<BTreeSet<AgentId>, ConformanceError<E>> {
    let mut set = BTreeSet::new();
    for a in agents {
        if !set.insert(a.clone()) {
            return Err(ConformanceError::DuplicateAgent { phase, agent: a });
        }
    }
    Ok(set)
}

fn run_once<E: ParallelEnv>(
    env: &mut E,
    config: &ConformanceConfig,
) -> Result<(Trace, ConformanceReport), ConformanceError<E::Error>> {
    let size = env.observation_size();
    let mut rng = ChaCha8Rng::seed_from_u64(config.action_seed);
    let mut report = ConformanceReport::default();

    let (observations, infos) = env.reset(config.seed).map_err(ConformanceError::Env)?;
    let phase = Phase::Reset;
    let live = listed(phase, env.agents())?;
    key_check(phase, "observations", &observations, &live)?;
    key_check(phase, "infos", &infos, &live)?;
    observation_check(phase, size, &observations)?;
    let mut seen: BTreeSet<AgentId> = live.clone();
    let mut finished: BTreeSet<AgentId> = BTreeSet::new();
    report.max_live_agents = live.len();
    let mut trace = Trace {
        reset: (observations, infos),
        steps: Vec::new(),
    };

    for n in 0..config.max_steps {
        let phase = Phase::Step(n);
        let live = listed(phase, env.agents())?;
        if live.is_empty() {
            break;
        }
        for a in &live {
            if finished.contains(a) {
                return Err(ConformanceError::Reappeared {
                    phase,
                    agent: a.clone(),
                });
            }
            if !seen.contains(a) {
                return Err(ConformanceError::Unannounced {
                    phase,
                    agent: a.clone(),
                });
            }
        }
        report.max_live_agents = report.max_live_agents.max(live.len());
        let actions: BTreeMap<AgentId, Action> = live
            .iter()
            .map(|a| {
                (
                    a.clone(),
                    [rng.gen_range(-1.0..=1.0), rng.gen_range(-1.0..=1.0)],
                )
            })
            .collect();
        let result = env.step(&actions).map_err(ConformanceError::Env)?;
        report.steps = n + 1;

        key_check(phase, "rewards", &result.rewards, &live)?;
        key_check(phase, "terminations", &result.terminations, &live)?;
        key_check(phase, "truncations", &result.truncations, &live)?;
        // Newborns: observed but did not act.
        let newborns: BTreeSet<AgentId> = result
            .observations
            .keys()
            .filter(|a| !live.contains(*a))
            .cloned()
            .collect();
        let observed: BTreeSet<AgentId> = live.union(&newborns).cloned().collect();
        key_check(phase, "observations", &result.observations, &observed)?;
        key_check(phase, "infos", &result.infos, &observed)?;
        observation_check(phase, size, &result.observations)?;
        for (agent, &value) in &result.rewards {
            if !value.is_finite() {
                return Err(ConformanceError::NonFiniteReward {
                    phase,
                    agent: agent.clone(),
                    value,
                });
            }
        }
        for a in &newborns {
            if seen.contains(a) {
                return Err(ConformanceError::Reappeared {
                    phase,
                    agent: a.clone(),
                });
            }
        }

        let after = listed(phase, env.agents())?;
        for a in &live {
            let terminated = result.terminations[a];
            let truncated = result.truncations[a];
            let outcome = result.infos[a].outcome;
            let mismatch = |detail| ConformanceError::OutcomeMismatch {
                phase,
                agent: a.clone(),
                detail,
            };
            if terminated || truncated {
                if after.contains(a) {
                    return Err(ConformanceError::FinishedStillListed {
                        phase,
                        agent: a.clone(),
                    });
                }
                match outcome {
                    None => return Err(mismatch("finished without an outcome in its info")),
                    Some(o)
                        if o.is_truncation() != truncated || o.is_truncation() == terminated =>
                    {
                        return Err(mismatch("the outcome disagrees with terminated/truncated"))
                    }
                    Some(_) => {}
                }
                finished.insert(a.clone());
                if truncated {
                    report.truncated += 1;
                } else {
                    report.terminated += 1;
                }
            } else {
                if !after.contains(a) {
                    return Err(ConformanceError::Vanished {
                        phase,
                        agent: a.clone(),
                    });
                }
                if outcome.is_some() {
                    return Err(mismatch("has an outcome but did not finish"));
                }
            }
        }
        for a in &after {
            if !live.contains(a) && !newborns.contains(a) {
                return Err(if finished.contains(a) {
                    ConformanceError::Reappeared {
                        phase,
                        agent: a.clone(),
                    }
                } else {
                    ConformanceError::Unannounced {
                        phase,
                        agent: a.clone(),
                    }
                });
            }
        }
        for a in &newborns {
            if !after.contains(a) {
                return Err(ConformanceError::Vanished {
                    phase,
                    agent: a.clone(),
                });
            }
        }
        seen.extend(newborns);
        trace.steps.push(result);
    }
    report.agents_seen = seen.len();
    Ok((trace, report))
}

/// The first difference between two maps, described.
fn map_diff<V: PartialEq + fmt::Debug>(
    name: &str,
    a: &BTreeMap<AgentId, V>,
    b: &BTreeMap<AgentId, V>,
) -> Option<String> {
    if a.keys().ne(b.keys()) {
        return Some(format!(
            "{name} has agents {:?} then {:?}",
            a.keys().collect::<Vec<_>>(),
            b.keys().collect::<Vec<_>>()
        ));
    }
    a.iter()
        .zip(b.iter())
        .find(|((_, x), (_, y))| x != y)
        .map(|((id, x), (_, y))| format!("{name}[{id}] was {x:?}, then {y:?}"))
}

/// Bit-level equality for floats, so that NaN == NaN and 0.0 != -0.0 do not blur the check.
fn bits(m: &BTreeMap<AgentId, Observation>) -> BTreeMap<AgentId, Vec<u32>> {
    m.iter()
        .map(|(k, v)| (k.clone(), v.iter().map(|x| x.to_bits()).collect()))
        .collect()
}

fn compare<E: std::error::Error>(a: &Trace, b: &Trace) -> Result<(), ConformanceError<E>> {
    let differ = |phase, detail| Err(ConformanceError::NotDeterministic { phase, detail });
    if let Some(d) = map_diff("observations", &bits(&a.reset.0), &bits(&b.reset.0))
        .or_else(|| map_diff("infos", &a.reset.1, &b.reset.1))
    {
        return differ(Phase::Reset, d);
    }
    if a.steps.len() != b.steps.len() {
        return differ(
            Phase::Step(a.steps.len().min(b.steps.len())),
            format!(
                "the runs lasted {} and {} steps",
                a.steps.len(),
                b.steps.len()
            ),
        );
    }
    for (n, (x, y)) in a.steps.iter().zip(&b.steps).enumerate() {
        let rewards = |r: &BTreeMap<AgentId, f32>| {
            r.iter()
                .map(|(k, v)| (k.clone(), v.to_bits()))
                .collect::<BTreeMap<_, _>>()
        };
        let d = map_diff(
            "observations",
            &bits(&x.observations),
            &bits(&y.observations),
        )
        .or_else(|| map_diff("rewards", &rewards(&x.rewards), &rewards(&y.rewards)))
        .or_else(|| map_diff("terminations", &x.terminations, &y.terminations))
        .or_else(|| map_diff("truncations", &x.truncations, &y.truncations))
        .or_else(|| map_diff("infos", &x.infos, &y.infos));
        if let Some(d) = d {
            return differ(Phase::Step(n), d);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::api::{AgentInfo, Neighbour, Outcome};

    /// Ways the tiny env can break the contract.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Defect {
        None,
        ObservationOutOfRange,
        WrongObservationSize,
        MissingReward,
        ReusesIds,
        FinishedStaysListed,
        NonDeterministic,
        NanReward,
        NewbornWithoutObservation,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("tiny env: {0}")]
    struct TinyError(String);

    /// Cars on a 1-D road: progress with the longitudinal action, succeed at x = 5, crash at
    /// random, truncate after 20 steps; 3 kept alive until step 40.
    struct TinyEnv {
        defect: Defect,
        rng: ChaCha8Rng,
        agents: BTreeMap<AgentId, (f32, u32)>,
        next_id: u64,
        step: u64,
        /// Never reset: the NonDeterministic defect leaks it into rewards.
        calls: u64,
        /// Ids that finished in earlier steps (the ReusesIds defect hands them out again).
        retired: Vec<AgentId>,
    }

    impl TinyEnv {
        fn new(defect: Defect) -> Self {
            TinyEnv {
                defect,
                rng: ChaCha8Rng::seed_from_u64(0),
                agents: BTreeMap::new(),
                next_id: 0,
                step: 0,
                calls: 0,
                retired: Vec::new(),
            }
        }

        fn spawn(&mut self) -> AgentId {
            let id = AgentId(format!("agent{}", self.next_id));
            self.next_id += 1;
            let x = self.rng.gen_range(0.0..1.0);
            self.agents.insert(id.clone(), (x, 0));
            id
        }

        fn observe(&self, x: f32, age: u32) -> Observation {
            let mut o = vec![(x / 5.0).clamp(0.0, 1.0), age as f32 / 20.0, 0.5, 1.0];
            if self.defect == Defect::ObservationOutOfRange && self.step == 3 {
                o[2] = 1.5;
            }
            if self.defect == Defect::WrongObservationSize && self.step == 0 {
                o.pop();
            }
            o
        }

        fn info(&self, id: &AgentId, outcome: Option<Outcome>) -> AgentInfo {
            let x = self.agents.get(id).map(|a| a.0).unwrap_or(0.0);
            let neighbours = self
                .agents
                .iter()
                .filter(|(other, (ox, _))| *other != id && (ox - x).abs() < 2.0)
                .map(|(other, (ox, _))| Neighbour {
                    id: other.clone(),
                    relative_position: [ox - x, 0.0],
                    distance: (ox - x).abs(),
                })
                .collect();
            AgentInfo {
                outcome,
                neighbours,
            }
        }
    }

    impl ParallelEnv for TinyEnv {
        type Error = TinyError;

        fn observation_size(&self) -> usize {
            4
        }

        fn reset(&mut self, seed: u64) -> Result<ResetOutput, TinyError> {
            self.rng = ChaCha8Rng::seed_from_u64(seed);
            self.agents.clear();
            self.next_id = 0;
            self.step = 0;
            self.retired.clear();
            let ids: Vec<AgentId> = (0..3).map(|_| self.spawn()).collect();
            let obs = ids
                .iter()
                .map(|id| (id.clone(), self.observe(self.agents[id].0, 0)))
                .collect();
            let infos = ids
                .iter()
                .map(|id| (id.clone(), self.info(id, None)))
                .collect();
            Ok((obs, infos))
        }

        fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, TinyError> {
            self.calls += 1;
            if actions.len() != self.agents.len()
                || !self.agents.keys().all(|a| actions.contains_key(a))
            {
                return Err(TinyError("every live agent needs an action".into()));
            }
            self.step += 1;
            let mut r = StepResult::default();
            let mut done = Vec::new();
            for (id, a) in actions {
                let (x, age) = self.agents.get_mut(id).unwrap();
                let dx = (a[0] + 1.0) * 0.5;
                *x += dx;
                *age += 1;
                let (x, age) = (*x, *age);
                let outcome = if x >= 5.0 {
                    Some(Outcome::Success)
                } else if self.rng.gen_bool(0.05) {
                    Some(Outcome::Crash)
                } else if age >= 20 {
                    Some(Outcome::Horizon)
                } else {
                    None
                };
                let mut reward = match outcome {
                    Some(Outcome::Success) => 10.0,
                    Some(Outcome::Crash) => -10.0,
                    _ => dx,
                };
                if self.defect == Defect::NonDeterministic {
                    reward += self.calls as f32 * 1e-3;
                }
                if self.defect == Defect::NanReward && self.step == 4 {
                    reward = f32::NAN;
                }
                if !(self.defect == Defect::MissingReward && self.step == 2 && r.rewards.is_empty())
                {
                    r.rewards.insert(id.clone(), reward);
                }
                r.terminations
                    .insert(id.clone(), matches!(outcome, Some(o) if !o.is_truncation()));
                r.truncations
                    .insert(id.clone(), matches!(outcome, Some(o) if o.is_truncation()));
                r.observations.insert(id.clone(), self.observe(x, age));
                r.infos.insert(id.clone(), self.info(id, outcome));
                if outcome.is_some() {
                    done.push(id.clone());
                }
            }
            if self.defect != Defect::FinishedStaysListed {
                for id in &done {
                    self.agents.remove(id);
                }
            }
            while self.step < 40 && self.agents.len() < 3 {
                let id = self.spawn();
                let id = match self.retired.pop() {
                    // The defect: hand out an id that finished in an earlier step again.
                    Some(old) if self.defect == Defect::ReusesIds => {
                        let state = self.agents.remove(&id).unwrap();
                        self.agents.insert(old.clone(), state);
                        old
                    }
                    _ => id,
                };
                if self.defect == Defect::NewbornWithoutObservation {
                    continue;
                }
                r.observations
                    .insert(id.clone(), self.observe(self.agents[&id].0, 0));
                r.infos.insert(id.clone(), self.info(&id, None));
            }
            self.retired.extend(done);
            Ok(r)
        }

        fn agents(&self) -> Vec<AgentId> {
            self.agents.keys().cloned().collect()
        }
    }

    fn check(defect: Defect) -> Result<ConformanceReport, ConformanceError<TinyError>> {
        check_parallel_env(&mut TinyEnv::new(defect), &ConformanceConfig::default())
    }

    #[test]
    fn a_correct_env_passes() {
        let report = check(Defect::None).unwrap();
        assert!(report.steps > 40, "{report:?}");
        assert!(report.agents_seen > 3);
        assert_eq!(report.max_live_agents, 3);
        assert!(
            report.terminated > 0 && report.truncated + report.terminated == report.agents_seen
        );
    }

    #[test]
    fn broken_envs_are_caught() {
        use ConformanceError as C;
        assert!(matches!(
            check(Defect::ObservationOutOfRange),
            Err(C::ObservationOutOfRange {
                phase: Phase::Step(2),
                index: 2,
                ..
            })
        ));
        assert!(matches!(
            check(Defect::WrongObservationSize),
            Err(C::ObservationSize {
                phase: Phase::Reset,
                expected: 4,
                got: 3,
                ..
            })
        ));
        assert!(matches!(
            check(Defect::MissingReward),
            Err(C::KeyMismatch { map: "rewards", .. })
        ));
        let reused = check(Defect::ReusesIds);
        assert!(matches!(reused, Err(C::Reappeared { .. })), "{reused:?}");
        assert!(matches!(
            check(Defect::FinishedStaysListed),
            Err(C::FinishedStillListed { .. })
        ));
        assert!(matches!(
            check(Defect::NanReward),
            Err(C::NonFiniteReward {
                phase: Phase::Step(3),
                ..
            })
        ));
        assert!(matches!(
            check(Defect::NewbornWithoutObservation),
            Err(C::Unannounced { .. })
        ));
        let err = check(Defect::NonDeterministic).unwrap_err();
        assert!(
            matches!(
                err,
                C::NotDeterministic {
                    phase: Phase::Step(0),
                    ..
                }
            ),
            "{err}"
        );
        // The messages name what went wrong.
        assert!(err.to_string().contains("rewards[agent0]"), "{err}");
    }
}
