//! Where A's and B's mocap poses are in a log or a foreign bag: the flags
//! `info`, `replay`, `regress` and `import` share.

use record::{PoseSources, Stream, TopicMap};

/// `--pose-a/--pose-b` (PoseStamped topics) or `--body-a/--body-b` (`/tf`
/// child frames, NamedPoseArray names, Motive rigid bodies).
#[derive(clap::Args, Debug, Clone, Default, PartialEq)]
pub struct PoseArgs {
    /// Topic of A's mocap poses (geometry_msgs/msg/PoseStamped) [default: /cf_a/pose].
    #[arg(long, value_name = "TOPIC", conflicts_with = "body_a")]
    pub pose_a: Option<String>,
    /// Topic of B's mocap poses [default: /cf_b/pose].
    #[arg(long, value_name = "TOPIC", conflicts_with = "body_b")]
    pub pose_b: Option<String>,
    /// A's body instead: a `/tf` child frame or NamedPoseArray name (bags), a rigid body (Motive CSV).
    #[arg(long, value_name = "NAME")]
    pub body_a: Option<String>,
    /// B's body instead.
    #[arg(long, value_name = "NAME")]
    pub body_b: Option<String>,
    /// The `/tf` frame that body poses are expressed in [default: the root of the tree].
    #[arg(long, value_name = "NAME")]
    pub frame: Option<String>,
}

impl PoseArgs {
    /// `map` with A's and B's pose streams redirected as the flags say.
    pub fn apply(&self, mut map: TopicMap) -> TopicMap {
        if let Some(t) = &self.pose_a {
            map = map.with_topic(Stream::PoseA, t.clone());
        }
        if let Some(t) = &self.pose_b {
            map = map.with_topic(Stream::PoseB, t.clone());
        }
        map.with_bodies(self.body_a.clone(), self.body_b.clone()).with_frame(self.frame.clone())
    }

    /// The importer's view of the same flags.
    pub fn sources(&self) -> PoseSources {
        PoseSources {
            topic_a: self.pose_a.clone(),
            topic_b: self.pose_b.clone(),
            body_a: self.body_a.clone(),
            body_b: self.body_b.clone(),
            frame: self.frame.clone(),
        }
    }
}

/// `--setpoint-a/--setpoint-b` (`record --ros2`, `play --ros2`): both or
/// neither, each a ROS 2 topic of its own.
pub fn setpoint_topics(a: &Option<String>, b: &Option<String>) -> anyhow::Result<Option<[String; 2]>> {
    let (a, b) = match (a, b) {
        (None, None) => return Ok(None),
        (Some(a), Some(b)) => (a.clone(), b.clone()),
        _ => anyhow::bail!("--setpoint-a/--setpoint-b: give both quadrotors' setpoint topics (geometry_msgs/msg/PoseStamped)"),
    };
    for (flag, topic) in [("--setpoint-a", &a), ("--setpoint-b", &b)] {
        live::names::check_topic(flag, topic).map_err(anyhow::Error::msg)?;
    }
    if a == b {
        anyhow::bail!("--setpoint-a and --setpoint-b are both {a}: give each quadrotor its own topic");
    }
    Ok(Some([a, b]))
}
