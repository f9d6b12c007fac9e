#!/usr/bin/env python3
"""Write a rosbag2 bag (storage mcap) with rosbags — not with catbench — holding
mocap poses three ways: PoseStamped topics /cf1/pose and /cf2/pose, /tf child
frames cf1 and cf2, and motion_capture_tracking_interfaces/msg/NamedPoseArray
on /poses (Crazyswarm2), plus an unrelated /battery topic.

usage: record_write_bag.py OUT_DIR N [--named-poses-only]
       record_write_bag.py OUT.mcap N --mcap-lz4
(with --named-poses-only the bag holds only /poses and /battery; with
--mcap-lz4 OUT.mcap is one MCAP file written by mcap-ros2-support instead,
only the two PoseStamped topics, in LZ4-compressed chunks of 4 KiB)
Prints one JSON line per pose of cf1/cf2: {"body", "stamp_ns", "log_time", "p": [x,y,z], "q": [x,y,z,w]}
(floats as IEEE-754 bit patterns). Frame 5 of cf2 has a NaN orientation (occluded).
"""
import json
import math
import struct
import sys
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

NAMED_POSE = "string name\ngeometry_msgs/Pose pose\n"
NAMED_POSE_ARRAY = "std_msgs/Header header\nNamedPose[] poses\n"


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", v))[0]


POSE_STAMPED_MSGDEF = """std_msgs/Header header
geometry_msgs/Pose pose
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Pose
Point position
Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
"""


def frames(n):
    """(stamp_ns, log_time, {body: (p, q)}) at 100 Hz; cf2's frame 5 is occluded (NaN)."""
    for i in range(n):
        stamp_ns = 1_650_000_000_123_000_000 + i * 10_000_000  # 100 Hz
        bodies = {}
        for k, body in enumerate(["cf1", "cf2"]):
            t = i * 0.01
            p = [0.3 * math.cos(t + k), 0.3 * math.sin(t + k) + (0.8 if k else -0.8), 1.0 + 0.05 * k]
            q = [0.0, 0.0, math.sin(t / 2), math.cos(t / 2)]
            if body == "cf2" and i == 5:
                q = [math.nan] * 4
            bodies[body] = (p, q)
        yield stamp_ns, stamp_ns + 2_500_000, bodies


def print_pose(body, stamp_ns, log_time, p, q):
    print(json.dumps({"body": body, "stamp_ns": stamp_ns, "log_time": log_time,
                      "p": [bits(v) for v in p], "q": [bits(v) for v in q]}))


def write_mcap_lz4(out, n):
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer as McapWriter

    with open(out, "wb") as f:
        w = McapWriter(f, chunk_size=4096, compression=CompressionType.LZ4)
        schema = w.register_msgdef("geometry_msgs/msg/PoseStamped", POSE_STAMPED_MSGDEF)
        for stamp_ns, log_time, bodies in frames(n):
            for body, (p, q) in bodies.items():
                print_pose(body, stamp_ns, log_time, p, q)
                msg = {"header": {"stamp": {"sec": stamp_ns // 10**9, "nanosec": stamp_ns % 10**9}, "frame_id": "world"},
                       "pose": {"position": dict(zip("xyz", p)), "orientation": dict(zip("xyzw", q))}}
                w.write_message(f"/{body}/pose", schema, msg, log_time=log_time, publish_time=log_time)
        w.finish()


def main(out, n, only_named=False):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(NAMED_POSE, "motion_capture_tracking_interfaces/msg/NamedPose"))
    ts.register(get_types_from_msg(NAMED_POSE_ARRAY, "motion_capture_tracking_interfaces/msg/NamedPoseArray"))
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Point, Quat, Pose = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Pose"]
    PoseStamped, Vector3 = T["geometry_msgs/msg/PoseStamped"], T["geometry_msgs/msg/Vector3"]
    Transform, TransformStamped = T["geometry_msgs/msg/Transform"], T["geometry_msgs/msg/TransformStamped"]
    TFMessage, Float32 = T["tf2_msgs/msg/TFMessage"], T["std_msgs/msg/Float32"]
    NamedPose, NamedPoseArray = T["motion_capture_tracking_interfaces/msg/NamedPose"], T["motion_capture_tracking_interfaces/msg/NamedPoseArray"]

    with Writer(Path(out), version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {
            "/cf1/pose": w.add_connection("/cf1/pose", "geometry_msgs/msg/PoseStamped", typestore=ts),
            "/cf2/pose": w.add_connection("/cf2/pose", "geometry_msgs/msg/PoseStamped", typestore=ts),
            "/tf": w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts),
            "/poses": w.add_connection("/poses", "motion_capture_tracking_interfaces/msg/NamedPoseArray", typestore=ts),
            "/battery": w.add_connection("/battery", "std_msgs/msg/Float32", typestore=ts),
        }
        for stamp_ns, log_time, bodies in frames(n):
            header = Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id="world")
            poses = {}
            for body, (p, q) in bodies.items():
                poses[body] = Pose(position=Point(x=p[0], y=p[1], z=p[2]), orientation=Quat(x=q[0], y=q[1], z=q[2], w=q[3]))
                print_pose(body, stamp_ns, log_time, p, q)
                msg = PoseStamped(header=header, pose=poses[body])
                if not only_named:
                    w.write(conns[f"/{body}/pose"], log_time, ts.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"))
            tf = TFMessage(transforms=[
                TransformStamped(header=header, child_frame_id=b, transform=Transform(
                    translation=Vector3(x=poses[b].position.x, y=poses[b].position.y, z=poses[b].position.z),
                    rotation=poses[b].orientation)) for b in ["cf1", "cf2"]])
            if not only_named:
                w.write(conns["/tf"], log_time, ts.serialize_cdr(tf, "tf2_msgs/msg/TFMessage"))
            arr = NamedPoseArray(header=header, poses=[NamedPose(name=b, pose=poses[b]) for b in ["cf1", "cf2"]])
            w.write(conns["/poses"], log_time, ts.serialize_cdr(arr, "motion_capture_tracking_interfaces/msg/NamedPoseArray"))
            w.write(conns["/battery"], log_time, ts.serialize_cdr(Float32(data=3.7), "std_msgs/msg/Float32"))


if __name__ == "__main__":
    if "--mcap-lz4" in sys.argv[3:]:
        write_mcap_lz4(sys.argv[1], int(sys.argv[2]))
    else:
        main(sys.argv[1], int(sys.argv[2]), "--named-poses-only" in sys.argv[3:])
