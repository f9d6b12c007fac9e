//! ROS 1 bags (format 2.0, `#ROSBAG V2.0`), read in the sans-io style of the
//! MCAP reader: [`record`] parses records from a byte slice, [`Bag1Reader`]
//! walks a memory-mapped (or owned) bag over it.
//!
//! A bag is the magic, a bag header record (index position, connection and
//! chunk counts), then chunks (`none`, `bz2` or `lz4`; inside: connection and
//! message data records), each followed by index data records, and at the
//! index position the connections again and one chunk info record per chunk.
//! [`Bag1Reader::next_raw`] yields the messages in log-time order, as rosbag
//! reads through its index, as [`RawMessage`](crate::container::RawMessage)s
//! whose [`ChannelInfo`](crate::container::ChannelInfo) has the connection's
//! topic, `message_encoding` `ros1`, `schema_name` the ROS 1 type,
//! `schema_encoding` `ros1msg`, `schema_data` the `message_definition` and
//! `metadata` the `md5sum`, `callerid` and `latching` fields present. The log
//! and publish times are the record time; `sequence` is 0. Decode the data
//! with [`crate::ros1::Ros1Decoder`].
//!
//! **Time order** (`merge`; [`Bag1Reader::time_order`] says which way a bag
//! is read). At open, the index section's chunk infos give each chunk's
//! position and the time range of its messages; sorted by position, they go
//! to [`TimeOrder::of_spans`](crate::order::TimeOrder::of_spans):
//! - no chunk starts before an earlier one ends (what rosbag and rosbags
//!   write of a recording): the bag is read in file order, chunk by chunk,
//!   record order within a chunk, one chunk decompressed at a time (the
//!   fast path: the walk below, as before the index was used);
//! - chunks overlap (written topic by topic, merged, or two writers taking
//!   turns): the chunks are merged by their time ranges
//!   (`order::Merge`), each decompressed once the merge
//!   reaches its start time and dropped once read, so only the chunks that
//!   overlap the read position are held. A chunk is opened and walked by
//!   the same code as in file order (decompression, record parsing,
//!   connections, damage), its messages sorted by record time; equal times
//!   keep file order. A chunk that does not decompress is skipped and
//!   counted, as in file order; a message outside its chunk info's range is
//!   noted (it may come late, and the container reader counts it);
//! - no index to trust (a writer that never finished: index position 0; an
//!   index cut off, or one that does not list every chunk the bag header
//!   counts; a chunk info that ends before it starts; in a bag whose chunks
//!   overlap, a chunk info that points at no whole chunk record): read in
//!   file order and reported as [`OrderMethod::Window`](crate::order::OrderMethod::Window)
//!   with `time_ordered` unknown, for the container reader's bounded
//!   re-ordering window. Why the index was not used is noted in the damage.
//!
//! A chunk info that lists no message (a last chunk holding connections
//! only, which rosbags gives times 0) does not count towards the overlap.
//!
//! Damage is tolerated as in the MCAP reader and reported in
//! [`Damage`](crate::container::Damage): a bag whose writer never finished (index
//! position 0) is read to its end; a chunk cut by the end of the file is
//! salvaged up to the cut; a complete chunk that does not decompress to its
//! declared size is skipped; a bogus record is skipped to the next record that
//! parses and checks for its kind (resync), and inside a chunk likewise. Every
//! length is bounded by the bytes present and a chunk's decompressed size by
//! [`MAX_CHUNK_BYTES`](crate::container::MAX_CHUNK_BYTES).

mod decompress;
mod merge;
mod reader;
pub(crate) mod record;
#[cfg(test)]
mod tests;

pub use reader::Bag1Reader;
pub use record::MAGIC;

/// Whether `head` (the first bytes of a file) starts like a ROS 1 bag.
pub fn is_bag1(head: &[u8]) -> bool {
    head.starts_with(MAGIC)
}
