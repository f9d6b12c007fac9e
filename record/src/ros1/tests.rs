use super::*;
use crate::msg::{Header, Point, Pose, Quaternion};

const SEP: &str = "================================================================================\n";

fn header_def() -> String {
    format!("{SEP}MSG: std_msgs/Header\n# sequence ID\nuint32 seq\ntime stamp\nstring frame_id\n")
}
fn point_def() -> String {
    format!("{SEP}MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n")
}
fn quat_def() -> String {
    format!("{SEP}MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n")
}
fn pose_stamped_def(pose_fields: &str) -> String {
    format!("Header header\nPose pose\n{}{SEP}MSG: geometry_msgs/Pose\n{pose_fields}{}{}", header_def(), point_def(), quat_def())
}
fn tf_def() -> String {
    format!(
        "geometry_msgs/TransformStamped[] transforms\n{SEP}MSG: geometry_msgs/TransformStamped\nHeader header\nstring child_frame_id # the child\nTransform transform\n{}\
         {SEP}MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n{SEP}MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n{}",
        header_def(),
        quat_def()
    )
}

/// ROS 1 serialization by hand.
#[derive(Default)]
struct W(Vec<u8>);
impl W {
    fn u32(mut self, v: u32) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn f64s(mut self, v: &[f64]) -> Self {
        v.iter().for_each(|x| self.0.extend_from_slice(&x.to_le_bytes()));
        self
    }
    fn str(self, s: &str) -> Self {
        let mut w = self.u32(s.len() as u32);
        w.0.extend_from_slice(s.as_bytes());
        w
    }
    fn header(self, seq: u32, sec: u32, nsec: u32, frame: &str) -> Self {
        self.u32(seq).u32(sec).u32(nsec).str(frame)
    }
}

fn pose_decoder(def: &str) -> Ros1Decoder {
    Ros1Decoder::new("geometry_msgs/PoseStamped", def).unwrap().unwrap()
}

fn expected_pose() -> Message {
    Message::Pose(PoseStamped {
        header: Header::new(1_700_000_123 * 1_000_000_000 + 456_789, "world"),
        pose: Pose { position: Point { x: 1.5, y: -2.25, z: 1e-300 }, orientation: Quaternion { x: 0.0, y: -0.0, z: f64::MIN_POSITIVE, w: 1.0 } },
    })
}

#[test]
fn a_pose_stamped_decodes_exactly_and_the_header_seq_is_dropped() {
    let data = W::default().header(42, 1_700_000_123, 456_789, "world").f64s(&[1.5, -2.25, 1e-300, 0.0, -0.0, f64::MIN_POSITIVE, 1.0]).0;
    let d = pose_decoder(&pose_stamped_def("Point position\nQuaternion orientation\n"));
    assert_eq!(d.decode(&data).unwrap(), expected_pose());
    let Message::Pose(p) = d.decode(&data).unwrap() else { panic!() };
    assert_eq!(p.pose.orientation.y.to_bits(), (-0.0f64).to_bits());
}

#[test]
fn without_frame_ids_a_pose_is_the_same_but_for_its_empty_frame_id() {
    let data = W::default().header(42, 1_700_000_123, 456_789, "world").f64s(&[1.5, -2.25, 1e-300, 0.0, -0.0, f64::MIN_POSITIVE, 1.0]).0;
    let d = pose_decoder(&pose_stamped_def("Point position\nQuaternion orientation\n")).without_frame_ids();
    let Message::Pose(mut want) = expected_pose() else { panic!() };
    want.header.frame_id.clear();
    assert_eq!(d.decode(&data).unwrap(), Message::Pose(want));
    // Cut, it is still an error.
    assert!(d.decode(&data[..data.len() - 1]).is_err());
}

#[test]
fn the_definition_drives_the_layout_not_fixed_offsets() {
    // Orientation first, and an unused array and string between them.
    let def = pose_stamped_def("Quaternion orientation\nfloat32[] extra\nstring note\nuint8[3] rgb\nPoint position\n");
    let data = W::default()
        .header(1, 1_700_000_123, 456_789, "world")
        .f64s(&[0.0, -0.0, f64::MIN_POSITIVE, 1.0])
        .u32(2)
        .f64s(&[7.0]) // two float32s
        .str("hello")
        .0;
    let mut data = data;
    data.extend_from_slice(&[1, 2, 3]);
    data.extend(W::default().f64s(&[1.5, -2.25, 1e-300]).0);
    assert_eq!(pose_decoder(&def).decode(&data).unwrap(), expected_pose());
}

#[test]
fn a_tf_message_decodes_every_transform_under_both_type_names() {
    let mut w = W::default().u32(2);
    for (i, child) in ["cf1", "cf2"].iter().enumerate() {
        w = w.header(9, 10 + i as u32, 999_999_999, "world").str(child).f64s(&[i as f64, 2.0, 3.0, 0.0, 0.0, 0.6, 0.8]);
    }
    for name in ["tf2_msgs/TFMessage", "tf/tfMessage"] {
        let d = Ros1Decoder::new(name, &tf_def()).unwrap().unwrap();
        let Message::Tf(tf) = d.decode(&w.0).unwrap() else { panic!("{name}") };
        assert_eq!(tf.transforms.len(), 2);
        assert_eq!(tf.transforms[1].child_frame_id, "cf2");
        assert_eq!(tf.transforms[1].header.stamp_ns, 11_999_999_999);
        assert_eq!(tf.transforms[1].transform.translation.x, 1.0);
        assert_eq!(tf.transforms[0].transform.rotation.w, 0.8);
    }
}

#[test]
fn a_definition_missing_or_mistyping_a_field_is_refused_naming_it() {
    let no_w = pose_stamped_def("Point position\nQuaternion orientation\n").replace("float64 w\n", "");
    let e = Ros1Decoder::new("geometry_msgs/PoseStamped", &no_w).unwrap_err().to_string();
    assert!(e.contains("geometry_msgs/PoseStamped") && e.contains("no field pose.orientation.w"), "{e}");
    let f32_x = pose_stamped_def("Point position\nQuaternion orientation\n").replacen("float64 x", "float32 x", 1);
    let e = Ros1Decoder::new("geometry_msgs/PoseStamped", &f32_x).unwrap_err().to_string();
    assert!(e.contains("field pose.position.x has type float32, expected float64"), "{e}");
    let e = Ros1Decoder::new("geometry_msgs/PoseStamped", "").unwrap_err().to_string();
    assert!(e.contains("no field header"), "{e}");
    let e = Ros1Decoder::new("tf/tfMessage", &tf_def().replacen("[]", "[2]", 1)).unwrap_err().to_string();
    assert!(e.contains("field transforms has type geometry_msgs/TransformStamped[2]"), "{e}");
    assert!(Ros1Decoder::new("std_msgs/String", "string data").unwrap().is_none());
}

#[test]
fn cut_or_hostile_data_is_an_error_naming_the_field() {
    let d = pose_decoder(&pose_stamped_def("Point position\nQuaternion orientation\n"));
    let data = W::default().header(42, 1, 2, "world").f64s(&[0.0; 7]).0;
    for cut in 0..data.len() {
        assert!(d.decode(&data[..cut]).is_err(), "cut at {cut}");
    }
    let e = d.decode(&data[..data.len() - 1]).unwrap_err().to_string();
    assert!(e.contains("field pose.orientation.w: needs 8 bytes"), "{e}");
    let mut long = data.clone();
    long.push(0);
    assert!(d.decode(&long).unwrap_err().to_string().contains("1 bytes left"));
    let huge_frame = W::default().header(0, 1, 2, "").0;
    let mut huge_frame = huge_frame[..12].to_vec();
    huge_frame.extend_from_slice(&u32::MAX.to_le_bytes());
    assert!(d.decode(&huge_frame).unwrap_err().to_string().contains("field header.frame_id: string claims"));
    let bad_nsec = W::default().header(0, 1, 1_000_000_000, "w").f64s(&[0.0; 7]).0;
    assert!(d.decode(&bad_nsec).unwrap_err().to_string().contains("nsec"));
    let tf = Ros1Decoder::new("tf2_msgs/TFMessage", &tf_def()).unwrap().unwrap();
    let e = tf.decode(&W::default().u32(u32::MAX).0).unwrap_err().to_string();
    assert!(e.contains("array claims 4294967295 elements"), "{e}");
    let mut cut_child = W::default().u32(1).header(0, 1, 2, "w").u32(1000).0;
    cut_child.extend_from_slice(&[0; 80]);
    let e = tf.decode(&cut_child).unwrap_err().to_string();
    assert!(e.contains("field transforms[0].child_frame_id"), "{e}");
}

#[test]
fn unused_hostile_arrays_are_bounded_by_the_bytes_left() {
    let def = pose_stamped_def("Point position\nQuaternion orientation\nstring[] names\nfloat64[] big\n");
    let d = pose_decoder(&def);
    let base = W::default().header(0, 1, 2, "w").f64s(&[0.0; 7]);
    assert!(d.decode(&base.u32(u32::MAX).0).unwrap_err().to_string().contains("array claims"));
    let base = W::default().header(0, 1, 2, "w").f64s(&[0.0; 7]).u32(0);
    assert!(d.decode(&base.u32(u32::MAX).0).unwrap_err().to_string().contains("needs"));
}

#[test]
fn recursive_and_exploding_definitions_are_refused() {
    let with_extra = |field: &str| pose_stamped_def("Point position\nQuaternion orientation\n").replacen("Pose pose\n", &format!("Pose pose\n{field}\n"), 1);
    let recursive = with_extra("p/Node root") + &format!("{SEP}MSG: p/Node\nNode[] kids\n");
    let e = Ros1Decoder::new("geometry_msgs/PoseStamped", &recursive).unwrap_err().to_string();
    assert!(e.contains("nested deeper"), "{e}");
    // 2^31 strings if expanded naively.
    let mut exploding = with_extra("p/T0 t");
    for i in 0..31 {
        exploding += &format!("{SEP}MSG: p/T{i}\np/T{n} a\np/T{n} b\nstring s\n", n = i + 1);
    }
    exploding += &format!("{SEP}MSG: p/T31\nstring s\n");
    let e = Ros1Decoder::new("geometry_msgs/PoseStamped", &exploding).unwrap_err().to_string();
    assert!(e.contains("too large"), "{e}");
}

#[test]
fn ros2_names() {
    assert_eq!(ros2_type_name("geometry_msgs/PoseStamped"), "geometry_msgs/msg/PoseStamped");
    assert_eq!(ros2_type_name("tf/tfMessage"), "tf2_msgs/msg/TFMessage");
    assert_eq!(ros2_type_name("tf2_msgs/TFMessage"), "tf2_msgs/msg/TFMessage");
    assert_eq!(ros2_type_name("geometry_msgs/msg/PoseStamped"), "geometry_msgs/msg/PoseStamped");
    assert_eq!(ros2_type_name("Header"), "Header");
}

#[test]
fn for_channel_takes_only_ros1_channels() {
    let mut ch = ChannelInfo {
        topic: "/vrpn_client_node/cf1/pose".into(),
        message_encoding: "ros1".into(),
        metadata: Default::default(),
        schema_name: "geometry_msgs/PoseStamped".into(),
        schema_encoding: "ros1msg".into(),
        schema_data: pose_stamped_def("Point position\nQuaternion orientation\n").into_bytes(),
    };
    assert!(Ros1Decoder::for_channel(&ch).unwrap().is_some_and(|d| d.type_name() == "geometry_msgs/PoseStamped"));
    ch.message_encoding = "cdr".into();
    assert!(Ros1Decoder::for_channel(&ch).unwrap().is_none());
}

/// The standard layout is read at its offsets, giving what the plan gives
/// for the message, every cut of it and every byte flipped; a definition
/// laid out otherwise (the pose's fields swapped, a field more) is read by
/// its plan only.
#[test]
fn a_standard_pose_stamped_is_read_at_its_offsets_exactly_as_by_its_plan() {
    let d = pose_decoder(&pose_stamped_def("Point position\nQuaternion orientation\n"));
    assert!(d.standard_pose);
    let bytes = W::default().header(9, 1_700_000_123, 456_789, "world").f64s(&[1.5, -2.25, 1e-300, 0.0, -0.0, f64::MIN_POSITIVE, 1.0]).0;
    assert_eq!(d.decode(&bytes).unwrap(), expected_pose());
    let same = |b: &[u8]| match (d.decode(b), d.decode_by_plan(b)) {
        (Ok(a), Ok(p)) => a == p,
        (Err(a), Err(p)) => a.to_string() == p.to_string(),
        _ => false,
    };
    for cut in 0..bytes.len() {
        assert!(same(&bytes[..cut]), "cut at {cut}");
    }
    for at in 0..bytes.len() {
        let mut b = bytes.clone();
        b[at] ^= 0x80;
        assert!(same(&b), "byte {at} flipped");
    }
    let swapped = pose_decoder(&pose_stamped_def("Quaternion orientation\nPoint position\n"));
    let extra = pose_decoder(&pose_stamped_def("Point position\nQuaternion orientation\nfloat64 weight\n"));
    assert!(!swapped.standard_pose && !extra.standard_pose);
}
