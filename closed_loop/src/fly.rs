//! A flight plan flown through the replay engine.
//!
//! [`SimSource`] is a [`replay::Source`] over the simulator: each control
//! tick becomes the events a log of it would hold (mocap poses, the
//! setpoint, the controls, the truth), on the log's time base, so the
//! simulated flight goes through [`replay::run`] exactly as a recorded one
//! does and its statistics are the replay's. A flight of a log that
//! `catbench simulate` wrote, with the log's seed, gives the log's frames
//! again. [`fly`] runs one plan with one seed into sinks, [`fly_seeds`]
//! several seeds in parallel; a flight that diverges or cannot be flown
//! ends early and says so in its [`FlightOutcome`] rather than failing.

use std::collections::VecDeque;
use std::ops::ControlFlow;

use catenary::{Hook, Load};
use datasets::{Pickup, SimCounters, SimError, Simulator};
use rayon::prelude::*;
use replay::{Event, LoadSetting, Pose, ReferenceSource, ReplayConfig, ReplayError, RunSummary, Sink, Source, SourceError, run};

use crate::FlightPlan;

/// How a flown flight went: the simulator's counters and how it ended. The
/// one outcome type: the report reads it as it is ([`crate::SeedRun`]).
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
                        Event::Setpoint { stamp_ns, setpoint: Box::new(tick.desired) },
                        Event::ControlA { stamp_ns, control: Box::new(tick.control[0]) },
                        Event::ControlB { stamp_ns, control: Box::new(tick.control[1]) },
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
pub fn fly<S: Sink + ?Sized>(
    plan: &FlightPlan,
    seed: u64,
    cfg: &ReplayConfig,
    sinks: &mut S,
    progress: &mut dyn FnMut(u64),
) -> Result<(FlightOutcome, RunSummary), ReplayError> {
    let mut source = match SimSource::new(plan, seed) {
        Ok(s) => s,
        // A reference the candidate's cable cannot fly from the start: a result, not bad input.
        Err(e @ SimError::Reference { .. }) => return Ok((FlightOutcome { stopped: Some(e.to_string()), ..FlightOutcome::default() }, RunSummary::default())),
        Err(e) => return Err(SourceError::wrap(e).into()),
    };
    let mut on_batch = |done: u64, _total: Option<u64>| {
        progress(done);
        ControlFlow::Continue(())
    };
    let summary = run(&mut source, cfg, sinks, &mut on_batch)?;
    Ok((source.outcome(), summary))
}

/// [`fly`] `plan` with each of `seeds` in parallel (rayon), each into the
/// sinks `make(k)` makes for the k-th seed, replayed with
/// [`flight_config`]`(base, plan)`; `progress` gets the simulated
/// milliseconds as they are flown, from every flight.
pub fn fly_seeds<S, F>(
    plan: &FlightPlan,
    base: &ReplayConfig,
    seeds: &[u64],
    make: F,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<(FlightOutcome, S)>, ReplayError>
where
    S: Sink + Send,
    F: Fn(usize) -> S + Sync,
{
    seeds
        .par_iter()
        .enumerate()
        .map(|(k, &seed)| {
            let cfg = flight_config(base, plan);
            let mut sinks = make(k);
            let mut shown = 0u64;
            let (outcome, _) = fly(plan, seed, &cfg, &mut sinks, &mut |ms| {
                progress(ms.saturating_sub(shown));
                shown = shown.max(ms);
            })?;
            progress(((plan.duration_s * 1e3) as u64).saturating_sub(shown));
            tracing::debug!(seed, ?outcome, "flown");
            Ok((outcome, sinks))
        })
        .collect()
}
