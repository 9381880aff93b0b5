//! Diagnostic: what the intersection allows when the junction is managed with privileged
//! information. One approach arm at a time may enter the junction (round robin among the
//! arms with a car waiting, at most `GREEN` steps each); the next arm waits until the
//! junction is empty. Cars cruise at `V` m/s, stop at the stop line without the token, and
//! follow the car ahead with the `yield` baseline's lidar rule outside the junction. Metrics are the
//! environment's own (10 episodes, seeds 1000000-1000009, the scenario's 30 agents unless
//! AGENTS says otherwise):
//! `cargo run --release --example junction_manager -- [V] [GREEN] [EPISODES] [AGENTS]`; with
//! `JM_CRASHES=1` every crash is printed to stderr with the lanes of the car and of its nearest
//! neighbour the step before.
use std::collections::BTreeMap;

use traco_sumo::env::api::{Action, AgentId, ParallelEnv};
use traco_sumo::env::metrics::EpisodeMetrics;
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};

const ARMS: [&str; 4] = ["e_in", "n_in", "w_in", "s_in"];
/// Length of the approach edges (sumo_nets/intersection.net.xml).
const APPROACH: f64 = 60.0;
/// Comfortable braking for the stop line, m/s².
const BRAKE: f64 = 3.0;

/// Each car that crashed in the step, its lane and its nearest neighbour's, the step before.
fn print_crashes(
    infos: &BTreeMap<AgentId, traco_sumo::env::api::AgentInfo>,
    before: &[(AgentId, String, f64, f64)],
) {
    for (id, info) in infos {
        if info.outcome != Some(traco_sumo::env::api::Outcome::Crash) {
            continue;
        }
        let Some((_, lane, x, y)) = before.iter().find(|b| b.0 == *id) else {
            continue;
        };
        let nearest = before
            .iter()
            .filter(|b| b.0 != *id)
            .map(|b| ((b.2 - x).hypot(b.3 - y), &b.0, &b.1))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((d, other, other_lane)) = nearest {
            eprintln!(
                "crash {} on {lane}: nearest {} on {other_lane}, {d:.1} m",
                id.0, other.0
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let v: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(10.0);
    let green: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(60);
    let episodes: u64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(10);
    let agents: Option<usize> = args.get(4).map(|s| s.parse().unwrap());
    let mut config = SumoEnvConfig::for_net("sumo_nets/intersection.net.xml");
    // JM_END_AT_HORIZON=1: the rule before 2026-12-22 (everyone truncated at the horizon).
    config.end_at_horizon = std::env::var("JM_END_AT_HORIZON").is_ok();
    config.num_agents = agents;
    let mut env = SumoEnv::new(config).unwrap();
    let gauge = env.core().driver_gauge();
    let mut all = Vec::new();
    for ep in 0..episodes {
        let (mut obs, _) = env.reset(1_000_000 + ep).unwrap();
        let mut token: Option<usize> = None;
        let mut since = 0u64;
        let mut committed: Vec<AgentId> = Vec::new();
        let mut next_arm = 0usize;
        loop {
            let agents = env.agents();
            if agents.is_empty() {
                break;
            }
            let core = env.core();
            let mut inside = 0usize;
            let mut waiting = [false; 4];
            for id in &agents {
                let a = core.agent(id).unwrap();
                if let Some(k) = ARMS.iter().position(|r| *r == a.road_id) {
                    if APPROACH - a.lane_pos < 20.0 {
                        waiting[k] = true;
                    }
                } else if a.on_internal {
                    inside += 1;
                }
            }
            committed.retain(|id| {
                core.agent(id)
                    .map(|a| ARMS.contains(&a.road_id.as_str()))
                    .unwrap_or(false)
            });
            // Revoke the token after GREEN steps or when its arm has nobody waiting; the
            // cars too close to stop keep going (committed).
            if let Some(t) = token {
                since += 1;
                if since >= green || !waiting[t] {
                    for id in &agents {
                        let a = core.agent(id).unwrap();
                        if a.road_id == ARMS[t]
                            && APPROACH - a.lane_pos < a.speed * a.speed / (2.0 * 4.5) + 1.0
                        {
                            committed.push(id.clone());
                        }
                    }
                    token = None;
                    next_arm = (t + 1) % 4;
                }
            }
            if token.is_none() && inside == 0 && committed.is_empty() {
                if let Some(k) = (0..4).map(|i| (next_arm + i) % 4).find(|&k| waiting[k]) {
                    token = Some(k);
                    since = 0;
                }
            }
            let actions: BTreeMap<AgentId, Action> = agents
                .iter()
                .map(|id| {
                    let a = core.agent(id).unwrap();
                    let o = &obs[id];
                    // Inside the junction only the token's arm drives, all at V: no lidar rule
                    // (its straight corridor would stop a turning car for the cars waiting
                    // at another arm's stop line).
                    let mut act = if a.on_internal {
                        gauge.action_from(a.speed, v)
                    } else {
                        gauge.yield_action(o, v)
                    };
                    let arm = ARMS.iter().position(|r| *r == a.road_id);
                    if let Some(k) = arm {
                        if token != Some(k) && !committed.contains(id) {
                            let d = (APPROACH - 0.5 - a.lane_pos).max(0.0);
                            let target = (2.0 * BRAKE * d).sqrt().min(v);
                            act = act.min(gauge.action_from(a.speed, target));
                        }
                    }
                    (id.clone(), [act, 0.0])
                })
                .collect();
            let before: Vec<(AgentId, String, f64, f64)> = agents
                .iter()
                .map(|id| {
                    let a = core.agent(id).unwrap();
                    let c = a.body.center();
                    (id.clone(), a.lane_id.clone(), c.x, c.y)
                })
                .collect();
            let step = env.step(&actions).unwrap();
            if std::env::var("JM_CRASHES").is_ok() {
                print_crashes(&step.infos, &before);
            }
            for (id, o) in step.observations {
                obs.insert(id, o);
            }
        }
        let m: EpisodeMetrics = env.last_episode_metrics().unwrap().clone();
        println!(
            "seed {}: spawned {} successes {} crashes {} out of road {} truncated {} | success {:.3} safety {:.3}",
            m.seed, m.spawned, m.successes, m.crashes, m.out_of_road, m.truncated,
            m.successes as f64 / m.spawned as f64,
            1.0 - m.crashes as f64 / m.spawned as f64
        );
        all.push(m);
    }
    let rates: Vec<f64> = all
        .iter()
        .map(|m| m.successes as f64 / m.spawned as f64)
        .collect();
    let mean = rates.iter().sum::<f64>() / rates.len() as f64;
    let sd = (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rates.len() as f64).sqrt();
    println!(
        "V {v} green {green}: success {mean:.3} +- {sd:.3} over {} episodes",
        rates.len()
    );
}
