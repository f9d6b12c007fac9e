#!/usr/bin/env python3
"""Per-call medians of the last `cargo bench -p catenary --bench solve` run.

Reads criterion's estimates.json (time per iteration). Each iteration of the
`solve_a`, `shape/between|between_jacobian_covariance|jacobian_covariance|estimate_general`,
`step` and `loaded` benches covers 64 inputs, so it divides by 64. Prints the
Newton/bisection ratio, the cost of the lowest point with its covariance
relative to `between` alone, and the loaded/unloaded ratios, from the same run.
Usage: python3 catenary/benches/medians.py [CARGO_TARGET_DIR]
"""
import json
import os
import sys

target = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("CARGO_TARGET_DIR", "target")
base = os.path.join(target, "criterion")
per_call = {}
for group, bench, calls in [
    ("solve_a", "halley", 64),
    ("solve_a", "bisection_1e-12", 64),
    ("shape", "between", 64),
    ("shape", "between_jacobian_covariance", 64),
    ("shape", "jacobian_covariance", 64),
    ("shape", "estimate_general", 64),
    ("shape", "sample_64", 1),
    ("step", "map_setpoint", 64),
    ("step", "position_control", 64),
    ("loaded", "between_unloaded", 64),
    ("loaded", "between_loaded_sliding", 64),
    ("loaded", "between_loaded_fixed", 64),
]:
    path = os.path.join(base, group, bench, "new", "estimates.json")
    try:
        median = json.load(open(path))["median"]
    except OSError:
        sys.exit(f"medians.py: {path}: missing; run `cargo bench -p catenary --bench solve` first")
    lo, hi = (median["confidence_interval"][k] / calls for k in ("lower_bound", "upper_bound"))
    per_call[bench] = median["point_estimate"] / calls
    print(f"{group}/{bench}: median {per_call[bench]:.1f} ns per call (95% CI {lo:.1f}-{hi:.1f})")
print(f"bisection / halley: {per_call['bisection_1e-12'] / per_call['halley']:.1f}x")
print(f"(between + jacobian + covariance) / between: {per_call['between_jacobian_covariance'] / per_call['between']:.2f}x")
for hook in ("sliding", "fixed"):
    print(f"loaded {hook} / unloaded: {per_call['between_loaded_' + hook] / per_call['between_unloaded']:.1f}x")
