"""Multiple shooting on the Kirchhoff rod: the transfer-matrix equations and their banded
Newton iteration (the 3D form of :mod:`planner.gnb._newton`). Nondimensional, like
:mod:`planner.rod3d._flow`.

The rod is cut into ``segments`` pieces of length h = 1/segments. The unknowns are the
start costates (n, m at s = 0; the start pose is held) and the full states (r, q, n, m) at
the inner nodes; updates are taken in minimal coordinates (δr, δθ, δn, δm), the rotation
on the left (q → exp(δθ) ⊗ q). The equations are the continuity of every segment's end
(its integrated state) with the next node — position, rotation (the rotation vector of
R_end R_nextᵀ), force, moment: the seed's gap vectors — and, for the last segment, the end
pose (position and rotation vector of R_end R_Bᵀ). Linearised, segment j gives
P_j G_j dz_j − Q_j dz_{j+1} = −F_j, with G_j its transfer matrix and P_j, Q_j the inverse
left/right Jacobians of SO(3) at the rotation gap (identity in the other rows), so the
Newton matrix is banded (14 sub-, 8 superdiagonals with unknowns ordered node by node) and
is factored by LAPACK's band LU with partial pivoting (``dgbtrf``): the numerically stable
form of the transfer-matrix elimination, O(segments).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

from planner.errors import ConvergenceError
from planner.rod3d._flow import END, NODE, RK6, shoot
from planner.rod3d._rotation import from_rotvec, left_jacobian_inverse, multiply, rotvec
from planner.types import FloatArray

#: Sub- and superdiagonals of the Newton matrix.
KL = 14
KU = 8
#: A chord step (reused factors) is kept only if it shrinks the residual this much.
CHORD_CONTRACTION = 0.1
#: Fresh Newton steps after convergence when asked to polish.
POLISH_STEPS = 2
#: Retardation coefficient below which the iteration has stalled.
MIN_RETARDATION = 1e-6


@dataclass(frozen=True)
class Problem:
    """A nondimensional clamped–clamped problem: ``segments`` × ``steps`` integration steps,
    dead load ``f`` (3,), compliances ``kinv`` = EI_ref / (GJ, EI_y, EI_z), natural curvature
    ``u0`` (3,, body), and the end pose ``end`` (7,: position over L from the start,
    quaternion). The start pose is node 0's (X[0, :7])."""

    segments: int
    steps: int
    f: FloatArray
    kinv: FloatArray
    u0: FloatArray
    end: FloatArray

    @property
    def unknowns(self) -> int:
        return 12 * self.segments - 6


@dataclass(frozen=True)
class Factor:
    """LU factors of a Newton matrix (LAPACK band storage), reusable for chord steps and warm starts."""

    lu: FloatArray
    pivots: NDArray[np.int32]
    segments: int

    def step(self, F: FloatArray) -> FloatArray:
        """dz with J dz = −F."""
        x, info = lapack.dgbtrs(self.lu, KL, KU, -F, self.pivots)
        if info != 0 or not math.isfinite(float(x.sum())):
            raise np.linalg.LinAlgError("band back substitution failed")
        return x


@numba.njit(cache=True)
def _gap(qa: FloatArray, qb: FloatArray, out: FloatArray) -> None:
    """Rotation vector of R_a R_bᵀ (quaternions ``qa``, ``qb``) into ``out``."""
    conj = np.empty(4)
    conj[0] = qb[0]
    conj[1:] = -qb[1:]
    prod = np.empty(4)
    multiply(qa, conj, prod)
    rotvec(prod, out)


@numba.njit(cache=True)
def residuals(X: FloatArray, ends: FloatArray, end: FloatArray, F: FloatArray) -> tuple[float, float]:
    """Fill F (the equations in row order, see the module) from the node states X and the
    segments' ends; return max |F| (nan if not finite) and the tolerance scale
    max(1, largest nondimensional force or moment at the nodes)."""
    M = ends.shape[0]
    rot = np.empty(3)
    for j in range(M):
        row = 12 * j
        if j < M - 1:
            for r in range(3):
                F[row + r] = ends[j, r] - X[j + 1, r]
                F[row + 6 + r] = ends[j, 7 + r] - X[j + 1, 7 + r]
                F[row + 9 + r] = ends[j, 10 + r] - X[j + 1, 10 + r]
            _gap(ends[j, 3:7], X[j + 1, 3:7], rot)
        else:
            for r in range(3):
                F[row + r] = ends[j, r] - end[r]
            _gap(ends[j, 3:7], end[3:7], rot)
        F[row + 3 : row + 6] = rot
    norm = 0.0
    for v in F:
        if not math.isfinite(v):
            return math.nan, 1.0
        norm = max(norm, abs(v))
    scale = 1.0
    for j in range(M):
        for r in range(7, NODE):
            scale = max(scale, abs(X[j, r]))
    return norm, scale


@numba.njit(cache=True)
def _put(ab: FloatArray, row: int, col: int, value: float) -> None:
    ab[KL + KU + row - col, col] = value


@numba.njit(cache=True)
def assemble(G: FloatArray, F: FloatArray, ab: FloatArray) -> None:
    """The Newton matrix in LAPACK band storage ``ab`` (2 KL + KU + 1, unknowns) from the
    transfer matrices G (segments, 12, 12) and the residuals F (for the rotation gaps)."""
    M = G.shape[0]
    ab[:, :] = 0.0
    P = np.empty((3, 3))
    for j in range(M):
        row0 = 12 * j
        left_jacobian_inverse(F[row0 + 3 : row0 + 6], P)
        last = j == M - 1
        nrows = 6 if last else 12
        # the block of z_j: G's columns of (δn, δm) for the start node, all 12 for inner nodes
        k0 = 6 if j == 0 else 0
        col0 = 0 if j == 0 else 12 * j - 6
        for k in range(k0, 12):
            col = col0 + k - k0
            for r in range(nrows):
                if 3 <= r < 6:
                    v = P[r - 3, 0] * G[j, 3, k] + P[r - 3, 1] * G[j, 4, k] + P[r - 3, 2] * G[j, 5, k]
                else:
                    v = G[j, r, k]
                if v != 0.0:
                    _put(ab, row0 + r, col, v)
        if last:
            continue
        # the block of z_{j+1}: −I, with −Pᵀ for the rotation
        col1 = 12 * j + 6
        for r in range(12):
            if 3 <= r < 6:
                for k in range(3):
                    _put(ab, row0 + r, col1 + 3 + k, -P[k, r - 3])
            else:
                _put(ab, row0 + r, col1 + r, -1.0)


@numba.njit(cache=True)
def update(X: FloatArray, dz: FloatArray, g: float, out: FloatArray) -> None:
    """``out`` = X moved by g·dz (minimal coordinates; rotations on the left)."""
    M = X.shape[0] - 1
    out[:, :] = X
    for r in range(3):
        out[0, 7 + r] += g * dz[r]
        out[0, 10 + r] += g * dz[3 + r]
    phi = np.empty(3)
    dq = np.empty(4)
    q = np.empty(4)
    for j in range(1, M):
        off = 12 * j - 6
        for r in range(3):
            out[j, r] += g * dz[off + r]
            phi[r] = g * dz[off + 3 + r]
            out[j, 7 + r] += g * dz[off + 6 + r]
            out[j, 10 + r] += g * dz[off + 9 + r]
        from_rotvec(phi, dq)
        multiply(dq, X[j, 3:7], q)
        norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        for r in range(4):
            out[j, 3 + r] = q[r] / norm


@dataclass
class Evaluation:
    """At node states X: the segments' ends (segments, END), transfer matrices (or empty),
    the states at every integration step (segments·steps + 1, NODE), the residuals, their
    max norm and the tolerance scale."""

    X: FloatArray
    ends: FloatArray
    G: FloatArray
    samples: FloatArray
    F: FloatArray
    norm: float
    scale: float


def evaluate(X: FloatArray, prob: Problem, jacobian: bool) -> Evaluation:
    """Integrate every segment from X (with transfer matrices if ``jacobian``) and evaluate
    the equations."""
    M = prob.segments
    ends = np.empty((M, END))
    G = np.empty((M if jacobian else 0, 12, 12))
    samples = np.empty((M * prob.steps + 1, NODE))
    a, b, c = RK6
    shoot(X, 1.0 / M, prob.steps, prob.f, prob.kinv, prob.u0, a, b, c, ends, G, samples)
    F = np.empty(prob.unknowns)
    norm, scale = residuals(X, ends, prob.end, F)
    return Evaluation(X, ends, G, samples, F, norm, scale)


def factorize(ev: Evaluation) -> Factor:
    """Band LU of the Newton matrix at ``ev`` (which must carry transfer matrices)."""
    n = ev.F.shape[0]
    ab = np.empty((2 * KL + KU + 1, n), order="F")
    assemble(ev.G, ev.F, ab)
    lu, piv, info = lapack.dgbtrf(ab, KL, KU, overwrite_ab=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular Newton system (zero pivot in column {info - 1})")
    return Factor(lu, piv, ev.G.shape[0])


def _moved(X: FloatArray, dz: FloatArray, g: float) -> FloatArray:
    out = np.empty_like(X)
    update(X, dz, g, out)
    return out


def newton(
    X: FloatArray,
    prob: Problem,
    tol: float,
    max_iterations: int,
    factor: Factor | None = None,
    polish: bool = False,
) -> tuple[Evaluation, int, Factor | None]:
    """Retarded Newton iteration (seed eq. 18) on the multiple-shooting equations from the
    node states X (segments + 1, NODE; node 0 holds the start pose, the last row is not an
    unknown), globalised by the natural monotonicity test (Deuflhard): a step X + g·dz is
    accepted when the simplified Newton correction there, d̄z = −J⁻¹F(X + g·dz) with the same
    factors, is shorter than (1 − g/4)|dz|; otherwise g ∈ (0, 1] is halved. After a full
    step that contracts (|d̄z| ≤ CHORD_CONTRACTION |dz|), d̄z is the next step (a chord step,
    the factors reused, also a warm start's ``factor``); a chord step that does not contract
    is dropped and the Jacobian refreshed. The test is affine invariant: unlike a residual
    norm it does not mistake the badly scaled mix of positions, rotations, forces and
    moments for progress. Converged when max |F| ≤ tol × max(1, largest nondimensional force
    or moment). ``polish``: then up to POLISH_STEPS fresh full steps while they lower the
    residual. Returns the converged evaluation, the iterations and the last factors."""
    ev = evaluate(X, prob, False)
    if factor is not None and factor.segments != prob.segments:
        factor = None
    g = 1.0
    it = 0
    chord: FloatArray | None = None  # the next chord step, if the factors may be reused
    while not ev.norm <= tol * ev.scale:
        if it >= max_iterations:
            raise ConvergenceError("rod3d Newton iteration did not converge", iterations=it, residual=ev.norm)
        it += 1
        try:
            if chord is None and factor is not None and g == 1.0 and it == 1:
                chord = factor.step(ev.F)  # a warm start's factors
            if chord is not None:
                dz, fresh = chord, False
            else:
                ev = evaluate(ev.X, prob, True)
                factor = factorize(ev)
                dz, fresh = factor.step(ev.F), True
            assert factor is not None
            size = float(np.linalg.norm(dz))
            chord = None
            while True:
                trial = evaluate(_moved(ev.X, dz, g), prob, False)
                if trial.norm <= tol * trial.scale:
                    break
                bar = factor.step(trial.F) if math.isfinite(trial.norm) else None
                step_bar = float(np.linalg.norm(bar)) if bar is not None else math.inf
                if not fresh:  # a chord step: kept only if it contracts
                    if step_bar <= CHORD_CONTRACTION * size:
                        chord = bar
                    break
                if step_bar <= (1.0 - 0.25 * g) * size:
                    if g == 1.0 and step_bar <= CHORD_CONTRACTION * size:
                        chord = bar
                    g = min(1.0, 2.0 * g)
                    break
                g *= 0.5
                if g < MIN_RETARDATION:
                    raise ConvergenceError(
                        "rod3d iteration stalled (retardation coefficient below 1e-6)", iterations=it, residual=ev.norm
                    )
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(f"rod3d Newton system is singular ({exc})", iterations=it, residual=ev.norm) from exc
        if not fresh and chord is None and not trial.norm <= tol * trial.scale:
            continue  # the chord step did not contract: refresh the Jacobian at the same point
        ev = trial
    if polish:
        for _ in range(POLISH_STEPS):
            try:
                full = evaluate(ev.X, prob, True)
                factor = factorize(full)
                trial = evaluate(_moved(ev.X, factor.step(full.F), 1.0), prob, False)
            except np.linalg.LinAlgError:
                break
            if not trial.norm < ev.norm:
                break
            ev, it = trial, it + 1
    return ev, it, factor
