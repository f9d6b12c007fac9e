//! Flights catbench can trust before a lab's own arrive: the closed-loop
//! simulator of the catenary robot and the paper's experiments as scenarios.
//!
//! - [`scenario`]: reference trajectories of the catenary ([`Reference`]: the
//!   paper's `flower`, `line`, `umbrella`, `transport`, a `hover`, and CSV files) and the
//!   [`Scenario`] descriptions with the paper's cable, quadrotor and payload
//!   parameters.
//! - [`sim`]: the closed-loop [`Simulator`] (Newton–Euler + RK4, the cable's
//!   catenary force, mocap noise/latency/dropouts, the paper's controller and
//!   the online estimator) configured by [`SimConfig`].
//! - [`log`]: [`simulate_to_log`] records a simulated flight through the
//!   `record` crate's recorder, ground truth on `/sim/…`.
//!
//! The closed loop (a recorded flight flown again with other gains, cable or
//! load) is the `closed-loop` crate's, above this one and the replay engine.

pub mod error;
pub mod log;
pub mod scenario;
pub mod sim;

pub use error::{ScenarioError, SimError};
pub use log::{LoadTimes, LogOptions, Progress, SimSummary, load_times, simulate_to_log};
pub use scenario::{
    BUILTIN_NAMES, CableKind, CsvReference, Flower, Hover, Line, MinSnap, Payload, Pickup, Reference, Scenario, Stand, Transport, Umbrella, builtin,
};
pub use sim::config::SimConfig;
pub use sim::{ControlTick, SimCounters, Simulator, Start};
