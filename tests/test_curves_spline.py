"""Cubic Hermite and interpolating cubic splines (seed 002): exactness, end conditions, scipy check."""

import math

import numpy as np
import pytest
import scipy.interpolate as si
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.curves import hermite, spline
from planner.curves.bezier import cubic_between
from planner.curves.hermite import HermiteSpline
from planner.geometry import Pose


def test_hermite_matches_seed_basis_form():
    # seed 002: P(u) = (2u^3-3u^2+1)P0 + (-2u^3+3u^2)P1 + (u^3-2u^2+u)P0' + (u^3-u^2)P1'
    p0, p1, m0, m1 = map(np.array, ([0.0, 0.0], [3.0, 1.0], [1.0, 4.0], [2.0, -1.0]))
    h = HermiteSpline([p0, p1], [m0, m1])
    u = np.linspace(0, 1, 11)[:, None]
    ref = (2 * u**3 - 3 * u**2 + 1) * p0 + (-2 * u**3 + 3 * u**2) * p1 + (u**3 - 2 * u**2 + u) * m0 + (u**3 - u**2) * m1
    dref = (6 * u**2 - 6 * u) * p0 + (-6 * u**2 + 6 * u) * p1 + (3 * u**2 - 4 * u + 1) * m0 + (3 * u**2 - 2 * u) * m1
    np.testing.assert_allclose(h.evaluate(u.ravel()), ref, atol=1e-14)
    np.testing.assert_allclose(h.derivative(u.ravel(), 1), dref, atol=1e-14)


def test_hermite_between_equals_bezier_with_third_of_the_speed():
    a, b = Pose(0, 0, 1.0), Pose(150, 20, -0.5)
    t = np.linspace(0, 1, 21)
    hs = hermite.between(a, b, 300.0, 120.0)
    bz = cubic_between(a, b, 100.0, 40.0)
    for k in range(4):
        np.testing.assert_allclose(hs.derivative(t, k), bz.derivative(t, k), atol=1e-10)


def cubic_poly(t):
    """A planar cubic polynomial curve and its derivative."""
    x = 1 + 2 * t - 0.5 * t**2 + 0.3 * t**3
    y = -1 + 0.5 * t + 1.5 * t**2 - 0.2 * t**3
    dx = 2 - t + 0.9 * t**2
    dy = 0.5 + 3 * t - 0.6 * t**2
    return np.column_stack([x, y]), np.column_stack([dx, dy])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.05, 2.0), min_size=1, max_size=8))
def test_clamped_spline_reproduces_a_cubic_exactly(gaps):
    t = np.concatenate([[0.0], np.cumsum(gaps)])
    pts, der = cubic_poly(t)
    s = spline.cubic_spline(pts, start_derivative=der[0], end_derivative=der[-1], parameters=t)
    q = np.linspace(0, t[-1], 37)
    exact, dexact = cubic_poly(q)
    np.testing.assert_allclose(s.evaluate(q), exact, atol=1e-10)
    np.testing.assert_allclose(s.derivative(q, 1), dexact, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.05, 2.0), min_size=1, max_size=8), st.sampled_from(["chord", "uniform"]))
def test_natural_spline_reproduces_a_straight_line(gaps, parameters):
    # natural ends (x'' = 0) hold for a polynomial only if it is linear in t
    t = np.concatenate([[0.0], np.cumsum(gaps)])
    pts = np.column_stack([2 + 3 * t, -1 + 0.5 * t])
    s = spline.cubic_spline(pts, parameters=t)
    q = np.linspace(0, t[-1], 23)
    np.testing.assert_allclose(s.evaluate(q), np.column_stack([2 + 3 * q, -1 + 0.5 * q]), atol=1e-11)
    # chord/uniform parametrisations give the same straight segment as a point set
    line = spline.cubic_spline(pts, parameters=parameters)
    rel = line.evaluate(np.linspace(*line.domain, 9)) - pts[0]
    chord = pts[-1] - pts[0]
    np.testing.assert_allclose(rel[:, 0] * chord[1] - rel[:, 1] * chord[0], 0, atol=1e-9)


def test_uniform_tangents_satisfy_seed_equations_6_58_and_6_62():
    pts = np.array([(0, 0), (1, 2), (3, 3), (4, 1), (6, 0)], float)
    s = spline.cubic_spline(pts, parameters="uniform")
    d = s.tangents
    np.testing.assert_allclose(d[:-2] + 4 * d[1:-1] + d[2:], 3 * (pts[2:] - pts[:-2]), atol=1e-12)
    np.testing.assert_allclose(2 * d[0] + d[1], 3 * (pts[1] - pts[0]), atol=1e-12)
    np.testing.assert_allclose(2 * d[-1] + d[-2], 3 * (pts[-1] - pts[-2]), atol=1e-12)


@pytest.mark.parametrize("case", ["natural", "clamped", "periodic"])
def test_against_scipy_cubic_spline(case):
    rng = np.random.default_rng(5)
    if case == "periodic":
        ang = np.sort(rng.uniform(0, 2 * np.pi, 9))
        pts = np.column_stack([3 * np.cos(ang), np.sin(ang)])
        s = spline.cubic_spline(pts, closed=True)
        data = np.vstack([pts, pts[:1]])
        bc = "periodic"
    else:
        pts = np.cumsum(rng.uniform(0.2, 1.5, (8, 2)), axis=0)
        data = pts
        kw = dict(start_derivative=[1.0, 0.2], end_derivative=[-0.3, 1.0]) if case == "clamped" else {}
        s = spline.cubic_spline(pts, **kw)
        bc = ((1, [1.0, 0.2]), (1, [-0.3, 1.0])) if case == "clamped" else "natural"
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(data, axis=0).T))])
    ref = si.CubicSpline(t, data, bc_type=bc)
    q = np.linspace(0, t[-1], 101)[:-1]
    for k in range(3):
        np.testing.assert_allclose(s.derivative(q, k), ref(q, k), atol=1e-11)
    if case == "periodic":
        assert s.closed and s.to_curve(50).closed
        ends = [s.derivative([0.0, t[-1]], k) for k in range(3)]
        for e in ends:
            np.testing.assert_allclose(e[0], e[1], atol=1e-11)  # C2 across the seam


def test_through_with_headings():
    pts = [(0, 0), (50, 40), (100, 0)]
    s = spline.through(pts, start_heading=math.pi / 2, end_heading=-math.pi / 2)
    c = s.to_curve(201)
    assert c.heading[0] == pytest.approx(math.pi / 2, abs=1e-12)
    assert c.heading[-1] == pytest.approx(-math.pi / 2, abs=1e-12)
    np.testing.assert_allclose(np.hypot(*s.derivative([0.0, s.domain[1]], 1).T), 1.0, rtol=1e-12)
    # C2 at the interior point
    tk = s.knots[1]
    np.testing.assert_allclose(s.derivative(tk - 1e-9, 2), s.derivative(tk, 2), atol=1e-6)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: spline.cubic_spline([(0, 0), (1, 1), (1, 1), (2, 0)]), "points 1 and 2 coincide"),
        (lambda: spline.cubic_spline([(0, 0), (np.nan, 1)]), "finite"),
        (lambda: spline.cubic_spline([(0, 0), (1, 1), (2, 0)], parameters=[0, 2, 1]), "strictly increasing"),
        (lambda: spline.cubic_spline([(0, 0), (1, 1), (2, 0)], parameters="centripetal"), "'chord', 'uniform'"),
        (lambda: spline.cubic_spline([(0, 0), (1, 1), (2, 0)], closed=True, start_derivative=[1, 0]), "closed"),
        (lambda: spline.cubic_spline([(0, 0), (1, 1)], closed=True), "at least 3"),
        (lambda: spline.cubic_spline([(0, 0), (1, 1), (0, 0)], closed=True), "repeats the first"),
        (lambda: spline.cubic_spline([(0, 0), (1, 1)], start_derivative=[1, np.inf]), "finite"),
        (lambda: spline.through([(0, 0), (1, 1)], start_heading=float("nan")), "finite"),
        (lambda: hermite.between(Pose(0, 0), Pose(1, 0), 0.0, 1.0), "speed1"),
        (lambda: HermiteSpline([(0, 0), (1, 0)], [(1, 0)]), "shape"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()
