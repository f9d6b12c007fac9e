//! `catbench regress LOG`: CI for controllers on recorded flights.
//!
//! - Without `--baseline`: rerun the controller on the logged mocap against
//!   the logged setpoint and compare its outputs with the logged
//!   `/cf_a/control`, `/cf_b/control`, output by output (max and mean
//!   difference). Exit 1 beyond `--tolerance`, naming the first diverging stamp.
//! - With `--baseline stats.json`: compare the replay's error statistics with
//!   a stored `replay --json` and exit 1 when any gets worse by more than the
//!   tolerance.
//!
//! `--gains FILE.toml` tries other gains (a `[gains]` table, as in
//! catbench.toml) on the same flight.
//!
//! With `--closed-loop` the flight is flown again in the simulator instead
//! (`closed_loop.rs`).

use std::path::{Path, PathBuf};

use analysis::{RegressionSink, RunInfo, StatsReport, Tolerance, Window};
use anyhow::{Context, Result, bail};
use clap::Args;
use record::FlightInput;
use replay::Flight;

use crate::cli::{CheckFailed, Global};
use crate::cmd::closed_loop::{self, ClosedLoopArgs};
use crate::cmd::source_args::SourceArgs;
use crate::config::FileConfig;
use crate::progress;

#[derive(Args, Debug)]
pub struct RegressArgs {
    /// The flight to rerun: a log or bag of any container, or two trajectory files (A then B).
    #[arg(value_name = "LOG", required = true, num_args = 1..=2)]
    pub log: Vec<PathBuf>,
    /// Allowed difference: N or rad per controller output [default: 1e-6]; with
    /// --baseline, how much a statistic may worsen (absolute, and relative to the baseline) [default: 1e-9];
    /// with --closed-loop, the fraction of the baseline's statistic the candidate may add beyond the seed spread [default: 0.05].
    #[arg(long, value_name = "X", value_parser = parse_tolerance)]
    pub tolerance: Option<f64>,
    /// Gains to try instead of the log's (a TOML file with a [gains] table).
    #[arg(long, value_name = "FILE.toml")]
    pub gains: Option<PathBuf>,
    /// Compare error statistics with this stored `replay --json` output instead.
    #[arg(long, value_name = "stats.json")]
    pub baseline: Option<PathBuf>,
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub closed: ClosedLoopArgs,
}

/// Default tolerance on controller outputs, N or rad.
pub const OUTPUT_TOLERANCE: f64 = 1e-6;

fn parse_tolerance(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a non-negative number")),
    }
}

/// The configuration file with `--gains` laid over it.
fn layered_config(args: &RegressArgs) -> Result<FileConfig> {
    let (mut file, _) = FileConfig::discover(args.source.flight.config.as_deref())?;
    if let Some(path) = args.gains.as_deref() {
        let g = FileConfig::load(path)?;
        file.gains = g.gains.or(file.gains);
        file.masses.quad = g.masses.quad.or(file.masses.quad);
    }
    Ok(file)
}

/// The one flight `paths` name.
pub(crate) fn one_flight(paths: &[PathBuf]) -> Result<FlightInput> {
    let mut f = record::flights(paths)?;
    if f.flights.len() != 1 || !f.rejected.is_empty() {
        bail!("regress takes one flight: a log or bag, or two trajectory files (A then B); got {}", paths.len());
    }
    Ok(f.flights.remove(0))
}

pub fn run(args: RegressArgs, global: &Global) -> Result<()> {
    if args.closed.closed_loop {
        return closed_loop::run(&args, global);
    }
    args.closed.refuse_without()?;
    let file = layered_config(&args)?;
    match args.baseline.clone() {
        Some(baseline) => against_baseline(&args, &file, &baseline, global),
        None => against_logged_outputs(&args, &file, global),
    }
}

fn against_logged_outputs(args: &RegressArgs, file: &FileConfig, global: &Global) -> Result<()> {
    let input = one_flight(&args.log)?;
    let log = input.path();
    let mut flight = Flight::open(&input, args.source.overrides(file)?)?;
    let tolerance = args.tolerance.unwrap_or(OUTPUT_TOLERANCE);
    let mut sink = RegressionSink::new(tolerance);
    let summary = progress::run_flight(&mut flight, &mut sink, &progress::flight_bar(global, log))?;
    let report = sink.report();
    if report.compared == 0 {
        bail!("{}: no /cf_a/control and /cf_b/control at the mocap stamps: nothing to compare ({} samples replayed)", log.display(), summary.frames);
    }
    println!("{:<26} {:>12} {:>12}  unit", "output", "max |Δ|", "mean |Δ|");
    for o in &report.outputs {
        println!("{:<26} {:>12.3e} {:>12.3e}  {}", o.name, o.max, o.mean, o.unit);
    }
    println!("{} samples compared, {} without logged outputs, tolerance {:e}", report.compared, report.unmatched, tolerance);
    match &report.first_divergence {
        None => Ok(()),
        Some(d) => Err(CheckFailed(format!(
            "{}: first divergence at stamp {} ns (t = {:.3} s): {} differs by {:.3e} > tolerance {:e}",
            log.display(),
            d.stamp_ns,
            d.t,
            d.output,
            d.difference,
            tolerance
        ))
        .into()),
    }
}

fn against_baseline(args: &RegressArgs, file: &FileConfig, baseline: &Path, global: &Global) -> Result<()> {
    let input = one_flight(&args.log)?;
    let log = input.path();
    let base = StatsReport::read(baseline)?;
    let mut flight = Flight::open(&input, args.source.overrides(file)?)?;
    let window = base.window.unwrap_or_else(Window::all);
    let mut stats = args.source.stats_sink(window)?;
    let summary = progress::run_flight(&mut flight, &mut stats, &progress::flight_bar(global, log))?;
    let info = RunInfo::of_replay(&log.display().to_string(), flight.meta.scenario.as_deref(), &flight.config, &summary);
    let current = stats.report(&info).with_context(|| log.display().to_string())?;
    let tol = match args.tolerance {
        Some(x) => Tolerance { absolute: x, relative: x },
        None => Tolerance::default(),
    };
    let cmp = analysis::compare(&base, &current, tol);
    println!("{}", cmp.describe());
    if cmp.passed() {
        Ok(())
    } else {
        let worse: Vec<&analysis::StatChange> = cmp.regressions().collect();
        let names: Vec<&str> = worse.iter().map(|c| c.name.as_str()).collect();
        Err(CheckFailed(format!(
            "{}: {} of {} statistics worse than the baseline {} by more than the tolerance: {}",
            log.display(),
            worse.len(),
            cmp.changes.len(),
            baseline.display(),
            names.join(", ")
        ))
        .into())
    }
}
