//! Learner cost without an environment: `cargo bench --bench learn_update [-- ALGO HIDDEN REPS THREADS [TEAM]]`.
//!
//! HIDDEN is `network.hidden` ([HIDDEN, HIDDEN]); TEAM, if given, sets TraCo's coordinator
//! and team-critic widths to [TEAM, TEAM] (`traco.coordinator_hidden`, `traco.team_hidden`).
//!
//! Builds Tollgate-shaped data (156 observation values, 40 agents, 0-8 neighbours each, a
//! batch of 1024 agent-steps in 40 trajectories), then times the learner's `act` (the
//! per-env-step forward for all agents) and `update` (advantages + 5 epochs of PPO), in
//! milliseconds, as the median of REPS runs. Measures CPU work that `bench train` mixes
//! with SUMO; compare variants (threads, sizes) in the same run on the shared machine.

use std::collections::BTreeMap;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::AgentId;
use traco_sumo::learn::buffer::{NeighbourState, StepRecord};
use traco_sumo::learn::{build_learner, ActMode, AgentState, AlgorithmName, LearnConfig, Rollout};

const OBS: usize = 156;
const AGENTS: usize = 40;
const STEPS: usize = 26; // 40 x 26 = 1040 agent-steps, one train batch of 1024

fn random_states(rng: &mut ChaCha8Rng, ids: &[AgentId]) -> Vec<AgentState> {
    let obs: Vec<Vec<f32>> = ids
        .iter()
        .map(|_| (0..OBS).map(|_| rng.gen_range(0.0..1.0)).collect())
        .collect();
    ids.iter()
        .enumerate()
        .map(|(i, _)| {
            let k = rng.gen_range(0..=8usize);
            AgentState {
                obs: obs[i].clone(),
                neighbours: (0..k)
                    .map(|j| {
                        let other = (i + 1 + j) % ids.len();
                        NeighbourState {
                            id: ids[other].clone(),
                            obs: obs[other].clone(),
                            relative_position: [
                                rng.gen_range(-40.0..40.0),
                                rng.gen_range(-5.0..5.0),
                            ],
                            distance: 5.0 * (j as f32 + 1.0),
                            last_action: [0.1, -0.1],
                        }
                    })
                    .collect(),
            }
        })
        .collect()
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    xs[xs.len() / 2]
}

fn main() {
    traco_sumo::learn::blas::reexec_with_fast_kernel();
    // Only speed depends on it; glibc without the settings works as before.
    let _ = traco_sumo::learn::malloc::retain_freed_memory();
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let algo: AlgorithmName = args
        .first()
        .map(|s| s.parse().expect("algorithm"))
        .unwrap_or(AlgorithmName::Traco);
    let hidden: i64 = args
        .get(1)
        .map(|s| s.parse().expect("hidden"))
        .unwrap_or(256);
    let reps: usize = args.get(2).map(|s| s.parse().expect("reps")).unwrap_or(3);
    let threads: i32 = args
        .get(3)
        .map(|s| s.parse().expect("threads"))
        .unwrap_or(1);
    let team: Option<i64> = args.get(4).map(|s| s.parse().expect("team width"));
    let mut config = LearnConfig {
        algorithm: algo,
        ..Default::default()
    };
    config.network.hidden = vec![hidden, hidden];
    config.torch_threads = threads;
    config.traco.coordinator_hidden = team.map(|w| vec![w, w]);
    config.traco.team_hidden = team.map(|w| vec![w, w]);
    let mut learner = build_learner(&config, OBS).expect("learner");
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let ids: Vec<AgentId> = (0..AGENTS).map(|i| AgentId(format!("a{i}"))).collect();

    let mut act_ms = Vec::new();
    let mut update_ms = Vec::new();
    for _ in 0..reps + 1 {
        let mut steps: BTreeMap<AgentId, Vec<StepRecord>> = BTreeMap::new();
        let mut last = Vec::new();
        for _ in 0..STEPS {
            let states = random_states(&mut rng, &ids);
            let views: Vec<(&AgentId, &AgentState)> = ids.iter().zip(&states).collect();
            let t = Instant::now();
            let decisions = learner.act(&views, ActMode::Sample, &mut rng).expect("act");
            act_ms.push(t.elapsed().as_secs_f64() * 1e3);
            for ((id, s), d) in ids.iter().zip(&states).zip(decisions) {
                let k = s.neighbours.len();
                steps.entry(id.clone()).or_default().push(StepRecord {
                    state: s.clone(),
                    context: d.context,
                    raw_action: d.raw_action,
                    log_prob: d.log_prob,
                    dist: d.dist,
                    reward: rng.gen_range(-1.0..1.0),
                    neighbour_actions: vec![[0.2, 0.1]; k],
                    neighbour_rewards: vec![0.5; k],
                    global_reward: 0.3,
                });
            }
            last = states;
        }
        let trajectories = steps.into_iter().zip(last).map(|((a, t), s)| (a, t, s));
        let rollout = Rollout::of_ongoing(trajectories, STEPS);
        let t = Instant::now();
        learner.update(&rollout, &mut rng).expect("update");
        update_ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    update_ms.remove(0); // warm-up
    let team_label = team.map_or(String::new(), |w| {
        format!(", coordinator and team [{w}, {w}]")
    });
    println!(
        "learn_update {algo} hidden [{hidden}, {hidden}]{team_label}, {threads} torch thread(s): act {:.2} ms / env step ({AGENTS} agents), \
         update {:.0} ms / {} agent-steps (median of {reps}; OpenBLAS kernel {})",
        median(act_ms),
        median(update_ms),
        AGENTS * STEPS,
        traco_sumo::learn::blas::current_kernel().unwrap_or_else(|| "none".into())
    );
}
