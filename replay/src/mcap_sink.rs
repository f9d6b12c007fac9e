//! `--mcap OUT.mcap`: the replayed flight written back as a flight log, on
//! the log's own topics, so Foxglove, evo and Rerun can show the replay.
//!
//! Every frame writes, stamped with its sample's stamp (header stamp and
//! MCAP log time alike): A's and B's poses as used (B interpolated),
//! `/catenary/setpoint` (the reference at t), `/cf_a|b/setpoint`,
//! `/catenary/state` (the estimate with its curve), `/catenary/marker` (the
//! same curve as a `visualization_msgs/msg/Marker` line strip, which RViz
//! and Foxglove draw; [`crate::cable`]), `/catenary/lowest_point`
//! and `/catenary/lowest_point_desired` (PointStamped, for `evo_ape bag2`),
//! and `/cf_a|b/control` (the re-run controller). Frames with a covariance
//! also write `/catenary/lowest_point_covariance`
//! (`geometry_msgs/msg/PoseWithCovarianceStamped`: the estimated lowest point
//! and its 3×3 position covariance in the 6×6's top-left block, for
//! Foxglove's and RViz's ellipsoids). The flight parameters go into the
//! `catbench` metadata record.
//!
//! It writes through record's synchronous [`LogWriter`] (same schemas,
//! zstd chunks), not the live [`record::Recorder`]: offline there is no
//! control loop to protect, and the recorder's drop-when-full policy would
//! lose frames when the replay outruns the disk.

use std::path::{Path, PathBuf};

use record::msg::{self, Header, RosMessage};
use record::topics::{self, METADATA_NAME, WORLD_FRAME};
use record::{LogWriter, Params, WriterOptions};

use crate::{CONTINUE, Flow, Frame, RunSummary, Sink, SinkError, cable};

/// Points of the estimated curve in each `/catenary/state` and `/catenary/marker`.
pub const CURVE_POINTS: usize = 16;

/// Channel ids of the topics written.
#[derive(Clone, Copy)]
struct Channels {
    pose_a: u16,
    pose_b: u16,
    catenary_setpoint: u16,
    setpoint_a: u16,
    setpoint_b: u16,
    state: u16,
    marker: u16,
    lowest_point: u16,
    lowest_point_desired: u16,
    lowest_point_covariance: u16,
    control_a: u16,
    control_b: u16,
}

/// Writes frames as a flight log; see the module doc.
pub struct McapSink {
    writer: Option<LogWriter>,
    channels: Channels,
    path: PathBuf,
    buf: Vec<u8>,
    curve: Vec<catenary::Vec3>,
    sequence: u32,
}

fn sink_err(e: impl std::error::Error + Send + Sync + 'static) -> SinkError {
    SinkError::wrap(e)
}

impl McapSink {
    /// Create `path` with the flight parameters `params`.
    pub fn create(path: &Path, params: &Params) -> Result<McapSink, SinkError> {
        let mut w = LogWriter::create(path, &WriterOptions::default()).map_err(sink_err)?;
        w.write_metadata(METADATA_NAME, params.to_metadata()).map_err(sink_err)?;
        let channels = Channels {
            pose_a: w.channel_for::<msg::PoseStamped>(topics::POSE_A).map_err(sink_err)?,
            pose_b: w.channel_for::<msg::PoseStamped>(topics::POSE_B).map_err(sink_err)?,
            catenary_setpoint: w.channel_for::<msg::CatenarySetpoint>(topics::CATENARY_SETPOINT).map_err(sink_err)?,
            setpoint_a: w.channel_for::<msg::QuadSetpoint>(topics::SETPOINT_A).map_err(sink_err)?,
            setpoint_b: w.channel_for::<msg::QuadSetpoint>(topics::SETPOINT_B).map_err(sink_err)?,
            state: w.channel_for::<msg::CatenaryState>(topics::CATENARY_STATE).map_err(sink_err)?,
            marker: w.channel_for::<msg::Marker>(topics::CATENARY_MARKER).map_err(sink_err)?,
            lowest_point: w.channel_for::<msg::PointStamped>(topics::LOWEST_POINT).map_err(sink_err)?,
            lowest_point_desired: w.channel_for::<msg::PointStamped>(topics::LOWEST_POINT_DESIRED).map_err(sink_err)?,
            lowest_point_covariance: w.channel_for::<msg::PoseWithCovarianceStamped>(topics::LOWEST_POINT_COVARIANCE).map_err(sink_err)?,
            control_a: w.channel_for::<msg::QuadControl>(topics::CONTROL_A).map_err(sink_err)?,
            control_b: w.channel_for::<msg::QuadControl>(topics::CONTROL_B).map_err(sink_err)?,
        };
        Ok(McapSink { writer: Some(w), channels, path: path.to_path_buf(), buf: Vec::with_capacity(1024), curve: Vec::new(), sequence: 0 })
    }

    fn write<T: RosMessage>(&mut self, channel: u16, log_time: u64, m: &T) -> Result<(), SinkError> {
        self.buf.clear();
        record::cdr::encode_into(m, &mut self.buf).map_err(|e| SinkError::context(self.path.display().to_string(), e))?;
        let w = self.writer.as_mut().ok_or_else(|| SinkError::msg(format!("{}: already finished", self.path.display())))?;
        w.write(channel, self.sequence, log_time, log_time, &self.buf).map_err(sink_err)?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }
}

impl Sink for McapSink {
    fn push(&mut self, f: &Frame) -> Result<Flow, SinkError> {
        let stamp = f.sample.stamp_ns;
        let h = || Header::new(stamp, WORLD_FRAME);
        // MCAP log time is unsigned: a stamp before the epoch is logged at 0.
        let t = u64::try_from(stamp).unwrap_or(0);
        let c = self.channels;
        let s = &f.sample;
        self.write(c.pose_a, t, &msg::PoseStamped::new(h(), s.pose_a.position, s.pose_a.orientation))?;
        self.write(c.pose_b, t, &msg::PoseStamped::new(h(), s.pose_b.position, s.pose_b.orientation))?;
        self.write(c.catenary_setpoint, t, &msg::CatenarySetpoint::new(h(), &f.desired))?;
        self.write(c.setpoint_a, t, &msg::QuadSetpoint::new(h(), &f.setpoint_a))?;
        self.write(c.setpoint_b, t, &msg::QuadSetpoint::new(h(), &f.setpoint_b))?;
        let mut curve = std::mem::take(&mut self.curve);
        curve.clear();
        cable::estimated_curve_into(f, CURVE_POINTS, &mut curve);
        self.write(c.state, t, &msg::CatenaryState::with_curve(h(), &f.estimate, &curve))?;
        self.write(c.marker, t, &msg::Marker::cable(h(), &curve))?;
        self.curve = curve;
        self.write(c.lowest_point, t, &msg::PointStamped::new(h(), f.estimate.lowest_point))?;
        self.write(c.lowest_point_desired, t, &msg::PointStamped::new(h(), f.desired.lowest_point))?;
        if let Some(cov) = &f.uncertainty.covariance {
            self.write(c.lowest_point_covariance, t, &msg::PoseWithCovarianceStamped::point(h(), f.estimate.lowest_point, cov))?;
        }
        self.write(c.control_a, t, &msg::QuadControl::new(h(), &f.control_a))?;
        self.write(c.control_b, t, &msg::QuadControl::new(h(), &f.control_b))?;
        Ok(CONTINUE)
    }

    fn finish(&mut self, _summary: &RunSummary) -> Result<(), SinkError> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(sink_err)?;
        }
        Ok(())
    }
}
