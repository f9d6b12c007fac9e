//! The replay loop over synthetic event streams: taut spans flagged and kept
//! out of the frames, skips reported in stream order between the frames,
//! sink errors stopping the run, and an interrupted run still finishing.

use std::ops::ControlFlow;

use catenary::{map_setpoint, Catenary, CatenarySetpoint, EstimatorKind, Gains, Vec3};
use nalgebra::UnitQuaternion;
use replay::{
    run, AssociationConfig, Event, Frame, IterSource, Pose, ReferenceSource, ReplayConfig, Sink, SinkError, Skip, SkipReason, StepParams,
};

const CABLE: Catenary = Catenary { length: 2.0, mass: 0.0076 };
const PERIOD_NS: i64 = 8_333_333;

fn config() -> ReplayConfig {
    ReplayConfig {
        step: StepParams { cable: CABLE, gains: Gains::paper_defaults(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Trajectory(datasets::builtin("hover").unwrap()),
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
    }
}

fn pose(p: Vec3) -> Pose {
    Pose { position: p, orientation: UnitQuaternion::identity() }
}

/// `n` samples of a hover on the mapped setpoint; sample `taut` has B pulled
/// 3 m away (beyond the 2 m cable).
fn hover_events(n: i64, taut: Option<i64>) -> Vec<Event> {
    let desired: CatenarySetpoint = datasets::builtin("hover").unwrap().setpoint(0.0);
    let (a, b) = map_setpoint(&CABLE, &desired).unwrap();
    let mut ev = Vec::new();
    for k in 0..n {
        let stamp_ns = k * PERIOD_NS;
        let pb = if Some(k) == taut { a.position + Vec3::new(0.0, 3.0, 0.0) } else { b.position };
        ev.push(Event::PoseA { stamp_ns, pose: pose(a.position) });
        ev.push(Event::PoseB { stamp_ns, pose: pose(pb) });
    }
    ev
}

#[derive(Default)]
struct Log {
    order: Vec<(i64, Option<SkipReason>)>,
    finished: bool,
    fail_at: Option<usize>,
}

impl Sink for Log {
    fn push(&mut self, f: &Frame) -> Result<(), SinkError> {
        if self.fail_at == Some(self.order.len()) {
            return Err(SinkError("disk full".into()));
        }
        self.order.push((f.sample.stamp_ns, None));
        Ok(())
    }
    fn skipped(&mut self, s: &Skip) -> Result<(), SinkError> {
        self.order.push((s.stamp_ns, Some(s.reason)));
        Ok(())
    }
    fn finish(&mut self) -> Result<(), SinkError> {
        self.finished = true;
        Ok(())
    }
}

#[test]
fn a_taut_span_is_flagged_counted_and_reported_in_stream_order() {
    let events = hover_events(5000, Some(2500));
    let mut source = IterSource::new(events.into_iter(), None);
    let mut sink = Log::default();
    let summary = run(&mut source, &config(), &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    assert!(sink.finished);
    assert_eq!(summary.frames, 4999);
    assert_eq!(summary.flagged(), 1);
    assert_eq!(summary.dropped(), 0);
    assert_eq!(sink.order.len(), 5000);
    // Stamps in order across batches, the taut one in its place.
    assert!(sink.order.windows(2).all(|w| w[0].0 < w[1].0));
    assert_eq!(sink.order[2500], (2500 * PERIOD_NS, Some(SkipReason::SpanAtCableLength)));
    assert_eq!(summary.first_stamp_ns, Some(0));
    assert_eq!(summary.last_stamp_ns, Some(4999 * PERIOD_NS));
}

#[test]
fn a_sink_error_stops_the_run_without_finish() {
    let mut source = IterSource::new(hover_events(10_000, None).into_iter(), None);
    let mut sink = Log { fail_at: Some(3000), ..Default::default() };
    let err = run(&mut source, &config(), &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap_err();
    assert!(err.to_string().contains("disk full"));
    assert!(!sink.finished);
    assert_eq!(sink.order.len(), 3000);
}

#[test]
fn an_interrupted_run_replays_what_was_read_and_finishes() {
    let mut source = IterSource::new(hover_events(100_000, None).into_iter(), Some(200_000));
    let mut sink = Log::default();
    let mut calls = 0;
    let summary = run(&mut source, &config(), &mut [&mut sink], &mut |_, _| {
        calls += 1;
        if calls >= 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    })
    .unwrap();
    assert!(summary.interrupted);
    assert!(sink.finished);
    assert!(summary.frames > 0 && summary.frames < 100_000, "{}", summary.frames);
    let frames = sink.order.iter().filter(|(_, skip)| skip.is_none()).count() as u64;
    assert_eq!(frames, summary.frames);
    // At most the sample cut off from its B at the stop is skipped.
    assert!(sink.order.len() as u64 - frames <= 1);
}
