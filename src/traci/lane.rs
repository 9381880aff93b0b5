//! The lane and edge domains (static geometry of the network).

use super::batch::{Batch, Handle};
use super::codec::Polygon;
use super::constants::{edge_var, lane_var, Domain};
use super::variable::{single_calls, Var};

/// Ids of all lanes (internal junction lanes included).
pub const LANE_IDS: Var<Vec<String>> = Var::new(Domain::Lane, lane_var::ID_LIST);
/// Lane centre line.
pub const LANE_SHAPE: Var<Polygon> = Var::new(Domain::Lane, lane_var::SHAPE);
/// Lane width, m.
pub const LANE_WIDTH: Var<f64> = Var::new(Domain::Lane, lane_var::WIDTH);
/// Lane length, m.
pub const LANE_LENGTH: Var<f64> = Var::new(Domain::Lane, lane_var::LENGTH);
/// Edge of a lane.
pub const LANE_EDGE_ID: Var<String> = Var::new(Domain::Lane, lane_var::EDGE_ID);
/// Ids of all edges.
pub const EDGE_IDS: Var<Vec<String>> = Var::new(Domain::Edge, edge_var::ID_LIST);
/// Number of lanes of an edge.
pub const EDGE_LANE_COUNT: Var<i32> = Var::new(Domain::Edge, edge_var::LANE_NUMBER);

/// Batch methods of the lane and edge domains.
impl Batch {
    /// Lane centre line.
    pub fn lane_shape(&mut self, lane: &str) -> Handle<Polygon> {
        self.get(LANE_SHAPE, lane)
    }
    /// Lane width, m.
    pub fn lane_width(&mut self, lane: &str) -> Handle<f64> {
        self.get(LANE_WIDTH, lane)
    }
    /// Lane length, m.
    pub fn lane_length(&mut self, lane: &str) -> Handle<f64> {
        self.get(LANE_LENGTH, lane)
    }
    /// Number of lanes of an edge.
    pub fn edge_lane_count(&mut self, edge: &str) -> Handle<i32> {
        self.get(EDGE_LANE_COUNT, edge)
    }
    /// Ids of all edges.
    pub fn edge_ids(&mut self) -> Handle<Vec<String>> {
        self.get(EDGE_IDS, "")
    }
}

single_calls! {
    /// Lane centre line.
    fn lane_shape(lane: &str) -> Polygon;
    /// Lane width, m.
    fn lane_width(lane: &str) -> f64;
    /// Lane length, m.
    fn lane_length(lane: &str) -> f64;
    /// Number of lanes of an edge.
    fn edge_lane_count(edge: &str) -> i32;
    /// Ids of all edges.
    fn edge_ids() -> Vec<String>;
}
