//! The catbench flight-log format on MCAP: ROS 2 messages in CDR with embedded
//! `ros2msg` schemas (profile `ros2`), a non-blocking recorder, a streaming
//! truncation-tolerant reader, recovery of damaged logs, and importers for
//! ROS 2 bags and OptiTrack Motive CSV. The format is specified in
//! `docs/FORMAT.md`.
//!
//! # API for other crates
//!
//! Recording (the simulator, a live loop):
//! ```no_run
//! use record::{msg, topics, Params, Recorder, RecorderOptions};
//! let mut params = Params::new();
//! params.cable_length = Some(2.0);
//! params.cable_mass = Some(0.056);
//! let rec = Recorder::create("flight.mcap", &params, RecorderOptions::default())?;
//! let pose = msg::PoseStamped { header: msg::Header::new(1_000, topics::WORLD_FRAME), ..Default::default() };
//! rec.log_pose_a(&pose, 1_000)?;            // never blocks; Logged::Dropped if the queue is full
//! rec.log(topics::SIM_POSE_A, &pose, 1_000)?; // any topic, any RosMessage
//! let stats = rec.finish()?;                 // summary + indexes; counts written/dropped/flushes
//! # Ok::<(), record::RecordError>(())
//! ```
//! Reading (replay, info): [`FlightReader`] iterates [`Entry`]s — topic,
//! [`Stream`], log time, decoded [`Message`] — in file order, from a log, a
//! single foreign `.mcap` or a rosbag2 folder, tolerating damage
//! ([`FlightReader::damage`] says what was lost). [`FlightReader::params`]
//! gives the [`Params`] of the `catbench` metadata record. A [`TopicMap`]
//! maps foreign topics, `/tf` child frames or NamedPoseArray names onto
//! A's and B's pose streams. [`RawReader`] gives undecoded messages.
//!
//! Message types live in [`msg`] (with `From` conversions to and from the
//! `catenary` crate's setpoints, control outputs and estimates), their CDR in
//! [`cdr`], topic names in [`topics`].

pub mod bag1;
pub mod bodies;
pub mod cdr;
pub mod container;
mod convert;
pub mod db3;
#[cfg(test)]
mod documented;
pub mod error;
pub mod flight;
pub mod gaps;
pub mod import;
pub mod info;
pub mod input;
pub mod mcap;
pub mod motive;
pub mod msg;
pub mod order;
pub mod params;
pub mod recorder;
pub mod recover;
pub mod ros1;
mod source;
pub mod tf;
pub mod topics;
pub mod trajectory;
pub mod wire;
pub mod writer;

pub use container::{ChannelInfo, Container, Damage, Format, Probe, RawMessage, RawReader, detect};
pub use error::{RecordError, Result};
pub use flight::{Decoder, Entry, FlightReader, Message, StreamEntry};
pub use gaps::MocapGaps;
pub use import::{ImportReport, PoseSources, import};
pub use info::{Dropouts, LogInfo, TopicInfo, info};
pub use input::{FlightInput, Flights, flights, is_bag_folder};
pub use mcap::McapReader;
pub use msg::RosMessage;
pub use params::Params;
pub use recorder::{Logged, RecordStats, Recorder, RecorderOptions, now_ns};
pub use recover::{RecoverReport, recover};
pub use topics::{Stream, TopicMap};
pub use writer::{LogWriter, SchemaSpec, WriterOptions};
