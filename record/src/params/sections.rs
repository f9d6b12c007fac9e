//! The typed sections of the flight metadata, each read from and written to
//! the `catbench` record in one place: what a replay reads back
//! ([`ReplaySettings`]), the logged load ([`LoggedLoad`]), and where the
//! flight came from ([`Simulation`], [`LiveRecording`], [`Imported`]).
//! Every key is a constant of [`keys`], and `docs/FORMAT.md` names each
//! one (a test checks). A malformed value is a [`MetadataError`] naming its
//! key, never a silent default.

use catenary::{EstimatorKind, Hook};

use super::Params;

/// Every key of the `catbench` record.
pub mod keys {
    pub const CABLE_LENGTH: &str = "cable_length";
    pub const CABLE_MASS: &str = "cable_mass";
    pub const QUAD_MASS: &str = "quad_mass";
    pub const MAX_THRUST: &str = "max_thrust";
    pub const MAX_TILT: &str = "max_tilt";
    pub const TENSION_COMPENSATION: &str = "tension_compensation";
    pub const SCENARIO: &str = "scenario";
    pub const CATBENCH_VERSION: &str = "catbench_version";
    /// The gain vectors; each key is `{name}_{x,y,z}`.
    pub const GAIN_VECTORS: [&str; 5] = ["kp", "kv", "kr", "komega", "inertia"];
    pub const AXES: [&str; 3] = ["x", "y", "z"];

    pub const ESTIMATOR: &str = "estimator";
    pub const VELOCITY_FILTER_HZ: &str = "velocity_filter_hz";
    pub const EPOCH_NS: &str = "epoch_ns";
    pub const MAX_GAP_S: &str = "max_gap_s";
    pub const MOCAP_SIGMA_M: &str = "mocap_sigma_m";
    pub const CABLE_LENGTH_SIGMA_M: &str = "cable_length_sigma_m";

    pub const LOAD_MASS: &str = "load_mass";
    pub const LOAD_HOOK: &str = "load_hook";
    pub const LOAD_KNOWN_TO_CONTROLLER: &str = "load_known_to_controller";
    pub const HOOK_TIME: &str = "hook_time";
    pub const RELEASE_TIME: &str = "release_time";

    pub const SOURCE: &str = "source";
    pub const CABLE_KIND: &str = "cable_kind";
    pub const SEED: &str = "seed";
    pub const PHYSICS_HZ: &str = "physics_hz";
    pub const MOCAP_HZ: &str = "mocap_hz";
    pub const MOCAP_NOISE_M: &str = "mocap_noise_m";
    pub const MOCAP_LATENCY_S: &str = "mocap_latency_s";
    pub const DROPOUT_PROBABILITY: &str = "dropout_probability";
    pub const DURATION_S: &str = "duration_s";

    pub const REFERENCE: &str = "reference";
    pub const ROS_DOMAIN_ID: &str = "ros_domain_id";
    pub const POSE_A_TOPIC: &str = "pose_a_topic";
    pub const POSE_B_TOPIC: &str = "pose_b_topic";
    pub const BODY_A: &str = "body_a";
    pub const BODY_B: &str = "body_b";
    pub const SETPOINT_A_TOPIC: &str = "setpoint_a_topic";
    pub const SETPOINT_B_TOPIC: &str = "setpoint_b_topic";

    pub const IMPORTED_FROM: &str = "imported_from";

    /// Every key but the gain vectors' (see [`GAIN_VECTORS`]).
    pub const ALL: &[&str] = &[
        CABLE_LENGTH,
        CABLE_MASS,
        QUAD_MASS,
        MAX_THRUST,
        MAX_TILT,
        TENSION_COMPENSATION,
        SCENARIO,
        CATBENCH_VERSION,
        ESTIMATOR,
        VELOCITY_FILTER_HZ,
        EPOCH_NS,
        MAX_GAP_S,
        MOCAP_SIGMA_M,
        CABLE_LENGTH_SIGMA_M,
        LOAD_MASS,
        LOAD_HOOK,
        LOAD_KNOWN_TO_CONTROLLER,
        HOOK_TIME,
        RELEASE_TIME,
        SOURCE,
        CABLE_KIND,
        SEED,
        PHYSICS_HZ,
        MOCAP_HZ,
        MOCAP_NOISE_M,
        MOCAP_LATENCY_S,
        DROPOUT_PROBABILITY,
        DURATION_S,
        REFERENCE,
        ROS_DOMAIN_ID,
        POSE_A_TOPIC,
        POSE_B_TOPIC,
        BODY_A,
        BODY_B,
        SETPOINT_A_TOPIC,
        SETPOINT_B_TOPIC,
        IMPORTED_FROM,
    ];
}

use keys::*;

/// A value of the `catbench` record that does not read as its key's type.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("metadata `{key}`: {value:?} is not {expected}")]
pub struct MetadataError {
    pub key: &'static str,
    pub value: String,
    pub expected: &'static str,
}

/// What each kind of number may be.
#[derive(Clone, Copy)]
enum Range {
    Finite,
    NonNegative,
    Positive,
}

impl Params {
    /// The value of `key` as written, if present.
    pub fn value(&self, key: &str) -> Option<&str> {
        self.extra.get(key).map(String::as_str)
    }

    fn put(&mut self, key: &'static str, value: impl ToString) {
        self.extra.insert(key.to_string(), value.to_string());
    }

    fn put_some(&mut self, key: &'static str, value: Option<impl ToString>) {
        if let Some(v) = value {
            self.put(key, v);
        }
    }

    fn number(&self, key: &'static str, range: Range) -> Result<Option<f64>, MetadataError> {
        let Some(v) = self.value(key) else { return Ok(None) };
        let (ok, expected) = match (v.trim().parse::<f64>(), range) {
            (Ok(x), Range::Finite) => (x.is_finite().then_some(x), "a number"),
            (Ok(x), Range::NonNegative) => ((x.is_finite() && x >= 0.0).then_some(x), "a number ≥ 0"),
            (Ok(x), Range::Positive) => ((x.is_finite() && x > 0.0).then_some(x), "a number > 0"),
            (Err(_), _) => (None, "a number"),
        };
        ok.map(Some).ok_or_else(|| MetadataError { key, value: v.to_string(), expected })
    }

    fn parsed<T: std::str::FromStr>(&self, key: &'static str, expected: &'static str) -> Result<Option<T>, MetadataError> {
        let Some(v) = self.value(key) else { return Ok(None) };
        v.trim().parse().map(Some).map_err(|_| MetadataError { key, value: v.to_string(), expected })
    }

    /// Where the flight came from: `simulation`, `ros2`, or `None` (an import, an old log).
    pub fn source(&self) -> Option<&str> {
        self.value(SOURCE)
    }
}

/// What a replay of the log reads back, so that it gives the recorded
/// frames with no flag repeated (flags still win).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReplaySettings {
    /// `estimator`: `general` or `paper`.
    pub estimator: Option<EstimatorKind>,
    /// `velocity_filter_hz`, Hz (> 0).
    pub velocity_filter_hz: Option<f64>,
    /// `epoch_ns`: the flight's t = 0, ns.
    pub epoch_ns: Option<i64>,
    /// `max_gap_s`: the association's largest gap, s (> 0).
    pub max_gap_s: Option<f64>,
    /// `mocap_sigma_m`, m (≥ 0).
    pub mocap_sigma_m: Option<f64>,
    /// `cable_length_sigma_m`, m (≥ 0).
    pub cable_length_sigma_m: Option<f64>,
}

impl ReplaySettings {
    pub fn read(p: &Params) -> Result<ReplaySettings, MetadataError> {
        let estimator = match p.value(ESTIMATOR) {
            None => None,
            Some("general") => Some(EstimatorKind::General),
            Some("paper") => Some(EstimatorKind::Paper),
            Some(other) => return Err(MetadataError { key: ESTIMATOR, value: other.to_string(), expected: "general or paper" }),
        };
        Ok(ReplaySettings {
            estimator,
            velocity_filter_hz: p.number(VELOCITY_FILTER_HZ, Range::Positive)?,
            epoch_ns: p.parsed(EPOCH_NS, "a whole number of nanoseconds")?,
            max_gap_s: p.number(MAX_GAP_S, Range::Positive)?,
            mocap_sigma_m: p.number(MOCAP_SIGMA_M, Range::NonNegative)?,
            cable_length_sigma_m: p.number(CABLE_LENGTH_SIGMA_M, Range::NonNegative)?,
        })
    }

    pub fn write(&self, p: &mut Params) {
        p.put_some(ESTIMATOR, self.estimator.map(|e| format!("{e:?}").to_lowercase()));
        p.put_some(VELOCITY_FILTER_HZ, self.velocity_filter_hz);
        p.put_some(EPOCH_NS, self.epoch_ns);
        p.put_some(MAX_GAP_S, self.max_gap_s);
        p.put_some(MOCAP_SIGMA_M, self.mocap_sigma_m);
        p.put_some(CABLE_LENGTH_SIGMA_M, self.cable_length_sigma_m);
    }
}

/// The load the flight carried, as logged.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoggedLoad {
    /// `load_mass`, kg.
    pub mass_kg: Option<f64>,
    /// `load_hook`: `sliding` or `fixed:L1` (absent: sliding).
    pub hook: Option<Hook>,
    /// `load_known_to_controller`: whether the controller modelled it.
    pub known_to_controller: Option<bool>,
    /// `hook_time`: s from the first pose, when the cable first takes any of its weight.
    pub hook_time_s: Option<f64>,
    /// `release_time`: s from the first pose, when it last stops carrying any.
    pub release_time_s: Option<f64>,
}

impl LoggedLoad {
    pub fn read(p: &Params) -> Result<LoggedLoad, MetadataError> {
        Ok(LoggedLoad {
            mass_kg: p.number(LOAD_MASS, Range::Finite)?,
            hook: p.parsed(LOAD_HOOK, "sliding or fixed:L1")?,
            known_to_controller: p.parsed(LOAD_KNOWN_TO_CONTROLLER, "true or false")?,
            hook_time_s: p.number(HOOK_TIME, Range::Finite)?,
            release_time_s: p.number(RELEASE_TIME, Range::Finite)?,
        })
    }

    pub fn write(&self, p: &mut Params) {
        p.put_some(LOAD_MASS, self.mass_kg);
        p.put_some(LOAD_HOOK, self.hook);
        p.put_some(LOAD_KNOWN_TO_CONTROLLER, self.known_to_controller);
        p.put_some(HOOK_TIME, self.hook_time_s);
        p.put_some(RELEASE_TIME, self.release_time_s);
    }
}

/// The simulator's provenance of a simulated flight (`source=simulation`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Simulation {
    /// `cable_kind`: the paper's cable (`flower`, `rope`, `steel`, `chain`).
    pub cable_kind: String,
    /// `seed` of the mocap noise and dropouts.
    pub seed: u64,
    /// `physics_hz`, `mocap_hz`: the physics and mocap rates, Hz.
    pub physics_hz: f64,
    pub mocap_hz: f64,
    /// `mocap_noise_m`: σ per axis, m; `mocap_latency_s`, s.
    pub mocap_noise_m: f64,
    pub mocap_latency_s: f64,
    /// `dropout_probability` per mocap frame.
    pub dropout_probability: f64,
    /// `duration_s`: simulated seconds.
    pub duration_s: f64,
}

impl Simulation {
    pub fn write(&self, p: &mut Params) {
        p.put(SOURCE, "simulation");
        p.put(CABLE_KIND, &self.cable_kind);
        p.put(SEED, self.seed);
        p.put(PHYSICS_HZ, self.physics_hz);
        p.put(MOCAP_HZ, self.mocap_hz);
        p.put(MOCAP_NOISE_M, self.mocap_noise_m);
        p.put(MOCAP_LATENCY_S, self.mocap_latency_s);
        p.put(DROPOUT_PROBABILITY, self.dropout_probability);
        p.put(DURATION_S, self.duration_s);
    }
}

/// Where a live flight's data came from (`source=ros2`); empty strings for
/// what was not given.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LiveRecording {
    /// `reference`: a trajectory's name, `planner`, or `none`.
    pub reference: String,
    /// `ros_domain_id`.
    pub ros_domain_id: String,
    pub pose_a_topic: String,
    pub pose_b_topic: String,
    pub body_a: String,
    pub body_b: String,
    pub setpoint_a_topic: String,
    pub setpoint_b_topic: String,
}

impl LiveRecording {
    pub fn write(&self, p: &mut Params) {
        p.put(SOURCE, "ros2");
        for (key, v) in [
            (REFERENCE, &self.reference),
            (ROS_DOMAIN_ID, &self.ros_domain_id),
            (POSE_A_TOPIC, &self.pose_a_topic),
            (POSE_B_TOPIC, &self.pose_b_topic),
            (BODY_A, &self.body_a),
            (BODY_B, &self.body_b),
            (SETPOINT_A_TOPIC, &self.setpoint_a_topic),
            (SETPOINT_B_TOPIC, &self.setpoint_b_topic),
        ] {
            p.put(key, v);
        }
    }
}

/// An imported flight: `imported_from`, the input's file name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Imported {
    pub from: String,
}

impl Imported {
    pub fn write(&self, p: &mut Params) {
        p.put(IMPORTED_FROM, &self.from);
    }
}
