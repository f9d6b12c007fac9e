//! A flight that follows nothing: no trajectory, no planner's setpoints
//! (a manual flight, a planner that publishes nothing). Recording and the
//! estimate of the cable need only the poses and the cable, so the flight
//! is recorded, estimated and published all the same; there are no errors
//! to compute.
//!
//! The replay engine steps a sample against a desired catenary, so the run
//! is given [`Hold`], a catenary at rest that every cable can hang, and
//! nothing of it leaves the run: the source logs no `/catenary/setpoint`,
//! the log sink writes no desired lowest point and no quadrotor setpoints
//! ([`crate::log_sink::LogSink::without_desired`]), publishing reads the
//! estimate only, and the caller's sinks (the Rerun scene) see each frame
//! through [`Unreferenced`]: its desired is its own estimate, its errors
//! are zero, and its quadrotor setpoints and controls the placeholders of
//! their `Default`.

use catenary::{CatenarySetpoint, Reference, Vec3};
use replay::{Errors, Flow, Frame, Needs, RunSummary, Sink, SinkError, Skip};

/// The name a flight that follows nothing gives its reference (the log's `reference`).
pub const NO_REFERENCE: &str = "none";

/// The catenary the run steps against when the flight follows nothing:
/// at rest, at the origin, half as wide as the cable is long.
#[derive(Debug, Clone, Copy)]
pub struct Hold {
    setpoint: CatenarySetpoint,
}

impl Hold {
    /// For a cable of `length` metres.
    pub fn new(length: f64) -> Hold {
        Hold { setpoint: CatenarySetpoint { lowest_point: Vec3::zeros(), half_span: 0.25 * length, ..Default::default() } }
    }
}

impl Reference for Hold {
    fn setpoint(&self, _t: f64) -> CatenarySetpoint {
        self.setpoint
    }
    fn duration(&self) -> Option<f64> {
        None
    }
    fn name(&self) -> &str {
        NO_REFERENCE
    }
}

/// The caller's sinks of a flight that follows nothing; see the module doc.
/// When `following` is true (the flight follows a reference) every call is
/// handed on as it is.
pub struct Unreferenced<'a, S: ?Sized> {
    inner: &'a mut S,
    following: bool,
}

impl<'a, S: Sink + ?Sized> Unreferenced<'a, S> {
    pub fn new(inner: &'a mut S, following: bool) -> Self {
        Unreferenced { inner, following }
    }
}

/// `f` as a frame of a flight that follows nothing.
fn unreferenced(f: &Frame) -> Frame {
    let mut frame = f.clone();
    frame.desired = f.estimate.as_setpoint();
    frame.errors = Errors::default();
    (frame.setpoint_a, frame.setpoint_b) = Default::default();
    (frame.control_a, frame.control_b) = Default::default();
    frame
}

impl<S: Sink + ?Sized> Sink for Unreferenced<'_, S> {
    fn needs(&self) -> Needs {
        self.inner.needs()
    }
    fn expect_frames(&mut self, frames: u64) {
        self.inner.expect_frames(frames)
    }
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        if self.following { self.inner.push(frame) } else { self.inner.push(&unreferenced(frame)) }
    }
    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        self.inner.skipped(skip)
    }
    fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
        self.inner.finish(summary)
    }
}

#[cfg(test)]
mod tests {
    use catenary::Catenary;

    use super::*;

    /// Every cable hangs the held catenary, with or without a load on it.
    #[test]
    fn every_cable_can_hang_the_held_catenary() {
        for length in [0.1, 1.0, 2.0, 10.0] {
            let cable = Catenary { length, mass: 0.05 };
            let hold = Hold::new(length).setpoint(3.0);
            assert!(catenary::check_setpoint(&cable, &hold).is_ok(), "ℓ = {length}");
            assert!(catenary::map_setpoint(&cable, &hold).is_ok(), "ℓ = {length}");
            for mass in [0.01, 0.1, 1.0] {
                assert!(catenary::map_setpoint_loaded(&cable, mass, &hold).is_ok(), "ℓ = {length}, load {mass} kg");
            }
        }
    }
}
