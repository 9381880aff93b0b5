//! Fuzzes the SUMO network reader and what is built on it: any bytes read as a `.net.xml`
//! must give a network or an error naming the file, never a panic or a hang; a network that
//! reads must survive its queries and the derivation of a scenario (generic: spawn roads and
//! destinations from the fringe; and the toll plaza's built-in spec against it).
#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::net_reader(data));
