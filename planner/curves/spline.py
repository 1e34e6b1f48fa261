"""Interpolating C2 cubic splines through points (seed 002, eq. 6.55-6.64, generalised).

The spline is a :class:`planner.curves.hermite.HermiteSpline` whose nodal derivatives
P'_i solve the C2 conditions. With knot spacings h_i = t_{i+1} - t_i, continuity of x''
at interior point i gives

    P'_{i-1}/h_{i-1} + 2 P'_i (1/h_{i-1} + 1/h_i) + P'_{i+1}/h_i
        = 3 [(P_i - P_{i-1})/h_{i-1}^2 + (P_{i+1} - P_i)/h_i^2],

which for unit spacing is the seed's P'_{i-1} + 4 P'_i + P'_{i+1} = 3 (P_{i+1} - P_{i-1}).
End conditions, chosen per end:

* natural (free, x'' = 0): 2 P'_0 + P'_1 = 3 (P_1 - P_0)/h_0 (seed eq. 6.62/6.63);
* clamped: P'_0 (or P'_n) given;
* periodic (closed contour): the equations wrap around through the closing segment.

Parametrisation ("parameters"): "chord" (t_i = cumulative chord length, the default),
"uniform" (t_i = i, the seed's form) or an explicit strictly increasing array (one value
per point; for a closed curve one more, for the closing point).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import solve_banded

from planner import validate
from planner.curves.hermite import HermiteSpline, check_knots_increasing
from planner.errors import InputError
from planner.types import FloatArray


def _parameters(pts: FloatArray, parameters: str | ArrayLike) -> FloatArray:
    count = len(pts)
    if isinstance(parameters, str):
        if parameters == "chord":
            return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        if parameters == "uniform":
            return np.arange(count, dtype=float)
        raise InputError(f"parameters must be 'chord', 'uniform' or an array, got {parameters!r}")
    return check_knots_increasing("parameters", parameters, count)


def _check_derivative(name: str, value: ArrayLike | None) -> FloatArray | None:
    if value is None:
        return None
    d = validate.array(name, value)
    if d.shape != (2,):
        raise InputError(f"{name} must be a (dx/dt, dy/dt) pair, got shape {d.shape}")
    return d


def _rhs(pts: FloatArray, h: FloatArray) -> FloatArray:
    """3 [(P_i - P_{i-1})/h_{i-1}^2 + (P_{i+1} - P_i)/h_i^2] for interior i (open curve)."""
    slope = np.diff(pts, axis=0) / (h**2)[:, None]
    return 3.0 * (slope[:-1] + slope[1:])


def _open_tangents(pts: FloatArray, t: FloatArray, d0: FloatArray | None, dn: FloatArray | None) -> FloatArray:
    m = len(pts)
    h = np.diff(t)
    inv = 1.0 / h
    ab = np.zeros((3, m))  # banded storage: super-, main, sub-diagonal
    rhs = np.zeros((m, 2))
    ab[1, 1:-1] = 2.0 * (inv[:-1] + inv[1:])
    ab[0, 2:] = inv[1:]
    ab[2, :-2] = inv[:-1]
    rhs[1:-1] = _rhs(pts, h)
    if d0 is None:
        ab[1, 0], ab[0, 1] = 2.0 * inv[0], inv[0]
        rhs[0] = 3.0 * (pts[1] - pts[0]) * inv[0] ** 2
    else:
        ab[1, 0], ab[0, 1] = 1.0, 0.0
        rhs[0] = d0
    if dn is None:
        ab[1, -1], ab[2, -2] = 2.0 * inv[-1], inv[-1]
        rhs[-1] = 3.0 * (pts[-1] - pts[-2]) * inv[-1] ** 2
    else:
        ab[1, -1], ab[2, -2] = 1.0, 0.0
        rhs[-1] = dn
    return solve_banded((1, 1), ab, rhs)


def _periodic_tangents(pts: FloatArray, t: FloatArray) -> FloatArray:
    """Nodal derivatives of the closed spline; ``pts`` includes the closing point (= pts[0])."""
    m = len(pts) - 1  # distinct points
    h = np.diff(t)  # m spacings, h[i] from point i to i+1 (cyclic)
    inv = 1.0 / h
    prev = np.roll(inv, 1)  # 1/h_{i-1}
    a = np.zeros((m, m))
    idx = np.arange(m)
    a[idx, idx] = 2.0 * (prev + inv)
    a[idx, (idx - 1) % m] += prev
    a[idx, (idx + 1) % m] += inv
    slope = np.diff(pts, axis=0) / (h**2)[:, None]
    rhs = 3.0 * (np.roll(slope, 1, axis=0) + slope)
    return np.asarray(np.linalg.solve(a, rhs), dtype=np.float64)  # float64 already: no copy; typed for mypy


def cubic_spline(
    points: ArrayLike,
    *,
    start_derivative: ArrayLike | None = None,
    end_derivative: ArrayLike | None = None,
    closed: bool = False,
    parameters: str | ArrayLike = "chord",
) -> HermiteSpline:
    """C2 interpolating cubic spline through ``points`` (m, 2).

    Each end is clamped to the given derivative vector dx/dt or, when ``None``, natural.
    ``closed=True`` makes the periodic spline through the points (give each point once;
    at least 3; end derivatives must then be ``None``).
    """
    raw = validate.points("points", points, min_points=3 if closed else 2, closed=closed)
    d0 = _check_derivative("start_derivative", start_derivative)
    dn = _check_derivative("end_derivative", end_derivative)
    if closed:
        if d0 is not None or dn is not None:
            raise InputError("a closed (periodic) spline takes no start_derivative/end_derivative")
        pts = np.vstack([raw, raw[:1]])
        t = _parameters(pts, parameters)
        der = _periodic_tangents(pts, t)
        return HermiteSpline(pts, np.vstack([der, der[:1]]), t)
    t = _parameters(raw, parameters)
    return HermiteSpline(raw, _open_tangents(raw, t, d0, dn), t)


def through(
    points: ArrayLike,
    *,
    start_heading: float | None = None,
    end_heading: float | None = None,
    closed: bool = False,
    parameters: str | ArrayLike = "chord",
) -> HermiteSpline:
    """Spline through ``points`` with optional end headings (radians, CCW), like ``cbs.solve``.

    A given heading clamps that end to the unit tangent scaled by chord/parameter length of
    the end segment (so |dx/dt| ~ 1 with chord-length parameters); a missing one is natural.
    """
    pts = validate.points("points", points, min_points=3 if closed else 2, closed=closed)
    if closed:
        if start_heading is not None or end_heading is not None:
            raise InputError("a closed spline takes no start_heading/end_heading")
        return cubic_spline(pts, closed=True, parameters=parameters)
    t = _parameters(pts, parameters)
    chords = np.hypot(*np.diff(pts, axis=0).T)

    def clamp(name: str, heading: float | None, chord: float, span: float) -> FloatArray | None:
        if heading is None:
            return None
        a = validate.number(name, heading, kind="angle")
        return (chord / span) * np.array([math.cos(a), math.sin(a)])

    d0 = clamp("start_heading", start_heading, chords[0], t[1] - t[0])
    dn = clamp("end_heading", end_heading, chords[-1], t[-1] - t[-2])
    return cubic_spline(pts, start_derivative=d0, end_derivative=dn, parameters=t)
