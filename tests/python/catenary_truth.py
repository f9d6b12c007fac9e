"""The catenary parameter by bisection, for the Python writers of test and
benchmark flights: independent of catbench's own solver (Halley/Newton).
"""

import math


def solve_a(s: float, length: float, steps: int = 200) -> float:
    """a with length/2 = a sinh(s/a), by bisection on xi = s/a."""
    target = length / (2.0 * s)
    lo, hi = 1e-9, 50.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if math.sinh(mid) / mid < target:
            lo = mid
        else:
            hi = mid
    return s / (0.5 * (lo + hi))
