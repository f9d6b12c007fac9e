//! Live flights: the network as a replay source, and the estimate
//! published back, over any [`Transport`]; ROS 2's DDS ([`dds`], with no
//! ROS installation) is the one the binary flies with.
//!
//! A live flight is a replay whose source is the network (`shared/design.md`):
//!
//! ```text
//! Transport ─► Inlet (bounded, never blocks) ─► LiveSource ─► replay::run ─► LogSink (the log)
//!  /cf1/pose     drops counted                  decode, log raw       │     PublishSink (--publish)
//!  /cf2/pose                                    poses + setpoints     └───► the caller's sinks (Rerun)
//! ```
//!
//! - [`transport`]: what the flight needs of the network ([`Transport`]),
//!   and nothing of how it is carried;
//! - [`dds`]: ROS 2's DDS as a transport: the RustDDS participant pinned to
//!   the chosen interfaces ([`dds::discovery`], [`dds::static_peers`]), the
//!   readers (best-effort: they match best-effort and reliable publishers),
//!   the wait for the topics, and the writers;
//! - [`names`]: ROS 2's names on DDS (`rt/<topic>`, `pkg::msg::dds_::Type_`),
//!   and the topic names a ROS 2 graph accepts;
//! - [`inlet`]: the bounded hand-over from the network side;
//! - [`sample`]: one sample's bytes decoded (the fuzzed path);
//! - [`source`]: [`LiveSource`], the replay source that also logs what came;
//! - [`log_sink`]: each frame's estimate into the log;
//! - [`publish`]: each frame's estimate into the graph (`--publish`);
//! - [`latency`]: arrival → publication, per frame;
//! - [`recording`]: [`record`], the whole flight; [`report`], what it did;
//! - [`planner`]: the lab planner's setpoints and the desired catenary between them;
//! - [`unreferenced`]: a flight that follows nothing, estimated all the same;
//! - [`play`]: a log's poses published at their recorded pace (`catbench play --ros2`).
//!
//! DDS (RustDDS) lives here (in [`dds`] alone) and in the binary only, so
//! no other crate builds it.

pub mod bodies;
pub mod dds;
pub mod error;
pub mod inlet;
pub mod latency;
pub mod log_sink;
pub mod names;
pub mod planner;
pub mod play;
pub mod publish;
pub mod recording;
pub mod report;
pub mod sample;
pub mod source;
pub mod transport;
pub mod unreferenced;

pub use dds::{Dds, Discovery, DiscoveryError, Range};
pub use error::LiveError;
pub use recording::{LiveOptions, record};
pub use report::LiveReport;
pub use source::{Ended, LiveSource, SourceCounts};
pub use transport::{Subscription, Transport, TransportError, Writer};
