//! The `tessera` binary's tests, one module per area, in one binary: they run the built
//! executable (`CARGO_BIN_EXE_tessera`) as a user would, and some render in-process to compare.

#[path = "../../../../tests/common/mod.rs"]
mod common;

use std::process::{Command, Output};
use std::sync::RwLock;

/// Held for writing while `install.rs`'s `cargo install` builds in the shared target folder,
/// which re-links `target/debug/tessera` (the `CARGO_BIN_EXE_tessera` every other test runs).
static BINARY: RwLock<()> = RwLock::new(());

/// `Command::output`, never while the binary is being re-linked.
trait OutputLocked {
    fn output_locked(&mut self) -> std::io::Result<Output>;
}

impl OutputLocked for Command {
    fn output_locked(&mut self) -> std::io::Result<Output> {
        let _shared = BINARY.read().unwrap_or_else(|p| p.into_inner());
        self.output()
    }
}

mod accuracy;
mod bad_inputs;
mod bake;
mod bake_reach;
mod cli;
mod determinism;
mod install;
