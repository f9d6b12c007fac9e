//! Recovery: rewrite everything readable in a truncated, unfinished or
//! damaged log as a valid, indexed MCAP file (profile `ros2`), keeping the
//! schemas, channels (with their metadata), metadata records, sequence
//! numbers and times, and report what was kept and what was lost.

use std::path::Path;

use crate::container::Damage;
use crate::container::RawReader;
use crate::error::Result;
use crate::writer::{LogWriter, SchemaSpec, WriterOptions};

/// What `recover` kept and lost.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoverReport {
    /// Messages written to the recovered file.
    pub kept: u64,
    /// Metadata records written.
    pub metadata: u64,
    /// What the reader could not read.
    pub damage: Damage,
    /// Size of the recovered file, bytes.
    pub bytes: u64,
}

impl RecoverReport {
    /// One line for the terminal.
    pub fn summary(&self) -> String {
        let lost = match self.damage.expected_messages {
            Some(n) if n > self.kept => format!(" ({} lost of {n} in the summary)", n - self.kept),
            _ => String::new(),
        };
        format!("kept {} messages{lost}, {} metadata records; {}", self.kept, self.metadata, self.damage.summary())
    }
}

/// Rewrite `broken` (a file or rosbag2 folder) as the single file `fixed`.
pub fn recover(broken: &Path, fixed: &Path) -> Result<RecoverReport> {
    recover_with(broken, fixed, &mut |_| {})
}

/// [`recover`], calling `progress` with the messages kept so far every 64k.
pub fn recover_with(broken: &Path, fixed: &Path, progress: &mut dyn FnMut(u64)) -> Result<RecoverReport> {
    let mut reader = RawReader::open(broken)?;
    let mut writer = LogWriter::create(fixed, &WriterOptions::default())?;
    let mut metadata_written = 0usize;
    let mut kept = 0u64;
    loop {
        let next = reader.next_raw();
        let Some(m) = next else { break };
        let ch = m.channel.clone();
        let (seq, log, publish) = (m.sequence, m.log_time, m.publish_time);
        let schema = SchemaSpec { name: ch.schema_name.clone(), encoding: ch.schema_encoding.clone(), data: ch.schema_data.clone() };
        let id = writer.channel(&ch.topic, &schema, &ch.message_encoding, &ch.metadata)?;
        writer.write(id, seq, log, publish, m.data)?;
        kept += 1;
        if kept.is_multiple_of(65536) {
            progress(kept);
        }
        metadata_written = copy_metadata(&reader, &mut writer, metadata_written)?;
    }
    metadata_written = copy_metadata(&reader, &mut writer, metadata_written)?;
    let bytes = writer.finish()?;
    Ok(RecoverReport { kept, metadata: metadata_written as u64, damage: reader.damage().clone(), bytes })
}

fn copy_metadata(reader: &RawReader, writer: &mut LogWriter, done: usize) -> Result<usize> {
    let all = reader.metadata();
    for (name, map) in &all[done..] {
        writer.write_metadata(name, map.clone())?;
    }
    Ok(all.len())
}
