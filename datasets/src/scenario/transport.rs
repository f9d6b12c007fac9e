//! Exp. 4's `transport`: the robot takes off, brings the cable's lowest
//! point in under the hook of an object resting on a stand, rises and lifts
//! it, carries it to a second stand and sets it down, then slides the cable
//! out of the hook and climbs away.
//!
//! The paper gives no trajectory for Exp. 4; this one is built from
//! rest-to-rest legs (each a one-segment minimum-snap trajectory, so a
//! straight line with a smooth 7th-order profile) with pauses between them,
//! at s = 0.3 m and ψ = 0 (the cable in the y–z plane, so moving along x
//! moves it sideways, into and out of the hook).

use catenary::{CatenarySetpoint, Vec3};

use super::{MinSnap, Reference};
use crate::ScenarioError;

/// A stand the object can rest on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stand {
    /// Where the object's hook is while the object rests here, metres.
    pub hook: Vec3,
    /// The object stays on the stand while its hook is within this
    /// horizontal distance of `hook`, metres; the cable catches the hook when
    /// its lowest point comes within it, below the hook.
    pub radius_m: f64,
}

/// The transport trajectory: legs of the lowest point between waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct Transport {
    legs: Vec<MinSnap>,
    half_span: f64,
    yaw: f64,
    end_time: f64,
}

impl Transport {
    /// The stand the object starts on and the one it is set down on.
    pub const STANDS: [Stand; 2] = [Stand { hook: Vec3::new(0.0, 0.0, 0.35), radius_m: 0.1 }, Stand { hook: Vec3::new(1.2, 0.6, 0.35), radius_m: 0.1 }];
    /// (lowest point at the end of the leg [m], leg duration [s], pause after it [s]),
    /// from the start point [-1, 0, 0.2]: take-off climb, in under the hook
    /// (10 cm below it), up (the lift), carry, down (the set-down), out of
    /// the hook sideways, climb away.
    pub const LEGS: [([f64; 3], f64, f64); 7] = [
        ([-1.0, 0.0, 0.6], 4.0, 1.0),
        ([0.0, 0.0, 0.25], 6.0, 2.0),
        ([0.0, 0.0, 0.75], 5.0, 2.0),
        ([1.2, 0.6, 0.75], 7.0, 2.0),
        ([1.2, 0.6, 0.25], 5.0, 2.0),
        ([1.6, 0.6, 0.25], 4.0, 1.0),
        ([1.6, 0.6, 0.6], 3.0, 3.0),
    ];
    /// Where the lowest point starts, metres.
    pub const START: [f64; 3] = [-1.0, 0.0, 0.2];

    /// The trajectory above, at s = 0.3 m, ψ = 0.
    pub fn paper() -> Result<Transport, ScenarioError> {
        let v = |w: [f64; 3]| Vec3::new(w[0], w[1], w[2]);
        let mut from = v(Self::START);
        let mut t = 0.0;
        let mut legs = Vec::with_capacity(Self::LEGS.len());
        for (to, duration, pause) in Self::LEGS {
            legs.push(MinSnap::new(&[from, v(to)], &[duration], t)?);
            (from, t) = (v(to), t + duration + pause);
        }
        Ok(Transport { legs, half_span: 0.3, yaw: 0.0, end_time: t })
    }

    /// When the last pause ends, seconds: the scenario's duration.
    pub fn end_time(&self) -> f64 {
        self.end_time
    }

    /// The leg flying at `t`, or the last one started before it (resting at
    /// its end), or the first one (resting at its start).
    fn leg(&self, t: f64) -> &MinSnap {
        let started = self.legs.partition_point(|l| l.start_time() <= t);
        &self.legs[started.saturating_sub(1)]
    }
}

impl Reference for Transport {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        let leg = self.leg(t);
        CatenarySetpoint {
            lowest_point: leg.derivative(t, 0),
            velocity: leg.derivative(t, 1),
            acceleration: leg.derivative(t, 2),
            yaw: self.yaw,
            half_span: self.half_span,
            ..Default::default()
        }
    }
    fn duration(&self) -> Option<f64> {
        Some(self.end_time)
    }
    fn name(&self) -> &str {
        "transport"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legs_join_at_rest_and_pass_under_both_hooks() {
        let tr = Transport::paper().unwrap();
        assert_eq!(tr.end_time(), 47.0);
        let at = |t: f64| tr.setpoint(t);
        assert_eq!(at(0.0).lowest_point, Vec3::new(-1.0, 0.0, 0.2));
        // Continuous everywhere (legs rest at both ends).
        let mut prev = at(0.0).lowest_point;
        for k in 1..=5000 {
            let p = at(k as f64 * 0.01).lowest_point;
            assert!((p - prev).norm() < 0.01, "jump at {} s", k as f64 * 0.01);
            prev = p;
        }
        // Under the first hook (below it) at the end of leg 2, above the second at the end of leg 4.
        let under = at(11.0).lowest_point;
        assert!((under.xy() - Transport::STANDS[0].hook.xy()).norm() < 1e-12 && under.z < Transport::STANDS[0].hook.z);
        let over = at(27.0).lowest_point;
        assert!((over.xy() - Transport::STANDS[1].hook.xy()).norm() < 1e-12 && over.z > Transport::STANDS[1].hook.z);
        assert_eq!(at(60.0).lowest_point, Vec3::new(1.6, 0.6, 0.6));
    }
}
