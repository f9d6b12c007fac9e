//! The Python of the interop tests: the venv with the real clients (rerun-sdk,
//! mcap, mcap-ros2-support, rosbags, evo) that `scripts/test` makes and names
//! in `CATBENCH_PYTHON`. Unset: the test is skipped with a note, unless `CI`
//! is set — then it fails, so CI can never skip the real clients.
//!
//! Included by `#[path]` from every test crate that needs it.

use std::path::PathBuf;

/// The venv's interpreter, or `None` (with a note) outside CI.
pub fn python() -> Option<PathBuf> {
    match std::env::var_os("CATBENCH_PYTHON") {
        Some(p) => Some(PathBuf::from(p)),
        None if std::env::var_os("CI").is_some() => panic!(
            "CATBENCH_PYTHON is unset and CI is set: the real-client checks cannot be skipped"
        ),
        None => {
            eprintln!(
                "note: CATBENCH_PYTHON is unset: skipping the real-client checks (run ./scripts/test)"
            );
            None
        }
    }
}
