"""Bézier curves: seed 002 worked example, end properties, derivatives, subdivision, BZ curves."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.curves.bezier import Bezier, cubic_between
from planner.geometry import Pose

SEED_P = [(2, 2), (2, 3), (3, 3), (3, 2)]

coord = st.floats(-100, 100, allow_nan=False)
polygon = (
    st.integers(1, 7)
    .flatmap(lambda n: st.lists(st.tuples(coord, coord), min_size=n + 1, max_size=n + 1))
    .filter(lambda p: p[0] != p[1] and p[-1] != p[-2])
)


def bernstein_cubic(p, u):
    """Closed-form cubic Bernstein sum (seed 002: P0(1-u)^3 + 3P1u(1-u)^2 + 3P2u^2(1-u) + P3u^3)."""
    p = np.asarray(p, float)
    return (1 - u) ** 3 * p[0] + 3 * u * (1 - u) ** 2 * p[1] + 3 * u**2 * (1 - u) * p[2] + u**3 * p[3]


def test_seed_002_worked_example():
    # Hand values from the seed's weights 27/64, 27/64, 9/64, 1/64 etc.:
    # P(1/4) = (138, 164)/64, P(1/2) = (2.5, 2.75), P(3/4) = (182, 164)/64.
    b = Bezier(SEED_P)
    got = b.evaluate([0, 0.25, 0.5, 0.75, 1])
    expected = np.array([[2, 2], [138 / 64, 164 / 64], [2.5, 2.75], [182 / 64, 164 / 64], [3, 2]])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    # the seed prints three decimals: 2.156 2.563 / 2.5 2.75 / 2.844 2.563
    np.testing.assert_allclose(got[1:4], [[2.156, 2.563], [2.5, 2.75], [2.844, 2.563]], atol=5.1e-4)


def test_derivatives_match_differentiated_bernstein_form():
    p = np.array(SEED_P, float)
    b = Bezier(p)
    u = np.linspace(0, 1, 9)[:, None]
    # d/du of the Bernstein form, written out by hand
    d1 = 3 * ((1 - u) ** 2 * (p[1] - p[0]) + 2 * u * (1 - u) * (p[2] - p[1]) + u**2 * (p[3] - p[2]))
    d2 = 6 * ((1 - u) * (p[2] - 2 * p[1] + p[0]) + u * (p[3] - 2 * p[2] + p[1]))
    d3 = 6 * (p[3] - 3 * p[2] + 3 * p[1] - p[0]) * np.ones_like(u)
    t = u.ravel()
    np.testing.assert_allclose(b.derivative(t, 1), d1, atol=1e-13)
    np.testing.assert_allclose(b.derivative(t, 2), d2, atol=1e-13)
    np.testing.assert_allclose(b.derivative(t, 3), d3, atol=1e-13)
    np.testing.assert_array_equal(b.derivative(t, 4), 0.0)
    np.testing.assert_allclose(b.derivative(t, 0), bernstein_cubic(p, u), atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(polygon)
def test_end_points_and_end_tangents(pts):
    p = np.array(pts, float)
    n = len(p) - 1
    b = Bezier(p)
    ends = b.evaluate([0.0, 1.0])
    np.testing.assert_allclose(ends, p[[0, -1]], atol=1e-12 * (1 + np.abs(p).max()))
    d = b.derivative([0.0, 1.0], 1)
    np.testing.assert_allclose(d[0], n * (p[1] - p[0]), atol=1e-10 * (1 + np.abs(p).max()))
    np.testing.assert_allclose(d[1], n * (p[-1] - p[-2]), atol=1e-10 * (1 + np.abs(p).max()))


@settings(max_examples=30, deadline=None)
@given(polygon, st.floats(0.05, 0.95))
def test_subdivision_and_elevation_keep_the_curve(pts, split):
    b = Bezier(pts)
    u = np.linspace(0, 1, 7)
    scale = 1 + np.abs(np.array(pts)).max()
    try:
        left, right = b.subdivide(split)
    except ValueError:  # a piece may have a degenerate end span (a cusp at the split)
        return
    np.testing.assert_allclose(left.evaluate(u), b.evaluate(split * u), atol=1e-10 * scale)
    np.testing.assert_allclose(right.evaluate(u), b.evaluate(split + (1 - split) * u), atol=1e-10 * scale)
    e = b.elevate()
    assert e.degree == b.degree + 1
    np.testing.assert_allclose(e.evaluate(u), b.evaluate(u), atol=1e-10 * scale)


def test_cubic_between_control_points_and_tangents():
    start, end = Pose(0, 0, math.radians(60)), Pose(150, 0, math.radians(-60))
    b = cubic_between(start, end, 67, 80)
    c, s = math.cos(math.radians(60)), math.sin(math.radians(60))
    np.testing.assert_allclose(
        b.control_points, [[0, 0], [67 * c, 67 * s], [150 - 80 * c, 80 * s], [150, 0]], atol=1e-12
    )
    curve = b.to_curve(101, label="BZ")
    assert curve.label == "BZ" and curve.source is b
    assert curve.heading[0] == pytest.approx(math.radians(60), abs=1e-12)
    assert curve.heading[-1] == pytest.approx(math.radians(-60), abs=1e-12)


def test_curvature_of_parabola():
    # quadratic Bézier (0,0),(1,0),(2,2) is y = x^2/2 ... with x = 2t, y = 2t^2: kappa = 1/(1+x^2)^1.5
    b = Bezier([(0, 0), (1, 0), (2, 2)])
    t = np.linspace(0, 1, 11)
    x = 2 * t
    np.testing.assert_allclose(b.curvature(t), 1 / (1 + x**2) ** 1.5, rtol=1e-13)


@pytest.mark.parametrize(
    "pts, match",
    [
        ([(0, 0), (np.nan, 1), (2, 0)], "finite"),
        ([(0, 0), (np.inf, 1), (2, 0)], "finite"),
        ([(0, 0)], "at least 2"),
        ([(0, 0), (0, 0), (1, 1)], "coincide"),
        ([(0, 0), (1, 1), (1, 1)], "coincide"),
        ([[0, 0, 0], [1, 1, 1]], "shape"),
    ],
)
def test_bad_control_points(pts, match):
    with pytest.raises(ValueError, match=match):
        Bezier(pts)


@pytest.mark.parametrize(
    "d1, d2, bad", [(0.0, 1.0, "d1"), (1.0, -2.0, "d2"), (float("nan"), 1.0, "d1"), (1.0, float("inf"), "d2")]
)
def test_bad_distances(d1, d2, bad):
    with pytest.raises(ValueError, match=f"{bad} must be a finite positive length"):
        cubic_between(Pose(0, 0, 0), Pose(1, 0, 0), d1, d2)


def test_bad_parameters_and_orders():
    b = Bezier(SEED_P)
    with pytest.raises(ValueError, match="outside"):
        b.evaluate(1.5)
    with pytest.raises(ValueError, match="finite"):
        b.evaluate([0.2, np.nan])
    with pytest.raises(ValueError, match="derivative order"):
        b.derivative(0.5, -1)
    with pytest.raises(ValueError, match="strictly inside"):
        b.subdivide(1.0)
