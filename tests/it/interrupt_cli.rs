//! Ctrl-C and SIGTERM are not errors: a replay stops reading, replays what
//! it read, and finishes every output, with or without a Rerun sink. The
//! per-sample table is read back by DuckDB, which needs its footer.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use testkit::log::{SyntheticFlight, write_log};

use crate::cli_support::{catbench, text};
use crate::python_support::python;

/// Rows of a Parquet file, counted by DuckDB (an error if it is not a complete file).
fn duckdb_rows(py: &Path, table: &Path) -> Result<u64, String> {
    let code = format!("import duckdb; print(duckdb.sql(\"SELECT count(*) FROM read_parquet('{}')\").fetchall()[0][0])", table.display());
    let out = Command::new(py).args(["-c", &code]).output().map_err(|e| e.to_string())?;
    if !out.status.success() {
        return Err(text(&out.stderr));
    }
    text(&out.stdout).trim().parse().map_err(|e| format!("{e}"))
}

/// Replay `log` into a table and a stats file, and send `signal` once the
/// table's first row group is on disk (the replay is well under way). With
/// `nohup`, the replay starts with SIGHUP ignored, as `nohup` starts it.
fn interrupted_replay(log: &Path, dir: &Path, signal: &str, nohup: bool) -> (std::process::Output, u64, PathBuf) {
    let name = if nohup { format!("nohup-{signal}") } else { signal.to_string() };
    let (table, stats) = (dir.join(format!("{name}.parquet")), dir.join(format!("{name}.json")));
    let mut cmd = catbench();
    cmd.arg("replay").arg(log).arg("--table").arg(&table).arg("--json").arg(&stats).arg("--quiet");
    crate::reliability::default_signals(&mut cmd);
    if nohup {
        crate::reliability::ignore_sighup(&mut cmd);
    }
    let child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    // Wait on the event (the first row group written), with a deadline.
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::metadata(&table).map_or(0, |m| m.len()) < 100_000 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2)); // the poll interval, not a wait for the event
    }
    let pid = child.id().to_string();
    Command::new("kill").args([&format!("-{signal}"), &pid]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    let samples = std::fs::read_to_string(&stats).ok().and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok()).and_then(|v| v["samples"].as_u64());
    (out, samples.unwrap_or(0), table)
}

#[test]
fn ctrl_c_and_sigterm_finish_the_table_and_the_statistics() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("hour.mcap");
    // An hour at 120 Hz (432,000 samples): seconds to replay, so the signal comes mid-flight.
    write_log(&log, &SyntheticFlight::flower(3600.0)).unwrap();
    // Under nohup too: SIGHUP ignored must not cost the SIGTERM handler.
    for (signal, nohup) in [("INT", false), ("TERM", false), ("TERM", true)] {
        let (out, samples, table) = interrupted_replay(&log, dir.path(), signal, nohup);
        let signal = if nohup { format!("{signal} under nohup") } else { signal.to_string() };
        let stderr = text(&out.stderr);
        assert!(out.status.success(), "SIG{signal}: exit {:?}: {stderr}", out.status);
        assert!(stderr.contains("interrupted"), "SIG{signal}: {stderr}");
        assert!(samples > 0 && samples < 432_000, "SIG{signal}: the replay was cut short, with statistics: {samples} samples");
        let rows = duckdb_rows(&py, &table).unwrap_or_else(|e| panic!("SIG{signal}: the table is not complete: {e}"));
        assert_eq!(rows, samples, "SIG{signal}: the table holds every frame the statistics have");
    }
}
