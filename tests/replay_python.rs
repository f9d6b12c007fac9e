//! `catbench replay` against real Python clients: a bag written by rosbags
//! (not by us) replays with topic flags and a CSV reference, and evo's APE on
//! the `--mcap` output gives the same position-norm statistics as `--json`.
//!
//! Python comes from `CATBENCH_PYTHON` (scripts/test sets it, with the venv's
//! bin first on PATH for `evo_ape`). Unset: skipped with a note, unless `CI`
//! is set, then the test fails.

#[path = "support/python.rs"]
mod python_support;
#[path = "support/cli.rs"]
mod cli_support;
use cli_support::{run, text};
use python_support::python;
use std::path::{Path, PathBuf};
use std::process::Command;

use replay::synthetic::{write_log, SyntheticFlight};

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python").join(name)
}

#[test]
fn a_rosbags_written_bag_replays_with_topic_flags_and_a_csv_reference() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = run(Command::new(&py).arg(script("replay_rosbags_write.py")).arg(dir.path()));
    assert!(out.status.success(), "{}{}", text(&out.stdout), text(&out.stderr));
    let written: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let stats = dir.path().join("stats.json");
    let out = run(Command::new(env!("CARGO_BIN_EXE_catbench"))
        .arg("replay")
        .arg(dir.path().join("bag"))
        .args(["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose", "--cable-length", "2", "--cable-mass", "0.01", "-q"])
        .arg("--reference")
        .arg(dir.path().join("ref.csv"))
        .arg("--json")
        .arg(&stats));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    // Every A pose is a sample except the NaN one and the first (B starts 4 ms later).
    let a = written["a_poses"].as_u64().unwrap();
    assert_eq!(j["samples"].as_u64().unwrap(), a - 2);
    assert_eq!(j["dropped"], 2);
    assert_eq!(j["skipped"]["non_finite_pose_a"], 1);
    assert_eq!(j["skipped"]["no_bracketing_b"], 1);
    // The bag flies the CSV exactly (the script solved the catenary on its own).
    for axis in ["x", "y", "z", "psi", "s"] {
        let max = j["errors"][axis]["max_abs"].as_f64().unwrap();
        assert!(max < 1e-9, "{axis}: max |e| = {max}");
    }
}

#[test]
fn evo_ape_on_the_mcap_output_matches_our_position_norm_statistics() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let mut flight = SyntheticFlight::flower(20.0);
    // Centimetre noise, so the statistics are far from zero and distinct.
    flight.noise_m = 0.01;
    write_log(&log, &flight).unwrap();
    let out_mcap = dir.path().join("replayed.mcap");
    let stats = dir.path().join("stats.json");
    let out = run(Command::new(env!("CARGO_BIN_EXE_catbench"))
        .arg("replay")
        .arg(&log)
        .arg("--mcap")
        .arg(&out_mcap)
        .arg("--json")
        .arg(&stats)
        .arg("-q"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = run(Command::new(&py).arg(script("replay_evo.py")).arg(&out_mcap).arg(&stats).arg(dir.path()));
    let stdout = text(&out.stdout);
    assert!(out.status.success() && stdout.contains("EVO_MATCH"), "{stdout}{}", text(&out.stderr));
}
