//! The fuzz targets' bodies, shared with `tests/fuzz_regressions.rs`: a crash a fuzzer finds
//! becomes a regression test by adding its input file to `tests/fuzz_regressions/<target>/`
//! (the test also runs every seed in `fuzz/seeds/`). Each function must return normally for
//! any input: a panic is a bug.
#![allow(dead_code)]

use std::path::Path;
use traco_sumo::fcd::parse::maybe_gunzip;
use traco_sumo::fcd::{FcdReader, SummaryBuilder, SummaryOptions};
use traco_sumo::scenario::generic;
use traco_sumo::scenario::{Network, Scenario, ScenarioKind, ScenarioSpec};
use traco_sumo::traci::codec::Reader;
use traco_sumo::traci::{vehicle, Batch, ContextSubscription, Domain, SubscriptionStore};

/// Fuzzes the FCD reader: any bytes, plain or gzip, read as an FCD trace must give
/// timesteps and then the end or one error, never a panic, a hang or unbounded memory;
/// the summary of whatever was read must not panic either.
pub fn fcd_reader(data: &[u8]) {
    let Ok(input) = maybe_gunzip(std::io::Cursor::new(data.to_vec())) else {
        return;
    };
    let mut reader = FcdReader::from_reader(input, "fuzz.fcd.xml");
    let mut summary = SummaryBuilder::new(SummaryOptions::default());
    let mut steps = 0u64;
    loop {
        match reader.next_timestep() {
            Ok(Some(step)) => {
                steps += 1;
                summary.observe(&step);
            }
            Ok(None) => break,
            Err(e) => {
                // Every message names the input; after an error the reader is finished.
                assert!(e.to_string().contains("fuzz.fcd.xml"), "{e}");
                assert!(matches!(reader.next_timestep(), Ok(None)));
                break;
            }
        }
    }
    assert_eq!(steps, reader.complete_timesteps());
    let _ = reader.header();
    let _ = summary.finish();
}

/// Fuzzes the SUMO network reader and what is built on it: any bytes read as a `.net.xml`
/// must give a network or an error naming the file, never a panic or a hang; a network that
/// reads must survive its queries and the derivation of a scenario (generic: spawn roads and
/// destinations from the fringe; and the toll plaza's built-in spec against it).
pub fn net_reader(data: &[u8]) {
    let path = Path::new("fuzz.net.xml");
    let net = match Network::from_reader(data, path) {
        Ok(net) => net,
        Err(e) => {
            assert!(e.to_string().contains("fuzz.net.xml"), "{e}");
            return;
        }
    };
    let _ = net.normal_edges().count();
    let _ = net.road_connections().count();
    let _ = net.bounds();
    for edge in &net.edges {
        let _ = net.edge(&edge.id);
        let _ = edge.length();
        for lane in &edge.lanes {
            let _ = net.lane(&lane.id);
        }
    }
    if let Ok(scenario) = Scenario::from_spec(&generic::default_spec(), net.clone()) {
        let _ = scenario.routes().count();
        let _ = scenario.slot_count();
    }
    if let Some(spec) = ScenarioSpec::builtin(ScenarioKind::Tollgate) {
        if let Ok(scenario) = Scenario::from_spec(&spec, net) {
            let _ = scenario.slot_count();
        }
    }
}

/// Fuzzes the TraCI reply decoder: any bytes, decoded as the reply to a batch that has a
/// getter, a subscription, a context subscription, getVersion and a step, must give a value
/// or an error, never a panic or a hang.
pub fn reply_decoder(data: &[u8]) {
    let _ = Reader::new(data).value();
    let _ = Reader::new(data).skip_value();

    let mut batch = Batch::new();
    let speed = batch.vehicle_speed("v0");
    batch.subscribe(Domain::Vehicle, "v0", &[0x40, 0x42]);
    batch.subscribe_context(&ContextSubscription::vehicles_around("v0", 50.0, &[0x40]));
    let version = batch.get_version();
    batch.simulation_step();
    let mut store = SubscriptionStore::new();
    // Frame the input so the fuzzer explores the body, not just the length check.
    let mut framed = ((data.len() + 4) as u32).to_be_bytes().to_vec();
    framed.extend_from_slice(data);
    for reply in [data, &framed[..]] {
        if let Ok(r) = batch.decode_reply(reply, &mut store) {
            let _ = r.get(speed);
            let _ = r.get(version);
            let _ = store.get(vehicle::POSITION, "v0");
            if let Some(ctx) = store.context(Domain::Vehicle, "v0") {
                let _ = ctx.object_ids().count();
            }
        }
    }
}
