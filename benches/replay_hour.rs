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
use replay::{AssociationConfig, LogSource, ReferenceSource, ReplayConfig, StepParams};
use testkit::log::{SyntheticFlight, write_log};

/// CPU time (user + system) of this process so far.
fn cpu_time() -> Duration {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// Runs `f`, returning its result with the wall and CPU time it took.
fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration, Duration) {
    let (w, c) = (Instant::now(), cpu_time());
    let out = f();
    (out, w.elapsed(), cpu_time() - c)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn read_decode(path: &Path) -> u64 {
    let reader = record::FlightReader::open(path).expect("log opens");
    let mut poses = 0u64;
    for e in reader {
        if let record::Message::Pose(p) = &e.message {
            poses += 1;
            std::hint::black_box(p.pose.position.x);
        }
    }
    poses
}

/// The reader stage alone: decode, convert to events, associate.
fn read_associate(path: &Path) -> u64 {
    use replay::Source;
    use replay::associate::{Associated, Associator};
    let mut source = LogSource::open(path, record::TopicMap::default()).expect("log opens");
    // As the replay runs it by default: measuring the mocap noise of both streams.
    let mut asc = Associator::new(AssociationConfig::default()).with_noise_meters(replay::noise::DEFAULT_WINDOW);
    let mut samples = 0u64;
    // As the replay's reader thread does: ready items in bulk into a batch.
    let mut batch = Vec::with_capacity(2048);
    let mut count = |asc: &mut Associator| {
        asc.drain_ready(&mut batch);
        samples += batch.drain(..).filter(|a| matches!(a, Associated::Sample(_))).count() as u64;
    };
    while let Some(Ok(e)) = source.next_event() {
        asc.push(e);
        count(&mut asc);
    }
    asc.finish();
    count(&mut asc);
    samples
}

fn replay_and_analyse(path: &Path, cable: catenary::Catenary) -> u64 {
    let mut source = LogSource::open(path, record::TopicMap::default()).expect("log opens");
    let cfg = ReplayConfig {
        step: StepParams { cable, gains: Gains::paper_defaults(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Trajectory(datasets::builtin("flower").expect("built in")),
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
        load: Default::default(),
    };
    let mut stats = StatsSink::new(Window::all());
    let summary = replay::run(&mut source, &cfg, &mut [&mut stats], &mut |_, _| ControlFlow::Continue(())).expect("replay runs");
    let report = stats.report(&RunInfo { title: "bench".into(), estimator: "general".into(), params: vec![] }).expect("stats");
    std::hint::black_box(report.errors.z.std);
    summary.frames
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
    status.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok()).unwrap_or(0) * 1024
}

fn main() {
    // `cargo bench` passes --bench; nothing else to parse.
    let dir = tempfile::tempdir().expect("temp dir");
    // CATBENCH_BENCH_LOG=PATH keeps the log there (for profiling the command).
    let log = std::env::var_os("CATBENCH_BENCH_LOG").map(std::path::PathBuf::from).unwrap_or_else(|| dir.path().join("hour.mcap"));
    let mut flight = SyntheticFlight::flower(3600.0);
    flight.setpoints = false;
    flight.truth = false;
    let start = Instant::now();
    let samples = write_log(&log, &flight).expect("log written");
    let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    println!("log: {samples} samples of A, {} poses, {:.1} MB (zstd), written in {:.2} s", 2 * samples, size as f64 / 1e6, start.elapsed().as_secs_f64());

    let (mut assoc, mut assoc_cpu, mut associated) = (vec![], vec![], 0);
    for _ in 0..3 {
        let (n, wall, cpu) = timed(|| read_associate(&log));
        associated = n;
        assoc.push(wall);
        assoc_cpu.push(cpu);
    }
    let (mut read, mut read_cpu, mut replayed, mut replayed_cpu) = (vec![], vec![], vec![], vec![]);
    let (mut poses, mut frames) = (0, 0);
    for _ in 0..5 {
        let (n, wall, cpu) = timed(|| read_decode(&log));
        (poses, read, read_cpu) = (n, [read, vec![wall]].concat(), [read_cpu, vec![cpu]].concat());
        let (n, wall, cpu) = timed(|| replay_and_analyse(&log, flight.cable));
        (frames, replayed, replayed_cpu) = (n, [replayed, vec![wall]].concat(), [replayed_cpu, vec![cpu]].concat());
    }
    // The premise: every pose decoded, every sample of A but the first (no
    // B before it) replayed, and the reader stage made the same samples.
    assert_eq!(poses, 2 * samples, "read + decode saw every pose");
    assert_eq!(frames, samples - 1, "the replay made a frame of every sample of A but the first");
    assert_eq!(associated, samples - 1, "the reader stage made the same samples");
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let (r, p, rc, pc) = (median(read), median(replayed), median(read_cpu), median(replayed_cpu));
    println!("read + decode:             {:>7.1} ms wall {:>7.1} ms CPU  ({poses} poses)", ms(r), ms(rc));
    println!("read + associate (stage 1):{:>7.1} ms wall {:>7.1} ms CPU", ms(median(assoc)), ms(median(assoc_cpu)));
    println!("replay + analysis (lib):   {:>7.1} ms wall {:>7.1} ms CPU  ({frames} frames)", ms(p), ms(pc));
    println!("ratio replay / read:       {:>7.2} wall {:>7.2} CPU", ms(p) / ms(r), ms(pc) / ms(rc));
    println!("load average at the end:   {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    println!("bench process peak RSS:    {:>7.1} MB", self_peak_rss() as f64 / 1e6);

    let exe = env!("CARGO_BIN_EXE_catbench");
    let json = dir.path().join("stats.json");
    let mut wall = Vec::new();
    for _ in 0..3 {
        let start = Instant::now();
        let out = Command::new(exe).arg("replay").arg(&log).args(["--reference", "flower", "-q", "--json"]).arg(&json).output().expect("catbench runs");
        wall.push(start.elapsed());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    println!("catbench replay (command): {:>7.1} ms wall", median(wall).as_secs_f64() * 1e3);
    println!("catbench replay peak RSS:  {:>7.1} MB", children_max_rss() as f64 / 1e6);
}
