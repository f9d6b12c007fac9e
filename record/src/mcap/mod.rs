//! MCAP, the container of catbench's own logs, of rosbag2's MCAP storage
//! and of any other MCAP file: [`McapReader`] reads a file or a rosbag2
//! folder of them. Parsing is sans-io — `chunk` reads chunks and the
//! summary out of bytes, `order` plans a file's chunks in time order — and
//! only the reader touches files (through a memory map).

mod chunk;
mod order;
mod reader;

pub use chunk::MAX_CHUNK_BYTES;
pub use reader::McapReader;
