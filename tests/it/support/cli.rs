//! Running the `catbench` binary (and other programs) from the root
//! package's integration tests. Included by `#[path]` where needed.
#![allow(dead_code)]

use std::process::{Command, Output};

/// The binary under test.
pub fn catbench() -> Command {
    Command::new(env!("CARGO_BIN_EXE_catbench"))
}

/// Run to completion with `RERUN` removed (`RERUN=off` would silence the SDK).
pub fn run(cmd: &mut Command) -> Output {
    cmd.env_remove("RERUN").output().expect("the process runs")
}

/// Output bytes as text, lossily.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}
