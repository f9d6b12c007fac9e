//! The mocap noise, measured from a pose stream itself: per axis, the
//! high-frequency residual of each position against the straight line
//! through its two neighbours, over a sliding window (the method and its
//! assumptions are in `docs/EXPERIMENTS.md`, "Measuring the mocap noise").
//!
//! For three consecutive positions x₀, x₁, x₂ at stamps t₀ < t₁ < t₂
//! (h₁ = t₁ − t₀, h₂ = t₂ − t₁) the residual is
//! `r = x₁ − (h₂ x₀ + h₁ x₂)/(h₁ + h₂)`. Under white noise of σ per axis its
//! variance is `c σ²`, `c = 1 + (h₁² + h₂²)/(h₁ + h₂)²` (3/2 at a steady rate,
//! where r is minus half the second difference x₂ − 2x₁ + x₀, of variance
//! 6σ²). The motion itself adds `−a h₁ h₂ / 2` for an acceleration a, which
//! is negligible at mocap rates while |a| ≪ σ/h² (at 120 Hz and σ = 0.5 mm,
//! 1 m/s² biases σ² by 0.3 %). So `σ² ≈ mean(r²/c)` over the window.
//!
//! Streaming: O(1) per pose (a ring of the last [`DEFAULT_WINDOW`] values of
//! r²/c per axis and their running sum, re-summed exactly once per lap so
//! rounding never accumulates). Triples with a gap longer than `max_gap_ns`
//! (a dropout long enough for the motion to matter, or a stamp jump) give
//! no residual; a stamp that does not advance restarts the triple.

use catenary::Vec3;

/// Residuals the window holds (about 2 s at 120 Hz).
pub const DEFAULT_WINDOW: usize = 256;
/// Residuals needed before the meter gives a value (σ² from 32 residuals is
/// good to about ±25 %, σ to ±13 %, at one standard deviation).
pub const MIN_RESIDUALS: usize = 32;

/// The measured noise of one pose stream, per axis.
#[derive(Debug, Clone)]
pub struct NoiseMeter {
    max_gap_ns: i64,
    /// The last two positions (older first) with their stamps.
    previous: [Option<(i64, Vec3)>; 2],
    /// r²/c per axis, as a ring.
    ring: Vec<[f64; 3]>,
    capacity: usize,
    next: usize,
    sum: [f64; 3],
}

impl NoiseMeter {
    /// A meter over the last `window` residuals (at least [`MIN_RESIDUALS`]),
    /// ignoring triples with a gap over `max_gap_ns`.
    pub fn new(window: usize, max_gap_ns: i64) -> Self {
        let capacity = window.max(MIN_RESIDUALS);
        NoiseMeter { max_gap_ns, previous: [None, None], ring: Vec::with_capacity(capacity), capacity, next: 0, sum: [0.0; 3] }
    }

    /// Take in the position (metres) measured at `stamp_ns`.
    pub fn push(&mut self, stamp_ns: i64, position: &Vec3) {
        let [older, last] = self.previous;
        if last.is_some_and(|(t, _)| stamp_ns <= t) {
            self.previous = [None, Some((stamp_ns, *position))];
            return;
        }
        self.previous = [last, Some((stamp_ns, *position))];
        let (Some((t0, x0)), Some((t1, x1))) = (older, last) else { return };
        let (h1, h2) = ((t1 - t0) as f64, (stamp_ns - t1) as f64);
        if t1 - t0 > self.max_gap_ns || stamp_ns - t1 > self.max_gap_ns {
            return;
        }
        let (w0, w2) = (h2 / (h1 + h2), h1 / (h1 + h2));
        let inv_c = 1.0 / (1.0 + w0 * w0 + w2 * w2);
        let r = x1 - x0 * w0 - position * w2;
        self.add([r.x * r.x * inv_c, r.y * r.y * inv_c, r.z * r.z * inv_c]);
    }

    fn add(&mut self, v: [f64; 3]) {
        if self.ring.len() < self.capacity {
            self.ring.push(v);
        } else {
            let old = std::mem::replace(&mut self.ring[self.next], v);
            self.sum.iter_mut().zip(old).for_each(|(s, o)| *s -= o);
        }
        self.sum.iter_mut().zip(v).for_each(|(s, x)| *s += x);
        self.next += 1;
        if self.next == self.capacity {
            self.next = 0;
            // Once per lap: the exact sum, so the running one never drifts.
            self.sum = self.ring.iter().fold([0.0; 3], |s, v| [s[0] + v[0], s[1] + v[1], s[2] + v[2]]);
        }
    }

    /// Residuals in the window now.
    pub fn residuals(&self) -> usize {
        self.ring.len()
    }

    /// The measured variance per axis (m²), `None` before [`MIN_RESIDUALS`].
    pub fn variance(&self) -> Option<Vec3> {
        let n = self.ring.len();
        (n >= MIN_RESIDUALS).then(|| Vec3::new(self.sum[0], self.sum[1], self.sum[2]) / n as f64)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    use super::*;

    #[test]
    fn white_noise_on_a_parabola_at_an_uneven_rate_gives_its_sigma() {
        // σ = 1 mm on x, 2 mm on y, none on z; 1 m/s² of motion; stamps
        // jittered by ±2 ms around 120 Hz; the window is the whole run.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut meter = NoiseMeter::new(20_000, 50_000_000);
        let mut t = 0i64;
        for _ in 0..20_002 {
            let jitter: f64 = StandardNormal.sample(&mut rng);
            t += 8_333_333 + (jitter * 1e6).clamp(-2e6, 2e6) as i64;
            let s = t as f64 * 1e-9;
            let (nx, ny): (f64, f64) = (StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng));
            meter.push(t, &Vec3::new(0.5 * s * s + 1e-3 * nx, 0.3 * s + 2e-3 * ny, 1.0));
        }
        let v = meter.variance().unwrap();
        assert_eq!(meter.residuals(), 20_000);
        // 20,000 correlated residuals: σ² to about 2 %.
        assert!((v.x.sqrt() / 1e-3 - 1.0).abs() < 0.02, "{}", v.x.sqrt());
        assert!((v.y.sqrt() / 2e-3 - 1.0).abs() < 0.02, "{}", v.y.sqrt());
        assert!(v.z.sqrt() < 1e-9, "{}", v.z.sqrt());
    }

    #[test]
    fn nothing_before_the_minimum_then_only_the_window() {
        let mut meter = NoiseMeter::new(64, 50_000_000);
        let at = |k: i64, big: bool| {
            Vec3::new(
                if k % 2 == 0 {
                    0.0
                } else if big {
                    0.1
                } else {
                    0.001
                },
                0.0,
                0.0,
            )
        };
        // The first two poses give no residual: 32 residuals take 34 poses.
        let first = MIN_RESIDUALS as i64 + 2;
        for k in 0..first {
            assert_eq!(meter.variance(), None);
            meter.push(k * 10_000_000, &at(k, true));
        }
        assert!(meter.variance().is_some());
        // Two laps of small alternation later the large residuals are gone.
        for k in first..(first + 128) {
            meter.push(k * 10_000_000, &at(k, false));
        }
        // Alternating ±a/2 about the mean: r = ±a, r²/c = a²/1.5.
        let want = 1e-6 / 1.5;
        assert!((meter.variance().unwrap().x / want - 1.0).abs() < 1e-9);
    }

    #[test]
    fn gaps_and_stamps_that_do_not_advance_give_no_residual() {
        let mut meter = NoiseMeter::new(64, 50_000_000);
        let p = Vec3::zeros();
        meter.push(0, &p);
        meter.push(10_000_000, &p);
        meter.push(100_000_000, &p); // 90 ms gap: no residual
        meter.push(110_000_000, &p); // still spans the gap
        assert_eq!(meter.residuals(), 0);
        meter.push(120_000_000, &p);
        assert_eq!(meter.residuals(), 1);
        meter.push(120_000_000, &p); // repeated stamp: restart
        meter.push(130_000_000, &p);
        assert_eq!(meter.residuals(), 1);
        meter.push(140_000_000, &p);
        assert_eq!(meter.residuals(), 2);
    }
}
