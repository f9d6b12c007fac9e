//! The replay engine: turns a flight log into a stream of frames by rerunning
//! the estimator and the controller on each mocap sample, and the sinks that
//! consume those frames (the Rerun scene among them).
//!
//! Data flow: source (log reader, foreign bag) → [`Sample`] → replay step →
//! [`Frame`] → [`Sink`]s. No sink knows where frames come from; no source
//! knows where they go.
//!
//! - [`sink`]: the [`Sink`] trait (stop without failing, `finish` with the
//!   [`RunSummary`], composable); [`error`]: source and sink errors with causes;
//! - [`associate`]: A's stamps as the sample clock, B interpolated to them;
//! - [`step`]: the pure replay step (estimator, mapping, controller, errors);
//! - [`uncertainty`], [`noise`]: the lowest point's covariance, and the mocap
//!   noise measured from the pose streams;
//! - [`load`]: a known load on the cable, or one found from the force balance;
//! - [`run`]: the streaming loop over a [`Source`] into the sinks;
//! - [`flight`]: a flight opened with the CLI's defaults ([`Flight::open`]:
//!   the log's metadata under the caller's [`Overrides`]), and its run;
//! - [`skip`]: bad samples, counted per reason and reported to the sinks;
//!   [`given_up`]: the warning when a run gives up more than 1 % of A's
//!   samples, with what it saw ([`cadence`]: the pose streams' gaps);
//! - [`stamps`]: header stamps or log times (`--stamps`), per stream;
//! - [`log_source`]: a flight log or foreign bag as a source;
//! - [`mcap_sink`]: `--mcap`, the replay written back as a flight log;
//! - [`cable`]: the drawn cable of a frame (the Rerun strip, the `--mcap`
//!   curve and `/catenary/marker`, a live publisher's [`cable::cable_marker`]).
//!
//! Where a sink lives: here when it writes the frames back out as data for
//! another tool (the MCAP log, the Rerun scene); in `analysis` when it
//! reduces them to numbers or documents (statistics, tables, reports,
//! controller regression).

pub mod associate;
pub mod cable;
pub mod cadence;
pub mod config;
pub mod error;
pub mod event;
pub mod flight;
pub mod frame;
pub mod given_up;
pub mod load;
pub mod log_source;
pub mod mcap_sink;
pub mod noise;
pub mod reference;
#[cfg(feature = "rerun")]
pub mod rerun;
pub mod run;
pub mod sink;
pub mod skip;
pub mod stamps;
pub mod step;
pub mod uncertainty;
pub mod velocity;

pub use associate::{AssociationConfig, Associator};
pub use error::{SinkError, SourceError};
pub use event::{Event, IterSource, Source};
pub use flight::{Flight, FlightError, GainOverrides, LoadChoice, Overrides};
pub use frame::{Errors, Frame, LowestPointUncertainty, MeasuredNoise, Pose, Sample, Truth};
pub use load::{FrameLoad, LoadEstimator, LoadSetting};
pub use log_source::LogSource;
pub use mcap_sink::McapSink;
/// The one mocap-gap detector (record's, as `catbench info` counts them).
pub use record::MocapGaps;
/// How a log was read in time ([`RunSummary::time_order`]).
pub use record::order::{OrderMethod, TimeOrder};
pub use reference::ReferenceSource;
pub use run::{ReplayConfig, ReplayError, RunSummary, Stop, run};
pub use sink::{CONTINUE, Flow, Needs, Sink};
pub use skip::{Skip, SkipCounts, SkipReason};
pub use stamps::{StampChoice, StampKind, StreamStamps};
pub use step::{StepParams, Velocities, replay_step, replay_step_in_place};
pub use uncertainty::UncertaintyParams;
pub use velocity::VelocityEstimator;
