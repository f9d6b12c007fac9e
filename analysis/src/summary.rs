//! The batch summary (`catbench replay a.mcap b.mcap … --summary
//! summary.parquet`): one row per flight, written by polars as Parquet or CSV.
//!
//! Columns: `file` (str), `error` (str, null when the flight replayed),
//! `samples`, `dropped`, `flagged`, `non_finite` (u64), `duration_s`,
//! `estimator`, then for each axis `{x,y,z,psi,s}_{mean,std,mean_abs,rmse,
//! median,max_abs,p95_abs}` and `position_norm_{rmse,mean,median,std,min,max,sse}`
//! (f64; null on a failed flight). The names are the stats JSON's paths with
//! `.` turned into `_`.

use std::path::Path;

use polars::prelude::*;

use crate::table::TableWriter;
use crate::{AnalysisError, ErrorStats, StatsReport};

/// One flight of a batch: its file and either its statistics or why it failed.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    pub file: String,
    pub outcome: Result<StatsReport, String>,
}

/// The summary's column names, in order.
pub fn summary_columns() -> Vec<String> {
    let mut names: Vec<String> = ["file", "error", "samples", "dropped", "flagged", "non_finite", "duration_s", "estimator"].map(String::from).into();
    names.extend(stat_names());
    names
}

fn stat_names() -> Vec<String> {
    ErrorStats::names().map(|name| name.replace('.', "_")).collect()
}

/// The summary as a DataFrame.
pub fn summary_dataframe(rows: &[SummaryRow]) -> PolarsResult<DataFrame> {
    let ok = |r: &SummaryRow| r.outcome.as_ref().ok().cloned();
    let reports: Vec<Option<StatsReport>> = rows.iter().map(ok).collect();
    let count = |get: fn(&StatsReport) -> u64| -> Vec<Option<u64>> { reports.iter().map(|r| r.as_ref().map(get)).collect() };
    let mut columns = vec![
        Column::new("file".into(), rows.iter().map(|r| r.file.clone()).collect::<Vec<_>>()),
        Column::new("error".into(), rows.iter().map(|r| r.outcome.as_ref().err().cloned()).collect::<Vec<_>>()),
        Column::new("samples".into(), count(|r| r.samples)),
        Column::new("dropped".into(), count(|r| r.dropped)),
        Column::new("flagged".into(), count(|r| r.flagged)),
        Column::new("non_finite".into(), count(|r| r.non_finite)),
        Column::new("duration_s".into(), reports.iter().map(|r| r.as_ref().map(|r| r.duration_s)).collect::<Vec<_>>()),
        Column::new("estimator".into(), reports.iter().map(|r| r.as_ref().map(|r| r.estimator.clone())).collect::<Vec<_>>()),
    ];
    let mut values: Vec<_> = reports.iter().map(|r| r.as_ref().map(|r| r.errors.values().into_iter())).collect();
    for name in stat_names() {
        let column: Vec<Option<f64>> = values.iter_mut().map(|v| v.as_mut().and_then(Iterator::next)).collect();
        columns.push(Column::new(name.into(), column));
    }
    DataFrame::new_infer_height(columns)
}

/// Write the summary to `path` (`.parquet` or `.csv`).
pub fn write_summary(rows: &[SummaryRow], path: &Path) -> Result<(), AnalysisError> {
    let table_err = |source| AnalysisError::Table { path: path.to_path_buf(), source };
    let df = summary_dataframe(rows).map_err(table_err)?;
    let mut writer = TableWriter::create(path, df.schema())?;
    writer.write(&df).map_err(table_err)?;
    writer.finish().map_err(table_err)?;
    tracing::debug!(path = %path.display(), flights = rows.len(), "wrote the batch summary");
    Ok(())
}
