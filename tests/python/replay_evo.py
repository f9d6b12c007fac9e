"""evo's APE on the MCAP a `catbench replay --mcap` wrote must give the same
position-norm statistics as catbench's own `--json` (rmse, mean, median,
std, min, max, sse).

Usage: replay_evo.py OUT.mcap STATS.json WORKDIR
Runs `evo_ape bag2 OUT.mcap /catenary/lowest_point_desired
/catenary/lowest_point --save_results WORKDIR/ape.zip` (evo from PATH), reads
the stats evo saved, and compares them with STATS.json's
errors.position_norm. Exits 1 on any difference beyond 1e-9 relative.
"""

import json
import math
import os
import subprocess
import sys
import zipfile

KEYS = ["rmse", "mean", "median", "std", "min", "max", "sse"]


def main() -> int:
    mcap_path, stats_path, workdir = sys.argv[1:4]
    results = os.path.join(workdir, "ape.zip")
    env = dict(os.environ, MPLBACKEND="Agg", HOME=workdir)
    cmd = [
        "evo_ape", "bag2", mcap_path,
        "/catenary/lowest_point_desired", "/catenary/lowest_point",
        "--save_results", results, "--no_warnings",
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if run.returncode != 0:
        print(f"evo_ape failed ({run.returncode}):\n{run.stdout}\n{run.stderr}")
        return 1
    with zipfile.ZipFile(results) as z:
        evo = json.loads(z.read("stats.json"))
    ours = json.load(open(stats_path))["errors"]["position_norm"]
    bad = []
    for k in KEYS:
        a, b = float(evo[k]), float(ours[k])
        if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-15):
            bad.append(f"{k}: evo {a!r} vs catbench {b!r}")
    print("evo:", {k: evo[k] for k in KEYS})
    print("catbench:", {k: ours[k] for k in KEYS})
    if bad:
        print("MISMATCH\n" + "\n".join(bad))
        return 1
    print("EVO_MATCH")
    return 0


if __name__ == "__main__":
    sys.exit(main())
