//! Write errors reach the caller. A full device (`/dev/full`; missing: the
//! check is skipped with a note, unless `CI` is set) fails at `create`. A file-size limit hit mid-recording (RLIMIT_FSIZE in a child
//! process, the way a full disk fails a write) makes the error stick: later
//! `log_*` calls and `finish()` return it, and what was flushed before stays
//! recoverable.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use record::msg::{Header, PointStamped};
use record::{FlightReader, Params, RecordError, Recorder, RecorderOptions, recover};

#[test]
fn a_full_device_fails_at_create() {
    if !Path::new("/dev/full").exists() {
        // Linux has it; CI runs on Linux, so there its absence is a failure.
        assert!(std::env::var_os("CI").is_none(), "/dev/full is missing and CI is set: the full-device check cannot be skipped");
        eprintln!("note: no /dev/full: skipping the full-device check");
        return;
    }
    let e = Recorder::create("/dev/full", &Params::new(), RecorderOptions::default()).err().expect("writing to /dev/full fails");
    assert!(matches!(e, RecordError::Write(_)), "{e:?}");
    assert!(e.to_string().contains("/dev/full"), "{e}");
}

fn point(i: u64) -> PointStamped {
    PointStamped { header: Header::new(i as i64, "world"), point: record::msg::Point { x: i as f64, y: 0.5, z: -1.0 } }
}

fn child(path: &Path) {
    // Writes beyond 256 KiB fail with EFBIG (SIGXFSZ ignored), like a full disk.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
        let lim = libc::rlimit { rlim_cur: 256 << 10, rlim_max: 256 << 10 };
        assert_eq!(libc::setrlimit(libc::RLIMIT_FSIZE, &lim), 0);
    }
    let mut opts = RecorderOptions { flush_interval: Duration::from_millis(5), ..Default::default() };
    opts.writer.compression = false; // grow the file fast
    let rec = Recorder::create(path, &Params::new(), opts).unwrap();
    let mut i = 0u64;
    let err = loop {
        match rec.log_lowest_point(&point(i), i) {
            Ok(_) => i += 1,
            Err(e) => break e,
        }
        if i.is_multiple_of(200) {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(i < 10_000_000, "the size limit never hit");
    };
    let flushed = rec.flushed();
    // The error sticks: the next call fails too, and so does finish().
    assert!(rec.log_lowest_point(&point(i), i).is_err());
    let fin = rec.finish();
    println!("\nerror {err}");
    println!("flushed {flushed}");
    println!("finish {}", if fin.is_err() { "err" } else { "ok" });
}

#[test]
fn a_write_error_sticks_and_what_was_flushed_is_recoverable() {
    if let Some(path) = std::env::var_os("RECORD_WRITE_ERROR_CHILD") {
        child(Path::new(&path));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("limited.mcap");
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "write_errors::a_write_error_sticks_and_what_was_flushed_is_recoverable", "--nocapture", "--test-threads=1"])
        .env("RECORD_WRITE_ERROR_CHILD", &path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "child failed: {stdout}{}", String::from_utf8_lossy(&out.stderr));
    // libtest may print its "test … " prefix on the child's first line.
    let field = |k: &str| stdout.lines().find_map(|l| l.split_once(k).map(|(_, v)| v.to_string())).unwrap_or_else(|| panic!("no {k} in {stdout}"));
    let err = field("error ");
    assert!(err.contains("write failed") && err.contains("limited.mcap") && err.contains("File too large"), "{err}");
    assert_eq!(field("finish "), "err");
    let flushed: u64 = field("flushed ").parse().unwrap();
    assert!(flushed > 1000, "{stdout}");

    let fixed = dir.path().join("fixed.mcap");
    let report = recover(&path, &fixed).unwrap();
    assert!(report.kept >= flushed, "kept {} < flushed {flushed}", report.kept);
    for (n, e) in FlightReader::open(&fixed).unwrap().enumerate() {
        assert_eq!(e.message, record::Message::Point(point(n as u64)));
    }
}
