//! Typed errors of the catenary maths.

/// Why a catenary could not be computed. Never a panic, never a NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CatenaryError {
    /// An input was NaN or infinite.
    #[error("{field} is not finite")]
    NonFinite { field: &'static str },
    /// Cable length ≤ 0.
    #[error("cable length must be positive, got {length} m")]
    NonPositiveLength { length: f64 },
    /// Half-span (or horizontal distance) ≤ 0.
    #[error("half-span must be positive, got {half_span} m")]
    NonPositiveSpan { half_span: f64 },
    /// Cable mass < 0.
    #[error("cable mass must not be negative, got {mass} kg")]
    NegativeMass { mass: f64 },
    /// The ends are at least a cable length apart: taut or impossible.
    #[error("the ends are {distance} m apart, at or beyond the cable length {length} m")]
    Taut { distance: f64, length: f64 },
    /// A standard deviation (of an end's axis or of the length) < 0.
    #[error("{field} must not be negative, got {sigma} m")]
    NegativeSigma { field: &'static str, sigma: f64 },
    /// Load mass < 0.
    #[error("load mass must not be negative, got {mass} kg")]
    NegativeLoad { mass: f64 },
    /// A fixed hook's arc length from A outside (0, ℓ).
    #[error("the hook must be on the cable, at an arc length in (0, {length}) m from A, got {arc_length} m")]
    HookOffCable { arc_length: f64, length: f64 },
    /// A load on a cable of zero mass: two straight segments, not a catenary.
    #[error("a load of {load_mass} kg on a massless cable has no catenary shape")]
    MasslessCable { load_mass: f64 },
    /// The loaded solver spent its budget of residual evaluations.
    #[error("the loaded catenary did not converge within {iterations} evaluations")]
    NoConvergence { iterations: u32 },
}
