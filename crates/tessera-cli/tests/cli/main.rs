//! The `tessera` binary's tests, one module per area, in one binary: they run the built
//! executable (`CARGO_BIN_EXE_tessera`) as a user would, and some render in-process to compare.

#[path = "../../../../tests/common/mod.rs"]
mod common;

mod accuracy;
mod bad_inputs;
mod bake;
mod bake_reach;
mod cli;
mod determinism;
mod hostile;
mod install;
mod run;
mod show;
mod toolkit;
mod xvfb;
