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
unstable; μ → 0 at folds and bifurcations. A normal pressure is a follower load; with
both end positions held it is conservative (potential −P × the area against the chord) and
its load stiffness is added (:func:`_follower_pressure`, a dense term: that grid's
eigenvalue is then found densely); with a free end it is not conservative, and the verdict
treats the pressure forces as fixed in direction.

On a grid the second variation is the symmetric tridiagonal T (bending, scaled by the
trapezoid weights, with N on its diagonal) restricted to the complement of the closure
constraint's columns Q (orthonormal, rank r ≤ 2). Its smallest eigenvalue is found by
bisection on the count of constrained eigenvalues below σ, which by the inertia of the
bordered matrix [[T − σI, Q], [Qᵀ, 0]] (Haynsworth; Gould 1985) is

    neg(T − σI) + neg(−Qᵀ (T − σI)⁻¹ Q) − r,

both terms from one LDLᵀ factorisation of the tridiagonal T − σI (O(m) per count;
compiled with numba).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numba
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

GRID = 64
#: Relative size of the Richardson correction above which the finer grids are used.
REFINE = 0.1
#: Bisection stops when the bracket is this many units of roundoff of ‖T‖ wide.
_ROUNDOFF_WIDTHS = 4.0
#: Pivots of T − σI below this fraction of ‖T‖ count as zero (σ on a pole of S(σ)) …
_GUARD = 1e-12
#: … and the bisection point is moved (within the bracket) up to this many times.
_NUDGES = 4


@numba.njit(cache=True)
def _grid(s: FloatArray, theta: FloatArray, axial: FloatArray, EI_elem: FloatArray, idx: NDArray[np.intp],
          hold_end_heading: bool) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The nodes ``idx`` (:func:`_grid_nodes`) of the node grid ``s`` as a second-variation grid.

    Returns the diagonal ``a`` and off-diagonal ``b`` of T and the two closure columns
    √w (−sin θ, cos θ) at the free nodes 1 … M − 1 of the M intervals (and M if the end
    heading is free). The bending energy Σ EI (δθ_{j+1} − δθ_j)² / h_j uses the EI of the
    element at each interval's middle; the axial term Σ w N δθ² adds N to the diagonal;
    both are scaled symmetrically by w^(−1/2) (w: the nodes' trapezoid weights).
    """
    n = len(EI_elem)
    M = len(idx) - 1
    k = np.empty(M)
    h = np.empty(M)
    for j in range(M):
        lo, hi = idx[j], idx[j + 1]
        h[j] = s[hi] - s[lo]
        k[j] = EI_elem[min((lo + hi) // 2, n - 1)] / h[j]
    m = M if not hold_end_heading else M - 1
    a, b, C0, C1 = np.empty(m), np.empty(max(m - 1, 0)), np.empty(m), np.empty(m)
    sw_prev = 0.0
    for i in range(m):
        node = idx[i + 1]
        if i < M - 1:
            d, w = k[i] + k[i + 1], 0.5 * (h[i] + h[i + 1])
        else:                                        # the free end heading
            d, w = k[i], 0.5 * h[i]
        sw = math.sqrt(w)
        a[i] = d / w + axial[node]
        if i > 0:
            b[i - 1] = -k[i] / (sw_prev * sw)
        C0[i] = -math.sin(theta[node]) * sw
        C1[i] = math.cos(theta[node]) * sw
        sw_prev = sw
    return a, b, C0, C1


@numba.njit(cache=True)
def _orthonormal(C0: FloatArray, C1: FloatArray) -> tuple[FloatArray, FloatArray, int]:
    """Orthonormal basis (q0, q1) of span(C0, C1) and its rank r: Gram–Schmidt (twice) with
    the longer column first; the other is dropped if its remainder is below 1e-12 of the
    first (a straight wire: the closure then constrains the transverse direction only)."""
    n0, n1 = math.sqrt(np.dot(C0, C0)), math.sqrt(np.dot(C1, C1))
    first, other = (C0, C1) if n0 >= n1 else (C1, C0)
    big = max(n0, n1)
    q0 = first / big
    q1 = other - np.dot(q0, other) * q0
    q1 -= np.dot(q0, q1) * q0
    rest = math.sqrt(np.dot(q1, q1))
    if not rest > 1e-12 * big:
        return q0, q1, 1
    return q0, q1 / rest, 2


@numba.njit(cache=True)
def _count_below(sigma: float, a: FloatArray, b: FloatArray, q0: FloatArray, q1: FloatArray, r: int,
                 guard: float) -> tuple[int, bool]:
    """Number of eigenvalues below σ of T restricted to the complement of span(q0[, q1])
    (r = 0: of T itself), and whether a pivot fell below ``guard``. One pass of the LDLᵀ
    factorisation of T − σI, which also gives S = Qᵀ (T − σ)⁻¹ Q = Σ z zᵀ / d with L z = q.
    A pivot below ``guard`` (σ at or next to an eigenvalue of a leading block of T) is set
    to ±guard: the count is then that of T perturbed by at most 2·guard on the diagonal."""
    near_singular = False
    neg = 0
    d = 1.0
    z0 = z1 = 0.0
    s00 = s01 = s11 = 0.0
    for i in range(len(a)):
        di = a[i] - sigma
        y0, y1 = q0[i], q1[i]
        if i > 0:
            li = b[i - 1] / d
            di -= li * b[i - 1]
            y0 -= li * z0
            y1 -= li * z1
        if abs(di) < guard:
            di = guard if di > 0.0 else -guard
            near_singular = True
        if di < 0.0:
            neg += 1
        inv = 1.0 / di
        s00 += y0 * y0 * inv
        s01 += y0 * y1 * inv
        s11 += y1 * y1 * inv
        d, z0, z1 = di, y0, y1
    if r == 0:
        return neg, near_singular
    # negative eigenvalues of −S
    if r == 1:
        return neg + (1 if s00 > 0.0 else 0) - 1, near_singular
    det = s00 * s11 - s01 * s01
    tr = s00 + s11
    if det < 0.0:
        neg_s = 1
    elif det > 0.0:
        neg_s = 2 if tr > 0.0 else 0
    else:                                            # one eigenvalue zero, the other −tr
        neg_s = 1 if tr > 0.0 else 0
    return neg + neg_s - 2, near_singular


@numba.njit(cache=True)
def _smallest(a: FloatArray, b: FloatArray, C0: FloatArray, C1: FloatArray, hold_end_position: bool) -> float:
    """Smallest eigenvalue of T (diagonal a, off-diagonal b), restricted to the complement of
    the closure columns if ``hold_end_position``: bisection inside T's Gershgorin interval."""
    m = len(a)
    lo, hi = np.inf, -np.inf
    for i in range(m):
        rad = (abs(b[i - 1]) if i > 0 else 0.0) + (abs(b[i]) if i < m - 1 else 0.0)
        lo, hi = min(lo, a[i] - rad), max(hi, a[i] + rad)
    norm = max(abs(lo), abs(hi), np.finfo(np.float64).tiny)
    guard = _GUARD * norm
    if hold_end_position:
        q0, q1, r = _orthonormal(C0, C1)
    else:
        q0, q1, r = C0, C1, 0
    hi += 1e-12 * norm
    lo -= 1e-12 * norm
    width = _ROUNDOFF_WIDTHS * np.finfo(np.float64).eps * norm
    while hi - lo > width:
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:                        # the bracket is down to adjacent doubles
            break
        count, near_singular = _count_below(mid, a, b, q0, q1, r, guard)
        nudge = 0
        while near_singular and nudge < _NUDGES:      # step off a pole of (T − σ)⁻¹
            nudge += 1
            trial = lo + (hi - lo) * (0.5 + 0.1 * nudge)
            if not lo < trial < hi:                  # (rounds onto an end: keep mid, so the
                break                                #  bracket still shrinks)
            mid = trial
            count, near_singular = _count_below(mid, a, b, q0, q1, r, guard)
        if count >= 1:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _follower_pressure(s: FloatArray, theta: FloatArray, x: FloatArray, y: FloatArray, idx: NDArray[np.intp],
                       m: int, pressure: float) -> FloatArray:
    """The load-stiffness term of a normal pressure P on the grid of :func:`_grid` (its m
    free nodes, scaled like T): the second variation of its potential −P·A minus that of
    the same forces held fixed in direction (which T already has through N).

    With both end positions held, uniform pressure does the work P·δA (A = ½∫ r × t ds, the
    area swept against the chord), so it is conservative. For δθ = η, the positions vary by
    r₁ = ∫₀^s η ν and r₂ = −½∫₀^s η² t, and

        δ²(−P A) − δ²(dead) = −P ∫ [−½ η² r × t + η r₁ × ν + r₂ × t] ds − 2P ∫ ν · r₂ ds
                              − ½P ∫ η² r_L × t ds,

    the last term because the end force conjugate to this A is n(L) − ½P R90 r_L, not n(L)
    (A's first variation has the boundary term ½ r_L × δr(L)); with r measured from r_L it
    merges into the first. A dense quadratic form in η (r₁ couples every node with those
    before it), integrated by the trapezoid rule on the grid like the rest of δ²Π.
    """
    sg, th = s[idx], theta[idx]
    h = np.diff(sg)
    W = np.zeros(len(idx))                        # trapezoid weights of ∫ ds
    W[:-1] += 0.5 * h
    W[1:] += 0.5 * h
    # B[i, j]: weight of node j in the cumulative trapezoid ∫₀^{s_i}
    i, j = np.indices((len(idx), len(idx)))
    hj = np.append(h, 0.0)
    hjm = np.concatenate([[0.0], h])
    B = 0.5 * (np.where(j < i, hj[j], 0.0) + np.where((j >= 1) & (j <= i), hjm[j], 0.0))
    sin_ij = np.sin(th[:, None] - th[None, :])                          # sin(θ_i − θ_j)
    cross = (x[idx] - x[-1]) * np.sin(th) - (y[idx] - y[-1]) * np.cos(th)    # (r − r_L) × t
    diag = 0.5 * pressure * W * cross - 0.5 * pressure * np.einsum("k,ki,ki->i", W, B, sin_ij)
    coupled = W[:, None] * B * sin_ij                                     # ∫ η r₁ × ν
    D = np.diag(diag) - 0.5 * pressure * (coupled + coupled.T)
    free = np.arange(1, m + 1)
    return D[np.ix_(free, free)] / np.sqrt(np.outer(W[free], W[free]))


def _dense_smallest(a: FloatArray, b: FloatArray, extra: FloatArray, C0: FloatArray, C1: FloatArray) -> float:
    """Smallest eigenvalue of the dense T + extra restricted to the complement of the closure
    columns: of PTP + α QQᵀ (P = I − QQᵀ, α above ‖T‖, so the eigenvalues α stay on top)."""
    T = np.diag(a) + np.diag(b, 1) + np.diag(b, -1) + extra
    q0, q1, r = _orthonormal(C0, C1)
    Q = np.column_stack([q0, q1])[:, :r]
    G = T @ Q
    alpha = float(np.linalg.norm(T)) + 1.0
    M = T - Q @ G.T - (G - Q @ (Q.T @ G + alpha * np.eye(r))) @ Q.T
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])


@lru_cache(maxsize=64)
def _grid_nodes(n: int, step: int) -> NDArray[np.intp]:
    """Every ``step``-th of the n + 1 element nodes, and the last (cached: the same few grids
    serve solve after solve; read-only)."""
    idx = np.append(np.arange(0, n, step), n)
    idx.setflags(write=False)
    return idx


def _grid_value(s: FloatArray, theta: FloatArray, axial: FloatArray, EI_elem: FloatArray, step: int,
                hold_end_heading: bool, hold_end_position: bool, x: FloatArray, y: FloatArray,
                pressure: float) -> float:
    idx = _grid_nodes(len(EI_elem), step)
    a, b, C0, C1 = _grid(s, theta, axial, EI_elem, idx, hold_end_heading)
    if hold_end_position and len(a) < 3:
        raise ValueError(f"too few elements for the stability check: its coarse grid has {len(a)} "
                         f"free nodes, the end-position constraint needs at least 3 (use at least "
                         f"16 elements, or stability=False)")
    if pressure and hold_end_position:
        return _dense_smallest(a, b, _follower_pressure(s, theta, x, y, idx, len(a), pressure), C0, C1)
    return float(_smallest(a, b, C0, C1, hold_end_position))


def stability_margin(s: FloatArray, theta: FloatArray, nx: FloatArray, ny: FloatArray, EI_elem: FloatArray,
                     hold_end_heading: bool, hold_end_position: bool, x: FloatArray | None = None,
                     y: FloatArray | None = None, pressure: float = 0.0) -> float:
    """Dimensionless smallest eigenvalue μ L²/EI_mean of the constrained second variation.

    ``s``, ``theta``, ``nx``, ``ny``: node arc lengths, headings and internal forces
    (n + 1 each); ``EI_elem`` per element (n). ``pressure`` (with the node positions ``x``,
    ``y`` from the start): a normal pressure's load stiffness is included when the end
    position is held (the load is then conservative); for a free end it is not (the verdict
    treats the pressure forces as fixed in direction).
    μ is computed on about ``GRID/2`` and ``GRID/4`` intervals and Richardson-extrapolated
    (the finite-difference error is O(h²) with an even expansion, so the result is fourth
    order). If the extrapolation changes μ by more than ``REFINE`` of its value (loops,
    folds: margins near zero), it is redone on ``GRID`` and ``GRID/2`` intervals.
    """
    L = float(s[-1] - s[0])
    step = max(1, math.ceil((len(s) - 1) / GRID))
    axial = nx * np.cos(theta) + ny * np.sin(theta)

    if pressure and hold_end_position and (x is None or y is None):
        raise ValueError("the pressure term of the stability check needs the node positions x, y")

    def smallest(step: int) -> float:
        return _grid_value(s, theta, axial, EI_elem, step, hold_end_heading, hold_end_position, x, y,  # type: ignore[arg-type]
                           pressure)
    mid = smallest(2 * step)
    coarse = smallest(4 * step)
    mu = (4.0 * mid - coarse) / 3.0
    if abs(mid - coarse) > REFINE * abs(mu):
        fine = smallest(step)
        mu = (4.0 * fine - mid) / 3.0
    return mu * L**2 * len(EI_elem) / float(EI_elem.sum())
