//! Unit tests of the association: interpolation, max-gap, NaN and order handling.

use std::f64::consts::PI;

use catenary::{CatenarySetpoint, Vec3};
use nalgebra::{UnitQuaternion, Vector3};

use super::*;

const MS: i64 = 1_000_000;

fn pose(x: f64, yaw: f64) -> Pose {
    Pose { position: Vec3::new(x, 2.0 * x, -x), orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) }
}

fn a(stamp_ms: i64, x: f64) -> Event {
    Event::PoseA { stamp_ns: stamp_ms * MS, pose: pose(x, 0.0) }
}

fn b(stamp_ms: i64, x: f64) -> Event {
    Event::PoseB { stamp_ns: stamp_ms * MS, pose: pose(x, 0.0) }
}

/// Runs the events through an associator with the default config.
fn run(events: Vec<Event>) -> (Vec<Sample>, Vec<Skip>, SkipCounts) {
    let mut asc = Associator::new(AssociationConfig::default());
    let mut samples = Vec::new();
    let mut skips = Vec::new();
    let mut ready = Vec::new();
    let mut drain = |asc: &mut Associator| {
        asc.drain_ready(&mut ready);
        for o in ready.drain(..) {
            match o {
                Associated::Sample(s) => samples.push(s),
                Associated::Skip(k) => skips.push(k),
            }
        }
    };
    for e in events {
        asc.push(e);
        drain(&mut asc);
    }
    asc.finish();
    drain(&mut asc);
    let counts = *asc.counts();
    (samples, skips, counts)
}

#[test]
fn slerp_halfway_between_two_yaws_is_the_mean_yaw() {
    let p0 = pose(0.0, 0.0);
    let p1 = pose(1.0, PI / 2.0);
    let p = interpolate_pose(0, &p0, 10, &p1, 5);
    let expected = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI / 4.0);
    assert!(p.orientation.angle_to(&expected) < 1e-12, "{}", p.orientation.angle_to(&expected));
    assert!((p.position - Vec3::new(0.5, 1.0, -0.5)).norm() < 1e-15);
    // A quarter of the way, about an oblique axis.
    let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5));
    let q1 = UnitQuaternion::from_axis_angle(&axis, 1.2);
    let p = interpolate_pose(
        0,
        &Pose { position: Vec3::zeros(), orientation: UnitQuaternion::identity() },
        4,
        &Pose { position: Vec3::zeros(), orientation: q1 },
        1,
    );
    assert!(p.orientation.angle_to(&UnitQuaternion::from_axis_angle(&axis, 0.3)) < 1e-12);
}

#[test]
fn slerp_takes_the_short_way_when_the_quaternion_sign_flips() {
    let q0 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2);
    let q1 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4);
    // The same attitude as q1, written with the opposite sign.
    let q1_neg = UnitQuaternion::new_unchecked(-q1.into_inner());
    let p0 = Pose { position: Vec3::zeros(), orientation: q0 };
    let p1 = Pose { position: Vec3::zeros(), orientation: q1_neg };
    let p = interpolate_pose(0, &p0, 2, &p1, 1);
    let mid = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3);
    assert!(p.orientation.angle_to(&mid) < 1e-12);
}

#[test]
fn b_is_interpolated_to_each_a_stamp_and_exact_stamps_are_taken_as_is() {
    // B at 0, 10, 20 ms with x = 0, 1, 2; A at 0, 5, 10, 15 ms.
    let events = vec![b(0, 0.0), a(0, 9.0), a(5, 9.0), b(10, 1.0), a(10, 9.0), a(15, 9.0), b(20, 2.0)];
    let (samples, skips, _) = run(events);
    assert!(skips.is_empty(), "{skips:?}");
    let xs: Vec<(i64, f64)> = samples.iter().map(|s| (s.stamp_ns / MS, s.pose_b.position.x)).collect();
    assert_eq!(xs, vec![(0, 0.0), (5, 0.5), (10, 1.0), (15, 1.5)]);
    assert!(samples.iter().all(|s| s.pose_a.position.x == 9.0));
}

#[test]
fn a_stamp_inside_a_b_gap_wider_than_max_gap_is_dropped() {
    // B at 0 and 60 ms (gap 60 > 50 ms): A at 30 has no bracket; A at 60 is exact.
    let events = vec![b(0, 0.0), a(0, 0.0), a(30, 0.0), b(60, 6.0), a(60, 0.0), b(70, 7.0), a(65, 0.0)];
    let (samples, skips, counts) = run(events);
    let kept: Vec<i64> = samples.iter().map(|s| s.stamp_ns / MS).collect();
    assert_eq!(kept, vec![0, 60, 65]);
    assert_eq!(skips, vec![Skip { stamp_ns: 30 * MS, reason: SkipReason::NoBracketingB }]);
    assert_eq!(counts.get(SkipReason::NoBracketingB), 1);
    assert!((samples[2].pose_b.position.x - 6.5).abs() < 1e-12);
}

#[test]
fn a_gap_of_exactly_max_gap_still_interpolates() {
    let events = vec![b(0, 0.0), a(25, 0.0), b(50, 5.0), a(60, 0.0)];
    let (samples, _, _) = run(events);
    assert_eq!(samples.len(), 1);
    assert!((samples[0].pose_b.position.x - 2.5).abs() < 1e-12);
}

#[test]
fn nan_poses_are_dropped_and_counted_and_b_bridges_its_own_nan() {
    let nan_a = Event::PoseA { stamp_ns: 10 * MS, pose: pose(f64::NAN, 0.0) };
    let mut bad_q = pose(0.0, 0.0);
    bad_q.orientation = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    let nan_b = Event::PoseB { stamp_ns: 10 * MS, pose: bad_q };
    let inf_a = Event::PoseA { stamp_ns: 30 * MS, pose: pose(f64::INFINITY, 0.0) };
    let events = vec![b(0, 0.0), a(0, 0.0), nan_a, nan_b, b(20, 2.0), a(20, 0.0), inf_a, a(40, 0.0), b(40, 4.0)];
    let (samples, skips, counts) = run(events);
    let kept: Vec<i64> = samples.iter().map(|s| s.stamp_ns / MS).collect();
    assert_eq!(kept, vec![0, 20, 40]);
    assert_eq!(counts.get(SkipReason::NonFinitePoseA), 2);
    assert_eq!(counts.get(SkipReason::NonFinitePoseB), 1);
    assert_eq!(counts.dropped_samples(), 2);
    assert_eq!(skips.len(), 3);
    assert!(samples.iter().all(|s| pose_is_finite(&s.pose_b)));
}

#[test]
fn out_of_order_and_duplicate_stamps_are_dropped_and_counted() {
    let events = vec![
        b(0, 0.0),
        a(0, 0.0),
        b(10, 1.0),
        a(10, 0.0),
        a(10, 0.0), // duplicate A
        a(5, 0.0),  // out of order A
        b(10, 1.0), // duplicate B
        b(8, 0.8),  // out of order B
        b(20, 2.0),
        a(20, 0.0),
    ];
    let (samples, _, counts) = run(events);
    let kept: Vec<i64> = samples.iter().map(|s| s.stamp_ns / MS).collect();
    assert_eq!(kept, vec![0, 10, 20]);
    assert_eq!(counts.get(SkipReason::DuplicateA), 1);
    assert_eq!(counts.get(SkipReason::OutOfOrderA), 1);
    assert_eq!(counts.get(SkipReason::DuplicateB), 1);
    assert_eq!(counts.get(SkipReason::OutOfOrderB), 1);
    assert_eq!(counts.dropped_samples(), 2);
}

#[test]
fn a_lone_stamp_jump_is_dropped_without_losing_the_rest_of_the_flight() {
    let mut events = vec![];
    for k in 0..10 {
        events.push(b(10 * k, k as f64));
        // The 5th A stamp is corrupted one hour ahead.
        events.push(a(if k == 5 { 3_600_000 } else { 10 * k }, 0.0));
    }
    let (samples, _, counts) = run(events);
    assert_eq!(samples.len(), 9);
    assert_eq!(counts.get(SkipReason::StampJumpA), 1);
    assert_eq!(counts.get(SkipReason::OutOfOrderA), 0);
    assert_eq!(counts.stamp_jumps, 0);
}

#[test]
fn a_real_gap_in_a_is_kept_and_counted_as_a_stamp_jump() {
    let mut events = vec![];
    for k in (0..5).chain(20..25) {
        events.push(b(10 * k, 0.0));
        events.push(a(10 * k, 0.0));
    }
    let (samples, _, counts) = run(events);
    assert_eq!(samples.len(), 10);
    assert_eq!(counts.stamp_jumps, 1);
    assert_eq!(counts.dropped_samples(), 0);
}

#[test]
fn b_arriving_late_in_log_order_is_still_associated() {
    // All of A first, then all of B (a log that is not interleaved).
    let mut events: Vec<Event> = (0..20).map(|k| a(10 * k + 5, 0.0)).collect();
    events.extend((0..21).map(|k| b(10 * k, k as f64)));
    let (samples, skips, _) = run(events);
    assert!(skips.is_empty());
    assert_eq!(samples.len(), 20);
    for (k, s) in samples.iter().enumerate() {
        assert!((s.pose_b.position.x - (k as f64 + 0.5)).abs() < 1e-12);
    }
}

#[test]
fn when_b_stops_the_window_stays_bounded_and_a_is_given_up() {
    let mut asc = Associator::new(AssociationConfig::default());
    asc.push(b(0, 0.0));
    let mut max_pending = 0;
    let mut dropped = 0;
    let mut ready = Vec::new();
    for k in 0..10_000 {
        asc.push(a(8 * k, 0.0));
        max_pending = max_pending.max(asc.pending_a.len());
        asc.drain_ready(&mut ready);
        for o in ready.drain(..) {
            if matches!(o, Associated::Skip(Skip { reason: SkipReason::NoBracketingB, .. })) {
                dropped += 1;
            }
        }
    }
    asc.finish();
    asc.drain_ready(&mut ready);
    for o in ready.drain(..) {
        if matches!(o, Associated::Skip(_)) {
            dropped += 1;
        }
    }
    // One second of 125 Hz samples at most waits.
    assert!(max_pending <= 127, "{max_pending}");
    assert_eq!(dropped, 9_999);
    assert!(asc.window_b.len() <= 1);
    // Given up for A's lead (the last second's waited for the end instead),
    // and the streams' spans and cadence say why.
    assert_eq!(asc.ahead_of_b(), 9_999 - 126);
    let [ta, tb] = asc.pose_times();
    assert_eq!((ta.poses, ta.median_gap_ns, ta.last_ns), (10_000, Some(8 * MS), Some(8 * 9_999 * MS)));
    assert_eq!((tb.poses, tb.first_ns, tb.last_ns, tb.median_gap_ns), (1, Some(0), Some(0), None));
}

#[test]
fn the_cadence_counts_accepted_poses_and_their_gaps_over_max_gap() {
    // B at 20 ms with a 200 ms dropout; a repeated and a backward stamp are not poses.
    let mut events: Vec<Event> =
        (0..50).map(|k| b(20 * k, 0.0)).filter(|e| !matches!(e, Event::PoseB { stamp_ns, .. } if (300..500).contains(&(stamp_ns / MS)))).collect();
    events.push(b(980, 0.0));
    events.push(b(900, 0.0));
    let mut asc = Associator::new(AssociationConfig::default());
    events.into_iter().for_each(|e| asc.push(e));
    let tb = asc.pose_times()[1];
    assert_eq!((tb.poses, tb.median_gap_ns, tb.gaps_over_max, tb.longest_gap_ns), (40, Some(20 * MS), 1, Some(220 * MS)));
}

#[test]
fn logged_setpoint_is_the_last_at_or_before_and_control_must_match_the_stamp() {
    let sp = |z: f64| CatenarySetpoint { lowest_point: Vec3::new(0.0, 0.0, z), ..Default::default() };
    let events = vec![
        Event::Setpoint { stamp_ns: 0, setpoint: Box::new(sp(1.0)) },
        b(0, 0.0),
        a(0, 0.0),
        Event::Setpoint { stamp_ns: 12 * MS, setpoint: Box::new(sp(2.0)) },
        b(10, 0.0),
        a(10, 0.0),
        b(20, 0.0),
        a(20, 0.0),
        a(30, 0.0),
        b(30, 0.0),
    ];
    let (samples, _, _) = run(events);
    let z: Vec<f64> = samples.iter().map(|s| s.logged_setpoint.unwrap().lowest_point.z).collect();
    assert_eq!(z, vec![1.0, 1.0, 2.0, 2.0]);
    assert!(samples.iter().all(|s| s.logged_control.is_none() && s.truth.is_none()));
}

#[test]
fn truth_is_attached_when_the_log_has_it() {
    let events = vec![Event::TruthLowestPoint { stamp_ns: 0, point: Vec3::new(1.0, 2.0, 3.0) }, b(0, 0.0), a(0, 0.0), a(10, 0.0), b(10, 0.0)];
    let (samples, _, _) = run(events);
    assert_eq!(samples[0].truth.as_ref().unwrap().lowest_point, Some(Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!(samples[0].truth.as_ref().unwrap().position_a, None);
}
