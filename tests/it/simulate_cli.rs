//! `catbench simulate` end to end: the same seed gives the same bytes, bad
//! input is one line and exit 2, `--realtime` reports its flushed counts,
//! and real Python MCAP clients read the log.

use crate::python_support;
use python_support::python;
use std::path::Path;
use std::process::{Command, Output};

fn catbench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_catbench")).args(args).env_remove("RERUN").output().expect("catbench runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn same_seed_same_bytes_through_the_command() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"), dir.path().join("c.mcap"));
    for (path, seed) in [(&a, "9"), (&b, "9"), (&c, "10")] {
        let out = catbench(&["simulate", "--scenario", "umbrella", "--duration", "3", "--seed", seed, "-q", "-o", s(path)]);
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    let (ba, bb, bc) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), std::fs::read(&c).unwrap());
    assert!(ba == bb, "seed 9 twice: {} vs {} bytes", ba.len(), bb.len());
    assert!(ba != bc);
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("x.mcap");
    let csv = dir.path().join("ref.csv");
    std::fs::write(&csv, "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n1,0,0,0.4,0,0.3\n2,0,0,0.4,zero,0.3\n").unwrap();
    let cases: Vec<(Vec<&str>, String)> = vec![
        (vec!["--scenario", "tulip"], "unknown scenario `tulip` (valid: flower, line, umbrella, transport, hover)".into()),
        (vec!["--scenario", "flower", "--cable", "wire"], "unknown cable `wire`".into()),
        (vec!["--reference", s(&csv)], format!("{}: line 4: field `yaw`: `zero` is not a number", csv.display())),
        (vec!["--scenario", "flower", "--duration", "-1"], "--duration -1".into()),
        (vec!["--scenario", "flower", "--noise-mm", "-2"], "--noise-mm -2".into()),
        (vec!["--scenario", "transport", "--load", "-0.02"], "--load -0.02".into()),
        (vec!["--scenario", "transport", "--load", "0.9"], "--load 0.9: the quadrotors cannot lift it".into()),
        (vec!["--scenario", "flower", "--load", "0.02"], "--load 0.02: scenario `flower` has no load".into()),
        (vec!["--scenario", "hover", "--no-load-compensation"], "--no-load-compensation: scenario `hover` has no load".into()),
    ];
    for (args, want) in cases {
        let mut all = vec!["simulate"];
        all.extend(&args);
        all.extend(["-o", s(&out_path)]);
        let out = catbench(&all);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("catbench: ") && err.contains(&want), "{args:?}: {err}");
    }
    // A CSV whose half-span the cable cannot reach fails when flown, naming the time.
    std::fs::write(&csv, "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.3\n1,0,0,0.4,0,1.5\n").unwrap();
    let out = catbench(&["simulate", "--reference", s(&csv), "-q", "-o", s(&out_path)]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("reference `ref` at t = "), "{err}");
}

#[test]
fn realtime_reports_flushed_counts_as_it_goes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("live.mcap");
    let out = catbench(&["simulate", "--scenario", "flower", "--duration", "1", "--realtime", "-q", "-o", s(&path)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let counts: Vec<u64> = text(&out.stderr).lines().filter_map(|l| l.strip_prefix("flushed ")).map(|n| n.parse().unwrap()).collect();
    // A flush every 100 ms of wall time over 1 s of paced flight, counts
    // growing, the last one the total. (Unpaced, the second of flight is
    // written in milliseconds, within one flush interval: one or two counts.)
    assert!(counts.len() >= 5, "{counts:?}");
    assert!(counts.windows(2).all(|w| w[0] <= w[1]), "{counts:?}");
    // Every message in the file, the marker (which no replay reads) too.
    let total = record::FlightReader::open(&path).unwrap().all_topics(true).count() as u64;
    assert_eq!(*counts.last().unwrap(), total);
}

#[test]
fn python_mcap_clients_read_the_simulated_flight() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chain.mcap");
    let out = catbench(&[
        "simulate",
        "--scenario",
        "flower",
        "--cable",
        "chain",
        "--no-tension-compensation",
        "--duration",
        "12",
        "--seed",
        "4",
        "-q",
        "-o",
        s(&path),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/simulate_check.py");
    let out = Command::new(py).arg(script).arg(&path).output().unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let counts = j["counts"].as_object().unwrap();
    assert_eq!(counts.len(), 16, "{counts:?}");
    let poses = counts["/cf_a/pose"].as_u64().unwrap();
    assert!(poses > 1400 && poses <= 1441, "{poses}");
    for (topic, n) in counts {
        assert_eq!(n.as_u64().unwrap(), poses, "{topic}");
    }
    let meta = &j["metadata"]["catbench"];
    assert_eq!(meta["cable_mass"], "0.05639");
    assert_eq!(meta["tension_compensation"], "false");
    assert_eq!(meta["seed"], "4");
    assert_eq!(j["first_pose_stamp"], 1_700_000_000_000_000_000u64);
    // Uncompensated chain: the lowest point hangs well below the desired one.
    let mu = j["z_error"]["mu"].as_f64().unwrap();
    assert!(mu > 0.1, "z error μ {mu}");
}
