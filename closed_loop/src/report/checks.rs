//! The closed loop's verdict: which statistics are checked (`--check
//! AXIS.STAT,…`, default `z.rmse,s.rmse`) and when one counts as worse.
//!
//! For a checked statistic and each seed where both arms flew, the growth
//! of its magnitude is gᵢ = |candidateᵢ| − |baselineᵢ| (|·| matters only for
//! the signed `mean` and `median`). With ḡ and σ_g their mean and population
//! σ over the seeds, and b̄ the baseline's mean magnitude, the statistic is
//! **worse** when ḡ − σ_g > tolerance × b̄: it grew by more than the
//! tolerance even at the low end of its seed spread. Getting better never fails.

use serde::Serialize;

use analysis::ErrorStats;

/// The statistics checked by default.
pub const DEFAULT_CHECKS: &str = "z.rmse,s.rmse";

/// The tolerance by default: 5 % of the baseline's statistic.
pub const DEFAULT_TOLERANCE: f64 = 0.05;

/// One checked statistic, by its stats-JSON name (`z.rmse`, `position_norm.max` …).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Check {
    pub name: String,
}

/// Why a `--check` list was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--check {given}: `{bad}` is not a statistic (AXIS.STAT with AXIS one of x, y, z, psi, s, position_norm; e.g. z.rmse, psi.mean, position_norm.max)")]
pub struct BadCheck {
    pub given: String,
    pub bad: String,
}

/// Parse `z.rmse,s.rmse`: every name must be one of the stats JSON's.
pub fn parse_checks(text: &str) -> Result<Vec<Check>, BadCheck> {
    let names: Vec<String> = ErrorStats::names().collect();
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim) {
        if !names.iter().any(|n| n == part) {
            return Err(BadCheck { given: text.to_string(), bad: part.to_string() });
        }
        if !out.iter().any(|c: &Check| c.name == part) {
            out.push(Check { name: part.to_string() });
        }
    }
    Ok(out)
}

/// A checked statistic's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    pub stat: String,
    /// Mean over the seeds where both flew.
    pub baseline: f64,
    pub candidate: f64,
    /// ḡ: mean growth of the magnitude, candidate over baseline.
    pub growth: f64,
    /// σ_g over the seeds.
    pub spread: f64,
    /// tolerance × mean baseline magnitude.
    pub allowance: f64,
    pub worse: bool,
}

impl Check {
    /// The verdict over `pairs` (seed, baseline, candidate); `None` without a pair.
    pub fn evaluate(&self, pairs: &[(u64, &ErrorStats, &ErrorStats)], tolerance: f64) -> Option<CheckResult> {
        if pairs.is_empty() {
            return None;
        }
        let n = pairs.len() as f64;
        let get = |e: &ErrorStats| e.get(&self.name).unwrap_or(0.0);
        let base: Vec<f64> = pairs.iter().map(|p| get(p.1)).collect();
        let cand: Vec<f64> = pairs.iter().map(|p| get(p.2)).collect();
        let growth: Vec<f64> = base.iter().zip(&cand).map(|(b, c)| c.abs() - b.abs()).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
        let g = mean(&growth);
        let spread = (growth.iter().map(|x| (x - g).powi(2)).sum::<f64>() / n).sqrt();
        let allowance = tolerance * base.iter().map(|b| b.abs()).sum::<f64>() / n;
        Some(CheckResult {
            stat: self.name.clone(),
            baseline: mean(&base),
            candidate: mean(&cand),
            growth: g,
            spread,
            allowance,
            worse: g - spread > allowance,
        })
    }
}

impl CheckResult {
    /// `z.rmse: 6.40e-4 -> 2.11e-3 (+1.47e-3 ± 2.1e-5; allowed 3.2e-5): worse`.
    pub fn describe(&self) -> String {
        format!(
            "{}: {:.3e} -> {:.3e} ({:+.3e} ± {:.2e}; allowed {:.2e}): {}",
            self.stat,
            self.baseline,
            self.candidate,
            self.growth,
            self.spread,
            self.allowance,
            if self.worse { "worse" } else { "ok" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use analysis::{AxisStats, NormStats};

    fn stats(z_rmse: f64, z_mean: f64) -> ErrorStats {
        let a = AxisStats::default();
        let n = NormStats { rmse: 0.0, mean: 0.0, median: 0.0, std: 0.0, min: 0.0, max: 0.0, sse: 0.0 };
        ErrorStats { x: a, y: a, z: AxisStats { rmse: z_rmse, mean: z_mean, ..a }, psi: a, s: a, position_norm: n }
    }

    #[test]
    fn names_are_the_stats_json_keys_and_others_are_refused() {
        let c = parse_checks("z.rmse, psi.mean,position_norm.max,z.rmse").unwrap();
        assert_eq!(c.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["z.rmse", "psi.mean", "position_norm.max"]);
        let e = parse_checks("z.rmse,q.rmse").unwrap_err();
        assert_eq!(e.bad, "q.rmse");
        assert!(e.to_string().starts_with("--check z.rmse,q.rmse: `q.rmse`"), "{e}");
        assert!(parse_checks("").is_err());
    }

    #[test]
    fn worse_means_beyond_the_tolerance_and_the_spread() {
        let check = Check { name: "z.rmse".into() };
        let (b1, b2) = (stats(1.0, 0.0), stats(1.0, 0.0));
        // Growth 0.2 ± 0.1 against an allowance of 0.05: worse.
        let (c1, c2) = (stats(1.1, 0.0), stats(1.3, 0.0));
        let r = check.evaluate(&[(0, &b1, &c1), (1, &b2, &c2)], 0.05).unwrap();
        assert!((r.growth - 0.2).abs() < 1e-12 && (r.spread - 0.1).abs() < 1e-12 && (r.allowance - 0.05).abs() < 1e-12, "{r:?}");
        assert!(r.worse);
        // Growth 0.1 ± 0.1: within the spread, so not worse.
        let (c1, c2) = (stats(1.0, 0.0), stats(1.2, 0.0));
        assert!(!check.evaluate(&[(0, &b1, &c1), (1, &b2, &c2)], 0.05).unwrap().worse);
        // Better never fails.
        assert!(!check.evaluate(&[(0, &b1, &stats(0.1, 0.0))], 0.0).unwrap().worse);
        assert!(check.evaluate(&[], 0.05).is_none());
    }

    #[test]
    fn a_signed_statistic_is_compared_by_magnitude() {
        let check = Check { name: "z.mean".into() };
        let r = check.evaluate(&[(0, &stats(0.0, 0.1), &stats(0.0, -0.3))], 0.05).unwrap();
        assert!((r.growth - 0.2).abs() < 1e-12 && r.worse, "{r:?}");
    }
}
