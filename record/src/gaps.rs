//! Mocap gaps: frames the motion-capture system never delivered, found from
//! a pose stream's header stamps as intervals longer than 1.5× the nominal
//! period. The period is the median of the first intervals, so the tracker
//! streams: it keeps only those and the gaps it found.
//!
//! The one detector of the workbench: `catbench info` (per pose stream) and
//! the HTML report (on the sample clock, A's stamps) both count with it, so
//! they agree on the same log.

/// Intervals used to find the nominal mocap period.
const PERIOD_INTERVALS: usize = 64;
/// An interval longer than this many periods is a gap.
const GAP_FACTOR: f64 = 1.5;
/// Gap times kept for the report (the counts go on past it).
const MAX_GAP_TIMES: usize = 10_000;

/// Streaming detector of gaps in a monotonic stamp sequence (nanoseconds).
#[derive(Debug, Clone, Default)]
pub struct MocapGaps {
    last_ns: Option<i64>,
    /// (interval end stamp, interval) seen before the period is known.
    pending: Vec<(i64, i64)>,
    period_ns: Option<i64>,
    gaps: u64,
    missing_frames: u64,
    longest_gap_ns: i64,
    gap_stamps_ns: Vec<i64>,
}

impl MocapGaps {
    /// A stamp of the sample clock; stamps not after the last are ignored
    /// (out-of-order and duplicate stamps are counted elsewhere).
    pub fn observe(&mut self, stamp_ns: i64) {
        let Some(last) = self.last_ns.replace(stamp_ns) else { return };
        if stamp_ns <= last {
            self.last_ns = Some(last);
            return;
        }
        let interval = stamp_ns - last;
        match self.period_ns {
            Some(period) => self.judge(stamp_ns, interval, period),
            None => {
                self.pending.push((stamp_ns, interval));
                if self.pending.len() >= PERIOD_INTERVALS {
                    self.settle();
                }
            }
        }
    }

    /// The nominal period, ns, once known (after the first intervals, or `finish`).
    pub fn period_ns(&self) -> Option<i64> {
        self.period_ns.or_else(|| self.settled().period_ns)
    }

    /// Intervals longer than 1.5 periods.
    pub fn gaps(&self) -> u64 {
        self.settled().gaps
    }

    /// Frames missing in those gaps (interval / period − 1, rounded).
    pub fn missing_frames(&self) -> u64 {
        self.settled().missing_frames
    }

    /// The longest gap, ns (0 without one).
    pub fn longest_gap_ns(&self) -> i64 {
        self.settled().longest_gap_ns
    }

    /// The stamps that end each gap, ns (at most the first 10,000).
    pub fn gap_stamps_ns(&self) -> Vec<i64> {
        self.settled().gap_stamps_ns
    }

    fn settled(&self) -> MocapGaps {
        let mut s = self.clone();
        s.settle();
        s
    }

    fn settle(&mut self) {
        if self.period_ns.is_some() || self.pending.is_empty() {
            return;
        }
        let mut intervals: Vec<i64> = self.pending.iter().map(|p| p.1).collect();
        let mid = intervals.len() / 2;
        let period = *intervals.select_nth_unstable(mid).1;
        self.period_ns = Some(period);
        for (stamp, interval) in std::mem::take(&mut self.pending) {
            self.judge(stamp, interval, period);
        }
    }

    fn judge(&mut self, stamp_ns: i64, interval: i64, period: i64) {
        if (interval as f64) <= GAP_FACTOR * period as f64 {
            return;
        }
        self.gaps += 1;
        self.longest_gap_ns = self.longest_gap_ns.max(interval);
        self.missing_frames += ((interval as f64 / period as f64).round() as u64).saturating_sub(1).max(1);
        if self.gap_stamps_ns.len() < MAX_GAP_TIMES {
            self.gap_stamps_ns.push(stamp_ns);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: i64 = 8_333_333; // 120 Hz

    #[test]
    fn finds_each_gap_and_the_frames_missing_in_it() {
        let mut g = MocapGaps::default();
        let missing = [100, 101, 102, 300, 777];
        for i in (0..1000).filter(|i| !missing.contains(i)) {
            g.observe(i * P);
        }
        assert_eq!(g.period_ns(), Some(P));
        assert_eq!(g.gaps(), 3);
        assert_eq!(g.missing_frames(), 5);
        assert_eq!(g.gap_stamps_ns(), vec![103 * P, 301 * P, 778 * P]);
        assert_eq!(g.longest_gap_ns(), 4 * P);
    }

    #[test]
    fn a_gap_among_the_first_intervals_is_judged_once_the_period_is_known() {
        let mut g = MocapGaps::default();
        for i in (0..20).filter(|&i| i != 5) {
            g.observe(i * P);
        }
        // Fewer intervals than needed for the period: settled on demand.
        assert_eq!((g.gaps(), g.missing_frames()), (1, 1));
    }

    #[test]
    fn out_of_order_and_duplicate_stamps_are_not_gaps() {
        let mut g = MocapGaps::default();
        for i in 0..200 {
            g.observe(i * P);
            if i == 50 {
                g.observe(i * P);
                g.observe(10 * P);
            }
        }
        assert_eq!((g.gaps(), g.missing_frames()), (0, 0));
    }

    #[test]
    fn no_stamps_no_gaps() {
        let g = MocapGaps::default();
        assert_eq!((g.gaps(), g.missing_frames(), g.period_ns()), (0, 0, None));
    }
}
