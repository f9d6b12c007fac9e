//! The recorder: a live control loop hands messages to a writer thread over a
//! bounded queue and never blocks. Messages are CDR-encoded on the caller's
//! side (the writer thread, polling the queue every 5 ms, only
//! compresses and writes). When the queue is
//! full the newest message is dropped and counted (`Logged::Dropped`,
//! `RecordStats::dropped`). The writer ends a chunk and flushes it to the OS
//! every `flush_interval` (default 100 ms), so a crash or kill -9 loses at
//! most the messages logged since the last flush. The first write error
//! (disk full, permission, closed handle) sticks: every later `log_*` call
//! returns it, and so does `finish()`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError};

use crate::cdr;
use crate::error::{RecordError, Result};
use crate::msg::{self, RosMessage};
use crate::params::Params;
use crate::topics::{self, METADATA_NAME};
use crate::writer::{LogWriter, SchemaSpec, WriterOptions};

/// How the recorder behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Time between flushes: the most a crash can lose.
    pub flush_interval: Duration,
    /// Messages the queue holds before `log_*` starts dropping.
    pub queue_capacity: usize,
    pub writer: WriterOptions,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions { flush_interval: Duration::from_millis(100), queue_capacity: 1 << 18, writer: WriterOptions::default() }
    }
}

/// What a `log_*` call did with the message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Logged {
    /// In the queue; the writer thread will write it.
    Queued,
    /// The queue was full: this message was dropped (and counted).
    Dropped,
}

/// What a recording wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RecordStats {
    /// Messages handed to `log_*` (queued or dropped).
    pub logged: u64,
    /// Messages written to the file.
    pub written: u64,
    /// Messages dropped because the queue was full.
    pub dropped: u64,
    /// Flushes done (periodic and final).
    pub flushes: u64,
    /// Size of the finished file, bytes.
    pub bytes: u64,
}

enum Job {
    Channel { id: u16, topic: String, schema: SchemaSpec },
    Message { id: u16, log_time: u64, data: Vec<u8> },
}

#[derive(Default)]
struct Shared {
    logged: AtomicU64,
    dropped: AtomicU64,
    written: AtomicU64,
    flushed: AtomicU64,
    flushes: AtomicU64,
    error: OnceLock<String>,
}

/// Records a flight to an MCAP log from any thread without blocking.
pub struct Recorder {
    tx: Option<Sender<Job>>,
    /// Encoded-message buffers coming back from the writer for reuse.
    pool: Receiver<Vec<u8>>,
    shared: Arc<Shared>,
    channels: Mutex<HashMap<String, (u16, &'static str)>>,
    thread: Option<JoinHandle<Result<u64>>>,
    path: PathBuf,
}

macro_rules! typed_log {
    ($($(#[$doc:meta])* $name:ident($t:ty) => $topic:expr;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&self, msg: &$t, log_time_ns: u64) -> Result<Logged> {
                self.log($topic, msg, log_time_ns)
            }
        )*
    };
}

impl Recorder {
    /// Create `path`, write the header and the `catbench` metadata record,
    /// register the default channels and start the writer thread.
    pub fn create(path: impl AsRef<Path>, params: &Params, options: RecorderOptions) -> Result<Recorder> {
        let path = path.as_ref().to_path_buf();
        let mut writer = LogWriter::create(&path, &options.writer)?;
        writer.write_metadata(METADATA_NAME, params.to_metadata())?;
        writer.flush()?;
        let (tx, rx) = crossbeam_channel::bounded(options.queue_capacity.max(1));
        let (pool_tx, pool) = crossbeam_channel::bounded(4096);
        let shared = Arc::new(Shared::default());
        let thread_shared = Arc::clone(&shared);
        let interval = options.flush_interval;
        let thread = std::thread::Builder::new()
            .name("catbench-recorder".into())
            .spawn(move || writer_loop(writer, rx, &pool_tx, &thread_shared, interval))
            .map_err(|e| RecordError::Recorder(format!("cannot start the writer thread: {e}")))?;
        Ok(Recorder { tx: Some(tx), pool, shared, channels: Mutex::new(HashMap::new()), thread: Some(thread), path })
    }

    /// The log being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Queue `msg` on `topic` with MCAP log time `log_time_ns` (record time,
    /// ns since the epoch). Never blocks, except the first message on a new
    /// topic, which waits for queue space to register its channel.
    pub fn log<T: RosMessage>(&self, topic: &str, msg: &T, log_time_ns: u64) -> Result<Logged> {
        self.check_error()?;
        let id = self.channel_id::<T>(topic)?;
        let mut data = self.pool.try_recv().unwrap_or_else(|_| Vec::with_capacity(128));
        data.clear();
        cdr::encode_into(msg, &mut data)?;
        self.shared.logged.fetch_add(1, Ordering::Relaxed);
        let tx = self.tx.as_ref().expect("sender lives until finish");
        match tx.try_send(Job::Message { id, log_time: log_time_ns, data }) {
            Ok(()) => Ok(Logged::Queued),
            Err(TrySendError::Full(_)) => {
                self.shared.dropped.fetch_add(1, Ordering::Relaxed);
                Ok(Logged::Dropped)
            }
            Err(TrySendError::Disconnected(_)) => Err(self.stopped_error()),
        }
    }

    /// [`Recorder::log`] stamped with the wall clock.
    pub fn log_now<T: RosMessage>(&self, topic: &str, msg: &T) -> Result<Logged> {
        self.log(topic, msg, now_ns())
    }

    typed_log! {
        /// Mocap pose of A on `/cf_a/pose`.
        log_pose_a(msg::PoseStamped) => topics::POSE_A;
        /// Mocap pose of B on `/cf_b/pose`.
        log_pose_b(msg::PoseStamped) => topics::POSE_B;
        /// Transforms on `/tf`.
        log_tf(msg::TfMessage) => topics::TF;
        /// Desired catenary state on `/catenary/setpoint`.
        log_catenary_setpoint(msg::CatenarySetpoint) => topics::CATENARY_SETPOINT;
        /// A's setpoint on `/cf_a/setpoint`.
        log_setpoint_a(msg::QuadSetpoint) => topics::SETPOINT_A;
        /// B's setpoint on `/cf_b/setpoint`.
        log_setpoint_b(msg::QuadSetpoint) => topics::SETPOINT_B;
        /// Estimated cable on `/catenary/state`.
        log_catenary_state(msg::CatenaryState) => topics::CATENARY_STATE;
        /// The estimated cable as a line strip on `/catenary/marker`.
        log_catenary_marker(msg::Marker) => topics::CATENARY_MARKER;
        /// Estimated lowest point on `/catenary/lowest_point`.
        log_lowest_point(msg::PointStamped) => topics::LOWEST_POINT;
        /// Desired lowest point on `/catenary/lowest_point_desired`.
        log_lowest_point_desired(msg::PointStamped) => topics::LOWEST_POINT_DESIRED;
        /// A's controller output on `/cf_a/control`.
        log_control_a(msg::QuadControl) => topics::CONTROL_A;
        /// B's controller output on `/cf_b/control`.
        log_control_b(msg::QuadControl) => topics::CONTROL_B;
        /// True lowest point (simulator) on `/sim/lowest_point`.
        log_sim_lowest_point(msg::PointStamped) => topics::SIM_LOWEST_POINT;
        /// True pose of A (simulator) on `/sim/cf_a/pose`.
        log_sim_pose_a(msg::PoseStamped) => topics::SIM_POSE_A;
        /// True pose of B (simulator) on `/sim/cf_b/pose`.
        log_sim_pose_b(msg::PoseStamped) => topics::SIM_POSE_B;
        /// True cable (simulator) on `/sim/cable`.
        log_sim_cable(msg::CatenaryState) => topics::SIM_CABLE;
        /// Where the load hangs (simulator) on `/sim/hook`.
        log_sim_hook(msg::PointStamped) => topics::SIM_HOOK;
    }

    /// Messages on disk (handed to the OS at a flush) so far.
    pub fn flushed(&self) -> u64 {
        self.shared.flushed.load(Ordering::Acquire)
    }

    /// Counts so far (`bytes` is 0 until finished).
    pub fn stats(&self) -> RecordStats {
        let s = &self.shared;
        RecordStats {
            logged: s.logged.load(Ordering::Relaxed),
            written: s.written.load(Ordering::Relaxed),
            dropped: s.dropped.load(Ordering::Relaxed),
            flushes: s.flushes.load(Ordering::Relaxed),
            bytes: 0,
        }
    }

    /// Write everything queued, the summary and indexes, close the file.
    pub fn finish(mut self) -> Result<RecordStats> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<RecordStats> {
        drop(self.tx.take());
        let Some(thread) = self.thread.take() else {
            return Err(RecordError::Recorder("already finished".into()));
        };
        let bytes = thread.join().map_err(|_| RecordError::Recorder("the writer thread panicked".into()))??;
        let mut stats = self.stats();
        stats.bytes = bytes;
        Ok(stats)
    }

    fn channel_id<T: RosMessage>(&self, topic: &str) -> Result<u16> {
        let mut channels = self.channels.lock().map_err(|_| RecordError::Recorder("channel table poisoned".into()))?;
        if let Some(&(id, ty)) = channels.get(topic) {
            if ty != T::TYPE {
                return Err(RecordError::BadMessage { topic: topic.into(), what: format!("already has type {ty}, not {}", T::TYPE) });
            }
            return Ok(id);
        }
        let id = u16::try_from(channels.len()).map_err(|_| RecordError::Recorder("too many topics".into()))?;
        let tx = self.tx.as_ref().expect("sender lives until finish");
        tx.send(Job::Channel { id, topic: topic.to_string(), schema: SchemaSpec::of::<T>() }).map_err(|_| self.stopped_error())?;
        channels.insert(topic.to_string(), (id, T::TYPE));
        Ok(id)
    }

    fn check_error(&self) -> Result<()> {
        match self.shared.error.get() {
            Some(e) => Err(RecordError::Write(e.clone())),
            None => Ok(()),
        }
    }

    fn stopped_error(&self) -> RecordError {
        match self.shared.error.get() {
            Some(e) => RecordError::Write(e.clone()),
            None => RecordError::Recorder("the writer thread stopped".into()),
        }
    }
}

impl Drop for Recorder {
    /// Dropping without `finish()` still finishes the file (errors are logged).
    fn drop(&mut self) {
        if self.thread.is_some()
            && let Err(e) = self.shutdown()
        {
            tracing::error!("recorder {}: {e}", self.path.display());
        }
    }
}

/// Nanoseconds since the Unix epoch, by the wall clock.
pub fn now_ns() -> u64 {
    SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// How often the writer thread polls the queue. Polling (rather than blocking
/// on the channel) means a `log_*` call never pays for waking the writer.
/// 5 ms: at 1 M msg/s the queue holds 5,000 messages (of 262,144) at a
/// wake-up, and an idle recorder wakes 200 times a second, not 1,000.
const POLL: Duration = Duration::from_millis(5);

/// A message waiting for the next flush: its channel, log time and payload.
type Pending = (u16, u64, Vec<u8>);
/// Messages held for sorting at most; past it they are written (sorted)
/// before the flush is due.
const PENDING_MAX: usize = 65_536;

fn writer_loop(mut writer: LogWriter, rx: Receiver<Job>, pool: &Sender<Vec<u8>>, shared: &Shared, interval: Duration) -> Result<u64> {
    let mut out = Out { ids: Vec::new(), sequence: 0, pending: Vec::new(), next_flush: Instant::now() + interval, interval };
    let mut failed: Option<RecordError> = None;
    let mut open = true;
    while open {
        loop {
            let job = match rx.try_recv() {
                Ok(job) => job,
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    open = false;
                    break;
                }
            };
            if failed.is_some() {
                continue;
            }
            let step = match job {
                Job::Channel { id, topic, schema } => writer.channel(&topic, &schema, "cdr", &Default::default()).map(|mcap_id| {
                    if out.ids.len() <= id as usize {
                        out.ids.resize(id as usize + 1, 0);
                    }
                    out.ids[id as usize] = mcap_id;
                }),
                Job::Message { id, log_time, data } => {
                    out.pending.push((id, log_time, data));
                    // Memory stays bounded whatever the flush interval.
                    if out.pending.len() >= PENDING_MAX { out.write_pending(&mut writer, pool, shared) } else { Ok(()) }
                }
            };
            if let Err(e) = step.and_then(|()| out.flush_if_due(&mut writer, pool, shared)) {
                let _ = shared.error.set(sticky_text(&e));
                failed = Some(e);
            }
        }
        if failed.is_none()
            && let Err(e) = out.flush_if_due(&mut writer, pool, shared)
        {
            let _ = shared.error.set(sticky_text(&e));
            failed = Some(e);
        }
        if open {
            std::thread::sleep(POLL);
        }
    }
    if failed.is_none()
        && let Err(e) = out.write_pending(&mut writer, pool, shared)
    {
        let _ = shared.error.set(sticky_text(&e));
        failed = Some(e);
    }
    if let Some(e) = failed {
        return Err(e);
    }
    let written = writer.messages();
    let bytes = writer.finish().inspect_err(|e| {
        let _ = shared.error.set(sticky_text(e));
    })?;
    shared.flushes.fetch_add(1, Ordering::Relaxed);
    shared.flushed.store(written, Ordering::Release);
    Ok(bytes)
}

/// The writer thread's output side: the messages since the last flush,
/// written at each flush sorted by log time (stably). Callers on several
/// threads (DDS callbacks, a control loop) take their log times apart from
/// the order in which they queue, so the queue's order is not quite time
/// order; sorted here, every flush's chunk is in time order, and nothing
/// reaches the file later than it would have (a chunk goes to disk at a
/// flush anyway). A message that arrives after the flush of a later one
/// makes its chunk overlap the one before: the index says so, and the
/// readers merge them (`record::order`).
struct Out {
    ids: Vec<u16>,
    sequence: u32,
    pending: Vec<Pending>,
    next_flush: Instant,
    interval: Duration,
}

impl Out {
    fn write_pending(&mut self, writer: &mut LogWriter, pool: &Sender<Vec<u8>>, shared: &Shared) -> Result<()> {
        if !self.pending.is_sorted_by_key(|p| p.1) {
            self.pending.sort_by_key(|p| p.1);
        }
        for (id, log_time, data) in self.pending.drain(..) {
            self.sequence = self.sequence.wrapping_add(1);
            writer.write(self.ids[id as usize], self.sequence, log_time, log_time, &data)?;
            shared.written.fetch_add(1, Ordering::Relaxed);
            let _ = pool.try_send(data);
        }
        Ok(())
    }

    fn flush_if_due(&mut self, writer: &mut LogWriter, pool: &Sender<Vec<u8>>, shared: &Shared) -> Result<()> {
        let now = Instant::now();
        if now < self.next_flush {
            return Ok(());
        }
        self.write_pending(writer, pool, shared)?;
        writer.flush()?;
        shared.flushes.fetch_add(1, Ordering::Relaxed);
        shared.flushed.store(writer.messages(), Ordering::Release);
        self.next_flush = now + self.interval;
        Ok(())
    }
}

/// The text `log_*` calls return as `RecordError::Write` once the writer failed.
fn sticky_text(e: &RecordError) -> String {
    match e {
        RecordError::Write(text) => text.clone(),
        other => other.to_string(),
    }
}
