//! Shared helpers for the TraCI integration tests: small generated nets in a tempdir.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;
use traco_sumo::traci::{LaunchOptions, TraciClient};

/// A temporary scenario: a straight 2-node grid (edges A0B0 and B0A0) plus a routes file.
pub struct Scenario {
    pub dir: tempfile::TempDir,
}

impl Scenario {
    /// A `length` m two-way road with `lanes` lanes per direction at 20 m/s, route "r0" =
    /// A0B0, vType "car" (speedDev 0 for determinism), and optional extra route-file lines.
    pub fn new(length: f64, lanes: u32, extra_routes: &str) -> Scenario {
        let dir = tempfile::tempdir().expect("tempdir");
        let net = dir.path().join("net.net.xml");
        let status = Command::new("netgenerate")
            .args(["--grid", "--grid.x-number", "2", "--grid.y-number", "1"])
            .args(["--grid.length", &length.to_string()])
            .args([
                "--default.lanenumber",
                &lanes.to_string(),
                "--default.speed",
                "20",
            ])
            .arg("-o")
            .arg(&net)
            .output()
            .expect("netgenerate runs");
        assert!(
            status.status.success(),
            "netgenerate: {}",
            String::from_utf8_lossy(&status.stderr)
        );
        let routes = format!(
            r#"<routes>
  <vType id="car" length="4.5" width="1.8" maxSpeed="20" accel="3" decel="5" speedDev="0" lcModel="SL2015" latAlignment="arbitrary" maxSpeedLat="1.5"/>
  <route id="r0" edges="A0B0"/>
{extra_routes}
</routes>
"#
        );
        std::fs::write(dir.path().join("routes.rou.xml"), routes).unwrap();
        Scenario { dir }
    }

    pub fn path(&self, name: &str) -> String {
        self.dir.path().join(name).display().to_string()
    }

    /// SUMO options for this scenario, with `extra` options appended.
    pub fn options(&self, extra: &[&str]) -> LaunchOptions {
        let mut args: Vec<String> = [
            "-n",
            &self.path("net.net.xml"),
            "-r",
            &self.path("routes.rou.xml"),
            "--step-length",
            "0.1",
            "--lateral-resolution",
            "0.8",
            "--no-step-log",
            "--no-warnings",
            "-X",
            "never",
            "--seed",
            "1",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        args.extend(extra.iter().map(|s| s.to_string()));
        LaunchOptions::new(args)
    }

    pub async fn launch(&self, extra: &[&str]) -> TraciClient {
        TraciClient::launch(&self.options(extra))
            .await
            .expect("SUMO launches")
    }
}

/// The SUMO under test: `$SUMO_BINARY`, else `sumo` on PATH (the launcher's own rule). CI
/// runs the SUMO-facing tests twice: with Debian's SUMO 1.15, then with 1.28 from PyPI.
pub fn sumo_binary() -> String {
    match std::env::var("SUMO_BINARY") {
        Ok(b) if !b.is_empty() => b,
        _ => "sumo".to_string(),
    }
}

/// The version of the SUMO under test, from `--version` ("Eclipse SUMO sumo Version
/// 1.15.0" in 1.15, "Eclipse SUMO sumo 1.28.0" in 1.28): `(1, 28, 0)`.
pub fn sumo_version() -> (u32, u32, u32) {
    let out = Command::new(sumo_binary())
        .arg("--version")
        .output()
        .expect("sumo --version runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let first = text.lines().next().unwrap_or("");
    let v = first
        .split_whitespace()
        .last()
        .unwrap_or_else(|| panic!("no version in {first:?}"));
    let n: Vec<u32> = v.split('.').map(|p| p.parse().unwrap()).collect();
    (n[0], n[1], *n.get(2).unwrap_or(&0))
}

/// The TraCI API version a SUMO release speaks (TRACI.md §5: 20 through 1.18, 21 from 1.19,
/// 22 by 1.24); `None` between 1.22 and 1.24, where the reference does not say.
pub fn expected_api_version((major, minor, _): (u32, u32, u32)) -> Option<i32> {
    match (major, minor) {
        (1, 0..=18) => Some(20),
        (1, 19..=22) => Some(21),
        (1, 23) => None,
        _ => Some(22),
    }
}

pub fn exists(p: &Path) -> bool {
    p.exists()
}
