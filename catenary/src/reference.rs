//! A desired trajectory of the catenary robot: the lowest point x_C, yaw ψ
//! and half-span s with their first and second time derivatives at a flight
//! time t (seconds from the flight's t0). The scenarios of the paper
//! implement it in `datasets`; the replay evaluates it.

use crate::CatenarySetpoint;

/// A desired trajectory of the catenary robot.
pub trait Reference: Send + Sync {
    /// The desired setpoint at `t` seconds from t0, with first and second
    /// derivatives (analytic where the trajectory allows).
    fn setpoint(&self, t: f64) -> CatenarySetpoint;
    /// Where the trajectory ends, seconds from t0 (`None`: defined for all t).
    fn duration(&self) -> Option<f64>;
    /// A short name (`flower`, a file name …).
    fn name(&self) -> &str;
}
