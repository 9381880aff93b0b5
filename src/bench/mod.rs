//! Benchmarks behind `traco-sumo bench ...`: workloads measured against a baseline in the
//! same run.

pub mod env;
pub mod traci;
