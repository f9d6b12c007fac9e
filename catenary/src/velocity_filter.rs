//! The controller's velocity from mocap positions, as a real system has
//! it: a finite difference through a first-order low-pass. The simulator's
//! controller and the replay's re-run controller use this one filter.

use crate::Vec3;

/// Velocity from successive positions: finite difference through a
/// first-order low-pass with cut-off `cutoff_hz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityFilter {
    cutoff_hz: f64,
    last: Option<(f64, Vec3)>,
    /// The current estimate, m/s.
    pub velocity: Vec3,
}

impl VelocityFilter {
    /// A filter starting at `velocity`.
    pub fn new(cutoff_hz: f64, velocity: Vec3) -> VelocityFilter {
        VelocityFilter { cutoff_hz, last: None, velocity }
    }

    /// Feed a position measured at `t`; returns the filtered velocity.
    pub fn update(&mut self, t: f64, position: Vec3) -> Vec3 {
        if let Some((t0, p0)) = self.last {
            let dt = t - t0;
            if dt > 0.0 {
                let raw = (position - p0) / dt;
                let alpha = 1.0 - (-std::f64::consts::TAU * self.cutoff_hz * dt).exp();
                self.velocity += alpha * (raw - self.velocity);
            }
        }
        self.last = Some((t, position));
        self.velocity
    }
}
