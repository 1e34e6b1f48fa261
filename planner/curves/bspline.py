"""B-spline curves of any order and NURBS (seed 002).

Notation of seed 002: ``order`` k (polynomial degree k - 1), n + 1 control points
P_0..P_n, knots u_0..u_{n+k} (n + k + 1 values, non-decreasing),
x(u) = sum_i P_i N_{i,k}(u) on u_{k-1} <= u <= u_{n+1}, with the Cox-de Boor recursion
N_{i,1} = [u_i <= u < u_{i+1}], N_{i,k} = (u - u_i) N_{i,k-1} / (u_{i+k-1} - u_i)
+ (u_{i+k} - u) N_{i+1,k-1} / (u_{i+k} - u_{i+1}), 0/0 = 0. At the right end of the
domain the last non-empty span is closed (seed 002's N_{i,1} rule at u = u_max).

Without explicit knots the open uniform rule of seed 002 eq. (4) is used:
u_j = 0 (j < k), j - k + 1 (k <= j <= n), n - k + 2 (j > n), so u in [0, n - k + 2];
with n + 1 = k control points this is the Bézier curve of the same points.

Evaluation is de Boor's algorithm (vectorised over u); :meth:`BSpline.basis` evaluates
the Cox-de Boor recursion itself. Derivatives of any order are exact: the derivative of
an order-k B-spline is the order-(k-1) B-spline with control points
(k - 1)(P_{i+1} - P_i)/(u_{i+k} - u_{i+1}) on the knots u_1..u_{n+k-1}.

NURBS: x(u) = sum_i h_i P_i N_{i,k}(u) / sum_i h_i N_{i,k}(u) with weights h_i > 0,
evaluated as the projection of the homogeneous B-spline (h_i P_i, h_i).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.curves._base import (
    ParametricBase,
    check_control_points,
    check_derivative_order,
    check_weights,
    frozen,
    parameter_array,
    rational_derivatives,
)
from planner.errors import InputError
from planner.types import FloatArray


def open_uniform_knots(n_control: int, order: int) -> FloatArray:
    """Seed 002 eq. (4): the open uniform knot vector for ``n_control`` = n + 1 points."""
    n, k = n_control - 1, order
    j = np.arange(n + k + 1)
    return np.where(j < k, 0.0, np.where(j <= n, j - k + 1.0, n - k + 2.0))


def _check_order(order: int, n_control: int) -> int:
    order = validate.integer("order", order)
    if not 2 <= order <= n_control:
        raise InputError(f"order k = {order} is out of range: need 2 <= k <= number of control points ({n_control})")
    return int(order)


def _check_knots(knots: ArrayLike, n_control: int, order: int) -> FloatArray:
    u = validate.array("knots", knots)
    expected = n_control + order
    if u.ndim != 1 or len(u) != expected:
        raise InputError(
            f"knots must be a 1-D array of n + k + 1 = {expected} values "
            f"({n_control} control points, order {order}), got shape {u.shape}"
        )
    dec = np.flatnonzero(np.diff(u) < 0)
    if dec.size:
        i = int(dec[0])
        raise InputError(
            f"knots must be non-decreasing, got knots[{i}] = {float(u[i]):g} > knots[{i + 1}] = {float(u[i + 1]):g}"
        )
    values, counts = np.unique(u, return_counts=True)
    over = np.flatnonzero(counts > order)
    if over.size:
        raise InputError(f"knot {float(values[over[0]]):g} repeats {int(counts[over[0]])} times; at most k = {order}")
    interior = (values > u[order - 1]) & (values < u[n_control])
    too_many = np.flatnonzero(interior & (counts > order - 1))
    if too_many.size:
        v = values[too_many[0]]
        raise InputError(
            f"interior knot {float(v):g} repeats {int(counts[too_many[0]])} times; at most k - 1 = {order - 1} "
            "keeps the curve continuous"
        )
    if not u[order - 1] < u[n_control]:
        raise InputError(
            f"empty domain: knots[k-1] = {float(u[order - 1]):g} must be < knots[n+1] = {float(u[n_control]):g}"
        )
    return u


def _spans(knots: FloatArray, order: int, n_control: int, u: FloatArray) -> FloatArray:
    """Index j of the knot span [u_j, u_{j+1}) holding each u (last non-empty span closed)."""
    lo, hi = order - 1, n_control - 1
    j = np.clip(np.searchsorted(knots, u, side="right") - 1, lo, hi)
    last = hi
    while knots[last] == knots[last + 1]:
        last -= 1
    return np.where(u >= knots[n_control], last, j)


def de_boor(control: FloatArray, knots: FloatArray, order: int, u: FloatArray) -> FloatArray:
    """Evaluate the order-``order`` B-spline of ``control`` (m, d) on ``knots`` at ``u`` (N,)."""
    k = order
    base = _spans(knots, k, len(control), u) - k + 1  # first control point of each span
    d = [control[base + r] for r in range(k)]  # k arrays (N, dim)
    for level in range(1, k):
        for r in range(k - 1, level - 1, -1):
            left = knots[base + r]
            alpha = ((u - left) / (knots[base + r + k - level] - left))[:, None]
            d[r] = d[r - 1] + alpha * (d[r] - d[r - 1])
    return d[-1]


def derivative_control(control: FloatArray, knots: FloatArray, order: int) -> tuple[FloatArray, FloatArray]:
    """Control points and knots of the derivative (an order-(k-1) B-spline)."""
    k = order
    denom = knots[k : len(control) + k - 1] - knots[1 : len(control)]
    diff = np.diff(control, axis=0)
    safe = np.where(denom > 0, denom, 1.0)[:, None]
    q = np.where(denom[:, None] > 0, (k - 1) * diff / safe, 0.0)
    return q, knots[1:-1]


def bspline_derivative(control: FloatArray, knots: FloatArray, order: int, u: FloatArray, nu: int) -> FloatArray:
    """``nu``-th derivative of the B-spline at ``u`` (zero when nu >= order)."""
    if nu >= order:
        return np.zeros((len(u), control.shape[1]))
    for _ in range(nu):
        control, knots = derivative_control(control, knots, order)
        order -= 1
    return de_boor(control, knots, order, u)


class BSpline(ParametricBase):
    """Planar B-spline of ``order`` k (degree k - 1) with ``knots`` (default: seed 002 open uniform)."""

    def __init__(self, control_points: ArrayLike, order: int = 4, knots: ArrayLike | None = None):
        pts = check_control_points("control_points", control_points, min_points=2)
        k = _check_order(order, len(pts))
        u = open_uniform_knots(len(pts), k) if knots is None else _check_knots(knots, len(pts), k)
        self._control = frozen(pts)
        self._order = k
        self._knots = frozen(u)

    @property
    def control_points(self) -> FloatArray:
        return self._control

    @property
    def order(self) -> int:
        return self._order

    @property
    def degree(self) -> int:
        return self._order - 1

    @property
    def knots(self) -> FloatArray:
        return self._knots

    @property
    def domain(self) -> tuple[float, float]:
        return (float(self._knots[self._order - 1]), float(self._knots[len(self._control)]))

    @property
    def breakpoints(self) -> FloatArray:
        lo, hi = self.domain
        u = np.unique(self._knots)
        return u[(u >= lo) & (u <= hi)]

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Points x(u), shape (N, 2)."""
        return de_boor(self._control, self._knots, self._order, parameter_array(t, self.domain))

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Exact ``order``-th derivative (right-sided at interior knots), shape (N, 2)."""
        nu = check_derivative_order(order)
        u = parameter_array(t, self.domain)
        return bspline_derivative(self._control, self._knots, self._order, u, nu)

    def basis(self, t: ArrayLike) -> FloatArray:
        """All basis functions N_{i,k}(u) by the Cox-de Boor recursion, shape (N, n + 1)."""
        u = parameter_array(t, self.domain)
        knots, k, m = self._knots, self._order, len(self._control)
        j = _spans(knots, k, m, u)
        nb = len(knots) - 1
        basis = (np.arange(nb)[None, :] == j[:, None]).astype(float)  # N_{i,1}
        for r in range(2, k + 1):
            i = np.arange(nb - r + 1)
            d_left = knots[i + r - 1] - knots[i]
            d_right = knots[i + r] - knots[i + 1]
            a = np.divide(u[:, None] - knots[i], d_left, out=np.zeros((len(u), len(i))), where=d_left > 0)
            b = np.divide(knots[i + r] - u[:, None], d_right, out=np.zeros((len(u), len(i))), where=d_right > 0)
            basis = a * basis[:, :-1] + b * basis[:, 1:]
        return basis

    def __repr__(self) -> str:
        return f"BSpline(order={self._order}, control_points={len(self._control)}, knots={self._knots.tolist()})"


class NURBS(ParametricBase):
    """Non-uniform rational B-spline: ``weights`` (n + 1,) > 0 on a :class:`BSpline` layout."""

    def __init__(self, control_points: ArrayLike, weights: ArrayLike, order: int = 4, knots: ArrayLike | None = None):
        self._layout = BSpline(control_points, order, knots)
        w = check_weights(weights, len(self._layout.control_points))
        self._weights = frozen(w)
        self._homogeneous = frozen(np.column_stack([self._layout.control_points * w[:, None], w]))

    @property
    def control_points(self) -> FloatArray:
        return self._layout.control_points

    @property
    def weights(self) -> FloatArray:
        return self._weights

    @property
    def order(self) -> int:
        return self._layout.order

    @property
    def degree(self) -> int:
        return self._layout.degree

    @property
    def knots(self) -> FloatArray:
        return self._layout.knots

    @property
    def domain(self) -> tuple[float, float]:
        return self._layout.domain

    @property
    def breakpoints(self) -> FloatArray:
        return self._layout.breakpoints

    def _homogeneous_derivative(self, u: FloatArray, nu: int) -> FloatArray:
        return bspline_derivative(self._homogeneous, self.knots, self.order, u, nu)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Points x(u), shape (N, 2)."""
        h = de_boor(self._homogeneous, self.knots, self.order, parameter_array(t, self.domain))
        return h[:, :2] / h[:, 2:3]

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Exact ``order``-th derivative (right-sided at interior knots), shape (N, 2)."""
        nu = check_derivative_order(order)
        u = parameter_array(t, self.domain)
        return rational_derivatives(self._homogeneous_derivative, u, nu)

    def __repr__(self) -> str:
        return (
            f"NURBS(order={self.order}, control_points={len(self.control_points)}, "
            f"weights={self._weights.tolist()}, knots={self.knots.tolist()})"
        )
