//! A sink that keeps everything a replay hands out, for the replay tests.

#![allow(dead_code)]

use replay::{Frame, Sink, SinkError, Skip};

/// Keeps what the replay hands out.
#[derive(Default)]
pub struct Collect {
    pub frames: Vec<Frame>,
    pub skips: Vec<Skip>,
    pub finished: bool,
}

impl Sink for Collect {
    fn push(&mut self, f: &Frame) -> Result<(), SinkError> {
        self.frames.push(f.clone());
        Ok(())
    }
    fn skipped(&mut self, s: &Skip) -> Result<(), SinkError> {
        self.skips.push(*s);
        Ok(())
    }
    fn finish(&mut self) -> Result<(), SinkError> {
        self.finished = true;
        Ok(())
    }
}
