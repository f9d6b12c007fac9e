//! Promise 3 of docs/RELIABILITY.md: `info`, `replay`, `recover` and
//! `import` survive damaged logs. A real log (a 5 s flower flight recorded
//! with `--realtime`, so flushed every 100 ms into ~50 chunks) is damaged
//! ≥ 1,000 times — cut at random offsets, bytes flipped, ranges zeroed,
//! chunks swapped or duplicated (chunk records found by walking the MCAP
//! records, opcode 0x06) — and each copy goes through all four commands of
//! the binary, each under a time bound. No run may panic or hang; each
//! exits 0 (and `recover` names what was lost whenever it kept fewer
//! messages than the flight holds) or exits 2 with a one-line reason.

use crate::reliability;

use std::collections::BTreeMap;
use std::ffi::OsStr;
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

use reliability::{Rng, run_bounded};

/// Damaged copies (override with CATBENCH_DAMAGE_COPIES).
const COPIES: usize = 1000;
const BOUND: Duration = Duration::from_secs(30);
const MAGIC_LEN: usize = 8;
const OP_CHUNK: u8 = 0x06;
const OP_FOOTER: u8 = 0x02;

/// Byte ranges of the top-level chunk records (whole records: opcode,
/// length, body).
fn chunk_records(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut pos = MAGIC_LEN;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes")) as usize;
        let end = pos + 9 + len;
        if end > bytes.len() || op == OP_FOOTER {
            break;
        }
        if op == OP_CHUNK {
            out.push((pos, end));
        }
        pos = end;
    }
    out
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Truncate,
    FlipBytes,
    ZeroRange,
    SwapChunks,
    DuplicateChunk,
    CutAndFlip,
}

const KINDS: [Kind; 6] = [Kind::Truncate, Kind::FlipBytes, Kind::ZeroRange, Kind::SwapChunks, Kind::DuplicateChunk, Kind::CutAndFlip];

fn damage(good: &[u8], chunks: &[(usize, usize)], kind: Kind, rng: &mut Rng) -> Vec<u8> {
    let n = good.len() as u64;
    let mut b = good.to_vec();
    match kind {
        Kind::Truncate => b.truncate(rng.below(n) as usize),
        Kind::FlipBytes => {
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(n) as usize;
                b[i] ^= 1 << rng.below(8);
            }
        }
        Kind::ZeroRange => {
            let start = rng.below(n) as usize;
            let len = 1 + rng.below(4096) as usize;
            b[start..(start + len).min(good.len())].fill(0);
        }
        Kind::SwapChunks => {
            let i = rng.below(chunks.len() as u64) as usize;
            let j = (i + 1 + rng.below(chunks.len() as u64 - 1) as usize) % chunks.len();
            let (x, y) = (chunks[i.min(j)], chunks[i.max(j)]);
            b = [&good[..x.0], &good[y.0..y.1], &good[x.1..y.0], &good[x.0..x.1], &good[y.1..]].concat();
        }
        Kind::DuplicateChunk => {
            let c = chunks[rng.below(chunks.len() as u64) as usize];
            let at = chunks[rng.below(chunks.len() as u64) as usize].1;
            b = [&good[..at], &good[c.0..c.1], &good[at..]].concat();
        }
        Kind::CutAndFlip => {
            b.truncate(rng.below(n) as usize);
            if !b.is_empty() {
                let i = rng.below(b.len() as u64) as usize;
                b[i] ^= 0xff;
            }
        }
    }
    b
}

#[derive(Default)]
struct Tally {
    /// (command, outcome) → runs.
    outcomes: BTreeMap<(String, &'static str), u64>,
    failures: Vec<String>,
    copies: u64,
}

/// Judge one run; returns the outcome name or a failure text.
fn judge(cmd: &str, run: &reliability::Run, full_count: u64) -> Result<&'static str, String> {
    let all = format!("{}{}", run.stdout, run.stderr);
    if run.timed_out {
        return Err(format!("{cmd}: no exit within {BOUND:?} (hang)"));
    }
    if run.code == Some(101) || all.contains("panicked") {
        return Err(format!("{cmd}: panicked: {}", run.stderr.trim()));
    }
    match run.code {
        Some(0) => {
            if cmd == "recover" {
                let kept = run.stdout.lines().find_map(|l| l.strip_prefix("kept ").and_then(|n| n.trim().parse::<u64>().ok()));
                let kept = kept.ok_or_else(|| format!("recover: exit 0 without a `kept N` line: {}", run.stdout.trim()))?;
                let names_loss = !all.contains("no damage") || all.contains("unfinished");
                if kept < full_count && !names_loss {
                    return Err(format!("recover: kept {kept} of {full_count} messages and reported no damage: {}", run.stdout.trim()));
                }
                if kept > full_count {
                    return Ok("ok (duplicates kept)");
                }
                return Ok(if kept < full_count { "ok, loss named" } else { "ok, nothing lost" });
            }
            let warned = if cmd == "info" { !all.contains("damage: no damage") } else { run.stderr.contains("WARN") };
            Ok(if warned { "ok, damage named" } else { "ok, none seen" })
        }
        Some(2) => {
            // Warnings (what was lost) may come first; the reason is one line.
            let lines = run.stderr.trim().lines().filter(|l| !l.contains("WARN")).count();
            if lines != 1 {
                return Err(format!("{cmd}: exit 2 with {lines} lines of reason: {}", run.stderr.trim()));
            }
            Ok("exit 2, one line")
        }
        other => Err(format!("{cmd}: exit {other:?}: {}", run.stderr.trim())),
    }
}

fn check_copy(dir: &Path, idx: usize, bytes: &[u8], full_count: u64, tally: &Mutex<Tally>) {
    let f = dir.join(format!("damaged{idx}.mcap"));
    std::fs::write(&f, bytes).expect("write damaged copy");
    let (fixed, imported, json) = (dir.join(format!("fixed{idx}.mcap")), dir.join(format!("imported{idx}.mcap")), dir.join(format!("stats{idx}.json")));
    let f_os = f.as_os_str();
    let runs: [(&str, Vec<&OsStr>); 4] = [
        ("info", vec![OsStr::new("info"), f_os]),
        ("replay", vec![OsStr::new("replay"), f_os, OsStr::new("--json"), json.as_os_str()]),
        ("recover", vec![OsStr::new("recover"), f_os, OsStr::new("-o"), fixed.as_os_str()]),
        ("import", vec![OsStr::new("import"), f_os, OsStr::new("-o"), imported.as_os_str()]),
    ];
    let mut results = Vec::new();
    let mut outputs = Vec::new();
    for (cmd, args) in runs {
        let run = run_bounded(&args, BOUND);
        results.push((cmd, judge(cmd, &run, full_count)));
        outputs.push(run);
    }
    // Where the reader found damage (recover names it), every command that
    // still exits 0 must say so: info in its damage line, the others with a
    // warning on stderr.
    let recover = &outputs[2];
    if recover.code == Some(0) && !recover.stdout.contains("no damage") {
        let info = &outputs[0];
        if info.code == Some(0) && info.stdout.lines().any(|l| l.trim_start().starts_with("damage: no damage")) {
            results.push(("info", Err(format!("info reports no damage where recover found: {}", recover.stdout.trim()))));
        }
        for (k, cmd) in [(1, "replay"), (3, "import")] {
            if outputs[k].code == Some(0) && !outputs[k].stderr.contains("WARN") {
                results.push((cmd, Err(format!("{cmd} exits 0 without a warning where recover found: {}", recover.stdout.trim()))));
            }
        }
    }
    for p in [&f, &fixed, &imported, &json] {
        let _ = std::fs::remove_file(p);
    }
    let mut t = tally.lock().expect("tally");
    t.copies += 1;
    for (cmd, r) in results {
        match r {
            Ok(outcome) => *t.outcomes.entry((cmd.to_string(), outcome)).or_default() += 1,
            Err(e) => {
                let copy = dir.join(format!("failed{idx}.mcap"));
                let _ = std::fs::write(&copy, bytes);
                t.failures.push(format!("copy {idx}: {e}"));
            }
        }
    }
}

#[test]
fn damaged_logs_never_crash_or_hang_the_readers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = dir.path().join("good.mcap");
    reliability::run_ok(&["-q", "simulate", "--scenario", "flower", "--duration", "5", "--realtime", "-o", good.to_str().expect("utf-8")]);
    let bytes = std::fs::read(&good).expect("read log");
    let chunks = chunk_records(&bytes);
    assert!(chunks.len() >= 10, "only {} chunks in the realtime log", chunks.len());
    let (messages, d) = reliability::raw_messages(&good);
    assert!(d.is_clean());
    let full_count = messages.len() as u64;

    let copies = std::env::var("CATBENCH_DAMAGE_COPIES").ok().and_then(|s| s.parse().ok()).unwrap_or(COPIES);
    let mut rng = Rng::from_env_or_time("reliability_damage");
    let mut plan = Vec::with_capacity(copies);
    let mut per_kind = BTreeMap::new();
    for i in 0..copies {
        let kind = KINDS[i % KINDS.len()];
        *per_kind.entry(format!("{kind:?}")).or_insert(0u64) += 1;
        plan.push(damage(&bytes, &chunks, kind, &mut rng));
    }
    let tally = Mutex::new(Tally::default());
    reliability::for_each_parallel(&plan, |i, copy| check_copy(dir.path(), i, copy, full_count, &tally));
    let t = tally.into_inner().expect("tally");
    println!(
        "reliability_damage: {} damaged copies of a {}-byte log ({} chunks, {full_count} messages), each through info, replay, recover, import",
        t.copies,
        bytes.len(),
        chunks.len()
    );
    println!("  damage kinds: {per_kind:?}");
    for ((cmd, outcome), n) in &t.outcomes {
        println!("  {cmd:8} {outcome:20} {n}");
    }
    println!("  failures: {}", t.failures.len());
    for f in t.failures.iter().take(20) {
        println!("    {f}");
    }
    if !t.failures.is_empty() {
        let keep = dir.keep();
        panic!("{} failing runs (damaged copies kept in {}); first: {}", t.failures.len(), keep.display(), t.failures[0]);
    }
    assert_eq!(t.copies as usize, copies);
}
