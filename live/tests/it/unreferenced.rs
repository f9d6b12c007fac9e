//! A flight that follows nothing (no trajectory, no planner's setpoints) is
//! recorded, estimated and published as one that follows a trajectory is:
//! the same estimate, bit for bit, and nothing desired in the log.

use catenary::Vec3;
use live::report::NOTHING_FOLLOWED;
use record::topics;
use replay::{Errors, ReferenceSource};

use crate::flight::{self, POSE_A, POSE_B, hover};
use crate::in_process::in_process;

/// One scripted flight of 200 mocap frames following `reference`: the report, the frames the caller's sinks saw, the lab's estimates.
fn fly(log: &std::path::Path, reference: ReferenceSource) -> (live::LiveReport, Vec<replay::Frame>, Vec<Vec<u8>>) {
    let (transport, lab) = in_process();
    lab.advertise(&[POSE_A, POSE_B]);
    lab.script(flight::frames(200));
    let (report, theirs) = flight::record(&transport, &flight::options(), log, reference);
    (report.unwrap(), theirs.frames, lab.written(topics::LOWEST_POINT))
}

#[test]
fn a_flight_that_follows_nothing_is_estimated_and_published_as_one_that_follows_a_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let (free, hovering) = (dir.path().join("free.mcap"), dir.path().join("hover.mcap"));
    let (report, theirs, published) = fly(&free, ReferenceSource::Logged);
    let (hover_report, _, hover_published) = fly(&hovering, hover());
    assert!(report.follows_nothing && !hover_report.follows_nothing);
    assert!(published.len() >= 198, "{} estimates of 200 mocap frames", published.len());
    assert_eq!(published, hover_published, "the estimate needs no reference: the same, bit for bit");
    assert_eq!(report.summary.counts, hover_report.summary.counts, "nothing skipped for want of a reference");
    assert_eq!(flight::raw(&free, topics::LOWEST_POINT), published, "logged as published");
    assert_eq!(flight::raw(&free, topics::CATENARY_STATE).len(), published.len());
    for nothing in [topics::CATENARY_SETPOINT, topics::LOWEST_POINT_DESIRED, topics::SETPOINT_A, topics::SETPOINT_B] {
        assert!(flight::raw(&free, nothing).is_empty(), "{nothing}: nothing desired in the log");
        assert!(!flight::raw(&hovering, nothing).is_empty(), "{nothing}: in the log of the hover");
    }
    // The caller's sinks (the Rerun scene) see the estimate as its own desired: no errors.
    for f in &theirs {
        assert_eq!((f.desired, f.errors), (f.estimate.as_setpoint(), Errors::default()));
        assert_eq!((f.control_a.thrust, f.setpoint_a.position), (0.0, Vec3::zeros()), "no command, no setpoint");
    }
    let summary = report.describe(&free);
    assert_eq!(summary.lines().filter(|l| l.contains("no errors to compute")).collect::<Vec<_>>(), [NOTHING_FOLLOWED], "{summary}");
    assert!(!hover_report.describe(&hovering).contains("no errors to compute"));
    // A replay against a trajectory gives the estimate again; against the log's own reference, there is none.
    assert_eq!(flight::lowest_points(&flight::replayed(&free, hover()).unwrap()), published);
    let none = flight::replayed(&free, ReferenceSource::Logged).unwrap_err();
    assert!(matches!(none, replay::FlightError::NoSetpoint { .. }), "{none}");
}
