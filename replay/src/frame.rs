//! The values that flow from a source to the sinks.

use catenary::{CatenarySetpoint, ControlOutput, Estimate, QuadSetpoint, Vec3};
use nalgebra::{Matrix3, UnitQuaternion};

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
    /// The mocap noise measured from the two pose streams when the sample
    /// was formed ([`crate::noise`]); `None` while too few poses have been
    /// seen, or when the noise is given rather than measured.
    pub measured_noise: Option<MeasuredNoise>,
}

/// The most a [`Sample`] may take, bytes. A 1-hour flight moves 432,000
/// samples from the reader to the step, so the rarely present parts (logged
/// controller outputs, simulator truth) are boxed. Checked at compile time,
/// so the figure cannot drift from the type (docs/ARCHITECTURE.md refers
/// here rather than quoting it).
pub const SAMPLE_MAX_BYTES: usize = 328;
const _: () = assert!(size_of::<Sample>() <= SAMPLE_MAX_BYTES, "Sample grew past SAMPLE_MAX_BYTES: box the new part or raise the bound");

/// Per-axis variances of A's and B's mocap positions, m², measured from the
/// pose streams themselves ([`crate::noise::NoiseMeter`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasuredNoise {
    pub variance_a: Vec3,
    pub variance_b: Vec3,
}

/// How far to trust the estimated lowest point: the noise the step
/// propagated and the first-order covariance it gives
/// (`catenary::Uncertainty::lowest_point_covariance`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LowestPointUncertainty {
    /// σ per axis of A's and B's positions (m) that went in; `None`: the
    /// noise is measured and too few poses had been seen yet.
    pub mocap_sigma: Option<[Vec3; 2]>,
    /// Whether `mocap_sigma` was measured from the streams (else given).
    pub mocap_sigma_measured: bool,
    /// σ of the cable length, m.
    pub cable_length_sigma_m: f64,
    /// Covariance of the lowest point, m², world x, y, z. `None` when
    /// `mocap_sigma` is, or where the Jacobian is undefined (see
    /// [`LowestPointUncertainty::jacobian_undefined`]).
    pub covariance: Option<Matrix3<f64>>,
}

impl LowestPointUncertainty {
    /// The predicted σ of the lowest point's x, y, z (m): the square roots of
    /// the covariance's diagonal.
    pub fn std(&self) -> Option<Vec3> {
        self.covariance.map(|c| Vec3::new(c[(0, 0)].max(0.0).sqrt(), c[(1, 1)].max(0.0).sqrt(), c[(2, 2)].max(0.0).sqrt()))
    }

    /// There was noise to propagate but no Jacobian to propagate it with.
    pub fn jacobian_undefined(&self) -> bool {
        self.mocap_sigma.is_some() && self.covariance.is_none()
    }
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
    /// How far to trust `estimate.lowest_point`.
    pub uncertainty: LowestPointUncertainty,
    /// The load on the cable (`None`: the replay has no load setting).
    pub load: Option<crate::load::FrameLoad>,
}
