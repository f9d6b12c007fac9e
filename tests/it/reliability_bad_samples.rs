//! Promise 5 of docs/RELIABILITY.md: bad samples — NaN and infinite poses,
//! out-of-order, duplicated and jumping stamps, a span at or beyond the
//! cable length — are counted, reported by `catbench info` and in the
//! replay's JSON, and kept out of the statistics; nothing crashes. The log
//! is written with `record::Recorder` (a hover at a 0.8 m span, 2 m cable)
//! with each kind of bad sample injected at a known place.

use crate::reliability;

use std::process::Command;

use record::{Params, Recorder, RecorderOptions, msg, topics};

const RATE_HZ: f64 = 120.0;
const N: usize = 480;
const T0_NS: i64 = 1_000_000_000;

fn pose(stamp_ns: i64, x: f64, y: f64, z: f64) -> msg::PoseStamped {
    let mut p = msg::PoseStamped { header: msg::Header::new(stamp_ns, topics::WORLD_FRAME), ..Default::default() };
    p.pose.position = msg::Point { x, y, z };
    p.pose.orientation.w = 1.0;
    p
}

/// Where each kind of bad sample is injected, and how many.
struct Injected {
    non_finite_a: u64,
    non_finite_b: u64,
    out_of_order_a: u64,
    duplicate_a: u64,
    jump_a: u64,
    span_b: u64,
}

fn write_log(path: &std::path::Path) -> Injected {
    let mut params = Params::new();
    params.cable_length = Some(2.0);
    params.cable_mass = Some(0.056);
    params.quad_mass = Some(0.3);
    let rec = Recorder::create(path, &params, RecorderOptions::default()).expect("create");
    let period = (1e9 / RATE_HZ) as i64;
    let mut inj = Injected { non_finite_a: 0, non_finite_b: 0, out_of_order_a: 0, duplicate_a: 0, jump_a: 0, span_b: 0 };
    for k in 0..N {
        let t = T0_NS + k as i64 * period;
        let (mut a, mut b) = (pose(t, 0.0, -0.4, 1.0), pose(t, 0.0, 0.4, 1.0));
        match k {
            50 => {
                a.pose.position.x = f64::NAN;
                inj.non_finite_a += 1;
            }
            60 => {
                b.pose.position.z = f64::INFINITY;
                inj.non_finite_b += 1;
            }
            100 => {
                a.header.stamp_ns = t - 3 * period; // earlier than the one before
                inj.out_of_order_a += 1;
            }
            150 => {
                a.header.stamp_ns = t - period; // equal to the one before
                inj.duplicate_a += 1;
            }
            200 => {
                a.header.stamp_ns = t + 30_000_000_000; // a lone stamp 30 s ahead
                inj.jump_a += 1;
            }
            300..=311 => {
                b.pose.position.y = 2.2; // span 2.6 m ≥ the 2 m cable
                inj.span_b += 1;
            }
            _ => {}
        }
        let log_time = t as u64;
        rec.log_pose_a(&a, log_time).expect("log A");
        rec.log_pose_b(&b, log_time).expect("log B");
    }
    let stats = rec.finish().expect("finish");
    assert_eq!(stats.written, 2 * N as u64);
    inj
}

/// The number after `label` in `line` (`… 1 non-finite; …`).
fn count_before(line: &str, label: &str) -> u64 {
    let i = line.find(label).unwrap_or_else(|| panic!("no {label:?} in {line:?}"));
    line[..i].trim_end().rsplit([' ', '(', ';', ',']).next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no count before {label:?} in {line:?}"))
}

fn all_numbers_finite(v: &serde_json::Value, path: &str, bad: &mut Vec<String>) {
    match v {
        serde_json::Value::Null => bad.push(format!("{path} is null (a NaN?)")),
        serde_json::Value::Number(n) if !n.as_f64().is_some_and(f64::is_finite) => bad.push(format!("{path} = {n}")),
        serde_json::Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| all_numbers_finite(x, &format!("{path}[{i}]"), bad)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| all_numbers_finite(x, &format!("{path}.{k}"), bad)),
        _ => {}
    }
}

#[test]
fn bad_samples_are_counted_reported_and_kept_out_of_the_statistics() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("bad.mcap");
    let inj = write_log(&log);

    // info: counts per stream.
    let out = reliability::run_ok(&["info", log.to_str().expect("utf-8")]);
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}");
    let line = |which: &str| {
        text.lines().find(|l| l.trim_start().starts_with(&format!("{which}: "))).unwrap_or_else(|| panic!("no mocap line for {which}")).to_string()
    };
    let (a, b) = (line("A"), line("B"));
    assert_eq!(count_before(&a, "non-finite"), inj.non_finite_a, "{a}");
    assert_eq!(count_before(&b, "non-finite"), inj.non_finite_b, "{b}");
    assert!(count_before(&a, "out of order") >= inj.out_of_order_a, "{a}");
    assert!(count_before(&a, "duplicated") >= inj.duplicate_a, "{a}");

    // replay: JSON with the skips per reason and finite statistics.
    let json = dir.path().join("stats.json");
    let out = Command::new(reliability::bin()).args(["replay", "--reference", "hover"]).arg(&log).arg("--json").arg(&json).output().expect("replay");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "replay failed: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).expect("json")).expect("parse json");
    println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    let skips = find_key(&v, "skipped").or_else(|| find_key(&v, "skips")).unwrap_or_else(|| panic!("no skip counts in the replay JSON"));
    let get = |name: &str| skips.get(name).and_then(serde_json::Value::as_u64).unwrap_or(0);
    assert_eq!(get("non_finite_pose_a"), inj.non_finite_a, "{skips}");
    assert_eq!(get("non_finite_pose_b"), inj.non_finite_b, "{skips}");
    assert_eq!(get("out_of_order_a"), inj.out_of_order_a, "{skips}");
    assert_eq!(get("duplicate_a"), inj.duplicate_a, "{skips}");
    assert_eq!(get("stamp_jump_a"), inj.jump_a, "{skips}");
    assert!(get("span_at_cable_length") >= inj.span_b, "{skips}");
    let mut bad = Vec::new();
    all_numbers_finite(&v, "$", &mut bad);
    assert!(bad.is_empty(), "non-finite values in the replay JSON: {bad:?}");
    // Every bad A sample is dropped, every taut one flagged, the rest used.
    let num = |k: &str| v.get(k).and_then(serde_json::Value::as_u64).unwrap_or_else(|| panic!("no {k} in the replay JSON"));
    let dropped_a = inj.non_finite_a + inj.out_of_order_a + inj.duplicate_a + inj.jump_a;
    assert_eq!(num("dropped"), dropped_a);
    assert_eq!(num("flagged"), inj.span_b);
    assert_eq!(num("samples"), N as u64 - dropped_a - inj.span_b, "good samples were lost or bad ones used");
    // All good samples have the same geometry, so if no bad one reached the
    // statistics each axis has one error value: std 0, max = mean.
    let errors = v.get("errors").and_then(serde_json::Value::as_object).expect("errors");
    for (axis, st) in errors {
        let f = |k: &str| st.get(k).and_then(serde_json::Value::as_f64);
        if let Some(std) = f("std") {
            assert!(std.abs() < 1e-9, "{axis}: std {std}: a bad sample reached the statistics");
        }
        if let (Some(max), Some(mean)) = (f("max_abs").or(f("max")), f("mean_abs").or(f("mean"))) {
            assert!((max - mean).abs() < 1e-9, "{axis}: max {max} ≠ mean {mean}");
        }
    }
}

/// The first value under `key` anywhere in `v`.
fn find_key<'a>(v: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
    match v {
        serde_json::Value::Object(o) => o.get(key).or_else(|| o.values().find_map(|x| find_key(x, key))),
        serde_json::Value::Array(a) => a.iter().find_map(|x| find_key(x, key)),
        _ => None,
    }
}
