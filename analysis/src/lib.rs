//! Analysis of replayed flights: per-axis error statistics (the paper's μ and
//! σ, and more), the per-sample table, the batch summary, and the reports —
//! terminal, Markdown, JSON and a self-contained HTML file — plus the
//! baseline comparison of `catbench regress --baseline`.
//!
//! # How the replay uses it
//!
//! Every sink here is a [`replay::Sink`]: push each [`replay::Frame`], pass
//! each skipped sample to `skipped` (the stats count them as `dropped` or
//! `flagged`; the report shows their times), call `finish`, then ask for the
//! outputs. [`RunInfo`] carries what the stream does not: title, estimator
//! name, flight parameters.
//!
//! ```no_run
//! use analysis::*;
//! use replay::Sink;
//! # fn frames() -> Vec<replay::Frame> { Vec::new() }
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // --from/--to (both optional); Window::all() for the whole flight.
//! let mut stats = StatsSink::new(Window::new(Some(10.0), Some(60.0))?);
//! let mut table = TableSink::create("samples.parquet".as_ref())?; // or .csv
//! let mut report = ReportSink::default(); // for --report
//! // A tuple of sinks is a sink (what `replay::run` is handed).
//! let mut sinks = (&mut stats, &mut table, &mut report);
//! for frame in frames() {
//!     sinks.push(&frame)?;
//! }
//! // …and for each replay::Skip: sinks.skipped(&skip)?;
//! sinks.finish(&replay::RunSummary::default())?; // the table file is complete only now
//!
//! let run = RunInfo {
//!     title: "flight.mcap".into(),
//!     estimator: RunInfo::estimator_name(catenary::EstimatorKind::General).into(),
//!     params: vec![("cable length".into(), "1.0 m".into())],
//! };
//! let stats_report = stats.report(&run)?;   // Err(NoSamples) rather than NaN
//! stats_report.write("stats.json".as_ref())?;             // --json
//! println!("{}", render_tables(&stats_report, TableStyle::Terminal, TableDetail::Paper));
//! println!("{}", render_tables(&stats_report, TableStyle::Markdown, TableDetail::Paper)); // --markdown
//! report.write_html("report.html".as_ref(), &stats, &run)?;  // --report
//!
//! // regress --baseline stats.json: exit 1 when !cmp.passed().
//! let baseline = StatsReport::read("baseline.json".as_ref())?;
//! let cmp = compare(&baseline, &stats_report, Tolerance::default());
//! if !cmp.passed() { eprintln!("{}", cmp.describe()); }
//!
//! // replay a.mcap b.mcap … --summary summary.parquet: one row per flight.
//! let rows = vec![SummaryRow { file: "a.mcap".into(), outcome: Ok(stats_report) },
//!                 SummaryRow { file: "b.mcap".into(), outcome: Err("b.mcap: no /cf_a/pose".into()) }];
//! write_summary(&rows, "summary.parquet".as_ref())?;
//! # Ok(()) }
//! ```
//!
//! Errors ([`AnalysisError`]) convert into [`replay::SinkError`]; every
//! message names the file or statistic. Exit-code mapping is the binary's.

pub mod decimate;
pub mod error;
pub mod html;
pub mod load;
mod order;
pub mod plots;
pub mod regress;
pub mod replay_flight;
pub mod report;
mod run_info;
pub mod shape;
pub mod statistics;
pub mod stats;
pub mod summary;
pub mod table;
pub mod terminal;
pub mod uncertainty;

pub use error::AnalysisError;
pub use html::ReportSink;
pub use load::{LoadReport, LoadSink};
pub use regress::{RegressionReport, RegressionSink};
pub use report::{BudgetChange, Comparison, RunInfo, StatChange, StatsReport, TimeOrderReport, Tolerance, compare};
pub use stats::{Axis, AxisStats, Counts, ErrorStats, NormStats, StatsSink, Window};
pub use summary::{SummaryRow, summary_columns, summary_dataframe, write_summary};
pub use table::{TableFormat, TableSink, read_table, table_columns};
pub use terminal::{TableDetail, TableStyle, render_tables};
pub use uncertainty::{DEFAULT_TRUST_THRESHOLD_M, EstimateErrorStats, PredictedAxis, UncertaintyStats};
