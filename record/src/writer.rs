//! The synchronous log writer under the recorder, `recover` and the
//! importers: an `mcap::Writer` with the `ros2` profile, zstd chunks, a
//! channel per topic registered on first use, and a file sink that can
//! `fsync` on flush. Write errors come back as [`RecordError::Write`].

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};

use crate::error::{RecordError, Result};
use crate::msg::RosMessage;

/// How a log file is written.
#[derive(Debug, Clone, PartialEq)]
pub struct WriterOptions {
    /// Target uncompressed chunk size, bytes (a chunk also ends at each flush).
    pub chunk_size: u64,
    /// zstd-compress chunks (otherwise chunks are stored uncompressed).
    pub compression: bool,
    /// `fsync` the file at every flush (survives power loss, not only kill -9).
    pub sync_on_flush: bool,
    /// zstd level (0 = zstd's default, 3). The default 1 is zstd's fastest
    /// regular level: a live recorder favours speed over ratio.
    pub zstd_level: u32,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions { chunk_size: 1 << 20, compression: true, sync_on_flush: false, zstd_level: 1 }
    }
}

/// A buffered file that can fsync on flush; `Seek` lets mcap patch chunk headers.
pub(crate) struct FileSink {
    inner: BufWriter<File>,
    sync_on_flush: bool,
}

impl Write for FileSink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.inner.write_all(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()?;
        if self.sync_on_flush {
            self.inner.get_ref().sync_data()?;
        }
        Ok(())
    }
}

impl Seek for FileSink {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// Writes one MCAP log, registering a schema and channel per topic.
pub struct LogWriter {
    mcap: mcap::Writer<FileSink>,
    channels: HashMap<(String, String), u16>,
    path: PathBuf,
    messages: u64,
}

/// The schema of a channel as found in (or written to) a log.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SchemaSpec {
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

impl SchemaSpec {
    /// The `ros2msg` schema of one of this crate's message types.
    pub fn of<T: RosMessage>() -> SchemaSpec {
        SchemaSpec { name: T::TYPE.into(), encoding: "ros2msg".into(), data: T::schema().as_bytes().to_vec() }
    }
}

impl LogWriter {
    /// Create (truncate) `path` and write the header (profile `ros2`).
    pub fn create(path: &Path, opts: &WriterOptions) -> Result<LogWriter> {
        let file = File::create(path).map_err(|e| RecordError::io(path, e))?;
        let sink = FileSink { inner: BufWriter::with_capacity(64 << 10, file), sync_on_flush: opts.sync_on_flush };
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("catbench-record ", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(opts.chunk_size))
            .compression(opts.compression.then_some(mcap::Compression::Zstd))
            .compression_level(opts.zstd_level);
        let mcap = options.create(sink).map_err(|e| write_error(path, e))?;
        Ok(LogWriter { mcap, channels: HashMap::new(), path: path.to_path_buf(), messages: 0 })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// The channel id for `topic` with `schema`, adding schema and channel on
    /// first use (one channel per topic and schema name).
    pub fn channel(&mut self, topic: &str, schema: &SchemaSpec, message_encoding: &str, metadata: &BTreeMap<String, String>) -> Result<u16> {
        let key = (topic.to_string(), schema.name.clone());
        if let Some(id) = self.channels.get(&key) {
            return Ok(*id);
        }
        let path = &self.path;
        let schema_id = self.mcap.add_schema(&schema.name, &schema.encoding, &schema.data).map_err(|e| write_error(path, e))?;
        let id = self.mcap.add_channel(schema_id, topic, message_encoding, metadata).map_err(|e| write_error(path, e))?;
        self.channels.insert(key, id);
        Ok(id)
    }

    /// The channel id for `topic` carrying `T` in CDR.
    pub fn channel_for<T: RosMessage>(&mut self, topic: &str) -> Result<u16> {
        self.channel(topic, &SchemaSpec::of::<T>(), "cdr", &BTreeMap::new())
    }

    /// Write one message's encoded bytes; times in nanoseconds.
    pub fn write(&mut self, channel_id: u16, sequence: u32, log_time: u64, publish_time: u64, data: &[u8]) -> Result<()> {
        let header = MessageHeader { channel_id, sequence, log_time, publish_time };
        self.mcap.write_to_known_channel(&header, data).map_err(|e| write_error(&self.path, e))?;
        self.messages += 1;
        Ok(())
    }

    /// Write a metadata record.
    pub fn write_metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<()> {
        self.mcap.write_metadata(&Metadata { name: name.into(), metadata }).map_err(|e| write_error(&self.path, e))
    }

    /// End the open chunk and hand everything to the OS (and disk, if
    /// `sync_on_flush`): a crash after this loses nothing written before it.
    pub fn flush(&mut self) -> Result<()> {
        self.mcap.flush().map_err(|e| write_error(&self.path, e))
    }

    /// Write the summary, indexes and footer; returns the file size in bytes.
    pub fn finish(mut self) -> Result<u64> {
        self.mcap.finish().map_err(|e| write_error(&self.path, e))?;
        let mut sink = self.mcap.into_inner();
        sink.flush().map_err(|e| RecordError::io(&self.path, e))?;
        sink.inner.stream_position().map_err(|e| RecordError::io(&self.path, e))
    }
}

/// The error with its causes (the OS error behind an mcap I/O error).
fn write_error(path: &Path, e: mcap::McapError) -> RecordError {
    let mut text = format!("{}: {e}", path.display());
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        text.push_str(&format!(": {c}"));
        cause = c.source();
    }
    RecordError::Write(text)
}
