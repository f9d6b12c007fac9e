#!/usr/bin/env python3
"""The lab of the live tests: Eclipse Cyclone DDS (the RMW ROS 2 ships) in
the roles a real flight gives it, with the ROS 2 names rmw_cyclonedds uses
(DDS topic `rt/<topic>`, type `<pkg>::msg::dds_::<Type>_`). No ROS needed.

Every participant is loopback-only: run it with the CYCLONEDDS_URI of the
tests (NetworkInterface 127.0.0.1, no multicast, peer 127.0.0.1).

usage:
  dds_lab.py flight OUT.json --a TOPIC --b TOPIC --count N [--rate HZ]
             [--faults] [--listen TOPIC] [--domain D]
      Two quadrotors' PoseStamped: A best-effort, B reliable, at HZ each.
      Prints `matched` once catbench's readers (and, with --listen, its
      lowest-point writer) are matched, waits for `go` on stdin, publishes,
      prints `half` and `published`; with --listen it then prints
      `received` once the lowest point of A's last-but-one pose has come
      back. It ends on EOF of stdin, writing OUT.json: the poses published
      (floats as IEEE-754 bits), the faults sent, and the lowest points
      received.
      --setpoint-a TOPIC --setpoint-b TOPIC also publishes a planner's
      PoseStamped setpoints of A and B (reliable) before every 4th pose of A:
      the j-th pair at (0, ∓s_j, 1.2), s_j = 0.5 + 0.004 j, yaw 0.05 j.
      --faults also sends, on A's topic: a truncated sample (a writer of a
      shorter type under PoseStamped's name), a NaN pose and a pose whose
      stamp goes backwards.
  dds_lab.py bodies OUT.json --via tf|poses --count N [--rate HZ] [--listen TOPIC] [--domain D]
      Three bodies (cf1, cf2, cf3) in one message per stamp, as
      motion_capture_tracking publishes them: tf2_msgs/msg/TFMessage on /tf
      (world → cfN, reliable) or Crazyswarm2's NamedPoseArray on /poses
      (best-effort). Prints `matched`, waits for `go`, publishes, prints
      `published` (and, with --listen, `received` as for `flight`); ends
      on EOF of stdin, writing OUT.json: each message's CDR as Cyclone
      serialized it (hex), and the lowest points received.
  dds_lab.py wrong-type TOPIC [--domain D]
      Publishes PointStamped on TOPIC until EOF of stdin (prints `matched`
      when a reader matches).
  dds_lab.py listen OUT.json --topic T [--topic T …] --count N [--domain D]
             [--best-effort]
      Subscribes to PoseStamped topics (reliable and transient-local, so
      that what was published before the match still comes; or best-effort) and records each message
      with its arrival time (time.monotonic_ns) until N have come or stdin
      ends (prints `matched` when every reader is matched, `received` at N).
"""
import argparse
import json
import math
import select
import struct
import sys
import threading
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import annotations as annotate
from cyclonedds.idl.types import float64, int32, sequence, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


@dataclass
@annotate.final
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
@annotate.final
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
@annotate.final
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
@annotate.final
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
@annotate.final
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
@annotate.final
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
@annotate.final
class PointStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PointStamped_"):
    header: Header
    point: Point


@dataclass
@annotate.final
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
@annotate.final
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
@annotate.final
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
@annotate.final
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped]


@dataclass
@annotate.final
class NamedPose(IdlStruct, typename="motion_capture_tracking_interfaces::msg::dds_::NamedPose_"):
    name: str
    pose: Pose


@dataclass
@annotate.final
class NamedPoseArray(IdlStruct, typename="motion_capture_tracking_interfaces::msg::dds_::NamedPoseArray_"):
    header: Header
    poses: sequence[NamedPose]


@dataclass
@annotate.final
class TruncatedPose(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    """A PoseStamped cut after its header's stamp: what a broken driver sends."""
    stamp: Time


BEST_EFFORT = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100))
RELIABLE = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(1000))
# `listen`: a late-joining subscriber still gets what `play` published before it matched
# (play's writers keep their last 100 samples for such readers).
RELIABLE_LATE = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(1000), Policy.Durability.TransientLocal)
MATCH_TIMEOUT_S = 60.0


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def say(line):
    print(line, flush=True)


def dds_topic(dp, name, ty):
    return Topic(dp, "rt" + name, ty)


def wait_matched(entities, timeout_s=MATCH_TIMEOUT_S):
    """Until every writer has a matched reader and every reader a writer."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        done = True
        for e in entities:
            matched = e.get_matched_subscriptions() if isinstance(e, DataWriter) else e.get_matched_publications()
            done = done and len(matched) > 0
        if done:
            return
        time.sleep(0.01)  # poll interval of the match status
    sys.exit("dds_lab: no match within %.0f s" % timeout_s)


def stdin_line():
    return sys.stdin.readline().strip()


def stamped(stamp_ns, frame):
    return Header(stamp=Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000), frame_id=frame)


def pose_at(k, which, stamp_ns):
    """A's and B's poses: a slow circle, B 0.8 m from A across y."""
    t = k * 0.005
    x = 0.2 * math.cos(0.5 * t) + 1e-4 * math.sin(37.0 * t)
    y = (-0.4 if which == "a" else 0.4) + 0.1 * math.sin(0.5 * t)
    z = (1.0 if which == "a" else 1.1) + 0.05 * math.sin(0.3 * t)
    yaw = 0.1 * math.sin(0.2 * t)
    q = Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    return PoseStamped(header=stamped(stamp_ns, "world"), pose=Pose(position=Point(x=x, y=y, z=z), orientation=q))


def setpoints_at(j, stamp_ns):
    """The planner's j-th setpoints of A and B: 2 s_j apart across y at 1.2 m."""
    s, yaw = 0.5 + 0.004 * j, 0.05 * j
    q = Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    return [PoseStamped(header=stamped(stamp_ns, "world"), pose=Pose(position=Point(x=0.0, y=y, z=1.2), orientation=q)) for y in (-s, s)]


def pose_json(msg):
    h, p = msg.header, msg.pose
    return {
        "stamp_ns": h.stamp.sec * 1_000_000_000 + h.stamp.nanosec,
        "frame_id": h.frame_id,
        "bits": [bits(v) for v in (p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)],
    }


class Listener:
    """Takes every sample of `reader` on a thread, with its arrival time."""

    def __init__(self, reader, convert):
        self.reader, self.convert = reader, convert
        self.got, self.lock, self.stop = [], threading.Lock(), False
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        while not self.stop:
            for s in self.reader.take(N=256):
                if not hasattr(s, "header"):
                    continue  # an InvalidSample: a writer left (dispose / unregister), no data
                item = self.convert(s)
                item["arrival_ns"] = time.monotonic_ns()
                with self.lock:
                    self.got.append(item)
            time.sleep(0.0005)  # poll interval of the reader

    def items(self):
        with self.lock:
            return list(self.got)


def point_json(s):
    h = s.header
    return {"stamp_ns": h.stamp.sec * 1_000_000_000 + h.stamp.nanosec, "frame_id": h.frame_id, "bits": [bits(s.point.x), bits(s.point.y), bits(s.point.z)]}


def flight(args):
    dp = DomainParticipant(args.domain)
    wa = DataWriter(dp, dds_topic(dp, args.a, PoseStamped), qos=BEST_EFFORT)
    wb = DataWriter(dp, dds_topic(dp, args.b, PoseStamped), qos=RELIABLE)
    entities = [wa, wb]
    setpoint_writers = []
    if args.setpoint_a:
        setpoint_writers = [DataWriter(dp, dds_topic(dp, t, PoseStamped), qos=RELIABLE) for t in (args.setpoint_a, args.setpoint_b)]
        entities += setpoint_writers
    listener = None
    if args.listen:
        reader = DataReader(dp, dds_topic(dp, args.listen, PointStamped), qos=RELIABLE)
        entities.append(reader)
        listener = Listener(reader, point_json)
    bad = None
    if args.faults:
        # A second participant: the shorter type under PoseStamped's name.
        dp_bad = DomainParticipant(args.domain)
        bad = DataWriter(dp_bad, dds_topic(dp_bad, args.a, TruncatedPose), qos=RELIABLE)
        entities.append(bad)
    wait_matched(entities)
    say("matched")
    if stdin_line() != "go":
        return
    period_ns = int(1e9 / args.rate)
    t0 = time.time_ns() // 1_000_000 * 1_000_000
    published = {"a": [], "b": [], "setpoint_a": [], "setpoint_b": []}
    faults = []
    start = time.monotonic_ns()
    for k in range(args.count):
        # Pace on the monotonic clock: the k-th pair leaves at start + k·period.
        while time.monotonic_ns() < start + k * period_ns:
            time.sleep(min(0.001, max(0.0, (start + k * period_ns - time.monotonic_ns()) / 1e9)))
        stamp = t0 + k * period_ns
        if setpoint_writers and k % 4 == 0:
            for w, which, sp in zip(setpoint_writers, ("setpoint_a", "setpoint_b"), setpoints_at(k // 4, stamp)):
                w.write(sp)
                published[which].append(pose_json(sp))
        a = pose_at(k, "a", stamp)
        if args.faults and k == args.count // 4:
            a.pose.position.x = float("nan")
            faults.append({"kind": "nan", "stamp_ns": stamp})
        if args.faults and k == args.count // 3:
            a.header = stamped(stamp - 3 * period_ns, "world")
            faults.append({"kind": "backwards", "stamp_ns": stamp - 3 * period_ns})
        wa.write(a)
        published["a"].append(pose_json(a))
        b = pose_at(k, "b", stamp + period_ns // 2)
        wb.write(b)
        published["b"].append(pose_json(b))
        if bad is not None and k == args.count // 5:
            bad.write(TruncatedPose(stamp=Time(sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000)))
            faults.append({"kind": "truncated", "stamp_ns": stamp})
        if k == args.count // 2:
            say("half")
    wb.wait_for_acks(1_000_000_000)
    for w in setpoint_writers:
        w.wait_for_acks(1_000_000_000)
    if bad is not None:
        bad.wait_for_acks(1_000_000_000)
    say("published")
    if listener is not None:
        last = published["a"][-2]["stamp_ns"]
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while time.monotonic() < deadline and not any(p["stamp_ns"] >= last for p in listener.items()):
            time.sleep(0.005)  # poll interval of the received list
        say("received")
    while sys.stdin.readline():
        pass
    received = []
    if listener is not None:
        # Samples catbench sent before it exited are in the reader's queue already.
        end = time.monotonic() + 0.5
        while time.monotonic() < end and len(listener.items()) < len(published["a"]):
            time.sleep(0.01)  # poll interval: what catbench flushed on exit
        listener.stop = True
        listener.thread.join()
        received = listener.items()
    with open(args.out, "w") as f:
        json.dump({"published": published, "faults": faults, "received": received}, f)


def body_message(via, k, stamp_ns):
    """One message of cf1, cf2 (A's and B's poses of the flight) and cf3 at one stamp."""
    poses = {name: pose_at(k, which, stamp_ns).pose for name, which in (("cf1", "a"), ("cf2", "b"), ("cf3", "b"))}
    poses["cf3"].position.x += 5.0
    if via == "poses":
        return NamedPoseArray(header=stamped(stamp_ns, "world"), poses=[NamedPose(name=n, pose=p) for n, p in poses.items()])
    transforms = []
    for n, p in poses.items():
        t = Transform(translation=Vector3(x=p.position.x, y=p.position.y, z=p.position.z), rotation=p.orientation)
        transforms.append(TransformStamped(header=stamped(stamp_ns, "world"), child_frame_id=n, transform=t))
    return TFMessage(transforms=transforms)


def bodies(args):
    dp = DomainParticipant(args.domain)
    topic, ty, qos = ("/tf", TFMessage, RELIABLE) if args.via == "tf" else ("/poses", NamedPoseArray, BEST_EFFORT)
    w = DataWriter(dp, dds_topic(dp, topic, ty), qos=qos)
    entities, listener = [w], None
    if args.listen:
        reader = DataReader(dp, dds_topic(dp, args.listen, PointStamped), qos=RELIABLE)
        entities.append(reader)
        listener = Listener(reader, point_json)
    wait_matched(entities)
    say("matched")
    if stdin_line() != "go":
        return
    period_ns = int(1e9 / args.rate)
    t0 = time.time_ns() // 1_000_000 * 1_000_000
    published = {"cdr": []}
    start = time.monotonic_ns()
    for k in range(args.count):
        while time.monotonic_ns() < start + k * period_ns:
            time.sleep(min(0.001, max(0.0, (start + k * period_ns - time.monotonic_ns()) / 1e9)))
        stamp = t0 + k * period_ns
        m = body_message(args.via, k, stamp)
        w.write(m)
        published["cdr"].append(m.serialize().hex())
    if args.via == "tf":
        w.wait_for_acks(1_000_000_000)
    say("published")
    received = []
    if listener is not None:
        last = t0 + (args.count - 2) * period_ns
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while time.monotonic() < deadline and not any(p["stamp_ns"] >= last for p in listener.items()):
            time.sleep(0.005)  # poll interval of the received list
        say("received")
    while sys.stdin.readline():
        pass
    if listener is not None:
        end = time.monotonic() + 0.5
        while time.monotonic() < end and len(listener.items()) < args.count:
            time.sleep(0.01)  # poll interval: what catbench flushed on exit
        listener.stop = True
        listener.thread.join()
        received = listener.items()
    with open(args.out, "w") as f:
        json.dump({"published": published, "topic": topic, "received": received}, f)


def wrong_type(args):
    dp = DomainParticipant(args.domain)
    w = DataWriter(dp, dds_topic(dp, args.topic, PointStamped), qos=RELIABLE)
    say("ready")
    p = PointStamped(header=stamped(time.time_ns(), "world"), point=Point(x=0.0, y=0.0, z=1.0))
    while True:
        w.write(p)
        ready, _, _ = select.select([sys.stdin], [], [], 0.05)
        if ready and not sys.stdin.readline():
            return


def listen(args):
    dp = DomainParticipant(args.domain)
    listeners = []
    for topic in args.topic:
        qos = BEST_EFFORT if args.best_effort else RELIABLE_LATE
        reader = DataReader(dp, dds_topic(dp, topic, PoseStamped), qos=qos)
        listeners.append((topic, reader, Listener(reader, pose_json)))
    wait_matched([r for _, r, _ in listeners])
    say("matched")
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and sum(len(l.items()) for _, _, l in listeners) < args.count:
        time.sleep(0.005)  # poll interval of the received lists
    say("received")
    out = {}
    for topic, _, l in listeners:
        l.stop = True
        l.thread.join()
        out[topic] = l.items()
    with open(args.out, "w") as f:
        json.dump(out, f)


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="mode", required=True)
    f = sub.add_parser("flight")
    f.add_argument("out")
    f.add_argument("--a", required=True)
    f.add_argument("--b", required=True)
    f.add_argument("--count", type=int, required=True)
    f.add_argument("--rate", type=float, default=200.0)
    f.add_argument("--faults", action="store_true")
    f.add_argument("--setpoint-a")
    f.add_argument("--setpoint-b")
    f.add_argument("--listen")
    f.add_argument("--domain", type=int, default=0)
    bo = sub.add_parser("bodies")
    bo.add_argument("out")
    bo.add_argument("--via", choices=["tf", "poses"], required=True)
    bo.add_argument("--count", type=int, required=True)
    bo.add_argument("--rate", type=float, default=200.0)
    bo.add_argument("--listen")
    bo.add_argument("--domain", type=int, default=0)
    w = sub.add_parser("wrong-type")
    w.add_argument("topic")
    w.add_argument("--domain", type=int, default=0)
    li = sub.add_parser("listen")
    li.add_argument("out")
    li.add_argument("--topic", action="append", required=True)
    li.add_argument("--count", type=int, required=True)
    li.add_argument("--domain", type=int, default=0)
    li.add_argument("--best-effort", action="store_true")
    args = parser.parse_args()
    {"flight": flight, "bodies": bodies, "wrong-type": wrong_type, "listen": listen}[args.mode](args)


if __name__ == "__main__":
    main()
