//! The lab planner's setpoints (`record --ros2 --setpoint-a/--setpoint-b`):
//! each quadrotor's desired pose, `geometry_msgs/msg/PoseStamped`, as a
//! planner such as Crazyswarm2's publishes it. The errors of a flight are
//! errors of the catenary (x_C, ψ, s), so the desired catenary at each of
//! A's stamps is the one hanging between the two newest setpoints: the
//! estimator's own model ([`catenary::estimate`], or
//! [`catenary::estimate_loaded`] while a known load hangs) applied to the
//! setpoint positions, at rest (no rates: a pose says none).
//!
//! A setpoint whose position is not finite, or whose stamp is older than
//! the one held for its quadrotor, is counted and kept out; setpoints the
//! model cannot hang a cable between (farther apart than the cable is
//! long) give no desired catenary, and are counted.

use catenary::{Catenary, CatenarySetpoint, EstimatorKind, Load, Vec3};
use record::msg::PoseStamped;
use replay::{LoadSetting, ReplayConfig};

/// What the planner's setpoints gave.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlannerCounts {
    /// Setpoints held, per quadrotor (A, B).
    pub taken: [u64; 2],
    /// Setpoints kept out, per quadrotor: a position not finite, or a stamp older than the held one.
    pub rejected: [u64; 2],
    /// A's stamps with both setpoints held that gave no desired catenary.
    pub failures: u64,
}

/// The newest setpoint of each quadrotor, and the desired catenary between them.
#[derive(Debug, Clone)]
pub struct PlannerSetpoints {
    cable: Catenary,
    kind: EstimatorKind,
    load: LoadSetting,
    /// (stamp ns, position m) of A's and B's newest setpoints.
    held: [Option<(i64, Vec3)>; 2],
    pub counts: PlannerCounts,
}

impl PlannerSetpoints {
    /// Setpoints read with the replay's cable, estimator and load.
    pub fn new(config: &ReplayConfig) -> PlannerSetpoints {
        PlannerSetpoints { cable: config.step.cable, kind: config.step.estimator, load: config.load, held: [None, None], counts: PlannerCounts::default() }
    }

    /// Hold quadrotor `i`'s (0: A, 1: B) setpoint `p`; `false` when it is kept out.
    pub fn take(&mut self, i: usize, p: &PoseStamped) -> bool {
        let position = Vec3::from(p.pose.position);
        let stamp = p.header.stamp_ns;
        let older = self.held[i].is_some_and(|(held, _)| stamp < held);
        if older || !position.iter().all(|v| v.is_finite()) {
            self.counts.rejected[i] += 1;
            return false;
        }
        self.held[i] = Some((stamp, position));
        self.counts.taken[i] += 1;
        true
    }

    /// The desired catenary between the held setpoints at flight time `t_s`
    /// (seconds from A's first pose: whether a known load hangs); `None`
    /// until both are held, or when no cable hangs between them (counted).
    pub fn desired(&mut self, t_s: f64) -> Option<CatenarySetpoint> {
        let [Some((_, a)), Some((_, b))] = self.held else { return None };
        let estimate = match self.load_at(t_s) {
            Some(load) => catenary::estimate_loaded(self.kind, &self.cable, &load, &a, &b).map(|(e, _)| e),
            None => catenary::estimate(self.kind, &self.cable, &a, &b),
        };
        match estimate {
            Ok(e) => Some(e.as_setpoint()),
            Err(e) => {
                self.counts.failures += 1;
                tracing::debug!("planner setpoints {a:?}, {b:?}: no desired catenary: {e}");
                None
            }
        }
    }

    /// The known load hanging at `t_s`, if any (`--load auto` finds a load
    /// from the flight itself, which the planner's desired point does not model).
    fn load_at(&self, t_s: f64) -> Option<Load> {
        match self.load {
            LoadSetting::Known { load, from_s, until_s, .. } => {
                let on = from_s.is_none_or(|from| t_s >= from) && until_s.is_none_or(|until| t_s < until);
                on.then_some(load)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use record::msg::{Header, Point, Pose};

    use super::*;

    fn setpoint(stamp_ns: i64, x: f64, y: f64, z: f64) -> PoseStamped {
        PoseStamped { header: Header::new(stamp_ns, "world"), pose: Pose { position: Point { x, y, z }, ..Default::default() } }
    }

    fn planner() -> PlannerSetpoints {
        let config = ReplayConfig {
            step: replay::StepParams {
                cable: Catenary { length: 2.0, mass: 0.056 },
                gains: catenary::Gains::default(),
                estimator: EstimatorKind::General,
                uncertainty: Default::default(),
            },
            association: Default::default(),
            reference: Default::default(),
            t0_ns: None,
            velocity_cutoff_hz: 15.0,
            load: LoadSetting::None,
        };
        PlannerSetpoints::new(&config)
    }

    /// Two setpoints 1.6 m apart at one height: the symmetric catenary of
    /// ℓ = 2, s = 0.8, whose a solves 2a sinh(s/a) = ℓ (bisection here),
    /// hangs a (cosh(s/a) − 1) below them at their midpoint.
    #[test]
    fn the_desired_catenary_hangs_between_the_newest_setpoints() {
        let mut p = planner();
        assert!(p.take(0, &setpoint(10, 0.3, -0.8, 1.5)));
        assert_eq!(p.desired(0.0), None, "B's setpoint is not known yet");
        assert!(p.take(1, &setpoint(10, 0.3, 0.8, 1.5)));
        let (mut lo, mut hi) = (0.05_f64, 100.0_f64);
        for _ in 0..200 {
            let a = 0.5 * (lo + hi);
            if 2.0 * a * (0.8 / a).sinh() > 2.0 { lo = a } else { hi = a }
        }
        let a = 0.5 * (lo + hi);
        let d = p.desired(0.0).unwrap();
        assert!((d.lowest_point - Vec3::new(0.3, 0.0, 1.5 - a * ((0.8 / a).cosh() - 1.0))).norm() < 1e-12, "{d:?}");
        assert!((d.half_span - 0.8).abs() < 1e-15 && d.yaw.abs() < 1e-15 && d.velocity == Vec3::zeros());
    }

    #[test]
    fn older_stamps_nan_and_unreachable_setpoints_are_counted_and_kept_out() {
        let mut p = planner();
        assert!(p.take(0, &setpoint(20, 0.0, -0.5, 1.0)));
        assert!(!p.take(0, &setpoint(19, 0.0, -0.4, 1.0)), "older than the held one");
        assert!(!p.take(1, &setpoint(21, f64::NAN, 0.5, 1.0)));
        assert_eq!(p.desired(0.0), None);
        assert!(p.take(1, &setpoint(21, 0.0, 0.5, 1.0)));
        assert!((p.desired(0.0).unwrap().half_span - 0.5).abs() < 1e-15, "A's first setpoint is still held");
        assert!(p.take(1, &setpoint(22, 0.0, 3.0, 1.0)), "3.5 m apart: held");
        assert_eq!(p.desired(0.0), None, "no 2 m cable hangs 3.5 m wide");
        assert_eq!(p.counts, PlannerCounts { taken: [1, 2], rejected: [1, 1], failures: 1 });
    }
}
