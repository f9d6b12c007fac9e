//! The replay engine: turns a flight log into a stream of frames by rerunning
//! the estimator and the controller on each mocap sample, and the sinks that
//! consume those frames (the Rerun scene among them).
//!
//! Data flow: source (log reader, foreign bag) → [`Sample`] → replay step →
//! [`Frame`] → [`Sink`]s. No sink knows where frames come from; no source
//! knows where they go.
//!
//! - [`associate`]: A's stamps as the sample clock, B interpolated to them;
//! - [`step`]: the pure replay step (estimator, mapping, controller, errors);
//! - [`uncertainty`], [`noise`]: the lowest point's covariance, and the mocap
//!   noise measured from the pose streams;
//! - [`load`]: a known load on the cable, or one found from the force balance;
//! - [`run`]: the streaming loop over a [`Source`] into the sinks;
//! - [`skip`]: bad samples, counted per reason and reported to the sinks;
//! - [`log_source`]: a flight log or foreign bag as a source;
//! - [`mcap_sink`]: `--mcap`, the replay written back as a flight log;
//! - [`regress`]: re-run vs logged controller outputs;
//! - [`closed_loop`]: a recorded flight flown again in the simulator, as a
//!   source ([`SimSource`]), and what the replay of the recording tells it
//!   ([`FlightProbe`]).

pub mod associate;
pub mod closed_loop;
pub mod event;
pub mod frame;
pub mod load;
pub mod log_source;
pub mod mcap_sink;
pub mod noise;
pub mod reference;
pub mod regress;
#[cfg(feature = "rerun")]
pub mod rerun;
pub mod run;
pub mod sink;
pub mod skip;
pub mod step;
pub mod synthetic;
pub mod uncertainty;
pub mod velocity;

pub use associate::{AssociationConfig, Associator};
pub use closed_loop::{FlightOutcome, FlightProbe, SimSource, flight_config, fly};
pub use event::{Event, IterSource, Source, SourceError};
pub use frame::{Errors, Frame, LowestPointUncertainty, MeasuredNoise, Pose, Sample, Truth};
pub use load::{FrameLoad, LoadEstimator, LoadSetting};
pub use log_source::LogSource;
pub use mcap_sink::McapSink;
pub use reference::ReferenceSource;
pub use regress::{RegressionReport, RegressionSink};
pub use run::{ReplayConfig, ReplayError, RunSummary, run};
pub use sink::{Sink, SinkError};
pub use skip::{Skip, SkipCounts, SkipReason};
pub use step::{StepParams, Velocities, replay_step, replay_step_in_place};
pub use uncertainty::UncertaintyParams;
pub use velocity::VelocityEstimator;
