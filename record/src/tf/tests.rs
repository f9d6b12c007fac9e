use super::*;
use crate::msg::{Transform, Vector3};

fn tf(parent: &str, child: &str, ns: i64, xyz: [f64; 3], yaw: f64) -> TransformStamped {
    let (s, c) = (yaw / 2.0).sin_cos();
    TransformStamped {
        header: Header::new(ns, parent),
        child_frame_id: child.into(),
        transform: Transform { translation: Vector3 { x: xyz[0], y: xyz[1], z: xyz[2] }, rotation: Quaternion { x: 0.0, y: 0.0, z: s, w: c } },
    }
}

fn tree(a: &str, b: &str, frame: Option<&str>) -> TfTree {
    TfTree::new(Some(a.into()), Some(b.into()), frame.map(str::to_string))
}

#[test]
fn bodies_under_the_root_pass_through_bit_for_bit_at_once() {
    let mut t = tree("cf1", "cf2", None);
    let mut out = Vec::new();
    let mut a = tf("world", "cf1", 10, [0.1, 0.2, 1.0 / 3.0], 0.7);
    a.transform.rotation = Quaternion { x: 0.1, y: 0.2, z: 0.3, w: 0.9 }; // not unit: kept as is
    t.push(&tf("world", "cf2", 5, [1.0, 2.0, 3.0], -0.2), false, 50, &mut out).unwrap();
    // B alone does not fix the frame yet; A's arrival releases both, in order.
    assert!(out.is_empty());
    t.push(&a, false, 60, &mut out).unwrap();
    assert_eq!(out.len(), 2);
    assert_eq!(out[0].stream, Stream::PoseB);
    assert_eq!(out[1], BodyPose { stream: Stream::PoseA, log_time_ns: 60, pose: a.pose() });
    t.push(&tf("world", "cf2", 15, [1.5, 2.0, 3.0], -0.2), false, 70, &mut out).unwrap();
    assert_eq!(out.len(), 3, "later poses resolve immediately");
    assert_eq!(t.frame(), Some("world"));
}

/// base_link moves along x at 1 m/s and turns at 0.5 rad/s (10 Hz in odom);
/// left_wheel sits 0.2 m to its left (50 Hz). Lerp and slerp are exact on
/// such motion, so the wheel's pose in odom has a closed form.
#[test]
fn a_deep_body_is_composed_through_the_chain_and_interpolated_at_its_stamp() {
    let mut t = tree("base_link", "left_wheel", None);
    let mut out = Vec::new();
    let (v, w) = (1.0, 0.5);
    let base = |ns: i64| {
        let s = ns as f64 * 1e-9;
        tf("odom", "base_link", ns, [v * s, 0.0, 0.0], w * s)
    };
    for k in 0..=50 {
        let ns = k * 20_000_000;
        if k % 5 == 0 {
            t.push(&base(ns), false, ns as u64, &mut out).unwrap();
        }
        t.push(&tf("base_link", "left_wheel", ns + 3_000_000, [0.0, 0.2, 0.0], 0.0), false, ns as u64, &mut out).unwrap();
    }
    t.finish(&mut out).unwrap();
    let wheels: Vec<&BodyPose> = out.iter().filter(|p| p.stream == Stream::PoseB).collect();
    // The last wheel pose (1.003 s) lies past base_link's last transform (1.0 s).
    assert_eq!(wheels.len(), 50);
    assert_eq!(t.unresolved(), 1);
    for p in wheels {
        let s = p.pose.header.stamp_ns as f64 * 1e-9;
        let (x, yaw) = (v * s, w * s);
        let want = [x - 0.2 * yaw.sin(), 0.2 * yaw.cos(), 0.0];
        let got = p.pose.pose.position;
        for (g, w) in [got.x, got.y, got.z].iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{s} s: {got:?} vs {want:?}");
        }
        assert!((p.pose.pose.orientation.z - (yaw / 2.0).sin()).abs() < 1e-12);
        assert_eq!(p.pose.header.frame_id, "odom");
    }
}

#[test]
fn bodies_in_separate_trees_are_an_error_naming_both_chains() {
    let mut t = tree("cf1", "left_wheel", None);
    let mut out = Vec::new();
    t.push(&tf("world", "cf1", 1, [0.0; 3], 0.0), false, 1, &mut out).unwrap();
    t.push(&tf("odom", "base_link", 1, [0.0; 3], 0.0), false, 1, &mut out).unwrap();
    let e = t.push(&tf("base_link", "left_wheel", 1, [0.0; 3], 0.0), false, 1, &mut out).unwrap_err();
    assert_eq!(e.to_string(), "bodies A and B have no common frame in /tf: A's chain cf1 → world; B's chain left_wheel → base_link → odom");
}

#[test]
fn an_asked_frame_must_be_above_both_bodies() {
    let mut out = Vec::new();
    let mut t = tree("base_link", "left_wheel", Some("left_wheel"));
    t.push(&tf("odom", "base_link", 1, [0.0; 3], 0.0), false, 1, &mut out).unwrap();
    let e = t.push(&tf("base_link", "left_wheel", 1, [0.0; 3], 0.0), false, 1, &mut out).unwrap_err();
    assert_eq!(e.to_string(), "frame left_wheel is not above both bodies: A's chain base_link → odom; B's chain left_wheel → base_link → odom");
    // In base_link's own frame the wheel is just its transform.
    let mut t = TfTree::new(None, Some("left_wheel".into()), Some("base_link".into()));
    t.push(&tf("odom", "base_link", 1, [5.0; 3], 0.0), false, 1, &mut out).unwrap();
    t.push(&tf("base_link", "left_wheel", 2, [0.0, 0.2, 0.0], 0.0), false, 2, &mut out).unwrap();
    assert_eq!(out.last().unwrap().pose.pose.position, Point { x: 0.0, y: 0.2, z: 0.0 });
}

#[test]
fn a_body_fixed_to_a_moving_frame_by_tf_static_moves_with_it() {
    let mut t = TfTree::new(Some("marker".into()), None, None);
    let mut out = Vec::new();
    t.push(&tf("cf1", "marker", 0, [0.0, 0.0, 0.1], 0.0), true, 0, &mut out).unwrap();
    for k in 1..=3 {
        t.push(&tf("world", "cf1", k, [k as f64, 0.0, 1.0], 0.0), false, k as u64, &mut out).unwrap();
    }
    let z: Vec<(i64, f64, f64)> = out.iter().map(|p| (p.pose.header.stamp_ns, p.pose.pose.position.x, p.pose.pose.position.z)).collect();
    assert_eq!(z, [(1, 1.0, 1.1), (2, 2.0, 1.1), (3, 3.0, 1.1)]);
}

#[test]
fn poses_before_an_ancestor_starts_are_counted_not_guessed() {
    let mut t = tree("base_link", "left_wheel", None);
    let mut out = Vec::new();
    t.push(&tf("base_link", "left_wheel", 1, [0.0; 3], 0.0), false, 1, &mut out).unwrap();
    t.push(&tf("odom", "base_link", 10, [0.0; 3], 0.0), false, 10, &mut out).unwrap();
    t.finish(&mut out).unwrap();
    assert_eq!(out.len(), 1, "only base_link's own pose");
    assert_eq!(t.unresolved(), 1);
}
