//! Minimum-snap trajectories (Mellinger & Kumar 2011) through waypoints, and
//! Exp. 3's `umbrella` reference built on one.
//!
//! Formulation: for fixed segment times, minimise ∫ ‖d⁴x/dt⁴‖² dt subject
//! to the waypoint positions, rest (zero velocity, acceleration, jerk) at
//! the first and last waypoint. The Euler–Lagrange equation makes every
//! segment a 7th-order polynomial, and optimality makes derivatives 1–6
//! continuous at the interior waypoints. These conditions are exactly 8
//! linear equations per segment, so the optimum is one linear solve per
//! trajectory (nalgebra LU), shared by the three axes. Each segment is
//! written in normalised time u = τ/T ∈ [0, 1] for conditioning.

use catenary::{CatenarySetpoint, Vec3};
use nalgebra::DMatrix;

use super::Reference;
use crate::ScenarioError;

/// Coefficients per segment: p(u) = Σ c_k u^k, k = 0..8.
const N_COEF: usize = 8;

/// A piecewise 7th-order minimum-snap trajectory in 3-D.
#[derive(Debug, Clone, PartialEq)]
pub struct MinSnap {
    start_time: f64,
    /// Segment durations, seconds.
    durations: Vec<f64>,
    /// Segment start times, seconds (absolute).
    starts: Vec<f64>,
    coeffs: Vec<[Vec3; N_COEF]>,
    waypoints: Vec<Vec3>,
}

/// k!/(k−n)!: the factor of u^(k−n) in the n-th derivative of u^k.
fn falling(k: usize, n: usize) -> f64 {
    if n > k { 0.0 } else { ((k - n + 1)..=k).map(|v| v as f64).product() }
}

impl MinSnap {
    /// The minimum-snap trajectory through `waypoints` (≥ 2) with the given
    /// segment durations (one fewer, each > 0 s), starting at `start_time` s.
    pub fn new(waypoints: &[Vec3], durations: &[f64], start_time: f64) -> Result<MinSnap, ScenarioError> {
        let m = durations.len();
        if waypoints.len() < 2 || waypoints.len() != m + 1 {
            return Err(ScenarioError::MinSnap { reason: format!("need ≥ 2 waypoints and one duration per segment, got {} and {}", waypoints.len(), m) });
        }
        if let Some(d) = durations.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
            return Err(ScenarioError::MinSnap { reason: format!("segment duration {d} s is not positive") });
        }
        if waypoints.iter().any(|w| !w.iter().all(|v| v.is_finite())) || !start_time.is_finite() {
            return Err(ScenarioError::MinSnap { reason: "a waypoint or the start time is not finite".into() });
        }
        let n = N_COEF * m;
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DMatrix::<f64>::zeros(n, 3);
        let mut row = 0;
        let col = |seg: usize, k: usize| seg * N_COEF + k;
        // Positions at both ends of every segment.
        for seg in 0..m {
            a[(row, col(seg, 0))] = 1.0;
            b.row_mut(row).copy_from(&waypoints[seg].transpose());
            row += 1;
            for k in 0..N_COEF {
                a[(row, col(seg, k))] = 1.0;
            }
            b.row_mut(row).copy_from(&waypoints[seg + 1].transpose());
            row += 1;
        }
        // Rest at both ends: derivatives 1..3 vanish.
        for order in 1..=3 {
            a[(row, col(0, order))] = falling(order, order);
            row += 1;
            for k in order..N_COEF {
                a[(row, col(m - 1, k))] = falling(k, order);
            }
            row += 1;
        }
        // Continuity of derivatives 1..6 in real time at interior knots,
        // each row scaled by T̄^order to stay O(1).
        for seg in 0..m.saturating_sub(1) {
            let (t0, t1) = (durations[seg], durations[seg + 1]);
            let tbar = 0.5 * (t0 + t1);
            for order in 1..=6 {
                let i = order as i32;
                for k in order..N_COEF {
                    a[(row, col(seg, k))] = falling(k, order) * (tbar / t0).powi(i);
                }
                a[(row, col(seg + 1, order))] = -falling(order, order) * (tbar / t1).powi(i);
                row += 1;
            }
        }
        debug_assert_eq!(row, n);
        let x = a.lu().solve(&b).ok_or_else(|| ScenarioError::MinSnap { reason: "singular system".into() })?;
        if x.iter().any(|v| !v.is_finite()) {
            return Err(ScenarioError::MinSnap { reason: "the solution is not finite".into() });
        }
        let coeffs = (0..m).map(|seg| std::array::from_fn(|k| Vec3::new(x[(col(seg, k), 0)], x[(col(seg, k), 1)], x[(col(seg, k), 2)]))).collect();
        let mut starts = Vec::with_capacity(m);
        let mut t = start_time;
        for d in durations {
            starts.push(t);
            t += d;
        }
        Ok(MinSnap { start_time, durations: durations.to_vec(), starts, coeffs, waypoints: waypoints.to_vec() })
    }

    /// Segment durations proportional to the straight distance between
    /// waypoints, summing to `total_s`.
    pub fn durations_by_distance(waypoints: &[Vec3], total_s: f64) -> Vec<f64> {
        let d: Vec<f64> = waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let sum: f64 = d.iter().sum();
        d.iter().map(|di| total_s * di / sum).collect()
    }

    /// The waypoints, metres.
    pub fn waypoints(&self) -> &[Vec3] {
        &self.waypoints
    }

    /// Times at which the waypoints are reached, seconds.
    pub fn knot_times(&self) -> Vec<f64> {
        let mut t = self.starts.clone();
        t.push(self.end_time());
        t
    }

    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    pub fn end_time(&self) -> f64 {
        self.starts.last().copied().unwrap_or(self.start_time) + self.durations.last().copied().unwrap_or(0.0)
    }

    /// The `order`-th time derivative (0 = position, m, m/s, …) of segment
    /// `seg`'s polynomial at absolute time `t` (not clamped to the segment).
    pub fn derivative_on(&self, seg: usize, t: f64, order: usize) -> Vec3 {
        let dur = self.durations[seg];
        let u = (t - self.starts[seg]) / dur;
        let c = &self.coeffs[seg];
        // Horner on the derivative's coefficients.
        let mut acc = Vec3::zeros();
        for k in (order..N_COEF).rev() {
            acc = acc * u + c[k] * falling(k, order);
        }
        acc / dur.powi(order as i32)
    }

    /// The `order`-th derivative at `t`; before the start and after the end
    /// the trajectory rests at its first and last waypoint.
    pub fn derivative(&self, t: f64, order: usize) -> Vec3 {
        let last = self.waypoints.len() - 1;
        if t <= self.start_time || t >= self.end_time() {
            return match order {
                0 if t <= self.start_time => self.waypoints[0],
                0 => self.waypoints[last],
                _ => Vec3::zeros(),
            };
        }
        let seg = self.starts.partition_point(|s| *s <= t).saturating_sub(1);
        self.derivative_on(seg, t, order)
    }

    /// The snap cost ∫ ‖d⁴x/dt⁴‖² dt over the whole trajectory, exact.
    pub fn snap_cost(&self) -> f64 {
        let mut cost = 0.0;
        for (c, dur) in self.coeffs.iter().zip(&self.durations) {
            // p''''(u) = Σ_k a_k u^(k−4), ∫₀¹ u^(i+j−8) du = 1/(i+j−7); the
            // three axes at once (a_i · a_j sums their products).
            for i in 4..N_COEF {
                for j in 4..N_COEF {
                    let (ai, aj) = (c[i] * falling(i, 4), c[j] * falling(j, 4));
                    cost += ai.dot(&aj) / (i + j - 7) as f64 / dur.powi(7);
                }
            }
        }
        cost
    }
}

/// Exp. 3: the lowest point follows a minimum-snap trajectory through the
/// paper's four waypoints at s = 0.3 m, ψ = 0; the umbrella is hooked when
/// the lowest point reaches the third waypoint (under the handle).
///
/// Timing (the paper gives none beyond "around 35 s"): 5 s hover at the
/// first waypoint (take-off stage), then segment durations proportional to
/// distance, scaled so the hook waypoint is reached at 35 s; the pull to the
/// last waypoint follows at the same pace (≈ 44.7 s), then the catenary rests.
#[derive(Debug, Clone, PartialEq)]
pub struct Umbrella {
    path: MinSnap,
    half_span: f64,
    yaw: f64,
    hook_time: f64,
}

impl Umbrella {
    /// The waypoints of Exp. 3, metres.
    pub const WAYPOINTS: [[f64; 3]; 4] = [[-1.6, -0.1, 0.6], [0.0, -0.2, 0.6], [0.6, 0.17, 0.509], [0.8, 0.7, 1.0]];
    /// Index of the waypoint under the umbrella's handle.
    pub const HOOK_WAYPOINT: usize = 2;
    /// Hover before the trajectory starts, seconds.
    pub const HOLD_S: f64 = 5.0;
    /// When the hook waypoint is reached, seconds.
    pub const HOOK_TIME_S: f64 = 35.0;

    /// The paper's trajectory with the timing documented above.
    pub fn paper() -> Result<Umbrella, ScenarioError> {
        let wp: Vec<Vec3> = Self::WAYPOINTS.iter().map(|w| Vec3::new(w[0], w[1], w[2])).collect();
        let unit = MinSnap::durations_by_distance(&wp, 1.0);
        let to_hook: f64 = unit[..Self::HOOK_WAYPOINT].iter().sum();
        let scale = (Self::HOOK_TIME_S - Self::HOLD_S) / to_hook;
        let durations: Vec<f64> = unit.iter().map(|u| u * scale).collect();
        let path = MinSnap::new(&wp, &durations, Self::HOLD_S)?;
        let hook_time = path.knot_times()[Self::HOOK_WAYPOINT];
        Ok(Umbrella { path, half_span: 0.3, yaw: 0.0, hook_time })
    }

    /// When the load is hooked, seconds.
    pub fn hook_time(&self) -> f64 {
        self.hook_time
    }

    /// When the last waypoint is reached, seconds.
    pub fn end_time(&self) -> f64 {
        self.path.end_time()
    }

    /// The lowest point's path.
    pub fn path(&self) -> &MinSnap {
        &self.path
    }
}

impl Reference for Umbrella {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        CatenarySetpoint {
            lowest_point: self.path.derivative(t, 0),
            velocity: self.path.derivative(t, 1),
            acceleration: self.path.derivative(t, 2),
            yaw: self.yaw,
            half_span: self.half_span,
            ..Default::default()
        }
    }
    fn duration(&self) -> Option<f64> {
        Some(self.end_time())
    }
    fn name(&self) -> &str {
        "umbrella"
    }
}
