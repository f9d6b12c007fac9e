//! A live flight from start to end, over any [`Transport`]: subscribe to
//! the pose topics and wait for them, then the replay engine over the
//! network source into the log (raw poses and setpoints from the source,
//! estimates from [`LogSink`]), the publisher (`--publish`) and the
//! caller's sinks (the Rerun scene), and a finished, indexed log whatever
//! ended it.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::time::{Duration, Instant};

use catenary::Reference;
use record::{Params, Recorder, RecorderOptions, TopicMap};
use replay::{ReferenceSource, ReplayConfig, RunSummary, Sink};

use crate::bodies::{LiveBodies, wait_for_bodies};
use crate::error::LiveError;
use crate::inlet::{self, Arrival, Inlet, LiveStream, Outlet};
use crate::log_sink::LogSink;
use crate::planner::PlannerSetpoints;
use crate::publish::PublishSink;
use crate::report::LiveReport;
use crate::source::LiveSource;
use crate::transport::{Subscription, Transport, TransportError};
use crate::unreferenced::{Hold, Unreferenced};

/// What a live recording listens to and how long (where it listens is the
/// transport's: its own options).
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// A's and B's PoseStamped topics (ROS 2 names, `/cf1/pose`).
    pub pose_a: String,
    pub pose_b: String,
    /// `--body-a/--body-b` (and `--frame`): the bodies of `/tf`, `/tf_static`
    /// and `/poses` instead of the pose topics.
    pub bodies: Option<TopicMap>,
    /// `--setpoint-a/--setpoint-b`: the lab planner's PoseStamped setpoint
    /// topics of A and B, the desired catenary between them (`crate::planner`).
    pub setpoints: Option<[String; 2]>,
    /// How long a pose topic may take to appear.
    pub wait: Duration,
    /// Record this long, then stop (`None`: until the stop flag).
    pub duration: Option<Duration>,
    /// Publish the estimate back into the graph.
    pub publish: bool,
    /// Samples the hand-over queue holds before it drops.
    pub queue_capacity: usize,
}

/// What the flight follows: the errors are against it.
enum Following {
    /// A trajectory (`--reference`): its setpoint at each of A's stamps.
    Trajectory(Box<dyn Reference>),
    /// The lab planner's setpoints (`--setpoint-a/--setpoint-b`).
    Planner,
    /// Nothing: the estimate only ([`crate::unreferenced`]).
    Nothing,
}

impl Following {
    /// What `config` and `options` ask to follow; `config` is left with the reference the run steps against.
    fn take(config: &mut ReplayConfig, options: &LiveOptions) -> Following {
        match (std::mem::take(&mut config.reference), &options.setpoints) {
            (_, Some(_)) => Following::Planner,
            (ReferenceSource::Trajectory(r), None) => Following::Trajectory(r),
            (ReferenceSource::Logged, None) => {
                config.reference = ReferenceSource::Trajectory(Box::new(Hold::new(config.step.cable.length)));
                Following::Nothing
            }
        }
    }

    /// The source and the log sink, following this.
    fn apply(self, source: LiveSource, log: LogSink, config: &ReplayConfig) -> (LiveSource, LogSink) {
        match self {
            Following::Trajectory(r) => (source.with_reference(Some(r)), log),
            Following::Planner => (source.with_planner(PlannerSetpoints::new(config)), log.without_quad_setpoints()),
            Following::Nothing => (source, log.without_desired()),
        }
    }
}

/// Record a live flight over `transport` into `output`; see the module
/// doc. `config` is the replay's configuration; a trajectory reference is
/// followed by the source (its setpoints are logged), so a later replay of
/// the log gives the same frames; with none, and no planner's setpoints,
/// the flight follows nothing ([`crate::unreferenced`]). `stop` ends the
/// recording (Ctrl-C); `progress` is told the poses taken so far.
#[allow(clippy::too_many_arguments)] // the flight's where, what, into what and until when
pub fn record<S: Sink + ?Sized>(
    transport: &dyn Transport,
    options: &LiveOptions,
    output: &Path,
    params: &Params,
    mut config: ReplayConfig,
    sinks: &mut S,
    stop: Arc<AtomicBool>,
    progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>,
) -> Result<LiveReport, LiveError> {
    let (inlet, outlet) = inlet::queue(options.queue_capacity);
    // The writers of --publish exist before the wait, so the lab's subscribers can match them meanwhile.
    let clock = (Arc::new(AtomicU64::new(0)), Instant::now());
    let mut publish = options.publish.then(|| PublishSink::new(transport, clock.clone())).transpose()?;
    let (topics, subscription, waiting) = listen(transport, options, inlet, &outlet, &stop)?;
    let log_err = |source| LiveError::Log { path: output.to_path_buf(), source };
    let recorder = Arc::new(Recorder::create(output, params, RecorderOptions::default()).map_err(log_err)?);
    let following = Following::take(&mut config, options);
    let follows_nothing = matches!(following, Following::Nothing);
    let bodies = options.bodies.as_ref().and_then(LiveBodies::new);
    let source = LiveSource::new(outlet, recorder.clone(), stop).with_duration(options.duration).with_bodies(bodies, waiting).with_arrival_clock(clock);
    let (mut source, mut log) = following.apply(source, LogSink::new(recorder.clone()), &config);
    let mut theirs = Unreferenced::new(sinks, !follows_nothing);
    let summary = replay::run(&mut source, &config, &mut (&mut log, &mut publish, &mut theirs), progress);
    drop(subscription);
    let mut report = finish(transport, output, source, log, publish, recorder, summary)?;
    report.topics = topics;
    (report.bodies, report.setpoints, report.follows_nothing) = (options.bodies.is_some(), options.setpoints.clone(), follows_nothing);
    Ok(report)
}

/// The run is over: its counts, and the log finished (indexed) once the
/// source and the sinks are gone.
fn finish(
    transport: &dyn Transport,
    output: &Path,
    source: LiveSource,
    log: LogSink,
    publish: Option<PublishSink>,
    recorder: Arc<Recorder>,
    summary: Result<RunSummary, replay::ReplayError>,
) -> Result<LiveReport, LiveError> {
    let inlet_counts = source.inlet_counts().clone();
    let (mut counts, ended) = (source.counts(), source.ended());
    counts.log_dropped += log.dropped;
    drop(source);
    drop(log);
    let (latency, published, publish_dropped) = publish.as_ref().map_or((None, 0, 0), |p| (Some(p.finish_latency()), p.published(), p.dropped()));
    drop(publish);
    // The source and the sinks are gone: the recorder is ours alone, and finishing it indexes the file.
    let shared = || TransportError(format!("{}: the recorder is still shared", transport.name()));
    let recorder = Arc::try_unwrap(recorder).map_err(|_| shared())?;
    let stats = recorder.finish().map_err(|source| LiveError::Log { path: output.to_path_buf(), source })?;
    Ok(LiveReport {
        summary: summary?,
        source: counts,
        inlet: LiveStream::EVERY.map(|s| inlet_counts.get(s)),
        recorder: stats,
        ended,
        latency,
        published,
        publish_dropped,
        topics: Default::default(),
        bodies: false,
        setpoints: None,
        follows_nothing: false,
        transport: transport.name(),
    })
}

/// Subscribe to the pose topics (and wait for their publishers) or to the
/// body topics (and wait for both bodies, keeping the samples taken), and
/// to the planner's setpoint topics (and wait for their publishers).
fn listen(
    transport: &dyn Transport,
    options: &LiveOptions,
    inlet: Inlet,
    outlet: &Outlet,
    stop: &AtomicBool,
) -> Result<([String; 2], Subscription, VecDeque<Arrival>), LiveError> {
    let setpoints: Vec<(LiveStream, &str)> =
        options.setpoints.iter().flat_map(|t| LiveStream::SETPOINTS.into_iter().zip(t.iter().map(String::as_str))).collect();
    let setpoint_topics: Vec<String> = setpoints.iter().map(|(_, t)| t.to_string()).collect();
    if let Some(map) = &options.bodies {
        let mut streams: Vec<(LiveStream, &str)> = LiveStream::BODIES.into_iter().filter_map(|s| Some((s, s.body_topic()?))).collect();
        streams.extend_from_slice(&setpoints);
        let subscription = transport.subscribe(&streams, inlet)?;
        let waiting = wait_for_bodies(outlet, map, options.wait, stop, options.queue_capacity).map_err(|u| u.into_error(transport, options.wait))?;
        transport.wait_for_publishers(&setpoint_topics, options.wait, stop)?;
        let topics = [map.body_a.clone().unwrap_or_default(), map.body_b.clone().unwrap_or_default()];
        return Ok((topics, subscription, waiting));
    }
    let topics = [options.pose_a.clone(), options.pose_b.clone()];
    let mut streams: Vec<(LiveStream, &str)> = LiveStream::ALL.into_iter().zip(topics.iter().map(String::as_str)).collect();
    streams.extend_from_slice(&setpoints);
    let subscription = transport.subscribe(&streams, inlet)?;
    let mut wanted = topics.to_vec();
    wanted.extend(setpoint_topics);
    transport.wait_for_publishers(&wanted, options.wait, stop)?;
    Ok((topics, subscription, VecDeque::new()))
}
