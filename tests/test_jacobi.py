"""planner.gnb._jacobi against LAPACK (numpy's eigh and lstsq)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.gnb import _jacobi as jacobi


def _symmetric(n: int, seed: int, rank: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(n, rank)) * 10.0 ** rng.uniform(-3, 3, size=rank)
    signs = rng.choice([-1.0, 1.0], size=rank)
    return (B * signs) @ B.T


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 10), seed=st.integers(0, 2**32 - 1))
def test_eigenpairs_equal_lapack(n: int, seed: int) -> None:
    S = _symmetric(n, seed, n)
    w, V = jacobi.eigh(S)
    scale = np.linalg.norm(S)
    assert np.allclose(w, np.linalg.eigvalsh(S), rtol=0, atol=1e-13 * scale)
    assert np.allclose(V.T @ V, np.eye(n), atol=1e-13)
    assert np.allclose(S @ V, V * w, atol=1e-13 * scale)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 10), rank_drop=st.integers(0, 2), seed=st.integers(0, 2**32 - 1), columns=st.booleans())
def test_lstsq_equals_lapack_minimum_norm_solution(n: int, rank_drop: int, seed: int, columns: bool) -> None:
    S = _symmetric(n, seed, max(1, n - rank_drop))
    b = np.random.default_rng(seed + 1).normal(size=(n, 2) if columns else n)
    got = jacobi.lstsq(S, b if columns else b[:, None], 1e-12)
    got = got if columns else got[:, 0]
    expected = np.linalg.lstsq(S, b, rcond=1e-12)[0]
    w = np.abs(np.linalg.eigvalsh(S))
    kept = w[w > 1e-12 * w.max()]
    cond = kept.max() / kept.min()
    assert np.allclose(got, expected, rtol=0, atol=1e-12 * cond * np.abs(expected).max())
