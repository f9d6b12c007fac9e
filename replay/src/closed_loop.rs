//! A recorded flight flown again, through the replay engine
//! (`catbench regress LOG --closed-loop`).
//!
//! - [`FlightProbe`] is a sink on the replay of the recording: it keeps what
//!   [`datasets::FlightPlan::baseline`] needs to fly it again (the reference
//!   the replay tracked against, the first sample's state, the mocap's rate,
//!   noise and dropouts) and gives a [`Recording`].
//! - [`SimSource`] is a [`Source`] over the simulator: each control tick
//!   becomes the events a log of it would hold (mocap poses, the setpoint,
//!   the controls, the truth), on the log's time base, so the simulated
//!   flight goes through [`crate::run`] exactly as a recorded one does and
//!   its statistics are the replay's. A flight of a log that `catbench
//!   simulate` wrote, with the log's seed, gives the log's frames again.
//! - [`fly`] runs one plan with one seed into sinks; a flight that diverges
//!   or cannot be flown ends early and says so in its [`FlightOutcome`]
//!   rather than failing.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::sync::Arc;

use catenary::{CatenarySetpoint, Hook, Load, Vec3};
use datasets::closed_loop::start_from;
use datasets::{FlightPlan, MeasuredMocap, Pickup, RecordedReference, Recording, SimCounters, SimError, Simulator, Start};

use crate::event::{Event, Source, SourceError};
use crate::{Frame, LoadSetting, Pose, ReferenceSource, ReplayConfig, ReplayError, RunSummary, Sink, SinkError, Skip, run};

/// How long after the first sample the start velocity is measured, s.
pub const START_VELOCITY_WINDOW_S: f64 = 0.1;

/// What the replay of a recording tells the closed loop about it.
#[derive(Debug, Clone, Default)]
pub struct FlightProbe {
    /// (flight time s, desired setpoint) per frame, when asked for.
    knots: Option<Vec<(f64, CatenarySetpoint)>>,
    first: Option<(f64, [Vec3; 2])>,
    later: Option<(f64, [Vec3; 2])>,
    last_t_s: f64,
    last_stamp_ns: Option<i64>,
    /// Spacing of consecutive frames' stamps, ns.
    spacings_ns: Vec<i64>,
    first_stamp_ns: Option<i64>,
    /// Samples of A seen: frames and skipped ones.
    samples_a: u64,
    /// Mean variance per axis over both quadrotors, m² (the last frame's).
    noise_variance_m2: Option<f64>,
    /// Whether it was measured (else given, `--mocap-sigma`).
    noise_measured: bool,
}

impl FlightProbe {
    /// A probe; `keep_reference`: keep the setpoints tracked (for a flight
    /// of the log's own reference).
    pub fn new(keep_reference: bool) -> FlightProbe {
        FlightProbe { knots: keep_reference.then(Vec::new), ..FlightProbe::default() }
    }

    /// The mocap as measured: rate from the median stamp spacing, the
    /// replay's noise measurement, the share of expected frames missing.
    pub fn mocap(&self) -> MeasuredMocap {
        let mut spacings = self.spacings_ns.clone();
        let median_ns = if spacings.is_empty() {
            None
        } else {
            let n = spacings.len() / 2;
            Some(*spacings.select_nth_unstable(n).1)
        };
        let rate_hz = median_ns.filter(|d| *d > 0).map(|d| 1e9 / d as f64);
        let dropout_probability = match (median_ns, self.first_stamp_ns, self.last_stamp_ns) {
            (Some(d), Some(a), Some(b)) if d > 0 => {
                let expected = ((b - a) as f64 / d as f64).round() + 1.0;
                Some(((expected - self.samples_a as f64) / expected).max(0.0))
            }
            _ => None,
        };
        MeasuredMocap { rate_hz, noise_m: self.noise_variance_m2.map(f64::sqrt), noise_measured: self.noise_measured, dropout_probability }
    }

    /// The first sample's time (s) and state (velocity over the first
    /// [`START_VELOCITY_WINDOW_S`]).
    pub fn first(&self) -> Option<(f64, Start)> {
        let (t0, p0) = self.first?;
        let (t1, p1) = self.later.unwrap_or((t0, p0));
        Some((t0, start_from(p0, p1, t1 - t0)))
    }

    /// The recording as the closed loop flies it: `cfg` is the replay's
    /// configuration, `trajectory` the reference it tracked when not the
    /// log's own, `summary` what the replay did.
    pub fn recording(self, meta: &record::Params, cfg: &ReplayConfig, trajectory: Option<Arc<dyn datasets::Reference>>, summary: &RunSummary) -> Recording {
        let mocap = self.mocap();
        let first = self.first();
        let reference = match trajectory {
            Some(r) => RecordedReference::Trajectory(r),
            None => RecordedReference::Logged(self.knots.unwrap_or_default()),
        };
        Recording {
            meta: meta.clone(),
            cable: cfg.step.cable,
            gains: cfg.step.gains,
            estimator: cfg.step.estimator,
            velocity_filter_hz: cfg.velocity_cutoff_hz,
            reference,
            mocap,
            first,
            last_t_s: self.last_t_s,
            t0_ns: summary.t0_ns.or(self.first_stamp_ns).unwrap_or(0),
        }
    }
}

impl Sink for FlightProbe {
    fn push(&mut self, frame: &Frame) -> Result<(), SinkError> {
        let p = [frame.sample.pose_a.position, frame.sample.pose_b.position];
        let stamp = frame.sample.stamp_ns;
        match self.first {
            None => self.first = Some((frame.t, p)),
            Some((t0, _)) if self.later.is_none() && frame.t - t0 >= START_VELOCITY_WINDOW_S => self.later = Some((frame.t, p)),
            Some(_) => {}
        }
        if let Some(last) = self.last_stamp_ns {
            self.spacings_ns.push(stamp - last);
        }
        self.first_stamp_ns.get_or_insert(stamp);
        self.last_stamp_ns = Some(stamp);
        self.last_t_s = frame.t;
        self.samples_a += 1;
        // The σ the step propagated: measured from the pose streams, or --mocap-sigma.
        if let Some([a, b]) = frame.uncertainty.mocap_sigma {
            self.noise_variance_m2 = Some((a.norm_squared() + b.norm_squared()) / 6.0);
            self.noise_measured = frame.uncertainty.mocap_sigma_measured;
        }
        if let Some(k) = self.knots.as_mut() {
            k.push((frame.t, frame.desired));
        }
        Ok(())
    }

    fn skipped(&mut self, skip: &Skip) -> Result<(), SinkError> {
        if skip.reason.drops_sample() {
            self.samples_a += 1;
        }
        Ok(())
    }
}

/// How a flown flight went.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlightOutcome {
    pub counters: SimCounters,
    /// Simulated seconds flown.
    pub flown_s: f64,
    /// The state stopped being finite at this time, s.
    pub diverged_at_s: Option<f64>,
    /// Why the flight ended early otherwise (an unreachable reference …).
    pub stopped: Option<String>,
}

impl FlightOutcome {
    /// The quadrotors could not fly it: it diverged or stopped early.
    pub fn failed(&self) -> bool {
        self.diverged_at_s.is_some() || self.stopped.is_some()
    }
}

/// The simulator as a source of log events (see the module docs).
pub struct SimSource {
    sim: Simulator,
    duration_s: f64,
    epoch_ns: i64,
    queue: VecDeque<Event>,
    outcome: FlightOutcome,
    done: bool,
}

impl SimSource {
    /// Fly `plan` with mocap seed `seed`.
    pub fn new(plan: &FlightPlan, seed: u64) -> Result<SimSource, SimError> {
        let sim = plan.simulator(seed)?;
        Ok(SimSource {
            sim,
            duration_s: plan.duration_s,
            epoch_ns: plan.epoch_ns(),
            queue: VecDeque::with_capacity(64),
            outcome: FlightOutcome::default(),
            done: false,
        })
    }

    /// How the flight went (complete once the source is exhausted).
    pub fn outcome(&self) -> FlightOutcome {
        FlightOutcome { counters: self.sim.counters(), flown_s: self.sim.time(), ..self.outcome.clone() }
    }

    /// One physics step; its ticks become events.
    fn advance(&mut self) {
        let (sim, queue, epoch_ns) = (&mut self.sim, &mut self.queue, self.epoch_ns);
        match sim.step() {
            Ok(ticks) => {
                for tick in ticks {
                    let f = &tick.frame;
                    let stamp_ns = epoch_ns + (f.t * 1e9).round() as i64;
                    let pose = |i: usize| Pose { position: f.position[i], orientation: f.orientation[i] };
                    queue.extend([
                        Event::PoseA { stamp_ns, pose: pose(0) },
                        Event::PoseB { stamp_ns, pose: pose(1) },
                        Event::Setpoint { stamp_ns, setpoint: tick.desired },
                        Event::ControlA { stamp_ns, control: tick.control[0] },
                        Event::ControlB { stamp_ns, control: tick.control[1] },
                        Event::TruthLowestPoint { stamp_ns, point: tick.truth.lowest_point },
                        Event::TruthPositionA { stamp_ns, position: f.true_position[0] },
                        Event::TruthPositionB { stamp_ns, position: f.true_position[1] },
                    ]);
                }
            }
            Err(SimError::Diverged { t }) => {
                self.outcome.diverged_at_s = Some(t);
                self.done = true;
            }
            Err(e) => {
                self.outcome.stopped = Some(e.to_string());
                self.done = true;
            }
        }
    }
}

impl Source for SimSource {
    fn next_event(&mut self) -> Option<Result<Event, SourceError>> {
        loop {
            if let Some(e) = self.queue.pop_front() {
                return Some(Ok(e));
            }
            if self.done || self.sim.time() >= self.duration_s {
                self.done = true;
                return None;
            }
            self.advance();
        }
    }

    /// Simulated milliseconds of the flight's.
    fn progress(&self) -> (u64, Option<u64>) {
        ((self.sim.time() * 1e3) as u64, Some((self.duration_s * 1e3) as u64))
    }
}

/// The replay configuration of a flight of `plan`: `base`'s (the
/// recording's), with the plan's cable and gains, its own setpoints as the
/// reference, its epoch as t0, and its load.
pub fn flight_config(base: &ReplayConfig, plan: &FlightPlan) -> ReplayConfig {
    let mut step = base.step;
    step.cable = plan.scenario.cable;
    step.gains = plan.config.gains;
    ReplayConfig {
        step,
        association: base.association,
        reference: ReferenceSource::Logged,
        t0_ns: Some(plan.epoch_ns()),
        velocity_cutoff_hz: base.velocity_cutoff_hz,
        load: load_setting(&base.load, plan),
    }
}

/// The load the replay of a flight of `plan` hangs on the cable: the
/// recording's, re-weighed to the plan's load; the plan's own where the
/// recording had none.
fn load_setting(base: &LoadSetting, plan: &FlightPlan) -> LoadSetting {
    let Some(p) = plan.scenario.payload else { return LoadSetting::None };
    match *base {
        LoadSetting::Known { load, from_s, until_s, in_controller } => {
            LoadSetting::Known { load: Load { mass: p.mass_kg, ..load }, from_s, until_s, in_controller }
        }
        _ => {
            let from_s = match p.pickup {
                Pickup::AtTime { time_s } if time_s > 0.0 => Some(time_s),
                _ => None,
            };
            LoadSetting::Known { load: Load { mass: p.mass_kg, hook: Hook::Sliding }, from_s, until_s: None, in_controller: p.known_to_controller }
        }
    }
}

/// Fly `plan` with `seed` into `sinks` (replayed with `cfg`, see
/// [`flight_config`]); `progress` gets the simulated milliseconds flown so far.
pub fn fly(
    plan: &FlightPlan,
    seed: u64,
    cfg: &ReplayConfig,
    sinks: &mut [&mut dyn Sink],
    progress: &mut dyn FnMut(u64),
) -> Result<(FlightOutcome, RunSummary), ReplayError> {
    let mut source = match SimSource::new(plan, seed) {
        Ok(s) => s,
        // A reference the candidate's cable cannot fly from the start: a result, not bad input.
        Err(e @ SimError::Reference { .. }) => return Ok((FlightOutcome { stopped: Some(e.to_string()), ..FlightOutcome::default() }, RunSummary::default())),
        Err(e) => return Err(SourceError(e.to_string()).into()),
    };
    let mut on_batch = |done: u64, _total: Option<u64>| {
        progress(done);
        ControlFlow::Continue(())
    };
    let summary = run(&mut source, cfg, sinks, &mut on_batch)?;
    Ok((source.outcome(), summary))
}
