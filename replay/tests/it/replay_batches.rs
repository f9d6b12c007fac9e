//! The parallel, batched replay (`replay::run`: slots reused between
//! batches, samples moved out of their batch, frames written in place) gives
//! exactly the frames of the plain sequential definition: the velocity filter
//! in order, then `replay_step` on each sample into a fresh frame. Over
//! several batches, with samples dropped by the associator in between and
//! logged controller outputs on only some samples (so a reused slot that kept
//! a stale part would show).

use std::ops::ControlFlow;

use catenary::{Catenary, ControlOutput, EstimatorKind, Gains, Vec3, map_setpoint};
use nalgebra::UnitQuaternion;
use replay::run::BATCH_ITEMS;
use replay::velocity::{DEFAULT_CUTOFF_HZ, VelocityEstimator};
use replay::{AssociationConfig, Event, IterSource, Pose, ReferenceSource, ReplayConfig, Skip, SkipReason, StepParams, Velocities, replay_step, run};
use testkit::collect::Collect;

const T0_NS: i64 = 1_700_000_000_000_000_000;
const PERIOD_NS: i64 = 8_333_333;
/// Three full batches and a part.
const SAMPLES: i64 = 3 * BATCH_ITEMS as i64 + 500;

fn config() -> ReplayConfig {
    ReplayConfig {
        step: StepParams {
            cable: Catenary { length: 2.0, mass: 0.05 },
            gains: Gains::paper_defaults(),
            estimator: EstimatorKind::General,
            uncertainty: Default::default(),
        },
        association: AssociationConfig::default(),
        reference: ReferenceSource::Trajectory(datasets::builtin("flower").unwrap()),
        t0_ns: None,
        velocity_cutoff_hz: DEFAULT_CUTOFF_HZ,
        load: Default::default(),
    }
}

/// A's sample `k` is dropped by the associator (a NaN pose).
fn is_bad(k: i64) -> bool {
    k % 97 == 5
}

/// A's sample `k` has logged controller outputs.
fn has_control(k: i64) -> bool {
    k % 3 == 0
}

/// The flower flown with a slow wobble; B 3 ms after A.
fn events(cfg: &ReplayConfig) -> Vec<Event> {
    let flower = datasets::builtin("flower").unwrap();
    let mut out = Vec::new();
    for k in 0..SAMPLES {
        let stamp_ns = T0_NS + k * PERIOD_NS;
        let t = (k * PERIOD_NS) as f64 * 1e-9;
        let (a, b) = map_setpoint(&cfg.step.cable, &flower.setpoint(t)).unwrap();
        let wobble = Vec3::new(0.01 * (3.0 * t).sin(), 0.0, 0.005 * (2.0 * t).cos());
        let pose = |p: Vec3| Pose { position: p + wobble, orientation: UnitQuaternion::from_euler_angles(0.02 * t.sin(), 0.0, 0.1 * t) };
        let mut pose_a = pose(a.position);
        if is_bad(k) {
            pose_a.position.x = f64::NAN;
        }
        out.push(Event::PoseA { stamp_ns, pose: pose_a });
        if has_control(k) {
            let control = ControlOutput { thrust: k as f64, ..ControlOutput::default() };
            out.push(Event::ControlA { stamp_ns, control: Box::new(control) });
            out.push(Event::ControlB { stamp_ns, control: Box::new(control) });
        }
        out.push(Event::PoseB { stamp_ns: stamp_ns + 3_000_000, pose: pose(b.position) });
    }
    out
}

fn replay_with_threads(threads: usize) -> Collect {
    let cfg = config();
    let events = events(&cfg);
    let total = events.len() as u64;
    let mut source = IterSource::new(events.into_iter(), Some(total));
    let mut sink = Collect::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| run(&mut source, &cfg, &mut [&mut sink], &mut |_, _| ControlFlow::Continue(()))).unwrap();
    sink
}

#[test]
fn batched_parallel_frames_equal_the_sequential_definition() {
    let cfg = config();
    let got = replay_with_threads(2);
    // The first A has no B before it (B lags by 3 ms); the bad ones are NaN.
    let bad = (0..SAMPLES).filter(|&k| is_bad(k)).count();
    assert_eq!(got.frames.len(), SAMPLES as usize - bad - 1);
    assert_eq!(got.skips[0], Skip { stamp_ns: T0_NS, reason: SkipReason::NoBracketingB });
    assert_eq!(got.skips.len(), bad + 1);
    assert!(got.skips[1..].iter().all(|s| s.reason == SkipReason::NonFinitePoseA));

    let mut velocity = VelocityEstimator::new(cfg.velocity_cutoff_hz);
    for (i, f) in got.frames.iter().enumerate() {
        let k = (f.sample.stamp_ns - T0_NS) / PERIOD_NS;
        assert_eq!(f.sample.index, i as u64);
        assert_eq!(f.t, (k * PERIOD_NS) as f64 * 1e-9);
        // Logged outputs only where the log has them: no stale box from a reused slot.
        assert_eq!(f.sample.logged_control.as_ref().map(|c| c[0].thrust), has_control(k).then_some(k as f64), "sample {k}");
        let desired = cfg.reference.desired(&f.sample, f.t).unwrap();
        let start = || {
            let (a, b) = map_setpoint(&cfg.step.cable, &desired).unwrap();
            Velocities { a: a.velocity, b: b.velocity }
        };
        let vel = velocity.update(f.t, &f.sample.pose_a.position, &f.sample.pose_b.position, start);
        let mut fresh = f.sample.clone();
        fresh.index = 0;
        let mut want = replay_step(fresh, f.t, &cfg.step, desired, &vel).unwrap();
        want.sample.index = i as u64;
        assert_eq!(&want, f, "frame {i} (sample {k})");
    }
}

#[test]
fn one_thread_and_two_give_the_same_frames() {
    let (one, two) = (replay_with_threads(1), replay_with_threads(2));
    assert_eq!(one.frames, two.frames);
    assert_eq!(one.skips, two.skips);
}
