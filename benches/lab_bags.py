"""Writes the lab-data benchmark's inputs with rosbags (not catbench): one
two-quadrotor flight, geometry_msgs/PoseStamped on /cf1/pose and /cf2/pose
at 120 Hz each, in three containers, plus the 100 Hz CSV reference it flies:

    OUTDIR/mcap/      rosbag2, MCAP storage, uncompressed
    OUTDIR/sqlite3/   rosbag2, sqlite3 storage
    OUTDIR/ros1.bag   ROS 1 bag, uncompressed
    OUTDIR/ref.csv    t,x,y,z,yaw,s at 100 Hz

Usage: lab_bags.py OUTDIR SECONDS [--by-topic]

With --by-topic, the same three containers are written topic by topic (all
of /cf1/pose's messages, then all of /cf2/pose's), as converters and
merging tools write them: valid in every container, and out of time order
(the time-order benchmark, benches/time_order.rs).

Payloads are packed here with struct at the messages' fixed layouts (fast
enough for 864,000 poses) and checked once against rosbags' own
deserialisers; the containers are rosbags' writers.
"""

import math
import struct
import sys
from pathlib import Path

from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "python"))
from catenary_truth import solve_a  # noqa: E402

RATE_HZ = 120.0
T0_NS = 1_700_000_000_000_000_000
LENGTH = 2.0


def path_at(t):
    """x, y, z, yaw, s of the lowest point: a slow circle, yaw and span breathing."""
    return (0.8 * math.cos(0.05 * t), 0.8 * math.sin(0.05 * t), 1.0, 0.3 * math.sin(0.02 * t), 0.7 + 0.1 * math.sin(0.03 * t))


def a_of(s):
    return solve_a(s, LENGTH, steps=60)


def cdr(stamp, p, q):
    # encapsulation, sec, nanosec, "world" (len 6 incl. NUL), pad to 8 after the encapsulation, 7 f64
    return struct.pack("<4sIII6s6x7d", b"\x00\x01\x00\x00", stamp // 10**9, stamp % 10**9, 6, b"world\x00", *p, *q)


def ros1(seq, stamp, p, q):
    return struct.pack("<IIII5s7d", seq, stamp // 10**9, stamp % 10**9, 5, b"world", *p, *q)


def poses(seconds):
    n = int(seconds * RATE_HZ)
    period = int(1e9 / RATE_HZ)
    for k in range(n):
        t = k / RATE_HZ
        x, y, z, yaw, s = path_at(t)
        a = a_of(s) if k % 12 == 0 else a
        zq = z + a * (math.cosh(s / a) - 1.0)
        q = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        for which, sign in ((0, -1.0), (1, 1.0)):
            p = (x - sign * s * math.sin(yaw), y + sign * s * math.cos(yaw), zq)
            yield which, T0_NS + k * period + which * 2_000_000, p, q


def by_topic(messages):
    """The messages of /cf1/pose, then those of /cf2/pose."""
    messages = list(messages)
    return [m for m in messages if m[0] == 0] + [m for m in messages if m[0] == 1]


def main():
    out = Path(sys.argv[1])
    seconds = float(sys.argv[2])
    order = by_topic if "--by-topic" in sys.argv[3:] else (lambda m: m)
    out.mkdir(parents=True, exist_ok=True)
    ts2 = get_typestore(Stores.ROS2_HUMBLE)
    ts1 = get_typestore(Stores.ROS1_NOETIC)
    first = next(poses(1.0))
    m2 = ts2.deserialize_cdr(cdr(first[1], first[2], first[3]), "geometry_msgs/msg/PoseStamped")
    m1 = ts1.deserialize_ros1(ros1(0, first[1], first[2], first[3]), "geometry_msgs/msg/PoseStamped")
    assert m2.pose.position.x == first[2][0] and m2.header.frame_id == "world", m2
    assert m1.pose.orientation.w == first[3][3] and m1.header.stamp.nanosec == first[1] % 10**9, m1
    topics = ["/cf1/pose", "/cf2/pose"]
    for storage, name in ((StoragePlugin.MCAP, "mcap"), (StoragePlugin.SQLITE3, "sqlite3")):
        with Writer2(out / name, version=8, storage_plugin=storage) as w:
            conns = [w.add_connection(t, "geometry_msgs/msg/PoseStamped", typestore=ts2) for t in topics]
            for which, stamp, p, q in order(poses(seconds)):
                w.write(conns[which], stamp, cdr(stamp, p, q))
    with Writer1(out / "ros1.bag") as w:
        conns = [w.add_connection(t, "geometry_msgs/msg/PoseStamped", typestore=ts1) for t in topics]
        for seq, (which, stamp, p, q) in enumerate(order(poses(seconds))):
            w.write(conns[which], stamp, ros1(seq, stamp, p, q))
    with open(out / "ref.csv", "w") as f:
        f.write("t,x,y,z,yaw,s\n")
        for k in range(int(seconds * 100) + 2):
            t = k / 100
            f.write(",".join(repr(v) for v in (t,) + path_at(t)) + "\n")


if __name__ == "__main__":
    main()
