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

and Bretl & McCarthy's stability test: a clamped–clamped equilibrium is stable iff J(s) is
nonsingular on (0, L] (no conjugate point).

*Conjugate points* (:func:`conjugate_points`). A straight rod's J has an identically zero
row and column (its end cannot move along it, the axial force moves nothing), so J is read
*reduced*: Ĵ(s) = Uᵀ J(s) V with U, V the orthonormal complements of J(s₀)'s singular
directions below RANK_TOL (s₀ = 0.05 L: near the base det J has one sign whatever the
costates — it grows like a power of s — but is far below the integration error there, as in
the planar chart); for any bent rod Ĵ = J. A simple conjugate point is a sign change of
det Ĵ on the samples, located by Brent's method on det Ĵ(s) (J(s) re-integrated from the
sample before). One of even multiplicity — two directions conjugate at once, as a round
rod's two transverse directions by its symmetry (the twisted straight rod, Greenhill) —
touches zero without a sign change, and so do two simple ones within a step; so every local
minimum of |det Ĵ| on the samples (the end sample included) without a sign change beside it
is refined: the smallest singular value of Ĵ(s), relative to the largest, is minimised over
the two steps around it (golden section). Below RANK_TOL it is a conjugate point, counted as
often as Ĵ has singular values below 10 · RANK_TOL there (its multiplicity), or, if that is
once, with its partner: the sign change of det Ĵ on one side of it. Stable iff there is none
on [s₀, L].
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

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
#: Singular values of J below this, relative to its largest, are zero: the straight rod's
#: axial direction at s₀, and a conjugate point after refinement (the integration's error is
#: about 1e-10 there; a local minimum of |det J| that is no conjugate point stays above 1e-4
#: on the tested shapes).
RANK_TOL = 1e-7
#: The golden-section refinement stops when the bracket is this narrow (in s/L).
_REFINE_TOL = 1e-11
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


@dataclass(frozen=True, eq=False)
class Rod3DChart:
    """The equilibrium of base costates ``costates`` (6,) from the base pose ``start``,
    sampled at ``steps`` + 1 equally spaced points: ``s``, ``positions`` (N, 3),
    ``rotations`` (N, 3, 3), ``internal_force`` and ``internal_moment`` (N, 3, world),
    ``curvature`` (N, 3, body), ``jacobian`` (N, 6, 6) = J(s) and ``det_j`` its determinant,
    ``reduced_det`` det Ĵ(s) (see the module; det J unless the rod is straight at s₀), and
    ``conjugate_points``: the arc lengths (from 0.05 L) of the conjugate points, each as often
    as its multiplicity, in order. ``stability_margin``: det Ĵ(L) over the product of Ĵ(L)'s
    row norms, signed to be positive with det Ĵ's sign at 0.05 L (in [−1, 1]; 0 where a
    conjugate point reaches the end) when there is no conjugate point on [0.05 L, L], −1 when
    there is; positive: stable. ``states``: the nondimensional samples (a warm start for
    :func:`planner.rod3d.solve`)."""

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
    reduced_det: FloatArray
    conjugate_points: FloatArray
    stability_margin: float
    states: FloatArray

    @property
    def end(self) -> Pose3:
        """The pose at s = L: where the end gripper must be to hold this equilibrium."""
        return Pose3(self.positions[-1], self.rotations[-1])

    @property
    def stable(self) -> bool:
        """No conjugate point on (0, L]."""
        return self.stability_margin > 0.0


def _reduction(J0: FloatArray) -> tuple[FloatArray, FloatArray]:
    """U, V (6 × r): the identity when J0 has full rank (relative RANK_TOL), else the
    orthonormal complements of its null singular directions (left, right)."""
    u, sv, vt = np.linalg.svd(J0)
    rank = int(np.count_nonzero(sv > RANK_TOL * sv[0]))
    if rank == 6:
        return np.eye(6), np.eye(6)
    return u[:, :rank], vt[:rank].T


def _relative_smallest(J: FloatArray) -> float:
    sv = np.linalg.svd(J, compute_uv=False)
    return float(sv[-1] / sv[0]) if sv[0] > 0.0 else 0.0


def _golden(g: Callable[[float], float], lo: float, hi: float) -> float:
    """The minimiser of ``g`` on [lo, hi] by golden section, to _REFINE_TOL."""
    x1, x2 = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
    g1, g2 = g(x1), g(x2)
    while hi - lo > _REFINE_TOL:
        if g1 <= g2:
            hi, x2, g2 = x2, x1, g1
            x1 = hi - _GOLDEN * (hi - lo)
            g1 = g(x1)
        else:
            lo, x1, g1 = x1, x2, g2
            x2 = lo + _GOLDEN * (hi - lo)
            g2 = g(x2)
    return 0.5 * (lo + hi)


def _det(jacobian_at: Callable[[float], FloatArray], x: float) -> float:
    return float(np.linalg.det(jacobian_at(x)))


def _root(jacobian_at: Callable[[float], FloatArray], lo: float, hi: float) -> float:
    """The sign change of det Ĵ in [lo, hi] (Brent's method, to _REFINE_TOL)."""
    return float(brentq(lambda x: _det(jacobian_at, x), lo, hi, xtol=_REFINE_TOL))


def _touching(jacobian_at: Callable[[float], FloatArray], lo: float, hi: float) -> list[float]:
    """The conjugate points in [lo, hi] where det Ĵ does not change sign: the minimiser x of
    Ĵ's relative smallest singular value if that is below RANK_TOL, as often as Ĵ(x) has
    singular values below 10·RANK_TOL; a simple one (det Ĵ keeps its sign across [lo, hi], so
    there must be another) with its partner, the sign change of det Ĵ on one side of it."""

    def g(x: float) -> float:
        return _relative_smallest(jacobian_at(x))

    x = _golden(g, lo, hi)
    sv = np.linalg.svd(jacobian_at(x), compute_uv=False)
    if not sv[-1] < RANK_TOL * sv[0]:
        return []
    k = int(np.count_nonzero(sv < 10.0 * RANK_TOL * sv[0]))
    if k > 1:
        return [x] * k
    gap = 1e3 * _REFINE_TOL
    for a, b in ((lo, x - gap), (x + gap, hi)):
        if b > a and np.sign(_det(jacobian_at, a)) != np.sign(_det(jacobian_at, b)):
            return sorted([x, _root(jacobian_at, a, b)])
    return [x, x]  # the partner within 1e-8 L: a double point


def conjugate_points(
    s: FloatArray, reduced_det: FloatArray, reduced_at: Callable[[int, float], FloatArray]
) -> list[float]:
    """The conjugate points (s/L, each as often as its multiplicity) on [s₀, 1] of a chart
    sampled at ``s`` (fractions of L), from det Ĵ at the samples and Ĵ at any s/L
    (``reduced_at(i, s)``, re-integrated from sample i ≤ s): see the module."""
    keep = np.flatnonzero(s >= _SIGN_FROM)
    d, t = reduced_det[keep], s[keep]
    found: list[float] = []
    for i in range(len(d) - 1):
        if np.sign(d[i + 1]) != np.sign(d[i]):
            found.append(_root(functools.partial(reduced_at, int(keep[i])), float(t[i]), float(t[i + 1])))
    a = np.abs(d)
    for i in range(1, len(d)):
        last = i == len(d) - 1
        if not (a[i] <= a[i - 1] and (last or a[i] <= a[i + 1])):
            continue
        window = d[i - 1 : min(i + 2, len(d))]
        if np.any(np.sign(window) != np.sign(d[i])):
            continue  # a sign change: counted above
        base = int(keep[i - 1])
        found += _touching(functools.partial(reduced_at, base), float(t[i - 1]), float(t[min(i + 1, len(d) - 1)]))
    return sorted(found)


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
    if not np.all(np.isfinite(samples)) or not np.all(np.isfinite(columns)):
        raise InputError(f"the costates {costates} give a shape that is not finite (too large?)")
    Vs = columns.reshape(steps + 1, 9, cols)
    jac = np.concatenate([Ra.T @ Vs[:, 0:3], Ra.T @ Vs[:, 3:6]], axis=1)
    sigma = np.linspace(0.0, 1.0, steps + 1)
    U, W = _reduction(jac[int(np.argmax(sigma >= _SIGN_FROM))])
    reduced = U.T @ jac @ W

    def reduced_at(i: int, x: float) -> FloatArray:
        """Ĵ at s/L = x ≥ sigma[i], integrated from sample i (two steps)."""
        yi = np.concatenate([samples[i, 0:7], samples[i, 10:13], [0.0], columns[i]])
        none = np.empty((0, NODE))
        integrate(
            yi, samples[i, 7:10], cols, Vn, x - sigma[i], 2, prob.f, prob.kinv, prob.u0, a_, b_, c_, none, 0, none
        )
        V = yi[STATE:].reshape(9, cols)
        return U.T @ np.concatenate([Ra.T @ V[0:3], Ra.T @ V[3:6]]) @ W

    reduced_det = np.linalg.det(reduced)
    points = np.array(conjugate_points(sigma, reduced_det, reduced_at)) * rod.length
    d = reduced_det[sigma >= _SIGN_FROM]
    rows = float(np.prod(np.linalg.norm(reduced[-1], axis=1)))
    if points.size or d[0] == 0.0 or not np.all(np.sign(d) == np.sign(d[0])):
        margin = -1.0
    else:
        margin = float(np.sign(d[0]) * d[-1] / rows) if rows > 0.0 else 0.0
    R = matrices(np.ascontiguousarray(samples[:, 3:7]))
    EI = rod.EI_ref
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
        reduced_det=reduced_det,
        conjugate_points=points,
        stability_margin=margin,
        states=samples,
    )
