//! Fuzzes the TraCI reply decoder: any bytes, decoded as the reply to a batch that has a
//! getter, a subscription, a context subscription, getVersion and a step, must give a value
//! or an error, never a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use traco_sumo::traci::codec::Reader;
use traco_sumo::traci::{vehicle, Batch, ContextSubscription, Domain, SubscriptionStore};

fuzz_target!(|data: &[u8]| {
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
});
