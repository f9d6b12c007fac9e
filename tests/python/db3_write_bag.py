#!/usr/bin/env python3
"""Write a rosbag2 bag with sqlite3 storage (a .db3 file and metadata.yaml)
with rosbags — not with catbench — holding geometry_msgs/msg/PoseStamped on
/cf1/pose and /cf2/pose, plus std_msgs/msg/Float32 on /battery every tenth
frame, with deterministic values.

usage: db3_write_bag.py OUT_DIR N [--version 8|9] [--compress-message] [--quiet] [--storage mcap] [--poses-only]
Writes N frames at 120 Hz; each frame is one pose of cf1 then one of cf2 (cf2
logged 1 ms earlier than cf1, so file order is not time order). Frame 5 of cf2
has a NaN orientation (occluded). Prints one JSON line per message in write
order: {"topic", "type", "timestamp", "data": hex of the CDR payload as
written (before any compression)} and for poses also "stamp_ns", "frame_id",
"p": [x, y, z], "q": [x, y, z, w] as IEEE-754 bit patterns. With --quiet
nothing is printed (large bags for measurements). --storage mcap writes the
same messages to MCAP storage instead; --poses-only leaves /battery out.
"""
import argparse
import json
import math
import struct
from pathlib import Path

from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", v))[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("n", type=int)
    ap.add_argument("--version", type=int, default=8)
    ap.add_argument("--compress-message", action="store_true")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--storage", default="sqlite3")
    ap.add_argument("--poses-only", action="store_true")
    a = ap.parse_args()

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Point, Quat, Pose = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Pose"]
    PoseStamped, Float32 = T["geometry_msgs/msg/PoseStamped"], T["std_msgs/msg/Float32"]

    plugin = StoragePlugin.SQLITE3 if a.storage == "sqlite3" else StoragePlugin.MCAP
    w = Writer(Path(a.out), version=a.version, storage_plugin=plugin)
    if a.compress_message:
        w.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    with w:
        pose_t = "geometry_msgs/msg/PoseStamped"
        conns = {b: w.add_connection(f"/{b}/pose", pose_t, typestore=ts) for b in ["cf1", "cf2"]}
        battery = w.add_connection("/battery", "std_msgs/msg/Float32", typestore=ts)
        for i in range(a.n):
            stamp_ns = 1_700_000_000_000_000_000 + i * 8_333_333  # 120 Hz
            for k, body in enumerate(["cf1", "cf2"]):
                t = i / 120.0
                p = [0.3 * math.cos(t + k), 0.3 * math.sin(t + k) + (0.8 if k else -0.8), 1.0 + 0.05 * k + 1e-3 * i]
                q = [0.0, 0.0, math.sin(t / 2), math.cos(t / 2)]
                if body == "cf2" and i == 5:
                    q = [math.nan] * 4
                frame = "world" if k == 0 else "mocap"
                msg = PoseStamped(
                    header=Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame),
                    pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]), orientation=Quat(x=q[0], y=q[1], z=q[2], w=q[3])),
                )
                data = bytes(ts.serialize_cdr(msg, pose_t))
                timestamp = stamp_ns + 2_000_000 - 1_000_000 * k
                w.write(conns[body], timestamp, data)
                if not a.quiet:
                    print(json.dumps({"topic": f"/{body}/pose", "type": pose_t, "timestamp": timestamp, "data": data.hex(),
                                      "stamp_ns": stamp_ns, "frame_id": frame,
                                      "p": [bits(v) for v in p], "q": [bits(v) for v in q]}))
            if i % 10 == 0 and not a.poses_only:
                data = bytes(ts.serialize_cdr(Float32(data=3.7 - i * 1e-4), "std_msgs/msg/Float32"))
                w.write(battery, stamp_ns + 3_000_000, data)
                if not a.quiet:
                    print(json.dumps({"topic": "/battery", "type": "std_msgs/msg/Float32", "timestamp": stamp_ns + 3_000_000, "data": data.hex()}))


if __name__ == "__main__":
    main()
