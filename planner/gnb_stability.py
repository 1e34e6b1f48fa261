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
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dgeqp3, dorgqr, dsyevr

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


def _range_basis(C: FloatArray) -> FloatArray:
    """Orthonormal basis of the range of C (m, 2) by column-pivoted Householder QR; a
    column dependent on the other to 1e-12 is dropped (a straight wire: the closure then
    constrains the transverse direction only)."""
    qr, _, tau, _, _ = dgeqp3(C)
    rank = 2 if abs(qr[1, 1]) > 1e-12 * abs(qr[0, 0]) else 1
    return dorgqr(qr, tau)[0][:, :rank]


def _smallest(s: FloatArray, theta: FloatArray, axial: FloatArray, EI_elem: FloatArray,
              step: int, hold_end_heading: bool, hold_end_position: bool) -> float:
    """μ of the finite-difference second variation on every ``step``-th node."""
    idx, mid_element = _grid(len(s) - 1, step)
    sg = s[idx]
    h = sg[1:] - sg[:-1]
    k = EI_elem[mid_element] / h
    # stiffness Σ EI (δθ_{i+1} − δθ_i)² / h + Σ w N δθ² (w: the nodes' trapezoid weights),
    # symmetrically scaled by w^(−1/2): tridiagonal T (diagonal d, off-diagonal e) on the
    # free nodes 1 … M − 1 (M intervals), and M too if the end heading is free
    d = k[:-1] + k[1:]
    w = 0.5 * (h[:-1] + h[1:])
    if not hold_end_heading:
        d = np.append(d, k[-1])
        w = np.append(w, 0.5 * h[-1])
    free = idx[1:len(d) + 1]
    d += axial[free] * w
    sw = np.sqrt(w)
    d /= w
    e = -k[1:len(d)] / (sw[:-1] * sw[1:])
    m = len(d)
    T = np.zeros((m, m))
    T.flat[::m + 1] = d
    T.flat[1::m + 1] = e
    T.flat[m::m + 1] = e
    if hold_end_position:
        # closure ∫ ν δθ = 0, scaled: Cᵀ δθ̃ = 0 with C = √w (−sin θ, cos θ). With Q an
        # orthonormal basis of range(C) and P = I − QQᵀ, PTP + α QQᵀ has the constrained
        # eigenvalues plus α (once per column of Q); α above ‖T‖_F keeps those above the
        # smallest constrained one.
        th = theta[free]
        C = np.empty((m, 2), order="F")
        np.multiply(-np.sin(th), sw, out=C[:, 0])
        np.multiply(np.cos(th), sw, out=C[:, 1])
        Q = _range_basis(C)
        G = T @ Q
        B = Q.T @ G
        B.flat[::len(B) + 1] += math.sqrt(d @ d + 2.0 * (e @ e)) + 1.0
        T -= Q @ G.T
        T -= (G - Q @ B) @ Q.T
    return float(dsyevr(T, compute_v=0, range="I", il=1, iu=1)[0][0])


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
    return mu * L**2 * len(EI_elem) / float(EI_elem.sum())
