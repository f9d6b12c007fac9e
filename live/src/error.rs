//! Why a live flight could not be made; each names its topic, graph or file.

use std::path::PathBuf;

use crate::transport::TransportError;

/// Why a live recording (or `play`) could not be made.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The transport's own line: it names where (`ROS 2 domain 7`) and what.
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(
        "{flag} {body}: in no sample of /tf, /tf_static (tf2_msgs/msg/TFMessage child frames) or /poses (motion_capture_tracking_interfaces/msg/NamedPoseArray names) on {on} after {waited_s} s"
    )]
    NoBody { flag: &'static str, body: String, on: String, waited_s: f64 },
    #[error("{}: {source}", path.display())]
    Log {
        path: PathBuf,
        #[source]
        source: record::RecordError,
    },
    #[error(transparent)]
    Replay(#[from] replay::ReplayError),
}
