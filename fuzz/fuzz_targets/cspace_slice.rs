//! cargo-fuzz target: see handey_fuzz::cspace_slice.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| handey_fuzz::cspace_slice(data));
