"""Stability of a GNB equilibrium: sign of the second variation of the total potential.

For an inextensible rod under dead loads, with internal force n(s) and axial force
N = n·t, the second variation about an equilibrium is (perturbing the heading by δθ)

    δ²Π = ∫ [EI δθ'² + N δθ²] ds,

over δθ with δθ(0) = 0 (clamped start), δθ(L) = 0 if the end heading is held, and
∫ ν δθ ds = 0 if the end position is held (the linearised closure). The equilibrium is
stable iff δ²Π > 0 on that space — equivalently (Bretl & McCarthy) there is no conjugate
point. The criterion value is the smallest Rayleigh quotient

    μ = min δ²Π / ∫ δθ² ds, reported dimensionless as μ L² / EI_mean,

computed from a finite-difference discretisation (second order) on two grids of at most
``GRID`` intervals, Richardson-extrapolated (fourth order). μ > 0: stable; μ < 0:
unstable; μ → 0 at folds and bifurcations. Pressure
loads are follower loads; their load-stiffness term is not included (see docs/gnb.md).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dsyevr

FloatArray = NDArray[np.float64]

GRID = 64
#: Relative size of the Richardson correction above which the finer grids are used.
REFINE = 0.1


@lru_cache(maxsize=16)
def _grid(n: int, step: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Every ``step``-th node of n elements (and the last), and the element at each
    coarse interval's middle."""
    idx = np.unique(np.concatenate([np.arange(0, n + 1, step), [n]]))
    return idx, np.minimum((idx[:-1] + idx[1:]) // 2, n - 1)


def _smallest(s: FloatArray, theta: FloatArray, axial: FloatArray, EI_elem: FloatArray,
              step: int, hold_end_heading: bool, hold_end_position: bool) -> float:
    """μ of the finite-difference second variation on every ``step``-th node."""
    idx, mid_element = _grid(len(s) - 1, step)
    sg, th, N = s[idx], theta[idx], axial[idx]
    EI = EI_elem[mid_element]
    h = np.diff(sg)
    w = np.zeros(len(sg))
    w[:-1] += 0.5 * h
    w[1:] += 0.5 * h
    # stiffness Σ EI (δθ_{i+1} − δθ_i)² / h + Σ w N δθ², symmetrically scaled by w^(−1/2):
    # tridiagonal with diagonal d and off-diagonal e on the free nodes
    k = EI / h
    d = np.concatenate([k, [0.0]]) + np.concatenate([[0.0], k]) + w * N
    last = len(sg) - 1 if hold_end_heading else len(sg)
    winv = 1.0 / np.sqrt(w[1:last])
    d = d[1:last] * winv**2
    e = -k[1:last - 1] * winv[:-1] * winv[1:] if last - 1 > 1 else np.zeros(0)
    if hold_end_position:
        C = np.stack([-np.sin(th[1:last]), np.cos(th[1:last])]) * w[1:last] * winv
        Z = np.linalg.qr(C.T, mode="complete")[0][:, 2:]          # null space of C
        KZ = d[:, None] * Z
        KZ[:-1] += e[:, None] * Z[1:]
        KZ[1:] += e[:, None] * Z[:-1]
        K = Z.T @ KZ
    else:
        K = np.diag(d) + np.diag(e, 1) + np.diag(e, -1)
    return float(dsyevr(K, compute_v=0, range="I", il=1, iu=1)[0][0])


def stability_margin(s: FloatArray, theta: FloatArray, axial: FloatArray, EI_elem: FloatArray,
                     hold_end_heading: bool, hold_end_position: bool) -> float:
    """Dimensionless smallest eigenvalue μ L²/EI_mean of the constrained second variation.

    ``s``, ``theta``, ``axial`` are node values (n + 1); ``EI_elem`` per element (n).
    μ is computed on about ``GRID/2`` and ``GRID/4`` intervals and Richardson-extrapolated
    (the finite-difference error is O(h²) with an even expansion, so the result is fourth
    order). If the extrapolation changes μ by more than ``REFINE`` of its value (loops,
    folds: margins near zero), it is redone on ``GRID`` and ``GRID/2`` intervals.
    """
    L = float(s[-1] - s[0])
    n = len(s) - 1
    step = max(1, int(np.ceil(n / GRID)))
    args = (s, theta, axial, EI_elem)
    mid = _smallest(*args, 2 * step, hold_end_heading, hold_end_position)
    coarse = _smallest(*args, 4 * step, hold_end_heading, hold_end_position)
    mu = (4.0 * mid - coarse) / 3.0
    if abs(mid - coarse) > REFINE * abs(mu):
        fine = _smallest(*args, step, hold_end_heading, hold_end_position)
        mu = (4.0 * fine - mid) / 3.0
    return mu * L**2 / float(np.mean(EI_elem))
