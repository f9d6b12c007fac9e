//! The warning of a run that gave up more than 1 % of A's samples, for any
//! reason: each reason with its count and what the run saw that explains
//! it, measured from the streams ("B's poses are 134 ms apart (median);
//! `--max-gap` is 0.05 s", "16,701 of A's stamps repeat the one before").
//! A run that loses that much still replays what it can, but never quietly.

use crate::cadence::PoseTimes;
use crate::run::{ReplayConfig, RunSummary};
use crate::skip::SkipReason;
use crate::stamps::StampKind;

/// The share of A's samples a run may give up without a warning.
pub const WARN_FRACTION: f64 = 0.01;

/// The warning for `summary`, if it gave up more than [`WARN_FRACTION`] of
/// A's samples (given up: every reason that loses one, the flagged spans too).
pub fn warning(summary: &RunSummary, cfg: &ReplayConfig) -> Option<String> {
    let lost = summary.counts.dropped_samples();
    let total = summary.frames + lost;
    if total == 0 || (lost as f64) <= WARN_FRACTION * total as f64 {
        return None;
    }
    let reasons: Vec<String> = SkipReason::ALL
        .iter()
        .filter(|r| r.drops_sample())
        .map(|&r| (r, summary.counts.get(r)))
        .filter(|(_, n)| *n > 0)
        .map(|(r, n)| format!("{} ({r})", explain(r, n, summary, cfg)))
        .collect();
    Some(format!("gave up {} of A's {} samples ({:.1} %): {}", thousands(lost), thousands(total), 100.0 * lost as f64 / total as f64, reasons.join("; ")))
}

/// One reason's count and what was seen.
fn explain(r: SkipReason, n: u64, s: &RunSummary, cfg: &ReplayConfig) -> String {
    let n_text = thousands(n);
    match r {
        SkipReason::DuplicateA => format!("{n_text} of A's stamps repeat the one before{}", log_hint(s)),
        SkipReason::OutOfOrderA => format!("{n_text} of A's stamps are earlier than the one before{}", late_hint(s)),
        SkipReason::NonFinitePoseA => format!("{n_text} of A's poses are NaN or infinite (the body was not tracked)"),
        SkipReason::StampJumpA => format!("{n_text} of A's stamps jump far ahead of the stamps around them"),
        SkipReason::NoBracketingB => format!("{n_text} samples have no two B poses at most `--max-gap` apart around them: {}", b_seen(s, cfg)),
        SkipReason::SpanAtCableLength => {
            format!("{n_text} samples have the quadrotors at least the cable length ({} m) apart", catenary::Compact(cfg.step.cable.length))
        }
        SkipReason::NoSetpoint => format!("{n_text} samples come before the log's first setpoint"),
        SkipReason::ReferenceUnreachable => format!("{n_text} samples have a reference the cable cannot reach"),
        _ => format!("{n_text} samples failed in the estimator"),
    }
}

/// What B's stream showed, for samples with no B around them.
fn b_seen(s: &RunSummary, cfg: &ReplayConfig) -> String {
    let (a, b) = (&s.poses[0], &s.poses[1]);
    let gap = cfg.association.max_gap_ns;
    let max_gap = format!("`--max-gap` is {} s", catenary::Compact(gap as f64 / 1e9));
    let Some(median) = b.median_gap_ns else {
        return format!("B has {} usable poses", thousands(b.poses));
    };
    let mut seen = Vec::new();
    if median > gap {
        seen.push(format!("B's poses are {} apart (median); {max_gap}", duration(median)));
    } else if b.gaps_over_max > 0 {
        let longest = b.longest_gap_ns.map_or_else(String::new, |l| format!(", the longest {}", duration(l)));
        seen.push(format!("{} of B's gaps are longer than {max_gap}{longest}", thousands(b.gaps_over_max)));
    }
    if let Some(apart) = spans_apart(a, b, s.t0_ns, gap) {
        seen.push(apart);
    }
    if s.ahead_of_b > 0 {
        let horizon = duration(cfg.association.horizon_ns);
        seen.push(format!(
            "{} of them found no B after them within {horizon} of A's later poses (B behind A in the log, or B stopped)",
            thousands(s.ahead_of_b)
        ));
    }
    if seen.is_empty() {
        seen.push(format!("B's poses are {} apart (median); {max_gap}", duration(median)));
    }
    seen.join(", ")
}

/// A's and B's spans of stamps, when B's does not cover A's.
fn spans_apart(a: &PoseTimes, b: &PoseTimes, t0: Option<i64>, gap: i64) -> Option<String> {
    let (a0, a1, b0, b1) = (a.first_ns?, a.last_ns?, b.first_ns?, b.last_ns?);
    if a0 + gap >= b0 && a1 <= b1 + gap {
        return None;
    }
    let t0 = t0.unwrap_or(a0);
    let t = |ns: i64| format!("{:.3}", (ns - t0) as f64 * 1e-9);
    Some(format!("B's poses cover {}–{} s and A's {}–{} s (from A's first pose)", t(b0), t(b1), t(a0), t(a1)))
}

/// `; its log times advance: …` when A's header stamps were kept although
/// they do not advance.
fn log_hint(s: &RunSummary) -> String {
    match s.stamps.iter().find(|x| x.stream == "pose_a") {
        Some(x) if x.used == StampKind::Header && x.header_stuck() => {
            format!(" ({}: {}; `--stamps log` replays on them)", x.topic, x.seen())
        }
        _ => String::new(),
    }
}

/// The container's late messages, when there were any.
fn late_hint(s: &RunSummary) -> String {
    match s.time_order {
        Some(o) if o.late_messages > 0 => format!(" ({} messages came out of time order from the {})", thousands(o.late_messages), o.method.name()),
        _ => String::new(),
    }
}

/// `134 ms`, `3.2 s`, `850 µs`: three significant figures.
pub fn duration(ns: i64) -> String {
    let s = ns as f64 * 1e-9;
    let (v, unit) = if s.abs() >= 1.0 {
        (s, "s")
    } else if s.abs() >= 1e-3 {
        (s * 1e3, "ms")
    } else {
        (s * 1e6, "µs")
    };
    let decimals = if v.abs() >= 100.0 {
        0
    } else if v.abs() >= 10.0 {
        1
    } else {
        2
    };
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text };
    format!("{text} {unit}")
}

/// `16,701`.
pub fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skip::SkipCounts;

    fn config(max_gap_ns: i64) -> ReplayConfig {
        let cable = catenary::Catenary { length: 2.0, mass: 0.0 };
        let step =
            crate::StepParams { cable, gains: catenary::Gains::paper_defaults(), estimator: catenary::EstimatorKind::General, uncertainty: Default::default() };
        let association = crate::AssociationConfig { max_gap_ns, ..Default::default() };
        ReplayConfig { step, association, reference: crate::ReferenceSource::Logged, t0_ns: None, velocity_cutoff_hz: 15.0, load: Default::default() }
    }

    #[test]
    fn numbers_read_as_people_write_them() {
        assert_eq!((thousands(0), thousands(999), thousands(16_701), thousands(1_234_567)), ("0".into(), "999".into(), "16,701".into(), "1,234,567".into()));
        assert_eq!(duration(134_000_000), "134 ms");
        assert_eq!(duration(3_200_000_000), "3.2 s");
        assert_eq!(duration(8_333_333), "8.33 ms");
        assert_eq!(duration(850_000), "850 µs");
    }

    #[test]
    fn one_percent_or_less_is_quiet_and_more_says_why_with_figures() {
        let mut s = RunSummary { frames: 990, ..Default::default() };
        (0..10).for_each(|_| s.counts.add(SkipReason::NoBracketingB));
        assert_eq!(warning(&s, &config(50_000_000)), None);
        s.frames = 100;
        s.poses[0] = PoseTimes { poses: 110, first_ns: Some(0), last_ns: Some(1_000_000_000), median_gap_ns: Some(9_000_000), ..Default::default() };
        s.poses[1] =
            PoseTimes { poses: 8, first_ns: Some(0), last_ns: Some(1_000_000_000), median_gap_ns: Some(134_000_000), gaps_over_max: 7, ..Default::default() };
        let w = warning(&s, &config(50_000_000)).unwrap();
        assert!(w.starts_with("gave up 10 of A's 110 samples (9.1 %): 10 samples have no two B poses"), "{w}");
        assert!(w.contains("B's poses are 134 ms apart (median); `--max-gap` is 0.05 s (no_bracketing_b)"), "{w}");
    }

    #[test]
    fn repeated_stamps_are_counted_and_the_log_times_suggested() {
        let mut counts = SkipCounts::default();
        (0..16_701).for_each(|_| counts.add(SkipReason::DuplicateA));
        let stamps = vec![crate::StreamStamps { stream: "pose_a", topic: "/cf1/pose".into(), used: StampKind::Header, probed: 8, stuck: 8, log_advances: 7 }];
        let s = RunSummary { frames: 1, counts, stamps, ..Default::default() };
        let w = warning(&s, &config(50_000_000)).unwrap();
        assert!(
            w.starts_with("gave up 16,701 of A's 16,702 samples (100.0 %): 16,701 of A's stamps repeat the one before (/cf1/pose: 8 of the first 8"),
            "{w}"
        );
        assert!(w.contains("`--stamps log` replays on them) (duplicate_a)"), "{w}");
    }

    #[test]
    fn b_ending_early_is_shown_by_the_spans() {
        let mut s = RunSummary { frames: 50, t0_ns: Some(0), ..Default::default() };
        (0..50).for_each(|_| s.counts.add(SkipReason::NoBracketingB));
        s.poses[0] = PoseTimes { poses: 100, first_ns: Some(0), last_ns: Some(10_000_000_000), median_gap_ns: Some(100_000_000), ..Default::default() };
        s.poses[1] = PoseTimes { poses: 50, first_ns: Some(0), last_ns: Some(5_000_000_000), median_gap_ns: Some(10_000_000), ..Default::default() };
        s.ahead_of_b = 40;
        let w = warning(&s, &config(50_000_000)).unwrap();
        assert!(w.contains("B's poses cover 0.000–5.000 s and A's 0.000–10.000 s"), "{w}");
        assert!(w.contains("40 of them found no B after them within 1 s of A's later poses"), "{w}");
    }
}
