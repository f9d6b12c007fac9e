//! The statistics accumulator on hand-checkable cases, degenerate input
//! (never NaN), windows, skipped samples, the JSON schema and round trip,
//! the baseline comparison and the terminal/Markdown tables.

use crate::common;

use analysis::*;
use replay::{Errors, Sink, Skip, SkipReason};
use testkit::frames as synthetic;

fn sink_of(errors: &[Errors]) -> StatsSink {
    let mut s = StatsSink::new(Window::all());
    for (i, e) in errors.iter().enumerate() {
        s.push_errors(i as f64 * 0.01, e);
    }
    s
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-14 * b.abs().max(1.0)
}

#[test]
fn a_frame_count_hint_changes_nothing_even_when_absurd() {
    let errors = common::errors_from(&(0..5000).map(|k| (k as f64 * 0.37).sin()).collect::<Vec<_>>());
    let want = sink_of(&errors).summary().unwrap();
    // Short of the frames, far beyond them, and more than any memory holds
    // (a file's own count: capped, never an abort).
    for hint in [10, 5000, 1 << 40, u64::MAX] {
        let mut s = StatsSink::new(Window::all());
        s.expect_frames(hint);
        for (i, e) in errors.iter().enumerate() {
            s.push_errors(i as f64 * 0.01, e);
        }
        assert_eq!(s.summary().unwrap(), want, "hint {hint}");
    }
}

#[test]
fn even_count_hand_checked() {
    // x = 1, 2, 3, 4: μ 2.5, σ² = (2.25 + 0.25 + 0.25 + 2.25)/4 = 1.25,
    // median (2 + 3)/2, RMSE √(30/4), p95 |e| at h = 0.95·3 = 2.85 → 3 + 0.85·1.
    let s = sink_of(&common::errors_from(&[3.0, 1.0, 4.0, 2.0])).summary().unwrap();
    let x = s.x;
    assert_eq!(x.mean, 2.5);
    assert!(close(x.std, 1.25f64.sqrt()), "{}", x.std);
    assert_eq!(x.mean_abs, 2.5);
    assert!(close(x.rmse, 7.5f64.sqrt()));
    assert_eq!(x.median, 2.5);
    assert_eq!(x.max_abs, 4.0);
    assert!(close(x.p95_abs, 3.85), "{}", x.p95_abs);
    // y = −2x: signed statistics flip, magnitudes double.
    assert_eq!(s.y.mean, -5.0);
    assert_eq!(s.y.median, -5.0);
    assert!(close(s.y.std, 2.0 * 1.25f64.sqrt()));
    assert!(close(s.y.p95_abs, 7.7));
}

#[test]
fn odd_count_hand_checked() {
    // x = −3, 1, 2: μ 0, σ² = 14/3, median 1; |e| = 1, 2, 3 → p95 at h = 1.9 → 2.9.
    let s = sink_of(&common::errors_from(&[-3.0, 1.0, 2.0])).summary().unwrap();
    assert_eq!(s.x.mean, 0.0);
    assert!(close(s.x.std, (14.0f64 / 3.0).sqrt()));
    assert_eq!(s.x.median, 1.0);
    assert_eq!(s.x.mean_abs, 2.0);
    assert_eq!(s.x.max_abs, 3.0);
    assert!(close(s.x.p95_abs, 2.9), "{}", s.x.p95_abs);
}

#[test]
fn norm_statistics_hand_checked() {
    // Norms 5, 13, 2 (3-4-5, 5-12-13, 0-0-2).
    let errors = [
        Errors { x: 3.0, y: 4.0, z: 0.0, psi: 0.0, s: 0.0 },
        Errors { x: 0.0, y: -5.0, z: 12.0, psi: 0.0, s: 0.0 },
        Errors { x: 0.0, y: 0.0, z: -2.0, psi: 0.0, s: 0.0 },
    ];
    let n = sink_of(&errors).summary().unwrap().position_norm;
    assert_eq!(n.sse, 25.0 + 169.0 + 4.0);
    assert!(close(n.rmse, (198.0f64 / 3.0).sqrt()));
    assert!(close(n.mean, 20.0 / 3.0));
    assert_eq!(n.median, 5.0);
    assert_eq!((n.min, n.max), (2.0, 13.0));
    let m = 20.0 / 3.0;
    let var: f64 = [5.0f64, 13.0, 2.0].iter().map(|v| (v - m) * (v - m)).sum::<f64>() / 3.0;
    assert!(close(n.std, var.sqrt()));
}

#[test]
fn one_sample_and_constant_input_are_finite() {
    let one = sink_of(&common::errors_from(&[0.7])).summary().unwrap();
    assert_eq!((one.x.mean, one.x.std, one.x.median, one.x.p95_abs), (0.7, 0.0, 0.7, 0.7));
    let constant = sink_of(&common::errors_from(&[0.25; 1000])).summary().unwrap();
    for (name, v) in constant.entries() {
        assert!(v.is_finite(), "{name} = {v}");
    }
    assert_eq!(constant.x.std, 0.0);
    assert_eq!(constant.x.p95_abs, 0.25);
}

#[test]
fn empty_input_is_an_error_not_nan() {
    let empty = StatsSink::new(Window::all());
    let err = empty.summary().unwrap_err();
    assert!(matches!(err, AnalysisError::NoSamples { seen: 0, .. }), "{err}");
    assert!(err.to_string().contains("no samples"));
    assert!(empty.report(&RunInfo::default()).is_err());
}

#[test]
fn non_finite_errors_are_excluded_and_counted() {
    let mut s = StatsSink::new(Window::all());
    s.push_errors(0.0, &Errors { x: 1.0, y: 1.0, z: 1.0, psi: 0.0, s: 0.0 });
    s.push_errors(0.1, &Errors { x: f64::NAN, y: 1.0, z: 1.0, psi: 0.0, s: 0.0 });
    s.push_errors(0.2, &Errors { x: 3.0, y: 1.0, z: 1.0, psi: f64::INFINITY, s: 0.0 });
    s.push_errors(f64::NAN, &Errors::default());
    s.push_errors(0.3, &Errors { x: 3.0, y: 1.0, z: 1.0, psi: 0.0, s: 0.0 });
    let c = s.counts();
    assert_eq!((c.seen, c.used, c.non_finite), (5, 2, 3));
    let st = s.summary().unwrap();
    assert_eq!(st.x.mean, 2.0);
    assert!((s.duration_s() - 0.3).abs() < 1e-15);

    let mut all_bad = StatsSink::new(Window::all());
    all_bad.push_errors(0.0, &Errors { x: f64::NAN, ..Default::default() });
    assert!(matches!(all_bad.summary(), Err(AnalysisError::NoSamples { non_finite: 1, .. })));
}

#[test]
fn window_keeps_only_its_segment() {
    let errors = common::errors_from(&(0..100).map(|i| i as f64).collect::<Vec<_>>());
    let frames = synthetic::frames(&errors, 10.0).unwrap(); // t = 0.0 … 9.9 s
    let mut s = StatsSink::new(Window::new(Some(2.0), Some(4.0)).unwrap());
    for f in &frames {
        assert!(s.push(f).unwrap().is_continue());
    }
    let c = s.counts();
    // t = 2.0 … 4.0 inclusive: x = 20 … 40 (21 samples).
    assert_eq!((c.used, c.outside_window), (21, 79));
    let st = s.summary().unwrap();
    assert_eq!(st.x.mean, 30.0);
    assert_eq!(st.x.median, 30.0);
    assert!((s.duration_s() - 2.0).abs() < 1e-12);
    let report = s.report(&RunInfo::default()).unwrap();
    assert_eq!(report.window, Some(Window { from_s: Some(2.0), to_s: Some(4.0) }));

    let mut empty = StatsSink::new(Window::new(Some(50.0), None).unwrap());
    frames.iter().for_each(|f| assert!(empty.push(f).unwrap().is_continue()));
    assert!(matches!(empty.summary(), Err(AnalysisError::NoSamples { outside_window: 100, .. })));
    assert!(Window::new(Some(5.0), Some(1.0)).is_err());
    assert!(Window::new(Some(f64::NAN), None).is_err());
}

#[test]
fn skips_are_counted_as_dropped_or_flagged() {
    let mut s = sink_of(&common::errors_from(&[1.0, 2.0]));
    for reason in [SkipReason::NoBracketingB, SkipReason::NonFinitePoseA, SkipReason::SpanAtCableLength, SkipReason::NonFinitePoseB] {
        assert!(s.skipped(&Skip { stamp_ns: 5, reason }).unwrap().is_continue());
    }
    let r = s.report(&RunInfo { estimator: "general".into(), ..Default::default() }).unwrap();
    // NonFinitePoseB loses no sample of A; the span skip is flagged, not dropped.
    assert_eq!((r.samples, r.dropped, r.flagged), (2, 2, 1));
    assert_eq!(r.skipped.get("non_finite_pose_b"), Some(&1));
    assert_eq!(r.skipped.len(), 4);
}

fn example_report() -> StatsReport {
    let errors = synthetic::flight_errors(5000, 7);
    let frames = synthetic::frames(&errors, 120.0).unwrap();
    let mut s = StatsSink::new(Window::all());
    frames.iter().for_each(|f| assert!(s.push(f).unwrap().is_continue()));
    assert!(s.skipped(&Skip { stamp_ns: 1, reason: SkipReason::NoBracketingB }).unwrap().is_continue());
    let run = RunInfo { title: "t".into(), estimator: "general".into(), params: vec![("cable length".into(), "1 m".into())] };
    s.report(&run).unwrap()
}

#[test]
fn json_has_the_issue_keys_in_order() {
    let r = example_report();
    let text = r.to_json();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let obj = v.as_object().unwrap();
    for k in ["samples", "dropped", "duration_s", "estimator", "errors"] {
        assert!(obj.contains_key(k), "missing {k}");
    }
    assert_eq!(v["samples"], 5000);
    assert_eq!(v["dropped"], 1);
    assert_eq!(v["estimator"], "general");
    let pos = |k: &str| text.find(&format!("\"{k}\"")).unwrap();
    assert!(pos("samples") < pos("dropped") && pos("dropped") < pos("duration_s") && pos("duration_s") < pos("estimator") && pos("estimator") < pos("errors"));
    let errors = v["errors"].as_object().unwrap();
    let keys: Vec<&str> = errors.keys().map(String::as_str).collect();
    assert_eq!(keys.len(), 6);
    for axis in ["x", "y", "z", "psi", "s"] {
        let a = errors[axis].as_object().unwrap();
        let mut ks: Vec<&str> = a.keys().map(String::as_str).collect();
        ks.sort();
        assert_eq!(ks, ["max_abs", "mean", "mean_abs", "median", "p95_abs", "rmse", "std"], "{axis}");
        assert!(a.values().all(|x| x.is_f64()));
    }
    let mut nk: Vec<&str> = errors["position_norm"].as_object().unwrap().keys().map(String::as_str).collect();
    nk.sort();
    assert_eq!(nk, ["max", "mean", "median", "min", "rmse", "sse", "std"]);
    assert_eq!(v["params"]["cable length"], "1 m");
}

/// What the replay says of its source: how the log was read in time and
/// the stamps of each stream, in the JSON and the caption; absent, the JSON
/// is as before.
#[test]
fn json_and_caption_say_how_the_source_was_read() {
    let plain = example_report();
    let text = plain.to_json();
    assert!(!text.contains("time_order") && !text.contains("\"stamps\""), "{text}");
    let stamps = vec![replay::StreamStamps { stream: "pose_a", topic: "/cf1/pose".into(), used: replay::StampKind::Log, probed: 8, stuck: 8, log_advances: 7 }];
    let order = replay::TimeOrder { time_ordered: None, method: replay::OrderMethod::Window, late_messages: 12, ..Default::default() };
    let summary = replay::RunSummary { stamps, time_order: Some(order), ..Default::default() };
    let r = example_report().with_source(&summary);
    let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    assert_eq!(v["time_order"], serde_json::json!({"time_ordered": null, "method": "window", "late_messages": 12}));
    assert_eq!(v["stamps"], serde_json::json!({"pose_a": "log"}));
    // Every other key as before.
    let before: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut after = v.clone();
    let obj = after.as_object_mut().unwrap();
    obj.remove("time_order");
    obj.remove("stamps");
    assert_eq!(after, before);
    let caption = render_tables(&r, TableStyle::Terminal, TableDetail::Paper);
    assert!(caption.lines().next().unwrap().ends_with("; 12 messages out of time order (read by window); log times for pose_a"), "{caption}");
}

#[test]
fn json_round_trips_through_a_file() {
    let r = example_report();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stats.json");
    r.write(&path).unwrap();
    let back = StatsReport::read(&path).unwrap();
    assert_eq!(back, r);
    // The issue's minimal form (no added keys) parses too.
    let minimal = serde_json::json!({"samples": 3, "dropped": 0, "duration_s": 1.0, "estimator": "paper", "errors": r.errors});
    let m = StatsReport::from_json(&minimal.to_string(), "inline".as_ref()).unwrap();
    assert_eq!((m.samples, m.flagged, m.errors), (3, 0, r.errors));
    let bad = StatsReport::from_json("{\"samples\": 1}", "bad.json".as_ref()).unwrap_err();
    assert!(bad.to_string().starts_with("bad.json: "), "{bad}");
    assert!(StatsReport::read("/nonexistent/x.json".as_ref()).unwrap_err().to_string().contains("/nonexistent/x.json"));
}

#[test]
fn baseline_comparison_flags_worse_and_passes_equal() {
    let base = example_report();
    let same = compare(&base, &base.clone(), Tolerance::default());
    assert!(same.passed(), "{}", same.describe());
    assert_eq!(same.changes.len(), 42);

    let mut worse = base.clone();
    worse.errors.z.rmse *= 1.01;
    let strict = compare(&base, &worse, Tolerance { absolute: 0.0, relative: 0.005 });
    let names: Vec<&str> = strict.regressions().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["z.rmse"]);
    assert!(strict.describe().starts_with("z.rmse: "), "{}", strict.describe());
    assert!(compare(&base, &worse, Tolerance { absolute: 0.0, relative: 0.02 }).passed());
    assert!(compare(&base, &worse, Tolerance { absolute: 1.0, relative: 0.0 }).passed());

    // Better never fails; for the signed mean only the magnitude counts.
    let mut better = base.clone();
    better.errors.x.max_abs *= 0.5;
    better.errors.y.mean = -base.errors.y.mean;
    assert!(compare(&base, &better, Tolerance { absolute: 0.0, relative: 0.0 }).passed());
    let mut bias = base.clone();
    bias.errors.y.mean = base.errors.y.mean * 1.5;
    let c = compare(&base, &bias, Tolerance { absolute: 0.0, relative: 0.1 });
    assert_eq!(c.regressions().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["y.mean"]);
}

#[test]
fn tables_in_the_papers_form_with_units() {
    let r = example_report();
    let term = render_tables(&r, TableStyle::Terminal, TableDetail::Paper);
    for needle in ["x [m]", "y [m]", "z [m]", "ψ [rad]", "s [m]", "μ", "σ", "5000 samples"] {
        assert!(term.contains(needle), "missing {needle}:\n{term}");
    }
    assert!(term.contains(&terminal::format_value(r.errors.z.mean)));
    assert!(term.contains(&terminal::format_value(r.errors.psi.std)));
    assert!(!term.contains("RMSE"));

    let md = render_tables(&r, TableStyle::Markdown, TableDetail::Full);
    let lines: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    // Axis table: header, rule, 7 rows; norm table: header, rule, 1 row.
    assert_eq!(lines.len(), 9 + 3, "{md}");
    assert!(lines[1].chars().all(|c| matches!(c, '|' | '-' | ':' | ' ')), "{}", lines[1]);
    assert!(lines[0].contains("ψ [rad]") && md.contains("RMSE") && md.contains("sse [m²]"));
    // A `|` inside a cell is escaped, so every row has the same 7 cell separators.
    assert!(md.contains("| mean \\|e\\| "), "{md}");
    let unescaped_pipes = |l: &str| l.replace("\\|", "").matches('|').count();
    assert!(lines[..9].iter().all(|l| unescaped_pipes(l) == 7), "{md}");
    assert_eq!(terminal::format_value(0.023), "0.02300");
    assert_eq!(terminal::format_value(-1.5e-5), "-1.500e-5");
    assert_eq!(terminal::format_value(0.0), "0");
}

#[test]
fn overflowing_errors_give_an_error_not_infinity() {
    // Finite errors whose squares overflow: σ and RMSE would be ∞ (JSON null).
    let err = sink_of(&common::errors_from(&[1e200, -2e200])).summary().unwrap_err();
    match err {
        AnalysisError::NonFiniteStatistic { ref name, value } => {
            assert_eq!(name, "x.std");
            assert!(value.is_infinite());
        }
        other => panic!("expected NonFiniteStatistic, got {other}"),
    }
}

/// Frames with errors x = `xs` (m) whose covariance is diagonal with σ per
/// axis `sigmas[i]` (m), the noise given as 1 mm and σ_ℓ 5 mm.
fn frames_with_sigma(xs: &[f64], sigmas: &[[f64; 3]]) -> Vec<replay::Frame> {
    let mut frames = synthetic::frames(&common::errors_from(xs), 120.0).unwrap();
    for (f, s) in frames.iter_mut().zip(sigmas) {
        f.uncertainty = replay::LowestPointUncertainty {
            mocap_sigma: Some([catenary::Vec3::repeat(1e-3); 2]),
            mocap_sigma_measured: false,
            cable_length_sigma_m: 5e-3,
            covariance: Some(nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(s[0] * s[0], s[1] * s[1], s[2] * s[2]))),
        };
    }
    frames
}

#[test]
fn uncertainty_statistics_hand_checked() {
    // σ_x = 1, 2, 3, 4 mm: median 2.5 mm, p95 at h = 2.85 → 3.85 mm; mean σ² =
    // 7.5 mm². The errors x = 3, 1, 4, 2 mm have variance 1.25 mm²: share 6.
    // σ_z = 5, 9, 11, 20 mm: two frames above the 1 cm threshold.
    let sigmas = [[1e-3, 2e-3, 5e-3], [2e-3, 4e-3, 9e-3], [3e-3, 6e-3, 11e-3], [4e-3, 8e-3, 20e-3]];
    let mut s = StatsSink::new(Window::all());
    for f in frames_with_sigma(&[3e-3, 1e-3, 4e-3, 2e-3], &sigmas) {
        assert!(s.push(&f).unwrap().is_continue());
    }
    let r = s.report(&RunInfo { estimator: "general".into(), ..Default::default() }).unwrap();
    let u = r.uncertainty.as_ref().unwrap();
    let x = u.x.unwrap();
    assert!(close(x.median_std, 2.5e-3) && close(x.p95_std, 3.85e-3), "{x:?}");
    assert!((x.explained_var_share.unwrap() - 6.0).abs() < 1e-9, "{x:?}");
    // y = −2x errors and 2σ: the same share.
    assert!((u.y.unwrap().explained_var_share.unwrap() - 6.0).abs() < 1e-9);
    assert_eq!((u.flagged, u.samples, u.no_noise_estimate, u.jacobian_undefined), (2, 4, 0, 0));
    assert_eq!((u.mocap_sigma_m, u.mocap_sigma_source.as_str(), u.cable_length_sigma_m), (Some(1e-3), "given", 5e-3));
    assert_eq!(u.mocap_sigma_a_m, Some([1e-3; 3]));
    // A higher threshold flags fewer; a bad one is refused.
    let mut strict = StatsSink::new(Window::all()).with_trust_threshold(0.015).unwrap();
    frames_with_sigma(&[3e-3, 1e-3, 4e-3, 2e-3], &sigmas).iter().for_each(|f| assert!(strict.push(f).unwrap().is_continue()));
    assert_eq!(strict.uncertainty(&strict.summary().unwrap()).unwrap().flagged, 1);
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(StatsSink::new(Window::all()).with_trust_threshold(bad), Err(AnalysisError::BadTrustThreshold { .. })));
    }
    // The JSON carries it under the issue's keys.
    let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    for k in ["mocap_sigma_m", "cable_length_sigma_m", "x", "y", "z", "flagged"] {
        assert!(v["uncertainty"].get(k).is_some(), "uncertainty.{k} missing");
    }
    for k in ["median_std", "p95_std", "explained_var_share"] {
        assert!(v["uncertainty"]["z"][k].is_f64(), "uncertainty.z.{k}");
    }
    assert_eq!(StatsReport::from_json(&r.to_json(), "r.json".as_ref()).unwrap(), r);
}

#[test]
fn samples_without_a_covariance_are_counted_never_nan() {
    let mut frames = frames_with_sigma(&[1e-3, 2e-3, 3e-3], &[[1e-3; 3]; 3]);
    frames[1].uncertainty.covariance = None; // noise known, Jacobian undefined
    frames[2].uncertainty = replay::LowestPointUncertainty { mocap_sigma_measured: true, ..Default::default() };
    let mut s = StatsSink::new(Window::all());
    frames.iter().for_each(|f| assert!(s.push(f).unwrap().is_continue()));
    let u = s.report(&RunInfo::default()).unwrap().uncertainty.unwrap();
    assert_eq!((u.samples, u.jacobian_undefined, u.no_noise_estimate), (1, 1, 1));
    assert_eq!(u.x.unwrap().median_std, 1e-3);
    // Constant errors: no variance to explain, so no share (null, not NaN or ∞).
    let mut flat = StatsSink::new(Window::all());
    frames_with_sigma(&[1e-3, 1e-3], &[[1e-3; 3]; 2]).iter().for_each(|f| assert!(flat.push(f).unwrap().is_continue()));
    let u = flat.report(&RunInfo::default()).unwrap().uncertainty.unwrap();
    assert_eq!(u.x.unwrap().explained_var_share, None);
    // No frame with a covariance at all (the noise still being measured):
    // the axes are null, the counts say why.
    let mut none = StatsSink::new(Window::all());
    let mut frames = synthetic::frames(&common::errors_from(&[1.0, 2.0]), 120.0).unwrap();
    frames.iter_mut().for_each(|f| f.uncertainty.mocap_sigma_measured = true);
    frames.iter().for_each(|f| assert!(none.push(f).unwrap().is_continue()));
    let r = none.report(&RunInfo::default()).unwrap();
    let u = r.uncertainty.as_ref().unwrap();
    assert_eq!((u.x, u.samples, u.no_noise_estimate, u.mocap_sigma_m), (None, 0, 2, None));
    assert!(!r.to_json().contains("NaN") && terminal::uncertainty_table(&r, TableStyle::Terminal).is_none());
    // Frames the replay step did not make carry none: no `uncertainty` key.
    assert!(example_report().uncertainty.is_none() && !example_report().to_json().contains("uncertainty"));
}

#[test]
fn estimate_errors_are_true_minus_estimated_where_the_truth_is() {
    let mut frames = synthetic::frames(&common::errors_from(&[0.0, 0.0, 0.0, 0.0]), 120.0).unwrap();
    // True − estimated x = 3, 1, 4 mm on three frames; the fourth has no truth.
    for (f, dx) in frames.iter_mut().zip([3e-3, 1e-3, 4e-3]) {
        let lowest = f.estimate.lowest_point + catenary::Vec3::new(dx, -dx, 0.0);
        f.sample.truth = Some(Box::new(replay::Truth { lowest_point: Some(lowest), ..Default::default() }));
    }
    let mut s = StatsSink::new(Window::all());
    frames.iter().for_each(|f| assert!(s.push(f).unwrap().is_continue()));
    let r = s.report(&RunInfo::default()).unwrap();
    let e = r.estimate_errors.unwrap();
    assert_eq!(e.samples, 3);
    assert!(close(e.x.mean, 8e-3 / 3.0) && close(e.y.mean, -8e-3 / 3.0) && e.z.max_abs < 1e-15, "{e:?}");
    assert!(close(e.x.median, 3e-3) && close(e.x.max_abs, 4e-3), "{e:?}");
    assert!(close(e.position_norm.max, 4e-3 * 2f64.sqrt()));
    // Without truth there is no `estimate_errors` key at all.
    assert!(!example_report().to_json().contains("estimate_errors"));
}

#[test]
fn baseline_comparison_covers_the_predicted_sigma_and_shows_the_budget() {
    let sigmas = [[1e-3, 2e-3, 5e-3], [2e-3, 4e-3, 9e-3], [3e-3, 6e-3, 11e-3], [4e-3, 8e-3, 20e-3]];
    let mut s = StatsSink::new(Window::all());
    frames_with_sigma(&[3e-3, 1e-3, 4e-3, 2e-3], &sigmas).iter().for_each(|f| assert!(s.push(f).unwrap().is_continue()));
    let base = s.report(&RunInfo::default()).unwrap();
    let same = compare(&base, &base, Tolerance::default());
    assert!(same.passed());
    // 42 error statistics, median and p95 of σ per axis, the flagged count.
    assert_eq!(same.changes.len(), 42 + 6 + 1);
    assert!(same.describe().contains("error budget") && same.describe().contains("x 600.0 % -> 600.0 %"), "{}", same.describe());
    let mut worse = base.clone();
    worse.uncertainty.as_mut().unwrap().z.as_mut().unwrap().p95_std *= 1.5;
    worse.uncertainty.as_mut().unwrap().flagged += 1;
    let c = compare(&base, &worse, Tolerance::default());
    assert_eq!(c.regressions().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["uncertainty.z.p95_std", "uncertainty.flagged"]);
    // A baseline from before the uncertainty compares the errors alone.
    let old = StatsReport { uncertainty: None, ..base.clone() };
    assert_eq!(compare(&old, &base, Tolerance::default()).changes.len(), 42);
}
