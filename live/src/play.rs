//! `catbench play LOG --ros2`: the other half of a live set-up. A log's
//! mocap poses go out on their ROS 2 topics at their recorded pace (MCAP
//! log time, the time they were received), so a lab can test its live
//! chain without flying. `--rate` scales the pace; `--loop` starts over,
//! each pass's stamps shifted by the log's span so they keep going forward.
//! With setpoint topics, the log's quadrotor setpoints (`/cf_a|b/setpoint`)
//! go out too, in their place among the poses, as PoseStamped (position,
//! and the rotation by their yaw): what a lab's planner publishes.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use record::msg::PoseStamped;
use record::{Entry, FlightInput, FlightReader, Message, Stream, TopicMap};

use crate::error::LiveError;
use crate::transport::{Transport, Writer};

/// What to publish and how fast (where is the transport's: its own options).
#[derive(Debug, Clone)]
pub struct PlayOptions {
    /// The ROS 2 topics A's and B's poses go out on.
    pub topic_a: String,
    pub topic_b: String,
    /// The ROS 2 topics A's and B's setpoints go out on (`None`: not published).
    pub setpoint_topics: Option<[String; 2]>,
    /// Speed: 2 plays twice as fast as recorded.
    pub rate: f64,
    /// Start over at the end, until stopped.
    pub looping: bool,
    /// How long to wait for a subscriber before starting anyway.
    pub wait: Duration,
}

/// What was published.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlayReport {
    /// Poses of A and B published.
    pub published: [u64; 2],
    /// Setpoints of A and B published.
    pub setpoints: [u64; 2],
    /// Passes over the log started.
    pub passes: u64,
    /// Stopped by Ctrl-C or SIGTERM.
    pub interrupted: bool,
}

/// Publish `input`'s poses (topics mapped by `map`) over `transport`; see the module doc.
pub fn play(
    transport: &dyn Transport,
    input: &FlightInput,
    map: TopicMap,
    options: &PlayOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64),
) -> Result<PlayReport, LiveError> {
    let mut topics = vec![options.topic_a.as_str(), options.topic_b.as_str()];
    topics.extend(options.setpoint_topics.iter().flatten().map(String::as_str));
    let writers = topics.iter().map(|t| transport.pose_writer(t)).collect::<Result<Vec<_>, _>>()?;
    if !transport.wait_for_subscribers(&topics, options.wait, stop) {
        tracing::warn!("no subscriber on every topic after {:.0} s: publishing anyway", options.wait.as_secs_f64());
    }
    let mut report = PlayReport::default();
    let mut shift_ns = 0i64;
    loop {
        report.passes += 1;
        let span = one_pass(input, &map, options, &writers, shift_ns, stop, &mut report, progress)?;
        if !options.looping || stop.load(Ordering::Relaxed) || span.is_none() {
            break;
        }
        shift_ns += span.unwrap_or(0);
    }
    report.interrupted = stop.load(Ordering::Relaxed);
    for w in &writers {
        w.flush(Duration::from_secs(2));
    }
    Ok(report)
}

/// One pass over the log; the span of its header stamps (ns) for the next pass's shift.
#[allow(clippy::too_many_arguments)]
fn one_pass(
    input: &FlightInput,
    map: &TopicMap,
    options: &PlayOptions,
    writers: &[Box<dyn Writer>],
    shift_ns: i64,
    stop: &AtomicBool,
    report: &mut PlayReport,
    progress: &mut dyn FnMut(u64),
) -> Result<Option<i64>, LiveError> {
    let log_err = |source| LiveError::Log { path: input.path().to_path_buf(), source };
    let reader = FlightReader::open_input(input, map.clone()).map_err(log_err)?;
    let streams: &[Stream] =
        if writers.len() == 4 { &[Stream::PoseA, Stream::PoseB, Stream::SetpointA, Stream::SetpointB] } else { &[Stream::PoseA, Stream::PoseB] };
    let mut reader = reader.only_streams(streams);
    let start = Instant::now();
    let (mut first_log, mut stamps) = (None::<u64>, None::<(i64, i64)>);
    let mut buf = Vec::with_capacity(256);
    for entry in reader.by_ref() {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let log_time = entry.log_time_ns;
        let Some((which, mut pose)) = pose_of(entry) else { continue };
        if which >= writers.len() {
            continue;
        }
        let first = *first_log.get_or_insert(log_time);
        let due = start + Duration::from_secs_f64(log_time.saturating_sub(first) as f64 * 1e-9 / options.rate);
        sleep_until(due, stop);
        let stamp = pose.header.stamp_ns;
        stamps = Some(stamps.map_or((stamp, stamp), |(lo, hi)| (lo.min(stamp), hi.max(stamp))));
        pose.header.stamp_ns += shift_ns;
        buf.clear();
        record::cdr::encode_into(&pose, &mut buf).map_err(log_err)?;
        writers[which].write(&buf)?;
        match which {
            0 | 1 => report.published[which] += 1,
            _ => report.setpoints[which - 2] += 1,
        }
        progress(report.published[0] + report.published[1] + report.setpoints[0] + report.setpoints[1]);
    }
    if let Some(e) = reader.take_error() {
        return Err(log_err(e));
    }
    // The next pass's stamps start 10 ms after this pass's last.
    Ok(stamps.map(|(lo, hi)| hi - lo + 10_000_000))
}

/// A's (0) or B's (1) pose, or A's (2) or B's (3) setpoint as a pose, in an entry.
fn pose_of(entry: Entry) -> Option<(usize, PoseStamped)> {
    match (entry.stream?, entry.message) {
        (Stream::PoseA, Message::Pose(p)) => Some((0, p)),
        (Stream::PoseB, Message::Pose(p)) => Some((1, p)),
        (Stream::SetpointA, Message::QuadSetpoint(s)) => Some((2, PoseStamped::from_setpoint(&s))),
        (Stream::SetpointB, Message::QuadSetpoint(s)) => Some((3, PoseStamped::from_setpoint(&s))),
        _ => None,
    }
}

/// Sleep until `due` (the pace of the log), waking for `stop`.
fn sleep_until(due: Instant, stop: &AtomicBool) {
    while !stop.load(Ordering::Relaxed) {
        let left = due.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return;
        }
        std::thread::sleep(left.min(Duration::from_millis(50)));
    }
}
