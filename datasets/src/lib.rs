//! Flights catbench can trust before a lab's own arrive: the closed-loop
//! simulator of the catenary robot and the paper's experiments as scenarios.
//!
//! - [`scenario`]: reference trajectories of the catenary ([`Reference`]: the
//!   paper's `flower`, `line`, `umbrella`, a `hover`, and CSV files) and the
//!   [`Scenario`] descriptions with the paper's cable, quadrotor and payload
//!   parameters.

pub mod error;
pub mod scenario;

pub use error::ScenarioError;
pub use scenario::{
    builtin, CableKind, CsvReference, Flower, Hover, Line, MinSnap, Payload, Reference, Scenario, Umbrella,
    BUILTIN_NAMES,
};
