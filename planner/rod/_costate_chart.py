"""The planar Kirchhoff rod in base-costate coordinates (Bretl & McCarthy).

A wire of length ``L`` clamped at a base pose (the left gripper) is in static
equilibrium, whatever happens at its other end, exactly when it solves

    x' = cos θ,  y' = sin θ,  θ' = m / EI,  m' = n_x sin θ − n_y cos θ,   n constant,

where ``m`` is the bending moment and ``n`` the force the part beyond ``s`` exerts on the
part before ``s``. Every choice of the three *base costates* ``(m(0), n_x, n_y)`` gives an
equilibrium; the end pose (the right gripper) follows by integrating. Written in the
base frame (x along the base heading) and made dimensionless with the length,

    a = (m(0) L / EI,  n_x L² / EI,  n_y L² / EI)      (n in the base frame),

the shape relative to the base depends on ``a`` only (not on EI, the length scales it).
This is the chart in which Bretl & McCarthy ("Quasi-static manipulation of a Kirchhoff
elastic rod based on a geometric analysis of equilibrium configurations", IJRR 2014)
plan: the set of stable ``a`` is open and path-connected, and the equilibrium ``a`` is
stable iff ``det J(u) ≠ 0`` for all ``u ∈ (0, 1]``, with ``J = ∂(x, y, θ)(u) / ∂a`` (no
conjugate point). ``J`` comes from the variational equations integrated alongside.

The integrator is classic fixed-step RK4 on the dimensionless arc length ``u = s / L``,
compiled (numba), over many costates in one call (the planner integrates a whole path of
them at once). Its error is O(h⁴): with the default 256 steps it is below 1e-7·L for shapes
turning up to a few full turns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.geometry import Curve, Pose
from planner.types import FloatArray

DEFAULT_STEPS = 256
# Below this u = s/L the sign of det J is below the integration error (det J ~ u^9 near the base).
_SIGN_FROM_U = 0.05


@dataclass(frozen=True, eq=False)
class RodShapes:
    """Equilibria of ``K`` costates sampled at ``steps + 1`` values of ``u = s / L``.

    ``x, y, heading`` (world frame, length units, radians) and ``curvature`` (1/length)
    have shape (K, steps + 1). ``jac`` (K, steps + 1, 3, 3) is ``∂(x, y, θ)/∂a`` in the
    base frame and dimensionless; ``det_j`` its determinant.
    """

    base: Pose
    length: float
    costates: FloatArray
    u: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    curvature: FloatArray
    jac: FloatArray
    det_j: FloatArray

    def select(self, rows: ArrayLike) -> RodShapes:
        """The equilibria of the given rows (indices or a slice array) only."""
        idx = np.asarray(rows)
        return RodShapes(
            base=self.base,
            length=self.length,
            costates=self.costates[idx],
            u=self.u,
            x=self.x[idx],
            y=self.y[idx],
            heading=self.heading[idx],
            curvature=self.curvature[idx],
            jac=self.jac[idx],
            det_j=self.det_j[idx],
        )

    def curve(self, row: int = 0) -> Curve:
        """The equilibrium of ``row`` as a :class:`~planner.geometry.Curve` (arc length from the base)."""
        return Curve(
            s=self.u * self.length,
            x=self.x[row],
            y=self.y[row],
            heading=self.heading[row],
            curvature=self.curvature[row],
        )

    @property
    def end_poses(self) -> list[Pose]:
        """The pose of the free end (the right gripper's wire pose) of each equilibrium."""
        return [
            Pose(float(x), float(y), float(h)) for x, y, h in zip(self.x[:, -1], self.y[:, -1], self.heading[:, -1])
        ]

    @property
    def stability_margin(self) -> FloatArray:
        """Per costate: ``det J(1)`` divided by the product of the column norms of ``J(1)``
        (a number in [-1, 1], 0 where a conjugate point reaches the end) when ``det J > 0``
        on the whole wire; ``-1`` where ``det J ≤ 0`` somewhere inside (a conjugate point
        before the end). Positive = stable.

        Near the base ``det J > 0`` (it grows like u⁹, or u¹¹ without a base moment), but
        it is then far below the integration error, so the sign is read for ``u ≥ 0.05``
        only; a conjugate point closer to the base would need forces beyond
        ``(π/0.05)² EI/L² ≈ 4000 EI/L²``.
        """
        keep = self.u >= _SIGN_FROM_U
        inside = np.all(self.det_j[:, keep] > 0, axis=1)
        j1 = self.jac[:, -1]
        with np.errstate(invalid="ignore", divide="ignore"):
            hadamard = self.det_j[:, -1] / np.prod(np.linalg.norm(j1, axis=1), axis=1)
        return np.where(inside, np.nan_to_num(hadamard, nan=0.0), -1.0)

    @property
    def stable(self) -> NDArray[np.bool_]:
        """Per costate: no conjugate point on (0, 1] (det J keeps its sign)."""
        return self.stability_margin > 0


@numba.njit(cache=True)
def _derivative(z: FloatArray, a2: float, a3: float, out: FloatArray) -> None:
    """Derivative (into ``out``) of one costate's state z (4 or 16): x, y, θ, μ and, with 16
    entries, the 3 columns of (δx, δy, δθ, δμ)."""
    c, s = math.cos(z[2]), math.sin(z[2])
    out[0], out[1], out[2], out[3] = c, s, z[3], a2 * s - a3 * c
    k = a2 * c + a3 * s
    for j in range((len(z) - 4) // 4):
        dth = z[6 + 4 * j]
        out[4 + 4 * j] = -s * dth
        out[5 + 4 * j] = c * dth
        out[6 + 4 * j] = z[7 + 4 * j]
        out[7 + 4 * j] = k * dth + (s if j == 1 else 0.0) - (c if j == 2 else 0.0)


@numba.njit(cache=True)
def _rk4(z0: FloatArray, a2: FloatArray, a3: FloatArray, steps: int) -> FloatArray:
    """Classic RK4 over u in [0, 1] of each column of the states z0 (4 or 16, K) with its
    costates (a2, a3); the states at every step, (steps + 1, 4 or 16, K)."""
    n, kk = z0.shape
    h = 1.0 / steps
    half, sixth = 0.5 * h, h / 6.0
    hist = np.empty((steps + 1, n, kk))
    hist[0] = z0
    z, tmp = np.empty(n), np.empty(n)
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for q in range(kk):
        z[:] = z0[:, q]
        for i in range(steps):
            _derivative(z, a2[q], a3[q], k1)
            for r in range(n):
                tmp[r] = z[r] + half * k1[r]
            _derivative(tmp, a2[q], a3[q], k2)
            for r in range(n):
                tmp[r] = z[r] + half * k2[r]
            _derivative(tmp, a2[q], a3[q], k3)
            for r in range(n):
                tmp[r] = z[r] + h * k3[r]
            _derivative(tmp, a2[q], a3[q], k4)
            for r in range(n):
                z[r] = z[r] + sixth * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r])
            hist[i + 1, :, q] = z
    return hist


def history(costates: ArrayLike, steps: int, *, jacobian: bool = True) -> tuple[FloatArray, FloatArray]:
    """The costates (K, 3) and the RK4 states of their unit rods clamped at the origin heading +x,
    (K, steps + 1, 16) with the variational equations (else 4): per step x, y, θ, μ and the three
    columns of (δx, δy, δθ, δμ) (:func:`variations` gathers them into J)."""
    a = np.atleast_2d(np.asarray(costates, dtype=float))
    if a.ndim != 2 or a.shape[1] != 3 or not np.all(np.isfinite(a)):
        raise ValueError(f"costates must be finite (m0, nx, ny) triples, got shape {np.shape(costates)}")
    if steps < 8:
        raise ValueError(f"steps must be at least 8, got {steps}")
    z = np.zeros((16 if jacobian else 4, a.shape[0]))
    z[3] = a[:, 0]
    if jacobian:
        z[7] = 1.0  # δμ(0)/δa1
    hist = _rk4(z, np.ascontiguousarray(a[:, 1]), np.ascontiguousarray(a[:, 2]), steps)
    return a, np.moveaxis(hist, 2, 0)


def variations(hist: FloatArray) -> FloatArray:
    """J = ∂(x, y, θ)/∂a (..., 3, 3) from states with the variational equations (..., 16)."""
    return np.stack([hist[..., [4 + 4 * j, 5 + 4 * j, 6 + 4 * j]] for j in range(3)], axis=-1)


def integrate(
    base: Pose, costates: ArrayLike, length: float, steps: int = DEFAULT_STEPS, *, jacobian: bool = True
) -> RodShapes:
    """Integrate the equilibria of the dimensionless base costates ``costates`` (K, 3) or (3,).

    ``base`` is the clamp pose at ``s = 0`` (world frame), ``length`` the wire length.
    With ``jacobian=False`` the variational equations are skipped (``jac`` and ``det_j``
    are then NaN; the shapes are the same).
    """
    if not length > 0:
        raise ValueError(f"length must be positive, got {length!r}")
    a, hist = history(costates, steps, jacobian=jacobian)
    px, py, th, mu = hist[..., 0], hist[..., 1], hist[..., 2], hist[..., 3]
    if jacobian:
        jac = variations(hist)
        det_j = np.linalg.det(jac)
    else:
        jac = np.full(px.shape + (3, 3), np.nan)
        det_j = np.full(px.shape, np.nan)
    c0, s0 = np.cos(base.heading), np.sin(base.heading)
    return RodShapes(
        base=base,
        length=float(length),
        costates=a,
        u=np.linspace(0.0, 1.0, steps + 1),
        x=base.x + length * (c0 * px - s0 * py),
        y=base.y + length * (s0 * px + c0 * py),
        heading=base.heading + th,
        curvature=mu / length,
        jac=jac,
        det_j=det_j,
    )


def costates_from_shape(
    base: Pose, s: ArrayLike, x: ArrayLike, y: ArrayLike, curvature: ArrayLike, length: float
) -> FloatArray:
    """Dimensionless base costates of a sampled equilibrium shape, by linear least squares.

    Moment balance with constant force gives ``κ(s) L = a1 + a2 η(s) − a3 ξ(s)`` with
    ``(ξ, η)`` the position relative to the base in the base frame, divided by ``L``
    (from ``μ' = a2 sin θ − a3 cos θ`` and ``ξ' = cos θ``, ``η' = sin θ``).
    """
    c0, s0 = np.cos(base.heading), np.sin(base.heading)
    dx, dy = np.asarray(x) - base.x, np.asarray(y) - base.y
    xi = (c0 * dx + s0 * dy) / length
    eta = (-s0 * dx + c0 * dy) / length
    A = np.column_stack([np.ones_like(xi), eta, -xi])
    sol, *_ = np.linalg.lstsq(A, np.asarray(curvature) * length, rcond=None)
    return sol
