//! The statistics against an independent computation: numpy (in the test
//! venv) on the same numbers, written to CSV by this test, must agree to
//! 1e-12 relative for every statistic.

use crate::common;

use analysis::{ErrorStats, StatsSink, Window};
use replay::Errors;

fn check(name: &str, errors: &[Errors]) {
    let Some(py) = common::python(name) else { return };
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("errors.csv");
    common::write_errors_csv(&csv, errors);
    let mut sink = StatsSink::new(Window::all());
    for (i, e) in errors.iter().enumerate() {
        sink.push_errors(i as f64 / 120.0, e);
    }
    let ours = sink.summary().unwrap();
    let mut numpy = common::run_json(&py, "analysis_stats.py", &[&csv]);
    assert_eq!(numpy["_samples"], errors.len());
    numpy.as_object_mut().unwrap().remove("_samples");
    let numpy: ErrorStats = serde_json::from_value(numpy).unwrap();
    let mut worst = 0.0f64;
    for ((k, a), (_, b)) in ours.entries().into_iter().zip(numpy.entries()) {
        let rel = if a == b { 0.0 } else { (a - b).abs() / b.abs().max(f64::MIN_POSITIVE) };
        assert!(rel <= 1e-12, "{name}: {k}: ours {a:e}, numpy {b:e}, relative difference {rel:e}");
        worst = worst.max(rel);
    }
    println!("{name}: {} samples, 42 statistics, worst relative difference from numpy {worst:e}", errors.len());
}

#[test]
fn flight_like_errors_agree_with_numpy() {
    check("flight_like_errors_agree_with_numpy", &testkit::frames::flight_errors(200_000, 42));
}

#[test]
fn odd_count_agrees_with_numpy() {
    check("odd_count_agrees_with_numpy", &testkit::frames::flight_errors(12_345, 3));
}

#[test]
fn small_hand_case_agrees_with_numpy() {
    check("small_hand_case_agrees_with_numpy", &common::errors_from(&[3.0, 1.0, 4.0, 2.0, -7.5, 0.125]));
}

#[test]
fn ties_and_large_offsets_agree_with_numpy() {
    // Many equal values (median and p95 fall on ties) and a 1 km offset on s.
    let errors: Vec<Errors> = (0..10_001)
        .map(|i| {
            let v = (i % 7) as f64 * 0.001;
            Errors { x: v, y: -v, z: 0.5 + v, psi: (i % 3) as f64 * 0.01 - 0.01, s: 1000.0 + v }
        })
        .collect();
    check("ties_and_large_offsets_agree_with_numpy", &errors);
}
