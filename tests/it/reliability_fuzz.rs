//! Promises 4 and 6 of docs/RELIABILITY.md in CI (stable, a fixed amount of
//! work): the seed corpus of each cargo-fuzz target (`fuzz/corpus/<target>/`)
//! and a fixed number of seeded random mutations of it (so `CATBENCH_SEED`
//! repeats a run exactly, on any machine) go through the same entry functions the fuzzer
//! calls (`fuzz/src/entries.rs`), and hostile lengths (a CDR string or
//! sequence claiming gigabytes, a chunk or record claiming terabytes) are
//! decoded in a child process whose address space is capped, so an
//! unbounded allocation fails the test instead of passing quietly.

use crate::reliability;

use crate::entries;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use reliability::Rng;

fn seeds(target: &str) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus").join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).filter_map(|e| e.ok().map(|e| e.path())).collect();
    files.sort();
    let out: Vec<Vec<u8>> =
        files.iter().filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("seed-"))).map(|p| std::fs::read(p).expect("seed")).collect();
    assert!(!out.is_empty(), "no seeds in {}", dir.display());
    out
}

const INTERESTING: [u32; 6] = [0, 1, 0x7f, 0x7fff_ffff, 0xffff_fffe, 0xffff_ffff];

/// 1–4 random edits of `input`: bit flips, random bytes, an interesting
/// 32-bit length, inserted or deleted or duplicated ranges.
fn mutate(input: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let n = b.len() as u64;
        match rng.below(6) {
            0 if n > 0 => {
                let i = rng.below(n) as usize;
                b[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => {
                let i = rng.below(n) as usize;
                b[i] = rng.below(256) as u8;
            }
            2 if n >= 4 => {
                let i = rng.below(n - 3) as usize;
                b[i..i + 4].copy_from_slice(&INTERESTING[rng.below(6) as usize].to_le_bytes());
            }
            3 => {
                let i = rng.below(n + 1) as usize;
                let extra: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.below(256) as u8).collect();
                b.splice(i..i, extra);
            }
            4 if n > 0 => {
                let i = rng.below(n) as usize;
                let len = (1 + rng.below(64) as usize).min(b.len() - i);
                b.drain(i..i + len);
            }
            _ if n > 0 => {
                let i = rng.below(n) as usize;
                let len = (1 + rng.below(64) as usize).min(b.len() - i);
                let copy = b[i..i + len].to_vec();
                let at = rng.below(b.len() as u64 + 1) as usize;
                b.splice(at..at, copy);
            }
            _ => b.push(rng.below(256) as u8),
        }
    }
    b
}

/// Every seed, then `mutations` seeded mutations of them (each target's
/// count is about 3 s of work on the 2-core CI machine).
fn seeds_then_mutations(target: &str, entry: fn(&[u8]), mutations: u64) {
    let corpus = seeds(target);
    for s in &corpus {
        entry(s);
    }
    let mut rng = Rng::from_env_or_time(target);
    let start = Instant::now();
    for _ in 0..mutations {
        let pick = &corpus[rng.below(corpus.len() as u64) as usize];
        entry(&mutate(pick, &mut rng));
    }
    println!("{target}: {} seeds and {mutations} mutations in {:.1} s, no panic", corpus.len(), start.elapsed().as_secs_f64());
}

#[test]
fn cdr_decode_corpus_and_mutations() {
    seeds_then_mutations("cdr_decode", entries::cdr_decode, 1_000_000);
}

#[test]
fn motive_csv_corpus_and_mutations() {
    seeds_then_mutations("motive_csv", entries::motive_csv, 7_000);
}

#[test]
fn reference_csv_corpus_and_mutations() {
    seeds_then_mutations("reference_csv", entries::reference_csv, 120_000);
}

#[test]
fn log_reader_corpus_and_mutations() {
    seeds_then_mutations("log_reader", entries::log_reader, 3_000);
}

#[test]
fn live_samples_corpus_and_mutations() {
    seeds_then_mutations(
        "live_samples",
        |d| {
            entries::live_samples(d);
        },
        50_000,
    );
    // The seeds reach the step: poses from PoseStamped samples and from /tf bodies alike.
    for seed in ["seed-two-streams", "seed-tf-bodies"] {
        let bytes = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/live_samples").join(seed)).unwrap();
        let n = entries::live_samples(&bytes);
        assert!(n >= 5, "{seed}: {n} frames from its samples");
    }
}

#[test]
fn bag1_reader_corpus_and_mutations() {
    seeds_then_mutations("bag1_reader", entries::bag1_reader, 5_000);
}

/// Hostile CDR payloads: each claims a string or sequence far beyond the
/// buffer. Returns (type, payload).
fn hostile_cdr() -> Vec<(&'static str, Vec<u8>)> {
    let head = [0u8, 1, 0, 0];
    let stamp = [1u8, 0, 0, 0, 0, 0, 0, 0];
    let with = |len: u32, tail: &[u8]| [&head[..], &stamp, &len.to_le_bytes(), tail].concat();
    vec![
        // header.frame_id of 4 GiB − 1.
        ("geometry_msgs/msg/PoseStamped", with(u32::MAX, b"world\0")),
        ("geometry_msgs/msg/PointStamped", with(0x7fff_ffff, &[0; 32])),
        // A /tf message claiming 4 billion transforms.
        ("tf2_msgs/msg/TFMessage", [&head[..], &u32::MAX.to_le_bytes(), &[0; 16]].concat()),
        // NamedPoseArray: header, then 4 billion poses.
        ("motion_capture_tracking_interfaces/msg/NamedPoseArray", [with(6, b"world\0"), vec![0, 0], u32::MAX.to_le_bytes().to_vec()].concat()),
        // CatenaryState: a frame_id length past the end, and a valid header followed by garbage lengths.
        ("catenary_msgs/msg/CatenaryState", with(0xffff_fff0, &[0xff; 64])),
        ("catenary_msgs/msg/CatenaryState", [with(6, b"world\0"), vec![0, 0], vec![0xff; 400]].concat()),
    ]
}

/// A real log with a chunk claiming 1 TiB uncompressed, a message record
/// claiming 1 TiB, or a zstd bomb, inserted after the header.
fn hostile_logs(dir: &Path) -> Vec<std::path::PathBuf> {
    let good = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/log_reader/seed-hover.mcap");
    let bytes = std::fs::read(good).expect("seed log");
    let header_end = 8 + 9 + u64::from_le_bytes(bytes[9..17].try_into().expect("len")) as usize;
    let tib = 1u64 << 40;
    let mut chunk = vec![0x06];
    chunk.extend_from_slice(&(8 + 8 + 8 + 4 + 4 + 8 + 16u64).to_le_bytes()); // start, end, size, crc, compression, records
    chunk.extend_from_slice(&0u64.to_le_bytes()); // start time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // end time
    chunk.extend_from_slice(&tib.to_le_bytes()); // uncompressed size: 1 TiB
    chunk.extend_from_slice(&0u32.to_le_bytes()); // crc
    chunk.extend_from_slice(&0u32.to_le_bytes()); // compression "" (empty)
    chunk.extend_from_slice(&(16u64).to_le_bytes()); // records length
    chunk.extend_from_slice(&[0x05; 16]);
    // A zstd bomb: a chunk claiming u64::MAX bytes whose 256 KiB of zstd
    // RLE blocks inflate to 8 GiB.
    let mut frame = vec![0x28, 0xb5, 0x2f, 0xfd, 0x00, 0x38]; // magic, no content size, 128 KiB window
    const BLOCKS: u32 = 65_536;
    for i in 0..BLOCKS {
        let last = u32::from(i + 1 == BLOCKS);
        let head = last | (1 << 1) | (131_072 << 3); // RLE block of 128 KiB
        frame.extend_from_slice(&head.to_le_bytes()[..3]);
        frame.push(0);
    }
    let mut bomb = vec![0x06];
    bomb.extend_from_slice(&(8 + 8 + 8 + 4 + 4 + 4 + 8 + frame.len() as u64).to_le_bytes());
    bomb.extend_from_slice(&0u64.to_le_bytes());
    bomb.extend_from_slice(&0u64.to_le_bytes());
    bomb.extend_from_slice(&u64::MAX.to_le_bytes());
    bomb.extend_from_slice(&0u32.to_le_bytes());
    bomb.extend_from_slice(&4u32.to_le_bytes());
    bomb.extend_from_slice(b"zstd");
    bomb.extend_from_slice(&(frame.len() as u64).to_le_bytes());
    bomb.extend_from_slice(&frame);
    let mut message = vec![0x05];
    message.extend_from_slice(&tib.to_le_bytes());
    message.extend_from_slice(&[1, 0, 0, 0, 0, 0]);
    [chunk, message, bomb]
        .iter()
        .enumerate()
        .map(|(i, patch)| {
            let p = dir.join(format!("hostile{i}.mcap"));
            std::fs::write(&p, [&bytes[..header_end], patch, &bytes[header_end..]].concat()).expect("write");
            p
        })
        .collect()
}

const CHILD_ENV: &str = "CATBENCH_HOSTILE_CHILD";
/// Address space of the child, bytes: room for one chunk at the reader's
/// cap (`record::container::MAX_CHUNK_BYTES`, 1 GiB, in a doubling Vec), far
/// below what the hostile lengths claim.
const CHILD_AS_LIMIT: u64 = 3 << 30;

/// The child half of `hostile_lengths_allocate_within_a_bound`: decodes
/// every hostile input; run only inside the capped child.
#[test]
fn hostile_lengths_child() {
    let Some(dir) = std::env::var_os(CHILD_ENV) else { return };
    let start = Instant::now();
    for (ty, data) in hostile_cdr() {
        match record::Message::decode(ty, &data) {
            Some(Err(e)) => println!("{ty}: {e}"),
            other => panic!("{ty}: hostile payload not refused: {other:?}"),
        }
    }
    for p in hostile_logs(Path::new(&dir)) {
        entries::log_reader(&std::fs::read(&p).expect("read"));
        let mut r = record::RawReader::open(&p).expect("open");
        let mut n = 0;
        while r.next_raw().is_some() {
            n += 1;
        }
        println!("{}: {n} messages read, {}", p.display(), r.damage().summary());
        assert!(!r.damage().is_clean(), "a hostile record went unreported");
    }
    println!("HOSTILE_OK in {:.3} s", start.elapsed().as_secs_f64());
}

#[test]
fn hostile_lengths_allocate_within_a_bound() {
    use std::os::unix::process::CommandExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let mut cmd = Command::new(std::env::current_exe().expect("test binary"));
    cmd.args(["--exact", "reliability_fuzz::hostile_lengths_child", "--nocapture", "--test-threads", "1"]).env(CHILD_ENV, dir.path());
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit { rlim_cur: CHILD_AS_LIMIT as libc::rlim_t, rlim_max: CHILD_AS_LIMIT as libc::rlim_t };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    // A bound that kills a hung child (an unbounded loop over a claimed
    // length), far above the fraction of a second the decoding takes.
    let out = reliability::output_within(&mut cmd, Duration::from_secs(300), "the hostile-length child");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("{text}");
    assert!(out.status.success() && text.contains("HOSTILE_OK"), "the child under a {} MiB address-space cap failed: {text}", CHILD_AS_LIMIT >> 20);
}
