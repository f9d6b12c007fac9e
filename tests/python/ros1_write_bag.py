#!/usr/bin/env python3
"""Write a ROS 1 bag — not with catbench — of mocap data as a VRPN lab records it:
geometry_msgs/PoseStamped on /vrpn_client_node/cf1/pose and /vrpn_client_node/cf2/pose,
tf2_msgs/TFMessage on /tf (child frames cf1, cf2), the old tf/tfMessage on /tf_legacy
(every 5th frame), and std_msgs/String on /note (every 10th frame, a type catbench
does not decode).

usage: ros1_write_bag.py rosbag|rosbags OUT.bag N none|bz2|lz4
  rosbag:  Debian's genuine ROS 1 library (python3-rosbag; run with /usr/bin/python3)
  rosbags: the rosbags package (rosbags.rosbag1.Writer, ROS1_NOETIC typestore, serialize_ros1)
Chunks are small (4 KiB threshold) so the bag has many.
Prints one JSON line per message, in write order:
  {"topic", "type", "log_time": ns, "msg": {...}} with, for a pose,
  {"frame_id", "stamp_ns", "p": [x, y, z], "q": [x, y, z, w]}, for a TF message
  {"transforms": [{"frame_id", "child", "stamp_ns", "t": [...], "r": [...]}]}, for a note {"data"};
floats as IEEE-754 bit patterns. Frame 5 of cf2 has a NaN orientation (occluded).
"""
import json
import math
import struct
import sys

BODIES = ["cf1", "cf2"]
TF_DEF = "geometry_msgs/TransformStamped[] transforms\n"


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", v))[0]


def frames(n):
    """(i, [(body, sec, nsec, p, q)], record time ns) of each frame."""
    for i in range(n):
        poses = []
        for b, body in enumerate(BODIES):
            sec = 1_700_000_000 + i // 100
            nsec = (i % 100) * 10_000_000 + 7 * b + 1
            p = [math.sin(0.1 * i + b), math.cos(0.013 * i - b) / 3.0, 1e-3 * i + b]
            a = 0.01 * i + b
            q = [0.0, 0.0, math.sin(a / 2), math.cos(a / 2)]
            if i == 5 and b == 1:
                q = [math.nan] * 4
            poses.append((body, sec, nsec, p, q))
        record_ns = (1_700_000_000 + i // 100) * 10**9 + (i % 100) * 10_000_000 + 1_000_000
        yield i, poses, record_ns


def pose_json(sec, nsec, p, q):
    return {"frame_id": "world", "stamp_ns": sec * 10**9 + nsec, "p": [bits(v) for v in p], "q": [bits(v) for v in q]}


def tf_json(poses):
    return {"transforms": [{"frame_id": "world", "child": body, "stamp_ns": sec * 10**9 + nsec, "t": [bits(v) for v in p], "r": [bits(v) for v in q]} for body, sec, nsec, p, q in poses]}


def plan(n):
    """Every message to write: (topic, kind, payload, record time ns)."""
    for i, poses, t in frames(n):
        for k, pose in enumerate(poses):
            yield f"/vrpn_client_node/{pose[0]}/pose", "pose", (i, pose), t + k * 1000
        yield "/tf", "tf", (i, poses), t + 2000
        if i % 5 == 0:
            yield "/tf_legacy", "tf_legacy", (i, poses), t + 3000
        if i % 10 == 0:
            yield "/note", "note", f"frame {i}", t + 4000


def emit(topic, kind, payload, t):
    type_name = {"pose": "geometry_msgs/PoseStamped", "tf": "tf2_msgs/TFMessage", "tf_legacy": "tf/tfMessage", "note": "std_msgs/String"}[kind]
    if kind == "pose":
        _, (_, sec, nsec, p, q) = payload
        msg = pose_json(sec, nsec, p, q)
    elif kind in ("tf", "tf_legacy"):
        msg = tf_json(payload[1])
    else:
        msg = {"data": payload}
    print(json.dumps({"topic": topic, "type": type_name, "log_time": t, "msg": msg}))


def write_rosbag(path, n, compression):
    import genpy
    import genpy.dynamic
    import rosbag
    from geometry_msgs.msg import PoseStamped, TransformStamped
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    # tf/tfMessage (ROS 1's old tf package) built by genpy from its definition.
    legacy = genpy.dynamic.generate_dynamic("tf/tfMessage", TF_DEF + "=" * 80 + "\nMSG: geometry_msgs/TransformStamped\n" + TransformStamped._full_text)["tf/tfMessage"]

    def header(m, seq, sec, nsec):
        m.header.seq = seq
        m.header.stamp = genpy.Time(sec, nsec)
        m.header.frame_id = "world"

    def transforms(i, poses):
        out = []
        for body, sec, nsec, p, q in poses:
            ts = TransformStamped()
            header(ts, i, sec, nsec)
            ts.child_frame_id = body
            ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = p
            r = ts.transform.rotation
            r.x, r.y, r.z, r.w = q
            out.append(ts)
        return out

    with rosbag.Bag(path, "w", compression=compression, chunk_threshold=4096) as bag:
        for topic, kind, payload, t in plan(n):
            if kind == "pose":
                i, (_, sec, nsec, p, q) = payload
                m = PoseStamped()
                header(m, i, sec, nsec)
                m.pose.position.x, m.pose.position.y, m.pose.position.z = p
                o = m.pose.orientation
                o.x, o.y, o.z, o.w = q
            elif kind == "tf":
                m = TFMessage(transforms=transforms(*payload))
            elif kind == "tf_legacy":
                m = legacy(transforms=transforms(*payload))
            else:
                m = String(data=payload)
            bag.write(topic, m, t=genpy.Time(t // 10**9, t % 10**9))
            emit(topic, kind, payload, t)


def write_rosbags(path, n, compression):
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(TF_DEF, "tf2_msgs/msg/TFMessage"))
    ts.register(get_types_from_msg(TF_DEF, "tf/msg/tfMessage"))
    T = ts.types
    types = {"pose": "geometry_msgs/msg/PoseStamped", "tf": "tf2_msgs/msg/TFMessage", "tf_legacy": "tf/msg/tfMessage", "note": "std_msgs/msg/String"}

    def header(seq, sec, nsec):
        return T["std_msgs/msg/Header"](seq=seq, stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id="world")

    def transforms(i, poses):
        return [
            T["geometry_msgs/msg/TransformStamped"](
                header=header(i, sec, nsec),
                child_frame_id=body,
                transform=T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](*p), rotation=T["geometry_msgs/msg/Quaternion"](*q)),
            )
            for body, sec, nsec, p, q in poses
        ]

    writer = Writer(path)
    writer.chunk_threshold = 4096
    if compression != "none":
        writer.set_compression({"bz2": Writer.CompressionFormat.BZ2, "lz4": Writer.CompressionFormat.LZ4}[compression])
    conns = {}
    with writer:
        for topic, kind, payload, t in plan(n):
            if kind == "pose":
                i, (_, sec, nsec, p, q) = payload
                pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](*p), orientation=T["geometry_msgs/msg/Quaternion"](*q))
                m = T["geometry_msgs/msg/PoseStamped"](header=header(i, sec, nsec), pose=pose)
            elif kind in ("tf", "tf_legacy"):
                m = T[types[kind]](transforms=transforms(*payload))
            else:
                m = T["std_msgs/msg/String"](data=payload)
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, types[kind], typestore=ts)
            writer.write(conns[topic], t, ts.serialize_ros1(m, types[kind]))
            emit(topic, kind, payload, t)


def main():
    writer, path, n, compression = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    assert compression in ("none", "bz2", "lz4"), compression
    {"rosbag": write_rosbag, "rosbags": write_rosbags}[writer](path, n, compression)


if __name__ == "__main__":
    main()
