//! The replay step: a pure function from one sample, the flight parameters
//! and the reference setpoint at its time to a [`Frame`] — the estimate and
//! its uncertainty, the mapped quadrotor setpoints, the re-run controller
//! outputs and the errors.

use catenary::{Catenary, CatenaryError, CatenarySetpoint, EstimatorKind, Gains, Vec3, position_control, wrap_angle};

use crate::load;
use crate::skip::SkipReason;
use crate::uncertainty::{UncertaintyParams, lowest_point_uncertainty_into};
use crate::{Errors, Frame, Sample};

/// What the replay step needs besides the sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepParams {
    pub cable: Catenary,
    pub gains: Gains,
    pub estimator: EstimatorKind,
    /// The noise propagated to the lowest point's covariance.
    pub uncertainty: UncertaintyParams,
}

/// The velocities the re-run controller uses for A and B, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Velocities {
    pub a: Vec3,
    pub b: Vec3,
}

/// Errors desired − estimated, ψ wrapped to (−π, π].
pub fn errors(desired: &CatenarySetpoint, lowest_point: &Vec3, yaw: f64, half_span: f64) -> Errors {
    let d = desired.lowest_point - lowest_point;
    Errors { x: d.x, y: d.y, z: d.z, psi: wrap_angle(desired.yaw - yaw), s: desired.half_span - half_span }
}

/// Whether the quadrotors are at least a cable length apart (the span has
/// reached the cable: taut or impossible).
pub fn span_reaches_cable(sample: &Sample, cable: &Catenary) -> bool {
    (sample.pose_b.position - sample.pose_a.position).norm() >= cable.length
}

/// Rerun the estimator, the mapping and the controller on one sample at
/// flight time `t` (seconds) against the `desired` setpoint.
///
/// The controller compensates the cable force of the estimated shape (the
/// force the cable exerts on each quadrotor where they are), as the online
/// controller does. A sample whose span reaches the cable length, or whose
/// model fails, is skipped with its reason. A load in `frame.load` (set by
/// the replay's sequential stage) hangs on the cable: see [`crate::load`].
pub fn replay_step(sample: Sample, t: f64, p: &StepParams, desired: CatenarySetpoint, vel: &Velocities) -> Result<Frame, SkipReason> {
    let mut frame = Frame { sample, ..Frame::default() };
    replay_step_in_place(&mut frame, t, p, desired, vel)?;
    Ok(frame)
}

/// [`replay_step`] on the sample `frame` already holds, written into the
/// frame field by field. The replay keeps one batch of frames and moves each
/// sample straight into its frame: a frame is over a kilobyte, and building
/// it apart and moving it into place cost a tenth of the replay. On an error
/// the frame is left partly written and must not be used.
pub fn replay_step_in_place(frame: &mut Frame, t: f64, p: &StepParams, desired: CatenarySetpoint, vel: &Velocities) -> Result<(), SkipReason> {
    replay_step_parts(frame, t, p, desired, Some(vel))
}

/// [`replay_step_in_place`], with the controller only if `vel` is given
/// (some sink reads it: [`crate::Needs`]). Without it the reference is only
/// checked, so the frame is skipped exactly when the mapping would fail, and
/// the quadrotor setpoints and outputs are left as they are.
pub(crate) fn replay_step_parts(frame: &mut Frame, t: f64, p: &StepParams, desired: CatenarySetpoint, vel: Option<&Velocities>) -> Result<(), SkipReason> {
    if span_reaches_cable(&frame.sample, &p.cable) {
        return Err(SkipReason::SpanAtCableLength);
    }
    let (pa, pb) = (frame.sample.pose_a.position, frame.sample.pose_b.position);
    let (hook, forces) = load::estimate_with(frame.load.as_ref(), p.estimator, &p.cable, [&pa, &pb], &mut frame.estimate).map_err(model_reason)?;
    if let Some(l) = frame.load.as_mut() {
        l.hook_point = hook;
        l.cable = Some(p.cable);
    }
    // The covariance is the unloaded model's: under a hung load it is left
    // out (no covariance, counted), never a wrong one.
    lowest_point_uncertainty_into(&frame.estimate, p.estimator, p.cable.length, &frame.sample, &p.uncertainty, &mut frame.uncertainty);
    if hook.is_some() {
        frame.uncertainty.covariance = None;
    }
    match vel {
        Some(vel) => {
            (frame.setpoint_a, frame.setpoint_b) = load::map_with(frame.load.as_ref(), &p.cable, &desired).map_err(|_| SkipReason::ReferenceUnreachable)?;
            frame.control_a = position_control(&p.gains, &frame.setpoint_a, &pa, &vel.a, &forces[0]);
            frame.control_b = position_control(&p.gains, &frame.setpoint_b, &pb, &vel.b, &forces[1]);
        }
        None => load::check_with(frame.load.as_ref(), &p.cable, &desired).map_err(|_| SkipReason::ReferenceUnreachable)?,
    }
    let est = &frame.estimate;
    frame.errors = errors(&desired, &est.lowest_point, est.yaw, est.half_span);
    frame.t = t;
    frame.desired = desired;
    Ok(())
}

fn model_reason(e: CatenaryError) -> SkipReason {
    match e {
        CatenaryError::Taut { .. } => SkipReason::SpanAtCableLength,
        _ => SkipReason::ModelFailed,
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::UnitQuaternion;

    use super::*;
    use crate::Pose;

    fn sample(a: Vec3, b: Vec3) -> Sample {
        let pose = |p| Pose { position: p, orientation: UnitQuaternion::identity() };
        Sample { stamp_ns: 0, index: 0, pose_a: pose(a), pose_b: pose(b), ..Default::default() }
    }

    fn params() -> StepParams {
        StepParams {
            cable: Catenary { length: 2.0, mass: 0.0076 },
            gains: Gains::paper_defaults(),
            estimator: EstimatorKind::General,
            uncertainty: UncertaintyParams { mocap_sigma_m: Some(1e-3), cable_length_sigma_m: 0.005 },
        }
    }

    #[test]
    fn yaw_error_is_wrapped_to_the_half_open_interval() {
        let d = CatenarySetpoint { yaw: PI - 0.1, ..Default::default() };
        let e = errors(&d, &Vec3::zeros(), -PI + 0.1, 0.0);
        assert!((e.psi - (-0.2)).abs() < 1e-12, "{}", e.psi);
        let d = CatenarySetpoint { yaw: PI / 2.0, ..Default::default() };
        let e = errors(&d, &Vec3::zeros(), -PI / 2.0, 0.0);
        assert_eq!(e.psi, PI);
    }

    #[test]
    fn a_sample_on_the_mapped_setpoint_has_zero_error_and_hover_force() {
        // Put the quadrotors exactly where the mapping wants them, at rest:
        // the estimate gives back the setpoint, and the controller asks for
        // weight plus the cable's pull.
        let p = params();
        let desired = CatenarySetpoint { lowest_point: Vec3::new(0.3, -0.2, 0.5), yaw: 0.4, half_span: 0.6, ..Default::default() };
        let (sa, sb) = catenary::map_setpoint(&p.cable, &desired).unwrap();
        let f = replay_step(sample(sa.position, sb.position), 1.0, &p, desired, &Velocities::default()).unwrap();
        for e in [f.errors.x, f.errors.y, f.errors.z, f.errors.psi, f.errors.s] {
            assert!(e.abs() < 1e-9, "{:?}", f.errors);
        }
        let m = p.gains.quad_mass;
        let want_a = Vec3::new(0.0, 0.0, m * catenary::G) - f.estimate.force_a;
        assert!((f.control_a.force_desired - want_a).norm() < 1e-12);
        // The two ends together carry the cable's weight.
        let w = p.cable.mass * catenary::G;
        assert!((f.estimate.force_a.z + f.estimate.force_b.z + w).abs() < 1e-9);
        assert_eq!(f.t, 1.0);
    }

    #[test]
    fn a_span_at_or_beyond_the_cable_length_is_skipped() {
        let p = params();
        let r = replay_step(sample(Vec3::zeros(), Vec3::new(0.0, 2.0, 0.0)), 0.0, &p, CatenarySetpoint::default(), &Velocities::default());
        assert_eq!(r.unwrap_err(), SkipReason::SpanAtCableLength);
        let r = replay_step(sample(Vec3::zeros(), Vec3::new(1.5, 1.5, 0.3)), 0.0, &p, CatenarySetpoint::default(), &Velocities::default());
        assert_eq!(r.unwrap_err(), SkipReason::SpanAtCableLength);
    }

    #[test]
    fn a_reference_the_cable_cannot_reach_is_skipped_as_unreachable() {
        let p = params();
        let desired = CatenarySetpoint { half_span: 1.5, ..Default::default() };
        let r = replay_step(sample(Vec3::new(0.0, -0.5, 1.0), Vec3::new(0.0, 0.5, 1.0)), 0.0, &p, desired, &Velocities::default());
        assert_eq!(r.unwrap_err(), SkipReason::ReferenceUnreachable);
    }
}
