//! Drivability with real SUMO: every scenario network loads with the sub-lane options of
//! its .sumocfg, and SUMO-driven vehicles (default driver model) on every spawn road ->
//! destination route arrive, with no teleport and no collision, in an uncongested run.
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use traco_sumo::scenario::{Scenario, ScenarioKind};

fn nets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets")
}

/// The value of `attr` on the first `<element` in `xml`.
fn attr(xml: &str, element: &str, attr: &str) -> Option<String> {
    let start = xml.find(&format!("<{element} "))?;
    let tag = &xml[start..start + xml[start..].find('>')?];
    let key = format!(" {attr}=\"");
    let v = tag.find(&key)? + key.len();
    Some(tag[v..v + tag[v..].find('"')?].to_owned())
}

/// One vehicle per route, 12 s apart, then runs sumo with `cfg` (or just the net) and
/// checks arrivals, teleports and collisions.
fn drive_every_route(scenario: &Scenario, cfg: Option<&Path>) {
    let tmp = tempfile::tempdir().unwrap();
    let mut routes = String::from("<routes>\n");
    if cfg.is_none() {
        let v = &scenario.vehicle;
        routes += &format!(
            "  <vType id=\"{}\" length=\"{}\" width=\"{}\" maxSpeed=\"{}\" speedDev=\"0\"/>\n",
            v.id, v.length, v.width, v.max_speed
        );
    }
    let mut count = 0;
    for (road, dest) in scenario.routes() {
        routes += &format!(
            "  <vehicle id=\"v{count}_{}_{}\" type=\"{}\" depart=\"{}\" departLane=\"best\" departSpeed=\"0\">\n    <route edges=\"{}\"/>\n  </vehicle>\n",
            road.edge,
            dest.edge,
            scenario.vehicle.id,
            count * 12,
            dest.route.edges.join(" ")
        );
        count += 1;
    }
    routes += "</routes>\n";
    assert!(count > 0, "no routes");
    let rou = tmp.path().join("all.rou.xml");
    std::fs::write(&rou, routes).unwrap();
    let (trip, stats, coll) = (
        tmp.path().join("trip.xml"),
        tmp.path().join("stats.xml"),
        tmp.path().join("coll.xml"),
    );
    let mut cmd = Command::new(common::sumo_binary());
    match cfg {
        Some(cfg) => cmd.arg("-c").arg(cfg),
        None => cmd
            .arg("-n")
            .arg(&scenario.network.path)
            .args(["--step-length", "0.1", "--lateral-resolution", "0.875"])
            .args([
                "--collision.check-junctions",
                "true",
                "--collision.action",
                "warn",
            ])
            .args(["--collision.mingap-factor", "0", "--time-to-teleport", "-1"]),
    };
    let out = cmd
        .arg("-r")
        .arg(&rou)
        .arg("--tripinfo-output")
        .arg(&trip)
        .arg("--statistic-output")
        .arg(&stats)
        .arg("--collision-output")
        .arg(&coll)
        .args([
            "-X",
            "never",
            "--no-step-log",
            "true",
            "--duration-log.disable",
            "true",
        ])
        .output()
        .expect("sumo is installed (tools/setup.sh)");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "sumo failed on {}: {stderr}",
        scenario.kind.name()
    );
    let stats = std::fs::read_to_string(&stats).unwrap();
    let trips = std::fs::read_to_string(&trip).unwrap();
    let arrived = trips.matches("<tripinfo ").count();
    let name = scenario.kind.name();
    assert_eq!(
        attr(&stats, "vehicles", "inserted").as_deref(),
        Some(count.to_string().as_str()),
        "{name}: {stats}"
    );
    assert_eq!(
        arrived, count,
        "{name}: only {arrived} of {count} vehicles arrived; {stderr}"
    );
    assert_eq!(
        attr(&stats, "teleports", "total").as_deref(),
        Some("0"),
        "{name}: {stats}"
    );
    assert_eq!(
        attr(&stats, "safety", "collisions").as_deref(),
        Some("0"),
        "{name}: {stats}"
    );
    let coll = std::fs::read_to_string(&coll).unwrap();
    assert!(!coll.contains("<collision "), "{name}: {coll}");
    assert!(!stderr.contains("collision"), "{name}: {stderr}");
}

fn generated(kind: ScenarioKind) -> Scenario {
    let s = Scenario::load(&nets().join(format!("{}.net.xml", kind.name())), None).unwrap();
    assert_eq!(s.kind, kind);
    s
}

#[test]
fn bottleneck_routes_are_driven_to_the_end() {
    let s = generated(ScenarioKind::Bottleneck);
    drive_every_route(&s, Some(&nets().join("bottleneck.sumocfg")));
}

#[test]
fn tollgate_routes_are_driven_through_the_open_booths() {
    let s = generated(ScenarioKind::Tollgate);
    drive_every_route(&s, Some(&nets().join("tollgate.sumocfg")));
}

#[test]
fn parking_routes_into_and_out_of_every_space_are_driven() {
    let s = generated(ScenarioKind::Parking);
    assert_eq!(s.routes().count(), 3 * 8 + 8 * 3);
    drive_every_route(&s, Some(&nets().join("parking.sumocfg")));
}

#[test]
fn intersection_routes_including_u_turns_are_driven() {
    let s = generated(ScenarioKind::Intersection);
    assert_eq!(s.routes().count(), 16);
    drive_every_route(&s, Some(&nets().join("intersection.sumocfg")));
}

#[test]
fn a_generic_grid_net_gets_fringe_spawns_and_drivable_routes() {
    let tmp = tempfile::tempdir().unwrap();
    let net = tmp.path().join("grid.net.xml");
    let ok = Command::new("netgenerate")
        .args([
            "--grid",
            "--grid.number",
            "3",
            "--grid.length",
            "60",
            "--grid.attach-length",
            "40",
        ])
        .args(["--default.lanenumber", "1", "-X", "never", "-o"])
        .arg(&net)
        .status()
        .unwrap()
        .success();
    assert!(ok);
    let s = Scenario::load(&net, None).unwrap();
    assert_eq!(s.kind, ScenarioKind::Generic);
    // 3x3 grid with attached stubs: 12 stubs lead in, and each reaches all 12 out-stubs
    // (its own way back out included, through netgenerate's turnarounds).
    assert_eq!(s.spawn_roads.len(), 12);
    let counts: Vec<usize> = s.spawn_roads.iter().map(|r| r.destinations.len()).collect();
    assert_eq!(counts, vec![12; 12]);
    assert_eq!(s.agents, 10);
    drive_every_route(&s, None);
}
