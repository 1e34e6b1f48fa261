"""Independent checks for the wire-job tests (no planner.jobs.wire / planner.crossings code).

* :func:`equilibrium_residual` — a sampled shape is an elastica iff the bending moment is
  affine in position, EI κ(s) = m0 + n × (r(s) − r0) (moment balance of the part [0, s]
  under the constant internal force n): fit (m0, n) by linear least squares and return the
  largest misfit of κ·L (dimensionless);
* :func:`segments_cross` — proper crossings of two sets of segments by solving the 2×2
  systems p + t d = q + u e for (t, u) ∈ (0, 1)² (a formulation unlike the orientation test
  of planner.crossings);
* :func:`shooting_check` — the shooting reference of tests/rod_shooting.py between the same
  clamps, started from the GNB reactions, compared point by point.
"""

from __future__ import annotations

import numpy as np
import rod_shooting


def equilibrium_residual(s, x, y, curvature, length):
    """max |κL − (a1 + a2 η − a3 ξ)| over the samples, (ξ, η) = (r − r0) / L (world frame)."""
    xi, eta = (np.asarray(x) - x[0]) / length, (np.asarray(y) - y[0]) / length
    A = np.column_stack([np.ones_like(xi), eta, -xi])
    b = np.asarray(curvature) * length
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    return float(np.max(np.abs(A @ coef - b)))


def segments_cross(P, Q):
    """Boolean (len(P), len(Q)): segment P[i] = (p0, p1) crosses Q[j] at interior points of both."""
    p, d = P[:, None, 0], P[:, None, 1] - P[:, None, 0]
    q, e = Q[None, :, 0], Q[None, :, 1] - Q[None, :, 0]
    den = d[..., 0] * (-e[..., 1]) - d[..., 1] * (-e[..., 0])
    rhs = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rhs[..., 0] * (-e[..., 1]) - rhs[..., 1] * (-e[..., 0])) / den
        u = (d[..., 0] * rhs[..., 1] - d[..., 1] * rhs[..., 0]) / den
    eps = 1e-12
    return (np.abs(den) > 0) & (t > eps) & (t < 1 - eps) & (u > eps) & (u < 1 - eps)


def polyline(points):
    pts = np.asarray(points, float)
    return np.stack([pts[:-1], pts[1:]], axis=1)


def self_crosses(points):
    seg = polyline(points)
    hits = segments_cross(seg, seg)
    return bool(np.any(np.triu(hits, k=2)))


def shooting_check(w, EI, samples=401):
    """Shooting solution between the clamps of the GNB shape ``w`` (guess: its start reactions,
    branch: its unwrapped end heading); returns (max position gap in length units, the shooting
    solution)."""
    start = (w.x[0], w.y[0], w.heading[0])
    end = (w.x[-1], w.y[-1], w.heading[-1])
    guess = (w.nodes[0, 3], w.nodes[0, 4], w.nodes[0, 5])  # M(0) = EI κ(0), force n(0) on [0, s]
    ref = rod_shooting.solve_clamped(start, end, w.length, EI=EI, guess=guess, end_theta=w.heading[-1], samples=samples)
    x, y, _, _ = w.at(ref.s)
    return float(np.max(np.hypot(x - ref.x, y - ref.y))), ref
