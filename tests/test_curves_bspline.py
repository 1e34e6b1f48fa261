"""B-splines and NURBS: seed 002 example, knot rule, basis properties, scipy cross-check, bad input."""

import math

import numpy as np
import pytest
import scipy.interpolate as si
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.curves.bezier import Bezier
from planner.curves.bspline import NURBS, BSpline, open_uniform_knots

SEED_P = [(2, 2), (2, 3), (3, 3), (3, 2)]


def test_seed_002_knot_rule_and_bspline_equals_bezier():
    # Seed 002 Example 5.21: k = 4, n = 3 -> knots [0 0 0 0 1 1 1 1], u in [0, 1],
    # and the B-spline is P0(1-u)^3 + 3P1u(1-u)^2 + 3P2u^2(1-u) + P3u^3, the Bézier curve.
    np.testing.assert_array_equal(open_uniform_knots(4, 4), [0, 0, 0, 0, 1, 1, 1, 1])
    s = BSpline(SEED_P, order=4)
    assert s.domain == (0.0, 1.0)
    u = np.linspace(0, 1, 21)
    p = np.array(SEED_P, float)
    uu = u[:, None]
    bern = (1 - uu) ** 3 * p[0] + 3 * uu * (1 - uu) ** 2 * p[1] + 3 * uu**2 * (1 - uu) * p[2] + uu**3 * p[3]
    np.testing.assert_allclose(s.evaluate(u), bern, atol=1e-14)
    np.testing.assert_allclose(
        s.evaluate([0.25, 0.5, 0.75]), [[138 / 64, 164 / 64], [2.5, 2.75], [182 / 64, 164 / 64]], atol=1e-14
    )
    for k in range(5):
        np.testing.assert_allclose(s.derivative(u, k), Bezier(SEED_P).derivative(u, k), atol=1e-12)
    # the basis is the Bernstein basis
    np.testing.assert_allclose(
        s.basis(u), np.column_stack([(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3]), atol=1e-15
    )


def test_open_uniform_rule_general():
    # seed 002 eq. (4) with n = 5, k = 3: 0 0 0 1 2 3 4 4 4, u_max = n - k + 2 = 4
    np.testing.assert_array_equal(open_uniform_knots(6, 3), [0, 0, 0, 1, 2, 3, 4, 4, 4])
    s = BSpline(np.arange(12.0).reshape(6, 2), order=3)
    assert s.domain == (0.0, 4.0)
    np.testing.assert_array_equal(s.breakpoints, [0, 1, 2, 3, 4])


def test_nurbs_with_unit_weights_equals_bspline():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(7, 2))
    knots = [0, 0, 0, 0.5, 1.5, 1.5, 3, 3.2, 3.2, 3.2]
    b = BSpline(pts, order=3, knots=knots)
    n = NURBS(pts, np.ones(7), order=3, knots=knots)
    u = np.linspace(*b.domain, 41)
    for k in range(4):
        np.testing.assert_allclose(n.derivative(u, k), b.derivative(u, k), atol=1e-12)
    np.testing.assert_allclose(
        NURBS(SEED_P, [1, 1, 1, 1]).evaluate(u / 3.2), Bezier(SEED_P).evaluate(u / 3.2), atol=1e-14
    )


def test_nurbs_full_circle_is_exact():
    # the standard 9-point quadratic NURBS circle, weights 1, sqrt(2)/2, ...
    r = 3.0
    w = math.sqrt(0.5)
    pts = r * np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]])
    c = NURBS(pts, [1, w, 1, w, 1, w, 1, w, 1], order=3, knots=[0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4])
    u = np.linspace(0, 4, 101)
    np.testing.assert_allclose(np.hypot(*c.evaluate(u).T), r, rtol=1e-14)
    np.testing.assert_allclose(c.curvature(u), 1 / r, rtol=1e-12)


def random_bspline(draw_order, draw_n, seed):
    rng = np.random.default_rng(seed)
    k, m = draw_order, draw_n
    interior = np.sort(rng.uniform(0, 1, m - k))
    knots = np.concatenate([np.zeros(k), interior, np.ones(k)])
    return BSpline(rng.normal(size=(m, 2)), order=k, knots=knots)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.integers(0, 6), st.integers(0, 10_000), st.lists(st.floats(0, 1), min_size=1, max_size=20))
def test_basis_partition_of_unity_and_matches_de_boor(k, extra, seed, us):
    s = random_bspline(k, k + extra, seed)
    basis = s.basis(us)
    assert np.all(basis >= -1e-15)
    np.testing.assert_allclose(basis.sum(axis=1), 1.0, atol=1e-13)
    np.testing.assert_allclose(basis @ s.control_points, s.evaluate(us), atol=1e-12)


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_against_scipy_bspline_with_derivatives(k):
    rng = np.random.default_rng(k)
    pts = rng.normal(size=(9, 2))
    knots = np.sort(rng.uniform(0, 5, 9 + k))  # unclamped, arbitrary knots
    if k > 2:
        knots[k + 1] = knots[k + 2]  # a double interior knot
    s = BSpline(pts, order=k, knots=knots)
    ref = si.BSpline(knots, pts, k - 1)
    u = np.linspace(*s.domain, 60)[1:-1]
    for nu in range(k + 1):
        np.testing.assert_allclose(s.derivative(u, nu), ref(u, nu=nu), rtol=1e-10, atol=1e-9)


def test_nurbs_derivatives_against_finite_differences():
    rng = np.random.default_rng(7)
    c = NURBS(rng.normal(size=(6, 2)), rng.uniform(0.3, 3, 6), order=4)
    u = np.linspace(0.1, 2.9, 9)
    h = 1e-4
    for nu in (1, 2, 3):
        fd = (c.derivative(u + h, nu - 1) - c.derivative(u - h, nu - 1)) / (2 * h)
        np.testing.assert_allclose(c.derivative(u, nu), fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(order=1), r"order k = 1 is out of range"),
        (dict(order=6), r"order k = 6 is out of range"),
        (dict(order=2.5), "order must be an integer"),
        (dict(order=3, knots=[0, 0, 0, 2, 1, 3, 3, 3]), r"non-decreasing, got knots\[3\] = 2"),
        (dict(order=3, knots=[0, 0, 0, 1, 1, 1]), "n \\+ k \\+ 1 = 8"),
        (dict(order=3, knots=[0, 0, 0, np.nan, 2, 3, 3, 3]), "finite"),
        (dict(order=3, knots=[0, 0, 0, 1, 1, 1, 1, 1]), "repeats"),
        (dict(order=3, knots=[0, 0, 0, 0, 0, 1, 1, 1]), "repeats"),
    ],
)
def test_bad_order_and_knots(kwargs, match):
    with pytest.raises(ValueError, match=match):
        BSpline(np.arange(10.0).reshape(5, 2), **kwargs)


@pytest.mark.parametrize(
    "weights, match",
    [
        ([1, 0, 1, 1], r"weights\[1\] = 0"),
        ([1, 1, -2, 1], r"weights\[2\] = -2"),
        ([1, 1, 1], r"shape \(4,\)"),
        ([1, np.inf, 1, 1], "finite"),
    ],
)
def test_bad_nurbs_weights(weights, match):
    with pytest.raises(ValueError, match=match):
        NURBS(SEED_P, weights)


def test_bad_points_and_domain():
    with pytest.raises(ValueError, match="finite"):
        BSpline([(0, 0), (1, np.nan), (2, 0)], order=2)
    s = BSpline(SEED_P)
    with pytest.raises(ValueError, match="outside"):
        s.evaluate(-0.1)
