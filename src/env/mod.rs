//! The multi-agent traffic environment over SUMO (PettingZoo-style parallel API).

pub mod api;
pub mod factory;
pub mod synthetic;
