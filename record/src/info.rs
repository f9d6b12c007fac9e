//! What `catbench info` reports about a log: topics with schema, counts,
//! rates and time span, the flight parameters, and the mocap dropouts of A's
//! and B's pose streams (gaps between header stamps longer than 1.5× the
//! median period, NaN/infinite poses, out-of-order and duplicated stamps).
//! One streaming pass; only the two pose streams' stamps are kept.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::container::Format;
use crate::container::{ChannelInfo, Damage};
use crate::error::Result;
use crate::flight::FlightReader;
use crate::flight::Message;
use crate::gaps::MocapGaps;
use crate::msg::{Pose, PoseStamped};
use crate::order::TimeOrder;
use crate::topics::{METADATA_NAME, Stream, TopicMap};

/// One topic of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    pub topic: String,
    pub schema: String,
    pub count: u64,
    /// First and last MCAP log time, ns.
    pub first_log_ns: u64,
    pub last_log_ns: u64,
}

impl TopicInfo {
    /// Messages per second over the topic's span (0 for fewer than 2).
    pub fn rate_hz(&self) -> f64 {
        let span = self.last_log_ns.saturating_sub(self.first_log_ns) as f64 * 1e-9;
        if self.count < 2 || span <= 0.0 { 0.0 } else { (self.count - 1) as f64 / span }
    }
}

/// Dropouts of one mocap pose stream.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dropouts {
    /// The stream's source (topic, or topic#body).
    pub source: String,
    pub poses: u64,
    /// The nominal period (the median of the first intervals), seconds.
    pub median_period_s: f64,
    /// Gaps longer than 1.5× the period ([`MocapGaps`], as the report).
    pub gaps: u64,
    /// Frames missing in those gaps (gap / period − 1, rounded, at least 1).
    pub missing_frames: u64,
    pub longest_gap_s: f64,
    /// Poses with a NaN or infinite component.
    pub non_finite: u64,
    /// Stamps earlier than the previous one / equal to it.
    pub out_of_order: u64,
    pub duplicated: u64,
}

/// Everything `catbench info` prints.
#[derive(Debug, Clone, PartialEq)]
pub struct LogInfo {
    pub files: Vec<PathBuf>,
    /// The container.
    pub format: Format,
    pub profile: Option<String>,
    pub topics: Vec<TopicInfo>,
    pub messages: u64,
    /// From the first to the last log time, seconds.
    pub duration_s: f64,
    /// The `catbench` metadata record, as written.
    pub params: BTreeMap<String, String>,
    /// Other metadata records by name.
    pub other_metadata: Vec<String>,
    /// A's and B's pose streams (absent if the log has none).
    pub pose_a: Option<Dropouts>,
    pub pose_b: Option<Dropouts>,
    /// `/tf` body poses that could not be expressed in the common frame.
    pub tf_unresolved: u64,
    pub damage: Damage,
    /// What the container's index says of its time order, how it was read,
    /// and the messages that still came out of order.
    pub time_order: TimeOrder,
}

#[derive(Default)]
struct PoseTrack {
    source: String,
    poses: u64,
    last_ns: Option<i64>,
    gaps: MocapGaps,
    non_finite: u64,
    out_of_order: u64,
    duplicated: u64,
}

impl PoseTrack {
    fn push(&mut self, source: &str, p: &PoseStamped) {
        if self.source.is_empty() {
            self.source = source.to_string();
        }
        if !pose_is_finite(&p.pose) {
            self.non_finite += 1;
        }
        let stamp = p.header.stamp_ns;
        match self.last_ns.map(|last| stamp.cmp(&last)) {
            Some(std::cmp::Ordering::Less) => self.out_of_order += 1,
            Some(std::cmp::Ordering::Equal) => self.duplicated += 1,
            _ => {}
        }
        self.last_ns = Some(stamp);
        self.poses += 1;
        self.gaps.observe(stamp);
    }

    fn dropouts(self) -> Option<Dropouts> {
        if self.poses == 0 {
            return None;
        }
        let g = &self.gaps;
        Some(Dropouts {
            source: self.source,
            poses: self.poses,
            median_period_s: g.period_ns().map_or(0.0, |p| p as f64 * 1e-9),
            gaps: g.gaps(),
            missing_frames: g.missing_frames(),
            longest_gap_s: g.longest_gap_ns() as f64 * 1e-9,
            non_finite: self.non_finite,
            out_of_order: self.out_of_order,
            duplicated: self.duplicated,
        })
    }
}

impl LogInfo {
    /// `catbench info --json`: one object with the topics (as the container
    /// names them), the format, counts, span, parameters, dropouts and damage.
    pub fn to_json(&self, path: &Path) -> serde_json::Value {
        use serde_json::json;
        let topics: Vec<_> = self
            .topics
            .iter()
            .map(|t| {
                json!({"topic": t.topic, "schema": t.schema, "messages": t.count, "first_log_ns": t.first_log_ns,
                       "last_log_ns": t.last_log_ns, "rate_hz": t.rate_hz()})
            })
            .collect();
        let dropouts = |d: &Option<Dropouts>| {
            d.as_ref().map(|d| {
                json!({"source": d.source, "poses": d.poses, "median_period_s": d.median_period_s, "gaps": d.gaps,
                       "missing_frames": d.missing_frames, "longest_gap_s": d.longest_gap_s, "non_finite": d.non_finite,
                       "out_of_order": d.out_of_order, "duplicated": d.duplicated})
            })
        };
        let d = &self.damage;
        json!({
            "path": path.display().to_string(),
            "format": self.format.name(),
            "files": self.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
            "profile": self.profile,
            "messages": self.messages,
            "duration_s": self.duration_s,
            "topics": topics,
            "params": self.params,
            "other_metadata": self.other_metadata,
            "dropouts": {"a": dropouts(&self.pose_a), "b": dropouts(&self.pose_b)},
            "tf_unresolved": self.tf_unresolved,
            "time_ordered": self.time_order.time_ordered,
            "chunk_overlap": time_order_json(&self.time_order),
            "damage": {"clean": d.is_clean(), "summary": d.summary(), "bytes_unread": d.bytes_unread,
                       "chunks_skipped": d.chunks_skipped, "chunks_partial": d.chunks_partial,
                       "unknown_channel": d.unknown_channel, "undecodable": d.undecodable,
                       "unfinished_files": d.unfinished_files, "expected_messages": d.expected_messages, "errors": d.errors},
        })
    }
}

/// A [`TimeOrder`] as `info --json`'s `chunk_overlap` (and the replay's
/// `time_order`) print it.
pub fn time_order_json(o: &TimeOrder) -> serde_json::Value {
    serde_json::json!({"time_ordered": o.time_ordered, "chunks": o.chunks, "overlapping_chunks": o.overlapping_chunks,
                       "max_overlap": o.max_overlap, "method": o.method.name(), "late_messages": o.late_messages})
}

/// Whether every position and orientation component is finite.
pub fn pose_is_finite(p: &Pose) -> bool {
    let (a, q) = (p.position, p.orientation);
    [a.x, a.y, a.z, q.x, q.y, q.z, q.w].iter().all(|v| v.is_finite())
}

/// Read `path` once and summarise it; `progress` gets messages read every 64k.
/// The pose streams are decoded as `replay` decodes them (the same
/// [`FlightReader`], `/tf` bodies resolved through the tree).
pub fn info(path: &Path, map: &TopicMap, progress: &mut dyn FnMut(u64)) -> Result<LogInfo> {
    let mut reader = FlightReader::with_map(path, map.clone())?.only_streams(&[Stream::PoseA, Stream::PoseB]);
    let format = reader.raw().format();
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let mut tracks = [PoseTrack::default(), PoseTrack::default()];
    let (mut first, mut last, mut messages) = (u64::MAX, 0u64, 0u64);
    let mut observe = |ch: &ChannelInfo, t: u64| {
        messages += 1;
        if messages % 65536 == 0 {
            progress(messages);
        }
        first = first.min(t);
        last = last.max(t);
        let info = topics.entry(ch.topic.clone()).or_insert_with(|| TopicInfo {
            topic: ch.topic.clone(),
            schema: ch.schema_name.clone(),
            count: 0,
            first_log_ns: t,
            last_log_ns: t,
        });
        info.count += 1;
        info.first_log_ns = info.first_log_ns.min(t);
        info.last_log_ns = info.last_log_ns.max(t);
    };
    while let Some(entry) = reader.next_with(&mut observe) {
        if let (Some(s @ (Stream::PoseA | Stream::PoseB)), Message::Pose(p)) = (entry.stream, &entry.message) {
            tracks[usize::from(s == Stream::PoseB)].push(&entry.topic, p);
        }
    }
    if let Some(e) = reader.take_error() {
        return Err(e);
    }
    let raw = reader.raw();
    let params = raw.metadata().iter().find(|(n, _)| n == METADATA_NAME).map(|(_, m)| m.clone()).unwrap_or_default();
    let other_metadata = raw.metadata().iter().filter(|(n, _)| n != METADATA_NAME).map(|(n, _)| n.clone()).collect();
    let [a, b] = tracks;
    Ok(LogInfo {
        files: raw.files().to_vec(),
        format,
        profile: raw.profile().map(str::to_string),
        topics: topics.into_values().collect(),
        messages,
        duration_s: if messages == 0 { 0.0 } else { (last - first) as f64 * 1e-9 },
        params,
        other_metadata,
        pose_a: a.dropouts(),
        pose_b: b.dropouts(),
        tf_unresolved: reader.tf_unresolved(),
        damage: reader.damage().clone(),
        time_order: raw.time_order(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::Header;

    #[test]
    fn gaps_nan_and_order_are_counted() {
        let mut t = PoseTrack::default();
        let mut push = |ns: i64, x: f64| {
            let mut p = PoseStamped { header: Header::new(ns, "world"), ..Default::default() };
            p.pose.position.x = x;
            t.push("/cf_a/pose", &p);
        };
        // 10 ms period; a 40 ms gap (3 frames missing); one NaN; one repeat; one step back.
        for ns in [0, 10, 20, 30, 70, 80, 80, 75, 90] {
            push(ns * 1_000_000, 0.0);
        }
        push(100_000_000, f64::NAN);
        let d = t.dropouts().unwrap();
        assert_eq!((d.poses, d.gaps, d.missing_frames, d.non_finite, d.duplicated, d.out_of_order), (10, 1, 3, 1, 1, 1));
        assert!((d.median_period_s - 0.010).abs() < 1e-12);
        assert!((d.longest_gap_s - 0.040).abs() < 1e-12);
    }
}
