"""planner.motion.timing.parametrize: limits checked independently by finite differences of q,
rest at both ends, closed-form bang-bang durations, toppra within 2 %, clear errors."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from planner.errors import LimitError
from planner.motion.timing import JointTrajectory, check_limits, parametrize

VMAX = np.array([1.5, 1.5, 2.0])
AMAX = np.array([6.0, 6.0, 8.0])


def random_path(seed: int, n: int = 8) -> np.ndarray:
    return np.cumsum(np.random.default_rng(seed).normal(size=(n, 3)), axis=0)


def assert_within_limits_by_finite_differences(traj: JointTrajectory, vmax, amax) -> None:
    """First differences are means of qd over a period, second differences triangle-weighted
    means of qdd over two periods, so neither can exceed the true sup of |qd| or |qdd|."""
    dt = 1.0 / traj.rate_hz
    np.testing.assert_allclose(np.diff(traj.t), dt, rtol=1e-9)
    v = np.diff(traj.q, axis=0) / dt
    a = np.diff(traj.q, 2, axis=0) / dt**2
    assert np.all(np.abs(v) <= np.asarray(vmax) * (1 + 1e-9))
    assert np.all(np.abs(a) <= np.asarray(amax) * (1 + 1e-6) + 1e-9)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_paths_respect_limits_and_rest(seed):
    W = random_path(seed)
    traj = parametrize(W, VMAX, AMAX, rate_hz=200.0)
    assert_within_limits_by_finite_differences(traj, VMAX, AMAX)
    np.testing.assert_allclose(traj.q[0], W[0], atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], W[-1], atol=1e-9)
    assert np.all(traj.qd[0] == 0) and np.all(traj.qd[-1] == 0)
    # at rest also by finite differences: the first and last steps are second order small
    assert np.max(np.abs(traj.q[1] - traj.q[0])) <= 0.5 * AMAX.max() / 200.0**2 * (1 + 1e-9)
    assert np.max(np.abs(traj.q[-1] - traj.q[-2])) <= 0.5 * AMAX.max() / 200.0**2 * (1 + 1e-9)
    # the samples lie on the geometric path (the spline through the waypoints, rebuilt here)
    gaps = np.linalg.norm(np.diff(W, axis=0), axis=1)
    ref = CubicSpline(np.concatenate([[0], np.cumsum(gaps)]), W)
    dense = ref(np.linspace(0, gaps.sum(), 200001))
    from scipy.spatial import cKDTree

    assert np.max(cKDTree(dense).query(traj.q)[0]) < 1e-3


@pytest.mark.parametrize(
    "distance, expected",
    [
        (3.0, 3.0 / 1.5 + 1.5 / 6.0),  # trapezoid: D/v + v/a
        (0.2, 2.0 * math.sqrt(0.2 / 6.0)),  # triangle: 2 sqrt(D/a)
    ],
)
def test_single_joint_bang_bang_closed_form(distance, expected):
    traj = parametrize(np.array([[0.0], [distance]]), 1.5, 6.0, rate_hz=1000.0)
    # Closed-form optimum; ours is within the margin (0.2 % of the limits) plus one period.
    assert expected <= traj.duration <= expected * 1.003 + 1e-3
    assert_within_limits_by_finite_differences(traj, 1.5, 6.0)


def toppra_duration(ss, W, vmax, amax, gridpoints=1000):
    """toppra, same not-a-knot spline and limits, ParametrizeConstAccel, 1000 gridpoints."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.ERROR)
    path = ta.SplineInterpolator(ss, W, bc_type="not-a-knot")
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
        constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])),
    ]
    inst = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(ss[0], ss[-1], gridpoints), parametrizer="ParametrizeConstAccel"
    )
    return inst.compute_trajectory().duration


def arm_arc_path():
    """Joint path of a 3-link arm following a quarter circle, parameterised by tool arc length."""
    from planner.geometry import Pose
    from planner.motion.kinematics import PlanarArm

    arm = PlanarArm((180.0, 150.0, 50.0), Pose(0, -250, math.pi / 2), (-3.0,) * 3, (3.0,) * 3, ("a", "b", "c"))
    phi = np.linspace(0, math.pi / 2, 60)
    poses = np.column_stack([80 * np.cos(phi), 80 * np.sin(phi) - 40, phi + math.pi / 2])
    return 80 * phi, arm.ik_path(poses)


@pytest.mark.parametrize("case", ["random1", "random2", "random3", "arm-arc"])
def test_duration_within_two_percent_of_toppra(case):
    pytest.importorskip("toppra")
    if case == "arm-arc":
        ss, W = arm_arc_path()
        vmax, amax = np.radians([90.0, 90.0, 120.0]), np.radians([360.0, 360.0, 480.0])
        traj = parametrize(W, vmax, amax, rate_hz=1000.0, path_s=ss, gridpoints=1000)
    else:
        W = random_path(int(case[-1]) + 10)
        ss = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
        vmax, amax = VMAX, AMAX
        traj = parametrize(W, vmax, amax, rate_hz=1000.0, gridpoints=1000)
    reference = toppra_duration(ss, W, vmax, amax)
    assert abs(traj.duration / reference - 1.0) <= 0.02, (traj.duration, reference)


def test_tool_speed_is_held():
    ss = np.linspace(0.0, 300.0, 31)
    W = np.column_stack([ss / 300.0, np.sin(ss / 100.0), 0.2 * ss / 300.0])
    traj = parametrize(W, VMAX, AMAX, rate_hz=100.0, path_s=ss, tool_speed=25.0)
    sdot_fd = np.diff(traj.info["path_s"]) * 100.0
    assert np.all(sdot_fd <= 25.0 * (1 + 1e-9))
    assert np.all(traj.info["path_speed"] <= 25.0 * (1 + 1e-12))
    # joints are far from their limits here, so the cap is the binding constraint: 300 mm at
    # 25 mm/s takes 12 s plus the short acceleration ramps
    assert 12.0 < traj.duration < 12.5
    assert np.mean(np.isclose(traj.info["path_speed"], 25.0, rtol=1e-6)) > 0.9


def test_true_tool_speed_closed_form():
    """One joint turning a tool point at radius R: the cap on |J q̇| = R |q̇| makes it a
    trapezoid with joint speed v / R (the path parameter here is the joint angle, not mm)."""
    R, v, angle = 100.0, 25.0, 2.0
    traj = parametrize(
        np.array([[0.0], [angle]]),
        1.5,
        6.0,
        rate_hz=1000.0,
        tool_speed=v,
        tool_speed_of=lambda q, qd: R * np.abs(qd[:, 0]),
    )
    expected = angle / (v / R) + (v / R) / 6.0  # D/w + w/a
    assert expected <= traj.duration <= expected * 1.002 + 1e-3
    fd = R * np.abs(np.diff(traj.q[:, 0])) * 1000.0
    assert np.max(fd) <= v * (1 + 1e-9)
    np.testing.assert_allclose(traj.info["tool_speed"], R * np.abs(traj.qd[:, 0]))


def test_arm_tool_speed_cap_holds_where_the_parameter_is_not_arc_length():
    """Waypoints of an arc, parameterised by their index: the path speed means nothing in mm, the
    arm's true tool speed is what is capped; checked by finite differences of the forward kinematics."""
    ss, W = arm_arc_path()
    from planner.geometry import Pose
    from planner.motion.kinematics import PlanarArm

    arm = PlanarArm((180.0, 150.0, 50.0), Pose(0, -250, math.pi / 2), (-3.0,) * 3, (3.0,) * 3, ("a", "b", "c"))
    vmax, amax = np.radians([90.0, 90.0, 120.0]), np.radians([360.0, 360.0, 480.0])
    traj = parametrize(
        W, vmax, amax, rate_hz=100.0, path_s=np.arange(len(W)) ** 1.5, tool_speed=25.0, tool_speed_of=arm.tool_speed
    )
    tool = arm.fk(traj.q)[:, :2]
    fd = np.hypot(*np.diff(tool, axis=0).T) * 100.0
    assert np.max(fd) <= 25.0 * (1 + 1e-6)
    assert np.median(fd) == pytest.approx(25.0, rel=1e-2)  # held near the feed, not merely below it
    assert_within_limits_by_finite_differences(traj, vmax, amax)


@settings(max_examples=15, deadline=None)
@given(
    st.floats(20.0, 60.0), st.floats(0.5, 2.5), st.sampled_from([-1.0, 1.0]), st.floats(5.0, 80.0), st.integers(12, 80)
)
def test_arm_arcs_never_exceed_feed_or_joint_limits(radius, turn, sense, feed, poses):
    """Random tangent arcs for the 3-link arm, timed with the true tool speed capped at the feed:
    finite differences of the forward kinematics stay below the feed, of q below the joint limits."""
    from planner.geometry import Pose
    from planner.motion.kinematics import PlanarArm

    # centred 190 mm from the shoulder: wrist points stay 80 to 300 mm from it (reach 30 to 330)
    arm = PlanarArm((180.0, 150.0, 50.0), Pose(0, -250, math.pi / 2), (-6.0,) * 3, (6.0,) * 3, ("a", "b", "c"))
    phi = np.linspace(0.0, turn, poses)
    P = np.column_stack([radius * np.cos(phi), sense * radius * np.sin(phi) - 60.0, sense * (phi + math.pi / 2)])
    vmax, amax = np.radians([90.0, 90.0, 120.0]), np.radians([360.0, 360.0, 480.0])
    traj = parametrize(
        arm.ik_path(P), vmax, amax, rate_hz=100.0, path_s=radius * phi, tool_speed=feed, tool_speed_of=arm.tool_speed
    )
    fd = np.hypot(*np.diff(arm.fk(traj.q)[:, :2], axis=0).T) * 100.0
    assert np.max(fd) <= feed * (1 + 1e-6)
    assert_within_limits_by_finite_differences(traj, vmax, amax)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([50.0, 100.0, 250.0]))
def test_limits_hold_for_random_paths_and_rates(seed, rate):
    W = random_path(seed, n=5)
    traj = parametrize(W, VMAX, AMAX, rate_hz=rate, gridpoints=400)
    assert_within_limits_by_finite_differences(traj, VMAX, AMAX)
    assert np.all(np.abs(traj.qd) <= VMAX * (1 + 1e-9)) and np.all(np.abs(traj.qdd) <= AMAX * (1 + 1e-9))


@settings(max_examples=15, deadline=None, derandomize=True)  # a sampled-limit retry in only one of the
@given(st.integers(0, 10_000), st.floats(0.2, 5.0))  # two runs would shift T by ~1e-3
def test_time_scaling(seed, c):
    """Limits c·vmax, c²·amax allow exactly the same motion c times faster: T scales by 1/c."""
    W = random_path(seed, n=5)
    slow = parametrize(W, VMAX, AMAX, rate_hz=100.0, gridpoints=300)
    fast = parametrize(W, c * VMAX, c * c * AMAX, rate_hz=100.0, gridpoints=300)
    assert fast.info["duration_continuous"] == pytest.approx(slow.info["duration_continuous"] / c, rel=1e-6)


def test_check_limits_names_joint_and_time():
    t = np.arange(3) / 10.0
    q = np.zeros((3, 2))
    qd = np.array([[0.0, 0.0], [0.0, 2.5], [0.0, 0.0]])
    traj = JointTrajectory(t, q, qd, np.zeros((3, 2)), ("a", "b"), 10.0)
    with pytest.raises(LimitError, match=r"joint 'b' velocity 2\.5 rad/s at t = 0\.100 s exceeds its limit 2 "):
        check_limits(traj, 2.0, 1.0)
    with pytest.raises(LimitError, match="position"):
        check_limits(traj, 3.0, 1.0, qmin=[0.1, -1.0])


def test_position_limits_are_checked():
    W = np.array([[0.0], [1.0], [0.0]])
    with pytest.raises(LimitError, match="above its upper limit"):
        parametrize(W, 1.0, 1.0, path_s=[0.0, 1.0, 2.0], qmax=0.9)


def test_bad_input():
    W = random_path(0)
    with pytest.raises(ValueError, match="vmax"):
        parametrize(W, [1.0, 1.0], AMAX)
    with pytest.raises(ValueError, match="amax"):
        parametrize(W, VMAX, -1.0)
    with pytest.raises(ValueError, match="tool_speed needs path_s"):
        parametrize(W, VMAX, AMAX, tool_speed=10.0)
    with pytest.raises(ValueError, match="increase strictly"):
        parametrize(W, VMAX, AMAX, path_s=np.zeros(len(W)))
    with pytest.raises(ValueError, match="are equal"):
        parametrize(np.vstack([W[:2], W[1:2]]), VMAX, AMAX)
    with pytest.raises(ValueError, match="no tool_speed"):
        parametrize(W, VMAX, AMAX, tool_speed_of=lambda q, qd: np.abs(qd[:, 0]))
    with pytest.raises(ValueError, match="tool_speed_of must return"):
        parametrize(W, VMAX, AMAX, tool_speed=1.0, tool_speed_of=lambda q, qd: qd)
    with pytest.raises(ValueError, match="rate_hz"):
        parametrize(W, VMAX, AMAX, rate_hz=0.0)
