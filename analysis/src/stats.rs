//! Per-axis error statistics of a flight: the streaming accumulator sink
//! ([`StatsSink`]) and what it computes ([`ErrorStats`]).
//!
//! Definitions (errors are desired − estimated, see [`replay::Errors`]):
//! - `mean` μ = Σe / n; `std` σ = population standard deviation (ddof 0);
//! - `mean_abs` = Σ|e| / n; `rmse` = √(Σe² / n); `max_abs` = max |e|;
//! - `median`: for an even n the mean of the two middle values;
//! - `p95_abs`: the 95th percentile of |e| by linear interpolation between
//!   order statistics (numpy's default `method="linear"`, Hyndman–Fan type 7):
//!   with |e| sorted ascending as v₀ ≤ … ≤ vₙ₋₁, h = 0.95 (n − 1) and
//!   p95 = v⌊h⌋ + (h − ⌊h⌋)(v⌊h⌋₊₁ − v⌊h⌋);
//! - the 3-D lowest-point error norm ‖(eₓ, e_y, e_z)‖ gets evo APE's set:
//!   rmse, mean, median, std (ddof 0), min, max, sse = Σ‖e‖².
//!
//! Computation: values are stored (a frame is 6 × f64, so a 1-hour 120 Hz
//! flight keeps about 21 MB). Means, σ, RMSE, sse and extremes are passes
//! over the stored slices with numpy's pairwise summation (so they agree
//! with numpy to ~1e-15), σ by the corrected two-pass formula. The median
//! and the percentile are one O(n) selection each
//! (`select_nth_unstable_by(f64::total_cmp)`) in a reused scratch buffer
//! ([`crate::order`]); the five axes, the norm and the predicted σ are found
//! at once (rayon), each task with its own buffer.
//! Why not a crate: polars' aggregations give the same numbers but need an
//! owned copy of each column per statistic, and a fresh 7 MB buffer costs
//! ≈ 7 ms of page faults on this machine — more than the statistics
//! themselves; statrs's `quantile` is not numpy's linear (type 7) estimator
//! and its order statistics answer NaN on empty data.
//!
//! A frame enters the statistics when its `t` lies in the [`Window`] and all
//! five errors are finite; non-finite frames are excluded and counted. With
//! no frame left the result is [`AnalysisError::NoSamples`], never NaN.
//! Samples the replay skipped (reported through [`Sink::skipped`]) never
//! reach the statistics; they are counted over the whole flight: `flagged`
//! for a span at the cable length, `dropped` for every other lost sample of A.
//!
//! The same frames feed the statistics of the estimate's uncertainty and,
//! with simulator truth, of its own error ([`crate::uncertainty`]).

use replay::{CONTINUE, Errors, Flow, Frame, Needs, Sink, SinkError, Skip, SkipCounts, SkipReason};
use serde::{Deserialize, Serialize};

use crate::AnalysisError;
use crate::order::Scratch;
pub use crate::statistics::{AxisStats, ErrorStats, NormStats};
pub(crate) use crate::statistics::{axis_stats, norm_stats};
use crate::uncertainty::{DEFAULT_TRUST_THRESHOLD_M, EstimateErrorStats, PredictedStd, UncertaintyAccumulator, UncertaintyStats};

/// The five error axes of the paper's tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
    Psi,
    S,
}

impl Axis {
    /// Every axis, in the paper's order.
    pub const ALL: [Axis; 5] = [Axis::X, Axis::Y, Axis::Z, Axis::Psi, Axis::S];

    /// The JSON key: `x`, `y`, `z`, `psi`, `s`.
    pub fn key(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
            Axis::Psi => "psi",
            Axis::S => "s",
        }
    }

    /// The symbol in tables and plots: x, y, z, ψ, s.
    pub fn symbol(self) -> &'static str {
        match self {
            Axis::Psi => "ψ",
            other => other.key(),
        }
    }

    /// SI unit: `m`, or `rad` for ψ.
    pub fn unit(self) -> &'static str {
        match self {
            Axis::Psi => "rad",
            _ => "m",
        }
    }

    /// This axis's component of an error.
    pub fn of(self, e: &Errors) -> f64 {
        match self {
            Axis::X => e.x,
            Axis::Y => e.y,
            Axis::Z => e.z,
            Axis::Psi => e.psi,
            Axis::S => e.s,
        }
    }
}

/// A segment of flight time, seconds (`--from S --to S`). Both ends are
/// inclusive; a missing end is open. The default is the whole flight.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Window {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_s: Option<f64>,
}

impl Window {
    /// The whole flight.
    pub fn all() -> Self {
        Window::default()
    }

    /// `[from_s, to_s]`; errors when an end is not finite or from > to.
    pub fn new(from_s: Option<f64>, to_s: Option<f64>) -> Result<Self, AnalysisError> {
        for (name, v) in [("--from", from_s), ("--to", to_s)] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(AnalysisError::BadWindow(format!("{name} {v} is not a finite time")));
            }
        }
        if let (Some(a), Some(b)) = (from_s, to_s)
            && a > b
        {
            return Err(AnalysisError::BadWindow(format!("--from {a} s is after --to {b} s")));
        }
        Ok(Window { from_s, to_s })
    }

    /// Whether the window is the whole flight.
    pub fn is_all(&self) -> bool {
        self.from_s.is_none() && self.to_s.is_none()
    }

    /// Whether flight time `t` (seconds) lies in the window. NaN lies nowhere.
    pub fn contains(&self, t: f64) -> bool {
        !t.is_nan() && self.from_s.is_none_or(|a| t >= a) && self.to_s.is_none_or(|b| t <= b)
    }
}

/// How many frames and skipped samples the accumulator saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    /// Frames pushed.
    pub seen: u64,
    /// Frames in the statistics.
    pub used: u64,
    /// Frames whose `t` was outside the window.
    pub outside_window: u64,
    /// Frames in the window with a non-finite error (NaN or ±∞), or a NaN `t`.
    pub non_finite: u64,
    /// Samples of A the replay skipped for any reason but the span (whole flight).
    pub dropped: u64,
    /// Samples the replay skipped because the span reached the cable length.
    pub flagged: u64,
}

/// The streaming statistics accumulator: push frames (it is a
/// [`replay::Sink`]), then [`StatsSink::summary`] or
/// [`StatsSink::report`](crate::StatsSink::report).
#[derive(Debug, Clone)]
pub struct StatsSink {
    window: Window,
    /// Stored errors per axis (x, y, z, ψ, s) and the 3-D norm.
    values: [Vec<f64>; 6],
    first_t: Option<f64>,
    last_t: Option<f64>,
    counts: Counts,
    skips: SkipCounts,
    uncertainty: UncertaintyAccumulator,
    /// Predicted σ above which a frame is flagged, metres.
    trust_threshold_m: f64,
}

impl Default for StatsSink {
    fn default() -> Self {
        StatsSink {
            window: Window::default(),
            values: Default::default(),
            first_t: None,
            last_t: None,
            counts: Counts::default(),
            skips: SkipCounts::default(),
            uncertainty: UncertaintyAccumulator::default(),
            trust_threshold_m: DEFAULT_TRUST_THRESHOLD_M,
        }
    }
}

impl StatsSink {
    /// An accumulator over `window` (use [`Window::all`] for the whole flight).
    pub fn new(window: Window) -> Self {
        StatsSink { window, ..Default::default() }
    }

    /// Flag frames whose predicted σ exceeds `metres` (`--trust-threshold`;
    /// default [`DEFAULT_TRUST_THRESHOLD_M`]). Errors unless finite and ≥ 0.
    pub fn with_trust_threshold(mut self, metres: f64) -> Result<Self, AnalysisError> {
        if !(metres.is_finite() && metres >= 0.0) {
            return Err(AnalysisError::BadTrustThreshold { metres });
        }
        self.trust_threshold_m = metres;
        Ok(self)
    }

    /// The statistics of the lowest point's predicted σ, with the error
    /// budget against `errors` (this sink's [`StatsSink::summary`]); `None`
    /// if no frame carried an uncertainty.
    pub fn uncertainty(&self, errors: &ErrorStats) -> Option<UncertaintyStats> {
        self.uncertainty_from(errors, self.uncertainty.predicted())
    }

    /// [`StatsSink::uncertainty`] with the predicted σ's order statistics
    /// already found.
    pub(crate) fn uncertainty_from(&self, errors: &ErrorStats, predicted: [Option<PredictedStd>; 3]) -> Option<UncertaintyStats> {
        let var = |a: &AxisStats| a.std * a.std;
        self.uncertainty.stats(predicted, [var(&errors.x), var(&errors.y), var(&errors.z)], self.trust_threshold_m)
    }

    /// The error statistics and the predicted σ's order statistics, at once
    /// (neither needs the other; the report's tail is these selections).
    pub(crate) fn summary_and_predicted(&self) -> (Result<ErrorStats, AnalysisError>, [Option<PredictedStd>; 3]) {
        rayon::join(|| self.summary(), || self.uncertainty.predicted())
    }

    /// True lowest point − estimated, where the frames hold the simulator's truth.
    pub fn estimate_errors(&self) -> Option<EstimateErrorStats> {
        self.uncertainty.estimate_errors()
    }

    /// The predicted σ of the lowest point's x, y or z (m), in push order,
    /// of the frames in the statistics that have a covariance.
    pub fn predicted_std(&self, axis: Axis) -> &[f64] {
        let k = match axis {
            Axis::Y => 1,
            Axis::Z => 2,
            _ => 0,
        };
        self.uncertainty.std_values(k)
    }

    /// Reserve room for `n` more frames (a 1-hour 120 Hz flight is 432,000).
    pub fn reserve(&mut self, n: usize) {
        self.values.iter_mut().for_each(|v| v.reserve(n));
    }

    pub fn window(&self) -> Window {
        self.window
    }

    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The replay's skips seen, per reason.
    pub fn skip_counts(&self) -> &SkipCounts {
        &self.skips
    }

    /// Flight time span of the frames used, seconds (last t − first t; 0 for one frame).
    pub fn duration_s(&self) -> f64 {
        match (self.first_t, self.last_t) {
            (Some(a), Some(b)) => (b - a).max(0.0),
            _ => 0.0,
        }
    }

    /// The stored errors of one axis, in push order.
    pub fn values(&self, axis: Axis) -> &[f64] {
        &self.values[Axis::ALL.iter().position(|a| *a == axis).unwrap_or(0)]
    }

    /// The stored 3-D lowest-point error norms, metres.
    pub fn norms(&self) -> &[f64] {
        &self.values[5]
    }

    /// Add one sample's errors at flight time `t` (seconds).
    pub fn push_errors(&mut self, t: f64, errors: &Errors) {
        self.accept(t, errors);
    }

    /// [`StatsSink::push_errors`], saying whether the frame entered the statistics.
    fn accept(&mut self, t: f64, errors: &Errors) -> bool {
        self.counts.seen += 1;
        if !self.window.contains(t) {
            if t.is_nan() {
                self.counts.non_finite += 1;
            } else {
                self.counts.outside_window += 1;
            }
            return false;
        }
        let components = [errors.x, errors.y, errors.z, errors.psi, errors.s];
        if components.iter().any(|v| !v.is_finite()) {
            self.counts.non_finite += 1;
            return false;
        }
        for (store, v) in self.values.iter_mut().zip(components) {
            store.push(v);
        }
        self.values[5].push(errors.position_norm());
        self.counts.used += 1;
        self.first_t.get_or_insert(t);
        self.last_t = Some(t);
        true
    }

    /// The statistics of everything pushed so far.
    pub fn summary(&self) -> Result<ErrorStats, AnalysisError> {
        if self.counts.used == 0 {
            let c = self.counts;
            return Err(AnalysisError::NoSamples {
                seen: c.seen,
                outside_window: c.outside_window,
                non_finite: c.non_finite,
                dropped: c.dropped,
                flagged: c.flagged,
            });
        }
        // The five axes and the norm at once, each task with its own scratch.
        use rayon::prelude::*;
        let mut axes = [AxisStats::default(); 5];
        let (_, position_norm) = rayon::join(
            || axes.par_iter_mut().zip(&self.values[..5]).for_each_init(Scratch::default, |s, (out, values)| *out = axis_stats(values, s)),
            || norm_stats(&self.values[5], &mut Scratch::default()),
        );
        let [x, y, z, psi, s] = axes;
        let stats = ErrorStats { x, y, z, psi, s, position_norm };
        for (name, value) in stats.entries() {
            if !value.is_finite() {
                return Err(AnalysisError::NonFiniteStatistic { name, value });
            }
        }
        Ok(stats)
    }
}

impl Sink for StatsSink {
    /// Errors and uncertainty: no controller.
    fn needs(&self) -> Needs {
        Needs::ESTIMATE
    }

    /// Room for the expected frames' values and a quarter more (an
    /// extrapolation a little short would otherwise double every series at
    /// the end), up to [`MAX_RESERVED_FRAMES`].
    fn expect_frames(&mut self, frames: u64) {
        let frames = usize::try_from(frames.saturating_add(frames / 4)).unwrap_or(usize::MAX).min(MAX_RESERVED_FRAMES);
        for store in &mut self.values {
            reserve_for(store, frames);
        }
        self.uncertainty.expect_frames(frames);
    }

    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        if self.accept(frame.t, &frame.errors) {
            self.uncertainty.push(frame, self.trust_threshold_m);
        }
        Ok(CONTINUE)
    }

    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        self.skips.add(skip.reason);
        if skip.reason == SkipReason::SpanAtCableLength {
            self.counts.flagged += 1;
        } else if skip.reason.drops_sample() {
            self.counts.dropped += 1;
        }
        Ok(CONTINUE)
    }
}

/// The most frames a [`Sink::expect_frames`] hint reserves room for: 19
/// hours at 120 Hz (a hint is only a hint; past it, the values grow).
pub const MAX_RESERVED_FRAMES: usize = 1 << 23;

/// Room in `store` for `frames` values in all, if the allocator has it.
pub(crate) fn reserve_for(store: &mut Vec<f64>, frames: usize) {
    // A hint the allocator cannot meet is ignored: the values still grow.
    let _ = store.try_reserve(frames.saturating_sub(store.len()));
}

/// Σ f(x) by pairwise summation, numpy's scheme: blocks of up to 128 values
/// summed in 8 interleaved accumulators, blocks combined pairwise. The
/// rounding error grows as O(log n) (a plain loop: O(n)), and the blocks
/// vectorise.
pub(crate) fn pairwise_sum(values: &[f64], f: &impl Fn(f64) -> f64) -> f64 {
    let [sum] = pairwise_sums(values, &|x| [f(x)]);
    sum
}

/// [`pairwise_sum`] of `K` functions of the values at once, in one pass
/// over them: each of the `K` sums is added in the very order it would be
/// alone, so each is bit for bit its own `pairwise_sum` (the statistics of
/// an hour's 432,000 values read them from memory once, not once a sum).
pub(crate) fn pairwise_sums<const K: usize>(values: &[f64], f: &impl Fn(f64) -> [f64; K]) -> [f64; K] {
    if values.len() <= 128 {
        let mut acc = [[0.0f64; 8]; K];
        let chunks = values.chunks_exact(8);
        let rest = chunks.remainder();
        for c in chunks {
            for (i, x) in c.iter().enumerate() {
                let v = f(*x);
                for k in 0..K {
                    acc[k][i] += v[k];
                }
            }
        }
        let mut sums = acc.map(|a| ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7])));
        for x in rest {
            let v = f(*x);
            for k in 0..K {
                sums[k] += v[k];
            }
        }
        sums
    } else {
        let half = values.len() / 2 / 8 * 8;
        let (low, high) = (pairwise_sums(&values[..half], f), pairwise_sums(&values[half..], f));
        std::array::from_fn(|k| low[k] + high[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_taken_together_are_each_sum_taken_alone_bit_for_bit() {
        // Lengths about the block size and the split, values of mixed sign and scale.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for n in [1, 7, 8, 127, 128, 129, 1000, 100_003] {
            let values: Vec<f64> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x as f64 / u64::MAX as f64 - 0.5) * 10f64.powi((x % 9) as i32 - 4)
                })
                .collect();
            let [a, b, c] = pairwise_sums(&values, &|v| [v, v * v, v.abs()]);
            assert_eq!(a.to_bits(), pairwise_sum(&values, &|v| v).to_bits(), "n = {n}");
            assert_eq!(b.to_bits(), pairwise_sum(&values, &|v| v * v).to_bits(), "n = {n}");
            assert_eq!(c.to_bits(), pairwise_sum(&values, &f64::abs).to_bits(), "n = {n}");
        }
    }
}
