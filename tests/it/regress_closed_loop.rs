//! `catbench regress LOG --closed-loop` end to end: a simulated flight is
//! re-created exactly, the same gains change nothing, weaker gains and a
//! heavier cable without compensation track worse by what physics says, a
//! candidate the quadrotors cannot fly is a result (exit 1), a rosbags bag
//! with no parameters runs on stated defaults, and bad input is one line
//! with exit 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::cli_support::{catbench, run, text};
use crate::python_support::python;

fn simulate(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let log = dir.join(name);
    let out = run(catbench().arg("simulate").args(args).args(["-q", "-o"]).arg(&log));
    assert!(out.status.success(), "{}", text(&out.stderr));
    log
}

/// `regress LOG --closed-loop ARGS --json -`: the output and the JSON.
fn closed_loop(log: &Path, args: &[&str]) -> (Output, serde_json::Value) {
    let out = run(catbench().arg("regress").arg(log).arg("--closed-loop").args(args).args(["--json", "-", "-q"]));
    let json = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}{}", text(&out.stdout), text(&out.stderr)));
    (out, json)
}

fn gains_file(dir: &Path, name: &str, scale: f64, extra: &str) -> PathBuf {
    let g = catenary::Gains::paper_defaults();
    let path = dir.join(name);
    let body = format!(
        "[gains]\nkp = [{}, {}, {}]\nkv = [{}, {}, {}]\n{extra}",
        g.kp.x * scale,
        g.kp.y * scale,
        g.kp.z * scale,
        g.kv.x * scale,
        g.kv.y * scale,
        g.kv.z * scale
    );
    std::fs::write(&path, body).unwrap();
    path
}

fn f(j: &serde_json::Value) -> f64 {
    j.as_f64().unwrap_or_else(|| panic!("not a number: {j}"))
}

const STATS: [&str; 7] = ["mean", "std", "mean_abs", "rmse", "median", "max_abs", "p95_abs"];
const AXES: [&str; 5] = ["x", "y", "z", "psi", "s"];

#[test]
fn one_seed_recreates_the_recorded_flight_and_the_same_gains_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // Not the defaults: the re-creation must read them from the log.
    let log = simulate(dir.path(), "flower.mcap", &["--scenario", "flower", "--duration", "20", "--seed", "3", "--noise-mm", "1.2"]);
    let same = gains_file(dir.path(), "same.toml", 1.0, "");
    let (out, j) = closed_loop(&log, &["--seeds", "1", "--gains", same.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(j["seeds"], serde_json::json!([3]), "the log's own seed first");
    assert_eq!(j["assumed"], serde_json::json!([]), "a simulated log holds every parameter");
    assert_eq!(j["baseline"]["runs"][0]["samples"], j["recorded"]["samples"]);
    for axis in AXES {
        for stat in STATS {
            let (rec, base) = (f(&j["recorded"]["errors"][axis][stat]), f(&j["baseline"]["errors"][axis][stat]));
            assert!((rec - base).abs() < 1e-9, "{axis}.{stat}: recorded {rec} vs baseline {base}");
            assert!(f(&j["gap"][axis][stat]).abs() < 1e-9);
            assert_eq!(f(&j["change"]["mean"][axis][stat]), 0.0, "{axis}.{stat}: the same gains fly the same flight");
        }
    }
    assert!(j["checks"].as_array().unwrap().iter().all(|c| c["worse"] == false), "{}", j["checks"]);
    assert_eq!(j["passed"], true);
}

#[test]
fn weaker_gains_track_worse_and_fail() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(dir.path(), "flower.mcap", &["--scenario", "flower", "--duration", "20"]);
    let weak = gains_file(dir.path(), "weak.toml", 0.3, "");
    let report = dir.path().join("cl.html");
    let (out, j) = closed_loop(&log, &["--seeds", "3", "--gains", weak.to_str().unwrap(), "--report", report.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let (base, cand) = (f(&j["baseline"]["errors"]["z"]["rmse"]), f(&j["candidate"]["errors"]["z"]["rmse"]));
    let spread = f(&j["change"]["spread"]["z"]["rmse"]);
    println!("z RMSE: baseline {base:.4e}, candidate {cand:.4e}, change spread {spread:.2e}");
    assert!(cand - base > 3.0 * spread && cand > 1.5 * base, "z RMSE {base} -> {cand} (spread {spread})");
    let z = j["checks"].as_array().unwrap().iter().find(|c| c["stat"] == "z.rmse").unwrap();
    assert_eq!(z["worse"], true);
    let err = text(&out.stderr);
    assert!(err.trim().lines().count() == 1 && err.contains("z.rmse"), "{err}");
    // The report overlays the three tracks, per axis.
    let html = std::fs::read_to_string(&report).unwrap();
    for id in ["verdict", "closed-loop-axes", "flights", "track-z", "error-s"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "{id} missing from the report");
    }
    assert!(html.contains("recorded") && html.contains("baseline") && html.contains("candidate") && !html.contains("http"));
}

#[test]
fn a_chain_without_compensation_sags_by_its_extra_weight_over_twice_kp() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(dir.path(), "rope.mcap", &["--scenario", "flower", "--duration", "20", "--cable", "rope", "--no-tension-compensation"]);
    let (out, j) = closed_loop(&log, &["--seeds", "2", "--cable", "chain", "--check", "z.mean"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    // Exp. 1.2: uncompensated, the lowest point sags by about W / (2 k_p);
    // the chain weighs (56.39 − 6.23) g more than the rope.
    let kp = catenary::Gains::paper_defaults().kp.z;
    let predicted = (0.05639 - 0.00623) * catenary::G / (2.0 * kp);
    let change = f(&j["change"]["mean"]["z"]["mean"]);
    println!("z mean change {change:.4} m, predicted {predicted:.4} m");
    assert!((change - predicted).abs() < 0.1 * predicted, "change {change} vs predicted {predicted}");
    // And the recorded rope flight itself sags by its own W / (2 k_p).
    let rope = f(&j["recorded"]["errors"]["z"]["mean"]);
    let rope_predicted = 0.00623 * catenary::G / (2.0 * kp);
    assert!((rope - rope_predicted).abs() < 0.1 * rope_predicted, "rope sag {rope} vs predicted {rope_predicted}");
}

#[test]
fn a_candidate_that_cannot_hold_itself_up_is_a_result_not_a_crash() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(dir.path(), "hover.mcap", &["--scenario", "hover", "--duration", "4"]);
    // 1 N of thrust each cannot carry a 132 g quadrotor (1.29 N).
    let feeble = gains_file(dir.path(), "feeble.toml", 1.0, "max_thrust = 1.0\n");
    let (out, j) = closed_loop(&log, &["--seeds", "2", "--gains", feeble.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let unflyable = j["unflyable"].as_array().unwrap();
    assert_eq!(unflyable.len(), 2, "{unflyable:?}");
    assert!(unflyable[0].as_str().unwrap().contains("thrust saturations"), "{unflyable:?}");
    assert!(j["candidate"]["runs"][0]["thrust_saturations"].as_u64().unwrap() > 0);
    assert_eq!(j["baseline"]["runs"][0]["thrust_saturations"], 0);
}

/// One line on stderr, exit 2, naming `what`.
fn refused(args: &[&str], what: &str) {
    let out = run(catbench().arg("regress").args(args));
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    assert!(err.starts_with("catbench: ") && err.contains(what), "{args:?}: {err}");
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate(dir.path(), "hover.mcap", &["--scenario", "hover", "--duration", "1"]);
    let l = log.to_str().unwrap();
    let no_gains = dir.path().join("masses.toml");
    std::fs::write(&no_gains, "[masses]\nquad = 0.2\n").unwrap();
    let bad_gains = dir.path().join("bad.toml");
    std::fs::write(&bad_gains, "[gains]\nkp = -1\n").unwrap();
    refused(&[l, "--closed-loop", "--cable", "silk"], "--cable silk");
    refused(&[l, "--closed-loop", "--cable", "-0.5"], "--cable -0.5");
    refused(&[l, "--closed-loop", "--load", "-0.1"], "--load -0.1");
    refused(&[l, "--closed-loop", "--gains", no_gains.to_str().unwrap()], "no [gains] table");
    refused(&[l, "--closed-loop", "--gains", bad_gains.to_str().unwrap()], "kp must be finite and ≥ 0");
    refused(&[l, "--closed-loop", "--seeds", "0"], "--seeds 0");
    refused(&[l, "--closed-loop", "--check", "z.rmse,q.max"], "q.max");
    refused(&[l, "--closed-loop", "--load", "5"], "cannot lift");
    refused(&[l, "--cable", "chain"], "--cable needs --closed-loop");
}

#[test]
fn a_rosbags_bag_without_parameters_runs_on_stated_defaults() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/replay_rosbags_write.py");
    let out = run(Command::new(&py).arg(script).arg(dir.path()));
    assert!(out.status.success(), "{}{}", text(&out.stdout), text(&out.stderr));
    let bag = dir.path().join("bag");
    let csv = dir.path().join("ref.csv");
    let flags = ["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose", "--cable-length", "2", "--reference", csv.to_str().unwrap(), "--seeds", "2"];
    let (out, j) = closed_loop(&bag, &flags);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(j["gap_indicative"], true);
    let assumed: Vec<&str> = j["assumed"].as_array().unwrap().iter().map(|a| a["what"].as_str().unwrap()).collect();
    for what in ["cable mass", "quadrotor mass", "gains", "mocap rate", "mocap noise", "mocap latency", "start"] {
        assert!(assumed.contains(&what), "{what} not stated: {assumed:?}");
    }
    let rate = j["assumed"].as_array().unwrap().iter().find(|a| a["what"] == "mocap rate").unwrap();
    assert!(rate["value"].as_str().unwrap().starts_with("100 Hz (measured"), "{rate}");
    // The bag flies its CSV exactly; the simulated quadrotors track it, so
    // the gap is the simulator's tracking error, and finite.
    for axis in AXES {
        let gap = f(&j["gap"][axis]["rmse"]);
        assert!(gap.is_finite() && gap < 1e-9 && gap.abs() < 0.05, "{axis}: gap {gap}");
    }
    // The table says it too.
    let table = run(catbench().arg("regress").arg(&bag).arg("--closed-loop").args(flags));
    assert!(text(&table.stdout).contains("only indicative"), "{}", text(&table.stdout));
}
