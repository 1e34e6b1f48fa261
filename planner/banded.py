"""Banded LU with partial pivoting, compiled (numba): the GNB Newton systems' linear algebra.

The matrices have ``KL`` = 8 sub- and ``KU`` = 8 superdiagonals (six states per node, one
element's equations coupling two nodes, see :mod:`planner.gnb._newton`); a narrower band is
held the same way with zeros. Storage is row-compact: ``rows`` of shape (n, WIDTH), entry
(i, j) at ``rows[i, j − i + KL]``; the last ``KL`` columns take the fill-in of row
interchanges (as in LAPACK's gbtrf, whose layout is column-compact). After :func:`factor`
the strictly lower part holds the multipliers of L and the rest U; ``pivots[k]`` is the
row swapped with row k at step k.

The algorithm is LAPACK's unblocked dgbtf2/dgbtrs (the same operations and pivot choices).
It is written out because at GNB's sizes (about 800 unknowns) the LAPACK calls through
scipy spend most of their time on call overhead, and because fixed bandwidths let the
compiler unroll the inner loops. Multipliers that are exactly zero (an element's force
balance has two non-zeros) skip their row update.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from planner.types import FloatArray

KL = 8
KU = 8
#: U's bandwidth after row interchanges.
REACH = KL + KU
#: Columns of the row-compact storage.
WIDTH = 2 * KL + KU + 1


@numba.njit(cache=True)
def factor(rows: FloatArray, pivots: NDArray[np.int64]) -> int:
    """Factor the band matrix in ``rows`` in place (P A = L U); returns 0, or k + 1 if the
    pivot of column k is zero (the matrix is singular; the factors are then unusable)."""
    n = rows.shape[0]
    for k in range(n):
        last = min(n - 1, k + KL)
        p = k
        big = abs(rows[k, KL])
        for r in range(k + 1, last + 1):
            v = abs(rows[r, k - r + KL])
            if v > big:
                big, p = v, r
        pivots[k] = p
        if big == 0.0:
            return k + 1
        span = min(REACH, n - 1 - k)  # columns k + 1 … k + span of U
        if p != k:
            for c in range(span + 1):
                a = rows[k, c + KL]
                rows[k, c + KL] = rows[p, c + k - p + KL]
                rows[p, c + k - p + KL] = a
        inv = 1.0 / rows[k, KL]
        pivot_row = rows[k, KL:]
        for r in range(1, last - k + 1):
            lr = rows[k + r, KL - r]
            if lr == 0.0:
                continue
            lr *= inv
            rows[k + r, KL - r] = lr
            target = rows[k + r, KL - r :]
            if span == REACH:  # the fixed-length loop the compiler unrolls
                for c in range(1, REACH + 1):
                    target[c] -= lr * pivot_row[c]
            else:
                for c in range(1, span + 1):
                    target[c] -= lr * pivot_row[c]
    return 0


@numba.njit(cache=True)
def solve(rows: FloatArray, pivots: NDArray[np.int64], b: FloatArray) -> None:
    """Overwrite ``b`` with the solution of A x = b, from :func:`factor`'s factors."""
    n = rows.shape[0]
    for k in range(n):  # L y = P b
        p = pivots[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
        bk = b[k]
        if k + KL < n:
            for r in range(1, KL + 1):
                b[k + r] -= rows[k + r, KL - r] * bk
        else:
            for r in range(1, n - k):
                b[k + r] -= rows[k + r, KL - r] * bk
    for k in range(n - 1, -1, -1):  # U x = y, four partial sums per row
        row = rows[k]
        if k + REACH < n:
            a0, a1, a2, a3 = b[k], 0.0, 0.0, 0.0
            for c in range(1, REACH + 1, 4):
                a0 -= row[KL + c] * b[k + c]
                a1 -= row[KL + c + 1] * b[k + c + 1]
                a2 -= row[KL + c + 2] * b[k + c + 2]
                a3 -= row[KL + c + 3] * b[k + c + 3]
            acc = (a0 + a1) + (a2 + a3)
        else:
            acc = b[k]
            for c in range(1, n - k):
                acc -= row[KL + c] * b[k + c]
        b[k] = acc / row[KL]
