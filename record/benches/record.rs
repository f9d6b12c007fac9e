//! Recorder and reader figures (not a timed test): prints write throughput,
//! read+decode throughput and `log_*` latency percentiles.
//! Run: `cargo bench -p record --bench record` (add `-- quick` for a short run).

use std::time::{Duration, Instant};

use record::msg::{Header, Point, Pose, PoseStamped, Quaternion};
use record::{FlightReader, Logged, Message, Params, RawReader, Recorder, RecorderOptions};

fn pose(i: u64) -> PoseStamped {
    let x = i as f64 * 1e-3;
    PoseStamped {
        header: Header::new(1_700_000_000_000_000_000 + i as i64 * 1_000_000, "world"),
        pose: Pose {
            position: Point {
                x: x.sin(),
                y: x.cos(),
                z: 1.0 + 0.1 * x,
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: (x / 2.0).sin(),
                w: (x / 2.0).cos(),
            },
        },
    }
}

/// Log at `rate` messages/s for `secs` seconds, paced by the clock in bursts
/// of one millisecond's worth (the producer sleeps between bursts, as a real
/// one would); returns (written, dropped, achieved rate).
fn paced_write(path: &std::path::Path, rate: f64, secs: f64) -> (u64, u64, f64) {
    let rec = Recorder::create(path, &Params::new(), RecorderOptions::default()).unwrap();
    let n = (rate * secs) as u64;
    let start = Instant::now();
    let mut msg = pose(0);
    let burst = (rate / 1000.0).max(1.0) as u64;
    for i in 0..n {
        if i % burst == 0 {
            let due = start + Duration::from_secs_f64(i as f64 / rate);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        msg.header.stamp_ns += 1_000;
        msg.pose.position.x = i as f64;
        rec.log_pose_a(&msg, i).unwrap();
    }
    let stats = rec.finish().unwrap();
    let elapsed = start.elapsed().as_secs_f64();
    (stats.written, stats.dropped, stats.written as f64 / elapsed)
}

/// Log as fast as possible; on a full queue wait for space (so nothing is
/// lost) — measures what the writer thread sustains end to end.
fn flat_out_write(path: &std::path::Path, n: u64) -> f64 {
    let rec = Recorder::create(path, &Params::new(), RecorderOptions::default()).unwrap();
    let start = Instant::now();
    let mut msg = pose(0);
    let mut i = 0;
    while i < n {
        msg.header.stamp_ns += 1_000;
        match rec.log_pose_a(&msg, i).unwrap() {
            Logged::Queued => i += 1,
            Logged::Dropped => std::thread::yield_now(),
        }
    }
    let stats = rec.finish().unwrap();
    assert_eq!(stats.written, n);
    n as f64 / start.elapsed().as_secs_f64()
}

/// The writer thread's work alone: pre-encoded messages into a LogWriter.
fn writer_alone(path: &std::path::Path, n: u64) -> f64 {
    let mut w = record::LogWriter::create(path, &Default::default()).unwrap();
    let id = w.channel_for::<PoseStamped>("/cf_a/pose").unwrap();
    let data = record::cdr::encode(&pose(1)).unwrap();
    let start = Instant::now();
    for i in 0..n {
        w.write(id, i as u32, i, i, &data).unwrap();
    }
    w.finish().unwrap();
    n as f64 / start.elapsed().as_secs_f64()
}

fn read_decode(path: &std::path::Path) -> (u64, f64, f64) {
    let start = Instant::now();
    let mut n = 0u64;
    let mut sum = 0.0;
    for e in FlightReader::open(path).unwrap() {
        if let Message::Pose(p) = e.message {
            sum += p.pose.position.x;
            n += 1;
        }
    }
    let typed = n as f64 / start.elapsed().as_secs_f64();
    let start = Instant::now();
    let mut r = RawReader::open(path).unwrap();
    let mut m = 0u64;
    while let Some(raw) = r.next_raw() {
        let p: PoseStamped = record::cdr::decode(raw.data).unwrap();
        sum -= p.pose.position.x;
        m += 1;
    }
    assert_eq!(m, n);
    assert!(sum.abs() < 1e-3);
    (n, typed, m as f64 / start.elapsed().as_secs_f64())
}

/// 1 kHz control loop logging one flight step (15 messages) per tick while the
/// writer flushes every 100 ms; returns per-call latencies in µs.
fn latency(path: &std::path::Path, ticks: u64) -> Vec<f64> {
    let rec = Recorder::create(path, &Params::new(), RecorderOptions::default()).unwrap();
    let mut lat = Vec::with_capacity(ticks as usize * 15);
    let start = Instant::now();
    let mut msg = pose(0);
    for i in 0..ticks {
        let due = start + Duration::from_millis(i);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        for k in 0..15 {
            msg.header.stamp_ns += 1;
            let topic = ["/cf_a/pose", "/cf_b/pose", "/sim/cf_a/pose"][k % 3];
            let t0 = Instant::now();
            rec.log(topic, &msg, i).unwrap();
            lat.push(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    let stats = rec.finish().unwrap();
    assert_eq!(stats.dropped, 0);
    assert!(stats.flushes >= ticks / 100);
    lat.sort_by(f64::total_cmp);
    lat
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    let scale = if quick { 0.2 } else { 1.0 };

    let n = (3_000_000.0 * scale) as u64;
    let flat = flat_out_write(&path, n);
    println!(
        "write, flat out (no loss, waits on a full queue): {n} PoseStamped, {:.2} M msg/s",
        flat / 1e6
    );
    let alone = writer_alone(&path, n);
    println!(
        "write, LogWriter alone (one thread, pre-encoded): {:.2} M msg/s",
        alone / 1e6
    );
    let (written, dropped, rate) = paced_write(&path, 1_000_000.0, 3.0 * scale);
    println!(
        "write, paced at 1.0 M msg/s for {:.1} s: {written} written, {dropped} dropped, {:.2} M msg/s achieved",
        3.0 * scale,
        rate / 1e6
    );

    let size = std::fs::metadata(&path).unwrap().len();
    let (count, typed, raw) = read_decode(&path);
    println!(
        "read+decode: {count} PoseStamped ({:.1} MB zstd): FlightReader {:.2} M msg/s; RawReader + cdr::decode {:.2} M msg/s",
        size as f64 / 1e6,
        typed / 1e6,
        raw / 1e6
    );

    let ticks = (10_000.0 * scale) as u64;
    let lat = latency(&path, ticks);
    println!(
        "log latency at 1 kHz × 15 msgs, flushing every 100 ms ({} calls): p50 {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs, max {:.1} µs",
        lat.len(),
        pct(&lat, 0.5),
        pct(&lat, 0.99),
        pct(&lat, 0.999),
        lat[lat.len() - 1]
    );
}
