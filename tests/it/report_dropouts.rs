//! The report's dropout section counts the mocap frames that never arrived
//! the way `catbench info` does, independently: `info` reads the pose topic's
//! stamps, the report sees only the replay's sample clock.

use std::process::Command;

fn catbench(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_catbench")).args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The number just before `suffix` in `text`.
fn number_before(text: &str, suffix: &str) -> u64 {
    let end = text.find(suffix).unwrap_or_else(|| panic!("{suffix:?} not in {text}"));
    let digits: String = text[..end].trim_end().chars().rev().take_while(|c| c.is_ascii_digit()).collect();
    digits.chars().rev().collect::<String>().parse().unwrap()
}

#[test]
fn the_report_counts_the_mocap_gaps_info_finds() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let report = dir.path().join("report.html");
    let (log_s, report_s) = (log.to_str().unwrap(), report.to_str().unwrap());
    // The simulator drops 0.2 % of mocap frames by default: about 15 in 60 s at 120 Hz.
    catbench(&["-q", "simulate", "--scenario", "flower", "--duration", "60", "--seed", "3", "-o", log_s]);
    let info = catbench(&["info", log_s]);
    let line_a = info.lines().find(|l| l.trim_start().starts_with("A:")).expect("info prints A's mocap line");
    let gaps = number_before(line_a, "gaps > 1.5× period");
    let missing = number_before(line_a, "frames missing");
    assert!(gaps > 0, "the simulated flight has dropouts: {line_a}");

    catbench(&["-q", "replay", log_s, "--report", report_s]);
    let html = std::fs::read_to_string(&report).unwrap();
    assert_eq!(number_before(&html, "</td></tr>\n<tr><th>mocap frames missing"), gaps, "gaps");
    let after = &html[html.find("mocap frames missing in them</th><td>").unwrap()..];
    assert_eq!(number_before(after, "</td>"), missing, "frames missing");
}
