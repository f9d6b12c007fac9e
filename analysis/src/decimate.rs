//! Streaming min/max decimation of a time series for plotting: at most
//! `max_points` points whatever the flight's length, keeping each bucket's
//! minimum and maximum so spikes survive. Memory is O(max_points).
//!
//! Samples go into buckets of `width` consecutive samples; each bucket keeps
//! its (t, v) at the minimum and at the maximum. When the buckets fill the
//! budget, neighbours merge pairwise and `width` doubles. The output is every
//! bucket's extremes in time order (two points per bucket at most).

/// One bucket's extremes as (t, v).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bucket {
    min: (f64, f64),
    max: (f64, f64),
}

impl Bucket {
    fn of(t: f64, v: f64) -> Self {
        Bucket { min: (t, v), max: (t, v) }
    }

    fn add(&mut self, t: f64, v: f64) {
        if v < self.min.1 {
            self.min = (t, v);
        }
        if v > self.max.1 {
            self.max = (t, v);
        }
    }

    fn merge(self, later: Bucket) -> Bucket {
        Bucket { min: if later.min.1 < self.min.1 { later.min } else { self.min }, max: if later.max.1 > self.max.1 { later.max } else { self.max } }
    }
}

/// A min/max-preserving decimator of one series.
#[derive(Debug, Clone)]
pub struct MinMaxDecimator {
    /// Full buckets allowed before a merge (even, ≥ 2).
    capacity: usize,
    width: u64,
    buckets: Vec<Bucket>,
    current: Option<Bucket>,
    in_current: u64,
    /// Non-finite values skipped.
    skipped: u64,
}

impl MinMaxDecimator {
    /// A decimator that returns at most `max_points` points (at least 8).
    pub fn new(max_points: usize) -> Self {
        // Full buckets plus the partial one, two points each, stay within budget.
        let capacity = ((max_points.max(8) / 2) - 1) & !1;
        MinMaxDecimator { capacity, width: 1, buckets: Vec::with_capacity(capacity), current: None, in_current: 0, skipped: 0 }
    }

    /// Add one sample (seconds, value). Non-finite values are skipped.
    pub fn push(&mut self, t: f64, v: f64) {
        if !t.is_finite() || !v.is_finite() {
            self.skipped += 1;
            return;
        }
        match self.current.as_mut() {
            Some(b) => b.add(t, v),
            None => self.current = Some(Bucket::of(t, v)),
        }
        self.in_current += 1;
        if self.in_current == self.width {
            self.buckets.extend(self.current.take());
            self.in_current = 0;
            if self.buckets.len() >= self.capacity {
                self.halve();
            }
        }
    }

    fn halve(&mut self) {
        let merged: Vec<Bucket> = self.buckets.chunks(2).map(|p| if p.len() == 2 { p[0].merge(p[1]) } else { p[0] }).collect();
        self.buckets = merged;
        self.width *= 2;
    }

    /// Samples per bucket now.
    pub fn width(&self) -> u64 {
        self.width
    }

    /// Non-finite samples skipped.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The decimated series in time order.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(2 * (self.buckets.len() + 1));
        for b in self.buckets.iter().chain(self.current.iter()) {
            let (first, second) = if b.min.0 <= b.max.0 { (b.min, b.max) } else { (b.max, b.min) };
            out.push(first);
            if second != first {
                out.push(second);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_series_pass_through_unchanged() {
        let mut d = MinMaxDecimator::new(4000);
        let input: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, (i as f64).sin())).collect();
        input.iter().for_each(|(t, v)| d.push(*t, *v));
        assert_eq!(d.points(), input);
    }

    #[test]
    fn long_series_stay_within_budget_and_keep_extremes() {
        let mut d = MinMaxDecimator::new(1000);
        let n = 864_000;
        // A single spike in the middle and a dip near the end.
        let value = |i: usize| {
            if i == 400_001 {
                50.0
            } else if i == 800_003 {
                -70.0
            } else {
                (i as f64 / 120.0 * 0.3).sin()
            }
        };
        for i in 0..n {
            d.push(i as f64 / 120.0, value(i));
        }
        d.push(1.0, f64::NAN);
        let p = d.points();
        assert!(p.len() <= 1000, "{} points", p.len());
        assert!(p.len() > 400, "{} points", p.len());
        assert!(p.contains(&(400_001.0 / 120.0, 50.0)));
        assert!(p.contains(&(800_003.0 / 120.0, -70.0)));
        assert!(p.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        // Only input samples come out.
        assert!(p.iter().all(|&(t, v)| value((t * 120.0).round() as usize) == v));
        assert_eq!(d.skipped(), 1);
    }
}
