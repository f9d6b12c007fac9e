//! Reference trajectories of the catenary and the scenarios built on them.
//!
//! A [`Reference`] gives the desired lowest point x_C, yaw ψ and half-span s
//! (with first and second time derivatives) at a flight time t, in seconds
//! from the flight's t0. The paper's experiments are built in ([`builtin`]):
//! `flower` (Exp. 1.1), `line` (Exp. 2), `umbrella` (Exp. 3) and
//! `transport` (Exp. 4), plus a static `hover`; any other trajectory comes
//! from a CSV file ([`CsvReference`]). A [`Scenario`] adds the physical
//! parameters of the flight: the cable, the quadrotor mass and the optional
//! load ([`Payload`]).

mod analytic;
mod csv_ref;
mod minsnap;
mod transport;

use std::str::FromStr;
use std::sync::Arc;

use catenary::Catenary;

use crate::ScenarioError;

pub use analytic::{Flower, Hover, Line};
pub use csv_ref::CsvReference;
pub use minsnap::{MinSnap, Umbrella};
pub use transport::{Stand, Transport};

/// The trait lives in `catenary` (trajectory maths, no I/O), so that the
/// replay needs no simulator; re-exported here beside its implementations.
pub use catenary::Reference;

/// The names [`builtin`] accepts.
pub const BUILTIN_NAMES: [&str; 5] = ["flower", "line", "umbrella", "transport", "hover"];

/// One of the built-in reference trajectories, by name.
pub fn builtin(name: &str) -> Result<Box<dyn Reference>, ScenarioError> {
    match name {
        "flower" => Ok(Box::new(Flower::paper())),
        "line" => Ok(Box::new(Line::paper())),
        "umbrella" => Ok(Box::new(Umbrella::paper()?)),
        "transport" => Ok(Box::new(Transport::paper()?)),
        "hover" => Ok(Box::new(Hover::default())),
        _ => Err(ScenarioError::UnknownScenario { name: name.to_string(), valid: BUILTIN_NAMES.join(", ") }),
    }
}

/// Cable length of every experiment in the paper, metres.
pub const CABLE_LENGTH_M: f64 = 2.0;
/// Quadrotor mass of the paper (131.99 g, rounded as in its simulation), kg.
pub const QUAD_MASS_KG: f64 = 0.132;

/// The cables of the paper (2 m each): the simulation's cable (Exp. 1.1)
/// and the three of Exp. 1.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CableKind {
    /// 7.6 g, the cable of the flower simulation (Exp. 1.1).
    #[default]
    Flower,
    /// Rope, 6.23 g.
    Rope,
    /// Steel cable, 14.17 g.
    Steel,
    /// Plastic chain, 56.39 g.
    Chain,
}

impl CableKind {
    /// Every kind, in the order of the paper.
    pub const ALL: [CableKind; 4] = [CableKind::Flower, CableKind::Rope, CableKind::Steel, CableKind::Chain];

    /// The cable's mass, kg.
    pub fn mass_kg(self) -> f64 {
        match self {
            CableKind::Flower => 0.0076,
            CableKind::Rope => 0.00623,
            CableKind::Steel => 0.01417,
            CableKind::Chain => 0.05639,
        }
    }

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CableKind::Flower => "flower",
            CableKind::Rope => "rope",
            CableKind::Steel => "steel",
            CableKind::Chain => "chain",
        }
    }

    /// The 2 m cable of this kind.
    pub fn catenary(self) -> Catenary {
        Catenary { length: CABLE_LENGTH_M, mass: self.mass_kg() }
    }
}

impl FromStr for CableKind {
    type Err = ScenarioError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        CableKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ScenarioError::UnknownCable { name: s.to_string(), valid: CableKind::ALL.map(CableKind::name).join(", ") })
    }
}

/// How a load comes onto the cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pickup {
    /// Hooked at `time_s` (seconds from t0), all of its weight on the cable
    /// at once (Exp. 3's umbrella handle).
    AtTime { time_s: f64 },
    /// Resting on `stands[0]` until the cable lifts it (Exp. 4); it can be
    /// set down on either stand (see `sim::load` for the contact model).
    Stands([Stand; 2]),
}

/// A point load on a sliding hook on the cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// kg.
    pub mass_kg: f64,
    pub pickup: Pickup,
    /// The controller models the load (its estimate and mapping use the
    /// loaded catenary with the known mass, Exp. 4 with compensation);
    /// otherwise the load is unknown to it (Exp. 3).
    pub known_to_controller: bool,
}

/// A flight to simulate: the reference and the physical parameters.
#[derive(Clone)]
pub struct Scenario {
    /// Scenario name (recorded in the log's metadata).
    pub name: String,
    pub reference: Arc<dyn Reference>,
    pub cable_kind: CableKind,
    /// Cable length (m) and mass (kg).
    pub cable: Catenary,
    /// Mass of each quadrotor, kg.
    pub quad_mass_kg: f64,
    pub payload: Option<Payload>,
    /// Default flight duration, seconds.
    pub duration_s: f64,
    /// Offset of both quadrotors' start positions from the mapped desired
    /// positions at t = 0, metres (zero: start on the trajectory).
    pub start_offset: catenary::Vec3,
}

impl std::fmt::Debug for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scenario")
            .field("name", &self.name)
            .field("reference", &self.reference.name())
            .field("cable_kind", &self.cable_kind)
            .field("cable", &self.cable)
            .field("quad_mass_kg", &self.quad_mass_kg)
            .field("payload", &self.payload)
            .field("duration_s", &self.duration_s)
            .field("start_offset", &self.start_offset)
            .finish()
    }
}

/// Mass of the umbrella's pull felt at the lowest point in Exp. 3, kg (an
/// assumption: the paper gives no figure; 30 g is a quarter of one
/// quadrotor's payload).
pub const UMBRELLA_LOAD_KG: f64 = 0.030;

/// Mass of Exp. 4's object, kg (an assumption: the paper gives none). 30 g is
/// 15 g per quadrotor, a Crazyflie 2.1's rated payload; the paper's 132 g
/// quadrotors (3.93 N of thrust each) could hold up 0.53 kg besides the cable.
pub const TRANSPORT_LOAD_KG: f64 = 0.030;

impl Scenario {
    /// A built-in scenario with the paper's parameters: `flower` (63 s, one
    /// turn of ψ), `line` (20 s), `umbrella` (49.7 s: the load hooked at the
    /// hook waypoint at 35 s, the last waypoint at 44.7 s, then 5 s at rest),
    /// `transport` (47 s, the object known to the controller) or `hover` (10 s).
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        let reference: Arc<dyn Reference> = Arc::from(builtin(name)?);
        let (duration_s, payload) = match name {
            "flower" => (63.0, None),
            "line" => (20.0, None),
            "umbrella" => {
                let u = Umbrella::paper()?;
                let pickup = Pickup::AtTime { time_s: u.hook_time() };
                (u.end_time() + 5.0, Some(Payload { mass_kg: UMBRELLA_LOAD_KG, pickup, known_to_controller: false }))
            }
            "transport" => {
                let pickup = Pickup::Stands(Transport::STANDS);
                (Transport::paper()?.end_time(), Some(Payload { mass_kg: TRANSPORT_LOAD_KG, pickup, known_to_controller: true }))
            }
            _ => (10.0, None),
        };
        let mut scenario = Scenario::from_reference(reference, duration_s);
        scenario.name = name.to_string();
        scenario.duration_s = duration_s;
        scenario.payload = payload;
        Ok(scenario)
    }

    /// The same scenario with a load of `mass_kg` instead of its own (an
    /// error if it has none, or the mass is negative or not finite).
    pub fn with_load_mass(mut self, mass_kg: f64) -> Result<Scenario, ScenarioError> {
        let Some(payload) = self.payload.as_mut() else {
            return Err(ScenarioError::BadParameter { field: "load", reason: format!("scenario `{}` has no load (umbrella and transport have)", self.name) });
        };
        if !(mass_kg.is_finite() && mass_kg >= 0.0) {
            return Err(ScenarioError::BadParameter { field: "load", reason: format!("{mass_kg} kg is not a non-negative mass") });
        }
        payload.mass_kg = mass_kg;
        Ok(self)
    }

    /// A scenario flying `reference` with the flower cable and the paper's
    /// quadrotors; the duration defaults to the reference's own, else `fallback_s`.
    pub fn from_reference(reference: Arc<dyn Reference>, fallback_s: f64) -> Scenario {
        let kind = CableKind::default();
        Scenario {
            name: reference.name().to_string(),
            duration_s: reference.duration().unwrap_or(fallback_s),
            reference,
            cable_kind: kind,
            cable: kind.catenary(),
            quad_mass_kg: QUAD_MASS_KG,
            payload: None,
            start_offset: catenary::Vec3::zeros(),
        }
    }

    /// The same scenario with another cable of the paper.
    pub fn with_cable(mut self, kind: CableKind) -> Scenario {
        self.cable_kind = kind;
        self.cable = kind.catenary();
        self
    }
}
