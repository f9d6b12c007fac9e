//! What a live recording did, and the summary printed at its end.

use std::path::Path;

use record::RecordStats;
use replay::RunSummary;

use crate::inlet::{self, LiveStream};
use crate::latency::Latency;
use crate::source::{Ended, SourceCounts};

/// The summary's line for a flight that followed nothing.
pub const NOTHING_FOLLOWED: &str = "  no reference followed (no trajectory, no planner's setpoints): the estimate only, no errors to compute";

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
    /// The flight followed nothing (no trajectory, no planner): no errors to compute.
    pub follows_nothing: bool,
    /// Where the flight's graph was ([`crate::Transport::name`]: `ROS 2 domain 7`).
    pub transport: String,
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
        if self.follows_nothing {
            lines.push(NOTHING_FOLLOWED.to_string());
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
