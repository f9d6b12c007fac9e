//! The consumer side of the frame stream, after ripgrep's grep-searcher
//! `Sink`: the replay loop drives, a sink may say "stop" without failing
//! ([`ControlFlow::Break`]: Ctrl-C, enough frames, a closed viewer), and
//! every sink is told how the run ended ([`Sink::finish`] with the
//! [`RunSummary`]), whether it ran to the end of the source or was stopped.
//! An *error* from a sink stops the run without `finish`.
//!
//! Sinks compose: `&mut S`, `Box<S>`, `Option<S>` (absent: takes nothing),
//! slices, arrays, `Vec`s and tuples of sinks are sinks, so a command hands
//! the run one value, `(&mut stats, table.as_mut(), rerun.as_mut())`, in
//! place of an if-let chain.

use std::ops::ControlFlow;

use crate::{Frame, RunSummary, SinkError, Skip};

/// What a sink says after each frame or skip: go on, or stop the run here
/// (not an error: the run still finishes every sink).
pub type Flow = ControlFlow<()>;

/// Go on.
pub const CONTINUE: Flow = ControlFlow::Continue(());

/// The parts of a frame a sink reads, beyond what every frame has (the
/// sample, the estimate with its uncertainty, the desired setpoint and the
/// errors). The replay computes a part only if some sink reads it; a part
/// no sink reads is left at its default. A sink that does not say reads
/// everything.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    /// The mapped quadrotor setpoints and the re-run controller's outputs
    /// (`setpoint_a/b`, `control_a/b`), with the velocity filter they take.
    pub control: bool,
    /// B's attitude at A's stamp (`sample.pose_b.orientation`), by slerp
    /// between the two B samples around it. Unread, it is that of the B
    /// sample at or before the stamp (no slerp: an `acos` and two `sin`s per
    /// sample). The estimate reads positions only; the controller reads
    /// thrust, not attitude, so `control` does not imply it.
    pub attitude: bool,
}

impl Needs {
    /// Every part of the frame.
    pub const ALL: Needs = Needs { control: true, attitude: true };
    /// What every frame has, and nothing more.
    pub const ESTIMATE: Needs = Needs { control: false, attitude: false };

    /// What either of two sinks reads.
    pub fn or(self, other: Needs) -> Needs {
        Needs { control: self.control || other.control, attitude: self.attitude || other.attitude }
    }
}

/// Consumes frames one at a time (a push model, as ripgrep's `Sink`).
pub trait Sink {
    /// The parts of a frame this sink reads, asked once before the first
    /// frame. The default, everything, is always correct; a sink that reads
    /// less says so and the run skips the rest (statistics alone need no
    /// controller).
    fn needs(&self) -> Needs {
        Needs::ALL
    }

    /// A hint, given at most once and before the first frame, when the
    /// source can tell: about how many frames the run will hand out
    /// (extrapolated from how far into the source its first batch reached).
    /// A sink that keeps a value per frame may reserve room for them: a
    /// 1-hour flight keeps 432,000 per series, and growing them by doubling
    /// copies them and faults their pages in twice. The hint may be off
    /// either way, or absurd (it rests on a file's own message count), so
    /// reserve with a cap and `try_reserve`.
    fn expect_frames(&mut self, frames: u64) {
        let _ = frames;
    }

    /// Called once per frame, in stamp order. `Ok(Break)` stops the run
    /// after this frame: no more frames, then [`Sink::finish`] for all.
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError>;

    /// Called for each message or sample the replay skipped (NaN pose, no
    /// bracketing B, span at the cable length …), in stream order, between
    /// the frames around it. Skipped samples never reach `push`, so they stay
    /// out of the statistics; a sink that reports dropouts counts them here.
    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        let _ = skip;
        Ok(CONTINUE)
    }

    /// Called once at the end, with the run's counts, whether the source
    /// ended or the run was stopped (`summary.stop` says which).
    fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
        let _ = summary;
        Ok(())
    }
}

/// `$ty` is a sink by handing every call to `$inner` (a reborrow or a slice).
macro_rules! forward_sink {
    ([$($generics:tt)*] $ty:ty, |$this:ident| $inner:expr) => {
        impl<$($generics)*> Sink for $ty {
            fn needs(&self) -> Needs {
                let $this = self;
                $inner.needs()
            }
            fn expect_frames(&mut self, frames: u64) {
                let $this = self;
                $inner.expect_frames(frames)
            }
            fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
                let $this = self;
                $inner.push(frame)
            }
            fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
                let $this = self;
                $inner.skipped(skip)
            }
            fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
                let $this = self;
                $inner.finish(summary)
            }
        }
    };
}

forward_sink!([S: Sink + ?Sized] &mut S, |s| (**s));
forward_sink!([S: Sink + ?Sized] Box<S>, |s| (**s));

/// An output that was not asked for takes nothing and never stops the run.
impl<S: Sink> Sink for Option<S> {
    fn needs(&self) -> Needs {
        self.as_ref().map_or(Needs::ESTIMATE, S::needs)
    }
    fn expect_frames(&mut self, frames: u64) {
        if let Some(s) = self.as_mut() {
            s.expect_frames(frames);
        }
    }
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        self.as_mut().map_or(Ok(CONTINUE), |s| s.push(frame))
    }
    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        self.as_mut().map_or(Ok(CONTINUE), |s| s.skipped(skip))
    }
    fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
        self.as_mut().map_or(Ok(()), |s| s.finish(summary))
    }
}

/// Every sink of a fan-out sees the same frames: each is handed the frame,
/// and the run stops after it if any of them said stop.
fn fan_out<'a, S: Sink + 'a>(sinks: impl IntoIterator<Item = &'a mut S>, mut f: impl FnMut(&mut S) -> Result<Flow, SinkError>) -> Result<Flow, SinkError> {
    let mut flow = CONTINUE;
    for sink in sinks {
        if f(sink)?.is_break() {
            flow = ControlFlow::Break(());
        }
    }
    Ok(flow)
}

impl<S: Sink> Sink for [S] {
    fn needs(&self) -> Needs {
        self.iter().fold(Needs::ESTIMATE, |n, s| n.or(s.needs()))
    }
    fn expect_frames(&mut self, frames: u64) {
        self.iter_mut().for_each(|s| s.expect_frames(frames));
    }
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        fan_out(self.iter_mut(), |s| s.push(frame))
    }
    fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
        fan_out(self.iter_mut(), |s| s.skipped(skip))
    }
    fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
        self.iter_mut().try_for_each(|s| s.finish(summary))
    }
}

forward_sink!([S: Sink, const N: usize] [S; N], |s| s[..]);
forward_sink!([S: Sink] Vec<S>, |s| s[..]);

/// Tuples of sinks of different types fan out in order.
macro_rules! tuple_sink {
    ($($s:ident . $i:tt),+) => {
        impl<$($s: Sink),+> Sink for ($($s,)+) {
            fn needs(&self) -> Needs {
                Needs::ESTIMATE $( .or(self.$i.needs()) )+
            }
            fn expect_frames(&mut self, frames: u64) {
                $( self.$i.expect_frames(frames); )+
            }
            fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
                let mut flow = CONTINUE;
                $( if self.$i.push(frame)?.is_break() { flow = ControlFlow::Break(()); } )+
                Ok(flow)
            }
            fn skipped(&mut self, skip: &Skip) -> Result<Flow, SinkError> {
                let mut flow = CONTINUE;
                $( if self.$i.skipped(skip)?.is_break() { flow = ControlFlow::Break(()); } )+
                Ok(flow)
            }
            fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
                $( self.$i.finish(summary)?; )+
                Ok(())
            }
        }
    };
}

tuple_sink!(A.0, B.1);
tuple_sink!(A.0, B.1, C.2);
tuple_sink!(A.0, B.1, C.2, D.3);
tuple_sink!(A.0, B.1, C.2, D.3, E.4);
tuple_sink!(A.0, B.1, C.2, D.3, E.4, F.5);
tuple_sink!(A.0, B.1, C.2, D.3, E.4, F.5, G.6);
tuple_sink!(A.0, B.1, C.2, D.3, E.4, F.5, G.6, H.7);

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts what it is handed; stops after `stop_after` frames.
    #[derive(Default)]
    struct Count {
        frames: u64,
        finished: Option<u64>,
        stop_after: Option<u64>,
    }

    impl Sink for Count {
        fn push(&mut self, _: &Frame) -> Result<Flow, SinkError> {
            self.frames += 1;
            Ok(if self.stop_after.is_some_and(|n| self.frames >= n) { ControlFlow::Break(()) } else { CONTINUE })
        }
        fn finish(&mut self, summary: &RunSummary) -> Result<(), SinkError> {
            self.finished = Some(summary.frames);
            Ok(())
        }
    }

    #[test]
    fn a_fan_out_hands_every_sink_the_frame_and_stops_if_any_says_so() {
        let frame = Frame::default();
        let (mut a, mut b) = (Count::default(), Count { stop_after: Some(2), ..Default::default() });
        let mut absent: Option<Count> = None;
        let mut all = (&mut a, &mut b, &mut absent);
        assert!(all.push(&frame).unwrap().is_continue());
        assert!(all.push(&frame).unwrap().is_break());
        all.finish(&RunSummary { frames: 2, ..Default::default() }).unwrap();
        assert_eq!((a.frames, b.frames), (2, 2));
        assert_eq!((a.finished, b.finished), (Some(2), Some(2)));
        let mut boxed: Vec<Box<dyn Sink>> = vec![Box::new(Count { stop_after: Some(1), ..Default::default() }), Box::new(Count::default())];
        assert!(Sink::push(&mut boxed, &frame).unwrap().is_break());
    }
}
