//! Live flights over ROS 2's DDS, with no ROS installation: the network as
//! a replay source, and the estimate published back.
//!
//! A live flight is a replay whose source is the network (`shared/design.md`):
//!
//! ```text
//! DDS readers ─► Inlet (bounded, never blocks) ─► LiveSource ─► replay::run ─► LogSink (the log)
//!   rt/cf1/pose     drops counted                  decode, log raw       │     PublishSink (--publish)
//!   rt/cf2/pose                                    poses + setpoints     └───► the caller's sinks (Rerun)
//! ```
//!
//! - [`names`]: ROS 2's names on DDS (`rt/<topic>`, `pkg::msg::dds_::Type_`);
//! - [`discovery`]: `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_STATIC_PEERS`;
//! - [`dds`]: the RustDDS participant pinned to the chosen interfaces, the
//!   readers (best-effort: they match best-effort and reliable publishers),
//!   the wait for the topics, and the publisher;
//! - [`static_peers`]: `ROS_STATIC_PEERS` contacted (a relay of the participant's own announcements);
//! - [`inlet`]: the bounded hand-over from the network side;
//! - [`sample`]: one sample's bytes decoded (the fuzzed path);
//! - [`source`]: [`LiveSource`], the replay source that also logs what came;
//! - [`log_sink`]: each frame's estimate into the log;
//! - [`latency`]: arrival → publication, per frame;
//! - [`recording`]: [`record`], the whole flight;
//! - [`planner`]: the lab planner's setpoints and the desired catenary between them;
//! - [`play`]: a log's poses published at their recorded pace (`catbench play --ros2`).
//!
//! DDS (RustDDS) lives here and in the binary only, so no other crate
//! builds it.

pub mod bodies;
pub mod dds;
pub mod discovery;
pub mod inlet;
pub mod latency;
pub mod log_sink;
pub mod names;
pub mod planner;
pub mod play;
pub mod recording;
pub mod sample;
pub mod source;
pub mod static_peers;

pub use discovery::{Discovery, DiscoveryError, Range};
pub use recording::{LiveError, LiveOptions, LiveReport, record};
pub use source::{Ended, LiveSource, SourceCounts};
