//! Shortest routes over a network's connections (Dijkstra on lane lengths).

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

use serde::Serialize;

use super::net::Network;

/// A route: the road edges a vehicle drives, in order (what SUMO's `<route edges>` holds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Route {
    pub edges: Vec<String>,
    /// Metres from the start of the first edge to the end of the last, junctions included.
    pub length: f64,
}

/// The road graph: for each edge, the edges it connects to and the cost of the step
/// (the next edge's length plus the shortest internal lane between them).
#[derive(Debug, Clone, Default)]
pub struct RoadGraph {
    next: BTreeMap<String, BTreeMap<String, f64>>,
    length: BTreeMap<String, f64>,
}

#[derive(PartialEq)]
struct Entry(f64, String);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    // Min-heap on cost, ties by id so the result is deterministic.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl RoadGraph {
    /// Builds the graph from a network's road-to-road connections.
    pub fn new(net: &Network) -> Self {
        let mut g = RoadGraph::default();
        for e in net.normal_edges() {
            g.length.insert(e.id.clone(), e.length());
            g.next.entry(e.id.clone()).or_default();
        }
        for c in net.road_connections() {
            let via = c
                .via
                .as_deref()
                .and_then(|v| net.lane(v))
                .map_or(0.0, |l| l.length);
            let to_len = g.length.get(&c.to).copied().unwrap_or(0.0);
            let cost = via + to_len;
            let slot = g
                .next
                .entry(c.from.clone())
                .or_default()
                .entry(c.to.clone())
                .or_insert(cost);
            *slot = slot.min(cost);
        }
        g
    }

    /// Edges reachable in one step from `edge`.
    pub fn successors(&self, edge: &str) -> impl Iterator<Item = &str> {
        self.next
            .get(edge)
            .into_iter()
            .flat_map(|m| m.keys().map(String::as_str))
    }

    /// Edges that lead into `edge` in one step.
    pub fn predecessors<'a>(&'a self, edge: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        self.next
            .iter()
            .filter(move |(_, m)| m.contains_key(edge))
            .map(|(k, _)| k.as_str())
    }

    /// The shortest route from `from` to `to` (both road edges), or `None` if `to` is
    /// unreachable. A route from an edge to itself is that edge alone.
    pub fn shortest(&self, from: &str, to: &str) -> Option<Route> {
        let start_len = *self.length.get(from)?;
        self.length.get(to)?;
        let mut best: BTreeMap<&str, f64> = BTreeMap::new();
        let mut parent: BTreeMap<&str, &str> = BTreeMap::new();
        let mut heap = BinaryHeap::new();
        best.insert(from, start_len);
        heap.push(Entry(start_len, from.to_owned()));
        while let Some(Entry(cost, id)) = heap.pop() {
            let (id, _) = self.length.get_key_value(id.as_str())?;
            let id = id.as_str();
            if cost > best[id] {
                continue;
            }
            if id == to {
                let mut edges = vec![to.to_owned()];
                let mut at = to;
                while let Some(p) = parent.get(at) {
                    edges.push((*p).to_owned());
                    at = p;
                }
                edges.reverse();
                return Some(Route {
                    edges,
                    length: cost,
                });
            }
            for (next, step) in self.next.get(id).into_iter().flatten() {
                let c = cost + step;
                if best.get(next.as_str()).is_none_or(|&b| c < b) {
                    best.insert(next.as_str(), c);
                    parent.insert(next.as_str(), id);
                    heap.push(Entry(c, next.clone()));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// a -> b -> d (10 + 10 + 10) against a -> c -> d (10 + 50 + 10), plus an island e.
    fn net() -> Network {
        let lane = |id: &str, len: f64| {
            format!(
                r#"<lane id="{id}_0" index="0" speed="10" length="{len}" shape="0,0 {len},0"/>"#
            )
        };
        let edge = |id: &str, len: f64| {
            format!(
                r#"<edge id="{id}" from="x" to="y">{}</edge>"#,
                lane(id, len)
            )
        };
        let conn = |f: &str, t: &str| {
            format!(r#"<connection from="{f}" to="{t}" fromLane="0" toLane="0"/>"#)
        };
        let xml = format!(
            "<net>{}{}{}{}{}{}{}{}{}</net>",
            edge("a", 10.0),
            edge("b", 10.0),
            edge("c", 50.0),
            edge("d", 10.0),
            edge("e", 10.0),
            conn("a", "c"),
            conn("a", "b"),
            conn("c", "d"),
            conn("b", "d"),
        );
        Network::from_reader(xml.as_bytes(), Path::new("mem")).unwrap()
    }

    #[test]
    fn dijkstra_takes_the_shorter_branch() {
        let g = RoadGraph::new(&net());
        let r = g.shortest("a", "d").unwrap();
        assert_eq!(r.edges, vec!["a", "b", "d"]);
        assert!((r.length - 30.0).abs() < 1e-9);
        assert!(g.shortest("a", "e").is_none());
        assert!(g.shortest("d", "a").is_none());
        assert!(g.shortest("a", "nope").is_none());
        assert_eq!(g.shortest("e", "e").unwrap().edges, vec!["e"]);
        assert_eq!(g.predecessors("d").collect::<Vec<_>>(), vec!["b", "c"]);
    }
}
