//! traco-sumo: multi-agent reinforcement learning on SUMO.
//!
//! Data flows one way: SUMO -> [`traci`] -> [`env`] -> [`learn`] -> checkpoints and logs.
//! [`scenario`] generates and describes the networks the environment runs on.

pub mod bench;
pub mod env;
pub mod learn;
pub mod scenario;
pub mod traci;
