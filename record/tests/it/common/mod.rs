//! Shared test fixtures: a deterministic flight with every message type.
#![allow(dead_code)]

use record::msg::*;
use record::{Message, Params, topics};

/// Parameters with awkward decimals (shortest round-trip formatting matters).
pub fn params() -> Params {
    let mut p = Params::new();
    p.cable_length = Some(0.1 + 0.2);
    p.cable_mass = Some(0.056);
    p.quad_mass = Some(0.0365);
    p.scenario = Some("round-trip".into());
    p.extra.insert("note".into(), "ünïcode ok".into());
    p
}

fn v(i: u64, k: f64) -> Vector3 {
    let t = i as f64;
    Vector3 { x: (t * 0.1 + k).sin(), y: (t * 0.013 - k).cos() / 3.0, z: t * 1e-3 + k }
}
fn p3(i: u64, k: f64) -> Point {
    let v = v(i, k);
    Point { x: v.x, y: v.y, z: v.z }
}
fn q(i: u64) -> Quaternion {
    let a = i as f64 * 0.01;
    Quaternion { x: 0.0, y: 0.0, z: (a / 2.0).sin(), w: (a / 2.0).cos() }
}

/// The messages of step `i`: (topic, message), stamps `1.7e18 + i ms` so the
/// seconds exceed 2^30 and the nanoseconds vary.
pub fn step(i: u64) -> Vec<(&'static str, Message)> {
    let stamp = 1_700_000_000_000_000_000i64 + i as i64 * 1_000_000 + 7;
    let h = |f: &str| Header::new(stamp, f);
    let pose = |k: f64| PoseStamped { header: h(topics::WORLD_FRAME), pose: Pose { position: p3(i, k), orientation: q(i) } };
    let tf = TfMessage {
        transforms: vec![
            TransformStamped::from_pose(h("world"), topics::FRAME_A, &pose(0.0).pose),
            TransformStamped::from_pose(h("world"), topics::FRAME_B, &pose(1.0).pose),
        ],
    };
    let state = CatenaryState {
        header: h("world"),
        a: 0.5 + i as f64 * 1e-4,
        half_span: 0.4,
        yaw: -0.25,
        lowest_point: p3(i, 2.0),
        sag: 0.3,
        vertex_inside: !i.is_multiple_of(3),
        force_a: v(i, 3.0),
        force_b: v(i, 4.0),
        curve: (0..(i % 5) * 4).map(|k| p3(i, k as f64)).collect(),
    };
    vec![
        (topics::POSE_A, Message::Pose(pose(0.0))),
        (topics::POSE_B, Message::Pose(pose(1.0))),
        (topics::TF, Message::Tf(tf)),
        (
            topics::CATENARY_SETPOINT,
            Message::CatenarySetpoint(Box::new(CatenarySetpoint {
                header: h("world"),
                lowest_point: p3(i, 5.0),
                velocity: v(i, 6.0),
                acceleration: v(i, 7.0),
                yaw: 0.1,
                yaw_rate: 0.2,
                yaw_accel: 0.3,
                half_span: 0.4,
                half_span_rate: 0.5,
                half_span_accel: 0.6,
            })),
        ),
        (
            topics::SETPOINT_A,
            Message::QuadSetpoint(Box::new(QuadSetpoint { header: h("world"), position: p3(i, 8.0), velocity: v(i, 9.0), acceleration: v(i, 10.0), yaw: 0.7 })),
        ),
        (
            topics::SETPOINT_B,
            Message::QuadSetpoint(Box::new(QuadSetpoint {
                header: h("world"),
                position: p3(i, 11.0),
                velocity: v(i, 12.0),
                acceleration: v(i, 13.0),
                yaw: -0.7,
            })),
        ),
        (topics::CATENARY_STATE, Message::CatenaryState(Box::new(state.clone()))),
        (
            topics::CATENARY_MARKER,
            Message::Marker(Box::new(Marker::cable(h("world"), &state.curve.iter().map(|p| (*p).into()).collect::<Vec<catenary::Vec3>>()))),
        ),
        (topics::LOWEST_POINT, Message::Point(PointStamped { header: h("world"), point: p3(i, 14.0) })),
        (topics::LOWEST_POINT_DESIRED, Message::Point(PointStamped { header: h("world"), point: p3(i, 15.0) })),
        (
            topics::CONTROL_A,
            Message::QuadControl(Box::new(QuadControl {
                header: h("cf_a"),
                force_desired: v(i, 16.0),
                thrust: 0.35,
                attitude_desired: q(i),
                cable_compensation: v(i, 17.0),
            })),
        ),
        (
            topics::CONTROL_B,
            Message::QuadControl(Box::new(QuadControl {
                header: h("cf_b"),
                force_desired: v(i, 18.0),
                thrust: 0.36,
                attitude_desired: q(i + 1),
                cable_compensation: v(i, 19.0),
            })),
        ),
        (topics::SIM_LOWEST_POINT, Message::Point(PointStamped { header: h("world"), point: p3(i, 20.0) })),
        (topics::SIM_POSE_A, Message::Pose(pose(21.0))),
        (topics::SIM_POSE_B, Message::Pose(pose(22.0))),
        (topics::SIM_CABLE, Message::CatenaryState(Box::new(state))),
    ]
}

/// Log time of step `i`, ns.
pub fn log_time(i: u64) -> u64 {
    1_700_000_000_000_000_000 + i * 1_000_000 + 500
}

/// Log one message of any type through the recorder.
pub fn log(rec: &record::Recorder, topic: &str, m: &Message, t: u64) -> record::Result<record::Logged> {
    match m {
        Message::Pose(x) => rec.log(topic, x, t),
        Message::Point(x) => rec.log(topic, x, t),
        Message::Transform(x) => rec.log(topic, &**x, t),
        Message::Tf(x) => rec.log(topic, x, t),
        Message::CatenarySetpoint(x) => rec.log(topic, &**x, t),
        Message::QuadSetpoint(x) => rec.log(topic, &**x, t),
        Message::CatenaryState(x) => rec.log(topic, &**x, t),
        Message::QuadControl(x) => rec.log(topic, &**x, t),
        Message::NamedPoses(x) => rec.log(topic, x, t),
        Message::Marker(x) => rec.log(topic, &**x, t),
    }
}

/// Record `steps` steps of every topic to `path`.
pub fn record_flight(path: &std::path::Path, steps: u64) -> record::RecordStats {
    let rec = record::Recorder::create(path, &params(), Default::default()).unwrap();
    for i in 0..steps {
        for (topic, m) in step(i) {
            assert_eq!(log(&rec, topic, &m, log_time(i)).unwrap(), record::Logged::Queued);
        }
    }
    rec.finish().unwrap()
}
