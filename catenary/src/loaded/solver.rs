//! The two solvers of the loaded catenary (see [`super`] for the equations):
//! the sliding hook's one equation in ξ = d/(2a), and the fixed hook's
//! nested Newton on (a, σ_A). Both count their evaluations against a budget.

use crate::solve::{g_and_slopes, lambda_of};
use crate::{CatenaryError, Shape};

/// The problem in units of the cable's weight per metre (forces in metres of cable).
#[derive(Debug, Clone, Copy)]
pub(super) struct Problem {
    pub(super) length: f64,
    /// λ = W/w, metres.
    pub(super) load: f64,
    pub(super) d: f64,
    pub(super) h: f64,
    /// sqrt(ℓ² − h²).
    pub(super) q: f64,
    /// ℓ² − |AB|², without cancellation.
    pub(super) slack2: f64,
}

/// One arc from σ₀ to σ₁ (length `σ₁ − σ₀`) at parameter a: its horizontal
/// and vertical run and the cosine and sine of its slope angle at both ends.
#[derive(Debug, Clone, Copy)]
pub(super) struct Run {
    pub(super) du: f64,
    pub(super) dz: f64,
    cos0: f64,
    sin0: f64,
    cos1: f64,
    sin1: f64,
}

/// [`Run`] of the arc from `s0` to `s1 = s0 + len`, to a few ulps: the
/// difference of the two asinh is taken as one `ln_1p` when both ends lie on
/// one side of the vertex (where it would cancel), and that of the two
/// square roots as `len (σ₀ + σ₁)/(√ + √)`.
pub(super) fn run(a: f64, s0: f64, s1: f64, len: f64) -> Run {
    let (r0, r1) = (s0 / a, s1 / a);
    let (q0, q1) = (r0.hypot(1.0), r1.hypot(1.0));
    let dr = len / a;
    let turn = if r0 >= 0.0 {
        (dr * (1.0 + (r0 + r1) / (q0 + q1)) / (r0 + q0)).ln_1p()
    } else if r1 <= 0.0 {
        (dr * (1.0 - (r0 + r1) / (q0 + q1)) / (q1 - r1)).ln_1p()
    } else {
        r1.asinh() - r0.asinh()
    };
    Run { du: a * turn, dz: len * (r0 + r1) / (q0 + q1), cos0: 1.0 / q0, sin0: r0 / q0, cos1: 1.0 / q1, sin1: r1 / q1 }
}

/// Count one evaluation; fail past the budget.
fn tick(count: &mut u32, budget: u32) -> Result<(), CatenaryError> {
    *count += 1;
    if *count > budget { Err(CatenaryError::NoConvergence { iterations: budget }) } else { Ok(()) }
}

/// The sliding hook: `(a, σ₁, l₁)` with σ₁ the arc-1 side of the hook.
pub(super) fn sliding(p: &Problem, unloaded: &Shape, count: &mut u32, budget: u32) -> Result<(f64, f64, f64), CatenaryError> {
    let half = 0.5 * p.load;
    // Slid to an end: the unloaded cable rises from it at least as steeply
    // as the hook's arcs would meet it.
    if unloaded.arc_a >= half {
        tick(count, budget)?;
        return Ok((unloaded.a, unloaded.arc_a - p.load, 0.0));
    }
    if unloaded.arc_b <= -half {
        tick(count, budget)?;
        return Ok((unloaded.a, unloaded.arc_b, p.length));
    }
    let xi = sliding_xi(p, 0.5 * p.d / unloaded.a, count, budget)?;
    let ca = 0.5 * p.d / xi;
    let tau = (p.load / p.d * xi).asinh();
    let total = p.length + p.load;
    // m = atanh(h/(ℓ + λ)), accurate for steep cables.
    let m = 0.5 * (2.0 * p.h / (total - p.h)).ln_1p();
    // l₁ = a (sinh(−τ) − sinh t_A) with t_A = m − ξ − τ, as a product (the
    // difference −λ/2 − σ_A would leave an error of an ulp of λ, many of l₁'s
    // under a heavy load; a fixed hook at the bottom of a deep V is
    // sensitive to that). It is positive exactly when ξ > m, as the end
    // checks above make it; the clamp only catches rounding at the edge.
    let l1 = 2.0 * ca * (tau + 0.5 * (xi - m)).cosh() * (0.5 * (xi - m)).sinh();
    Ok((ca, -half, l1.clamp(0.0, p.length)))
}

/// `ln cosh z` for z ≥ 0, to a few ulps.
fn ln_cosh(z: f64) -> f64 {
    if z < 1.0 {
        let s = (0.5 * z).sinh();
        (2.0 * s * s).ln_1p()
    } else {
        z + (-2.0 * z).exp().ln_1p() - std::f64::consts::LN_2
    }
}

/// ξ = d/(2a) of the sliding hook, by Newton on ln ξ from `xi0`. The
/// equation `sinh(ξ + τ) = (q'/d) ξ`, `τ = asinh(κξ)`, less `sinh τ = κξ` on
/// both sides and divided by ξ, is
/// `Φ(ξ) = ln cosh(τ + ξ/2) + ln(sinh(ξ/2)/(ξ/2)) = ln((q' − λ)/d)`:
/// every term is of the size of the answer's own variation (the cable's
/// part, even under a heavy load), and Φ is increasing and convex in ln ξ.
fn sliding_xi(p: &Problem, xi0: f64, count: &mut u32, budget: u32) -> Result<f64, CatenaryError> {
    let kappa = p.load / p.d;
    let total = p.length + p.load;
    let q = ((total - p.h) * (total + p.h)).sqrt();
    // q' − λ = (ℓ² − h² + 2ℓλ)/(q' + λ), and its excess over d
    // (ℓ² − |AB|² + 2λ(ℓ − d))/(q' + λ + d), both without cancellation.
    let reach = (p.q * p.q + 2.0 * p.length * p.load) / (q + p.load);
    let gap = (p.slack2 + 2.0 * p.load * (p.length - p.d)) / (q + p.load + p.d);
    let lambda = lambda_of(p.d, reach, gap);
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    // Φ(ξ) ≥ ln cosh(asinh κξ) = ln(1 + κ²ξ²)/2, so the root is at most
    // ξ_V = sqrt(e^{2Λ} − 1)/κ, the massless cable's V: start from the
    // unloaded ξ or from ξ_V if that is nearer (heavy loads).
    let xi_v = (2.0 * lambda).exp_m1().sqrt() / kappa;
    let (mut xi, mut last) = (xi0.min(xi_v), f64::INFINITY);
    loop {
        tick(count, budget)?;
        let x = kappa * xi;
        let z = x.asinh() + 0.5 * xi;
        let (g, g1, _) = g_and_slopes(0.5 * xi);
        let bend = ln_cosh(z);
        let f = bend + g - lambda;
        // dΦ/d ln ξ.
        let slope = xi * (z.tanh() * (kappa / x.hypot(1.0) + 0.5) + 0.5 * g1);
        if f.abs() <= 4.0 * f64::EPSILON * (bend + g + lambda) {
            return Ok(xi);
        }
        if f > 0.0 {
            hi = xi;
        } else {
            lo = xi;
        }
        let next = xi * (-f / slope).exp();
        let bounded = lo > 0.0 && hi.is_finite();
        let next = if slope > 0.0 && next > lo && next < hi && !(bounded && f.abs() > 0.5 * last) {
            next
        } else if bounded {
            (lo * hi).sqrt()
        } else if f > 0.0 {
            0.25 * xi
        } else {
            4.0 * xi
        };
        last = f.abs();
        let step = (next - xi) / xi;
        xi = next;
        if step.abs() <= 1e-12 || (bounded && hi - lo <= f64::EPSILON * hi) {
            return Ok(xi);
        }
    }
}

/// The fixed hook's residual at (a, σ_A): span D and height Z of both arcs,
/// their derivatives, and rounding bounds on D and Z.
#[derive(Debug, Clone, Copy)]
struct FixedEval {
    span: f64,
    height: f64,
    z_sigma: f64,
    z_a: f64,
    noise_span: f64,
    noise_height: f64,
}

fn eval_fixed(p: &Problem, a: f64, sa: f64, l1: f64) -> FixedEval {
    let s1 = sa + l1;
    let s2 = s1 + p.load;
    let rest = p.length - l1;
    let (r1, r2) = (run(a, sa, s1, l1), run(a, s2, s2 + rest, rest));
    let z_sigma = r1.sin1 - r1.sin0 + r2.sin1 - r2.sin0;
    let z_a = r1.cos1 - r1.cos0 + r2.cos1 - r2.cos0;
    // Rounding of the runs, and of σ itself (an ulp of σ moves Z by Z_σ ulp).
    let sigma_ulp = f64::EPSILON * (sa.abs() + s2.abs() + l1 + p.load);
    FixedEval {
        span: r1.du + r2.du,
        height: r1.dz + r2.dz,
        z_sigma,
        z_a,
        noise_span: 8.0 * f64::EPSILON * (r1.du + r2.du + p.d) + 4.0 * z_a.abs() * sigma_ulp,
        noise_height: 8.0 * f64::EPSILON * (r1.dz.abs() + r2.dz.abs() + p.h.abs()) + 4.0 * z_sigma * sigma_ulp,
    }
}

/// σ_A such that the arcs at parameter a rise by h (inner solve), from
/// `guess`, with the residual evaluated there.
fn settle(p: &Problem, a: f64, l1: f64, guess: f64, count: &mut u32, budget: u32) -> Result<(f64, FixedEval), CatenaryError> {
    let top = a * p.h / p.q;
    let (mut lo, mut hi) = (top - p.length - p.load, top);
    let mut s = if guess.is_finite() { guess.clamp(lo, hi) } else { 0.5 * (lo + hi) };
    loop {
        tick(count, budget)?;
        let e = eval_fixed(p, a, s, l1);
        let g = e.height - p.h;
        if g.abs() <= e.noise_height {
            return Ok((s, e));
        }
        if g > 0.0 {
            hi = s;
        } else {
            lo = s;
        }
        let newton = s - g / e.z_sigma;
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if next == s || hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()) {
            return Ok((s, e));
        }
        s = next;
    }
}

/// The fixed hook at `l1`: (a, σ_A), from the unloaded shape.
pub(super) fn fixed(p: &Problem, l1: f64, unloaded: &Shape, count: &mut u32, budget: u32) -> Result<(f64, f64), CatenaryError> {
    const CAP: f64 = 2.0;
    let (mut ca, mut sa) = (unloaded.a, unloaded.arc_a);
    // First order in the load: dσ_A/dλ = −(sin θ_B − sin θ_hook)/(sin θ_B − sin θ_A)
    // on the unloaded cable (A takes the share of the load that a lever would).
    let sin = |s: f64| s / ca.hypot(s);
    let (sin_a, sin_b, sin_hook) = (sin(unloaded.arc_a), sin(unloaded.arc_b), sin(unloaded.arc_a + l1));
    sa -= p.load * (sin_b - sin_hook) / (sin_b - sin_a);
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    let mut last = f64::INFINITY;
    loop {
        let (s, e) = settle(p, ca, l1, sa, count, budget)?;
        sa = s;
        let f = e.span - p.d;
        let ratio = if e.z_sigma > 0.0 { e.z_a / e.z_sigma } else { 0.0 };
        if f.abs() <= e.noise_span + ratio.abs() * e.noise_height {
            return Ok(polish(ca, sa, f, e.height - p.h, &e));
        }
        // d(D − d)/d ln a along Z = h.
        let slope = e.span - ca * (e.z_sigma + e.z_a * ratio);
        if f > 0.0 {
            hi = ca;
        } else {
            lo = ca;
        }
        let bounded = lo > 0.0 && hi.is_finite();
        let newton = -f / slope;
        let inside = slope > 0.0 && newton.abs() <= CAP && ca * newton.exp() > lo && ca * newton.exp() < hi;
        // Newton while it halves the residual; else bisect the bracket (in ln a).
        let step = if inside && !(bounded && f.abs() > 0.5 * last) {
            newton
        } else if bounded {
            0.5 * (lo.ln() + hi.ln()) - ca.ln()
        } else {
            CAP.copysign(-f)
        };
        last = f.abs();
        let next = ca * step.exp();
        sa -= ratio * (next - ca);
        ca = next;
        if step.abs() <= 1e-12 || (bounded && hi - lo <= 2.0 * f64::EPSILON * hi) {
            return Ok((ca, sa));
        }
    }
}

/// One Newton step on both equations at once from (a, σ_A) with residuals
/// (f, g). Where the hook sits at the bottom of a deep V, Z hardly depends
/// on σ_A and the inner solve leaves σ_A (hence D) uncertain far beyond an
/// ulp; the 2-D Jacobian `[[D/a − Z_σ, Z_a], [Z_a, Z_σ]]` is then still well
/// conditioned (its determinant tends to −Z_a²), and this step removes that
/// uncertainty to second order.
fn polish(ca: f64, sa: f64, f: f64, g: f64, e: &FixedEval) -> (f64, f64) {
    let d_a = e.span / ca - e.z_sigma;
    let det = d_a * e.z_sigma - e.z_a * e.z_a;
    let da = -(f * e.z_sigma - e.z_a * g) / det;
    let ds = -(d_a * g - e.z_a * f) / det;
    if da.is_finite() && ds.is_finite() && da.abs() <= 1e-6 * ca { (ca + da, sa + ds) } else { (ca, sa) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_matches_the_plain_formulas() {
        for (a, s0, len) in [(0.7, -2.0, 3.1), (0.01, 3.0, 2.0), (5.0, -9.0, 1.5), (1.0, 0.0, 0.0), (2.0, -1.0, 1.0)] {
            let s1 = s0 + len;
            let r = run(a, s0, s1, len);
            let du = a * ((s1 / a).asinh() - (s0 / a).asinh());
            let dz = a.hypot(s1) - a.hypot(s0);
            assert!((r.du - du).abs() <= 1e-14 * (1.0 + du.abs()), "du {} vs {du}", r.du);
            assert!((r.dz - dz).abs() <= 1e-14 * (1.0 + dz.abs()), "dz {} vs {dz}", r.dz);
            assert!((r.cos1.hypot(r.sin1) - 1.0).abs() <= 1e-15);
        }
    }
}
