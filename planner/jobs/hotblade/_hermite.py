"""Piecewise cubic Hermite curves and the foot points of points on them, compiled (numba).

The blade's fit (:mod:`planner.jobs.hotblade._fit`) evaluates its curves and their derivatives
with respect to the fit's parameters between the knots of an integration (the chart's RK4
nodes, GNB's samples) by the cubic Hermite interpolant of the values and their s-slopes there,
and projects the target's samples onto the blade: small arrays (a few hundred knots, a hundred
to a thousand points), many times per station, where numpy's per-call overhead would dominate.

On the interval [s_i, s_i+1] (h = s_i+1 − s_i, u = (s − s_i) / h) of values v and slopes m, the
interpolant is c0 + u (c1 + u (c2 + u c3)) with c0 = v_i, c1 = h m_i, c2 = 3 (v_i+1 − v_i) −
2 h m_i − h m_i+1, c3 = 2 (v_i − v_i+1) + h m_i + h m_i+1 (the power form); an s beyond the
knots is on the end interval's cubic, continued. The knots must increase strictly.

* :func:`hermite`: the interpolant and its first two s-derivatives at given arc lengths.
* :func:`foot_points`: the foot points of points on a planar curve (Newton from the nearest knot);
  :func:`foot_distances`: with the signed distances and their derivatives with respect to the
  curve's parameters (the fit's residuals and exact Jacobian).
* :func:`box_distances`, :func:`box_crossing`: the signed distance from a rectangle's boundary (the
  block's footprint) and where a planar curve crosses it.

Units: those of the inputs (mm and rad in the job).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.types import FloatArray


@numba.njit(cache=True)
def _interval(knots: FloatArray, s: float) -> int:
    """The interval i (0 … N − 2) of the increasing ``knots`` holding ``s``: knots[i] <= s < knots[i + 1]
    (numpy's ``searchsorted(knots, s, side="right") − 1``, clipped to the end intervals)."""
    lo, hi = 0, len(knots)
    while lo < hi:  # the first knot greater than s
        mid = (lo + hi) // 2
        if knots[mid] <= s:
            lo = mid + 1
        else:
            hi = mid
    return min(max(lo - 1, 0), len(knots) - 2)


@numba.njit(cache=True)
def _at(knots: FloatArray, values: FloatArray, slopes: FloatArray, s: float, out: FloatArray, m: int) -> None:
    """The interpolant (out[0, m, :]) and its first len(out) − 1 (at most 2) s-derivatives at ``s``."""
    i = _interval(knots, s)
    h = knots[i + 1] - knots[i]
    u = (s - knots[i]) / h
    order = out.shape[0] - 1
    for d in range(values.shape[1]):
        v0, v1, t0, t1 = values[i, d], values[i + 1, d], h * slopes[i, d], h * slopes[i + 1, d]
        c2 = 3.0 * (v1 - v0) - 2.0 * t0 - t1
        c3 = 2.0 * (v0 - v1) + t0 + t1
        out[0, m, d] = v0 + u * (t0 + u * (c2 + u * c3))
        if order >= 1:
            out[1, m, d] = (t0 + u * (2.0 * c2 + 3.0 * u * c3)) / h
        if order >= 2:
            out[2, m, d] = (2.0 * c2 + 6.0 * u * c3) / (h * h)


@numba.njit(cache=True)
def hermite(knots: FloatArray, values: FloatArray, slopes: FloatArray, s: FloatArray, order: int) -> FloatArray:
    """The interpolant of ``values`` (N, D) with ``slopes`` (N, D) at the ``knots`` (N,) and its first
    ``order`` (0, 1 or 2) s-derivatives at ``s`` (M,): (order + 1, M, D)."""
    out = np.empty((order + 1, len(s), values.shape[1]))
    for m in range(len(s)):
        _at(knots, values, slopes, s[m], out, m)
    return out


@numba.njit(cache=True)
def _nearest_knot(knots: FloatArray, points: FloatArray, x: float, y: float, hint: int) -> int:
    """The index of the point (of ``points`` (N, 2) at the arc lengths ``knots``) nearest to (x, y), the
    first of equals. A point at arc length s_j is at least d_i − (s_j − s_i) away when the point at s_i
    is d_i away (a chord is no longer than its arc, to the discretisation's error), so the scan, its best
    distance started at the point ``hint`` (a guess of the nearest), skips the points that cannot be
    nearer: from far away it leaps, and it steps one by one only near the best."""
    n = len(knots)
    k = hint
    best = math.sqrt((points[k, 0] - x) ** 2 + (points[k, 1] - y) ** 2)
    j = 0
    while j < n:
        d = math.sqrt((points[j, 0] - x) ** 2 + (points[j, 1] - y) ** 2)
        if d < best or (d == best and j < k):
            best, k = d, j
        reach = knots[j] + (d - best)  # no point before this arc length is nearer than best
        j += 1
        if j < n and knots[j] < reach:
            lo, hi = j, n  # the first knot at or after reach
            while lo < hi:
                mid = (lo + hi) // 2
                if knots[mid] < reach:
                    lo = mid + 1
                else:
                    hi = mid
            j = lo
    return k


@numba.njit(cache=True)
def foot_points(
    knots: FloatArray, points: FloatArray, tangents: FloatArray, goal: FloatArray, tol: float, iterations: int
) -> FloatArray:
    """Arc lengths (M,) of the foot points of ``goal`` (M, 2) on the planar Hermite curve through
    ``points`` (N, 2) with unit ``tangents`` (N, 2) at the ``knots`` (N,): Newton on
    F(s) = B'(s)·(B(s) − t) = 0 from the nearest knot (:func:`_nearest_knot`), its step
    F / max(F', 0.5), kept on [knots[0], knots[-1]], all points together until every step is below
    ``tol`` or after ``iterations`` steps."""
    n, count = len(knots), len(goal)
    s = np.empty(count)
    k = 0
    for m in range(count):  # consecutive goal points are usually near each other: the last nearest is the hint
        k = _nearest_knot(knots, points, goal[m, 0], goal[m, 1], k)
        s[m] = knots[k]
    q = np.empty((3, 1, 2))
    for _ in range(iterations):
        largest = 0.0
        for m in range(count):
            _at(knots, points, tangents, s[m], q, 0)
            rx, ry = q[0, 0, 0] - goal[m, 0], q[0, 0, 1] - goal[m, 1]
            slope = (q[2, 0, 0] * rx + q[2, 0, 1] * ry) + (q[1, 0, 0] * q[1, 0, 0] + q[1, 0, 1] * q[1, 0, 1])
            step = (q[1, 0, 0] * rx + q[1, 0, 1] * ry) / max(slope, 0.5)
            s[m] = min(max(s[m] - step, knots[0]), knots[n - 1])
            largest = max(largest, abs(step))
        if largest < tol:
            break
    return s


@numba.njit(cache=True)
def foot_distances(
    knots: FloatArray,
    points: FloatArray,
    tangents: FloatArray,
    d_points: FloatArray,
    d_slopes: FloatArray,
    goal: FloatArray,
    tol: float,
    iterations: int,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The foot points of ``goal`` (M, 2) on the planar Hermite curve B (``points``, ``tangents`` at the
    ``knots``, as :func:`foot_points`) and their derivatives with respect to the curve's P parameters,
    given ∂B/∂p as the Hermite interpolant of ``d_points`` (N, 2, P) with s-slopes ``d_slopes`` (N, 2, P).

    Returns the foot arc lengths s (M,), the signed distances d = ν·(B(s) − t) (M,) (ν the unit left
    normal), their derivatives ∂d/∂p = ν·∂B/∂p(s) (M, P) (the terms through s and ν vanish at a foot
    point), and ds/dp = −F_p / F_s (M, P) by implicit differentiation of the foot-point condition
    F(s, p) = B'·(B − t) = 0: F_s = B''·(B − t) + B'·B', F_p = (B − t)·∂B'/∂p + B'·∂B/∂p."""
    count, n_p = len(goal), d_points.shape[2]
    s = foot_points(knots, points, tangents, goal, tol, iterations)
    flat, flat_slopes = d_points.reshape(len(knots), -1), d_slopes.reshape(len(knots), -1)
    q = np.empty((3, 1, 2))
    dq = np.empty((2, 1, 2 * n_p))
    dist, d_dist, d_s = np.empty(count), np.empty((count, n_p)), np.empty((count, n_p))
    for m in range(count):
        _at(knots, points, tangents, s[m], q, 0)
        _at(knots, flat, flat_slopes, s[m], dq, 0)
        rx, ry = q[0, 0, 0] - goal[m, 0], q[0, 0, 1] - goal[m, 1]
        tx, ty = q[1, 0, 0], q[1, 0, 1]
        speed = math.hypot(tx, ty)
        nx, ny = -ty / speed, tx / speed
        dist[m] = nx * rx + ny * ry
        f_s = (q[2, 0, 0] * rx + q[2, 0, 1] * ry) + (tx * tx + ty * ty)
        for k in range(n_p):  # d_points' row-major flattening: x derivatives first, then y
            bx, by, b1x, b1y = dq[0, 0, k], dq[0, 0, n_p + k], dq[1, 0, k], dq[1, 0, n_p + k]
            d_dist[m, k] = nx * bx + ny * by
            d_s[m, k] = -((rx * b1x + ry * b1y) + (tx * bx + ty * by)) / f_s
    return s, dist, d_dist, d_s


@numba.njit(cache=True)
def _box_distance(x: float, y: float, x_min: float, y_min: float, x_max: float, y_max: float) -> float:
    """Distance of (x, y) from the boundary of the rectangle [x_min, x_max] × [y_min, y_max]: positive
    outside, negative inside."""
    qx = abs(x - (x_min + x_max) / 2.0) - (x_max - x_min) / 2.0
    qy = abs(y - (y_min + y_max) / 2.0) - (y_max - y_min) / 2.0
    return math.hypot(max(qx, 0.0), max(qy, 0.0)) + min(max(qx, qy), 0.0)


@numba.njit(cache=True)
def box_distances(points: FloatArray, x_min: float, y_min: float, x_max: float, y_max: float) -> FloatArray:
    """:func:`_box_distance` of each of ``points`` (M, 2): (M,)."""
    out = np.empty(len(points))
    for m in range(len(points)):
        out[m] = _box_distance(points[m, 0], points[m, 1], x_min, y_min, x_max, y_max)
    return out


@numba.njit(cache=True)
def box_crossing(
    knots: FloatArray,
    points: FloatArray,
    tangents: FloatArray,
    lo: float,
    hi: float,
    box: tuple[float, float, float, float],
    tol: float,
) -> float:
    """An arc length in [lo, hi] where the planar Hermite curve (``points`` (N, 2) with ``tangents`` at
    the ``knots``) crosses the boundary of the rectangle ``box`` = (x_min, y_min, x_max, y_max), to
    within ``tol``: bisection on the sign of :func:`_box_distance` (inside: negative), whose sign at
    ``lo`` differs from that at ``hi``."""
    q = np.empty((1, 1, 2))
    _at(knots, points, tangents, lo, q, 0)
    inside_lo = _box_distance(q[0, 0, 0], q[0, 0, 1], box[0], box[1], box[2], box[3]) < 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        _at(knots, points, tangents, mid, q, 0)
        if (_box_distance(q[0, 0, 0], q[0, 0, 1], box[0], box[1], box[2], box[3]) < 0.0) == inside_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
