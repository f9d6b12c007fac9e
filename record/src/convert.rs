//! Conversions between the wire messages and the `catenary` crate's values.
//! Vectors convert exactly; attitudes go through a unit quaternion (a rotation
//! matrix → quaternion → matrix round trip is exact to about 1e-16).

use catenary::Vec3;
use nalgebra::{Quaternion as NQuaternion, Rotation3, UnitQuaternion};

use crate::msg::{self, Header, Point, Quaternion, Vector3};

impl From<Vec3> for Point {
    fn from(v: Vec3) -> Self {
        Point { x: v.x, y: v.y, z: v.z }
    }
}
impl From<Point> for Vec3 {
    fn from(p: Point) -> Self {
        Vec3::new(p.x, p.y, p.z)
    }
}
impl From<Vec3> for Vector3 {
    fn from(v: Vec3) -> Self {
        Vector3 { x: v.x, y: v.y, z: v.z }
    }
}
impl From<Vector3> for Vec3 {
    fn from(p: Vector3) -> Self {
        Vec3::new(p.x, p.y, p.z)
    }
}
impl From<UnitQuaternion<f64>> for Quaternion {
    fn from(q: UnitQuaternion<f64>) -> Self {
        Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }
    }
}
impl From<Rotation3<f64>> for Quaternion {
    fn from(r: Rotation3<f64>) -> Self {
        UnitQuaternion::from_rotation_matrix(&r).into()
    }
}
impl Quaternion {
    /// The normalised attitude; `None` if any component is not finite or the
    /// norm is zero (mocap marks occluded orientations with NaN).
    pub fn to_unit(&self) -> Option<UnitQuaternion<f64>> {
        let q = NQuaternion::new(self.w, self.x, self.y, self.z);
        let n = q.norm();
        (n.is_finite() && n > 0.0).then(|| UnitQuaternion::from_quaternion(q))
    }
}

impl msg::CatenarySetpoint {
    /// The wire message for a catenary setpoint stamped `header`.
    pub fn new(header: Header, sp: &catenary::CatenarySetpoint) -> Self {
        msg::CatenarySetpoint {
            header,
            lowest_point: sp.lowest_point.into(),
            velocity: sp.velocity.into(),
            acceleration: sp.acceleration.into(),
            yaw: sp.yaw,
            yaw_rate: sp.yaw_rate,
            yaw_accel: sp.yaw_accel,
            half_span: sp.half_span,
            half_span_rate: sp.half_span_rate,
            half_span_accel: sp.half_span_accel,
        }
    }
}
impl From<&msg::CatenarySetpoint> for catenary::CatenarySetpoint {
    fn from(m: &msg::CatenarySetpoint) -> Self {
        catenary::CatenarySetpoint {
            lowest_point: m.lowest_point.into(),
            velocity: m.velocity.into(),
            acceleration: m.acceleration.into(),
            yaw: m.yaw,
            yaw_rate: m.yaw_rate,
            yaw_accel: m.yaw_accel,
            half_span: m.half_span,
            half_span_rate: m.half_span_rate,
            half_span_accel: m.half_span_accel,
        }
    }
}

impl msg::QuadSetpoint {
    /// The wire message for a quadrotor setpoint stamped `header`.
    pub fn new(header: Header, sp: &catenary::QuadSetpoint) -> Self {
        msg::QuadSetpoint { header, position: sp.position.into(), velocity: sp.velocity.into(), acceleration: sp.acceleration.into(), yaw: sp.yaw }
    }
}
impl msg::QuadSetpoint {
    /// A planner's pose setpoint (`geometry_msgs/PoseStamped`, as a lab's
    /// planner publishes it) as a quadrotor setpoint: its header and
    /// position as they came, the yaw of its orientation (radians, of any
    /// non-zero quaternion; NaN if the orientation is not finite or zero),
    /// no velocity or acceleration (a pose says none).
    pub fn from_pose(p: &msg::PoseStamped) -> Self {
        let yaw = p.pose.orientation.to_unit().map_or(f64::NAN, |q| q.euler_angles().2);
        msg::QuadSetpoint { header: p.header.clone(), position: p.pose.position, velocity: Vector3::default(), acceleration: Vector3::default(), yaw }
    }
}
impl msg::PoseStamped {
    /// A quadrotor setpoint as a pose, for a ROS node that takes pose
    /// setpoints: its header and position as they are, orientation the
    /// rotation by its yaw about z (velocity and acceleration have no place in a pose).
    pub fn from_setpoint(s: &msg::QuadSetpoint) -> Self {
        let orientation = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), s.yaw).into();
        msg::PoseStamped { header: s.header.clone(), pose: msg::Pose { position: s.position, orientation } }
    }
}
impl From<&msg::QuadSetpoint> for catenary::QuadSetpoint {
    fn from(m: &msg::QuadSetpoint) -> Self {
        catenary::QuadSetpoint { position: m.position.into(), velocity: m.velocity.into(), acceleration: m.acceleration.into(), yaw: m.yaw }
    }
}

impl msg::QuadControl {
    /// The wire message for a controller output stamped `header`.
    pub fn new(header: Header, c: &catenary::ControlOutput) -> Self {
        msg::QuadControl {
            header,
            force_desired: c.force_desired.into(),
            thrust: c.thrust,
            attitude_desired: c.attitude_desired.into(),
            cable_compensation: c.cable_compensation.into(),
        }
    }
}
impl From<&msg::QuadControl> for catenary::ControlOutput {
    /// A non-finite or zero attitude quaternion becomes the identity.
    fn from(m: &msg::QuadControl) -> Self {
        let attitude = m.attitude_desired.to_unit().unwrap_or_else(UnitQuaternion::identity);
        catenary::ControlOutput {
            force_desired: m.force_desired.into(),
            thrust: m.thrust,
            attitude_desired: attitude.to_rotation_matrix(),
            cable_compensation: m.cable_compensation.into(),
        }
    }
}

impl msg::CatenaryState {
    /// The wire message for an estimate, its curve sampled at `curve_points`
    /// points from A to B (`Shape::sample`: the ends and the lowest point among them).
    pub fn new(header: Header, e: &catenary::Estimate, curve_points: usize) -> Self {
        Self::with_curve(header, e, &e.shape.sample(curve_points))
    }

    /// [`msg::CatenaryState::new`] with its curve given (the drawn cable,
    /// e.g. the loaded one when a load hangs), metres, from A to B.
    pub fn with_curve(header: Header, e: &catenary::Estimate, curve: &[Vec3]) -> Self {
        msg::CatenaryState {
            header,
            a: e.a,
            half_span: e.half_span,
            yaw: e.yaw,
            lowest_point: e.lowest_point.into(),
            sag: e.sag,
            vertex_inside: e.vertex_inside,
            force_a: e.force_a.into(),
            force_b: e.force_b.into(),
            curve: curve.iter().map(|p| Point::from(*p)).collect(),
        }
    }
}

impl msg::Marker {
    /// The cable marker's namespace and id: one object, which each message replaces.
    pub const CABLE_NS: &'static str = "catenary";
    pub const CABLE_ID: i32 = 0;
    /// The drawn cable's line width, metres (the Rerun strip's diameter).
    pub const CABLE_WIDTH_M: f64 = 0.016;
    /// The estimate's green, as in the Rerun scene.
    pub const CABLE_COLOR: msg::ColorRgba = msg::ColorRgba { r: 40.0 / 255.0, g: 200.0 / 255.0, b: 90.0 / 255.0, a: 1.0 };

    /// The cable as RViz and Foxglove draw it: a `LINE_STRIP` through
    /// `curve` (metres, in `header.frame_id`, from A to B; catbench passes
    /// the sampled curve, which holds the ends and the lowest point), added
    /// in namespace `catenary` with id 0 so that each message replaces the
    /// last; identity pose, `scale.x` the line width, one color, lifetime 0
    /// (until replaced), not frame-locked, no texture, text or mesh.
    pub fn cable(header: Header, curve: &[Vec3]) -> Self {
        msg::Marker {
            header,
            ns: Self::CABLE_NS.into(),
            id: Self::CABLE_ID,
            kind: Self::LINE_STRIP,
            action: Self::ADD,
            pose: msg::Pose::default(),
            scale: Vector3 { x: Self::CABLE_WIDTH_M, y: 0.0, z: 0.0 },
            color: Self::CABLE_COLOR,
            points: curve.iter().map(|p| Point::from(*p)).collect(),
            ..Default::default()
        }
    }
}

impl msg::PoseStamped {
    /// A pose at `position` (m) with `orientation`.
    pub fn new(header: Header, position: Vec3, orientation: UnitQuaternion<f64>) -> Self {
        msg::PoseStamped { header, pose: msg::Pose { position: position.into(), orientation: orientation.into() } }
    }
}

impl msg::PointStamped {
    pub fn new(header: Header, point: Vec3) -> Self {
        msg::PointStamped { header, point: point.into() }
    }
}

impl msg::PoseWithCovarianceStamped {
    /// A point (m) with its 3×3 position covariance (m²): identity
    /// orientation, and zero in the rotation rows and columns (the point has
    /// no orientation to be uncertain about).
    pub fn point(header: Header, point: Vec3, covariance: &nalgebra::Matrix3<f64>) -> Self {
        let mut c = [0.0; 36];
        for i in 0..3 {
            for j in 0..3 {
                c[6 * i + j] = covariance[(i, j)];
            }
        }
        msg::PoseWithCovarianceStamped {
            header,
            pose: msg::PoseWithCovariance {
                pose: msg::Pose { position: point.into(), orientation: msg::Quaternion::default() },
                covariance: msg::Covariance6(c),
            },
        }
    }
}

impl msg::TransformStamped {
    /// The transform parent → child that places the child at `pose`.
    pub fn from_pose(header: Header, child_frame_id: impl Into<String>, pose: &msg::Pose) -> Self {
        let p = pose.position;
        msg::TransformStamped {
            header,
            child_frame_id: child_frame_id.into(),
            transform: msg::Transform { translation: Vector3 { x: p.x, y: p.y, z: p.z }, rotation: pose.orientation },
        }
    }
    /// The child's pose in the parent frame.
    pub fn pose(&self) -> msg::PoseStamped {
        let t = self.transform.translation;
        msg::PoseStamped { header: self.header.clone(), pose: msg::Pose { position: Point { x: t.x, y: t.y, z: t.z }, orientation: self.transform.rotation } }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setpoints_convert_both_ways_exactly() {
        let sp = catenary::CatenarySetpoint {
            lowest_point: Vec3::new(0.1, -0.2, 0.7),
            velocity: Vec3::new(1.0, 2.0, 3.0),
            acceleration: Vec3::new(-1.5, 0.25, 9.0),
            yaw: 0.3,
            yaw_rate: -0.1,
            yaw_accel: 0.01,
            half_span: 0.4,
            half_span_rate: 0.02,
            half_span_accel: -0.003,
        };
        let m = msg::CatenarySetpoint::new(Header::new(5, "world"), &sp);
        assert_eq!(catenary::CatenarySetpoint::from(&m), sp);
        let q = catenary::QuadSetpoint { position: Vec3::new(1.0, 2.0, 3.0), velocity: Vec3::x(), acceleration: Vec3::y(), yaw: 0.5 };
        assert_eq!(catenary::QuadSetpoint::from(&msg::QuadSetpoint::new(Header::default(), &q)), q);
    }

    /// A planner's pose setpoint and back: header and position as they
    /// came, the yaw of the orientation (against ψ = atan2(2(wz + xy),
    /// 1 − 2(y² + z²)) of the unit quaternion written out by hand).
    #[test]
    fn pose_setpoints_keep_their_position_and_yaw() {
        let (half, tilt) = (0.6_f64 / 2.0, 0.2_f64 / 2.0);
        // Rz(0.6)·Rx(0.2): a yaw of 0.6 with some roll, not normalised (×2).
        let q = Quaternion {
            x: 2.0 * half.cos() * tilt.sin(),
            y: 2.0 * half.sin() * tilt.sin(),
            z: 2.0 * half.sin() * tilt.cos(),
            w: 2.0 * half.cos() * tilt.cos(),
        };
        let p = msg::PoseStamped { header: Header::new(7, "world"), pose: msg::Pose { position: Point { x: 0.1, y: -2.5, z: 1e-300 }, orientation: q } };
        let s = msg::QuadSetpoint::from_pose(&p);
        assert_eq!((s.header.clone(), s.position, s.velocity, s.acceleration), (p.header.clone(), p.pose.position, Vector3::default(), Vector3::default()));
        let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        let (x, y, z, w) = (q.x / n, q.y / n, q.z / n, q.w / n);
        assert!((s.yaw - (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))).abs() < 1e-15 && (s.yaw - 0.6).abs() < 1e-15);
        let back = msg::PoseStamped::from_setpoint(&s);
        assert_eq!((back.header.clone(), back.pose.position), (p.header.clone(), p.pose.position));
        assert!((msg::QuadSetpoint::from_pose(&back).yaw - 0.6).abs() < 1e-15);
        let nan = msg::PoseStamped { pose: msg::Pose { orientation: Quaternion { x: f64::NAN, ..Default::default() }, ..p.pose }, ..p };
        assert!(msg::QuadSetpoint::from_pose(&nan).yaw.is_nan(), "no yaw from a NaN orientation");
    }

    /// The cable marker's CDR, offsets worked out by hand from the CDR rules
    /// (alignment to the primitive's size from after the 4-byte header;
    /// strings as a length with the NUL, then the bytes and the NUL; an
    /// empty string is 1 then a NUL) over Jazzy's field list, and decoded back.
    #[test]
    fn cable_marker_cdr_layout() {
        let curve: Vec<Vec3> = (0..16).map(|i| Vec3::new(0.5 * i as f64, -1.0, 1.25)).collect();
        let m = msg::Marker::cable(Header::new(1_500_000_000, "world"), &curve);
        let bytes = crate::cdr::encode(&m).unwrap();
        assert_eq!(bytes.len(), 4 + 233 + 24 * 16);
        let at = |o: usize, n: usize| &bytes[4 + o..4 + o + n];
        let u32_at = |o: usize| u32::from_le_bytes(at(o, 4).try_into().unwrap());
        let f64_at = |o: usize| f64::from_le_bytes(at(o, 8).try_into().unwrap());
        assert_eq!((u32_at(0), u32_at(4), u32_at(8), at(12, 6)), (1, 500_000_000, 6, &b"world\0"[..]));
        assert_eq!((u32_at(20), at(24, 9)), (9, &b"catenary\0"[..]));
        assert_eq!((u32_at(36), u32_at(40), u32_at(44)), (0, 4, 0), "id, LINE_STRIP, ADD");
        assert_eq!((0..7).map(|k| f64_at(48 + 8 * k)).collect::<Vec<_>>(), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], "identity pose");
        assert_eq!((f64_at(104), f64_at(112), f64_at(120)), (0.016, 0.0, 0.0), "scale.x: the line width");
        assert_eq!(f32::from_le_bytes(at(140, 4).try_into().unwrap()), 1.0, "opaque");
        assert_eq!((u32_at(144), u32_at(148), at(152, 1)), (0, 0, &[0u8][..]), "lifetime 0, not frame-locked");
        assert_eq!((u32_at(156), f64_at(160 + 24 * 3), f64_at(160 + 24 * 15 + 16)), (16, 1.5, 1.25), "the points");
        let tail = 160 + 24 * 16;
        assert_eq!(u32_at(tail), 0, "no colors");
        // Empty: a string is [1, 0, 0, 0, NUL], a sequence [0, 0, 0, 0]; pad to 4 before each.
        let (string, seq, pad): (&[u8], &[u8], &[u8]) = (&[1, 0, 0, 0, 0], &[0, 0, 0, 0], &[0, 0, 0]);
        let rest = [
            string, // texture_resource
            pad,
            &[0; 8],
            string,
            pad,
            string,
            pad,
            seq,    // texture: header (stamp, frame_id), format, data
            seq,    // uv_coordinates
            string, // text
            pad,
            string, // mesh_resource
            pad,
            string,
            pad,
            seq,  // mesh_file: filename, data
            &[0], // mesh_use_embedded_materials
        ];
        assert_eq!(&bytes[4 + tail + 4..], rest.concat());
        assert_eq!(crate::cdr::decode::<msg::Marker>(&bytes).unwrap(), m);
    }

    #[test]
    fn attitude_survives_the_quaternion_round_trip() {
        let r = Rotation3::from_euler_angles(0.1, -0.4, 2.0);
        let c = catenary::ControlOutput { force_desired: Vec3::z(), thrust: 0.3, attitude_desired: r, cable_compensation: Vec3::x() };
        let back = catenary::ControlOutput::from(&msg::QuadControl::new(Header::default(), &c));
        assert!((back.attitude_desired.matrix() - r.matrix()).abs().max() < 1e-15);
        assert_eq!(back.thrust, c.thrust);
    }

    #[test]
    fn nan_orientation_is_not_a_unit_quaternion() {
        assert!(Quaternion { x: f64::NAN, y: 0.0, z: 0.0, w: 1.0 }.to_unit().is_none());
        assert!(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 0.0 }.to_unit().is_none());
    }
}
