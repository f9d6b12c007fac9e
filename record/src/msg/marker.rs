//! `visualization_msgs/msg/Marker` as ROS 2 Jazzy defines it (Humble has the
//! same fields; Jazzy adds only the constant `ARROW_STRIP = 12`), with the
//! types it nests: what RViz and Foxglove draw. catbench writes the cable as
//! a `LINE_STRIP` (see `Marker::cable` in `convert.rs`).

use serde::{Deserialize, Serialize};

use super::{Header, Point, Pose, Vector3};

/// `std_msgs/msg/ColorRGBA`: red, green, blue, alpha in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRgba {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

/// `builtin_interfaces/msg/Duration`: seconds and nanoseconds in [0, 10⁹).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

/// `sensor_msgs/msg/CompressedImage` (Jazzy: header, format, data).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UvCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`: an embedded mesh.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker`, field for field (the CDR layout).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    /// Namespace; with `id`, names the object (a later marker replaces it).
    pub ns: String,
    pub id: i32,
    /// `Marker::LINE_STRIP`, …
    #[serde(rename = "type")]
    pub kind: i32,
    /// `Marker::ADD` (add or modify), `DELETE`, `DELETEALL`.
    pub action: i32,
    pub pose: Pose,
    /// For a `LINE_STRIP`, `scale.x` is the line width, metres.
    pub scale: Vector3,
    pub color: ColorRgba,
    /// How long the object lasts; zero is forever (until replaced).
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    /// Empty, or one per point.
    pub colors: Vec<ColorRgba>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UvCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// `type`: a line through `points`, in order.
    pub const LINE_STRIP: i32 = 4;
    /// `action`: add the object, or replace the one of the same `ns` and `id`.
    pub const ADD: i32 = 0;
}
