"""Rational Bézier curves (seed 003 eq. 2.1-2.4): exact circles, standard form, derivatives."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.curves.bezier import Bezier
from planner.curves.rational import RationalBezier, circular_arc


@pytest.mark.parametrize("sweep", [0.3, 1.5, -2.0, 3.0])
def test_quadratic_rational_arc_is_an_exact_circle(sweep):
    r = 2.5
    arc = circular_arc((1.0, -2.0), r, 0.4, sweep)
    t = np.linspace(0, 1, 201)
    pts = arc.evaluate(t)
    np.testing.assert_allclose(np.hypot(pts[:, 0] - 1.0, pts[:, 1] + 2.0), r, rtol=1e-14)
    np.testing.assert_allclose(arc.curvature(t), math.copysign(1 / r, sweep), rtol=1e-12)
    np.testing.assert_allclose(
        pts[[0, -1]],
        [
            [1 + r * math.cos(0.4), -2 + r * math.sin(0.4)],
            [1 + r * math.cos(0.4 + sweep), -2 + r * math.sin(0.4 + sweep)],
        ],
        atol=1e-13,
    )


def test_circle_derivatives_satisfy_circle_identities():
    # x on a circle about the origin: x.x' = 0 and x.x'' + |x'|^2 = 0 (differentiate |x|^2 = r^2)
    arc = circular_arc((0, 0), 4.0, -0.7, 2.2)
    t = np.linspace(0, 1, 51)
    x, d1, d2 = arc.evaluate(t), arc.derivative(t, 1), arc.derivative(t, 2)
    d3 = arc.derivative(t, 3)
    np.testing.assert_allclose(np.einsum("ij,ij->i", x, d1), 0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", x, d2) + np.einsum("ij,ij->i", d1, d1), 0, atol=1e-10)
    # third derivative of |x|^2: x.x''' + 3 x'.x'' = 0
    np.testing.assert_allclose(np.einsum("ij,ij->i", x, d3) + 3 * np.einsum("ij,ij->i", d1, d2), 0, atol=1e-8)


def test_unit_weights_give_the_polynomial_bezier():
    p = [(0, 0), (1, 2), (3, 2), (4, 0), (5, 1)]
    rb, b = RationalBezier(p, np.full(5, 2.5)), Bezier(p)
    t = np.linspace(0, 1, 17)
    for k in range(6):
        np.testing.assert_allclose(rb.derivative(t, k), b.derivative(t, k), atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.2, 5.0), min_size=3, max_size=6), st.integers(0, 1000))
def test_standard_form(weights, seed):
    n = len(weights) - 1
    pts = np.random.default_rng(seed).normal(size=(n + 1, 2))
    rb = RationalBezier(pts, weights)
    sf = rb.standard_form()
    assert sf.weights[0] == pytest.approx(1.0, abs=1e-14) and sf.weights[-1] == pytest.approx(1.0, rel=1e-12)
    assert sf.degree == rb.degree == n
    # same curve under the Moebius map s(t) = c t / (1 - t + c t), c = (w0/wn)^(1/n):
    # B_i^n(s) w_i is proportional to c^i w_i B_i^n(t), which is seed 003 eq. 2.2.
    c = (weights[0] / weights[-1]) ** (1 / n)
    t = np.linspace(0, 1, 13)
    s = c * t / (1 - t + c * t)
    np.testing.assert_allclose(sf.evaluate(t), rb.evaluate(s), atol=1e-11)


def test_rational_cubic_standard_form_matches_seed_eq_2_4():
    # eq. 2.4 written out with w0 = w3 = 1
    b = np.array([(0, 0), (1, 3), (4, 3), (5, 0)], float)
    w1, w2 = 0.89, 0.84
    rb = RationalBezier(b, [1, w1, w2, 1])
    t = np.linspace(0, 1, 9)[:, None]
    B = [(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3]
    num = B[0] * b[0] + w1 * B[1] * b[1] + w2 * B[2] * b[2] + B[3] * b[3]
    den = B[0] + w1 * B[1] + w2 * B[2] + B[3]
    np.testing.assert_allclose(rb.evaluate(t.ravel()), num / den, atol=1e-14)
    np.testing.assert_allclose(rb.standard_form().weights, [1, w1, w2, 1], rtol=1e-14)


def test_derivatives_against_finite_differences():
    rb = RationalBezier([(0, 0), (1, 3), (4, 3), (5, 0)], [1.0, 0.4, 2.5, 0.7])
    t = np.linspace(0.05, 0.95, 7)
    h = 1e-5
    for k in (1, 2, 3, 4):
        fd = (rb.derivative(t + h, k - 1) - rb.derivative(t - h, k - 1)) / (2 * h)
        np.testing.assert_allclose(rb.derivative(t, k), fd, rtol=1e-5, atol=1e-4)


@pytest.mark.parametrize(
    "weights, match",
    [
        ([1, 0, 1], r"weights\[1\] = 0"),
        ([1, -0.5, 1], r"weights\[1\] = -0.5"),
        ([1, np.nan, 1], "finite"),
        ([1, 1], r"shape \(3,\)"),
    ],
)
def test_bad_weights(weights, match):
    with pytest.raises(ValueError, match=match):
        RationalBezier([(0, 0), (1, 1), (2, 0)], weights)


def test_bad_arcs():
    with pytest.raises(ValueError, match="sweep"):
        circular_arc((0, 0), 1.0, 0.0, math.pi)
    with pytest.raises(ValueError, match="radius"):
        circular_arc((0, 0), -1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        RationalBezier([(0, 0), (np.inf, 1), (2, 0)], [1, 1, 1])
