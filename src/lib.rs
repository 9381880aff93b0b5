//! traco-sumo: multi-agent reinforcement learning on SUMO.
//!
//! Data flows one way: SUMO -> [`traci`] -> [`env`] -> [`learn`] -> checkpoints and logs.
//! [`scenario`] generates and describes the networks the environment runs on; [`fcd`]
//! reads and summarises the FCD traces SUMO writes; [`gui`] provides the X display sumo-gui
//! needs (a virtual one on machines without a screen).
//! reads and summarises the FCD traces SUMO writes; [`replay`] rolls a trained policy out
//! live in sumo-gui or as an FCD trace for SUMO's tools. [`experiment`] runs grids of
//! training runs (locally or on SLURM) and reports them.

pub mod bench;
pub mod env;
pub mod experiment;
pub mod fcd;
pub mod gui;
pub mod learn;
pub mod replay;
pub mod scenario;
pub mod traci;
