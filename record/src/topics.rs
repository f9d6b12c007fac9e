//! The topics of a catbench log, their message types, and the mapping that
//! lets a foreign bag's topics (or `/tf` child frames, or NamedPoseArray
//! bodies) stand in for them. Documented in `docs/FORMAT.md`.

use std::collections::HashMap;

/// Mocap pose of quadrotor A (`geometry_msgs/msg/PoseStamped`, frame `world`).
pub const POSE_A: &str = "/cf_a/pose";
/// Mocap pose of quadrotor B.
pub const POSE_B: &str = "/cf_b/pose";
/// world → `cf_a`, world → `cf_b` (`tf2_msgs/msg/TFMessage`).
pub const TF: &str = "/tf";
/// Desired catenary state (`catenary_msgs/msg/CatenarySetpoint`).
pub const CATENARY_SETPOINT: &str = "/catenary/setpoint";
/// Desired state of A and B (`catenary_msgs/msg/QuadSetpoint`).
pub const SETPOINT_A: &str = "/cf_a/setpoint";
pub const SETPOINT_B: &str = "/cf_b/setpoint";
/// Estimated cable (`catenary_msgs/msg/CatenaryState`).
pub const CATENARY_STATE: &str = "/catenary/state";
/// Estimated and desired lowest point (`geometry_msgs/msg/PointStamped`).
pub const LOWEST_POINT: &str = "/catenary/lowest_point";
pub const LOWEST_POINT_DESIRED: &str = "/catenary/lowest_point_desired";
/// The estimated lowest point with its first-order position covariance
/// (`geometry_msgs/msg/PoseWithCovarianceStamped`; written by `replay --mcap`).
pub const LOWEST_POINT_COVARIANCE: &str = "/catenary/lowest_point_covariance";
/// The estimated cable as a line strip for RViz and Foxglove
/// (`visualization_msgs/msg/Marker`, frame `world`; see `msg::Marker::cable`).
pub const CATENARY_MARKER: &str = "/catenary/marker";
/// Controller outputs of A and B (`catenary_msgs/msg/QuadControl`).
pub const CONTROL_A: &str = "/cf_a/control";
pub const CONTROL_B: &str = "/cf_b/control";
/// Simulator ground truth: true lowest point, true poses, true cable.
pub const SIM_LOWEST_POINT: &str = "/sim/lowest_point";
pub const SIM_POSE_A: &str = "/sim/cf_a/pose";
pub const SIM_POSE_B: &str = "/sim/cf_b/pose";
pub const SIM_CABLE: &str = "/sim/cable";
/// Simulator ground truth: where the load hangs on the cable (`PointStamped`,
/// only while the cable carries some of its weight).
pub const SIM_HOOK: &str = "/sim/hook";

/// Frame names: the world frame and the bodies' child frames in `/tf`.
pub const WORLD_FRAME: &str = "world";
pub const FRAME_A: &str = "cf_a";
pub const FRAME_B: &str = "cf_b";

/// Name of the MCAP metadata record holding the flight parameters.
pub const METADATA_NAME: &str = "catbench";

/// A logical stream of a flight, whatever topic carries it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stream {
    PoseA,
    PoseB,
    Tf,
    CatenarySetpoint,
    SetpointA,
    SetpointB,
    CatenaryState,
    LowestPoint,
    LowestPointDesired,
    ControlA,
    ControlB,
    SimLowestPoint,
    SimPoseA,
    SimPoseB,
    SimCable,
    SimHook,
}

impl Stream {
    pub const ALL: [Stream; 16] = [
        Stream::PoseA,
        Stream::PoseB,
        Stream::Tf,
        Stream::CatenarySetpoint,
        Stream::SetpointA,
        Stream::SetpointB,
        Stream::CatenaryState,
        Stream::LowestPoint,
        Stream::LowestPointDesired,
        Stream::ControlA,
        Stream::ControlB,
        Stream::SimLowestPoint,
        Stream::SimPoseA,
        Stream::SimPoseB,
        Stream::SimCable,
        Stream::SimHook,
    ];

    /// The default topic.
    pub fn topic(self) -> &'static str {
        match self {
            Stream::PoseA => POSE_A,
            Stream::PoseB => POSE_B,
            Stream::Tf => TF,
            Stream::CatenarySetpoint => CATENARY_SETPOINT,
            Stream::SetpointA => SETPOINT_A,
            Stream::SetpointB => SETPOINT_B,
            Stream::CatenaryState => CATENARY_STATE,
            Stream::LowestPoint => LOWEST_POINT,
            Stream::LowestPointDesired => LOWEST_POINT_DESIRED,
            Stream::ControlA => CONTROL_A,
            Stream::ControlB => CONTROL_B,
            Stream::SimLowestPoint => SIM_LOWEST_POINT,
            Stream::SimPoseA => SIM_POSE_A,
            Stream::SimPoseB => SIM_POSE_B,
            Stream::SimCable => SIM_CABLE,
            Stream::SimHook => SIM_HOOK,
        }
    }

    /// The ROS message type the stream carries.
    pub fn message_type(self) -> &'static str {
        match self {
            Stream::PoseA | Stream::PoseB | Stream::SimPoseA | Stream::SimPoseB => "geometry_msgs/msg/PoseStamped",
            Stream::Tf => "tf2_msgs/msg/TFMessage",
            Stream::CatenarySetpoint => "catenary_msgs/msg/CatenarySetpoint",
            Stream::SetpointA | Stream::SetpointB => "catenary_msgs/msg/QuadSetpoint",
            Stream::CatenaryState | Stream::SimCable => "catenary_msgs/msg/CatenaryState",
            Stream::LowestPoint | Stream::LowestPointDesired | Stream::SimLowestPoint | Stream::SimHook => "geometry_msgs/msg/PointStamped",
            Stream::ControlA | Stream::ControlB => "catenary_msgs/msg/QuadControl",
        }
    }
}

/// Which topics carry which streams when reading a log or a foreign bag.
/// By default every stream is on its default topic. `body_a`/`body_b` name a
/// `/tf` child frame or a NamedPoseArray entry whose poses become A's or B's
/// (used when the bag has no PoseStamped topic per body).
#[derive(Debug, Clone, PartialEq)]
pub struct TopicMap {
    topics: HashMap<String, Stream>,
    pub body_a: Option<String>,
    pub body_b: Option<String>,
    /// The `/tf` frame bodies are expressed in (`None`: the tree's root).
    pub frame: Option<String>,
}

impl Default for TopicMap {
    fn default() -> Self {
        TopicMap { topics: Stream::ALL.iter().map(|s| (s.topic().to_string(), *s)).collect(), body_a: None, body_b: None, frame: None }
    }
}

impl TopicMap {
    /// Carry `stream` on `topic` instead of its default topic.
    pub fn with_topic(mut self, stream: Stream, topic: impl Into<String>) -> Self {
        self.topics.retain(|_, s| *s != stream);
        self.topics.insert(topic.into(), stream);
        self
    }
    /// Take A's and B's poses from `/tf` child frames or NamedPoseArray names.
    pub fn with_bodies(mut self, body_a: Option<String>, body_b: Option<String>) -> Self {
        self.body_a = body_a;
        self.body_b = body_b;
        self
    }
    /// Express `/tf` bodies in `frame` rather than in the tree's root.
    pub fn with_frame(mut self, frame: Option<String>) -> Self {
        self.frame = frame;
        self
    }
    /// The stream a topic carries, if any.
    pub fn stream_of(&self, topic: &str) -> Option<Stream> {
        self.topics.get(topic).copied()
    }
    /// The topic a stream is read from.
    pub fn topic_of(&self, stream: Stream) -> Option<&str> {
        self.topics.iter().find(|(_, s)| **s == stream).map(|(t, _)| t.as_str())
    }
    /// The pose stream a named body (tf child frame / NamedPose name) feeds.
    pub fn stream_of_body(&self, name: &str) -> Option<Stream> {
        if self.body_a.as_deref() == Some(name) {
            Some(Stream::PoseA)
        } else if self.body_b.as_deref() == Some(name) {
            Some(Stream::PoseB)
        } else {
            None
        }
    }
}
