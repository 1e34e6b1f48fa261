"""Small symmetric matrices, compiled (numba): eigen-decomposition by cyclic Jacobi rotations
and the minimum-norm least-squares solve built on it.

For the 2×2 … 10×10 systems of the GNB cold-start guess, where a call of numpy's LAPACK
wrappers costs more than the arithmetic and numba's own ``np.linalg`` takes many seconds to
compile. Jacobi's method is accurate to roundoff in every eigenvalue of a symmetric matrix
(Demmel & Veselić 1992), so the results agree with LAPACK's to ~1e-15 relative to ‖S‖.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.types import FloatArray

_MAX_SWEEPS = 60


@numba.njit(cache=True)
def eigh(S: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Eigenvalues (ascending) and orthonormal eigenvectors (columns) of the symmetric S
    (only its upper triangle is read)."""
    n = S.shape[0]
    A = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            A[i, j] = A[j, i] = S[i, j]
    V = np.eye(n)
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale += A[i, j] * A[i, j]
    tiny = (np.finfo(np.float64).eps ** 2) * scale
    for _ in range(_MAX_SWEEPS):
        off = 0.0
        for p in range(n - 1):
            for q in range(p + 1, n):
                off += A[p, q] * A[p, q]
        if off <= tiny:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):  # A ← A J, V ← V J
                    akp, akq = A[k, p], A[k, q]
                    A[k, p], A[k, q] = c * akp - s * akq, s * akp + c * akq
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p], V[k, q] = c * vkp - s * vkq, s * vkp + c * vkq
                for k in range(n):  # A ← Jᵀ A
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k], A[q, k] = c * apk - s * aqk, s * apk + c * aqk
                A[p, q] = A[q, p] = 0.0
    w = np.empty(n)
    U = np.empty((n, n))
    order = np.arange(n)
    for i in range(n):  # insertion sort of the eigenvalues
        w[i] = A[i, i]
        j = i
        while j > 0 and w[order[j - 1]] > w[i]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    w_sorted = np.empty(n)
    for j in range(n):
        w_sorted[j] = w[order[j]]
        for k in range(n):
            U[k, j] = V[k, order[j]]
    return w_sorted, U


@numba.njit(cache=True)
def lstsq(S: FloatArray, B: FloatArray, rcond: float) -> FloatArray:
    """Minimum-norm least-squares solution X of S X = B for symmetric S and the columns of
    B (n, k): eigenvalues with |λ| ≤ rcond · max |λ| count as zero, the rule of LAPACK's
    gelsd (the singular values of a symmetric matrix are its |λ|)."""
    w, V = eigh(S)
    n, k = B.shape
    big = max(abs(w[0]), abs(w[n - 1]))
    X = np.zeros((n, k))
    for i in range(n):
        if not abs(w[i]) > rcond * big:
            continue
        for col in range(k):
            proj = 0.0  # (vᵢ · b) / λᵢ
            for r in range(n):
                proj += V[r, i] * B[r, col]
            proj /= w[i]
            for r in range(n):
                X[r, col] += proj * V[r, i]
    return X
