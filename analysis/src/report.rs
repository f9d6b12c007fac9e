//! The stats JSON (`--json stats.json`): [`StatsReport`], what the replay tells
//! the analysis about a run ([`RunInfo`]), reading a stored baseline back, and
//! the baseline comparison of `catbench regress --baseline`.
//!
//! The JSON keeps the keys in this order — `samples`, `dropped`,
//! `duration_s`, `estimator`, `errors` — and adds `flagged`, `non_finite`,
//! `skipped` (counts per skip reason), `window`, `params` and `load`
//! (`replay --load`: `mass_kg`, `mass_std_kg`, `hooked_at_s`,
//! `released_at_s`, `source`), `time_order` (how the log was read in time:
//! `time_ordered`, true, false or null when no index tells, `method`,
//! `late_messages`) and `stamps` (per stream, `header` or `log`: the
//! stamps it was replayed on). Reading accepts files without the added
//! keys.

use std::collections::BTreeMap;
use std::path::Path;

use catenary::EstimatorKind;
use serde::{Deserialize, Serialize};

use crate::{AnalysisError, ErrorStats, EstimateErrorStats, StatsSink, UncertaintyStats, Window};

/// What the replay knows about a run that the frames do not carry. (Skips
/// arrive through [`replay::Sink::skipped`], so no counts are needed here.)
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunInfo {
    /// A title for the report (the log's file name, say).
    pub title: String,
    /// `"general"` or `"paper"` (see [`RunInfo::estimator_name`]).
    pub estimator: String,
    /// Flight parameters as (name, value with unit), in report order.
    pub params: Vec<(String, String)>,
}

impl RunInfo {
    /// The stats JSON's name of an estimator.
    pub fn estimator_name(kind: EstimatorKind) -> &'static str {
        match kind {
            EstimatorKind::General => "general",
            EstimatorKind::Paper => "paper",
        }
    }
}

/// The stats JSON object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatsReport {
    /// Frames in the statistics.
    pub samples: u64,
    /// Samples of A the replay dropped (NaN pose, no bracketing B, …), whole
    /// flight, not counting the flagged ones.
    pub dropped: u64,
    /// Flight time covered by the samples, seconds (last t − first t).
    pub duration_s: f64,
    pub estimator: String,
    pub errors: ErrorStats,
    /// Samples flagged (span ≥ cable length) and left out, whole flight.
    #[serde(default)]
    pub flagged: u64,
    /// Frames left out for a non-finite error.
    #[serde(default)]
    pub non_finite: u64,
    /// Counts per skip reason (B-only problems too), as the replay reported them.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub skipped: BTreeMap<String, u64>,
    /// How far to trust the estimate: its predicted σ and the error budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<UncertaintyStats>,
    /// True lowest point − estimated, when the log holds the simulator's truth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_errors: Option<EstimateErrorStats>,
    /// The `--from/--to` window, absent for the whole flight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<Window>,
    /// Flight parameters (name → value with unit).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, String>,
    /// The load on the cable (`replay --load`), absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<crate::LoadReport>,
    /// How the log was read in time, absent for a source that is no log.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_order: Option<TimeOrderReport>,
    /// The stamps each stream was replayed on (`pose_a` → `header`|`log`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub stamps: BTreeMap<String, String>,
}

/// How a log was read in time (`replay --json`'s `time_order`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeOrderReport {
    /// Whether the file as written is in time order (`null`: no index tells).
    pub time_ordered: Option<bool>,
    /// How the reader delivered time order (`file-order`, `index-merge`,
    /// `timestamp-query`, `window`, `checked`).
    pub method: String,
    /// Messages that still came out of time order.
    pub late_messages: u64,
}

impl StatsSink {
    /// The stats JSON of what was pushed, with the run's counts.
    pub fn report(&self, run: &RunInfo) -> Result<StatsReport, AnalysisError> {
        let (errors, predicted) = self.summary_and_predicted();
        let errors = errors?;
        let counts = self.counts();
        let uncertainty = self.uncertainty_from(&errors, predicted);
        Ok(StatsReport {
            samples: counts.used,
            dropped: counts.dropped,
            duration_s: self.duration_s(),
            estimator: run.estimator.clone(),
            errors,
            flagged: counts.flagged,
            non_finite: counts.non_finite,
            skipped: self.skip_counts().nonzero().map(|(r, n)| (r.name().to_string(), n)).collect(),
            uncertainty,
            estimate_errors: self.estimate_errors(),
            window: (!self.window().is_all()).then(|| self.window()),
            params: run.params.iter().cloned().collect(),
            load: None,
            time_order: None,
            stamps: BTreeMap::new(),
        })
    }
}

impl StatsReport {
    /// With what the replay's summary tells of its source: its time order
    /// and the stamps of each stream.
    pub fn with_source(mut self, summary: &replay::RunSummary) -> Self {
        self.time_order =
            summary.time_order.map(|o| TimeOrderReport { time_ordered: o.time_ordered, method: o.method.name().to_string(), late_messages: o.late_messages });
        self.stamps = summary.stamps.iter().map(|s| (s.stream.to_string(), s.used.name().to_string())).collect();
        self
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        // Serialising plain structs of finite f64 and strings cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parse stats JSON text; `origin` names the file in the error.
    pub fn from_json(text: &str, origin: &Path) -> Result<Self, AnalysisError> {
        serde_json::from_str(text).map_err(|source| AnalysisError::Json { path: origin.to_path_buf(), source })
    }

    /// Write the pretty JSON to `path`.
    pub fn write(&self, path: &Path) -> Result<(), AnalysisError> {
        std::fs::write(path, self.to_json() + "\n").map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })
    }

    /// Read a stored stats JSON (a `--baseline`).
    pub fn read(path: &Path) -> Result<Self, AnalysisError> {
        let text = std::fs::read_to_string(path).map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })?;
        Self::from_json(&text, path)
    }
}

/// How much worse a statistic may get before it counts as a regression.
///
/// A statistic regresses when its magnitude grows by more than the allowance
/// `max(absolute, relative × |baseline|)`, both in the statistic's own unit
/// (metres, radians, m² for `sse`). Magnitude means |value| for the signed
/// `mean` and `median`, the value itself for the rest (all ≥ 0). Getting
/// better never fails. The default (1e-9 absolute and relative) passes only
/// floating-point noise: a replay of an unchanged controller is deterministic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub absolute: f64,
    pub relative: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { absolute: 1e-9, relative: 1e-9 }
    }
}

/// One statistic of the baseline beside the current run.
#[derive(Debug, Clone, PartialEq)]
pub struct StatChange {
    /// `"z.rmse"`, `"position_norm.max"`, …
    pub name: String,
    pub baseline: f64,
    pub current: f64,
    /// How much the magnitude may grow, in the statistic's unit.
    pub allowance: f64,
    /// The magnitude grew by more than the allowance.
    pub worse: bool,
}

/// The error budget of one axis in the baseline and now: the share of the
/// error's variance the estimate's own noise explains (`None`: not known).
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetChange {
    pub axis: &'static str,
    pub baseline: Option<f64>,
    pub current: Option<f64>,
}

/// The outcome of comparing a run's statistics with a baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Every statistic, in JSON order: the errors, then (when both runs have
    /// them) the predicted σ of the lowest point and the flagged count.
    pub changes: Vec<StatChange>,
    /// The error budget per axis, when both runs have an `uncertainty`
    /// (shown, never a regression by itself: a better controller raises it).
    pub budget: Vec<BudgetChange>,
    pub baseline_samples: u64,
    pub current_samples: u64,
}

impl Comparison {
    /// The statistics that got worse beyond the tolerance.
    pub fn regressions(&self) -> impl Iterator<Item = &StatChange> {
        self.changes.iter().filter(|c| c.worse)
    }

    /// No statistic got worse beyond the tolerance.
    pub fn passed(&self) -> bool {
        self.regressions().next().is_none()
    }

    /// One line per regression (`z.rmse: 0.0123 → 0.0150 (+0.0027 > 1e-9)`),
    /// or a one-line pass.
    pub fn describe(&self) -> String {
        let mut text = if self.passed() { format!("all {} statistics within tolerance of the baseline", self.changes.len()) } else { self.regression_lines() };
        if !self.budget.is_empty() {
            let share = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |s| format!("{:.1} %", 100.0 * s));
            let parts: Vec<String> = self.budget.iter().map(|b| format!("{} {} -> {}", b.axis, share(b.baseline), share(b.current))).collect();
            text.push_str(&format!("\nerror budget (share of the error variance from the estimate's noise): {}", parts.join(", ")));
        }
        text
    }

    fn regression_lines(&self) -> String {
        self.regressions()
            .map(|c| {
                let grew = magnitude_growth(c);
                format!("{}: {:.6e} -> {:.6e} (worse by {:.3e} > allowed {:.3e})", c.name, c.baseline, c.current, grew, c.allowance)
            })
            .collect::<Vec<_>>()
            .join("\n")
    }
}

fn magnitude_growth(c: &StatChange) -> f64 {
    c.current.abs() - c.baseline.abs()
}

/// Compare `current` with `baseline` statistic by statistic (see
/// [`Tolerance`]); the uncertainty's statistics too when both have them
/// (matched by name: a larger predicted σ or more flagged frames is worse).
pub fn compare(baseline: &StatsReport, current: &StatsReport, tol: Tolerance) -> Comparison {
    let change = |name: String, b: f64, c: f64| {
        let allowance = tol.absolute.max(tol.relative * b.abs());
        // Unsigned statistics are ≥ 0, so |·| is the value itself.
        let growth = c.abs() - b.abs();
        StatChange { name, baseline: b, current: c, allowance, worse: growth > allowance }
    };
    let mut changes: Vec<StatChange> =
        baseline.errors.entries().into_iter().zip(current.errors.entries()).map(|((name, b), (_, c))| change(name, b, c)).collect();
    let mut budget = Vec::new();
    if let (Some(bu), Some(cu)) = (&baseline.uncertainty, &current.uncertainty) {
        let now = cu.entries();
        for (name, b) in bu.entries() {
            if let Some((_, c)) = now.iter().find(|(n, _)| *n == name) {
                changes.push(change(name, b, *c));
            }
        }
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let share = |u: &UncertaintyStats| u.axis(k).and_then(|a| a.explained_var_share);
            budget.push(BudgetChange { axis, baseline: share(bu), current: share(cu) });
        }
    }
    Comparison { changes, budget, baseline_samples: baseline.samples, current_samples: current.samples }
}
