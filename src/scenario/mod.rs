//! The four scenarios (bottleneck, tollgate, parking lot, intersection) as generated,
//! versioned SUMO networks, and the metadata the environment reads about any network.
//!
//! - Generation: each scenario module builds a [`plain_xml::PlainNet`]; [`generate`]
//!   writes it with quick-xml, runs netconvert with pinned options ([`netconvert`]) and
//!   adds a `.sumocfg` and an additional file ([`sumo_files`]).
//! - Reading: [`net::Network`] parses any `.net.xml`; [`Scenario::load`] pairs it with a
//!   [`spec::ScenarioSpec`] (built in for the four, from fringe edges for any other net,
//!   see [`generic`]) and resolves spawn slots, routes, the toll block, booths and spaces.
//! - Bundling: [`bundled`] builds the four scenarios' files into the binary and resolves a
//!   `--net` value (a file, or a bundled name such as `tollgate`) to a file SUMO can read.
//!
//! ```no_run
//! use traco_sumo::scenario::Scenario;
//! let s = Scenario::load("sumo_nets/tollgate.net.xml".as_ref(), None).unwrap();
//! assert_eq!(s.agents, 40);
//! let road = &s.spawn_roads[0];
//! println!("{} slots on {}, route {:?}", road.slots.len(), road.edge, road.destinations[0].route.edges);
//! ```

pub mod bottleneck;
pub mod bundled;
pub mod draw;
pub mod error;
pub mod generate;
pub mod generic;
pub mod geometry;
pub mod intersection;
pub mod net;
pub mod netconvert;
pub mod parking;
pub mod plain_xml;
pub mod routes;
pub mod spec;
pub mod sumo_files;
pub mod tollgate;

use std::path::Path;

use serde::Serialize;

pub use error::ScenarioError;
pub use geometry::{OrientedRect, Point};
pub use net::Network;
pub use routes::{RoadGraph, Route};
pub use spec::{ScenarioKind, ScenarioSpec, VehicleType};

/// One 8 m spawn slot on one lane.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpawnSlot {
    pub lane: String,
    pub lane_index: u32,
    /// 0 is the slot nearest the road's start (the one respawns use).
    pub row: usize,
    /// Position along the lane where the slot starts and ends, metres (SUMO `pos`).
    pub start: f64,
    pub end: f64,
    /// The slot's area (lane width across, slot length along).
    pub rect: OrientedRect,
}

/// A possible destination of a spawn road, with the shortest route to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Destination {
    pub edge: String,
    pub route: Route,
}

/// A road agents spawn on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpawnRoad {
    pub edge: String,
    /// Set when the road is a parking space's leave edge (the agent starts parked).
    pub parking_space: Option<String>,
    /// Slots ordered lane by lane, rows from the road's start.
    pub slots: Vec<SpawnSlot>,
    pub destinations: Vec<Destination>,
}

/// The toll block: where agents must stay `min_stay_steps` under `speed_limit`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TollZone {
    pub edges: Vec<String>,
    /// One rectangle per toll edge, covering all its lanes.
    pub areas: Vec<OrientedRect>,
    pub min_stay_steps: u32,
    /// m/s.
    pub speed_limit: f64,
}

/// A fixed obstacle (a toll booth): touching it is a crash.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obstacle {
    pub id: String,
    pub rect: OrientedRect,
}

/// A parking space: entered by one edge, left by another (SUMO cannot reverse).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParkingSpace {
    pub id: String,
    pub enter_edge: String,
    pub leave_edge: String,
    pub rect: OrientedRect,
}

/// A resolved scenario: a network plus everything the environment needs about it.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub kind: ScenarioKind,
    pub agents: usize,
    /// Steps per episode.
    pub horizon: u32,
    /// Seconds per step.
    pub step_length: f64,
    pub vehicle: VehicleType,
    pub spawn_roads: Vec<SpawnRoad>,
    pub toll: Option<TollZone>,
    pub obstacles: Vec<Obstacle>,
    pub parking_spaces: Vec<ParkingSpace>,
    pub graph: RoadGraph,
    pub network: Network,
}

impl Scenario {
    /// Loads a network and its scenario. With `config` (a TOML [`ScenarioSpec`]) that
    /// config is used; without, a network named like one of the four generated scenarios
    /// gets its built-in config and any other network a generic scenario.
    pub fn load(net_path: &Path, config: Option<&Path>) -> Result<Scenario, ScenarioError> {
        let network = Network::read(net_path)?;
        let spec = match config {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::io(path, e))?;
                ScenarioSpec::from_toml(&text, path)?
            }
            None => {
                let stem = net_path
                    .file_name()
                    .and_then(|n| n.to_str())
                    .map(|n| n.trim_end_matches(".xml").trim_end_matches(".net"))
                    .unwrap_or("");
                ScenarioKind::from_stem(stem)
                    .and_then(ScenarioSpec::builtin)
                    .unwrap_or_else(generic::default_spec)
            }
        };
        Self::from_spec(&spec, network)
    }

    /// Resolves a spec against an already-read network (a generic spec without spawn
    /// roads gets them from the network's fringe).
    pub fn from_spec(spec: &ScenarioSpec, network: Network) -> Result<Scenario, ScenarioError> {
        if spec.scenario == ScenarioKind::Generic && spec.spawn.is_empty() {
            let spec = generic::with_fringe_spawns(spec, &network)?;
            return spec.resolve(network);
        }
        spec.resolve(network)
    }

    /// All (spawn road, destination) pairs with their routes.
    pub fn routes(&self) -> impl Iterator<Item = (&SpawnRoad, &Destination)> {
        self.spawn_roads
            .iter()
            .flat_map(|r| r.destinations.iter().map(move |d| (r, d)))
    }

    /// Total spawn slots.
    pub fn slot_count(&self) -> usize {
        self.spawn_roads.iter().map(|r| r.slots.len()).sum()
    }
}
