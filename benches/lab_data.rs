//! Benchmark of lab data: a 1-hour two-quadrotor flight (864,000
//! PoseStamped at 2 × 120 Hz) that rosbags wrote, not catbench
//! (`benches/lab_bags.py`), in three containers: rosbag2 MCAP
//! (uncompressed), rosbag2 sqlite3 and a ROS 1 bag, with a 100 Hz CSV
//! reference.
//!
//! Prints, from one run (medians of 5, the command of 7):
//! - read + decode of each container through `record::FlightReader`, and
//!   each one's ratio to MCAP (target ≤ 1.5);
//! - the decode-only floor: `mcap::MessageStream` over a memory map, the
//!   position pulled out of each CDR payload at fixed offsets,
//!   single-threaded;
//! - `catbench replay` end to end on each container as a new user runs it
//!   (topic flags, the CSV reference), and the MCAP one's ratio to the
//!   floor (target ≤ 2).
//!
//! Run with `cargo bench --bench lab_data` (CATBENCH_PYTHON names a Python
//! with rosbags; the bags are made once under the target directory).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const TOPICS: [&str; 4] = ["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose"];

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn time_n<T>(n: usize, mut f: impl FnMut() -> T) -> (T, Duration) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..n {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed());
    }
    (last.expect("n > 0"), median(times))
}

/// The bags, made by rosbags once.
fn bags() -> PathBuf {
    common::lab_bags(false)
}

/// Every pose through the flight reader, as replay reads them.
fn read_decode(path: &Path) -> u64 {
    let map = record::TopicMap::default().with_topic(record::Stream::PoseA, "/cf1/pose").with_topic(record::Stream::PoseB, "/cf2/pose");
    let reader = record::FlightReader::with_map(path, map).expect("opens").only_streams(&[record::Stream::PoseA, record::Stream::PoseB]);
    let mut n = 0;
    for e in reader {
        if let record::Message::Pose(p) = &e.message {
            n += 1;
            std::hint::black_box(p.pose.position.x);
        }
    }
    n
}

/// The floor: MessageStream over a memory map, positions at fixed offsets
/// (encapsulation 4 + stamp 8 + "world" string 4 + 6, padded to 8: x at 28).
fn floor(mcap_file: &Path) -> u64 {
    let file = std::fs::File::open(mcap_file).expect("opens");
    // SAFETY: read-only map of a file nobody writes during the bench.
    let map = unsafe { memmap2::Mmap::map(&file) }.expect("maps");
    let mut n = 0;
    let mut sum = 0.0;
    for m in mcap::MessageStream::new(&map).expect("mcap") {
        let m = m.expect("message");
        let d = &m.data;
        for k in 0..3 {
            let at = 28 + 8 * k;
            sum += f64::from_le_bytes(d[at..at + 8].try_into().expect("8 bytes"));
        }
        n += 1;
    }
    std::hint::black_box(sum);
    n
}

fn replay_command(input: &Path, dir: &Path) -> Duration {
    let exe = Path::new(env!("CARGO_BIN_EXE_catbench"));
    let (_, t) = time_n(7, || {
        let out = Command::new(exe)
            .arg("replay")
            .arg(input)
            .args(TOPICS)
            .args(["--cable-length", "2", "--cable-mass", "0.056", "-q", "--json", "/dev/null", "--reference"])
            .arg(dir.join("ref.csv"))
            .output()
            .expect("catbench runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    });
    t
}

fn main() {
    let dir = bags();
    let containers = [("rosbag2 MCAP", dir.join("mcap")), ("rosbag2 sqlite3", dir.join("sqlite3")), ("ROS 1 bag", dir.join("ros1.bag"))];
    let mut base = None;
    for (name, path) in &containers {
        let (n, t) = time_n(5, || read_decode(path));
        assert_eq!(n, 864_000, "{name}: every pose decoded");
        let base = *base.get_or_insert(t);
        println!("read+decode {name:16} {:7.1} ms  ×{:.2} of MCAP", t.as_secs_f64() * 1e3, t.as_secs_f64() / base.as_secs_f64());
    }
    let (n, floor_t) = time_n(5, || floor(&dir.join("mcap").join("mcap.mcap")));
    assert_eq!(n, 864_000, "floor: every message");
    println!("floor (MessageStream + fixed offsets) {:7.1} ms", floor_t.as_secs_f64() * 1e3);
    for (name, path) in &containers {
        let t = replay_command(path, &dir);
        println!("catbench replay {name:16} {:7.1} ms  ×{:.2} of the floor", t.as_secs_f64() * 1e3, t.as_secs_f64() / floor_t.as_secs_f64());
    }
}
