//! Association of the two mocap streams on A's sample clock.
//!
//! Each of A's header stamps becomes one sample. B's pose is interpolated to
//! it (position linearly, attitude by slerp) from the B samples at or around
//! the stamp, when they are at most `max_gap` apart. The logged setpoint (the
//! last at or before the stamp), the logged controller outputs (those with
//! exactly the stamp) and the simulator's truth (last at or before) are
//! attached.
//!
//! Streaming: only a small window is kept — the A samples waiting for B to
//! catch up, the B samples around them and the side messages not yet
//! matched — so memory stays flat over an hour-long flight. Messages that
//! break time order, repeat a stamp or carry a NaN are counted and dropped.
//!
//! On request ([`Associator::with_noise_meters`]) it also measures the mocap
//! noise of each raw pose stream ([`crate::noise`]), before B is
//! interpolated, and hands each sample the meters' values when it is formed:
//! the window then ends at the newest pose read, at most the association
//! horizon past the sample.

use std::collections::VecDeque;

use catenary::{CatenarySetpoint, ControlOutput, Vec3};
use nalgebra::UnitQuaternion;

use crate::cadence::{Cadence, PoseTimes};
use crate::event::Event;
use crate::noise::NoiseMeter;
use crate::skip::{Skip, SkipCounts, SkipReason};
use crate::{MeasuredNoise, Pose, Sample, Truth};

/// How the streams are associated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssociationConfig {
    /// Largest distance between the two B samples around an A stamp, ns.
    pub max_gap_ns: i64,
    /// How far A may run ahead of B before an A sample is given up as having
    /// no B after it, ns. Bounds the window when B stops.
    pub horizon_ns: i64,
}

impl Default for AssociationConfig {
    fn default() -> Self {
        AssociationConfig { max_gap_ns: 50_000_000, horizon_ns: 1_000_000_000 }
    }
}

/// What the associator hands on: a sample, or a skipped message.
// Samples move by value through the batches on purpose (boxing each would
// allocate per sample); skips are rare.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Associated {
    Sample(Sample),
    Skip(Skip),
}

/// Whether a pose is usable: every coordinate finite.
pub fn pose_is_finite(p: &Pose) -> bool {
    p.position.iter().all(|v| v.is_finite()) && p.orientation.coords.iter().all(|v| v.is_finite())
}

/// The pose between `p0` (at `t0_ns`) and `p1` (at `t1_ns`) at `t_ns`:
/// position linear, attitude by slerp (shortest arc). `t0_ns < t1_ns`.
pub fn interpolate_pose(t0_ns: i64, p0: &Pose, t1_ns: i64, p1: &Pose, t_ns: i64) -> Pose {
    let (alpha, position) = interpolate_position(t0_ns, p0, t1_ns, p1, t_ns);
    // try_slerp is None only when both attitudes are the same to rounding.
    let orientation = p0.orientation.try_slerp(&p1.orientation, alpha, 1e-12).unwrap_or(p0.orientation);
    Pose { position, orientation: UnitQuaternion::new_normalize(orientation.into_inner()) }
}

/// [`interpolate_pose`]'s position, with its weight of `p1`.
fn interpolate_position(t0_ns: i64, p0: &Pose, t1_ns: i64, p1: &Pose, t_ns: i64) -> (f64, Vec3) {
    let alpha = (t_ns - t0_ns) as f64 / (t1_ns - t0_ns) as f64;
    (alpha, p0.position + (p1.position - p0.position) * alpha)
}

/// Verdict on a stamp against those before it in the same stream.
#[allow(clippy::enum_variant_names)] // `OutOfOrder` reads as the verdict it is
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Order {
    Accept,
    Duplicate,
    OutOfOrder,
    /// The previous accepted stamp was a lone jump ahead: this one lies
    /// between it and its predecessor. The jump is dropped, this is kept.
    ReplacesJump,
}

/// Tracks time order of one stream, telling a lone forward jump (one bad
/// stamp) from a real gap by the stamp after it.
#[derive(Debug, Clone, Copy, Default)]
struct StampOrder {
    last: Option<i64>,
    before_last: Option<i64>,
}

impl StampOrder {
    fn check(&mut self, stamp: i64, max_gap: i64) -> Order {
        let Some(last) = self.last else {
            self.last = Some(stamp);
            return Order::Accept;
        };
        if stamp == last {
            return Order::Duplicate;
        }
        if stamp < last {
            if let Some(prev) = self.before_last
                && last - prev > max_gap
                && stamp > prev
            {
                self.last = Some(stamp);
                return Order::ReplacesJump;
            }
            return Order::OutOfOrder;
        }
        self.before_last = Some(last);
        self.last = Some(stamp);
        Order::Accept
    }

    fn last(&self) -> Option<i64> {
        self.last
    }
}

/// Side messages matched to samples by stamp.
#[derive(Debug, Default)]
struct Side {
    setpoints: VecDeque<(i64, CatenarySetpoint)>,
    control_a: VecDeque<(i64, ControlOutput)>,
    control_b: VecDeque<(i64, ControlOutput)>,
    truth_lowest: VecDeque<(i64, Vec3)>,
    truth_a: VecDeque<(i64, Vec3)>,
    truth_b: VecDeque<(i64, Vec3)>,
}

/// Push keeping stamp order; an out-of-order side message is dropped and counted.
fn push_ordered<T>(q: &mut VecDeque<(i64, T)>, stamp: i64, v: T, dropped: &mut u64) {
    if q.back().is_some_and(|(s, _)| *s > stamp) {
        *dropped += 1;
    } else {
        q.push_back((stamp, v));
    }
}

/// The last value at or before `t`, dropping older ones it supersedes.
fn at_or_before<T: Clone>(q: &mut VecDeque<(i64, T)>, t: i64) -> Option<T> {
    while q.len() >= 2 && q[1].0 <= t {
        q.pop_front();
    }
    q.front().filter(|(s, _)| *s <= t).map(|(_, v)| v.clone())
}

/// The value with exactly stamp `t`, dropping older ones.
fn exactly_at<T: Clone>(q: &mut VecDeque<(i64, T)>, t: i64) -> Option<T> {
    while q.front().is_some_and(|(s, _)| *s < t) {
        q.pop_front();
    }
    q.front().filter(|(s, _)| *s == t).map(|(_, v)| v.clone())
}

/// What a sample gets from the side messages: setpoint, controller outputs, truth.
type Attached = (Option<CatenarySetpoint>, Option<Box<[ControlOutput; 2]>>, Option<Box<Truth>>);

impl Side {
    fn is_empty(&self) -> bool {
        let Side { setpoints, control_a, control_b, truth_lowest, truth_a, truth_b } = self;
        setpoints.is_empty() && control_a.is_empty() && control_b.is_empty() && truth_lowest.is_empty() && truth_a.is_empty() && truth_b.is_empty()
    }

    fn attach(&mut self, t: i64) -> Attached {
        if self.is_empty() {
            // A bag of poses only: nothing to attach, nothing to search.
            return (None, None, None);
        }
        let setpoint = at_or_before(&mut self.setpoints, t);
        let ca = exactly_at(&mut self.control_a, t);
        let cb = exactly_at(&mut self.control_b, t);
        let control = ca.zip(cb).map(|(a, b)| Box::new([a, b]));
        let truth = Truth {
            lowest_point: at_or_before(&mut self.truth_lowest, t),
            position_a: at_or_before(&mut self.truth_a, t),
            position_b: at_or_before(&mut self.truth_b, t),
        };
        let has_truth = truth.lowest_point.is_some() || truth.position_a.is_some() || truth.position_b.is_some();
        (setpoint, control, has_truth.then(|| Box::new(truth)))
    }
}

/// The streaming associator. Feed events with [`Associator::push`], take
/// what is ready with [`Associator::pop`], and call [`Associator::finish`]
/// at the end of the stream.
#[derive(Debug)]
pub struct Associator {
    cfg: AssociationConfig,
    order_a: StampOrder,
    order_b: StampOrder,
    pending_a: VecDeque<(i64, Pose)>,
    window_b: VecDeque<(i64, Pose)>,
    side: Side,
    /// Released, in order; the caller takes them in bulk ([`Associator::drain_ready`]).
    out: Vec<Associated>,
    counts: SkipCounts,
    /// Side messages (setpoint, control, truth) dropped for breaking time order.
    side_out_of_order: u64,
    finishing: bool,
    /// Noise meters of A's and B's pose streams, if measuring.
    noise: Option<Box<[NoiseMeter; 2]>>,
    /// Whether B's attitude is slerped to A's stamps (else: B's at or before).
    attitude: bool,
    /// The cadence of A's and B's accepted poses (for the reports).
    cadence: [Cadence; 2],
    /// A samples given up after waiting the horizon for a B after them.
    ahead_of_b: u64,
}

impl Associator {
    pub fn new(cfg: AssociationConfig) -> Self {
        Associator {
            cfg,
            order_a: StampOrder::default(),
            order_b: StampOrder::default(),
            pending_a: VecDeque::new(),
            window_b: VecDeque::new(),
            side: Side::default(),
            out: Vec::new(),
            counts: SkipCounts::default(),
            side_out_of_order: 0,
            finishing: false,
            noise: None,
            attitude: true,
            cadence: Default::default(),
            ahead_of_b: 0,
        }
    }

    /// Whether to slerp B's attitude to A's stamps (the default). Without,
    /// an interpolated B keeps the attitude of its sample at or before the
    /// stamp, for a consumer that reads positions only ([`crate::Needs`]).
    pub fn interpolating_attitude(mut self, yes: bool) -> Self {
        self.attitude = yes;
        self
    }

    /// Also measure the mocap noise of both pose streams over the last
    /// `window` residuals ([`NoiseMeter`]), attached to each sample as
    /// [`Sample::measured_noise`].
    pub fn with_noise_meters(mut self, window: usize) -> Self {
        let meter = NoiseMeter::new(window, self.cfg.max_gap_ns);
        self.noise = Some(Box::new([meter.clone(), meter]));
        self
    }

    fn meter(&mut self, which: usize, stamp: i64, pose: &Pose) {
        if let Some(m) = self.noise.as_mut() {
            m[which].push(stamp, &pose.position);
        }
    }

    fn measured_noise(&self) -> Option<MeasuredNoise> {
        let m = self.noise.as_ref()?;
        Some(MeasuredNoise { variance_a: m[0].variance()?, variance_b: m[1].variance()? })
    }

    /// Counts of what was skipped so far.
    pub fn counts(&self) -> &SkipCounts {
        &self.counts
    }

    /// Side messages dropped for breaking time order.
    pub fn side_out_of_order(&self) -> u64 {
        self.side_out_of_order
    }

    /// A's and B's accepted poses: their span and cadence.
    pub fn pose_times(&self) -> [PoseTimes; 2] {
        [self.cadence[0].times(), self.cadence[1].times()]
    }

    /// A samples given up with no B after them once A ran the association
    /// horizon ahead (B behind in the file, or B stopped).
    pub fn ahead_of_b(&self) -> u64 {
        self.ahead_of_b
    }

    fn skip(&mut self, stamp_ns: i64, reason: SkipReason) {
        self.counts.add(reason);
        self.out.push(Associated::Skip(Skip { stamp_ns, reason }));
    }

    /// Take in one event.
    pub fn push(&mut self, event: Event) {
        let d = &mut self.side_out_of_order;
        match event {
            Event::PoseA { stamp_ns, pose } => self.push_a(stamp_ns, pose),
            Event::PoseB { stamp_ns, pose } => self.push_b(stamp_ns, pose),
            Event::Setpoint { stamp_ns, setpoint } => push_ordered(&mut self.side.setpoints, stamp_ns, *setpoint, d),
            Event::ControlA { stamp_ns, control } => push_ordered(&mut self.side.control_a, stamp_ns, *control, d),
            Event::ControlB { stamp_ns, control } => push_ordered(&mut self.side.control_b, stamp_ns, *control, d),
            Event::TruthLowestPoint { stamp_ns, point } => push_ordered(&mut self.side.truth_lowest, stamp_ns, point, d),
            Event::TruthPositionA { stamp_ns, position } => push_ordered(&mut self.side.truth_a, stamp_ns, position, d),
            Event::TruthPositionB { stamp_ns, position } => push_ordered(&mut self.side.truth_b, stamp_ns, position, d),
        }
        self.release();
    }

    fn push_a(&mut self, stamp: i64, pose: Pose) {
        if !pose_is_finite(&pose) {
            return self.skip(stamp, SkipReason::NonFinitePoseA);
        }
        let last = self.order_a.last();
        match self.order_a.check(stamp, self.cfg.max_gap_ns) {
            Order::Duplicate => self.skip(stamp, SkipReason::DuplicateA),
            Order::OutOfOrder => self.skip(stamp, SkipReason::OutOfOrderA),
            Order::ReplacesJump => {
                // The jump is still pending: a sample waits for a later A.
                if let Some((jumped, _)) = self.pending_a.pop_back() {
                    self.counts.stamp_jumps = self.counts.stamp_jumps.saturating_sub(1);
                    self.skip(jumped, SkipReason::StampJumpA);
                }
                self.meter(0, stamp, &pose);
                self.pending_a.push_back((stamp, pose));
            }
            Order::Accept => {
                if last.is_some_and(|l| stamp - l > self.cfg.max_gap_ns) {
                    self.counts.stamp_jumps += 1;
                }
                self.cadence[0].push(stamp, last, self.cfg.max_gap_ns);
                self.meter(0, stamp, &pose);
                self.pending_a.push_back((stamp, pose));
            }
        }
    }

    fn push_b(&mut self, stamp: i64, pose: Pose) {
        if !pose_is_finite(&pose) {
            return self.skip(stamp, SkipReason::NonFinitePoseB);
        }
        let last = self.order_b.last();
        match self.order_b.check(stamp, self.cfg.max_gap_ns) {
            Order::Duplicate => self.skip(stamp, SkipReason::DuplicateB),
            Order::OutOfOrder => self.skip(stamp, SkipReason::OutOfOrderB),
            Order::ReplacesJump => {
                if let Some((jumped, _)) = self.window_b.pop_back() {
                    self.skip(jumped, SkipReason::StampJumpB);
                }
                self.meter(1, stamp, &pose);
                self.window_b.push_back((stamp, pose));
            }
            Order::Accept => {
                self.cadence[1].push(stamp, last, self.cfg.max_gap_ns);
                self.meter(1, stamp, &pose);
                self.window_b.push_back((stamp, pose));
            }
        }
    }

    /// Release every pending A sample whose B neighbours (and side messages)
    /// are known.
    fn release(&mut self) {
        while let Some(&(t, pose_a)) = self.pending_a.front() {
            let later_a = self.pending_a.len() >= 2;
            let b_passed = self.order_b.last().is_some_and(|b| b >= t);
            let a_far_ahead = self.order_a.last().is_some_and(|a| a - t > self.cfg.horizon_ns);
            if !(self.finishing || (later_a && (b_passed || a_far_ahead))) {
                break;
            }
            self.pending_a.pop_front();
            match self.pose_b_at(t) {
                Some(pose_b) => {
                    let (logged_setpoint, logged_control, truth) = self.side.attach(t);
                    let measured_noise = self.measured_noise();
                    self.out.push(Associated::Sample(Sample { stamp_ns: t, index: 0, pose_a, pose_b, logged_setpoint, logged_control, truth, measured_noise }));
                }
                None => self.no_bracketing_b(t),
            }
        }
    }

    /// A sample at `t` with no B around it: given up, and counted apart when
    /// it was released for A's lead alone (no B came after it in time).
    /// Apart from [`Associator::release`]'s loop, which it would slow.
    #[cold]
    #[inline(never)]
    fn no_bracketing_b(&mut self, t: i64) {
        let b_passed = self.order_b.last().is_some_and(|b| b >= t);
        self.ahead_of_b += u64::from(!self.finishing && !b_passed);
        self.skip(t, SkipReason::NoBracketingB);
    }

    /// B's pose at `t` from the window, dropping B samples no later A needs.
    fn pose_b_at(&mut self, t: i64) -> Option<Pose> {
        let w = &mut self.window_b;
        let j = w.iter().position(|(s, _)| *s >= t);
        // Keep the last B at or before t (it may bracket the next A) and all after.
        let keep_from = match j {
            Some(j) if w[j].0 == t => j,
            Some(j) => j.saturating_sub(1),
            None => w.len().saturating_sub(1),
        };
        // One or two poses at most: popping them costs less than a `drain`.
        for _ in 0..keep_from {
            w.pop_front();
        }
        let j = j.map(|j| j - keep_from)?;
        let (t1, p1) = w[j];
        if t1 == t {
            return Some(p1);
        }
        if j == 0 {
            return None;
        }
        let (t0, p0) = w[j - 1];
        if t1 - t0 > self.cfg.max_gap_ns {
            return None;
        }
        Some(if self.attitude {
            interpolate_pose(t0, &p0, t1, &p1, t)
        } else {
            Pose { position: interpolate_position(t0, &p0, t1, &p1, t).1, orientation: p0.orientation }
        })
    }

    /// Move every sample and skip that is ready onto the end of `into`, in
    /// stream order (one bulk copy).
    pub fn drain_ready(&mut self, into: &mut Vec<Associated>) {
        into.append(&mut self.out);
    }

    /// How many samples and skips are ready.
    pub fn ready(&self) -> usize {
        self.out.len()
    }

    /// Take every sample and skip that is ready, in stream order, leaving
    /// `fresh` (emptied) to collect what comes next: the released samples
    /// are built where the caller gets them, never copied.
    pub fn take_ready(&mut self, mut fresh: Vec<Associated>) -> Vec<Associated> {
        fresh.clear();
        std::mem::replace(&mut self.out, fresh)
    }

    /// End of stream: release everything still pending.
    pub fn finish(&mut self) {
        self.finishing = true;
        self.release();
    }
}

#[cfg(test)]
#[path = "associate_tests.rs"]
mod tests;
