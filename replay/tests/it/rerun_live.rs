//! The live outputs: streaming to a real `rerun --save` receiver on loopback,
//! spawning a viewer (a stand-in that execs the same receiver), and failing
//! clearly when no viewer answers. No test waits for a time: each waits for
//! the receiver's file to hold the scene, or for a port, with a deadline.
#![cfg(feature = "rerun")]

use crate::rerun_support;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use replay::Sink;
use replay::rerun::{Outputs, RerunError, RerunSink, SceneOptions, SpawnViewer, find_executable};
use rerun_support as support;

/// Push `n` frames at 120 Hz into `sink` and finish it.
fn stream(mut sink: RerunSink, n: u64) -> replay::rerun::SinkStats {
    for frame in &support::flight(n, 120.0, true) {
        assert!(sink.push(frame).unwrap().is_continue());
    }
    sink.finish(&replay::RunSummary::default()).unwrap();
    sink.stats()
}

/// How long a receiver may take to write what it was sent (a deadline, not
/// an expected time: the wait ends as soon as the file holds the scene).
const RECEIVED_WITHIN: Duration = Duration::from_secs(60);

/// Whether a summary holds the scene of `cable_frames` drawn frames and
/// `rows` plotted ones, as `assert_holds_the_scene` checks it.
fn holds_the_scene(summary: &serde_json::Value, cable_frames: u64, rows: u64) -> bool {
    let e = &summary["entities"];
    support::SCENE_ENTITIES.iter().chain(&["/world/lowest_point/true", "/series/x/true"]).all(|p| e.get(*p).is_some())
        && e["/world/cable/estimated"]["rows"] == cable_frames
        && e["/series/z/estimated"]["scalar_count"] == rows
        && e["/errors/x"]["scalar_count"] == rows
}

/// Wait until the receiver's `saved` file holds the scene.
fn wait_for_scene(python: &Path, saved: &Path, cable_frames: u64, rows: u64) {
    let complete = support::wait_for_content(python, saved, RECEIVED_WITHIN, |s| holds_the_scene(s, cable_frames, rows));
    assert!(complete, "{} did not hold the scene within {RECEIVED_WITHIN:?}", saved.display());
}

fn assert_holds_the_scene(python: &Path, saved: &Path, cable_frames: u64, rows: u64) {
    let summary = support::summarize(python, saved);
    let entities = summary["entities"].as_object().unwrap();
    for path in support::SCENE_ENTITIES.iter().chain(&["/world/lowest_point/true", "/series/x/true"]) {
        assert!(entities.contains_key(*path), "{path} missing from the live stream; have {:?}", entities.keys().collect::<Vec<_>>());
    }
    assert_eq!(entities["/world/cable/estimated"]["rows"], cable_frames);
    assert_eq!(entities["/series/z/estimated"]["scalar_count"], rows);
    assert_eq!(entities["/errors/x"]["scalar_count"], rows);
}

#[test]
fn a_live_stream_reaches_a_rerun_receiver_with_every_entity() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("live.rrd");
    let port = support::free_port();
    let receiver = support::Receiver::start(&python, &saved, port);
    let outputs = Outputs { connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")), ..Outputs::default() };
    let opts =
        SceneOptions { series_batch_rows: replay::rerun::LIVE_BATCH_ROWS, scene_batch_rows: replay::rerun::LIVE_SCENE_BATCH_ROWS, ..SceneOptions::default() };
    let stats = stream(RerunSink::open(&outputs, opts).expect("the receiver takes the stream"), 600);
    assert_eq!(stats.scene_frames, 150);
    // The receiver writes what it got: wait until the file holds it, then stop it.
    wait_for_scene(&python, &saved, 150, 600);
    drop(receiver);
    assert_holds_the_scene(&python, &saved, 150, 600);
}

#[test]
fn a_live_stream_and_a_file_at_once_hold_the_same_scene() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (saved, file) = (dir.path().join("live.rrd"), dir.path().join("file.rrd"));
    let port = support::free_port();
    let receiver = support::Receiver::start(&python, &saved, port);
    let outputs = Outputs { rrd: Some(file.clone()), connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")), spawn: None };
    stream(RerunSink::open(&outputs, SceneOptions::default()).unwrap(), 240);
    wait_for_scene(&python, &saved, 60, 240);
    drop(receiver);
    support::rrd_verify(&python, &file).expect("the file beside a live stream is complete");
    assert_holds_the_scene(&python, &file, 60, 240);
    assert_holds_the_scene(&python, &saved, 60, 240);
}

#[test]
fn connect_where_nothing_listens_is_a_no_viewer_error_naming_the_url() {
    let port = support::free_port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let outputs = Outputs { connect: Some(url.clone()), ..Outputs::default() };
    let start = Instant::now();
    let err = RerunSink::open(&outputs, SceneOptions::default()).err().expect("no viewer there");
    // How long it took is printed, not asserted (the CLI test bounds the
    // whole command with a timeout that kills it).
    eprintln!("no viewer: {err} (after {:?})", start.elapsed());
    assert!(matches!(err, RerunError::NoViewer { .. }), "{err}");
    assert!(err.to_string().contains(&url), "the error names the URL: {err}");
}

#[test]
fn connect_refuses_urls_that_are_not_viewer_proxies() {
    for url in ["http://127.0.0.1:9876", "rerun+http://127.0.0.1:9876/catalog", "not a url at all"] {
        let outputs = Outputs { connect: Some(url.into()), ..Outputs::default() };
        let err = RerunSink::open(&outputs, SceneOptions::default()).err().expect("refused");
        assert!(matches!(err, RerunError::BadUrl { .. }), "{url}: {err}");
    }
}

/// A stand-in `rerun` for `--spawn`: writes its pid, then execs a real
/// `rerun --save` receiver on the port the SDK asks for.
fn fake_viewer(dir: &Path, python: &Path, saved: &Path) -> (PathBuf, PathBuf) {
    let script = dir.join("rerun");
    let pid_file = dir.join("viewer.pid");
    let body = format!(
        "#!/bin/sh\nport=9876\nfor arg in \"$@\"; do case \"$arg\" in --port=*) port=\"${{arg#--port=}}\";; esac; done\n\
         if [ \"$1\" = --version ]; then exec '{cli}' --version; fi\n\
         echo $$ > '{pid}'\nexec '{cli}' --save '{saved}' --port \"$port\" --bind 127.0.0.1\n",
        cli = support::rerun_cli(python).display(),
        pid = pid_file.display(),
        saved = saved.display(),
    );
    std::fs::write(&script, body).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    (script, pid_file)
}

#[test]
fn spawn_starts_the_viewer_and_streams_to_it() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("spawned.rrd");
    let (script, pid_file) = fake_viewer(dir.path(), &python, &saved);
    let port = support::free_port();
    let outputs = Outputs { spawn: Some(SpawnViewer { executable: Some(script), port }), ..Outputs::default() };
    let result = RerunSink::open(&outputs, SceneOptions::default()).map(|sink| stream(sink, 240));
    let received = result.is_ok() && support::wait_for_content(&python, &saved, RECEIVED_WITHIN, |s| holds_the_scene(s, 60, 240));
    // The viewer is detached (its own session and process group): stop the group.
    let pid: u32 = std::fs::read_to_string(&pid_file).expect("the viewer was started").trim().parse().unwrap();
    support::kill_group(pid);
    let stats = result.expect("streaming to the spawned viewer");
    assert_eq!(stats.scene_frames, 60);
    assert!(received, "{} did not hold the scene within {RECEIVED_WITHIN:?}", saved.display());
    assert!(support::wait_closed(port, Duration::from_secs(30)), "the spawned viewer stopped listening");
    assert_holds_the_scene(&python, &saved, 60, 240);
}

#[test]
fn spawn_without_a_viewer_executable_is_a_clear_error() {
    let outputs =
        Outputs { spawn: Some(SpawnViewer { executable: Some(PathBuf::from("/nonexistent/rerun")), port: support::free_port() }), ..Outputs::default() };
    let err = RerunSink::open(&outputs, SceneOptions::default()).err().expect("nothing to start");
    assert!(matches!(err, RerunError::Spawn(_)), "{err}");

    // The PATH search: nothing in an empty PATH, the executable in a folder that has one.
    assert_eq!(find_executable("rerun", std::ffi::OsStr::new("")), None);
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("rerun");
    std::fs::write(&plain, "not executable").unwrap();
    assert_eq!(find_executable("rerun", dir.path().as_os_str()), None, "a file without the x bit is not a viewer");
    let (script, _) = fake_viewer(dir.path(), Path::new("/bin/python3"), Path::new("/dev/null"));
    let path_var = std::env::join_paths([Path::new("/nonexistent"), dir.path()]).unwrap();
    assert_eq!(find_executable("rerun", &path_var), Some(script));
}

#[test]
fn a_viewer_that_goes_away_mid_stream_is_an_error_not_a_hang() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let port = support::free_port();
    let receiver = support::Receiver::start(&python, &dir.path().join("gone.rrd"), port);
    let outputs = Outputs { connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")), ..Outputs::default() };
    let opts =
        SceneOptions { series_batch_rows: replay::rerun::LIVE_BATCH_ROWS, scene_batch_rows: replay::rerun::LIVE_SCENE_BATCH_ROWS, ..SceneOptions::default() };
    let mut sink = RerunSink::open(&outputs, opts).unwrap();
    let frames = support::flight(2400, 120.0, false);
    for frame in &frames[..600] {
        assert!(sink.push(frame).unwrap().is_continue());
    }
    drop(receiver);
    let start = Instant::now();
    // Pushing on never blocks; finishing reports that the viewer is gone.
    let pushed: Result<(), _> = frames[600..].iter().try_for_each(|f| sink.push(f).map(|_| ()));
    let finished = sink.finish(&replay::RunSummary::default());
    // Printed, not asserted: that it returns at all is the point.
    eprintln!("viewer gone: pushes {pushed:?}, finish {finished:?}, after {:?}", start.elapsed());
    let err = finished.expect_err("finish must say the stream did not arrive").to_string();
    assert!(err.contains("stopped taking the stream") && err.contains(&port.to_string()), "{err}");
}
