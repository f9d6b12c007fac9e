//! The geometric controller (paper eq. 11, corrected) and Lee's SO(3)
//! attitude controller (Lee, Leok, McClamroch 2010).

use nalgebra::{Rotation3, Vector3};

use crate::{QuadSetpoint, Vec3};

/// Controller gains and the quadrotor model, with the authors' defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position gain K_p, N/m, per axis.
    pub kp: Vec3,
    /// Velocity gain K_v, N·s/m, per axis.
    pub kv: Vec3,
    /// Attitude gain K_R, N·m/rad, per axis.
    pub kr: Vec3,
    /// Angular-rate gain K_Ω, N·m·s/rad, per axis.
    pub komega: Vec3,
    /// Quadrotor mass, kg.
    pub quad_mass: f64,
    /// Inertia diagonal, kg·m².
    pub inertia: Vec3,
    /// Thrust limit per quadrotor, newtons.
    pub max_thrust: f64,
    /// Add the cable-force compensation term to the desired force.
    pub tension_compensation: bool,
}

/// A quadrotor's measured state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadState {
    pub position: Vec3,
    pub velocity: Vec3,
    pub attitude: Rotation3<f64>,
    /// Body angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
}

/// What the position controller commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Desired force f^d, newtons, world frame.
    pub force_desired: Vec3,
    /// Collective thrust f, newtons (clamped to [0, max_thrust]).
    pub thrust: f64,
    /// Desired attitude R^d.
    pub attitude_desired: Rotation3<f64>,
    /// Cable-force compensation term, newtons (−force of the cable on the quadrotor).
    pub cable_compensation: Vec3,
}

/// Desired force, attitude and thrust for one quadrotor. `cable_force` is the
/// force of the cable on this quadrotor (newtons); it is compensated when
/// `gains.tension_compensation` is set.
pub fn position_control(gains: &Gains, sp: &QuadSetpoint, position: &Vec3, velocity: &Vec3, cable_force: &Vec3) -> ControlOutput {
    let _ = (gains, sp, position, velocity, cable_force);
    todo!()
}

/// Lee's SO(3) attitude moment, N·m, body frame, tracking `desired` with zero
/// desired angular velocity.
pub fn attitude_moment(gains: &Gains, state: &QuadState, desired: &Rotation3<f64>) -> Vector3<f64> {
    let _ = (gains, state, desired);
    todo!()
}
