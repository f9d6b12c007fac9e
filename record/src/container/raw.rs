//! The types every container shares: a [`RawMessage`] borrowed from the
//! reader, the [`ChannelInfo`] it came on, and the [`Damage`] a reading
//! counts (what could not be read, in every container's terms).

use std::collections::BTreeMap;
use std::sync::Arc;

/// Largest decompressed chunk accepted, bytes, in every container.
pub const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// Error texts kept in a damage report.
const MAX_ERRORS: usize = 32;

/// A channel of the log: topic, encoding and schema.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
    pub schema_name: String,
    pub schema_encoding: String,
    pub schema_data: Vec<u8>,
}

/// One message, borrowed from the reader until the next call.
#[derive(Debug, Clone, Copy)]
pub struct RawMessage<'a> {
    pub channel: &'a Arc<ChannelInfo>,
    pub sequence: u32,
    /// MCAP log time (record time), ns.
    pub log_time: u64,
    pub publish_time: u64,
    pub data: &'a [u8],
}

/// What could not be read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Damage {
    /// Bytes of the data section that were not read (cut records, skipped
    /// ranges, unreadable tails).
    pub bytes_unread: u64,
    /// Chunks dropped whole (bad CRC, bad compression, bad sizes).
    pub chunks_skipped: u64,
    /// Chunks cut short by the end of the file, salvaged up to the cut.
    pub chunks_partial: u64,
    /// Messages known lost whole: in a sqlite3 bag, the rows that damage made
    /// unreadable (by the file's row count when it can still be counted, else
    /// by the ids skipped), and rows with unusable fields.
    pub messages_lost: u64,
    /// Damaged ranges of rows skipped in a sqlite3 bag (each noted), whether
    /// or not the rows in them could be counted.
    pub row_ranges_skipped: u64,
    /// Messages on a channel the file never defined.
    pub unknown_channel: u64,
    /// Messages that failed to decode (typed reader).
    pub undecodable: u64,
    /// Files with no footer: recording did not finish (not a loss by itself).
    pub unfinished_files: u64,
    /// Messages the file's summary says it holds, when it has one.
    pub expected_messages: Option<u64>,
    /// The first error texts, each naming the file and offset.
    pub errors: Vec<String>,
}

impl Damage {
    /// No data was lost (an unfinished file read to its end is clean).
    pub fn is_clean(&self) -> bool {
        self.bytes_unread == 0
            && self.chunks_skipped == 0
            && self.chunks_partial == 0
            && self.messages_lost == 0
            && self.row_ranges_skipped == 0
            && self.unknown_channel == 0
            && self.undecodable == 0
    }

    pub(crate) fn note(&mut self, text: String) {
        tracing::debug!("{text}");
        if self.errors.len() < MAX_ERRORS {
            self.errors.push(text);
        }
    }

    /// One line: what was lost, or "no damage".
    pub fn summary(&self) -> String {
        if self.is_clean() {
            return if self.unfinished_files > 0 { "no damage (recording unfinished: no summary)".into() } else { "no damage".into() };
        }
        let mut parts = Vec::new();
        if self.bytes_unread > 0 {
            parts.push(format!("{} bytes unreadable", self.bytes_unread));
        }
        if self.chunks_skipped > 0 {
            parts.push(format!("{} chunks skipped", self.chunks_skipped));
        }
        if self.chunks_partial > 0 {
            parts.push(format!("{} chunks cut short", self.chunks_partial));
        }
        if self.messages_lost > 0 {
            parts.push(format!("{} messages lost", self.messages_lost));
        }
        if self.row_ranges_skipped > 0 {
            parts.push(format!("{} damaged row ranges skipped", self.row_ranges_skipped));
        }
        if self.unknown_channel > 0 {
            parts.push(format!("{} messages on undefined channels", self.unknown_channel));
        }
        if self.undecodable > 0 {
            parts.push(format!("{} messages undecodable", self.undecodable));
        }
        if let Some(first) = self.errors.first() {
            parts.push(format!("first error: {first}"));
        }
        parts.join(", ")
    }
}
