//! The maths of the catenary robot (D'Antonio, Cardona and Saldaña, RA-L 2021):
//! the cable model and its solver, shape and tension, the trajectory mapping,
//! the controller and the estimator. Pure functions on nalgebra types, no I/O.
//!
//! Conventions (downstream code and checks rely on them):
//! - world frame z up, SI units (metres, seconds, kilograms, newtons), radians;
//! - the catenary frame's y-axis runs along the cable from A to B, so
//!   `ψ = atan2(−(x_B − x_A), y_B − y_A)`;
//! - the half-span `s` is half the horizontal distance between the two ends;
//! - forces are those the cable exerts on the end bodies, in newtons.
//!
//! Entry points:
//! - [`solve_a`] (Halley/Newton, exact to double precision), [`solve_a_bisection`]
//!   (the paper's method, a baseline) and [`a_derivatives`] (ȧ, ä in closed form);
//! - [`Catenary::between`] → [`Shape`]: the general catenary between two
//!   points at any heights (vertex, lowest point, sag, end forces,
//!   [`Shape::sample`] for drawing);
//! - [`Catenary::between_loaded`] → [`LoadedShape`]: the exact loaded
//!   catenary, a point [`Load`] on a sliding or fixed [`Hook`] (two arcs with
//!   one horizontal tension: hook, lowest point, end forces, arc length to
//!   the hook, [`LoadedShape::sample`]);
//! - [`map_setpoint`]: a [`CatenarySetpoint`] (x_C, ψ, s and their
//!   derivatives) to the two quadrotors' [`QuadSetpoint`]s (paper eqs. 5–10);
//! - [`position_control`] and [`attitude_moment`] with [`Gains`] (eq. 13
//!   corrected, the tilt bounded by [`limit_tilt`]; Lee et al. 2010);
//! - [`Reference`], a desired trajectory of flight time (the scenarios
//!   implement it in `datasets`), and [`VelocityFilter`], the controller's
//!   velocity from mocap positions (the simulator and the replay share it);
//! - [`estimate`] → [`Estimate`]: the cable from the two positions, in the
//!   `General` or the `Paper` model; [`estimate_loaded`] with a known load,
//!   and [`map_setpoint_loaded`], the mapping for a cable carrying one;
//! - [`Shape::lowest_point_jacobian`] (or [`Catenary::lowest_point_jacobian`])
//!   → [`LowestPointJacobian`]: how the lowest point moves with the ends and
//!   the length, in closed form; [`Uncertainty::lowest_point_covariance`]:
//!   its first-order covariance from the noise on the ends and the length.
//!
//! Departures from the paper are listed, with reasons, in `docs/ERRATA.md`.

pub mod controller;
pub mod error;
pub mod estimator;
pub mod jacobian;
pub mod loaded;
pub mod mapping;
pub mod reference;
pub mod shape;
pub mod solve;
pub mod velocity_filter;

pub use controller::{ControlOutput, DEFAULT_MAX_TILT, Gains, QuadState, attitude_moment, desired_attitude, limit_tilt, position_control};
pub use error::{CatenaryError, Compact};
pub use estimator::{Estimate, EstimatorKind, estimate, estimate_into, estimate_loaded, yaw_of};
pub use jacobian::{LowestPointJacobian, Uncertainty};
pub use loaded::{Hook, HookParseError, Load, LoadedShape};
pub use mapping::{CatenarySetpoint, QuadSetpoint, check_setpoint, map_setpoint, map_setpoint_loaded};
pub use reference::Reference;
pub use shape::{Catenary, Shape};
pub use solve::{ParamRates, a_derivatives, solve_a, solve_a_bisection};
pub use velocity_filter::VelocityFilter;

/// Standard gravity used throughout, m/s².
pub const G: f64 = 9.81;

/// 3-vector of f64 (metres, m/s, newtons … as documented at each use).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Wrap an angle to (−π, π], radians (NaN and infinities give NaN).
pub fn wrap_angle(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..=PI).contains(&x) && x != -PI {
        return x;
    }
    let y = x.rem_euclid(TAU);
    if y > PI { y - TAU } else { y }
}
