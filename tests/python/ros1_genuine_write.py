"""Writes the flight of lab_write.py (its flight.json) as ROS 1 bags with the
genuine ROS 1 `rosbag` library (Debian's python3-rosbag, for Debian's own
/usr/bin/python3), one per chunk compression:

    OUTDIR/genuine_none.bag, genuine_bz2.bag, genuine_lz4.bag

Each holds geometry_msgs/PoseStamped on the VRPN topics, and the same poses
as tf2_msgs/TFMessage on /tf (child frames cf1, cf2 of `mocap`), with
/tf_static putting `mocap` at the identity in `world`.

Usage: ros1_genuine_write.py FLIGHT.json OUTDIR
"""

import json
import sys
from pathlib import Path

import rosbag
import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped
from tf2_msgs.msg import TFMessage


def stamp(ns: int):
    return rospy.Time(secs=ns // 10**9, nsecs=ns % 10**9)


def pose_msg(m, seq):
    msg = PoseStamped()
    msg.header.seq = seq
    msg.header.stamp = stamp(m["stamp_ns"])
    msg.header.frame_id = "world"
    p, q = m["p"], m["q"]
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = p
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
    return msg


def transform(parent, child, ns, p, q):
    t = TransformStamped()
    t.header.stamp = stamp(ns)
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = p
    t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = q
    return t


def main() -> int:
    flight = json.load(open(sys.argv[1]))
    out = Path(sys.argv[2])
    topics, poses = flight["topics"], flight["poses"]
    first = poses[0]["stamp_ns"]
    for compression in ("none", "bz2", "lz4"):
        with rosbag.Bag(str(out / f"genuine_{compression}.bag"), "w", compression=compression, chunk_threshold=64 * 1024) as bag:
            static = TFMessage(transforms=[transform("world", "mocap", first, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])])
            bag.write("/tf_static", static, stamp(first))
            for seq, m in enumerate(poses):
                t = stamp(m["stamp_ns"])
                bag.write(topics[m["which"]], pose_msg(m, seq), t)
                child = "cf1" if m["which"] == 0 else "cf2"
                bag.write("/tf", TFMessage(transforms=[transform("mocap", child, m["stamp_ns"], m["p"], m["q"])]), t)
    return 0


if __name__ == "__main__":
    sys.exit(main())
