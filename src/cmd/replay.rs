//! `catbench replay LOG [LOG…]`: rerun the estimator and controller over
//! logged mocap and report the tracking errors per axis — the terminal table
//! in the paper's form, and on request JSON, a per-sample table, an HTML
//! report, Markdown, a batch summary, an MCAP of the replay and a Rerun scene.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use analysis::{RunInfo, StatsReport, StatsSink, SummaryRow, TableDetail, TableStyle, Window};
use anyhow::{Context, Result, bail};
use catenary::EstimatorKind;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use record::{FlightInput, TopicMap};
use replay::{AssociationConfig, LogSource, McapSink, ReferenceSource, ReplayConfig, RunSummary, Sink, StepParams, UncertaintyParams};

use crate::cli::Global;
use crate::cmd::load_args;
use crate::cmd::pose_args::PoseArgs;
use crate::cmd::rerun_args::{self, RerunArgs};
use crate::config::{self, FileConfig, FlightArgs, Resolved};

/// The cable model of the estimator.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorArg {
    /// Exact catenary between ends at any heights.
    #[default]
    General,
    /// The paper's equal-altitude model.
    Paper,
}

impl From<EstimatorArg> for EstimatorKind {
    fn from(e: EstimatorArg) -> Self {
        match e {
            EstimatorArg::General => EstimatorKind::General,
            EstimatorArg::Paper => EstimatorKind::Paper,
        }
    }
}

/// Where the flight comes from and how it is replayed (shared with `regress`).
#[derive(Args, Debug, Clone)]
pub struct SourceArgs {
    /// Reference: `log` (the log's /catenary/setpoint), a built-in scenario (flower, line, umbrella, transport, hover) or a CSV file `t,x,y,z,yaw,s`.
    #[arg(long, value_name = "log|NAME|FILE.csv", default_value = "log")]
    pub reference: String,
    /// Cable model of the estimator [default: the log's (metadata `estimator`), else general].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorArg>,
    /// Cut-off of the controller's velocity low-pass, Hz [default: the log's `velocity_filter_hz`, else 15].
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    pub velocity_cutoff: Option<f64>,
    #[command(flatten)]
    pub poses: PoseArgs,
    /// Largest gap between the B samples around an A stamp, seconds.
    #[arg(long, value_name = "S", default_value_t = 0.05, value_parser = parse_seconds)]
    pub max_gap: f64,
    /// Reference time origin, ns [default: the log's `epoch_ns` (simulated flights), else the stamp of A's first pose].
    #[arg(long, value_name = "NS")]
    pub t0: Option<i64>,
    /// Mocap noise σ per axis of both quadrotors, metres [default: measured from the pose streams].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub mocap_sigma: Option<f64>,
    /// Cable-length tolerance σ, metres, propagated to the lowest point.
    #[arg(long, value_name = "M", default_value_t = replay::uncertainty::DEFAULT_CABLE_LENGTH_SIGMA_M, allow_negative_numbers = true)]
    pub cable_length_sigma: f64,
    /// Flag the samples whose predicted σ of the lowest point exceeds this, metres.
    #[arg(long, value_name = "M", default_value_t = analysis::DEFAULT_TRUST_THRESHOLD_M, allow_negative_numbers = true)]
    pub trust_threshold: f64,
    /// A load on the cable: its mass in kg (the loaded estimator for the lowest point), or `auto`
    /// to find it from the logged mocap and controls [default: the log's `load_mass`, hung between
    /// its `hook_time` and `release_time`].
    #[arg(long, value_name = "KG|auto", allow_hyphen_values = true)]
    pub load: Option<String>,
    /// How the load hangs: `sliding` (at the lowest point) or `fixed:L1` (L1 metres along the cable from A).
    #[arg(long, value_name = "sliding|fixed:L1")]
    pub hook: Option<String>,
    #[command(flatten)]
    pub flight: FlightArgs,
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number of seconds")),
    }
}

/// A metres flag that must be finite and ≥ 0, or one line naming it.
fn check_metres(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag} {v}: must be a finite number of metres ≥ 0");
    }
    Ok(v)
}

impl SourceArgs {
    /// The uncertainty flags, checked.
    pub fn uncertainty(&self) -> Result<UncertaintyParams> {
        let mocap = self.mocap_sigma.map(|v| check_metres("--mocap-sigma", v)).transpose()?;
        let length = check_metres("--cable-length-sigma", self.cable_length_sigma)?;
        check_metres("--trust-threshold", self.trust_threshold)?;
        Ok(UncertaintyParams::new(mocap, length)?)
    }

    /// The statistics sink over `window`, flagging above `--trust-threshold`.
    pub fn stats_sink(&self, window: Window) -> Result<StatsSink> {
        Ok(StatsSink::new(window).with_trust_threshold(check_metres("--trust-threshold", self.trust_threshold)?)?)
    }
}

#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// Flights: logs or bags (MCAP, rosbag2 folders with MCAP or sqlite3 storage, .db3, ROS 1 .bag),
    /// trajectory files in pairs (TUM or EuRoC, A then B), or folders of them (archives); several
    /// flights are replayed in parallel.
    #[arg(required = true, value_name = "LOG")]
    pub logs: Vec<PathBuf>,
    #[command(flatten)]
    pub source: SourceArgs,
    /// Statistics only from this flight time on, seconds.
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// Statistics only up to this flight time, seconds.
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
    /// Write the statistics as JSON (`-`: stdout, and the table goes to stderr).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write one row per sample (.parquet or .csv).
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// Write a self-contained HTML report.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
    /// Print the table as Markdown (for a pull request).
    #[arg(long)]
    pub markdown: bool,
    /// Write one row per flight (.parquet or .csv).
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Write the replayed estimates and outputs as a flight log.
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// One flight opened for replay: its source, resolved parameters and config.
pub struct OpenFlight {
    pub source: LogSource,
    pub resolved: Resolved,
    pub meta: record::Params,
    pub config: ReplayConfig,
}

/// Open `input`, resolve its parameters (metadata < config file < flags) and
/// build the replay configuration.
pub fn open_flight(input: &FlightInput, args: &SourceArgs) -> Result<OpenFlight> {
    let (file, _) = FileConfig::discover(args.flight.config.as_deref())?;
    open_flight_with(input, args, &file)
}

/// [`open_flight`] with the configuration file already read.
pub fn open_flight_with(input: &FlightInput, args: &SourceArgs, file: &FileConfig) -> Result<OpenFlight> {
    let log = input.path();
    let uncertainty = args.uncertainty()?;
    let map = args.poses.or_topics(file.topics.pose_a.as_ref(), file.topics.pose_b.as_ref()).apply(TopicMap::default());
    let source = LogSource::open_input(input, map).map_err(anyhow::Error::msg)?;
    let meta = source.params().map_err(anyhow::Error::msg)?;
    let resolved = config::resolve(&meta, file, &args.flight, log)?;
    let reference = reference_source(&args.reference)?;
    let max_gap_ns = (args.max_gap * 1e9).round() as i64;
    let association = AssociationConfig { max_gap_ns, horizon_ns: AssociationConfig::default().horizon_ns.max(20 * max_gap_ns) };
    let extra = |key: &str| meta.extra.get(key).map(String::as_str);
    let estimator = match (args.estimator, extra("estimator")) {
        (Some(e), _) => e.into(),
        (None, Some("paper")) => EstimatorKind::Paper,
        (None, _) => EstimatorKind::General,
    };
    let parsed = |key: &str| extra(key).and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite() && *v > 0.0);
    let velocity_cutoff_hz = args.velocity_cutoff.or_else(|| parsed("velocity_filter_hz")).unwrap_or(replay::velocity::DEFAULT_CUTOFF_HZ);
    let t0_ns = args.t0.or_else(|| extra("epoch_ns").and_then(|v| v.parse::<i64>().ok()));
    let load = load_args::replay_setting(args.load.as_deref(), args.hook.as_deref(), &meta, &resolved.cable, &resolved.gains)?;
    let step = StepParams { cable: resolved.cable, gains: resolved.gains, estimator, uncertainty };
    let config = ReplayConfig { step, association, reference, t0_ns, velocity_cutoff_hz, load };
    Ok(OpenFlight { source, resolved, meta, config })
}

/// `log`, a built-in scenario name, or a CSV file.
pub fn reference_source(name: &str) -> Result<ReferenceSource> {
    if name == "log" {
        return Ok(ReferenceSource::Logged);
    }
    if datasets::BUILTIN_NAMES.contains(&name) {
        return Ok(ReferenceSource::Trajectory(datasets::builtin(name)?));
    }
    let path = Path::new(name);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) || path.is_file() {
        return Ok(ReferenceSource::Trajectory(Box::new(datasets::CsvReference::from_path(path)?)));
    }
    bail!("--reference {name}: not `log`, a built-in scenario ({}) or a .csv file", datasets::BUILTIN_NAMES.join(", "))
}

/// The progress bar of one flight (hidden when quiet).
pub fn progress_bar(global: &Global, log: &Path) -> ProgressBar {
    if global.quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:30}] {percent:>3}% {pos}/{len} messages, {elapsed}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(log.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
    bar
}

/// Drive `run` with a progress bar that stops on Ctrl-C.
pub fn run_with_progress(flight: &mut OpenFlight, sinks: &mut [&mut dyn Sink], bar: &ProgressBar) -> Result<RunSummary> {
    let mut progress = |done: u64, total: Option<u64>| {
        if let Some(t) = total {
            bar.set_length(t);
        }
        bar.set_position(done);
        if rerun_args::interrupted() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    };
    let summary = replay::run(&mut flight.source, &flight.config, sinks, &mut progress)?;
    bar.finish_and_clear();
    if summary.interrupted {
        tracing::warn!("interrupted: replayed {} frames before Ctrl-C", summary.frames);
    }
    Ok(summary)
}

/// What the replay tells the analysis about a run.
pub fn run_info(log: &Path, flight: &OpenFlight, summary: &RunSummary) -> RunInfo {
    let r = &flight.resolved;
    let g = &r.gains;
    let c = &flight.config;
    let n = |x: f64| format!("{}", (x * 1e9).round() / 1e9);
    let v = |v: catenary::Vec3| format!("[{}, {}, {}]", n(v.x), n(v.y), n(v.z));
    let mut info = RunInfo {
        title: log.display().to_string(),
        estimator: RunInfo::estimator_name(c.step.estimator).into(),
        params: vec![
            ("cable length".into(), format!("{} m", r.cable.length)),
            ("cable mass".into(), format!("{} kg", r.cable.mass)),
            ("quadrotor mass".into(), format!("{} kg", g.quad_mass)),
            ("K_p".into(), format!("{} N/m", v(g.kp))),
            ("K_v".into(), format!("{} N·s/m", v(g.kv))),
            ("max thrust".into(), format!("{} N", n(g.max_thrust))),
            ("tension compensation".into(), g.tension_compensation.to_string()),
            ("reference".into(), c.reference.name()),
            ("max gap".into(), format!("{} s", c.association.max_gap_ns as f64 * 1e-9)),
            ("velocity low-pass cut-off".into(), format!("{} Hz", c.velocity_cutoff_hz)),
            ("mocap σ".into(), c.step.uncertainty.mocap_sigma_m.map_or_else(|| "measured from the pose streams".into(), |s| format!("{s} m"))),
            ("cable length σ".into(), format!("{} m", c.step.uncertainty.cable_length_sigma_m)),
            ("t0".into(), summary.t0_ns.map_or_else(|| "-".into(), |t| format!("{t} ns"))),
            ("scenario".into(), flight.meta.scenario.clone().unwrap_or_else(|| "-".into())),
            ("gaps in A's stamps > max gap".into(), summary.counts.stamp_jumps.to_string()),
            ("out-of-order setpoint/control/truth messages".into(), summary.side_out_of_order.to_string()),
        ],
    };
    if c.load.is_some() {
        info.params.push(("load".into(), load_param(&c.load)));
    }
    info
}

/// The load in one line under the table.
fn load_line(l: &analysis::LoadReport) -> String {
    let at = |t: Option<f64>| t.map_or_else(|| "-".to_string(), |t| format!("{t:.3} s"));
    if l.source == "auto" && l.hooked_at_s.is_none() {
        return "load (force balance): none found".into();
    }
    let how = if l.source == "auto" {
        format!("{:.2} ± {:.2} g (force balance)", l.mass_kg * 1e3, l.mass_std_kg * 1e3)
    } else {
        format!("{} g (given)", l.mass_kg * 1e3)
    };
    format!("load: {how}, hooked at {}, set down at {} (from the first pose)", at(l.hooked_at_s), at(l.released_at_s))
}

/// The replay's load setting, for the report's parameters.
fn load_param(setting: &replay::LoadSetting) -> String {
    let hook = |h: &catenary::Hook| match h {
        catenary::Hook::Sliding => "sliding hook".to_string(),
        catenary::Hook::Fixed { arc_length } => format!("hook fixed {arc_length} m from A"),
    };
    let s = |t: Option<f64>| t.map_or_else(|| "-".to_string(), |t| format!("{t} s"));
    match setting {
        replay::LoadSetting::None => "none".into(),
        replay::LoadSetting::Auto { hook: h } => format!("auto (force balance), {}", hook(h)),
        replay::LoadSetting::Known { load, from_s, until_s, .. } => format!("{} kg, {}, from {} to {}", load.mass, hook(&load.hook), s(*from_s), s(*until_s)),
    }
}

/// The log's metadata with the resolved cable and gains, for `--mcap`.
fn mcap_params(flight: &OpenFlight) -> record::Params {
    let mut p = flight.meta.clone();
    p.cable_length = Some(flight.resolved.cable.length);
    p.cable_mass = Some(flight.resolved.cable.mass);
    p.quad_mass = Some(flight.resolved.gains.quad_mass);
    p.gains = Some(flight.resolved.gains);
    p.catbench_version = Some(env!("CARGO_PKG_VERSION").into());
    p
}

/// Check the run produced frames; a replay with none is bad input.
pub fn check_frames(log: &Path, flight: &OpenFlight, summary: &RunSummary) -> Result<()> {
    use replay::SkipReason;
    if summary.frames > 0 {
        return Ok(());
    }
    if matches!(flight.config.reference, ReferenceSource::Logged) && summary.counts.get(SkipReason::NoSetpoint) > 0 {
        bail!("{}: no /catenary/setpoint in the log: give --reference NAME|FILE.csv", log.display());
    }
    let why: Vec<String> = summary.counts.nonzero().map(|(r, n)| format!("{n} {r}")).collect();
    bail!("{}: no sample could be replayed ({})", log.display(), if why.is_empty() { "no mocap samples".into() } else { why.join(", ") })
}

/// Replay one flight into the statistics and the per-flight outputs.
fn replay_one(input: &FlightInput, args: &ReplayArgs, global: &Global, single: bool) -> Result<StatsReport> {
    let log = input.path();
    let mut flight = open_flight(input, &args.source)?;
    let window = Window::new(args.from, args.to)?;
    let mut stats = args.source.stats_sink(window)?;
    let mut load = flight.config.load.is_some().then(analysis::LoadSink::default);
    let mut table = args.table.as_deref().map(analysis::TableSink::create).transpose()?;
    let mut report = args.report.as_ref().map(|_| analysis::ReportSink::default());
    let mut mcap = args.mcap.as_deref().map(|p| McapSink::create(p, &mcap_params(&flight))).transpose()?;
    let name = log.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "flight".into());
    let mut rerun = if single { args.rerun.open_sink(&name)? } else { None };
    let bar = if single { progress_bar(global, log) } else { ProgressBar::hidden() };
    let summary = {
        let mut sinks: Vec<&mut dyn Sink> = vec![&mut stats];
        if let Some(l) = load.as_mut() {
            sinks.push(l);
        }
        if let Some(t) = table.as_mut() {
            sinks.push(t);
        }
        if let Some(r) = report.as_mut() {
            sinks.push(r);
        }
        if let Some(m) = mcap.as_mut() {
            sinks.push(m);
        }
        if let Some(r) = rerun.as_mut() {
            sinks.push(r);
        }
        // Source errors name the log and sink errors their file: no extra prefix.
        run_with_progress(&mut flight, &mut sinks, &bar)?
    };
    drop(rerun);
    check_frames(log, &flight, &summary)?;
    if matches!(flight.config.load, replay::LoadSetting::Auto { .. }) && load.as_ref().is_some_and(|l| l.estimates() == 0) {
        bail!("{}: --load auto needs the logged controller outputs (/cf_a/control and /cf_b/control: the thrusts), and this flight has none", log.display());
    }
    let info = run_info(log, &flight, &summary);
    let mut stats_report = stats.report(&info).with_context(|| log.display().to_string())?;
    stats_report.load = load.as_ref().and_then(|l| l.report());
    if let (Some(r), Some(path)) = (report.as_ref(), args.report.as_deref()) {
        r.write_html(path, &stats, &info)?;
    }
    match args.json.as_deref() {
        Some(p) if p == Path::new("-") => println!("{}", stats_report.to_json()),
        Some(p) => stats_report.write(p)?,
        None => {}
    }
    Ok(stats_report)
}

fn print_tables(report: &StatsReport, args: &ReplayArgs, global: &Global) {
    // --markdown is an output the user asked for: --quiet silences only the default table.
    if global.quiet && !args.markdown {
        return;
    }
    let style = if args.markdown { TableStyle::Markdown } else { TableStyle::Terminal };
    let mut text = analysis::render_tables(report, style, TableDetail::Paper);
    if !report.skipped.is_empty() {
        let parts: Vec<String> = report.skipped.iter().map(|(reason, n)| format!("{n} {reason}")).collect();
        text.push_str(&format!("\nskipped: {}\n", parts.join(", ")));
    }
    if let Some(l) = &report.load {
        text.push_str(&format!("\n{}\n", load_line(l)));
    }
    let to_stderr = args.json.as_deref() == Some(Path::new("-"));
    if to_stderr { eprintln!("{text}") } else { println!("{text}") }
}

pub fn run(args: ReplayArgs, global: &Global) -> Result<()> {
    let record::Flights { flights, rejected } = record::flights(&args.logs)?;
    let archive = args.logs.iter().any(|p| p.is_dir() && !record::is_bag_folder(p));
    let single = flights.len() == 1 && rejected.is_empty() && !archive;
    if !single {
        let per_flight = [
            ("--json", args.json.is_some()),
            ("--table", args.table.is_some()),
            ("--report", args.report.is_some()),
            ("--mcap", args.mcap.is_some()),
            ("--rrd/--connect/--spawn", args.rerun.requested()),
        ];
        if let Some((flag, _)) = per_flight.iter().find(|(_, set)| *set) {
            bail!("{flag} takes one flight; with several, or a folder of them, use --summary FILE");
        }
    }
    if single {
        let input = &flights[0];
        let report = replay_one(input, &args, global, true)?;
        print_tables(&report, &args, global);
        if let Some(path) = args.summary.as_deref() {
            analysis::write_summary(&[SummaryRow { file: input.name(), outcome: Ok(report) }], path)?;
        }
        return Ok(());
    }
    let bar = if global.quiet { ProgressBar::hidden() } else { ProgressBar::new(flights.len() as u64) };
    if let Ok(style) = ProgressStyle::with_template("replaying [{bar:30}] {pos}/{len} flights, {elapsed}") {
        bar.set_style(style.progress_chars("=> "));
    }
    let mut rows: Vec<SummaryRow> = flights
        .par_iter()
        .map(|input| {
            let outcome = replay_one(input, &args, global, false).map_err(|e| crate::cli::one_line(&e));
            bar.inc(1);
            SummaryRow { file: input.name(), outcome }
        })
        .collect();
    bar.finish_and_clear();
    let mut failed = 0;
    for row in &rows {
        match &row.outcome {
            Ok(report) => {
                if !global.quiet {
                    println!("{}", row.file);
                }
                print_tables(report, &args, global);
            }
            Err(e) => {
                failed += 1;
                eprintln!("catbench: {e}");
            }
        }
    }
    for (path, why) in &rejected {
        tracing::warn!("{}: not replayed: {why}", path.display());
        rows.push(SummaryRow { file: path.display().to_string(), outcome: Err(why.clone()) });
    }
    if let Some(path) = args.summary.as_deref() {
        analysis::write_summary(&rows, path)?;
    }
    if failed > 0 {
        bail!("{failed} of {} flights could not be replayed", flights.len());
    }
    Ok(())
}
