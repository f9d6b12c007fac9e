"""Independent error statistics for catbench's analysis tests.

Reads a CSV of errors (header x,y,z,psi,s; one sample per row, desired -
estimated) and prints, as JSON on stdout, the same object as the "errors"
entry of catbench's stats JSON, computed with numpy:
  per axis: mean, std (ddof 0), mean |e|, RMSE, median, max |e|,
            p95 |e| (np.percentile, numpy's default linear interpolation);
  position_norm (the 3-D norm of x, y, z): evo APE's rmse, mean, median,
            std, min, max, sse.
Usage: python analysis_stats.py errors.csv
"""
import json
import sys

import numpy as np


def axis_stats(e):
    a = np.abs(e)
    return {
        "mean": float(np.mean(e)),
        "std": float(np.std(e)),
        "mean_abs": float(np.mean(a)),
        "rmse": float(np.sqrt(np.mean(e ** 2))),
        "median": float(np.median(e)),
        "max_abs": float(np.max(a)),
        "p95_abs": float(np.percentile(a, 95)),
    }


def norm_stats(n):
    # The same formulas as evo.core.metrics.APE.get_all_statistics.
    return {
        "rmse": float(np.sqrt(np.mean(np.power(n, 2)))),
        "mean": float(np.mean(n)),
        "median": float(np.median(n)),
        "std": float(np.std(n)),
        "min": float(np.min(n)),
        "max": float(np.max(n)),
        "sse": float(np.sum(np.power(n, 2))),
    }


def main(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64, ndmin=2)
    with open(path) as f:
        header = f.readline().strip().split(",")
    if header != ["x", "y", "z", "psi", "s"]:
        sys.exit(f"{path}: header {header}, expected x,y,z,psi,s")
    cols = {name: data[:, i] for i, name in enumerate(header)}
    norm = np.linalg.norm(data[:, 0:3], axis=1)
    out = {name: axis_stats(cols[name]) for name in header}
    out["position_norm"] = norm_stats(norm)
    out["_samples"] = int(data.shape[0])
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
