//! Latency from a pose's arrival to its estimate's publication, per frame:
//! a histogram at microsecond resolution up to 100 ms (beyond: counted in
//! the last bucket), so memory is fixed however long the flight.

/// Buckets of 1 µs: 0 … 99,999 µs, and everything slower in the last one.
const BUCKETS: usize = 100_000;

/// A latency histogram.
#[derive(Debug, Clone)]
pub struct Latency {
    counts: Vec<u32>,
    n: u64,
    max_us: u64,
}

impl Default for Latency {
    fn default() -> Self {
        Latency { counts: vec![0; BUCKETS], n: 0, max_us: 0 }
    }
}

impl Latency {
    /// Count one latency of `us` microseconds.
    pub fn add(&mut self, us: u64) {
        let i = (us as usize).min(BUCKETS - 1);
        self.counts[i] = self.counts[i].saturating_add(1);
        self.n += 1;
        self.max_us = self.max_us.max(us);
    }

    /// How many were counted.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The `p`-quantile (0 < p ≤ 1) in microseconds: the smallest latency
    /// that at least a fraction `p` of the frames stayed within; `None` when empty.
    pub fn quantile_us(&self, p: f64) -> Option<u64> {
        if self.n == 0 {
            return None;
        }
        let rank = ((p.clamp(0.0, 1.0) * self.n as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (us, c) in self.counts.iter().enumerate() {
            seen += u64::from(*c);
            if seen >= rank {
                return Some(if us == BUCKETS - 1 { self.max_us } else { us as u64 });
            }
        }
        Some(self.max_us)
    }

    /// The slowest, microseconds.
    pub fn max_us(&self) -> u64 {
        self.max_us
    }

    /// `p50 … µs, p99 … µs, max … µs (n frames)`, or `none`.
    pub fn describe(&self) -> String {
        match (self.quantile_us(0.5), self.quantile_us(0.99)) {
            (Some(p50), Some(p99)) => format!("p50 {p50} µs, p99 {p99} µs, max {} µs ({} frames)", self.max_us, self.n),
            _ => "none".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_the_smallest_latency_covering_the_fraction() {
        let mut l = Latency::default();
        assert_eq!(l.quantile_us(0.5), None);
        for us in 1..=100 {
            l.add(us);
        }
        assert_eq!((l.quantile_us(0.5), l.quantile_us(0.99), l.quantile_us(1.0)), (Some(50), Some(99), Some(100)));
        l.add(250_000);
        assert_eq!((l.quantile_us(1.0), l.max_us(), l.count()), (Some(250_000), 250_000, 101));
        assert!(l.describe().starts_with("p50 51 µs, p99 100 µs"), "{}", l.describe());
    }
}
