//! The parking lot's destination rules on real SUMO, over several resets and many
//! respawns (SCENARIOS.md): agents from outside get a free space as destination, agents
//! spawned in a space get a random exit, and nobody spawns into a space that is someone's
//! destination.

use std::collections::{BTreeMap, BTreeSet};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::{Action, AgentId, ParallelEnv};
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};
use traco_sumo::scenario::Scenario;

/// Where an agent started and where it is going, in parking-space terms.
#[derive(Debug, Clone)]
struct Plan {
    /// The space it was spawned in (None: from an entry road).
    start_space: Option<String>,
    destination_edge: String,
    /// The space its destination edge enters (None: an exit road).
    destination_space: Option<String>,
}

fn plan_of(env: &SumoEnv, id: &AgentId) -> Plan {
    let scenario: &Scenario = env.core().scenario();
    let agent = env.core().agent(id).expect("a live agent");
    let road = &scenario.spawn_roads[agent.route.0];
    let destination_edge = road.destinations[agent.route.1].edge.clone();
    let destination_space = scenario
        .parking_spaces
        .iter()
        .find(|p| p.enter_edge == destination_edge)
        .map(|p| p.id.clone());
    Plan {
        start_space: road.parking_space.clone(),
        destination_edge,
        destination_space,
    }
}

/// What the run saw, for the "the test exercised the rules" checks at the end.
#[derive(Default)]
struct Seen {
    exits: BTreeSet<String>,
    outside_destinations: BTreeSet<String>,
    spawned_in_space_after_reset: usize,
    spawned_outside_after_reset: usize,
}

/// Checks the rules for the agents alive now; `newborns` appeared in this reset or step.
fn check(env: &SumoEnv, newborns: &[AgentId], after_reset: bool, seen: &mut Seen, when: &str) {
    let exits: BTreeSet<&str> = ["entry_out", "north_out", "south_out"].into();
    let spaces: BTreeSet<String> = env
        .core()
        .scenario()
        .parking_spaces
        .iter()
        .map(|p| p.id.clone())
        .collect();
    let live: BTreeMap<AgentId, Plan> = env
        .agents()
        .into_iter()
        .map(|id| {
            let p = plan_of(env, &id);
            (id, p)
        })
        .collect();
    // No space is the destination of two live agents.
    let mut destinations = BTreeMap::new();
    for (id, p) in &live {
        if let Some(s) = &p.destination_space {
            if let Some(other) = destinations.insert(s.clone(), id.clone()) {
                panic!("{when}: space {s} is the destination of both {other} and {id}");
            }
        }
    }
    for id in newborns {
        let p = &live[id];
        match &p.start_space {
            Some(space) => {
                assert!(spaces.contains(space));
                // A car parked in a space leaves by an exit road.
                assert!(
                    exits.contains(p.destination_edge.as_str()),
                    "{when}: {id} spawned in space {space} is sent to {}, not an exit",
                    p.destination_edge
                );
                // Nobody spawns into a space that is someone's destination.
                if let Some(other) = destinations.get(space) {
                    panic!("{when}: {id} spawned in space {space}, the destination of {other}");
                }
                seen.exits.insert(p.destination_edge.clone());
                seen.spawned_in_space_after_reset += usize::from(after_reset);
            }
            None => {
                // A car from outside is sent to a space, and a free one: not another live
                // agent's destination (checked above for all) and no car that spawned there
                // still standing in it.
                let dest = p.destination_space.clone().unwrap_or_else(|| {
                    panic!(
                        "{when}: {id} from outside is sent to {}, not a parking space",
                        p.destination_edge
                    )
                });
                for (other, q) in &live {
                    if other != id && q.start_space.as_deref() == Some(dest.as_str()) {
                        let agent = env.core().agent(other).unwrap();
                        let leave = format!("space_{dest}_out");
                        assert!(
                            agent.road_id != leave,
                            "{when}: {id} is sent to space {dest}, where {other} still stands"
                        );
                    }
                }
                seen.outside_destinations.insert(dest);
                seen.spawned_outside_after_reset += usize::from(after_reset);
            }
        }
    }
}

#[test]
fn parking_destinations_follow_the_rules_over_resets_and_respawns() {
    let mut env = SumoEnv::new(SumoEnvConfig::for_net("sumo_nets/parking.net.xml")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut seen = Seen::default();
    for seed in 0..4u64 {
        let (obs, _) = env.reset(seed).unwrap();
        let mut known: BTreeSet<AgentId> = obs.keys().cloned().collect();
        let born: Vec<AgentId> = known.iter().cloned().collect();
        check(&env, &born, false, &mut seen, &format!("reset {seed}"));
        for step in 0..300 {
            if env.agents().is_empty() {
                break;
            }
            // Random driving: many agents crash or leave the road, which frees spaces and
            // makes room for respawns.
            let actions: BTreeMap<AgentId, Action> = env
                .agents()
                .into_iter()
                .map(|id| (id, [rng.gen_range(-0.3..=1.0), rng.gen_range(-1.0..=1.0)]))
                .collect();
            env.step(&actions).unwrap();
            let born: Vec<AgentId> = env
                .agents()
                .into_iter()
                .filter(|id| known.insert(id.clone()))
                .collect();
            check(
                &env,
                &born,
                true,
                &mut seen,
                &format!("seed {seed} step {step}"),
            );
        }
    }
    // The run really exercised the rules (else the checks above prove nothing).
    assert!(
        seen.spawned_in_space_after_reset > 0 && seen.spawned_outside_after_reset > 0,
        "respawns: {} in a space, {} from outside",
        seen.spawned_in_space_after_reset,
        seen.spawned_outside_after_reset
    );
    assert!(seen.exits.len() >= 2, "exits drawn: {:?}", seen.exits);
    assert!(
        seen.outside_destinations.len() >= 4,
        "spaces drawn: {:?}",
        seen.outside_destinations
    );
}
