//! Recording a simulated flight: every control tick becomes the messages of
//! a live flight log, stamped with the mocap sample's measurement time, plus
//! the simulator's ground truth on `/sim/…`, through `record::Recorder`.
//!
//! Time base: header stamps are `epoch + t_measurement`, MCAP log times are
//! `epoch + t_arrival` (when the controller got the sample), both simulated,
//! never the wall clock. Off-line runs use no periodic flush (chunks end by
//! size only) and wait for the writer instead of dropping, so the same seed
//! and version give a bit-identical file. `realtime` paces the simulation to
//! the wall clock and flushes every 100 ms as a live flight would; the
//! content is the same, only chunk boundaries differ.
//!
//! A flight with a load records `load_mass` (kg), and `hook_time` and
//! `release_time` (s from the first pose: when the cable first takes any of
//! the load's weight, and when it last stops carrying any) in the metadata.
//! The metadata is written first, so those times come from a first,
//! unrecorded run of the same (deterministic) simulation.

use std::path::Path;
use std::time::{Duration, Instant};

use catenary::{Catenary, Estimate, Hook, Load, Vec3};
use nalgebra::UnitQuaternion;
use record::msg::{self, Header};
use record::params::{LoggedLoad, ReplaySettings, Simulation};
use record::topics::{FRAME_A, FRAME_B, WORLD_FRAME};
use record::{Params, RecordStats, Recorder, RecorderOptions};

use crate::sim::cable::CableForces;
use crate::{ControlTick, Scenario, SimConfig, SimCounters, SimError, Simulator};

/// How to record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOptions {
    /// Simulated seconds to record.
    pub duration_s: f64,
    /// Pace to the wall clock and flush periodically, like a live flight.
    pub realtime: bool,
    /// Flush interval in realtime mode.
    pub flush_interval: Duration,
}

impl LogOptions {
    pub fn new(duration_s: f64) -> LogOptions {
        LogOptions { duration_s, realtime: false, flush_interval: Duration::from_millis(100) }
    }
}

/// Reported to the progress callback every 0.05 simulated seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time, seconds.
    pub t: f64,
    /// Messages handed to the OS by the recorder's flushes so far.
    pub flushed: u64,
    /// Messages logged so far.
    pub logged: u64,
}

/// What a recorded simulation did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSummary {
    pub counters: SimCounters,
    pub record: RecordStats,
    /// Simulated seconds.
    pub duration_s: f64,
}

/// Off-line runs: no periodic flush (about three years).
const NO_FLUSH: Duration = Duration::from_secs(100_000_000);

/// When the load is hooked and released, seconds from the first pose.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadTimes {
    pub hooked_at: Option<f64>,
    pub released_at: Option<f64>,
}

/// Fly `scenario` for `duration_s` without recording, for the load's times.
pub fn load_times(scenario: &Scenario, config: &SimConfig, duration_s: f64) -> Result<LoadTimes, SimError> {
    let mut sim = Simulator::new(scenario.clone(), config.clone())?;
    let mut first_pose = None;
    while sim.time() < duration_s {
        if let Some(tick) = sim.step()?.first() {
            first_pose.get_or_insert(tick.frame.t);
        }
    }
    let t0 = first_pose.unwrap_or(0.0);
    let load = sim.load();
    Ok(LoadTimes { hooked_at: load.and_then(|l| l.hooked_at).map(|t| t - t0), released_at: load.and_then(|l| l.released_at).map(|t| t - t0) })
}

/// The `catbench` metadata of a simulated flight.
pub fn params(scenario: &Scenario, config: &SimConfig, duration_s: f64) -> Params {
    params_with_load(scenario, config, duration_s, &LoadTimes::default())
}

/// [`params`] with the load's times.
pub fn params_with_load(scenario: &Scenario, config: &SimConfig, duration_s: f64, times: &LoadTimes) -> Params {
    let mut p = Params::new();
    p.cable_length = Some(scenario.cable.length);
    p.cable_mass = Some(scenario.cable.mass);
    p.quad_mass = Some(scenario.quad_mass_kg);
    p.gains = Some(config.gains);
    p.scenario = Some(scenario.name.clone());
    let simulation = Simulation {
        cable_kind: scenario.cable_kind.name().into(),
        seed: config.seed,
        physics_hz: config.physics_hz,
        mocap_hz: config.mocap_hz,
        mocap_noise_m: config.mocap_noise_m,
        mocap_latency_s: config.mocap_latency_s,
        dropout_probability: config.dropout_probability,
        duration_s,
    };
    simulation.write(&mut p);
    let settings = ReplaySettings {
        estimator: Some(config.estimator),
        velocity_filter_hz: Some(config.velocity_filter_hz),
        epoch_ns: Some(config.epoch_ns),
        ..ReplaySettings::default()
    };
    settings.write(&mut p);
    if let Some(pl) = scenario.payload {
        let load = LoggedLoad {
            mass_kg: Some(pl.mass_kg),
            hook: Some(Hook::Sliding),
            known_to_controller: Some(pl.known_to_controller),
            hook_time_s: times.hooked_at,
            release_time_s: times.released_at,
        };
        load.write(&mut p);
    }
    p
}

/// Simulate `scenario` for `options.duration_s` and record it to `path`.
/// `on_progress` is called every 0.05 simulated seconds.
pub fn simulate_to_log(
    scenario: Scenario,
    config: SimConfig,
    path: &Path,
    options: LogOptions,
    mut on_progress: impl FnMut(Progress),
) -> Result<SimSummary, SimError> {
    if !(options.duration_s.is_finite() && options.duration_s > 0.0) {
        return Err(SimError::Config { field: "duration", reason: format!("{} s must be positive", options.duration_s) });
    }
    let times = if scenario.payload.is_some() { load_times(&scenario, &config, options.duration_s)? } else { LoadTimes::default() };
    let params = params_with_load(&scenario, &config, options.duration_s, &times);
    let rec_options = RecorderOptions { flush_interval: if options.realtime { options.flush_interval } else { NO_FLUSH }, ..RecorderOptions::default() };
    let capacity = rec_options.queue_capacity as u64;
    let recorder = Recorder::create(path, &params, rec_options)?;
    let cable = scenario.cable;
    let mut sim = Simulator::new(scenario, config)?;
    let curve_points = sim.config().curve_points;
    let epoch = sim.config().epoch_ns;
    let start = Instant::now();
    let mut next_report = 0.0;
    while sim.time() < options.duration_s {
        for tick in sim.step()? {
            log_tick(&recorder, tick, epoch, &cable, curve_points)?;
        }
        let t = sim.time();
        if options.realtime {
            let ahead = Duration::from_secs_f64(t).saturating_sub(start.elapsed());
            if ahead > Duration::from_millis(1) {
                std::thread::sleep(ahead);
            }
        } else {
            wait_for_writer(&recorder, capacity);
        }
        if t >= next_report {
            next_report += 0.05;
            let s = recorder.stats();
            on_progress(Progress { t, flushed: recorder.flushed(), logged: s.logged });
        }
    }
    let record = recorder.finish()?;
    on_progress(Progress { t: sim.time(), flushed: record.written, logged: record.logged });
    Ok(SimSummary { counters: sim.counters(), record, duration_s: sim.time() })
}

/// Back-pressure for off-line runs: never let the queue fill (a drop would
/// make the log depend on thread timing).
fn wait_for_writer(recorder: &Recorder, capacity: u64) {
    let backlog = |r: &Recorder| {
        let s = r.stats();
        s.logged.saturating_sub(s.written + s.dropped)
    };
    if backlog(recorder) > capacity / 2 {
        while backlog(recorder) > capacity / 4 {
            std::thread::sleep(Duration::from_micros(200));
        }
    }
}

fn stamp_ns(epoch: i64, t: f64) -> i64 {
    epoch + (t * 1e9).round() as i64
}

fn pose(header: &Header, p: Vec3, q: UnitQuaternion<f64>) -> msg::PoseStamped {
    msg::PoseStamped::new(header.clone(), p, q)
}

/// The true cable as a `CatenaryState` (the loaded cable when a load hangs;
/// forces include the load).
fn true_cable(header: Header, truth: &CableForces, a: &Vec3, b: &Vec3, curve_points: usize) -> msg::CatenaryState {
    let d = b - a;
    let shape = truth.shape.as_ref();
    let curve = match (&truth.loaded, shape) {
        (Some(loaded), _) => loaded.sample(curve_points),
        (None, Some(s)) => s.sample(curve_points),
        (None, None) => Vec::new(),
    };
    let (ca, sag, inside) = match (&truth.loaded, shape) {
        (Some(l), _) => (l.a, a.z.max(b.z) - l.lowest_point.z, l.lowest_point.z < a.z.min(b.z)),
        (None, Some(s)) => (s.a, s.sag, s.vertex_inside),
        (None, None) => (0.0, 0.0, false), // 0: no catenary (degenerate geometry)
    };
    msg::CatenaryState {
        header,
        a: ca,
        half_span: 0.5 * d.xy().norm(),
        yaw: f64::atan2(-d.x, d.y),
        lowest_point: truth.lowest_point.into(),
        sag,
        vertex_inside: inside,
        force_a: truth.on_a.into(),
        force_b: truth.on_b.into(),
        curve: curve.into_iter().map(msg::Point::from).collect(),
    }
}

/// The online estimate's curve, `points` about: the loaded cable's when the
/// controller models a load (the estimate is then the loaded one; the same
/// solve on the same ends gives it back bit for bit), else the estimate's
/// shape. Either way the ends and the lowest point are among the points.
fn estimated_curve(tick: &ControlTick, e: &Estimate, cable: &Catenary, points: usize) -> Vec<Vec3> {
    if tick.modelled_load_kg > 0.0 {
        let load = Load { mass: tick.modelled_load_kg, hook: Hook::Sliding };
        if let Ok(loaded) = cable.between_loaded(&e.shape.end_a, &e.shape.end_b, &load) {
            return loaded.sample(points);
        }
    }
    e.shape.sample(points)
}

/// Every message of one control tick.
fn log_tick(rec: &Recorder, tick: &ControlTick, epoch: i64, cable: &Catenary, curve_points: usize) -> Result<(), SimError> {
    let f = &tick.frame;
    let header = Header::new(stamp_ns(epoch, f.t), WORLD_FRAME);
    let log_time = stamp_ns(epoch, f.arrival) as u64;
    let pose_a = pose(&header, f.position[0], f.orientation[0]);
    let pose_b = pose(&header, f.position[1], f.orientation[1]);
    rec.log_pose_a(&pose_a, log_time)?;
    rec.log_pose_b(&pose_b, log_time)?;
    let tf = msg::TfMessage {
        transforms: vec![
            msg::TransformStamped::from_pose(header.clone(), FRAME_A, &pose_a.pose),
            msg::TransformStamped::from_pose(header.clone(), FRAME_B, &pose_b.pose),
        ],
    };
    rec.log_tf(&tf, log_time)?;
    rec.log_catenary_setpoint(&msg::CatenarySetpoint::new(header.clone(), &tick.desired), log_time)?;
    rec.log_setpoint_a(&msg::QuadSetpoint::new(header.clone(), &tick.setpoints[0]), log_time)?;
    rec.log_setpoint_b(&msg::QuadSetpoint::new(header.clone(), &tick.setpoints[1]), log_time)?;
    if let Some(e) = &tick.estimate {
        let curve = estimated_curve(tick, e, cable, curve_points);
        rec.log_catenary_state(&msg::CatenaryState::with_curve(header.clone(), e, &curve), log_time)?;
        rec.log_catenary_marker(&msg::Marker::cable(header.clone(), &curve), log_time)?;
        rec.log_lowest_point(&msg::PointStamped::new(header.clone(), e.lowest_point), log_time)?;
    }
    rec.log_lowest_point_desired(&msg::PointStamped::new(header.clone(), tick.desired.lowest_point), log_time)?;
    rec.log_control_a(&msg::QuadControl::new(header.clone(), &tick.control[0]), log_time)?;
    rec.log_control_b(&msg::QuadControl::new(header.clone(), &tick.control[1]), log_time)?;
    rec.log_sim_lowest_point(&msg::PointStamped::new(header.clone(), tick.truth.lowest_point), log_time)?;
    rec.log_sim_pose_a(&pose(&header, f.true_position[0], f.true_orientation[0]), log_time)?;
    rec.log_sim_pose_b(&pose(&header, f.true_position[1], f.true_orientation[1]), log_time)?;
    if let Some(hook) = tick.truth.hook {
        rec.log_sim_hook(&msg::PointStamped::new(header.clone(), hook), log_time)?;
    }
    let cable = true_cable(header, &tick.truth, &f.true_position[0], &f.true_position[1], curve_points);
    rec.log_sim_cable(&cable, log_time)?;
    Ok(())
}
