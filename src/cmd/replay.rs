//! `catbench replay LOG [LOG…]`: rerun the estimator and controller over
//! logged mocap and report the tracking errors per axis — the terminal table
//! in the paper's form, and on request JSON, a per-sample table, an HTML
//! report, Markdown, a batch summary, an MCAP of the replay and a Rerun scene.

use std::path::{Path, PathBuf};

use analysis::{StatsReport, SummaryRow, TableDetail, TableStyle, Window};
use anyhow::{Result, bail};
use clap::Args;
use indicatif::ProgressBar;
use rayon::prelude::*;
use record::FlightInput;
use replay::{Flight, McapSink};

use crate::cli::Global;
use crate::cmd::rerun_args::RerunArgs;
use crate::cmd::source_args::SourceArgs;
use crate::progress;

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

/// Open one flight with these flags over the configuration file, as the
/// library does ([`analysis::replay_flight::open`]).
fn open(input: &FlightInput, args: &SourceArgs) -> Result<Flight> {
    Ok(analysis::replay_flight::open(input, args.flight.config.as_deref(), |file| args.poses.apply(file), args.flags()?)?)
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

/// Replay one flight into the statistics and the per-flight outputs.
fn replay_one(input: &FlightInput, args: &ReplayArgs, global: &Global, single: bool) -> Result<StatsReport> {
    let log = input.path();
    let mut flight = open(input, &args.source)?;
    let window = Window::new(args.from, args.to)?;
    let stats = args.source.stats_sink(window)?;
    let mut table = args.table.as_deref().map(analysis::TableSink::create).transpose()?;
    let mut report = args.report.as_ref().map(|_| analysis::ReportSink::default());
    let mut mcap = args.mcap.as_deref().map(|p| McapSink::create(p, &flight.output_params())).transpose()?;
    let name = log.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "flight".into());
    let mut rerun = if single { args.rerun.open_sink(&name)? } else { None };
    let bar = if single { progress::flight_bar(global, log) } else { ProgressBar::hidden() };
    // Source errors name the log and sink errors their file: no extra prefix.
    let mut sinks = (&mut table, &mut report, &mut mcap, &mut rerun);
    let replayed = analysis::replay_flight::replay_report(&mut flight, stats, &mut sinks, &mut progress::watch(&bar));
    bar.finish_and_clear();
    drop(rerun);
    let analysis::replay_flight::Replayed { report: stats_report, stats, info, summary } = replayed?;
    progress::warn_if_stopped(&summary);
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
    let bar = progress::count_bar(global, flights.len() as u64, "replaying [{bar:30}] {pos}/{len} flights, {elapsed}");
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
