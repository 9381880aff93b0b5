//! Fuzzes the TraCI reply decoder: any bytes, decoded as the reply to a batch that has a
//! getter, a subscription, a context subscription, getVersion and a step, must give a value
//! or an error, never a panic or a hang.
#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::reply_decoder(data));
