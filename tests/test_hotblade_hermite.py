"""The compiled Hermite curves and foot points of the blade fit.

References: a cubic polynomial, which its Hermite interpolant reproduces exactly with its derivatives;
:meth:`planner.geometry.Curve.at` (the same interpolant in the Hermite basis, numpy); the brute-force
nearest knot (numpy argmin); the foot point of a dense sampling of the curve, and the foot-point
condition B'·(B − t) = 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.geometry import Curve
from planner.jobs.hotblade._hermite import (
    _nearest_knot,
    box_crossing,
    box_distances,
    foot_distances,
    foot_points,
    hermite,
)


def test_a_cubic_is_reproduced_with_its_derivatives():
    rng = np.random.default_rng(1)
    knots = np.cumsum(rng.uniform(0.1, 2.0, size=40))
    c = rng.normal(size=(4, 3))  # three components, p(s) = c0 + c1 s + c2 s² + c3 s³

    def p(s, order):
        powers = {
            0: [np.ones_like(s), s, s**2, s**3],
            1: [0 * s, 1 + 0 * s, 2 * s, 3 * s**2],
            2: [0 * s, 0 * s, 2 + 0 * s, 6 * s],
        }
        return np.stack(powers[order], axis=1) @ c

    s = np.concatenate([rng.uniform(knots[0], knots[-1], size=500), knots, [knots[0] - 0.5, knots[-1] + 0.5]])
    out = hermite(knots, p(knots, 0), p(knots, 1), s, 2)
    scale = np.abs(c).sum() * knots[-1] ** 3
    for order in range(3):
        np.testing.assert_allclose(out[order], p(s, order), rtol=0.0, atol=1e-13 * scale)


def test_points_are_curve_at_s_interpolation():
    theta = np.linspace(0.0, 2.5, 30)
    s = 40.0 * theta
    curve = Curve(s=s, x=40.0 * np.sin(theta), y=40.0 * (1 - np.cos(theta)), heading=theta, curvature=0 * s + 1 / 40)
    q = np.linspace(0.0, s[-1], 777)
    out = hermite(s, curve.points, np.column_stack([np.cos(theta), np.sin(theta)]), q, 0)
    x, y, _, _ = curve.at(q)
    np.testing.assert_allclose(out[0], np.column_stack([x, y]), rtol=0.0, atol=1e-12)


def spiral(n=400):
    """An Archimedean-like spiral (turns coming back near each other) with its arc lengths."""
    t = np.linspace(0.0, 6 * math.pi, n)
    pts = np.column_stack([(5 + 3 * t) * np.cos(t), (5 + 3 * t) * np.sin(t)])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    return s, pts


@pytest.mark.parametrize("hint", [0, 199, 399])
def test_the_nearest_knot_is_the_brute_force_one_whatever_the_hint(hint):
    s, pts = spiral()
    rng = np.random.default_rng(hint)
    goal = rng.uniform(-70.0, 70.0, size=(2000, 2))
    found = [_nearest_knot(s, pts, x, y, hint) for x, y in goal]
    brute = np.argmin(np.linalg.norm(pts[None, :, :] - goal[:, None, :], axis=2), axis=1)
    np.testing.assert_array_equal(found, brute)


def test_the_nearest_knot_is_the_first_of_equals():
    pts = np.array([[-1.0, 0.0], [0.0, 5.0], [1.0, 0.0], [3.0, 4.0], [0.0, -1.0]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    for hint in range(5):
        assert _nearest_knot(s, pts, 0.0, 0.0, hint) == 0  # knots 0, 2 and 4 are 1 away: the first
        assert _nearest_knot(s, pts, 0.9, 0.1, hint) == 2


def test_foot_points_satisfy_the_foot_condition_and_are_the_dense_minimum():
    s, pts = spiral(200)
    tangents = np.gradient(pts, s, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1)[:, None]
    rng = np.random.default_rng(4)
    # goal points within a few mm of the spiral, beside its middle turns (their foot inside the curve)
    u = rng.uniform(s[20], s[-20], size=300)
    b, b1 = hermite(s, pts, tangents, u, 1)[:2]
    normal = np.column_stack([-b1[:, 1], b1[:, 0]]) / np.linalg.norm(b1, axis=1)[:, None]
    goal = b + rng.uniform(-3.0, 3.0, size=(300, 1)) * normal
    feet = foot_points(s, pts, tangents, goal, 1e-12 * s[-1], 8)
    q, q1 = hermite(s, pts, tangents, feet, 1)[:2]
    residual = np.einsum("ij,ij->i", q1, q - goal)
    assert np.abs(residual).max() < 1e-9
    dense = np.linspace(s[0], s[-1], 200_001)
    curve = hermite(s, pts, tangents, dense, 0)[0]
    for g, f in zip(goal[:40], feet[:40]):
        d = np.linalg.norm(curve - g, axis=1)
        assert np.linalg.norm(hermite(s, pts, tangents, np.array([f]), 0)[0][0] - g) <= d.min() + 1e-12
        assert abs(dense[np.argmin(d)] - f) < 2 * (dense[1] - dense[0])


def test_foot_points_beyond_the_ends_stay_on_the_curve():
    s = np.linspace(0.0, 10.0, 11)
    pts = np.column_stack([s, 0 * s])
    tangents = np.tile([1.0, 0.0], (11, 1))
    feet = foot_points(s, pts, tangents, np.array([[-3.0, 1.0], [4.25, -2.0], [12.0, 0.5]]), 1e-12, 8)
    np.testing.assert_allclose(feet, [0.0, 4.25, 10.0], atol=1e-12)


def test_box_distances_inside_outside_and_beyond_a_corner():
    box = (10.0, -5.0, 30.0, 15.0)
    points = np.array([[20.0, 5.0], [12.0, 5.0], [20.0, 14.0], [0.0, 5.0], [20.0, 20.0], [33.0, 19.0], [10.0, 0.0]])
    expected = [-10.0, -2.0, -1.0, 10.0, 5.0, 5.0, 0.0]  # centre, near sides, outside, 3-4-5 beyond a corner
    np.testing.assert_allclose(box_distances(points, *box), expected, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("angle", [0.3, 1.2, -0.8])
def test_box_crossing_of_a_line_is_where_it_meets_the_side(angle):
    """A straight line from (0, 5) at ``angle`` from +x meets the side x = 10 of the box [10, 30] × [-50, 50]
    at s = 10 / cos(angle); sampled every 0.7 (its Hermite interpolant is the line itself)."""
    s = np.arange(0.0, 40.0, 0.7)
    direction = np.array([math.cos(angle), math.sin(angle)])
    pts = np.array([0.0, 5.0]) + s[:, None] * direction
    tangents = np.tile(direction, (len(s), 1))
    i = int(np.flatnonzero(box_distances(pts, 10.0, -50.0, 30.0, 50.0) < 0)[0])
    found = box_crossing(s, pts, tangents, s[i - 1], s[i], (10.0, -50.0, 30.0, 50.0), 1e-9)
    assert found == pytest.approx(10.0 / math.cos(angle), abs=1e-9)


def test_box_crossing_of_an_arc_cutting_a_corner_is_the_dense_sign_change():
    theta = np.linspace(0.0, math.pi / 2, 60)  # a quarter circle of radius 10 about (0, 0)
    pts = 10.0 * np.column_stack([np.cos(theta), np.sin(theta)])
    tangents = np.column_stack([-np.sin(theta), np.cos(theta)])
    s = 10.0 * theta
    box = (6.5, 6.5, 20.0, 20.0)  # its corner (6.5, 6.5) is inside the circle: the arc cuts it
    inside = np.flatnonzero(box_distances(pts, *box) < 0)
    dense = np.linspace(s[inside[0] - 1], s[inside[0]], 100_001)
    d = box_distances(hermite(s, pts, tangents, dense, 0)[0], *box)
    root = dense[np.flatnonzero(d < 0)[0]]
    assert box_crossing(s, pts, tangents, s[inside[0] - 1], s[inside[0]], box, 1e-10) == pytest.approx(
        root, abs=dense[1] - dense[0]
    )


def test_foot_distance_derivatives_are_the_finite_differences():
    """The parabolas B(s; p) = (s, p0 + p1 s² / 100) (a cubic Hermite interpolant reproduces them): the
    signed distances of points off them and the foot arc lengths, differentiated in p by central
    differences, against the kernel's exact derivatives."""
    s = np.linspace(-40.0, 40.0, 81)

    def curve(p):
        return np.column_stack([s, p[0] + p[1] * s**2 / 100]), np.column_stack([np.ones_like(s), p[1] * s / 50])

    d_points = np.stack([np.column_stack([0 * s, 1 + 0 * s]), np.column_stack([0 * s, s**2 / 100])], axis=2)
    d_slopes = np.stack([np.zeros((81, 2)), np.column_stack([0 * s, s / 50])], axis=2)
    goal = np.array([[-20.0, 3.0], [-3.0, -2.0], [5.0, 4.0], [25.0, 2.0]])
    p = np.array([1.0, 0.7])
    points, tangents = curve(p)
    feet, dist, d_dist, d_s = foot_distances(s, points, tangents, d_points, d_slopes, goal, 1e-13, 20)
    q = hermite(s, points, tangents, feet, 1)
    normal = np.column_stack([-q[1][:, 1], q[1][:, 0]]) / np.linalg.norm(q[1], axis=1)[:, None]
    np.testing.assert_allclose(dist, np.einsum("ij,ij->i", normal, q[0] - goal), atol=1e-12)
    h = 1e-6
    for k in range(2):
        e = np.eye(2)[k] * h
        plus = foot_distances(s, *curve(p + e), d_points, d_slopes, goal, 1e-13, 20)
        minus = foot_distances(s, *curve(p - e), d_points, d_slopes, goal, 1e-13, 20)
        np.testing.assert_allclose(d_dist[:, k], (plus[1] - minus[1]) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(d_s[:, k], (plus[0] - minus[0]) / (2 * h), atol=1e-5)
