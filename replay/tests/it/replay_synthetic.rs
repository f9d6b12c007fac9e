//! Replays of synthetic flight logs written through record's writer: the
//! estimate against the ground truth in the log, the reference errors, the
//! streaming memory bound, and the bad-sample accounting end to end.

use std::ops::ControlFlow;

use catenary::{CatenarySetpoint, EstimatorKind, Gains, Reference, Vec3};
use replay::{AssociationConfig, LogSource, ReferenceSource, ReplayConfig, RunSummary, Skip, StepParams, run};
use testkit::collect::Collect;
use testkit::log::{SyntheticFlight, write_log};

fn replay_log(path: &std::path::Path, flight: &SyntheticFlight, reference: ReferenceSource) -> (Collect, RunSummary) {
    let mut source = LogSource::open(path, record::TopicMap::default()).unwrap();
    let cfg = ReplayConfig {
        step: StepParams { cable: flight.cable, gains: Gains::paper_defaults(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        association: AssociationConfig::default(),
        reference,
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
        load: Default::default(),
    };
    let mut sink = Collect::default();
    let summary = run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    (sink, summary)
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (n, s) = v.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x * x));
    (s / n as f64).sqrt()
}

#[test]
fn without_noise_the_estimate_is_the_truth_and_the_errors_vanish() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flower.mcap");
    let mut flight = SyntheticFlight::flower(20.0);
    flight.noise_m = 0.0;
    let n = write_log(&path, &flight).unwrap();
    let (sink, summary) = replay_log(&path, &flight, ReferenceSource::Logged);
    assert!(sink.finished);
    // The first A sample has no B before it (B lags by 3 ms): dropped and counted.
    assert_eq!(summary.frames, n - 1);
    assert_eq!(summary.dropped(), 1);
    assert_eq!(sink.skips, vec![Skip { stamp_ns: flight.t0_ns, reason: replay::SkipReason::NoBracketingB }]);
    assert_eq!(summary.dropout_times_s, vec![0.0]);
    let worst = sink.frames.iter().map(|f| (f.estimate.lowest_point - f.sample.truth.as_ref().unwrap().lowest_point.unwrap()).norm()).fold(0.0, f64::max);
    // Only B's linear interpolation over 8.3 ms of a curved path remains.
    assert!(worst < 2e-5, "worst lowest-point error {worst} m");
    let worst_psi = sink.frames.iter().map(|f| f.errors.psi.abs()).fold(0.0, f64::max);
    assert!(worst_psi < 1e-4, "{worst_psi}");
    // Frames are numbered in order and t runs from A's first stamp (dropped or not).
    assert!(sink.frames.iter().enumerate().all(|(i, f)| f.sample.index == i as u64));
    assert!((sink.frames[0].t - 1.0 / 120.0).abs() < 1e-9);
}

#[test]
fn with_mocap_noise_the_estimate_stays_within_the_noise_of_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("noisy.mcap");
    let flight = SyntheticFlight::flower(30.0);
    write_log(&path, &flight).unwrap();
    let (sink, _) = replay_log(&path, &flight, ReferenceSource::Logged);
    let d: Vec<catenary::Vec3> = sink.frames.iter().map(|f| f.estimate.lowest_point - f.sample.truth.as_ref().unwrap().lowest_point.unwrap()).collect();
    let rms_xy = rms(d.iter().flat_map(|v| [v.x, v.y]));
    let rms_z = rms(d.iter().map(|v| v.z));
    let sigma = flight.noise_m;
    // x, y of the lowest point: the mean of two noisy ends, σ/√2 per axis.
    assert!(rms_xy < 1.0 * sigma && rms_xy > 0.5 * sigma, "rms xy {rms_xy} m for σ = {sigma} m");
    // z: the noise of the mean height plus the sag's sensitivity to the span.
    assert!(rms_z < 4.0 * sigma && rms_z > 0.3 * sigma, "rms z {rms_z} m");
}

/// Exp. 1.1 as the paper writes it ("Simulation: Varying span and yaw"):
/// x_C^d = [0, 0, 0.4], ψ(t) = t/10, s(t) = 0.35 + 0.15 cos t, with its
/// derivatives by hand; written here, not taken from `datasets`.
struct PaperFlower;

impl Reference for PaperFlower {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        CatenarySetpoint {
            lowest_point: Vec3::new(0.0, 0.0, 0.4),
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
            yaw: t / 10.0,
            yaw_rate: 0.1,
            yaw_accel: 0.0,
            half_span: 0.35 + 0.15 * t.cos(),
            half_span_rate: -0.15 * t.sin(),
            half_span_accel: -0.15 * t.cos(),
        }
    }
    fn duration(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        "flower"
    }
}

/// A log whose setpoints are the paper's flower, replayed against the
/// built-in `flower`: each frame's desired setpoint is the paper's at the
/// frame's time (with its rates), and the errors are those against the
/// logged setpoints.
#[test]
fn the_builtin_flower_is_the_papers_and_gives_the_errors_of_the_logged_setpoints() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flower.mcap");
    let mut flight = SyntheticFlight::flower(5.0);
    flight.reference = Box::new(PaperFlower);
    write_log(&path, &flight).unwrap();
    let (logged, _) = replay_log(&path, &flight, ReferenceSource::Logged);
    let (builtin, _) = replay_log(&path, &flight, ReferenceSource::Trajectory(datasets::builtin("flower").unwrap()));
    assert_eq!(logged.frames.len(), builtin.frames.len());
    assert!(builtin.frames.len() > 500);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12;
    for (l, b) in logged.frames.iter().zip(&builtin.frames) {
        let (d, p) = (&b.desired, PaperFlower.setpoint(b.t));
        let same = (d.lowest_point - p.lowest_point).amax() <= 1e-12 && d.velocity == p.velocity && d.acceleration == p.acceleration;
        let angles = [(d.yaw, p.yaw), (d.yaw_rate, p.yaw_rate), (d.yaw_accel, p.yaw_accel)];
        let spans = [(d.half_span, p.half_span), (d.half_span_rate, p.half_span_rate), (d.half_span_accel, p.half_span_accel)];
        assert!(same && angles.into_iter().chain(spans).all(|(x, y)| close(x, y)), "at {} s: built-in {d:?} vs the paper's {p:?}", b.t);
        let (el, eb) = (&l.errors, &b.errors);
        let errors = [(el.x, eb.x), (el.y, eb.y), (el.z, eb.z), (el.psi, eb.psi), (el.s, eb.s)];
        assert!(errors.into_iter().all(|(x, y)| close(x, y)), "at {} s: errors {el:?} (logged) vs {eb:?} (built-in)", b.t);
    }
}

#[test]
fn no_setpoint_in_the_log_skips_every_sample_with_that_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bare.mcap");
    let mut flight = SyntheticFlight::flower(1.0);
    flight.setpoints = false;
    let n = write_log(&path, &flight).unwrap();
    let (sink, summary) = replay_log(&path, &flight, ReferenceSource::Logged);
    assert!(sink.frames.is_empty());
    assert_eq!(summary.counts.get(replay::SkipReason::NoSetpoint), n - 1);
}

#[test]
fn a_log_without_b_names_the_topic_and_lists_those_present() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flower.mcap");
    write_log(&path, &SyntheticFlight::flower(1.0)).unwrap();
    let map = record::TopicMap::default().with_topic(record::Stream::PoseB, "/cf2/pose");
    let mut source = LogSource::open(&path, map).unwrap();
    let flight = SyntheticFlight::flower(1.0);
    let cfg = ReplayConfig {
        step: StepParams { cable: flight.cable, gains: Gains::paper_defaults(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Logged,
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
        load: Default::default(),
    };
    let mut sink = Collect::default();
    let err = run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap_err().to_string();
    assert!(err.contains("/cf2/pose") && err.contains("--pose-b"), "{err}");
    assert!(err.contains("/cf_b/pose (geometry_msgs/msg/PoseStamped)") && err.contains("/sim/lowest_point"), "{err}");
    assert!(!sink.finished);
}

/// Header stamps all zero: `auto` replays each stream on its log times (as
/// the same flight with real stamps), `header` keeps one sample, and says so.
#[test]
fn zeroed_header_stamps_replay_on_the_log_times_unless_header_is_asked() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("zeroed.mcap");
    let mut flight = SyntheticFlight::flower(5.0);
    flight.header_stamps = testkit::log::HeaderStamps::Zero;
    let n = write_log(&path, &flight).unwrap();
    let (sink, summary) = replay_log(&path, &flight, ReferenceSource::Logged);
    assert_eq!(summary.frames, n - 1);
    assert_eq!(sink.frames[0].sample.stamp_ns, flight.t0_ns + (1e9_f64 / 120.0).round() as i64, "on the log times");
    let used: Vec<(&str, replay::StampKind)> = summary.stamps.iter().map(|s| (s.stream, s.used)).collect();
    assert_eq!(used, vec![("pose_a", replay::StampKind::Log), ("pose_b", replay::StampKind::Log), ("setpoint", replay::StampKind::Log)]);
    assert_eq!(summary.time_order.map(|o| (o.time_ordered, o.late_messages)), Some((Some(true), 0)));
    assert_eq!(replay::given_up::warning(&summary, &config(&flight)), None);

    let mut source = LogSource::open(&path, record::TopicMap::default()).unwrap().with_stamps(replay::StampChoice::Header);
    let mut sink = Collect::default();
    let summary = run(&mut source, &config(&flight), &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    assert_eq!((summary.frames, summary.counts.get(replay::SkipReason::DuplicateA)), (1, n - 1));
    let warning = replay::given_up::warning(&summary, &config(&flight)).unwrap();
    assert!(warning.starts_with("gave up 599 of A's 600 samples (99.8 %): 599 of A's stamps repeat the one before (/cf_a/pose: 8 of the first 8"), "{warning}");
}

fn config(flight: &SyntheticFlight) -> ReplayConfig {
    ReplayConfig {
        step: StepParams { cable: flight.cable, gains: Gains::paper_defaults(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Logged,
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
        load: Default::default(),
    }
}
