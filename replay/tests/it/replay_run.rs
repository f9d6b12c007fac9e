//! The replay loop over synthetic event streams: taut spans flagged and kept
//! out of the frames, skips reported in stream order between the frames,
//! sink errors stopping the run, and an interrupted run still finishing.

use std::ops::ControlFlow;

use catenary::{Catenary, CatenarySetpoint, EstimatorKind, Gains, Vec3, map_setpoint};
use nalgebra::UnitQuaternion;
use replay::run::BATCH_ITEMS;
use replay::{
    AssociationConfig, CONTINUE, Event, Flow, Frame, IterSource, Pose, ReferenceSource, ReplayConfig, RunSummary, Sink, SinkError, Skip, SkipReason,
    StepParams, run,
};
use testkit::collect::Collect;

const CABLE: Catenary = Catenary { length: 2.0, mass: 0.0076 };
const PERIOD_NS: i64 = 8_333_333;

fn config() -> ReplayConfig {
    ReplayConfig {
        step: StepParams { cable: CABLE, gains: Gains::paper_defaults(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Trajectory(datasets::builtin("hover").unwrap()),
        t0_ns: None,
        velocity_cutoff_hz: replay::velocity::DEFAULT_CUTOFF_HZ,
        load: Default::default(),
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
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        if self.fail_at == Some(self.order.len()) {
            return Err(SinkError::msg("disk full"));
        }
        self.order.push((f.sample.stamp_ns, None));
        Ok(CONTINUE)
    }
    fn skipped(&mut self, s: &Skip) -> Result<Flow, SinkError> {
        self.order.push((s.stamp_ns, Some(s.reason)));
        Ok(CONTINUE)
    }
    fn finish(&mut self, _summary: &RunSummary) -> Result<(), SinkError> {
        self.finished = true;
        Ok(())
    }
}

/// Records the frame-count hints it is given, and the frames.
#[derive(Default)]
struct Hinted {
    hints: Vec<u64>,
    frames: u64,
}

impl Sink for Hinted {
    fn expect_frames(&mut self, frames: u64) {
        self.hints.push(frames);
    }
    fn push(&mut self, _: &Frame) -> Result<Flow, SinkError> {
        self.frames += 1;
        Ok(CONTINUE)
    }
}

#[test]
fn sinks_are_told_once_about_how_many_frames_come_when_the_source_knows() {
    let events = hover_events(20_000, None);
    let total = events.len() as u64;
    let (mut known, mut unknown) = (Hinted::default(), Hinted::default());
    run(&mut IterSource::new(events.clone().into_iter(), Some(total)), &config(), &mut (&mut known, None::<Hinted>), &mut |_, _| CONTINUE).unwrap();
    run(&mut IterSource::new(events.into_iter(), None), &config(), &mut unknown, &mut |_, _| CONTINUE).unwrap();
    assert_eq!(known.frames, 20_000);
    // Extrapolated from the first batch, which is 2 × BATCH_ITEMS events in.
    assert_eq!(known.hints.len(), 1, "{:?}", known.hints);
    assert!((19_000..=21_000).contains(&known.hints[0]), "{:?}", known.hints);
    assert!(unknown.hints.is_empty(), "{:?}", unknown.hints);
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

/// A source that fails after its events, as a bag cut mid-record does.
struct FailsAfter(std::vec::IntoIter<Event>);

impl replay::Source for FailsAfter {
    fn next_event(&mut self) -> Option<Result<Event, replay::SourceError>> {
        Some(self.0.next().map(Ok).unwrap_or_else(|| Err(replay::SourceError::msg("the bag is cut"))))
    }
}

/// The step of a batch overlaps the handing out of the one before, so a
/// stepped batch waits for the next: a failure still hands it out. Here
/// 9,999 samples are released before the failure, every full batch of
/// them is sent, and the rest never leaves the reader.
#[test]
fn a_failing_source_still_hands_out_every_batch_read_before_it() {
    let mut source = FailsAfter(hover_events(10_000, None).into_iter());
    let mut sink = Log::default();
    let err = run(&mut source, &config(), &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap_err();
    assert!(err.to_string().contains("the bag is cut"), "{err}");
    assert!(!sink.finished, "a failed run finishes no sink");
    assert_eq!(sink.order.len(), 9_999 / BATCH_ITEMS * BATCH_ITEMS);
    assert!(sink.order.windows(2).all(|w| w[0].0 < w[1].0) && sink.order.iter().all(|(_, skip)| skip.is_none()));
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
    assert_eq!(summary.stop, Some(replay::Stop::Interrupted));
    assert!(sink.finished);
    assert!(summary.frames > 0 && summary.frames < 100_000, "{}", summary.frames);
    let frames = sink.order.iter().filter(|(_, skip)| skip.is_none()).count() as u64;
    assert_eq!(frames, summary.frames);
    // At most the sample cut off from its B at the stop is skipped.
    assert!(sink.order.len() as u64 - frames <= 1);
}

/// One frame's load: (t, estimate kg, hooked, the step's mass kg, hooked at, released at).
type FrameLoadRow = (f64, Option<f64>, bool, f64, Option<f64>, Option<f64>);

/// The frames' loads.
#[derive(Default)]
struct Loads(Vec<FrameLoadRow>);

impl Sink for Loads {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let l = f.load.expect("a load setting gives every frame a load");
        self.0.push((f.t, l.estimate_kg, l.hooked, l.mass_kg, l.hooked_at, l.released_at));
        Ok(CONTINUE)
    }
}

/// Simulate `scenario` for `seconds` (seed 0) and replay it with `--load auto`.
fn auto_load(scenario: &str, seconds: Option<f64>) -> (record::Params, Loads) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.mcap");
    let s = datasets::Scenario::builtin(scenario).unwrap();
    let duration = seconds.unwrap_or(s.duration_s);
    let sim_config = datasets::SimConfig::for_scenario(&s);
    datasets::simulate_to_log(s, sim_config, &path, datasets::LogOptions::new(duration), |_| {}).unwrap();
    let mut source = replay::LogSource::open(&path, record::TopicMap::default()).unwrap();
    let meta = source.params().unwrap();
    let cfg = ReplayConfig {
        step: StepParams { cable: meta.cable().unwrap(), gains: meta.gains.unwrap(), estimator: EstimatorKind::General, uncertainty: Default::default() },
        reference: ReferenceSource::Logged,
        load: replay::LoadSetting::Auto { hook: catenary::Hook::Sliding },
        ..config()
    };
    let mut sink = Loads::default();
    run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    (meta, sink)
}

fn meta_f64(meta: &record::Params, key: &str) -> f64 {
    meta.extra[key].parse().unwrap()
}

/// Mean and σ of the estimate over the hooked frames at least `settle` s from the hook and release.
fn hooked_mass(l: &Loads, settle: f64) -> (f64, f64) {
    let last = l.0.last().unwrap();
    let (h, r) = (last.4.unwrap(), last.5.unwrap_or(f64::INFINITY));
    let m: Vec<f64> = l.0.iter().filter(|x| x.2 && x.0 >= h + settle && x.0 <= r - settle).filter_map(|x| x.1).collect();
    let mu = m.iter().sum::<f64>() / m.len() as f64;
    (mu, (m.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / m.len() as f64).sqrt())
}

#[test]
fn auto_load_finds_the_transported_objects_mass_and_hook_time() {
    let (meta, loads) = auto_load("transport", None);
    let (m, hook, release) = (meta_f64(&meta, "load_mass"), meta_f64(&meta, "hook_time"), meta_f64(&meta, "release_time"));
    let last = loads.0.last().unwrap();
    let (found_hook, found_release) = (last.4.unwrap(), last.5.unwrap());
    let (mu, sigma) = hooked_mass(&loads, replay::load::SETTLE_S);
    println!(
        "transport: mass {mu:.5} ± {sigma:.5} kg (truth {m}), hooked at {found_hook:.3} s (truth {hook}), released at {found_release:.3} s (truth {release})"
    );
    assert!((mu - m).abs() < 0.1 * m, "{mu} vs {m}");
    assert!((found_hook - hook).abs() < 0.5, "{found_hook} vs {hook}");
    assert!((found_release - release).abs() < 0.5, "{found_release} vs {release}");
}

#[test]
fn auto_load_finds_the_umbrella_load() {
    let (meta, loads) = auto_load("umbrella", None);
    let (m, hook) = (meta_f64(&meta, "load_mass"), meta_f64(&meta, "hook_time"));
    let (mu, sigma) = hooked_mass(&loads, replay::load::SETTLE_S);
    let found_hook = loads.0.last().unwrap().4.unwrap();
    println!("umbrella: mass {mu:.5} ± {sigma:.5} kg (truth {m}), hooked at {found_hook:.3} s (truth {hook})");
    assert!((mu - m).abs() < 0.15 * m, "{mu} vs {m}");
}

#[test]
fn auto_load_finds_no_load_on_a_ten_minute_flower() {
    let (_, loads) = auto_load("flower", Some(600.0));
    let hooked = loads.0.iter().filter(|x| x.2).count();
    let worst = loads.0.iter().filter_map(|x| x.1).fold(0.0f64, |w, m| w.max(m.abs()));
    println!("flower 10 min: {} frames, largest |estimate| {worst:.5} kg, {hooked} hooked", loads.0.len());
    assert_eq!(hooked, 0);
    assert!(loads.0.last().unwrap().4.is_none());
}

/// The estimated lowest point of every frame.
#[derive(Default)]
struct Lowest(Vec<(Vec3, Option<Vec3>)>);

impl Sink for Lowest {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        self.0.push((f.estimate.lowest_point, f.load.and_then(|l| l.hook_point)));
        Ok(CONTINUE)
    }
}

/// Where a sliding hook carrying `kg` hangs on [`CABLE`] between `a` and `b`
/// at one height, solved here from the loaded catenary's equations rather
/// than by `between_loaded`. By symmetry the hook is midway, and each half
/// is an arc of length ℓ/2 with the one horizontal tension w a; at the hook
/// each pulls up by w λ/2 (together they hold the load's weight w λ,
/// λ = ℓ kg/m), so from A to the hook the signed arc length from the arc's
/// vertex runs from −(ℓ + λ)/2 to −λ/2. That run spans
/// `a (asinh((ℓ + λ)/2a) − asinh(λ/2a))` horizontally, which must be the
/// half-span s (it grows with a: bisection in ln a fixes a), and drops
/// `sqrt(a² + (ℓ + λ)²/4) − sqrt(a² + λ²/4)`.
fn symmetric_hook(a: &Vec3, b: &Vec3, kg: f64) -> Vec3 {
    assert!((a.z - b.z).abs() <= 1e-15, "ends at one height: {a:?} {b:?}");
    let s = 0.5 * (b - a).xy().norm();
    let lambda = CABLE.length * kg / CABLE.mass;
    let (end, hook) = (0.5 * (CABLE.length + lambda), 0.5 * lambda);
    let span = |ca: f64| ca * ((end / ca).asinh() - (hook / ca).asinh());
    let (mut lo, mut hi) = (1e-9f64, 1e9f64);
    assert!(span(lo) < s && span(hi) > s);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if span(mid) < s { lo = mid } else { hi = mid }
    }
    let ca = (lo * hi).sqrt();
    let mid = 0.5 * (a + b);
    Vec3::new(mid.x, mid.y, a.z - (ca.hypot(end) - ca.hypot(hook)))
}

#[test]
fn a_taut_loaded_cable_is_flagged_and_the_rest_hang_the_load() {
    let load = catenary::Load { mass: 0.02, hook: catenary::Hook::Sliding };
    let cfg = ReplayConfig { load: replay::LoadSetting::Known { load, from_s: None, until_s: None, in_controller: false }, ..config() };
    let mut source = IterSource::new(hover_events(3000, Some(1500)).into_iter(), None);
    let mut sink = Lowest::default();
    let summary = run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    assert_eq!((summary.frames, summary.flagged()), (2999, 1));
    // The hover is mapped for the unloaded cable: with 20 g on a sliding
    // hook the lowest point is the hook, below the unloaded one (the desired).
    let desired = datasets::builtin("hover").unwrap().setpoint(0.0).lowest_point;
    let (a, b) = map_setpoint(&CABLE, &datasets::builtin("hover").unwrap().setpoint(0.0)).unwrap();
    let exact = symmetric_hook(&a.position, &b.position, load.mass);
    for (low, hook) in &sink.0 {
        assert_eq!(Some(*low), *hook);
        assert!((low - exact).norm() < 1e-12 && low.z < desired.z - 0.02, "{low:?} vs {exact:?}, desired {desired:?}");
    }
}

/// The drawn cable of every frame (`replay::cable`), with its lowest point and ends.
#[derive(Default)]
struct Curves(Vec<(Vec3, [Vec3; 2], record::msg::Marker)>);

impl Sink for Curves {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let curve = replay::cable::estimated_curve(f, 16);
        let marker = replay::cable::cable_marker(f, 16);
        assert_eq!(marker.points, curve.iter().map(|p| record::msg::Point::from(*p)).collect::<Vec<_>>(), "the marker is the drawn curve");
        assert!(curve.contains(&f.estimate.lowest_point), "the lowest point {:?} is drawn: {curve:?}", f.estimate.lowest_point);
        self.0.push((f.estimate.lowest_point, [f.sample.pose_a.position, f.sample.pose_b.position], marker));
        assert_eq!((curve[0], curve[curve.len() - 1]), (self.0.last().unwrap().1[0], self.0.last().unwrap().1[1]), "from A to B");
        Ok(CONTINUE)
    }
}

/// With a load hung on the cable, the drawn cable is the loaded one the
/// estimate solved: it passes through the hook (the lowest point) exactly,
/// and the marker of a live publisher is that curve, stamped with the sample.
#[test]
fn the_drawn_loaded_cable_passes_through_the_hook() {
    let load = catenary::Load { mass: 0.02, hook: catenary::Hook::Sliding };
    let cfg = ReplayConfig { load: replay::LoadSetting::Known { load, from_s: None, until_s: None, in_controller: false }, ..config() };
    let mut source = IterSource::new(hover_events(300, None).into_iter(), None);
    let mut sink = Curves::default();
    run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(())).unwrap();
    assert_eq!(sink.0.len(), 300);
    let (a, b) = map_setpoint(&CABLE, &datasets::builtin("hover").unwrap().setpoint(0.0)).unwrap();
    let exact = symmetric_hook(&a.position, &b.position, load.mass);
    for (low, _, marker) in &sink.0 {
        assert!((low - exact).norm() < 1e-12, "{low:?} vs {exact:?}");
        assert_eq!((marker.kind, marker.action, marker.header.frame_id.as_str()), (4, 0, "world"));
    }
}

/// Stops the run after `n` frames, without failing.
struct StopAfter {
    n: u64,
    seen: u64,
    finished_with: Option<u64>,
}

impl Sink for StopAfter {
    fn push(&mut self, _: &Frame) -> Result<Flow, SinkError> {
        self.seen += 1;
        Ok(if self.seen >= self.n { ControlFlow::Break(()) } else { CONTINUE })
    }
    fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
        self.finished_with = Some(summary.frames);
        Ok(())
    }
}

#[test]
fn a_sink_that_says_stop_ends_the_run_and_every_sink_is_finished() {
    let mut source = IterSource::new(hover_events(20_000, None).into_iter(), Some(40_000));
    let (mut stop, mut all) = (StopAfter { n: 5_000, seen: 0, finished_with: None }, Log::default());
    let summary = run(&mut source, &config(), &mut (&mut all, &mut stop), &mut |_, _| ControlFlow::Continue(())).unwrap();
    assert_eq!(summary.stop, Some(replay::Stop::Sink));
    assert_eq!(summary.frames, 5_000, "nothing is handed out after the frame that said stop");
    assert_eq!(stop.finished_with, Some(5_000));
    assert!(all.finished, "the other sinks are finished too");
    assert_eq!(all.order.iter().filter(|(_, skip)| skip.is_none()).count(), 5_000, "every sink saw the same frames");
}

/// The hover's reference with a half-span that swings past the 2 m cable's
/// reach (s ≥ 1 m) for part of every second.
struct Stretching;

impl catenary::Reference for Stretching {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        let hover = datasets::builtin("hover").unwrap().setpoint(t);
        CatenarySetpoint {
            half_span: 0.8 + 0.3 * (std::f64::consts::TAU * t).sin(),
            half_span_rate: 0.3 * std::f64::consts::TAU * (std::f64::consts::TAU * t).cos(),
            ..hover
        }
    }
    fn duration(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        "stretching"
    }
}

/// A hover flown with a wobble, against the stretching reference.
fn wobbling_run(sinks: &mut dyn FnMut(&mut IterSource<std::vec::IntoIter<Event>>, &ReplayConfig) -> RunSummary) -> RunSummary {
    let mut events = hover_events(3000, Some(1700));
    for (k, e) in events.iter_mut().enumerate() {
        if let Event::PoseA { pose, .. } | Event::PoseB { pose, .. } = e {
            pose.position += Vec3::new(0.01 * (k as f64 * 0.01).sin(), 0.02 * (k as f64 * 0.003).cos(), 0.005 * (k as f64 * 0.02).sin());
        }
    }
    let mut source = IterSource::new(events.into_iter(), None);
    let cfg = ReplayConfig { reference: ReferenceSource::Trajectory(Box::new(Stretching)), ..config() };
    sinks(&mut source, &cfg)
}

#[test]
fn sinks_that_read_no_controller_get_the_same_frames_and_skips_without_it() {
    let go = |source: &mut IterSource<_>, cfg: &ReplayConfig, sink: &mut dyn Sink| run(source, cfg, sink, &mut |_, _| ControlFlow::Continue(())).unwrap();
    let mut full = Collect::reading(replay::Needs::ALL);
    let all = wobbling_run(&mut |src, cfg| go(src, cfg, &mut full));
    let mut lean = Collect::reading(replay::Needs::ESTIMATE);
    let estimate_only = wobbling_run(&mut |src, cfg| go(src, cfg, &mut lean));
    // The reference is out of reach for part of the run, one span is taut.
    let unreachable = full.skips.iter().filter(|s| s.reason == SkipReason::ReferenceUnreachable).count();
    assert!(unreachable > 500 && full.frames.len() > 1000, "{unreachable} {}", full.frames.len());
    assert_eq!(all, estimate_only);
    assert_eq!(full.skips, lean.skips);
    assert_eq!(full.frames.len(), lean.frames.len());
    let controlled = |f: &Frame| Frame {
        setpoint_a: Default::default(),
        setpoint_b: Default::default(),
        control_a: Default::default(),
        control_b: Default::default(),
        ..f.clone()
    };
    for (f, l) in full.frames.iter().zip(&lean.frames) {
        assert_ne!(f.control_a, l.control_a);
        assert_eq!(controlled(f), *l, "only the controller's parts differ, and they are left at their defaults");
    }
    // With one sink that reads it, every sink of the fan-out sees the controller.
    let (mut a, mut b) = (Collect::reading(replay::Needs::ESTIMATE), Collect::reading(replay::Needs::ALL));
    wobbling_run(&mut |src, cfg| go(src, cfg, &mut (&mut a, Some(&mut b), None::<Collect>)));
    assert_eq!(a.frames, full.frames);
    assert_eq!(b.frames, full.frames);
}

#[test]
fn sinks_that_read_no_attitude_get_b_unslerped_and_otherwise_the_same_frames() {
    // B a third of a period after A, turning about z by 0.01 rad a sample.
    let yaw_b = |k: i64| 0.01 * k as f64;
    let (a, b) = map_setpoint(&CABLE, &datasets::builtin("hover").unwrap().setpoint(0.0)).unwrap();
    let mut events = Vec::new();
    for k in 0..2000 {
        events.push(Event::PoseA { stamp_ns: k * PERIOD_NS, pose: pose(a.position) });
        let orientation = UnitQuaternion::from_axis_angle(&Vec3::z_axis(), yaw_b(k));
        events.push(Event::PoseB { stamp_ns: k * PERIOD_NS + PERIOD_NS / 3, pose: Pose { position: b.position, orientation } });
    }
    let replay = |needs| {
        let mut sink = Collect::reading(needs);
        let summary = run(&mut IterSource::new(events.clone().into_iter(), None), &config(), &mut sink, &mut |_, _| CONTINUE).unwrap();
        (summary, sink)
    };
    let (full_summary, full) = replay(replay::Needs { attitude: true, ..replay::Needs::ESTIMATE });
    let (lean_summary, lean) = replay(replay::Needs::ESTIMATE);
    assert_eq!(full_summary, lean_summary);
    assert_eq!(full.skips, lean.skips);
    assert!(full.frames.len() > 1900, "{}", full.frames.len());
    assert_eq!(full.frames.len(), lean.frames.len());
    for (f, l) in full.frames.iter().zip(&lean.frames) {
        // A at k periods: B's samples around it are k − 1 and k, about 2/3 of the way.
        let k = f.sample.stamp_ns / PERIOD_NS;
        let alpha = (PERIOD_NS - PERIOD_NS / 3) as f64 / PERIOD_NS as f64;
        let off = |p: &Pose, yaw: f64| p.orientation.angle_to(&UnitQuaternion::from_axis_angle(&Vec3::z_axis(), yaw));
        assert!(off(&f.sample.pose_b, yaw_b(k - 1) + 0.01 * alpha) < 1e-12, "slerped at sample {k}");
        assert!(off(&l.sample.pose_b, yaw_b(k - 1)) < 1e-12, "the B sample before, at sample {k}");
        let mut unslerped = f.clone();
        unslerped.sample.pose_b.orientation = l.sample.pose_b.orientation;
        assert_eq!(unslerped, *l, "only B's attitude differs");
    }
}
