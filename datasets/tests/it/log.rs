//! Recorded simulations: bit-identical logs for the same seed, and a log
//! that reads back (through `record`'s reader) with the stamps, topics and
//! metadata a live flight has.

use std::collections::BTreeMap;

use datasets::{LogOptions, Scenario, SimConfig, simulate_to_log};
use record::{FlightReader, Message, Stream};

fn record(seed: u64, path: &std::path::Path) -> datasets::SimSummary {
    let scenario = Scenario::builtin("flower").unwrap();
    let mut config = SimConfig::for_scenario(&scenario);
    config.seed = seed;
    simulate_to_log(scenario, config, path, LogOptions::new(4.0), |_| {}).unwrap()
}

#[test]
fn same_seed_gives_a_bit_identical_log() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"), dir.path().join("c.mcap"));
    let sa = record(42, &a);
    record(42, &b);
    record(43, &c);
    let (ba, bb, bc) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), std::fs::read(&c).unwrap());
    println!("flower 4 s: {} bytes, {} messages", ba.len(), sa.record.written);
    assert!(ba.len() > 10_000);
    assert_eq!(sa.record.dropped, 0);
    assert!(ba == bb, "same seed, different bytes");
    assert!(ba != bc, "different seeds, same bytes");
}

#[test]
fn the_log_reads_back_with_stamps_topics_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");
    let summary = record(5, &path);
    let reader = FlightReader::open(&path).unwrap();
    let mut counts: BTreeMap<Stream, u64> = BTreeMap::new();
    let mut pose_stamps = Vec::new();
    let mut reader = reader;
    let mut last_log_time = 0;
    for entry in reader.by_ref() {
        let stream = entry.stream.expect("every topic is a catbench stream");
        *counts.entry(stream).or_default() += 1;
        assert!(entry.log_time_ns >= last_log_time, "log times in order");
        last_log_time = entry.log_time_ns;
        let stamp = entry.message.stamp_ns().unwrap();
        // Logged when the controller got the sample: 8 ms of latency.
        assert_eq!(entry.log_time_ns as i64 - stamp, 8_000_000, "{stream:?}");
        if let (Stream::PoseA, Message::Pose(p)) = (stream, &entry.message) {
            pose_stamps.push(p.header.stamp_ns);
            assert_eq!(p.header.frame_id, "world");
        }
    }
    assert!(reader.damage().is_clean(), "{:?}", reader.damage());
    let ticks = summary.counters.ticks;
    for s in Stream::ALL {
        // No load, so nothing hangs on a hook.
        let want = if s == Stream::SimHook { 0 } else { ticks };
        assert_eq!(counts.get(&s).copied().unwrap_or(0), want, "{s:?}");
    }
    // Header stamps: the fixed epoch plus the mocap frame's time j/120 s.
    for w in pose_stamps.windows(2) {
        let frames = ((w[1] - w[0]) as f64 * 120e-9).round();
        assert!(frames >= 1.0 && ((w[1] - w[0]) as f64 - frames * 1e9 / 120.0).abs() <= 1.0, "{w:?}");
    }
    assert_eq!(pose_stamps[0], 1_700_000_000_000_000_000);
    let params = reader.params().unwrap();
    assert_eq!(params.cable_length, Some(2.0));
    assert_eq!(params.cable_mass, Some(0.0076));
    assert_eq!(params.quad_mass, Some(0.132));
    assert_eq!(params.scenario.as_deref(), Some("flower"));
    assert!(params.gains.is_some_and(|g| g.tension_compensation));
    assert_eq!(params.extra.get("seed").map(String::as_str), Some("5"));
    assert_eq!(params.extra.get("physics_hz").map(String::as_str), Some("500"));
    assert_eq!(params.extra.get("mocap_hz").map(String::as_str), Some("120"));
}

#[test]
fn a_loaded_flight_records_its_load_hook_and_loaded_cable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("transport.mcap");
    let scenario = Scenario::builtin("transport").unwrap();
    let config = SimConfig::for_scenario(&scenario);
    let times = datasets::load_times(&scenario, &config, 18.0).unwrap();
    simulate_to_log(scenario, config, &path, LogOptions::new(18.0), |_| {}).unwrap();
    let mut reader = FlightReader::open(&path).unwrap();
    let params = reader.params().unwrap();
    let extra = |k: &str| params.extra.get(k).cloned();
    assert_eq!(extra("load_mass").as_deref(), Some("0.03"));
    let hook_time: f64 = extra("hook_time").unwrap().parse().unwrap();
    assert_eq!(Some(hook_time), times.hooked_at);
    assert!(extra("release_time").is_none(), "not set down within 18 s");
    // /sim/hook from the hook time on, on the true loaded cable's curve and
    // at its lowest point (a sliding hook).
    let (mut hooks, mut first_hook, mut first_pose) = (0, None, None);
    let mut last_hook = None;
    for entry in reader.by_ref() {
        match (entry.stream, &entry.message) {
            (Some(Stream::PoseA), Message::Pose(p)) => {
                first_pose.get_or_insert(p.header.stamp_ns);
            }
            (Some(Stream::SimHook), Message::Point(p)) => {
                hooks += 1;
                first_hook.get_or_insert(p.header.stamp_ns);
                last_hook = Some((p.header.stamp_ns, catenary::Vec3::from(p.point)));
            }
            (Some(Stream::SimCable), Message::CatenaryState(c)) => {
                if let Some((stamp, hook)) = last_hook
                    && stamp == c.header.stamp_ns
                {
                    let low: catenary::Vec3 = c.lowest_point.into();
                    assert!((low - hook).norm() < 1e-12, "lowest point {low:?} hook {hook:?}");
                    let on_curve = c.curve.iter().any(|p| (catenary::Vec3::from(*p) - hook).norm() < 1e-12);
                    assert!(on_curve, "the hook is a point of the logged curve");
                }
            }
            _ => {}
        }
    }
    let first = (first_hook.unwrap() - first_pose.unwrap()) as f64 * 1e-9;
    println!("transport: hook_time {hook_time} s, first /sim/hook {first} s, {hooks} hook messages");
    // The first message is on the first mocap frame at or after the hook (physics steps are 2 ms).
    assert!(first >= hook_time - 0.002 && first - hook_time < 1.0 / 120.0 + 0.01, "{first} vs {hook_time}");
    assert!(hooks > 120);
}
