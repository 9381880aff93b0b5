//! The files beside each generated network: a `.sumocfg` that opens it with the
//! simulation options the environment uses, and an additional file with the agents'
//! vehicle type and polygons for the special zones (so sumo-gui shows booths, the toll
//! block and parking spaces).

use std::path::Path;

use super::error::ScenarioError;
use super::geometry::OrientedRect;
use super::plain_xml::{shape_attr, write_xml};
use super::Scenario;

/// Lateral resolution: a quarter of the 3.5 m lane, so each lane has exactly 4 sub-lanes.
pub const LATERAL_RESOLUTION: &str = "0.875";

/// The agents' vType caps on lateral speed (m/s) and acceleration (m/s^2): far above any
/// sensible `max_lateral_speed`, so the env's own bound is the one that acts.
pub const LATERAL_SPEED_CAP: &str = "10";
pub const LATERAL_ACCEL_CAP: &str = "100";

/// The simulation options every scenario runs with, in `.sumocfg` order:
/// `(section, option, value)`.
pub const SIM_OPTIONS: &[(&str, &str, &str)] = &[
    ("time", "step-length", "0.1"),
    ("processing", "lateral-resolution", LATERAL_RESOLUTION),
    ("processing", "collision.check-junctions", "true"),
    // "warn" reports collisions over TraCI and leaves both cars in place; "none" would
    // not report them at all.
    ("processing", "collision.action", "warn"),
    // Physical overlap only; the default counts a gap below minGap as a collision.
    ("processing", "collision.mingap-factor", "0"),
    ("processing", "time-to-teleport", "-1"),
    ("processing", "default.speeddev", "0"),
];

/// Writes `<dir>/<name>.sumocfg` referencing `<name>.net.xml` and `<name>.add.xml` by
/// relative name, so the folder can move.
pub fn write_sumocfg(dir: &Path, name: &str) -> Result<(), ScenarioError> {
    let net = format!("{name}.net.xml");
    let add = format!("{name}.add.xml");
    write_xml(&dir.join(format!("{name}.sumocfg")), |w| {
        w.create_element("configuration").write_inner_content(|w| {
            w.create_element("input").write_inner_content(|w| {
                w.create_element("net-file")
                    .with_attribute(("value", net.as_str()))
                    .write_empty()?;
                w.create_element("additional-files")
                    .with_attribute(("value", add.as_str()))
                    .write_empty()?;
                Ok(())
            })?;
            for section in ["time", "processing"] {
                w.create_element(section).write_inner_content(|w| {
                    for (_, opt, value) in SIM_OPTIONS.iter().filter(|(s, _, _)| *s == section) {
                        w.create_element(*opt)
                            .with_attribute(("value", *value))
                            .write_empty()?;
                    }
                    Ok(())
                })?;
            }
            Ok(())
        })?;
        Ok(())
    })
}

fn rect_shape(r: &OrientedRect) -> String {
    let c = r.corners();
    shape_attr(&[c[0], c[1], c[2], c[3], c[0]])
}

/// Writes `<dir>/<name>.add.xml`: the agents' vType and the zone polygons.
pub fn write_additional(dir: &Path, name: &str, scenario: &Scenario) -> Result<(), ScenarioError> {
    let v = &scenario.vehicle;
    write_xml(&dir.join(format!("{name}.add.xml")), |w| {
        w.create_element("additional").write_inner_content(|w| {
            w.create_element("vType")
                .with_attribute(("id", v.id.as_str()))
                .with_attribute(("length", v.length.to_string().as_str()))
                .with_attribute(("width", v.width.to_string().as_str()))
                .with_attribute(("maxSpeed", v.max_speed.to_string().as_str()))
                .with_attribute(("speedDev", "0"))
                // SUMO must not limit the agents' sideways motion: the env's action already
                // bounds it (max lateral speed x step per changeSublane). With SUMO's
                // defaults (lcAccelLat 1 m/s^2) a 0.1 m sub-lane change per 0.1 s step
                // moved the car only 0.04 m (0.4 m/s instead of 1 m/s).
                .with_attribute(("maxSpeedLat", LATERAL_SPEED_CAP))
                .with_attribute(("lcAccelLat", LATERAL_ACCEL_CAP))
                .write_empty()?;
            let mut poly =
                |id: &str, kind: &str, color: &str, fill: bool, layer: &str, r: &OrientedRect| {
                    let mut el = w
                        .create_element("poly")
                        .with_attribute(("id", id))
                        .with_attribute(("type", kind))
                        .with_attribute(("color", color))
                        .with_attribute(("fill", if fill { "1" } else { "0" }))
                        .with_attribute(("layer", layer));
                    if !fill {
                        el = el.with_attribute(("lineWidth", "0.20"));
                    }
                    el.with_attribute(("shape", rect_shape(r).as_str()))
                        .write_empty()
                        .map(|_| ())
                };
            if let Some(toll) = &scenario.toll {
                for (edge, area) in toll.edges.iter().zip(&toll.areas) {
                    poly(
                        &format!("toll_block_{edge}"),
                        "toll_block",
                        "255,200,0",
                        false,
                        "1",
                        area,
                    )?;
                }
            }
            for o in &scenario.obstacles {
                poly(&o.id, "booth", "200,30,30", true, "2", &o.rect)?;
            }
            for p in &scenario.parking_spaces {
                poly(
                    &format!("space_{}", p.id),
                    "parking_space",
                    "255,255,255",
                    false,
                    "1",
                    &p.rect,
                )?;
            }
            Ok(())
        })?;
        Ok(())
    })
}
