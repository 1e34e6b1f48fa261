"""planner.motion.path.discretize: the chord error bound is measured on the exact curve, never trusted."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from planner.errors import InputTypeError
from planner.geometry import Curve, arc_length_parametric, curve_from_parametric
from planner.motion.path import discretize


class CubicBezier:
    """An exact cubic Bézier (independent of planner.curves) implementing ParametricCurve."""

    def __init__(self, ctrl):
        self.p = np.asarray(ctrl, dtype=float)
        self.domain = (0.0, 1.0)
        self.breakpoints = np.array([0.0, 1.0])

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, float))[:, None]
        p0, p1, p2, p3 = self.p
        return (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3

    def derivative(self, t, order=1):
        t = np.atleast_1d(np.asarray(t, float))[:, None]
        p0, p1, p2, p3 = self.p
        if order == 1:
            return 3 * ((1 - t) ** 2 * (p1 - p0) + 2 * (1 - t) * t * (p2 - p1) + t**2 * (p3 - p2))
        if order == 2:
            return 6 * ((1 - t) * (p2 - 2 * p1 + p0) + t * (p3 - 2 * p2 + p1))
        if order == 3:
            return np.broadcast_to(6 * (p3 - 3 * p2 + 3 * p1 - p0), (len(t), 2)).copy()
        return np.zeros((len(t), 2))


def circle(radius: float, turn: float, samples: int = 2001) -> Curve:
    phi = np.linspace(0.0, turn, samples)
    return Curve(
        s=radius * phi,
        x=radius * np.sin(phi),
        y=radius * (1 - np.cos(phi)),
        heading=phi,
        curvature=np.full(samples, 1.0 / radius),
    )


def true_deviation(pc, path) -> float:
    """Hausdorff distance between the exact curve and the polyline through the poses (both ways)."""
    t = np.linspace(*pc.domain, 100001)
    dense = pc.evaluate(t)
    s = arc_length_parametric(pc, t)
    a = path.array[:, :2]
    seg = np.clip(np.searchsorted(path.s, s, side="right") - 1, 0, len(a) - 2)
    p0, p1 = a[seg], a[seg + 1]
    d = p1 - p0
    u = np.clip(np.einsum("ij,ij->i", dense - p0, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    curve_to_chord = np.max(np.hypot(*(dense - p0 - u[:, None] * d).T))
    w = np.linspace(0, 1, 64)[None, :, None]
    chord_pts = (a[:-1, None, :] * (1 - w) + a[1:, None, :] * w).reshape(-1, 2)
    # distance to the dense curve's polyline (to its nearest vertex would overestimate by up to
    # (spacing/2)²/(2·distance), ~1e-5 here: as much as the margin being tested)
    i = np.clip(cKDTree(dense).query(chord_pts)[1], 1, len(dense) - 2)
    chord_to_curve = np.max(
        np.minimum(_to_segment(chord_pts, dense[i - 1], dense[i]), _to_segment(chord_pts, dense[i], dense[i + 1]))
    )
    return float(max(curve_to_chord, chord_to_curve))


def _to_segment(p, a, b):
    """Distance from points p to the segments a-b (row-wise)."""
    d = b - a
    u = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return np.hypot(*(p - a - u[:, None] * d).T)


@pytest.mark.parametrize("radius", [20.0, 100.0, 500.0])
def test_circle_bound_is_tight_and_holds(radius):
    eps = 0.1
    path = discretize(circle(radius, 2.0), eps)
    steps = np.diff(path.s)
    # True sagitta of a chord of arc length h on a circle: R (1 - cos(h / 2R)) (closed form).
    sag = radius * (1 - np.cos(steps / (2 * radius)))
    assert np.all(sag <= eps)
    # Not wastefully dense: the longest allowed arc is sqrt(8 eps R); we get at least 70 % of it
    # on the interior steps (the grid of the input curve quantises the choice).
    assert np.median(steps) >= 0.7 * math.sqrt(8 * eps * radius)
    assert path.s[0] == 0.0 and path.s[-1] == pytest.approx(2.0 * radius)


def test_bezier_true_deviation_below_tolerance():
    pc = CubicBezier([[0, 0], [60, 120], [140, -80], [200, 40]])
    curve = curve_from_parametric(pc, 3001)
    for eps in (1.0, 0.1, 0.01):
        path = discretize(curve, eps)
        assert true_deviation(pc, path) <= eps
        assert np.all(path.chord_bound <= eps)


def test_denser_where_curvature_is_high():
    pc = CubicBezier([[0, 0], [100, 0], [100, 5], [0, 60]])  # a tight bend near the far end
    path = discretize(curve_from_parametric(pc, 4001), 0.05)
    steps = np.diff(path.s)
    kmid = np.abs(0.5 * (path.curvature[1:] + path.curvature[:-1]))
    high, low = kmid > np.quantile(kmid, 0.75), kmid < np.quantile(kmid, 0.25)
    assert np.mean(steps[high]) < 0.5 * np.mean(steps[low])


def test_coarse_input_is_refined_on_the_exact_source():
    pc = CubicBezier([[0, 0], [60, 120], [140, -80], [200, 40]])
    coarse = curve_from_parametric(pc, 9)
    path = discretize(coarse, 0.05)
    assert true_deviation(pc, path) <= 0.05
    # every pose is a point of the exact curve
    t = np.linspace(0, 1, 200001)
    dist = cKDTree(pc.evaluate(t)).query(path.array[:, :2])[0]
    assert np.max(dist) < 1e-3


def test_max_step_and_straight_line():
    n = 11
    line = Curve(
        s=np.linspace(0, 100, n), x=np.linspace(0, 100, n), y=np.zeros(n), heading=np.zeros(n), curvature=np.zeros(n)
    )
    assert len(discretize(line, 0.1)) == 2
    path = discretize(line, 0.1, max_step=25.0)
    # poses are samples of the curve (every 10 mm here): the longest step within 25 mm is 20 mm
    assert np.all(np.diff(path.s) <= 25.0 + 1e-12) and len(path) == 6


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-150, 150), min_size=6, max_size=6), st.sampled_from([0.5, 0.1, 0.02]))
def test_random_beziers_respect_the_bound(coords, eps):
    ctrl = np.array([[0.0, 0.0], coords[0:2], coords[2:4], coords[4:6]])
    if np.min(np.hypot(*np.diff(ctrl, axis=0).T)) < 5.0:
        return  # near-degenerate control polygons can have cusps (infinite curvature)
    pc = CubicBezier(ctrl)
    speed = np.hypot(*pc.derivative(np.linspace(0, 1, 2001)).T)
    if speed.min() < 1e-2 * speed.max():
        return
    path = discretize(curve_from_parametric(pc, 2001), eps)
    assert true_deviation(pc, path) <= eps


@settings(max_examples=20, deadline=None)
@given(st.floats(-1000, 1000), st.floats(-1000, 1000), st.floats(-math.pi, math.pi))
def test_rigid_motion_moves_the_poses_with_the_curve(dx, dy, turn):
    base = curve_from_parametric(CubicBezier([[0, 0], [60, 120], [140, -80], [200, 40]]), 3001)
    c, s = math.cos(turn), math.sin(turn)
    moved = Curve(
        s=base.s,
        x=c * base.x - s * base.y + dx,
        y=s * base.x + c * base.y + dy,
        heading=base.heading + turn,
        curvature=base.curvature,
    )
    a, b = discretize(base, 0.05), discretize(moved, 0.05)
    np.testing.assert_array_equal(a.s, b.s)
    np.testing.assert_allclose(b.x, c * a.x - s * a.y + dx, atol=1e-9)
    np.testing.assert_allclose(b.y, s * a.x + c * a.y + dy, atol=1e-9)
    np.testing.assert_allclose(b.heading, a.heading + turn, atol=1e-12)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_tolerance_is_rejected(bad):
    with pytest.raises(ValueError, match="max_chord_error"):
        discretize(circle(10.0, 1.0), bad)
    with pytest.raises(ValueError, match="max_step"):
        discretize(circle(10.0, 1.0), 0.1, max_step=bad if bad <= 0 or bad != bad else -1.0)


@pytest.mark.parametrize("not_a_curve", [None, "curve", [[0.0, 0.0], [1.0, 1.0]], 3.0])
def test_a_curve_of_the_wrong_kind_is_a_type_error(not_a_curve):
    """Like every entry point: a value of the wrong kind is an InputTypeError (also a TypeError)."""
    with pytest.raises(InputTypeError, match="curve must be a planner.geometry.Curve"):
        discretize(not_a_curve, 0.1)
