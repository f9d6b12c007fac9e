//! The closed-loop regression (`catbench regress LOG --closed-loop`): a
//! recorded flight flown again in the simulator as a *baseline* (the log's
//! own set-up) and a *candidate* (other gains, cable or load), each over the
//! same mocap-noise seeds, and what that says.
//!
//! Per statistic of the replay's `errors` (x, y, z, ψ, s, and the 3-D norm):
//!
//! - each arm's **mean** and **spread** over its seeds (population σ, as
//!   everywhere in catbench);
//! - the **gap** = recorded − baseline mean: how far the simulator is from
//!   this flight;
//! - the **change** = candidate − baseline, seed by seed (the same seeds, so
//!   the difference is the change and not the noise), its mean and spread.
//!
//! The **verdict** ([`checks`]): a checked statistic regresses when its
//! magnitude grows, on average over the seeds, by more than the tolerance
//! (a fraction of the baseline's) plus the spread of that growth over the
//! seeds. A candidate flight that diverges, stops, or saturates the thrust
//! or pulls the cable taut more often than the baseline flight of its seed
//! fails the verdict too: it is counted and shown, never a crash.
//!
//! Each flight comes here as a [`SeedRun`]: how it went (its
//! [`FlightOutcome`], as [`fly_seeds`](crate::fly_seeds) gave it) and the
//! statistics its replay gave.

pub mod checks;
pub mod html;
pub mod table;

use serde::Serialize;

use analysis::{AnalysisError, ErrorStats, StatsReport, StatsSink};
use checks::{Check, CheckResult};
use html::Track;

use crate::{Assumption, FlightOutcome};

/// One flight of one arm with one seed.
#[derive(Debug, Clone)]
pub struct SeedRun {
    pub seed: u64,
    pub outcome: FlightOutcome,
    /// Frames in the statistics.
    pub samples: u64,
    /// The replay's error statistics (`None`: the flight failed, or gave none).
    pub errors: Option<ErrorStats>,
    /// Why there are no statistics for a flight that did not fail.
    pub problem: Option<String>,
    /// The decimated tracks, for the report (the first seed only).
    pub track: Option<Track>,
}

impl SeedRun {
    /// The run of `seed` that went as `outcome`, from the statistics sink
    /// its replay fed.
    pub fn new(seed: u64, outcome: FlightOutcome, stats: &StatsSink, track: Option<Track>) -> SeedRun {
        let (errors, problem) = if outcome.failed() {
            (None, None)
        } else {
            match stats.summary() {
                Ok(e) => (Some(e), None),
                Err(e) => (None, Some(e.to_string())),
            }
        };
        SeedRun { seed, outcome, samples: stats.counts().used, errors, problem, track }
    }

    /// Statistics that can be compared.
    pub fn flown(&self) -> Option<&ErrorStats> {
        if self.outcome.failed() { None } else { self.errors.as_ref() }
    }
}

/// Mean and population σ of each statistic over `rows` (all of one length).
fn mean_and_spread(rows: &[Vec<f64>]) -> Option<(ErrorStats, ErrorStats)> {
    let n = rows.len() as f64;
    let width = rows.first()?.len();
    let mean: Vec<f64> = (0..width).map(|k| rows.iter().map(|r| r[k]).sum::<f64>() / n).collect();
    let spread: Vec<f64> = (0..width).map(|k| (rows.iter().map(|r| (r[k] - mean[k]).powi(2)).sum::<f64>() / n).sqrt()).collect();
    Some((ErrorStats::from_values(&mean)?, ErrorStats::from_values(&spread)?))
}

/// One flight in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub seed: u64,
    pub samples: u64,
    pub flown_s: f64,
    pub thrust_saturations: u64,
    pub taut_steps: u64,
    pub estimator_failures: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diverged_at_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors: Option<ErrorStats>,
}

impl From<&SeedRun> for RunReport {
    fn from(r: &SeedRun) -> Self {
        let c = &r.outcome.counters;
        RunReport {
            seed: r.seed,
            samples: r.samples,
            flown_s: r.outcome.flown_s,
            thrust_saturations: c.thrust_saturations,
            taut_steps: c.taut_steps,
            estimator_failures: c.estimator_failures,
            diverged_at_s: r.outcome.diverged_at_s,
            stopped: r.outcome.stopped.clone().or_else(|| r.problem.clone()),
            errors: r.flown().copied(),
        }
    }
}

/// One arm (baseline or candidate) in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct ArmReport {
    /// What this arm flies, one line each (gains, cable, load …).
    pub setup: Vec<String>,
    /// Mean over the seeds that flew.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors: Option<ErrorStats>,
    /// Population σ over the same seeds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread: Option<ErrorStats>,
    pub runs: Vec<RunReport>,
}

impl ArmReport {
    pub fn new(setup: Vec<String>, runs: &[SeedRun]) -> ArmReport {
        let rows: Vec<Vec<f64>> = runs.iter().filter_map(SeedRun::flown).map(ErrorStats::values).collect();
        let (errors, spread) = mean_and_spread(&rows).unzip();
        ArmReport { setup, errors, spread, runs: runs.iter().map(RunReport::from).collect() }
    }
}

/// Candidate − baseline, seed by seed.
#[derive(Debug, Clone, Serialize)]
pub struct ChangeReport {
    /// Seeds where both flew.
    pub seeds: Vec<u64>,
    pub mean: ErrorStats,
    pub spread: ErrorStats,
}

/// The closed loop's result: the JSON object (`--json`).
#[derive(Debug, Clone, Serialize)]
pub struct ClosedLoopReport {
    pub log: String,
    pub seeds: Vec<u64>,
    /// Values not in the log (defaults, measured); with any, the gap is only indicative.
    pub assumed: Vec<Assumption>,
    pub gap_indicative: bool,
    pub recorded: StatsReport,
    pub baseline: ArmReport,
    pub candidate: ArmReport,
    /// Recorded − baseline mean.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap: Option<ErrorStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub change: Option<ChangeReport>,
    /// The verdict's tolerance: a fraction of the baseline's statistic.
    pub tolerance: f64,
    pub checks: Vec<CheckResult>,
    /// Candidate flights the quadrotors could not fly, one line each.
    pub unflyable: Vec<String>,
    pub passed: bool,
}

/// What goes into a [`ClosedLoopReport`] besides the flights.
#[derive(Debug, Clone)]
pub struct Setup {
    pub log: String,
    pub assumed: Vec<Assumption>,
    pub baseline: Vec<String>,
    pub candidate: Vec<String>,
    pub checks: Vec<Check>,
    pub tolerance: f64,
}

impl ClosedLoopReport {
    /// The report of `recorded` against the two arms' flights (the same seeds, in order).
    pub fn new(setup: Setup, recorded: StatsReport, baseline: &[SeedRun], candidate: &[SeedRun]) -> ClosedLoopReport {
        let base = ArmReport::new(setup.baseline, baseline);
        let cand = ArmReport::new(setup.candidate, candidate);
        let gap = base.errors.and_then(|b| ErrorStats::from_values(&recorded.errors.values().iter().zip(b.values()).map(|(r, b)| r - b).collect::<Vec<_>>()));
        let pairs: Vec<(u64, &ErrorStats, &ErrorStats)> = baseline.iter().zip(candidate).filter_map(|(b, c)| Some((b.seed, b.flown()?, c.flown()?))).collect();
        let diffs: Vec<Vec<f64>> = pairs.iter().map(|(_, b, c)| c.values().iter().zip(b.values()).map(|(c, b)| c - b).collect()).collect();
        let change = mean_and_spread(&diffs).map(|(mean, spread)| ChangeReport { seeds: pairs.iter().map(|p| p.0).collect(), mean, spread });
        let checks: Vec<CheckResult> = setup.checks.iter().filter_map(|c| c.evaluate(&pairs, setup.tolerance)).collect();
        let unflyable = unflyable(baseline, candidate);
        let checked_all = !pairs.is_empty() && checks.len() == setup.checks.len();
        let passed = checked_all && unflyable.is_empty() && checks.iter().all(|c| !c.worse);
        ClosedLoopReport {
            log: setup.log,
            seeds: baseline.iter().map(|r| r.seed).collect(),
            gap_indicative: !setup.assumed.is_empty(),
            assumed: setup.assumed,
            recorded,
            baseline: base,
            candidate: cand,
            gap,
            change,
            tolerance: setup.tolerance,
            checks,
            unflyable,
            passed,
        }
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        // Plain structs of finite numbers and strings: serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Write the JSON to `path`.
    pub fn write(&self, path: &std::path::Path) -> Result<(), AnalysisError> {
        std::fs::write(path, self.to_json() + "\n").map_err(|source| AnalysisError::Io { path: path.to_path_buf(), source })
    }
}

/// The candidate flights the quadrotors could not fly: diverged, stopped, no
/// statistics, or more thrust saturations or taut steps than the baseline
/// flight of the same seed.
fn unflyable(baseline: &[SeedRun], candidate: &[SeedRun]) -> Vec<String> {
    let mut out = Vec::new();
    for (b, c) in baseline.iter().zip(candidate) {
        let (bc, cc) = (&b.outcome.counters, &c.outcome.counters);
        let seed = c.seed;
        if let Some(t) = c.outcome.diverged_at_s {
            out.push(format!("seed {seed}: diverged at t = {t:.3} s"));
        } else if let Some(why) = c.outcome.stopped.as_ref().or(c.problem.as_ref()) {
            out.push(format!("seed {seed}: stopped: {why}"));
        } else if cc.thrust_saturations > bc.thrust_saturations {
            out.push(format!("seed {seed}: {} thrust saturations (baseline {})", cc.thrust_saturations, bc.thrust_saturations));
        } else if cc.taut_steps > bc.taut_steps {
            out.push(format!("seed {seed}: cable taut for {} physics steps (baseline {})", cc.taut_steps, bc.taut_steps));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spread_is_the_population_sigma() {
        let width = ErrorStats::names().count();
        let rows = vec![vec![1.0; width], vec![3.0; width]];
        let (mean, spread) = mean_and_spread(&rows).unwrap();
        assert_eq!(mean.s.rmse, 2.0);
        assert_eq!(spread.s.rmse, 1.0);
        assert!(mean_and_spread(&[]).is_none());
    }
}
