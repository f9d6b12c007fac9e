"""Writes a ROS 2 bag with rosbags (not catbench) for the replay test: two
quadrotors' mocap poses as geometry_msgs/msg/PoseStamped on /cf1/pose and
/cf2/pose (MCAP storage), and the reference CSV they fly.

Usage: replay_rosbags_write.py OUTDIR
Writes OUTDIR/bag (a rosbag2 folder) and OUTDIR/ref.csv, and prints one
JSON line: {"a_poses": N, "b_poses": M, "nan_a": K, "t0_ns": T, "z_c": Z}.

The flight: the lowest point moves along x at 0.1 m/s at height z_c, yaw 0,
half-span s = 0.5 m, cable 2 m. The quadrotors hang the cable level at
z_c + a (cosh(s/a) − 1), with a from ℓ/2 = a sinh(s/a) (bisection here, so
the truth is independent of catbench's solver). B's mocap is stamped 4 ms
after A's; A's 50th pose has a NaN orientation (an occluded frame).
"""

import json
import math
import sys
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from catenary_truth import solve_a

LENGTH = 2.0
HALF_SPAN = 0.5
Z_C = 0.6
SPEED = 0.1
RATE_HZ = 100.0
SECONDS = 5.0
T0_NS = 1_600_000_000_000_000_000
B_LAG_NS = 4_000_000
NAN_INDEX = 50




def main() -> int:
    out = Path(sys.argv[1])
    ts = get_typestore(Stores.ROS2_HUMBLE)
    PoseStamped = ts.types["geometry_msgs/msg/PoseStamped"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    Point = ts.types["geometry_msgs/msg/Point"]
    Quaternion = ts.types["geometry_msgs/msg/Quaternion"]

    a = solve_a(HALF_SPAN, LENGTH)
    z_quads = Z_C + a * (math.cosh(HALF_SPAN / a) - 1.0)

    def msg(stamp_ns: int, x: float, y: float, z: float, qw: float) -> bytes:
        header = Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id="world")
        pose = Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=qw))
        return ts.serialize_cdr(PoseStamped(header=header, pose=pose), "geometry_msgs/msg/PoseStamped")

    n = int(SECONDS * RATE_HZ)
    with Writer(out / "bag", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        ca = w.add_connection("/cf1/pose", "geometry_msgs/msg/PoseStamped", typestore=ts)
        cb = w.add_connection("/cf2/pose", "geometry_msgs/msg/PoseStamped", typestore=ts)
        for k in range(n + 1):
            stamp = T0_NS + k * 10_000_000
            t = k / RATE_HZ
            x = SPEED * t
            qw = float("nan") if k == NAN_INDEX else 1.0
            if k < n:
                w.write(ca, stamp, msg(stamp, x, -HALF_SPAN, z_quads, qw))
            tb = t + B_LAG_NS * 1e-9
            w.write(cb, stamp + B_LAG_NS, msg(stamp + B_LAG_NS, SPEED * tb, HALF_SPAN, z_quads, 1.0))

    with open(out / "ref.csv", "w") as f:
        f.write("t,x,y,z,yaw,s\n")
        for k in range(int(SECONDS) + 2):
            f.write(f"{k},{SPEED * k!r},0,{Z_C!r},0,{HALF_SPAN!r}\n")

    print(json.dumps({"a_poses": n, "b_poses": n + 1, "nan_a": 1, "t0_ns": T0_NS, "z_c": Z_C}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
