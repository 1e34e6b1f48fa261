"""Curvature sensitivities and Newton synthesis of closed plane curves (seed ``001``).

The closed curve through the supporting points P_0 .. P_{n-1} (the first point is *not*
repeated at the end) is the periodic cubic spline with chord-length parametrisation of
the seed (Angeles 1981, eq. 1-11): on [t_k, t_k + Δt_k], Δt_k = |P_{k+1} - P_k| (indices
cyclic),

    x(t) = a_k (t - t_k)^3 + b_k (t - t_k)^2 + c_k (t - t_k) + d_k,   likewise y(t),

with the second derivatives at the nodes solving the cyclic tridiagonal system
``A ẍ = -6 Jᵀ H⁻¹ J x`` (eq. 11). :func:`spline_sensitivities` returns the node
derivatives ẋ, ẏ, ẍ, ÿ and their exact derivatives with respect to every coordinate
(eq. 12-35); :func:`curvature_sensitivity` the curvature at the nodes and ∂κ/∂x, ∂κ/∂y
(eq. 36-42); :func:`parameter_sensitivity` the derivatives with respect to free
parameters z through x = Vz + a, y = Wz + b (eq. 43-46). The matrix A is factored once
per curve (banded Cholesky of its tridiagonal part plus a rank-2 Woodbury correction for
the two corner entries) and the factors are reused for every right-hand side, as the seed
does with DECOMP/SOLVE.

:func:`synthesize` runs Newton-Raphson on f(z) = κ(z) - c = 0 (seed Example 2), typically
with the polar radii at fixed angles as free parameters (:func:`polar_parametrisation`,
with the mirror symmetries the user declares). :func:`load_problem` reads such a problem
from a small TOML file; :func:`solve_problem` runs it, :func:`run` also writes the curve
and a plot, and :func:`run_cli` is the ``wireplan synthesize PROBLEM`` command.

Conventions: curvature is signed, positive for a counter-clockwise turn (so a circle
traversed counter-clockwise has κ = +1/r); angles are radians in the API, degrees in TOML.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as la
from numpy.typing import ArrayLike

from planner import validate
from planner.config import is_finite_number, read_toml_text
from planner.errors import ConfigError, ConvergenceError, InputError
from planner.geometry import MAX_SAMPLES, Curve, curve_from_parametric, wrap_angle
from planner.types import FloatArray

#: ∂κ/∂z counts as singular when its smallest singular value is below this fraction of
#: ‖[∂κ/∂x ∂κ/∂y]‖·‖[V; W]‖ (the size it would have if z moved the points effectively).
SINGULAR_RTOL = 1e-10

SYMMETRIES = ("none", "x", "y", "xy")
#: Most Newton iterations :func:`synthesize` accepts.
MAX_ITERATIONS = 10_000


# ---------------------------------------------------------------------------------------
# The periodic chord-length spline and its factored system matrix
# ---------------------------------------------------------------------------------------


class _CyclicSolver:
    """Solves A u = r for the seed's cyclic tridiagonal A (eq. 7), factored once.

    A has 2(Δt_{k-1} + Δt_k) on the diagonal, Δt_k at (k, k+1) and (k+1, k), and the
    corner entries A[0, n-1] = A[n-1, 0] = Δt_{n-1}. It is split as A = T + U C Uᵀ
    with T tridiagonal (Cholesky-factored in banded form; T is symmetric, diagonally
    dominant, hence positive definite) and U = [e_0, e_{n-1}], C = [[0, g], [g, 0]],
    g = Δt_{n-1}; the Woodbury identity handles the rank-2 correction.
    """

    def __init__(self, dt: FloatArray):
        n = len(dt)
        diag = 2.0 * (np.roll(dt, 1) + dt)
        upper = np.concatenate([[0.0], dt[:-1]])  # banded upper form: ab[0, 1:] = superdiagonal
        self._chol = la.cholesky_banded(np.vstack([upper, diag]))
        g = dt[-1]
        u = np.zeros((n, 2))
        u[0, 0] = 1.0
        u[-1, 1] = 1.0
        self._tinv_u = la.cho_solve_banded((self._chol, False), u)
        c_inv = np.array([[0.0, 1.0 / g], [1.0 / g, 0.0]])
        self._capacitance_inv = np.linalg.inv(c_inv + self._tinv_u[[0, -1], :])  # 2 x 2

    def solve(self, rhs: FloatArray) -> FloatArray:
        """A⁻¹ rhs for a vector (n,) or a matrix (n, k) of right-hand sides."""
        y = la.cho_solve_banded((self._chol, False), rhs, check_finite=False)
        return y - self._tinv_u @ (self._capacitance_inv @ y[[0, -1]])


def _validated_xy(x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray]:
    xa = validate.array("x", x)
    ya = validate.array("y", y)
    if xa.ndim != 1 or ya.shape != xa.shape:
        raise InputError(f"x and y must be 1-D arrays of equal length, got shapes {xa.shape} and {ya.shape}")
    pts = validate.points("supporting points", np.column_stack([xa, ya]), min_points=3, closed=True)
    return pts[:, 0].copy(), pts[:, 1].copy()


@dataclass(frozen=True)
class SplineSensitivities:
    """Node derivatives of the periodic chord-length spline and their sensitivities.

    ``dt`` are the chord lengths Δt_k = |P_{k+1} - P_k|; ``xd, yd`` (ẋ, ẏ) and
    ``xdd, ydd`` (ẍ, ÿ) are the first and second derivatives with respect to t at the
    nodes. ``dxd_dx[i, j]`` = ∂ẋ_i/∂x_j (eq. 35a), and likewise ``dxd_dy`` (35b),
    ``dyd_dx`` (35c), ``dyd_dy`` (35d), ``dxdd_dx`` (27a), ``dxdd_dy`` (27b), ``dydd_dx``
    (27c), ``dydd_dy`` (27d).
    """

    x: FloatArray
    y: FloatArray
    dt: FloatArray
    xd: FloatArray
    yd: FloatArray
    xdd: FloatArray
    ydd: FloatArray
    dxd_dx: FloatArray
    dxd_dy: FloatArray
    dyd_dx: FloatArray
    dyd_dy: FloatArray
    dxdd_dx: FloatArray
    dxdd_dy: FloatArray
    dydd_dx: FloatArray
    dydd_dy: FloatArray

    @property
    def kappa(self) -> FloatArray:
        """Curvature at the nodes (eq. 36)."""
        return (self.xd * self.ydd - self.xdd * self.yd) / np.hypot(self.xd, self.yd) ** 3


def _diag_times_j(d: FloatArray) -> FloatArray:
    """The dense matrix diag(d) J, where (J u)_k = u_{k+1} - u_k (indices cyclic)."""
    n = len(d)
    out = np.diag(-d)
    out[np.arange(n), (np.arange(n) + 1) % n] += d
    return out


def spline_sensitivities(x: ArrayLike, y: ArrayLike) -> SplineSensitivities:
    """Node derivatives of the closed spline through (x, y) and their exact sensitivities.

    Implements eq. 11 (second derivatives), 28 (first derivatives), 27 and 35 (their
    derivatives with respect to the coordinates). In the seed's notation, with
    c_k = Δx_k/Δt_k, s_k = Δy_k/Δt_k and g_x = c, g_y = s, every block is

        ∂ü/∂v = A⁻¹ [6 Jᵀ G_uv J - B_uv J],                   (27)
        ∂u̇/∂v = -[G_uv + C_uv / 6] J - H K (∂ü/∂v) / 6,       (35)

    for u, v ∈ {x, y}, where G_uv = diag((g_u g_v - δ_uv)/Δt) (so G_xx =
    H⁻¹(H⁻¹A₁₁ - I) and G_xy = H⁻²A₁₂), B_uv = P_u diag(g_v) with P_u the cyclic
    bidiagonal matrix of eq. 24-25, and C_uv = diag((2ü_k + ü_{k+1}) g_v,k) (eq. 32-33).
    """
    xs, ys = _validated_xy(x, y)
    dx = np.roll(xs, -1) - xs
    dy = np.roll(ys, -1) - ys
    dt = np.hypot(dx, dy)
    g = {"x": dx / dt, "y": dy / dt}
    solver = _CyclicSolver(dt)

    second = {u: solver.solve(6.0 * (g[u] - np.roll(g[u], 1))) for u in "xy"}  # eq. 11
    first = {u: g[u] - dt * (np.roll(second[u], -1) + 2.0 * second[u]) / 6.0 for u in "xy"}  # eq. 28

    d_second: dict[tuple[str, str], FloatArray] = {}
    d_first: dict[tuple[str, str], FloatArray] = {}
    for u in "xy":
        udd = second[u]
        p_lower = np.roll(udd, 1) + 2.0 * udd  # P_u[k, k-1], eq. 25
        p_diag = 2.0 * udd + np.roll(udd, -1)  # P_u[k, k] = (K ü)_k
        for v in "xy":
            g_uv = (g[u] * g[v] - (1.0 if u == v else 0.0)) / dt
            gj = _diag_times_j(g_uv)  # G_uv J
            bj = _diag_times_j(g[v])  # diag(g_v) J; B_uv J = P_u (diag(g_v) J)
            # (Jᵀ M)_k = M_{k-1} - M_k and (P_u M)_k = P[k,k-1] M_{k-1} + P[k,k] M_k, row-wise
            lhs = 6.0 * (np.roll(gj, 1, axis=0) - gj) - (
                p_lower[:, None] * np.roll(bj, 1, axis=0) + p_diag[:, None] * bj
            )
            dudd = solver.solve(lhs)  # eq. 27
            d_second[u, v] = dudd
            hk_dudd = dt[:, None] * (2.0 * dudd + np.roll(dudd, -1, axis=0))  # H K (∂ü/∂v)
            d_first[u, v] = -_diag_times_j(g_uv + p_diag * g[v] / 6.0) - hk_dudd / 6.0  # eq. 35
    return SplineSensitivities(
        x=xs,
        y=ys,
        dt=dt,
        xd=first["x"],
        yd=first["y"],
        xdd=second["x"],
        ydd=second["y"],
        dxd_dx=d_first["x", "x"],
        dxd_dy=d_first["x", "y"],
        dyd_dx=d_first["y", "x"],
        dyd_dy=d_first["y", "y"],
        dxdd_dx=d_second["x", "x"],
        dxdd_dy=d_second["x", "y"],
        dydd_dx=d_second["y", "x"],
        dydd_dy=d_second["y", "y"],
    )


def curvature_sensitivity(x: ArrayLike, y: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Curvature at the supporting points and its derivatives (seed eq. 36-42).

    ``x, y``: coordinates of the n >= 3 supporting points of the closed curve, the first
    point not repeated. Returns ``(kappa, dk_dx, dk_dy)``: ``kappa`` (n,) the signed
    curvature of the periodic chord-length cubic spline at each point, ``dk_dx[i, j]`` =
    ∂κ_i/∂x_j and ``dk_dy[i, j]`` = ∂κ_i/∂y_j, both (n, n). Units: 1/length and
    1/length².
    """
    sens = spline_sensitivities(x, y)
    xd, yd, xdd, ydd = sens.xd, sens.yd, sens.xdd, sens.ydd
    v2 = xd**2 + yd**2
    d = ((yd**2 - 2.0 * xd**2) * ydd + 3.0 * xd * yd * xdd) / v2**2.5  # ∂κ/∂ẋ, eq. 41a
    e = -((xd**2 - 2.0 * yd**2) * xdd + 3.0 * xd * yd * ydd) / v2**2.5  # ∂κ/∂ẏ, eq. 41b
    f = -yd / v2**1.5  # ∂κ/∂ẍ, eq. 42a
    gg = xd / v2**1.5  # ∂κ/∂ÿ, eq. 42b
    dk_dx = d[:, None] * sens.dxd_dx + e[:, None] * sens.dyd_dx + f[:, None] * sens.dxdd_dx + gg[:, None] * sens.dydd_dx
    dk_dy = d[:, None] * sens.dxd_dy + e[:, None] * sens.dyd_dy + f[:, None] * sens.dxdd_dy + gg[:, None] * sens.dydd_dy
    return sens.kappa, dk_dx, dk_dy


def parameter_sensitivity(
    z: ArrayLike, v: ArrayLike, w: ArrayLike, a: ArrayLike | None = None, b: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Curvature at the supporting points and ∂κ/∂z for x = Vz + a, y = Wz + b (eq. 43-46).

    ``v, w``: (n, m) constant matrices; ``a, b``: (n,) constant vectors (default 0).
    Returns ``(kappa (n,), dk_dz (n, m))``.
    """
    vm, wm = validate.array("V", v), validate.array("W", w)
    zv = validate.array("z", z).reshape(-1)
    if vm.ndim != 2 or wm.shape != vm.shape or vm.shape[1] != zv.size:
        raise InputError(f"V and W must both be (n, {zv.size}) matrices, got {vm.shape} and {wm.shape}")
    av = np.zeros(vm.shape[0]) if a is None else validate.array("a", a)
    bv = np.zeros(vm.shape[0]) if b is None else validate.array("b", b)
    kappa, dk_dx, dk_dy = curvature_sensitivity(vm @ zv + av, wm @ zv + bv)
    return kappa, dk_dx @ vm + dk_dy @ wm


class ClosedChordSpline:
    """The seed's periodic chord-length cubic spline as a :class:`ParametricCurve`.

    Parameter t in [0, T], T the closed polygon's perimeter; t_k = cumulative chord length,
    so t = t_k at supporting point k and t = T back at point 0.
    """

    def __init__(self, x: ArrayLike, y: ArrayLike):
        xs, ys = _validated_xy(x, y)
        dx = np.roll(xs, -1) - xs
        dy = np.roll(ys, -1) - ys
        dt = np.hypot(dx, dy)
        solver = _CyclicSolver(dt)
        pts = np.column_stack([xs, ys])
        chord = np.column_stack([dx, dy]) / dt[:, None]
        second = solver.solve(6.0 * (chord - np.roll(chord, 1, axis=0)))
        second_next = np.roll(second, -1, axis=0)
        # Taylor coefficients per interval, eq. 5: a (t-t_k)^3 + b (t-t_k)^2 + c (t-t_k) + d.
        self._coef = np.stack(
            [
                (second_next - second) / (6.0 * dt[:, None]),
                second / 2.0,
                chord - dt[:, None] * (second_next + 2.0 * second) / 6.0,
                pts,
            ]
        )
        self._knots = np.concatenate([[0.0], np.cumsum(dt)])

    @property
    def domain(self) -> tuple[float, float]:
        return (0.0, float(self._knots[-1]))

    @property
    def breakpoints(self) -> FloatArray:
        return self._knots.copy()

    def evaluate(self, t: ArrayLike) -> FloatArray:
        return self.derivative(t, 0)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        order = validate.integer("derivative order", order, low=0)
        tt = np.atleast_1d(validate.array("t", t))
        lo, hi = self.domain
        if np.any(tt < lo - 1e-12 * hi) or np.any(tt > hi * (1 + 1e-12)):
            raise InputError(f"parameter outside the domain [0, {hi:g}]")
        k = np.clip(np.searchsorted(self._knots, tt, side="right") - 1, 0, len(self._knots) - 2)
        u = (tt - self._knots[k])[:, None]
        a, b, c, d = (self._coef[i][k] for i in range(4))
        if order == 0:
            return ((a * u + b) * u + c) * u + d
        if order == 1:
            return (3.0 * a * u + 2.0 * b) * u + c
        if order == 2:
            return 6.0 * a * u + 2.0 * b
        if order == 3:
            return 6.0 * a + 0.0 * u
        return np.zeros((len(tt), 2))


# ---------------------------------------------------------------------------------------
# Free parameters and symmetries
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Parametrisation:
    """Supporting points as affine functions of free parameters: x = Vz + a, y = Wz + b.

    ``rows[j]`` is the supporting point whose curvature the j-th equation of the
    synthesis prescribes (one per free parameter). ``angles`` are the polar angles of
    all supporting points (radians) when the parametrisation is polar, else ``None``.
    """

    v: FloatArray
    w: FloatArray
    a: FloatArray
    b: FloatArray
    rows: tuple[int, ...]
    angles: FloatArray | None = None

    @property
    def free(self) -> int:
        """Number m of free parameters."""
        return self.v.shape[1]

    def points(self, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Supporting-point coordinates (x, y) for the free parameters z."""
        zv = np.asarray(z, dtype=float).reshape(-1)
        return self.v @ zv + self.a, self.w @ zv + self.b

    def sensitivity(self, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Curvature at all supporting points and ∂κ/∂z (n, m), eq. 46."""
        return parameter_sensitivity(z, self.v, self.w, self.a, self.b)


def _mirror_images(phi: float, symmetry: str) -> list[float]:
    images = [phi]
    if symmetry in ("x", "xy"):
        images += [-p for p in images]
    if symmetry in ("y", "xy"):
        images += [math.pi - p for p in images]
    return images


def polar_parametrisation(
    angles: ArrayLike, symmetry: str = "none", center: tuple[float, float] = (0.0, 0.0)
) -> Parametrisation:
    """Free parameters = polar radii ρ_j at the fixed angles ``angles`` (radians).

    ``symmetry``: ``"none"``, ``"x"`` (mirror about the x-axis through ``center``),
    ``"y"`` (mirror about the y-axis) or ``"xy"`` (both, the seed's doubly symmetric
    case). The angles are those of the free points in the fundamental domain: [0, 2π)
    for ``"none"``, [0, π] for ``"x"``, [-π/2, π/2] for ``"y"``, [0, π/2] for ``"xy"``.
    The mirror images are added (a point on a mirror axis is its own image) and all
    supporting points are ordered counter-clockwise by angle, so a positive radius
    vector gives a counter-clockwise curve with positive curvature where it is convex.
    """
    validate.choice("symmetry", symmetry, SYMMETRIES)
    phi = validate.array("angles", angles).reshape(-1)
    cx, cy = validate.array("center", center, shape=(2,))
    domains = {
        "none": (0.0, 2.0 * math.pi),
        "x": (0.0, math.pi),
        "y": (-math.pi / 2, math.pi / 2),
        "xy": (0.0, math.pi / 2),
    }
    lo, hi = domains[symmetry]
    tol = 1e-9
    for p in phi:
        if not lo - tol <= p <= hi + tol or (symmetry == "none" and p >= hi - tol):
            raise InputError(
                f"angle {math.degrees(p):g} deg is outside the fundamental domain "
                f"[{math.degrees(lo):g}, {math.degrees(hi):g}] deg of symmetry {symmetry!r}"
            )
    entries: list[tuple[float, int]] = []  # (angle in [0, 2pi), free index)
    for j, p in enumerate(phi):
        for img in _mirror_images(float(p), symmetry):
            ang = img % (2.0 * math.pi)
            dup = [e for e in entries if abs(wrap_angle(e[0] - ang)) < 1e-9]
            if dup and dup[0][1] != j:
                raise InputError(
                    f"angles {math.degrees(phi[dup[0][1]]):g} and {math.degrees(p):g} deg "
                    "give the same supporting point"
                )
            if not dup:
                entries.append((ang, j))
    entries.sort()
    n, m = len(entries), len(phi)
    if n < 3:
        raise InputError(f"these angles and symmetry give only {n} supporting points; at least 3 are needed")
    support_angles = np.array([e[0] for e in entries])
    owner = np.array([e[1] for e in entries])
    v = np.zeros((n, m))
    w = np.zeros((n, m))
    v[np.arange(n), owner] = np.cos(support_angles)
    w[np.arange(n), owner] = np.sin(support_angles)
    rows = tuple(int(np.flatnonzero(np.abs(wrap_angle(support_angles - p)) < 1e-9)[0]) for p in phi)
    return Parametrisation(v=v, w=w, a=np.full(n, cx), b=np.full(n, cy), rows=rows, angles=support_angles)


def ellipse_radii(angles: ArrayLike, a: float, b: float) -> FloatArray:
    """Polar radii of the ellipse x²/a² + y²/b² = 1 at the given angles (radians)."""
    a = validate.number("ellipse semi-axis a", a, positive=True, kind="length")
    b = validate.number("ellipse semi-axis b", b, positive=True, kind="length")
    phi = validate.array("angles", angles)
    return a * b / np.hypot(b * np.cos(phi), a * np.sin(phi))


# ---------------------------------------------------------------------------------------
# Newton-Raphson synthesis
# ---------------------------------------------------------------------------------------


class SingularJacobianError(ConvergenceError):
    """∂κ/∂z is singular: the prescribed curvatures do not determine the free parameters."""


@dataclass(frozen=True)
class Iteration:
    """One Newton step: parameters ``z`` and supporting points ``support`` (n, 2) before
    the step, curvature ``residual`` κ(z) - c at the prescribed points, and the correction
    ``step`` applied (max-norms: ``residual_norm``, ``step_norm``)."""

    z: FloatArray
    support: FloatArray
    residual: FloatArray
    step: FloatArray

    @property
    def residual_norm(self) -> float:
        return float(np.max(np.abs(self.residual)))

    @property
    def step_norm(self) -> float:
        return float(np.max(np.abs(self.step)))


@dataclass(frozen=True, eq=False)
class SynthesisResult(Curve):
    """The synthesised closed curve (sampled periodic spline) and what Newton did.

    ``z`` the free parameters found, ``support`` the (n, 2) supporting points,
    ``kappa_support`` the spline curvature at them, ``target`` the prescribed curvatures
    at ``Parametrisation.rows``, ``history`` one :class:`Iteration` per Newton step
    (``iterations`` = len(history)), ``residual`` the final max |κ - c|.
    """

    z: FloatArray = field(default_factory=lambda: np.zeros(0))
    support: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    kappa_support: FloatArray = field(default_factory=lambda: np.zeros(0))
    target: FloatArray = field(default_factory=lambda: np.zeros(0))
    history: tuple[Iteration, ...] = ()
    residual: float = math.nan

    @property
    def iterations(self) -> int:
        return len(self.history)

    def iteration_curves(self, samples: int = 201) -> list[Curve]:
        """The curve before each Newton step, then the result (the seed's Fig. 6)."""

        def label(k: int) -> str:
            return "start" if k == 0 else f"after {k} step{'s' if k > 1 else ''}"

        curves = [spline_curve(*it.support.T, samples=samples, label=label(k)) for k, it in enumerate(self.history)]
        return curves + [spline_curve(*self.support.T, samples=samples, label="result")]

    def summary(self) -> dict[str, Any]:
        """JSON-ready report: iterations, final residual, z, and per-step max-norms (iteration
        k = 1, 2, ...: the residual max|κ - c| before step k and the correction of step k)."""
        return {
            "iterations": self.iterations,
            "residual": self.residual,
            "z": self.z.tolist(),
            "length": self.length,
            "supporting_points": len(self.support),
            "history": [
                {"iteration": k, "residual": it.residual_norm, "correction": it.step_norm}
                for k, it in enumerate(self.history, start=1)
            ],
        }


def spline_curve(x: ArrayLike, y: ArrayLike, *, samples: int = 401, label: str = "") -> Curve:
    """The closed chord-length spline through (x, y), sampled as a :class:`Curve`."""
    return curve_from_parametric(ClosedChordSpline(x, y), samples, label=label, closed=True)


def synthesize(
    param: Parametrisation,
    target: ArrayLike,
    z0: ArrayLike,
    *,
    tol: float = 1e-4,
    max_iterations: int = 30,
    damped: bool = False,
    samples: int = 401,
) -> SynthesisResult:
    """Find free parameters z with κ(z) = target at the points ``param.rows`` (Newton-Raphson).

    ``target``: prescribed curvatures (one per free parameter, or one number for all).
    ``z0``: initial guess. Stops when the max-norm of the Newton correction is below
    ``tol`` (the seed's criterion). Plain Newton by default, as in the seed; with
    ``damped`` the step is halved (up to 20 times) until max |κ - c| decreases, which
    widens the basin of convergence (e.g. a target far from the initial curvature).

    Raises :class:`SingularJacobianError` if ∂κ/∂z is singular (relative smallest
    singular value below ``SINGULAR_RTOL``) and :class:`ConvergenceError` carrying the last residual
    max |κ - c| if the iteration does not converge within ``max_iterations``, diverges
    (iterates growing beyond 1e8 times the initial scale) or leaves the admissible set
    (coincident supporting points).
    """
    m = param.free
    c = validate.array("target curvature", target).reshape(-1)
    if c.size == 1:
        c = np.full(m, float(c[0]))
    if c.size != m:
        raise InputError(f"target has {c.size} curvatures but there are {m} free parameters")
    z = validate.array("z0", z0).reshape(-1).astype(float)
    if z.size != m:
        raise InputError(f"z0 has {z.size} values but there are {m} free parameters")
    tol = validate.number("tol", tol, positive=True, kind="tolerance")
    max_iterations = validate.integer("max_iterations", max_iterations, low=1, high=MAX_ITERATIONS)
    damped = validate.flag("damped", damped)
    validate.integer("samples", samples, low=2, high=MAX_SAMPLES)
    rows = list(param.rows)
    bound = 1e8 * (1.0 + float(np.max(np.abs(np.concatenate([z, param.a, param.b])))))
    history: list[Iteration] = []
    last = math.inf

    def evaluate(zz: FloatArray, it: int) -> tuple[FloatArray, FloatArray]:
        if not np.max(np.abs(zz)) < bound:
            raise ConvergenceError(
                f"Newton iteration diverged (|z| reached {np.max(np.abs(zz)):.3g}); the target is probably unreachable",
                iterations=it,
                residual=last,
            )
        try:
            kappa, dk_dx, dk_dy = curvature_sensitivity(*param.points(zz))
        except ValueError as exc:
            raise ConvergenceError(
                f"Newton iterate left the admissible curves: {exc}", iterations=it, residual=last
            ) from exc
        jac = dk_dx[rows] @ param.v + dk_dy[rows] @ param.w
        size = np.linalg.norm(np.hstack([dk_dx[rows], dk_dy[rows]]), 2) * np.linalg.norm(
            np.vstack([param.v, param.w]), 2
        )
        sigma = np.linalg.svd(jac, compute_uv=False)
        if not sigma[-1] > SINGULAR_RTOL * size:
            raise SingularJacobianError(
                f"Jacobian dkappa/dz is singular (smallest singular value {sigma[-1]:.3g}, "
                f"{sigma[-1] / size:.3g} relative) at z = {np.array2string(zz, precision=6)}; "
                "the prescribed curvatures do not determine these free parameters",
                iterations=it,
                residual=last,
            )
        return kappa[rows] - c, jac

    f, jac = evaluate(z, 0)
    last = float(np.max(np.abs(f)))
    for it in range(max_iterations):
        full = -np.asarray(np.linalg.solve(jac, f), dtype=np.float64)  # float64 already: no copy; typed for mypy
        scale = 1.0
        while True:
            try:
                f_new, jac_new = evaluate(z + scale * full, it)
            except SingularJacobianError:
                raise
            except ConvergenceError:
                if not damped or scale < 2.0**-20:
                    raise
                scale /= 2.0
                continue
            if not damped or np.max(np.abs(f_new)) < last or scale < 2.0**-20:
                break
            scale /= 2.0
        history.append(Iteration(z=z.copy(), support=np.column_stack(param.points(z)), residual=f, step=scale * full))
        z = z + scale * full
        f, jac = f_new, jac_new
        last = float(np.max(np.abs(f)))
        if np.max(np.abs(full)) < tol:
            break
    else:
        raise ConvergenceError(
            f"Newton iteration did not reach a correction below {tol:g}; "
            f"last correction {history[-1].step_norm:.3e}, the target may be unreachable",
            iterations=max_iterations,
            residual=last,
        )
    x, y = param.points(z)
    kappa, _ = param.sensitivity(z)
    curve = spline_curve(x, y, samples=samples, label="synthesis")
    base = {f.name: getattr(curve, f.name) for f in fields(Curve)}
    base["info"] = {"iterations": len(history), "residual": last}
    return SynthesisResult(
        **base,
        z=z,
        support=np.column_stack([x, y]),
        kappa_support=kappa,
        target=c,
        history=tuple(history),
        residual=last,
    )


# ---------------------------------------------------------------------------------------
# TOML problem description
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SynthesisProblem:
    """A polar synthesis problem: free radii at ``angles`` (radians) with ``symmetry``.

    ``target`` the prescribed curvatures (1/length) at the free points, ``z0`` the
    initial radii, ``tol`` and ``max_iterations`` the Newton controls, ``damped`` whether
    to halve steps that do not reduce the residual (:func:`synthesize`), ``samples`` the
    number of samples of the output curve.
    """

    angles: FloatArray
    symmetry: str
    center: tuple[float, float]
    target: FloatArray
    z0: FloatArray
    tol: float = 1e-4
    max_iterations: int = 30
    samples: int = 401
    damped: bool = False

    def parametrisation(self) -> Parametrisation:
        return polar_parametrisation(self.angles, self.symmetry, self.center)


_KEYS = {
    "angles_deg",
    "symmetry",
    "center",
    "target_curvature",
    "initial_radii",
    "initial_ellipse",
    "tolerance",
    "max_iterations",
    "samples",
    "damped",
}


def _number_list(table: Mapping[str, Any], key: str, file: str, *, length: int | None = None) -> FloatArray:
    value = table[key]
    items = value if isinstance(value, list) else [value]
    if not items or not all(is_finite_number(v) for v in items):
        raise ConfigError(
            f"expected a finite number or a list of finite numbers, got {value!r}", file=file, key=f"synthesis.{key}"
        )
    arr = np.array(items, dtype=float)
    if length is not None and arr.size not in (1, length):
        raise ConfigError(
            f"expected 1 or {length} values (one per angle), got {arr.size}: {value!r}",
            file=file,
            key=f"synthesis.{key}",
        )
    return arr if length is None else np.broadcast_to(arr, (length,)).copy()


def problem_from_mapping(data: Mapping[str, Any], file: str = "<mapping>") -> SynthesisProblem:
    """Build a :class:`SynthesisProblem` from the ``[synthesis]`` table of a parsed TOML.

    Keys: ``angles_deg`` (list, degrees CCW, required), ``symmetry`` ("none" | "x" | "y" |
    "xy", default "none"), ``center`` ([x, y], default [0, 0]), ``target_curvature``
    (number or list, required), exactly one of ``initial_radii`` (number or list) and
    ``initial_ellipse`` ([a, b] semi-axes), ``tolerance`` (default 1e-4),
    ``max_iterations`` (default 30), ``samples`` (default 401), ``damped`` (true/false,
    default false).
    """
    table = data.get("synthesis")
    if not isinstance(table, Mapping):
        raise ConfigError("missing [synthesis] table", file=file, key="synthesis")
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise ConfigError(
            f"unknown key {unknown[0]!r}; valid keys are {sorted(_KEYS)}", file=file, key=f"synthesis.{unknown[0]}"
        )
    for key in ("angles_deg", "target_curvature"):
        if key not in table:
            raise ConfigError("required key is missing", file=file, key=f"synthesis.{key}")
    angles = np.radians(_number_list(table, "angles_deg", file))
    m = angles.size
    symmetry = table.get("symmetry", "none")
    if symmetry not in SYMMETRIES:
        raise ConfigError(f"must be one of {SYMMETRIES}, got {symmetry!r}", file=file, key="synthesis.symmetry")
    center = _number_list(table, "center", file) if "center" in table else np.zeros(2)
    if center.size != 2:
        raise ConfigError(f"must be [x, y], got {table['center']!r}", file=file, key="synthesis.center")
    target = _number_list(table, "target_curvature", file, length=m)
    if ("initial_radii" in table) == ("initial_ellipse" in table):
        raise ConfigError(
            "give exactly one of initial_radii and initial_ellipse", file=file, key="synthesis.initial_radii"
        )
    if "initial_radii" in table:
        z0 = _number_list(table, "initial_radii", file, length=m)
        if np.any(z0 <= 0):
            raise ConfigError(
                f"radii must be positive, got {table['initial_radii']!r}", file=file, key="synthesis.initial_radii"
            )
    else:
        semi = _number_list(table, "initial_ellipse", file)
        if semi.size != 2 or np.any(semi <= 0):
            raise ConfigError(
                f"must be [a, b] with positive semi-axes, got {table['initial_ellipse']!r}",
                file=file,
                key="synthesis.initial_ellipse",
            )
        z0 = ellipse_radii(angles, semi[0], semi[1])
    tol = float(_number_list(table, "tolerance", file)[0]) if "tolerance" in table else 1e-4
    if not tol > 0:
        raise ConfigError(f"must be positive, got {table['tolerance']!r}", file=file, key="synthesis.tolerance")
    ints = {}
    for key, default, least in (("max_iterations", 30, 1), ("samples", 401, 2)):
        value = table.get(key, default)
        if not isinstance(value, int) or isinstance(value, bool) or value < least:
            raise ConfigError(f"must be an integer >= {least}, got {value!r}", file=file, key=f"synthesis.{key}")
        ints[key] = value
    damped = table.get("damped", False)
    if not isinstance(damped, bool):
        raise ConfigError(f"must be true or false, got {damped!r}", file=file, key="synthesis.damped")
    problem = SynthesisProblem(
        angles=angles,
        symmetry=symmetry,
        center=(float(center[0]), float(center[1])),
        target=target,
        z0=z0,
        tol=tol,
        damped=damped,
        **ints,
    )
    try:
        problem.parametrisation()
    except ValueError as exc:
        raise ConfigError(str(exc), file=file, key="synthesis.angles_deg") from exc
    return problem


def load_problem(path: str | Path) -> SynthesisProblem:
    """Read a synthesis problem from a TOML file (see :func:`problem_from_mapping`)."""
    p = Path(path)
    try:
        data = tomllib.loads(read_toml_text(p, "a synthesis problem"))
    except ValueError as exc:  # TOMLDecodeError, or an integer beyond Python's digit limit
        raise ConfigError(f"invalid TOML: {exc}", file=str(p)) from exc
    return problem_from_mapping(data, file=str(p))


def problem_from_options(**options: Any) -> SynthesisProblem:
    """A problem from keyword options named like the TOML keys (``None`` values are
    dropped), e.g. from command-line arguments; errors name the key as ``synthesis.<key>``."""
    return problem_from_mapping({"synthesis": {k: v for k, v in options.items() if v is not None}}, file="<options>")


def solve_problem(problem: SynthesisProblem, *, damped: bool | None = None) -> SynthesisResult:
    """Run :func:`synthesize` on a :class:`SynthesisProblem` (``damped`` overrides ``problem.damped``)."""
    return synthesize(
        problem.parametrisation(),
        problem.target,
        problem.z0,
        tol=problem.tol,
        max_iterations=problem.max_iterations,
        damped=problem.damped if damped is None else damped,
        samples=problem.samples,
    )


def run(
    problem: SynthesisProblem,
    *,
    csv: str | Path | None = None,
    svg: str | Path | None = None,
    dxf: str | Path | None = None,
    plot: str | Path | None = None,
    damped: bool | None = None,
) -> dict[str, Any]:
    """Solve ``problem`` and write the requested files; returns :meth:`SynthesisResult.summary`
    plus ``"outputs"`` (format -> path) and ``"bending_energy"`` (∫κ²ds of the result).

    ``csv``/``svg``/``dxf``: the result curve (:mod:`planner.curves.export`; DXF needs the ``dxf``
    extra). ``plot``: a PNG of every Newton iterate and the result, beside curvature
    against arc length (:func:`planner.plots.plot_comparison`). ``damped`` overrides
    ``problem.damped``.
    """
    from planner.curves import export, fairness

    result = solve_problem(problem, damped=damped)
    outputs: dict[str, str] = {}
    for fmt, target in (("csv", csv), ("svg", svg), ("dxf", dxf)):
        if target is not None:
            outputs[fmt] = str(export.write(result, target, fmt))
    if plot is not None:
        from planner import plots

        outputs["plot"] = str(
            plots.plot_comparison(
                result.iteration_curves(), plot, title=f"Newton synthesis: {result.iterations} iterations"
            )
        )
    summary = result.summary()
    summary["bending_energy"] = fairness.bending_energy(result)
    summary["outputs"] = outputs
    return summary


def report_lines(summary: Mapping[str, Any], tol: float) -> list[str]:
    """Human-readable lines for a :func:`run` summary: one per Newton iteration (max-norms of
    the curvature residual before the step and of the correction), then the result."""
    lines = [f"{'iteration':>9}  {'max|kappa - c|':>14}  {'max|correction|':>15}"]
    lines += [f"{h['iteration']:>9}  {h['residual']:>14.3e}  {h['correction']:>15.3e}" for h in summary["history"]]
    lines.append(
        f"converged after {summary['iterations']} iterations (last correction "
        f"{summary['history'][-1]['correction']:.2e} < {tol:g}); max|kappa - c| = {summary['residual']:.2e}"
    )
    lines.append(
        f"free parameters z = [{', '.join(f'{v:.6g}' for v in summary['z'])}]; "
        f"{summary['supporting_points']} supporting points; length {summary['length']:.6g}; "
        f"bending energy {summary['bending_energy']:.6g}"
    )
    if summary["outputs"]:
        lines.append("wrote " + ", ".join(str(v) for v in summary["outputs"].values()))
    return lines


def run_cli(
    problem: str | Path, *, out_dir: str | Path, announce: Callable[[str], None] | None = None
) -> dict[str, Any]:
    """``wireplan synthesize PROBLEM``: load the TOML ``problem`` (:func:`load_problem`), solve
    it and write ``<stem>.csv``, ``<stem>.svg`` (the curve) and ``<stem>.png`` (every Newton
    iterate and the result, with curvature against arc length) into the folder ``out_dir``,
    whole or not at all (:func:`planner.outputs.staged_dir`). ``announce`` receives the
    :func:`report_lines` (e.g. ``print``); returns the :func:`run` summary plus ``"problem"``
    (the file) and ``"outputs"`` naming the files where they are once written.

    Raises :class:`ConfigError` for a bad problem file, :class:`ConvergenceError` (with the
    last residual) if Newton fails, :class:`~planner.errors.OutputError` if ``out_dir`` or a
    file in it cannot be written (before Newton starts when the folder cannot be made).
    """
    from planner.outputs import staged_dir

    path = Path(problem)
    spec = load_problem(path)
    stem = path.stem
    with staged_dir(out_dir) as staging:  # the folder appears whole, or not at all if Newton fails
        out = staging.path
        summary = run(spec, csv=out / f"{stem}.csv", svg=out / f"{stem}.svg", plot=out / f"{stem}.png")
        summary["outputs"] = {k: str(staging.final(v)) for k, v in summary["outputs"].items()}
    summary["problem"] = str(path)
    if announce is not None:
        for line in report_lines(summary, spec.tol):
            announce(line)
    return summary
