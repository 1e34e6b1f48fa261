"""Deterministic "least of": costs within a stated tolerance tie, and ties go by order.

Rounding differs between machines — compiled kernels use the host's fused multiply-add,
numpy dispatches SIMD versions of sin/cos/exp per CPU, BLAS kernels sum in other orders —
so two candidates whose costs are equal in exact arithmetic (twin equilibria, a reference
pose midway between two elbow branches, two detours of equal length) compare either way
from one machine to the next. The planner's "least of" choices go through :func:`rank`:
costs within a tolerance far above rounding (and far below any difference that matters) of
the least one tie, and the tie goes to the candidate listed first — an order each caller
states (the Ritz starts, the seeded via points, the elbow branch +1 before −1). The choice
can then depend on the machine only for two costs that differ by almost exactly the
tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def rank(costs: Sequence[float], tol: float) -> list[int]:
    """Indices of the candidates, best first: repeatedly, of the candidates not yet ranked,
    the first (lowest index) whose cost is within ``tol`` (absolute, ≥ 0) of the least cost.
    Non-finite costs rank last, among themselves by index."""
    if not (math.isfinite(tol) and tol >= 0.0):
        raise ValueError(f"tol must be a finite number >= 0, got {tol!r}")
    cost = [float(c) if math.isfinite(c) else math.inf for c in costs]
    left = list(range(len(cost)))
    order: list[int] = []
    while left:
        least = min(cost[i] for i in left)
        first = next(i for i in left if cost[i] <= least + tol or cost[i] == least)
        order.append(first)
        left.remove(first)
    return order
