//! How far to trust the estimate: the statistics of the lowest point's
//! predicted σ (the replay's first-order covariance, [`replay::LowestPointUncertainty`])
//! and, where the log holds the simulator's truth, of the estimate's own
//! error (true lowest point − estimated).
//!
//! Definitions, over the frames in the statistics (in the window, with
//! finite errors):
//! - predicted σ per axis: the square root of the covariance's diagonal;
//!   `median_std` and `p95_std` as the error statistics compute them (numpy's
//!   median and linear 95th percentile);
//! - `explained_var_share`, the error budget: mean(σ²) over the frames with a
//!   covariance ÷ the variance (σ²) of that axis's tracking error over all
//!   frames in the statistics — the share of the error's variance the
//!   estimate's own noise accounts for, the rest being tracking. It may
//!   exceed 1 when the predicted noise is more than the error shows; it is
//!   left out when the error has no variance;
//! - `flagged`: frames whose largest per-axis predicted σ exceeds the trust
//!   threshold (they stay in the statistics; they are marked, not dropped);
//! - `mocap_sigma_m`: the noise used, the RMS over frames and over the six
//!   axes of both quadrotors (the given σ itself when given);
//! - a value that cannot be computed (an axis with no covariance at all, a
//!   share of no variance) is left out of the JSON, never written as NaN;
//! - frames without a covariance are counted: `no_noise_estimate` (the noise
//!   is measured and the window was not yet full enough) and
//!   `jacobian_undefined`; they never enter a statistic, so none is NaN.

use replay::Frame;
use serde::{Deserialize, Serialize};

use crate::order::{self, Scratch};
use crate::stats::{axis_stats, norm_stats, pairwise_sum};
use crate::{AxisStats, NormStats};

/// The default `--trust-threshold`, metres.
pub const DEFAULT_TRUST_THRESHOLD_M: f64 = 0.01;

/// The predicted σ of one axis of the lowest point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PredictedAxis {
    /// Median of the predicted σ, m.
    pub median_std: f64,
    /// 95th percentile of the predicted σ, m.
    pub p95_std: f64,
    /// Mean predicted variance ÷ the error's variance (see the module doc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explained_var_share: Option<f64>,
}

/// The `uncertainty` object of the stats JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UncertaintyStats {
    /// The mocap noise used, m (see the module doc); absent if no frame had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mocap_sigma_m: Option<f64>,
    /// `"given"` (`--mocap-sigma`) or `"measured"` (from the pose streams).
    pub mocap_sigma_source: String,
    /// Mean σ per axis (x, y, z) of A's and B's positions, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mocap_sigma_a_m: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mocap_sigma_b_m: Option<[f64; 3]>,
    /// σ of the cable length, m.
    pub cable_length_sigma_m: f64,
    /// `--trust-threshold`, m.
    pub trust_threshold_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<PredictedAxis>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<PredictedAxis>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<PredictedAxis>,
    /// Frames whose largest predicted σ exceeds the trust threshold.
    pub flagged: u64,
    /// Frames with a covariance.
    pub samples: u64,
    /// Frames without one: the measured noise not known yet.
    pub no_noise_estimate: u64,
    /// Frames without one: the Jacobian undefined there.
    pub jacobian_undefined: u64,
}

impl UncertaintyStats {
    /// Every comparable statistic as (`"uncertainty.x.median_std"`-style name, value).
    pub fn entries(&self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for (k, a) in [("x", &self.x), ("y", &self.y), ("z", &self.z)] {
            if let Some(a) = a {
                out.push((format!("uncertainty.{k}.median_std"), a.median_std));
                out.push((format!("uncertainty.{k}.p95_std"), a.p95_std));
            }
        }
        out.push(("uncertainty.flagged".into(), self.flagged as f64));
        out
    }

    /// The axis's summary, by index 0, 1, 2.
    pub fn axis(&self, k: usize) -> Option<&PredictedAxis> {
        [&self.x, &self.y, &self.z][k.min(2)].as_ref()
    }
}

/// The `estimate_errors` object: true lowest point − estimated, per axis,
/// with the statistics of `errors` (frames whose sample holds the truth).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EstimateErrorStats {
    pub samples: u64,
    pub x: AxisStats,
    pub y: AxisStats,
    pub z: AxisStats,
    pub position_norm: NormStats,
}

/// What the statistics keep of each frame's uncertainty and truth.
#[derive(Debug, Clone, Default)]
pub(crate) struct UncertaintyAccumulator {
    /// Predicted σ per axis of the frames with a covariance.
    std: [Vec<f64>; 3],
    /// Σσ and Σσ² per axis of A then B, over frames with a mocap σ.
    mocap_sum: [f64; 6],
    mocap_sum_sq: [f64; 6],
    mocap_frames: u64,
    /// Some frame carried an uncertainty (a σ, or a noise being measured).
    seen: bool,
    measured: bool,
    cable_length_sigma_m: f64,
    flagged: u64,
    no_noise_estimate: u64,
    jacobian_undefined: u64,
    /// True − estimated x, y, z and its norm, of the frames with truth.
    truth: [Vec<f64>; 4],
}

impl UncertaintyAccumulator {
    /// Room for the predicted σ of `frames` frames (the truth is rarer).
    pub(crate) fn expect_frames(&mut self, frames: usize) {
        for store in &mut self.std {
            crate::stats::reserve_for(store, frames);
        }
    }

    /// Take in a frame that entered the statistics.
    pub(crate) fn push(&mut self, frame: &Frame, trust_threshold_m: f64) {
        let u = &frame.uncertainty;
        self.seen |= u.mocap_sigma.is_some() || u.mocap_sigma_measured;
        self.measured = u.mocap_sigma_measured;
        self.cable_length_sigma_m = u.cable_length_sigma_m;
        if let Some([a, b]) = u.mocap_sigma {
            let s = [a.x, a.y, a.z, b.x, b.y, b.z];
            if s.iter().all(|v| v.is_finite()) {
                self.mocap_frames += 1;
                for ((sum, sum_sq), v) in self.mocap_sum.iter_mut().zip(&mut self.mocap_sum_sq).zip(s) {
                    *sum += v;
                    *sum_sq += v * v;
                }
            }
        }
        match u.std() {
            Some(s) if s.x.is_finite() && s.y.is_finite() && s.z.is_finite() => {
                self.std[0].push(s.x);
                self.std[1].push(s.y);
                self.std[2].push(s.z);
                self.flagged += u64::from(s.x.max(s.y).max(s.z) > trust_threshold_m);
            }
            _ if u.mocap_sigma.is_none() => self.no_noise_estimate += 1,
            _ => self.jacobian_undefined += 1,
        }
        if let Some(p) = frame.sample.truth.as_ref().and_then(|t| t.lowest_point) {
            let e = p - frame.estimate.lowest_point;
            if e.iter().all(|v| v.is_finite()) {
                for (store, v) in self.truth.iter_mut().zip([e.x, e.y, e.z, e.norm()]) {
                    store.push(v);
                }
            }
        }
    }

    /// The order statistics of each axis's predicted σ ([`PredictedStd`]),
    /// the three axes at once. They do not need the tracking errors, so the
    /// report finds them while it finds those.
    pub(crate) fn predicted(&self) -> [Option<PredictedStd>; 3] {
        use rayon::prelude::*;
        let mut out = [None; 3];
        out.par_iter_mut().zip(&self.std).for_each_init(Scratch::default, |s, (out, std)| *out = PredictedStd::of(std, s));
        out
    }

    /// The `uncertainty` object from `predicted` ([`Self::predicted`]);
    /// `error_variance` is each axis's tracking-error σ². `None` if no frame
    /// carried an uncertainty (frames not made by the replay step, e.g.
    /// `testkit::frames`).
    pub(crate) fn stats(&self, predicted: [Option<PredictedStd>; 3], error_variance: [f64; 3], trust_threshold_m: f64) -> Option<UncertaintyStats> {
        if !self.seen {
            return None;
        }
        let axis = |k: usize| predicted[k].map(|p| p.with_error_variance(error_variance[k]));
        let n = self.mocap_frames as f64;
        let mean = |k: usize| self.mocap_sum[k] / n;
        let known = self.mocap_frames > 0;
        Some(UncertaintyStats {
            mocap_sigma_m: known.then(|| (self.mocap_sum_sq.iter().sum::<f64>() / (6.0 * n)).sqrt()),
            mocap_sigma_source: if self.measured { "measured" } else { "given" }.into(),
            mocap_sigma_a_m: known.then(|| [mean(0), mean(1), mean(2)]),
            mocap_sigma_b_m: known.then(|| [mean(3), mean(4), mean(5)]),
            cable_length_sigma_m: self.cable_length_sigma_m,
            trust_threshold_m,
            x: axis(0),
            y: axis(1),
            z: axis(2),
            flagged: self.flagged,
            samples: self.std[0].len() as u64,
            no_noise_estimate: self.no_noise_estimate,
            jacobian_undefined: self.jacobian_undefined,
        })
    }

    /// The `estimate_errors` object, if any frame had the truth.
    pub(crate) fn estimate_errors(&self) -> Option<EstimateErrorStats> {
        if self.truth[0].is_empty() {
            return None;
        }
        let mut scratch = Scratch::default();
        Some(EstimateErrorStats {
            samples: self.truth[0].len() as u64,
            x: axis_stats(&self.truth[0], &mut scratch),
            y: axis_stats(&self.truth[1], &mut scratch),
            z: axis_stats(&self.truth[2], &mut scratch),
            position_norm: norm_stats(&self.truth[3], &mut scratch),
        })
    }

    /// The predicted σ of one axis in push order (for the report's plot).
    pub(crate) fn std_values(&self, k: usize) -> &[f64] {
        &self.std[k.min(2)]
    }
}

/// Median, p95 and mean square of one axis's predicted σ (m, m, m²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PredictedStd {
    median_std: f64,
    p95_std: f64,
    mean_var: f64,
}

impl PredictedStd {
    /// `None` if `std` is empty.
    fn of(std: &[f64], scratch: &mut Scratch) -> Option<PredictedStd> {
        if std.is_empty() {
            return None;
        }
        Some(PredictedStd {
            mean_var: pairwise_sum(std, &|s| s * s) / std.len() as f64,
            median_std: order::median(std, |s| s, scratch),
            p95_std: order::quantile_linear(std, |s| s, 0.95, scratch),
        })
    }

    /// With the error budget: the mean predicted variance ÷ the error's.
    fn with_error_variance(self, error_variance: f64) -> PredictedAxis {
        let share = self.mean_var / error_variance;
        PredictedAxis { median_std: self.median_std, p95_std: self.p95_std, explained_var_share: (error_variance > 0.0 && share.is_finite()).then_some(share) }
    }
}
