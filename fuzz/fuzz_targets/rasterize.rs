//! cargo-fuzz target: see handey_fuzz::rasterize_target.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| handey_fuzz::rasterize_target(data));
