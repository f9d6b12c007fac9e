//! ROS 1 bags (format 2.0, `#ROSBAG V2.0`), read in the sans-io style of the
//! MCAP reader: [`record`] parses records from a byte slice, [`Bag1Reader`]
//! walks a memory-mapped (or owned) bag over it.
//!
//! A bag is the magic, a bag header record (index position, connection and
//! chunk counts), then chunks (`none`, `bz2` or `lz4`; inside: connection and
//! message data records), each followed by index data records, and at the
//! index position the connections again and one chunk info record per chunk.
//! [`Bag1Reader::next_raw`] yields the messages in file order (chunk by chunk,
//! record order within a chunk) as [`RawMessage`](crate::reader::RawMessage)s
//! whose [`ChannelInfo`](crate::reader::ChannelInfo) has the connection's
//! topic, `message_encoding` `ros1`, `schema_name` the ROS 1 type,
//! `schema_encoding` `ros1msg`, `schema_data` the `message_definition` and
//! `metadata` the `md5sum`, `callerid` and `latching` fields present. The log
//! and publish times are the record time; `sequence` is 0. Decode the data
//! with [`crate::ros1::Ros1Decoder`].
//!
//! Damage is tolerated as in the MCAP reader and reported in
//! [`Damage`](crate::reader::Damage): a bag whose writer never finished (index
//! position 0) is read to its end; a chunk cut by the end of the file is
//! salvaged up to the cut; a complete chunk that does not decompress to its
//! declared size is skipped; a bogus record is skipped to the next record that
//! parses and checks for its kind (resync), and inside a chunk likewise. Every
//! length is bounded by the bytes present and a chunk's decompressed size by
//! [`MAX_CHUNK_BYTES`](crate::chunk::MAX_CHUNK_BYTES).

mod decompress;
mod reader;
pub(crate) mod record;

pub use reader::Bag1Reader;
pub use record::MAGIC;

/// Whether `head` (the first bytes of a file) starts like a ROS 1 bag.
pub fn is_bag1(head: &[u8]) -> bool {
    head.starts_with(MAGIC)
}
