//! Shared helpers of the analysis tests: the Python interpreter of the test
//! venv, and error fixtures.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use replay::Errors;

/// The venv's Python from `CATBENCH_PYTHON`. Unset: `None` with a printed
/// note, or a failure when `CI` is set (CI must run the real clients).
pub fn python(test: &str) -> Option<PathBuf> {
    match std::env::var_os("CATBENCH_PYTHON") {
        Some(p) if !p.is_empty() => Some(PathBuf::from(p)),
        _ if std::env::var_os("CI").is_some() => panic!("{test}: CATBENCH_PYTHON is unset, and CI needs the Python check"),
        _ => {
            eprintln!("{test}: skipped, CATBENCH_PYTHON is unset (scripts/test sets it)");
            None
        }
    }
}

/// A script under the repository's `tests/python/`.
pub fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python").join(name)
}

/// Run `python script args…` and parse its stdout as JSON; panics with stderr on failure.
pub fn run_json(python: &Path, script_name: &str, args: &[&Path]) -> serde_json::Value {
    let out = Command::new(python).arg(script(script_name)).args(args).output().expect("run python");
    assert!(out.status.success(), "{script_name} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{script_name}: bad JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)))
}

/// Errors with x taking `xs` and the other axes derived from it.
pub fn errors_from(xs: &[f64]) -> Vec<Errors> {
    xs.iter().map(|&x| Errors { x, y: -2.0 * x, z: x + 1.0, psi: 0.1 * x, s: -x }).collect()
}

/// Write errors as the CSV `analysis_stats.py` reads (shortest round-trip decimals).
pub fn write_errors_csv(path: &Path, errors: &[Errors]) {
    let mut text = String::from("x,y,z,psi,s\n");
    for e in errors {
        text.push_str(&format!("{},{},{},{},{}\n", e.x, e.y, e.z, e.psi, e.s));
    }
    std::fs::write(path, text).expect("write errors csv");
}
