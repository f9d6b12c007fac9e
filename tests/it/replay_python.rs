//! `catbench replay` against real Python clients: a bag written by rosbags
//! (not by us) replays with topic flags and a CSV reference, and evo's APE on
//! the `--mcap` output gives the same position-norm statistics as `--json`.
//!
//! Python comes from `CATBENCH_PYTHON` (scripts/test sets it, with the venv's
//! bin first on PATH for `evo_ape`). Unset: skipped with a note, unless `CI`
//! is set, then the test fails.

use crate::cli_support;
use crate::python_support;
use cli_support::{run, text};
use python_support::python;
use std::path::{Path, PathBuf};
use std::process::Command;

use testkit::log::{SyntheticFlight, write_log};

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
    let out = run(Command::new(env!("CARGO_BIN_EXE_catbench")).arg("replay").arg(&log).arg("--mcap").arg(&out_mcap).arg("--json").arg(&stats).arg("-q"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = run(Command::new(&py).arg(script("replay_evo.py")).arg(&out_mcap).arg(&stats).arg(dir.path()));
    let stdout = text(&out.stdout);
    assert!(out.status.success() && stdout.contains("EVO_MATCH"), "{stdout}{}", text(&out.stderr));
}

/// Replay `inputs` with the lab flight's flags and return the `--json` object.
fn replay_lab(dir: &Path, inputs: &[&str], flags: &[&str], t0: u64) -> serde_json::Value {
    let stats = dir.join(format!("stats-{}.json", inputs[0].replace('/', "_")));
    let out = run(Command::new(env!("CARGO_BIN_EXE_catbench"))
        .arg("replay")
        .args(inputs.iter().map(|i| dir.join(i)))
        .args(flags)
        .args(["--cable-length", "2", "--cable-mass", "0.05", "-q", "--t0", &t0.to_string()])
        .arg("--reference")
        .arg(dir.join("ref.csv"))
        .arg("--json")
        .arg(&stats));
    assert!(out.status.success(), "{inputs:?}: {}", text(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap()
}

/// Every number in `got` equals the one in `want` within 1e-9 relative.
fn assert_close(got: &serde_json::Value, want: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (got, want) {
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            assert!((g - w).abs() <= 1e-9 * w.abs().max(1e-12), "{at}: {g} vs {w}");
        }
        (Value::Object(g), Value::Object(w)) => {
            assert_eq!(g.keys().collect::<Vec<_>>(), w.keys().collect::<Vec<_>>(), "{at}");
            for (k, v) in w {
                assert_close(&g[k], v, &format!("{at}.{k}"));
            }
        }
        (g, w) => assert_eq!(g, w, "{at}"),
    }
}

/// One flight, written by rosbags, the genuine ROS 1 rosbag and as text,
/// replays from every container to the statistics of its MCAP copy.
#[test]
fn every_lab_container_replays_to_the_statistics_of_the_same_flight_in_mcap() {
    let Some(py) = python() else { return };
    let Some(ros1) = python_support::ros1_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = run(Command::new(&py).arg(script("lab_write.py")).arg(d).arg("20"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let written: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let t0 = written["t0_ns"].as_u64().unwrap();
    let out = run(Command::new(&ros1).arg(script("ros1_genuine_write.py")).arg(d.join("flight.json")).arg(d));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let topics = ["--pose-a", "/vrpn_client_node/cf1/pose", "--pose-b", "/vrpn_client_node/cf2/pose"];
    let base = replay_lab(d, &["mcap"], &topics, t0);
    assert_eq!(base["samples"].as_u64().unwrap(), written["poses_a"].as_u64().unwrap() - 1);
    assert!(base["errors"]["z"]["rmse"].as_f64().unwrap() > 1e-4, "the mocap noise shows in the errors");
    let bodies = ["--body-a", "cf1", "--body-b", "cf2"];
    let cases: [(&[&str], &[&str]); 10] = [
        (&["sqlite3"], &topics),
        (&["sqlite3/sqlite3.db3"], &topics),
        (&["rosbags.bag"], &topics),
        (&["rosbags_bz2.bag"], &topics),
        (&["genuine_none.bag"], &topics),
        (&["genuine_bz2.bag"], &topics),
        (&["genuine_lz4.bag"], &topics),
        (&["genuine_lz4.bag"], &bodies),
        (&["a.tum", "b.tum"], &[]),
        (&["a.csv", "b.csv"], &[]),
    ];
    for (inputs, flags) in cases {
        let got = replay_lab(d, inputs, flags, t0);
        let at = format!("{inputs:?} {flags:?}");
        assert_eq!(got["samples"], base["samples"], "{at}");
        assert_close(&got["errors"], &base["errors"], &at);
    }
    // evo's APE on the replay of each trajectory pair (its `--mcap` output)
    // gives the position-norm statistics of its `--json`.
    for (pair, name) in [(["a.tum", "b.tum"], "tum"), (["a.csv", "b.csv"], "euroc")] {
        let (out_mcap, stats) = (d.join(format!("{name}-replayed.mcap")), d.join(format!("{name}-stats.json")));
        let cmd = run(Command::new(env!("CARGO_BIN_EXE_catbench"))
            .arg("replay")
            .args(pair.iter().map(|i| d.join(i)))
            .args(["--cable-length", "2", "--cable-mass", "0.05", "-q", "--t0", &t0.to_string()])
            .arg("--reference")
            .arg(d.join("ref.csv"))
            .arg("--mcap")
            .arg(&out_mcap)
            .arg("--json")
            .arg(&stats));
        assert!(cmd.status.success(), "{name}: {}", text(&cmd.stderr));
        let evo_dir = d.join(format!("evo-{name}"));
        std::fs::create_dir_all(&evo_dir).unwrap();
        let evo = run(Command::new(&py).arg(script("replay_evo.py")).arg(&out_mcap).arg(&stats).arg(&evo_dir));
        let stdout = text(&evo.stdout);
        assert!(evo.status.success() && stdout.contains("EVO_MATCH"), "{name}: {stdout}{}", text(&evo.stderr));
    }
    // `import` takes the same inputs; the imported logs replay the same.
    let imports: [(&[&str], &[&str], &str); 3] =
        [(&["a.csv", "b.csv"], &[], "euroc.mcap"), (&["genuine_bz2.bag"], &bodies, "tf.mcap"), (&["sqlite3"], &topics, "db3.mcap")];
    for (inputs, flags, out) in imports {
        let cmd = run(Command::new(env!("CARGO_BIN_EXE_catbench"))
            .arg("import")
            .args(inputs.iter().map(|i| d.join(i)))
            .args(flags)
            .args(["-q", "-o"])
            .arg(d.join(out)));
        assert!(cmd.status.success(), "import {inputs:?}: {}", text(&cmd.stderr));
        let got = replay_lab(d, &[out], &[], t0);
        assert_eq!(got["samples"], base["samples"], "import {inputs:?}");
        assert_close(&got["errors"], &base["errors"], &format!("import {inputs:?}"));
    }
}

/// `info --json` names each container's format and counts its topics as
/// the container names them.
#[test]
fn info_json_names_the_format_and_topics_of_every_lab_container() {
    let Some(py) = python() else { return };
    let Some(ros1) = python_support::ros1_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(run(Command::new(&py).arg(script("lab_write.py")).arg(d).arg("2")).status.success());
    assert!(run(Command::new(&ros1).arg(script("ros1_genuine_write.py")).arg(d.join("flight.json")).arg(d)).status.success());
    for (input, format, topic, schema, n) in [
        ("mcap", "rosbag2-mcap", "/vrpn_client_node/cf1/pose", "geometry_msgs/msg/PoseStamped", 200),
        ("sqlite3", "rosbag2-sqlite3", "/vrpn_client_node/cf2/pose", "geometry_msgs/msg/PoseStamped", 200),
        ("genuine_bz2.bag", "rosbag1", "/vrpn_client_node/cf1/pose", "geometry_msgs/PoseStamped", 200),
        ("genuine_lz4.bag", "rosbag1", "/tf", "tf2_msgs/TFMessage", 400),
        ("a.tum", "tum", "/cf_a/pose", "geometry_msgs/msg/PoseStamped", 200),
        ("b.csv", "euroc", "/cf_a/pose", "geometry_msgs/msg/PoseStamped", 200),
    ] {
        let out = run(Command::new(env!("CARGO_BIN_EXE_catbench")).arg("info").arg(d.join(input)).args(["--json", "-q"]));
        assert!(out.status.success(), "{input}: {}", text(&out.stderr));
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(j["format"], format, "{input}");
        let t = j["topics"].as_array().unwrap().iter().find(|t| t["topic"] == topic).unwrap_or_else(|| panic!("{input}: {topic} in {}", j["topics"]));
        assert_eq!((t["schema"].as_str().unwrap(), t["messages"].as_u64().unwrap()), (schema, n), "{input}");
        assert!((t["rate_hz"].as_f64().unwrap() - if n == 400 { 200.0 } else { 100.0 }).abs() < 1.0, "{input}: {}", t["rate_hz"]);
        assert_eq!(j["damage"]["clean"], true, "{input}");
        assert!(j["duration_s"].as_f64().unwrap() > 1.9, "{input}");
    }
}

/// A folder of mixed containers replays in parallel into one summary row
/// per flight, failed flights included, and DuckDB reads the Parquet as is.
#[test]
fn an_archive_of_mixed_containers_gives_a_summary_duckdb_reads() {
    let Some(py) = python() else { return };
    let Some(ros1) = python_support::ros1_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = run(Command::new(&py).arg(script("lab_write.py")).arg(d).arg("5"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let t0 = serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["t0_ns"].as_u64().unwrap();
    assert!(run(Command::new(&ros1).arg(script("ros1_genuine_write.py")).arg(d.join("flight.json")).arg(d)).status.success());
    let archive = d.join("archive");
    let pair = archive.join("day2").join("take1");
    std::fs::create_dir_all(&pair).unwrap();
    for f in ["mcap", "sqlite3"] {
        let to = archive.join(f);
        std::fs::create_dir(&to).unwrap();
        for e in std::fs::read_dir(d.join(f)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
    std::fs::copy(d.join("genuine_bz2.bag"), archive.join("day2").join("vrpn.bag")).unwrap();
    std::fs::copy(d.join("a.tum"), pair.join("a.tum")).unwrap();
    std::fs::copy(d.join("b.tum"), pair.join("b.tum")).unwrap();
    // A bag cut inside its first chunk: nothing usable remains.
    let bag = std::fs::read(d.join("genuine_none.bag")).unwrap();
    std::fs::write(archive.join("cut.bag"), &bag[..4100]).unwrap();
    let summary = d.join("summary.parquet");
    let out = run(Command::new(env!("CARGO_BIN_EXE_catbench"))
        .arg("replay")
        .arg(&archive)
        .args(["--pose-a", "/vrpn_client_node/cf1/pose", "--pose-b", "/vrpn_client_node/cf2/pose"])
        .args(["--cable-length", "2", "--cable-mass", "0.05", "-q", "--t0", &t0.to_string()])
        .arg("--reference")
        .arg(d.join("ref.csv"))
        .arg("--summary")
        .arg(&summary));
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "one flight fails: {stderr}");
    assert!(stderr.contains("1 of 5 flights could not be replayed"), "{stderr}");
    let out = run(Command::new(&py).arg(script("summary_duckdb.py")).arg(&summary));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let rows: Vec<serde_json::Value> = text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(rows.len(), 5, "{rows:?}");
    let failed: Vec<&serde_json::Value> = rows.iter().filter(|r| !r["error"].is_null()).collect();
    assert_eq!(failed.len(), 1, "{rows:?}");
    assert!(failed[0]["file"].as_str().unwrap().ends_with("cut.bag") && failed[0]["z_rmse"].is_null(), "{rows:?}");
    let z: Vec<f64> = rows.iter().filter_map(|r| r["z_rmse"].as_f64()).collect();
    assert_eq!(z.len(), 4);
    assert!(z.iter().all(|v| (v - z[0]).abs() <= 1e-9 * z[0]), "the same flight in four containers: {z:?}");
}

/// `--mcap` writes the lowest point's covariance as
/// `geometry_msgs/msg/PoseWithCovarianceStamped`; mcap-ros2-support decodes it
/// from the embedded schema alone, at the estimated lowest point, with the
/// 3×3 block whose diagonal gives the `--json` statistics of the predicted σ.
#[test]
fn mcap_ros2_support_decodes_the_lowest_point_covariance() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    write_log(&log, &SyntheticFlight::flower(5.0)).unwrap();
    let (out_mcap, stats) = (dir.path().join("replayed.mcap"), dir.path().join("stats.json"));
    let out = run(Command::new(env!("CARGO_BIN_EXE_catbench")).arg("replay").arg(&log).arg("--mcap").arg(&out_mcap).arg("--json").arg(&stats).arg("-q"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = run(Command::new(&py).arg(script("record_decode.py")).arg("mcap").arg(&out_mcap));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let lines: Vec<serde_json::Value> = text(&out.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let f = |v: &serde_json::Value| f64::from_bits(v.as_u64().unwrap());
    let lowest: std::collections::HashMap<u64, [f64; 3]> = lines
        .iter()
        .filter(|l| l["topic"] == "/catenary/lowest_point")
        .map(|l| (l["log_time"].as_u64().unwrap(), [f(&l["msg"]["point"]["x"]), f(&l["msg"]["point"]["y"]), f(&l["msg"]["point"]["z"])]))
        .collect();
    let mut sigma_x = Vec::new();
    for l in lines.iter().filter(|l| l["topic"] == "/catenary/lowest_point_covariance") {
        let (pose, c) = (&l["msg"]["pose"]["pose"], l["msg"]["pose"]["covariance"].as_array().unwrap());
        assert_eq!(c.len(), 36);
        let c: Vec<f64> = c.iter().map(f).collect();
        let p = [f(&pose["position"]["x"]), f(&pose["position"]["y"]), f(&pose["position"]["z"])];
        assert_eq!(Some(&p), lowest.get(&l["log_time"].as_u64().unwrap()), "at the estimated lowest point");
        assert_eq!(f(&pose["orientation"]["w"]), 1.0);
        for i in 0..6 {
            for j in 0..6 {
                assert_eq!(c[6 * i + j], c[6 * j + i], "symmetric");
                if i >= 3 || j >= 3 {
                    assert_eq!(c[6 * i + j], 0.0, "no rotation covariance");
                }
            }
            assert!(i >= 3 || c[7 * i] > 0.0);
        }
        sigma_x.push(c[0].sqrt());
    }
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(sigma_x.len() as u64, j["uncertainty"]["samples"].as_u64().unwrap());
    sigma_x.sort_by(f64::total_cmp);
    let n = sigma_x.len();
    let median = if n % 2 == 1 { sigma_x[n / 2] } else { 0.5 * (sigma_x[n / 2 - 1] + sigma_x[n / 2]) };
    let want = j["uncertainty"]["x"]["median_std"].as_f64().unwrap();
    assert!((median - want).abs() <= 1e-15 * want, "median σ_x {median} vs {want}");
}
