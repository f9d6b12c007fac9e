"""Writes one flight, generated here (not by catbench), into every lab
container that rosbags and plain text can hold, for the lab-data tests:

    OUTDIR/mcap/            rosbag2, MCAP storage (the baseline)
    OUTDIR/sqlite3/         rosbag2, sqlite3 storage (.db3)
    OUTDIR/rosbags.bag      ROS 1 bag (rosbags' writer, uncompressed)
    OUTDIR/rosbags_bz2.bag  ROS 1 bag (rosbags' writer, bz2 chunks)
    OUTDIR/a.tum, b.tum     TUM trajectories of A and B
    OUTDIR/a.csv, b.csv     EuRoC/ASL trajectories of A and B
    OUTDIR/ref.csv          the reference the flight follows (100 Hz)
    OUTDIR/flight.json      the poses, for ros1_genuine_write.py

Usage: lab_write.py OUTDIR [SECONDS]
Prints one JSON line: {"poses_a": N, "poses_b": M, "t0_ns": T}.

The flight: the lowest point circles at 1 m height while the yaw turns and
the half-span breathes; A and B hang the cable level (a by bisection, so the
truth owes nothing to catbench's solver), with 1 mm Gaussian mocap noise
(seeded) and B stamped 3 ms after A, at 100 Hz. Poses go on
/vrpn_client_node/cf1/pose and /vrpn_client_node/cf2/pose, as ROS 1's VRPN
client names them, and as /tf child frames cf1 and cf2 of a frame `mocap`
that /tf_static puts at the origin of `world`.
"""

import json
import math
import random
import sys
from pathlib import Path

from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from catenary_truth import solve_a

LENGTH = 2.0
RATE_HZ = 100.0
T0_NS = 1_700_000_000_123_456_789
B_LAG_NS = 3_000_000
NOISE_M = 0.001
TOPICS = ["/vrpn_client_node/cf1/pose", "/vrpn_client_node/cf2/pose"]




def reference(t: float):
    """x, y, z, yaw, s of the lowest point at t seconds."""
    return (0.5 * math.cos(0.3 * t), 0.5 * math.sin(0.3 * t), 1.0, 0.2 * t, 0.6 + 0.1 * math.sin(0.5 * t))


def quad(t: float, which: int, rng: random.Random):
    """Position and yaw quaternion (x, y, z, w) of A (0) or B (1) at t."""
    x, y, z, yaw, s = reference(t)
    a = solve_a(s, LENGTH)
    sign = -1.0 if which == 0 else 1.0
    # The catenary frame's y-axis runs from A to B: (-sin yaw, cos yaw).
    px, py = x - sign * s * math.sin(yaw), y + sign * s * math.cos(yaw)
    pz = z + a * (math.cosh(s / a) - 1.0)
    p = [px + rng.gauss(0, NOISE_M), py + rng.gauss(0, NOISE_M), pz + rng.gauss(0, NOISE_M)]
    return p, [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


def flight(seconds: float):
    rng = random.Random(12)
    out = []
    n = int(seconds * RATE_HZ)
    for k in range(n):
        for which in (0, 1):
            stamp = T0_NS + k * 10_000_000 + which * B_LAG_NS
            p, q = quad((stamp - T0_NS) * 1e-9, which, rng)
            out.append({"which": which, "stamp_ns": stamp, "p": p, "q": q})
    return out


def ros2_messages(ts, poses):
    PoseStamped = ts.types["geometry_msgs/msg/PoseStamped"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    Point = ts.types["geometry_msgs/msg/Point"]
    Quaternion = ts.types["geometry_msgs/msg/Quaternion"]
    for m in poses:
        stamp = m["stamp_ns"]
        header = Header(stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id="world")
        p, q = m["p"], m["q"]
        pose = Pose(position=Point(x=p[0], y=p[1], z=p[2]), orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
        yield m, PoseStamped(header=header, pose=pose)


def write_rosbag2(path: Path, poses, storage):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Writer2(path, version=8, storage_plugin=storage) as w:
        conns = [w.add_connection(t, "geometry_msgs/msg/PoseStamped", typestore=ts) for t in TOPICS]
        for m, msg in ros2_messages(ts, poses):
            w.write(conns[m["which"]], m["stamp_ns"], ts.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"))


def write_rosbag1(path: Path, poses, compression=None):
    ts = get_typestore(Stores.ROS1_NOETIC)
    PoseStamped = ts.types["geometry_msgs/msg/PoseStamped"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    Point = ts.types["geometry_msgs/msg/Point"]
    Quaternion = ts.types["geometry_msgs/msg/Quaternion"]
    w = Writer1(path)
    if compression:
        w.set_compression(compression)
    with w:
        conns = [w.add_connection(t, "geometry_msgs/msg/PoseStamped", typestore=ts) for t in TOPICS]
        for seq, m in enumerate(poses):
            stamp = m["stamp_ns"]
            header = Header(seq=seq, stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id="world")
            p, q = m["p"], m["q"]
            pose = Pose(position=Point(x=p[0], y=p[1], z=p[2]), orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
            data = ts.serialize_ros1(PoseStamped(header=header, pose=pose), "geometry_msgs/msg/PoseStamped")
            w.write(conns[m["which"]], stamp, data)


def seconds_text(ns: int) -> str:
    return f"{ns // 10**9}.{ns % 10**9:09d}"


def write_trajectories(out: Path, poses):
    for which, name in ((0, "a"), (1, "b")):
        mine = [m for m in poses if m["which"] == which]
        with open(out / f"{name}.tum", "w") as f:
            f.write("# timestamp tx ty tz qx qy qz qw\n")
            for m in mine:
                p, q = m["p"], m["q"]
                f.write(" ".join([seconds_text(m["stamp_ns"])] + [repr(v) for v in p + q]) + "\n")
        with open(out / f"{name}.csv", "w") as f:
            f.write("#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],v_RS_R_x [m s^-1]\n")
            for m in mine:
                p, q = m["p"], m["q"]
                f.write(",".join([str(m["stamp_ns"])] + [repr(v) for v in p + [q[3], q[0], q[1], q[2]]] + ["0.0"]) + "\n")


def main() -> int:
    out = Path(sys.argv[1])
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
    poses = flight(seconds)
    write_rosbag2(out / "mcap", poses, StoragePlugin.MCAP)
    write_rosbag2(out / "sqlite3", poses, StoragePlugin.SQLITE3)
    write_rosbag1(out / "rosbags.bag", poses)
    write_rosbag1(out / "rosbags_bz2.bag", poses, Writer1.CompressionFormat.BZ2)
    write_trajectories(out, poses)
    with open(out / "ref.csv", "w") as f:
        f.write("t,x,y,z,yaw,s\n")
        for k in range(int(seconds * RATE_HZ) + 2):
            t = k / RATE_HZ
            f.write(",".join(repr(v) for v in (t,) + reference(t)) + "\n")
    with open(out / "flight.json", "w") as f:
        json.dump({"topics": TOPICS, "poses": poses}, f)
    n_a = sum(1 for m in poses if m["which"] == 0)
    print(json.dumps({"poses_a": n_a, "poses_b": len(poses) - n_a, "t0_ns": T0_NS}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
