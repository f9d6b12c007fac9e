//! The simulator's configuration: rates, mocap imperfections, controller
//! gains, cable-model limits and the log's time base.

use catenary::{EstimatorKind, Gains};

use crate::Scenario;

/// Everything about a simulated flight that is not the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Seed of the ChaCha8 generator behind mocap noise and dropouts.
    pub seed: u64,
    /// Physics rate (fixed-step RK4), Hz.
    pub physics_hz: f64,
    /// Mocap rate, Hz; the position controller and the estimator run on
    /// every mocap sample that arrives.
    pub mocap_hz: f64,
    /// Gaussian mocap position noise, standard deviation per axis, metres.
    pub mocap_noise_m: f64,
    /// Time from a mocap measurement to the controller using it, seconds.
    pub mocap_latency_s: f64,
    /// Probability that a mocap frame (both bodies) is lost.
    pub dropout_probability: f64,
    /// Cut-off of the first-order low-pass on the finite-difference
    /// velocity the controller uses, Hz.
    pub velocity_filter_hz: f64,
    /// Controller gains and the quadrotor model the controller assumes
    /// (mass, inertia, thrust limit, tension compensation on/off). The plant
    /// uses the scenario's quadrotor mass and this inertia.
    pub gains: Gains,
    /// The online estimator's cable model.
    pub estimator: EstimatorKind,
    /// The cable counts as taut once the ends are closer than this fraction
    /// of its length to the length itself.
    pub taut_margin: f64,
    /// Stiffness of the spring along the chord that takes over when taut, N/m.
    pub taut_stiffness_n_per_m: f64,
    /// Evaluate the cable force at every RK4 stage (true), or once per step
    /// and hold it (false, the default: the quasi-static force changes
    /// little in 2 ms), except when taut, where every stage is evaluated.
    pub cable_force_per_stage: bool,
    /// Wall-clock epoch of the flight's t0 in the log, ns since the Unix epoch.
    pub epoch_ns: i64,
    /// Points sampled along the cable in `/catenary/state` and `/sim/cable`.
    pub curve_points: usize,
}

/// Default t0 of a simulated flight: 2023-11-14T22:13:20Z.
pub const DEFAULT_EPOCH_NS: i64 = 1_700_000_000_000_000_000;

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 0,
            physics_hz: 500.0,
            mocap_hz: 120.0,
            mocap_noise_m: 0.0005,
            mocap_latency_s: 0.008,
            dropout_probability: 0.002,
            velocity_filter_hz: 15.0,
            gains: Gains::paper_defaults(),
            estimator: EstimatorKind::General,
            taut_margin: 1e-3,
            taut_stiffness_n_per_m: 500.0,
            cable_force_per_stage: false,
            epoch_ns: DEFAULT_EPOCH_NS,
            curve_points: 16,
        }
    }
}

impl SimConfig {
    /// The defaults with the controller's quadrotor mass set to the scenario's.
    pub fn for_scenario(scenario: &Scenario) -> SimConfig {
        let mut c = SimConfig::default();
        c.gains.quad_mass = scenario.quad_mass_kg;
        c
    }

    /// No noise, no latency, no dropouts: the ideal mocap.
    pub fn ideal(mut self) -> SimConfig {
        self.mocap_noise_m = 0.0;
        self.mocap_latency_s = 0.0;
        self.dropout_probability = 0.0;
        self
    }
}
