//! cargo-fuzz target: see handey_fuzz::plan_gripper_only.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| handey_fuzz::plan_gripper_only(data));
