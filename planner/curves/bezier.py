"""Bézier curves of any degree (seed 002) and the seed paper's BZ curves (seed 000).

A degree-n Bézier curve is x(t) = sum_i P_i B_{i,n}(t), t in [0, 1], with the Bernstein
polynomials B_{i,n}(t) = C(n, i) t^i (1 - t)^(n - i). It passes through P_0 and P_n with
end derivatives n (P_1 - P_0) and n (P_n - P_{n-1}).

Evaluation is de Casteljau's algorithm (numerically stable, vectorised over t); the k-th
derivative is the degree-(n - k) Bézier curve of the k-th forward differences of the
control points times n!/(n - k)!, so derivatives are exact for every order (zero above n).

:func:`cubic_between` builds the seed paper's "BZ D1/D2" curves: the inner control points
lie at distances D1, D2 along the prescribed end tangents (seed 000, "Four points-based
Bezier spline": A2 - A1 = D1 eta1, A4 - A3 = D2 eta2).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.curves._base import (
    ParametricBase,
    check_control_points,
    check_derivative_order,
    frozen,
    parameter_array,
)
from planner.errors import InputError
from planner.geometry import Pose
from planner.pose import require_pose
from planner.types import FloatArray


def de_casteljau(control: FloatArray, t: FloatArray) -> FloatArray:
    """Evaluate the Bézier curve of ``control`` (shape (m, d), any dimension d) at ``t`` (N,)."""
    pts = np.broadcast_to(control, (len(t),) + control.shape)
    u = t[:, None, None]
    for _ in range(control.shape[0] - 1):
        pts = (1.0 - u) * pts[:, :-1] + u * pts[:, 1:]
    return np.array(pts[:, 0])


def hodograph(control: FloatArray, order: int) -> FloatArray:
    """Control points of the ``order``-th derivative curve (degree n - order); empty if order > n."""
    n = control.shape[0] - 1
    if order > n:
        return control[:0]
    return math.perm(n, order) * np.diff(control, n=order, axis=0)


class BezierBase(ParametricBase):
    """What polynomial and rational Bézier curves share: n + 1 control points, t in [0, 1]."""

    _control: FloatArray

    @property
    def control_points(self) -> FloatArray:
        """Control points, shape (n + 1, 2) (read-only)."""
        return self._control

    @property
    def degree(self) -> int:
        return self._control.shape[0] - 1

    @property
    def domain(self) -> tuple[float, float]:
        return (0.0, 1.0)

    @property
    def breakpoints(self) -> FloatArray:
        return np.array([0.0, 1.0])


class Bezier(BezierBase):
    """Bézier curve of degree ``len(control_points) - 1`` >= 1 on the domain [0, 1].

    The end spans (P_0, P_1) and (P_{n-1}, P_n) must have non-zero length: otherwise the
    end tangent (and the curvature there) is undefined.
    """

    def __init__(self, control_points: ArrayLike):
        pts = check_control_points("control_points", control_points, min_points=2)
        for i, j in ((0, 1), (len(pts) - 1, len(pts) - 2)):
            if np.array_equal(pts[i], pts[j]):
                raise InputError(
                    f"control_points {min(i, j)} and {max(i, j)} coincide at ({pts[i, 0]:g}, {pts[i, 1]:g}); "
                    "the end spans of a Bézier control polygon must have non-zero length"
                )
        self._control = frozen(pts)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Points x(t), shape (N, 2)."""
        return de_casteljau(self._control, parameter_array(t, self.domain))

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Exact ``order``-th derivative d^k x / dt^k, shape (N, 2)."""
        order = check_derivative_order(order)
        u = parameter_array(t, self.domain)
        ctrl = hodograph(self._control, order)
        if len(ctrl) == 0:
            return np.zeros((len(u), 2))
        return de_casteljau(ctrl, u)

    def subdivide(self, t: float = 0.5) -> tuple[Bezier, Bezier]:
        """Split at parameter ``t`` in (0, 1) into two Bézier curves of the same degree."""
        t = validate.number("t", t)
        if not 0.0 < t < 1.0:
            raise InputError(f"subdivision parameter must lie strictly inside (0, 1), got {t!r}")
        rows = [self._control]
        while len(rows[-1]) > 1:
            p = rows[-1]
            rows.append((1.0 - t) * p[:-1] + t * p[1:])
        left = np.array([r[0] for r in rows])
        right = np.array([r[-1] for r in reversed(rows)])
        return Bezier(left), Bezier(right)

    def elevate(self) -> Bezier:
        """The same curve written with degree n + 1 (Q_i = i/(n+1) P_{i-1} + (1 - i/(n+1)) P_i)."""
        p = self._control
        n = self.degree
        a = (np.arange(1, n + 1) / (n + 1))[:, None]
        inner = a * p[:-1] + (1.0 - a) * p[1:]
        return Bezier(np.vstack([p[:1], inner, p[-1:]]))

    def __repr__(self) -> str:
        return f"Bezier(degree={self.degree}, control_points={self._control.tolist()})"


def cubic_between(start: Pose, end: Pose, d1: float, d2: float) -> Bezier:
    """The seed paper's BZ curve from ``start`` to ``end`` (headings in radians, CCW).

    Control points P0 = start, P1 = start + d1 * t_start, P2 = end - d2 * t_end, P3 = end,
    where t_start, t_end are the unit tangents of the poses. ``d1``, ``d2`` must be
    finite positive lengths. (The paper measures its angles clockwise: its "BZ 110" for
    angles -90 deg at B1 and +90 deg at B2 is ``cubic_between(Pose(0, 0, +pi/2),
    Pose(150, 0, -pi/2), 110, 110)``.)
    """
    require_pose("start", start)
    require_pose("end", end)
    d1 = validate.number("d1", d1, positive=True, kind="length")
    d2 = validate.number("d2", d2, positive=True, kind="length")
    p0, p3 = start.xy, end.xy
    return Bezier(np.array([p0, p0 + d1 * start.tangent, p3 - d2 * end.tangent, p3]))
