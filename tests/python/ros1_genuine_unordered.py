"""Writes the flight of unordered_write.py (its flight.json) as ROS 1 bags
with the genuine ROS 1 `rosbag` library (Debian's python3-rosbag, for
Debian's own /usr/bin/python3), uncompressed, chunks of 16 kB:

    OUTDIR/by_topic_genuine.bag   all of A's poses, then all of B's
    OUTDIR/ordered_genuine.bag    the same poses in time order

The messages are those of ros1_genuine_write.py (geometry_msgs/PoseStamped
on the VRPN topics, header seq counting every pose of the flight).

Usage: ros1_genuine_unordered.py FLIGHT.json OUTDIR (unordered_write.py
runs it, given the interpreter)
Prints one JSON line: {NAME: {"spans", "chunk_ranges", "file_order_times"}}
for each bag, as rosbag's own index (its chunk infos and index entries)
gives them: the chunks' time spans and byte ranges in file order, and the
log times of the messages in file order (unordered_write.py counts from
these what it counts for its own files).
"""

import json
import struct
import sys
from pathlib import Path

import rosbag

from ros1_genuine_write import pose_msg, stamp

CHUNK_THRESHOLD = 16 * 1024


def ns(t):
    return t.secs * 10**9 + t.nsecs


def facts(path: Path):
    """What rosbag's index says of the bag, and the file order of its messages."""
    with rosbag.Bag(str(path)) as bag:
        chunks = sorted(bag._chunks, key=lambda c: c.pos)
        spans = [(ns(c.start_time), ns(c.end_time)) for c in chunks]
        with open(path, "rb") as f:
            ranges = []
            for c in chunks:
                f.seek(c.pos)
                (header_len,) = struct.unpack("<I", f.read(4))
                f.seek(c.pos + 4 + header_len)
                (data_len,) = struct.unpack("<I", f.read(4))
                ranges.append([c.pos, 8 + header_len + data_len])
        # Messages in the order of the chunks in the file, and in each chunk
        # in the order of its records (rosbag's index entries carry offsets).
        entries = sorted((e for conn in bag._connection_indexes.values() for e in conn), key=lambda e: (e.chunk_pos, e.offset))
        times = [ns(e.time) for e in entries]
    return {"spans": [list(s) for s in spans], "chunk_ranges": ranges, "file_order_times": times}


def write(path: Path, topics, poses):
    with rosbag.Bag(str(path), "w", compression="none", chunk_threshold=CHUNK_THRESHOLD) as bag:
        for m in poses:
            bag.write(topics[m["which"]], pose_msg(m, m["seq"]), stamp(m["stamp_ns"]))


def main() -> int:
    flight = json.load(open(sys.argv[1]))
    out = Path(sys.argv[2])
    topics, poses = flight["topics"], flight["poses"]
    for seq, m in enumerate(poses):
        m["seq"] = seq
    by_topic = [m for m in poses if m["which"] == 0] + [m for m in poses if m["which"] == 1]
    write(out / "by_topic_genuine.bag", topics, by_topic)
    write(out / "ordered_genuine.bag", topics, poses)
    print(json.dumps({name: facts(out / name) for name in ("by_topic_genuine.bag", "ordered_genuine.bag")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
