//! How far to trust the lowest point: its Jacobian with respect to the two
//! ends and the cable length, in closed form, and the first-order
//! propagation of measurement noise to its covariance.
//!
//! # Derivation
//!
//! Notation of [`crate::shape`]: d the horizontal distance, h = z_B − z_A,
//! q = sqrt(ℓ² − h²), `q = 2 a sinh ξ` with ξ = d/(2a), β = atanh(h/ℓ) (so
//! `sinh β = h/q`, `cosh β = ℓ/q`, `ℓ = 2a sinh ξ cosh β`), the vertex at
//! u0 = d/2 − aβ from A, and in units of a its offsets from A and from B,
//! η_A = u0/a = ξ − β and η_B = (d − u0)/a = ξ + β. Let D = ξ cosh ξ − sinh ξ
//! (> 0; below ξ = 1 by its Taylor series, since there it is ≈ ξ³/3 and the
//! difference would cancel).
//!
//! 1. Differentiating `2a sinh(d/2a) − q = 0` implicitly (∂/∂a = −2D,
//!    ∂/∂d = cosh ξ, ∂/∂q = −1; ∂q/∂h = −h/q, ∂q/∂ℓ = ℓ/q):
//!    `∂a/∂d = cosh ξ/(2D)`, `∂a/∂h = sinh β/(2D)`, `∂a/∂ℓ = −cosh β/(2D)`.
//! 2. With ∂β/∂h = ℓ/q², ∂β/∂ℓ = −h/q² (so `a ∂β/∂h = cosh β/(2 sinh ξ)` and
//!    `a ∂β/∂ℓ = −sinh β/(2 sinh ξ)`), the vertex offset moves by
//!    `∂u0/∂d = 1/2 − β/(2(ξ − tanh ξ))`,
//!    `∂u0/∂h = −(β sinh β/D + cosh β/sinh ξ)/2`,
//!    `∂u0/∂ℓ = (β cosh β/D + sinh β/sinh ξ)/2`.
//! 3. Its height `z_v = z_A − a (cosh η_A − 1)` moves by
//!    `dz_v = dz_A + C da − sinh η_A dd/2 + a sinh η_A dβ`, with
//!    `C = ξ sinh η_A − (cosh η_A − 1) = sinh η_A (ξ − tanh(η_A/2))`:
//!    `∂z_v/∂d = sinh(η_A/2) sinh(η_B/2)/D` (symmetric in the ends, no cancellation),
//!    `∂z_v/∂h = sinh η_A ((ξ − tanh(η_A/2)) sinh β/(2D) + cosh β/(2 sinh ξ))`,
//!    `∂z_v/∂ℓ = −sinh η_A ((ξ − tanh(η_A/2)) cosh β/(2D) + sinh β/(2 sinh ξ))`.
//! 4. Horizontally the vertex is `A_xy + u0 n`, n = (B − A)_xy/d. With m = n
//!    turned a quarter, ∂d/∂B_xy = nᵀ and ∂n/∂B_xy = m mᵀ/d: moving B
//!    perpendicular to the span swings the vertex sideways by u0/d of it. So
//!    `∂x_v/∂B_xy = (∂u0/∂d) n nᵀ + (u0/d) m mᵀ`, `∂x_v/∂B_z = (∂u0/∂h) n`,
//!    `∂z_v/∂B_xy = (∂z_v/∂d) nᵀ`, `∂z_v/∂B_z = ∂z_v/∂h`, `∂x_v/∂ℓ = (∂u0/∂ℓ) n`.
//! 5. A's columns are B's with the ends swapped (u0 → d − u0, h → −h, n → −n),
//!    evaluated from B's side rather than as I − J_B: each entry is then
//!    computed without the cancellation of `1 − ∂z_v/∂h` when the vertex is
//!    near B. The two still sum to the identity (moving both ends together
//!    moves the vertex with them); the tests check it.
//! 6. Where the vertex falls outside the span the lowest point is the lower
//!    end: identity in that end's columns, zero elsewhere (length included).
//!
//! Near taut the entries grow like 1/ξ (∂z_v/∂d) to 1/ξ² (the vertex swinging
//! along the span when an end rises) and inherit the conditioning of `a`
//! itself (relative condition ~1/ξ²); the closed forms avoid any cancellation
//! worse than that (each side's entries from its own end, ∂z_v/∂d as a product).
//!
//! Evaluation: sinh η_A and sinh η_B are the shape's arc lengths over a
//! (`arc_a = −a sinh η_A`, `arc_b = a sinh η_B`), cosh x = sqrt(1 + sinh² x),
//! tanh(η/2) = sinh η/(1 + cosh η), sinh ξ = q/(2a): no transcendental call.
//!
//! # Propagation
//!
//! With independent per-axis noise on each end and on the length,
//! `Σ = J_A diag(σ_A²) J_Aᵀ + J_B diag(σ_B²) J_Bᵀ + σ_ℓ² j_ℓ j_ℓᵀ`
//! ([`Uncertainty::lowest_point_covariance`]). First order: valid while the
//! noise is small against the distance to taut and to the kink where the
//! vertex leaves the span.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use crate::solve::small_series;
use crate::{Catenary, CatenaryError, Estimate, EstimatorKind, Shape, Vec3};

/// ∂(lowest point)/∂(inputs): rows are the lowest point's x, y, z (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowestPointJacobian {
    /// ∂ lowest point / ∂ end A; columns are A's x, y, z (m/m).
    pub d_a: Matrix3<f64>,
    /// ∂ lowest point / ∂ end B; columns are B's x, y, z (m/m).
    pub d_b: Matrix3<f64>,
    /// ∂ lowest point / ∂ cable length (m/m).
    pub d_length: Vector3<f64>,
}

/// First-order measurement noise: standard deviations, metres, independent
/// per axis and between the ends and the length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncertainty {
    /// σ of end A's x, y, z (e.g. mocap noise), metres.
    pub sigma_a: Vec3,
    /// σ of end B's x, y, z, metres.
    pub sigma_b: Vec3,
    /// σ of the cable length, metres.
    pub sigma_length: f64,
}

/// The quantities of one end's side: the vertex seen from end P, the other
/// end being Q, with h = z_Q − z_P; `u` is the vertex offset from P towards Q.
struct Side {
    u: f64,
    du_dd: f64,
    du_dh: f64,
    du_dl: f64,
    dz_dh: f64,
    dz_dl: f64,
}

/// The functions of ξ and β shared by both sides.
struct Common {
    xi: f64,
    /// 1/(2D), D = ξ cosh ξ − sinh ξ.
    inv_2d: f64,
    /// cosh ξ/(2D) = 1/(2 (ξ − tanh ξ)).
    inv_2e: f64,
    /// 1/(2 sinh ξ).
    inv_2s: f64,
    cosh_beta: f64,
}

impl Common {
    /// Side of end P: the vertex at `u` from P, `beta` and `sinh_beta` of
    /// h = z_Q − z_P, `sinh_eta` = sinh(u/a) and `cosh_eta` = cosh(u/a).
    fn side(&self, u: f64, beta: f64, sinh_beta: f64, sinh_eta: f64, cosh_eta: f64) -> Side {
        // ξ − tanh(η/2), tanh(η/2) = sinh η/(1 + cosh η).
        let c = self.xi - sinh_eta / (1.0 + cosh_eta);
        Side {
            u,
            du_dd: 0.5 - beta * self.inv_2e,
            du_dh: -(beta * sinh_beta * self.inv_2d + self.cosh_beta * self.inv_2s),
            du_dl: beta * self.cosh_beta * self.inv_2d + sinh_beta * self.inv_2s,
            dz_dh: sinh_eta * (c * sinh_beta * self.inv_2d + self.cosh_beta * self.inv_2s),
            dz_dl: -sinh_eta * (c * self.cosh_beta * self.inv_2d + sinh_beta * self.inv_2s),
        }
    }
}

/// D = ξ cosh ξ − sinh ξ > 0; below ξ = 1 as ξ³ Σ 2n ξ^(2n−2)/(2n+1)! (no cancellation).
#[inline]
fn big_d(xi: f64, sinh_xi: f64, cosh_xi: f64) -> f64 {
    if xi < 1.0 { xi * xi * xi * small_series(xi).1 } else { xi * cosh_xi - sinh_xi }
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The vertex's columns for the end Q seen from P's side `s`: `n` is the
/// unit horizontal vector from P towards Q, `dz_dd` the shared ∂z_v/∂d.
fn end_columns(s: &Side, n: &Vector2<f64>, span: f64, dz_dd: f64) -> Matrix3<f64> {
    let m = Vector2::new(-n.y, n.x);
    let xy: Matrix2<f64> = n * n.transpose() * s.du_dd + m * m.transpose() * (s.u / span);
    Matrix3::new(xy[(0, 0)], xy[(0, 1)], n.x * s.du_dh, xy[(1, 0)], xy[(1, 1)], n.y * s.du_dh, dz_dd * n.x, dz_dd * n.y, s.dz_dh)
}

impl Shape {
    /// The Jacobian of [`Shape::lowest_point`] with respect to both ends and
    /// the cable length, in closed form from this already-solved shape (no
    /// root finding). `length` is the cable length the shape was solved for
    /// ([`Catenary::length`]).
    ///
    /// Cost: a few square roots and divisions, no transcendental function.
    ///
    /// Errors: non-finite input or a shape not solved by `between`
    /// (`NonFinite`), non-positive length, ends vertically aligned
    /// (`VerticalEnds`), ends at least `length` apart (`Taut`), an entry
    /// that overflows (`NonFinite`; only for cables folded beyond ξ ≈ 350):
    /// where the lowest point is not differentiable or not defined. At the
    /// kink itself (vertex exactly at an end) it returns the vertex's one-sided
    /// Jacobian, as `vertex_inside` says.
    #[inline]
    pub fn lowest_point_jacobian(&self, length: f64) -> Result<LowestPointJacobian, CatenaryError> {
        self.check_for_jacobian(length)?;
        self.lowest_point_jacobian_unchecked(length)
    }

    /// [`Shape::lowest_point_jacobian`] without the input checks, for a shape
    /// `between` has just solved for `length`; the result is still checked
    /// to be finite.
    #[inline]
    fn lowest_point_jacobian_unchecked(&self, length: f64) -> Result<LowestPointJacobian, CatenaryError> {
        let j = if !self.vertex_inside {
            let (lower_a, id, zero) = (self.vertex_offset < 0.0, Matrix3::identity(), Matrix3::zeros());
            let (d_a, d_b) = if lower_a { (id, zero) } else { (zero, id) };
            LowestPointJacobian { d_a, d_b, d_length: Vector3::zeros() }
        } else {
            self.vertex_jacobian(length)
        };
        if all_finite(j.d_a.as_slice()) && all_finite(j.d_b.as_slice()) && all_finite(j.d_length.as_slice()) {
            Ok(j)
        } else {
            Err(CatenaryError::NonFinite { field: "lowest-point Jacobian" })
        }
    }

    /// The checks of [`Catenary::between`], on a shape that may have been built by hand.
    fn check_for_jacobian(&self, length: f64) -> Result<(), CatenaryError> {
        if !length.is_finite() {
            return Err(CatenaryError::NonFinite { field: "cable length" });
        }
        if length <= 0.0 {
            return Err(CatenaryError::NonPositiveLength { length });
        }
        if !self.end_a.iter().all(|v| v.is_finite()) {
            return Err(CatenaryError::NonFinite { field: "end A" });
        }
        if !self.end_b.iter().all(|v| v.is_finite()) {
            return Err(CatenaryError::NonFinite { field: "end B" });
        }
        let chord2 = (self.end_b - self.end_a).norm_squared();
        if chord2 >= length * length {
            return Err(CatenaryError::Taut { distance: chord2.sqrt(), length });
        }
        if self.span == 0.0 {
            return Err(CatenaryError::VerticalEnds);
        }
        if !(self.span > 0.0 && self.span.is_finite()) {
            return Err(CatenaryError::NonPositiveSpan { half_span: 0.5 * self.span });
        }
        if !(self.a > 0.0 && self.a.is_finite() && self.vertex_offset.is_finite()) {
            return Err(CatenaryError::NonFinite { field: "catenary parameter" });
        }
        Ok(())
    }

    /// Steps 1–5 of the module docs: the vertex, inside the span. No
    /// transcendental function: sinh η_A and sinh η_B come from the shape's
    /// arc lengths (`arc_a = −a sinh η_A`, `arc_b = a sinh η_B`), the rest from
    /// square roots (cosh x = sqrt(1 + sinh² x), 2 cosh²(x/2) = 1 + cosh x).
    #[inline]
    fn vertex_jacobian(&self, l: f64) -> LowestPointJacobian {
        let (a, d, u0) = (self.a, self.span, self.vertex_offset);
        let h = self.end_b.z - self.end_a.z;
        let inv_q = 1.0 / ((l - h) * (l + h)).sqrt();
        let xi = 0.5 * d / a;
        // q = 2a sinh ξ.
        let inv_2s = a * inv_q;
        let sinh_xi = 0.5 / inv_2s;
        let cosh_xi = (1.0 + sinh_xi * sinh_xi).sqrt();
        let inv_2d = 0.5 / big_d(xi, sinh_xi, cosh_xi);
        let common = Common { xi, inv_2d, inv_2e: cosh_xi * inv_2d, inv_2s, cosh_beta: l * inv_q };
        let sinh_beta = h * inv_q;
        let beta = xi - u0 / a;
        let inv_a = 1.0 / a;
        let (sinh_ea, sinh_eb) = (-self.arc_a * inv_a, self.arc_b * inv_a);
        let (cosh_ea, cosh_eb) = ((1.0 + sinh_ea * sinh_ea).sqrt(), (1.0 + sinh_eb * sinh_eb).sqrt());
        // sinh(η_A/2) sinh(η_B/2) = sinh η_A sinh η_B / (2 sqrt((1 + cosh η_A)(1 + cosh η_B))).
        let dz_dd = sinh_ea * sinh_eb * inv_2d / ((1.0 + cosh_ea) * (1.0 + cosh_eb)).sqrt();
        let from_a = common.side(u0, beta, sinh_beta, sinh_ea, cosh_ea);
        let from_b = common.side(d - u0, -beta, -sinh_beta, sinh_eb, cosh_eb);
        let n = Vector2::new(self.direction.x, self.direction.y);
        LowestPointJacobian {
            d_a: end_columns(&from_b, &-n, d, dz_dd),
            d_b: end_columns(&from_a, &n, d, dz_dd),
            d_length: Vector3::new(n.x * from_a.du_dl, n.y * from_a.du_dl, from_a.dz_dl),
        }
    }
}

impl Catenary {
    /// The shape between `a` and `b` and the Jacobian of its lowest point:
    /// [`Catenary::between`] then [`Shape::lowest_point_jacobian`].
    pub fn lowest_point_jacobian(&self, a: &Vec3, b: &Vec3) -> Result<(Shape, LowestPointJacobian), CatenaryError> {
        let shape = self.between(a, b)?;
        let jacobian = shape.lowest_point_jacobian(self.length)?;
        Ok((shape, jacobian))
    }
}

impl Estimate {
    /// The Jacobian of this estimate's lowest point with respect to the
    /// measured ends and the cable length, for the estimator `kind` that made
    /// it from a cable of `length` metres.
    ///
    /// - `General`: [`Shape::lowest_point_jacobian`] of its shape.
    /// - `Paper`: the shape is that of the levelled ends A' = (A_x, A_y, z̄),
    ///   B' = (B_x, B_y, z̄), z̄ = (A_z + B_z)/2, so by the chain rule the x and
    ///   y columns are the levelled shape's and each end's z column is half
    ///   the sum of the two z columns (e_z/2: the levelled cable moves up with z̄).
    ///
    /// The shape is taken as [`estimate`](crate::estimate) solved it: only
    /// the length is checked, and a shape not solved for it gives
    /// `NonFinite` (or a meaningless Jacobian, if it was solved for another
    /// length); [`Shape::lowest_point_jacobian`] checks everything.
    pub fn lowest_point_jacobian(&self, kind: EstimatorKind, length: f64) -> Result<LowestPointJacobian, CatenaryError> {
        if !(length.is_finite() && length > 0.0) {
            return self.shape.lowest_point_jacobian(length);
        }
        let mut j = self.shape.lowest_point_jacobian_unchecked(length)?;
        if kind == EstimatorKind::Paper {
            let z = 0.5 * (j.d_a.column(2) + j.d_b.column(2));
            j.d_a.set_column(2, &z);
            j.d_b.set_column(2, &z);
        }
        Ok(j)
    }
}

impl Uncertainty {
    /// A checked `Uncertainty`: every σ finite and non-negative.
    pub fn new(sigma_a: Vec3, sigma_b: Vec3, sigma_length: f64) -> Result<Self, CatenaryError> {
        let u = Self { sigma_a, sigma_b, sigma_length };
        u.validate()?;
        Ok(u)
    }

    /// Every σ finite (`NonFinite`) and ≥ 0 (`NegativeSigma`), naming the first that is not.
    #[inline]
    pub fn validate(&self) -> Result<(), CatenaryError> {
        let (a, b) = (&self.sigma_a, &self.sigma_b);
        let values = [a.x, a.y, a.z, b.x, b.y, b.z, self.sigma_length];
        if values.iter().all(|&v| v >= 0.0 && v.is_finite()) {
            return Ok(());
        }
        Self::first_bad(&values)
    }

    /// The error naming the first bad σ of `values` (x, y, z of A and of B, then ℓ).
    #[cold]
    fn first_bad(values: &[f64; 7]) -> Result<(), CatenaryError> {
        const NAMES: [&str; 7] = ["sigma_a.x", "sigma_a.y", "sigma_a.z", "sigma_b.x", "sigma_b.y", "sigma_b.z", "sigma_length"];
        for (&field, &sigma) in NAMES.iter().zip(values) {
            if !sigma.is_finite() {
                return Err(CatenaryError::NonFinite { field });
            }
            if sigma < 0.0 {
                return Err(CatenaryError::NegativeSigma { field, sigma });
            }
        }
        Ok(())
    }

    /// The 3×3 covariance of the lowest point (m²), to first order:
    /// `J_A diag(σ_A²) J_Aᵀ + J_B diag(σ_B²) J_Bᵀ + σ_ℓ² j_ℓ j_ℓᵀ`.
    /// Symmetric positive semi-definite by construction (a sum of `M Mᵀ`):
    /// the six entries on and above the diagonal are computed, each as
    /// `Σ_k σ_Ak² J_A[r,k] J_A[c,k] + σ_Bk² J_B[r,k] J_B[c,k] + σ_ℓ² j_ℓ[r] j_ℓ[c]`,
    /// and mirrored (exactly symmetric).
    #[inline]
    pub fn lowest_point_covariance(&self, jacobian: &LowestPointJacobian) -> Result<Matrix3<f64>, CatenaryError> {
        self.validate()?;
        let (va, vb) = (self.sigma_a.component_mul(&self.sigma_a), self.sigma_b.component_mul(&self.sigma_b));
        let vl = self.sigma_length * self.sigma_length;
        let (ja, jb, jl) = (&jacobian.d_a, &jacobian.d_b, &jacobian.d_length);
        let entry = |r: usize, c: usize| {
            let mut s = vl * jl[r] * jl[c];
            for k in 0..3 {
                s += va[k] * ja[(r, k)] * ja[(c, k)] + vb[k] * jb[(r, k)] * jb[(c, k)];
            }
            s
        };
        let (xx, xy, xz, yy, yz, zz) = (entry(0, 0), entry(0, 1), entry(0, 2), entry(1, 1), entry(1, 2), entry(2, 2));
        Ok(Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz))
    }
}
