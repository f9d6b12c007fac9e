//! A live flight from start to end: join the graph, wait for the pose
//! topics, then the replay engine over the network source into the log
//! (raw poses and setpoints from the source, estimates from [`LogSink`]),
//! the publisher (`--publish`) and the caller's sinks (the Rerun scene),
//! and a finished, indexed log whatever ended it.

use std::collections::VecDeque;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::time::{Duration, Instant};

use record::{Params, RecordStats, Recorder, RecorderOptions, TopicMap};
use replay::{ReferenceSource, ReplayConfig, RunSummary, Sink};

use crate::bodies::{LiveBodies, wait_for_bodies};
use crate::dds::{Listener, Participant};
use crate::discovery::{Discovery, DiscoveryError};
use crate::inlet::{self, LiveStream};
use crate::latency::Latency;
use crate::log_sink::LogSink;
use crate::planner::PlannerSetpoints;
use crate::source::{Ended, LiveSource, SourceCounts};

/// What a live recording listens to and how long.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    pub discovery: Discovery,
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
    /// Publish the estimate back into ROS 2.
    pub publish: bool,
    /// Samples the hand-over queue holds before it drops.
    pub queue_capacity: usize,
}

/// Why a live recording could not be made; each names its topic, domain or file.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error(transparent)]
    Discovery(#[from] DiscoveryError),
    #[error("ROS 2 domain {domain}: {what}")]
    Dds { domain: u16, what: String },
    #[error("{topic}: no publisher on ROS 2 domain {domain} after {waited_s} s (DDS topic {dds_topic}, geometry_msgs/msg/PoseStamped)")]
    NoTopic { topic: String, domain: u16, waited_s: f64, dds_topic: String },
    #[error(
        "{flag} {body}: in no sample of /tf, /tf_static (tf2_msgs/msg/TFMessage child frames) or /poses (motion_capture_tracking_interfaces/msg/NamedPoseArray names) on ROS 2 domain {domain} after {waited_s} s"
    )]
    NoBody { flag: &'static str, body: String, domain: u16, waited_s: f64 },
    #[error("{topic}: published as {found} on ROS 2 domain {domain}, expected {expected}")]
    WrongType { topic: String, domain: u16, found: String, expected: String },
    #[error("{}: {source}", path.display())]
    Log {
        path: PathBuf,
        #[source]
        source: record::RecordError,
    },
    #[error(transparent)]
    Replay(#[from] replay::ReplayError),
}

/// What a live recording did.
#[derive(Debug, Clone)]
pub struct LiveReport {
    pub summary: RunSummary,
    pub source: SourceCounts,
    /// Per live stream ([`LiveStream::index`]): taken from DDS, dropped by
    /// the full queue, lost on the way (sequence gaps).
    pub inlet: [(u64, u64, u64); inlet::COUNT],
    pub recorder: RecordStats,
    pub ended: Option<Ended>,
    /// Arrival → publication, when publishing.
    pub latency: Option<Latency>,
    /// Estimates published.
    pub published: u64,
    /// Messages `--publish` dropped (a full send window).
    pub publish_dropped: u64,
    /// Where A's and B's poses came from: their topics, or their bodies.
    pub topics: [String; 2],
    /// Whether the poses came from named bodies.
    pub bodies: bool,
    /// The planner's setpoint topics of A and B, if the flight followed them.
    pub setpoints: Option<[String; 2]>,
    pub domain: u16,
}

impl LiveReport {
    /// The summary printed at the end: poses per quadrotor, dropouts, estimator failures.
    pub fn describe(&self, output: &Path) -> String {
        let mut lines =
            vec![format!("recorded {} ({}): {} frames", output.display(), self.ended.map_or("ended".into(), |e| e.to_string()), self.summary.frames)];
        for s in LiveStream::ALL {
            let i = s.index();
            let (received, queue_dropped, lost) = self.inlet[i];
            if self.bodies {
                lines.push(format!("  {} body {}: {} poses; {} dropouts", s.quad(), self.topics[i], self.source.poses[i], self.source.dropouts[i]));
                continue;
            }
            lines.push(format!(
                "  {} {}: {} poses logged of {received} received; {} dropouts; {} malformed; {queue_dropped} dropped (queue full); {lost} lost in transit",
                s.quad(),
                self.topics[i],
                self.source.poses[i],
                self.source.dropouts[i],
                self.source.malformed[i],
            ));
        }
        let skipped: Vec<String> = self.summary.counts.nonzero().map(|(r, n)| format!("{n} {r}")).collect();
        let skipped = if skipped.is_empty() { "none".into() } else { skipped.join(", ") };
        if self.bodies {
            for s in LiveStream::BODIES {
                let (received, queue_dropped, lost) = self.inlet[s.index()];
                lines.push(format!(
                    "  {} topic: {received} received; {} malformed; {queue_dropped} dropped (queue full); {lost} lost in transit",
                    s.quad(),
                    self.source.malformed[s.index()]
                ));
            }
        }
        if let Some(topics) = &self.setpoints {
            lines.extend(self.describe_setpoints(topics));
        }
        lines.push(format!("  samples skipped (kept out of the estimate): {skipped}"));
        lines.push(format!("  estimator failures: {}", self.summary.counts.get(replay::SkipReason::ModelFailed)));
        let r = &self.recorder;
        lines.push(format!("  log: {} messages written, {} dropped, {} bytes", r.written, r.dropped + self.source.log_dropped, r.bytes));
        if let Some(l) = &self.latency {
            lines.push(format!(
                "  published {} estimates ({} messages dropped, send window full); latency arrival → publication: {}",
                self.published,
                self.publish_dropped,
                l.describe()
            ));
        }
        lines.join("\n")
    }

    /// The planner's setpoints: what came per quadrotor, and the desired catenaries they gave.
    fn describe_setpoints(&self, topics: &[String; 2]) -> Vec<String> {
        let p = &self.source.planner;
        let mut lines: Vec<String> = LiveStream::SETPOINTS
            .into_iter()
            .zip(topics)
            .enumerate()
            .map(|(i, (s, topic))| {
                let (received, queue_dropped, lost) = self.inlet[s.index()];
                format!(
                    "  {} {topic}: {} held of {received} received; {} kept out (not finite, or older than the held one); {} malformed; {queue_dropped} dropped (queue full); {lost} lost in transit",
                    s.quad(),
                    p.taken[i],
                    p.rejected[i],
                    self.source.malformed[s.index()],
                )
            })
            .collect();
        lines.push(format!("  desired catenaries from the planner's setpoints: {}; {} with no cable between the setpoints", self.source.setpoints, p.failures));
        lines
    }
}

/// Record a live flight into `output`; see the module doc. `config` is
/// the replay's configuration; a trajectory reference is followed by the
/// source (its setpoints are logged), so a later replay of the log gives the
/// same frames. `stop` ends the recording (Ctrl-C); `progress` is told the
/// poses taken so far.
pub fn record<S: Sink + ?Sized>(
    options: &LiveOptions,
    output: &Path,
    params: &Params,
    mut config: ReplayConfig,
    sinks: &mut S,
    stop: Arc<AtomicBool>,
    progress: &mut dyn FnMut(u64, Option<u64>) -> ControlFlow<()>,
) -> Result<LiveReport, LiveError> {
    let domain = options.discovery.domain;
    let participant = Participant::join(&options.discovery)?;
    let (inlet, outlet) = inlet::queue(options.queue_capacity);
    // The writers of --publish exist before the wait, so the lab's subscribers can match them meanwhile.
    let clock = (Arc::new(AtomicU64::new(0)), Instant::now());
    let mut publish = options.publish.then(|| participant.publisher(clock.clone())).transpose()?;
    let (topics, listener, waiting) = listen(options, &participant, inlet, &outlet, &stop)?;
    let log_err = |source| LiveError::Log { path: output.to_path_buf(), source };
    let recorder = Arc::new(Recorder::create(output, params, RecorderOptions::default()).map_err(log_err)?);
    let reference = match std::mem::take(&mut config.reference) {
        ReferenceSource::Trajectory(r) => Some(r),
        ReferenceSource::Logged => None,
    };
    let bodies = options.bodies.as_ref().and_then(LiveBodies::new);
    let mut source = LiveSource::new(outlet, recorder.clone(), stop)
        .with_reference(reference)
        .with_duration(options.duration)
        .with_bodies(bodies, waiting)
        .with_arrival_clock(clock);
    let mut log = LogSink::new(recorder.clone());
    if options.setpoints.is_some() {
        source = source.with_planner(PlannerSetpoints::new(&config));
        log = log.without_quad_setpoints();
    }
    let summary = replay::run(&mut source, &config, &mut (&mut log, &mut publish, sinks), progress);
    drop(listener);
    let inlet_counts = source.inlet_counts().clone();
    let (mut counts, ended) = (source.counts(), source.ended());
    counts.log_dropped += log.dropped;
    drop(source);
    drop(log);
    let (latency, published, publish_dropped) = publish.as_ref().map_or((None, 0, 0), |p| (Some(p.finish_latency()), p.published(), p.dropped()));
    drop(publish);
    // The source and the sinks are gone: the recorder is ours alone, and finishing it indexes the file.
    let recorder = Arc::try_unwrap(recorder).map_err(|_| LiveError::Dds { domain, what: "the recorder is still shared".into() })?;
    let stats = recorder.finish().map_err(log_err)?;
    let summary = summary?;
    Ok(LiveReport {
        summary,
        source: counts,
        inlet: LiveStream::EVERY.map(|s| inlet_counts.get(s)),
        recorder: stats,
        ended,
        latency,
        published,
        publish_dropped,
        topics,
        bodies: options.bodies.is_some(),
        setpoints: options.setpoints.clone(),
        domain,
    })
}

/// Subscribe to the pose topics (and wait for their publishers) or to the
/// body topics (and wait for both bodies, keeping the samples taken), and
/// to the planner's setpoint topics (and wait for their publishers).
fn listen(
    options: &LiveOptions,
    participant: &Participant,
    inlet: inlet::Inlet,
    outlet: &inlet::Outlet,
    stop: &AtomicBool,
) -> Result<([String; 2], Listener, VecDeque<inlet::Arrival>), LiveError> {
    let setpoints: Vec<(LiveStream, &str)> =
        options.setpoints.iter().flat_map(|t| LiveStream::SETPOINTS.into_iter().zip(t.iter().map(String::as_str))).collect();
    let setpoint_topics: Vec<String> = setpoints.iter().map(|(_, t)| t.to_string()).collect();
    if let Some(map) = &options.bodies {
        let mut streams: Vec<(LiveStream, &str)> = LiveStream::BODIES.into_iter().filter_map(|s| Some((s, s.body_topic()?))).collect();
        streams.extend_from_slice(&setpoints);
        let listener = participant.listen(&streams, inlet)?;
        let waiting = wait_for_bodies(outlet, map, options.wait, stop, options.discovery.domain, options.queue_capacity)?;
        participant.wait_for_publishers(&setpoint_topics, options.wait, stop)?;
        let topics = [map.body_a.clone().unwrap_or_default(), map.body_b.clone().unwrap_or_default()];
        return Ok((topics, listener, waiting));
    }
    let topics = [options.pose_a.clone(), options.pose_b.clone()];
    let mut streams: Vec<(LiveStream, &str)> = LiveStream::ALL.into_iter().zip(topics.iter().map(String::as_str)).collect();
    streams.extend_from_slice(&setpoints);
    let listener = participant.listen(&streams, inlet)?;
    let mut wanted = topics.to_vec();
    wanted.extend(setpoint_topics);
    participant.wait_for_publishers(&wanted, options.wait, stop)?;
    Ok((topics, listener, VecDeque::new()))
}
