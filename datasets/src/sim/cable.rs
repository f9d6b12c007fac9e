//! The cable's force on the two quadrotors, from the quasi-static catenary
//! of their current true positions (exact with a hooked load), and a
//! taut-cable clamp.
//!
//! - Cable: `Catenary::between(x_A, x_B)` gives the forces the hanging cable
//!   exerts on each end (they sum to the cable's weight).
//! - Load (a mass on a sliding hook, whatever part of it the cable carries,
//!   see [`super::load`]): the exact loaded catenary
//!   `Catenary::between_loaded` (two arcs with one horizontal tension, the
//!   vertical one jumping by the load's weight at the hook) gives the end
//!   forces, the hook and the lowest point; they sum to the weight of cable
//!   and load exactly.
//! - Taut (ends at least ℓ(1 − margin) apart): the catenary is evaluated at
//!   the clamped distance ℓ(1 − margin) along the chord, and a stiff spring
//!   along the chord adds k (d − ℓ(1 − margin)). Counted by the simulator.
//! - Degenerate geometry the catenary cannot solve (ends on one vertical):
//!   each end carries half the cable's (and load's) weight, vertically;
//!   counted too. If only the loaded solve fails, the load hangs at the
//!   unloaded lowest point and is carried to the ends by two straight strands
//!   ([`payload_forces`]), the model before the loaded catenary existed.

use catenary::{Catenary, G, Hook, Load, LoadedShape, Shape, Vec3};

/// The forces of the cable (and payload) on A and B, and what the cable looks like.
#[derive(Debug, Clone, PartialEq)]
pub struct CableForces {
    /// Force on A and on B, newtons, world frame.
    pub on_a: Vec3,
    pub on_b: Vec3,
    /// The unloaded (possibly clamped) catenary, if it could be solved.
    pub shape: Option<Shape>,
    /// The loaded catenary, when a load hangs on the cable and it solved.
    pub loaded: Option<LoadedShape>,
    /// The cable's lowest point (with the load, if one hangs), metres.
    pub lowest_point: Vec3,
    /// Where the load hangs on the cable, metres (`None`: no load).
    pub hook: Option<Vec3>,
    /// The load's mass the cable carries, kg (0: none).
    pub carried_kg: f64,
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
    /// Forces with `carried_kg` (0 when none) of a load hanging on a
    /// sliding hook.
    pub fn forces(&self, a: &Vec3, b: &Vec3, carried_kg: f64) -> CableForces {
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
                loaded: None,
                hook: None,
                carried_kg: 0.0,
                taut,
                degenerate: false,
            },
            Err(_) => {
                let half = Vec3::new(0.0, 0.0, -0.5 * (self.cable.mass + carried_kg) * G);
                let low = if a.z < b.z { *a } else { *b };
                let hook = (carried_kg > 0.0).then_some(low);
                let (shape, loaded) = (None, None);
                return CableForces { on_a: half + spring, on_b: half - spring, shape, loaded, lowest_point: low, hook, carried_kg, taut, degenerate: true };
            }
        };
        if carried_kg > 0.0 {
            out.carried_kg = carried_kg;
            self.add_load(&mut out, a, &b_eval, spring, carried_kg);
        }
        out
    }

    /// Replace the unloaded forces in `out` by the loaded catenary's.
    fn add_load(&self, out: &mut CableForces, a: &Vec3, b: &Vec3, spring: Vec3, kg: f64) {
        match self.cable.between_loaded(a, b, &Load { mass: kg, hook: Hook::Sliding }) {
            Ok(loaded) => {
                out.on_a = loaded.force_a + spring;
                out.on_b = loaded.force_b - spring;
                out.lowest_point = loaded.lowest_point;
                out.hook = Some(loaded.hook);
                out.loaded = Some(loaded);
            }
            Err(_) => {
                let inside = out.shape.as_ref().is_some_and(|s| s.vertex_inside);
                let (fa, fb) = payload_forces(&out.lowest_point, a, b, kg * G, inside);
                out.on_a += fa;
                out.on_b += fb;
                out.hook = Some(out.lowest_point);
                out.degenerate = true;
            }
        }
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
