//! What the simulator flies: [`Recording`] → [`FlightPlan::baseline`] (with
//! the [`Assumption`]s it made) → [`FlightPlan::with_changes`] (the
//! candidate, from [`Changes`]).

use std::str::FromStr;
use std::sync::Arc;

use catenary::{Catenary, CatenarySetpoint, EstimatorKind, Gains, Vec3};
use datasets::{BUILTIN_NAMES, CableKind, Payload, Pickup, Reference, Scenario, ScenarioError, SimConfig, SimError, Simulator, Start};
use record::Params;
use record::params::keys;
use serde::Serialize;

use crate::logged::{LoggedReference, Shifted};

/// What the replay measured of a recording's mocap (`None`: not measured).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasuredMocap {
    /// From the median spacing of A's stamps, Hz.
    pub rate_hz: Option<f64>,
    /// Position noise σ per axis, metres (both quadrotors).
    pub noise_m: Option<f64>,
    /// `noise_m` was measured from the pose streams (`replay::noise`), not given.
    pub noise_measured: bool,
    /// Share of the frames the rate predicts that never arrived.
    pub dropout_probability: Option<f64>,
}

/// The reference a recording tracked.
#[derive(Clone)]
pub enum RecordedReference {
    /// The setpoints the replay took from the log (flight time s, setpoint).
    Logged(Vec<(f64, CatenarySetpoint)>),
    /// A trajectory of flight time (`--reference NAME|FILE.csv`).
    Trajectory(Arc<dyn Reference>),
}

/// What a log says about its flight (see the module docs).
#[derive(Clone)]
pub struct Recording {
    pub meta: Params,
    /// The cable and gains resolved for the flight (metadata < file < flags).
    pub cable: Catenary,
    pub gains: Gains,
    pub estimator: EstimatorKind,
    /// The controller's velocity low-pass, Hz.
    pub velocity_filter_hz: f64,
    pub reference: RecordedReference,
    pub mocap: MeasuredMocap,
    /// The first sample: its flight time (s) and the quadrotors' state.
    pub first: Option<(f64, Start)>,
    /// Flight time of the last sample, s.
    pub last_t_s: f64,
    /// The replay's reference time origin, ns.
    pub t0_ns: i64,
}

/// A value the flight was flown with that the log did not hold (the
/// plan's, and the caller's: a cable mass no layer gave …).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assumption {
    /// `mocap noise`, `mocap latency` …
    pub what: String,
    /// The value with its unit, and where it came from.
    pub value: String,
}

/// Defaults stated for recordings that do not hold a value.
pub const DEFAULT_MOCAP_NOISE_M: f64 = 0.0005;
pub const DEFAULT_MOCAP_LATENCY_S: f64 = 0.008;
pub const DEFAULT_MOCAP_HZ: f64 = 120.0;

/// What the simulator flies: the scenario, its configuration (the seed is
/// set per flight), where it starts and for how long.
#[derive(Clone)]
pub struct FlightPlan {
    pub scenario: Scenario,
    pub config: SimConfig,
    /// `None`: on the reference at t = 0 (the scenario's own start).
    pub start: Option<Start>,
    /// Simulated seconds.
    pub duration_s: f64,
}

impl std::fmt::Debug for FlightPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FlightPlan")
            .field("scenario", &self.scenario)
            .field("config", &self.config)
            .field("start", &self.start)
            .field("duration_s", &self.duration_s)
            .finish()
    }
}

/// A metadata number, if present and finite.
fn number(meta: &Params, key: &str) -> Option<f64> {
    meta.value(key).and_then(|v| v.trim().parse::<f64>().ok()).filter(|v| v.is_finite())
}

impl FlightPlan {
    /// The recording flown again as it was (see the module docs), with what
    /// had to be assumed.
    pub fn baseline(rec: &Recording) -> Result<(FlightPlan, Vec<Assumption>), ScenarioError> {
        let meta = &rec.meta;
        let simulated = meta.source() == Some("simulation");
        let (epoch, duration) = (meta.value(keys::EPOCH_NS).and_then(|v| v.parse::<i64>().ok()), number(meta, keys::DURATION_S));
        let mut assumed = Vec::new();
        let mut plan = match (simulated, epoch, duration) {
            (true, Some(epoch_ns), Some(duration_s)) => Self::recreated(rec, epoch_ns, duration_s)?,
            _ => Self::from_recording(rec, &mut assumed)?,
        };
        plan.scenario.cable = rec.cable;
        if let Some(kind) = meta.value(keys::CABLE_KIND).and_then(|k| k.parse::<CableKind>().ok()) {
            plan.scenario.cable_kind = kind;
        }
        plan.scenario.quad_mass_kg = rec.gains.quad_mass;
        plan.config = Self::config(rec, plan.config.epoch_ns, &mut assumed);
        Ok((plan, assumed))
    }

    /// A simulated log's own scenario on its own time base.
    fn recreated(rec: &Recording, epoch_ns: i64, duration_s: f64) -> Result<FlightPlan, ScenarioError> {
        let meta = &rec.meta;
        let name = meta.scenario.as_deref().unwrap_or("");
        let mut scenario = match &rec.reference {
            RecordedReference::Logged(_) if BUILTIN_NAMES.contains(&name) => Scenario::builtin(name)?,
            RecordedReference::Logged(knots) => Scenario::from_reference(Arc::new(LoggedReference::new(name, knots.iter().copied())?), duration_s),
            RecordedReference::Trajectory(r) => Scenario::from_reference(r.clone(), duration_s),
        };
        match (number(meta, keys::LOAD_MASS), scenario.payload.as_mut()) {
            (Some(kg), Some(p)) => {
                p.mass_kg = kg;
                p.known_to_controller = meta.value(keys::LOAD_KNOWN_TO_CONTROLLER) == Some("true");
            }
            (None, Some(_)) => scenario.payload = None,
            (Some(kg), None) => scenario.payload = Some(logged_payload(meta, kg)),
            (None, None) => {}
        }
        let config = SimConfig { epoch_ns, ..SimConfig::default() };
        Ok(FlightPlan { scenario, config, start: None, duration_s })
    }

    /// Any other log: its reference from its first sample on, from its first state.
    fn from_recording(rec: &Recording, assumed: &mut Vec<Assumption>) -> Result<FlightPlan, ScenarioError> {
        let (t1, start) = match rec.first {
            Some((t, s)) => (t, Some(s)),
            None => (0.0, None),
        };
        let inner: Arc<dyn Reference> = match &rec.reference {
            RecordedReference::Logged(knots) => {
                assumed.push(Assumption { what: "reference".into(), value: format!("the {} logged setpoints, interpolated", knots.len()) });
                Arc::new(LoggedReference::new("log", knots.iter().copied())?)
            }
            RecordedReference::Trajectory(r) => r.clone(),
        };
        let reference: Arc<dyn Reference> = if t1 == 0.0 { inner } else { Arc::new(Shifted { inner, by_s: t1 }) };
        let latency = number(&rec.meta, keys::MOCAP_LATENCY_S).unwrap_or(DEFAULT_MOCAP_LATENCY_S);
        let span = (rec.last_t_s - t1).max(0.0);
        let mut scenario = Scenario::from_reference(reference, span);
        // Up to the last sample's arrival, and one physics step more.
        scenario.duration_s = span + latency + 2.0 / SimConfig::default().physics_hz;
        if let Some(kg) = number(&rec.meta, keys::LOAD_MASS) {
            scenario.payload = Some(logged_payload(&rec.meta, kg));
        }
        let epoch_ns = rec.t0_ns + (t1 * 1e9).round() as i64;
        if start.is_some() {
            assumed.push(Assumption { what: "start".into(), value: format!("the first sample's positions and velocities (t = {t1:.3} s)") });
        }
        Ok(FlightPlan { duration_s: scenario.duration_s, scenario, config: SimConfig { epoch_ns, ..SimConfig::default() }, start })
    }

    /// The simulator's configuration: the log's values, else measured, else defaults.
    fn config(rec: &Recording, epoch_ns: i64, assumed: &mut Vec<Assumption>) -> SimConfig {
        let meta = &rec.meta;
        let d = SimConfig::default();
        let m = &rec.mocap;
        let mut pick = |key: &str, what: &'static str, measured: Option<(f64, &str)>, default: f64, unit: (&str, f64)| match number(meta, key) {
            Some(v) => v,
            None => {
                let (v, how) = measured.unwrap_or((default, "default"));
                let shown = (v * unit.1 * 1e9).round() / 1e9;
                assumed.push(Assumption { what: what.into(), value: format!("{shown} {} ({how}; no `{key}` in the log)", unit.0) });
                v
            }
        };
        let measured = |v: Option<f64>| v.map(|v| (v, "measured"));
        let noise = m.noise_m.map(|v| (v, if m.noise_measured { "measured" } else { "given" }));
        let mocap_hz = pick(keys::MOCAP_HZ, "mocap rate", measured(m.rate_hz), DEFAULT_MOCAP_HZ, ("Hz", 1.0));
        let mocap_noise_m = pick(keys::MOCAP_NOISE_M, "mocap noise", noise, DEFAULT_MOCAP_NOISE_M, ("mm per axis", 1e3));
        let mocap_latency_s = pick(keys::MOCAP_LATENCY_S, "mocap latency", None, DEFAULT_MOCAP_LATENCY_S, ("ms", 1e3));
        let dropout_probability = pick(keys::DROPOUT_PROBABILITY, "mocap dropouts", measured(m.dropout_probability), 0.0, ("%", 1e2));
        let physics_hz = number(meta, keys::PHYSICS_HZ).unwrap_or(d.physics_hz.max(mocap_hz));
        let seed = meta.value(keys::SEED).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
        SimConfig {
            seed,
            physics_hz,
            mocap_hz,
            mocap_noise_m,
            mocap_latency_s,
            dropout_probability: dropout_probability.clamp(0.0, 0.5),
            velocity_filter_hz: rec.velocity_filter_hz,
            gains: rec.gains,
            estimator: rec.estimator,
            epoch_ns,
            ..d
        }
    }

    /// A simulator for this plan with mocap seed `seed`.
    pub fn simulator(&self, seed: u64) -> Result<Simulator, SimError> {
        let config = SimConfig { seed, ..self.config.clone() };
        match self.start {
            Some(start) => Simulator::starting_at(self.scenario.clone(), config, start),
            None => Simulator::new(self.scenario.clone(), config),
        }
    }

    /// What this plan flies, one line each: gains, cable, load, mocap.
    pub fn describe(&self) -> Vec<String> {
        let g = &self.config.gains;
        // Rounded to 1e-9 of the unit: 0.825, not 0.8250000000000001.
        let n = |x: f64| (x * 1e9).round() / 1e9;
        let v = |v: Vec3| if v.x == v.y && v.y == v.z { format!("{}", n(v.x)) } else { format!("[{}, {}, {}]", n(v.x), n(v.y), n(v.z)) };
        let (s, c) = (&self.scenario, &self.config);
        let load = match s.payload {
            None => "no load".to_string(),
            Some(p) => format!("load {} kg{}", p.mass_kg, if p.known_to_controller { ", known to the controller" } else { ", unknown to the controller" }),
        };
        vec![
            format!(
                "K_p {} N/m, K_v {} N·s/m, max thrust {} N, max tilt {}°, tension compensation {}",
                v(g.kp),
                v(g.kv),
                n(g.max_thrust),
                n(g.max_tilt.to_degrees()),
                if g.tension_compensation { "on" } else { "off" }
            ),
            format!("cable {} m, {} kg ({:.5} kg/m); quadrotors {} kg; {load}", s.cable.length, s.cable.mass, s.cable.mass / s.cable.length, s.quad_mass_kg),
            format!(
                "mocap {} Hz, noise {} mm, latency {} ms, dropouts {} %; {:.2} s from {}",
                n(c.mocap_hz),
                n(c.mocap_noise_m * 1e3),
                n(c.mocap_latency_s * 1e3),
                n(c.dropout_probability * 1e2),
                self.duration_s,
                if self.start.is_some() { "the first sample's state" } else { "the reference" }
            ),
        ]
    }

    /// The flight's epoch, ns: header stamps are `epoch + t`.
    pub fn epoch_ns(&self) -> i64 {
        self.config.epoch_ns
    }

    /// This plan with `changes` (the candidate).
    pub fn with_changes(&self, changes: &Changes) -> Result<FlightPlan, ScenarioError> {
        let mut plan = self.clone();
        if let Some(gains) = changes.gains {
            plan.config.gains = gains;
        }
        if let Some(cable) = changes.cable {
            plan.scenario.cable = cable.catenary(plan.scenario.cable.length)?;
            if let CableChange::Kind(kind) = cable {
                plan.scenario.cable_kind = kind;
            }
        }
        if let Some(kg) = changes.load_kg {
            plan.scenario = match plan.scenario.payload {
                Some(_) => plan.scenario.with_load_mass(kg)?,
                None => {
                    check_load(kg)?;
                    let payload = Payload { mass_kg: kg, pickup: Pickup::AtTime { time_s: 0.0 }, known_to_controller: false };
                    Scenario { payload: Some(payload), ..plan.scenario }
                }
            };
        }
        Ok(plan)
    }
}

fn check_load(kg: f64) -> Result<(), ScenarioError> {
    if kg.is_finite() && kg >= 0.0 { Ok(()) } else { Err(ScenarioError::BadParameter { field: "load", reason: format!("{kg} kg is not a non-negative mass") }) }
}

/// A load the metadata names, hooked at its `hook_time` (else from the start).
fn logged_payload(meta: &Params, kg: f64) -> Payload {
    let time_s = number(meta, keys::HOOK_TIME).unwrap_or(0.0);
    let known = meta.value(keys::LOAD_KNOWN_TO_CONTROLLER) == Some("true");
    Payload { mass_kg: kg, pickup: Pickup::AtTime { time_s }, known_to_controller: known }
}

/// What the candidate changes (`--gains`, `--cable`, `--load`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Changes {
    pub gains: Option<Gains>,
    pub cable: Option<CableChange>,
    /// A load on the cable, kg: the log's own one re-weighed, or (without
    /// one) hung on a sliding hook from the start, unknown to the controller.
    pub load_kg: Option<f64>,
}

impl Changes {
    /// Whether anything changes at all.
    pub fn is_empty(&self) -> bool {
        self.gains.is_none() && self.cable.is_none() && self.load_kg.is_none()
    }
}

/// Another cable: one of the paper's (its mass per metre), or a mass per metre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CableChange {
    Kind(CableKind),
    /// kg/m.
    PerMetre(f64),
}

impl CableChange {
    /// Mass per metre, kg/m (the paper's cables are 2 m long).
    pub fn kg_per_m(self) -> f64 {
        match self {
            CableChange::Kind(k) => k.mass_kg() / datasets::scenario::CABLE_LENGTH_M,
            CableChange::PerMetre(v) => v,
        }
    }

    /// The cable of `length_m` metres with this mass per metre.
    pub fn catenary(self, length_m: f64) -> Result<Catenary, ScenarioError> {
        let c = Catenary { length: length_m, mass: self.kg_per_m() * length_m };
        c.validate().map_err(|e| ScenarioError::BadParameter { field: "cable", reason: e.to_string() })?;
        Ok(c)
    }
}

impl FromStr for CableChange {
    type Err = ScenarioError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if let Ok(kind) = s.parse::<CableKind>() {
            return Ok(CableChange::Kind(kind));
        }
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => Ok(CableChange::PerMetre(v)),
            Ok(v) => Err(ScenarioError::BadParameter { field: "cable", reason: format!("{v} kg/m is not a non-negative mass per metre") }),
            Err(_) => Err(ScenarioError::UnknownCable {
                name: s.to_string(),
                valid: format!("{}, or a mass per metre in kg/m", CableKind::ALL.map(CableKind::name).join(", ")),
            }),
        }
    }
}

/// The start of a recording from its first sample's positions and a
/// velocity from the positions `dt_s` seconds later, m and m/s.
pub fn start_from(first: [Vec3; 2], later: [Vec3; 2], dt_s: f64) -> Start {
    let velocity = if dt_s > 0.0 { [0, 1].map(|i| (later[i] - first[i]) / dt_s) } else { [Vec3::zeros(); 2] };
    Start { position: first, velocity }
}
