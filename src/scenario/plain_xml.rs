//! SUMO's plain XML network description (nodes, edges, connections) and its writer.
//!
//! The four generators build a [`PlainNet`]; [`PlainNet::write`] turns it into the
//! `.nod.xml`, `.edg.xml` and `.con.xml` files netconvert reads. Every number is written
//! with a fixed two-decimal format so the output never depends on float printing.

use std::io::Write;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

use super::error::ScenarioError;
use super::geometry::Point;

/// Lane width of every generated road (the reference value).
pub const LANE_WIDTH: f64 = 3.5;
/// Speed limit of every generated lane: the agent's top speed, so the net never slows
/// SUMO-driven vehicles below what the reference allows.
pub const ROAD_SPEED: f64 = 22.2;

/// Radius of the junctions where a straight road changes its lane count.
pub const JUNCTION_RADIUS: f64 = 0.5;

/// A junction type from SUMO's node types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeType {
    Priority,
    Unregulated,
    DeadEnd,
}

impl NodeType {
    fn as_str(self) -> &'static str {
        match self {
            NodeType::Priority => "priority",
            NodeType::Unregulated => "unregulated",
            NodeType::DeadEnd => "dead_end",
        }
    }
}

/// A `<node>`.
#[derive(Debug, Clone)]
pub struct PlainNode {
    pub id: String,
    pub at: Point,
    pub kind: NodeType,
    /// Turning radius at this junction (netconvert's `radius`).
    pub radius: Option<f64>,
    /// An explicit junction outline (the parking aisle is one big junction).
    pub shape: Option<Vec<Point>>,
}

/// An `<edge>`: one direction of a road.
#[derive(Debug, Clone)]
pub struct PlainEdge {
    pub id: String,
    pub from: String,
    pub to: String,
    pub lanes: u32,
    /// An explicit geometry; otherwise the straight line between the nodes.
    pub shape: Option<Vec<Point>>,
    /// Centre the lanes on the geometry instead of putting them on its right: used where
    /// an edge pair must overlap (the two edges of one parking space).
    pub centred: bool,
    /// Lanes closed to every vehicle class (toll booths standing on them).
    pub closed_lanes: Vec<u32>,
}

/// A lane-to-lane `<connection>`. Every connection of a generated net is listed
/// explicitly, so netconvert guesses nothing.
#[derive(Debug, Clone)]
pub struct PlainConnection {
    pub from: String,
    pub to: String,
    pub from_lane: u32,
    pub to_lane: u32,
    /// A shape for the connection's junction-internal lane, put into the network after
    /// netconvert ([`super::netconvert::reshape_internal_lanes`]); `None` keeps
    /// netconvert's own.
    pub internal_shape: Option<Vec<Point>>,
}

/// A whole plain network.
#[derive(Debug, Clone, Default)]
pub struct PlainNet {
    pub nodes: Vec<PlainNode>,
    pub edges: Vec<PlainEdge>,
    pub connections: Vec<PlainConnection>,
}

/// The three files [`PlainNet::write`] produced, as names relative to its folder.
#[derive(Debug, Clone)]
pub struct PlainFiles {
    pub nodes: String,
    pub edges: String,
    pub connections: String,
}

impl PlainNet {
    /// Adds a node.
    pub fn node(&mut self, id: &str, x: f64, y: f64, kind: NodeType) -> &mut PlainNode {
        self.nodes.push(PlainNode {
            id: id.to_owned(),
            at: Point::new(x, y),
            kind,
            radius: None,
            shape: None,
        });
        self.nodes.last_mut().expect("just pushed")
    }

    /// A road along the x axis: node `n0` at x = 0 and `n1`, `n2`, ... at `xs`, each with a
    /// [`JUNCTION_RADIUS`] so the lane-count changes between sections stay 1 m long
    /// (netconvert's default 4 m would eat most of a 10 m taper edge).
    pub fn straight_chain(&mut self, xs: impl IntoIterator<Item = f64>) {
        self.node("n0", 0.0, 0.0, NodeType::Priority);
        for (i, x) in xs.into_iter().enumerate() {
            self.node(&format!("n{}", i + 1), x, 0.0, NodeType::Priority)
                .radius = Some(JUNCTION_RADIUS);
        }
    }

    /// Adds a straight edge with `lanes` lanes.
    pub fn edge(&mut self, id: &str, from: &str, to: &str, lanes: u32) -> &mut PlainEdge {
        self.edges.push(PlainEdge {
            id: id.to_owned(),
            from: from.to_owned(),
            to: to.to_owned(),
            lanes,
            shape: None,
            centred: false,
            closed_lanes: Vec::new(),
        });
        self.edges.last_mut().expect("just pushed")
    }

    /// Connects lane `from_lane` of `from` to lane `to_lane` of `to`.
    pub fn connect(&mut self, from: &str, from_lane: u32, to: &str, to_lane: u32) {
        self.connections.push(PlainConnection {
            from: from.to_owned(),
            to: to.to_owned(),
            from_lane,
            to_lane,
            internal_shape: None,
        });
    }

    /// Like [`PlainNet::connect`], with the shape of the junction-internal lane given.
    pub fn connect_shaped(
        &mut self,
        from: &str,
        from_lane: u32,
        to: &str,
        to_lane: u32,
        shape: Vec<Point>,
    ) {
        self.connect(from, from_lane, to, to_lane);
        if let Some(c) = self.connections.last_mut() {
            c.internal_shape = Some(shape);
        }
    }

    /// Connects two consecutive edges of one road whose lane counts may differ, keeping
    /// the leftmost lanes (next to the centre line) aligned: lanes added or dropped are
    /// the outer ones, so a road narrows or widens from its outside edge.
    pub fn connect_aligned_left(&mut self, from: &str, from_lanes: u32, to: &str, to_lanes: u32) {
        if from_lanes >= to_lanes {
            let drop = from_lanes - to_lanes;
            for lane in 0..from_lanes {
                self.connect(from, lane, to, lane.saturating_sub(drop));
            }
        } else {
            let add = to_lanes - from_lanes;
            for lane in 0..from_lanes {
                self.connect(from, lane, to, lane + add);
            }
            // The outermost lane also feeds the new outer lanes.
            for to_lane in 0..add {
                self.connect(from, 0, to, to_lane);
            }
        }
    }

    /// Writes `<stem>.nod.xml`, `<stem>.edg.xml` and `<stem>.con.xml` into `dir`.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<PlainFiles, ScenarioError> {
        let files = PlainFiles {
            nodes: format!("{stem}.nod.xml"),
            edges: format!("{stem}.edg.xml"),
            connections: format!("{stem}.con.xml"),
        };
        write_xml(&dir.join(&files.nodes), |w| self.write_nodes(w))?;
        write_xml(&dir.join(&files.edges), |w| self.write_edges(w))?;
        write_xml(&dir.join(&files.connections), |w| self.write_connections(w))?;
        Ok(files)
    }

    fn write_nodes(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.create_element("nodes").write_inner_content(|w| {
            for n in &self.nodes {
                let mut el = w
                    .create_element("node")
                    .with_attribute(("id", n.id.as_str()))
                    .with_attribute(("x", num(n.at.x).as_str()))
                    .with_attribute(("y", num(n.at.y).as_str()))
                    .with_attribute(("type", n.kind.as_str()));
                if let Some(r) = n.radius {
                    el = el.with_attribute(("radius", num(r).as_str()));
                }
                if let Some(shape) = &n.shape {
                    el = el.with_attribute(("shape", shape_attr(shape).as_str()));
                }
                el.write_empty()?;
            }
            Ok(())
        })?;
        Ok(())
    }

    fn write_edges(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.create_element("edges").write_inner_content(|w| {
            for e in &self.edges {
                let mut el = w
                    .create_element("edge")
                    .with_attribute(("id", e.id.as_str()))
                    .with_attribute(("from", e.from.as_str()))
                    .with_attribute(("to", e.to.as_str()))
                    .with_attribute(("numLanes", e.lanes.to_string().as_str()))
                    .with_attribute(("width", num(LANE_WIDTH).as_str()))
                    .with_attribute(("speed", num(ROAD_SPEED).as_str()));
                if e.centred {
                    el = el.with_attribute(("spreadType", "center"));
                }
                if let Some(shape) = &e.shape {
                    el = el.with_attribute(("shape", shape_attr(shape).as_str()));
                }
                if e.closed_lanes.is_empty() {
                    el.write_empty()?;
                } else {
                    el.write_inner_content(|w| {
                        for lane in &e.closed_lanes {
                            w.create_element("lane")
                                .with_attribute(("index", lane.to_string().as_str()))
                                .with_attribute(("disallow", "all"))
                                .write_empty()?;
                        }
                        Ok(())
                    })?;
                }
            }
            Ok(())
        })?;
        Ok(())
    }

    fn write_connections(&self, w: &mut Writer<Vec<u8>>) -> std::io::Result<()> {
        w.create_element("connections").write_inner_content(|w| {
            for c in &self.connections {
                w.create_element("connection")
                    .with_attribute(("from", c.from.as_str()))
                    .with_attribute(("to", c.to.as_str()))
                    .with_attribute(("fromLane", c.from_lane.to_string().as_str()))
                    .with_attribute(("toLane", c.to_lane.to_string().as_str()))
                    .write_empty()?;
            }
            Ok(())
        })?;
        Ok(())
    }
}

/// A number as SUMO files carry it: two decimals, no negative zero.
pub(crate) fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    if s == "-0.00" {
        "0.00".to_owned()
    } else {
        s
    }
}

/// A `shape` attribute: "x,y x,y ...".
pub(crate) fn shape_attr(points: &[Point]) -> String {
    points
        .iter()
        .map(|p| format!("{},{}", num(p.x), num(p.y)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Writes one XML document (declaration, body from `body`, final newline) to `path`.
pub(crate) fn write_xml(
    path: &Path,
    body: impl FnOnce(&mut Writer<Vec<u8>>) -> std::io::Result<()>,
) -> Result<(), ScenarioError> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 4);
    let to_err = |e: std::io::Error| ScenarioError::io(PathBuf::from(path), e);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(to_err)?;
    body(&mut w).map_err(to_err)?;
    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(&bytes))
        .map_err(to_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligned_left_drops_and_adds_outer_lanes() {
        let mut net = PlainNet::default();
        net.connect_aligned_left("a", 4, "b", 1);
        let pairs: Vec<(u32, u32)> = net
            .connections
            .iter()
            .map(|c| (c.from_lane, c.to_lane))
            .collect();
        assert_eq!(pairs, vec![(0, 0), (1, 0), (2, 0), (3, 0)]);
        let mut net = PlainNet::default();
        net.connect_aligned_left("a", 1, "b", 3);
        let pairs: Vec<(u32, u32)> = net
            .connections
            .iter()
            .map(|c| (c.from_lane, c.to_lane))
            .collect();
        assert_eq!(pairs, vec![(0, 2), (0, 0), (0, 1)]);
    }

    #[test]
    fn numbers_are_fixed_format() {
        assert_eq!(num(-0.0001), "0.00");
        assert_eq!(num(3.5), "3.50");
        assert_eq!(shape_attr(&[Point::new(1.0, -2.0)]), "1.00,-2.00");
    }
}
