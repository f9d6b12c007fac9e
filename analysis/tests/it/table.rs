//! The per-sample table and the batch summary: written by polars, read back
//! by polars, and (with the venv) by pyarrow and pandas as users would.

use crate::common;

use std::path::Path;

use analysis::*;
use polars::prelude::*;
use replay::Sink;
use testkit::frames as synthetic;

/// More rows than one batch, so several row groups and flushes happen.
const ROWS: usize = 150_000;

fn write_table(path: &Path, errors: &[replay::Errors]) -> u64 {
    let mut sink = TableSink::create(path).unwrap();
    let mut f = synthetic::template().unwrap();
    for (i, e) in errors.iter().enumerate() {
        synthetic::set(&mut f, i as u64, i as f64 / 120.0, *e);
        assert!(sink.push(&f).unwrap().is_continue());
    }
    sink.finish(&replay::RunSummary::default()).unwrap();
    sink.rows()
}

fn f64_col(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name).unwrap().f64().unwrap().into_no_null_iter().collect()
}

#[test]
fn parquet_and_csv_read_back_with_every_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let errors = synthetic::flight_errors(ROWS, 11);
    for name in ["samples.parquet", "samples.csv"] {
        let path = dir.path().join(name);
        assert_eq!(write_table(&path, &errors), ROWS as u64);
        let df = read_table(&path).unwrap();
        assert_eq!(df.height(), ROWS, "{name}");
        let names: Vec<&str> = df.get_column_names().iter().map(|s| s.as_str()).collect();
        assert_eq!(names, table_columns(), "{name}");
        let ex = f64_col(&df, "error_x");
        assert!(ex.iter().zip(&errors).all(|(a, e)| *a == e.x), "{name}: error_x differs from the frames'");
        let (des, est) = (f64_col(&df, "x_desired"), f64_col(&df, "x_estimated"));
        let worst = ex.iter().zip(des.iter().zip(&est)).map(|(e, (d, s))| (e - (d - s)).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-12, "{name}: error_x ≠ x_desired − x_estimated by {worst}");
        let stamps: Vec<i64> = df.column("stamp_ns").unwrap().i64().unwrap().into_no_null_iter().collect();
        assert_eq!(stamps[120], 1_000_000_000, "{name}: t = 1 s");
        let thrust = f64_col(&df, "thrust_a");
        assert!(thrust.iter().all(|t| *t > 4.0), "{name}: thrust_a");
    }
}

#[test]
fn python_clients_read_the_table() {
    let Some(py) = common::python("python_clients_read_the_table") else { return };
    let dir = tempfile::tempdir().unwrap();
    let errors = synthetic::flight_errors(ROWS, 5);
    let (pq, csv) = (dir.path().join("samples.parquet"), dir.path().join("samples.csv"));
    write_table(&pq, &errors);
    write_table(&csv, &errors);
    let v = common::run_json(&py, "analysis_table.py", &[&pq, &csv]);
    assert_eq!(v["parquet_rows"], ROWS);
    assert_eq!(v["csv_rows"], ROWS);
    assert!(v["parquet_row_groups"].as_u64().unwrap() >= 3, "{v}");
    let cols: Vec<String> = serde_json::from_value(v["parquet_columns"].clone()).unwrap();
    assert_eq!(cols, table_columns());
    assert_eq!(v["csv_columns"], v["parquet_columns"]);
    assert_eq!(v["stamp_ns_type"], "int64");
    assert!(v["max_error_identity"].as_f64().unwrap() < 1e-12, "{v}");
    assert_eq!(v["max_parquet_csv_diff"].as_f64().unwrap(), 0.0, "CSV must round-trip the f64s");
    assert_eq!(v["stamps_equal"], true);
    assert_eq!(v["first_error_x"].as_f64().unwrap(), errors[0].x);
}

#[test]
fn bad_table_paths_are_named() {
    let err = TableSink::create("samples.xlsx".as_ref()).err().unwrap();
    assert!(err.to_string().contains("samples.xlsx"), "{err}");
    let err = TableSink::create("/nonexistent-dir/samples.parquet".as_ref()).err().unwrap();
    // The path is the error's text; why it failed is its source, said once.
    assert_eq!(err.to_string(), "/nonexistent-dir/samples.parquet");
    let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
    assert!(cause.contains("No such file or directory"), "{cause}");
}

#[test]
fn summary_has_one_row_per_flight() {
    let dir = tempfile::tempdir().unwrap();
    let mut stats = StatsSink::new(Window::all());
    for f in synthetic::frames(&synthetic::flight_errors(1000, 1), 120.0).unwrap() {
        assert!(stats.push(&f).unwrap().is_continue());
    }
    let report = stats.report(&RunInfo { estimator: "general".into(), ..Default::default() }).unwrap();
    let rows = vec![
        SummaryRow { file: "a.mcap".into(), outcome: Ok(report.clone()) },
        SummaryRow { file: "b.mcap".into(), outcome: Err("b.mcap: no topic /cf_a/pose".into()) },
    ];
    for name in ["summary.parquet", "summary.csv"] {
        let path = dir.path().join(name);
        write_summary(&rows, &path).unwrap();
        let df = read_table(&path).unwrap();
        assert_eq!(df.height(), 2, "{name}");
        let names: Vec<String> = df.get_column_names().iter().map(|s| s.to_string()).collect();
        assert_eq!(names, summary_columns(), "{name}");
        let rmse = df.column("position_norm_rmse").unwrap().f64().unwrap();
        assert_eq!(rmse.get(0), Some(report.errors.position_norm.rmse));
        assert_eq!(rmse.get(1), None, "a failed flight has no statistics");
        let z_std = df.column("z_std").unwrap().f64().unwrap();
        assert_eq!(z_std.get(0), Some(report.errors.z.std));
        let err = df.column("error").unwrap().str().unwrap();
        assert_eq!((err.get(0), err.get(1)), (None, Some("b.mcap: no topic /cf_a/pose")));
    }
}
