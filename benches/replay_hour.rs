//! Benchmark of the replay: a 1-hour, 120 Hz, two-quadrotor flight (864,000
//! mocap poses, synthetic: the flower flown perfectly under 0.5 mm noise).
//!
//! Prints, from one run:
//! - read + decode: record's FlightReader over every message (the floor);
//! - replay + analysis in-process: the log source, association, replay step
//!   and the statistics accumulator with its report (`analysis::StatsSink`);
//! - their ratio (target ≤ 2);
//! - `catbench replay LOG --reference flower --json …` end to end, as a
//!   child process: wall time (target ≤ 1 s) and peak RSS (target ≤ 300 MB).
//!
//! Medians of 5 runs (3 for the command). Run with
//! `cargo bench --bench replay_hour` (CARGO_TARGET_DIR as usual).

use std::ops::ControlFlow;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use analysis::{RunInfo, StatsSink, Window};
use catenary::{EstimatorKind, Gains};
use replay::synthetic::{write_log, SyntheticFlight};
use replay::{AssociationConfig, LogSource, ReferenceSource, ReplayConfig, StepParams};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn read_decode(path: &Path) -> (Duration, u64) {
    let start = Instant::now();
    let reader = record::FlightReader::open(path).expect("log opens");
    let mut poses = 0u64;
    for e in reader {
        if let record::Message::Pose(p) = &e.message {
            poses += 1;
            std::hint::black_box(p.pose.position.x);
        }
    }
    (start.elapsed(), poses)
}

fn replay_and_analyse(path: &Path, cable: catenary::Catenary) -> (Duration, u64) {
    let start = Instant::now();
    let mut source = LogSource::open(path, record::TopicMap::default()).expect("log opens");
    let cfg = ReplayConfig {
        step: StepParams { cable, gains: Gains::paper_defaults(), estimator: EstimatorKind::General },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Trajectory(datasets::builtin("flower").expect("built in")),
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
    };
    let mut stats = StatsSink::new(Window::all());
    let summary = replay::run(&mut source, &cfg, &mut [&mut stats], &mut |_, _| ControlFlow::Continue(())).expect("replay runs");
    let report = stats.report(&RunInfo { title: "bench".into(), estimator: "general".into(), params: vec![] }).expect("stats");
    std::hint::black_box(report.errors.z.std);
    (start.elapsed(), summary.frames)
}

/// Peak RSS of the largest child waited for so far, bytes.
fn children_max_rss() -> u64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    u.ru_maxrss as u64 * 1024
}

fn self_peak_rss() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok()).unwrap_or(0)
        * 1024
}

fn main() {
    // `cargo bench` passes --bench; nothing else to parse.
    let dir = tempfile::tempdir().expect("temp dir");
    let log = dir.path().join("hour.mcap");
    let mut flight = SyntheticFlight::flower(3600.0);
    flight.setpoints = false;
    flight.truth = false;
    let start = Instant::now();
    let samples = write_log(&log, &flight).expect("log written");
    let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    println!("log: {samples} samples of A, {} poses, {:.1} MB (zstd), written in {:.2} s", 2 * samples, size as f64 / 1e6, start.elapsed().as_secs_f64());

    let mut read = Vec::new();
    let mut replayed = Vec::new();
    let (mut poses, mut frames) = (0, 0);
    for _ in 0..5 {
        let (t, n) = read_decode(&log);
        read.push(t);
        poses = n;
        let (t, n) = replay_and_analyse(&log, flight.cable);
        replayed.push(t);
        frames = n;
    }
    let (r, p) = (median(read), median(replayed));
    println!("read + decode:             {:>7.1} ms  ({poses} poses)", r.as_secs_f64() * 1e3);
    println!("replay + analysis (lib):   {:>7.1} ms  ({frames} frames)", p.as_secs_f64() * 1e3);
    println!("ratio replay / read:       {:>7.2}", p.as_secs_f64() / r.as_secs_f64());
    println!("bench process peak RSS:    {:>7.1} MB", self_peak_rss() as f64 / 1e6);

    let exe = env!("CARGO_BIN_EXE_catbench");
    let json = dir.path().join("stats.json");
    let mut wall = Vec::new();
    for _ in 0..3 {
        let start = Instant::now();
        let out = Command::new(exe)
            .arg("replay")
            .arg(&log)
            .args(["--reference", "flower", "-q", "--json"])
            .arg(&json)
            .output()
            .expect("catbench runs");
        wall.push(start.elapsed());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    println!("catbench replay (command): {:>7.1} ms wall", median(wall).as_secs_f64() * 1e3);
    println!("catbench replay peak RSS:  {:>7.1} MB", children_max_rss() as f64 / 1e6);
}
