//! Shared by the Rerun sink's tests and its bench: a synthetic flight (two
//! quadrotors carrying a 2 m cable along a smooth trajectory, frames built
//! with the real estimator, mapping and controller), and helpers to run the
//! real Rerun tools (`rerun` CLI, the Python SDK) on what the sink wrote.
#![allow(dead_code)]

#[path = "../../../../tests/it/support/python.rs"]
pub mod python_support;
#[allow(unused_imports)] // the bench includes this module but runs no Python
pub use python_support::python;
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use catenary::{Catenary, CatenarySetpoint, EstimatorKind, Gains, Vec3};
use nalgebra::{UnitQuaternion, Vector3};
use replay::{Errors, Frame, Pose, Sample, Truth};

/// The paper's cable: 2 m, 56 g.
pub const CABLE: Catenary = Catenary { length: 2.0, mass: 0.056 };

/// Lowest point x_C (m), yaw ψ (rad) and half-span s (m) of the synthetic reference at `t` seconds.
fn reference(t: f64) -> (Vec3, f64, f64) {
    let lowest = Vec3::new(0.5 * (0.2 * t).sin(), 0.3 * (0.2 * t).cos(), 0.6 + 0.05 * (0.3 * t).sin());
    (lowest, 0.1 * (0.15 * t).sin(), 0.7 + 0.1 * (0.5 * t).sin())
}

/// The quadrotors for a lowest point, yaw and half-span, both ends at the same
/// height above it, with catenary frame y from A to B and a small wobble.
fn quad_positions(lowest: Vec3, yaw: f64, s: f64, t: f64) -> (Vec3, Vec3) {
    let a = catenary::solve_a(s, CABLE.length).expect("synthetic half-span is feasible");
    let height = a * ((s / a).cosh() - 1.0);
    let along = Vec3::new(-yaw.sin(), yaw.cos(), 0.0);
    let wobble = Vec3::new(0.01 * (3.0 * t).sin(), 0.0, 0.01 * (2.0 * t).cos());
    let top = lowest + Vec3::new(0.0, 0.0, height);
    (top - along * s + wobble, top + along * s - wobble)
}

/// Frame `index` of a synthetic flight sampled at `rate_hz`; `truth` adds
/// ground truth (true positions and lowest point) as a simulator would.
pub fn frame(index: u64, rate_hz: f64, truth: bool) -> Frame {
    let t = index as f64 / rate_hz;
    let (lowest, yaw, s) = reference(t);
    let (pa, pb) = quad_positions(lowest, yaw, s, t);
    let estimate = catenary::estimate(EstimatorKind::General, &CABLE, &pa, &pb).expect("synthetic ends are feasible");
    let desired = CatenarySetpoint { lowest_point: lowest, yaw, half_span: s, ..Default::default() };
    let (setpoint_a, setpoint_b) = catenary::map_setpoint(&CABLE, &desired).expect("feasible setpoint");
    let gains = Gains::paper_defaults();
    let zero = Vec3::zeros();
    let control_a = catenary::position_control(&gains, &setpoint_a, &pa, &zero, &estimate.force_a);
    let control_b = catenary::position_control(&gains, &setpoint_b, &pb, &zero, &estimate.force_b);
    let errors = Errors {
        x: lowest.x - estimate.lowest_point.x,
        y: lowest.y - estimate.lowest_point.y,
        z: lowest.z - estimate.lowest_point.z,
        psi: yaw - estimate.yaw,
        s: s - estimate.half_span,
    };
    let tilt = |k: f64| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05 * (k * t).sin());
    let sample = Sample {
        stamp_ns: 1_700_000_000_000_000_000 + (t * 1e9).round() as i64,
        index,
        pose_a: Pose { position: pa, orientation: tilt(1.0) },
        pose_b: Pose { position: pb, orientation: tilt(1.3) },
        logged_setpoint: None,
        logged_control: None,
        truth: truth.then(|| Box::new(Truth { lowest_point: Some(lowest + Vec3::new(0.0, 0.0, 0.002)), position_a: Some(pa), position_b: Some(pb) })),
        measured_noise: None,
    };
    // The replay step's covariance, for 1 mm of mocap noise and 5 mm on the length.
    let noise = replay::UncertaintyParams { mocap_sigma_m: Some(1e-3), cable_length_sigma_m: 5e-3 };
    let uncertainty = replay::uncertainty::lowest_point_uncertainty(&estimate, EstimatorKind::General, CABLE.length, &sample, &noise);
    Frame { sample, t, estimate, desired, setpoint_a, setpoint_b, control_a, control_b, errors, uncertainty, load: None }
}

/// `n` frames at `rate_hz`.
pub fn flight(n: u64, rate_hz: f64, truth: bool) -> Vec<Frame> {
    (0..n).map(|i| frame(i, rate_hz, truth)).collect()
}

// The Python interpreter of the venv with rerun-sdk, from `CATBENCH_PYTHON`
// (`python`, above): `None` (with a note) when unset, unless `CI` is set:
// then the test fails.

/// A command with `RERUN` removed from its environment (`RERUN=off` would
/// silence the SDK).
pub fn command(program: impl AsRef<std::ffi::OsStr>) -> Command {
    let mut cmd = Command::new(program);
    cmd.env_remove("RERUN");
    cmd
}

/// Stop a process group started by a test (the `rerun` launcher runs the real
/// binary as its child, so killing the launcher alone would leave it behind).
pub fn kill_group(pgid: u32) {
    command("kill").args(["-TERM", "--", &format!("-{pgid}")]).status().ok();
}

/// A loopback port nothing listens on (bound, then released).
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Poll `done` until it holds, for at most `within`; false if it never did.
/// For waiting on an event (a port, a file's content, a count), never for
/// letting time pass.
pub fn wait_until(within: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    loop {
        if done() {
            return true;
        }
        if start.elapsed() >= within {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Whether something listens on loopback `port`.
fn listening(port: u16) -> bool {
    TcpStream::connect_timeout(&([127, 0, 0, 1], port).into(), Duration::from_millis(200)).is_ok()
}

pub fn wait_for_port(port: u16, within: Duration) -> bool {
    wait_until(within, || listening(port))
}

/// Until nothing listens on `port` any more, for at most `within`.
pub fn wait_closed(port: u16, within: Duration) -> bool {
    wait_until(within, || !listening(port))
}

/// Until `saved` (what a `rerun --save` receiver writes) holds `complete`
/// according to the real SDK's reader, for at most `within`: the receiver
/// writes as the stream arrives, so the test waits for the content, not for
/// a time. The file may be mid-write: a summary that fails is "not yet".
pub fn wait_for_content(python: &Path, saved: &Path, within: Duration, mut complete: impl FnMut(&serde_json::Value) -> bool) -> bool {
    wait_until(within, || saved.is_file() && try_summarize(python, saved, &[]).is_some_and(|s| complete(&s)))
}

/// A `rerun --save FILE` receiver; killed when dropped (it never exits by itself).
pub struct Receiver(Child);

impl Receiver {
    pub fn start(python: &Path, save: &Path, port: u16) -> Self {
        let child = command(rerun_cli(python))
            .arg("--save")
            .arg(save)
            .args(["--port", &port.to_string(), "--bind", "127.0.0.1"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("starting rerun --save");
        let receiver = Self(child);
        assert!(wait_for_port(port, Duration::from_secs(30)), "rerun --save did not listen on port {port}");
        receiver
    }
}

impl Drop for Receiver {
    fn drop(&mut self) {
        kill_group(self.0.id());
        self.0.wait().ok();
    }
}

/// The `rerun` CLI next to the venv's Python (or on PATH).
pub fn rerun_cli(python: &Path) -> PathBuf {
    let beside = python.with_file_name("rerun");
    if beside.is_file() { beside } else { PathBuf::from("rerun") }
}

/// `rerun rrd verify FILE`: Ok(output) if it accepts the file.
pub fn rrd_verify(python: &Path, rrd: &Path) -> Result<String, String> {
    let out = command(rerun_cli(python)).args(["rrd", "verify"]).arg(rrd).output().map_err(|e| format!("running rerun: {e}"))?;
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    if out.status.success() { Ok(text) } else { Err(text) }
}

/// The JSON summary of `tests/python/rerun_check.py` for `rrd`.
pub fn summarize(python: &Path, rrd: &Path) -> serde_json::Value {
    summarize_with(python, rrd, &[])
}

/// The summary with `expected_scene_frames`: the frames a scene at `rate_hz`
/// draws, counted by the Python script from the time series' flight times.
pub fn summarize_thinned(python: &Path, rrd: &Path, rate_hz: f64) -> serde_json::Value {
    summarize_with(python, rrd, &["--thin".to_owned(), rate_hz.to_string()])
}

fn summarize_with(python: &Path, rrd: &Path, extra: &[String]) -> serde_json::Value {
    let out = run_check(python, rrd, extra);
    assert!(out.status.success(), "rerun_check.py failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("rerun_check.py prints JSON")
}

/// The summary, or `None` if the script fails (a file still being written).
pub fn try_summarize(python: &Path, rrd: &Path, extra: &[String]) -> Option<serde_json::Value> {
    let out = run_check(python, rrd, extra);
    if out.status.success() { serde_json::from_slice(&out.stdout).ok() } else { None }
}

fn run_check(python: &Path, rrd: &Path, extra: &[String]) -> std::process::Output {
    // The workspace root's tests/python, from the replay crate or the root package.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let script = [manifest.join("tests/python/rerun_check.py"), manifest.join("../tests/python/rerun_check.py")]
        .into_iter()
        .find(|p| p.is_file())
        .expect("tests/python/rerun_check.py");
    command(python).arg(&script).arg(rrd).args(extra).output().expect("running the Python check")
}

/// Every entity the scene must have (a frame with truth adds the `true` ones).
pub const SCENE_ENTITIES: [&str; 15] = [
    "/world/quad_a",
    "/world/quad_b",
    "/world/quad_a/body",
    "/world/quad_b/body",
    "/world/trails/quad_a",
    "/world/trails/quad_b",
    "/world/cable/estimated",
    "/world/lowest_point/estimated",
    "/world/lowest_point/desired",
    "/world/lowest_point/covariance",
    "/world/trails/lowest_point_estimated",
    "/world/trails/lowest_point_desired",
    "/world/forces/cable",
    "/world/forces/thrust",
    "/legend",
];
