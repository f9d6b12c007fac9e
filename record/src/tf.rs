//! The `/tf` tree: a body named by `--body-a`/`--body-b` gets its pose from
//! the chain of transforms (`/tf` and `/tf_static`, any container) from its
//! own frame up to a frame it shares with the other body, interpolated at
//! the stamp of the transform that moved it (linear translation, slerp
//! rotation).
//!
//! - The frame is `--frame NAME`, or by default the root of the tree as it
//!   stands when both bodies are first seen (then fixed for the flight).
//! - A body whose parent is that frame is passed through bit for bit, with
//!   no delay: the usual mocap tree (`world → cf1`, `world → cf2`).
//! - Deeper bodies wait until every moving ancestor has a transform at or
//!   after the stamp, so the chain can be interpolated, never extrapolated.
//!   Poses that can never be resolved (no ancestor transform around their
//!   stamp, or the stream ends first) are counted in [`TfTree::unresolved`].
//! - A and B with no common frame is an error naming both chains.
//!
//! Memory stays bounded: each edge keeps its samples only back to the oldest
//! stamp still pending.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Isometry3, Quaternion as NQuaternion, Translation3, UnitQuaternion, Vector3 as NVector3};

use crate::msg::{Header, Point, Pose, PoseStamped, Quaternion, TransformStamped};
use crate::topics::Stream;

/// How far back (ns) a moving edge keeps samples before the oldest pose
/// that may still need them: a body's stamps may lag its ancestors' by this.
const WINDOW_NS: i64 = 1_000_000_000;
/// How long (ns, in stamps) a body pose may wait for its ancestors.
const MAX_WAIT_NS: i64 = 5_000_000_000;

#[derive(Debug)]
struct Edge {
    parent: String,
    is_static: bool,
    /// (stamp ns, parent ← child), sorted by stamp.
    samples: VecDeque<(i64, Isometry3<f64>)>,
}

/// A body pose waiting for its ancestors.
#[derive(Debug)]
struct Pending {
    stream: Stream,
    stamp_ns: i64,
    log_time_ns: u64,
}

/// A body's pose resolved in the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyPose {
    pub stream: Stream,
    pub log_time_ns: u64,
    pub pose: PoseStamped,
}

/// A and B share no frame (or not the one asked for).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}: A's chain {chain_a}; B's chain {chain_b}")]
pub struct NoCommonFrame {
    pub what: String,
    pub chain_a: String,
    pub chain_b: String,
}

/// The transform tree of a flight; see the module doc.
#[derive(Debug)]
pub struct TfTree {
    bodies: [Option<String>; 2],
    asked: Option<String>,
    frame: Option<String>,
    edges: HashMap<String, Edge>,
    pending: VecDeque<Pending>,
    unresolved: u64,
    /// The newest stamp seen on any edge, ns.
    newest: i64,
}

impl TfTree {
    /// A tree for bodies A and B (either may be absent), in frame `frame`
    /// (`None`: the root).
    pub fn new(body_a: Option<String>, body_b: Option<String>, frame: Option<String>) -> TfTree {
        TfTree { bodies: [body_a, body_b], asked: frame, frame: None, edges: HashMap::new(), pending: VecDeque::new(), unresolved: 0, newest: i64::MIN }
    }

    /// The frame poses are expressed in, once known.
    pub fn frame(&self) -> Option<&str> {
        self.frame.as_deref()
    }

    /// Body poses that could not be expressed in the frame.
    pub fn unresolved(&self) -> u64 {
        self.unresolved
    }

    /// Take one transform (`is_static`: from `/tf_static`); resolved body
    /// poses go to `out`, in stamp order per body.
    pub fn push(&mut self, t: &TransformStamped, is_static: bool, log_time_ns: u64, out: &mut Vec<BodyPose>) -> Result<(), NoCommonFrame> {
        let child = t.child_frame_id.as_str();
        let stamp = t.header.stamp_ns;
        self.newest = self.newest.max(stamp);
        let edge = self.edges.entry(child.to_string()).or_insert_with(|| Edge { parent: t.header.frame_id.clone(), is_static, samples: VecDeque::new() });
        edge.parent.clone_from(&t.header.frame_id);
        edge.is_static |= is_static;
        if edge.is_static {
            edge.samples.clear();
        }
        if edge.samples.back().is_some_and(|(s, _)| *s > stamp) {
            // A transform older than the newest of its edge: insert in order.
            let at = edge.samples.partition_point(|(s, _)| *s <= stamp);
            edge.samples.insert(at, (stamp, isometry(t)));
        } else {
            edge.samples.push_back((stamp, isometry(t)));
        }
        // A static transform moves no body by itself: the poses of a body
        // fixed to a moving frame come with that frame's transforms.
        for which in 0..2 {
            if !is_static && self.moves_body(which, child) {
                let stream = if which == 0 { Stream::PoseA } else { Stream::PoseB };
                self.pending.push_back(Pending { stream, stamp_ns: stamp, log_time_ns });
            }
        }
        // The frame is decided when a pose first needs it, so that the tree
        // has had every transform up to then (a latched /tf_static first).
        let stale = self.pending.front().is_some_and(|p| self.newest - p.stamp_ns > MAX_WAIT_NS);
        if !self.pending.is_empty() {
            self.fix_frame(stale)?;
        }
        self.resolve(out, false);
        self.trim();
        Ok(())
    }

    /// The stream has ended: resolve what can be, count the rest.
    pub fn finish(&mut self, out: &mut Vec<BodyPose>) -> Result<(), NoCommonFrame> {
        if !self.pending.is_empty() {
            self.fix_frame(true)?;
        }
        self.resolve(out, true);
        Ok(())
    }

    /// Whether a transform of `child` moves body `which`: it is the body's
    /// own edge, or every edge between the body and `child` is static.
    fn moves_body(&self, which: usize, child: &str) -> bool {
        let Some(body) = self.bodies[which].as_deref() else {
            return false;
        };
        let mut frame = body;
        for _ in 0..self.edges.len() {
            if frame == child {
                return true;
            }
            match self.edges.get(frame) {
                Some(e) if e.is_static => frame = &e.parent,
                _ => return false,
            }
        }
        false
    }

    /// The frames from `body` up to the root (or a cycle's repeat).
    fn chain(&self, body: &str) -> Vec<String> {
        let mut out = vec![body.to_string()];
        let mut frame = body;
        while let Some(e) = self.edges.get(frame) {
            if out.contains(&e.parent) {
                break;
            }
            out.push(e.parent.clone());
            frame = &e.parent;
        }
        out
    }

    /// Decide the frame once both bodies (or the one asked for) are in the tree.
    /// `force`: decide from the bodies in the tree so far, even if one of
    /// them never appeared (its poses are then simply missing).
    fn fix_frame(&mut self, force: bool) -> Result<(), NoCommonFrame> {
        if self.frame.is_some() {
            return Ok(());
        }
        let named: Vec<&String> = self.bodies.iter().flatten().collect();
        let present: Vec<&String> = named.iter().copied().filter(|b| self.edges.contains_key(b.as_str())).collect();
        if present.is_empty() || (!force && present.len() < named.len()) {
            return Ok(());
        }
        let chains: Vec<Vec<String>> = present.iter().map(|b| self.chain(b)).collect();
        let shown = |i: usize| chains.get(i).map_or_else(|| "-".to_string(), |c| c.join(" → "));
        let frame = match &self.asked {
            Some(f) if chains.iter().all(|c| c.contains(f)) => f.clone(),
            Some(f) => {
                return Err(NoCommonFrame { what: format!("frame {f} is not above both bodies"), chain_a: shown(0), chain_b: shown(1) });
            }
            None => {
                let roots: Vec<&String> = chains.iter().filter_map(|c| c.last()).collect();
                if roots.iter().any(|r| *r != roots[0]) {
                    return Err(NoCommonFrame { what: "bodies A and B have no common frame in /tf".into(), chain_a: shown(0), chain_b: shown(1) });
                }
                roots[0].clone()
            }
        };
        self.frame = Some(frame);
        Ok(())
    }

    /// Emit the pending poses whose chains can be interpolated, in order;
    /// at the end (`last`), count the rest.
    fn resolve(&mut self, out: &mut Vec<BodyPose>, last: bool) {
        let Some(frame) = self.frame.clone() else {
            if last {
                self.unresolved += self.pending.len() as u64;
                self.pending.clear();
            }
            return;
        };
        while let Some(p) = self.pending.front() {
            let body = self.bodies[usize::from(p.stream == Stream::PoseB)].clone().unwrap_or_default();
            match self.pose_at(&body, &frame, p.stamp_ns) {
                Lookup::Ready(pose) => {
                    let p = self.pending.pop_front().expect("front exists");
                    out.push(BodyPose { stream: p.stream, log_time_ns: p.log_time_ns, pose });
                }
                Lookup::Never => {
                    self.pending.pop_front();
                    self.unresolved += 1;
                }
                Lookup::Wait if last => {
                    self.pending.pop_front();
                    self.unresolved += 1;
                }
                Lookup::Wait => break,
            }
        }
    }

    /// The body's pose in `frame` at `stamp`. One edge straight under the
    /// frame is passed through unchanged; a longer chain is composed.
    fn pose_at(&self, body: &str, frame: &str, stamp: i64) -> Lookup {
        let mut iso: Option<Isometry3<f64>> = None;
        let mut child = body;
        for _ in 0..=self.edges.len() {
            if child == frame {
                return Lookup::Ready(pose_stamped(stamp, frame, &iso.unwrap_or_else(Isometry3::identity)));
            }
            let Some(e) = self.edges.get(child) else {
                return Lookup::Never;
            };
            let t = match at(e, stamp) {
                Lookup::Ready(t) => t,
                Lookup::Wait => return Lookup::Wait,
                Lookup::Never => return Lookup::Never,
            };
            iso = Some(match iso {
                None => t,
                Some(below) => normalized(&t) * normalized(&below),
            });
            child = &e.parent;
        }
        Lookup::Never
    }

    /// Drop samples no pending pose can need: those more than [`WINDOW_NS`]
    /// before the oldest pending stamp (or the newest stamp seen), keeping
    /// one before that; give up on poses pending longer than [`MAX_WAIT_NS`].
    fn trim(&mut self) {
        while self.pending.front().is_some_and(|p| self.newest - p.stamp_ns > MAX_WAIT_NS) {
            self.pending.pop_front();
            self.unresolved += 1;
        }
        let cutoff = self.pending.front().map_or(self.newest, |p| p.stamp_ns).saturating_sub(WINDOW_NS);
        for e in self.edges.values_mut() {
            while e.samples.len() > 1 && e.samples[1].0 <= cutoff {
                e.samples.pop_front();
            }
        }
    }
}

enum Lookup<T = PoseStamped> {
    Ready(T),
    /// Not yet: a later transform may bracket the stamp.
    Wait,
    /// Never: the edge's samples start after the stamp.
    Never,
}

/// An edge's transform at `stamp`, interpolated between its samples.
fn at(e: &Edge, stamp: i64) -> Lookup<Isometry3<f64>> {
    if e.is_static {
        return e.samples.back().map_or(Lookup::Never, |(_, t)| Lookup::Ready(*t));
    }
    let i = e.samples.partition_point(|(s, _)| *s < stamp);
    match (i.checked_sub(1).and_then(|j| e.samples.get(j)), e.samples.get(i)) {
        (_, Some((s1, t1))) if *s1 == stamp => Lookup::Ready(*t1),
        (Some((s0, t0)), Some((s1, t1))) => {
            let f = (stamp - s0) as f64 / (s1 - s0) as f64;
            Lookup::Ready(normalized(t0).lerp_slerp(&normalized(t1), f))
        }
        (None, Some(_)) => Lookup::Never,
        (_, None) => Lookup::Wait,
    }
}

fn isometry(t: &TransformStamped) -> Isometry3<f64> {
    let (v, q) = (t.transform.translation, t.transform.rotation);
    let rotation = UnitQuaternion::new_unchecked(NQuaternion::new(q.w, q.x, q.y, q.z));
    Isometry3::from_parts(Translation3::from(NVector3::new(v.x, v.y, v.z)), rotation)
}

/// The transform with its rotation normalised (a zero or NaN quaternion stays NaN).
fn normalized(t: &Isometry3<f64>) -> Isometry3<f64> {
    let q = t.rotation.into_inner();
    let n = q.norm();
    let q = if n > 0.0 && n.is_finite() { q / n } else { NQuaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN) };
    Isometry3::from_parts(t.translation, UnitQuaternion::new_unchecked(q))
}

fn pose_stamped(stamp: i64, frame: &str, iso: &Isometry3<f64>) -> PoseStamped {
    let (t, q) = (iso.translation.vector, iso.rotation.into_inner());
    PoseStamped {
        header: Header::new(stamp, frame),
        pose: Pose { position: Point { x: t.x, y: t.y, z: t.z }, orientation: Quaternion { x: q.i, y: q.j, z: q.k, w: q.w } },
    }
}

#[cfg(test)]
mod tests;
