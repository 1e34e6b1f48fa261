"""Stability of a clamped–clamped 3D rod: the sign of the second variation of the potential.

Perturb the rotations on the left, R → exp(εη̂) R (η(s) a world rotation vector), with the
position following from r' = d1 and the end position held. For an inextensible,
unshearable rod under dead loads, with internal force n and moment m, the Lagrangian's
second variation on the linearised constraint is (derivation in ``docs/rod3d.md``)

    δ²Π = ∫ [ η'ᵀ K_w η' − m · (η × η') + (n·d1) |η|² − (n·η)(d1·η) ] ds,
    K_w = R K Rᵀ,   η(0) = η(L) = 0,   ∫ η × d1 ds = 0   (the end position held).

For a planar wire (η = δθ e_z) it is GNB's ∫ EI δθ'² + N δθ²; the out-of-plane and twist
perturbations (η in the plane) decouple from it, so the 3D margin is the lesser of the planar
one and theirs. The margin is the smallest constrained Rayleigh quotient μ = min δ²Π / ∫|η|² ds,
reported as μ L²/EI_z (nondimensional; > 0 stable).

*Discretisation.* Linear elements on a uniform grid of n intervals (h = 1/n): on each
interval K_w and m at its midpoint (η' = Δη/h, and −m·(η×η') integrates to −m·(η_i × η_{i+1})),
the n-terms and the mass lumped at the nodes (trapezoid), the constraint by the trapezoid
rule. The error is O(h²) with an even expansion; two grids (n and n/2 intervals) give the
Richardson value (4μ_n − μ_{n/2})/3 and the error estimate |μ_n − μ_{n/2}|/3, as GNB does.

*Eigenvalue.* The matrix is block tridiagonal (3 × 3 blocks). The number of constrained
eigenvalues below σ is, by the inertia of the bordered matrix [[A − σI, Q], [Qᵀ, 0]]
(Haynsworth), neg(A − σI) + pos(Qᵀ(A − σI)⁻¹Q) − rank Q with Q the constraint's orthonormal
columns: one block LDLᵀ pass, the inertia of each 3 × 3 pivot from the signs of its
characteristic polynomial's coefficients (Descartes' rule is exact for real roots). The
same pass gives log|det| of the bordered matrix. The smallest eigenvalue is bracketed from
below by μ ≥ −(max|m|²/(4 k_min) + max|n|) (the gyroscopic term against the bending one)
and from above by the Rayleigh quotient of the lowest pure-twist mode (η ∥ d1 meets the
constraint), then found by regula falsi (Illinois) on the determinant once the bracket holds
it alone (count 1 at its top), by bisection on the count otherwise (a double eigenvalue).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.rod3d._model import Rod
from planner.rod3d._newton import Problem
from planner.rod3d._sampling import refine
from planner.types import FloatArray

#: The stability grids: this many parts of every integration step (the fine grid has half as
#: many intervals, the coarse one a quarter).
REFINE = 4
#: The search stops when the bracket is this narrow relative to max(1, |μ|).
TOLERANCE = 1e-10
#: Most counting passes per eigenvalue.
MAX_PASSES = 200
#: Constraint columns shorter than this (relative) after orthogonalisation are dropped
#: (a straight rod's axial component of ∫ η × d1 is identically zero).
RANK_TOL = 1e-9


@numba.njit(cache=True)
def _sign_changes(c0: float, c1: float, c2: float, c3: float) -> int:
    """Sign changes in the sequence (c0, c1, c2, c3), zeros skipped."""
    count = 0
    prev = c0
    for c in (c1, c2, c3):
        if c != 0.0:
            if (c > 0.0) != (prev > 0.0):
                count += 1
            prev = c
    return count


@numba.njit(cache=True)
def _inverse(D: FloatArray, out: FloatArray) -> float:
    """out = D⁻¹ (3 × 3 by cofactors); returns det D (out untouched when it is 0: the callers
    treat a zero determinant as a point of the spectrum, and a compiled 1/0 would raise)."""
    c00 = D[1, 1] * D[2, 2] - D[1, 2] * D[2, 1]
    c01 = D[1, 2] * D[2, 0] - D[1, 0] * D[2, 2]
    c02 = D[1, 0] * D[2, 1] - D[1, 1] * D[2, 0]
    det = D[0, 0] * c00 + D[0, 1] * c01 + D[0, 2] * c02
    if det == 0.0:
        return det
    inv = 1.0 / det
    out[0, 0] = c00 * inv
    out[1, 0] = c01 * inv
    out[2, 0] = c02 * inv
    out[0, 1] = (D[0, 2] * D[2, 1] - D[0, 1] * D[2, 2]) * inv
    out[1, 1] = (D[0, 0] * D[2, 2] - D[0, 2] * D[2, 0]) * inv
    out[2, 1] = (D[0, 1] * D[2, 0] - D[0, 0] * D[2, 1]) * inv
    out[0, 2] = (D[0, 1] * D[1, 2] - D[0, 2] * D[1, 1]) * inv
    out[1, 2] = (D[0, 2] * D[1, 0] - D[0, 0] * D[1, 2]) * inv
    out[2, 2] = (D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0]) * inv
    return det


@numba.njit(cache=True)
def _negatives(D: FloatArray) -> int:
    """Negative eigenvalues of the symmetric 3 × 3 D: the positive roots of det(λI + D)."""
    t = D[0, 0] + D[1, 1] + D[2, 2]
    c = (D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0]) + (D[0, 0] * D[2, 2] - D[0, 2] * D[2, 0])
    c += D[1, 1] * D[2, 2] - D[1, 2] * D[2, 1]
    d = (
        D[0, 0] * (D[1, 1] * D[2, 2] - D[1, 2] * D[2, 1])
        - D[0, 1] * (D[1, 0] * D[2, 2] - D[1, 2] * D[2, 0])
        + D[0, 2] * (D[1, 0] * D[2, 1] - D[1, 1] * D[2, 0])
    )
    return _sign_changes(1.0, t, c, d)


@numba.njit(cache=True)
def _positives_small(S: FloatArray, r: int) -> int:
    """Positive eigenvalues of the symmetric r × r (r ≤ 3) leading block of S."""
    if r == 0:
        return 0
    if r == 1:
        return 1 if S[0, 0] > 0.0 else 0
    if r == 2:
        # roots of λ² − tλ + d
        return _sign_changes(1.0, -(S[0, 0] + S[1, 1]), S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0], 0.0)
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = -S[i, j]
    return _negatives(M)


@numba.njit(cache=True)
def count(diag: FloatArray, off: FloatArray, Q: FloatArray, r: int, sigma: float) -> tuple[int, float]:
    """Constrained eigenvalues below ``sigma`` of the block tridiagonal matrix (diagonal
    blocks ``diag`` (n, 3, 3), ``off[i]`` the block (i, i + 1)) on the complement of the
    first ``r`` orthonormal columns of ``Q`` (n, 3, 3: node i's rows), and log|det| of the
    bordered matrix (nan when a pivot block is singular)."""
    n = diag.shape[0]
    D = np.empty((3, 3))
    Dinv = np.empty((3, 3))
    Lk = np.empty((3, 3))
    Z = np.empty((3, 3))
    Znew = np.empty((3, 3))
    S = np.zeros((3, 3))
    negative = 0
    logdet = 0.0
    for i in range(n):
        for a in range(3):
            for b in range(3):
                D[a, b] = diag[i, a, b]
            D[a, a] -= sigma
        if i == 0:
            for a in range(3):
                for b in range(r):
                    Z[a, b] = Q[0, a, b]
        else:
            # L = A_{i,i-1} D_{i-1}⁻¹ with A_{i,i-1} = off[i-1]ᵀ
            for a in range(3):
                for b in range(3):
                    Lk[a, b] = (
                        off[i - 1, 0, a] * Dinv[0, b] + off[i - 1, 1, a] * Dinv[1, b] + off[i - 1, 2, a] * Dinv[2, b]
                    )
            for a in range(3):
                for b in range(a, 3):
                    v = Lk[a, 0] * off[i - 1, 0, b] + Lk[a, 1] * off[i - 1, 1, b] + Lk[a, 2] * off[i - 1, 2, b]
                    D[a, b] -= v
                    if b != a:
                        D[b, a] = D[a, b]
            for a in range(3):
                for b in range(r):
                    Znew[a, b] = Q[i, a, b] - (Lk[a, 0] * Z[0, b] + Lk[a, 1] * Z[1, b] + Lk[a, 2] * Z[2, b])
            for a in range(3):
                for b in range(r):
                    Z[a, b] = Znew[a, b]
        negative += _negatives(D)
        det = _inverse(D, Dinv)
        if det == 0.0 or not math.isfinite(det):
            return negative, math.nan
        logdet += math.log(abs(det))
        # S += Zᵀ D⁻¹ Z
        for a in range(r):
            for b in range(r):
                acc = 0.0
                for p in range(3):
                    acc += Z[p, a] * (Dinv[p, 0] * Z[0, b] + Dinv[p, 1] * Z[1, b] + Dinv[p, 2] * Z[2, b])
                S[a, b] += acc
    positive = _positives_small(S, r)
    if r == 1:
        sdet = S[0, 0]
    elif r == 2:
        sdet = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    elif r == 3:
        sdet = _inverse(S, Dinv)
    else:
        sdet = 1.0
    if sdet == 0.0:
        return negative + positive - r, math.nan
    return negative + positive - r, logdet + math.log(abs(sdet))


@numba.njit(cache=True)
def smallest(diag: FloatArray, off: FloatArray, Q: FloatArray, r: int, lo: float, hi: float) -> float:
    """The smallest constrained eigenvalue (see :func:`count`) from the bracket guess
    [lo, hi]: lo is lowered until count(lo) = 0 and hi raised until count(hi) ≥ 1 (each by
    a doubling step), then the bracket is narrowed to TOLERANCE."""
    step = max(hi - lo, 1e-6 * max(1.0, abs(lo)))
    k_lo, l_lo = count(diag, off, Q, r, lo)
    passes = 1
    while k_lo > 0 and passes < MAX_PASSES:
        hi, lo, step = lo, lo - step, 2.0 * step
        k_lo, l_lo = count(diag, off, Q, r, lo)
        passes += 1
    k_hi, l_hi = count(diag, off, Q, r, hi)
    passes += 1
    step = max(hi - lo, 1e-6 * max(1.0, abs(hi)))
    while k_hi == 0 and passes < MAX_PASSES:
        lo, l_lo, hi, step = hi, l_hi, hi + step, 2.0 * step
        k_hi, l_hi = count(diag, off, Q, r, hi)
        passes += 1
    side = 0  # Illinois: which end was replaced last (−1 lo, +1 hi)
    while passes < MAX_PASSES and hi - lo > TOLERANCE * max(1.0, abs(lo), abs(hi)):
        x = 0.5 * (lo + hi)
        if k_hi == 1 and math.isfinite(l_lo) and math.isfinite(l_hi):
            # regula falsi on the determinant, + at lo and − at hi
            e = min(max(l_lo - l_hi, -700.0), 700.0)
            falsi = hi - (hi - lo) / (1.0 + math.exp(e))
            if lo < falsi < hi:
                x = falsi
        k, lx = count(diag, off, Q, r, x)
        passes += 1
        if k == 0:
            lo, l_lo = x, lx
            if side == -1:
                l_hi -= math.log(2.0)
            side = -1
        else:
            hi, k_hi, l_hi = x, k, lx
            if side == 1:
                l_lo -= math.log(2.0)
            side = 1
    return 0.5 * (lo + hi)


@numba.njit(cache=True)
def _hat_into(v: FloatArray, out: FloatArray, scale: float) -> None:
    """out += scale · v̂ (the cross-product matrix of v)."""
    out[0, 1] -= scale * v[2]
    out[0, 2] += scale * v[1]
    out[1, 0] += scale * v[2]
    out[1, 2] -= scale * v[0]
    out[2, 0] -= scale * v[1]
    out[2, 1] += scale * v[0]


@numba.njit(cache=True)
def blocks(
    R: FloatArray, m: FloatArray, n: FloatArray, stiffness: FloatArray, every: int
) -> tuple[FloatArray, FloatArray, FloatArray, int, float, float, float]:
    """The discretised second variation on the grid whose nodes are the rows 0, 2·every,
    4·every, … of R (3, 3), m, n (3) and whose interval midpoints are the rows between:
    diagonal blocks (interior nodes), off-diagonal blocks, the constraint's orthonormal
    columns Q (interior nodes, 3, 3) and its rank, and for the bracket a lower bound of the
    eigenvalues and the Rayleigh quotient of the lowest pure-twist mode."""
    intervals = (R.shape[0] - 1) // (2 * every)
    h = 1.0 / intervals
    inner = intervals - 1
    Kw = np.zeros((intervals, 3, 3))
    m_max = 0.0
    for i in range(intervals):
        c = (2 * i + 1) * every
        for a in range(3):
            for b in range(3):
                acc = 0.0
                for k in range(3):
                    acc += R[c, a, k] * stiffness[k] * R[c, b, k]
                Kw[i, a, b] = acc
        m_max = max(m_max, math.sqrt(m[c, 0] ** 2 + m[c, 1] ** 2 + m[c, 2] ** 2))
    diag = np.zeros((inner, 3, 3))
    off = np.zeros((max(inner - 1, 0), 3, 3))
    Q = np.zeros((inner, 3, 3))
    n_max = 0.0
    for i in range(1, intervals):
        row = 2 * i * every
        d1 = R[row, :, 0]
        nv = n[row]
        n_max = max(n_max, math.sqrt(nv[0] ** 2 + nv[1] ** 2 + nv[2] ** 2))
        axial = nv[0] * d1[0] + nv[1] * d1[1] + nv[2] * d1[2]
        D = diag[i - 1]
        for a in range(3):
            for b in range(3):
                D[a, b] = (Kw[i - 1, a, b] + Kw[i, a, b]) / (h * h) - 0.5 * (nv[a] * d1[b] + d1[a] * nv[b])
            D[a, a] += axial
        _hat_into(d1, Q[i - 1], 1.0)
        if i < intervals - 1:
            B = off[i - 1]
            for a in range(3):
                for b in range(3):
                    B[a, b] = -Kw[i, a, b] / (h * h)
            _hat_into(m[(2 * i + 1) * every], B, 0.5 / h)
    # the constraint's columns, orthonormal (Gram–Schmidt twice), vanishing ones dropped
    scale = 0.0
    for k in range(3):
        acc = 0.0
        for i in range(inner):
            for a in range(3):
                acc += Q[i, a, k] ** 2
        scale = max(scale, math.sqrt(acc))
    rank = 0
    for k in range(3):
        v = Q[:, :, k].copy()
        for _ in range(2):
            for w in range(rank):
                dot = 0.0
                for i in range(inner):
                    for a in range(3):
                        dot += Q[i, a, w] * v[i, a]
                for i in range(inner):
                    for a in range(3):
                        v[i, a] -= dot * Q[i, a, w]
        norm = 0.0
        for i in range(inner):
            for a in range(3):
                norm += v[i, a] ** 2
        norm = math.sqrt(norm)
        if norm > RANK_TOL * scale:
            for i in range(inner):
                for a in range(3):
                    Q[i, a, rank] = v[i, a] / norm
            rank += 1
    for k in range(rank, 3):
        Q[:, :, k] = 0.0
    lower = -(m_max * m_max / (4.0 * stiffness.min()) + n_max) - 1.0
    # Rayleigh quotient of η = sin(πs) d1 (it meets the constraint: η × d1 = 0)
    quad = 0.0
    mass = 0.0
    eta = np.empty((inner, 3))
    for i in range(inner):
        bump = math.sin(math.pi * (i + 1) * h)
        for a in range(3):
            eta[i, a] = bump * R[2 * (i + 1) * every, a, 0]
    for i in range(inner):
        for a in range(3):
            mass += eta[i, a] ** 2
            for b in range(3):
                quad += eta[i, a] * diag[i, a, b] * eta[i, b]
                if i < inner - 1:
                    quad += 2.0 * eta[i, a] * off[i, a, b] * eta[i + 1, b]
    return diag, off, Q, rank, lower, quad / mass, m_max


def grid_margin(
    R: FloatArray, m: FloatArray, n: FloatArray, stiffness: FloatArray, every: int, guess: float = math.nan
) -> float:
    """The smallest constrained eigenvalue μ on the grid of :func:`blocks` (nondimensional
    rotations, moments and forces; ``stiffness`` (GJ, EI_y, EI_z)/EI_z). ``guess``: a nearby
    margin where the search starts (else the bounds of :func:`blocks`)."""
    diag, off, Q, rank, lower, twist, _ = blocks(R, m, n, stiffness, every)
    if math.isfinite(guess):
        lo, hi = guess - 1e-3 * max(1.0, abs(guess)), guess + 1e-3 * max(1.0, abs(guess))
    else:
        lo, hi = lower, twist
    return float(smallest(diag, off, Q, rank, lo, hi))


def margin(
    R: FloatArray, m: FloatArray, n: FloatArray, stiffness: FloatArray, guess: float = math.nan
) -> tuple[float, float]:
    """Richardson margin and its error estimate from states at 4k + 1 equally spaced points
    (see :func:`blocks`): the grids of 2k and k intervals."""
    fine = grid_margin(R, m, n, stiffness, 1, guess)
    coarse = grid_margin(R, m, n, stiffness, 2, fine)
    return (4.0 * fine - coarse) / 3.0, abs(fine - coarse) / 3.0


def stability_of(samples: FloatArray, prob: Problem, rod: Rod, prior: float = math.nan) -> tuple[float, float]:
    """Margin and error estimate of an equilibrium from its nondimensional samples (the
    states at every integration step, :mod:`planner.rod3d._flow`'s NODE layout), the states
    between them by :func:`planner.rod3d._sampling.refine`; ``prior``: a nearby margin."""
    Rf, mf, nf = refine(samples, prob.kinv, prob.u0, REFINE)
    return margin(Rf, mf, nf, rod.stiffness / rod.EI_ref, prior)
