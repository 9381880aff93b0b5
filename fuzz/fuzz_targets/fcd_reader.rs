//! Fuzzes the FCD reader: any bytes, plain or gzip, read as an FCD trace must give
//! timesteps and then the end or one error, never a panic, a hang or unbounded memory;
//! the summary of whatever was read must not panic either.
#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::fcd_reader(data));
