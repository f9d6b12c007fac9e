//! A sink that keeps everything a replay hands out, for the tests.

use replay::{CONTINUE, Flow, Frame, RunSummary, Sink, SinkError, Skip};

/// Keeps what the replay hands out.
#[derive(Default)]
pub struct Collect {
    pub frames: Vec<Frame>,
    pub skips: Vec<Skip>,
    pub finished: bool,
}

impl Sink for Collect {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        self.frames.push(f.clone());
        Ok(CONTINUE)
    }
    fn skipped(&mut self, s: &Skip) -> Result<Flow, SinkError> {
        self.skips.push(*s);
        Ok(CONTINUE)
    }
    fn finish(&mut self, _summary: &RunSummary) -> Result<(), SinkError> {
        self.finished = true;
        Ok(())
    }
}
