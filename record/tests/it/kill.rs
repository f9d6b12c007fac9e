//! A recorder killed with SIGKILL mid-write loses at most the messages logged
//! since its last flush. The test re-runs its own binary as the recording
//! child (env `RECORD_KILL_CHILD`); the child logs PoseStamped at ~2 kHz and
//! prints `flushed N` whenever the recorder's flushed count moves; the parent
//! kills it at a random moment, then checks that every message counted as
//! flushed is in the file, intact and in order, and that `recover` keeps them.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use record::msg::{Header, Point, Pose, PoseStamped, Quaternion};
use record::{FlightReader, Message, Recorder, RecorderOptions, recover};

fn pose(i: u64) -> PoseStamped {
    let x = i as f64;
    PoseStamped {
        header: Header::new(i as i64 * 500_000, "world"),
        pose: Pose { position: Point { x, y: -x / 7.0, z: x.sqrt() }, orientation: Quaternion::default() },
    }
}

fn child(path: &Path) {
    let opts = RecorderOptions { flush_interval: Duration::from_millis(50), ..Default::default() };
    let rec = Recorder::create(path, &record::Params::new(), opts).unwrap();
    let start = Instant::now();
    let mut last = 0;
    for i in 0u64.. {
        rec.log_pose_a(&pose(i), i).unwrap();
        let f = rec.flushed();
        if f != last {
            println!("flushed {f}");
            last = f;
        }
        // Pace at 2 kHz of wall-clock time.
        let due = start + Duration::from_micros(500 * (i + 1));
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
}

#[test]
fn sigkill_loses_at_most_the_last_flush_interval() {
    if let Some(path) = std::env::var_os("RECORD_KILL_CHILD") {
        child(Path::new(&path));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let seed = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos() as u64;
    for trial in 0..4u64 {
        let path = dir.path().join(format!("killed{trial}.mcap"));
        let mut cmd = Command::new(std::env::current_exe().unwrap());
        cmd.args(["--exact", "kill::sigkill_loses_at_most_the_last_flush_interval", "--nocapture", "--test-threads=1"]);
        let mut proc = cmd.env("RECORD_KILL_CHILD", &path).stdout(Stdio::piped()).stderr(Stdio::null()).spawn().unwrap();
        // Kill after a random number (3..=12) of flushes, mid-interval.
        let target = 3 + (seed.wrapping_mul(2654435761).wrapping_add(trial * 7919) >> 7) % 10;
        let mut lines = BufReader::new(proc.stdout.take().unwrap()).lines();
        let mut flushed = 0u64;
        let mut seen = 0;
        while seen < target {
            let line = lines.next().expect("child ended early").unwrap();
            if let Some(n) = line.strip_prefix("flushed ") {
                flushed = n.parse().unwrap();
                seen += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(7 * (trial + 1)));
        proc.kill().unwrap(); // SIGKILL
        proc.wait().unwrap();

        let fixed = dir.path().join(format!("fixed{trial}.mcap"));
        let report = recover(&path, &fixed).unwrap();
        assert!(report.kept >= flushed, "trial {trial}: recovered {} < {flushed} flushed", report.kept);
        for (file, what) in [(&path, "killed"), (&fixed, "recovered")] {
            let mut n = 0u64;
            for entry in FlightReader::open(file).unwrap() {
                assert_eq!(entry.message, Message::Pose(pose(n)), "trial {trial} {what}: message {n}");
                assert_eq!(entry.log_time_ns, n);
                n += 1;
            }
            assert!(n >= flushed, "trial {trial} {what}: {n} < {flushed}");
        }
        eprintln!("trial {trial}: killed after {flushed} flushed; {} kept ({})", report.kept, report.damage.summary());
    }
}
