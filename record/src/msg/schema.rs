//! The `ros2msg` schema texts: each type's `.msg` definition followed by every
//! type it depends on, each after a line of 80 `=` and `MSG: pkg/Type`,
//! the way rosbag2 embeds them in MCAP. The `MSG:` lines name dependencies
//! `pkg/Type` (as the fields do), not `pkg/msg/Type`: Rerun 0.36's importer
//! resolves only that form, while mcap-ros2-support and rosbags accept both. The standard types' texts are the ROS 2
//! definitions (comments shortened); the `catenary_msgs` ones are ours.

use std::collections::HashMap;
use std::sync::OnceLock;

/// (type, `.msg` text, dependencies in order of first use).
const DEFINITIONS: &[(&str, &str, &[&str])] = &[
    ("builtin_interfaces/msg/Time", "# Time since the Unix epoch.\nint32 sec\nuint32 nanosec\n", &[]),
    (
        "std_msgs/msg/Header",
        "# Standard metadata for higher-level stamped data types.\nbuiltin_interfaces/Time stamp\nstring frame_id\n",
        &["builtin_interfaces/msg/Time"],
    ),
    ("geometry_msgs/msg/Point", "# Position in free space.\nfloat64 x\nfloat64 y\nfloat64 z\n", &[]),
    ("geometry_msgs/msg/Vector3", "# A vector in free space.\nfloat64 x\nfloat64 y\nfloat64 z\n", &[]),
    ("geometry_msgs/msg/Quaternion", "# An orientation in free space in quaternion form.\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", &[]),
    (
        "geometry_msgs/msg/Pose",
        "# A pose in free space: position and orientation.\nPoint position\nQuaternion orientation\n",
        &["geometry_msgs/msg/Point", "geometry_msgs/msg/Quaternion"],
    ),
    (
        "geometry_msgs/msg/PoseStamped",
        "# A Pose with reference coordinate frame and timestamp\nstd_msgs/Header header\nPose pose\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Pose"],
    ),
    (
        "geometry_msgs/msg/PointStamped",
        "# This represents a Point with reference coordinate frame and timestamp\nstd_msgs/Header header\nPoint point\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Point"],
    ),
    (
        "geometry_msgs/msg/PoseWithCovariance",
        "# A pose in free space with uncertainty.\nPose pose\n# Row-major 6x6 covariance over (x, y, z, rotation about X, Y, Z).\nfloat64[36] covariance\n",
        &["geometry_msgs/msg/Pose"],
    ),
    (
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "# An estimated pose with a reference coordinate frame and timestamp.\nstd_msgs/Header header\nPoseWithCovariance pose\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/PoseWithCovariance"],
    ),
    (
        "geometry_msgs/msg/Transform",
        "# The transform between two coordinate frames.\nVector3 translation\nQuaternion rotation\n",
        &["geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion"],
    ),
    (
        "geometry_msgs/msg/TransformStamped",
        "# The transform from header.frame_id to child_frame_id.\nstd_msgs/Header header\nstring child_frame_id\nTransform transform\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Transform"],
    ),
    ("tf2_msgs/msg/TFMessage", "geometry_msgs/TransformStamped[] transforms\n", &["geometry_msgs/msg/TransformStamped"]),
    (
        "catenary_msgs/msg/CatenarySetpoint",
        "# Desired state of a cable carried by two quadrotors.\n\
std_msgs/Header header\n\
geometry_msgs/Point lowest_point        # x_C, m, world frame\n\
geometry_msgs/Vector3 velocity          # of x_C, m/s\n\
geometry_msgs/Vector3 acceleration      # of x_C, m/s^2\n\
float64 yaw                             # psi, rad\n\
float64 yaw_rate                        # rad/s\n\
float64 yaw_accel                       # rad/s^2\n\
float64 half_span                       # s, half the horizontal distance between the ends, m\n\
float64 half_span_rate                  # m/s\n\
float64 half_span_accel                 # m/s^2\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Point", "geometry_msgs/msg/Vector3"],
    ),
    (
        "catenary_msgs/msg/QuadSetpoint",
        "# Desired state of one quadrotor.\n\
std_msgs/Header header\n\
geometry_msgs/Point position            # m, world frame\n\
geometry_msgs/Vector3 velocity          # m/s\n\
geometry_msgs/Vector3 acceleration      # m/s^2\n\
float64 yaw                             # rad\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Point", "geometry_msgs/msg/Vector3"],
    ),
    (
        "catenary_msgs/msg/CatenaryState",
        "# Estimated (or true) state of the cable.\n\
std_msgs/Header header\n\
float64 a                               # catenary parameter, m\n\
float64 half_span                       # s, m\n\
float64 yaw                             # psi, rad\n\
geometry_msgs/Point lowest_point        # m, world frame\n\
float64 sag                             # m\n\
bool vertex_inside                      # the vertex lies between the two ends\n\
geometry_msgs/Vector3 force_a           # force of the cable on quadrotor A, N, world frame\n\
geometry_msgs/Vector3 force_b           # force of the cable on quadrotor B, N, world frame\n\
geometry_msgs/Point[] curve             # the cable sampled from A to B, m\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Point", "geometry_msgs/msg/Vector3"],
    ),
    (
        "catenary_msgs/msg/QuadControl",
        "# Output of a quadrotor's position controller.\n\
std_msgs/Header header\n\
geometry_msgs/Vector3 force_desired     # f^d, N, world frame\n\
float64 thrust                          # collective thrust, N\n\
geometry_msgs/Quaternion attitude_desired  # R^d\n\
geometry_msgs/Vector3 cable_compensation   # N, world frame\n",
        &["std_msgs/msg/Header", "geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion"],
    ),
    ("std_msgs/msg/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", &[]),
    (
        "builtin_interfaces/msg/Duration",
        "# Duration defines a period between two time points.\nint32 sec\n# Nanoseconds in [0, 1e9), added to the seconds.\nuint32 nanosec\n",
        &[],
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "# This message contains a compressed image.\n\
std_msgs/Header header # acquisition time and optical frame of the image\n\
string format          # e.g. jpeg, png, or \"ORIG_PIXFMT; CODEC compressed [COMPRESSED_PIXFMT]\"\n\
uint8[] data           # Compressed image buffer\n",
        &["std_msgs/msg/Header"],
    ),
    (
        "visualization_msgs/msg/UVCoordinate",
        "# Location of the pixel as a ratio of the width of a 2D texture.\n# Values should be in range: [0.0-1.0].\nfloat32 u\nfloat32 v\n",
        &[],
    ),
    (
        "visualization_msgs/msg/MeshFile",
        "# Used to send raw mesh files.\n\
# The filename is used for both debug purposes and to provide a file extension\n\
# for whatever parser is used.\n\
string filename\n\
# This stores the raw text of the mesh file.\n\
uint8[] data\n",
        &[],
    ),
    (
        // ROS 2 Jazzy (Humble has the same fields, without ARROW_STRIP).
        "visualization_msgs/msg/Marker",
        "# See the RViz marker display types for how each type is drawn.\n\
int32 ARROW=0\n\
int32 CUBE=1\n\
int32 SPHERE=2\n\
int32 CYLINDER=3\n\
int32 LINE_STRIP=4\n\
int32 LINE_LIST=5\n\
int32 CUBE_LIST=6\n\
int32 SPHERE_LIST=7\n\
int32 POINTS=8\n\
int32 TEXT_VIEW_FACING=9\n\
int32 MESH_RESOURCE=10\n\
int32 TRIANGLE_LIST=11\n\
int32 ARROW_STRIP=12\n\
\n\
int32 ADD=0\n\
int32 MODIFY=0\n\
int32 DELETE=2\n\
int32 DELETEALL=3\n\
\n\
# Header for timestamp and frame id.\n\
std_msgs/Header header\n\
# Namespace in which to place the object; with id, a unique name for it.\n\
string ns\n\
# Object ID used in conjunction with the namespace for manipulating and deleting the object later.\n\
int32 id\n\
# Type of object.\n\
int32 type\n\
# Action to take: 0 add/modify, 1 (deprecated), 2 delete (ns and id), 3 delete all (in ns if any).\n\
int32 action\n\
# Pose of the object with respect the frame_id specified in the header.\n\
geometry_msgs/Pose pose\n\
# Scale of the object; 1,1,1 means default (usually 1 meter square).\n\
geometry_msgs/Vector3 scale\n\
# Color of the object; in the range: [0.0-1.0]\n\
std_msgs/ColorRGBA color\n\
# How long the object should last before being automatically deleted; 0 indicates forever.\n\
builtin_interfaces/Duration lifetime\n\
# If this marker should be frame-locked, i.e. retransformed into its frame every timestep.\n\
bool frame_locked\n\
\n\
# Only used if the type specified has some use for them (eg. POINTS, LINE_STRIP, ARROW_STRIP, etc.)\n\
geometry_msgs/Point[] points\n\
# Either empty or one per point (eg. POINTS, LINE_STRIP, etc.)\n\
std_msgs/ColorRGBA[] colors\n\
\n\
# A texture file URI for resource_retriever, or \"embedded://texture_name\".\n\
string texture_resource\n\
# The texture image, used iff texture_resource is embedded.\n\
sensor_msgs/CompressedImage texture\n\
# Location of each vertex within the texture; in the range: [0.0-1.0]\n\
UVCoordinate[] uv_coordinates\n\
\n\
# Only used for text markers\n\
string text\n\
\n\
# Only used for MESH_RESOURCE markers: a mesh URI for resource_retriever,\n\
# or \"embedded://mesh_name\" with the mesh in mesh_file.\n\
string mesh_resource\n\
MeshFile mesh_file\n\
bool mesh_use_embedded_materials\n",
        &[
            "std_msgs/msg/Header",
            "geometry_msgs/msg/Pose",
            "geometry_msgs/msg/Vector3",
            "std_msgs/msg/ColorRGBA",
            "builtin_interfaces/msg/Duration",
            "geometry_msgs/msg/Point",
            "sensor_msgs/msg/CompressedImage",
            "visualization_msgs/msg/UVCoordinate",
            "visualization_msgs/msg/MeshFile",
        ],
    ),
    ("motion_capture_tracking_interfaces/msg/NamedPose", "string name\ngeometry_msgs/Pose pose\n", &["geometry_msgs/msg/Pose"]),
    (
        "motion_capture_tracking_interfaces/msg/NamedPoseArray",
        "std_msgs/Header header\nNamedPose[] poses\n",
        &["std_msgs/msg/Header", "motion_capture_tracking_interfaces/msg/NamedPose"],
    ),
];

/// The delimiter line before each dependency: 80 `=`.
pub const DELIMITER: &str = "================================================================================";

fn definitions() -> &'static HashMap<&'static str, (&'static str, &'static [&'static str])> {
    static MAP: OnceLock<HashMap<&str, (&str, &[&str])>> = OnceLock::new();
    MAP.get_or_init(|| DEFINITIONS.iter().map(|&(n, t, d)| (n, (t, d))).collect())
}

/// The full `ros2msg` schema text of `type_name` (`pkg/msg/Type`), or `None`
/// if this crate does not define it.
pub fn schema_text(type_name: &str) -> Option<&'static str> {
    static TEXTS: OnceLock<HashMap<&str, &'static str>> = OnceLock::new();
    let texts = TEXTS.get_or_init(|| DEFINITIONS.iter().map(|&(n, _, _)| (n, &*Box::leak(compose(n).into_boxed_str()))).collect());
    texts.get(type_name).copied()
}

/// The top-level text, then every transitive dependency once, depth first.
fn compose(type_name: &str) -> String {
    let defs = definitions();
    let (text, _) = defs[type_name];
    let mut out = text.to_string();
    let mut seen = vec![type_name];
    let mut stack: Vec<&str> = defs[type_name].1.iter().rev().copied().collect();
    while let Some(dep) = stack.pop() {
        if seen.contains(&dep) {
            continue;
        }
        seen.push(dep);
        let (dep_text, dep_deps) = defs[dep];
        out.push_str(DELIMITER);
        out.push_str("\nMSG: ");
        out.push_str(&dep.replacen("/msg/", "/", 1));
        out.push('\n');
        out.push_str(dep_text);
        stack.extend(dep_deps.iter().rev().copied());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_stamped_lists_each_dependency_once_after_delimiters() {
        let text = schema_text("geometry_msgs/msg/PoseStamped").unwrap();
        let deps: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(deps, ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion"]);
        assert_eq!(text.matches(DELIMITER).count(), 5);
        assert!(text.lines().all(|l| !l.starts_with('=') || l == DELIMITER));
    }

    #[test]
    fn every_dependency_is_defined() {
        for (name, _, deps) in DEFINITIONS {
            for d in *deps {
                assert!(definitions().contains_key(d), "{name} depends on undefined {d}");
            }
        }
    }
}
