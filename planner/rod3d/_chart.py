"""The 3D Kirchhoff rod in base-costate coordinates (Bretl & McCarthy): the lift of
:mod:`planner.rod`'s planar chart to space.

A rod clamped at a base pose is in equilibrium, whatever holds its other end, exactly when
it solves the Kirchhoff equations from the base with some internal moment and force there:
the six *base costates*, written in the base frame and made dimensionless with the length,

    a = (m(0) L / EI_z,  n(0) L² / EI_z)      (m, n in the base gripper's frame),

m and n the moment and force the wire beyond s = 0 exerts on it (so the base gripper holds
−n(0), −m(0)). The planar chart's (m, n_x, n_y) is a = (0, 0, m, n_x, n_y, 0). Integrating
from the base gives the shape and the end pose; the variational equations integrated along
(:mod:`planner.rod3d._flow`) give the Jacobian of the pose at every s,

    J(s) = ∂(r(s)/L, θ(s)) / ∂a      (6 × 6, base frame; θ the rotation vector of the
                                     perturbation of R(s), world axes turned into the base frame),

and Bretl & McCarthy's stability test: a clamped–clamped equilibrium is stable iff
det J(s) ≠ 0 on (0, L] (no conjugate point). Near the base det J has one sign whatever the
costates (negative in this ordering; it grows like a power of s) but is far below the
integration error there, so the sign is read from s ≥ 0.05 L as in the planar chart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner import validate
from planner.errors import InputError
from planner.rod3d._flow import NODE, RK6, STATE, integrate
from planner.rod3d._model import rod_of
from planner.rod3d._pose3 import Pose3, require_pose3
from planner.rod3d._rotation import matrices
from planner.rod3d._sampling import curvatures
from planner.types import FloatArray

#: Default integration steps of a chart shape (sixth-order Runge–Kutta).
DEFAULT_CHART_STEPS = 128
#: Below this s/L the sign of det J is below the integration error.
_SIGN_FROM = 0.05


@dataclass(frozen=True, eq=False)
class Rod3DChart:
    """The equilibrium of base costates ``costates`` (6,) from the base pose ``start``,
    sampled at ``steps`` + 1 equally spaced points: ``s``, ``positions`` (N, 3),
    ``rotations`` (N, 3, 3), ``internal_force`` and ``internal_moment`` (N, 3, world),
    ``curvature`` (N, 3, body), ``jacobian`` (N, 6, 6) = J(s) and ``det_j`` its determinant.
    ``states``: the nondimensional samples (a warm start for :func:`planner.rod3d.solve`)."""

    start: Pose3
    length: float
    costates: FloatArray
    s: FloatArray
    positions: FloatArray
    rotations: FloatArray
    internal_force: FloatArray
    internal_moment: FloatArray
    curvature: FloatArray
    elastic_energy: float
    jacobian: FloatArray
    det_j: FloatArray
    states: FloatArray

    @property
    def end(self) -> Pose3:
        """The pose at s = L: where the end gripper must be to hold this equilibrium."""
        return Pose3(self.positions[-1], self.rotations[-1])

    @property
    def stability_margin(self) -> float:
        """−det J(L) over the product of J(L)'s row norms (in [−1, 1]; 0 where a conjugate
        point reaches the end) when det J < 0 on [0.05 L, L] (its sign near the base); −1
        when it is ≥ 0 there somewhere (a conjugate point inside). Positive: stable."""
        keep = self.s >= _SIGN_FROM * self.length
        if not np.all(self.det_j[keep] < 0.0):
            return -1.0
        rows = np.prod(np.linalg.norm(self.jacobian[-1], axis=1))
        return float(-self.det_j[-1] / rows) if rows > 0.0 else 0.0

    @property
    def stable(self) -> bool:
        """No conjugate point on (0, L] (det J keeps its sign)."""
        return self.stability_margin > 0.0

    @property
    def conjugate_points(self) -> NDArray[np.float64]:
        """Arc lengths (from 0.05 L) where det J changes sign, linearly interpolated."""
        keep = np.flatnonzero(self.s >= _SIGN_FROM * self.length)
        d, s = self.det_j[keep], self.s[keep]
        change = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))
        return s[change] - d[change] * (s[change + 1] - s[change]) / (d[change + 1] - d[change])


def from_costates(
    start: Pose3,
    a: ArrayLike,
    length: float,
    *,
    EI_y: float,
    EI_z: float,
    GJ: float,
    gravity: ArrayLike | None = None,
    natural_curvature: ArrayLike | None = None,
    steps: int = DEFAULT_CHART_STEPS,
) -> Rod3DChart:
    """The equilibrium of the dimensionless base costates ``a`` = (m(0) L/EI_z, n(0) L²/EI_z)
    (base frame) from the base pose ``start``, with its Jacobian J(s) (see the module).
    Stiffnesses, ``gravity`` (dead load per length, world) and ``natural_curvature`` as in
    :func:`planner.rod3d.solve`."""
    start = require_pose3("start", start)
    costates = validate.array("a", a, shape=(6,))
    rod = rod_of(length, EI_y, EI_z, GJ, gravity, natural_curvature)
    steps = validate.integer("steps", steps, low=8, high=1 << 16)
    L = rod.length
    prob = rod.problem(start, start, 1, steps)
    Ra = start.rotation
    cols = 6
    y = np.zeros(STATE + 9 * cols)
    y[3:7] = start.quaternion
    y[7:10] = Ra @ costates[:3]
    V = np.zeros((9, cols))
    V[6:9, :3] = Ra  # δm(0)/δa_m
    Vn = np.zeros((3, cols))
    Vn[:, 3:] = Ra  # δn(0)/δa_n
    y[STATE:] = V.ravel()
    samples = np.empty((steps + 1, NODE))
    columns = np.empty((steps + 1, 9 * cols))
    a_, b_, c_ = RK6
    integrate(y, Ra @ costates[3:], cols, Vn, 1.0, steps, prob.f, prob.kinv, prob.u0, a_, b_, c_, samples, 0, columns)
    Vs = columns.reshape(steps + 1, 9, cols)
    jac = np.concatenate([Ra.T @ Vs[:, 0:3], Ra.T @ Vs[:, 3:6]], axis=1)
    R = matrices(np.ascontiguousarray(samples[:, 3:7]))
    EI = rod.EI_ref
    if not np.all(np.isfinite(samples)):
        raise InputError(f"the costates {costates} give a shape that is not finite (too large?)")
    return Rod3DChart(
        start=start,
        length=L,
        costates=costates,
        s=np.linspace(0.0, L, steps + 1),
        positions=start.position + L * samples[:, 0:3],
        rotations=R,
        internal_force=samples[:, 7:10] * (EI / L**2),
        internal_moment=samples[:, 10:13] * (EI / L),
        curvature=curvatures(R, samples[:, 10:13], prob.kinv, prob.u0) / L,
        elastic_energy=float(y[10]) * EI / L,
        jacobian=jac,
        det_j=np.linalg.det(jac),
        states=samples,
    )
