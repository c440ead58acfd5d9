//! What the binary's tests share: running it.
// Each test crate uses a part of this module.
#![allow(dead_code)]

use std::process::{Command, Output};

/// The `aaslip` binary, to be given arguments.
pub fn aaslip() -> Command {
    Command::new(env!("CARGO_BIN_EXE_aaslip"))
}

/// Runs the binary with `args` to completion.
pub fn run(args: &[&str]) -> Output {
    aaslip().args(args).output().expect("the binary runs")
}

/// A run's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
