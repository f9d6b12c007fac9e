//! A sink that keeps everything a replay hands out, for the tests.

use replay::{CONTINUE, Flow, Frame, Needs, RunSummary, Sink, SinkError, Skip};

/// Keeps what the replay hands out.
pub struct Collect {
    pub frames: Vec<Frame>,
    pub skips: Vec<Skip>,
    pub finished: bool,
    /// What it says it reads (default: everything).
    pub needs: Needs,
}

impl Default for Collect {
    fn default() -> Self {
        Collect { frames: Vec::new(), skips: Vec::new(), finished: false, needs: Needs::ALL }
    }
}

impl Collect {
    /// A sink that says it reads `needs`.
    pub fn reading(needs: Needs) -> Self {
        Collect { needs, ..Default::default() }
    }
}

impl Sink for Collect {
    fn needs(&self) -> Needs {
        self.needs
    }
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
