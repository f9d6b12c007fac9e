//! Bodies named by `--body-a`/`--body-b`: their poses from `/tf` child
//! frames (through the [`TfTree`]) and from NamedPoseArray names, as pose
//! entries of A or B. The one resolver of body poses: the flight reader
//! (logs, bags) and the live recorder (`record --ros2 --body-a`) both feed
//! it the messages in the order they have them, so a live flight and a
//! later replay of its log resolve the same poses in the same order.

use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

use crate::error::RecordError;
use crate::flight::{Entry, Message};
use crate::msg::{PoseStamped, TransformStamped};
use crate::tf::{BodyPose, TfTree};
use crate::topics::{Stream, TopicMap};

/// The source name of poses resolved through the `/tf` tree.
const TF_SOURCE: &str = "/tf";

/// Turns body-carrying messages into A's and B's pose entries; see the module doc.
#[derive(Debug)]
pub struct BodyResolver {
    map: TopicMap,
    /// The topic each body's poses are taken from: the first that carries it
    /// (a bag with both `/tf` and NamedPoseArray would otherwise give each pose twice).
    body_topics: HashMap<String, Arc<str>>,
    tf: Option<TfTree>,
    tf_out: Vec<BodyPose>,
    error: Option<RecordError>,
}

impl BodyResolver {
    /// A resolver for the bodies `map` names (`None` when it names none).
    pub fn new(map: &TopicMap) -> Option<BodyResolver> {
        (map.body_a.is_some() || map.body_b.is_some()).then(|| BodyResolver {
            map: map.clone(),
            body_topics: HashMap::new(),
            tf: Some(TfTree::new(map.body_a.clone(), map.body_b.clone(), map.frame.clone())),
            tf_out: Vec::new(),
            error: None,
        })
    }

    /// Body poses that could not be expressed in the common `/tf` frame.
    pub fn tf_unresolved(&self) -> u64 {
        self.tf.as_ref().map_or(0, TfTree::unresolved)
    }

    /// The frame `/tf` bodies are expressed in, once known.
    pub fn tf_frame(&self) -> Option<&str> {
        self.tf.as_ref().and_then(TfTree::frame)
    }

    /// Whether an error (A and B with no common `/tf` frame) has ended the bodies.
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    /// The error that ended the bodies, once.
    pub fn take_error(&mut self) -> Option<RecordError> {
        self.error.take()
    }

    /// Whether `name`'s poses come from `topic` (`/tf` and `/tf_static` count as one).
    fn body_source(&mut self, name: &str, topic: &Arc<str>) -> bool {
        let source = self.body_topics.entry(name.to_string()).or_insert_with(|| topic.clone());
        Arc::ptr_eq(source, topic) || **source == **topic
    }

    /// Take one message of `topic`; the poses it resolves go to `out`.
    pub fn push(&mut self, topic: &Arc<str>, log_time_ns: u64, message: &Message, out: &mut VecDeque<Entry>) {
        let transforms: &[TransformStamped] = match message {
            Message::Tf(tf) => &tf.transforms,
            Message::Transform(t) => std::slice::from_ref(t),
            Message::NamedPoses(a) => {
                for p in &a.poses {
                    let Some(stream) = self.map.stream_of_body(&p.name) else {
                        continue;
                    };
                    if self.body_source(&p.name, topic) {
                        let topic: Arc<str> = format!("{topic}#{}", p.name).into();
                        let pose = PoseStamped { header: a.header.clone(), pose: p.pose };
                        out.push_back(Entry { topic, stream: Some(stream), log_time_ns, message: Message::Pose(pose) });
                    }
                }
                return;
            }
            _ => return,
        };
        let Some(tree) = self.tf.as_mut() else { return };
        let is_static = topic.ends_with("tf_static");
        let mut resolved = std::mem::take(&mut self.tf_out);
        for t in transforms {
            if let Err(e) = tree.push(t, is_static, log_time_ns, &mut resolved) {
                self.error = Some(RecordError::BadMessage { topic: topic.to_string(), what: e.to_string() });
            }
        }
        self.emit_tf(&mut resolved, out);
        self.tf_out = resolved;
    }

    /// Queue the poses the tree resolved, for bodies whose source is `/tf`.
    fn emit_tf(&mut self, resolved: &mut Vec<BodyPose>, out: &mut VecDeque<Entry>) {
        let tf_topic: Arc<str> = TF_SOURCE.into();
        for p in resolved.drain(..) {
            let name = match p.stream {
                Stream::PoseA => self.map.body_a.clone(),
                _ => self.map.body_b.clone(),
            }
            .unwrap_or_default();
            if self.body_source(&name, &tf_topic) {
                let topic: Arc<str> = format!("{TF_SOURCE}#{name}").into();
                out.push_back(Entry { topic, stream: Some(p.stream), log_time_ns: p.log_time_ns, message: Message::Pose(p.pose) });
            }
        }
    }

    /// The stream has ended: flush the tree's last poses into `out`.
    pub fn finish(&mut self, out: &mut VecDeque<Entry>) {
        let Some(tree) = self.tf.as_mut() else { return };
        let mut resolved = Vec::new();
        if let Err(e) = tree.finish(&mut resolved) {
            self.error = Some(RecordError::BadMessage { topic: TF_SOURCE.into(), what: e.to_string() });
        }
        let (n, frame) = (tree.unresolved(), tree.frame().unwrap_or("(none)").to_string());
        self.emit_tf(&mut resolved, out);
        if n > 0 {
            tracing::warn!("{n} /tf body poses could not be expressed in frame {frame} (no transform of an ancestor around their stamps)");
        }
    }
}
