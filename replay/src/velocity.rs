//! The velocity the re-run controller uses, from the mocap positions alone,
//! computed as the online controller computes it so that a replay of an
//! unchanged controller reproduces the logged outputs.

use catenary::Vec3;

/// Backward finite difference of consecutive mocap samples of A and B.
/// The first sample (and the first after a reset) has zero velocity.
#[derive(Debug, Clone, Default)]
pub struct VelocityEstimator {
    last: Option<(i64, Vec3, Vec3)>,
}

impl VelocityEstimator {
    /// Take the sample at `stamp_ns` and return the velocities of A and B, m/s.
    pub fn update(&mut self, stamp_ns: i64, a: &Vec3, b: &Vec3) -> crate::step::Velocities {
        let v = match self.last {
            Some((t0, a0, b0)) if stamp_ns > t0 => {
                let dt = (stamp_ns - t0) as f64 * 1e-9;
                crate::step::Velocities { a: (a - a0) / dt, b: (b - b0) / dt }
            }
            _ => crate::step::Velocities::default(),
        };
        self.last = Some((stamp_ns, *a, *b));
        v
    }
}
