//! Bad samples: why a mocap sample did not become a frame, and the counts per
//! reason. Every skipped sample is counted, reported to the sinks and kept
//! out of the statistics; none of them stops a replay.

use std::fmt;

/// Why a mocap message or sample was skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SkipReason {
    /// A's pose has a NaN or infinite coordinate (an occluded body, say).
    NonFinitePoseA,
    /// B's pose has a NaN or infinite coordinate; the B message is not used.
    NonFinitePoseB,
    /// A's stamp is earlier than the one before it.
    OutOfOrderA,
    /// B's stamp is earlier than the one before it.
    OutOfOrderB,
    /// A's stamp equals the one before it.
    DuplicateA,
    /// B's stamp equals the one before it.
    DuplicateB,
    /// A lone stamp of A far ahead of its neighbours (the next stamp returns
    /// to the old timeline): the jumped sample is dropped.
    StampJumpA,
    /// A lone stamp of B far ahead of its neighbours: that B message is dropped.
    StampJumpB,
    /// No B samples at most `max_gap` apart around A's stamp.
    NoBracketingB,
    /// The quadrotors are at least a cable length apart: taut or impossible.
    SpanAtCableLength,
    /// The log's reference (`/catenary/setpoint`) has no setpoint at or before this stamp.
    NoSetpoint,
    /// The reference setpoint cannot be mapped to the quadrotors (a
    /// half-span the cable cannot reach, a non-finite value).
    ReferenceUnreachable,
    /// The estimator failed for another reason than a taut span.
    ModelFailed,
}

impl SkipReason {
    /// Every reason, in report order.
    pub const ALL: [SkipReason; 13] = [
        SkipReason::NonFinitePoseA,
        SkipReason::NonFinitePoseB,
        SkipReason::OutOfOrderA,
        SkipReason::OutOfOrderB,
        SkipReason::DuplicateA,
        SkipReason::DuplicateB,
        SkipReason::StampJumpA,
        SkipReason::StampJumpB,
        SkipReason::NoBracketingB,
        SkipReason::SpanAtCableLength,
        SkipReason::NoSetpoint,
        SkipReason::ReferenceUnreachable,
        SkipReason::ModelFailed,
    ];

    /// A stable snake_case name, for JSON keys and tables.
    pub fn name(self) -> &'static str {
        match self {
            SkipReason::NonFinitePoseA => "non_finite_pose_a",
            SkipReason::NonFinitePoseB => "non_finite_pose_b",
            SkipReason::OutOfOrderA => "out_of_order_a",
            SkipReason::OutOfOrderB => "out_of_order_b",
            SkipReason::DuplicateA => "duplicate_a",
            SkipReason::DuplicateB => "duplicate_b",
            SkipReason::StampJumpA => "stamp_jump_a",
            SkipReason::StampJumpB => "stamp_jump_b",
            SkipReason::NoBracketingB => "no_bracketing_b",
            SkipReason::SpanAtCableLength => "span_at_cable_length",
            SkipReason::NoSetpoint => "no_setpoint",
            SkipReason::ReferenceUnreachable => "reference_unreachable",
            SkipReason::ModelFailed => "model_failed",
        }
    }

    /// Whether this reason loses one of A's samples (a dropout on the sample
    /// clock). B-only problems lose no sample by themselves.
    pub fn drops_sample(self) -> bool {
        !matches!(self, SkipReason::NonFinitePoseB | SkipReason::OutOfOrderB | SkipReason::DuplicateB | SkipReason::StampJumpB)
    }

    /// Whether the association of the mocap streams finds (and counts)
    /// this reason; the others come from the reference and the replay step.
    pub fn is_association_reason(self) -> bool {
        !matches!(self, SkipReason::SpanAtCableLength | SkipReason::NoSetpoint | SkipReason::ReferenceUnreachable | SkipReason::ModelFailed)
    }

    fn index(self) -> usize {
        SkipReason::ALL.iter().position(|r| *r == self).unwrap_or(0)
    }
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One skipped message or sample, as the sinks see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skip {
    /// Header stamp of the message, nanoseconds.
    pub stamp_ns: i64,
    pub reason: SkipReason,
}

/// Counts per skip reason, plus the stamp jumps of A's stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SkipCounts {
    counts: [u64; SkipReason::ALL.len()],
    /// Gaps between consecutive A stamps larger than `max_gap` (the samples
    /// around them are kept; the gap is a dropout of the mocap itself).
    pub stamp_jumps: u64,
}

impl SkipCounts {
    pub fn add(&mut self, reason: SkipReason) {
        self.counts[reason.index()] += 1;
    }

    pub fn get(&self, reason: SkipReason) -> u64 {
        self.counts[reason.index()]
    }

    /// Samples of A lost, over all reasons that lose a sample.
    pub fn dropped_samples(&self) -> u64 {
        SkipReason::ALL.iter().filter(|r| r.drops_sample()).map(|r| self.get(*r)).sum()
    }

    /// All skipped messages, A and B.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// (reason, count) for every reason with a non-zero count.
    pub fn nonzero(&self) -> impl Iterator<Item = (SkipReason, u64)> + '_ {
        SkipReason::ALL.iter().map(|r| (*r, self.get(*r))).filter(|(_, n)| *n > 0)
    }

    /// Add another run's counts (batch totals).
    pub fn merge(&mut self, other: &SkipCounts) {
        for (a, b) in self.counts.iter_mut().zip(other.counts.iter()) {
            *a += b;
        }
        self.stamp_jumps += other.stamp_jumps;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_separate_sample_drops_from_b_problems() {
        let mut c = SkipCounts::default();
        c.add(SkipReason::NonFinitePoseA);
        c.add(SkipReason::NonFinitePoseB);
        c.add(SkipReason::NonFinitePoseB);
        c.add(SkipReason::SpanAtCableLength);
        assert_eq!(c.dropped_samples(), 2);
        assert_eq!(c.total(), 4);
        assert_eq!(c.get(SkipReason::NonFinitePoseB), 2);
        let names: Vec<_> = c.nonzero().map(|(r, n)| (r.name(), n)).collect();
        assert_eq!(names, vec![("non_finite_pose_a", 1), ("non_finite_pose_b", 2), ("span_at_cable_length", 1)]);
    }
}
