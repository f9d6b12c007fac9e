//! The load on the cable: how much of its weight the cable carries, and
//! when it is hooked, lifted and set down.
//!
//! A load hooked at a time ([`Pickup::AtTime`]) hangs with all its weight
//! from that time on. An object on a stand ([`Pickup::Stands`]) goes
//! through three phases:
//!
//! - **Waiting** on a stand, not on the cable. The cable catches the hook
//!   when its (unloaded) lowest point comes within the stand's radius of the
//!   hook horizontally, below it: the lowest point has come in under the
//!   hook.
//! - **Engaged**: the cable runs through the hook and the object rests on
//!   the stand. The contact is quasi-static and frictionless: the stand
//!   carries the object's weight minus the cable's vertical pull at the
//!   hook, `N = W − V`, and takes no weight once that would be negative.
//!   The cable carries the part `m' = V/g` for which the loaded catenary
//!   (sliding hook, `m'`) puts the hook at the stand's hook height: `m' = 0`
//!   while the unloaded lowest point is at or below the hook (the cable
//!   hangs slack in it), `m' = m` once the fully loaded hook is above it
//!   (the object is lifted: phase **Carried**). Between the two, `m'`
//!   solves `z_hook(m') = z_stand`, which is monotone (more load, lower
//!   hook), by the Illinois method. If the lowest point leaves the radius
//!   while the cable carries nothing, the cable has slid out of the hook:
//!   back to Waiting.
//! - **Carried**: all of the weight hangs on the cable, until the loaded
//!   hook comes down within a stand's radius to its hook height: Engaged on
//!   that stand (the object is being set down).
//!
//! The object has no dynamics of its own (it swings with the quasi-static
//! cable), as the cable has none.

use catenary::{Catenary, Hook, Load, Vec3};

use crate::{Payload, Pickup, Stand};

/// Where an object on stands is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// On stand `stand`, not on the cable.
    Waiting { stand: usize },
    /// On stand `stand`, the cable through its hook.
    Engaged { stand: usize },
    /// Hanging from the cable with all its weight.
    Carried,
}

/// A load and its phase; the simulator keeps one for the truth and, when
/// the controller models the load, one on the controller's measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadState {
    payload: Payload,
    phase: Phase,
    /// Whether the cable carried any of the weight at the last update.
    carrying: bool,
    /// First time the cable took any of the weight, seconds.
    pub hooked_at: Option<f64>,
    /// Last time the cable stopped carrying any of it, seconds.
    pub released_at: Option<f64>,
}

/// Most Illinois steps of the contact solve (it converges in about 10).
const CONTACT_STEPS: usize = 60;

impl LoadState {
    pub fn new(payload: Payload) -> LoadState {
        LoadState { payload, phase: Phase::Waiting { stand: 0 }, carrying: false, hooked_at: None, released_at: None }
    }

    pub fn payload(&self) -> &Payload {
        &self.payload
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Move to time `t` (seconds) with the ends at `a`, `b` (metres): take
    /// the phase transitions, and return the mass the cable carries, kg.
    pub fn update(&mut self, t: f64, cable: &Catenary, a: &Vec3, b: &Vec3) -> f64 {
        if let Pickup::Stands(stands) = self.payload.pickup {
            self.phase = next_phase(self.phase, &stands, self.payload.mass_kg, cable, a, b);
        }
        let carried = self.carried(t, cable, a, b);
        match (self.carrying, carried > 0.0) {
            (false, true) => {
                self.hooked_at.get_or_insert(t);
            }
            (true, false) => self.released_at = Some(t),
            _ => {}
        }
        self.carrying = carried > 0.0;
        carried
    }

    /// The mass the cable carries at `t` with the ends at `a`, `b`, in the
    /// current phase (no transition), kg.
    pub fn carried(&self, t: f64, cable: &Catenary, a: &Vec3, b: &Vec3) -> f64 {
        let m = self.payload.mass_kg;
        match (self.payload.pickup, self.phase) {
            (Pickup::AtTime { time_s }, _) => {
                if t >= time_s {
                    m
                } else {
                    0.0
                }
            }
            (Pickup::Stands(_), Phase::Waiting { .. }) => 0.0,
            (Pickup::Stands(_), Phase::Carried) => m,
            (Pickup::Stands(stands), Phase::Engaged { stand }) => contact(cable, a, b, &stands[stand], m),
        }
    }
}

fn sliding(mass: f64) -> Load {
    Load { mass, hook: Hook::Sliding }
}

/// The hook's height with `mass` hanging on it (`None`: no solution).
fn hook_z(cable: &Catenary, a: &Vec3, b: &Vec3, mass: f64) -> Option<f64> {
    cable.between_loaded(a, b, &sliding(mass)).ok().map(|s| s.hook.z)
}

/// The transitions of an object on stands.
fn next_phase(phase: Phase, stands: &[Stand; 2], m: f64, cable: &Catenary, a: &Vec3, b: &Vec3) -> Phase {
    let Ok(unloaded) = cable.between(a, b) else { return phase };
    let low = unloaded.lowest_point;
    let near = |p: &Vec3, st: &Stand| (p.xy() - st.hook.xy()).norm() < st.radius_m;
    match phase {
        Phase::Waiting { stand } => {
            let st = &stands[stand];
            if near(&low, st) && low.z < st.hook.z { Phase::Engaged { stand } } else { phase }
        }
        Phase::Engaged { stand } => {
            let st = &stands[stand];
            let carried = contact(cable, a, b, st, m);
            if carried >= m {
                Phase::Carried
            } else if carried == 0.0 && !near(&low, st) {
                Phase::Waiting { stand }
            } else {
                phase
            }
        }
        Phase::Carried => {
            let Ok(loaded) = cable.between_loaded(a, b, &sliding(m)) else { return phase };
            let hook = loaded.hook;
            match stands.iter().position(|st| near(&hook, st) && hook.z <= st.hook.z) {
                Some(stand) => Phase::Engaged { stand },
                None => phase,
            }
        }
    }
}

/// The part of `m` (kg) the cable carries while the object rests on `stand`
/// with the cable through its hook (module docs).
pub fn contact(cable: &Catenary, a: &Vec3, b: &Vec3, stand: &Stand, m: f64) -> f64 {
    let z_stand = stand.hook.z;
    let Ok(full) = cable.between_loaded(a, b, &sliding(m)) else { return m };
    if full.hook.z >= z_stand {
        return m;
    }
    let Ok(unloaded) = cable.between(a, b) else { return 0.0 };
    if unloaded.lowest_point.z <= z_stand {
        return 0.0;
    }
    // Illinois on f(m') = z_hook(m') − z_stand: f(0) > 0 > f(m).
    let (mut lo, mut f_lo) = (0.0, unloaded.lowest_point.z - z_stand);
    let (mut hi, mut f_hi) = (m, full.hook.z - z_stand);
    let (mut side, mut x) = (0, 0.5 * m);
    for _ in 0..CONTACT_STEPS {
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        let Some(z) = hook_z(cable, a, b, x) else { break };
        let f = z - z_stand;
        if f > 0.0 {
            (lo, f_lo) = (x, f);
            if side == 1 {
                f_hi *= 0.5;
            }
            side = 1;
        } else {
            (hi, f_hi) = (x, f);
            if side == -1 {
                f_lo *= 0.5;
            }
            side = -1;
        }
        if hi - lo <= 1e-12 * m || f.abs() <= 1e-12 {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stand() -> Stand {
        Stand { hook: Vec3::new(0.0, 0.0, 0.35), radius_m: 0.1 }
    }

    #[test]
    fn the_cable_takes_the_weight_gradually_as_it_rises() {
        let cable = Catenary { length: 2.0, mass: 0.0076 };
        let m = 0.03;
        let at = |z: f64| (Vec3::new(0.0, -0.3, z), Vec3::new(0.0, 0.3, z));
        let mut last = 0.0;
        let mut seen_partial = false;
        for k in 0..200 {
            let (a, b) = at(1.0 + k as f64 * 0.002);
            let c = contact(&cable, &a, &b, &stand(), m);
            assert!((0.0..=m).contains(&c) && c >= last - 1e-12, "{c} after {last}");
            if c > 0.0 && c < m {
                seen_partial = true;
                // The hook sits at the stand's height with that much on it.
                let z = hook_z(&cable, &a, &b, c).unwrap();
                assert!((z - 0.35).abs() < 1e-9, "{z}");
            }
            last = c;
        }
        assert!(seen_partial && last == m, "{last}");
    }
}
