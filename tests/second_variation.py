"""Independent reference for the GNB stability margin: the second variation of a shooting
solution (tests/rod_shooting.py), discretised by linear finite elements on a fine grid.

This module does not import :mod:`planner` (nor any of its helpers). For an inextensible
rod under dead loads with axial force N = n·t, the second variation about an equilibrium is

    Q[η] = ∫ (EI η'² + N η²) ds,   η = δθ,

with η(0) = 0 at a clamped start, η(L) = 0 at a clamped end, and the linearised closure
∫ ν η ds = 0 (ν = (−sin θ, cos θ)) when the end position is held. The margin is the
smallest eigenvalue μ of Q against ∫ η² ds on that space, as μ L² / EI_mean.

Discretisation (Galerkin, not the planner's finite differences): piecewise-linear η on the
solution's sample grid, the stiffness EI/h per interval (EI of the interval, so a
piecewise-constant profile is exact when its steps are grid nodes), N linear on each
interval and integrated exactly against η², the consistent mass matrix, and the closure
columns ∫ ν φ_i ds with ν linear on each interval. The generalised eigenproblem with the
constraints as a bordered system is solved by shift-invert Lanczos (ARPACK through
``scipy.sparse.linalg.eigsh``) from a shift below the whole spectrum (min N minus a
margin: Q[η] ≥ min N ∫η²), so the eigenvalue found is the smallest. The error is O(h²)
with an even expansion: the grid and every other node of it give a Richardson value and an
estimate of its own error.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh


def _smallest(
    s: np.ndarray,
    theta: np.ndarray,
    N: np.ndarray,
    EI: np.ndarray,
    clamped_start: bool,
    clamped_end: bool,
    held_end: bool,
) -> float:
    """Smallest constrained eigenvalue on the grid ``s`` (EI per interval)."""
    h = np.diff(s)
    m = len(s)
    i = np.arange(m - 1)
    k = EI / h
    rows = np.concatenate([i, i + 1, i, i + 1])
    cols = np.concatenate([i, i + 1, i + 1, i])
    Na, Nb = N[:-1], N[1:]
    K = sp.coo_matrix((np.concatenate([k, k, -k, -k]), (rows, cols)), shape=(m, m))
    G = sp.coo_matrix(
        (np.concatenate([h * (3 * Na + Nb), h * (Na + 3 * Nb), h * (Na + Nb), h * (Na + Nb)]) / 12, (rows, cols)),
        shape=(m, m),
    )
    mass = sp.coo_matrix((np.concatenate([2 * h, 2 * h, h, h]) / 6, (rows, cols)), shape=(m, m)).tocsr()
    free = np.arange(1 if clamped_start else 0, m - 1 if clamped_end else m)
    A, M = (K + G).tocsr()[free][:, free], mass[free][:, free]
    if held_end:
        columns: list[np.ndarray] = []
        for nu in (-np.sin(theta), np.cos(theta)):
            c = (mass @ nu)[free]  # ∫ ν φ_i ds, ν linear per interval
            for q in columns:
                c = c - (q @ c) * q
            if np.linalg.norm(c) > 1e-9 * np.sqrt(s[-1] - s[0]):
                columns.append(c / np.linalg.norm(c))
        C = sp.csr_matrix(np.column_stack(columns))
        r = C.shape[1]
        A = sp.bmat([[A, C], [C.T, None]]).tocsc()
        M = sp.bmat([[M, None], [None, sp.csr_matrix((r, r))]]).tocsc()
    L = s[-1] - s[0]
    shift = float(N.min()) - 10.0 * float(EI.max()) / L**2 - 0.01 * abs(float(N.min()))
    values = eigsh(A, k=1, M=M, sigma=shift, which="LM", return_eigenvectors=False, tol=1e-13)
    return float(values[0])


def margin(
    s: np.ndarray,
    theta: np.ndarray,
    nx: np.ndarray,
    ny: np.ndarray,
    EI: float | np.ndarray,
    clamped_start: bool = True,
    end: str = "clamped",
) -> tuple[float, float]:
    """Grid-converged margin μ L²/EI_mean of the constrained second variation and the
    estimate of its own discretisation error, from samples of a solution at the (uniform)
    arc lengths ``s`` (an even number of intervals; ``EI`` a number or one value per equal
    segment, each segment a whole number of pairs of intervals). ``end``: "clamped",
    "pinned" or "free"."""
    intervals = len(s) - 1
    EIs = np.atleast_1d(np.asarray(EI, float))
    per = intervals // len(EIs)
    if intervals % (2 * len(EIs)):
        raise ValueError("every EI segment must hold a whole number of pairs of grid intervals")
    EI_interval = np.repeat(EIs, per)
    N = nx * np.cos(theta) + ny * np.sin(theta)
    flags = (clamped_start, end == "clamped", end != "free")
    fine = _smallest(s, theta, N, EI_interval, *flags)
    coarse = _smallest(s[::2], theta[::2], N[::2], EI_interval[::2], *flags)
    L = s[-1] - s[0]
    scale = L**2 / float(np.mean(EIs))
    return (4 * fine - coarse) / 3 * scale, abs(fine - coarse) / 3 * scale
