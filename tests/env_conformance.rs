//! The parallel-API conformance check on real SUMO, for the four scenarios and a generic net;
//! in every run some agent finishes, so the checks on finishing agents run too.

use traco_sumo::env::api::ParallelEnv;
use traco_sumo::env::conformance::{check_parallel_env, ConformanceConfig};
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};

fn check(net: &str, num_agents: Option<usize>, expected_size: usize, max_steps: usize) {
    let mut config = SumoEnvConfig::for_net(net);
    config.num_agents = num_agents;
    let mut env = SumoEnv::new(config).unwrap();
    assert_eq!(env.observation_size(), expected_size);
    let report = check_parallel_env(
        &mut env,
        &ConformanceConfig {
            seed: 3,
            action_seed: 4,
            // Long enough for random actions to finish agents on every net (since cars
            // move sideways only while moving forwards, 60 steps finished none on the
            // bottleneck).
            max_steps,
        },
    )
    .unwrap_or_else(|e| panic!("{net}: {e}"));
    assert!(report.steps > 10, "{net}: {report:?}");
    assert!(
        report.agents_seen >= num_agents.unwrap_or(1),
        "{net}: {report:?}"
    );
    // The finish checks (outcome agrees with terminated/truncated, the finished agent
    // leaves agents() and never comes back) ran: some agent finished in the random steps.
    assert!(
        report.terminated + report.truncated >= 1,
        "{net}: no agent finished in {} random steps: {report:?}",
        report.steps
    );
    eprintln!("{net}: {report:?}");
}

#[test]
fn tollgate_conforms() {
    check("sumo_nets/tollgate.net.xml", None, 156, 200);
}

#[test]
fn bottleneck_conforms() {
    check("sumo_nets/bottleneck.net.xml", None, 96, 200);
}

#[test]
fn intersection_conforms() {
    check("sumo_nets/intersection.net.xml", None, 91, 200);
}

#[test]
fn parking_conforms() {
    check("sumo_nets/parking.net.xml", None, 91, 200);
}

#[test]
fn generic_grid_conforms() {
    let dir = tempfile::tempdir().unwrap();
    let net = dir.path().join("grid.net.xml");
    let status = std::process::Command::new("netgenerate")
        .args([
            "--grid",
            "--grid.number",
            "3",
            "--grid.length",
            "80",
            "--grid.attach-length",
            "60",
            "-L",
            "2",
        ])
        .args([
            "--default.lanewidth",
            "3.5",
            "--no-turnarounds",
            "true",
            "-o",
        ])
        .arg(&net)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    // Six cars on a grid of 80 m blocks under random actions: with SUMO 1.28 none of them
    // had left the road or arrived after 200 steps (seed 3), with 1.15 some had.
    check(net.to_str().unwrap(), Some(6), 91, 1000);
}
