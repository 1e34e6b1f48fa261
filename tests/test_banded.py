"""planner.banded: the compiled banded LU against a dense solve (numpy's LAPACK gesv)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg.lapack import dgbtrf

from planner import banded


def _band_matrix(rng: np.random.Generator, n: int, kl: int, ku: int, zero_diagonal: bool) -> np.ndarray:
    A = rng.normal(size=(n, n))
    i, j = np.indices((n, n))
    A[(j - i > ku) | (i - j > kl)] = 0.0
    if zero_diagonal:
        A[np.diag_indices(n)] = 0.0  # forces row interchanges at every step
    return A


def _compact(A: np.ndarray) -> np.ndarray:
    n = len(A)
    rows = np.zeros((n, banded.WIDTH))
    for i in range(n):
        for j in range(max(0, i - banded.KL), min(n, i + banded.KU + 1)):
            rows[i, j - i + banded.KL] = A[i, j]
    return rows


def _differ_only_by_a_tie(A: np.ndarray, ours: np.ndarray, theirs: np.ndarray) -> bool:
    """Whether two row-interchange sequences of partial pivoting on A are the same up to the
    first step where they differ and the two rows compete there with magnitudes equal to
    rounding (the compiled LU and LAPACK may then pick either, on another machine another one;
    after it the eliminations differ and the pivots cannot be compared)."""
    U = A.astype(float).copy()
    for k in range(len(U)):
        if ours[k] != theirs[k]:
            a, b = abs(U[ours[k], k]), abs(U[theirs[k], k])
            return abs(a - b) <= 1e-12 * max(a, b)
        U[[k, theirs[k]]] = U[[theirs[k], k]]
        if U[k, k] != 0.0:
            U[k + 1 :, k:] -= np.outer(U[k + 1 :, k] / U[k, k], U[k, k:])
    return True


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 60),
    kl=st.integers(0, banded.KL),
    ku=st.integers(0, banded.KU),
    zero_diagonal=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
)
def test_solution_equals_a_dense_solve(n: int, kl: int, ku: int, zero_diagonal: bool, seed: int) -> None:
    rng = np.random.default_rng(seed)
    A = _band_matrix(rng, n, kl, ku, zero_diagonal and kl > 0 and ku > 0 and n > 1)
    b = rng.normal(size=n)
    if abs(np.linalg.det(A)) < 1e-8 or np.linalg.cond(A) > 1e10:
        return  # (nearly) singular draw: nothing to compare
    rows = _compact(A)
    pivots = np.zeros(n, dtype=np.int64)
    assert banded.factor(rows, pivots) == 0
    x = b.copy()
    banded.solve(rows, pivots, x)
    expected = np.linalg.solve(A, b)
    assert np.allclose(x, expected, rtol=1e-9, atol=1e-9 * np.linalg.cond(A) * np.abs(expected).max())
    assert np.allclose(A @ x, b, atol=1e-10 * np.linalg.cond(A) * max(1.0, np.abs(b).max()))
    # the same row interchanges as LAPACK's dgbtrf (its column-compact storage, 1-based pivots)
    kl, ku = banded.KL, banded.KU
    ab = np.zeros((2 * kl + ku + 1, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            ab[kl + ku + i - j, j] = A[i, j]
    _, lapack_pivots, info = dgbtrf(ab, kl, ku)
    assert info == 0
    assert np.array_equal(pivots, lapack_pivots) or _differ_only_by_a_tie(A, pivots, lapack_pivots)


def test_pivots_like_lapack_on_a_matrix_needing_interchanges() -> None:
    A = np.array([[0.0, 2.0, 0.0], [1.0, 1.0, 3.0], [0.0, 4.0, 1.0]])
    rows = _compact(A)
    pivots = np.zeros(3, dtype=np.int64)
    assert banded.factor(rows, pivots) == 0
    assert pivots.tolist() == [1, 2, 2]  # dgbtrf's choices (0-based)
    x = np.array([2.0, 5.0, 5.0])
    banded.solve(rows, pivots, x)
    assert np.allclose(x, [1.0, 1.0, 1.0])


@pytest.mark.parametrize("zero_column", [0, 3, 5])
def test_singular_matrix_is_reported_with_its_column(zero_column: int) -> None:
    A = _band_matrix(np.random.default_rng(1), 6, 2, 2, False)
    A[:, zero_column] = 0.0
    pivots = np.zeros(6, dtype=np.int64)
    assert banded.factor(_compact(A), pivots) == zero_column + 1
