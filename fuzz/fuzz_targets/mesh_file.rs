//! cargo-fuzz target: see handey_fuzz::mesh_file.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| handey_fuzz::mesh_file(data));
