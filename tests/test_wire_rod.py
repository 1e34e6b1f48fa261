"""planner.rod._costate_chart (base-costate chart) and planner.crossings against independent references:
closed-form circles, scipy's DOP853 on the Kirchhoff equations, finite differences, the
pendulum (elliptic-integral) buckling modes, and hand-made segment configurations."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import ellipk

from planner import crossings as wire_checks
from planner.geometry import Pose
from planner.rod._costate_chart import costates_from_shape, integrate


def _dop853(a, u_eval):
    """Dimensionless rod from the base (0, 0, 0) with costates a, by DOP853 at tight tolerance."""

    def rhs(u, z):
        x, y, th, mu = z
        return [math.cos(th), math.sin(th), mu, a[1] * math.sin(th) - a[2] * math.cos(th)]

    sol = solve_ivp(rhs, (0.0, 1.0), [0.0, 0.0, 0.0, a[0]], method="DOP853", rtol=1e-12, atol=1e-13, t_eval=u_eval)
    return sol.y


def test_zero_force_is_a_circular_arc():
    # a = (turning, 0, 0): a circle of radius L / turning, starting at the base pose.
    L, turn = 240.0, -math.pi
    base = Pose(0.0, 0.0, math.pi / 2)
    r = integrate(base, [turn, 0.0, 0.0], L)
    R = L / abs(turn)
    phi = r.u * turn
    # centre to the right of the upward tangent: (R, 0); the arc ends at (2R, 0) heading down.
    assert np.allclose(r.x[0], R - R * np.cos(phi), atol=1e-9 * L)
    assert np.allclose(r.y[0], -R * np.sin(phi), atol=1e-9 * L)
    assert np.allclose(r.curvature[0], turn / L)
    end = r.end_poses[0]
    assert end.x == pytest.approx(2 * R, abs=1e-9 * L) and end.heading == pytest.approx(-math.pi / 2)


@settings(max_examples=25)
@given(st.floats(-8, 8), st.floats(-40, 40), st.floats(-40, 40))
def test_shapes_and_jacobian_match_dop853(a1, a2, a3):
    a = np.array([a1, a2, a3])
    r = integrate(Pose(0, 0, 0), a, 1.0)
    ref = _dop853(a, r.u)
    assert np.max(np.abs(r.x[0] - ref[0])) < 1e-7
    assert np.max(np.abs(r.y[0] - ref[1])) < 1e-7
    assert np.max(np.abs(r.heading[0] - ref[2])) < 1e-6
    # Jacobian of the end pose by central differences of the independent integrator.
    eps = 1e-5
    for j in range(3):
        da = np.zeros(3)
        da[j] = eps
        fd = (_dop853(a + da, [1.0])[:3, -1] - _dop853(a - da, [1.0])[:3, -1]) / (2 * eps)
        assert np.allclose(r.jac[0, -1, :, j], fd, atol=1e-5 * max(1.0, np.max(np.abs(fd))))


def test_world_frame_placement_and_costate_recovery():
    # The same costates at a rotated/translated base give the rigidly moved shape; the
    # costates are recovered from the sampled shape (DOP853 samples, not ours).
    a = np.array([2.0, -15.0, 6.0])
    L, base = 180.0, Pose(30.0, -20.0, 0.7)
    r = integrate(base, a, L)
    ref = _dop853(a, r.u)
    c, s = math.cos(base.heading), math.sin(base.heading)
    assert np.allclose(r.x[0], base.x + L * (c * ref[0] - s * ref[1]), atol=1e-6)
    assert np.allclose(r.y[0], base.y + L * (s * ref[0] + c * ref[1]), atol=1e-6)
    x = base.x + L * (c * ref[0] - s * ref[1])
    y = base.y + L * (s * ref[0] + c * ref[1])
    got = costates_from_shape(base, r.u * L, x, y, ref[3] / L, L)
    assert np.allclose(got, a, atol=1e-8)


def _pendulum_mode(a1, periods):
    """Clamped-clamped buckled rod, ends aligned (heading 0 at both): θ'' = a2 sin θ with
    a2 < 0 is a pendulum; the rod closes (θ = 0, y = 0 at u = 1) after whole periods
    T = 4 K(k) / sqrt(-a2), k² = a1² / (-4 a2)."""

    def f(neg_a2):
        m = a1**2 / (4 * neg_a2)
        return periods * 4 * ellipk(m) / math.sqrt(neg_a2) - 1.0

    lo = a1**2 / 4 * (1 + 1e-9)
    neg_a2 = brentq(f, lo, 1e4)
    return np.array([a1, -neg_a2, 0.0])


def test_buckling_first_mode_stable_second_unstable():
    # Classic elastica result: of the clamped-clamped buckling modes with aligned ends,
    # only the first (one period) is stable; the symmetric two-period mode is not.
    one, two = _pendulum_mode(5.0, 1), _pendulum_mode(5.0, 2)
    r = integrate(Pose(0, 0, 0), np.vstack([one, two]), 1.0, steps=512)
    assert np.allclose(r.heading[:, -1], 0.0, atol=1e-7)
    assert np.allclose(r.y[:, -1], 0.0, atol=1e-7)
    assert r.stable.tolist() == [True, False]


def test_segment_crossings():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    assert wire_checks.self_crossing(square[:-1]) is None  # open U: no crossing
    loop = np.array([[0, 0], [2, 0], [2, 1], [1, -1]], float)  # last segment cuts the first
    assert wire_checks.self_crossing(loop) == (0, 2)
    wire = np.array([[0, 0], [0, 1], [1, 2], [2, 1], [2, 0]], float)
    left = np.array([[-1, -2], [0, -1], [0, 0]], float)  # last link along the wire's start
    right = np.array([[3, -2], [2, -1], [2, 0]], float)
    assert wire_checks.wire_link_crossing(wire, [left, right]) is None
    intruder = np.array([[3, -2], [-0.5, 0.5], [2, 0]], float)  # right arm's first link through the wire
    assert wire_checks.wire_link_crossing(wire, [left, intruder]) == (0, 1, 0)
    assert wire_checks.arm_arm_crossing([left, right]) is None
    assert wire_checks.arm_arm_crossing([left, np.array([[1, -2], [-1, -0.5]], float)]) == (0, 0)
