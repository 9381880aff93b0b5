//! The rollout collector's bookkeeping on a scripted environment whose every observation,
//! reward and ending is known: terminated trajectories bootstrap with 0 (and keep their
//! final view), truncated ones
//! from the final observation, trajectories cut by the end of a rollout from the current
//! observation (and go on in the next rollout); each step stores its neighbours' actions
//! (as sent, clipped) and rewards of that same step, aligned with the neighbours.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::{
    Action, AgentId, AgentInfo, Neighbour, Observation, Outcome, ParallelEnv, ResetOutput,
    StepResult,
};
use traco_sumo::learn::buffer::{Rollout, StepRecord, Trajectory, TrajectoryEnd};
use traco_sumo::learn::collector::{BatchSize, RolloutCollector};
use traco_sumo::learn::policy::ActionDist;
use traco_sumo::learn::{
    ActMode, ActorContext, AgentState, AlgorithmName, Decision, LearnConfig, LearnError, Learner,
    Model, UpdateStats,
};

/// Agents by code: a = 0, b = 1, c = 2 live from the reset; d = 3 appears after step 1.
const NAMES: [&str; 4] = ["a", "b", "c", "d"];

fn id(code: usize) -> AgentId {
    AgentId(NAMES[code].to_string())
}

fn code(id: &AgentId) -> usize {
    NAMES.iter().position(|n| *n == id.0).unwrap()
}

/// Agent `code`'s observation after step `t` (t = 0: the reset): [code, t, episode].
fn obs(code: usize, t: usize, episode: u64) -> Observation {
    vec![code as f32, t as f32, episode as f32]
}

/// Agent `code`'s reward in step `t` (counted from 1).
fn reward(code: usize, t: usize) -> f32 {
    (10 * code + t) as f32
}

/// The script, 4 steps an episode: after step 1 d appears; in step 2 a crashes
/// (terminated) and c reaches the horizon (truncated); in step 4 b and d are truncated.
/// Every agent lists every other live agent as a neighbour at 5 m, and a phantom `far` at
/// 100 m (outside the 40 m radius).
#[derive(Default)]
struct Script {
    t: usize,
    episode: u64,
    live: Vec<usize>,
}

impl Script {
    fn infos(&self, who: &[usize]) -> BTreeMap<AgentId, AgentInfo> {
        who.iter()
            .map(|&me| {
                let mut neighbours: Vec<Neighbour> = self
                    .live
                    .iter()
                    .filter(|&&o| o != me)
                    .map(|&o| Neighbour {
                        id: id(o),
                        relative_position: [5.0, 0.0],
                        distance: 5.0,
                    })
                    .collect();
                neighbours.push(Neighbour {
                    id: AgentId("far".into()),
                    relative_position: [100.0, 0.0],
                    distance: 100.0,
                });
                (
                    id(me),
                    AgentInfo {
                        outcome: None,
                        neighbours,
                    },
                )
            })
            .collect()
    }
}

#[derive(Debug, thiserror::Error)]
#[error("script error")]
struct ScriptError;

impl ParallelEnv for Script {
    type Error = ScriptError;

    fn observation_size(&self) -> usize {
        3
    }

    fn reset(&mut self, seed: u64) -> Result<ResetOutput, ScriptError> {
        self.episode = seed;
        self.t = 0;
        self.live = vec![0, 1, 2];
        let o = self
            .live
            .iter()
            .map(|&c| (id(c), obs(c, 0, seed)))
            .collect();
        Ok((o, self.infos(&self.live.clone())))
    }

    fn step(&mut self, actions: &BTreeMap<AgentId, Action>) -> Result<StepResult, ScriptError> {
        assert_eq!(actions.len(), self.live.len());
        self.t += 1;
        let t = self.t;
        let acted = self.live.clone();
        let ending: Vec<(usize, Outcome)> = match t {
            2 => vec![(0, Outcome::Crash), (2, Outcome::Horizon)],
            4 => vec![(1, Outcome::Horizon), (3, Outcome::Horizon)],
            _ => vec![],
        };
        let mut res = StepResult::default();
        for &c in &acted {
            let end = ending.iter().find(|(e, _)| *e == c).map(|(_, o)| *o);
            res.rewards.insert(id(c), reward(c, t));
            res.terminations
                .insert(id(c), end.is_some_and(|o| !o.is_truncation()));
            res.truncations
                .insert(id(c), end.is_some_and(Outcome::is_truncation));
        }
        // Observations (final ones for the finished) and neighbours as of this step.
        let mut seen = acted.clone();
        if t == 1 {
            self.live.push(3);
            seen.push(3);
        }
        res.observations = seen
            .iter()
            .map(|&c| (id(c), obs(c, t, self.episode)))
            .collect();
        res.infos = self.infos(&seen);
        for (c, o) in &ending {
            res.infos.get_mut(&id(*c)).unwrap().outcome = Some(*o);
        }
        self.live.retain(|c| !ending.iter().any(|(e, _)| e == c));
        Ok(res)
    }

    fn agents(&self) -> Vec<AgentId> {
        let mut v: Vec<AgentId> = self.live.iter().map(|&c| id(c)).collect();
        v.sort();
        v
    }
}

/// The raw action of agent `code` acting on an observation of step `t`: the first
/// component (2 code - 3: -3, -1, 1, 3) leaves [-1, 1] for a and d, so clipping shows.
fn raw_action(code: usize, t: f32) -> Action {
    [2.0 * code as f32 - 3.0, 0.1 * t]
}

/// Acts by [`raw_action`] on the observation's code and step.
struct Scripted {
    model: Model,
}

impl Learner for Scripted {
    fn name(&self) -> AlgorithmName {
        AlgorithmName::Ippo
    }

    fn act(
        &mut self,
        agents: &[(&AgentId, &AgentState)],
        _mode: ActMode,
        _rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Decision>, LearnError> {
        Ok(agents
            .iter()
            .map(|(_, s)| Decision {
                raw_action: raw_action(s.obs[0] as usize, s.obs[1]),
                log_prob: -s.obs[1],
                dist: ActionDist::default(),
                context: ActorContext::default(),
            })
            .collect())
    }

    fn agent_finished(&mut self, _id: &AgentId) {}

    fn episode_reset(&mut self) {}

    fn update(&mut self, _: &Rollout, _: &mut ChaCha8Rng) -> Result<UpdateStats, LearnError> {
        unreachable!()
    }

    fn model(&self) -> &Model {
        &self.model
    }

    fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}

fn scripted() -> Scripted {
    let vs = tch::nn::VarStore::new(tch::Device::Cpu);
    Scripted {
        model: Model::new(vs, &LearnConfig::default().ppo, &[]),
    }
}

fn clip(a: Action) -> Action {
    [a[0].clamp(-1.0, 1.0), a[1].clamp(-1.0, 1.0)]
}

fn trajectory(rollout: &Rollout, code: usize) -> &Trajectory {
    let found: Vec<&Trajectory> = rollout
        .trajectories
        .iter()
        .filter(|t| t.agent == id(code))
        .collect();
    assert_eq!(found.len(), 1, "{}: {found:?}", NAMES[code]);
    found[0]
}

/// The step of the episode a record was taken in (1-based): its state is step t - 1's.
fn step_of(r: &StepRecord) -> usize {
    r.state.obs[1] as usize + 1
}

/// Every record's own reward, and its neighbours' ids, actions and rewards, are those of
/// its step.
fn check_records(t: &Trajectory) {
    let me = code(&t.agent);
    for r in &t.steps {
        let step = step_of(r);
        assert_eq!(r.reward, reward(me, step), "{}: step {step}", t.agent);
        assert_eq!(r.raw_action, raw_action(me, (step - 1) as f32));
        assert_eq!(r.log_prob, -((step - 1) as f32));
        // Neighbours: the live agents within the radius (the phantom at 100 m is dropped).
        let ids: Vec<&str> = r.state.neighbours.iter().map(|n| n.id.0.as_str()).collect();
        assert!(!ids.contains(&"far") && !ids.contains(&t.agent.0.as_str()));
        assert_eq!(r.neighbour_actions.len(), ids.len());
        assert_eq!(r.neighbour_rewards.len(), ids.len());
        for (k, n) in r.state.neighbours.iter().enumerate() {
            let other = code(&n.id);
            assert_eq!(
                r.neighbour_actions[k],
                clip(raw_action(other, (step - 1) as f32)),
                "{}: step {step}, neighbour {}",
                t.agent,
                n.id
            );
            assert_eq!(
                r.neighbour_rewards[k],
                reward(other, step),
                "{}: step {step}, neighbour {}",
                t.agent,
                n.id
            );
            assert_eq!(n.obs, obs(other, step - 1, 0));
            // The neighbour's last action is the one of the step before (none at the first
            // step, nor for d, which appeared after step 1).
            let last = if step == 1 || (other == 3 && step == 2) {
                [0.0, 0.0]
            } else {
                clip(raw_action(other, (step - 2) as f32))
            };
            assert_eq!(n.last_action, last, "{}: step {step}, {}", t.agent, n.id);
        }
        let mean: f32 = {
            let live: Vec<usize> = match step {
                1 => vec![0, 1, 2],
                2 => vec![0, 1, 2, 3],
                _ => vec![1, 3],
            };
            live.iter().map(|&c| reward(c, step)).sum::<f32>() / live.len() as f32
        };
        assert_eq!(r.global_reward, mean, "step {step}");
    }
}

#[test]
fn endings_bootstraps_and_neighbour_alignment() {
    let mut env = Script::default();
    let mut learner = scripted();
    let mut collector = RolloutCollector::new(0, 40.0);
    let mut rng = ChaCha8Rng::seed_from_u64(0);

    // Three of the episode's four steps: a terminated, c truncated, b and d cut off.
    let (rollout, finished) = collector
        .collect(&mut env, &mut learner, BatchSize::EnvSteps(3), &mut rng)
        .unwrap();
    assert!(finished.is_empty());
    assert_eq!(rollout.env_steps, 3);
    assert_eq!(rollout.agent_steps(), 3 + 4 + 2);
    for t in &rollout.trajectories {
        check_records(t);
        assert_eq!(t.episode, 0);
    }
    let steps = |code: usize| -> Vec<usize> {
        trajectory(&rollout, code)
            .steps
            .iter()
            .map(step_of)
            .collect()
    };
    assert_eq!(steps(0), [1, 2]);
    assert_eq!(steps(1), [1, 2, 3]);
    assert_eq!(steps(2), [1, 2]);
    assert_eq!(steps(3), [2, 3], "d acts from the step after it appeared");
    // a crashed: a terminal state, no bootstrap of its own value; the end keeps its final
    // view (the team critics' domain), with the agents alive after the step around it.
    match &trajectory(&rollout, 0).end {
        TrajectoryEnd::Terminated(s) => {
            assert_eq!(s.obs, obs(0, 2, 0));
            let ids: Vec<&str> = s.neighbours.iter().map(|n| n.id.0.as_str()).collect();
            assert_eq!(ids, ["b", "d"]);
        }
        e => panic!("a: {e:?}"),
    }
    // c hit the horizon: bootstrap from its final observation, returned with step 2.
    match &trajectory(&rollout, 2).end {
        TrajectoryEnd::Truncated(s) => assert_eq!(s.obs, obs(2, 2, 0)),
        e => panic!("c: {e:?}"),
    }
    // b and d were cut by the rollout: bootstrap from the observation they act on next.
    for code in [1, 3] {
        match &trajectory(&rollout, code).end {
            TrajectoryEnd::Ongoing(s) => {
                assert_eq!(s.obs, obs(code, 3, 0));
                let ids: Vec<&str> = s.neighbours.iter().map(|n| n.id.0.as_str()).collect();
                assert_eq!(ids, [NAMES[4 - code]], "{}", NAMES[code]);
            }
            e => panic!("{}: {e:?}", NAMES[code]),
        }
    }
    // The bootstrap values line up with the trajectories: 0 where terminated.
    let boot: Vec<(usize, String)> = rollout
        .bootstraps()
        .into_iter()
        .map(|(k, s)| (k, format!("{:?}", s.obs)))
        .collect();
    assert_eq!(boot.len(), 3);
    let values: Vec<f32> = (0..boot.len()).map(|i| 100.0 + i as f32).collect();
    let next = rollout.bootstrap_values(&values);
    for (k, t) in rollout.trajectories.iter().enumerate() {
        let expected = match boot.iter().position(|(i, _)| *i == k) {
            Some(j) => values[j],
            None => 0.0,
        };
        assert_eq!(next[k], expected, "{}", t.agent);
        assert_eq!(
            matches!(t.end, TrajectoryEnd::Terminated(_)),
            next[k] == 0.0,
            "{}",
            t.agent
        );
    }

    // The next rollout continues the episode: b and d are truncated in step 4, then the
    // episode ends and its counts come back.
    let (rollout, finished) = collector
        .collect(&mut env, &mut learner, BatchSize::EnvSteps(1), &mut rng)
        .unwrap();
    assert_eq!(rollout.trajectories.len(), 2);
    for code in [1, 3] {
        let t = trajectory(&rollout, code);
        check_records(t);
        assert_eq!(t.steps.iter().map(step_of).collect::<Vec<_>>(), [4]);
        match &t.end {
            TrajectoryEnd::Truncated(s) => assert_eq!(s.obs, obs(code, 4, 0)),
            e => panic!("{}: {e:?}", NAMES[code]),
        }
    }
    assert_eq!(finished.len(), 1);
    let m = &finished[0];
    assert_eq!((m.seed, m.length, m.spawned), (0, 4, 4));
    assert_eq!((m.crashes, m.truncated, m.successes), (1, 3, 0));
    let total: f32 = [(0, 1), (1, 1), (2, 1), (0, 2), (1, 2), (2, 2), (3, 2)]
        .iter()
        .chain(&[(1, 3), (3, 3), (1, 4), (3, 4)])
        .map(|&(c, t)| reward(c, t))
        .sum();
    assert_eq!(m.total_reward, total as f64);

    // The next collect starts episode 1 with seed 1.
    let (rollout, _) = collector
        .collect(&mut env, &mut learner, BatchSize::EnvSteps(1), &mut rng)
        .unwrap();
    assert!(rollout.trajectories.iter().all(|t| t.episode == 1));
    assert!(rollout.steps().all(|s| s.state.obs[1..] == [0.0, 1.0]));
    assert_eq!(collector.counters.episodes_started, 2);
    assert_eq!(collector.counters.episodes_finished, 1);
    assert_eq!(collector.counters.env_steps, 5);
}
