//! A streaming reader for SUMO `.net.xml` files, into a [`Network`] the environment uses
//! for routes, road boundaries (lidar, out-of-road) and drawing.
//!
//! The reader keeps what those uses need (edges, lanes, junctions, connections) and skips
//! everything else (traffic lights, roundabouts, params). It never panics on bad input:
//! broken XML, a root other than `<net>`, a missing or non-numeric attribute all become a
//! [`ScenarioError`] naming the file.

use std::collections::BTreeMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use super::error::ScenarioError;
use super::geometry::{polyline_length, Point};

/// What an edge is for (SUMO's `function` attribute).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeFunction {
    /// A road.
    Normal,
    /// A lane inside a junction (ids start with ':'); kept for drawing and via lengths.
    Internal,
    Crossing,
    WalkingArea,
    Connector,
}

/// One lane.
#[derive(Debug, Clone)]
pub struct Lane {
    pub id: String,
    /// 0 is the rightmost lane.
    pub index: u32,
    pub speed: f64,
    pub length: f64,
    pub width: f64,
    /// The lane's centre line, in driving direction.
    pub shape: Vec<Point>,
    pub allow: Option<String>,
    pub disallow: Option<String>,
}

impl Lane {
    /// Whether ordinary cars (SUMO class `passenger`) may use the lane.
    pub fn allows_cars(&self) -> bool {
        let has = |list: &str| {
            list.split_whitespace()
                .any(|c| c == "passenger" || c == "all")
        };
        match (&self.allow, &self.disallow) {
            (Some(allow), _) => has(allow),
            (None, Some(disallow)) => !has(disallow),
            (None, None) => true,
        }
    }
}

/// One edge (one direction of a road, or an internal junction lane group).
#[derive(Debug, Clone)]
pub struct Edge {
    pub id: String,
    pub from: Option<String>,
    pub to: Option<String>,
    pub function: EdgeFunction,
    /// Lanes ordered by index (rightmost first).
    pub lanes: Vec<Lane>,
}

impl Edge {
    /// The length SUMO routes over: the mean of the lane lengths.
    pub fn length(&self) -> f64 {
        if self.lanes.is_empty() {
            0.0
        } else {
            self.lanes.iter().map(|l| l.length).sum::<f64>() / self.lanes.len() as f64
        }
    }

    pub fn is_internal(&self) -> bool {
        self.function == EdgeFunction::Internal
    }
}

/// One junction (SUMO `<junction>`), internal nodes included.
#[derive(Debug, Clone)]
pub struct Junction {
    pub id: String,
    /// SUMO's junction type: "priority", "unregulated", "dead_end", "internal", ...
    pub kind: String,
    pub at: Point,
    /// The junction's outline (may be empty, e.g. for internal nodes).
    pub shape: Vec<Point>,
}

/// A lane-to-lane connection between two edges.
#[derive(Debug, Clone)]
pub struct Connection {
    pub from: String,
    pub to: String,
    pub from_lane: u32,
    pub to_lane: u32,
    /// The first internal lane a vehicle drives through, if any.
    pub via: Option<String>,
    /// SUMO's direction code: s, l, r, t (turnaround), L, R.
    pub dir: String,
}

/// A parsed network.
#[derive(Debug, Clone, Default)]
pub struct Network {
    /// The file it was read from (for error messages).
    pub path: PathBuf,
    /// Edges in file order.
    pub edges: Vec<Edge>,
    pub junctions: Vec<Junction>,
    pub connections: Vec<Connection>,
    edge_index: BTreeMap<String, usize>,
}

impl Network {
    /// Reads a `.net.xml` file.
    pub fn read(path: &Path) -> Result<Network, ScenarioError> {
        let file = std::fs::File::open(path).map_err(|e| ScenarioError::io(path, e))?;
        Self::from_reader(std::io::BufReader::new(file), path)
    }

    /// Parses a network from any buffered reader; `path` only names it in errors.
    pub fn from_reader(input: impl BufRead, path: &Path) -> Result<Network, ScenarioError> {
        Parser::new(input, path).run()
    }

    /// The edge with this id, internal or not.
    pub fn edge(&self, id: &str) -> Option<&Edge> {
        self.edge_index.get(id).map(|&i| &self.edges[i])
    }

    /// The lane with this id.
    pub fn lane(&self, id: &str) -> Option<&Lane> {
        let (edge, _) = id.rsplit_once('_')?;
        self.edge(edge)?.lanes.iter().find(|l| l.id == id)
    }

    /// The roads (edges with function normal), in file order.
    pub fn normal_edges(&self) -> impl Iterator<Item = &Edge> {
        self.edges
            .iter()
            .filter(|e| e.function == EdgeFunction::Normal)
    }

    /// Connections between two normal edges (SUMO also lists internal-to-normal ones).
    pub fn road_connections(&self) -> impl Iterator<Item = &Connection> {
        self.connections.iter().filter(|c| {
            self.edge(&c.from).is_some_and(|e| !e.is_internal())
                && self.edge(&c.to).is_some_and(|e| !e.is_internal())
        })
    }

    /// The lanes and bounds of all normal and internal lanes: the drawable extent.
    /// Whether a car on lane `from_lane` of `edges[0]` can drive the whole route by
    /// following lane connections alone, without a lane change (SUMO stops a car at the end
    /// of a lane with no connection to its route's next edge).
    pub fn lane_follows_route(&self, edges: &[String], from_lane: u32) -> bool {
        let mut lanes = vec![from_lane];
        for pair in edges.windows(2) {
            let mut next: Vec<u32> = self
                .connections
                .iter()
                .filter(|c| c.from == pair[0] && c.to == pair[1] && lanes.contains(&c.from_lane))
                .map(|c| c.to_lane)
                .collect();
            next.sort_unstable();
            next.dedup();
            if next.is_empty() {
                return false;
            }
            lanes = next;
        }
        true
    }

    pub fn bounds(&self) -> Option<(Point, Point)> {
        let points = self
            .edges
            .iter()
            .flat_map(|e| e.lanes.iter())
            .flat_map(|l| l.shape.iter().map(move |p| (p, l.width / 2.0)))
            .chain(
                self.junctions
                    .iter()
                    .flat_map(|j| j.shape.iter().map(|p| (p, 0.0))),
            );
        let mut bounds: Option<(Point, Point)> = None;
        for (p, pad) in points {
            let (lo, hi) = bounds.get_or_insert((*p, *p));
            lo.x = lo.x.min(p.x - pad);
            lo.y = lo.y.min(p.y - pad);
            hi.x = hi.x.max(p.x + pad);
            hi.y = hi.y.max(p.y + pad);
        }
        bounds
    }
}

struct Parser<R> {
    reader: Reader<R>,
    path: PathBuf,
    net: Network,
}

impl<R: BufRead> Parser<R> {
    fn new(input: R, path: &Path) -> Self {
        Parser {
            reader: Reader::from_reader(input),
            path: path.to_owned(),
            net: Network {
                path: path.to_owned(),
                ..Network::default()
            },
        }
    }

    fn run(mut self) -> Result<Network, ScenarioError> {
        let mut buf = Vec::new();
        let mut depth = 0usize;
        let mut seen_root = false;
        let mut prolog_seen = false;
        // The edge whose <lane> children are being read.
        let mut open_edge: Option<Edge> = None;
        loop {
            let event = self
                .reader
                .read_event_into(&mut buf)
                .map_err(|e| self.xml_error(e.to_string()))?;
            let (start, is_empty) = match &event {
                Event::Start(s) => (Some(s.clone().into_owned()), false),
                Event::Empty(s) => (Some(s.clone().into_owned()), true),
                Event::End(e) => {
                    depth = depth.saturating_sub(1);
                    if e.name().as_ref() == b"edge" {
                        if let Some(edge) = open_edge.take() {
                            self.push_edge(edge);
                        }
                    }
                    (None, false)
                }
                Event::Eof => break,
                // Text outside any element: not XML (a CSV, a log, a README...).
                Event::Text(t) if !seen_root => {
                    let text = String::from_utf8_lossy(t).into_owned();
                    let line = text.trim().lines().next().unwrap_or("").to_owned();
                    if !line.is_empty() {
                        let mut start: String = line.chars().take(40).collect();
                        if start.len() < line.len() {
                            start.push_str("...");
                        }
                        return Err(ScenarioError::NotXml {
                            path: self.path.clone(),
                            start,
                        });
                    }
                    (None, false)
                }
                _ => {
                    prolog_seen = true;
                    (None, false)
                }
            };
            if let Some(el) = start {
                if !seen_root {
                    let name = String::from_utf8_lossy(el.name().as_ref()).into_owned();
                    if name != "net" {
                        return Err(ScenarioError::NotANet {
                            path: self.path.clone(),
                            found: name,
                        });
                    }
                    seen_root = true;
                } else {
                    match el.name().as_ref() {
                        b"edge" if depth == 1 => {
                            let edge = self.edge(&el)?;
                            if is_empty {
                                self.push_edge(edge);
                            } else {
                                open_edge = Some(edge);
                            }
                        }
                        b"lane" if depth == 2 => {
                            if let Some(edge) = open_edge.as_mut() {
                                let lane = lane(&el, &self.path)?;
                                edge.lanes.push(lane);
                            }
                        }
                        b"junction" if depth == 1 => {
                            let j = junction(&el, &self.path)?;
                            self.net.junctions.push(j);
                        }
                        b"connection" if depth == 1 => {
                            let c = connection(&el, &self.path)?;
                            self.net.connections.push(c);
                        }
                        _ => {}
                    }
                }
                if !is_empty {
                    depth += 1;
                }
            }
            buf.clear();
        }
        if !seen_root {
            if !prolog_seen {
                return Err(ScenarioError::Empty { path: self.path });
            }
            return Err(
                self.xml_error("the file ends before its <net> element (truncated?)".to_owned())
            );
        }
        if depth != 0 {
            return Err(self.xml_error("the file ends inside an element (truncated?)".to_owned()));
        }
        Ok(self.net)
    }

    fn push_edge(&mut self, mut edge: Edge) {
        edge.lanes.sort_by_key(|l| l.index);
        self.net
            .edge_index
            .insert(edge.id.clone(), self.net.edges.len());
        self.net.edges.push(edge);
    }

    fn xml_error(&self, message: String) -> ScenarioError {
        ScenarioError::Xml {
            path: self.path.clone(),
            position: self.reader.buffer_position(),
            message,
        }
    }

    fn edge(&self, el: &BytesStart) -> Result<Edge, ScenarioError> {
        let a = Attrs::read(el, "edge", &self.path)?;
        let function = match a.get("function") {
            None | Some("normal") => EdgeFunction::Normal,
            Some("internal") => EdgeFunction::Internal,
            Some("crossing") => EdgeFunction::Crossing,
            Some("walkingarea") => EdgeFunction::WalkingArea,
            Some("connector") => EdgeFunction::Connector,
            Some(other) => {
                return Err(a.bad("function", format!("unknown edge function '{other}'")))
            }
        };
        Ok(Edge {
            id: a.required("id")?.to_owned(),
            from: a.get("from").map(str::to_owned),
            to: a.get("to").map(str::to_owned),
            function,
            lanes: Vec::new(),
        })
    }
}

fn lane(el: &BytesStart, path: &Path) -> Result<Lane, ScenarioError> {
    let a = Attrs::read(el, "lane", path)?;
    let shape = a.shape("shape")?;
    let length = match a.get("length") {
        Some(_) => a.number("length")?,
        None => polyline_length(&shape),
    };
    Ok(Lane {
        id: a.required("id")?.to_owned(),
        index: a.number("index")? as u32,
        speed: a.number("speed")?,
        length,
        // SUMO omits the width when it is the default 3.2 m.
        width: if a.get("width").is_some() {
            a.number("width")?
        } else {
            3.2
        },
        shape,
        allow: a.get("allow").map(str::to_owned),
        disallow: a.get("disallow").map(str::to_owned),
    })
}

fn junction(el: &BytesStart, path: &Path) -> Result<Junction, ScenarioError> {
    let a = Attrs::read(el, "junction", path)?;
    Ok(Junction {
        id: a.required("id")?.to_owned(),
        kind: a.get("type").unwrap_or("unknown").to_owned(),
        at: Point::new(a.number("x")?, a.number("y")?),
        shape: if a.get("shape").is_some() {
            a.shape("shape")?
        } else {
            Vec::new()
        },
    })
}

fn connection(el: &BytesStart, path: &Path) -> Result<Connection, ScenarioError> {
    let a = Attrs::read(el, "connection", path)?;
    Ok(Connection {
        from: a.required("from")?.to_owned(),
        to: a.required("to")?.to_owned(),
        from_lane: a.number("fromLane")? as u32,
        to_lane: a.number("toLane")? as u32,
        via: a.get("via").map(str::to_owned),
        dir: a.get("dir").unwrap_or("s").to_owned(),
    })
}

/// An element's attributes, unescaped, with the element's id kept for error messages.
struct Attrs<'p> {
    element: &'static str,
    path: &'p Path,
    values: Vec<(String, String)>,
}

impl<'p> Attrs<'p> {
    fn read(el: &BytesStart, element: &'static str, path: &'p Path) -> Result<Self, ScenarioError> {
        let mut values = Vec::new();
        for attr in el.attributes() {
            let attr = attr.map_err(|e| ScenarioError::Xml {
                path: path.to_owned(),
                position: 0,
                message: format!("bad attribute in <{element}>: {e}"),
            })?;
            let value = attr.unescape_value().map_err(|e| ScenarioError::Xml {
                path: path.to_owned(),
                position: 0,
                message: format!("bad attribute value in <{element}>: {e}"),
            })?;
            values.push((
                String::from_utf8_lossy(attr.key.as_ref()).into_owned(),
                value.into_owned(),
            ));
        }
        Ok(Attrs {
            element,
            path,
            values,
        })
    }

    fn get(&self, key: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn id(&self) -> String {
        self.get("id").map(str::to_owned).unwrap_or_else(|| {
            match (self.get("from"), self.get("to")) {
                (Some(f), Some(t)) => format!("{f}->{t}"),
                _ => "(no id)".to_owned(),
            }
        })
    }

    fn bad(&self, key: &str, problem: String) -> ScenarioError {
        ScenarioError::BadElement {
            path: self.path.to_owned(),
            element: self.element,
            id: self.id(),
            problem: format!("attribute '{key}': {problem}"),
        }
    }

    fn required(&self, key: &str) -> Result<&str, ScenarioError> {
        self.get(key)
            .ok_or_else(|| self.bad(key, "missing".to_owned()))
    }

    fn number(&self, key: &str) -> Result<f64, ScenarioError> {
        let raw = self.required(key)?;
        match raw.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.bad(key, format!("'{raw}' is not a finite number"))),
        }
    }

    fn shape(&self, key: &str) -> Result<Vec<Point>, ScenarioError> {
        let raw = self.required(key)?;
        raw.split_whitespace()
            .map(|pair| {
                let mut it = pair.split(',').map(|v| v.parse::<f64>());
                match (it.next(), it.next()) {
                    // A third value (z) is allowed and ignored.
                    (Some(Ok(x)), Some(Ok(y))) if x.is_finite() && y.is_finite() => {
                        Ok(Point::new(x, y))
                    }
                    _ => Err(self.bad(key, format!("'{pair}' is not an x,y point"))),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"<?xml version="1.0"?>
<net version="1.9">
    <location netOffset="0.00,0.00"/>
    <edge id=":j_0" function="internal">
        <lane id=":j_0_0" index="0" speed="10" length="2.00" shape="9,0 11,0"/>
    </edge>
    <edge id="a" from="x" to="j" priority="-1">
        <lane id="a_1" index="1" speed="13.9" length="10" width="3.50" shape="0,1.75 10,1.75" disallow="all"/>
        <lane id="a_0" index="0" speed="13.9" length="10" width="3.50" shape="0,-1.75 10,-1.75"/>
    </edge>
    <edge id="b" from="j" to="y">
        <lane id="b_0" index="0" speed="13.9" length="10" shape="10,0 20,0"/>
    </edge>
    <junction id="j" type="priority" x="10" y="0" shape="9,-3 11,-3 11,3 9,3"/>
    <connection from="a" to="b" fromLane="0" toLane="0" via=":j_0_0" dir="s" state="M"/>
    <connection from=":j_0" to="b" fromLane="0" toLane="0" dir="s" state="M"/>
</net>"#;

    fn parse(text: &str) -> Result<Network, ScenarioError> {
        Network::from_reader(text.as_bytes(), Path::new("t.net.xml"))
    }

    #[test]
    fn reads_edges_lanes_junctions_connections() {
        let net = parse(SMALL).unwrap();
        assert_eq!(net.edges.len(), 3);
        let a = net.edge("a").unwrap();
        assert_eq!(
            a.lanes.iter().map(|l| l.index).collect::<Vec<_>>(),
            vec![0, 1]
        );
        assert!(a.lanes[0].allows_cars() && !a.lanes[1].allows_cars());
        assert_eq!(net.lane("b_0").unwrap().width, 3.2);
        assert!(net.edge(":j_0").unwrap().is_internal());
        assert_eq!(net.normal_edges().count(), 2);
        assert_eq!(net.road_connections().count(), 1);
        assert_eq!(net.junctions[0].shape.len(), 4);
    }

    #[test]
    fn other_roots_and_broken_files_are_errors_naming_the_file() {
        let e = parse("<routes><vehicle id='v'/></routes>").unwrap_err();
        assert!(matches!(e, ScenarioError::NotANet { .. }), "{e}");
        assert!(e.to_string().contains("t.net.xml"));
        let e = parse(&SMALL[..SMALL.len() / 2]).unwrap_err();
        assert!(e.to_string().contains("t.net.xml"), "{e}");
        let e = parse(&SMALL.replace("length=\"10\"", "length=\"ten\"")).unwrap_err();
        assert!(
            e.to_string().contains("'ten' is not a finite number"),
            "{e}"
        );
        assert!(matches!(parse(""), Err(ScenarioError::Empty { .. })));
        assert!(matches!(parse(" \n "), Err(ScenarioError::Empty { .. })));
        // Text that is not XML is called that, not "empty".
        let e = parse("hello world\nsecond line").unwrap_err();
        assert!(matches!(e, ScenarioError::NotXml { .. }), "{e}");
        assert!(e.to_string().contains("\"hello world\""), "{e}");
        // A prolog and nothing more: cut before the root.
        let e = parse("<?xml version=\"1.0\"?>\n<!-- netconvert -->\n").unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
    }
}
