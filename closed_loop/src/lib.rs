//! The closed loop (`catbench regress LOG --closed-loop`): a recorded flight
//! flown again in the simulator as a *baseline* (the log's own set-up) and a
//! *candidate* (other gains, cable or load), each over the same mocap-noise
//! seeds, every flight replayed by the engine and scored.
//!
//! It sits above the simulator (`datasets`), the replay engine (`replay`)
//! and the statistics (`analysis`), which know nothing of it.
//!
//! # The steps, in order
//!
//! 1. **The recording.** Its replay feeds a [`RecordingSinks`]: the
//!    statistics of the flight as recorded, a [`FlightProbe`] (the reference
//!    tracked, the first state, the mocap's rate, noise and dropouts, from
//!    [`record::MocapGaps`]), and the track for the report. It gives the
//!    [`Recording`]: what the log says about its flight.
//! 2. **The plans.** [`FlightPlan::baseline`] turns the recording into the
//!    scenario and simulator configuration that fly it again:
//!    - **a log `catbench simulate` wrote** (metadata `source = simulation`,
//!      with `epoch_ns` and `duration_s`) is re-created: the built-in
//!      scenario it names (or the reference given), its cable, masses, gains,
//!      load, seed, rates, noise, latency and dropouts, on its own time base
//!      and start. With the log's seed the simulator writes the same flight
//!      again, sample for sample;
//!    - **any other log** (a lab's flight, a foreign bag): its reference
//!      ([`LoggedReference`], or the one given) shifted so that the
//!      simulator's t = 0 is the first sample, the quadrotors starting where
//!      that sample has them, the mocap rate and noise as measured where the
//!      metadata has none, and stated defaults for the rest. Every value that
//!      was not in the log is listed as an [`Assumption`]: the sim-to-real
//!      gap is then only indicative.
//!
//!    [`Changes`] (other gains, cable or load) turn the baseline into the
//!    candidate ([`FlightPlan::with_changes`]), which flies the same
//!    reference from the same start.
//! 3. **The flights.** [`SimSource`] is the simulator as a
//!    [`replay::Source`]: a simulated flight goes through [`replay::run`]
//!    exactly as a recorded one does, so its statistics are the replay's.
//!    [`fly_arms`] flies both arms over the seeds in parallel; each flight
//!    is a [`SeedRun`] holding its [`FlightOutcome`] (a flight that diverges
//!    or cannot be flown ends early and says so: a result, not an error).
//! 4. **The report.** [`ClosedLoopReport::new`] scores them: per statistic
//!    each arm's mean and spread, the gap (recorded − baseline), the change
//!    (candidate − baseline, seed by seed) and the verdict ([`checks`]);
//!    [`table`] and [`html`] render it, [`ClosedLoopReport::to_json`] is the
//!    JSON.
//!
//! # Invariants
//!
//! - A simulated log flown again with its own seed gives its recorded
//!   frames back, frame for frame (`tests/it/from_log.rs`).
//! - The two arms fly the same seeds, in order; the change is taken seed by
//!   seed, so it is the change and not the noise.
//! - One outcome type ([`FlightOutcome`]) from the simulator to the JSON.
//! - Nothing here reads flags or files: the binary resolves them into
//!   [`Changes`] and the caller's [`Assumption`]s.

mod fly;
mod logged;
mod plan;
mod probe;
pub mod report;
mod session;

pub use fly::{FlightOutcome, SimSource, flight_config, fly, fly_seeds};
pub use logged::{LoggedReference, Shifted};
pub use plan::{
    Assumption, CableChange, Changes, DEFAULT_MOCAP_HZ, DEFAULT_MOCAP_LATENCY_S, DEFAULT_MOCAP_NOISE_M, FlightPlan, MeasuredMocap, RecordedReference,
    Recording, start_from,
};
pub use probe::{FlightProbe, START_VELOCITY_WINDOW_S};
pub use report::{ArmReport, ChangeReport, ClosedLoopReport, RunReport, SeedRun, Setup, checks, html, table};
pub use session::{Recorded, RecordingSinks, fly_arm, fly_arms, seeds};
