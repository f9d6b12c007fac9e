//! The estimator: the lowest point, yaw, half-span and shape of the cable from
//! the two quadrotors' positions and the cable length alone.

use crate::{Catenary, CatenaryError, Load, LoadedShape, Shape, Vec3};

/// Which cable model the estimator uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorKind {
    /// Exact catenary between ends at any heights.
    #[default]
    General,
    /// The paper's model: both ends at the same (mean) altitude.
    Paper,
}

/// What the estimator finds. (`Default` is all zeros: a placeholder for a
/// buffer to be overwritten, not a cable.)
#[derive(Debug, Clone, PartialEq, Default)]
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
///
/// - `General`: the exact catenary between A and B ([`Catenary::between`]).
/// - `Paper`: the paper's equal-altitude model. Both ends are moved to their
///   mean height, so s = d/2, `a = solve_a(s, ℓ)`, the lowest point is the
///   horizontal midpoint at `z̄ − a (cosh(s/a) − 1)`, and each end carries
///   `w a` horizontally towards the other end and `w ℓ/2` vertically. Its
///   `shape` is that of the levelled cable (ends at z̄).
///
/// In both, ψ = atan2(−(x_B − x_A), y_B − y_A) and s is half the horizontal
/// distance between A and B.
pub fn estimate(kind: EstimatorKind, cable: &Catenary, a: &Vec3, b: &Vec3) -> Result<Estimate, CatenaryError> {
    let mut est = Estimate::default();
    estimate_into(kind, cable, a, b, &mut est)?;
    Ok(est)
}

/// [`estimate`] written into `out`, field by field: an estimate is a few
/// hundred bytes, and the replay writes each straight into its frame rather
/// than building it apart and moving it there. On an error `out` is left
/// unchanged.
pub fn estimate_into(kind: EstimatorKind, cable: &Catenary, a: &Vec3, b: &Vec3, out: &mut Estimate) -> Result<(), CatenaryError> {
    match kind {
        EstimatorKind::General => cable.between_into(a, b, &mut out.shape)?,
        EstimatorKind::Paper => {
            if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
                return Err(CatenaryError::NonFinite { field: if a.iter().all(|v| v.is_finite()) { "end B" } else { "end A" } });
            }
            let mean_z = 0.5 * (a.z + b.z);
            cable.between_into(&Vec3::new(a.x, a.y, mean_z), &Vec3::new(b.x, b.y, mean_z), &mut out.shape)?
        }
    }
    let shape = &out.shape;
    (out.lowest_point, out.half_span, out.a, out.sag) = (shape.lowest_point, 0.5 * shape.span, shape.a, shape.sag);
    (out.vertex_inside, out.force_a, out.force_b) = (shape.vertex_inside, shape.force_a, shape.force_b);
    out.yaw = yaw_of(a, b);
    Ok(())
}

/// [`estimate`] for a cable carrying `load`: the lowest point, sag, `a` and
/// the end forces are those of the loaded cable ([`Catenary::between_loaded`]
/// between the same ends: A and B for `General`, both at their mean height
/// for `Paper`), returned beside the estimate; the estimate's `shape` stays
/// the unloaded catenary between those ends (for what needs a single arc).
/// `vertex_inside` says whether the lowest point lies inside the cable (not
/// at an end). A zero load gives [`estimate`]'s values.
pub fn estimate_loaded(kind: EstimatorKind, cable: &Catenary, load: &Load, a: &Vec3, b: &Vec3) -> Result<(Estimate, LoadedShape), CatenaryError> {
    let mut est = estimate(kind, cable, a, b)?;
    let (ea, eb) = (est.shape.end_a, est.shape.end_b);
    let loaded = cable.between_loaded(&ea, &eb, load)?;
    est.lowest_point = loaded.lowest_point;
    est.a = loaded.a;
    est.sag = ea.z.max(eb.z) - loaded.lowest_point.z;
    est.vertex_inside = loaded.lowest_point.z < ea.z.min(eb.z);
    est.force_a = loaded.force_a;
    est.force_b = loaded.force_b;
    Ok((est, loaded))
}

/// ψ = atan2(−(x_B − x_A), y_B − y_A), radians in (−π, π].
pub fn yaw_of(a: &Vec3, b: &Vec3) -> f64 {
    crate::wrap_angle((-(b.x - a.x)).atan2(b.y - a.y))
}

impl Estimate {
    /// The estimate as a catenary setpoint at rest (zero rates): what the
    /// mapping would need to put the quadrotors where they are (for the
    /// `Paper` estimate, or a level general one).
    pub fn as_setpoint(&self) -> crate::CatenarySetpoint {
        crate::CatenarySetpoint { lowest_point: self.lowest_point, yaw: self.yaw, half_span: self.half_span, ..Default::default() }
    }

    /// `n` points along the estimated cable (see [`Shape::sample`]).
    pub fn sample(&self, n: usize) -> Vec<Vec3> {
        self.shape.sample(n)
    }
}
