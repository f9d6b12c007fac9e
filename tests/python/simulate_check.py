#!/usr/bin/env python3
"""Read a `catbench simulate` log with the mcap + mcap-ros2-support clients
(decoding from the embedded schemas alone) and print a JSON summary:
per-topic message counts, the `catbench` metadata, the first /cf_a/pose
header stamp, and μ/σ (population) of the lowest point's z error
(desired − estimated) paired by header stamp.

usage: simulate_check.py LOG
"""
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def main(path):
    counts, desired, estimated, metadata = {}, {}, {}, {}
    first_pose = None
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for record in reader.iter_metadata():
            metadata[record.name] = dict(record.metadata)
        for _schema, channel, _message, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/cf_a/pose" and first_pose is None:
                first_pose = stamp(msg)
            elif channel.topic == "/catenary/lowest_point_desired":
                desired[stamp(msg)] = msg.point.z
            elif channel.topic == "/catenary/lowest_point":
                estimated[stamp(msg)] = msg.point.z
    errors = [desired[s] - estimated[s] for s in estimated if s in desired]
    n = len(errors)
    mu = sum(errors) / n
    sigma = (sum((e - mu) ** 2 for e in errors) / n) ** 0.5
    print(json.dumps({"counts": counts, "metadata": metadata, "first_pose_stamp": first_pose,
                      "z_error": {"n": n, "mu": mu, "sigma": sigma}}))


if __name__ == "__main__":
    main(sys.argv[1])
