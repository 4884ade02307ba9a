//! cargo-fuzz target: see handey_fuzz::table_file.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| handey_fuzz::table_file(data));
