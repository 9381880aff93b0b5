//! The route domain.

use super::batch::{Batch, Handle};
use super::codec::WireWrite;
use super::constants::{route_var as var, Domain};
use super::variable::{single_calls, Var};

const D: Domain = Domain::Route;

/// Ids of all routes.
pub const ID_LIST: Var<Vec<String>> = Var::new(D, var::ID_LIST);
/// Edges of a route.
pub const EDGES: Var<Vec<String>> = Var::new(D, var::EDGES);

/// Batch methods of the route domain.
impl Batch {
    /// Adds route `id` made of `edges`.
    pub fn route_add<S: AsRef<str>>(&mut self, id: &str, edges: &[S]) -> Handle<()> {
        self.set(D, var::ADD, id, |b| b.put_typed_string_list(edges))
    }
    /// Edges of route `id`.
    pub fn route_edges(&mut self, id: &str) -> Handle<Vec<String>> {
        self.get(EDGES, id)
    }
    /// Ids of all routes.
    pub fn route_ids(&mut self) -> Handle<Vec<String>> {
        self.get(ID_LIST, "")
    }
}

single_calls! {
    /// Adds a route.
    fn route_add(id: &str, edges: &[&str]) -> ();
    /// Edges of a route.
    fn route_edges(id: &str) -> Vec<String>;
    /// Ids of all routes.
    fn route_ids() -> Vec<String>;
}
