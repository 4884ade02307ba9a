//! cargo-fuzz target: see handey_fuzz::urdf_from_str.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| handey_fuzz::urdf_from_str(data));
