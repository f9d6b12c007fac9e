//! The hooked load: the exact loaded catenary.
//!
//! A cable of length ℓ and weight w per metre hangs between A and B and
//! carries a point load of weight W on a hook. Both pieces of cable are
//! catenary arcs with the same parameter `a = H/w` (one horizontal tension H
//! all along); at the hook the vertical tension jumps by W.
//!
//! Measure u horizontally from A towards B (unit vector `e_u`, span d),
//! `h = z_B − z_A`, and σ as the signed arc length from an arc's own vertex
//! (the vertical tension is `w σ`, the slope `σ/a`). From σ₀ to σ₁ an arc runs
//!
//! `Δu = a (asinh(σ₁/a) − asinh(σ₀/a))`, `Δz = sqrt(a² + σ₁²) − sqrt(a² + σ₀²)`.
//!
//! With `λ = W/w` (the load in metres of cable) and the hook at arc length l₁
//! from A, arc 1 runs from σ_A to `σ₁ = σ_A + l₁`, arc 2 from `σ₂ = σ₁ + λ`
//! to `σ_B = σ₂ + ℓ − l₁`, and they must end at B:
//! `Δu₁ + Δu₂ = d`, `Δz₁ + Δz₂ = h`. The forces on the end bodies are
//! `f_A = w (a e_u + σ_A e3)` and `f_B = −w (a e_u + σ_B e3)`, so
//! `f_A + f_B = −w (σ_B − σ_A) e3 = −(w ℓ + W) e3`.
//!
//! **Sliding hook** (frictionless): the tension is the same on both sides, so
//! the two arcs make equal angles, `σ₁ = −σ₂ = −λ/2`, and the hook is the
//! lowest point. In hyperbolic angles `t = asinh(σ/a)` arc 1 spans
//! `[t_A, −τ]` and arc 2 `[τ, t_B]` with `τ = asinh(λ/(2a))`; the two hook
//! points are at one height, so heights and lengths are those of a single
//! catenary over `[t_A, t_B]` of length `ℓ + λ`: `tanh m = h/(ℓ + λ)` with
//! `m = (t_A + t_B)/2`, and `a (t_B − t_A − 2τ) = d`. With `ξ = d/(2a)` and
//! `κ = λ/d` this is one equation,
//!
//! `sinh(ξ + asinh(κξ)) = (q'/d) ξ`, `q' = sqrt((ℓ + λ)² − h²)`,
//!
//! solved, after taking `sinh(asinh κξ) = κξ` from both sides and dividing
//! by ξ, as
//!
//! `Φ(ξ) = ln cosh(asinh(κξ) + ξ/2) + ln(sinh(ξ/2)/(ξ/2)) = ln((q' − λ)/d)`,
//!
//! whose terms are all of the size of the cable's own share (a plain
//! `ln(sinh(…)/ξ)` would lose digits to `ln κ` under a heavy load). Φ is
//! increasing and convex in ln ξ (checked numerically for κ from 1e-4 to
//! 3e5, ξ from 1e-8 to 1e4), so Newton on ln ξ converges monotonically
//! after at most one overshoot. It starts from the unloaded ξ, or from the
//! massless V's `ξ_V = sqrt(e^{2Λ} − 1)/κ` (Λ the right side) if that is
//! smaller: since `Φ ≥ ln cosh(asinh κξ)`, ξ_V bounds the root from above.
//! Then, with `g = ξ + asinh κξ`, `t_{A,B} = m ∓ g` and
//! `l₁ = a (sinh(−τ) − sinh t_A) = 2a cosh(τ + (ξ − m)/2) sinh((ξ − m)/2)`
//! (a product: no ulp of λ in it). If the unloaded cable
//! already rises from A at least as steeply as the hook's arcs would
//! (`σ_A ≥ λ/2` for the unloaded σ_A), the hook slides down to A and stays
//! there (l₁ = 0, the cable is the unloaded one, A carries the load); likewise
//! at B (`σ_B ≤ −λ/2`, l₁ = ℓ).
//!
//! **Fixed hook** at a given l₁: unknowns (a, σ_A). For a given a the height
//! `Z(σ_A) = Δz₁ + Δz₂` increases with σ_A (`∂Z/∂σ_A = Σ (sin θ_end − sin θ_start) > 0`)
//! and `Z = h` has its root in `[a h/q − ℓ − λ, a h/q]`, `q = sqrt(ℓ² − h²)`
//! (since `ℓ sin θ_A ≤ Z ≤ ℓ sin θ_B`): an inner Newton, safeguarded by that
//! bracket. Along `Z = h` the span `D(a) = Δu₁ + Δu₂` grows from 0 (a → 0)
//! to `q > d` (a → ∞): an outer Newton on ln a with
//! `dD/da = D/a − Z_σ − Z_a²/Z_σ` (`Z_a = Σ (cos θ_end − cos θ_start)`),
//! safeguarded by the bracket found so far (bisection in ln a whenever a
//! Newton step leaves it or fails to halve the residual) and a step of at
//! most a factor e². The first inner guess moves the unloaded σ_A by the
//! load's first-order share, `−λ (sin θ_B − sin θ_hook)/(sin θ_B − sin θ_A)`;
//! each outer step then moves σ_A along `dσ_A/da = −Z_a/Z_σ`, so the inner
//! solve takes one to three steps. A last Newton step on both equations at
//! once removes what the split leaves where Z hardly depends on σ_A (a hook
//! at the bottom of a deep V).
//!
//! Both solvers start from [`Catenary::between`] (the unloaded shape) and stop
//! when the residual is down to its rounding error or a Newton step is below
//! 1e-12 relative. They count every evaluation of the residual and return
//! [`CatenaryError::NoConvergence`] past [`MAX_ITERATIONS`].
//!
//! The lowest point of a fixed hook's cable is the hook if `σ₁ ≤ 0 ≤ σ₂`;
//! otherwise, the vertex of arc 1 (`σ₁ > 0`, if `σ_A < 0`, else A) or of
//! arc 2 (`σ₂ < 0`, if `σ_B > 0`, else B).

mod solver;

use crate::{Catenary, CatenaryError, G, Shape, Vec3};
use solver::{Problem, fixed, run, sliding};

/// The most evaluations of the residual that [`Catenary::between_loaded`]
/// spends (outer and inner steps together) before it returns
/// [`CatenaryError::NoConvergence`]. Over 2 million random cables of each
/// hook (loads 0.01 to 50 cable weights, slack 1.001 to 30, ends anywhere in
/// a 10 × 10 × 5 m box, l₁ anywhere in (0, ℓ), down to 1e-9 ℓ from an end)
/// a sliding hook took at most 7 and a fixed one at most 62 (typically 4–6
/// and 8–12); `tests/it/loaded.rs` checks a bound of 64 on its own cases.
pub const MAX_ITERATIONS: u32 = 128;

/// How the load hangs on the cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hook {
    /// A frictionless hook (a ring): it settles at the lowest point, with
    /// equal angles on both sides.
    Sliding,
    /// A hook fixed on the cable at `arc_length` metres from A, in (0, ℓ).
    Fixed { arc_length: f64 },
}

impl Hook {
    /// `sliding` or `fixed`.
    pub fn kind(&self) -> &'static str {
        match self {
            Hook::Sliding => "sliding",
            Hook::Fixed { .. } => "fixed",
        }
    }
}

/// How a [`Hook`] is written (flags, metadata): `sliding`, or `fixed:L1`
/// with L1 the arc length from A in metres, as the shortest decimal that
/// reads back bit for bit.
impl std::fmt::Display for Hook {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Hook::Sliding => f.write_str("sliding"),
            Hook::Fixed { arc_length } => write!(f, "fixed:{arc_length}"),
        }
    }
}

/// Why a text is not a [`Hook`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HookParseError {
    #[error("expected `sliding` or `fixed:L1` (L1 the arc length from A, metres)")]
    Form,
    #[error("{0:?} is not a number of metres")]
    Number(String),
}

/// Reads what [`Display`](std::fmt::Display) writes. Whether a fixed hook
/// lies on a given cable (L1 in (0, ℓ)) is the caller's check.
impl std::str::FromStr for Hook {
    type Err = HookParseError;

    fn from_str(text: &str) -> Result<Hook, HookParseError> {
        if text == "sliding" {
            return Ok(Hook::Sliding);
        }
        let l1 = text.strip_prefix("fixed:").ok_or(HookParseError::Form)?;
        match l1.trim().parse::<f64>() {
            Ok(arc_length) if arc_length.is_finite() => Ok(Hook::Fixed { arc_length }),
            _ => Err(HookParseError::Number(l1.to_string())),
        }
    }
}

/// A point load hanging on the cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    /// Mass of the load, kilograms (weight `mass · G` newtons).
    pub mass: f64,
    pub hook: Hook,
}

impl Load {
    /// Weight of the load, newtons.
    pub fn weight(&self) -> f64 {
        self.mass * G
    }
}

/// The loaded cable: two catenary arcs with one parameter, meeting at the hook.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedShape {
    /// Catenary parameter a of both arcs, metres (horizontal tension per unit weight).
    pub a: f64,
    /// End A and end B, metres, world frame.
    pub end_a: Vec3,
    pub end_b: Vec3,
    /// Where the hook (and the load) hangs, metres.
    pub hook: Vec3,
    /// Arc length from A to the hook, metres (the input of a fixed hook,
    /// the answer for a sliding one).
    pub hook_arc_length: f64,
    /// The lowest point of the whole cable, metres: the hook, an interior
    /// vertex of one arc, or an end.
    pub lowest_point: Vec3,
    /// Force of the cable on the body at A and at B, newtons
    /// (`force_a + force_b = −(w ℓ + W) e3`).
    pub force_a: Vec3,
    pub force_b: Vec3,
    /// Arc 1 (A → hook) and arc 2 (hook → B), each an unloaded catenary of
    /// its own length between its ends; their forces are those each arc
    /// exerts on its end bodies, newtons (arc 1's `force_b` and arc 2's
    /// `force_a` pull the hook and together hold the load: they sum to `W e3`).
    /// An arc is of zero length when a sliding hook has slid to an end.
    pub arcs: [Shape; 2],
    /// Evaluations of the residual the solver took (≤ [`MAX_ITERATIONS`]).
    pub iterations: u32,
}

impl LoadedShape {
    /// About `n` points along the cable from A through the hook to B, metres:
    /// each arc gets steps in number proportional to its length (at least
    /// one), sampled as [`Shape::sample`] does, so the ends, the hook (once)
    /// and each arc's inside vertex are among the points, bit for bit, and
    /// with them the lowest point. One allocation.
    pub fn sample(&self, n: usize) -> Vec<Vec3> {
        let total = self.arcs[0].arc_length + self.arcs[1].arc_length;
        let steps = |arc: &Shape| {
            let share = n.saturating_sub(1) as f64 * arc.arc_length / total;
            if arc.arc_length > 0.0 { (share.round() as usize).max(1) } else { 0 }
        };
        let (k1, k2) = (steps(&self.arcs[0]), steps(&self.arcs[1]));
        let mut out = Vec::with_capacity(k1 + k2 + 5);
        if k1 > 0 {
            // Arc 1 ends at the hook, which arc 2 starts with.
            self.arcs[0].sample_into(k1 + 1, &mut out);
            out.pop();
        }
        if k2 > 0 {
            self.arcs[1].sample_into(k2 + 1, &mut out);
        } else {
            out.push(self.hook);
        }
        out
    }

    /// Tension magnitude at A and at B, newtons.
    pub fn tension(&self) -> (f64, f64) {
        (self.force_a.norm(), self.force_b.norm())
    }
}

impl Catenary {
    /// The shape of this cable between `a` and `b` carrying `load` on a hook
    /// (see the module docs for the equations).
    ///
    /// Errors: those of [`Catenary::between`] (non-finite input, non-positive
    /// length, ends vertically aligned: `VerticalEnds`, ends at least a
    /// cable length apart: `Taut`); a non-finite or negative load mass; a
    /// fixed hook's arc length not finite or not in (0, ℓ)
    /// (`HookOffCable`); a load on a massless cable (`MasslessCable`);
    /// more than [`MAX_ITERATIONS`] evaluations (`NoConvergence`).
    pub fn between_loaded(&self, a: &Vec3, b: &Vec3, load: &Load) -> Result<LoadedShape, CatenaryError> {
        self.loaded_with_budget(a, b, load, MAX_ITERATIONS)
    }

    fn loaded_with_budget(&self, a: &Vec3, b: &Vec3, load: &Load, budget: u32) -> Result<LoadedShape, CatenaryError> {
        self.validate()?;
        check_load(self, load)?;
        let unloaded = self.between(a, b)?;
        let l = self.length;
        let h = b.z - a.z;
        let chord = unloaded.span.hypot(h);
        let p = Problem {
            length: l,
            load: if load.mass == 0.0 { 0.0 } else { load.mass / self.mass * l },
            d: unloaded.span,
            h,
            q: ((l - h) * (l + h)).sqrt(),
            slack2: (l - chord) * (l + chord),
        };
        let mut count = 0;
        let (ca, s1, l1) = match load.hook {
            Hook::Sliding => sliding(&p, &unloaded, &mut count, budget)?,
            Hook::Fixed { arc_length } => {
                let (ca, sa) = fixed(&p, arc_length, &unloaded, &mut count, budget)?;
                (ca, sa + arc_length, arc_length)
            }
        };
        Ok(assemble(self, &p, &unloaded, ca, s1, l1, count))
    }
}

/// The load's own checks (the cable's and the ends' are `between`'s).
fn check_load(cable: &Catenary, load: &Load) -> Result<(), CatenaryError> {
    if !load.mass.is_finite() {
        return Err(CatenaryError::NonFinite { field: "load mass" });
    }
    if load.mass < 0.0 {
        return Err(CatenaryError::NegativeLoad { mass: load.mass });
    }
    if let Hook::Fixed { arc_length } = load.hook {
        if !arc_length.is_finite() {
            return Err(CatenaryError::NonFinite { field: "hook arc length" });
        }
        if !(arc_length > 0.0 && arc_length < cable.length) {
            return Err(CatenaryError::HookOffCable { arc_length, length: cable.length });
        }
    }
    if cable.mass == 0.0 && load.mass > 0.0 {
        return Err(CatenaryError::MasslessCable { load_mass: load.mass });
    }
    Ok(())
}

/// The point at signed arc length 0 (the vertex) of the arc through `start`
/// at σ = `s0`.
fn vertex_from(start: &Vec3, dir: &Vec3, a: f64, s0: f64) -> Vec3 {
    let r = s0 / a;
    let u = -a * r.asinh();
    start + u * dir - Vec3::z() * (a * r * r / (r.hypot(1.0) + 1.0))
}

/// One arc as a [`Shape`] (forces in newtons, weight `w` per metre).
#[allow(clippy::too_many_arguments)]
fn arc_shape(a: f64, w: f64, dir: &Vec3, start: Vec3, end: Vec3, s0: f64, s1: f64, span: f64) -> Shape {
    let vertex = vertex_from(&start, dir, a, s0);
    let vertex_inside = s0 <= 0.0 && s1 >= 0.0;
    let lowest_point = if vertex_inside {
        vertex
    } else if s0 > 0.0 {
        start
    } else {
        end
    };
    Shape {
        a,
        end_a: start,
        end_b: end,
        vertex,
        vertex_inside,
        lowest_point,
        sag: start.z.max(end.z) - lowest_point.z,
        arc_length: s1 - s0,
        force_a: w * Vec3::new(a * dir.x, a * dir.y, s0),
        force_b: w * Vec3::new(-a * dir.x, -a * dir.y, -s1),
        direction: *dir,
        span,
        vertex_offset: -a * (s0 / a).asinh(),
        arc_a: s0,
        arc_b: s1,
    }
}

/// The shape from the solution: parameter `ca`, σ₁ on arc 1's side of the
/// hook, and the hook's arc length `l1`.
fn assemble(cable: &Catenary, p: &Problem, unloaded: &Shape, ca: f64, s1: f64, l1: f64, iterations: u32) -> LoadedShape {
    let (end_a, end_b, dir) = (unloaded.end_a, unloaded.end_b, unloaded.direction);
    let w = cable.weight_per_length();
    let (sa, s2) = (s1 - l1, s1 + p.load);
    let rest = p.length - l1;
    let sb = s2 + rest;
    let r1 = run(ca, sa, s1, l1);
    // (A sliding hook that slid to B is B itself.)
    let hook = if rest == 0.0 { end_b } else { end_a + r1.du * dir + r1.dz * Vec3::z() };
    let arc1 = arc_shape(ca, w, &dir, end_a, hook, sa, s1, r1.du);
    let arc2 = arc_shape(ca, w, &dir, hook, end_b, s2, sb, run(ca, s2, sb, rest).du);
    let lowest_point = if s1 <= 0.0 && s2 >= 0.0 {
        hook
    } else if s1 > 0.0 {
        arc1.lowest_point
    } else {
        arc2.lowest_point
    };
    LoadedShape { a: ca, end_a, end_b, hook, hook_arc_length: l1, lowest_point, force_a: arc1.force_a, force_b: arc2.force_b, arcs: [arc1, arc2], iterations }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_too_small_is_a_typed_error() {
        let cable = Catenary { length: 3.0, mass: 0.3 };
        let (a, b) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.5));
        for hook in [Hook::Sliding, Hook::Fixed { arc_length: 1.0 }] {
            let load = Load { mass: 2.0, hook };
            let full = cable.between_loaded(&a, &b, &load).unwrap();
            assert!(full.iterations >= 2, "{hook:?}: {}", full.iterations);
            let short = cable.loaded_with_budget(&a, &b, &load, full.iterations - 1);
            assert_eq!(short, Err(CatenaryError::NoConvergence { iterations: full.iterations - 1 }));
            assert_eq!(cable.loaded_with_budget(&a, &b, &load, full.iterations), Ok(full));
        }
    }
}
