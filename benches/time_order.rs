//! Benchmark of time order: the lab bench's hour (`benches/lab_bags.py`:
//! 864,000 PoseStamped that rosbags wrote, with a 100 Hz CSV reference) in
//! each container, written in time order and written topic by topic (all
//! of /cf1/pose's messages, then all of /cf2/pose's).
//!
//! Prints, from one run, for each container: `catbench replay`'s median
//! wall time (7 runs, ordered and by-topic alternating) and peak RSS of
//! each, and the by-topic run's ratios to the ordered one (target: peak
//! RSS ≤ 2×). The replays' `--json` must agree, checked here too: a bench
//! of a wrong answer would measure nothing.
//!
//! With `CATBENCH_BASELINE=EXE` (another build's `catbench`, e.g. one from
//! before the merge readers), that binary replays the ordered bag too, in
//! the same alternation, and the ordered run's ratio to it is printed: the
//! cost of time order to a file already in order.
//!
//! Run with `cargo bench --bench time_order` (CATBENCH_PYTHON names a
//! Python with rosbags; the bags are made once under the target directory).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The hour's bags written by `lab_bags.py` (with `--by-topic`, topic by topic).
fn bags(by_topic: bool) -> PathBuf {
    common::lab_bags(by_topic)
}

/// One `catbench replay` of `input`: wall time and peak RSS (bytes), its
/// `--json` written to `json`. The child is reaped by `wait4`, for its own
/// rusage (std's `wait` gives none), so clippy cannot see the wait.
#[allow(clippy::zombie_processes)]
fn replay(exe: &Path, input: &Path, reference: &Path, json: &Path) -> (Duration, u64) {
    let t = Instant::now();
    let child = Command::new(exe)
        .arg("replay")
        .arg(input)
        .args(["--pose-a", "/cf1/pose", "--pose-b", "/cf2/pose", "--cable-length", "2", "--cable-mass", "0.056", "-q", "--json"])
        .arg(json)
        .arg("--reference")
        .arg(reference)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("catbench runs");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: wait4 writes only the status and the struct it is given; the
    // child is ours and waited for once, here.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    let wall = t.elapsed();
    assert_eq!(waited, pid, "wait4");
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "{} failed", input.display());
    (wall, usage.ru_maxrss as u64 * 1024)
}

fn median<T: Ord + Copy>(mut v: Vec<T>) -> T {
    v.sort();
    v[v.len() / 2]
}

/// The replay's statistics, without what names the input.
fn statistics(json: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(json).expect("json written")).expect("json parses");
    let obj = v.as_object_mut().expect("an object");
    for key in ["log", "input", "files", "format", "time_order", "source"] {
        obj.remove(key);
    }
    v
}

fn main() {
    let (ordered, by_topic) = (bags(false), bags(true));
    let reference = ordered.join("ref.csv");
    let exe = Path::new(env!("CARGO_BIN_EXE_catbench"));
    let baseline = std::env::var_os("CATBENCH_BASELINE").map(PathBuf::from);
    let tmp = tempfile::tempdir().expect("temp dir");
    let (ja, jb, j0) = (tmp.path().join("ordered.json"), tmp.path().join("by_topic.json"), tmp.path().join("baseline.json"));
    print!("{:16} {:>12} {:>12} {:>7} {:>10} {:>10} {:>7}", "container", "ordered ms", "by-topic ms", "ratio", "ordered MB", "by-topic MB", "ratio");
    println!("{}", if baseline.is_some() { format!(" {:>12} {:>7} {:>12}", "baseline ms", "ratio", "baseline MB") } else { String::new() });
    for (name, file) in [("rosbag2 MCAP", "mcap"), ("rosbag2 sqlite3", "sqlite3"), ("ROS 1 bag", "ros1.bag")] {
        let (mut a, mut b, mut base) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..7 {
            a.push(replay(exe, &ordered.join(file), &reference, &ja));
            b.push(replay(exe, &by_topic.join(file), &reference, &jb));
            if let Some(old) = &baseline {
                base.push(replay(old, &ordered.join(file), &reference, &j0));
            }
        }
        assert_eq!(statistics(&ja), statistics(&jb), "{name}: the by-topic bag replays as the ordered one");
        let ms = |v: &[(Duration, u64)]| median(v.iter().map(|x| x.0).collect()).as_secs_f64() * 1e3;
        let mb = |v: &[(Duration, u64)]| median(v.iter().map(|x| x.1).collect()) as f64 / 1e6;
        let (ta, tb, ra, rb) = (ms(&a), ms(&b), mb(&a), mb(&b));
        print!("{name:16} {ta:12.1} {tb:12.1} {:>7} {ra:10.1} {rb:10.1} {:>7}", format!("×{:.2}", tb / ta), format!("×{:.2}", rb / ra));
        if base.is_empty() {
            println!();
        } else {
            // What this build adds to `--json` since (how the stamps were read) aside.
            let added = |j: &Path| {
                let mut v = statistics(j);
                v.as_object_mut().expect("an object").remove("stamps");
                v
            };
            assert_eq!(added(&ja), added(&j0), "{name}: the baseline replays the ordered bag as this build does");
            let (t0, r0) = (ms(&base), mb(&base));
            println!(" {t0:12.1} {:>7} {r0:12.1}", format!("×{:.2}", ta / t0));
        }
    }
}
