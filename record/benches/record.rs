//! Recorder and reader figures (not a timed test): prints write throughput,
//! read+decode throughput and `log_*` latency percentiles.
//! Run: `cargo bench -p record --bench record` (add `-- quick` for a short run).
//! `-- db3` runs only the sqlite3-bag figures: 864,000 PoseStamped streamed from
//! a rosbag2 .db3 (written here with rusqlite in rosbag2's layout, or the bag
//! named by `CATBENCH_DB3`) against the same poses from MCAP via `RawReader`
//! (written here, and the file named by `CATBENCH_MCAP`, if any).

use std::time::{Duration, Instant};

use record::msg::{Header, Point, Pose, PoseStamped, Quaternion};
use record::{Container, FlightReader, Logged, Message, Params, RawReader, Recorder, RecorderOptions};

fn pose(i: u64) -> PoseStamped {
    let x = i as f64 * 1e-3;
    PoseStamped {
        header: Header::new(1_700_000_000_000_000_000 + i as i64 * 1_000_000, "world"),
        pose: Pose {
            position: Point { x: x.sin(), y: x.cos(), z: 1.0 + 0.1 * x },
            orientation: Quaternion { x: 0.0, y: 0.0, z: (x / 2.0).sin(), w: (x / 2.0).cos() },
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

/// This thread's CPU time, seconds (steadier than wall time on a shared machine).
fn thread_cpu() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Best of `runs` (wall, thread CPU) timings of `f`, seconds, with its last result.
fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> ((f64, f64), T) {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    let mut out = None;
    for _ in 0..runs {
        let (start, c0) = (Instant::now(), thread_cpu());
        let r = f();
        cpu = cpu.min(thread_cpu() - c0);
        wall = wall.min(start.elapsed().as_secs_f64());
        out = Some(r);
    }
    ((wall, cpu), out.unwrap())
}

/// A rosbag2 (Humble) sqlite3 bag of `n` poses alternating /cf_a/pose and
/// /cf_b/pose, in one transaction, as rosbag2 lays it out.
fn write_db3(path: &std::path::Path, n: u64) {
    let c = rusqlite::Connection::open(path).unwrap();
    c.execute_batch(
        "PRAGMA journal_mode = MEMORY; PRAGMA synchronous = OFF;
         CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (3, 'humble');
         CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO topics VALUES (1, '/cf_a/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');
         INSERT INTO topics VALUES (2, '/cf_b/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');",
    )
    .unwrap();
    let tx = c.unchecked_transaction().unwrap();
    {
        let mut ins = tx.prepare("INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)").unwrap();
        for i in 0..n {
            let data = record::cdr::encode(&pose(i)).unwrap();
            ins.execute((1 + (i % 2) as i64, i as i64 * 1_000, data)).unwrap();
        }
    }
    tx.commit().unwrap();
}

/// The same poses as MCAP (ours: LogWriter, zstd or not).
fn write_mcap(path: &std::path::Path, n: u64, compression: bool) {
    let opts = record::WriterOptions { compression, ..Default::default() };
    let mut w = record::LogWriter::create(path, &opts).unwrap();
    let a = w.channel_for::<PoseStamped>("/cf_a/pose").unwrap();
    let b = w.channel_for::<PoseStamped>("/cf_b/pose").unwrap();
    for i in 0..n {
        let data = record::cdr::encode(&pose(i)).unwrap();
        w.write(if i % 2 == 0 { a } else { b }, i as u32, i * 1_000, i * 1_000, &data).unwrap();
    }
    w.finish().unwrap();
}

/// Messages and payload bytes streamed by a reader's `next_raw`, with a
/// checksum of the payloads (so nothing is optimised away).
macro_rules! drain {
    ($reader:expr) => {{
        let mut r = $reader;
        let (mut n, mut bytes) = (0u64, 0u64);
        while let Some(m) = r.next_raw() {
            n += 1;
            bytes += m.data.len() as u64 + u64::from(m.data[m.data.len() - 1]);
        }
        (n, bytes)
    }};
}

fn db3_figures(quick: bool) {
    let dir = tempfile::tempdir().unwrap();
    let n: u64 = if quick { 172_800 } else { 864_000 };
    let (db3, mcap_zstd, mcap_plain) = (dir.path().join("bench.db3"), dir.path().join("zstd.mcap"), dir.path().join("plain.mcap"));
    let external = std::env::var_os("CATBENCH_DB3").map(std::path::PathBuf::from);
    let db3 = external.clone().unwrap_or_else(|| {
        write_db3(&db3, n);
        db3
    });
    write_mcap(&mcap_zstd, n, true);
    write_mcap(&mcap_plain, n, false);
    let size = |p: &std::path::Path| std::fs::metadata(p).map_or(0, |m| m.len()) as f64 / 1e6;
    println!(
        "db3: {} ({:.1} MB); MCAP zstd {:.1} MB, uncompressed {:.1} MB; {n} poses; best of 7, warm cache",
        db3.display(),
        size(&db3),
        size(&mcap_zstd),
        size(&mcap_plain)
    );
    let runs = 7;
    let report = |what: &str, ((wall, cpu), (m, _)): ((f64, f64), (u64, u64))| {
        println!("  {what:<56} {m} msgs: wall {:>6.1} ms, CPU {:>6.1} ms = {:>5.2} M msg/s", wall * 1e3, cpu * 1e3, m as f64 / cpu / 1e6);
        cpu
    };
    let t_db3 = report("Db3Reader::next_raw (direct page scan, the default)", best_of(runs, || drain!(record::db3::Db3Reader::open(&db3).unwrap())));
    for rows in [256, 1024, 4096, 16384] {
        report(
            &format!("Db3Reader::next_raw, SQLite only, batches of {rows}"),
            best_of(runs, || drain!(record::db3::Db3Reader::open(&db3).unwrap().direct_scan(false).with_batch_rows(rows))),
        );
    }
    for mmap in [0u64, 1 << 40] {
        report(
            &format!("SQLite only, one statement for all rows, mmap {}", if mmap > 0 { "on" } else { "off" }),
            best_of(runs, || {
                // The reader's flags: without NO_MUTEX every column access takes a lock.
                let c = rusqlite::Connection::open_with_flags(&db3, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_NO_MUTEX)
                    .unwrap();
                c.execute_batch(&format!("PRAGMA mmap_size = {mmap};")).unwrap();
                let mut stmt = c.prepare("SELECT id, topic_id, timestamp, data FROM messages ORDER BY id").unwrap();
                let mut rows = stmt.query(()).unwrap();
                let (mut m, mut bytes) = (0u64, 0u64);
                while let Some(row) = rows.next().unwrap() {
                    let (id, topic, t) =
                        (row.get_ref_unwrap(0).as_i64().unwrap(), row.get_ref_unwrap(1).as_i64().unwrap(), row.get_ref_unwrap(2).as_i64().unwrap());
                    let d = row.get_ref_unwrap(3).as_blob().unwrap();
                    m += 1;
                    bytes += d.len() as u64 + u64::from(d[d.len() - 1]) + (id ^ topic ^ t) as u64 % 2;
                }
                (m, bytes)
            }),
        );
    }
    report(
        "Db3Reader::next_raw + cdr::decode",
        best_of(runs, || {
            let mut r = record::db3::Db3Reader::open(&db3).unwrap();
            let (mut m, mut sum) = (0u64, 0u64);
            while let Some(raw) = r.next_raw() {
                let p: PoseStamped = record::cdr::decode(raw.data).unwrap();
                m += 1;
                sum = sum.wrapping_add(p.pose.position.x.to_bits());
            }
            (m, sum)
        }),
    );
    let other_mcap = std::env::var_os("CATBENCH_MCAP").map(std::path::PathBuf::from);
    let mut mcaps =
        vec![("RawReader::next_raw, MCAP zstd (LogWriter)", mcap_zstd.clone()), ("RawReader::next_raw, MCAP uncompressed (LogWriter)", mcap_plain.clone())];
    mcaps.extend(other_mcap.map(|p| ("RawReader::next_raw, CATBENCH_MCAP", p)));
    for (what, path) in &mcaps {
        let t = report(what, best_of(runs, || drain!(RawReader::open(path).unwrap())));
        println!("    Db3Reader CPU / this = {:.2}x", t_db3 / t);
    }
    if external.is_none() {
        report(
            "RawReader::next_raw + cdr::decode, MCAP zstd",
            best_of(runs, || {
                let mut r = RawReader::open(&mcap_zstd).unwrap();
                let (mut m, mut sum) = (0u64, 0u64);
                while let Some(raw) = r.next_raw() {
                    let p: PoseStamped = record::cdr::decode(raw.data).unwrap();
                    m += 1;
                    sum = sum.wrapping_add(p.pose.position.x.to_bits());
                }
                (m, sum)
            }),
        );
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    if std::env::args().any(|a| a == "db3") {
        db3_figures(quick);
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    let scale = if quick { 0.2 } else { 1.0 };

    let n = (3_000_000.0 * scale) as u64;
    let flat = flat_out_write(&path, n);
    println!("write, flat out (no loss, waits on a full queue): {n} PoseStamped, {:.2} M msg/s", flat / 1e6);
    let alone = writer_alone(&path, n);
    println!("write, LogWriter alone (one thread, pre-encoded): {:.2} M msg/s", alone / 1e6);
    let (written, dropped, rate) = paced_write(&path, 1_000_000.0, 3.0 * scale);
    println!("write, paced at 1.0 M msg/s for {:.1} s: {written} written, {dropped} dropped, {:.2} M msg/s achieved", 3.0 * scale, rate / 1e6);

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
