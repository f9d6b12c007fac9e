//! The motion-capture model: samples at a fixed rate with Gaussian position
//! noise, frame dropouts and a latency, and the controller's velocity from
//! them (finite difference + first-order low-pass), as a real system has it.

use std::collections::VecDeque;

use catenary::Vec3;
use nalgebra::UnitQuaternion;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// One mocap frame: both bodies measured at the same instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapFrame {
    /// Index of the frame (frame j is measured at j / rate).
    pub index: u64,
    /// Measurement time, seconds from t0.
    pub t: f64,
    /// When the controller gets it, seconds from t0.
    pub arrival: f64,
    pub position: [Vec3; 2],
    pub orientation: [UnitQuaternion<f64>; 2],
    /// The true positions at the measurement time (for ground truth).
    pub true_position: [Vec3; 2],
    pub true_orientation: [UnitQuaternion<f64>; 2],
}

/// Noise, dropouts and latency, driven by a seeded ChaCha8 generator.
pub struct Mocap {
    rng: ChaCha8Rng,
    noise: f64,
    dropout: f64,
    latency: f64,
    in_flight: VecDeque<MocapFrame>,
    /// Frames lost to dropouts so far.
    pub dropped: u64,
}

impl Mocap {
    pub fn new(seed: u64, noise_m: f64, dropout_probability: f64, latency_s: f64) -> Mocap {
        Mocap { rng: ChaCha8Rng::seed_from_u64(seed), noise: noise_m, dropout: dropout_probability, latency: latency_s, in_flight: VecDeque::new(), dropped: 0 }
    }

    /// Measure the true poses at frame `index`, time `t`; queue the frame
    /// unless it drops out. The generator is drawn the same number of times
    /// for every frame, so one frame's fate never shifts another's noise.
    pub fn measure(&mut self, index: u64, t: f64, position: [Vec3; 2], orientation: [UnitQuaternion<f64>; 2]) {
        let mut noisy = position;
        for p in &mut noisy {
            for axis in 0..3 {
                let z: f64 = self.rng.sample(StandardNormal);
                p[axis] += self.noise * z;
            }
        }
        let u: f64 = self.rng.random();
        if u < self.dropout {
            self.dropped += 1;
            return;
        }
        self.in_flight.push_back(MocapFrame {
            index,
            t,
            arrival: t + self.latency,
            position: noisy,
            orientation,
            true_position: position,
            true_orientation: orientation,
        });
    }

    /// The next frame that has arrived by time `now`, oldest first.
    pub fn arrived(&mut self, now: f64) -> Option<MocapFrame> {
        if self.in_flight.front().is_some_and(|f| f.arrival <= now + 1e-12) { self.in_flight.pop_front() } else { None }
    }
}

/// The controller's velocity filter (in `catenary`: the replay runs it too).
pub use catenary::VelocityFilter;
