//! The functions each fuzz target calls with the fuzzer's bytes. Each must
//! return normally for any input: an `Err` is fine, a panic, a hang or an
//! unbounded allocation is a bug. Shared by cargo-fuzz (`fuzz/`) and the CI
//! test `tests/it/reliability_fuzz.rs` (corpus replay + random mutations).

use std::io::Write;
use std::path::PathBuf;

/// The ROS types `record::Message::decode` knows, in the order the first
/// input byte selects them.
pub const TYPES: [&str; 10] = [
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PointStamped",
    "geometry_msgs/msg/TransformStamped",
    "tf2_msgs/msg/TFMessage",
    "catenary_msgs/msg/CatenarySetpoint",
    "catenary_msgs/msg/QuadSetpoint",
    "catenary_msgs/msg/CatenaryState",
    "catenary_msgs/msg/QuadControl",
    "motion_capture_tracking_interfaces/msg/NamedPoseArray",
    "visualization_msgs/msg/Marker",
];

/// CDR decoding: byte 0 picks the type, the rest is the CDR payload
/// (encapsulation header included). Every type is also tried on the whole
/// input, so each input exercises all ten decoders.
pub fn cdr_decode(data: &[u8]) {
    if let Some((&pick, rest)) = data.split_first() {
        let ty = TYPES[pick as usize % TYPES.len()];
        if let Some(Ok(m)) = record::Message::decode(ty, rest) {
            let _ = m.stamp_ns();
        }
    }
    for ty in TYPES {
        let _ = record::Message::decode(ty, data);
    }
}

/// A scratch file in RAM, unique per process and role.
fn scratch(role: &str, ext: &str) -> PathBuf {
    let dir = if std::path::Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
    let thread = format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_ascii_alphanumeric(), "");
    dir.join(format!("catbench-fuzz-{}-{thread}-{role}.{ext}", std::process::id()))
}

fn write_file(path: &PathBuf, data: &[u8]) {
    let mut f = std::fs::File::create(path).expect("scratch file");
    f.write_all(data).expect("scratch write");
}

/// The Motive CSV importer (`record::import` on a `.csv`), bodies by
/// position and by name.
pub fn motive_csv(data: &[u8]) {
    let input = scratch("motive", "csv");
    let output = scratch("motive-out", "mcap");
    write_file(&input, data);
    let params = record::Params::new();
    let flight = record::FlightInput::Log(input.clone());
    let _ = record::import(&flight, &output, &record::PoseSources::default(), &params);
    let named = record::PoseSources { body_a: Some("cfA".into()), body_b: Some("cfB".into()), ..Default::default() };
    let _ = record::import(&flight, &output, &named, &params);
    let _ = std::fs::remove_file(&input);
    let _ = std::fs::remove_file(&output);
}

/// The reference CSV parser (`t,x,y,z,yaw,s`), then sampling the reference
/// it built at and around its ends.
pub fn reference_csv(data: &[u8]) {
    use datasets::Reference;
    if let Ok(r) = datasets::CsvReference::from_reader(data, "fuzz.csv") {
        let end = r.duration().unwrap_or(1.0);
        for t in [-1.0, 0.0, end * 0.5, end, end + 1.0, f64::NAN, f64::INFINITY] {
            let _ = r.setpoint(t);
        }
    }
}

/// The log reader over arbitrary bytes: the typed [`record::FlightReader`]
/// read to the end, `info`, and `recover` into a scratch file.
pub fn log_reader(data: &[u8]) {
    let input = scratch("log", "mcap");
    let output = scratch("log-out", "mcap");
    write_file(&input, data);
    if let Ok(reader) = record::FlightReader::open(&input) {
        let mut reader = reader.all_topics(true);
        let _ = reader.params();
        for entry in reader.by_ref() {
            let _ = entry.message.stamp_ns();
        }
        let _ = reader.damage().summary();
    }
    let _ = record::info(&input, &record::TopicMap::default(), &mut |_| {});
    let _ = record::recover(&input, &output);
    let _ = std::fs::remove_file(&input);
    let _ = std::fs::remove_file(&output);
}

/// The ROS 1 bag reader over arbitrary bytes
/// ([`record::bag1::Bag1Reader::from_bytes`]) read to the end, every message
/// decoded by the decoder its connection's definition gives
/// ([`record::ros1::Ros1Decoder`], built once per connection).
pub fn bag1_reader(data: &[u8]) {
    use record::Container;
    use record::ros1::Ros1Decoder;
    let Ok(mut reader) = record::bag1::Bag1Reader::from_bytes(data.to_vec(), std::path::Path::new("fuzz.bag")) else { return };
    let mut decoders: std::collections::HashMap<usize, Option<Ros1Decoder>> = Default::default();
    while let Some(m) = reader.next_raw() {
        let key = std::sync::Arc::as_ptr(m.channel) as usize;
        let decoder = decoders.entry(key).or_insert_with(|| Ros1Decoder::for_channel(m.channel).ok().flatten());
        if let Some(Ok(message)) = decoder.as_ref().map(|d| d.decode(m.data)) {
            let _ = message.stamp_ns();
        }
    }
    let _ = (reader.damage().summary(), reader.topics().len());
}

/// A pose as an entry of no stream yet.
fn body_entry(p: record::msg::PoseStamped) -> record::Entry {
    record::Entry { stream: None, topic: "/fuzz".into(), log_time_ns: 0, message: record::Message::Pose(p) }
}

/// A's and B's poses among `entries` (taken), into the associator.
fn associate_poses(asc: &mut replay::Associator, entries: &mut std::collections::VecDeque<record::Entry>) {
    for e in entries.drain(..) {
        let (Some(stream @ (record::Stream::PoseA | record::Stream::PoseB)), record::Message::Pose(p)) = (e.stream, e.message) else { continue };
        let (stamp_ns, pose) = (p.header.stamp_ns, replay::log_source::pose(&p.pose));
        asc.push(if stream == record::Stream::PoseA { replay::Event::PoseA { stamp_ns, pose } } else { replay::Event::PoseB { stamp_ns, pose } });
    }
}

/// The live recorder's sample path (`live::sample::decode_pose` is record's
/// bounded CDR decoder, then `live::LiveSource` hands poses to the replay):
/// the input is a run of samples, each a 1-byte stream pick and a 1-byte
/// length, then that many payload bytes. Pick mod 4: 0 and 1 are A's and B's
/// PoseStamped, 2 a `/tf` TFMessage and 3 a `/poses` NamedPoseArray, decoded
/// as `live::bodies::decode_body` does and resolved by record's
/// `BodyResolver` (bodies `cf1`, `cf2`: `live::bodies::LiveBodies`). Every
/// pose is turned into a replay pose and associated, and every sample the
/// associator makes is replayed by the step (a 2 m cable, the paper's
/// gains, a hover setpoint: the lowest point at 0.6 m, s = 0.4 m); returns
/// the frames it made, so a test can see the seeds reach the step.
pub fn live_samples(data: &[u8]) -> usize {
    use record::{Message, Stream};
    let mut asc = replay::Associator::new(replay::AssociationConfig::default());
    let mut map = record::TopicMap::default();
    (map.body_a, map.body_b) = (Some("cf1".into()), Some("cf2".into()));
    let mut bodies = record::bodies::BodyResolver::new(&map).expect("two bodies");
    let topics: [std::sync::Arc<str>; 2] = ["/tf".into(), "/poses".into()];
    let (mut rest, mut ready, mut resolved) = (data, Vec::new(), std::collections::VecDeque::new());
    while let [pick, len, tail @ ..] = rest {
        let (payload, next) = tail.split_at((*len as usize).min(tail.len()));
        rest = next;
        let message = match pick % 4 {
            0 | 1 => record::cdr::decode::<record::msg::PoseStamped>(payload).ok().map(|p| (if pick % 4 == 0 { Stream::PoseA } else { Stream::PoseB }, p)),
            k => {
                let ty = if k == 2 { "tf2_msgs/msg/TFMessage" } else { "motion_capture_tracking_interfaces/msg/NamedPoseArray" };
                if let Some(Ok(m)) = Message::decode(ty, payload) {
                    bodies.push(&topics[usize::from(k == 3)], 0, &m, &mut resolved);
                }
                None
            }
        };
        resolved.extend(message.map(|(stream, p)| record::Entry { stream: Some(stream), ..body_entry(p) }));
        associate_poses(&mut asc, &mut resolved);
        asc.drain_ready(&mut ready);
    }
    bodies.finish(&mut resolved);
    let _ = bodies.take_error();
    associate_poses(&mut asc, &mut resolved);
    asc.finish();
    asc.drain_ready(&mut ready);
    let params = replay::StepParams {
        cable: catenary::Catenary { length: 2.0, mass: 0.056 },
        gains: catenary::Gains::paper_defaults(),
        estimator: catenary::EstimatorKind::General,
        uncertainty: replay::UncertaintyParams::default(),
    };
    let mut frames = 0;
    for item in ready {
        if let replay::associate::Associated::Sample(sample) = item {
            let desired = catenary::CatenarySetpoint { lowest_point: catenary::Vec3::new(0.0, 0.0, 0.6), half_span: 0.4, ..Default::default() };
            if let Ok(frame) = replay::replay_step(sample, 0.0, &params, desired, &replay::Velocities::default()) {
                assert!(frame.estimate.lowest_point.iter().all(|v| v.is_finite()), "a frame with a NaN lowest point");
                frames += 1;
            }
        }
    }
    frames
}
