//! ROS 1 bags from writers that are not ours (`tests/python/ros1_write_bag.py`):
//! Debian's genuine ROS 1 `rosbag` library, run by `CATBENCH_ROS1_PYTHON`
//! (default `/usr/bin/python3`, where `apt-get install python3-rosbag
//! python3-geometry-msgs python3-tf2-msgs` puts it), and `rosbags` in the
//! venv. Without `rosbag` the tests print a note and pass, unless `CI` is
//! set — then they fail. Included by `#[path]` from the tests that need it.
#![allow(dead_code)]

use record::Container;
use std::path::{Path, PathBuf};
use std::process::Command;

use record::bag1::Bag1Reader;
use serde_json::Value;

/// The interpreter with Debian's `rosbag`, or `None` (with a note) outside CI.
pub fn rosbag_python() -> Option<PathBuf> {
    let py = std::env::var_os("CATBENCH_ROS1_PYTHON").map_or_else(|| PathBuf::from("/usr/bin/python3"), PathBuf::from);
    let probe = Command::new(&py).args(["-c", "import rosbag, genpy, geometry_msgs.msg, tf2_msgs.msg, std_msgs.msg"]).output();
    match probe {
        Ok(o) if o.status.success() => Some(py),
        _ if std::env::var_os("CI").is_some() => {
            panic!(
                "{}: cannot import rosbag (apt-get install python3-rosbag python3-geometry-msgs python3-tf2-msgs) and CI is set: the ROS 1 checks cannot be skipped",
                py.display()
            )
        }
        _ => {
            eprintln!(
                "note: {} cannot import rosbag: skipping the ROS 1 bag checks (apt-get install python3-rosbag python3-geometry-msgs python3-tf2-msgs)",
                py.display()
            );
            None
        }
    }
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python/ros1_write_bag.py")
}

/// One message as the writer printed it.
#[derive(Debug, Clone)]
pub struct Written {
    pub topic: String,
    pub type_name: String,
    pub log_time: u64,
    pub msg: Value,
}

/// Write `n` frames to `path` with `writer` (`rosbag` or `rosbags`) in
/// `compression`; the messages written, in order.
pub fn write_bag(py: &Path, writer: &str, path: &Path, n: u32, compression: &str) -> Vec<Written> {
    let out = Command::new(py).arg(script()).args([writer]).arg(path).args([&n.to_string(), compression]).output().unwrap();
    assert!(out.status.success(), "{writer} {compression}: {}", String::from_utf8_lossy(&out.stderr));
    let lines = String::from_utf8(out.stdout).unwrap();
    lines
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            Written {
                topic: v["topic"].as_str().unwrap().into(),
                type_name: v["type"].as_str().unwrap().into(),
                log_time: v["log_time"].as_u64().unwrap(),
                msg: v["msg"].clone(),
            }
        })
        .collect()
}

/// (end offset, messages) of each chunk record, from the genuine rosbag's
/// own index of the bag.
pub fn chunk_ends(py: &Path, path: &Path) -> Vec<(usize, usize)> {
    let code = "import json, sys, rosbag\nb = rosbag.Bag(sys.argv[1])\nfor c in b._chunks:\n    h = b._chunk_headers[c.pos]\n    print(json.dumps([h.data_pos + h.compressed_size, sum(c.connection_counts.values())]))";
    let out = Command::new(py).args(["-c", code]).arg(path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str::<(usize, usize)>(l).unwrap()).collect()
}

/// A raw message: topic, ROS 1 type, record time, data.
pub type Raw = (String, String, u64, Vec<u8>);

/// Every message of `reader`, decoding each with its connection's decoder
/// (errors counted, not fatal: damaged data may not decode).
pub fn read_raw(reader: &mut Bag1Reader) -> (Vec<Raw>, usize) {
    let mut out = Vec::new();
    let mut undecodable = 0;
    while let Some(m) = reader.next_raw() {
        if let Ok(Some(d)) = record::ros1::Ros1Decoder::for_channel(m.channel) {
            undecodable += usize::from(d.decode(m.data).is_err());
        }
        out.push((m.channel.topic.clone(), m.channel.schema_name.clone(), m.log_time, m.data.to_vec()));
    }
    (out, undecodable)
}
