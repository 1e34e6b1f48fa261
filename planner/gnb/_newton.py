"""GNB Newton iteration (seed eq. 18): the discrete TMM equations, their banded Jacobian, and
the retarded Newton loop with chord steps. Nondimensional, like :mod:`planner.gnb._elements`.

Unknowns are ordered node by node (6 per node); the equations are the 3 start conditions,
the 6 residuals of each element in turn, and the 3 end conditions, so the Jacobian has 8
sub- and 8 superdiagonals. It is assembled and factored by the compiled band LU of
:mod:`planner.banded` (O(n)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from planner import banded
from planner.errors import ConvergenceError
from planner.gnb._elements import NSTATE, ElementData, element_equations, jacobian
from planner.types import FloatArray

#: Sub- and superdiagonals of the Newton matrix (the band the compiled LU is built for).
BAND = banded.KL
assert banded.KU == BAND
#: A chord step (reused Jacobian factors) is kept only if it shrinks the residual this much.
CHORD_CONTRACTION = 0.1
#: Fresh Newton steps after convergence when asked to polish.
POLISH_STEPS = 2
#: The states (x, y, θ, m, n_x, n_y = 0 … 5) each end condition fixes, at either end.
END_STATES = {"clamped": np.array([0, 1, 2]), "pinned": np.array([0, 1, 3]), "free": np.array([3, 4, 5])}
#: (start condition, end condition).
Ends = tuple[str, str]


@numba.njit(cache=True)
def _evaluate(
    X: FloatArray,
    h: FloatArray,
    EI: FloatArray,
    c: float,
    f: FloatArray,
    P: float,
    bc: FloatArray,
    start_states: NDArray[np.int64],
    end_states: NDArray[np.int64],
    with_elements: bool,
    F: FloatArray,
) -> tuple[float, float]:
    """Fill F (see :func:`equations`); return max |F| (nan if any is not finite) and the
    size of the terms balanced, max(1, largest nondimensional moment or force)."""
    last = X.shape[0] - 1
    for j in range(3):
        F[j] = X[0, start_states[j]] - bc[j]
        F[3 + NSTATE * last + j] = X[last, end_states[j]] - bc[3 + j]
    if with_elements:
        element_equations(X, h, EI, c, f, P, F, 3, np.empty((0, NSTATE, 2 * NSTATE)), False)
    else:
        F[3 : 3 + NSTATE * last] = 0.0
    norm = 0.0
    for v in F:
        if not math.isfinite(v):
            return math.nan, 1.0
        norm = max(norm, abs(v))
    scale = 1.0
    for i in range(last + 1):
        for k in range(3, NSTATE):
            scale = max(scale, abs(X[i, k]))
    return norm, scale


def equations(
    X: FloatArray, el: ElementData, bc: FloatArray, ends: Ends, elements: bool = True
) -> tuple[FloatArray, float, float]:
    """The discrete equations F (3 start conditions, 6 residuals per element, 3 end
    conditions, ``ends`` naming both; the Newton system's row order), max |F| (nan if not
    finite) and the
    tolerance scale max(1, largest nondimensional moment or force): the residual tolerance
    is relative to the size of the terms balanced.
    ``elements=False``: the element rows are taken as zero (known to hold)."""
    F = np.empty(NSTATE * len(X))
    norm, scale = _evaluate(
        X, el.h, el.EI, el.compliance, el.f, el.P, bc, END_STATES[ends[0]], END_STATES[ends[1]], elements, F
    )
    return F, norm, scale


@numba.njit(cache=True)
def _assemble(J: FloatArray, start_states: NDArray[np.int64], end_states: NDArray[np.int64], rows: FloatArray) -> None:
    """The Newton matrix in :mod:`planner.banded`'s row-compact storage: the identity rows of
    the start conditions (e.g. x, y, θ of node 0), the element blocks J (n, 6, 12) on the
    columns of their two nodes, and the end conditions' identity rows."""
    n = J.shape[0]
    rows[:, :] = 0.0
    for j in range(3):
        rows[j, start_states[j] - j + BAND] = 1.0
    for i in range(n):
        for r in range(NSTATE):
            row = 3 + NSTATE * i + r
            for k in range(2 * NSTATE):
                rows[row, NSTATE * i + k - row + BAND] = J[i, r, k]
    for j in range(3):
        row = 3 + NSTATE * n + j
        rows[row, NSTATE * n + end_states[j] - row + BAND] = 1.0


@dataclass(frozen=True)
class Factor:
    """LU factors of a banded Newton matrix, reusable for chord steps and warm starts."""

    lu: FloatArray
    pivots: NDArray[np.int64]
    elements: int
    ends: Ends

    def step(self, F: FloatArray) -> FloatArray:
        """dz with J dz = −F, shape (elements + 1, 6)."""
        dz = -F
        banded.solve(self.lu, self.pivots, dz)
        if not math.isfinite(float(dz.sum())):
            raise np.linalg.LinAlgError("banded back substitution gave non-finite values")
        return dz.reshape(self.elements + 1, NSTATE)


def factorize(J: FloatArray, ends: Ends) -> Factor:
    """Factor the banded Newton matrix (O(n)) of the element blocks J (n, 6, 12) with the
    boundary conditions ``ends``."""
    n = J.shape[0]
    size = NSTATE * (n + 1)
    rows = np.empty((size, banded.WIDTH))
    _assemble(J, END_STATES[ends[0]], END_STATES[ends[1]], rows)
    pivots = np.empty(size, dtype=np.int64)
    info = banded.factor(rows, pivots)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular Newton system (zero pivot in column {info - 1})")
    return Factor(rows, pivots, n, ends)


def newton(
    X: FloatArray,
    el: ElementData,
    bc: FloatArray,
    ends: Ends,
    tol: float,
    max_iterations: int,
    factor: Factor | None = None,
    elements_hold: bool = False,
    polish: bool = False,
) -> tuple[FloatArray, int, float, Factor | None]:
    """Retarded Newton iteration (seed eq. 18) on the discrete TMM equations, with the
    boundary conditions ``ends`` = (start condition, end condition) and their values ``bc``.

    The step is scaled by g ∈ (0, 1]: halved while the residual does not decrease,
    doubled (up to 1) after each accepted step. The Jacobian's factors are reused (chord
    steps, also from a warm start's ``factor``) while a full step reduces the residual by
    ``CHORD_CONTRACTION``; otherwise the Jacobian is re-evaluated at the current point. The tolerance is
    relative to the largest nondimensional moment/force (at least 1), i.e. to the size of
    the terms balanced (:func:`equations`). ``elements_hold``: the element equations hold at ``X`` to a
    previous solve's tolerance (a warm start): the first step takes only the boundary rows;
    every residual that decides anything afterwards is evaluated in full. ``polish``: after
    convergence, take up to ``POLISH_STEPS`` full Newton steps with a fresh Jacobian while
    they lower the residual (the iteration error then falls to roundoff, far below ``tol``).
    """
    F, norm, scale = equations(X, el, bc, ends, not elements_hold)
    limit = tol * scale
    exact = not elements_hold
    if not exact and norm <= limit:
        F, norm, _ = equations(X, el, bc, ends)
        exact = True
    g = 1.0
    it = 0
    fresh = False  # factor evaluated at the current point?
    while not norm <= limit:
        if it >= max_iterations:
            raise ConvergenceError("GNB Newton iteration did not converge", iterations=it, residual=norm)
        it += 1
        try:
            if factor is None or g < 1.0:  # chord steps only in the full-step phase
                J = jacobian(X, el)
                factor, fresh = factorize(J, ends), True
            dz = factor.step(F)
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(f"GNB Newton system is singular ({exc})", iterations=it, residual=norm) from exc
        while True:
            X_new = X + dz if g == 1.0 else X + g * dz
            F_new, norm_new, scale_new = equations(X_new, el, bc, ends)  # nan compares False
            limit_new = tol * scale_new
            done = norm_new <= limit_new
            if not fresh:  # chord step: keep it only if it contracts
                if not (done or norm_new <= CHORD_CONTRACTION * norm):
                    factor = None
                break
            if done or norm_new < norm:
                g_used, g = g, min(1.0, 2.0 * g)
                break
            g *= 0.5
            if g < 1e-6:
                raise ConvergenceError(
                    "GNB iteration stalled (retardation coefficient below 1e-6)", iterations=it, residual=norm
                )
        if factor is None:  # stale Jacobian: refresh, same point
            if not exact:
                F, norm, _ = equations(X, el, bc, ends)
                exact = True
            continue
        X, F, norm, limit, exact = X_new, F_new, norm_new, limit_new, True
        if fresh and g_used < 1.0:  # still globalising: no chord step next
            factor = None
        fresh = False
    if polish:
        for _ in range(POLISH_STEPS):
            try:
                factor = factorize(jacobian(X, el), ends)
                X_new = X + factor.step(F)
            except np.linalg.LinAlgError:
                break
            F_new, norm_new, _ = equations(X_new, el, bc, ends)
            if not norm_new < norm:
                break
            X, F, norm, it = X_new, F_new, norm_new, it + 1
    return X, it, norm, factor
