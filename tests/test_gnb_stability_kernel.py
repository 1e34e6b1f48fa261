"""The bisection/inertia eigenvalue of planner.gnb._stability against a dense reference: the
constraint projected out by scipy's null_space and the smallest eigenvalue by eigh."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.linalg import eigh, null_space

from planner import gnb
from planner.geometry import Pose
from planner.gnb import _stability as gnb_stability
from planner.gnb._stability import _bracket, _smallest


def _dense_reference(a: np.ndarray, b: np.ndarray, C: np.ndarray | None) -> float:
    T = np.diag(a) + np.diag(b, 1) + np.diag(b, -1)
    if C is None:
        return float(eigh(T, eigvals_only=True)[0])
    Z = null_space(C.T, rcond=1e-10)
    return float(eigh(Z.T @ T @ Z, eigvals_only=True)[0])


@settings(max_examples=80, deadline=None)
@given(
    m=st.integers(3, 70),
    seed=st.integers(0, 2**32 - 1),
    constrained=st.booleans(),
    parallel=st.booleans(),
    shift=st.floats(-3e3, 3e3),
)
@example(m=3, seed=0, constrained=True, parallel=False, shift=0.0)  # first bisection point on a pole
@example(m=3, seed=121758, constrained=False, parallel=False, shift=-1410.6002710066825)  # a nudge that
# rounded onto the bracket's end once the bracket was a few doubles wide: the bisection never ended
def test_smallest_constrained_eigenvalue_equals_a_dense_solution(
    m: int, seed: int, constrained: bool, parallel: bool, shift: float
) -> None:
    rng = np.random.default_rng(seed)
    h = 1.0 / m
    # the shape of a second variation: 2/h² on the diagonal plus an axial-force profile
    a = 2.0 / h**2 + shift * (1.0 + rng.normal(size=m))
    b = -1.0 / h**2 * (1.0 + 0.3 * rng.random(m - 1))
    theta = np.cumsum(rng.normal(scale=0.3, size=m))
    if parallel:  # a straight wire: one constraint only
        theta[:] = theta[0]
    C0, C1 = -np.sin(theta) * np.sqrt(h), np.cos(theta) * np.sqrt(h)
    got = _smallest(a, b, C0, C1, constrained)
    expected = _dense_reference(a, b, np.column_stack([C0, C1]) if constrained else None)
    scale = np.abs(a).max() + 2 * np.abs(b).max()
    assert abs(got - expected) <= 1e-12 * scale


def test_a_tridiagonal_with_known_spectrum() -> None:
    """The second difference matrix: eigenvalues 2 − 2 cos(kπ/(m + 1))."""
    m = 40
    got = _smallest(np.full(m, 2.0), np.full(m - 1, -1.0), np.zeros(m), np.zeros(m), False)
    assert abs(got - (2 - 2 * np.cos(np.pi / (m + 1)))) < 1e-14


@settings(max_examples=80, deadline=None)
@given(
    m=st.integers(3, 70),
    seed=st.integers(0, 2**32 - 1),
    constrained=st.booleans(),
    shift=st.floats(-3e3, 3e3),
    offset=st.floats(-2.0, 2.0),
    tolerance=st.sampled_from([1e-10, 1e-6, 1e-3]),
)
def test_bracket_searched_from_a_guess_holds_the_smallest_eigenvalue(
    m: int, seed: int, constrained: bool, shift: float, offset: float, tolerance: float
) -> None:
    """The search the finer grid uses: from a guess near (or far from) the eigenvalue, by
    growing steps, bisection and Newton steps from below, to a bracket of the asked width."""
    rng = np.random.default_rng(seed)
    h = 1.0 / m
    a = 2.0 / h**2 + shift * (1.0 + rng.normal(size=m))
    b = -1.0 / h**2 * (1.0 + 0.3 * rng.random(m - 1))
    theta = np.cumsum(rng.normal(scale=0.3, size=m))
    C0, C1 = -np.sin(theta) * np.sqrt(h), np.cos(theta) * np.sqrt(h)
    expected = _dense_reference(a, b, np.column_stack([C0, C1]) if constrained else None)
    guess = expected * (1.0 + offset) + offset
    lo, hi = _bracket(a, b, C0, C1, constrained, guess, tolerance)
    scale = np.abs(a).max() + 2 * np.abs(b).max()
    assert lo - 1e-12 * scale <= expected <= hi + 1e-12 * scale
    assert hi - lo <= max(tolerance * (1.0 + max(abs(lo), abs(hi))), 1e-14 * scale)


def test_newton_steps_next_to_the_eigenvalue_do_not_creep(monkeypatch: pytest.MonkeyPatch) -> None:
    """Task 3 (L = 294, solved to 1e-9), warm from L = 293: next to λ₁ the slope is ~1e14 and
    the Newton steps are a unit of roundoff each; without the switch to bisection the search
    crept in steps of one double (about 1000 passes and 8 ms per solve instead of ~20)."""
    start, end = Pose.from_degrees(0, 0, 60), Pose.from_degrees(150, 150, 60)
    warm = gnb.solve(start, end, 293.0, tol=1e-9)
    w = gnb.solve(start, end, 294.0, guess=warm, tol=1e-9)
    L = w.reference_length
    s, theta, axial = w.s[::2] / L, w.heading[::2], w.axial_force[::2] * L * L
    EI = np.ones(w.elements)
    passes = []
    probe = gnb_stability._probe
    monkeypatch.setattr(gnb_stability, "_probe", lambda *args: passes.append(1) or probe(*args))
    guess = warm.stability_margin
    for step in (2, 1):  # element grid, then the finer one
        a, b, C0, C1, _ = gnb_stability._grid(s, theta, axial, EI, gnb_stability._grid_nodes(len(s), step), True, True)
        passes.clear()
        lo, hi = _bracket.py_func(a, b, C0, C1, True, guess, gnb_stability.TOLERANCE)
        assert len(passes) <= 40
        assert hi - lo <= gnb_stability.TOLERANCE * (1 + abs(hi))
        guess = 0.5 * (lo + hi)
