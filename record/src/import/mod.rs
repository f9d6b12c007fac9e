//! Importers: a lab's own recordings become catbench logs. The format is
//! found from the input itself ([`crate::container::detect`]): any container
//! the flight reader reads (MCAP, rosbag2 with MCAP or sqlite3 storage, ROS 1
//! bags, a pair of TUM or EuRoC trajectory files), and OptiTrack Motive CSV
//! exports (by rigid body name, occluded frames counted). Poses go to
//! `/cf_a/pose` and `/cf_b/pose` (plus `/tf` world → cf_a, cf_b); any other
//! catbench stream a bag carries on its default topic is copied; flight
//! parameters go into the `catbench` metadata record.

use std::path::Path;

use crate::container::Damage;
use crate::container::{Format, detect};
use crate::error::{RecordError, Result};
use crate::flight::{FlightReader, Message};
use crate::input::FlightInput;
use crate::msg::{PoseStamped, RosMessage, TfMessage, TransformStamped};
use crate::params::Params;
use crate::topics::{self, METADATA_NAME, Stream, TopicMap};
use crate::writer::{LogWriter, WriterOptions};

/// Where A's and B's poses come from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseSources {
    /// PoseStamped topics (bags).
    pub topic_a: Option<String>,
    pub topic_b: Option<String>,
    /// Body names: `/tf` child frames or NamedPoseArray names (bags), rigid
    /// body names (Motive).
    pub body_a: Option<String>,
    pub body_b: Option<String>,
    /// The `/tf` frame bodies are expressed in (`None`: the tree's root).
    pub frame: Option<String>,
}

/// What an import wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportReport {
    pub format: Format,
    pub poses_a: u64,
    pub poses_b: u64,
    /// Other catbench streams copied from a bag.
    pub other: u64,
    /// Occluded frames (blank cells, NaN poses) per body, skipped.
    pub dropouts_a: u64,
    pub dropouts_b: u64,
    /// Body names or topics used for A and B.
    pub source_a: String,
    pub source_b: String,
    pub damage: Damage,
}

/// Import the flight `input` (any container, or a pair of trajectory
/// files) into the catbench log `output` with `params` in its metadata.
pub fn import(input: &FlightInput, output: &Path, sources: &PoseSources, params: &Params) -> Result<ImportReport> {
    let format = detect(input.path())?;
    let mut params = params.clone();
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let from = match input {
        FlightInput::Log(p) => name(p),
        FlightInput::Pair(a, b) => format!("{} + {}", name(a), name(b)),
    };
    crate::params::Imported { from }.write(&mut params);
    let mut out = LogWriter::create(output, &WriterOptions::default())?;
    out.write_metadata(METADATA_NAME, params.to_metadata())?;
    let report = match (format, input) {
        (Format::MotiveCsv, FlightInput::Log(p)) => crate::motive::import_csv(p, sources, &mut out)?,
        _ => import_bag(input, format, sources, &mut out)?,
    };
    out.finish()?;
    Ok(report)
}

/// Write a pose of A or B (pose topic and `/tf`) at `log_time` ns.
pub(crate) fn write_pose(out: &mut LogWriter, b: bool, pose: &PoseStamped, log_time: u64) -> Result<()> {
    let (topic, frame) = if b { (topics::POSE_B, topics::FRAME_B) } else { (topics::POSE_A, topics::FRAME_A) };
    write_msg(out, topic, pose, log_time)?;
    let tf = TfMessage { transforms: vec![TransformStamped::from_pose(pose.header.clone(), frame, &pose.pose)] };
    write_msg(out, topics::TF, &tf, log_time)
}

pub(crate) fn write_msg<T: RosMessage>(out: &mut LogWriter, topic: &str, msg: &T, log_time: u64) -> Result<()> {
    let id = out.channel_for::<T>(topic)?;
    let data = crate::cdr::encode(msg)?;
    out.write(id, 0, log_time, log_time, &data)
}

fn import_bag(input: &FlightInput, format: Format, s: &PoseSources, out: &mut LogWriter) -> Result<ImportReport> {
    let mut map = TopicMap::default().with_bodies(s.body_a.clone(), s.body_b.clone()).with_frame(s.frame.clone());
    if let Some(t) = &s.topic_a {
        map = map.with_topic(Stream::PoseA, t.clone());
    }
    if let Some(t) = &s.topic_b {
        map = map.with_topic(Stream::PoseB, t.clone());
    }
    // Our own /tf is rewritten from the poses, not copied.
    let copied: Vec<Stream> = Stream::ALL.into_iter().filter(|s| *s != Stream::Tf).collect();
    let mut reader = FlightReader::open_input(input, map)?.only_streams(&copied);
    let mut r = ImportReport {
        format,
        poses_a: 0,
        poses_b: 0,
        other: 0,
        dropouts_a: 0,
        dropouts_b: 0,
        source_a: s.body_a.clone().or(s.topic_a.clone()).unwrap_or_else(|| topics::POSE_A.into()),
        source_b: s.body_b.clone().or(s.topic_b.clone()).unwrap_or_else(|| topics::POSE_B.into()),
        damage: Damage::default(),
    };
    for entry in reader.by_ref() {
        let Some(stream) = entry.stream else { continue };
        match (stream, &entry.message) {
            (Stream::PoseA | Stream::PoseB, Message::Pose(p)) => {
                let b = stream == Stream::PoseB;
                if !crate::info::pose_is_finite(&p.pose) {
                    *(if b { &mut r.dropouts_b } else { &mut r.dropouts_a }) += 1;
                    continue;
                }
                write_pose(out, b, p, entry.log_time_ns)?;
                *(if b { &mut r.poses_b } else { &mut r.poses_a }) += 1;
            }
            (_, m) => {
                copy_message(out, stream.topic(), m, entry.log_time_ns)?;
                r.other += 1;
            }
        }
    }
    if let Some(e) = reader.take_error() {
        return Err(e);
    }
    r.damage = reader.damage().clone();
    for (n, what, name) in [(r.poses_a, "A", &r.source_a), (r.poses_b, "B", &r.source_b)] {
        if n == 0 {
            return Err(RecordError::MissingTopic {
                path: input.path().to_path_buf(),
                topic: format!("{name} (poses of {what})"),
                present: reader.raw().topics_line(),
            });
        }
    }
    Ok(r)
}

fn copy_message(out: &mut LogWriter, topic: &str, m: &Message, t: u64) -> Result<()> {
    match m {
        Message::Pose(x) => write_msg(out, topic, x, t),
        Message::Point(x) => write_msg(out, topic, x, t),
        Message::Transform(x) => write_msg(out, topic, &**x, t),
        Message::Tf(x) => write_msg(out, topic, x, t),
        Message::CatenarySetpoint(x) => write_msg(out, topic, &**x, t),
        Message::QuadSetpoint(x) => write_msg(out, topic, &**x, t),
        Message::CatenaryState(x) => write_msg(out, topic, &**x, t),
        Message::QuadControl(x) => write_msg(out, topic, &**x, t),
        Message::NamedPoses(x) => write_msg(out, topic, x, t),
        Message::Marker(x) => write_msg(out, topic, &**x, t),
    }
}
