//! Runs netconvert with pinned options, so a network depends only on its plain XML and
//! the netconvert version (which SUMO records in the file's header).

use std::path::{Path, PathBuf};
use std::process::Command;

use super::error::ScenarioError;
use super::plain_xml::{shape_attr, PlainConnection, PlainFiles};

/// The options every generated network is built with. They are written into each
/// network's header by netconvert, so a change here shows up in the reviewed diff.
pub const PINNED_OPTIONS: &[(&str, &str)] = &[
    // Keep our coordinates: the scenario metadata and pictures use them as written.
    ("--offset.disable-normalization", "true"),
    // Every connection, U-turns included, is listed explicitly in the .con.xml.
    ("--no-turnarounds", "true"),
    ("--default.lanewidth", "3.50"),
    ("--junctions.corner-detail", "5"),
    ("--junctions.limit-turn-speed", "5.5"),
    ("--precision", "2"),
    // No schema lookups over the network (SUMO_HOME may be unset).
    ("--xml-validation", "never"),
];

/// The netconvert binary: `$NETCONVERT`, else `$SUMO_HOME/bin/netconvert`, else the
/// one on `PATH`.
pub fn netconvert_binary() -> PathBuf {
    if let Some(p) = std::env::var_os("NETCONVERT") {
        return PathBuf::from(p);
    }
    if let Some(home) = std::env::var_os("SUMO_HOME") {
        let p = Path::new(&home).join("bin").join("netconvert");
        if p.is_file() {
            return p;
        }
    }
    PathBuf::from("netconvert")
}

/// Builds `dir/<output>` from the plain files in `dir`. netconvert runs with `dir` as its
/// working directory and relative file names, so the input paths it writes into the
/// header are the same from any checkout; the time stamp is removed afterwards.
pub fn build(
    dir: &Path,
    files: &PlainFiles,
    connections: &[PlainConnection],
    output: &str,
) -> Result<(), ScenarioError> {
    let bin = netconvert_binary();
    let mut cmd = Command::new(&bin);
    cmd.current_dir(dir)
        .arg("--node-files")
        .arg(&files.nodes)
        .arg("--edge-files")
        .arg(&files.edges)
        .arg("--connection-files")
        .arg(&files.connections)
        .arg("--output-file")
        .arg(output);
    for (opt, value) in PINNED_OPTIONS {
        cmd.arg(opt).arg(value);
    }
    let out = cmd.output().map_err(|e| ScenarioError::Tool {
        tool: bin.display().to_string(),
        message: format!("cannot start it ({e}); install SUMO (tools/setup.sh) or set NETCONVERT"),
    })?;
    if !out.status.success() {
        return Err(ScenarioError::Tool {
            tool: bin.display().to_string(),
            message: format!(
                "exit {} building {output}: {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            ),
        });
    }
    let path = dir.join(output);
    let text = std::fs::read_to_string(&path).map_err(|e| ScenarioError::io(&path, e))?;
    let text = reshape_internal_lanes(&strip_timestamp(&text), connections, &path)?;
    std::fs::write(&path, text).map_err(|e| ScenarioError::io(&path, e))
}

/// Lateral acceleration netconvert's `--junctions.limit-turn-speed` allows in a turn, m/s².
const TURN_LATERAL_ACCELERATION: f64 = 5.5;

/// Puts the custom internal-lane shapes of `connections` into a network netconvert wrote
/// (`text`): each such connection's `via` lane gets the shape, its length, and the turn speed
/// netconvert would give its tightest bend (`TURN_LATERAL_ACCELERATION`).
pub fn reshape_internal_lanes(
    text: &str,
    connections: &[PlainConnection],
    path: &Path,
) -> Result<String, ScenarioError> {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for c in connections {
        let Some(shape) = &c.internal_shape else {
            continue;
        };
        let attrs = [
            ("from", c.from.clone()),
            ("to", c.to.clone()),
            ("fromLane", c.from_lane.to_string()),
            ("toLane", c.to_lane.to_string()),
        ];
        let missing = || ScenarioError::Config {
            path: path.to_owned(),
            message: format!(
                "netconvert wrote no internal lane for the connection {}_{} -> {}_{}",
                c.from, c.from_lane, c.to, c.to_lane
            ),
        };
        let via = lines
            .iter()
            .filter(|l| l.trim_start().starts_with("<connection "))
            .find(|l| {
                attrs
                    .iter()
                    .all(|(k, v)| attribute(l, k) == Some(v.as_str()))
            })
            .and_then(|l| attribute(l, "via"))
            .map(str::to_owned)
            .ok_or_else(missing)?;
        let lane = lines
            .iter_mut()
            .find(|l| {
                l.trim_start().starts_with("<lane ") && attribute(l, "id") == Some(via.as_str())
            })
            .ok_or_else(missing)?;
        let length: f64 = shape.windows(2).map(|w| w[0].distance(w[1])).sum();
        let speed = (TURN_LATERAL_ACCELERATION * min_turn_radius(shape)).sqrt();
        for (key, value) in [
            ("length", super::plain_xml::num(length)),
            ("speed", super::plain_xml::num(speed)),
            ("shape", shape_attr(shape)),
        ] {
            *lane = set_attribute(lane, key, &value).ok_or_else(missing)?;
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    Ok(out)
}

/// The value of `key="..."` in one XML tag line.
fn attribute<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!(" {key}=\"");
    let start = line.find(&pat)? + pat.len();
    let len = line[start..].find('"')?;
    Some(&line[start..start + len])
}

/// `line` with the value of `key="..."` replaced.
fn set_attribute(line: &str, key: &str, value: &str) -> Option<String> {
    let pat = format!(" {key}=\"");
    let start = line.find(&pat)? + pat.len();
    let len = line[start..].find('"')?;
    Some(format!("{}{value}{}", &line[..start], &line[start + len..]))
}

/// The smallest radius of the circles through three consecutive points of `shape`.
fn min_turn_radius(shape: &[super::geometry::Point]) -> f64 {
    shape
        .windows(3)
        .filter_map(|w| {
            let (a, b, c) = (
                w[0].distance(w[1]),
                w[1].distance(w[2]),
                w[0].distance(w[2]),
            );
            let cross =
                (w[1].x - w[0].x) * (w[2].y - w[0].y) - (w[1].y - w[0].y) * (w[2].x - w[0].x);
            (cross.abs() > 1e-9).then(|| a * b * c / (2.0 * cross.abs()))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Removes the "generated on `<date> <time>`" stamp from the header comment and keeps the
/// rest, including the netconvert version.
pub fn strip_timestamp(text: &str) -> String {
    const MARK: &str = "<!-- generated on ";
    if let Some(start) = text.find(MARK) {
        if let Some(by) = text[start..].find(" by ") {
            let mut out = String::with_capacity(text.len());
            out.push_str(&text[..start]);
            out.push_str("<!-- generated");
            out.push_str(&text[start + by..]);
            return out;
        }
    }
    text.to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamp_goes_version_stays() {
        let t = "<?xml?>\n<!-- generated on 2026-12-14 03:03:34 by Eclipse SUMO netconvert Version 1.15.0\n";
        assert_eq!(
            strip_timestamp(t),
            "<?xml?>\n<!-- generated by Eclipse SUMO netconvert Version 1.15.0\n"
        );
        assert_eq!(strip_timestamp("<net/>"), "<net/>");
    }
}
