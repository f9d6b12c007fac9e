//! `catbench replay` end to end on synthetic flight logs: the outputs, the
//! parameter precedence, batch mode, `--mcap`, and bad input (exit 2 with a
//! one-line reason).

use crate::cli_support;
use cli_support::{catbench, run, text};
use std::path::{Path, PathBuf};

use testkit::log::{SyntheticFlight, write_log};

fn flower_log(dir: &Path, name: &str, seconds: f64, tweak: impl FnOnce(&mut SyntheticFlight)) -> PathBuf {
    let path = dir.join(name);
    let mut flight = SyntheticFlight::flower(seconds);
    tweak(&mut flight);
    write_log(&path, &flight).unwrap();
    path
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn replay_writes_stats_json_and_prints_the_paper_table() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 10.0, |_| {});
    let stats = dir.path().join("stats.json");
    let out = run(catbench().arg("replay").arg(&log).arg("--json").arg(&stats));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let j = json(&stats);
    // 1200 samples of A; the first has no B before it.
    assert_eq!(j["samples"], 1199);
    assert_eq!(j["dropped"], 1);
    assert_eq!(j["estimator"], "general");
    for axis in ["x", "y", "z", "psi", "s"] {
        for key in ["mean", "std", "mean_abs", "rmse", "median", "max_abs", "p95_abs"] {
            assert!(j["errors"][axis][key].as_f64().unwrap().is_finite(), "{axis}.{key}");
        }
    }
    // Perfect tracking seen through 0.5 mm noise: millimetre errors.
    assert!(j["errors"]["x"]["rmse"].as_f64().unwrap() < 2e-3);
    let stdout = text(&out.stdout);
    assert!(stdout.contains("ψ") && stdout.contains("μ") && stdout.contains("σ"), "{stdout}");
    assert!(stdout.contains("skipped: 1 no_bracketing_b"), "{stdout}");
}

#[test]
fn table_report_markdown_and_rrd_outputs_are_written_from_the_same_pass() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 5.0, |_| {});
    let (table, report, rrd) = (dir.path().join("samples.csv"), dir.path().join("report.html"), dir.path().join("scene.rrd"));
    let out = run(catbench()
        .arg("replay")
        .arg(&log)
        .arg("--markdown")
        .arg("--table")
        .arg(&table)
        .arg("--report")
        .arg(&report)
        .arg("--rrd")
        .arg(&rrd)
        .args(["--from", "1", "--to", "4", "--json"])
        .arg(dir.path().join("s.json")));
    assert!(out.status.success(), "{}", text(&out.stderr));
    // One table row per frame of the whole flight (the window is for the statistics).
    let rows = std::fs::read_to_string(&table).unwrap().lines().count();
    assert_eq!(rows, 1 + 599);
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("<svg") && html.contains("f.mcap"), "report without plots or title");
    assert!(std::fs::metadata(&rrd).unwrap().len() > 0);
    // Markdown: a pipe table.
    assert!(text(&out.stdout).lines().any(|l| l.starts_with('|') && l.contains("μ")), "{}", text(&out.stdout));
    // The window: samples with 1 s ≤ t ≤ 4 s only.
    let j = json(&dir.path().join("s.json"));
    assert_eq!(j["samples"], 361);
}

#[test]
fn json_to_stdout_is_pure_json_and_the_table_goes_to_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 3.0, |_| {});
    let out = run(catbench().arg("replay").arg(&log).args(["--json", "-"]));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(j["samples"], 359);
}

#[test]
fn no_cable_length_asks_for_the_flag_and_the_flag_or_a_config_supplies_it() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "bare.mcap", 2.0, |f| f.params = false);
    let out = run(catbench().arg("replay").arg(&log).current_dir(dir.path()));
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("--cable-length") && err.lines().count() == 1, "{err}");

    let stats = dir.path().join("a.json");
    let out = run(catbench().arg("replay").arg(&log).args(["--cable-length", "2", "--cable-mass", "0.0076", "-q", "--json"]).arg(&stats));
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty(), "--quiet prints nothing: {}", text(&out.stdout));

    // catbench.toml in the working directory, found without --config.
    std::fs::write(dir.path().join("catbench.toml"), "[cable]\nlength = 2.0\nmass = 0.0076\n").unwrap();
    let stats_toml = dir.path().join("b.json");
    let out = run(catbench().arg("replay").arg(&log).arg("--json").arg(&stats_toml).arg("-q").current_dir(dir.path()));
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(json(&stats)["errors"], json(&stats_toml)["errors"]);
}

#[test]
fn flags_win_over_the_config_file_which_wins_over_the_log() {
    let dir = tempfile::tempdir().unwrap();
    // The log says 2 m; a config file says 1.9 m; the flag says 2 m again.
    let log = flower_log(dir.path(), "f.mcap", 2.0, |f| f.noise_m = 0.0);
    let cfg = dir.path().join("short.toml");
    std::fs::write(&cfg, "[cable]\nlength = 1.9\n").unwrap();
    let stats = |extra: &[&str], name: &str| {
        let p = dir.path().join(name);
        let out = run(catbench().arg("replay").arg(&log).arg("--config").arg(&cfg).args(extra).arg("-q").arg("--json").arg(&p));
        assert!(out.status.success(), "{}", text(&out.stderr));
        json(&p)["errors"]["z"]["rmse"].as_f64().unwrap()
    };
    let with_file = stats(&[], "file.json");
    let with_flag = stats(&["--cable-length", "2"], "flag.json");
    // The right length reproduces the noiseless flight; the wrong one does not.
    assert!(with_flag < 1e-4, "{with_flag}");
    assert!(with_file > 10.0 * with_flag.max(1e-6), "{with_file} vs {with_flag}");
}

#[test]
fn an_unknown_config_key_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 1.0, |_| {});
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[cable]\nlenght = 2.0\n").unwrap();
    let out = run(catbench().arg("replay").arg(&log).arg("--config").arg(&cfg));
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("lenght") && err.contains("bad.toml"), "{err}");
}

#[test]
fn a_missing_topic_lists_the_topics_present() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 1.0, |_| {});
    // The same one line from replay and from both forms of regress, naming the log once.
    let baseline = dir.path().join("base.json");
    let out = run(catbench().arg("replay").arg(&log).arg("--json").arg(&baseline));
    assert!(out.status.success(), "{}", text(&out.stderr));
    for cmd in [vec!["replay"], vec!["regress"], vec!["regress", "--baseline", baseline.to_str().unwrap()]] {
        let out = run(catbench().args(&cmd).arg(&log).args(["--pose-a", "/cf1/pose"]));
        assert_eq!(out.status.code(), Some(2), "{cmd:?}");
        let err = text(&out.stderr);
        assert!(err.contains("/cf1/pose") && err.contains("/cf_a/pose") && err.contains("/cf_b/pose"), "{cmd:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{cmd:?}: {err}");
        assert_eq!(err.matches(log.to_str().unwrap()).count(), 1, "{cmd:?}: the path once: {err}");
    }
}

#[test]
fn a_malformed_reference_csv_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 1.0, |_| {});
    let csv = dir.path().join("ref.csv");
    std::fs::write(&csv, "t,x,y,z,yaw,s\n0,0,0,0.4,0,0.35\n1,0,0,zero,0,0.35\n").unwrap();
    let out = run(catbench().arg("replay").arg(&log).arg("--reference").arg(&csv));
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("line 3") && err.contains("ref.csv"), "{err}");
}

#[test]
fn several_logs_give_one_summary_row_each_and_a_bad_one_fails_the_batch() {
    let dir = tempfile::tempdir().unwrap();
    let a = flower_log(dir.path(), "a.mcap", 2.0, |f| f.seed = 1);
    let b = flower_log(dir.path(), "b.mcap", 3.0, |f| f.seed = 2);
    let summary = dir.path().join("summary.csv");
    let out = run(catbench().arg("replay").arg(&a).arg(&b).arg("--summary").arg(&summary).arg("-q"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let rows = std::fs::read_to_string(&summary).unwrap();
    let lines: Vec<&str> = rows.lines().collect();
    assert_eq!(lines.len(), 3, "{rows}");
    assert!(lines[1].contains("a.mcap") && lines[2].contains("b.mcap"), "{rows}");

    let missing = dir.path().join("missing.mcap");
    let out = run(catbench().arg("replay").arg(&a).arg(&missing).arg("--summary").arg(&summary).arg("-q"));
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("missing.mcap"));
    let rows = std::fs::read_to_string(&summary).unwrap();
    assert_eq!(rows.lines().count(), 3, "the failed flight has its row too: {rows}");

    let out = run(catbench().arg("replay").arg(&a).arg(&b).arg("--json").arg(dir.path().join("x.json")));
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--summary"));
}

#[test]
fn mcap_output_holds_one_lowest_point_per_frame_at_the_sample_stamps() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 2.0, |_| {});
    let out_mcap = dir.path().join("replayed.mcap");
    let stats = dir.path().join("s.json");
    let out = run(catbench().arg("replay").arg(&log).arg("--mcap").arg(&out_mcap).arg("--json").arg(&stats).arg("-q"));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let samples = json(&stats)["samples"].as_u64().unwrap();
    let mut reader = record::FlightReader::open(&out_mcap).unwrap();
    let mut estimated = Vec::new();
    let mut desired = Vec::new();
    let mut poses_a = Vec::new();
    let entries: Vec<_> = reader.by_ref().collect();
    let params = reader.params().unwrap();
    assert_eq!(params.cable_length, Some(2.0));
    assert_eq!(params.cable_mass, Some(0.0076));
    assert!(params.gains.is_some());
    for e in entries {
        match (e.stream, e.message) {
            (Some(record::Stream::LowestPoint), record::Message::Point(p)) => estimated.push(p.header.stamp_ns),
            (Some(record::Stream::LowestPointDesired), record::Message::Point(p)) => desired.push(p.header.stamp_ns),
            (Some(record::Stream::PoseA), record::Message::Pose(p)) => poses_a.push(p.header.stamp_ns),
            _ => {}
        }
    }
    assert_eq!(estimated.len() as u64, samples);
    assert_eq!(estimated, desired);
    assert_eq!(estimated, poses_a);
    // The input's A stamps, minus the dropped first one.
    let t0 = SyntheticFlight::flower(1.0).t0_ns;
    assert_eq!(estimated[0], t0 + 8_333_333);
}

/// Warnings on a piped stderr carry no ANSI colour codes (and NO_COLOR is
/// honoured on a terminal too).
#[test]
fn warnings_on_a_pipe_have_no_colour_codes() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    testkit::log::write_log(&log, &testkit::log::SyntheticFlight::flower(2.0)).unwrap();
    // No cable mass anywhere: the replay warns that it uses 0 kg.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_catbench"))
        .arg("replay")
        .arg(&log)
        .args(["--cable-mass", "0", "--velocity-cutoff", "15", "-v"])
        .env_remove("NO_COLOR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("INFO") || err.contains("WARN"), "a log line to look at: {err}");
    assert!(!err.contains('\u{1b}'), "colour codes on a pipe: {err:?}");
}

/// Trajectory files pair up, A then B: one alone, an odd number, or one
/// beside a log is a usage error on one line naming the file (exit 2).
#[test]
fn trajectory_files_must_come_in_pairs_and_alone() {
    let dir = tempfile::tempdir().unwrap();
    let tum = |name: &str, y: f64| {
        let p = dir.path().join(name);
        let rows: String = (0..50).map(|k| format!("{}.{:09} {} {y} 1.5 0 0 0 1\n", 100 + k / 100, (k % 100) * 10_000_000, k as f64 * 0.01)).collect();
        std::fs::write(&p, format!("# timestamp tx ty tz qx qy qz qw\n{rows}")).unwrap();
        p
    };
    let (a, b, c) = (tum("a.txt", -0.5), tum("b.txt", 0.5), tum("c.txt", 0.0));
    let log = dir.path().join("flight.mcap");
    testkit::log::write_log(&log, &testkit::log::SyntheticFlight::flower(1.0)).unwrap();
    let cases: [(&[&std::path::Path], &str); 3] = [
        (&[&a], "a.txt: one trajectory file alone"),
        (&[&a, &b, &c], "c.txt: 3 trajectory files"),
        (&[&a, &b, &log], "a.txt: a trajectory file given beside logs or bags"),
    ];
    for (inputs, want) in cases {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_catbench")).arg("replay").args(inputs).args(["--reference", "hover", "-q"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{inputs:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(want), "want {want:?} in {err}");
    }
    // The pair itself replays (the file names do not matter: content does).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_catbench"))
        .arg("replay")
        .args([&a, &b])
        .args(["--reference", "hover", "--cable-length", "2", "--cable-mass", "0.05", "-q", "--json", "-"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["samples"], 50);
}

/// A navigation-style `/tf` (odom → base_link → left_wheel) and a mocap
/// tree (world → cf1) share no frame: naming a body of each is one line
/// naming both chains (exit 2), where it used to pass the wheel's transform
/// off as a world pose. In base_link's own tree the bodies replay.
#[test]
fn bodies_without_a_common_tf_frame_are_one_line_naming_both_chains() {
    use record::msg::{Header, Quaternion, TfMessage, Transform, TransformStamped, Vector3};
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("nav.mcap");
    let mut w = record::LogWriter::create(&bag, &record::WriterOptions::default()).unwrap();
    let tf = w.channel_for::<TfMessage>("/tf").unwrap();
    let t = |parent: &str, child: &str, ns: i64, x: f64, y: f64| TransformStamped {
        header: Header::new(ns, parent),
        child_frame_id: child.into(),
        transform: Transform { translation: Vector3 { x, y, z: 1.0 }, rotation: Quaternion::default() },
    };
    for k in 0..200i64 {
        let ns = 1_000_000_000 + k * 10_000_000;
        let msg = TfMessage {
            transforms: vec![t("odom", "base_link", ns, k as f64 * 0.01, 0.0), t("base_link", "left_wheel", ns, 0.0, 1.0), t("world", "cf1", ns, 0.0, -0.5)],
        };
        w.write(tf, 0, ns as u64, ns as u64, &record::cdr::encode(&msg).unwrap()).unwrap();
    }
    w.finish().unwrap();
    let run = |a: &str, b: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_catbench"))
            .arg("replay")
            .arg(&bag)
            .args(["--body-a", a, "--body-b", b, "--reference", "hover", "--cable-length", "2", "--cable-mass", "0.05", "-q", "--json", "-"])
            .output()
            .unwrap()
    };
    let out = run("cf1", "left_wheel");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("no common frame") && err.contains("cf1 → world") && err.contains("left_wheel → base_link → odom"), "{err}");
    // base_link and left_wheel share odom: the wheel 1 m to the side, in odom.
    let out = run("base_link", "left_wheel");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["samples"].as_u64().unwrap() >= 198, "{}", j["samples"]);
    let s_mean = j["errors"]["s"]["mean"].as_f64().unwrap();
    // hover's half-span minus the estimated one (0.5 m: half of the 1 m between the bodies).
    let hover_s = datasets::builtin("hover").unwrap().setpoint(0.0).half_span;
    assert!((s_mean - (hover_s - 0.5)).abs() < 1e-9, "s error {s_mean} with hover s {hover_s}");
}

#[test]
fn a_negative_or_non_finite_sigma_is_refused_with_one_line_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 2.0, |_| {});
    for (flag, value) in
        [("--mocap-sigma", "-0.001"), ("--mocap-sigma", "nan"), ("--cable-length-sigma", "-1"), ("--cable-length-sigma", "inf"), ("--trust-threshold", "-0.01")]
    {
        for cmd in ["replay", "regress"] {
            let out = run(catbench().arg(cmd).arg(&log).args([flag, value, "-q"]));
            assert_eq!(out.status.code(), Some(2), "{cmd} {flag} {value}");
            let err = text(&out.stderr);
            assert!(err.trim_end().lines().count() == 1 && err.contains(flag), "{cmd} {flag} {value}: {err}");
        }
    }
}

#[test]
fn the_json_carries_the_uncertainty_measured_or_given() {
    // The synthetic flower has 0.5 mm of white noise on every axis of both quadrotors.
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 10.0, |_| {});
    let (measured, given) = (dir.path().join("m.json"), dir.path().join("g.json"));
    let out = run(catbench().arg("replay").arg(&log).args(["-q", "--json"]).arg(&measured));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let u = &json(&measured)["uncertainty"];
    assert_eq!(u["mocap_sigma_source"], "measured");
    // B's stamps lag A's by 3 ms: its σ is measured on its own stream, before interpolation.
    for key in ["mocap_sigma_a_m", "mocap_sigma_b_m"] {
        for s in u[key].as_array().unwrap() {
            let s = s.as_f64().unwrap();
            assert!((s / 5e-4 - 1.0).abs() < 0.15, "{key}: measured σ {s} m vs 0.5 mm");
        }
    }
    assert_eq!(u["cable_length_sigma_m"], 0.005);
    // The first 32 residuals take 34 poses: the first samples have no covariance yet.
    let waiting = u["no_noise_estimate"].as_u64().unwrap();
    assert!((30..=40).contains(&waiting), "{waiting}");
    let out = run(catbench()
        .arg("replay")
        .arg(&log)
        .args(["-q", "--mocap-sigma", "0.002", "--cable-length-sigma", "0", "--trust-threshold", "0.0005", "--json"])
        .arg(&given));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let g = &json(&given)["uncertainty"];
    assert!((g["mocap_sigma_m"].as_f64().unwrap() / 0.002 - 1.0).abs() < 1e-12 && g["mocap_sigma_source"] == "given", "{g}");
    assert_eq!(g["no_noise_estimate"], 0);
    // 2 mm on both ends, nothing on the length: x is about 2 mm/√2 wherever the cable is.
    let x = g["x"]["median_std"].as_f64().unwrap();
    assert!((x / (0.002 / 2f64.sqrt()) - 1.0).abs() < 0.1, "{x}");
    assert_eq!(g["flagged"], json(&given)["samples"], "every sample is above 0.5 mm");
}

#[test]
fn load_flags_refuse_bad_values_and_auto_needs_logged_controls() {
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 3.0, |_| {});
    let cases: [(&[&str], &str); 6] = [
        (&["--load", "auto"], "--load auto needs the logged controller outputs"),
        (&["--load", "-0.01"], "--load -0.01"),
        (&["--load", "heavy"], "--load heavy"),
        (&["--load", "5"], "--load 5: the quadrotors cannot lift it"),
        (&["--load", "0.02", "--hook", "fixed:2"], "--hook fixed:2"),
        (&["--hook", "fixed:0.5"], "--hook needs a load"),
    ];
    for (args, want) in cases {
        let out = run(catbench().arg("replay").arg(&log).args(args));
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // A known load on a flight without controls is fine: the loaded estimator needs none.
    let out = run(catbench().arg("replay").arg(&log).args(["--load", "0.02", "--hook", "fixed:0.7", "-q"]));
    assert!(out.status.success(), "{}", text(&out.stderr));
}

/// `catbench info LOG | head`: a reader that closes the pipe ends the
/// process quietly (SIGPIPE, as for `cat`), never with a panic.
#[test]
fn a_closed_stdout_ends_info_quietly() {
    use std::os::unix::process::ExitStatusExt as _;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let log = flower_log(dir.path(), "f.mcap", 2.0, |_| {});
    for args in [vec!["info".as_ref(), log.as_os_str()], vec!["--help".as_ref()]] {
        let mut child = catbench().args(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        drop(child.stdout.take()); // the reader is gone before the first line
        let out = child.wait_with_output().unwrap();
        let stderr = text(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        let quiet = out.status.success() || out.status.signal() == Some(libc::SIGPIPE);
        assert!(quiet, "{args:?}: {:?}: {stderr}", out.status);
    }
}
