//! The replay engine: turns a flight log into a stream of frames by rerunning
//! the estimator and the controller on each mocap sample, and the sinks that
//! consume those frames (the Rerun scene among them).
//!
//! Data flow: source (log reader, foreign bag) → [`Sample`] → replay step →
//! [`Frame`] → [`Sink`]s. No sink knows where frames come from; no source
//! knows where they go.

pub mod frame;
pub mod sink;

pub use frame::{Errors, Frame, Pose, Sample, Truth};
pub use sink::{Sink, SinkError};
