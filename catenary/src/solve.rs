//! The parameter `a` of the symmetric catenary, `ℓ/2 = a sinh(s/a)`, and its
//! time derivatives in closed form.
//!
//! The solver works on ξ = s/a and solves `ln(sinh ξ / ξ) = λ = ln(ℓ/(2s))` by
//! Halley's method (Newton with a curvature correction). The left side is
//! convex and increasing in ξ; from the guess `ξ0 = sqrt(6λ + 1.2λ²)` (or an
//! asymptotic one for large λ) it reaches full double precision in one or two
//! steps, where plain Newton needs up to three. Near ξ → 0 (a nearly taut cable)
//! the functions are evaluated by short power series so nothing cancels, and λ
//! itself is computed from the exact gap `ℓ − 2s`.

use crate::CatenaryError;

/// Check that the half-span's rate and acceleration are finite.
pub(crate) fn check_rates(s_dot: f64, s_ddot: f64) -> Result<(), CatenaryError> {
    if !s_dot.is_finite() {
        return Err(CatenaryError::NonFinite { field: "half-span rate" });
    }
    if !s_ddot.is_finite() {
        return Err(CatenaryError::NonFinite { field: "half-span acceleration" });
    }
    Ok(())
}

/// `a` and its first two time derivatives (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRates {
    pub a: f64,
    pub a_dot: f64,
    pub a_ddot: f64,
}

/// Check that a half-span and a length make a hanging (not taut) cable.
pub(crate) fn check_span(half_span: f64, length: f64) -> Result<(), CatenaryError> {
    if !half_span.is_finite() {
        return Err(CatenaryError::NonFinite { field: "half-span" });
    }
    if !length.is_finite() {
        return Err(CatenaryError::NonFinite { field: "cable length" });
    }
    if length <= 0.0 {
        return Err(CatenaryError::NonPositiveLength { length });
    }
    if half_span <= 0.0 {
        return Err(CatenaryError::NonPositiveSpan { half_span });
    }
    if 2.0 * half_span >= length {
        return Err(CatenaryError::Taut { distance: 2.0 * half_span, length });
    }
    Ok(())
}

/// λ = ln(length/span) for `0 < span < length`, given the gap `length − span`
/// computed by the caller without cancellation. Relative error ~1 ulp.
pub(crate) fn lambda_of(span: f64, length: f64, gap: f64) -> f64 {
    if span < 0.5 * length { (length / span).ln() } else { -(-gap / length).ln_1p() }
}

/// `(sinh ξ − ξ)/ξ` and `(ξ cosh ξ − sinh ξ)/ξ³` for `0 ≤ ξ ≤ 1`, by their
/// Taylor series (Σ t^n/(2n+1)! and Σ 2n t^(n−1)/(2n+1)!, t = ξ²), truncated
/// where the next term is below 1e-19 of the sum.
#[inline]
pub(crate) fn small_series(xi: f64) -> (f64, f64) {
    let t = xi * xi;
    let y = t
        * (1.0 / 6.0
            + t * (1.0 / 120.0
                + t * (1.0 / 5040.0
                    + t * (1.0 / 362_880.0
                        + t * (1.0 / 39_916_800.0
                            + t * (1.0 / 6_227_020_800.0
                                + t * (1.0 / 1_307_674_368_000.0 + t * (1.0 / 355_687_428_096_000.0 + t / 121_645_100_408_832_000.0))))))));
    let dq = 1.0 / 3.0
        + t * (1.0 / 30.0
            + t * (1.0 / 840.0
                + t * (1.0 / 45_360.0
                    + t * (1.0 / 3_991_680.0
                        + t * (1.0 / 518_918_400.0 + t * (1.0 / 93_405_312_000.0 + t * (1.0 / 22_230_464_256_000.0 + t / 6_758_061_133_824_000.0)))))));
    (y, dq)
}

/// G(ξ) = ln(sinh ξ/ξ), G'(ξ) = coth ξ − 1/ξ and G''(ξ) = 1/ξ² − 1/sinh²ξ.
/// G and G' to full relative precision; G'' only steers Halley's step, so
/// below ξ = 1 its series 1/3 − ξ²/15 + 2ξ⁴/189 (error < 1e-3) is enough.
/// Two divisions per call.
#[inline]
pub(crate) fn g_and_slopes(xi: f64) -> (f64, f64, f64) {
    if xi < 1.0 {
        let (y, dq) = small_series(xi);
        let t = xi * xi;
        (y.ln_1p(), xi * dq / (1.0 + y), 1.0 / 3.0 - t * (1.0 / 15.0 - t * (2.0 / 189.0)))
    } else {
        // ln(sinh ξ/ξ) = ξ + ln((1 − e)/(2ξ)), e = e^{−2ξ}; with r = e/(1 − e):
        // coth ξ = 1 + 2r and 1/sinh²ξ = 4r(1 + r).
        let inv = 1.0 / xi;
        let e = (-2.0 * xi).exp();
        let r = e / (1.0 - e);
        let g = xi + ((1.0 - e) * 0.5 * inv).ln();
        (g, 1.0 + 2.0 * r - inv, inv * inv - 4.0 * r * (1.0 + r))
    }
}

/// Solve ln(sinh ξ/ξ) = λ for ξ > 0 (λ > 0) by Halley's method (Newton with
/// the second-derivative correction; cubic convergence, no extra exp or ln).
#[inline]
pub(crate) fn xi_from_lambda(lambda: f64) -> f64 {
    // Small-λ series guess ξ² ≈ 6λ + 1.2λ² (relative error ≤ 4e-3 for λ < 7);
    // for large λ the asymptotic ξ ≈ λ + ln 2ξ, two fixed-point steps (≤ 4e-3).
    let mut xi = if lambda < 7.0 { (lambda * (6.0 + 1.2 * lambda)).sqrt() } else { lambda + (2.0 * (lambda + (2.0 * lambda).ln())).ln() };
    for _ in 0..16 {
        let (g, g1, g2) = g_and_slopes(xi);
        let f = g - lambda;
        let den = g1 * g1 - 0.5 * f * g2;
        // Far from the root (not reached from these guesses) Halley's
        // denominator can vanish; Newton's step is then the safe one.
        let step = if den > 0.5 * g1 * g1 { f * g1 / den } else { f / g1 };
        xi -= step;
        // Convergence: with G'' exact the relative error after a step is
        // about c (step/ξ)³, |c| ≤ 1/4; with the series G'' (relative error
        // δ < 5e-3, ξ < 1) it is at most (δ/2)(step/ξ)². A step below 1e-7 ξ
        // therefore leaves an error below 3e-17 ξ. From the guesses above
        // (error ≤ 4e-3) this takes one step near taut and two elsewhere.
        if step.abs() <= 1e-7 * xi {
            break;
        }
    }
    xi
}

/// Solve `length/2 = a sinh(half_span/a)` for `a` (metres), exact to double precision.
pub fn solve_a(half_span: f64, length: f64) -> Result<f64, CatenaryError> {
    check_span(half_span, length)?;
    let span = 2.0 * half_span;
    let lambda = lambda_of(span, length, length - span);
    Ok(half_span / xi_from_lambda(lambda))
}

/// The paper's bisection method, kept as a reference and benchmark baseline.
/// Stops when the bracket is narrower than `tol` relative to `a`.
///
/// It bisects `f(a) = a sinh(s/a) − ℓ/2`, which decreases in `a`, on the
/// bracket given by `1 + ξ²/6 ≤ sinh ξ/ξ ≤ e^{ξ²/2}` with ξ = s/a:
/// `s/sqrt(6(r−1)) ≤ a ≤ s/sqrt(2 ln r)`, r = ℓ/(2s).
pub fn solve_a_bisection(half_span: f64, length: f64, tol: f64) -> Result<f64, CatenaryError> {
    check_span(half_span, length)?;
    if !(tol.is_finite() && tol > 0.0) {
        return Err(CatenaryError::NonFinite { field: "bisection tolerance" });
    }
    let s = half_span;
    let half = 0.5 * length;
    let r = half / s;
    let mut lo = s / (6.0 * (r - 1.0)).sqrt();
    let mut hi = s / (2.0 * r.ln()).sqrt();
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if hi - lo <= tol * lo || mid <= lo || mid >= hi {
            break;
        }
        if mid * (s / mid).sinh() > half {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// `(sinh x, cosh x)` from one `expm1`, each within a few ulps (the two
/// separate libm calls cost twice as much; the mapping takes both for every
/// setpoint). With m = eˣ − 1 (x ≥ 0): `sinh x = m (m + 2) / (2 (m + 1))`,
/// `cosh x = 1 + m² / (2 (m + 1))`; beyond |x| = 20, e^{−|x|} is below an
/// ulp and both are `e^{|x|}/2`, taken as `(e^{|x|/2}/2) e^{|x|/2}` so that
/// it stays finite as far as sinh itself does.
#[inline]
pub(crate) fn sinh_cosh(x: f64) -> (f64, f64) {
    let ax = x.abs();
    let (sinh, cosh) = if ax > 20.0 {
        let e = (0.5 * ax).exp();
        let h = 0.5 * e * e;
        (h, h)
    } else {
        let m = ax.exp_m1();
        let half = 0.5 / (m + 1.0);
        (m * (m + 2.0) * half, 1.0 + m * m * half)
    };
    (sinh.copysign(x), cosh)
}

/// Functions of ξ = s/a divided by cosh ξ, free of cancellation and overflow:
/// `t = tanh ξ`, `e = ξ − tanh ξ`, `p = (sinh ξ − ξ)/cosh ξ`, `q = (cosh ξ − 1)/cosh ξ`,
/// and `cosh` ξ itself.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scaled {
    pub t: f64,
    pub e: f64,
    pub p: f64,
    pub q: f64,
    pub cosh: f64,
}

pub(crate) fn scaled(xi: f64) -> Scaled {
    if xi < 1.0 {
        let (y, dq) = small_series(xi);
        // cosh ξ = 1 + 2 sinh²(ξ/2): one libm call for both.
        let half_sinh = (0.5 * xi).sinh();
        let versine = 2.0 * half_sinh * half_sinh;
        let cosh = 1.0 + versine;
        Scaled { t: xi * (1.0 + y) / cosh, e: xi * xi * xi * dq / cosh, p: xi * y / cosh, q: versine / cosh, cosh }
    } else {
        let (sinh, cosh) = sinh_cosh(xi);
        let t = sinh / cosh;
        let sech = 1.0 / cosh;
        Scaled { t, e: xi - t, p: t - xi * sech, q: 1.0 - sech, cosh }
    }
}

/// `a`, `ȧ`, `ä` for a half-span moving with rate `s_dot` and acceleration
/// `s_ddot` (ℓ constant), from implicit differentiation: no root finding beyond `a`.
///
/// With ξ = s/a, differentiating `ℓ/2 = a sinh ξ` gives
/// `ȧ = ṡ / (ξ − tanh ξ)` and `ä = s̈ / (ξ − tanh ξ) + ṡ² tanh³ξ / (a (ξ − tanh ξ)³)`.
pub fn a_derivatives(half_span: f64, s_dot: f64, s_ddot: f64, length: f64) -> Result<ParamRates, CatenaryError> {
    a_derivatives_scaled(half_span, s_dot, s_ddot, length).map(|(rates, _)| rates)
}

/// [`a_derivatives`], with the [`Scaled`] functions of ξ = s/a it computed
/// (the mapping reuses them for the sag slopes).
pub(crate) fn a_derivatives_scaled(half_span: f64, s_dot: f64, s_ddot: f64, length: f64) -> Result<(ParamRates, Scaled), CatenaryError> {
    check_rates(s_dot, s_ddot)?;
    let a = solve_a(half_span, length)?;
    let sc = scaled(half_span / a);
    let a_dot = s_dot / sc.e;
    let a_ddot = s_ddot / sc.e + s_dot * s_dot * sc.t.powi(3) / (a * sc.e.powi(3));
    Ok((ParamRates { a, a_dot, a_ddot }, sc))
}

/// The sag `z(s) = a (cosh(s/a) − 1)` of the symmetric catenary and its first
/// two derivatives with respect to the half-span s (ℓ constant):
/// `z' = −q/e`, `z'' = −t² p / (a e³)` in the notation of [`Scaled`];
/// `sc` is `scaled(s / a)`.
pub(crate) fn sag_and_slopes(a: f64, sc: &Scaled) -> (f64, f64, f64) {
    // a (cosh ξ − 1) = a q cosh ξ, with q free of cancellation.
    let sag = a * sc.q * sc.cosh;
    (sag, -sc.q / sc.e, -sc.t * sc.t * sc.p / (a * sc.e.powi(3)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative difference in units of f64 epsilon.
    fn ulps(x: f64, truth: f64) -> f64 {
        ((x - truth) / truth).abs() / f64::EPSILON
    }

    #[test]
    fn sinh_cosh_agrees_with_libm_to_a_few_ulps() {
        // Log-spaced over 1e-12 ..= 710 (where sinh overflows), both signs,
        // plus the switch at 20.
        let xs = (0..=2000).map(|i| 1e-12 * (710e12f64).powf(i as f64 / 2000.0)).chain([20.0, 20.0 + 1e-12, 19.999_999]);
        let mut worst = (0.0f64, 0.0f64);
        for x in xs {
            for x in [x, -x] {
                let (s, c) = sinh_cosh(x);
                worst = (worst.0.max(ulps(s, x.sinh())), worst.1.max(ulps(c, x.cosh())));
            }
        }
        assert!(worst.0 <= 4.0 && worst.1 <= 4.0, "worst sinh {:.1} ulp, cosh {:.1} ulp", worst.0, worst.1);
        assert_eq!(sinh_cosh(0.0), (0.0, 1.0));
        assert!(sinh_cosh(-0.0).0.is_sign_negative());
        assert_eq!(sinh_cosh(711.0), (f64::INFINITY, f64::INFINITY));
    }

    /// sinh ξ − ξ and cosh ξ − 1 by their Taylor series, term by term (the
    /// naive differences cancel for small ξ).
    fn series_differences(xi: f64) -> (f64, f64) {
        let (mut odd, mut even, mut term) = (0.0, 0.0, 1.0);
        for n in 1..60 {
            term *= xi / n as f64;
            if n % 2 == 1 && n > 1 {
                odd += term;
            } else if n % 2 == 0 {
                even += term;
            }
        }
        (odd, even)
    }

    #[test]
    fn scaled_matches_its_definitions_on_both_branches() {
        for xi in [1e-6, 0.01, 0.3, 0.999_999, 1.0, 1.7, 5.0, 30.0] {
            let sc = scaled(xi);
            let (sinh_minus_xi, cosh_minus_1) = if xi < 2.0 { series_differences(xi) } else { (xi.sinh() - xi, xi.cosh() - 1.0) };
            let cosh = xi.cosh();
            let mut checks = vec![("cosh", sc.cosh, cosh), ("t", sc.t, xi.tanh()), ("p", sc.p, sinh_minus_xi / cosh), ("q", sc.q, cosh_minus_1 / cosh)];
            // e = ξ − tanh ξ cancels in this reference below ξ = 1; there it
            // is checked through ȧ against the 40-digit tables instead.
            if xi >= 1.0 {
                checks.push(("e", sc.e, xi - xi.tanh()));
            }
            for (name, got, want) in checks {
                assert!(ulps(got, want) <= 8.0, "{name} at ξ = {xi}: {got:e} vs {want:e} ({:.1} ulp)", ulps(got, want));
            }
        }
    }
}
