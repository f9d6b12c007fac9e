//! Promise 1 of docs/RELIABILITY.md: kill -9 while recording loses at most
//! one flush interval. `catbench simulate --realtime` records as a live
//! flight would (paced, flushing every 100 ms, printing `flushed N`); the
//! test kills it with SIGKILL at random moments, recovers the file and
//! checks that every flushed message is there, byte-identical to the same
//! simulated stream written off-line (the simulation is deterministic with
//! or without `--realtime`: checked first).

use crate::reliability;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use reliability::{RawMsg, Rng, raw_messages, run_ok};

/// Simulated seconds of each killed run (it is killed long before).
const DURATION: &str = "5";
const TRIALS: usize = 20;

fn simulate(out: &Path, realtime: bool, duration: &str) {
    let mut args = vec!["-q", "simulate", "--scenario", "flower", "--seed", "7", "--duration", duration, "-o"];
    let out = out.to_str().expect("utf-8 path");
    args.push(out);
    if realtime {
        args.push("--realtime");
    }
    run_ok(&args);
}

/// The realtime run writes exactly the off-line stream (all messages,
/// topics, sequences, log times and bytes), so the off-line file is the
/// truth a killed run is compared against.
fn check_realtime_is_deterministic(dir: &Path) {
    let (rt, off) = (dir.join("rt.mcap"), dir.join("off.mcap"));
    simulate(&rt, true, "0.6");
    simulate(&off, false, "0.6");
    let (a, da) = raw_messages(&rt);
    let (b, db) = raw_messages(&off);
    assert!(da.is_clean() && db.is_clean(), "{} / {}", da.summary(), db.summary());
    assert!(a.len() > 100, "only {} messages", a.len());
    assert_eq!(a.len(), b.len(), "realtime and off-line message counts differ");
    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
        panic!("realtime and off-line streams differ at message {i}: {:?} vs {:?}", a[i].topic, b[i].topic);
    }
}

/// One kill: returns (flushed count reported before the kill, messages recovered).
fn kill_once(dir: &Path, trial: usize, delay: Duration, truth: &[RawMsg]) -> (u64, u64) {
    let (f, g) = (dir.join(format!("kill{trial}.mcap")), dir.join(format!("kill{trial}-fixed.mcap")));
    let mut child = Command::new(reliability::bin())
        .args(["-q", "simulate", "--scenario", "flower", "--seed", "7", "--duration", DURATION, "--realtime", "-o"])
        .arg(&f)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn simulate --realtime");
    let stderr = child.stderr.take().expect("stderr");
    let lines = std::thread::spawn(move || BufReader::new(stderr).lines().map_while(|l| l.ok()).collect::<Vec<_>>());
    std::thread::sleep(delay);
    child.kill().expect("SIGKILL"); // std sends SIGKILL on Unix
    let status = child.wait().expect("wait");
    assert!(status.code().is_none(), "trial {trial}: the recorder exited by itself ({status}) before the kill");
    let lines = lines.join().expect("stderr reader");
    let flushed = lines.iter().rev().find_map(|l| l.strip_prefix("flushed ").and_then(|n| n.trim().parse::<u64>().ok())).unwrap_or(0);

    let out = Command::new(reliability::bin()).args(["-q", "recover"]).arg(&f).arg("-o").arg(&g).output().expect("recover");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(101), "trial {trial}: recover panicked: {err}");
    if !out.status.success() {
        // Only a file with nothing flushed may be unrecoverable, with a one-line reason.
        assert_eq!(flushed, 0, "trial {trial}: {flushed} messages flushed but recover failed: {err}");
        assert_eq!(out.status.code(), Some(2), "trial {trial}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "trial {trial}: not one line: {err}");
        return (0, 0);
    }
    let (got, damage) = raw_messages(&g);
    assert!(damage.is_clean(), "trial {trial}: the recovered file is damaged: {}", damage.summary());
    assert!(got.len() as u64 >= flushed, "trial {trial}: {flushed} flushed, only {} recovered", got.len());
    assert!(got.len() <= truth.len(), "trial {trial}: more messages than the whole flight");
    if let Some(i) = (0..got.len()).find(|&i| got[i] != truth[i]) {
        panic!("trial {trial}: recovered message {i} ({}) differs from the simulated stream", got[i].topic);
    }
    // Decoded: stamps of each topic never go backwards.
    let mut last = std::collections::HashMap::new();
    for m in &got {
        assert!(m.log_time >= *last.get(&m.topic).unwrap_or(&0), "trial {trial}: {} out of stamp order", m.topic);
        last.insert(m.topic.clone(), m.log_time);
    }
    let fixed = record::FlightReader::open(&g).expect("open recovered");
    let decoded = fixed.all_topics(true).count();
    assert_eq!(decoded, got.len(), "trial {trial}: not every recovered message decodes");
    (flushed, got.len() as u64)
}

#[test]
fn sigkill_while_recording_loses_nothing_flushed() {
    let dir = tempfile::tempdir().expect("tempdir");
    check_realtime_is_deterministic(dir.path());
    let truth_file = dir.path().join("truth.mcap");
    simulate(&truth_file, false, DURATION);
    let (truth, _) = raw_messages(&truth_file);

    let mut rng = Rng::from_env_or_time("reliability_kill");
    let (mut lost, mut flushed_total, mut kept_total, mut unflushed_saved) = (0u64, 0u64, 0u64, 0u64);
    for trial in 0..TRIALS {
        let delay = Duration::from_secs_f64(rng.uniform(0.3, 2.0));
        let (flushed, kept) = kill_once(dir.path(), trial, delay, &truth);
        println!("trial {trial:2}: killed after {:.3} s, flushed {flushed}, recovered {kept}", delay.as_secs_f64());
        lost += flushed.saturating_sub(kept);
        flushed_total += flushed;
        kept_total += kept;
        unflushed_saved += kept.saturating_sub(flushed);
        let _ = std::fs::remove_file(dir.path().join(format!("kill{trial}.mcap")));
    }
    println!(
        "reliability_kill: {TRIALS} SIGKILL trials, {flushed_total} messages flushed, {kept_total} recovered ({unflushed_saved} beyond the last reported flush), {lost} flushed messages lost"
    );
    assert_eq!(lost, 0);
    assert!(flushed_total > 0, "no trial flushed anything: the kills came too early");
}
