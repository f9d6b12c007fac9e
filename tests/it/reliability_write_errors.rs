//! Promise 2 of docs/RELIABILITY.md: a full disk or failing writes reach
//! the caller as an error, and what was written before stays recoverable.
//! Through the library (`record::Recorder` on `/dev/full` and on a 512 KiB
//! tmpfs that fills up) and through the binary (`simulate -o /dev/full`).

use crate::reliability;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use record::{Params, Recorder, RecorderOptions, msg, topics};

fn pose(i: u64) -> msg::PoseStamped {
    let mut p = msg::PoseStamped { header: msg::Header::new(i as i64 * 1_000_000, topics::WORLD_FRAME), ..Default::default() };
    p.pose.position.x = i as f64 * 1e-3;
    p.pose.orientation.w = 1.0;
    p
}

fn options() -> RecorderOptions {
    let mut o = RecorderOptions { flush_interval: Duration::from_millis(5), ..RecorderOptions::default() };
    o.writer.chunk_size = 16 << 10;
    o
}

#[test]
fn a_recorder_on_dev_full_fails_with_an_error_naming_the_file() {
    let err = match Recorder::create("/dev/full", &Params::new(), options()) {
        Err(e) => e,
        Ok(rec) => {
            // If the header fitted a buffer, the first flush must fail.
            let start = Instant::now();
            let mut i = 0;
            let e = loop {
                if let Err(e) = rec.log_pose_a(&pose(i), i) {
                    break Some(e);
                }
                i += 1;
                if start.elapsed() > Duration::from_secs(5) {
                    break None;
                }
                if i.is_multiple_of(100) {
                    std::thread::sleep(Duration::from_millis(2));
                }
            };
            let fin = rec.finish();
            e.or_else(|| fin.err()).expect("writing to /dev/full must fail")
        }
    };
    let text = err.to_string();
    assert!(text.contains("/dev/full"), "error does not name the file: {text}");
    println!("/dev/full: {text}");
}

#[test]
fn simulate_onto_dev_full_exits_2_with_one_line() {
    let out = Command::new(reliability::bin()).args(["-q", "simulate", "--scenario", "hover", "--duration", "1", "-o", "/dev/full"]).output().expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(err.contains("/dev/full"), "{err}");
}

/// Mount a small tmpfs on `dir`; false (with a note) where mounting is not
/// permitted, a failure under CI.
fn mount_tmpfs(dir: &Path, size: &str) -> bool {
    let ok = Command::new("mount").args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"]).arg(dir).status().is_ok_and(|s| s.success());
    if !ok {
        assert!(std::env::var_os("CI").is_none(), "cannot mount a tmpfs (needs root) and CI is set");
        println!("note: cannot mount a tmpfs here (needs root); the full-disk test is skipped");
    }
    ok
}

struct Unmount<'a>(&'a Path);
impl Drop for Unmount<'_> {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.0).status();
    }
}

#[test]
fn a_full_disk_surfaces_as_an_error_and_the_flushed_part_recovers() {
    let outer = tempfile::tempdir().expect("tempdir");
    let mnt = outer.path().join("small");
    std::fs::create_dir(&mnt).expect("mkdir");
    if !mount_tmpfs(&mnt, "512k") {
        return;
    }
    let _guard = Unmount(&mnt);
    let log = mnt.join("flight.mcap");
    let rec = Recorder::create(&log, &Params::new(), options()).expect("create on the tmpfs");
    let start = Instant::now();
    let mut i = 0u64;
    let mut flushed_before_error: u64;
    let error = loop {
        flushed_before_error = rec.flushed();
        match rec.log_pose_a(&pose(i), i) {
            Err(e) => break Some(e),
            Ok(_) => i += 1,
        }
        if i.is_multiple_of(200) {
            std::thread::sleep(Duration::from_millis(1));
        }
        if start.elapsed() > Duration::from_secs(20) {
            break None;
        }
    };
    let finish = rec.finish();
    let error = error.map(|e| e.to_string()).or_else(|| finish.as_ref().err().map(|e| e.to_string()));
    let error = error.expect("a disk that fills up must surface as an error");
    assert!(finish.is_err(), "finish() succeeded on a full disk");
    assert!(error.contains("flight.mcap"), "the error does not name the file: {error}");
    assert!(flushed_before_error > 100, "only {flushed_before_error} messages flushed before the disk filled");

    // Copy the broken file off the full disk and recover it.
    let broken = outer.path().join("broken.mcap");
    std::fs::copy(&log, &broken).expect("copy");
    let fixed = outer.path().join("fixed.mcap");
    let report = record::recover(&broken, &fixed).expect("recover the log of the full disk");
    assert!(report.kept >= flushed_before_error, "{} flushed before the error, {} recovered", flushed_before_error, report.kept);
    let (got, damage) = reliability::raw_messages(&fixed);
    assert!(damage.is_clean());
    for (k, m) in got.iter().enumerate() {
        let p: msg::PoseStamped = record::cdr::decode(&m.data).expect("decode");
        assert_eq!(p, pose(k as u64), "recovered message {k} differs from the one logged");
    }
    println!(
        "full disk (512 KiB tmpfs): error after {i} messages logged ({flushed_before_error} flushed): {error}; recovered {} ({})",
        report.kept,
        report.damage.summary()
    );
}
