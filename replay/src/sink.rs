//! The consumer side of the frame stream.

use crate::{Frame, Skip};

/// Why a sink failed. The message names the file or stream involved.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SinkError(pub String);

/// Consumes frames one at a time (a push model, as ripgrep's `Sink`).
/// The source drives; an error stops the run without `finish`.
pub trait Sink {
    /// Called once per frame, in stamp order.
    fn push(&mut self, frame: &Frame) -> Result<(), SinkError>;
    /// Called for each message or sample the replay skipped (NaN pose, no
    /// bracketing B, span at the cable length …), in stream order, between
    /// the frames around it. Skipped samples never reach `push`, so they stay
    /// out of the statistics; a sink that reports dropouts counts them here.
    fn skipped(&mut self, skip: &Skip) -> Result<(), SinkError> {
        let _ = skip;
        Ok(())
    }
    /// Called once after the last frame.
    fn finish(&mut self) -> Result<(), SinkError> {
        Ok(())
    }
}
