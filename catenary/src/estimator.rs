//! The estimator: the lowest point, yaw, half-span and shape of the cable from
//! the two quadrotors' positions and the cable length alone.

use crate::{Catenary, CatenaryError, Shape, Vec3};

/// Which cable model the estimator uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorKind {
    /// Exact catenary between ends at any heights.
    #[default]
    General,
    /// The paper's model: both ends at the same (mean) altitude.
    Paper,
}

/// What the estimator finds.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub lowest_point: Vec3,
    /// ψ, radians, in (−π, π].
    pub yaw: f64,
    /// s, metres: half the horizontal distance between the quadrotors.
    pub half_span: f64,
    pub a: f64,
    pub sag: f64,
    pub vertex_inside: bool,
    /// Force of the cable on A and B, newtons.
    pub force_a: Vec3,
    pub force_b: Vec3,
    pub shape: Shape,
}

/// Estimate the cable from the positions of A and B (metres).
pub fn estimate(kind: EstimatorKind, cable: &Catenary, a: &Vec3, b: &Vec3) -> Result<Estimate, CatenaryError> {
    let _ = (kind, cable, a, b);
    todo!()
}
