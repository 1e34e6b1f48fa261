"""planner.gnb._elements: the compiled element equations against closed forms, and their
Jacobian against central differences of the residuals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.gnb._elements import ElementData, jacobian, residuals


def _elements(n: int, rng: np.random.Generator, compliance: float, f: tuple[float, float], P: float) -> ElementData:
    return ElementData(h=np.full(n, 1.0 / n), EI=0.5 + rng.random(n), compliance=compliance, f=np.array(f), P=P)


def test_a_circular_arc_under_its_own_moment_has_zero_residuals() -> None:
    """Constant moment, no force: the wire is the circle of curvature m/EI (closed form)."""
    n, kappa, EI = 16, 2.7, 1.3
    el = ElementData(h=np.full(n, 1.0 / n), EI=np.full(n, EI), compliance=0.0, f=np.zeros(2), P=0.0)
    s = np.linspace(0.0, 1.0, n + 1)
    th = 0.4 + kappa * s
    X = np.column_stack(
        [
            (np.sin(th) - np.sin(0.4)) / kappa,
            -(np.cos(th) - np.cos(0.4)) / kappa,
            th,
            np.full(n + 1, EI * kappa),
            np.zeros(n + 1),
            np.zeros(n + 1),
        ]
    )
    assert np.abs(residuals(X, el)).max() < 1e-15


def test_a_straight_wire_under_tension_stretches_by_n_over_EF() -> None:
    n, tension, compliance = 8, 3.0, 0.01
    el = ElementData(h=np.full(n, 1.0 / n), EI=np.ones(n), compliance=compliance, f=np.zeros(2), P=0.0)
    s = np.linspace(0.0, 1.0 + compliance * tension, n + 1)
    X = np.column_stack(
        [s, np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1), np.full(n + 1, tension), np.zeros(n + 1)]
    )
    assert np.abs(residuals(X, el)).max() < 1e-15


def test_a_hanging_dead_load_changes_the_force_by_its_weight() -> None:
    n = 4
    el = ElementData(h=np.full(n, 0.25), EI=np.ones(n), compliance=0.0, f=np.array([0.0, -2.0]), P=0.0)
    X = np.zeros((n + 1, 6))
    X[:, 1] = -np.linspace(0.0, 1.0, n + 1)  # hanging straight down, heading −90°
    X[:, 2] = -np.pi / 2
    X[:, 5] = -2.0 * (1.0 - np.linspace(0.0, 1.0, n + 1))  # n_y: the weight below, pulling down
    R = residuals(X, el)
    assert np.abs(R).max() < 1e-15


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    compliance=st.sampled_from([0.0, 0.02]),
    f=st.sampled_from([(0.0, 0.0), (0.3, -1.7)]),
    P=st.sampled_from([0.0, 0.8]),
    n=st.integers(2, 9),
)
def test_jacobian_equals_central_differences(
    seed: int, compliance: float, f: tuple[float, float], P: float, n: int
) -> None:
    rng = np.random.default_rng(seed)
    el = _elements(n, rng, compliance, f, P)
    X = np.column_stack(
        [
            np.cumsum(rng.normal(size=n + 1)) / n,
            np.cumsum(rng.normal(size=n + 1)) / n,
            np.cumsum(rng.normal(size=n + 1)),
            rng.normal(size=n + 1),
            rng.normal(size=n + 1),
            rng.normal(size=n + 1),
        ]
    )
    J = jacobian(X, el)
    eps = 1e-6
    for node in range(n + 1):
        for k in range(6):
            Xp, Xm = X.copy(), X.copy()
            Xp[node, k] += eps
            Xm[node, k] -= eps
            dR = (residuals(Xp, el) - residuals(Xm, el)) / (2 * eps)  # (n, 6)
            for i in (node - 1, node):  # the two elements at the node
                if 0 <= i < n:
                    col = k + 6 * (node - i)
                    assert J[i, :, col] == pytest.approx(dR[i], abs=1e-7)
            untouched = [i for i in range(n) if i not in (node - 1, node)]
            assert np.abs(dR[untouched]).max(initial=0.0) == 0.0
