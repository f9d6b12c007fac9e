//! What the lab benches share: the lab hour's bags, written by rosbags
//! (`benches/lab_bags.py`), made once under the target directory.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The hour's bags (`lab-bench-3600`; with `by_topic`, `lab_bags.py
/// --by-topic`'s, all of /cf1/pose's messages, then all of /cf2/pose's),
/// made by rosbags on first use (CATBENCH_PYTHON names a Python with it).
pub fn lab_bags(by_topic: bool) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| PathBuf::from("target"), PathBuf::from);
    let dir = target.join(if by_topic { "lab-bench-3600-by-topic" } else { "lab-bench-3600" });
    if dir.join("ref.csv").is_file() {
        return dir;
    }
    let py = std::env::var_os("CATBENCH_PYTHON").unwrap_or_else(|| "python3".into());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/lab_bags.py");
    let tmp = dir.with_extension("tmp");
    let _ = std::fs::remove_dir_all(&tmp);
    let mut cmd = Command::new(py);
    cmd.arg(script).arg(&tmp).arg("3600");
    if by_topic {
        cmd.arg("--by-topic");
    }
    assert!(cmd.status().expect("python runs").success(), "lab_bags.py failed");
    std::fs::rename(&tmp, &dir).expect("rename");
    dir
}
