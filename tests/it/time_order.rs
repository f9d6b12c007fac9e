//! Issue 32's tests against writers that are not ours: one flight (lab_write.py's,
//! 120 s at 100 Hz, B 3 ms after A) written in time order and out of it, by
//! the Python `mcap` writer, rosbags (sqlite3) and Debian's genuine ROS 1
//! `rosbag` (`tests/python/unordered_write.py`, `ros1_genuine_unordered.py`):
//!
//! - every file replays exactly as the ordered flight does: the same samples,
//!   the same statistics, bit for bit;
//! - `info --json` says which files are in time order, and how their chunks
//!   overlap, as the files' own indexes (read by the Python clients) give it;
//!   catbench's own logs (`simulate`, `record --ros2`) stay in time order;
//! - the damage of docs/RELIABILITY.md (cuts, flipped bytes, zeroed blocks)
//!   and a lying index, on the unordered files: no panic, no hang, exit 0 or
//!   2 with one line, and nothing lost or misordered in silence.
//!
//! Python comes from `CATBENCH_PYTHON` and the genuine ROS 1 rosbag from
//! Debian's python3 (`python_support`): missing, the tests (or the ROS 1
//! cases) are skipped with a note, unless `CI` is set.

use std::collections::BTreeMap;
use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::Duration;

use serde_json::Value;

use crate::cli_support::{catbench, run, text};
use crate::python_support;
use crate::reliability::{self, run_bounded};

/// Long enough for several 256 kB chunks per topic (6 in `by_topic.mcap`).
const SECONDS: &str = "120";
const TOPICS: [&str; 4] = ["--pose-a", "/vrpn_client_node/cf1/pose", "--pose-b", "/vrpn_client_node/cf2/pose"];
/// A bound on each child run: it catches a hang, not a slow run.
const BOUND: Duration = Duration::from_secs(120);

/// The top-level keys of `replay --json` left out of the comparison with the
/// ordered flight: they describe the input, not the flight, and differ by
/// construction. Everything else (samples, drops, skips, every statistic,
/// the uncertainty, the parameters) must be equal, bit for bit.
const NOT_COMPARED: [(&str, &str); 6] = [
    ("log", "the input's path"),
    ("input", "the input's path"),
    ("files", "the input's files"),
    ("source", "the input's kind"),
    ("format", "the container"),
    ("time_order", "how the input was ordered and read (checked on its own: late_messages 0, time_ordered as written)"),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Container {
    Mcap,
    Sqlite3,
    Ros1,
}

/// One file of the flight: its name in the output folder, its container,
/// whether it was written in time order, and how catbench should read it.
struct Case {
    name: &'static str,
    container: Container,
    ordered: bool,
}

const CASES: [Case; 8] = [
    Case { name: "ordered", container: Container::Mcap, ordered: true },
    Case { name: "ordered_sqlite3", container: Container::Sqlite3, ordered: true },
    Case { name: "ordered_genuine.bag", container: Container::Ros1, ordered: true },
    Case { name: "by_topic.mcap", container: Container::Mcap, ordered: false },
    Case { name: "by_topic_sqlite3", container: Container::Sqlite3, ordered: false },
    Case { name: "by_topic_genuine.bag", container: Container::Ros1, ordered: false },
    Case { name: "interleaved.mcap", container: Container::Mcap, ordered: false },
    Case { name: "staggered.mcap", container: Container::Mcap, ordered: false },
];

impl Case {
    /// The method `info --json`'s `chunk_overlap` must name.
    fn method(&self) -> &'static str {
        match (self.ordered, self.container) {
            (true, _) => "file-order",
            (false, Container::Sqlite3) => "timestamp-query",
            (false, _) => "index-merge",
        }
    }
}

/// The flight, written by the Python clients into a temporary folder.
struct Flight {
    dir: tempfile::TempDir,
    /// unordered_write.py's output line (counts, t0, each file's facts).
    written: Value,
    t0: u64,
    /// Whether the genuine ROS 1 bags were written.
    genuine: bool,
}

impl Flight {
    /// `None` (with a note) when the venv's Python is missing outside CI.
    fn write() -> Option<Flight> {
        let py = python_support::python()?;
        let ros1 = python_support::ros1_python();
        let dir = tempfile::tempdir().unwrap();
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/unordered_write.py");
        let mut cmd = Command::new(&py);
        cmd.arg(script).arg(dir.path()).arg(SECONDS);
        if let Some(ros1) = &ros1 {
            cmd.arg(ros1);
        }
        let out = reliability::output_within(&mut cmd, BOUND, "unordered_write.py");
        assert!(out.status.success(), "unordered_write.py: {}", text(&out.stderr));
        let written: Value = serde_json::from_slice(&out.stdout).unwrap();
        let t0 = written["t0_ns"].as_u64().unwrap();
        Some(Flight { dir, written, t0, genuine: ros1.is_some() })
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// The cases written (the ROS 1 ones only with the genuine rosbag).
    fn cases(&self) -> impl Iterator<Item = &'static Case> + '_ {
        CASES.iter().filter(|c| self.genuine || c.container != Container::Ros1)
    }

    /// What the Python clients read of `name`'s own index and order.
    fn facts(&self, name: &str) -> &Value {
        &self.written["files"][name]
    }

    fn messages(&self) -> u64 {
        self.written["poses_a"].as_u64().unwrap() + self.written["poses_b"].as_u64().unwrap()
    }

    /// `catbench replay INPUT` with the lab flight's flags, `--json JSON`.
    fn replay_args(&self, input: &Path, json: &Path, quiet: bool) -> Vec<OsString> {
        let mut args: Vec<OsString> = vec!["replay".into(), input.into()];
        args.extend(TOPICS.iter().map(OsString::from));
        args.extend(["--cable-length", "2", "--cable-mass", "0.05", "--t0"].map(OsString::from));
        args.push(self.t0.to_string().into());
        args.extend(["--reference".into(), self.path("ref.csv").into(), "--json".into(), json.into()]);
        if quiet {
            args.push("-q".into());
        }
        args
    }

    /// The `--json` of a replay of `name`, or why there is none.
    fn replay(&self, name: &str) -> Result<Value, String> {
        let json = self.path(&format!("stats-{name}.json"));
        let args = self.replay_args(&self.path(name), &json, true);
        let r = run_bounded(&args.iter().map(OsString::as_os_str).collect::<Vec<_>>(), BOUND);
        if r.timed_out || r.code != Some(0) {
            return Err(format!("{name}: replay exit {:?} (timed out: {}): {}", r.code, r.timed_out, r.stderr.trim()));
        }
        Ok(serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap())
    }

    /// `info --json -q` of `path`.
    fn info(&self, path: &Path) -> Value {
        let out = run(catbench().arg("info").arg(path).args(["--json", "-q"]));
        assert!(out.status.success(), "info {}: {}", path.display(), text(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    }
}

/// A replay's `--json` without the keys of [`NOT_COMPARED`].
fn statistics(v: &Value) -> Value {
    let mut v = v.clone();
    let obj = v.as_object_mut().expect("replay --json is an object");
    for (key, _why) in NOT_COMPARED {
        obj.remove(key);
    }
    v
}

/// The paths at which `got` and `want` differ; a number differs whenever its
/// bits do.
fn differences(got: &Value, want: &Value, at: &str, out: &mut Vec<String>) {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            let keys: std::collections::BTreeSet<&String> = g.keys().chain(w.keys()).collect();
            for k in keys {
                differences(g.get(k).unwrap_or(&Value::Null), w.get(k).unwrap_or(&Value::Null), &format!("{at}.{k}"), out);
            }
        }
        (Value::Array(g), Value::Array(w)) if g.len() == w.len() => {
            for (i, (g, w)) in g.iter().zip(w).enumerate() {
                differences(g, w, &format!("{at}[{i}]"), out);
            }
        }
        (Value::Number(g), Value::Number(w)) => {
            // Equal, and of equal bits (0.0 and -0.0 differ).
            if g != w || g.as_f64().map(f64::to_bits) != w.as_f64().map(f64::to_bits) {
                out.push(format!("{at}: {g} vs {w}"));
            }
        }
        (g, w) => {
            if g != w {
                out.push(format!("{at}: {g} vs {w}"));
            }
        }
    }
}

#[test]
fn a_flight_written_out_of_time_order_replays_exactly_as_the_ordered_flight() {
    let Some(f) = Flight::write() else { return };
    let base = f.replay("ordered").unwrap();
    assert_eq!(base["samples"].as_u64().unwrap(), f.written["poses_a"].as_u64().unwrap() - 1, "every A pose but the first is a sample");
    assert!(base["errors"]["z"]["rmse"].as_f64().unwrap() > 1e-4, "the mocap noise shows in the errors");
    let want = statistics(&base);
    let mut failures = Vec::new();
    let mut orders = vec![("ordered", true, base["time_order"].clone())];
    for case in f.cases().filter(|c| c.name != "ordered") {
        match f.replay(case.name) {
            Err(e) => failures.push(e),
            Ok(got) => {
                let mut diff = Vec::new();
                differences(&statistics(&got), &want, "", &mut diff);
                if !diff.is_empty() {
                    failures.push(format!(
                        "{}: {} samples (ordered: {}), {} fields differ, first: {}",
                        case.name,
                        got["samples"],
                        base["samples"],
                        diff.len(),
                        diff[..diff.len().min(3)].join("; ")
                    ));
                }
                orders.push((case.name, case.ordered, got["time_order"].clone()));
            }
        }
    }
    assert!(failures.is_empty(), "replays that differ from the ordered flight's:\n  {}", failures.join("\n  "));
    // The JSON says how each input was read: in order or not as written,
    // and nothing delivered out of time order.
    for (name, ordered, o) in orders {
        assert_eq!((&o["time_ordered"], &o["late_messages"]), (&Value::Bool(ordered), &Value::from(0)), "{name}: replay --json time_order {o}");
    }
}

#[test]
fn info_says_which_files_are_in_time_order_and_how_their_chunks_overlap() {
    let Some(f) = Flight::write() else { return };
    let mut failures = Vec::new();
    for case in f.cases() {
        let facts = f.facts(case.name);
        // The files are as meant: out of order in the file (the Python
        // clients read them in file order), each message once.
        assert_eq!(facts["messages"].as_u64(), Some(f.messages()), "{}: {facts}", case.name);
        assert_eq!(facts["file_order_inversions"].as_u64().unwrap() == 0, case.ordered, "{}: {}", case.name, facts["file_order_inversions"]);
        let j = f.info(&f.path(case.name));
        let o = &j["chunk_overlap"];
        let mut check = |what: &str, got: &Value, want: Value| {
            if *got != want {
                failures.push(format!("{}: {what} {got}, want {want} (chunk_overlap {o})", case.name));
            }
        };
        check("messages", &j["messages"], f.messages().into());
        check("damage.clean", &j["damage"]["clean"], true.into());
        check("time_ordered", &j["time_ordered"], case.ordered.into());
        check("chunk_overlap.time_ordered", &o["time_ordered"], case.ordered.into());
        check("chunk_overlap.method", &o["method"], case.method().into());
        check("chunk_overlap.late_messages", &o["late_messages"], 0.into());
        if case.container == Container::Sqlite3 {
            // Rows, not chunks: no Python count to hold them to, but an
            // unordered bag must say it overlaps.
            if !case.ordered && o["overlapping_chunks"].as_u64().unwrap_or(0) == 0 {
                failures.push(format!("{}: out of order with no overlapping rows: {o}", case.name));
            }
        } else {
            // As the file's own index gives them (mcap's reader, rosbag's chunk infos).
            for key in ["chunks", "overlapping_chunks", "max_overlap"] {
                check(&format!("chunk_overlap.{key}"), &o[key], facts[key].clone());
            }
        }
    }
    assert!(failures.is_empty(), "info --json:\n  {}", failures.join("\n  "));
}

/// `info --json`'s verdict on one of catbench's own logs: in time order,
/// read in file order, in more than one chunk (so the verdict means something).
fn assert_in_time_order(log: &Path, what: &str) {
    let out = run(catbench().arg("info").arg(log).args(["--json", "-q"]));
    assert!(out.status.success(), "{what}: info: {}", text(&out.stderr));
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let o = &j["chunk_overlap"];
    assert_eq!(j["time_ordered"], true, "{what}: {o}");
    assert_eq!((&o["method"], &o["overlapping_chunks"]), (&Value::from("file-order"), &Value::from(0)), "{what}: {o}");
    assert!(o["chunks"].as_u64().unwrap() >= 2, "{what}: {o}");
    assert_eq!(o["late_messages"], 0, "{what}: messages out of log-time order in the file ({}): {o}", late_by_topic(log));
}

/// Which messages of `log`, read in file order, come with a log time earlier
/// than one before them: per topic, how many, and the first.
fn late_by_topic(log: &Path) -> String {
    let (messages, _) = reliability::raw_messages(log);
    let mut latest: Option<&reliability::RawMsg> = None;
    let mut late: BTreeMap<&str, (u64, String)> = BTreeMap::new();
    for m in &messages {
        match latest {
            Some(l) if m.log_time < l.log_time => {
                let e = late.entry(m.topic.as_str()).or_insert_with(|| (0, format!("{} at {} after {} at {}", m.topic, m.log_time, l.topic, l.log_time)));
                e.0 += 1;
            }
            _ => latest = Some(m),
        }
    }
    late.iter().map(|(t, (n, first))| format!("{t}: {n}, first {first}")).collect::<Vec<_>>().join("; ")
}

#[test]
fn simulated_logs_stay_in_time_order() {
    let dir = tempfile::tempdir().unwrap();
    for (name, args) in [("offline", &["--duration", "30"][..]), ("realtime", &["--duration", "1", "--realtime"][..])] {
        let log = dir.path().join(format!("{name}.mcap"));
        let out = reliability::output_within(
            catbench().args(["simulate", "--scenario", "flower", "-q"]).args(args).arg("-o").arg(&log),
            BOUND,
            &format!("simulate {name}"),
        );
        assert!(out.status.success(), "simulate {name}: {}", text(&out.stderr));
        assert_in_time_order(&log, &format!("simulate {name}"));
    }
}

#[test]
fn a_live_recording_stays_in_time_order() {
    let Some(py) = python_support::python() else { return };
    crate::live_dds::loopback_only("time order of a live recording", || {
        let dir = tempfile::tempdir().unwrap();
        let (_report, _lab, log) = crate::live_dds::fly_following(&py, 62, dir.path(), 400, &[], &["--reference", "hover"]);
        assert_in_time_order(&log, "record --ros2");
    });
}

// ---------------------------------------------------------------------------
// Damage on the unordered files.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// The file cut short: bytes removed, which must be named.
    Cut,
    /// Bytes flipped in a chunk (an sqlite3 page) in the middle.
    Flip,
    /// A 4 KiB block zeroed in a chunk (a page) in the middle.
    Zero,
    /// The index lies: a chunk in the middle said to start at the flight's end.
    Index,
}

struct Damaged {
    case: &'static Case,
    what: String,
    kind: Kind,
    bytes: Vec<u8>,
}

/// The file of `case` that is damaged (a rosbag2 folder's `.db3`).
fn damaged_file(f: &Flight, case: &Case) -> PathBuf {
    match case.container {
        Container::Sqlite3 => f.path(case.name).join(f.facts(case.name)["file"].as_str().unwrap()),
        _ => f.path(case.name),
    }
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// An MCAP file whose middle chunk's Chunk Index (in the summary) says it
/// starts at `start_ns`; with `clear_crc` the footer's summary CRC is set to
/// 0 ("not checked"), so the lie is all a reader has.
fn lying_mcap_index(good: &[u8], chunk_offset: u64, start_ns: u64, clear_crc: bool) -> Vec<u8> {
    const OP_FOOTER: u8 = 0x02;
    const OP_CHUNK_INDEX: u8 = 0x08;
    let mut b = good.to_vec();
    let footer = b.len() - 8 - 29;
    assert_eq!(b[footer], OP_FOOTER, "the footer before the closing magic");
    let mut pos = le_u64(&b, footer + 9) as usize;
    let mut found = false;
    while pos < footer {
        let len = le_u64(&b, pos + 1) as usize;
        if b[pos] == OP_CHUNK_INDEX && le_u64(&b, pos + 9 + 16) == chunk_offset {
            b[pos + 9..pos + 17].copy_from_slice(&start_ns.to_le_bytes());
            found = true;
        }
        pos += 9 + len;
    }
    assert!(found, "a chunk index for the chunk at {chunk_offset}");
    if clear_crc {
        b[footer + 25..footer + 29].fill(0);
    }
    b
}

/// A ROS 1 bag whose `k`-th chunk info says its chunk starts at `start_ns`
/// (chunk infos carry no checksum).
fn lying_ros1_index(good: &[u8], chunks: usize, k: usize, start_ns: u64) -> Vec<u8> {
    let field = b"start_time=";
    let at: Vec<usize> = good.windows(field.len()).enumerate().filter(|(_, w)| *w == field).map(|(i, _)| i + field.len()).collect();
    assert_eq!(at.len(), chunks, "one start_time field per chunk info");
    let mut b = good.to_vec();
    let at = at[k];
    b[at..at + 4].copy_from_slice(&((start_ns / 1_000_000_000) as u32).to_le_bytes());
    b[at + 4..at + 8].copy_from_slice(&((start_ns % 1_000_000_000) as u32).to_le_bytes());
    b
}

/// The damaged copies of one unordered file.
fn plan(f: &Flight, case: &'static Case) -> Vec<Damaged> {
    let good = std::fs::read(damaged_file(f, case)).unwrap();
    let n = good.len();
    let mut out = Vec::new();
    let mut add = |what: String, kind: Kind, bytes: Vec<u8>| out.push(Damaged { case, what, kind, bytes });
    for frac in [0.1, 0.35, 0.5, 0.65, 0.9, 0.999] {
        let at = (n as f64 * frac) as usize;
        add(format!("cut at {at} ({frac} of {n})"), Kind::Cut, good[..at].to_vec());
    }
    let facts = f.facts(case.name);
    // The region damaged in place: the middle chunk, or for sqlite3 the page
    // in the middle of the file (and a second one, at 3/4, to be zeroed).
    let (start, len) = if case.container == Container::Sqlite3 {
        let page = facts["page_size"].as_u64().unwrap() as usize;
        (n / 2 / page * page, page)
    } else {
        let ranges = facts["chunk_ranges"].as_array().unwrap();
        let r = &ranges[ranges.len() / 2];
        let (start, len) = (r[0].as_u64().unwrap() as usize, r[1].as_u64().unwrap() as usize);
        add(format!("cut in the middle chunk, at {}", start + len / 2), Kind::Cut, good[..start + len / 2].to_vec());
        let last = &ranges[ranges.len() - 1];
        let end = (last[0].as_u64().unwrap() + last[1].as_u64().unwrap()) as usize;
        add(format!("cut after the last chunk, at {end} (the index gone)"), Kind::Cut, good[..end].to_vec());
        (start, len)
    };
    let mut b = good.clone();
    for k in 1..=3 {
        b[start + len * k / 4] ^= 0xff;
    }
    add(format!("3 bytes flipped in {start}..{}", start + len), Kind::Flip, b);
    let mut zero_at = vec![start + len / 4];
    if case.container == Container::Sqlite3 {
        zero_at = vec![start, n * 3 / 4 / len * len];
    }
    for z in zero_at {
        let mut b = good.clone();
        b[z..(z + 4096).min(n)].fill(0);
        add(format!("4096 bytes zeroed at {z}"), Kind::Zero, b);
    }
    if case.container != Container::Sqlite3 {
        let spans = facts["spans"].as_array().unwrap();
        let end_ns = spans.iter().map(|s| s[1].as_u64().unwrap()).max().unwrap();
        let mid = spans.len() / 2;
        if case.container == Container::Mcap {
            let offset = facts["chunk_ranges"][mid][0].as_u64().unwrap();
            for clear in [true, false] {
                let crc = if clear { "summary CRC cleared" } else { "summary CRC left stale" };
                add(format!("chunk index {mid} says it starts at the end ({crc})"), Kind::Index, lying_mcap_index(&good, offset, end_ns, clear));
            }
        } else {
            add(format!("chunk info {mid} says it starts at the end"), Kind::Index, lying_ros1_index(&good, spans.len(), mid, end_ns));
        }
    }
    out
}

/// The judgement common to every run: finished, no panic, exit 0 or exit 2
/// with a one-line reason (after any warnings).
fn judge_exit(cmd: &str, r: &reliability::Run) -> Result<bool, String> {
    if r.timed_out {
        return Err(format!("{cmd}: no exit within {BOUND:?} (hang)"));
    }
    if r.stderr.contains("panicked") || r.stdout.contains("panicked") || r.code == Some(101) {
        return Err(format!("{cmd}: panicked: {}", r.stderr.trim()));
    }
    match r.code {
        Some(0) => Ok(true),
        Some(2) => {
            let lines = r.stderr.trim().lines().filter(|l| !l.contains("WARN")).count();
            if lines == 1 { Ok(false) } else { Err(format!("{cmd}: exit 2 with {lines} lines of reason: {}", r.stderr.trim())) }
        }
        other => Err(format!("{cmd}: exit {other:?}: {}", r.stderr.trim())),
    }
}

#[derive(Default)]
struct Tally {
    outcomes: BTreeMap<(String, &'static str), u64>,
    failures: Vec<String>,
}

/// `info --json` of a damaged copy: whatever it could not read, or read
/// out of order, it says. Returns the outcome, and whether it named a loss
/// or late messages (which the replay must then warn of).
fn judge_info(copy: &Damaged, r: &reliability::Run, total: u64) -> (Result<&'static str, String>, bool) {
    match judge_exit("info", r) {
        Err(e) => return (Err(e), false),
        Ok(false) => return (Ok("exit 2, one line"), false),
        Ok(true) => {}
    }
    let j: Value = match serde_json::from_str(&r.stdout) {
        Ok(j) => j,
        Err(e) => return (Err(format!("info --json: {e}: {}", r.stdout.trim())), false),
    };
    let d = &j["damage"];
    let (clean, unfinished) = (d["clean"] == true, d["unfinished_files"].as_u64().unwrap_or(0) > 0);
    let late = j["chunk_overlap"]["late_messages"].as_u64().unwrap_or(0);
    let read = j["messages"].as_u64().unwrap_or(0);
    // MCAP chunks carry a CRC (the Python writer's): damage in one is detectable.
    let checksummed = copy.case.container == Container::Mcap && matches!(copy.kind, Kind::Flip | Kind::Zero);
    let outcome = if read < total && clean {
        Err(format!("info: {read} of {total} messages read and damage clean: {}", d["summary"]))
    } else if copy.kind == Kind::Cut && clean && !unfinished {
        Err(format!("info: bytes cut off and damage says nothing: {} (chunk_overlap {})", d["summary"], j["chunk_overlap"]))
    } else if checksummed && clean {
        Err(format!("info: a checksummed chunk damaged and damage clean: {}", d["summary"]))
    } else if !clean {
        Ok("exit 0, damage named")
    } else if late > 0 {
        Ok("exit 0, late messages named")
    } else if unfinished {
        Ok("exit 0, unfinished named")
    } else {
        Ok("exit 0, nothing lost")
    };
    (outcome, !clean || late > 0)
}

/// `replay --json` of a damaged copy: the ordered flight's statistics
/// exactly, or a warning; and a warning whenever info found damage or late
/// messages.
fn judge_replay(copy: &Damaged, r: &reliability::Run, json: &Path, want: &Value, info_named: bool) -> Result<&'static str, String> {
    if !judge_exit("replay", r)? {
        return Ok("exit 2, one line");
    }
    let got: Value =
        std::fs::read(json).ok().and_then(|b| serde_json::from_slice(&b).ok()).ok_or_else(|| "replay: exit 0 without a --json written".to_string())?;
    let mut diff = Vec::new();
    differences(&statistics(&got), want, "", &mut diff);
    let late = got["time_order"]["late_messages"].as_u64().unwrap_or(0);
    // A flipped payload byte in a container with no checksum (ROS 1,
    // sqlite3) reads as another pose: not detectable, so not required.
    let undetectable = copy.kind == Kind::Flip && copy.case.container != Container::Mcap;
    let warn = r.stderr.contains("WARN");
    if !diff.is_empty() && !warn && !undetectable {
        let (samples, want_samples) = (&got["samples"], &want["samples"]);
        return Err(format!("replay: {samples} samples (ordered: {want_samples}), {} statistics differ, no warning; first: {}", diff.len(), diff[0]));
    }
    if (info_named || late > 0) && !warn {
        return Err("replay: exit 0 without a warning where info found damage or late messages".to_string());
    }
    Ok(match (diff.is_empty(), warn) {
        (true, false) => "exit 0, exact",
        (true, true) => "exit 0, exact, warned",
        (false, true) => "exit 0, differs, warned",
        (false, false) => "exit 0, differs (payload flip)",
    })
}

fn check_copy(f: &Flight, idx: usize, copy: &Damaged, want: &Value, tally: &Mutex<Tally>) {
    let ext = match copy.case.container {
        Container::Mcap => "mcap",
        Container::Sqlite3 => "db3",
        Container::Ros1 => "bag",
    };
    let (file, json) = (f.path(&format!("damaged{idx}.{ext}")), f.path(&format!("damaged{idx}.json")));
    std::fs::write(&file, &copy.bytes).unwrap();
    // Without -q: the warnings are what is judged.
    let info = run_bounded(&[OsStr::new("info"), file.as_os_str(), OsStr::new("--json")], BOUND);
    let args = f.replay_args(&file, &json, false);
    let replay = run_bounded(&args.iter().map(OsString::as_os_str).collect::<Vec<_>>(), BOUND);
    let (info_outcome, info_named) = judge_info(copy, &info, f.messages());
    let results = [("info", info_outcome), ("replay", judge_replay(copy, &replay, &json, want, info_named))];
    let mut t = tally.lock().unwrap();
    let mut failed = false;
    for (cmd, r) in results {
        match r {
            Ok(outcome) => *t.outcomes.entry((format!("{} {cmd} {:?}", copy.case.name, copy.kind), outcome)).or_default() += 1,
            Err(e) => {
                failed = true;
                t.failures.push(format!("{} copy {idx} ({}): {e}", copy.case.name, copy.what));
            }
        }
    }
    if !failed {
        let _ = std::fs::remove_file(&file);
    }
    let _ = std::fs::remove_file(&json);
}

#[test]
fn damaged_unordered_files_never_panic_hang_or_lose_in_silence() {
    let Some(f) = Flight::write() else { return };
    let want = statistics(&f.replay("ordered").unwrap());
    let mut copies = Vec::new();
    for case in f.cases().filter(|c| !c.ordered) {
        copies.extend(plan(&f, case));
    }
    let tally = Mutex::new(Tally::default());
    reliability::for_each_parallel(&copies, |i, copy| check_copy(&f, i, copy, &want, &tally));
    let t = tally.into_inner().unwrap();
    println!("time_order damage: {} damaged copies of the unordered files, each through info --json and replay --json", copies.len());
    for ((cmd, outcome), n) in &t.outcomes {
        println!("  {cmd:38} {outcome:30} {n}");
    }
    println!("  failures: {}", t.failures.len());
    for e in &t.failures {
        println!("    {e}");
    }
    if !t.failures.is_empty() {
        let keep = f.dir.keep();
        panic!("{} failing runs (the failing copies kept in {}):\n  {}", t.failures.len(), keep.display(), t.failures.join("\n  "));
    }
}
