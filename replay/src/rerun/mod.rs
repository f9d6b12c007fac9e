//! The Rerun sink: a flight as a 3-D scene and time series, live in a viewer
//! or headless to an .rrd file.
//!
//! - The 3-D scene ([`scene`]) is thinned to [`SceneOptions::rate_hz`] of
//!   flight time and sent in column batches of [`SceneOptions::scene_batch_rows`]
//!   rows (styling is static, logged once).
//! - The time series ([`series`]) have every sample; they are buffered as
//!   columns and sent with `send_columns` in batches of
//!   [`SceneOptions::series_batch_rows`].
//! - Timelines: `flight_time` (duration, seconds from the reference t0) and
//!   `sample` (sequence, the mocap sample index).
//! - The recording carries a default blueprint ([`blueprint`]).
//!
//! Shutdown: the .rrd footer is written only when the last `RecordingStream`
//! is dropped. [`RerunSink::finish`] (and `Drop`, as a backstop) sends the
//! buffered columns and drops the stream. On Ctrl-C, the owner sets the flag
//! given to [`RerunSink::with_interrupt`]; the next `push` then finishes the
//! file and says stop (`ControlFlow::Break`: not an error), so the file is
//! complete either way and the run finishes the other sinks.

pub mod blueprint;
mod columns;
pub mod connect;
pub mod scene;
pub mod series;
mod style;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rerun::{RecordingStream, RecordingStreamBuilder};

/// The viewer's standard local gRPC address, and its port.
pub use ::rerun::{DEFAULT_CONNECT_URL, DEFAULT_SERVER_PORT};
pub use connect::{Outputs, SpawnViewer, find_executable, parse_proxy_url, probe_viewer};
pub use scene::path;

use crate::{CONTINUE, Flow, Frame, RunSummary, Sink, SinkError};

/// Name of the flight-time timeline (seconds from t0).
pub const TIMELINE_FLIGHT_TIME: &str = "flight_time";
/// Name of the mocap sample-index timeline.
pub const TIMELINE_SAMPLE: &str = "sample";
/// The application id recordings are grouped under in the viewer.
pub const APPLICATION_ID: &str = "catbench";
/// Default thinned rate of the 3-D scene, Hz.
pub const DEFAULT_RATE_HZ: f64 = 30.0;
/// Default number of time-series rows per `send_columns` batch for a file.
pub const DEFAULT_BATCH_ROWS: usize = 10_000;
/// Default rows per batch when a live viewer is among the outputs (≈ 0.1 s at 120 Hz).
pub const LIVE_BATCH_ROWS: usize = 12;
/// Default 3-D scene rows per batch for a file (≈ 17 s of flight at 30 Hz).
pub const DEFAULT_SCENE_BATCH_ROWS: usize = 500;
/// 3-D scene rows per batch for a live viewer: every drawn frame is sent at once.
pub const LIVE_SCENE_BATCH_ROWS: usize = 1;

/// What can go wrong opening or feeding the Rerun sink.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    #[error("no Rerun output asked for (--rrd, --connect or --spawn)")]
    NoOutput,
    #[error("Rerun viewer URL {url:?}: {reason}")]
    BadUrl { url: String, reason: String },
    #[error("no Rerun viewer at {url}: {reason}; start one with `rerun` (rerun-sdk==0.36.3) or use --rrd")]
    NoViewer { url: String, reason: String },
    #[error("the Rerun viewer at {url} stopped taking the stream ({reason}): later frames were not shown")]
    ViewerLost { url: String, reason: String },
    #[error("`rerun` is not on PATH: install the viewer with `pip install rerun-sdk==0.36.3`, or use --rrd")]
    ViewerNotOnPath,
    #[error("cannot start the Rerun viewer: {0}")]
    Spawn(String),
    #[error("{}: {reason}", path.display())]
    File { path: std::path::PathBuf, reason: String },
    #[error("--rrd-rate {0}: the 3-D scene rate must be a positive number of Hz")]
    BadRate(f64),
    #[error("Rerun stream")]
    Stream(#[from] rerun::RecordingStreamError),
    #[error("Rerun data")]
    Serialization(#[from] rerun::SerializationError),
    #[error("the Rerun sink is already finished")]
    Finished,
}

impl From<RerunError> for SinkError {
    fn from(err: RerunError) -> Self {
        SinkError::wrap(err)
    }
}

/// How the scene is drawn and sent.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOptions {
    /// Rate of the 3-D scene, Hz of flight time (time series stay at full rate).
    pub rate_hz: f64,
    /// Time-series rows buffered before a `send_columns` batch.
    pub series_batch_rows: usize,
    /// 3-D scene rows buffered before a `send_columns` batch.
    pub scene_batch_rows: usize,
    /// Points of the resampled cable curve.
    pub cable_points: usize,
    /// Length of the trails, seconds.
    pub trail_seconds: f64,
    /// Scale of the thrust arrows, metres per newton.
    pub thrust_scale_m_per_n: f64,
    /// Scale of the cable-force arrows, metres per newton.
    pub cable_force_scale_m_per_n: f64,
    /// The lowest point's 1σ covariance ellipsoid is drawn this many times
    /// its size (millimetres of mocap noise would be invisible at scale 1).
    pub covariance_scale: f64,
    /// Shown by the viewer as the recording's name.
    pub recording_name: Option<String>,
    /// Bound on connecting to a live viewer and on the final flush to it.
    pub connect_timeout: Duration,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            rate_hz: DEFAULT_RATE_HZ,
            series_batch_rows: DEFAULT_BATCH_ROWS,
            scene_batch_rows: DEFAULT_SCENE_BATCH_ROWS,
            cable_points: 32,
            trail_seconds: 2.0,
            thrust_scale_m_per_n: 0.25,
            cable_force_scale_m_per_n: 1.0,
            covariance_scale: 10.0,
            recording_name: None,
            connect_timeout: Duration::from_secs(5),
        }
    }
}

/// Counts of what the sink sent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SinkStats {
    /// Frames pushed.
    pub frames: u64,
    /// Rows of the 3-D scene (each has one estimated cable).
    pub scene_frames: u64,
    /// Rows that had a true cable.
    pub true_cable_frames: u64,
    /// Time-series rows, and the `send_columns` batches that carried them.
    pub series_rows: u64,
    pub series_batches: u64,
}

/// The Rerun scene sink. See the module docs.
pub struct RerunSink {
    rec: Option<RecordingStream>,
    live: Option<String>,
    scene: scene::Scene,
    series: series::SeriesBuffer,
    frames: u64,
    connect_timeout: Duration,
    interrupt: Option<Arc<AtomicBool>>,
}

impl RerunSink {
    /// Open the outputs, send the blueprint and the static scene, and (for a
    /// live viewer) check within `opts.connect_timeout` that it takes the stream.
    pub fn open(outputs: &Outputs, opts: SceneOptions) -> Result<Self, RerunError> {
        if !(opts.rate_hz.is_finite() && opts.rate_hz > 0.0) {
            return Err(RerunError::BadRate(opts.rate_hz));
        }
        let mut builder = RecordingStreamBuilder::new(APPLICATION_ID).with_default_blueprint(blueprint::default_blueprint());
        if let Some(name) = &opts.recording_name {
            builder = builder.recording_name(name.clone());
        }
        let rec = connect::open_stream(outputs, builder, opts.connect_timeout)?;
        let live = outputs.connect.clone().or_else(|| outputs.spawn.as_ref().map(|s| format!("the spawned viewer on port {}", s.port)));
        let sink = Self::from_stream(rec, live, opts)?;
        if let (Some(what), Some(rec)) = (&sink.live, &sink.rec) {
            connect::check_live(rec, what, sink.connect_timeout)?;
        }
        Ok(sink)
    }

    /// A sink over a stream built elsewhere (e.g. a memory sink). `live`
    /// names a live viewer among its sinks, if any.
    pub fn from_stream(rec: RecordingStream, live: Option<String>, opts: SceneOptions) -> Result<Self, RerunError> {
        rec.set_log_tick_enabled(false);
        rec.set_log_time_enabled(false);
        let scene = scene::Scene::new(&opts);
        scene.log_static(&rec, &opts)?;
        series::SeriesBuffer::log_styles(&rec)?;
        Ok(Self {
            rec: Some(rec),
            live,
            scene,
            series: series::SeriesBuffer::new(opts.series_batch_rows),
            frames: 0,
            connect_timeout: opts.connect_timeout,
            interrupt: None,
        })
    }

    /// Stop at the next `push` once `flag` is set (e.g. by a Ctrl-C handler):
    /// the recording is finished and `push` says stop.
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// What was sent so far.
    pub fn stats(&self) -> SinkStats {
        SinkStats {
            frames: self.frames,
            scene_frames: self.scene.frames,
            true_cable_frames: self.scene.true_cable_frames,
            series_rows: self.series.rows,
            series_batches: self.series.batches,
        }
    }

    /// Push one frame (the [`Sink`] impl wraps this with a [`SinkError`]).
    /// `Break`: interrupted; this frame was the last, and the recording is
    /// closed (complete), so it holds every frame the other sinks saw.
    pub fn push_frame(&mut self, frame: &Frame) -> Result<Flow, RerunError> {
        let rec = self.rec.as_ref().ok_or(RerunError::Finished)?;
        self.series.push(rec, frame)?;
        if self.scene.due(frame.t) {
            self.scene.push(rec, frame)?;
        }
        self.frames += 1;
        if self.interrupt.as_ref().is_some_and(|flag| flag.load(Ordering::Relaxed)) {
            self.close()?;
            tracing::warn!("interrupted: the Rerun recording was closed after {} frames", self.frames);
            return Ok(std::ops::ControlFlow::Break(()));
        }
        Ok(CONTINUE)
    }

    /// Send the buffered columns, flush, and drop the stream (which writes the
    /// .rrd footer). Idempotent.
    pub fn close(&mut self) -> Result<(), RerunError> {
        let Some(rec) = self.rec.take() else {
            return Ok(());
        };
        let sent = self.scene.send(&rec).and_then(|()| self.series.send(&rec));
        let flushed = match &self.live {
            Some(what) => connect::check_live(&rec, what, self.connect_timeout).map_err(|err| match err {
                RerunError::NoViewer { url, reason } => RerunError::ViewerLost { url, reason },
                other => other,
            }),
            None => Ok(()),
        };
        drop(rec);
        tracing::debug!(stats = ?self.stats(), "Rerun recording closed");
        sent.and(flushed)
    }
}

impl Sink for RerunSink {
    fn push(&mut self, frame: &Frame) -> Result<Flow, SinkError> {
        Ok(self.push_frame(frame)?)
    }

    fn finish(&mut self, _summary: &RunSummary) -> Result<(), SinkError> {
        Ok(self.close()?)
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        if let Err(err) = self.close() {
            tracing::warn!("closing the Rerun recording: {err}");
        }
    }
}
