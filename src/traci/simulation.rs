//! The simulation domain: time, the per-step id lists and the step itself.
//!
//! The id lists cover only the last step; subscribe to them ([`Batch::simulation_subscribe`])
//! to get them with every step reply at no extra round trip.

use super::batch::{Batch, Handle};
use super::constants::{simulation_var as var, Domain};
use super::variable::{single_calls, Var};

const D: Domain = Domain::Simulation;

/// Simulation time, s.
pub const TIME: Var<f64> = Var::new(D, var::TIME);
/// Step length, s.
pub const DELTA_T: Var<f64> = Var::new(D, var::DELTA_T);
/// Vehicles that departed (were inserted) in the last step.
pub const DEPARTED_IDS: Var<Vec<String>> = Var::new(D, var::DEPARTED_IDS);
/// Vehicles that arrived (left the network) in the last step.
pub const ARRIVED_IDS: Var<Vec<String>> = Var::new(D, var::ARRIVED_IDS);
/// Vehicles involved in a collision in the last step (both parties).
pub const COLLIDING_IDS: Var<Vec<String>> = Var::new(D, var::COLLIDING_IDS);
/// Vehicles that started a teleport in the last step.
pub const TELEPORT_STARTING_IDS: Var<Vec<String>> = Var::new(D, var::TELEPORT_STARTING_IDS);
/// Vehicles running plus waiting to be inserted; 0 means the run is over.
pub const MIN_EXPECTED_NUMBER: Var<i32> = Var::new(D, var::MIN_EXPECTED_NUMBER);

/// Batch methods of the simulation domain.
impl Batch {
    /// Simulation time, s.
    pub fn simulation_time(&mut self) -> Handle<f64> {
        self.get(TIME, "")
    }
    /// Step length, s.
    pub fn simulation_delta_t(&mut self) -> Handle<f64> {
        self.get(DELTA_T, "")
    }
    /// Vehicles departed in the last step.
    pub fn simulation_departed_ids(&mut self) -> Handle<Vec<String>> {
        self.get(DEPARTED_IDS, "")
    }
    /// Vehicles arrived in the last step.
    pub fn simulation_arrived_ids(&mut self) -> Handle<Vec<String>> {
        self.get(ARRIVED_IDS, "")
    }
    /// Vehicles colliding in the last step.
    pub fn simulation_colliding_ids(&mut self) -> Handle<Vec<String>> {
        self.get(COLLIDING_IDS, "")
    }
    /// Vehicles starting a teleport in the last step.
    pub fn simulation_teleport_starting_ids(&mut self) -> Handle<Vec<String>> {
        self.get(TELEPORT_STARTING_IDS, "")
    }
    /// Vehicles running or waiting.
    pub fn simulation_min_expected_number(&mut self) -> Handle<i32> {
        self.get(MIN_EXPECTED_NUMBER, "")
    }
    /// Subscribes to simulation variables (e.g. `[DEPARTED_IDS.id, ARRIVED_IDS.id]`); read
    /// them each step with `client.subscriptions().get(simulation::DEPARTED_IDS, "")`.
    pub fn simulation_subscribe(&mut self, vars: &[u8]) -> Handle<()> {
        self.subscribe(D, "", vars)
    }
}

single_calls! {
    /// Simulation time, s.
    fn simulation_time() -> f64;
    /// Step length, s.
    fn simulation_delta_t() -> f64;
    /// Vehicles departed in the last step.
    fn simulation_departed_ids() -> Vec<String>;
    /// Vehicles arrived in the last step.
    fn simulation_arrived_ids() -> Vec<String>;
    /// Vehicles colliding in the last step.
    fn simulation_colliding_ids() -> Vec<String>;
    /// Vehicles starting a teleport in the last step.
    fn simulation_teleport_starting_ids() -> Vec<String>;
    /// Vehicles running or waiting.
    fn simulation_min_expected_number() -> i32;
    /// Subscribes to simulation variables.
    fn simulation_subscribe(vars: &[u8]) -> ();
}
