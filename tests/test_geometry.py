"""Pose and Curve basics, checked against closed forms (circle arcs)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner.geometry import Curve, Pose, curve_from_parametric, wrap_angle
from planner.validate import points as check_points


class Arc:
    """Exact circular arc of radius r from angle a to b (CCW), a reference parametric curve."""

    def __init__(self, r, a, b):
        self.r, self.a, self.b = r, a, b
        self.domain = (a, b)
        self.breakpoints = np.array([a, b])

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        return self.r * np.column_stack([np.cos(t), np.sin(t)])

    def derivative(self, t, order=1):
        t = np.asarray(t, dtype=float) + order * math.pi / 2
        return self.r * np.column_stack([np.cos(t), np.sin(t)])


def test_pose_validation_and_degrees():
    assert Pose.from_degrees(1, 2, 90).heading == pytest.approx(math.pi / 2)
    with pytest.raises(ValueError, match="Pose.x"):
        Pose(float("nan"), 0.0)
    with pytest.raises(ValueError, match="Pose.heading"):
        Pose(0.0, 0.0, float("inf"))


@given(st.floats(0.1, 100.0), st.floats(-3.0, 3.0), st.floats(0.1, 6.0))
def test_sampled_arc_matches_closed_form(r, a, sweep):
    c = curve_from_parametric(Arc(r, a, a + sweep), 64)
    assert c.length == pytest.approx(r * sweep, rel=1e-12)
    np.testing.assert_allclose(c.curvature, 1.0 / r, rtol=1e-12)
    assert c.total_turning == pytest.approx(sweep, rel=1e-12)


def test_resample_exact_is_uniform_in_arc_length():
    c = curve_from_parametric(Arc(2.0, 0.0, math.pi), 33).resample(17)
    np.testing.assert_allclose(np.diff(c.s), 2.0 * math.pi / 16, rtol=1e-12)
    # On a circle, uniform arc length means uniform angle: check the positions exactly.
    angles = np.linspace(0.0, math.pi, 17)
    np.testing.assert_allclose(c.x, 2.0 * np.cos(angles), atol=1e-12)
    np.testing.assert_allclose(c.y, 2.0 * np.sin(angles), atol=1e-12)


def test_hermite_interpolation_is_third_order():
    errors = []
    for n in (16, 32, 64):
        theta = np.linspace(0.0, math.pi, n)
        c = Curve(s=theta, x=np.cos(theta), y=np.sin(theta), heading=theta + math.pi / 2, curvature=np.ones(n))
        q = np.linspace(0, math.pi, 1001)
        x, y, _, _ = c.at(q)
        errors.append(np.max(np.abs(np.hypot(x, y) - 1.0)))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 3.5)  # position error of cubic Hermite is O(h^4)


def test_curve_rejects_bad_arrays():
    with pytest.raises(ValueError, match="samples"):
        Curve(s=[0, 1], x=[0, 1, 2], y=[0, 0], heading=[0, 0], curvature=[0, 0])
    with pytest.raises(ValueError, match="non-decreasing"):
        Curve(s=[1, 0], x=[0, 1], y=[0, 0], heading=[0, 0], curvature=[0, 0])


def test_check_points_messages():
    with pytest.raises(ValueError, match="points 1 and 2 coincide"):
        check_points("pts", [[0, 0], [1, 1], [1, 1]])
    with pytest.raises(ValueError, match="finite"):
        check_points("pts", [[0, 0], [np.nan, 1]])
    with pytest.raises(ValueError, match="at least 3"):
        check_points("pts", [[0, 0], [1, 1]], min_points=3)
    with pytest.raises(ValueError, match="repeats the first"):
        check_points("pts", [[0, 0], [1, 0], [1, 1], [0, 0]], closed=True)


@given(st.floats(-50.0, 50.0))
def test_wrap_angle_range(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)
