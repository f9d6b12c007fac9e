//! Regression test for a silent loss found while building the fuzz seed
//! corpus (docs/RELIABILITY.md, "Bugs found and fixed"): a Motive CSV whose
//! blank row 2 the csv crate skips lost its first two frames. The seed take
//! has 4 frames; A is occluded (blank cells) in frame 2, B never.

use crate::reliability;

#[test]
fn a_motive_take_keeps_every_frame() {
    let take = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/motive_csv/seed-take.csv");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("take.mcap");
    let run = reliability::run_ok(&["import", take.to_str().expect("utf-8"), "-o", out.to_str().expect("utf-8")]);
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(text.contains("A (cfA): 3 poses, 1 dropouts"), "{text}");
    assert!(text.contains("B (cfB): 4 poses, 0 dropouts"), "{text}");
    let (msgs, damage) = reliability::raw_messages(&out);
    assert!(damage.is_clean());
    let stamps: Vec<u64> = msgs.iter().filter(|m| m.topic == "/cf_b/pose").map(|m| m.log_time).collect();
    // Frames 0–3 at 120 Hz: the time column rounded to 1e-6 s, in ns.
    assert_eq!(stamps, vec![0, 8_333_000, 16_667_000, 25_000_000]);
}
