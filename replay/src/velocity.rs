//! The velocity the re-run controller uses, from the mocap positions alone,
//! computed exactly as the simulator's online controller computes it
//! (`catenary::VelocityFilter`: a finite difference of
//! successive samples through a first-order low-pass), so that a replay of
//! an unchanged controller reproduces the logged outputs.
//!
//! Like the simulator's, each filter starts at the desired velocity of its
//! quadrotor at the first sample (the simulator starts on the trajectory).

use catenary::Vec3;
use catenary::VelocityFilter;

use crate::step::Velocities;

/// Default cut-off of the low-pass, Hz (the simulator's default).
pub const DEFAULT_CUTOFF_HZ: f64 = 15.0;

/// The velocity filters of A and B.
#[derive(Debug, Clone)]
pub struct VelocityEstimator {
    cutoff_hz: f64,
    filters: Option<[VelocityFilter; 2]>,
}

impl Default for VelocityEstimator {
    fn default() -> Self {
        Self::new(DEFAULT_CUTOFF_HZ)
    }
}

impl VelocityEstimator {
    pub fn new(cutoff_hz: f64) -> Self {
        VelocityEstimator { cutoff_hz, filters: None }
    }

    /// Take the sample at flight time `t` (seconds) with A at `a` and B at
    /// `b`; `initial` gives the starting velocities on the first call.
    pub fn update(&mut self, t: f64, a: &Vec3, b: &Vec3, initial: impl FnOnce() -> Velocities) -> Velocities {
        let cutoff = self.cutoff_hz;
        let filters = self.filters.get_or_insert_with(|| {
            let v = initial();
            [VelocityFilter::new(cutoff, v.a), VelocityFilter::new(cutoff, v.b)]
        });
        Velocities { a: filters[0].update(t, *a), b: filters[1].update(t, *b) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_sample_gives_the_initial_velocity_then_the_filter_follows_a_ramp() {
        let mut v = VelocityEstimator::new(15.0);
        let start = Velocities { a: Vec3::new(0.5, 0.0, 0.0), b: Vec3::zeros() };
        let first = v.update(0.0, &Vec3::zeros(), &Vec3::zeros(), || start);
        assert_eq!(first, start);
        // A moves at 2 m/s along y: the filtered velocity converges to it
        // geometrically, by (1 − α) per step with α = 1 − e^(−2π f dt).
        let dt = 1.0 / 120.0;
        let alpha = 1.0 - (-std::f64::consts::TAU * 15.0 * dt).exp();
        let mut expected = start.a;
        for k in 1..=60 {
            let t = k as f64 * dt;
            let got = v.update(t, &Vec3::new(0.0, 2.0 * t, 0.0), &Vec3::zeros(), || unreachable!());
            expected += alpha * (Vec3::new(0.0, 2.0, 0.0) - expected);
            assert!((got.a - expected).norm() < 1e-12);
        }
        assert!((expected - Vec3::new(0.0, 2.0, 0.0)).norm() < 1e-6);
    }
}
