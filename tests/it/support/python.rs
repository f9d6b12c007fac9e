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
        None if std::env::var_os("CI").is_some() => panic!("CATBENCH_PYTHON is unset and CI is set: the real-client checks cannot be skipped"),
        None => {
            eprintln!("note: CATBENCH_PYTHON is unset: skipping the real-client checks (run ./scripts/test)");
            None
        }
    }
}

/// Debian's python3 with the genuine ROS 1 `rosbag` library (`python3-rosbag`,
/// which `.ci/run` installs), from `CATBENCH_ROS1_PYTHON` or `/usr/bin/python3`.
/// Missing: skipped with a note, unless `CI` is set — then the test fails.
#[allow(dead_code)]
pub fn ros1_python() -> Option<PathBuf> {
    let py = std::env::var_os("CATBENCH_ROS1_PYTHON").map_or_else(|| PathBuf::from("/usr/bin/python3"), PathBuf::from);
    let ok = std::process::Command::new(&py).args(["-c", "import rosbag, geometry_msgs.msg, tf2_msgs.msg"]).output().is_ok_and(|o| o.status.success());
    match (ok, std::env::var_os("CI").is_some()) {
        (true, _) => Some(py),
        (false, true) => panic!("{}: cannot import the genuine ROS 1 rosbag (python3-rosbag) and CI is set", py.display()),
        (false, false) => {
            eprintln!("note: {} has no ROS 1 rosbag: skipping the genuine ROS 1 checks (apt-get install python3-rosbag)", py.display());
            None
        }
    }
}
