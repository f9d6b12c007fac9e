//! Benchmark of `catbench regress LOG --closed-loop`: a 60 s `flower` flight
//! (recorded by the simulator, 16 topics), flown again as a baseline and a
//! candidate (0.3× gains) over 5 seeds: ten 60 s flights, each replayed.
//!
//! Prints, from one run, medians of 5 runs of each command (child
//! processes; wall time, and user + system CPU of the child):
//! - `catbench replay LOG` (reading and replaying the recording: the floor);
//! - `regress --closed-loop --seeds 1` (two flights);
//! - `regress --closed-loop --seeds 5` (ten flights; target ≤ 2 s wall on 2 cores);
//! - the ratios to the replay.
//!
//! Run with `cargo bench --bench closed_loop` (CARGO_TARGET_DIR as usual).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use datasets::{LogOptions, Scenario, SimConfig, simulate_to_log};

/// User + system CPU of every child waited for so far.
fn children_cpu() -> Duration {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    tv(u.ru_utime) + tv(u.ru_stime)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Median wall and CPU of `runs` runs of `catbench ARGS`; exit code `want`.
fn time_command(args: &[&str], log: &Path, want: i32, runs: usize) -> (Duration, Duration) {
    let exe = env!("CARGO_BIN_EXE_catbench");
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let c0 = children_cpu();
        let start = Instant::now();
        let out = Command::new(exe).arg(args[0]).arg(log).args(&args[1..]).env_remove("RERUN").output().expect("catbench runs");
        wall.push(start.elapsed());
        cpu.push(children_cpu() - c0);
        assert_eq!(out.status.code(), Some(want), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    (median(wall), median(cpu))
}

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let log = dir.path().join("flower60.mcap");
    let scenario = Scenario::builtin("flower").expect("built in");
    let config = SimConfig::for_scenario(&scenario);
    simulate_to_log(scenario, config, &log, LogOptions::new(60.0), |_| {}).expect("log written");
    let gains = dir.path().join("weak.toml");
    std::fs::write(&gains, "[gains]\nkp = 0.2475\nkv = 0.1782\n").expect("gains written");
    let g = gains.to_str().expect("utf-8 path");
    let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    println!("log: 60 s flower, {:.1} MB", size as f64 / 1e6);
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let (rw, rc) = time_command(&["replay", "-q"], &log, 0, 5);
    println!("catbench replay LOG:                    {:>7.1} ms wall {:>7.1} ms CPU", ms(rw), ms(rc));
    let (w1, c1) = time_command(&["regress", "--closed-loop", "--seeds", "1", "--gains", g, "-q"], &log, 1, 5);
    println!("regress --closed-loop --seeds 1:        {:>7.1} ms wall {:>7.1} ms CPU  (2 flights)", ms(w1), ms(c1));
    let (w5, c5) = time_command(&["regress", "--closed-loop", "--seeds", "5", "--gains", g, "-q"], &log, 1, 5);
    println!("regress --closed-loop --seeds 5:        {:>7.1} ms wall {:>7.1} ms CPU  (10 flights; target ≤ 2000 ms wall)", ms(w5), ms(c5));
    println!("ratio seeds 5 / replay:                 {:>7.2} wall {:>7.2} CPU", ms(w5) / ms(rw), ms(c5) / ms(rc));
    println!("CPU per extra flight (seeds 5 − 1) / 8: {:>7.1} ms", (ms(c5) - ms(c1)) / 8.0);
    println!("load average at the end:                {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
}
