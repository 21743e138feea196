//! cargo fuzz target: `simplify_and_bake` (see ../targets.rs).
#![no_main]

#[path = "../targets.rs"]
mod targets;

libfuzzer_sys::fuzz_target!(|data: &[u8]| targets::simplify_and_bake(data));
