#!/usr/bin/env python3
"""Read a catbench .rrd with the real Rerun SDK (rerun-sdk 0.36.3) and print a
JSON summary per entity, for the Rust tests to check against what they wrote.

Usage: rerun_check.py FILE.rrd [--thin HZ]

With --thin HZ, "expected_scene_frames" is how many frames a 3-D scene at HZ
should draw, counted here from the flight times of /series/x/estimated (every
frame): the first frame of each 1/HZ slot of flight time from the first frame.

Output (one JSON object on stdout):
  {"recordings": [{"application_id": ..}], "blueprints": N,
   "blueprint_views": {"3D": 1, "TimeSeries": 10, ...}, "blueprint_origins": ["/world", ...],
   "entities": {"/world/cable/estimated": {
        "rows": temporal rows, "static_rows": static rows,
        "components": ["LineStrips3D:strips", ...], "timelines": ["flight_time", "sample"],
        "chunks": N, "scalar_sum": sum of Scalars (if any), "scalar_count": N,
        "strip_points": points in all strips (if any), "strip_coord_sum": sum of their x, y, z,
        "sample_min": .., "sample_max": .., "flight_time_min_s": .., "flight_time_max_s": ..}},
   "cable_through_lowest": {"rows": rows with a drawn cable and lowest point, "containing": rows whose
        strip holds the point exactly, "max_distance_m": .., "max_below_m": ..}}

Works on files without a footer (a killed `rerun --save`), as RrdReader does.
"""

import json
import sys

import pyarrow as pa
import pyarrow.compute as pc
from rerun.experimental import RrdReader

CONTROL_COLUMNS = {"rerun.controls.RowId"}
# The drawn cable and the drawn lowest point, row by row (by sample index).
CABLE_LOWEST = {"/world/cable/estimated": "LineStrips3D:strips", "/world/lowest_point/estimated": "Points3D:positions"}
TIMELINES = {"flight_time", "sample", "log_time", "log_tick"}


def flat_values(column):
    """All leaf values of a (list of list of ...) arrow column, flattened."""
    arr = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    while pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type) or pa.types.is_fixed_size_list(arr.type):
        arr = arr.flatten()
    return arr


def list_lengths(column, depth):
    """Number of elements at nesting `depth` (1 = outer list items)."""
    arr = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    for _ in range(depth):
        arr = arr.flatten()
    return len(arr)


def thinned_count(times_s, rate_hz):
    """Frames drawn at `rate_hz`: one per slot of 1/rate_hz seconds that has a frame."""
    if not times_s:
        return 0
    t0 = min(times_s)
    return len({int(((t - t0) * rate_hz + 1e-6) // 1) for t in times_s})


def blueprint_views(reader, origins=None):
    """Views of the blueprints in the file, counted by class ("3D", "TimeSeries", ...);
    their space origins are added to `origins` (a set) if given."""
    counts = {}
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            if "ViewBlueprint:class_identifier" not in batch.schema.names:
                continue
            for row in batch.column("ViewBlueprint:class_identifier").to_pylist():
                for cls in row or []:
                    counts[cls] = counts.get(cls, 0) + 1
            if origins is not None and "ViewBlueprint:space_origin" in batch.schema.names:
                for row in batch.column("ViewBlueprint:space_origin").to_pylist():
                    origins.update(row or [])
    return counts


def cable_through_lowest(rows):
    """How the drawn lowest point sits on the drawn cable of the same sample:
    rows with both, rows whose strip holds the point exactly, the largest
    distance from the point to the nearest strip point, and the most the
    point lies below the strip's lowest point (metres)."""
    strips, lowest = rows["/world/cable/estimated"], rows["/world/lowest_point/estimated"]
    out = {"rows": 0, "containing": 0, "max_distance_m": 0.0, "max_below_m": 0.0}
    for sample, points in lowest.items():
        if sample not in strips or not points:
            continue
        low, strip = tuple(points[0]), [tuple(p) for s in strips[sample] for p in s]
        out["rows"] += 1
        out["containing"] += low in strip
        out["max_distance_m"] = max(out["max_distance_m"], min(sum((a - b) ** 2 for a, b in zip(low, p)) ** 0.5 for p in strip))
        out["max_below_m"] = max(out["max_below_m"], min(p[2] for p in strip) - low[2])
    return out


def summarize(path, thin_hz=None):
    reader = RrdReader(path)
    series_times = []
    origins = set()
    drawn = {entity: {} for entity in CABLE_LOWEST}
    out = {
        "recordings": [{"application_id": r.application_id, "recording_id": r.recording_id} for r in reader.recordings()],
        "blueprints": len(reader.blueprints()),
        "blueprint_views": blueprint_views(reader, origins),
        "entities": {},
    }
    for chunk in reader.stream().to_chunks():
        entity = str(chunk.entity_path)
        if entity.startswith("/__"):
            continue
        batch = chunk.to_record_batch()
        info = out["entities"].setdefault(
            entity, {"rows": 0, "static_rows": 0, "components": [], "timelines": [], "chunks": 0}
        )
        info["chunks"] += 1
        component = CABLE_LOWEST.get(entity)
        if component in batch.schema.names and "sample" in batch.schema.names and not chunk.is_static:
            samples = batch.column("sample").cast(pa.int64()).to_pylist()
            drawn[entity].update(zip(samples, batch.column(component).to_pylist()))
        if chunk.is_static:
            info["static_rows"] += batch.num_rows
        else:
            info["rows"] += batch.num_rows
        for name in batch.schema.names:
            if name in CONTROL_COLUMNS:
                continue
            column = batch.column(name)
            if name in TIMELINES:
                if name not in info["timelines"]:
                    info["timelines"].append(name)
                if name in ("sample", "flight_time") and batch.num_rows:
                    values = column.cast(pa.int64()) if name == "sample" else column.cast(pa.duration("ns")).cast(pa.int64())
                    lo, hi = pc.min(values).as_py(), pc.max(values).as_py()
                    if name == "flight_time":
                        lo, hi, key = lo / 1e9, hi / 1e9, "flight_time_{}_s"
                    else:
                        key = "sample_{}"
                    info[key.format("min")] = min(info.get(key.format("min"), lo), lo)
                    info[key.format("max")] = max(info.get(key.format("max"), hi), hi)
                    if name == "flight_time" and entity == "/series/x/estimated" and not chunk.is_static:
                        series_times.extend(v / 1e9 for v in values.to_pylist())
                continue
            if name not in info["components"]:
                info["components"].append(name)
            if name == "Scalars:scalars":
                values = flat_values(column)
                info["scalar_sum"] = info.get("scalar_sum", 0.0) + (pc.sum(values).as_py() or 0.0)
                info["scalar_count"] = info.get("scalar_count", 0) + len(values)
            if name == "Ellipsoids3D:half_sizes":
                halves = flat_values(column)
                info["half_size_sum"] = info.get("half_size_sum", 0.0) + (pc.sum(halves.cast(pa.float64())).as_py() or 0.0)
            if name == "LineStrips3D:strips":
                info["strip_points"] = info.get("strip_points", 0) + list_lengths(column, 2)
                coords = flat_values(column)
                info["strip_coord_sum"] = info.get("strip_coord_sum", 0.0) + (pc.sum(coords.cast(pa.float64())).as_py() or 0.0)
    out["blueprint_origins"] = sorted(origins)
    out["cable_through_lowest"] = cable_through_lowest(drawn)
    if thin_hz is not None:
        out["expected_scene_frames"] = thinned_count(series_times, thin_hz)
    for info in out["entities"].values():
        info["components"].sort()
        info["timelines"].sort()
    return out


def main():
    args = sys.argv[1:]
    thin_hz = None
    if len(args) == 3 and args[1] == "--thin":
        thin_hz = float(args[2])
        args = args[:1]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    json.dump(summarize(args[0], thin_hz), sys.stdout, indent=1, sort_keys=True)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
