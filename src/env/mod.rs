//! The multi-agent traffic environment over SUMO (PettingZoo-style parallel API).
//!
//! The modules below are the simulator-independent core: they take plain structs (positions,
//! angles, lane lengths, collision flags) and return observations, rewards, outcomes, metrics,
//! spawn positions and neighbourhoods. The SUMO-facing environment feeds them from TraCI.

pub mod api;
pub mod conformance;
pub mod error;
pub mod factory;
pub mod geometry;
pub mod inspect;
pub mod lidar;
pub mod metrics;
pub mod neighbourhood;
pub mod observation;
pub mod outcome;
pub mod population;
pub mod reward;
pub mod sumo;
pub mod synthetic;
pub mod vec_env;

pub use error::{EnvError, GeometryError};
