"""Rational Bézier curves (seed 003, eq. 2.1-2.4).

x(t) = sum_i w_i b_i B_i^n(t) / sum_i w_i B_i^n(t), t in [0, 1], weights w_i > 0: the
projection onto w = 1 of the polynomial Bézier curve of the homogeneous points
(w_i b_i, w_i). Derivatives of any order are exact (Leibniz rule on the homogeneous
curve, :func:`planner.curves._base.rational_derivatives`).

:meth:`RationalBezier.standard_form` applies seed 003 eq. 2.2: w~_i = c^i w_i with
c = (w_0/w_n)^(1/n), then divides by w_0, giving w_0 = w_n = 1 (eq. 2.3). It is the same
point set under the Möbius reparametrisation s(t) = c t / (1 - t + c t).

:func:`circular_arc` gives the exact quadratic rational arc (w_1 = cos(sweep/2)).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.curves._base import (
    check_control_points,
    check_derivative_order,
    check_weights,
    frozen,
    parameter_array,
    rational_derivatives,
)
from planner.curves.bezier import BezierBase, de_casteljau, hodograph
from planner.errors import InputError
from planner.types import FloatArray


class RationalBezier(BezierBase):
    """Rational Bézier curve of degree n >= 1: ``control_points`` (n+1, 2), ``weights`` (n+1,) > 0."""

    def __init__(self, control_points: ArrayLike, weights: ArrayLike):
        pts = check_control_points("control_points", control_points, min_points=2)
        w = check_weights(weights, len(pts))
        self._control = frozen(pts)
        self._weights = frozen(w)
        self._homogeneous = frozen(np.column_stack([pts * w[:, None], w]))

    @property
    def weights(self) -> FloatArray:
        """Weights, shape (n + 1,) (read-only)."""
        return self._weights

    def _homogeneous_derivative(self, t: FloatArray, order: int) -> FloatArray:
        ctrl = hodograph(self._homogeneous, order)
        if len(ctrl) == 0:
            return np.zeros((len(t), 3))
        return de_casteljau(ctrl, t)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Points x(t), shape (N, 2)."""
        h = de_casteljau(self._homogeneous, parameter_array(t, self.domain))
        return h[:, :2] / h[:, 2:3]

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Exact ``order``-th derivative d^k x / dt^k, shape (N, 2)."""
        order = check_derivative_order(order)
        u = parameter_array(t, self.domain)
        return rational_derivatives(self._homogeneous_derivative, u, order)

    def standard_form(self) -> RationalBezier:
        """The same curve reparametrised to w_0 = w_n = 1 (seed 003 eq. 2.2-2.3)."""
        n = self.degree
        w = self._weights
        c = (w[0] / w[-1]) ** (1.0 / n)
        scaled = w * c ** np.arange(n + 1)
        return RationalBezier(self._control, scaled / scaled[0])

    def __repr__(self) -> str:
        return (
            f"RationalBezier(degree={self.degree}, control_points={self._control.tolist()}, "
            f"weights={self._weights.tolist()})"
        )


def circular_arc(center: ArrayLike, radius: float, start_angle: float, sweep: float) -> RationalBezier:
    """Exact circular arc as a quadratic rational Bézier curve in standard form.

    The arc of the circle (``center``, ``radius``) from polar angle ``start_angle``
    through signed ``sweep`` (radians, positive counter-clockwise, 0 < |sweep| < pi).
    Control points: the two end points and the intersection of the end tangents;
    weights (1, cos(sweep/2), 1).
    """
    c = validate.array("center", center)
    if c.shape != (2,):
        raise InputError(f"center must be an (x, y) pair, got shape {c.shape}")
    r = validate.number("radius", radius, positive=True, kind="length")
    a0 = validate.number("start_angle", start_angle, kind="angle")
    phi = validate.number("sweep", sweep, kind="angle")
    if not 0.0 < abs(phi) < math.pi:
        raise InputError(f"sweep must satisfy 0 < |sweep| < pi for one quadratic arc, got {sweep!r}")
    half = 0.5 * phi
    mid = a0 + half
    p0 = c + r * np.array([math.cos(a0), math.sin(a0)])
    p2 = c + r * np.array([math.cos(a0 + phi), math.sin(a0 + phi)])
    p1 = c + (r / math.cos(half)) * np.array([math.cos(mid), math.sin(mid)])
    return RationalBezier(np.array([p0, p1, p2]), np.array([1.0, math.cos(half), 1.0]))
