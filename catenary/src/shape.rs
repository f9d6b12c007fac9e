//! The cable, and its shape between two 3-D points at any heights.
//!
//! With d the horizontal distance from A to B, h = z_B − z_A and
//! q = sqrt(ℓ² − h²), the parameter solves `q = 2 a sinh(d/(2a))` (the
//! symmetric solver with half-span d/2 and length q). Measuring u
//! horizontally from A towards B, the vertex lies at `u0 = d/2 − a atanh(h/ℓ)`
//! and the curve is `z(u) = z_A + a (cosh((u − u0)/a) − cosh(u0/a))`.
//!
//! Forces (those the cable exerts on the end bodies) have horizontal part
//! `w a` towards the other end and vertical part `−w σ`, σ the signed arc
//! length from the vertex to the end (positive beyond the vertex, on B's
//! side for B and on A's side for A). With β = atanh(h/ℓ) and ξ = d/(2a)
//! these are `V_A,B = −ℓ/2 ± (h/q) a cosh ξ` (times w), which balance the
//! cable's weight exactly: `f_A + f_B = −w ℓ e3`.

use crate::solve::{lambda_of, xi_from_lambda};
use crate::{CatenaryError, G, Vec3};

/// A cable: its length (metres) and mass (kilograms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Catenary {
    pub length: f64,
    pub mass: f64,
}

/// The hanging cable between end A and end B (general model: unequal heights).
/// (`Default` is all zeros: a placeholder for a buffer, not a cable.)
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Shape {
    /// Catenary parameter a, metres (horizontal tension per unit weight).
    pub a: f64,
    /// End A and end B, metres, world frame.
    pub end_a: Vec3,
    pub end_b: Vec3,
    /// The vertex of the catenary curve (may lie outside the cable), metres.
    pub vertex: Vec3,
    /// Whether the vertex lies between the ends.
    pub vertex_inside: bool,
    /// The cable's lowest point: the vertex if inside, else the lower end.
    pub lowest_point: Vec3,
    /// Depth of the lowest point below the higher end, metres.
    pub sag: f64,
    /// Arc length of the curve from A to B, metres (equals the cable length).
    pub arc_length: f64,
    /// Force of the cable on the body at A and at B, newtons.
    pub force_a: Vec3,
    pub force_b: Vec3,
    /// Unit horizontal vector from A towards B.
    pub direction: Vec3,
    /// Horizontal distance d between the ends, metres.
    pub span: f64,
    /// Horizontal position u0 of the vertex, measured from A towards B, metres.
    pub vertex_offset: f64,
    /// Signed arc length from the vertex to A and to B, metres (negative on
    /// the A side of the vertex): the curve runs over `[arc_a, arc_b]`.
    pub arc_a: f64,
    pub arc_b: f64,
}

impl Catenary {
    /// Weight per unit length w = m g / ℓ, N/m.
    pub fn weight_per_length(&self) -> f64 {
        self.mass * G / self.length
    }

    /// Weight of the whole cable m g, newtons.
    pub fn weight(&self) -> f64 {
        self.mass * G
    }

    /// Check the cable itself: finite, positive length, finite non-negative mass.
    pub fn validate(&self) -> Result<(), CatenaryError> {
        if !self.length.is_finite() {
            return Err(CatenaryError::NonFinite { field: "cable length" });
        }
        if !self.mass.is_finite() {
            return Err(CatenaryError::NonFinite { field: "cable mass" });
        }
        if self.length <= 0.0 {
            return Err(CatenaryError::NonPositiveLength { length: self.length });
        }
        if self.mass < 0.0 {
            return Err(CatenaryError::NegativeMass { mass: self.mass });
        }
        Ok(())
    }

    /// The shape of this cable hanging between `a` and `b`.
    ///
    /// Errors: non-finite input, non-positive length, ends at the same
    /// horizontal position (a vertical cable: `VerticalEnds`), ends at
    /// least a cable length apart (`Taut`), or a cable so much longer than
    /// its span that the shape overflows double precision (`TooLong`:
    /// ℓ beyond about 10¹⁵⁴ m, or ℓ/span beyond about 10³⁰⁵).
    pub fn between(&self, a: &Vec3, b: &Vec3) -> Result<Shape, CatenaryError> {
        let mut shape = Shape::default();
        self.between_into(a, b, &mut shape)?;
        Ok(shape)
    }

    /// [`Catenary::between`] written into `out` (unchanged on an error), for
    /// a caller that keeps its shape in place: the replay writes each
    /// sample's straight into its frame rather than moving it there (three
    /// copies of its 232 bytes a sample).
    pub fn between_into(&self, a: &Vec3, b: &Vec3, out: &mut Shape) -> Result<(), CatenaryError> {
        self.validate()?;
        if !a.iter().all(|v| v.is_finite()) {
            return Err(CatenaryError::NonFinite { field: "end A" });
        }
        if !b.iter().all(|v| v.is_finite()) {
            return Err(CatenaryError::NonFinite { field: "end B" });
        }
        let l = self.length;
        let delta = b - a;
        let h = delta.z;
        let (d, chord) = span_and_chord(&delta);
        if chord >= l {
            return Err(CatenaryError::Taut { distance: chord, length: l });
        }
        if d <= 0.0 {
            return Err(CatenaryError::VerticalEnds);
        }
        // q = sqrt(ℓ² − h²) and q − d = (ℓ − c)(ℓ + c)/(q + d), both without cancellation.
        let q = ((l - h) * (l + h)).sqrt();
        let gap = (l - chord) * (l + chord) / (q + d);
        if !(q.is_finite() && gap.is_finite()) {
            return Err(CatenaryError::TooLong { length: l, span: d });
        }
        let lambda = lambda_of(d, q, gap);
        let xi = xi_from_lambda(lambda);
        let ca = 0.5 * d / xi;
        // ξ → ∞ (q/d overflows): too long; ξ → 0 (the gap underflows): taut.
        if lambda == f64::INFINITY || ca == 0.0 {
            return Err(CatenaryError::TooLong { length: l, span: d });
        }
        if !(ca.is_finite() && ca > 0.0) {
            return Err(CatenaryError::Taut { distance: chord, length: l });
        }
        // β = atanh(h/ℓ) = ½ ln((ℓ + h)/(ℓ − h)), accurate for steep cables.
        let beta = 0.5 * (2.0 * h / (l - h)).ln_1p();
        let u0 = 0.5 * d - ca * beta;
        let dir = Vec3::new(delta.x / d, delta.y / d, 0.0);
        let s0 = (0.5 * u0 / ca).sinh();
        let vertex = Vec3::new(a.x + u0 * dir.x, a.y + u0 * dir.y, a.z - 2.0 * ca * s0 * s0);
        let vertex_inside = (0.0..=d).contains(&u0);
        let lowest_point = if vertex_inside {
            vertex
        } else if u0 < 0.0 {
            *a
        } else {
            *b
        };
        let sag = a.z.max(b.z) - lowest_point.z;
        // The equation solved is q = 2a sinh ξ, so sinh ξ = q/(2a) and
        // cosh ξ = sqrt(1 + sinh² ξ) need no exp (beyond 1e8, cosh ξ = sinh ξ
        // to double precision, and the square would overflow from 1e154).
        let sinh_xi = 0.5 * q / ca;
        let cosh_xi = if sinh_xi < 1e8 { sinh_xi.mul_add(sinh_xi, 1.0).sqrt() } else { sinh_xi };
        // Vertical force per unit weight: −ℓ/2 ± (h/q) a cosh ξ (see module docs).
        let skew = h / q * ca * cosh_xi;
        let (va, vb) = (-0.5 * l + skew, -0.5 * l - skew);
        let w = self.weight_per_length();
        let force_a = w * Vec3::new(ca * dir.x, ca * dir.y, va);
        let force_b = w * Vec3::new(-ca * dir.x, -ca * dir.y, vb);
        // sinh(u0/a) = 2 sinh(u0/2a) cosh(u0/2a), from s0.
        let arc_a = -ca * 2.0 * s0 * s0.mul_add(s0, 1.0).sqrt();
        // The arcs span the cable: arc_b − arc_a = 2a sinh ξ cosh β = q ℓ/q = ℓ.
        // The difference is taken only where it keeps at least a quarter of
        // ℓ (no cancellation: a few ulps); nearer B the vertex's sinh.
        let arc_b = if arc_a >= -0.75 * l { l + arc_a } else { ca * ((d - u0) / ca).sinh() };
        let finite = |v: &Vec3| v.iter().all(|c| c.is_finite());
        if !(finite(&vertex) && finite(&force_a) && finite(&force_b) && arc_a.is_finite() && arc_b.is_finite()) {
            return Err(CatenaryError::TooLong { length: l, span: d });
        }
        // Field by field: a whole `Shape` built apart would be copied in.
        out.a = ca;
        (out.end_a, out.end_b, out.vertex, out.vertex_inside, out.lowest_point, out.sag) = (*a, *b, vertex, vertex_inside, lowest_point, sag);
        // The curve's length is the cable's (arc_b − arc_a, above).
        out.arc_length = l;
        (out.force_a, out.force_b, out.direction) = (force_a, force_b, dir);
        (out.span, out.vertex_offset, out.arc_a, out.arc_b) = (d, u0, arc_a, arc_b);
        Ok(())
    }
}

impl Shape {
    /// The point at signed arc length `sigma` from the vertex (metres; the
    /// cable covers `[arc_a, arc_b]`).
    #[inline]
    pub fn point_at_arc(&self, sigma: f64) -> Vec3 {
        let a = self.a;
        let r = sigma / a;
        let u = self.vertex_offset + a * r.asinh();
        // z − z_vertex = a (sqrt(1 + r²) − 1) = a r² / (sqrt(1 + r²) + 1).
        let dz = a * r * r / ((1.0 + r * r).sqrt() + 1.0);
        Vec3::new(self.end_a.x + u * self.direction.x, self.end_a.y + u * self.direction.y, self.vertex.z + dz)
    }

    /// Points along the curve from A to B, metres, for drawing: `n` of them
    /// (at least 2, or 3 when the vertex lies inside), with **the ends and
    /// the vertex among them, bit for bit** (`end_a` first, `end_b` last,
    /// `vertex` where it lies inside), so the drawn cable passes through the
    /// lowest point. Each side of the vertex gets points equally spaced in
    /// arc length, in number proportional to its length (at least one step
    /// each); without an inside vertex they are equally spaced from A to B.
    /// One allocation.
    pub fn sample(&self, n: usize) -> Vec<Vec3> {
        let mut out = Vec::with_capacity(n.max(3));
        self.sample_into(n, &mut out);
        out
    }

    /// Like [`Shape::sample`], appending to `out` (reuse a buffer each frame).
    pub fn sample_into(&self, n: usize, out: &mut Vec<Vec3>) {
        if !self.vertex_inside {
            let steps = n.max(2) - 1;
            out.reserve(steps + 1);
            out.push(self.end_a);
            self.push_between(self.arc_a, self.arc_b, steps, out);
            out.push(self.end_b);
            return;
        }
        let steps = n.max(3) - 1;
        out.reserve(steps + 1);
        // Steps on A's side: its share of the arc length, rounded, at least 1 and leaving 1 to B's.
        let share = steps as f64 * -self.arc_a / (self.arc_b - self.arc_a);
        let k_a = (share.round() as usize).clamp(1, steps - 1);
        out.push(self.end_a);
        self.push_between(self.arc_a, 0.0, k_a, out);
        out.push(self.vertex);
        self.push_between(0.0, self.arc_b, steps - k_a, out);
        out.push(self.end_b);
    }

    /// The `steps − 1` points strictly inside the arc `[from, to]` that cut it
    /// into `steps` equal parts.
    fn push_between(&self, from: f64, to: f64, steps: usize, out: &mut Vec<Vec3>) {
        let step = (to - from) / steps as f64;
        out.extend((1..steps).map(|i| self.point_at_arc(from + step * i as f64)));
    }

    /// Tension magnitude at A and at B, newtons (the norms of the end forces).
    pub fn tension(&self) -> (f64, f64) {
        (self.force_a.norm(), self.force_b.norm())
    }
}

/// The horizontal distance and the chord of `delta` = B − A, metres: roots
/// of sums of squares (accurate to about 1 ulp, as `hypot`), and `hypot`'s
/// (a libm call, 3 % of a replay's time) only where the squares would
/// overflow or underflow.
#[inline]
fn span_and_chord(delta: &Vec3) -> (f64, f64) {
    const SAFE: std::ops::Range<f64> = 1e-300..1e300;
    let d2 = delta.x * delta.x + delta.y * delta.y;
    let c2 = d2 + delta.z * delta.z;
    if SAFE.contains(&d2) && SAFE.contains(&c2) {
        (d2.sqrt(), c2.sqrt())
    } else {
        let d = delta.x.hypot(delta.y);
        (d, d.hypot(delta.z))
    }
}
