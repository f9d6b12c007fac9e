#!/usr/bin/env python3
"""Check a log's /catenary/marker with the real ROS 2 tooling, no ROS
installation, against truths independent of catbench's sampler:

- mcap + mcap-ros2-support decode every marker from the embedded schema;
- rosbags parses that schema text and finds, type for type, the fields and
  constants of ROS 2 Jazzy's own definitions (its ROS2_JAZZY typestore), and
  decodes every marker's CDR bytes with Jazzy's definition, not the file's;
- each marker is compared with the messages of the same header stamp:
  /cf_a/pose and /cf_b/pose (the ends), /catenary/lowest_point, and
  /catenary/state (its a, and its curve);
- every point is checked on the catenary of the log's cable length ℓ (the
  `catbench` metadata) and the state's a through the marker's ends:
  z(u) = z_A + a (cosh((u − u0)/a) − cosh(u0/a)), u0 = d/2 − a atanh(h/ℓ).

usage: marker_check.py LOG -> one JSON object on stdout
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

MARKER = "visualization_msgs/msg/Marker"


def stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def xyz(p):
    return (p.x, p.y, p.z)


def schema_against_jazzy(text):
    """Types whose fields or constants differ from Jazzy's, and how many agree."""
    ours = get_types_from_msg(text, MARKER)
    jazzy = get_typestore(Stores.ROS2_JAZZY).fielddefs
    differ = [name for name, (consts, fields) in ours.items() if jazzy.get(name) != (consts, fields)]
    return sorted(ours), differ


def curve_error(points, length, a):
    """Largest |z − z(u)| (over 1 + slope) and distance off the vertical plane
    of the points, on the catenary of length ℓ and parameter a through the
    first and last point."""
    (ax, ay, az), (bx, by, bz) = points[0], points[-1]
    d = math.hypot(bx - ax, by - ay)
    ex, ey = (bx - ax) / d, (by - ay) / d
    u0 = d / 2 - a * math.atanh((bz - az) / length)
    worst_z = worst_plane = 0.0
    last_u = -math.inf
    for x, y, z in points:
        u = (x - ax) * ex + (y - ay) * ey
        worst_plane = max(worst_plane, abs(-(x - ax) * ey + (y - ay) * ex))
        if u < last_u:
            worst_plane = math.inf  # out of order from A to B
        last_u = u
        want = az + a * (math.cosh((u - u0) / a) - math.cosh(u0 / a))
        worst_z = max(worst_z, abs(z - want) / (1 + abs(math.sinh((u - u0) / a))))
    return worst_z, worst_plane


def read(path):
    by_topic, raw_markers, schema_text, metadata = {}, [], None, {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for record in reader.iter_metadata():
            metadata[record.name] = dict(record.metadata)
        for schema, channel, message, msg in reader.iter_decoded_messages():
            by_topic.setdefault(channel.topic, []).append(msg)
            if channel.topic == "/catenary/marker":
                raw_markers.append(message.data)
                schema_text = schema.data.decode()
                assert schema.name == MARKER and schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
    return by_topic, raw_markers, schema_text, metadata


def main(path):
    by_topic, raw, schema_text, metadata = read(path)
    markers = by_topic.get("/catenary/marker", [])
    at = lambda topic: {stamp(m): m for m in by_topic.get(topic, [])}
    pose_a, pose_b, lowest, state = at("/cf_a/pose"), at("/cf_b/pose"), at("/catenary/lowest_point"), at("/catenary/state")
    length = float(metadata["catbench"]["cable_length"])
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    out = {"markers": len(markers), "states": len(state), "types": sorted({m.type for m in markers}),
           "actions": sorted({m.action for m in markers}), "frames": sorted({m.header.frame_id for m in markers}),
           "ns_ids": sorted({f"{m.ns}/{m.id}" for m in markers}), "widths": sorted({m.scale.x for m in markers}),
           "colors": sorted({(m.color.r, m.color.g, m.color.b, m.color.a) for m in markers}),
           "points": sorted({len(m.points) for m in markers}), "jazzy_decodes_same": 0, "identity_pose": 0,
           "plain": 0, "first_is_a": 0, "last_is_b": 0, "lowest_among_points": 0, "lowest_is_min_z": 0,
           "equal_state_curve": 0, "max_curve_error": 0.0, "max_plane_error": 0.0}
    out["schema_types"], out["schema_differs_from_jazzy"] = schema_against_jazzy(schema_text) if schema_text else ([], [])
    for m, data in zip(markers, raw):
        s, pts = stamp(m), [xyz(p) for p in m.points]
        j = jazzy.deserialize_cdr(data, MARKER)
        fields = lambda k: (k.header.frame_id, k.ns, k.id, k.type, k.action, k.scale.x, k.color.a, k.frame_locked, k.text,
                            k.mesh_use_embedded_materials)
        out["jazzy_decodes_same"] += [xyz(p) for p in j.points] == pts and fields(j) == fields(m)
        o = m.pose.orientation
        out["identity_pose"] += xyz(m.pose.position) == (0, 0, 0) and (o.x, o.y, o.z, o.w) == (0, 0, 0, 1)
        out["plain"] += (m.lifetime.sec, m.lifetime.nanosec, m.frame_locked, len(m.colors), m.texture_resource, m.texture.format,
                         len(m.texture.data), len(m.uv_coordinates), m.text, m.mesh_resource, m.mesh_file.filename,
                         len(m.mesh_file.data), m.mesh_use_embedded_materials) == (0, 0, False, 0, "", "", 0, 0, "", "", "", 0, False)
        out["first_is_a"] += s in pose_a and pts[0] == xyz(pose_a[s].pose.position)
        out["last_is_b"] += s in pose_b and pts[-1] == xyz(pose_b[s].pose.position)
        if s in lowest:
            low = xyz(lowest[s].point)
            out["lowest_among_points"] += low in pts
            out["lowest_is_min_z"] += min(p[2] for p in pts) == low[2]
        if s in state:
            out["equal_state_curve"] += [xyz(p) for p in state[s].curve] == pts
            ez, ep = curve_error(pts, length, state[s].a)
            out["max_curve_error"] = max(out["max_curve_error"], ez)
            out["max_plane_error"] = max(out["max_plane_error"], ep)
    out["colors"] = [list(c) for c in out["colors"]]
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
