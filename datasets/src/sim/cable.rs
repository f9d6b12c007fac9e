//! The cable's force on the two quadrotors, from the quasi-static general
//! catenary of their current true positions, plus the hooked payload and a
//! taut-cable clamp.
//!
//! - Cable: `Catenary::between(x_A, x_B)` gives the forces the hanging cable
//!   exerts on each end (they sum to the cable's weight).
//! - Payload (weight W, hooked at the cable's lowest point P): modelled as a
//!   point load carried to the ends by two straight, massless strands P→A
//!   and P→B, superposed on the unloaded catenary (the shape itself is not
//!   re-solved). Horizontal balance at P makes both strands pull with the
//!   same horizontal tension H, vertical balance gives H (v_A/h_A + v_B/h_B) = W,
//!   with h the horizontal and v the vertical distance from P to each end, so
//!   the force on A is `W d_A h_B / (v_A h_B + v_B h_A)`, d_A = P − x_A (and
//!   symmetrically on B). The ends share W by the lever rule, the forces sum
//!   to (0, 0, −W) exactly. If the lowest point is an end (vertex outside the
//!   cable), that end carries all of W.
//! - Taut (ends at least ℓ(1 − margin) apart): the catenary is evaluated at
//!   the clamped distance ℓ(1 − margin) along the chord, and a stiff spring
//!   along the chord adds k (d − ℓ(1 − margin)). Counted by the simulator.
//! - Degenerate geometry the catenary cannot solve (ends on one vertical):
//!   each end carries half the cable's weight, vertically; counted too.

use catenary::{Catenary, Shape, Vec3, G};

/// The forces of the cable (and payload) on A and B, and what the cable looks like.
#[derive(Debug, Clone, PartialEq)]
pub struct CableForces {
    /// Force on A and on B, newtons, world frame.
    pub on_a: Vec3,
    pub on_b: Vec3,
    /// The (unloaded, possibly clamped) catenary, if it could be solved.
    pub shape: Option<Shape>,
    /// The cable's lowest point (payload hook point), metres.
    pub lowest_point: Vec3,
    /// The ends were at least ℓ(1 − margin) apart.
    pub taut: bool,
    /// The catenary could not be solved and the fallback model was used.
    pub degenerate: bool,
}

/// Parameters of the cable model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableModel {
    pub cable: Catenary,
    /// Taut threshold as a fraction of ℓ.
    pub taut_margin: f64,
    /// Spring stiffness along the chord when taut, N/m.
    pub taut_stiffness: f64,
}

impl CableModel {
    /// Forces with a payload of `payload_kg` (0 when not hooked) at the lowest point.
    pub fn forces(&self, a: &Vec3, b: &Vec3, payload_kg: f64) -> CableForces {
        let chord = b - a;
        let d = chord.norm();
        let d_taut = self.cable.length * (1.0 - self.taut_margin);
        let taut = d >= d_taut;
        let (b_eval, spring) = if taut {
            let u = chord / d;
            (a + u * d_taut, u * (self.taut_stiffness * (d - d_taut)))
        } else {
            (*b, Vec3::zeros())
        };
        let mut out = match self.cable.between(a, &b_eval) {
            Ok(shape) => CableForces {
                on_a: shape.force_a + spring,
                on_b: shape.force_b - spring,
                lowest_point: shape.lowest_point,
                shape: Some(shape),
                taut,
                degenerate: false,
            },
            Err(_) => {
                let half = Vec3::new(0.0, 0.0, -0.5 * self.cable.mass * G);
                let low = if a.z < b.z { *a } else { *b };
                CableForces { on_a: half + spring, on_b: half - spring, shape: None, lowest_point: low, taut, degenerate: true }
            }
        };
        if payload_kg > 0.0 {
            let inside = out.shape.as_ref().is_some_and(|s| s.vertex_inside);
            let (fa, fb) = payload_forces(&out.lowest_point, a, b, payload_kg * G, inside);
            out.on_a += fa;
            out.on_b += fb;
        }
        out
    }
}

/// The point load `weight` (N) at `p` carried to `a` and `b` by straight strands.
pub fn payload_forces(p: &Vec3, a: &Vec3, b: &Vec3, weight: f64, vertex_inside: bool) -> (Vec3, Vec3) {
    let down = Vec3::new(0.0, 0.0, -weight);
    if !vertex_inside {
        return if a.z <= b.z { (down, Vec3::zeros()) } else { (Vec3::zeros(), down) };
    }
    let (da, db) = (p - a, p - b);
    let (ha, hb) = (da.xy().norm(), db.xy().norm());
    let (va, vb) = ((-da.z).max(0.0), (-db.z).max(0.0));
    let den = va * hb + vb * ha;
    if den.is_nan() || den <= 1e-12 {
        return (0.5 * down, 0.5 * down);
    }
    (da * (weight * hb / den), db * (weight * ha / den))
}
