//! traco-sumo: multi-agent reinforcement learning on the SUMO traffic simulator.
//!
//! Data flows one way: SUMO -> [`traci`] -> [`mod@env`] -> [`learn`] -> checkpoints and
//! logs. [`scenario`] generates and describes the networks the environment runs on (the
//! four scenarios are also built into the binary: [`scenario::bundled`]); [`fcd`] reads
//! and summarises the FCD traces SUMO writes; [`replay`] rolls a trained policy out live
//! in sumo-gui or as an FCD trace for SUMO's tools; [`gui`] provides the X display
//! sumo-gui needs (a virtual one on machines without a screen); [`mod@bench`] holds the
//! workloads behind `traco-sumo bench`; [`experiment`] runs grids of training runs
//! (locally or on SLURM) and reports them.
//!
//! **The guide** is in the repository's `docs/` folder, one page per subject:
//! `docs/traci.md` (the TraCI client), `docs/scenarios.md`, `docs/environment.md`,
//! `docs/learners.md` (algorithms and every config key), `docs/training.md` (run folders,
//! resume, determinism), `docs/replay-fcd.md`, `docs/architecture.md` (the module map and
//! where to add a scenario or an algorithm), `docs/experiments.md`, `docs/benchmarks.md`
//! and `docs/results.md`. The README is the front page: the two commands and a five-minute
//! tour.

pub mod bench;
pub mod env;
pub mod experiment;
pub mod fcd;
pub mod gui;
pub mod learn;
pub mod replay;
pub mod scenario;
pub mod traci;
