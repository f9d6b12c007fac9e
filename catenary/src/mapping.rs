//! Trajectory mapping (paper eqs. 6–10): a catenary setpoint to each
//! quadrotor's desired position, velocity and acceleration.

use crate::{Catenary, CatenaryError, Vec3};

/// A desired state of the catenary: lowest point x_C (m, m/s, m/s²), yaw ψ
/// (rad, rad/s, rad/s²) and half-span s (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CatenarySetpoint {
    pub lowest_point: Vec3,
    pub velocity: Vec3,
    pub acceleration: Vec3,
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_accel: f64,
    pub half_span: f64,
    pub half_span_rate: f64,
    pub half_span_accel: f64,
}

/// A desired state of one quadrotor: position (m), velocity (m/s),
/// acceleration (m/s²), yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSetpoint {
    pub position: Vec3,
    pub velocity: Vec3,
    pub acceleration: Vec3,
    pub yaw: f64,
}

/// Map a catenary setpoint to the setpoints of quadrotors A and B.
pub fn map_setpoint(cable: &Catenary, sp: &CatenarySetpoint) -> Result<(QuadSetpoint, QuadSetpoint), CatenaryError> {
    let _ = (cable, sp);
    todo!()
}
