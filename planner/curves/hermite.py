"""Piecewise cubic Hermite curves (seed 002, "Hermite Cubic Splines").

Between knots t_i < t_{i+1} (h = t_{i+1} - t_i, u = (t - t_i)/h) the segment is
x(u) = C_0 + C_1 u + C_2 u^2 + C_3 u^3 with (seed 002, tangents scaled by h because they
are derivatives with respect to t, not u)

    C_0 = P_i,  C_1 = h P'_i,
    C_2 = 3 (P_{i+1} - P_i) - 2 h P'_i - h P'_{i+1},
    C_3 = 2 (P_i - P_{i+1}) + h P'_i + h P'_{i+1}.

With the default knots 0, 1, 2, ... every segment is the seed's u in [0, 1] form. The curve
is C1; :mod:`planner.curves.spline` chooses the tangents that make it C2.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.curves._base import (
    ParametricBase,
    check_derivative_order,
    frozen,
    parameter_array,
)
from planner.errors import InputError
from planner.geometry import Pose
from planner.pose import require_pose
from planner.types import FloatArray


def check_knots_increasing(name: str, knots: ArrayLike, count: int) -> FloatArray:
    """Validate ``count`` finite, strictly increasing parameter values."""
    t = validate.array(name, knots)
    if t.shape != (count,):
        raise InputError(f"{name} must have shape ({count},), got {t.shape}")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{name} must be strictly increasing, got {name}[{i}] = {float(t[i]):g} >= "
            f"{name}[{i + 1}] = {float(t[i + 1]):g}"
        )
    return t


class HermiteSpline(ParametricBase):
    """C1 piecewise cubic through ``points`` with derivative vectors ``tangents`` (d x / d t).

    ``knots`` (strictly increasing, one per point) default to 0, 1, ..., m - 1. Consecutive
    points must be distinct, except that the last may repeat the first (a closed curve).
    """

    def __init__(self, points: ArrayLike, tangents: ArrayLike, knots: ArrayLike | None = None):
        raw = validate.array("points", points)
        is_closed = raw.ndim == 2 and len(raw) > 3 and np.array_equal(raw[0], raw[-1])
        pts = (
            np.vstack([validate.points("points", raw[:-1], closed=True), raw[-1:]])
            if is_closed
            else validate.points("points", raw)
        )
        der = validate.array("tangents", tangents)
        if der.shape != pts.shape:
            raise InputError(f"tangents must have the shape of points {pts.shape}, got {der.shape}")
        t = np.arange(len(pts), dtype=float) if knots is None else check_knots_increasing("knots", knots, len(pts))
        h = np.diff(t)[:, None]
        p0, p1, m0, m1 = pts[:-1], pts[1:], h * der[:-1], h * der[1:]
        coeffs = np.stack([p0, m0, 3.0 * (p1 - p0) - 2.0 * m0 - m1, 2.0 * (p0 - p1) + m0 + m1], axis=1)
        self._points = frozen(pts)
        self._tangents = frozen(der)
        self._knots = frozen(t)
        self._coeffs = frozen(coeffs)  # (segments, 4, 2), power basis in u
        self._closed = bool(is_closed)

    @property
    def points(self) -> FloatArray:
        return self._points

    @property
    def tangents(self) -> FloatArray:
        return self._tangents

    @property
    def knots(self) -> FloatArray:
        return self._knots

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def domain(self) -> tuple[float, float]:
        return (float(self._knots[0]), float(self._knots[-1]))

    @property
    def breakpoints(self) -> FloatArray:
        return self._knots

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Points x(t), shape (N, 2)."""
        return self.derivative(t, 0)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Exact ``order``-th derivative with respect to t (right-sided at knots), shape (N, 2)."""
        k = check_derivative_order(order)
        q = parameter_array(t, self.domain)
        if k > 3:
            return np.zeros((len(q), 2))
        seg = np.clip(np.searchsorted(self._knots, q, side="right") - 1, 0, len(self._knots) - 2)
        h = self._knots[seg + 1] - self._knots[seg]
        u = (q - self._knots[seg]) / h
        c = self._coeffs[seg]  # (N, 4, 2)
        out = np.zeros((len(q), 2))
        for j in range(3, k - 1, -1):  # Horner on the k-th derivative of sum_j C_j u^j
            out = out * u[:, None] + (math.perm(j, k) * c[:, j])
        return out / (h**k)[:, None]

    def __repr__(self) -> str:
        return f"HermiteSpline(points={len(self._points)}, knots={self._knots.tolist()})"


def between(start: Pose, end: Pose, speed1: float, speed2: float) -> HermiteSpline:
    """One cubic Hermite segment on u in [0, 1] from ``start`` to ``end``.

    The end derivatives are ``speed1`` * t_start and ``speed2`` * t_end (finite positive).
    It equals :func:`planner.curves.bezier.cubic_between` with d = speed / 3.
    """
    require_pose("start", start)
    require_pose("end", end)
    s1 = validate.number("speed1", speed1, positive=True, kind="speed")
    s2 = validate.number("speed2", speed2, positive=True, kind="speed")
    return HermiteSpline([start.xy, end.xy], [s1 * start.tangent, s2 * end.tangent])
