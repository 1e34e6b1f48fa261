"""Shared plumbing of the classic curve families (private).

* argument validation that names the offending value (:mod:`planner.validate`);
* :class:`ParametricBase`, the mixin giving every family ``curvature``, ``speed`` and
  ``to_curve``;
* :func:`rational_derivatives`, the Leibniz recursion that turns derivatives of a
  homogeneous (weighted) curve into exact derivatives of its projection, shared by
  rational Bézier and NURBS.

Parameter arrays: every ``evaluate``/``derivative`` accepts a scalar or a 1-D array of
parameter values inside ``domain`` (a relative slack of 1e-12 is clipped) and returns an
array of shape ``(len(t), 2)`` (a scalar counts as length 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.errors import InputError
from planner.geometry import Curve, curve_from_parametric, parametric_curvature
from planner.types import FloatArray

_DOMAIN_SLACK = 1e-12


def parameter_array(t: ArrayLike, domain: tuple[float, float]) -> FloatArray:
    """Return ``t`` as a finite 1-D float array inside ``domain`` (tiny overshoot clipped)."""
    arr = np.atleast_1d(validate.array("t", t))
    if arr.ndim != 1:
        raise InputError(f"t must be a scalar or a 1-D array, got shape {arr.shape}")
    lo, hi = domain
    slack = _DOMAIN_SLACK * max(1.0, abs(lo), abs(hi))
    bad = (arr < lo - slack) | (arr > hi + slack)
    if np.any(bad):
        raise InputError(f"parameter t = {float(arr[bad][0]):g} is outside the curve's domain [{lo:g}, {hi:g}]")
    return np.clip(arr, lo, hi)


def check_derivative_order(order: int) -> int:
    """Validate a derivative order (an integer >= 0)."""
    return validate.integer("derivative order", order, low=0)


def check_control_points(name: str, points: ArrayLike, *, min_points: int) -> FloatArray:
    """Validate an (N, 2) array of finite control points with N >= ``min_points``."""
    pts = validate.array(name, points, shape=(None, 2))
    if len(pts) < min_points:
        raise InputError(f"{name} needs at least {min_points} points, got {len(pts)}")
    return pts


def check_weights(weights: ArrayLike, count: int) -> FloatArray:
    """Validate ``count`` finite, strictly positive weights."""
    w = validate.array("weights", weights, shape=(count,))
    bad = np.flatnonzero(w < validate.MIN_MAGNITUDE)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"weights must be positive, got weights[{i}] = {float(w[i]):g}")
    return w


def frozen(arr: FloatArray) -> FloatArray:
    """A read-only copy of ``arr``."""
    out = np.array(arr, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def rational_derivatives(homogeneous: Callable[[FloatArray, int], FloatArray], t: FloatArray, order: int) -> FloatArray:
    """``order``-th derivative of the projection of a homogeneous curve.

    ``homogeneous(t, j)`` returns the j-th derivative of (w x, w y, w), shape (N, 3).
    With A = w x: A^(k) = sum_i C(k, i) w^(i) x^(k-i), hence
    x^(k) = (A^(k) - sum_{i=1..k} C(k, i) w^(i) x^(k-i)) / w (exact, Piegl & Tiller eq. 4.8).
    """
    h = [homogeneous(t, j) for j in range(order + 1)]
    w = [hj[:, 2:3] for hj in h]
    x: list[FloatArray] = []
    for k in range(order + 1):
        acc = h[k][:, :2].copy()
        for i in range(1, k + 1):
            acc -= math.comb(k, i) * w[i] * x[k - i]
        x.append(acc / w[0])
    return x[order]


class ParametricBase:
    """Mixin for the curve families: derived geometric quantities and ``to_curve``.

    Subclasses provide ``domain``, ``breakpoints``, ``evaluate`` and ``derivative``
    (the :class:`planner.geometry.ParametricCurve` protocol).
    """

    @property
    def domain(self) -> tuple[float, float]:  # pragma: no cover - protocol
        raise NotImplementedError

    @property
    def breakpoints(self) -> FloatArray:  # pragma: no cover - protocol
        raise NotImplementedError

    def evaluate(self, t: ArrayLike) -> FloatArray:  # pragma: no cover - protocol
        raise NotImplementedError

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:  # pragma: no cover - protocol
        raise NotImplementedError

    def speed(self, t: ArrayLike) -> FloatArray:
        """Parametric speed |x'(t)|, shape (N,)."""
        d1 = self.derivative(t, 1)
        return np.hypot(d1[:, 0], d1[:, 1])

    def curvature(self, t: ArrayLike) -> FloatArray:
        """Signed curvature (1/length, positive turning left) at ``t``, shape (N,)."""
        return parametric_curvature(self.derivative(t, 1), self.derivative(t, 2))

    @property
    def closed(self) -> bool:
        """Whether the curve is a closed contour (x at the domain end equals x at its start)."""
        return False

    def to_curve(self, samples: int = 401, *, label: str = "") -> Curve:
        """Sample into a :class:`planner.geometry.Curve` that keeps this curve as ``source``."""
        return curve_from_parametric(self, samples, label=label, closed=self.closed)
