//! A recorded flight's reference as a [`Reference`] the simulator can fly:
//! the logged setpoints (the `/catenary/setpoint` stream as the replay saw
//! it at each sample) interpolated in flight time, and any reference shifted
//! in time so that the simulator's t = 0 is the recording's first sample.

use std::sync::Arc;

use catenary::{CatenarySetpoint, Vec3, wrap_angle};

use datasets::{Reference, ScenarioError};

/// Setpoints sampled at known flight times, linearly interpolated.
///
/// Every field (lowest point, yaw, half-span and their first and second
/// derivatives) is interpolated between the two knots around t. Before the
/// first knot and after the last the reference holds the end knot at rest
/// (derivatives zero), as a CSV reference does; the first knot itself keeps
/// its derivatives (a flight that starts moving). Yaw is unwrapped on the way
/// in (each step taken the short way round), so a ±π crossing in the log does
/// not spin the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedReference {
    name: String,
    /// Knot times, seconds, strictly increasing.
    t_s: Vec<f64>,
    setpoints: Vec<CatenarySetpoint>,
}

impl LoggedReference {
    /// From `(flight time s, setpoint)` knots in time order. A knot whose
    /// time does not increase is dropped (a logged duplicate); a non-finite
    /// one is an error, as is having none.
    pub fn new(name: impl Into<String>, knots: impl IntoIterator<Item = (f64, CatenarySetpoint)>) -> Result<LoggedReference, ScenarioError> {
        let bad = |reason: String| ScenarioError::BadParameter { field: "reference", reason };
        let (mut t_s, mut setpoints): (Vec<f64>, Vec<CatenarySetpoint>) = (Vec::new(), Vec::new());
        for (t, mut sp) in knots {
            if !(t.is_finite() && finite(&sp)) {
                return Err(bad(format!("the logged setpoint at t = {t} s is not finite")));
            }
            if t_s.last().is_some_and(|last| t <= *last) {
                continue;
            }
            if let Some(prev) = setpoints.last() {
                sp.yaw = prev.yaw + wrap_angle(sp.yaw - prev.yaw);
            }
            t_s.push(t);
            setpoints.push(sp);
        }
        if t_s.is_empty() {
            return Err(bad("no logged setpoints to fly".into()));
        }
        Ok(LoggedReference { name: name.into(), t_s, setpoints })
    }

    /// How many knots there are.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether there are none (never: [`LoggedReference::new`] refuses that).
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

fn finite(sp: &CatenarySetpoint) -> bool {
    let v = [sp.lowest_point, sp.velocity, sp.acceleration];
    let s = [sp.yaw, sp.yaw_rate, sp.yaw_accel, sp.half_span, sp.half_span_rate, sp.half_span_accel];
    v.iter().all(|v| v.iter().all(|x| x.is_finite())) && s.iter().all(|x| x.is_finite())
}

fn at_rest(sp: &CatenarySetpoint) -> CatenarySetpoint {
    CatenarySetpoint { lowest_point: sp.lowest_point, yaw: sp.yaw, half_span: sp.half_span, ..Default::default() }
}

/// `a + f (b − a)`, field by field.
fn lerp(a: &CatenarySetpoint, b: &CatenarySetpoint, f: f64) -> CatenarySetpoint {
    let v = |x: Vec3, y: Vec3| x + (y - x) * f;
    let s = |x: f64, y: f64| x + (y - x) * f;
    CatenarySetpoint {
        lowest_point: v(a.lowest_point, b.lowest_point),
        velocity: v(a.velocity, b.velocity),
        acceleration: v(a.acceleration, b.acceleration),
        yaw: s(a.yaw, b.yaw),
        yaw_rate: s(a.yaw_rate, b.yaw_rate),
        yaw_accel: s(a.yaw_accel, b.yaw_accel),
        half_span: s(a.half_span, b.half_span),
        half_span_rate: s(a.half_span_rate, b.half_span_rate),
        half_span_accel: s(a.half_span_accel, b.half_span_accel),
    }
}

impl Reference for LoggedReference {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        let last = self.t_s.len() - 1;
        if t.is_nan() || t < self.t_s[0] {
            return at_rest(&self.setpoints[0]);
        }
        if t >= self.t_s[last] {
            return at_rest(&self.setpoints[last]);
        }
        // t_s[i] ≤ t < t_s[i + 1]; the simulator asks on a grid, so this hits knots exactly.
        let i = self.t_s.partition_point(|k| *k <= t) - 1;
        let f = (t - self.t_s[i]) / (self.t_s[i + 1] - self.t_s[i]);
        if f == 0.0 {
            return self.setpoints[i];
        }
        lerp(&self.setpoints[i], &self.setpoints[i + 1], f)
    }

    fn duration(&self) -> Option<f64> {
        self.t_s.last().copied()
    }

    fn name(&self) -> &str {
        &self.name
    }
}

/// `inner` seen `by_s` seconds later: `setpoint(t) = inner.setpoint(t + by_s)`.
/// The simulator starts at t = 0; a recording whose first sample is at
/// flight time t₁ is flown as its reference shifted by t₁.
#[derive(Clone)]
pub struct Shifted {
    pub inner: Arc<dyn Reference>,
    pub by_s: f64,
}

impl Reference for Shifted {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        self.inner.setpoint(t + self.by_s)
    }

    fn duration(&self) -> Option<f64> {
        self.inner.duration().map(|d| (d - self.by_s).max(0.0))
    }

    fn name(&self) -> &str {
        self.inner.name()
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    fn sp(z: f64, yaw: f64) -> CatenarySetpoint {
        CatenarySetpoint { lowest_point: Vec3::new(0.0, 0.0, z), velocity: Vec3::new(0.0, 0.0, 1.0), yaw, half_span: 0.4, ..Default::default() }
    }

    #[test]
    fn knots_are_hit_exactly_and_halfway_is_the_mean() {
        let r = LoggedReference::new("log", [(0.0, sp(1.0, 0.0)), (0.5, sp(2.0, 0.1)), (1.0, sp(4.0, 0.2))]).unwrap();
        assert_eq!(r.setpoint(0.5), sp(2.0, 0.1));
        let mid = r.setpoint(0.75);
        assert!((mid.lowest_point.z - 3.0).abs() < 1e-15 && (mid.yaw - 0.15).abs() < 1e-15);
        assert_eq!(mid.velocity.z, 1.0);
        // Ends hold at rest.
        assert_eq!(r.setpoint(7.0).velocity, Vec3::zeros());
        assert_eq!(r.setpoint(7.0).lowest_point.z, 4.0);
        assert_eq!(r.setpoint(-1.0).lowest_point.z, 1.0);
        assert_eq!(r.duration(), Some(1.0));
    }

    #[test]
    fn yaw_is_unwrapped_across_pi_and_duplicates_are_dropped() {
        let r = LoggedReference::new("log", [(0.0, sp(0.0, PI - 0.1)), (0.0, sp(9.0, 0.0)), (1.0, sp(0.0, -PI + 0.1))]).unwrap();
        assert_eq!(r.len(), 2);
        assert!((r.setpoint(0.5).yaw - PI).abs() < 1e-12, "{}", r.setpoint(0.5).yaw);
    }

    #[test]
    fn no_knots_or_a_non_finite_one_is_refused() {
        assert!(LoggedReference::new("log", []).is_err());
        assert!(LoggedReference::new("log", [(0.0, sp(f64::NAN, 0.0))]).is_err());
    }

    #[test]
    fn a_shifted_reference_starts_later() {
        let r: Arc<dyn Reference> = Arc::new(LoggedReference::new("log", [(0.0, sp(1.0, 0.0)), (2.0, sp(3.0, 0.0))]).unwrap());
        let s = Shifted { inner: r, by_s: 1.0 };
        assert!((s.setpoint(0.0).lowest_point.z - 2.0).abs() < 1e-15);
        assert_eq!(s.duration(), Some(1.0));
    }
}
