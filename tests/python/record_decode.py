#!/usr/bin/env python3
"""Decode a catbench log with the real ROS 2 tooling, no ROS installation.

usage: record_decode.py mcap LOG      -> JSON lines via mcap + mcap-ros2-support,
                                         decoding from the embedded schemas alone
       record_decode.py rosbags LOG   -> JSON lines via rosbags' AnyReader
       record_decode.py summary LOG   -> JSON object: profile, per-topic schema and
                                         count from the summary, metadata records

Each message line is {"topic", "log_time", "msg"}; floats are given as their
IEEE-754 bit patterns (unsigned 64-bit integers) so the comparison is exact.
"""
import json
import struct
import sys
from pathlib import Path


def plain(value):
    """A decoded message as JSON values: fields by name, floats as bits."""
    if isinstance(value, bool):
        return value
    if isinstance(value, float):
        return struct.unpack("<Q", struct.pack("<d", value))[0]
    if isinstance(value, (int, str)):
        return value
    if isinstance(value, (bytes, bytearray)):  # uint8[] (mcap-ros2-support)
        return list(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars (rosbags)
        value = value.tolist()
        return [plain(v) for v in value] if isinstance(value, list) else plain(value)
    if hasattr(value, "__slots__") or hasattr(value, "__dataclass_fields__"):
        names = getattr(value, "__dataclass_fields__", None) or value.__slots__
        # Fields only: not rosbags' constants (ROS names them in capitals, fields in lower case).
        return {n: plain(getattr(value, n)) for n in names if not n.startswith("_") and not n.isupper()}
    raise TypeError(f"cannot convert {type(value)!r}")


def with_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            print(json.dumps({"topic": channel.topic, "log_time": message.log_time, "msg": plain(decoded)}))


def with_rosbags(path):
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(path)]) as reader:
        for conn, timestamp, raw in reader.messages(connections=reader.connections):
            msg = reader.deserialize(raw, conn.msgtype)
            print(json.dumps({"topic": conn.topic, "log_time": timestamp, "msg": plain(msg)}))


def summary(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        s = reader.get_summary()
        topics = {}
        for cid, ch in s.channels.items():
            topics[ch.topic] = {
                "schema": s.schemas[ch.schema_id].name,
                "schema_encoding": s.schemas[ch.schema_id].encoding,
                "message_encoding": ch.message_encoding,
                "count": s.statistics.channel_message_counts.get(cid, 0),
            }
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        print(json.dumps({"profile": header.profile, "topics": topics, "metadata": metadata,
                          "chunks": len(s.chunk_indexes), "messages": s.statistics.message_count}))


if __name__ == "__main__":
    mode, log = sys.argv[1], sys.argv[2]
    {"mcap": with_mcap, "rosbags": with_rosbags, "summary": summary}[mode](log)
