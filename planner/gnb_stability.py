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

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dgeqp3, dorgqr, dsyevr

FloatArray = NDArray[np.float64]

GRID = 64
#: Relative size of the Richardson correction above which the finer grids are used.
REFINE = 0.1


@dataclass(frozen=True)
class _Level:
    """The load-free part of the scaled second variation on one grid (see :func:`_level`)."""

    free: NDArray[np.intp]        # node indices of the free unknowns
    T0: FloatArray                # dense tridiagonal, the bending term (scaled by w^(−1/2))
    sw: FloatArray                # √w at the free nodes (w: the nodes' trapezoid weights)
    minus_sw: FloatArray          # −√w
    norm: float                   # Frobenius norm of T0


@lru_cache(maxsize=32)
def _level(s_bytes: bytes, EI_bytes: bytes, step: int, hold_end_heading: bool) -> _Level:
    """Every ``step``-th node of the grid ``s`` (and the last) as a second-variation grid.

    The bending energy Σ EI (δθ_{i+1} − δθ_i)² / h (EI of the element at each interval's
    middle), symmetrically scaled by w^(−1/2), is the tridiagonal T0 on the free nodes
    1 … M − 1 of the M intervals, and M too if the end heading is free. The axial term
    Σ w N δθ² adds N to its diagonal. Cached: the grid is the same solve after solve.
    """
    s, EI_elem = np.frombuffer(s_bytes), np.frombuffer(EI_bytes)
    n = len(EI_elem)
    idx = np.unique(np.concatenate([np.arange(0, n + 1, step), [n]]))
    h = np.diff(s[idx])
    k = EI_elem[np.minimum((idx[:-1] + idx[1:]) // 2, n - 1)] / h
    d = k[:-1] + k[1:]
    w = 0.5 * (h[:-1] + h[1:])
    if not hold_end_heading:
        d = np.append(d, k[-1])
        w = np.append(w, 0.5 * h[-1])
    sw = np.sqrt(w)
    m = len(d)
    T0 = np.zeros((m, m))
    T0.flat[::m + 1] = d / w
    T0.flat[1::m + 1] = T0.flat[m::m + 1] = -k[1:m] / (sw[:-1] * sw[1:])
    return _Level(idx[1:m + 1], T0, sw, -sw, float(np.linalg.norm(T0)))


def _range_basis(C: FloatArray) -> FloatArray:
    """Orthonormal basis of the range of C (m, 2) by column-pivoted Householder QR; a
    column dependent on the other to 1e-12 is dropped (a straight wire: the closure then
    constrains the transverse direction only)."""
    qr, _, tau, _, _ = dgeqp3(C)
    rank = 2 if abs(qr[1, 1]) > 1e-12 * abs(qr[0, 0]) else 1
    return dorgqr(qr, tau)[0][:, :rank]


def _smallest(level: _Level, tangent: FloatArray, axial: FloatArray, axial_max: float,
              hold_end_position: bool) -> float:
    """μ of the finite-difference second variation on one grid (``axial_max`` = max |axial|)."""
    T = level.T0.copy()
    T.flat[::len(T) + 1] += axial[level.free]
    if hold_end_position:
        if len(T) < 3:
            raise ValueError(f"too few elements for the stability check: its coarse grid has {len(T)} "
                             f"free nodes, the end-position constraint needs at least 3 (use at least "
                             f"16 elements, or stability=False)")
        # closure ∫ ν δθ = 0, scaled: Cᵀ δθ̃ = 0 with C = √w (−sin θ, cos θ). With Q an
        # orthonormal basis of range(C) and P = I − QQᵀ, PTP + α QQᵀ has the constrained
        # eigenvalues plus α (once per column of Q); α above ‖T‖ keeps those above the
        # smallest constrained one.
        C = np.empty((len(T), 2), order="F")
        np.multiply(tangent[1, level.free], level.minus_sw, out=C[:, 0])
        np.multiply(tangent[0, level.free], level.sw, out=C[:, 1])
        Q = _range_basis(C)
        G = T @ Q
        B = Q.T @ G
        B.flat[::len(B) + 1] += level.norm + axial_max + 1.0
        T -= Q @ G.T
        T -= (G - Q @ B) @ Q.T
    # T is symmetric: its transpose is the same matrix in LAPACK's (column-major) order
    return float(dsyevr(T.T, compute_v=0, range="I", il=1, iu=1, overwrite_a=1)[0][0])


def stability_margin(s: FloatArray, tangent: FloatArray, axial: FloatArray, EI_elem: FloatArray,
                     hold_end_heading: bool, hold_end_position: bool) -> float:
    """Dimensionless smallest eigenvalue μ L²/EI_mean of the constrained second variation.

    ``s``, ``axial`` are node values (n + 1), ``tangent`` the node tangents (cos θ, sin θ),
    shape (2, n + 1); ``EI_elem`` per element (n).
    μ is computed on about ``GRID/2`` and ``GRID/4`` intervals and Richardson-extrapolated
    (the finite-difference error is O(h²) with an even expansion, so the result is fourth
    order). If the extrapolation changes μ by more than ``REFINE`` of its value (loops,
    folds: margins near zero), it is redone on ``GRID`` and ``GRID/2`` intervals.
    """
    L = float(s[-1] - s[0])
    step = max(1, math.ceil((len(s) - 1) / GRID))
    key = (s.tobytes(), EI_elem.tobytes())
    axial_max = float(np.abs(axial).max())

    def smallest(step: int) -> float:
        return _smallest(_level(*key, step, hold_end_heading), tangent, axial, axial_max, hold_end_position)
    mid = smallest(2 * step)
    coarse = smallest(4 * step)
    mu = (4.0 * mid - coarse) / 3.0
    if abs(mid - coarse) > REFINE * abs(mu):
        fine = smallest(step)
        mu = (4.0 * fine - mid) / 3.0
    return mu * L**2 * len(EI_elem) / float(EI_elem.sum())
