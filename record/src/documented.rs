//! The figures docs/FORMAT.md quotes, checked against the code they describe:
//! each phrase is built from the constant, so a change to either the code or
//! the prose without the other fails here.

use crate::{RecorderOptions, WriterOptions, container, db3};

const FORMAT_MD: &str = include_str!("../../docs/FORMAT.md");

fn quoted(phrase: &str) {
    // The prose may break a phrase across lines.
    let flat = FORMAT_MD.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(phrase), "docs/FORMAT.md should say {phrase:?}: the code says so");
}

/// 262144 → "262,144".
fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Whole MiB or GiB: 1 << 20 → "1 MiB".
fn binary(bytes: u64) -> String {
    if bytes >= 1 << 30 && bytes.is_multiple_of(1 << 30) { format!("{} GiB", bytes >> 30) } else { format!("{} MiB", bytes >> 20) }
}

#[test]
fn format_md_quotes_the_writer_and_reader_limits_of_the_code() {
    assert_eq!((thousands(262_144), thousands(999), binary(8 << 20), binary(1 << 30)), ("262,144".into(), "999".into(), "8 MiB".into(), "1 GiB".into()));
    quoted(&format!("bounded queue (default {} messages)", thousands(RecorderOptions::default().queue_capacity as u64)));
    quoted(&format!("target {} uncompressed", binary(WriterOptions::default().chunk_size)));
    quoted(&format!("a decompressed chunk is capped at {}", binary(container::MAX_CHUNK_BYTES)));
    quoted(&format!("ORDER BY id LIMIT {}`, a batch also ending past {} of payload", db3::BATCH_ROWS, binary(db3::BATCH_BYTES as u64)));
    quoted(&format!("(bounded at {})", binary(db3::MAX_MESSAGE_BYTES)));
}

#[test]
fn format_md_names_every_key_of_the_catbench_record() {
    use crate::params::keys;
    let start = FORMAT_MD.find("## Flight parameters: metadata record `catbench`").expect("the section");
    let section = &FORMAT_MD[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    // The first cell of each row of the section's table: `key`, or `a`, `b`.
    let named: Vec<&str> = section.lines().filter_map(|l| l.strip_prefix("| ")).filter_map(|l| l.split(" |").next()).flat_map(|c| c.split(", ")).collect();
    let gain_keys = keys::GAIN_VECTORS.iter().flat_map(|n| keys::AXES.iter().map(move |a| format!("{n}_{a}")));
    let missing: Vec<String> = keys::ALL.iter().map(|k| k.to_string()).chain(gain_keys).filter(|k| !named.contains(&format!("`{k}`").as_str())).collect();
    assert!(missing.is_empty(), "docs/FORMAT.md's table of the `catbench` record should name {missing:?}");
}
