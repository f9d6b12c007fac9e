#!/usr/bin/env python3
"""Read a trajectory file with evo's own readers and print what evo keeps.

usage: trajectory_evo.py tum|euroc FILE
Prints one JSON object: {"stamps": [...], "xyz": [[x, y, z], ...],
"quat_wxyz": [[w, x, y, z], ...]}, every float as its IEEE-754 bit pattern.
"""
import json
import struct
import sys

from evo.tools import file_interface


def bits(v):
    return struct.unpack("<Q", struct.pack("<d", float(v)))[0]


def main(kind, path):
    read = {"tum": file_interface.read_tum_trajectory_file, "euroc": file_interface.read_euroc_csv_trajectory}[kind]
    traj = read(path)
    print(json.dumps({
        "stamps": [bits(t) for t in traj.timestamps],
        "xyz": [[bits(v) for v in p] for p in traj.positions_xyz],
        "quat_wxyz": [[bits(v) for v in q] for q in traj.orientations_quat_wxyz],
    }))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
