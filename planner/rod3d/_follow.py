"""Continuation along a one-parameter family of rod problems P(t), t from t0 to 1: each
solve is warm-started from the secant prediction through the last two solutions (node
states; rotations renormalised), with the factors of the last Newton matrix; a step that
does not converge is halved, a successful one lets the next double (never past 1).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.errors import ConvergenceError
from planner.rod3d._newton import Evaluation, Factor, Problem, newton
from planner.types import FloatArray

#: At most this many solves per continuation.
MAX_SOLVES = 60
#: Smallest step in t before the continuation gives up.
MIN_STEP = 1e-4

#: A family: t ↦ (the start rotation to hold, as a quaternion; the problem at t).
Family = Callable[[float], tuple[FloatArray, Problem]]


def _predict(X: FloatArray, older: FloatArray | None, ratio: float) -> FloatArray:
    """Node states extrapolated linearly (``ratio`` = next step / last step)."""
    if older is None:
        return X.copy()
    P = X + ratio * (X - older)
    P[:, 3:7] /= np.linalg.norm(P[:, 3:7], axis=1)[:, None]
    return P


def follow(
    ev: Evaluation,
    family: Family,
    tol: float,
    max_iterations: int,
    factor: Factor | None,
    t0: float = 0.0,
) -> tuple[Evaluation, int, Factor | None]:
    """Continue the solution ``ev`` of P(t0) to P(1). Returns the solution of P(1), the
    Newton iterations of all solves and the last factors; raises
    :class:`~planner.errors.ConvergenceError` when the step falls below MIN_STEP or after
    MAX_SOLVES solves."""
    t, step = t0, 1.0 - t0
    older: FloatArray | None = None
    last_step = step
    total = 0
    last_error: ConvergenceError | None = None
    for _ in range(MAX_SOLVES):
        if t >= 1.0:
            return ev, total, factor
        step = min(step, 1.0 - t)
        t_next = 1.0 if step >= 1.0 - t else t + step
        q_start, prob = family(t_next)
        X = _predict(ev.X, older, step / last_step)
        X[0, 3:7] = q_start
        try:
            new, it, factor = newton(X, prob, tol, max_iterations, factor)
        except ConvergenceError as exc:
            total += exc.iterations
            last_error, factor = exc, None
            step *= 0.5
            if step < MIN_STEP:
                break
            continue
        total += it
        older, ev, last_step, t = ev.X, new, step, t_next
        step *= 2.0
    if t >= 1.0:
        return ev, total, factor
    raise ConvergenceError(
        f"rod3d continuation stalled at t = {t:.4g} of [{t0:g}, 1]",
        iterations=total,
        residual=float("nan") if last_error is None else last_error.residual,
    )
