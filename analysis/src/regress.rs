//! Controller regression: a sink that compares the re-run controller's
//! outputs with those the log holds for the same stamp (`/cf_a/control`,
//! `/cf_b/control`), output by output, and remembers the first stamp where
//! any of them differs by more than the tolerance.

use catenary::ControlOutput;
use nalgebra::{Rotation3, UnitQuaternion};

use replay::{CONTINUE, Flow, Frame, Sink, SinkError};

/// The outputs compared, per quadrotor: name and unit.
pub const OUTPUTS: [(&str, &str); 6] =
    [("force_desired.x", "N"), ("force_desired.y", "N"), ("force_desired.z", "N"), ("thrust", "N"), ("attitude_desired", "rad"), ("cable_compensation", "N")];

/// |re-run − logged| for each of [`OUTPUTS`]: the force components and the
/// thrust directly, the attitude as the angle between the two desired
/// attitudes, the cable compensation as the norm of the difference.
pub fn output_differences(rerun: &ControlOutput, logged: &ControlOutput) -> [f64; 6] {
    let df = rerun.force_desired - logged.force_desired;
    [
        df.x.abs(),
        df.y.abs(),
        df.z.abs(),
        (rerun.thrust - logged.thrust).abs(),
        attitude_angle(&rerun.attitude_desired, &logged.attitude_desired),
        (rerun.cable_compensation - logged.cable_compensation).norm(),
    ]
}

/// The angle of the rotation between two attitudes, radians, accurate for
/// tiny angles too (2 atan2(|v|, |w|) of the relative quaternion, where an
/// arccos of the trace would lose everything below ~1e-8 rad).
pub fn attitude_angle(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let qa = UnitQuaternion::from_rotation_matrix(a);
    let qb = UnitQuaternion::from_rotation_matrix(b);
    let d = qa.inverse() * qb;
    2.0 * d.imag().norm().atan2(d.scalar().abs())
}

/// Max and mean difference of one output of one quadrotor.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputStats {
    /// `A thrust`, `B force_desired.x` …
    pub name: String,
    pub unit: &'static str,
    pub max: f64,
    pub mean: f64,
}

/// The first output beyond the tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    pub stamp_ns: i64,
    /// Flight time, seconds.
    pub t: f64,
    pub output: String,
    pub difference: f64,
}

/// What the comparison found.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressionReport {
    pub tolerance: f64,
    /// Frames compared (the log had both quadrotors' outputs at that stamp).
    pub compared: u64,
    /// Frames without logged outputs for their stamp.
    pub unmatched: u64,
    pub outputs: Vec<OutputStats>,
    pub first_divergence: Option<Divergence>,
}

impl RegressionReport {
    pub fn passed(&self) -> bool {
        self.compared > 0 && self.first_divergence.is_none()
    }
}

/// Compares re-run with logged outputs; see the module doc.
#[derive(Debug, Clone)]
pub struct RegressionSink {
    tolerance: f64,
    max: [f64; 12],
    sum: [f64; 12],
    compared: u64,
    unmatched: u64,
    first: Option<Divergence>,
}

impl RegressionSink {
    /// Differences above `tolerance` (in each output's unit) are divergences.
    pub fn new(tolerance: f64) -> Self {
        RegressionSink { tolerance, max: [0.0; 12], sum: [0.0; 12], compared: 0, unmatched: 0, first: None }
    }

    fn name(i: usize) -> String {
        format!("{} {}", if i < 6 { "A" } else { "B" }, OUTPUTS[i % 6].0)
    }

    pub fn report(&self) -> RegressionReport {
        let n = self.compared.max(1) as f64;
        let outputs = (0..12).map(|i| OutputStats { name: Self::name(i), unit: OUTPUTS[i % 6].1, max: self.max[i], mean: self.sum[i] / n }).collect();
        RegressionReport { tolerance: self.tolerance, compared: self.compared, unmatched: self.unmatched, outputs, first_divergence: self.first.clone() }
    }
}

impl Sink for RegressionSink {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let Some([la, lb]) = f.sample.logged_control.as_deref() else {
            self.unmatched += 1;
            return Ok(CONTINUE);
        };
        self.compared += 1;
        let da = output_differences(&f.control_a, la);
        let db = output_differences(&f.control_b, lb);
        for (i, d) in da.iter().chain(db.iter()).enumerate() {
            // A NaN difference is a divergence too (max keeps it visible).
            let d = if d.is_nan() { f64::INFINITY } else { *d };
            self.max[i] = self.max[i].max(d);
            self.sum[i] += d;
            if d > self.tolerance && self.first.is_none() {
                self.first = Some(Divergence { stamp_ns: f.sample.stamp_ns, t: f.t, output: Self::name(i), difference: d });
            }
        }
        Ok(CONTINUE)
    }
}

#[cfg(test)]
mod tests {
    use catenary::Vec3;

    use super::*;

    fn out(fx: f64, yaw: f64) -> ControlOutput {
        ControlOutput {
            force_desired: Vec3::new(fx, 0.0, 1.3),
            thrust: 1.3,
            attitude_desired: Rotation3::from_euler_angles(0.0, 0.0, yaw),
            cable_compensation: Vec3::new(0.0, 0.01, 0.02),
        }
    }

    #[test]
    fn differences_are_per_output_and_the_attitude_is_an_angle() {
        let d = output_differences(&out(0.5, 0.1), &out(0.2, 0.4));
        assert!((d[0] - 0.3).abs() < 1e-15);
        assert_eq!(&d[1..4], &[0.0, 0.0, 0.0]);
        assert!((d[4] - 0.3).abs() < 1e-12);
        assert_eq!(d[5], 0.0);
    }

    #[test]
    fn tiny_attitude_differences_are_resolved() {
        let a = Rotation3::from_euler_angles(0.3, -0.2, 1.0);
        let b = a * Rotation3::from_euler_angles(1e-12, 0.0, 0.0);
        let angle = attitude_angle(&a, &b);
        assert!((angle - 1e-12).abs() < 1e-15, "{angle}");
        assert_eq!(attitude_angle(&a, &a), 0.0);
    }
}
