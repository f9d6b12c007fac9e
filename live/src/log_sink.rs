//! The estimate of each frame into the live log, through the recorder that
//! also holds the raw poses (never blocking: a full queue drops and counts):
//! `/catenary/state` (with its curve), `/catenary/marker` (the same curve
//! as a `visualization_msgs/msg/Marker` line strip), `/catenary/lowest_point`,
//! `/catenary/lowest_point_desired`, `/catenary/lowest_point_covariance`
//! and the quadrotors' setpoints `/cf_a|b/setpoint` (unless the lab's
//! planner gives them: the source logs those as they come), each stamped
//! with the sample's mocap stamp, logged at the time it was computed. A
//! flight that follows nothing ([`crate::unreferenced`]) has no desired
//! lowest point and no quadrotor setpoints to log.
//!
//! The re-run controller's outputs are not logged on `/cf_a|b/control`:
//! those topics hold what the flight's own controller commanded, and the
//! lab's controller is not catbench's.

use std::sync::Arc;

use record::msg::{self, Header, RosMessage};
use record::topics::{self, WORLD_FRAME};
use record::{Logged, Recorder, now_ns};
use replay::mcap_sink::CURVE_POINTS;
use replay::{CONTINUE, Flow, Frame, Sink, SinkError};

/// Writes each frame's estimate; see the module doc.
pub struct LogSink {
    recorder: Arc<Recorder>,
    curve: Vec<catenary::Vec3>,
    /// Whether to write the setpoints mapped from the desired catenary.
    quad_setpoints: bool,
    /// Whether to write the desired lowest point (a flight that follows something).
    desired: bool,
    /// Messages the recorder's queue dropped.
    pub dropped: u64,
}

impl LogSink {
    pub fn new(recorder: Arc<Recorder>) -> LogSink {
        LogSink { recorder, curve: Vec::with_capacity(CURVE_POINTS + 2), quad_setpoints: true, desired: true, dropped: 0 }
    }

    /// Leave `/cf_a|b/setpoint` to the planner's setpoints (`--setpoint-a/--setpoint-b`).
    pub fn without_quad_setpoints(mut self) -> LogSink {
        self.quad_setpoints = false;
        self
    }

    /// A flight that follows nothing: no desired lowest point, no quadrotor setpoints.
    pub fn without_desired(mut self) -> LogSink {
        (self.quad_setpoints, self.desired) = (false, false);
        self
    }

    fn log<T: RosMessage>(&mut self, topic: &str, m: &T, log_time: u64) -> Result<(), SinkError> {
        match self.recorder.log(topic, m, log_time) {
            Ok(Logged::Queued) => Ok(()),
            Ok(Logged::Dropped) => {
                self.dropped += 1;
                Ok(())
            }
            Err(e) => Err(SinkError::context(self.recorder.path().display().to_string(), e)),
        }
    }
}

impl Sink for LogSink {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let h = || Header::new(f.sample.stamp_ns, WORLD_FRAME);
        let t = now_ns();
        // The drawn cable of `replay --mcap`: the state's curve and the marker hold the same points.
        let mut curve = std::mem::take(&mut self.curve);
        curve.clear();
        replay::cable::estimated_curve_into(f, CURVE_POINTS, &mut curve);
        self.log(topics::CATENARY_STATE, &msg::CatenaryState::with_curve(h(), &f.estimate, &curve), t)?;
        self.log(topics::CATENARY_MARKER, &msg::Marker::cable(h(), &curve), t)?;
        self.curve = curve;
        self.log(topics::LOWEST_POINT, &msg::PointStamped::new(h(), f.estimate.lowest_point), t)?;
        if self.desired {
            self.log(topics::LOWEST_POINT_DESIRED, &msg::PointStamped::new(h(), f.desired.lowest_point), t)?;
        }
        if let Some(cov) = &f.uncertainty.covariance {
            self.log(topics::LOWEST_POINT_COVARIANCE, &msg::PoseWithCovarianceStamped::point(h(), f.estimate.lowest_point, cov), t)?;
        }
        if self.quad_setpoints {
            self.log(topics::SETPOINT_A, &msg::QuadSetpoint::new(h(), &f.setpoint_a), t)?;
            self.log(topics::SETPOINT_B, &msg::QuadSetpoint::new(h(), &f.setpoint_b), t)?;
        }
        Ok(CONTINUE)
    }
}
