//! The Rerun sink end to end: a synthetic flight written to .rrd is accepted
//! by `rerun rrd verify` and read back by the real Python SDK with every
//! entity, the right number of cable frames (thinned) and time-series rows
//! (full rate), and the values that were pushed; Ctrl-C and a dropped sink
//! still leave a complete file.
#![cfg(feature = "rerun")]

use crate::rerun_support;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use replay::Sink;
use replay::rerun::{Outputs, RerunError, RerunSink, SceneOptions};
use rerun_support as support;
use serde_json::Value;

const RATE_HZ: f64 = 120.0;

fn rrd_outputs(path: &std::path::Path) -> Outputs {
    Outputs { rrd: Some(path.to_owned()), ..Outputs::default() }
}

fn entity<'a>(summary: &'a Value, path: &str) -> &'a Value {
    summary["entities"]
        .get(path)
        .unwrap_or_else(|| panic!("entity {path} missing; have {:?}", summary["entities"].as_object().map(|o| o.keys().collect::<Vec<_>>())))
}

fn approx(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn a_flight_to_rrd_is_verified_and_read_back_with_every_entity() {
    let frames = support::flight(1200, RATE_HZ, true);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.rrd");
    let opts = SceneOptions { series_batch_rows: 500, recording_name: Some("synthetic".into()), ..SceneOptions::default() };
    let mut sink = RerunSink::open(&rrd_outputs(&path), opts).unwrap();
    for frame in &frames {
        assert!(sink.push(frame).unwrap().is_continue());
    }
    sink.finish(&replay::RunSummary::default()).unwrap();
    let stats = sink.stats();
    // 120 Hz thinned to 30 Hz: every 4th frame, from the first.
    assert_eq!(stats.scene_frames, 1200 / 4);
    assert_eq!(stats.series_rows, 1200);
    assert_eq!(stats.series_batches, 3);

    let Some(python) = support::python() else { return };
    support::rrd_verify(&python, &path).expect("rerun rrd verify accepts the file");
    let summary = support::summarize_thinned(&python, &path, 30.0);
    assert_eq!(summary["blueprints"], 1, "the default blueprint is in the file");
    // The layout: the 3-D view, per axis desired-vs-estimated and error plots, the legend.
    assert_eq!(summary["blueprint_views"], serde_json::json!({"3D": 1, "TimeSeries": 10, "TextDocument": 1}));
    for origin in summary["blueprint_origins"].as_array().unwrap() {
        let origin = origin.as_str().unwrap();
        let shows_data = summary["entities"].as_object().unwrap().keys().any(|e| e == origin || e.starts_with(&format!("{origin}/")));
        assert!(shows_data, "view origin {origin} has no data under it");
    }
    assert_eq!(summary["blueprint_origins"].as_array().unwrap().len(), 12);
    assert_eq!(summary["expected_scene_frames"], 300, "the Python count of 30 Hz slots");
    assert_eq!(summary["recordings"][0]["application_id"], "catbench");

    let truth_entities = ["/world/lowest_point/true", "/world/trails/lowest_point_true", "/world/cable/true"];
    for path in support::SCENE_ENTITIES.iter().chain(&truth_entities) {
        entity(&summary, path);
    }
    let cable = entity(&summary, "/world/cable/estimated");
    assert_eq!(cable["rows"], 300, "one cable per drawn frame");
    assert_eq!(cable["strip_points"], 300 * 32);
    // The drawn cable passes through the drawn lowest point: read back from
    // the file, row by row, the point is one of the strip's 32, its lowest.
    let through = &summary["cable_through_lowest"];
    assert_eq!((&through["rows"], &through["containing"]), (&Value::from(300), &Value::from(300)), "{through}");
    assert_eq!((through["max_distance_m"].as_f64(), through["max_below_m"].as_f64()), (Some(0.0), Some(0.0)), "{through}");
    let true_cable = entity(&summary, "/world/cable/true");
    assert_eq!(true_cable["rows"], 300, "a true cable per drawn frame of a flight with truth");
    assert_eq!(true_cable["strip_points"], 300 * 32);
    assert_eq!(stats.true_cable_frames, 300);
    // The drawn cables are the estimator's curves (f32 in the file); in this
    // flight the true positions are the measured ones, so the true cable is the same curve.
    let drawn_sum: f64 = frames.iter().step_by(4).flat_map(|f| f.estimate.shape.sample(32)).map(|p| p.x + p.y + p.z).sum();
    for c in [cable, true_cable] {
        let got = c["strip_coord_sum"].as_f64().unwrap();
        assert!(approx(got, drawn_sum, 1e-5), "cable coordinates sum {got} vs {drawn_sum}");
    }
    assert_eq!(cable["timelines"], serde_json::json!(["flight_time", "sample"]), "only our timelines");
    assert_eq!(cable["sample_max"], 1196);
    assert!(approx(cable["flight_time_max_s"].as_f64().unwrap(), 1196.0 / RATE_HZ, 1e-9));
    assert_eq!(entity(&summary, "/world/quad_a")["rows"], 300);
    assert!(entity(&summary, "/world/quad_a")["components"].as_array().unwrap().iter().any(|c| c == "Transform3D:quaternion"));
    assert_eq!(
        entity(&summary, "/world/forces/cable")["components"].as_array().unwrap().iter().filter(|c| c.as_str().unwrap().starts_with("Arrows3D:")).count(),
        5
    );
    assert!(entity(&summary, "/world")["components"].as_array().unwrap().iter().any(|c| c == "ViewCoordinates:xyz"));
    assert_eq!(entity(&summary, "/world/quad_a/body")["static_rows"], 1);
    // The covariance ellipsoid of every drawn frame: half sizes ×10 the σ
    // along the principal axes, whose sum is the trace of the matrix square root.
    let ellipsoid = entity(&summary, "/world/lowest_point/covariance");
    assert_eq!(ellipsoid["rows"], 300);
    let want: f64 = frames
        .iter()
        .step_by(4)
        .map(|f| 10.0 * nalgebra::SymmetricEigen::new(f.uncertainty.covariance.unwrap()).eigenvalues.map(|l| l.max(0.0).sqrt()).sum())
        .sum();
    let got = ellipsoid["half_size_sum"].as_f64().unwrap();
    assert!(approx(got, want, 1e-5), "ellipsoid half sizes sum {got} vs {want}");

    // Time series: every sample, in 3 batches of 500/500/200, with the values pushed.
    type Series = (&'static str, fn(&replay::Frame) -> f64);
    let series: [Series; 8] = [
        ("/series/x/estimated", |f| f.estimate.lowest_point.x),
        ("/series/z/desired", |f| f.desired.lowest_point.z),
        ("/series/psi/estimated", |f| f.estimate.yaw),
        ("/series/s/desired", |f| f.desired.half_span),
        ("/series/x/true", |f| f.sample.truth.as_ref().unwrap().lowest_point.unwrap().x),
        ("/series/s/true", |f| 0.5 * (f.sample.pose_b.position - f.sample.pose_a.position).xy().norm()),
        ("/errors/y", |f| f.errors.y),
        ("/errors/psi", |f| f.errors.psi),
    ];
    for (path, value) in series {
        let info = entity(&summary, path);
        assert_eq!(info["scalar_count"], 1200, "{path}");
        assert_eq!(info["chunks"].as_u64().unwrap(), 3 + 1, "{path}: 3 column batches and the static style");
        let expected: f64 = frames.iter().map(value).sum();
        let got = info["scalar_sum"].as_f64().unwrap();
        assert!(approx(got, expected, 1e-9), "{path}: sum {got} vs {expected}");
        assert_eq!(info["sample_min"], 0);
        assert_eq!(info["sample_max"], 1199);
    }
    assert!(entity(&summary, "/errors/x")["components"].as_array().unwrap().iter().any(|c| c == "SeriesLines:names"));
}

#[test]
fn the_scene_rate_sets_the_number_of_cable_frames() {
    let frames = support::flight(1200, RATE_HZ, false);
    // (rate Hz, drawn frames): 1 in 12, 1 in 4, every frame; a rate above the
    // sample rate cannot draw more frames than there are.
    for (rate_hz, expected) in [(10.0, 100), (30.0, 300), (120.0, 1200), (1000.0, 1200)] {
        let (rec, _storage) = rerun::RecordingStreamBuilder::new("catbench-test").memory().unwrap();
        let opts = SceneOptions { rate_hz, ..SceneOptions::default() };
        let mut sink = RerunSink::from_stream(rec, None, opts).unwrap();
        for frame in &frames {
            assert!(sink.push(frame).unwrap().is_continue());
        }
        sink.finish(&replay::RunSummary::default()).unwrap();
        assert_eq!(sink.stats().scene_frames, expected, "rate {rate_hz} Hz");
        assert_eq!(sink.stats().true_cable_frames, 0);
    }
    let bad = SceneOptions { rate_hz: 0.0, ..SceneOptions::default() };
    let dir = tempfile::tempdir().unwrap();
    assert!(matches!(RerunSink::open(&rrd_outputs(&dir.path().join("x.rrd")), bad), Err(RerunError::BadRate(_))));
}

#[test]
fn ctrl_c_closes_the_file_at_once_and_it_is_complete() {
    let frames = support::flight(600, RATE_HZ, false);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("interrupted.rrd");
    let flag = Arc::new(AtomicBool::new(false));
    let mut sink = RerunSink::open(&rrd_outputs(&path), SceneOptions::default()).unwrap().with_interrupt(flag.clone());
    for frame in &frames[..400] {
        assert!(sink.push(frame).unwrap().is_continue());
    }
    flag.store(true, Ordering::SeqCst);
    assert!(sink.push(&frames[400]).unwrap().is_break(), "the interrupt says stop after this frame, without failing");
    assert!(sink.push(&frames[401]).is_err(), "nothing is taken after the interrupt");

    // The sink is still alive: the file was finished by the interrupt itself.
    let Some(python) = support::python() else { return };
    support::rrd_verify(&python, &path).expect("an interrupted recording has its footer");
    let summary = support::summarize(&python, &path);
    // Frames 0 … 400: the last one, pushed after the interrupt, is in the file too.
    assert_eq!(entity(&summary, "/world/cable/estimated")["rows"], 101);
    assert_eq!(entity(&summary, "/series/x/estimated")["scalar_count"], 401);
    drop(sink);
}

#[test]
fn a_sink_dropped_without_finish_still_writes_a_complete_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.rrd");
    {
        let mut sink = RerunSink::open(&rrd_outputs(&path), SceneOptions::default()).unwrap();
        for frame in &support::flight(240, RATE_HZ, false) {
            assert!(sink.push(frame).unwrap().is_continue());
        }
        // An error elsewhere stops the run without finish(): the sink is dropped.
    }
    let Some(python) = support::python() else { return };
    support::rrd_verify(&python, &path).expect("a dropped sink writes its footer");
    let summary = support::summarize(&python, &path);
    assert_eq!(entity(&summary, "/world/cable/estimated")["rows"], 60);
    assert_eq!(entity(&summary, "/errors/s")["scalar_count"], 240);
}

#[test]
fn an_rrd_in_a_missing_folder_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/folder/out.rrd");
    let err = RerunSink::open(&rrd_outputs(&path), SceneOptions::default()).err().expect("cannot create the file");
    assert!(matches!(err, RerunError::File { .. }), "{err}");
    assert!(err.to_string().contains("out.rrd"), "{err}");
    assert!(matches!(RerunSink::open(&Outputs::default(), SceneOptions::default()), Err(RerunError::NoOutput)));
}

#[test]
fn a_hooked_load_is_drawn_as_a_box_at_the_hook_while_it_hangs() {
    // 1200 frames drawn at 30 Hz (300 rows); the load hangs on the second half.
    let mut frames = support::flight(1200, RATE_HZ, false);
    for (i, f) in frames.iter_mut().enumerate() {
        let hanging = i >= 600;
        let hook = f.estimate.lowest_point - catenary::Vec3::new(0.0, 0.0, 0.05);
        f.load = Some(replay::FrameLoad { mass_kg: if hanging { 0.03 } else { 0.0 }, hook_point: hanging.then_some(hook), ..Default::default() });
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("load.rrd");
    let mut sink = RerunSink::open(&rrd_outputs(&path), SceneOptions::default()).unwrap();
    for frame in &frames {
        assert!(sink.push(frame).unwrap().is_continue());
    }
    sink.finish(&replay::RunSummary::default()).unwrap();
    let Some(python) = support::python() else { return };
    support::rrd_verify(&python, &path).expect("rerun rrd verify accepts the file");
    let summary = support::summarize(&python, &path);
    let load = entity(&summary, "/world/load");
    assert_eq!(load["rows"], 300, "a row per drawn frame, empty while nothing hangs");
    // The box: a hanger, two rings of 5 points and 4 edges of 2, on 150 rows.
    assert_eq!(load["strip_points"], 150 * (2 + 5 + 5 + 4 * 2));
    // The estimated cable goes through the hook while the load hangs.
    assert_eq!(entity(&summary, "/world/cable/estimated")["rows"], 300);
}
