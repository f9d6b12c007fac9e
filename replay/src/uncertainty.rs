//! The lowest point's uncertainty in the replay step: which mocap noise and
//! cable-length tolerance go in ([`UncertaintyParams`]), and the first-order
//! covariance of one sample's estimate ([`lowest_point_uncertainty`]).
//!
//! The mocap noise is given (`--mocap-sigma M`, the same σ on every axis of
//! both quadrotors) or, by default, measured from the pose streams
//! ([`crate::noise`]): then B's σ is that of its raw stream. When B is
//! interpolated between two of its samples the interpolation averages their
//! noise (variance × ((1 − w)² + w²), between ½ and 1), so the prediction for
//! B's part is then conservative by up to √2 in σ.

use catenary::{CatenaryError, Estimate, EstimatorKind, Uncertainty, Vec3};

use crate::{LowestPointUncertainty, Sample};

/// The cable-length tolerance when none is given, metres.
pub const DEFAULT_CABLE_LENGTH_SIGMA_M: f64 = 0.005;

/// What noise the step propagates to the lowest point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncertaintyParams {
    /// σ of every mocap axis of both quadrotors, metres; `None`: measured
    /// from the pose streams.
    pub mocap_sigma_m: Option<f64>,
    /// σ of the cable length, metres.
    pub cable_length_sigma_m: f64,
}

impl Default for UncertaintyParams {
    /// Measured mocap noise, the default cable-length tolerance.
    fn default() -> Self {
        UncertaintyParams { mocap_sigma_m: None, cable_length_sigma_m: DEFAULT_CABLE_LENGTH_SIGMA_M }
    }
}

impl UncertaintyParams {
    /// Checked: each σ finite and ≥ 0 (the error names `mocap_sigma` or `cable_length_sigma`).
    pub fn new(mocap_sigma_m: Option<f64>, cable_length_sigma_m: f64) -> Result<Self, CatenaryError> {
        for (field, sigma) in [("mocap_sigma", mocap_sigma_m.unwrap_or(0.0)), ("cable_length_sigma", cable_length_sigma_m)] {
            if !sigma.is_finite() {
                return Err(CatenaryError::NonFinite { field });
            }
            if sigma < 0.0 {
                return Err(CatenaryError::NegativeSigma { field, sigma });
            }
        }
        Ok(UncertaintyParams { mocap_sigma_m, cable_length_sigma_m })
    }

    /// Whether the replay measures the noise from the streams.
    pub fn measures_noise(&self) -> bool {
        self.mocap_sigma_m.is_none()
    }

    /// σ per axis of A and B for `sample`: the given one, or the square roots
    /// of the measured variances; `None` before the meters have a value.
    pub fn mocap_sigma(&self, sample: &Sample) -> Option<[Vec3; 2]> {
        match self.mocap_sigma_m {
            Some(s) => Some([Vec3::repeat(s); 2]),
            None => sample.measured_noise.map(|n| [n.variance_a.map(f64::sqrt), n.variance_b.map(f64::sqrt)]),
        }
    }
}

/// The uncertainty of `estimate` (made by `kind` from `sample`'s positions
/// with a cable of `length` metres): the noise that goes in and, where the
/// Jacobian is defined, the first-order covariance of the lowest point.
pub fn lowest_point_uncertainty(estimate: &Estimate, kind: EstimatorKind, length: f64, sample: &Sample, p: &UncertaintyParams) -> LowestPointUncertainty {
    let mut out = LowestPointUncertainty::default();
    lowest_point_uncertainty_into(estimate, kind, length, sample, p, &mut out);
    out
}

/// [`lowest_point_uncertainty`] written into `out` field by field: the
/// step writes it straight into its frame rather than moving it there.
pub(crate) fn lowest_point_uncertainty_into(
    estimate: &Estimate,
    kind: EstimatorKind,
    length: f64,
    sample: &Sample,
    p: &UncertaintyParams,
    out: &mut LowestPointUncertainty,
) {
    out.mocap_sigma = p.mocap_sigma(sample);
    out.covariance = out.mocap_sigma.and_then(|[a, b]| {
        let jacobian = estimate.lowest_point_jacobian(kind, length).ok()?;
        Uncertainty { sigma_a: a, sigma_b: b, sigma_length: p.cable_length_sigma_m }.lowest_point_covariance(&jacobian).ok()
    });
    out.mocap_sigma_measured = p.measures_noise();
    out.cable_length_sigma_m = p.cable_length_sigma_m;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_sigmas_are_typed_errors_naming_them() {
        assert_eq!(UncertaintyParams::new(Some(-1e-3), 0.005), Err(CatenaryError::NegativeSigma { field: "mocap_sigma", sigma: -1e-3 }));
        assert_eq!(UncertaintyParams::new(None, f64::NAN), Err(CatenaryError::NonFinite { field: "cable_length_sigma" }));
        assert_eq!(UncertaintyParams::new(Some(f64::INFINITY), 0.0), Err(CatenaryError::NonFinite { field: "mocap_sigma" }));
        assert!(UncertaintyParams::new(Some(0.0), 0.0).is_ok());
    }
}
