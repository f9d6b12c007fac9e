"""Writes the flight of lab_write.py (its `flight(seconds)`, its topics and
reference) in orders that are valid but not time order, as writers other
than catbench leave them, for the time-order tests (tests/it/time_order.rs):

    OUTDIR/ordered/             rosbag2 MCAP in time order (rosbags; the baseline)
    OUTDIR/ordered_sqlite3/     rosbag2 sqlite3 in time order (rosbags)
    OUTDIR/by_topic.mcap        the Python `mcap` writer: all of A, then all of B
                                (zstd chunks of 256 kB, profile ros2, ros2msg schema)
    OUTDIR/by_topic_sqlite3/    rosbag2 sqlite3 (rosbags' Writer): A's rows, then B's
    OUTDIR/interleaved.mcap     the `mcap` writer (lz4): A's next 3 s, then B's same
                                3 s, and so on, a chunk closed at each block: every
                                B chunk overlaps the A chunk before it, no other
    OUTDIR/staggered.mcap       the `mcap` writer (zstd): two writers flushing every
                                3 s, B half a block after A, each block a chunk in
                                the order they close: every chunk overlaps its
                                neighbours by half
    OUTDIR/ref.csv              the reference the flight follows (100 Hz)
    OUTDIR/flight.json          the poses, for ros1_genuine_unordered.py

and, given ROS1_PYTHON (Debian's /usr/bin/python3, the only one that can
import the genuine ROS 1 rosbag), ros1_genuine_unordered.py's bags:

    OUTDIR/by_topic_genuine.bag ROS 1, genuine rosbag, chunks of 16 kB: A, then B
    OUTDIR/ordered_genuine.bag  the same, in time order

Usage: unordered_write.py OUTDIR SECONDS [ROS1_PYTHON]
Prints one JSON line: {"poses_a", "poses_b", "t0_ns", "files": {NAME: {...}}},
where each chunked file lists, as its own index gives them and independently
of catbench, its chunks' time spans and byte ranges, the overlap counts these
imply (as docs/FORMAT.md defines them: a chunk overlaps when it starts before
an earlier chunk in the file ends; max_overlap is the most chunks sharing one
instant) and the inversions of log time in file order.
"""

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin
from rosbags.typesys import Stores, get_typestore

import lab_write

SCHEMA = "geometry_msgs/msg/PoseStamped"
CHUNK_SIZE = 256 * 1024
BLOCK_NS = 3_000_000_000


def by_topic(poses):
    """All of A's poses, then all of B's (each in time order)."""
    return [m for m in poses if m["which"] == 0] + [m for m in poses if m["which"] == 1]


def blocks(poses, phase_b_ns):
    """The poses cut into blocks of BLOCK_NS per quadrotor, as two writers
    that each flush every BLOCK_NS would leave them: A's blocks end at
    multiples of BLOCK_NS from the first pose, B's `phase_b_ns` later; the
    blocks come in the order they end (A first at a tie). A list of lists."""
    out = {}
    for m in poses:
        phase = phase_b_ns if m["which"] == 1 else 0
        rel = m["stamp_ns"] - lab_write.T0_NS
        end = phase + ((rel - phase) // BLOCK_NS + 1) * BLOCK_NS
        out.setdefault((end, m["which"]), []).append(m)
    return [out[key] for key in sorted(out)]


def write_mcap(path: Path, groups, compression):
    """The Python `mcap` writer, profile ros2: each group of poses in turn,
    a chunk closed after each group (and whenever one reaches CHUNK_SIZE)."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    msgdef, _ = ts.generate_msgdef(SCHEMA, ros_version=2)
    with open(path, "wb") as f:
        w = McapWriter(f, chunk_size=CHUNK_SIZE, compression=compression)
        w.start(profile="ros2", library="catbench tests/python/unordered_write.py")
        schema = w.register_schema(name=SCHEMA, encoding="ros2msg", data=msgdef.encode())
        channels = [w.register_channel(topic=t, message_encoding="cdr", schema_id=schema) for t in lab_write.TOPICS]
        sequence = [0, 0]
        for group in groups:
            for m, msg in lab_write.ros2_messages(ts, group):
                which = m["which"]
                sequence[which] += 1
                data = ts.serialize_cdr(msg, SCHEMA)
                w.add_message(channels[which], log_time=m["stamp_ns"], data=data, publish_time=m["stamp_ns"], sequence=sequence[which])
            w.flush()
        w.finish()


def write_sqlite3_by_topic(path: Path, poses):
    """rosbags' rosbag2 Writer, sqlite3 storage: A's rows inserted first, then B's."""
    lab_write.write_rosbag2(path, by_topic(poses), StoragePlugin.SQLITE3)


def overlap(spans):
    """chunks, overlapping_chunks, max_overlap of time spans in file order."""
    overlapping, end = 0, None
    for s, e in spans:
        if end is not None and s < end:
            overlapping += 1
        end = e if end is None else max(end, e)
    events = sorted([(s, 0) for s, _ in spans] + [(e, 1) for _, e in spans])
    now = most = 0
    for _, kind in events:
        now += 1 if kind == 0 else -1
        most = max(most, now)
    return {"chunks": len(spans), "overlapping_chunks": overlapping, "max_overlap": most}


def inversions(times):
    """Messages whose log time is earlier than one before them in file order."""
    late, latest = 0, None
    for t in times:
        if latest is not None and t < latest:
            late += 1
        latest = t if latest is None else max(latest, t)
    return late


def facts_of(spans, chunk_ranges, times):
    out = overlap(spans)
    out.update({"spans": spans, "chunk_ranges": chunk_ranges, "messages": len(times), "file_order_inversions": inversions(times)})
    return out


def mcap_facts(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        times = [m.log_time for _, _, m in reader.iter_messages(log_time_order=False)]
    spans = [[c.message_start_time, c.message_end_time] for c in chunks]
    return facts_of(spans, [[c.chunk_start_offset, c.chunk_length] for c in chunks], times)


def sqlite3_facts(folder: Path):
    db = next(folder.glob("*.db3"))
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    times = [t for (t,) in con.execute("SELECT timestamp FROM messages ORDER BY id")]
    page_size = con.execute("PRAGMA page_size").fetchone()[0]
    con.close()
    return {"file": db.name, "messages": len(times), "page_size": page_size, "file_order_inversions": inversions(times)}


def main() -> int:
    out = Path(sys.argv[1])
    seconds = float(sys.argv[2])
    poses = lab_write.flight(seconds)
    lab_write.write_rosbag2(out / "ordered", poses, StoragePlugin.MCAP)
    lab_write.write_rosbag2(out / "ordered_sqlite3", poses, StoragePlugin.SQLITE3)
    mine = by_topic(poses)
    write_mcap(out / "by_topic.mcap", [[m for m in mine if m["which"] == 0], [m for m in mine if m["which"] == 1]], CompressionType.ZSTD)
    write_sqlite3_by_topic(out / "by_topic_sqlite3", poses)
    write_mcap(out / "interleaved.mcap", blocks(poses, 0), CompressionType.LZ4)
    write_mcap(out / "staggered.mcap", blocks(poses, BLOCK_NS // 2), CompressionType.ZSTD)
    with open(out / "ref.csv", "w") as f:
        f.write("t,x,y,z,yaw,s\n")
        for k in range(int(seconds * lab_write.RATE_HZ) + 2):
            t = k / lab_write.RATE_HZ
            f.write(",".join(repr(v) for v in (t,) + lab_write.reference(t)) + "\n")
    with open(out / "flight.json", "w") as f:
        json.dump({"topics": lab_write.TOPICS, "poses": poses}, f)
    files = {name: mcap_facts(out / name) for name in ("by_topic.mcap", "interleaved.mcap", "staggered.mcap")}
    files["ordered"] = mcap_facts(next((out / "ordered").glob("*.mcap")))
    files["by_topic_sqlite3"] = sqlite3_facts(out / "by_topic_sqlite3")
    files["ordered_sqlite3"] = sqlite3_facts(out / "ordered_sqlite3")
    if len(sys.argv) > 3:
        script = Path(__file__).with_name("ros1_genuine_unordered.py")
        done = subprocess.run([sys.argv[3], str(script), str(out / "flight.json"), str(out)], capture_output=True, text=True)
        if done.returncode != 0:
            sys.stderr.write(done.stderr)
            return 1
        for name, bag in json.loads(done.stdout).items():
            files[name] = facts_of(bag["spans"], bag["chunk_ranges"], bag["file_order_times"])
    n_a = sum(1 for m in poses if m["which"] == 0)
    print(json.dumps({"poses_a": n_a, "poses_b": len(poses) - n_a, "t0_ns": lab_write.T0_NS, "files": files}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
