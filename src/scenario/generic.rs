//! A scenario for any network that is not one of the four: agents spawn on fringe edges
//! that lead into the network and go to fringe edges that lead out of it.

use super::error::ScenarioError;
use super::net::Network;
use super::routes::RoadGraph;
use super::spec::{ScenarioKind, ScenarioSpec, SpawnSpec, VehicleType};

/// The spec used for an unknown network without a config: generic, default agent count.
pub fn default_spec() -> ScenarioSpec {
    ScenarioSpec {
        scenario: ScenarioKind::Generic,
        agents: None,
        horizon: 1000,
        step_length: 0.1,
        entrance_length: 10.0,
        slot_length: 8.0,
        vehicle: VehicleType::default(),
        spawn: Vec::new(),
        toll: None,
        parking: None,
    }
}

/// Whether two edges are the two directions of one road.
fn reverse_of(net: &Network, a: &str, b: &str) -> bool {
    match (net.edge(a), net.edge(b)) {
        (Some(a), Some(b)) => a.from.is_some() && a.from == b.to && a.to == b.from,
        _ => false,
    }
}

/// Fills in spawn roads: an edge leads in when nothing but its own reverse leads into
/// it; it leads out when nothing but its own reverse follows it. Each spawn road gets
/// every reachable out-leading edge as a destination.
pub fn with_fringe_spawns(
    spec: &ScenarioSpec,
    net: &Network,
) -> Result<ScenarioSpec, ScenarioError> {
    let graph = RoadGraph::new(net);
    let drivable = |id: &str| {
        net.edge(id)
            .is_some_and(|e| e.lanes.iter().any(|l| l.allows_cars()))
    };
    let roads: Vec<&str> = net
        .normal_edges()
        .map(|e| e.id.as_str())
        .filter(|id| drivable(id))
        .collect();
    let leads_in: Vec<&str> = roads
        .iter()
        .copied()
        .filter(|&e| graph.predecessors(e).all(|p| reverse_of(net, p, e)))
        .collect();
    let leads_out: Vec<&str> = roads
        .iter()
        .copied()
        .filter(|&e| graph.successors(e).all(|s| reverse_of(net, s, e)))
        .collect();
    let mut spawn = Vec::new();
    for &from in &leads_in {
        let destinations: Vec<String> = leads_out
            .iter()
            .filter(|&&to| to != from && graph.shortest(from, to).is_some())
            .map(|to| (*to).to_owned())
            .collect();
        if !destinations.is_empty() {
            spawn.push(SpawnSpec {
                edge: from.to_owned(),
                destinations,
            });
        }
    }
    if spawn.is_empty() {
        return Err(ScenarioError::NoSpawnDestinationPair {
            path: net.path.clone(),
            detail: format!(
                "{} road edges, {} lead in from the fringe, {} lead out, and no route joins one that leads in to one that leads out (a generic scenario needs both; or give a config with [[spawn]] roads)",
                roads.len(),
                leads_in.len(),
                leads_out.len()
            ),
        });
    }
    Ok(ScenarioSpec {
        spawn,
        ..spec.clone()
    })
}
