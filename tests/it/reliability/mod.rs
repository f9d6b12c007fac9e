//! Helpers shared by the `reliability_*` integration tests: a seeded
//! generator, the binary under test, a time-bounded child run, and raw
//! message streams to compare logs by.

#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wait_timeout::ChildExt;

/// The catbench binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_catbench")
}

/// A seeded generator (ChaCha8) for picking offsets and delays; its seed is
/// printed so that a failing run can be repeated.
pub struct Rng(ChaCha8Rng);

impl Rng {
    /// Seeded from `CATBENCH_SEED` if set, else from the clock (printed, so
    /// a failing run can be repeated).
    pub fn from_env_or_time(test: &str) -> Rng {
        let seed = std::env::var("CATBENCH_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(1));
        println!("{test}: seed {seed} (repeat with CATBENCH_SEED={seed})");
        Rng::seeded(seed)
    }
    pub fn seeded(seed: u64) -> Rng {
        Rng(ChaCha8Rng::seed_from_u64(seed))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0.random()
    }
    /// Uniform in `0..n` (`0` when `n` is 0).
    pub fn below(&mut self, n: u64) -> u64 {
        self.0.random_range(0..n.max(1))
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.0.random::<f64>()
    }
}

/// How a bounded child run ended.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    pub timed_out: bool,
    pub elapsed: Duration,
}

/// Run `catbench args…` (quiet) with a time bound; a run past the bound is
/// killed and reported as `timed_out`.
pub fn run_bounded(args: &[&std::ffi::OsStr], bound: Duration) -> Run {
    let start = Instant::now();
    let dir = tempfile::tempdir().expect("tempdir");
    let (out_path, err_path) = (dir.path().join("out"), dir.path().join("err"));
    let mut child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("spawn catbench");
    let (code, timed_out) = match child.wait_timeout(bound).expect("wait") {
        Some(status) => (status.code(), false),
        None => {
            let _ = child.kill();
            let _ = child.wait();
            (None, true)
        }
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    Run { code, stdout: read(&out_path), stderr: read(&err_path), timed_out, elapsed: start.elapsed() }
}

/// Run `cmd` to its end, its stdout and stderr captured (through files, so a
/// chatty child never blocks on a full pipe); past `bound` it is killed and
/// the test fails naming `what`. The bound catches a hang, not a slow run:
/// give it ample room.
pub fn output_within(cmd: &mut Command, bound: Duration, what: &str) -> Output {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out_path, err_path) = (dir.path().join("out"), dir.path().join("err"));
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let status = match child.wait_timeout(bound).expect("wait") {
        Some(status) => status,
        None => {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {bound:?}, killed (a hang)");
        }
    };
    let read = |p: &Path| std::fs::read(p).unwrap_or_default();
    Output { status, stdout: read(&out_path), stderr: read(&err_path) }
}

/// [`run_bounded`] without the time bound's bookkeeping, for setup steps.
pub fn run_ok(args: &[&str]) -> Output {
    let out = Command::new(bin()).args(args).output().expect("run catbench");
    assert!(out.status.success(), "catbench {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// One message as the file holds it: topic, sequence, log time, CDR bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMsg {
    pub topic: String,
    pub sequence: u32,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// Every message of a log in file order, and the reader's damage report.
pub fn raw_messages(path: &Path) -> (Vec<RawMsg>, record::Damage) {
    let mut r = record::RawReader::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = Vec::new();
    while let Some(m) = r.next_raw() {
        out.push(RawMsg { topic: m.channel.topic.clone(), sequence: m.sequence, log_time: m.log_time, data: m.data.to_vec() });
    }
    (out, r.damage().clone())
}

/// Start the child with SIGHUP ignored, as `nohup` does.
pub fn ignore_sighup(cmd: &mut std::process::Command) {
    use std::os::unix::process::CommandExt as _;
    // SAFETY: signal(2) is async-signal-safe, as pre_exec requires.
    unsafe {
        cmd.pre_exec(|| {
            libc::signal(libc::SIGHUP, libc::SIG_IGN);
            Ok(())
        });
    }
}

/// Give `cmd` the default dispositions of SIGINT, SIGTERM and SIGHUP, whatever the
/// test runner inherited: a shell's background job (`&`, `nohup`) ignores
/// SIGINT, and an ignored signal would stay ignored in the child.
pub fn default_signals(cmd: &mut std::process::Command) {
    use std::os::unix::process::CommandExt as _;
    // SAFETY: signal(2) is async-signal-safe, as pre_exec requires.
    unsafe {
        cmd.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
            libc::signal(libc::SIGHUP, libc::SIG_DFL);
            Ok(())
        });
    }
}

/// `check(i, item)` for every item, on 2 to 4 threads taking the next item
/// as they finish one (damaged copies run a child each: slow ones do not
/// hold the rest back).
pub fn for_each_parallel<T: Sync>(items: &[T], check: impl Fn(usize, &T) + Sync) {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let workers = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(2).clamp(2, 4);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    check(i, item);
                }
            });
        }
    });
}
