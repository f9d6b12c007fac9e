//! A lab's flight for the in-process tests: two quadrotors' PoseStamped at
//! 200 Hz (one mocap frame, one stamp for both), a 2 m cable between them,
//! and what a live flight is given and gives: its options, its log's
//! metadata and replay configuration, the log read back raw, and a later
//! replay of it.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use catenary::{Catenary, Vec3};
use live::{LiveError, LiveOptions, LiveReport, Transport};
use record::msg::{Header, Point, PointStamped, Pose, PoseStamped, Quaternion};
use record::topics::WORLD_FRAME;
use record::{FlightInput, Params, RawReader};
use replay::{Frame, Overrides, ReferenceSource, ReplayConfig};
use testkit::collect::Collect;

/// The lab's pose topics of A and B.
pub const POSE_A: &str = "/cf1/pose";
pub const POSE_B: &str = "/cf2/pose";
/// The cable between them.
pub const CABLE: Catenary = Catenary { length: 2.0, mass: 0.056 };
/// The first mocap stamp, and the period (200 Hz), ns.
const T0_NS: i64 = 1_700_000_000_000_000_000;
const PERIOD_NS: i64 = 5_000_000;

/// The stamp of mocap frame `k`.
pub fn stamp(k: usize) -> i64 {
    T0_NS + k as i64 * PERIOD_NS
}

/// A PoseStamped at `p`, level, as CDR.
pub fn pose_cdr(stamp_ns: i64, p: Vec3) -> Vec<u8> {
    let pose = Pose { position: Point { x: p.x, y: p.y, z: p.z }, orientation: Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 } };
    record::cdr::encode(&PoseStamped { header: Header::new(stamp_ns, WORLD_FRAME), pose }).unwrap()
}

/// A's and B's positions at mocap frame `k`: swaying a little, 0.9 m apart.
pub fn positions(k: usize) -> (Vec3, Vec3) {
    let t = k as f64 * 0.005;
    let sway = 0.1 * (1.3 * t).sin();
    (Vec3::new(sway, -0.45 + 0.02 * (0.7 * t).sin(), 1.2), Vec3::new(sway, 0.45, 1.25 + 0.01 * (0.9 * t).cos()))
}

/// Mocap frame `k` as the lab sends it: A's pose, then B's.
pub fn frame(k: usize) -> [(String, Vec<u8>); 2] {
    let (a, b) = positions(k);
    [(POSE_A.into(), pose_cdr(stamp(k), a)), (POSE_B.into(), pose_cdr(stamp(k), b))]
}

/// The first `n` mocap frames, in order.
pub fn frames(n: usize) -> Vec<(String, Vec<u8>)> {
    (0..n).flat_map(frame).collect()
}

/// What a recording of the lab's poses listens to: publishing, waiting a minute at most.
pub fn options() -> LiveOptions {
    LiveOptions {
        pose_a: POSE_A.into(),
        pose_b: POSE_B.into(),
        bodies: None,
        setpoints: None,
        wait: Duration::from_secs(60),
        duration: None,
        publish: true,
        queue_capacity: live::inlet::DEFAULT_CAPACITY,
    }
}

/// The built-in hover, as `--reference hover`.
pub fn hover() -> ReferenceSource {
    ReferenceSource::Trajectory(datasets::builtin("hover").unwrap())
}

/// The log's metadata: the cable (a replay of the log reads it back).
pub fn params() -> Params {
    Params { cable_length: Some(CABLE.length), cable_mass: Some(CABLE.mass), ..Params::new() }
}

/// The replay's configuration from `params`, following `reference`.
pub fn config(reference: ReferenceSource, log: &Path) -> ReplayConfig {
    replay::flight::resolve(&params(), Overrides { reference, ..Default::default() }, log).unwrap()
}

/// A live recording over `transport` into `log`, following `reference`; the
/// caller's sink keeps every frame it is handed.
pub fn record(transport: &dyn Transport, options: &LiveOptions, log: &Path, reference: ReferenceSource) -> (Result<LiveReport, LiveError>, Collect) {
    record_until(transport, options, log, reference, Arc::new(AtomicBool::new(false)))
}

/// [`record`], ended by `stop` (Ctrl-C) if not before.
pub fn record_until(
    transport: &dyn Transport,
    options: &LiveOptions,
    log: &Path,
    reference: ReferenceSource,
    stop: Arc<AtomicBool>,
) -> (Result<LiveReport, LiveError>, Collect) {
    let mut theirs = Collect::default();
    let report = live::record(transport, options, log, &params(), config(reference, log), &mut theirs, stop, &mut |_, _| std::ops::ControlFlow::Continue(()));
    (report, theirs)
}

/// Every message of `topic` in `log`, as its bytes, in order.
pub fn raw(log: &Path, topic: &str) -> Vec<Vec<u8>> {
    let mut reader = RawReader::open(log).unwrap();
    let mut out = Vec::new();
    while let Some(m) = reader.next_raw() {
        if m.channel.topic == topic {
            out.push(m.data.to_vec());
        }
    }
    out
}

/// A later replay of `log` (its metadata, following `reference`): the frames.
pub fn replayed(log: &Path, reference: ReferenceSource) -> Result<Vec<Frame>, replay::FlightError> {
    replayed_with(log, Overrides { reference, ..Default::default() })
}

/// A later replay of `log` with `overrides` over its metadata: the frames.
pub fn replayed_with(log: &Path, overrides: Overrides) -> Result<Vec<Frame>, replay::FlightError> {
    let mut flight = replay::Flight::open(&FlightInput::Log(log.to_path_buf()), overrides)?;
    let mut frames = Collect::default();
    flight.run(&mut frames, &mut |_, _| std::ops::ControlFlow::Continue(()))?;
    Ok(frames.frames)
}

/// Each frame's lowest point as `--publish` sends it: PointStamped CDR, stamped with the mocap stamp.
pub fn lowest_points(frames: &[Frame]) -> Vec<Vec<u8>> {
    frames.iter().map(|f| record::cdr::encode(&PointStamped::new(Header::new(f.sample.stamp_ns, WORLD_FRAME), f.estimate.lowest_point)).unwrap()).collect()
}
