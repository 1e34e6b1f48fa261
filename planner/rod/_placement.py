"""One chart equilibrium placed in the world, with the exact derivatives of its samples.

The chart (:mod:`planner.rod._costate_chart`) gives the shape of a rod clamped at the
origin, heading +x, of length 1: ``ξ(u; a)`` with its heading ``θ(u; a)`` and the
variational solution ``J = ∂(ξ, η, θ)/∂a``. Placed at a start pose ``(x0, y0, θ0)``
with length ``L``,

    P(u) = (x0, y0) + L R(θ0) ξ(u; a),        heading(u) = θ0 + θ(u; a),

and the derivatives with respect to the parameters ``p = (x0, y0, θ0, a1, a2, a3[, L])``
are exact (at fixed ``u``): ``∂P/∂(x0, y0) = I``, ``∂P/∂θ0 = L R'(θ0) ξ``,
``∂P/∂a = L R(θ0) J_ξη``, ``∂P/∂L = R(θ0) ξ``; ``∂heading/∂θ0 = 1``, ``∂heading/∂a = J_θ``.
Fitting problems (the wire job's target shape, the hot blade's stations) build their
residuals and Jacobians on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from planner.rod._costate_chart import DEFAULT_STEPS, history, variations
from planner.types import FloatArray


@dataclass(frozen=True, eq=False)
class PlacedShape:
    """Samples of one placed equilibrium and their derivatives.

    ``u`` (M,): the dimensionless arc lengths ``s / L`` of the samples; ``points`` (M, 2)
    and ``heading`` (M,) in the world frame (length units, radians); ``curvature`` (M,)
    (1/length); ``jacobian`` (M, 3, P): ``∂(x, y, heading)/∂p`` with ``p`` as given to
    :func:`place` (P = 6, or 7 with the length).
    """

    u: FloatArray
    points: FloatArray
    heading: FloatArray
    curvature: FloatArray
    jacobian: FloatArray


def place(
    params: ArrayLike, length: float | None = None, *, steps: int = DEFAULT_STEPS, rows: ArrayLike | None = None
) -> PlacedShape:
    """The equilibrium of ``params = (x0, y0, θ0, a1, a2, a3)`` with the given ``length``, or
    of ``(x0, y0, θ0, a1, a2, a3, L)`` when ``length`` is None, integrated with ``steps`` RK4
    steps and sampled at the step indices ``rows`` (default: all ``steps + 1``).
    """
    p = np.asarray(params, dtype=float)
    x0, y0, th0 = p[:3]
    L = float(p[6]) if length is None else length
    _, hist = history(p[3:6], steps)  # the unit rod at the origin, heading +x
    state = hist[0] if rows is None else hist[0][np.asarray(rows)]
    xi = state[:, :2]  # (M, 2), dimensionless, base frame
    jac = variations(state)  # (M, 3, 3) ∂(ξ, η, θ)/∂a
    R = np.array([[math.cos(th0), -math.sin(th0)], [math.sin(th0), math.cos(th0)]])
    dR = np.array([[-R[1, 0], -R[0, 0]], [R[0, 0], -R[1, 0]]])  # ∂R/∂θ
    m = len(xi)
    out = np.zeros((m, 3, 6 if length is not None else 7))
    out[:, 0, 0] = 1.0
    out[:, 1, 1] = 1.0
    out[:, :2, 2] = L * xi @ dR.T
    out[:, :2, 3:6] = L * np.einsum("ij,mjk->mik", R, jac[:, :2, :])
    out[:, 2, 2] = 1.0
    out[:, 2, 3:6] = jac[:, 2, :]
    if length is None:
        out[:, :2, 6] = xi @ R.T
    u = np.linspace(0.0, 1.0, steps + 1)
    return PlacedShape(
        u=u if rows is None else u[np.asarray(rows)],
        points=np.array([x0, y0]) + L * xi @ R.T,
        heading=th0 + state[:, 2],
        curvature=state[:, 3] / L,
        jacobian=out,
    )
