//! The ROS 2 message types of the flight log, laid out field for field as
//! their `.msg` definitions so that serde + CDR gives the wire format every
//! ROS 2 tool expects. Units: metres, m/s, m/s², radians, newtons; stamps in
//! nanoseconds since the Unix epoch (ROS `builtin_interfaces/Time` on the wire).

mod marker;
mod schema;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub use marker::{ColorRgba, CompressedImage, Duration, Marker, MeshFile, UvCoordinate};
pub use schema::schema_text;

/// A message type with its ROS 2 name and its `ros2msg` schema text.
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> {
    /// `pkg/msg/Type`, the MCAP schema name.
    const TYPE: &'static str;
    /// The `.msg` text followed by every dependency, as rosbag2 embeds it.
    fn schema() -> &'static str {
        schema_text(Self::TYPE).expect("every RosMessage has a schema")
    }
}

/// `std_msgs/msg/Header`: measurement stamp (ns since the epoch) and frame.
/// On the wire the stamp is `builtin_interfaces/Time {int32 sec, uint32 nanosec}`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    pub stamp_ns: i64,
    pub frame_id: String,
}

impl Header {
    pub fn new(stamp_ns: i64, frame_id: impl Into<String>) -> Self {
        Header { stamp_ns, frame_id: frame_id.into() }
    }
}

/// Split nanoseconds into ROS time (sec, nanosec); `None` beyond the int32 range.
pub fn ros_time(stamp_ns: i64) -> Option<(i32, u32)> {
    let sec = i32::try_from(stamp_ns.div_euclid(1_000_000_000)).ok()?;
    Some((sec, stamp_ns.rem_euclid(1_000_000_000) as u32))
}

/// Nanoseconds from ROS time; `None` if nanosec ≥ 10⁹.
pub fn from_ros_time(sec: i32, nanosec: u32) -> Option<i64> {
    (nanosec < 1_000_000_000).then(|| i64::from(sec) * 1_000_000_000 + i64::from(nanosec))
}

#[derive(Serialize, Deserialize)]
struct WireHeader<'a> {
    sec: i32,
    nanosec: u32,
    #[serde(borrow)]
    frame_id: std::borrow::Cow<'a, str>,
}

impl Serialize for Header {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (sec, nanosec) =
            ros_time(self.stamp_ns).ok_or_else(|| serde::ser::Error::custom(format!("stamp {} ns is outside ROS time (int32 seconds)", self.stamp_ns)))?;
        WireHeader { sec, nanosec, frame_id: self.frame_id.as_str().into() }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Header {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let w = WireHeader::deserialize(d)?;
        let stamp_ns = from_ros_time(w.sec, w.nanosec).ok_or_else(|| serde::de::Error::custom(format!("header stamp nanosec {} ≥ 1e9", w.nanosec)))?;
        Ok(Header { stamp_ns, frame_id: w.frame_id.into_owned() })
    }
}

/// `geometry_msgs/msg/Point`, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Vector3` (velocity, acceleration, force…; units per field).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`, x, y, z, w order (identity = w 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`: a mocap pose.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `geometry_msgs/msg/PointStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PointStamped {
    pub header: Header,
    pub point: Point,
}

/// A 6×6 covariance, row-major over (x, y, z, rotation about X, Y, Z): the
/// `float64[36] covariance` of ROS, a fixed-size array (no length on the wire).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance6(pub [f64; 36]);

impl Default for Covariance6 {
    fn default() -> Self {
        Covariance6([0.0; 36])
    }
}

impl Serialize for Covariance6 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance6 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Covariance6;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance6, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance6(out))
            }
        }
        d.deserialize_tuple(36, Visitor)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`: a pose with its covariance (m², rad²).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance6,
}

/// `geometry_msgs/msg/PoseWithCovarianceStamped`: what Foxglove and RViz
/// draw as an ellipsoid (here a point's position covariance, see
/// [`PoseWithCovarianceStamped::point`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovarianceStamped {
    pub header: Header,
    pub pose: PoseWithCovariance,
}

/// `geometry_msgs/msg/Transform`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`: parent `header.frame_id` → `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

/// `catenary_msgs/msg/CatenarySetpoint`: desired lowest point x_C (m, m/s,
/// m/s²), yaw ψ (rad, rad/s, rad/s²) and half-span s (m, m/s, m/s²).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CatenarySetpoint {
    pub header: Header,
    pub lowest_point: Point,
    pub velocity: Vector3,
    pub acceleration: Vector3,
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_accel: f64,
    pub half_span: f64,
    pub half_span_rate: f64,
    pub half_span_accel: f64,
}

/// `catenary_msgs/msg/QuadSetpoint`: desired position (m), velocity (m/s),
/// acceleration (m/s²) and yaw (rad) of one quadrotor.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct QuadSetpoint {
    pub header: Header,
    pub position: Point,
    pub velocity: Vector3,
    pub acceleration: Vector3,
    pub yaw: f64,
}

/// `catenary_msgs/msg/CatenaryState`: the estimated (or true) cable: a (m),
/// half-span s (m), yaw ψ (rad), lowest point (m), sag (m), whether the vertex
/// lies between the ends, the force of the cable on A and on B (N, world) and
/// the curve sampled as points (m).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CatenaryState {
    pub header: Header,
    pub a: f64,
    pub half_span: f64,
    pub yaw: f64,
    pub lowest_point: Point,
    pub sag: f64,
    pub vertex_inside: bool,
    pub force_a: Vector3,
    pub force_b: Vector3,
    pub curve: Vec<Point>,
}

/// `catenary_msgs/msg/QuadControl`: the position controller's output: desired
/// force f^d (N, world), collective thrust (N), desired attitude R^d, and the
/// cable-force compensation term (N).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct QuadControl {
    pub header: Header,
    pub force_desired: Vector3,
    pub thrust: f64,
    pub attitude_desired: Quaternion,
    pub cable_compensation: Vector3,
}

/// `motion_capture_tracking_interfaces/msg/NamedPose`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NamedPose {
    pub name: String,
    pub pose: Pose,
}

/// `motion_capture_tracking_interfaces/msg/NamedPoseArray` (Crazyswarm2's `poses`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct NamedPoseArray {
    pub header: Header,
    pub poses: Vec<NamedPose>,
}

macro_rules! ros_message {
    ($($t:ty => $name:literal),* $(,)?) => {
        $(impl RosMessage for $t { const TYPE: &'static str = $name; })*
        /// Every message type this crate writes or reads, by ROS name.
        pub const MESSAGE_TYPES: &[&str] = &[$($name),*];
    };
}

ros_message! {
    PoseStamped => "geometry_msgs/msg/PoseStamped",
    PointStamped => "geometry_msgs/msg/PointStamped",
    PoseWithCovarianceStamped => "geometry_msgs/msg/PoseWithCovarianceStamped",
    TransformStamped => "geometry_msgs/msg/TransformStamped",
    TfMessage => "tf2_msgs/msg/TFMessage",
    CatenarySetpoint => "catenary_msgs/msg/CatenarySetpoint",
    QuadSetpoint => "catenary_msgs/msg/QuadSetpoint",
    CatenaryState => "catenary_msgs/msg/CatenaryState",
    QuadControl => "catenary_msgs/msg/QuadControl",
    NamedPoseArray => "motion_capture_tracking_interfaces/msg/NamedPoseArray",
    Marker => "visualization_msgs/msg/Marker",
}
