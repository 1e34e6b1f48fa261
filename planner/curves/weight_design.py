"""Weight design of rational cubic Bézier curves (seed ``003``, Hagen & Bonneau 1991).

For a rational cubic with control points b_0..b_3 and weights (1, w_1, w_2, 1) (the
standard form, seed eq. 2.3-2.4), parameter t in [0, 1], this module evaluates and
minimises over w_1, w_2 > 0:

* ``"energy"``: the true bending energy ∫ κ² ‖x'‖ dt (seed eq. 3.1, = ∫ κ² ds);
* ``"stiffness"``: the stiffness-degree functional TS = ∫ (α‖x''‖² + β‖x'''‖²) dt (3.4);
* ``"trapezoid_stiffness"``: the seed's two-point trapezoid TS (4.2), what its examples
  tabulate (seed Example 3 is reproduced exactly by the polygon (0,0), (1,1), (2,1), (3,0));
* ``"trapezoid_energy"``: the two-point trapezoid TE (4.1). TE is homogeneous of degree
  -1 in (w_1, w_2) (κ(0) ∝ w_2/w_1², ‖x'(0)‖ ∝ w_1), so w·∇TE = -TE < 0: it has no
  stationary point with positive weights. Its stationarity system, cleared of
  denominators, is linear in (w_1⁵, w_2⁵) with a non-zero determinant, so its only root
  is the trivial w_1 = w_2 = 0, the straight line b_0 b_3 (the seed's observation); TE
  itself decreases towards 0 as w_1 = w_2 → ∞. :func:`optimise_weights` refuses it.

Integrals use exact derivatives (:class:`planner.curves.rational.RationalBezier`) and a
fixed composite Gauss-Legendre rule (64 panels x 16 nodes; relative error below 1e-12
for weights and weight ratios within about [1e-2, 1e2], degrading beyond as the curve's
speed concentrates near a control point), which is smooth in the weights so that the optimiser and
finite-difference derivatives see no quadrature noise. The minimisation runs in
log-weights (so weights stay positive) with BFGS, then Newton steps on a
central-difference Hessian until the gradient vanishes to ~1e-10 relative.

:func:`fit_rational` fits a fair path (e.g. a CBS result) span by span with cubic Bézier
pieces through its real points with its tangents (a G1 NURBS; with ``tolerance`` spans are
split until the polynomial fit is within it of the path), then optimises each
span's weights, reporting the bending energy and the deviation from the path before
(polynomial, w = 1) and after.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize
from scipy.spatial import cKDTree

from planner import validate
from planner.curves._base import rational_derivatives
from planner.curves.bspline import NURBS
from planner.curves.rational import RationalBezier
from planner.errors import ConvergenceError
from planner.geometry import Curve
from planner.types import FloatArray

CRITERIA = ("energy", "stiffness", "trapezoid_stiffness", "trapezoid_energy")

_GX, _GW = np.polynomial.legendre.leggauss(16)
_PANELS = 64
_EDGES = np.linspace(0.0, 1.0, _PANELS + 1)
_NODES = (_EDGES[:-1, None] + (0.5 * (_GX + 1.0))[None, :] / _PANELS).ravel()
_WEIGHTS = np.tile(_GW / (2.0 * _PANELS), _PANELS)
_LOG_BOUND = math.log(1e6)


def _bernstein_derivatives(t: FloatArray) -> list[FloatArray]:
    """Derivatives 0..3 of the cubic Bernstein basis at t, each (len(t), 4)."""
    u = 1.0 - t
    return [
        np.column_stack([u**3, 3 * t * u**2, 3 * t**2 * u, t**3]),
        np.column_stack([-3 * u**2, 3 * u * (u - 2 * t), 3 * t * (2 * u - t), 3 * t**2]),
        np.column_stack([6 * u, 6 * (3 * t - 2), 6 * (1 - 3 * t), 6 * t]),
        np.tile([-6.0, 18.0, -18.0, 6.0], (len(t), 1)),
    ]


_BASIS = _bernstein_derivatives(_NODES)


def _node_derivatives(control_points: ArrayLike, w1: float, w2: float, orders: Sequence[int]) -> list[FloatArray]:
    """Exact derivatives of the rational cubic (1, w1, w2, 1) at the quadrature nodes.

    The homogeneous curve's derivatives come from the precomputed Bernstein derivatives;
    :func:`planner.curves._base.rational_derivatives` projects them (Leibniz rule).
    """
    curve = rational_cubic(control_points, w1, w2)
    homogeneous = np.column_stack([curve.control_points * curve.weights[:, None], curve.weights])
    return [rational_derivatives(lambda _t, j: _BASIS[j] @ homogeneous, _NODES, k) for k in orders]


def rational_cubic(control_points: ArrayLike, w1: float, w2: float) -> RationalBezier:
    """The rational cubic in standard form with weights (1, w1, w2, 1)."""
    pts = validate.array("control_points", control_points)
    if pts.shape != (4, 2):
        raise ValueError(f"a rational cubic needs (4, 2) control points, got shape {pts.shape}")
    return RationalBezier(pts, np.array([1.0, w1, w2, 1.0]))


def _check_blend(alpha: float, beta: float) -> None:
    for name, v in (("alpha", alpha), ("beta", beta)):
        if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    if alpha == 0 and beta == 0:
        raise ValueError("alpha and beta must not both be 0")


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def bending_energy(control_points: ArrayLike, w1: float, w2: float) -> float:
    """∫₀¹ κ² ‖x'‖ dt (= ∫ κ² ds, 1/length) of the rational cubic (1, w1, w2, 1)."""
    d1, d2 = _node_derivatives(control_points, w1, w2, (1, 2))
    sq = np.einsum("ij,ij->i", d1, d1)
    return float(_WEIGHTS @ (_cross(d1, d2) ** 2 / (sq * sq * np.sqrt(sq))))


def stiffness(control_points: ArrayLike, w1: float, w2: float, alpha: float = 1.0, beta: float = 0.0) -> float:
    """TS = ∫₀¹ (α‖x''‖² + β‖x'''‖²) dt of the rational cubic (1, w1, w2, 1) (seed eq. 3.4)."""
    _check_blend(alpha, beta)
    d2, d3 = _node_derivatives(control_points, w1, w2, (2, 3))
    return float(_WEIGHTS @ (alpha * np.einsum("ij,ij->i", d2, d2) + beta * np.einsum("ij,ij->i", d3, d3)))


def trapezoid_stiffness(
    control_points: ArrayLike, w1: float, w2: float, alpha: float = 1.0, beta: float = 0.0
) -> float:
    """The seed's two-point trapezoid TS (eq. 4.2 with b - a = 1):
    ½ {α(‖x''(0)‖² + ‖x''(1)‖²) + β(‖x'''(0)‖² + ‖x'''(1)‖²)}."""
    _check_blend(alpha, beta)
    c = rational_cubic(control_points, w1, w2)
    ends = np.array([0.0, 1.0])
    d2, d3 = c.derivative(ends, 2), c.derivative(ends, 3)
    return 0.5 * float(alpha * np.sum(d2**2) + beta * np.sum(d3**2))


def trapezoid_energy(control_points: ArrayLike, w1: float, w2: float) -> float:
    """The seed's two-point trapezoid TE (eq. 4.1, b - a = 1): ½ (κ²(0)‖x'(0)‖ + κ²(1)‖x'(1)‖)."""
    c = rational_cubic(control_points, w1, w2)
    ends = np.array([0.0, 1.0])
    d1, d2 = c.derivative(ends, 1), c.derivative(ends, 2)
    sq = np.einsum("ij,ij->i", d1, d1)
    return 0.5 * float(np.sum(_cross(d1, d2) ** 2 / (sq * sq * np.sqrt(sq))))


def objective(
    control_points: ArrayLike, w1: float, w2: float, criterion: str = "energy", alpha: float = 1.0, beta: float = 0.0
) -> float:
    """The value of ``criterion`` (one of :data:`CRITERIA`) at weights (w1, w2)."""
    if criterion == "energy":
        return bending_energy(control_points, w1, w2)
    if criterion == "stiffness":
        return stiffness(control_points, w1, w2, alpha, beta)
    if criterion == "trapezoid_stiffness":
        return trapezoid_stiffness(control_points, w1, w2, alpha, beta)
    if criterion == "trapezoid_energy":
        return trapezoid_energy(control_points, w1, w2)
    raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")


@dataclass(frozen=True)
class WeightDesign:
    """Result of :func:`optimise_weights`.

    ``weights`` (1, w1, w2, 1); ``value`` the criterion there and ``polynomial_value`` at
    w1 = w2 = 1; ``gradient`` and ``hessian`` of the criterion with respect to (w1, w2)
    at the optimum (central differences); ``iterations`` optimiser iterations;
    ``curve`` the optimal :class:`RationalBezier`.
    """

    criterion: str
    alpha: float
    beta: float
    control_points: FloatArray
    weights: FloatArray
    value: float
    polynomial_value: float
    gradient: FloatArray
    hessian: FloatArray
    iterations: int
    curve: RationalBezier


def _log_derivatives(f: Callable[[FloatArray], float], u: FloatArray, h: float = 1e-4) -> tuple[FloatArray, FloatArray]:
    """Central-difference gradient and Hessian of f at u (2-D)."""
    e = np.eye(2) * h
    g = np.array([(f(u + e[i]) - f(u - e[i])) / (2 * h) for i in range(2)])
    hess = np.empty((2, 2))
    f0 = f(u)
    for i in range(2):
        hess[i, i] = (f(u + e[i]) - 2 * f0 + f(u - e[i])) / h**2
    hess[0, 1] = hess[1, 0] = (f(u + e[0] + e[1]) - f(u + e[0] - e[1]) - f(u - e[0] + e[1]) + f(u - e[0] - e[1])) / (
        4 * h**2
    )
    return g, hess


def optimise_weights(
    control_points: ArrayLike,
    criterion: str = "energy",
    alpha: float = 1.0,
    beta: float = 0.0,
    *,
    initial: tuple[float, float] = (1.0, 1.0),
) -> WeightDesign:
    """Weights w1, w2 > 0 minimising ``criterion`` for the given control polygon (4, 2).

    ``alpha``, ``beta`` weight the stiffness criteria (the seed normalises α + β = 1).
    Raises :class:`ConvergenceError` if the minimum is not interior (weights running
    beyond [1e-6, 1e6]), which is always the case for ``"trapezoid_energy"`` (see the
    module docstring) and for degenerate polygons (e.g. all control points collinear).
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    pts = rational_cubic(control_points, 1.0, 1.0).control_points
    if criterion in ("stiffness", "trapezoid_stiffness"):
        _check_blend(alpha, beta)
    w0 = validate.array("initial", initial)
    if w0.shape != (2,) or np.any(w0 <= 0):
        raise ValueError(f"initial must be two positive weights, got {initial!r}")

    def f(u: FloatArray) -> float:
        return objective(pts, math.exp(u[0]), math.exp(u[1]), criterion, alpha, beta)

    scale = f(np.zeros(2))
    if not scale > 0:
        raise ConvergenceError(
            f"the {criterion} criterion vanishes for w = 1 (straight control polygon?); there is nothing to optimise",
            iterations=0,
            residual=0.0,
        )
    res = minimize(lambda u: f(u) / scale, np.log(w0), method="BFGS", options={"gtol": 1e-9})
    u = res.x
    iterations = int(res.nit)
    for _ in range(8):
        if np.max(np.abs(u)) > _LOG_BOUND:
            break
        g, hess = _log_derivatives(f, u)
        if not np.all(np.linalg.eigvalsh(hess) > 0):
            break
        step = -np.linalg.solve(hess, g)
        u = u + step
        iterations += 1
        if np.max(np.abs(step)) < 1e-12:
            break
    w = np.exp(u)
    if np.max(np.abs(u)) > _LOG_BOUND or not np.all(np.isfinite(w)):
        raise ConvergenceError(
            f"no interior minimum of the {criterion} criterion: the weights run to {np.array2string(w, precision=3)}",
            iterations=iterations,
            residual=float(f(u)),
        )

    def fw(v: FloatArray) -> float:
        return objective(pts, v[0], v[1], criterion, alpha, beta)

    gw, hw = _log_derivatives(fw, w, h=1e-4 * float(np.min(w)))
    if not np.all(np.linalg.eigvalsh(hw) > 0):
        raise ConvergenceError(
            f"the {criterion} criterion has no strict minimum near w = "
            f"{np.array2string(w, precision=6)} (Hessian not positive definite)",
            iterations=iterations,
            residual=float(np.max(np.abs(gw))),
        )
    weights = np.array([1.0, w[0], w[1], 1.0])
    return WeightDesign(
        criterion=criterion,
        alpha=float(alpha),
        beta=float(beta),
        control_points=pts,
        weights=weights,
        value=fw(w),
        polynomial_value=fw(np.ones(2)),
        gradient=gw,
        hessian=hw,
        iterations=iterations,
        curve=RationalBezier(pts, weights),
    )


# ---------------------------------------------------------------------------------------
# Fitting a fair path by a piecewise rational cubic (NURBS)
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RationalFit:
    """A G1 piecewise rational cubic (NURBS) fitted to a path, before and after weight design.

    ``polynomial`` the least-squares cubic Bézier fit (all weights 1), ``nurbs`` the same
    control points with optimised weights, ``spans`` one :class:`WeightDesign` per span,
    ``breaks`` the path's sample indices where the spans meet;
    ``energy_path`` ∫κ²ds of the path fitted, ``energy_before`` / ``energy_after`` those of
    ``polynomial`` / ``nurbs``; ``deviation_before`` / ``deviation_after`` the largest
    distance from the path's samples to the fitted curve (length unit).
    """

    polynomial: NURBS
    nurbs: NURBS
    spans: tuple[WeightDesign, ...]
    breaks: tuple[int, ...]
    energy_path: float
    energy_before: float
    energy_after: float
    deviation_before: float
    deviation_after: float

    def summary(self) -> dict[str, float | int]:
        return {
            "spans": len(self.spans),
            "energy_path": self.energy_path,
            "energy_before": self.energy_before,
            "energy_after": self.energy_after,
            "deviation_before": self.deviation_before,
            "deviation_after": self.deviation_after,
        }


def _fit_span(pts: FloatArray, s: FloatArray, h0: float, h1: float) -> FloatArray:
    """Least-squares cubic Bézier through pts[0], pts[-1] with end directions h0, h1.

    b1 = p0 + d1 T0, b2 = p3 - d2 T1; (d1, d2) minimise Σ ‖B(t_j) - p_j‖² with t_j the
    normalised arc length, followed by three rounds of foot-point parameter correction.
    """
    p0, p3 = pts[0], pts[-1]
    t0 = np.array([math.cos(h0), math.sin(h0)])
    t1 = np.array([math.cos(h1), math.sin(h1)])
    t = (s - s[0]) / (s[-1] - s[0])
    chord = float(np.hypot(*(p3 - p0)))
    for _ in range(4):
        b0, b1, b2, b3 = (1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3
        base = np.outer(b0 + b1, p0) + np.outer(b2 + b3, p3)
        design = np.column_stack([np.outer(b1, t0).ravel(), np.outer(-b2, t1).ravel()])
        (d1, d2), *_ = np.linalg.lstsq(design, (pts - base).ravel(), rcond=None)
        d1, d2 = max(d1, 1e-3 * chord), max(d2, 1e-3 * chord)
        ctrl = np.array([p0, p0 + d1 * t0, p3 - d2 * t1, p3])
        bez = RationalBezier(ctrl, np.ones(4))
        r = bez.evaluate(t) - pts
        d1v, d2v = bez.derivative(t, 1), bez.derivative(t, 2)
        num = np.einsum("ij,ij->i", r, d1v)
        den = np.einsum("ij,ij->i", d1v, d1v) + np.einsum("ij,ij->i", r, d2v)
        t = np.clip(t - num / np.where(den > 0, den, 1.0), 0.0, 1.0)
        t[0], t[-1] = 0.0, 1.0
    return ctrl


def _span_deviation(pts: FloatArray, ctrl: FloatArray) -> float:
    """Largest distance from ``pts`` to the polynomial cubic Bézier ``ctrl``."""
    dense = RationalBezier(ctrl, np.ones(4)).evaluate(np.linspace(0.0, 1.0, 2001))
    return float(np.max(cKDTree(dense).query(pts)[0]))


def _fit_spans(path: Curve, idx: FloatArray, tolerance: float | None) -> tuple[list[int], list[FloatArray]]:
    """Fit every span between consecutive ``idx``; with ``tolerance``, split a span at its
    middle sample (by arc length) until its polynomial fit deviates by at most ``tolerance``."""
    pts, s, heading = path.points, path.s, path.heading
    todo = [(int(i), int(j)) for i, j in zip(idx[:-1], idx[1:])][::-1]
    breaks = [int(idx[0])]
    ctrls: list[FloatArray] = []
    while todo:
        i, j = todo.pop()
        ctrl = _fit_span(pts[i : j + 1], s[i : j + 1], heading[i], heading[j])
        if tolerance is not None:
            dev = _span_deviation(pts[i : j + 1], ctrl)
            if dev > tolerance:
                if j - i < 6:
                    raise ConvergenceError(
                        f"cannot fit the path within tolerance {tolerance:g}: samples {i}..{j} still deviate "
                        f"by {dev:.3g}; sample the path more densely",
                        iterations=len(ctrls),
                        residual=dev,
                    )
                m = int(np.clip(np.searchsorted(s, 0.5 * (s[i] + s[j])), i + 3, j - 3))
                todo += [(m, j), (i, m)]
                continue
        breaks.append(j)
        ctrls.append(ctrl)
    return breaks, ctrls


def _assemble(ctrls: Sequence[FloatArray], weights: Sequence[FloatArray], lengths: FloatArray) -> NURBS:
    pts = [ctrls[0][0]]
    w = [1.0]
    for c, wt in zip(ctrls, weights):
        pts += [c[1], c[2], c[3]]
        w += [wt[1], wt[2], 1.0]
    u = np.concatenate([[0.0], np.cumsum(lengths)])
    knots = np.concatenate([[u[0]] * 4] + [[k] * 3 for k in u[1:-1]] + [[u[-1]] * 4])
    return NURBS(np.array(pts), np.array(w), order=4, knots=knots)


def _deviation(path: Curve, curve: NURBS) -> float:
    lo, hi = curve.domain
    dense = curve.evaluate(np.linspace(lo, hi, 20001))
    dist, _ = cKDTree(dense).query(path.points)
    return float(np.max(dist))


def fit_rational(
    path: Curve,
    breaks: ArrayLike | None = None,
    criterion: str = "energy",
    alpha: float = 1.0,
    beta: float = 0.0,
    *,
    tolerance: float | None = None,
) -> RationalFit:
    """Fit ``path`` by a G1 piecewise rational cubic and optimise every span's weights.

    ``breaks``: sample indices where spans meet (both ends included); default the path's
    ``real_indices`` when it has them (a CBS result), else the two end samples. Each span
    interpolates the path's positions and headings at its ends. ``tolerance`` (length
    unit): split spans at their middle sample until each polynomial fit is within it of the
    path's samples (:class:`ConvergenceError` if a span of fewer than 7 samples still is
    not). The weight design minimises ``criterion`` per span and may move the curve away
    from the path: ``deviation_after`` reports by how much. Energies are computed by
    :func:`planner.curves.fairness.bending_energy`.
    """
    from planner.curves import fairness

    if breaks is None:
        breaks = getattr(path, "real_indices", None)
        if breaks is None or len(breaks) < 2:
            breaks = [0, len(path.s) - 1]
    idx = np.asarray(breaks, dtype=int)
    if idx.ndim != 1 or len(idx) < 2 or idx[0] != 0 or idx[-1] != len(path.s) - 1 or np.any(np.diff(idx) < 3):
        raise ValueError(
            "breaks must be increasing sample indices from 0 to the last sample, "
            f"at least 3 samples apart; got {np.asarray(breaks).tolist()}"
        )
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a finite positive length, got {tolerance!r}")
    spans, ctrls = _fit_spans(path, idx, tolerance)
    designs = tuple(optimise_weights(c, criterion, alpha, beta) for c in ctrls)
    lengths = np.diff(path.s[spans])
    polynomial = _assemble(ctrls, [np.ones(4)] * len(ctrls), lengths)
    nurbs = _assemble(ctrls, [d.weights for d in designs], lengths)
    return RationalFit(
        polynomial=polynomial,
        nurbs=nurbs,
        spans=designs,
        breaks=tuple(spans),
        energy_path=fairness.bending_energy(path),
        energy_before=fairness.bending_energy(polynomial),
        energy_after=fairness.bending_energy(nurbs),
        deviation_before=_deviation(path, polynomial),
        deviation_after=_deviation(path, nurbs),
    )
