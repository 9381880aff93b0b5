//! A streaming reader for SUMO FCD traces (`sumo --fcd-output`), one [`Timestep`] at a
//! time, from any [`BufRead`] (plain XML, or gzip via [`FcdReader::open`]).
//!
//! Memory holds one timestep, never the whole file. The reader never panics on bad input:
//! broken XML, a wrong root, a missing `id` or `time`, a non-numeric coordinate and a file
//! cut short all become an [`FcdError`] naming the trace, the line and the byte.
//!
//! ```no_run
//! use traco_sumo::fcd::FcdReader;
//! let mut trace = FcdReader::open("out.fcd.xml".as_ref()).unwrap();
//! while let Some(step) = trace.next_timestep().unwrap() {
//!     for v in step.vehicles() {
//!         println!("{} {} {:?} {:?}", step.time, v.id, v.x, v.speed);
//!     }
//! }
//! ```

use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use quick_xml::errors::{Error as XmlError, SyntaxError};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use super::error::{FcdError, Location};

/// What an FCD record describes: SUMO writes `<vehicle>`, `<person>` and `<container>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectKind {
    Vehicle,
    Person,
    Container,
}

impl ObjectKind {
    fn from_tag(tag: &[u8]) -> Option<ObjectKind> {
        match tag {
            b"vehicle" => Some(ObjectKind::Vehicle),
            b"person" => Some(ObjectKind::Person),
            b"container" => Some(ObjectKind::Container),
            _ => None,
        }
    }

    /// The XML element name.
    pub fn tag(self) -> &'static str {
        match self {
            ObjectKind::Vehicle => "vehicle",
            ObjectKind::Person => "person",
            ObjectKind::Container => "container",
        }
    }
}

/// One record of one timestep. Only `id` is required; every other attribute depends on
/// SUMO's `--fcd-output.*` options and is `None` when the trace lacks it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FcdObject {
    pub kind: Option<ObjectKind>,
    pub id: String,
    /// Front-bumper centre, metres (or longitude with `--fcd-output.geo`).
    pub x: Option<f64>,
    /// Front-bumper centre, metres (or latitude with `--fcd-output.geo`).
    pub y: Option<f64>,
    pub z: Option<f64>,
    /// Navigational degrees (0 = north, clockwise).
    pub angle: Option<f64>,
    /// m/s.
    pub speed: Option<f64>,
    /// Position along the lane, metres from its start.
    pub pos: Option<f64>,
    pub lane: Option<String>,
    /// Persons and mesoscopic runs write an edge instead of a lane.
    pub edge: Option<String>,
    /// Lateral offset from the lane centre, metres (sub-lane model; ask for it explicitly).
    pub pos_lat: Option<f64>,
    /// m/s².
    pub acceleration: Option<f64>,
    /// m/s² (sub-lane model).
    pub acceleration_lat: Option<f64>,
    pub slope: Option<f64>,
    /// Distance driven since departure, metres.
    pub odometer: Option<f64>,
    /// Distance along the route (`--fcd-output.distance`), metres.
    pub distance: Option<f64>,
    /// Bit set of signals (blinkers, brake light, ...).
    pub signals: Option<u32>,
    /// The vehicle type (`type` attribute).
    pub vtype: Option<String>,
}

impl FcdObject {
    /// The edge the object is on: its `edge` attribute, else its lane id without the
    /// trailing `_<index>` (`w_in_0` -> `w_in`, `:c_0_1` -> `:c_0`).
    pub fn edge_id(&self) -> Option<&str> {
        if let Some(e) = &self.edge {
            return Some(e);
        }
        let lane = self.lane.as_deref()?;
        match lane.rfind('_') {
            Some(i) if i > 0 && lane[i + 1..].bytes().all(|b| b.is_ascii_digit()) => {
                Some(&lane[..i])
            }
            _ => Some(lane),
        }
    }

    /// Whether it is a `<vehicle>` record.
    pub fn is_vehicle(&self) -> bool {
        self.kind == Some(ObjectKind::Vehicle)
    }
}

/// One `<timestep>` with all its records, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Timestep {
    /// Simulation time, seconds.
    pub time: f64,
    pub objects: Vec<FcdObject>,
}

impl Timestep {
    /// The `<vehicle>` records only.
    pub fn vehicles(&self) -> impl Iterator<Item = &FcdObject> {
        self.objects.iter().filter(|o| o.is_vehicle())
    }
}

/// What the trace's header tells about the run (from the configuration comment SUMO
/// writes before `<fcd-export>`). Complete once the first timestep has been read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FcdHeader {
    /// The `net-file` option of the run that wrote the trace, as written there.
    pub net_file: Option<String>,
    /// SUMO's version line ("Eclipse SUMO sumo Version 1.15.0").
    pub generator: Option<String>,
}

/// Counts lines of the bytes the XML reader consumes, so errors can name a line.
struct LineCounter<R> {
    inner: R,
    offset: u64,
    lines: u64,
    /// Byte offsets of the latest newlines, to place an error that lies a little before
    /// the reader's position (quick-xml reports syntax errors at the markup's start).
    recent: VecDeque<u64>,
}

const RECENT_NEWLINES: usize = 256;

impl<R: BufRead> LineCounter<R> {
    fn new(inner: R) -> Self {
        LineCounter {
            inner,
            offset: 0,
            lines: 0,
            recent: VecDeque::with_capacity(RECENT_NEWLINES),
        }
    }

    /// The 1-based line of a byte offset at or before the current position.
    fn line_of(&self, byte: u64) -> u64 {
        let after = self
            .recent
            .iter()
            .rev()
            .take_while(|&&nl| nl >= byte)
            .count();
        self.lines.saturating_sub(after as u64) + 1
    }
}

impl<R: BufRead> Read for LineCounter<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(out.len());
        out[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl<R: BufRead> BufRead for LineCounter<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }

    fn consume(&mut self, amt: usize) {
        // The bytes being consumed are the head of the last `fill_buf`; asking again
        // returns the same slice without I/O because it is not empty.
        if amt > 0 {
            if let Ok(buf) = self.inner.fill_buf() {
                for (i, _) in buf[..amt.min(buf.len())]
                    .iter()
                    .enumerate()
                    .filter(|(_, &b)| b == b'\n')
                {
                    self.lines += 1;
                    if self.recent.len() == RECENT_NEWLINES {
                        self.recent.pop_front();
                    }
                    self.recent.push_back(self.offset + i as u64);
                }
            }
        }
        self.offset += amt as u64;
        self.inner.consume(amt);
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    BeforeRoot,
    InRoot,
    /// `</fcd-export>` seen, or an error was returned: nothing more to yield.
    Done,
}

/// Reads an FCD trace one timestep at a time. Also an [`Iterator`] of
/// `Result<Timestep, FcdError>` that ends after the first error.
pub struct FcdReader<R> {
    reader: Reader<LineCounter<R>>,
    path: PathBuf,
    buf: Vec<u8>,
    state: State,
    header: FcdHeader,
    complete_timesteps: u64,
    last_time: Option<f64>,
    /// Markup before the root (XML declaration, comments) was read.
    prolog_seen: bool,
}

impl FcdReader<Box<dyn BufRead>> {
    /// Opens a trace file; gzip (`.gz`, detected by its magic bytes, not its name) is
    /// decompressed on the fly.
    pub fn open(path: &Path) -> Result<Self, FcdError> {
        let file = File::open(path).map_err(|e| FcdError::io(path, e))?;
        let input = maybe_gunzip(BufReader::with_capacity(1 << 16, file))
            .map_err(|e| FcdError::io(path, e))?;
        Ok(FcdReader::from_reader(input, path))
    }
}

/// Wraps `input` in a gzip decoder when it starts with the gzip magic bytes.
pub fn maybe_gunzip<R: BufRead + 'static>(mut input: R) -> std::io::Result<Box<dyn BufRead>> {
    let head = input.fill_buf()?;
    if head.starts_with(&[0x1f, 0x8b]) {
        // Multi-member: SUMO and `cat a.gz b.gz` may both produce several members.
        let decoder = flate2::bufread::MultiGzDecoder::new(input);
        Ok(Box::new(BufReader::with_capacity(1 << 16, decoder)))
    } else {
        Ok(Box::new(input))
    }
}

impl<R: BufRead> FcdReader<R> {
    /// Reads a trace from any buffered reader; `path` only names it in errors.
    pub fn from_reader(input: R, path: impl Into<PathBuf>) -> Self {
        let mut reader = Reader::from_reader(LineCounter::new(input));
        reader.config_mut().trim_text(true);
        FcdReader {
            reader,
            path: path.into(),
            buf: Vec::with_capacity(1024),
            state: State::BeforeRoot,
            header: FcdHeader::default(),
            complete_timesteps: 0,
            last_time: None,
            prolog_seen: false,
        }
    }

    /// The name used in errors.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the header said about the run (complete after the first timestep).
    pub fn header(&self) -> &FcdHeader {
        &self.header
    }

    /// Bytes of XML read so far (uncompressed), for progress reports.
    pub fn bytes_read(&self) -> u64 {
        self.reader.buffer_position()
    }

    /// Timesteps read completely so far.
    pub fn complete_timesteps(&self) -> u64 {
        self.complete_timesteps
    }

    /// The next complete timestep; `Ok(None)` after `</fcd-export>`. A trace cut short
    /// gives every complete timestep and then [`FcdError::Truncated`]; the incomplete
    /// last timestep is dropped. After an error, `Ok(None)`.
    pub fn next_timestep(&mut self) -> Result<Option<Timestep>, FcdError> {
        if self.state == State::Done {
            return Ok(None);
        }
        let result = self.read_timestep();
        if result.is_err() {
            self.state = State::Done;
        }
        result
    }

    fn read_timestep(&mut self) -> Result<Option<Timestep>, FcdError> {
        // The event borrows the buffer, the handlers borrow `self`: keep them apart.
        let mut buf = std::mem::take(&mut self.buf);
        let result = self.read_timestep_into(&mut buf);
        self.buf = buf;
        result
    }

    fn read_timestep_into(&mut self, buf: &mut Vec<u8>) -> Result<Option<Timestep>, FcdError> {
        let mut open: Option<Timestep> = None;
        // Depth inside elements we do not interpret (skipped with their children).
        let mut skip_depth = 0usize;
        loop {
            buf.clear();
            let event = match self.reader.read_event_into(buf) {
                Ok(e) => e,
                Err(e) => return Err(self.read_error(e)),
            };
            let (el, empty) = match event {
                Event::Comment(text) if self.state == State::BeforeRoot => {
                    self.prolog_seen = true;
                    read_header_comment(&String::from_utf8_lossy(&text), &mut self.header);
                    continue;
                }
                Event::Decl(_) | Event::PI(_) | Event::DocType(_) | Event::Comment(_)
                    if self.state == State::BeforeRoot =>
                {
                    self.prolog_seen = true;
                    continue;
                }
                // Text outside any element is not XML (a CSV, a log, a README...).
                Event::Text(text) if self.state == State::BeforeRoot => {
                    return Err(FcdError::NotXml {
                        path: self.path.clone(),
                        start: excerpt(&text),
                    });
                }
                Event::Start(el) => (el, false),
                Event::Empty(el) => (el, true),
                Event::End(end) => {
                    if skip_depth > 0 {
                        skip_depth -= 1;
                    } else if end.name().as_ref() == b"timestep" {
                        if let Some(step) = open.take() {
                            return Ok(Some(self.finish_timestep(step)));
                        }
                    } else if end.name().as_ref() == b"fcd-export" {
                        self.state = State::Done;
                        return Ok(None);
                    }
                    continue;
                }
                Event::Eof => {
                    // A prolog (XML declaration, SUMO's header comment) and then nothing:
                    // the file was cut before the root, it is not empty.
                    if self.state == State::BeforeRoot && !self.prolog_seen {
                        return Err(FcdError::Empty {
                            path: self.path.clone(),
                        });
                    }
                    return Err(self.truncated(self.reader.buffer_position()));
                }
                _ => continue,
            };
            if self.state == State::BeforeRoot {
                if el.name().as_ref() != b"fcd-export" {
                    return Err(FcdError::NotFcd {
                        path: self.path.clone(),
                        found: String::from_utf8_lossy(el.name().as_ref()).into_owned(),
                    });
                }
                // `<fcd-export/>`: a run that wrote nothing; fine and complete.
                if empty {
                    self.state = State::Done;
                    return Ok(None);
                }
                self.state = State::InRoot;
                continue;
            }
            if let Some(step) = self.element(&el, empty, &mut open, &mut skip_depth)? {
                return Ok(Some(step));
            }
        }
    }

    /// Handles a start or empty element inside the root; returns a finished timestep
    /// when it was an empty `<timestep/>`.
    fn element(
        &mut self,
        el: &BytesStart,
        empty: bool,
        open: &mut Option<Timestep>,
        skip_depth: &mut usize,
    ) -> Result<Option<Timestep>, FcdError> {
        if *skip_depth > 0 {
            if !empty {
                *skip_depth += 1;
            }
            return Ok(None);
        }
        let name = el.name();
        match (open.as_mut(), name.as_ref()) {
            (None, b"timestep") => {
                let time = self.timestep_time(el)?;
                let step = Timestep {
                    time,
                    objects: Vec::new(),
                };
                if empty {
                    return Ok(Some(self.finish_timestep(step)));
                }
                *open = Some(step);
            }
            (Some(step), tag) if ObjectKind::from_tag(tag).is_some() => {
                let object = self.object(el, ObjectKind::from_tag(tag))?;
                step.objects.push(object);
                if !empty {
                    // e.g. a person's nested params: not interpreted.
                    *skip_depth += 1;
                }
            }
            _ => {
                if !empty {
                    *skip_depth += 1;
                }
            }
        }
        Ok(None)
    }

    fn finish_timestep(&mut self, step: Timestep) -> Timestep {
        self.complete_timesteps += 1;
        self.last_time = Some(step.time);
        step
    }

    fn here(&self, byte: u64) -> Location {
        Location {
            line: self.reader.get_ref().line_of(byte),
            byte,
        }
    }

    fn truncated(&self, byte: u64) -> FcdError {
        FcdError::Truncated {
            path: self.path.clone(),
            at: self.here(byte),
            complete_timesteps: self.complete_timesteps,
            last_time: self.last_time,
        }
    }

    /// An error of the XML reader, with a look at the input: `<!` as the last two bytes
    /// (a trace cut just inside its header comment) is the only cut that quick-xml reports
    /// as bad markup rather than as something unclosed.
    fn read_error(&mut self, e: XmlError) -> FcdError {
        if matches!(e, XmlError::Syntax(SyntaxError::InvalidBangMarkup)) && self.input_exhausted() {
            return self.truncated(self.reader.error_position());
        }
        self.xml_error(e)
    }

    /// Whether every input byte has been consumed (a gzip stream cut short counts as
    /// consumed: it can give no more).
    fn input_exhausted(&mut self) -> bool {
        match self.reader.get_mut().fill_buf() {
            Ok(rest) => rest.is_empty(),
            Err(e) => e.kind() == std::io::ErrorKind::UnexpectedEof,
        }
    }

    fn xml_error(&self, e: XmlError) -> FcdError {
        let byte = self.reader.error_position();
        match &e {
            // Every "unclosed" syntax error means the input ended inside markup.
            XmlError::Syntax(s) if !matches!(s, SyntaxError::InvalidBangMarkup) => {
                self.truncated(byte)
            }
            // A gzip stream cut short.
            XmlError::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                self.truncated(self.reader.buffer_position())
            }
            XmlError::Io(io) => FcdError::Io {
                path: self.path.clone(),
                error: std::io::Error::new(io.kind(), io.to_string()),
            },
            // Attributes are parsed after the event, which ends at the reader's position.
            XmlError::InvalidAttr(_) => FcdError::Xml {
                path: self.path.clone(),
                at: self.here(self.reader.buffer_position()),
                message: e.to_string(),
            },
            _ => FcdError::Xml {
                path: self.path.clone(),
                at: self.here(byte),
                message: e.to_string(),
            },
        }
    }

    fn attribute_error(
        &self,
        el: &BytesStart,
        id: Option<&str>,
        attribute: &'static str,
        problem: String,
    ) -> FcdError {
        let byte = self.reader.buffer_position();
        FcdError::Attribute {
            path: self.path.clone(),
            at: self.here(byte),
            element: ObjectKind::from_tag(el.name().as_ref())
                .map(ObjectKind::tag)
                .unwrap_or("timestep"),
            id: id.map(str::to_owned),
            attribute,
            problem,
        }
    }

    fn timestep_time(&self, el: &BytesStart) -> Result<f64, FcdError> {
        let mut time = None;
        for attr in el.attributes() {
            let attr = attr.map_err(|e| self.xml_error(XmlError::InvalidAttr(e)))?;
            if attr.key.as_ref() == b"time" {
                time = Some(self.number(el, None, "time", &attr.value)?);
            }
        }
        time.ok_or_else(|| self.attribute_error(el, None, "time", "is missing".into()))
    }

    fn object(&self, el: &BytesStart, kind: Option<ObjectKind>) -> Result<FcdObject, FcdError> {
        let mut o = FcdObject {
            kind,
            ..FcdObject::default()
        };
        let mut has_id = false;
        // Numbers are parsed after the id is known, so an error can name the vehicle.
        let mut numbers: Vec<(&'static str, std::borrow::Cow<[u8]>)> = Vec::new();
        for attr in el.attributes() {
            let attr = attr.map_err(|e| self.xml_error(XmlError::InvalidAttr(e)))?;
            let key: &'static str = match attr.key.as_ref() {
                b"id" => {
                    o.id = self.text(el, "id", &attr)?;
                    has_id = true;
                    continue;
                }
                b"lane" => {
                    o.lane = Some(self.text(el, "lane", &attr)?);
                    continue;
                }
                b"edge" => {
                    o.edge = Some(self.text(el, "edge", &attr)?);
                    continue;
                }
                b"type" => {
                    o.vtype = Some(self.text(el, "type", &attr)?);
                    continue;
                }
                b"x" => "x",
                b"y" => "y",
                b"z" => "z",
                b"angle" => "angle",
                b"speed" => "speed",
                b"pos" => "pos",
                b"posLat" => "posLat",
                b"acceleration" => "acceleration",
                b"accelerationLat" => "accelerationLat",
                b"slope" => "slope",
                b"odometer" => "odometer",
                b"distance" => "distance",
                b"signals" => "signals",
                _ => continue,
            };
            numbers.push((key, attr.value));
        }
        if !has_id {
            return Err(self.attribute_error(el, None, "id", "is missing".into()));
        }
        for (key, raw) in numbers {
            let id = Some(o.id.as_str());
            if key == "signals" {
                let text = std::str::from_utf8(&raw).unwrap_or("");
                let bits = text.trim().parse::<u32>().map_err(|_| {
                    self.attribute_error(
                        el,
                        id,
                        key,
                        format!("is '{}', not a bit set", String::from_utf8_lossy(&raw)),
                    )
                })?;
                o.signals = Some(bits);
                continue;
            }
            let v = Some(self.number(el, id, key, &raw)?);
            match key {
                "x" => o.x = v,
                "y" => o.y = v,
                "z" => o.z = v,
                "angle" => o.angle = v,
                "speed" => o.speed = v,
                "pos" => o.pos = v,
                "posLat" => o.pos_lat = v,
                "acceleration" => o.acceleration = v,
                "accelerationLat" => o.acceleration_lat = v,
                "slope" => o.slope = v,
                "odometer" => o.odometer = v,
                _ => o.distance = v,
            }
        }
        Ok(o)
    }

    fn text(
        &self,
        el: &BytesStart,
        key: &'static str,
        attr: &quick_xml::events::attributes::Attribute,
    ) -> Result<String, FcdError> {
        attr.unescape_value()
            .map(|v| v.into_owned())
            .map_err(|e| self.attribute_error(el, None, key, format!("cannot be read: {e}")))
    }

    fn number(
        &self,
        el: &BytesStart,
        id: Option<&str>,
        key: &'static str,
        raw: &[u8],
    ) -> Result<f64, FcdError> {
        let parsed = std::str::from_utf8(raw)
            .ok()
            .and_then(|s| s.trim().parse::<f64>().ok());
        match parsed {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(self.attribute_error(
                el,
                id,
                key,
                format!("is '{}', not a finite number", String::from_utf8_lossy(raw)),
            )),
        }
    }
}

impl<R: BufRead> Iterator for FcdReader<R> {
    type Item = Result<Timestep, FcdError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_timestep().transpose()
    }
}

/// The first characters of some text, for an error message.
fn excerpt(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let line = text.trim().lines().next().unwrap_or("");
    let mut out: String = line.chars().take(40).collect();
    if out.len() < line.len() {
        out.push_str("...");
    }
    out
}

/// Picks the run's facts out of SUMO's configuration comment.
fn read_header_comment(text: &str, header: &mut FcdHeader) {
    if header.net_file.is_none() {
        header.net_file = option_value(text, "net-file");
    }
    if header.generator.is_none() {
        if let Some(by) = text.find(" by ") {
            let line = text[by + 4..].lines().next().unwrap_or("").trim();
            if !line.is_empty() {
                header.generator = Some(line.to_owned());
            }
        }
    }
}

/// `<name value="..."/>` in a SUMO configuration dump.
fn option_value(text: &str, name: &str) -> Option<String> {
    let start = text.find(&format!("<{name} "))?;
    let rest = &text[start..];
    let value = rest.find("value=\"")? + 7;
    let end = rest[value..].find('"')?;
    Some(rest[value..value + end].to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRACE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- generated on 2026-12-14 03:24:05 by Eclipse SUMO sumo Version 1.15.0
<configuration>
    <input>
        <net-file value="/nets/a.net.xml"/>
    </input>
</configuration>
-->
<fcd-export>
    <timestep time="0.00">
        <vehicle id="v&amp;1" x="1.5" y="-2" angle="90" type="car" speed="3" pos="4" lane="w_in_0" posLat="0.4" signals="8" odometer="0"/>
        <person id="p" x="0" y="0" angle="0" speed="1" pos="2" edge="walk"/>
    </timestep>
    <timestep time="0.10"/>
    <timestep time="0.20">
        <vehicle id="v&amp;1" x="2" y="-2" speed="3"/>
    </timestep>
</fcd-export>
"#;

    fn read_all(text: &str) -> (Vec<Timestep>, Option<FcdError>) {
        let mut r = FcdReader::from_reader(text.as_bytes(), "t.xml");
        let mut steps = Vec::new();
        loop {
            match r.next_timestep() {
                Ok(Some(s)) => steps.push(s),
                Ok(None) => return (steps, None),
                Err(e) => return (steps, Some(e)),
            }
        }
    }

    #[test]
    fn reads_timesteps_objects_and_header() {
        let mut r = FcdReader::from_reader(TRACE.as_bytes(), "t.xml");
        let first = r.next_timestep().unwrap().unwrap();
        assert_eq!(r.header().net_file.as_deref(), Some("/nets/a.net.xml"));
        assert_eq!(
            r.header().generator.as_deref(),
            Some("Eclipse SUMO sumo Version 1.15.0")
        );
        assert_eq!(first.time, 0.0);
        assert_eq!(first.objects.len(), 2);
        let v = &first.objects[0];
        assert_eq!(v.id, "v&1");
        assert_eq!((v.x, v.y, v.pos_lat), (Some(1.5), Some(-2.0), Some(0.4)));
        assert_eq!(v.vtype.as_deref(), Some("car"));
        assert_eq!(v.signals, Some(8));
        assert_eq!(v.edge_id(), Some("w_in"));
        assert_eq!(v.acceleration, None);
        assert_eq!(first.objects[1].kind, Some(ObjectKind::Person));
        assert_eq!(first.objects[1].edge_id(), Some("walk"));
        assert_eq!(first.vehicles().count(), 1);
        let rest: Vec<_> = r.map(|s| s.unwrap()).collect();
        assert_eq!(rest.len(), 2);
        assert!(rest[0].objects.is_empty());
        assert_eq!(rest[1].time, 0.2);
    }

    #[test]
    fn internal_lane_ids_map_to_their_edge() {
        let o = FcdObject {
            lane: Some(":c_0_1".into()),
            ..FcdObject::default()
        };
        assert_eq!(o.edge_id(), Some(":c_0"));
        let odd = FcdObject {
            lane: Some("no_index_x".into()),
            ..FcdObject::default()
        };
        assert_eq!(odd.edge_id(), Some("no_index_x"));
    }

    #[test]
    fn a_cut_trace_yields_complete_timesteps_then_truncated() {
        let cut = &TRACE[..TRACE.find("<timestep time=\"0.20\">").unwrap() + 30];
        let (steps, err) = read_all(cut);
        assert_eq!(steps.len(), 2);
        match err {
            Some(FcdError::Truncated {
                complete_timesteps: 2,
                last_time: Some(t),
                ..
            }) => assert_eq!(t, 0.1),
            other => panic!("expected Truncated, got {other:?}"),
        }
    }

    #[test]
    fn bad_numbers_name_the_vehicle_attribute_and_line() {
        let bad = TRACE.replace("x=\"2\"", "x=\"two\"");
        let (steps, err) = read_all(&bad);
        assert_eq!(steps.len(), 2);
        let err = err.unwrap();
        let msg = err.to_string();
        assert!(
            msg.contains("'v&1'") && msg.contains("'x'") && msg.contains("two"),
            "{msg}"
        );
        match err {
            FcdError::Attribute { at, .. } => assert_eq!(at.line, 16, "{msg}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn wrong_root_empty_input_and_missing_id_are_errors() {
        assert!(matches!(
            read_all("<net></net>").1,
            Some(FcdError::NotFcd { .. })
        ));
        assert!(matches!(read_all("").1, Some(FcdError::Empty { .. })));
        assert!(matches!(read_all(" \n\t ").1, Some(FcdError::Empty { .. })));
        // Text that is not XML is called that, not "empty".
        match read_all("time,id,x\n0,v0,1.5\n").1 {
            Some(e @ FcdError::NotXml { .. }) => {
                assert!(e.to_string().contains("not XML"), "{e}");
                assert!(e.to_string().contains("time,id,x"), "{e}");
            }
            other => panic!("expected NotXml, got {other:?}"),
        }
        // A prolog and nothing more: cut before the root, not empty.
        let prolog = &TRACE[..TRACE.find("<fcd-export>").unwrap()];
        assert!(read_all(prolog).1.unwrap().is_truncated());
        assert!(matches!(
            read_all("<fcd-export><timestep time=\"1\"><vehicle x=\"1\"/></timestep></fcd-export>").1,
            Some(FcdError::Attribute { attribute, .. }) if attribute == "id"
        ));
        assert!(matches!(
            read_all("<fcd-export><timestep/></fcd-export>").1,
            Some(FcdError::Attribute { attribute, .. }) if attribute == "time"
        ));
        let (steps, err) = read_all("<fcd-export/>");
        assert!(steps.is_empty() && err.is_none());
    }

    #[test]
    fn mismatched_tags_are_xml_errors_with_a_line() {
        let bad = TRACE.replace("</timestep>\n</fcd-export>", "</timestamp>\n</fcd-export>");
        let err = read_all(&bad).1.unwrap();
        match err {
            FcdError::Xml { at, .. } => assert_eq!(at.line, 17),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn gzip_is_detected_by_magic_bytes() {
        use std::io::Write;
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(TRACE.as_bytes()).unwrap();
        let bytes = gz.finish().unwrap();
        let input = maybe_gunzip(std::io::Cursor::new(bytes.clone())).unwrap();
        let steps: Vec<_> = FcdReader::from_reader(input, "t.xml.gz")
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(steps.len(), 3);
        let cut = maybe_gunzip(std::io::Cursor::new(bytes[..bytes.len() / 2].to_vec())).unwrap();
        let last = FcdReader::from_reader(cut, "t.xml.gz").last().unwrap();
        assert!(last.unwrap_err().is_truncated());
    }
}
