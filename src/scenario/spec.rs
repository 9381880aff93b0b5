//! Scenario configs (TOML in `configs/scenarios/`) and their validation against a network.
//!
//! A [`ScenarioSpec`] names things (edges, counts, rules); [`ScenarioSpec::resolve`] checks
//! them against a [`Network`] and derives the geometry from it (spawn slots, toll block,
//! booths, parking spaces, routes), so the numbers the environment uses are the ones in
//! the `.net.xml`, never a second copy that could drift.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::ScenarioError;
use super::geometry::{OrientedRect, Point};
use super::net::Network;
use super::routes::RoadGraph;
use super::{Destination, Obstacle, ParkingSpace, Scenario, SpawnRoad, SpawnSlot, TollZone};

/// Which scenario a config describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    Bottleneck,
    Tollgate,
    Parking,
    Intersection,
    /// Any other network: spawns and destinations on its fringe edges.
    Generic,
}

impl ScenarioKind {
    /// The four generated scenarios, in a fixed order.
    pub const GENERATED: [ScenarioKind; 4] = [
        ScenarioKind::Bottleneck,
        ScenarioKind::Tollgate,
        ScenarioKind::Parking,
        ScenarioKind::Intersection,
    ];

    /// The file stem of its network (`tollgate` for `tollgate.net.xml`).
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Bottleneck => "bottleneck",
            ScenarioKind::Tollgate => "tollgate",
            ScenarioKind::Parking => "parking",
            ScenarioKind::Intersection => "intersection",
            ScenarioKind::Generic => "generic",
        }
    }

    /// The generated scenario whose network is called `stem`, if any.
    pub fn from_stem(stem: &str) -> Option<Self> {
        Self::GENERATED.into_iter().find(|k| k.name() == stem)
    }

    /// The built-in config of a generated scenario (`configs/scenarios/<name>.toml`,
    /// compiled in so the binary works from any folder).
    pub fn builtin_config(self) -> Option<&'static str> {
        match self {
            ScenarioKind::Bottleneck => {
                Some(include_str!("../../configs/scenarios/bottleneck.toml"))
            }
            ScenarioKind::Tollgate => Some(include_str!("../../configs/scenarios/tollgate.toml")),
            ScenarioKind::Parking => Some(include_str!("../../configs/scenarios/parking.toml")),
            ScenarioKind::Intersection => {
                Some(include_str!("../../configs/scenarios/intersection.toml"))
            }
            ScenarioKind::Generic => None,
        }
    }
}

fn default_horizon() -> u32 {
    1000
}
fn default_step_length() -> f64 {
    0.1
}
fn default_entrance() -> f64 {
    10.0
}
fn default_slot() -> f64 {
    8.0
}
fn default_min_stay() -> u32 {
    30
}

/// The agents' vehicle type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleType {
    /// SUMO vType id.
    pub id: String,
    /// Metres, bumper to bumper.
    pub length: f64,
    /// Metres.
    pub width: f64,
    /// m/s (80 km/h in the reference).
    pub max_speed: f64,
}

impl Default for VehicleType {
    fn default() -> Self {
        VehicleType {
            id: "agent".to_owned(),
            length: 4.515,
            width: 1.852,
            max_speed: 22.2,
        }
    }
}

/// A road agents spawn on, and where they may be sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpawnSpec {
    /// The edge id.
    pub edge: String,
    /// Destination edge ids; an agent spawned here gets one of them.
    pub destinations: Vec<String>,
}

/// The toll block (tollgate only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TollSpec {
    /// The edges that form the toll block (one per direction). Their lanes closed to cars
    /// are booths.
    pub edges: Vec<String>,
    /// Steps an agent must stay inside the block (30 = 3 s in the reference).
    #[serde(default = "default_min_stay")]
    pub min_stay_steps: u32,
    /// m/s; faster than this inside the block is penalised.
    pub speed_limit: f64,
}

/// One parking space: the edge a car enters it by and the edge it leaves by.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpaceSpec {
    pub id: String,
    pub enter: String,
    pub leave: String,
}

/// The parking lot (parking only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParkingSpec {
    pub spaces: Vec<SpaceSpec>,
    /// Where agents spawned in a space are sent.
    pub exits: Vec<String>,
}

/// A scenario config as written in TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    pub scenario: ScenarioKind,
    /// Agents alive at once (required except for generic nets, where it defaults to
    /// min(10, spawn slots)).
    pub agents: Option<usize>,
    /// Episode length in steps; respawns stop after it.
    #[serde(default = "default_horizon")]
    pub horizon: u32,
    /// Seconds per step.
    #[serde(default = "default_step_length")]
    pub step_length: f64,
    /// Metres at the start of each spawn road where nobody spawns.
    #[serde(default = "default_entrance")]
    pub entrance_length: f64,
    /// Length of one spawn slot, metres.
    #[serde(default = "default_slot")]
    pub slot_length: f64,
    #[serde(default)]
    pub vehicle: VehicleType,
    /// Spawn roads; empty for a generic net means "find them on the fringe".
    #[serde(default)]
    pub spawn: Vec<SpawnSpec>,
    #[serde(default)]
    pub toll: Option<TollSpec>,
    #[serde(default)]
    pub parking: Option<ParkingSpec>,
}

impl ScenarioSpec {
    /// Parses a TOML config; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Config {
            path: origin.to_owned(),
            message: e.to_string(),
        })
    }

    /// The built-in spec of a generated scenario.
    pub fn builtin(kind: ScenarioKind) -> Option<Self> {
        let text = kind.builtin_config()?;
        let origin = PathBuf::from(format!("configs/scenarios/{}.toml", kind.name()));
        // The built-in files are tested; a parse failure here is a build defect, but it
        // still surfaces as None rather than a panic.
        Self::from_toml(text, &origin).ok()
    }

    /// Checks the spec against `network` and derives everything the environment needs.
    pub fn resolve(&self, network: Network) -> Result<Scenario, ScenarioError> {
        let path = network.path.clone();
        let err = |message: String| ScenarioError::Config {
            path: path.clone(),
            message: format!("scenario {}: {message}", self.scenario.name()),
        };
        if !(self.slot_length > 0.0 && self.entrance_length >= 0.0 && self.step_length > 0.0) {
            return Err(err(
                "slot_length and step_length must be > 0, entrance_length >= 0".into(),
            ));
        }
        if self.spawn.is_empty() && self.parking.is_none() {
            return Err(err("no spawn roads".into()));
        }
        let graph = RoadGraph::new(&network);
        let road = |id: &str| match network.edge(id) {
            Some(e) if !e.is_internal() => Ok(e),
            _ => Err(err(format!("edge '{id}' is not a road of this network"))),
        };
        let destinations = |from: &str, to: &[String]| -> Result<Vec<Destination>, ScenarioError> {
            to.iter()
                .map(|d| {
                    road(d)?;
                    let route = graph.shortest(from, d).ok_or_else(|| {
                        err(format!(
                            "no route from spawn road '{from}' to destination '{d}'"
                        ))
                    })?;
                    Ok(Destination {
                        edge: d.clone(),
                        route,
                    })
                })
                .collect()
        };

        let mut spawn_roads = Vec::new();
        for s in &self.spawn {
            let edge = road(&s.edge)?;
            if s.destinations.is_empty() {
                return Err(err(format!("spawn road '{}' has no destinations", s.edge)));
            }
            let mut slots = Vec::new();
            for lane in edge.lanes.iter().filter(|l| l.allows_cars()) {
                let usable = lane.length - self.entrance_length;
                let count = if usable > 0.0 {
                    (usable / self.slot_length).floor() as usize
                } else {
                    0
                };
                for k in 0..count {
                    let start = self.entrance_length + k as f64 * self.slot_length;
                    let end = start + self.slot_length;
                    if let Some(rect) = OrientedRect::along(&lane.shape, start, end, lane.width) {
                        slots.push(SpawnSlot {
                            lane: lane.id.clone(),
                            lane_index: lane.index,
                            row: k,
                            start,
                            end,
                            rect,
                        });
                    }
                }
            }
            spawn_roads.push(SpawnRoad {
                edge: s.edge.clone(),
                parking_space: None,
                slots,
                destinations: destinations(&s.edge, &s.destinations)?,
            });
        }

        let mut parking_spaces = Vec::new();
        if let Some(p) = &self.parking {
            for sp in &p.spaces {
                road(&sp.enter)?;
                let leave = road(&sp.leave)?;
                let lane = leave
                    .lanes
                    .first()
                    .ok_or_else(|| err(format!("edge '{}' has no lanes", sp.leave)))?;
                let rect = OrientedRect::along(&lane.shape, 0.0, lane.length, lane.width)
                    .ok_or_else(|| err(format!("edge '{}' has no shape", sp.leave)))?;
                parking_spaces.push(ParkingSpace {
                    id: sp.id.clone(),
                    enter_edge: sp.enter.clone(),
                    leave_edge: sp.leave.clone(),
                    rect,
                });
                // A car parked in the space stands on its leave edge, facing the aisle.
                spawn_roads.push(SpawnRoad {
                    edge: sp.leave.clone(),
                    parking_space: Some(sp.id.clone()),
                    slots: vec![SpawnSlot {
                        lane: lane.id.clone(),
                        lane_index: lane.index,
                        row: 0,
                        start: 0.0,
                        end: lane.length,
                        rect,
                    }],
                    destinations: destinations(&sp.leave, &p.exits)?,
                });
            }
        }

        let mut obstacles = Vec::new();
        let toll = match &self.toll {
            None => None,
            Some(t) => {
                if t.speed_limit <= 0.0 {
                    return Err(err("toll.speed_limit must be > 0".into()));
                }
                let mut areas = Vec::new();
                for id in &t.edges {
                    let edge = road(id)?;
                    let (first, last) = match (edge.lanes.first(), edge.lanes.last()) {
                        (Some(f), Some(l)) => (f, l),
                        _ => return Err(err(format!("toll edge '{id}' has no lanes"))),
                    };
                    // The block spans all lanes of the edge: the rectangle between the
                    // outer lane's centre line and the inner one's, widened by half a lane
                    // on each side.
                    let outer = OrientedRect::along(&first.shape, 0.0, first.length, first.width);
                    let inner = OrientedRect::along(&last.shape, 0.0, last.length, last.width);
                    let rect = outer.zip(inner).map(|(o, i)| OrientedRect {
                        centre: Point::new(
                            (o.centre.x + i.centre.x) / 2.0,
                            (o.centre.y + i.centre.y) / 2.0,
                        ),
                        width: o.centre.distance(i.centre) + (o.width + i.width) / 2.0,
                        ..o
                    });
                    areas.push(rect.ok_or_else(|| err(format!("toll edge '{id}' has no shape")))?);
                    for lane in edge.lanes.iter().filter(|l| !l.allows_cars()) {
                        if let Some(rect) =
                            OrientedRect::along(&lane.shape, 0.0, lane.length, lane.width)
                        {
                            obstacles.push(Obstacle {
                                id: format!("booth_{}", lane.id),
                                rect,
                            });
                        }
                    }
                }
                Some(TollZone {
                    edges: t.edges.clone(),
                    areas,
                    min_stay_steps: t.min_stay_steps,
                    speed_limit: t.speed_limit,
                })
            }
        };

        let total_slots: usize = spawn_roads.iter().map(|r| r.slots.len()).sum();
        let agents = match self.agents {
            Some(n) => n,
            None if self.scenario == ScenarioKind::Generic => total_slots.min(10),
            None => return Err(err("'agents' is required".into())),
        };
        if agents == 0 || agents > total_slots {
            return Err(err(format!("{agents} agents, but the spawn roads hold {total_slots} slots (need 1..={total_slots})")));
        }
        Ok(Scenario {
            kind: self.scenario,
            agents,
            horizon: self.horizon,
            step_length: self.step_length,
            vehicle: self.vehicle.clone(),
            spawn_roads,
            toll,
            obstacles,
            parking_spaces,
            graph,
            network,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_config_parses() {
        for kind in ScenarioKind::GENERATED {
            let spec =
                ScenarioSpec::builtin(kind).unwrap_or_else(|| panic!("{} config", kind.name()));
            assert_eq!(spec.scenario, kind);
            assert_eq!(spec.horizon, 1000);
            assert_eq!(spec.vehicle, VehicleType::default());
        }
        assert_eq!(
            ScenarioKind::from_stem("tollgate"),
            Some(ScenarioKind::Tollgate)
        );
        assert_eq!(ScenarioKind::from_stem("generic"), None);
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let e =
            ScenarioSpec::from_toml("scenario = \"generic\"\nagnets = 3\n", Path::new("x.toml"))
                .unwrap_err();
        assert!(
            e.to_string().contains("x.toml") && e.to_string().contains("agnets"),
            "{e}"
        );
    }
}
