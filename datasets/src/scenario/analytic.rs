//! The paper's closed-form references: `flower` (Exp. 1.1), `line` (Exp. 2),
//! and a static `hover`. Derivatives are exact.

use catenary::{CatenarySetpoint, Vec3};

use super::Reference;

/// Exp. 1.1: x_C^d = [0, 0, 0.4], ψ(t) = t/10, s(t) = 0.35 + 0.15 cos t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flower {
    /// x_C^d, metres.
    pub lowest_point: Vec3,
    /// ψ rate, rad/s (paper: 1/10).
    pub yaw_rate: f64,
    /// Mean half-span, metres (paper: 0.35).
    pub mean_half_span: f64,
    /// Half-span amplitude, metres (paper: 0.15).
    pub half_span_amplitude: f64,
    /// Angular frequency of s, rad/s (paper: 1).
    pub omega: f64,
}

impl Flower {
    /// The paper's parameters.
    pub fn paper() -> Flower {
        Flower { lowest_point: Vec3::new(0.0, 0.0, 0.4), yaw_rate: 0.1, mean_half_span: 0.35, half_span_amplitude: 0.15, omega: 1.0 }
    }
}

impl Reference for Flower {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        let (sin, cos) = (self.omega * t).sin_cos();
        let w = self.omega;
        CatenarySetpoint {
            lowest_point: self.lowest_point,
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
            yaw: self.yaw_rate * t,
            yaw_rate: self.yaw_rate,
            yaw_accel: 0.0,
            half_span: self.mean_half_span + self.half_span_amplitude * cos,
            half_span_rate: -self.half_span_amplitude * w * sin,
            half_span_accel: -self.half_span_amplitude * w * w * cos,
        }
    }
    fn duration(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        "flower"
    }
}

/// Exp. 2: x_C^d(t) = [t, 0, 0.3], ψ = 0, s = 0.3, except
/// s = 0.3 + 0.6 sin t for 4π ≤ t < 5π.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Speed along x, m/s (paper: 1).
    pub speed: f64,
    /// Height of the lowest point, metres (paper: 0.3).
    pub height: f64,
    /// Half-span outside the widening, metres (paper: 0.3).
    pub half_span: f64,
    /// Amplitude of the widening, metres (paper: 0.6).
    pub widening: f64,
}

impl Line {
    /// The paper's parameters.
    pub fn paper() -> Line {
        Line { speed: 1.0, height: 0.3, half_span: 0.3, widening: 0.6 }
    }
}

impl Reference for Line {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        let pi = std::f64::consts::PI;
        let widening = (4.0 * pi..5.0 * pi).contains(&t);
        let (sin, cos) = t.sin_cos();
        let (s, s_dot, s_ddot) =
            if widening { (self.half_span + self.widening * sin, self.widening * cos, -self.widening * sin) } else { (self.half_span, 0.0, 0.0) };
        CatenarySetpoint {
            lowest_point: Vec3::new(self.speed * t, 0.0, self.height),
            velocity: Vec3::new(self.speed, 0.0, 0.0),
            acceleration: Vec3::zeros(),
            yaw: 0.0,
            yaw_rate: 0.0,
            yaw_accel: 0.0,
            half_span: s,
            half_span_rate: s_dot,
            half_span_accel: s_ddot,
        }
    }
    fn duration(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        "line"
    }
}

/// A static catenary: fixed lowest point, yaw and half-span.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hover {
    /// metres.
    pub lowest_point: Vec3,
    /// radians.
    pub yaw: f64,
    /// metres.
    pub half_span: f64,
}

impl Default for Hover {
    /// x_C = [0, 0, 0.4], ψ = 0, s = 0.35: the flower's centre.
    fn default() -> Hover {
        Hover { lowest_point: Vec3::new(0.0, 0.0, 0.4), yaw: 0.0, half_span: 0.35 }
    }
}

impl Reference for Hover {
    fn setpoint(&self, _t: f64) -> CatenarySetpoint {
        CatenarySetpoint { lowest_point: self.lowest_point, yaw: self.yaw, half_span: self.half_span, ..Default::default() }
    }
    fn duration(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        "hover"
    }
}
