//! Synthetic frames with chosen errors, for tests and benchmarks of the
//! sinks without a log or a working estimator: the reference is a smooth
//! flower-like curve, the estimate is the reference minus the given errors
//! (so `errors` = desired − estimated holds exactly up to rounding), and the
//! quadrotors hang at ± s from the estimated lowest point along ψ. The
//! estimate's `shape` is a fixed real one (it is not plotted or tabulated).

use catenary::{Catenary, CatenaryError, CatenarySetpoint, ControlOutput, EstimatorKind, G, QuadSetpoint, Vec3};
use nalgebra::{Rotation3, UnitQuaternion};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use replay::{Errors, Frame, Pose, Sample};

/// Sag of the synthetic cable, metres.
const SAG_M: f64 = 0.3;

/// The reference at flight time `t` (seconds).
pub fn desired_at(t: f64) -> CatenarySetpoint {
    CatenarySetpoint {
        lowest_point: Vec3::new((0.2 * t).cos(), (0.3 * t).sin(), 1.0 + 0.1 * t.sin()),
        velocity: Vec3::new(-0.2 * (0.2 * t).sin(), 0.3 * (0.3 * t).cos(), 0.1 * t.cos()),
        acceleration: Vec3::new(-0.04 * (0.2 * t).cos(), -0.09 * (0.3 * t).sin(), -0.1 * t.sin()),
        yaw: 0.4 * (0.1 * t).sin(),
        yaw_rate: 0.04 * (0.1 * t).cos(),
        yaw_accel: -0.004 * (0.1 * t).sin(),
        half_span: 0.4 + 0.05 * (0.5 * t).sin(),
        half_span_rate: 0.025 * (0.5 * t).cos(),
        half_span_accel: -0.0125 * (0.5 * t).sin(),
    }
}

/// A frame at `t` with sample `index` (stamp = t in ns) whose errors are
/// `errors`. Fails only if the catenary estimator does.
pub fn frame(index: u64, t: f64, errors: Errors) -> Result<Frame, CatenaryError> {
    let mut f = template()?;
    set(&mut f, index, t, errors);
    Ok(f)
}

/// `errors.len()` frames at `rate_hz` from t = 0.
pub fn frames(errors: &[Errors], rate_hz: f64) -> Result<Vec<Frame>, CatenaryError> {
    let mut f = template()?;
    Ok(errors
        .iter()
        .enumerate()
        .map(|(i, e)| {
            set(&mut f, i as u64, i as f64 / rate_hz, *e);
            f.clone()
        })
        .collect())
}

/// Overwrite `f` in place as [`frame`] would build it (cheap: for benchmarks).
pub fn set(f: &mut Frame, index: u64, t: f64, errors: Errors) {
    let d = desired_at(t);
    let c = d.lowest_point - Vec3::new(errors.x, errors.y, errors.z);
    let yaw = d.yaw - errors.psi;
    let s = d.half_span - errors.s;
    let along = Vec3::new(-yaw.sin(), yaw.cos(), 0.0);
    let a = c - s * along + Vec3::new(0.0, 0.0, SAG_M);
    let b = c + s * along + Vec3::new(0.0, 0.0, SAG_M);
    let hover = Vec3::new(0.0, 0.0, 0.5 * G);
    f.sample.stamp_ns = (t * 1e9).round() as i64;
    f.sample.index = index;
    f.sample.pose_a.position = a;
    f.sample.pose_b.position = b;
    f.t = t;
    f.estimate.lowest_point = c;
    f.estimate.yaw = yaw;
    f.estimate.half_span = s;
    f.estimate.force_a = hover + 0.1 * along;
    f.estimate.force_b = hover - 0.1 * along;
    f.desired = d;
    f.setpoint_a.position = d.lowest_point - d.half_span * along + Vec3::new(0.0, 0.0, SAG_M);
    f.setpoint_b.position = d.lowest_point + d.half_span * along + Vec3::new(0.0, 0.0, SAG_M);
    f.control_a.force_desired = hover + Vec3::new(errors.x, errors.y, errors.z);
    f.control_a.thrust = f.control_a.force_desired.norm();
    f.control_b.force_desired = hover - Vec3::new(errors.x, errors.y, errors.z);
    f.control_b.thrust = f.control_b.force_desired.norm();
    f.errors = errors;
}

/// A frame whose estimate comes from [`catenary::estimate`] on a level
/// 0.8 m span of a 1 m, 50 g cable; [`set`] then overwrites what it varies.
pub fn template() -> Result<Frame, CatenaryError> {
    let cable = Catenary { length: 1.0, mass: 0.05 };
    let (a, b) = (Vec3::new(0.0, -0.4, 1.3), Vec3::new(0.0, 0.4, 1.3));
    let estimate = catenary::estimate(EstimatorKind::General, &cable, &a, &b)?;
    let pose = |p| Pose { position: p, orientation: UnitQuaternion::identity() };
    let quad = QuadSetpoint { position: Vec3::zeros(), velocity: Vec3::zeros(), acceleration: Vec3::zeros(), yaw: 0.0 };
    let control = ControlOutput { force_desired: Vec3::zeros(), thrust: 0.0, attitude_desired: Rotation3::identity(), cable_compensation: Vec3::zeros() };
    Ok(Frame {
        sample: Sample { stamp_ns: 0, index: 0, pose_a: pose(a), pose_b: pose(b), ..Default::default() },
        t: 0.0,
        estimate,
        desired: desired_at(0.0),
        setpoint_a: quad,
        setpoint_b: quad,
        control_a: control,
        control_b: control,
        errors: Errors::default(),
        uncertainty: Default::default(),
        load: None,
    })
}

/// `n` error samples like a real flight's: biased Gaussian noise per axis
/// (x, y: cm; z: larger and biased; ψ: rad; s: mm) with rare spikes.
pub fn flight_errors(n: usize, seed: u64) -> Vec<Errors> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut r = || -> f64 { rng.sample(StandardNormal) };
    (0..n)
        .map(|i| {
            let spike = if i % 997 == 13 { 5.0 } else { 1.0 };
            Errors { x: 0.023 + 0.022 * spike * r(), y: -0.019 + 0.034 * r(), z: 0.09 + 0.2 * r(), psi: 0.0107 + 0.006 * r(), s: 0.0035 + 0.017 * spike * r() }
        })
        .collect()
}
