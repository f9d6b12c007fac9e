//! The values that flow from a source to the sinks.

use catenary::{CatenarySetpoint, ControlOutput, Estimate, QuadSetpoint, Vec3};
use nalgebra::UnitQuaternion;

/// A rigid-body pose from mocap: position (metres, world, z up) and attitude.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    pub position: Vec3,
    pub orientation: UnitQuaternion<f64>,
}

/// Ground truth a simulator knows (from the log's `/sim/…` topics).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Truth {
    /// True lowest point of the cable, metres.
    pub lowest_point: Option<Vec3>,
    /// True quadrotor positions, metres.
    pub position_a: Option<Vec3>,
    pub position_b: Option<Vec3>,
}

/// One instant of mocap on the sample clock (quadrotor A's header stamps),
/// with B interpolated to it and what the log holds at that stamp.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sample {
    /// Header stamp of A's pose, nanoseconds.
    pub stamp_ns: i64,
    /// Index of this sample among the kept samples, from 0.
    pub index: u64,
    pub pose_a: Pose,
    pub pose_b: Pose,
    /// The setpoint logged at (or last before) this stamp, if the log has one.
    pub logged_setpoint: Option<CatenarySetpoint>,
    /// Controller outputs logged for this stamp (A, B), if the log has them.
    /// Boxed, as is `truth`: most logs have neither, and a sample is moved
    /// between the reader and the step (see ARCHITECTURE.md).
    pub logged_control: Option<Box<[ControlOutput; 2]>>,
    pub truth: Option<Box<Truth>>,
}

/// Errors, desired − estimated: lowest point x, y, z (metres), yaw ψ
/// (radians, wrapped to (−π, π]) and half-span s (metres).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Errors {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub psi: f64,
    pub s: f64,
}

impl Errors {
    /// Norm of the 3-D lowest-point error, metres.
    pub fn position_norm(&self) -> f64 {
        (self.x * self.x + self.y * self.y + self.z * self.z).sqrt()
    }
}

/// A sample plus what the replay computed from it. (`Default` is a
/// placeholder: the replay keeps a batch of frames and overwrites them.)
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    pub sample: Sample,
    /// Flight time, seconds from the reference t0.
    pub t: f64,
    pub estimate: Estimate,
    /// The reference at `t`.
    pub desired: CatenarySetpoint,
    pub setpoint_a: QuadSetpoint,
    pub setpoint_b: QuadSetpoint,
    /// The re-run controller outputs for A and B.
    pub control_a: ControlOutput,
    pub control_b: ControlOutput,
    pub errors: Errors,
    /// The load on the cable (`None`: the replay has no load setting).
    pub load: Option<crate::load::FrameLoad>,
}
