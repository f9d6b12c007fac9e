//! The cadence of a pose stream as the associator accepts it: how many
//! poses, the span of their stamps, the typical (median) gap between them,
//! and the gaps longer than `--max-gap`. It is what a warning about samples
//! given up quotes ("B's poses are 134 ms apart; `--max-gap` is 0.05 s"),
//! measured from the stream, in constant memory.
//!
//! The gaps go into a histogram of 64 bins an octave (under 1.6 % wide),
//! each keeping the sum of its gaps: the median is the mean gap of the bin
//! that holds it, so a steady cadence comes out exact, and a jittery one
//! within a bin's width. A gap costs a few integer operations.

/// Bins per octave (the gap's top bits after its leading one).
const SUB_BITS: u32 = 6;
const SUB: usize = 1 << SUB_BITS;
/// Octaves above the exact range: gaps up to 2^40 ns (18 minutes) are
/// binned, longer ones share the last bin.
const OCTAVES: usize = 40 - SUB_BITS as usize;
const BINS: usize = SUB + OCTAVES * SUB;

/// The bin of a gap, ns (> 0): exact below [`SUB`], else by octave and its
/// top [`SUB_BITS`] bits.
#[inline]
fn bin(gap: u64) -> usize {
    if gap < SUB as u64 {
        return gap as usize;
    }
    let octave = (63 - gap.leading_zeros()) as usize - SUB_BITS as usize;
    let top = ((gap >> octave) as usize) & (SUB - 1);
    (SUB + octave * SUB + top).min(BINS - 1)
}

/// Gaps between a stream's accepted stamps, binned; see the module doc.
#[derive(Debug, Clone)]
pub struct Cadence {
    /// Per bin: the gaps in it and their sum, ns.
    bins: Box<[[u64; 2]; BINS]>,
    over_max: u64,
    longest: i64,
    first: Option<i64>,
    last: i64,
}

impl Default for Cadence {
    fn default() -> Self {
        Cadence { bins: Box::new([[0; 2]; BINS]), over_max: 0, longest: 0, first: None, last: 0 }
    }
}

impl Cadence {
    /// One accepted pose at `stamp`, after the one at `prev` (`None`: the
    /// stream's first); gaps longer than `max_gap` ns are counted apart.
    /// (Every pose of a flight passes here: a few integer operations.)
    #[inline]
    pub fn push(&mut self, stamp: i64, prev: Option<i64>, max_gap: i64) {
        self.last = stamp;
        let Some(p) = prev else {
            self.first = Some(stamp);
            return;
        };
        // Accepted stamps increase: the gap is positive.
        let gap = (stamp - p).max(1);
        let bin = &mut self.bins[bin(gap as u64)];
        bin[0] += 1;
        bin[1] += gap as u64;
        self.over_max += u64::from(gap > max_gap);
        self.longest = self.longest.max(gap);
    }

    /// The gaps seen.
    fn gaps(&self) -> u64 {
        self.bins.iter().map(|b| b[0]).sum()
    }

    /// The median gap, ns: the mean gap of the bin that holds it.
    fn median_gap(&self, gaps: u64) -> Option<i64> {
        let half = gaps.div_ceil(2);
        let mut seen = 0u64;
        for [count, sum] in self.bins.iter() {
            seen += count;
            if *count > 0 && seen >= half {
                return Some((sum / count) as i64);
            }
        }
        None
    }

    /// What a report quotes of the stream.
    pub fn times(&self) -> PoseTimes {
        let gaps = self.gaps();
        PoseTimes {
            poses: self.first.map_or(0, |_| gaps + 1),
            first_ns: self.first,
            last_ns: self.first.map(|_| self.last),
            median_gap_ns: self.median_gap(gaps),
            gaps_over_max: self.over_max,
            longest_gap_ns: (gaps > 0).then_some(self.longest),
        }
    }
}

/// A pose stream's accepted stamps, summed up (see [`Cadence`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PoseTimes {
    /// Poses accepted (finite, in order, not repeating a stamp).
    pub poses: u64,
    /// Stamps of the first and last accepted pose, ns.
    pub first_ns: Option<i64>,
    pub last_ns: Option<i64>,
    /// The typical gap between consecutive poses, ns.
    pub median_gap_ns: Option<i64>,
    /// Gaps longer than `--max-gap`.
    pub gaps_over_max: u64,
    /// The longest gap, ns.
    pub longest_gap_ns: Option<i64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    #[test]
    fn a_steady_cadence_has_its_exact_gap_as_median() {
        let mut c = Cadence::default();
        let mut prev = None;
        for k in 0..1000 {
            let t = k * 134 * MS;
            c.push(t, prev, 50 * MS);
            prev = Some(t);
        }
        let t = c.times();
        assert_eq!((t.poses, t.median_gap_ns, t.gaps_over_max, t.longest_gap_ns), (1000, Some(134 * MS), 999, Some(134 * MS)));
        assert_eq!((t.first_ns, t.last_ns), (Some(0), Some(999 * 134 * MS)));
    }

    #[test]
    fn the_median_ignores_a_few_long_gaps_and_stays_within_a_bin_of_jitter() {
        let mut c = Cadence::default();
        let mut t = 0i64;
        let mut prev = None;
        for k in 0..10_000i64 {
            // 8.33 ms ± 50 µs, and a 3 s dropout every 1000 poses.
            t += 8_333_333 + (k % 7 - 3) * 16_000 + if k % 1000 == 999 { 3_000 * MS } else { 0 };
            c.push(t, prev, 50 * MS);
            prev = Some(t);
        }
        let times = c.times();
        let median = times.median_gap_ns.unwrap() as f64;
        assert!((median / 8_333_333.0 - 1.0).abs() < 0.016, "{median}");
        assert_eq!(times.gaps_over_max, 10);
        assert!(times.longest_gap_ns.unwrap() > 3_000 * MS);
    }

    #[test]
    fn bins_grow_with_the_gap_and_stay_in_range() {
        let mut last = 0;
        for g in [1u64, 2, 63, 64, 65, 127, 128, 1 << 20, (1 << 20) + 20_000, 1 << 39, 1 << 45, u64::MAX] {
            let b = bin(g);
            assert!(b >= last && b < BINS, "{g}: {b}");
            last = b;
        }
        assert_eq!(c_empty().times(), PoseTimes::default());
    }

    fn c_empty() -> Cadence {
        Cadence::default()
    }
}
