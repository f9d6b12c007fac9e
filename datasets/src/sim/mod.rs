//! The closed-loop simulator of the catenary robot.
//!
//! Two quadrotors (Newton–Euler, RK4 at `physics_hz`) carry a cable whose
//! quasi-static catenary pulls on them ([`cable`]). Mocap samples the true
//! poses at `mocap_hz` with noise, dropouts and latency ([`mocap`]); on each
//! sample that arrives the online estimator (`catenary::estimate`) and the
//! position controller (`catenary::position_control`) run, using the
//! reference at the sample's measurement time. The attitude controller (Lee
//! SO(3)) runs onboard at the physics rate from the true attitude and body
//! rates (the IMU), tracking the last desired attitude.
//!
//! A load ([`load`]): the cable carries whatever part of its weight the
//! contact model gives, through the exact loaded catenary ([`cable`]); a
//! load known to the controller is estimated and mapped with the loaded
//! catenary too, from the controller's own copy of the contact model run on
//! the measured positions.
//!
//! Start: both quadrotors on the mapped desired positions at t = 0 (plus
//! the scenario's `start_offset`), moving with the desired velocities, at
//! the attitude and thrust the controller commands there; or, with
//! [`Simulator::starting_at`], at a given [`Start`] (a recorded flight's
//! first sample), at the attitude and thrust commanded there.

pub mod cable;
pub mod config;
pub mod dynamics;
pub mod load;
pub mod mocap;

use catenary::{
    CatenarySetpoint, ControlOutput, Estimate, Hook, Load, QuadSetpoint, QuadState, Vec3, attitude_moment, estimate, estimate_loaded, map_setpoint,
    map_setpoint_loaded, position_control,
};
use nalgebra::Rotation3;

use crate::{Scenario, SimError};
use cable::{CableForces, CableModel};
use config::SimConfig;
use dynamics::{Inputs, Plant, RigidBody};
use load::LoadState;
use mocap::{Mocap, MocapFrame, VelocityFilter};

/// What happened on one mocap sample the controller used.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlTick {
    /// The mocap frame: measured and true poses, measurement and arrival time.
    pub frame: MocapFrame,
    /// The controller's velocity estimates of A and B, m/s.
    pub velocity: [Vec3; 2],
    /// The reference at the measurement time.
    pub desired: CatenarySetpoint,
    pub setpoints: [QuadSetpoint; 2],
    /// The online estimate (`None` if the estimator failed on this sample).
    pub estimate: Option<Estimate>,
    pub control: [ControlOutput; 2],
    /// The true cable at the measurement time (forces include the load).
    pub truth: CableForces,
    /// Whether the cable carries any of the load's weight at the measurement time.
    pub payload_hooked: bool,
    /// The load's mass the controller's model puts on the cable, kg (0 when
    /// the controller does not model the load).
    pub modelled_load_kg: f64,
}

/// Where both quadrotors start: positions (m) and velocities (m/s), world,
/// A then B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    pub position: [Vec3; 2],
    pub velocity: [Vec3; 2],
}

/// Counts of the events of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SimCounters {
    pub physics_steps: u64,
    /// Mocap frames measured (including dropped ones).
    pub mocap_frames: u64,
    pub dropouts: u64,
    /// Control ticks (frames the controller used).
    pub ticks: u64,
    /// Physics steps with the cable taut (clamped model).
    pub taut_steps: u64,
    /// Physics steps where the catenary could not be solved (fallback model).
    pub degenerate_steps: u64,
    /// Samples on which the estimator failed (the last estimate's forces are reused).
    pub estimator_failures: u64,
    /// Controller outputs whose thrust hit the limit.
    pub thrust_saturations: u64,
}

/// The simulator. Build with [`Simulator::new`], advance with [`Simulator::step`].
pub struct Simulator {
    scenario: Scenario,
    config: SimConfig,
    plant: Plant,
    model: CableModel,
    bodies: [RigidBody; 2],
    attitude_desired: [Rotation3<f64>; 2],
    thrust: [f64; 2],
    cable_force_estimate: [Vec3; 2],
    mocap: Mocap,
    velocity: [VelocityFilter; 2],
    /// The true load, and the controller's model of it (when it has one).
    load: Option<LoadState>,
    modelled_load: Option<LoadState>,
    step_index: u64,
    next_frame: u64,
    dt: f64,
    ticks: Vec<ControlTick>,
    counters: SimCounters,
}

fn check(field: &'static str, ok: bool, value: f64) -> Result<(), SimError> {
    if ok { Ok(()) } else { Err(SimError::Config { field, reason: format!("{value} is out of range") }) }
}

impl Simulator {
    /// A simulator at t = 0, hovering on the reference.
    pub fn new(scenario: Scenario, config: SimConfig) -> Result<Simulator, SimError> {
        Self::starting(scenario, config, None)
    }

    /// A simulator at t = 0 with both quadrotors at `start` (a recorded
    /// flight's first sample) instead of on the reference.
    pub fn starting_at(scenario: Scenario, config: SimConfig, start: Start) -> Result<Simulator, SimError> {
        let finite = start.position.iter().chain(&start.velocity).all(|v| v.iter().all(|x| x.is_finite()));
        if !finite {
            return Err(SimError::Config { field: "start", reason: "a position or velocity is not finite".into() });
        }
        Self::starting(scenario, config, Some(start))
    }

    fn starting(scenario: Scenario, config: SimConfig, start: Option<Start>) -> Result<Simulator, SimError> {
        let c = &config;
        check("physics_hz", c.physics_hz.is_finite() && c.physics_hz >= 10.0, c.physics_hz)?;
        check("mocap_hz", c.mocap_hz.is_finite() && c.mocap_hz > 0.0 && c.mocap_hz <= c.physics_hz, c.mocap_hz)?;
        check("mocap_noise_m", c.mocap_noise_m.is_finite() && c.mocap_noise_m >= 0.0, c.mocap_noise_m)?;
        check("mocap_latency_s", c.mocap_latency_s.is_finite() && (0.0..1.0).contains(&c.mocap_latency_s), c.mocap_latency_s)?;
        check("dropout_probability", (0.0..1.0).contains(&c.dropout_probability), c.dropout_probability)?;
        check("velocity_filter_hz", c.velocity_filter_hz.is_finite() && c.velocity_filter_hz > 0.0, c.velocity_filter_hz)?;
        check("taut_margin", (0.0..0.5).contains(&c.taut_margin), c.taut_margin)?;
        check("quad_mass_kg", scenario.quad_mass_kg.is_finite() && scenario.quad_mass_kg > 0.0, scenario.quad_mass_kg)?;
        let plant = Plant { mass: scenario.quad_mass_kg, inertia: config.gains.inertia };
        let model = CableModel { cable: scenario.cable, taut_margin: config.taut_margin, taut_stiffness: config.taut_stiffness_n_per_m };
        let desired = scenario.reference.setpoint(0.0);
        let sp = map(&scenario, 0.0, &desired)?;
        let start = start.unwrap_or(Start { position: sp.map(|s| s.position + scenario.start_offset), velocity: sp.map(|s| s.velocity) });
        let mut bodies = [0, 1].map(|i| RigidBody::at(start.position[i], start.velocity[i], Rotation3::identity()));
        // Initial command from a perfect measurement.
        let forces = model.forces(&bodies[0].position, &bodies[1].position, 0.0);
        let est_forces = [forces.on_a, forces.on_b];
        let control = [0, 1].map(|i| position_control(&config.gains, &sp[i], &bodies[i].position, &bodies[i].velocity, &est_forces[i]));
        for i in 0..2 {
            bodies[i].attitude = *control[i].attitude_desired.matrix();
        }
        let velocity = [0, 1].map(|i| VelocityFilter::new(config.velocity_filter_hz, start.velocity[i]));
        let mocap = Mocap::new(config.seed, config.mocap_noise_m, config.dropout_probability, config.mocap_latency_s);
        let mut sim = Simulator {
            dt: 1.0 / config.physics_hz,
            plant,
            model,
            bodies,
            attitude_desired: control.map(|c| c.attitude_desired),
            thrust: control.map(|c| c.thrust),
            cable_force_estimate: est_forces,
            mocap,
            velocity,
            load: scenario.payload.map(LoadState::new),
            modelled_load: scenario.payload.filter(|p| p.known_to_controller).map(LoadState::new),
            step_index: 0,
            next_frame: 0,
            ticks: Vec::new(),
            counters: SimCounters::default(),
            scenario,
            config,
        };
        sim.measure_frames(&sim.bodies.clone());
        Ok(sim)
    }

    /// Simulated time, seconds from t0.
    pub fn time(&self) -> f64 {
        self.step_index as f64 * self.dt
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The true states of A and B now.
    pub fn bodies(&self) -> &[RigidBody; 2] {
        &self.bodies
    }

    /// The collective thrusts commanded now, newtons.
    pub fn thrust(&self) -> [f64; 2] {
        self.thrust
    }

    pub fn counters(&self) -> SimCounters {
        SimCounters { dropouts: self.mocap.dropped, ..self.counters }
    }

    /// The true load and its phase (`None`: the scenario has none).
    pub fn load(&self) -> Option<&LoadState> {
        self.load.as_ref()
    }

    /// Advance one physics step; returns the control ticks that happened at
    /// its start (mocap samples that arrived by then, oldest first).
    pub fn step(&mut self) -> Result<&[ControlTick], SimError> {
        self.ticks.clear();
        let t = self.time();
        while let Some(frame) = self.mocap.arrived(t) {
            let tick = self.control(frame)?;
            self.ticks.push(tick);
        }
        let inputs = [0, 1].map(|i| {
            let b = &self.bodies[i];
            let state = QuadState { position: b.position, velocity: b.velocity, attitude: b.rotation(), angular_velocity: b.angular_velocity };
            Inputs { thrust: self.thrust[i], moment: attitude_moment(&self.config.gains, &state, &self.attitude_desired[i]) }
        });
        let cable = self.scenario.cable;
        let (pa, pb) = (self.bodies[0].position, self.bodies[1].position);
        let payload = self.load.as_mut().map_or(0.0, |l| l.update(t, &cable, &pa, &pb));
        let (mut taut, mut degenerate) = (false, false);
        let mut held: Option<[Vec3; 2]> = None;
        let model = self.model;
        let per_stage = self.config.cable_force_per_stage;
        let prev = self.bodies;
        self.bodies = dynamics::rk4_step(&self.plant, prev, inputs, self.dt, |a, b| {
            // The first stage's force is held over the step unless every
            // stage is asked for, or the cable is taut (a stiff spring).
            if let Some(f) = held
                && !per_stage
                && !taut
            {
                return f;
            }
            let f = model.forces(a, b, payload);
            if held.is_none() {
                (taut, degenerate) = (f.taut, f.degenerate);
                held = Some([f.on_a, f.on_b]);
            }
            [f.on_a, f.on_b]
        });
        self.counters.taut_steps += u64::from(taut);
        self.counters.degenerate_steps += u64::from(degenerate);
        self.counters.physics_steps += 1;
        self.step_index += 1;
        let finite = self.bodies.iter().all(|b| b.position.iter().chain(b.velocity.iter()).all(|v| v.is_finite()));
        if !finite {
            return Err(SimError::Diverged { t: self.time() });
        }
        self.measure_frames(&prev);
        self.counters.ticks += self.ticks.len() as u64;
        Ok(&self.ticks)
    }

    /// Measure every mocap frame due in (t − dt, t], interpolating the true
    /// poses between `prev` and the current state.
    fn measure_frames(&mut self, prev: &[RigidBody; 2]) {
        let t = self.time();
        loop {
            // Measurement times on the log's nanosecond grid, so a replay
            // from the stamps sees exactly the times the controller saw.
            let tm = (self.next_frame as f64 * 1e9 / self.config.mocap_hz).round() / 1e9;
            if tm > t + 1e-9 {
                break;
            }
            let f = if self.step_index == 0 { 1.0 } else { ((tm - (t - self.dt)) / self.dt).clamp(0.0, 1.0) };
            let pos = [0, 1].map(|i| prev[i].position.lerp(&self.bodies[i].position, f));
            let att = [0, 1].map(|i| prev[i].quaternion().nlerp(&self.bodies[i].quaternion(), f));
            self.mocap.measure(self.next_frame, tm, pos, att);
            self.counters.mocap_frames += 1;
            self.next_frame += 1;
        }
    }

    /// The estimator and the position controller on one arrived frame.
    fn control(&mut self, frame: MocapFrame) -> Result<ControlTick, SimError> {
        let cable = self.scenario.cable;
        let desired = self.scenario.reference.setpoint(frame.t);
        let (ma, mb) = (frame.position[0], frame.position[1]);
        let modelled_load_kg = self.modelled_load.as_mut().map_or(0.0, |l| l.update(frame.t, &cable, &ma, &mb));
        let setpoints = if modelled_load_kg > 0.0 {
            map_setpoint_loaded(&cable, modelled_load_kg, &desired).map(|(a, b)| [a, b]).map_err(|err| SimError::Reference {
                reference: self.scenario.reference.name().to_string(),
                t: frame.t,
                err,
            })?
        } else {
            map(&self.scenario, frame.t, &desired)?
        };
        let velocity = [0, 1].map(|i| self.velocity[i].update(frame.t, frame.position[i]));
        let est = if modelled_load_kg > 0.0 {
            let load = Load { mass: modelled_load_kg, hook: Hook::Sliding };
            estimate_loaded(self.config.estimator, &cable, &load, &ma, &mb).map(|(e, _)| e)
        } else {
            estimate(self.config.estimator, &cable, &ma, &mb)
        };
        let estimate = match est {
            Ok(e) => {
                self.cable_force_estimate = [e.force_a, e.force_b];
                Some(e)
            }
            Err(_) => {
                self.counters.estimator_failures += 1;
                None
            }
        };
        let control = [0, 1].map(|i| position_control(&self.config.gains, &setpoints[i], &frame.position[i], &velocity[i], &self.cable_force_estimate[i]));
        for (i, c) in control.iter().enumerate() {
            self.attitude_desired[i] = c.attitude_desired;
            self.thrust[i] = c.thrust;
            self.counters.thrust_saturations += u64::from(c.thrust >= self.config.gains.max_thrust);
        }
        let (ta, tb) = (frame.true_position[0], frame.true_position[1]);
        let payload = self.load.as_ref().map_or(0.0, |l| l.carried(frame.t, &cable, &ta, &tb));
        let truth = self.model.forces(&ta, &tb, payload);
        Ok(ControlTick { frame, velocity, desired, setpoints, estimate, control, truth, payload_hooked: payload > 0.0, modelled_load_kg })
    }
}

fn map(scenario: &Scenario, t: f64, desired: &CatenarySetpoint) -> Result<[QuadSetpoint; 2], SimError> {
    map_setpoint(&scenario.cable, desired).map(|(a, b)| [a, b]).map_err(|err| SimError::Reference { reference: scenario.reference.name().to_string(), t, err })
}
