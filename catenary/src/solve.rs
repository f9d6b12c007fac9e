//! The parameter `a` of the symmetric catenary, `ℓ/2 = a sinh(s/a)`, and its
//! time derivatives in closed form.

use crate::CatenaryError;

/// `a` and its first two time derivatives (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRates {
    pub a: f64,
    pub a_dot: f64,
    pub a_ddot: f64,
}

/// Solve `length/2 = a sinh(half_span/a)` for `a` (metres), exact to double precision.
pub fn solve_a(half_span: f64, length: f64) -> Result<f64, CatenaryError> {
    let _ = (half_span, length);
    todo!()
}

/// The paper's bisection method, kept as a reference and benchmark baseline.
/// Stops when the bracket is narrower than `tol` relative to `a`.
pub fn solve_a_bisection(half_span: f64, length: f64, tol: f64) -> Result<f64, CatenaryError> {
    let _ = (half_span, length, tol);
    todo!()
}

/// `a`, `ȧ`, `ä` for a half-span moving with rate `s_dot` and acceleration
/// `s_ddot` (ℓ constant), from implicit differentiation: no root finding beyond `a`.
pub fn a_derivatives(half_span: f64, s_dot: f64, s_ddot: f64, length: f64) -> Result<ParamRates, CatenaryError> {
    let _ = (half_span, s_dot, s_ddot, length);
    todo!()
}
