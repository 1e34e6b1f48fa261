"""planner.motion.kinematics: FK against hand computation, FK∘IK round trips, continuity, clear failures."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from planner.config import load_config
from planner.errors import InfeasibleError
from planner.geometry import Pose
from planner.motion.kinematics import PlanarArm, UnreachableError

DEG = math.pi / 180


def arm(links, base=Pose(0, 0, 0), limit=170.0, tool=Pose(0, 0, 0)):
    n = len(links)
    return PlanarArm(
        links=tuple(links),
        base=base,
        lower=(-limit * DEG,) * n,
        upper=(limit * DEG,) * n,
        joint_names=tuple(f"j{i}" for i in range(n)),
        tool=tool,
    )


ARM2 = arm([100.0, 80.0], Pose(10, -20, 0.3))
ARM3 = arm([180.0, 150.0, 50.0], Pose(0, -250, math.pi / 2))
ARM4 = arm([100.0, 90.0, 70.0, 40.0], Pose(5, 5, -0.2))


def test_fk_by_hand():
    a = arm([2.0, 1.0], Pose(1.0, 1.0, math.pi / 2))
    # base heading 90°: q = (0, 0) points straight up; q = (-90°, 90°) goes right then up.
    np.testing.assert_allclose(a.fk([0.0, 0.0]), [1.0, 4.0, math.pi / 2], atol=1e-12)
    np.testing.assert_allclose(a.fk([-math.pi / 2, math.pi / 2]), [3.0, 2.0, math.pi / 2], atol=1e-12)
    # vectorised over a batch with leading dimensions
    q = np.zeros((4, 5, 2))
    assert a.fk(q).shape == (4, 5, 3)


def test_tool_offset_by_hand():
    # links 2, 1 from (0, 0), q = (90°, -90°): link 1 up to (0, 2), link 2 right to (1, 2); the
    # tool 0.5 further along link 2 and 0.25 to its left, turned by 30°.
    a = arm([2.0, 1.0], tool=Pose(0.5, 0.25, math.pi / 6))
    np.testing.assert_allclose(a.fk([math.pi / 2, -math.pi / 2]), [1.5, 2.25, math.pi / 6], atol=1e-12)


def test_jacobian_matches_finite_differences():
    q = np.array([0.3, -0.7, 1.1, 0.4])
    h = 1e-6
    for a in (ARM4, arm([100.0, 90.0, 70.0, 40.0], Pose(5, 5, -0.2), tool=Pose(20.0, -15.0, 0.7))):
        fd = np.column_stack([(a.fk(q + h * e) - a.fk(q - h * e)) / (2 * h) for e in np.eye(4)])
        np.testing.assert_allclose(a.jacobian(q), fd, atol=1e-6)


def test_tool_speed_matches_finite_differences_of_fk():
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-2, 2, size=(6, 4)), rng.normal(size=(6, 4))
    h = 1e-6
    fd = (ARM4.fk(q + h * qd)[:, :2] - ARM4.fk(q - h * qd)[:, :2]) / (2 * h)
    np.testing.assert_allclose(ARM4.tool_speed(q, qd), np.hypot(*fd.T), rtol=1e-7)


joint = st.floats(-165 * DEG, 165 * DEG)
TOOLS = st.tuples(st.floats(-40, 40), st.floats(-40, 40), st.floats(-math.pi, math.pi))


@settings(max_examples=50, deadline=None)
@given(joint, joint.filter(lambda v: abs(v) > 0.02))
def test_round_trip_two_joints(q1, q2):
    q = np.array([q1, q2])
    pose = ARM2.fk(q)
    sol = ARM2.ik(Pose(*pose), branch=int(np.sign(q2)))
    np.testing.assert_allclose(ARM2.fk(sol)[:2], pose[:2], atol=1e-9)
    np.testing.assert_allclose(sol, q, atol=1e-7)  # same branch and inside the limits: the same angles


@settings(max_examples=50, deadline=None)
@given(joint, joint.filter(lambda v: abs(v) > 0.02), joint)
def test_round_trip_three_joints(q1, q2, q3):
    assert_three_joint_round_trip(ARM3, np.array([q1, q2, q3]))


def assert_three_joint_round_trip(a, q):
    """FK then closed-form IK on the elbow branch of q: the same pose and the same angles."""
    pose = a.fk(q)
    sol = a.ik(Pose(*pose), branch=int(np.sign(q[1])))
    got = a.fk(sol)
    np.testing.assert_allclose(got[:2], pose[:2], atol=1e-8)
    assert abs(math.remainder(got[2] - pose[2], 2 * math.pi)) < 1e-9
    np.testing.assert_allclose(sol, q, atol=1e-7)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1.2, 1.2), min_size=4, max_size=4), st.lists(st.floats(-0.1, 0.1), min_size=4, max_size=4))
def test_round_trip_dls_four_joints(q, dq):
    q = np.array(q)
    pose = ARM4.fk(q)
    sol = ARM4.ik(Pose(*pose), q_start=q + np.array(dq))
    got = ARM4.fk(sol)
    np.testing.assert_allclose(got[:2], pose[:2], atol=1e-6)
    assert abs(math.remainder(got[2] - pose[2], 2 * math.pi)) < 1e-8


@settings(max_examples=25, deadline=None)
@given(st.floats(-500, 500), st.floats(-500, 500), st.floats(-math.pi, math.pi))
def test_rigid_motion_of_base_and_poses_leaves_joint_angles_unchanged(dx, dy, turn):
    """Moving the base and the requested poses by the same rigid motion must not change the IK."""
    poses = circle_poses(n=50, turn=1.0)
    q = ARM3.ik_path(poses)
    c, s = math.cos(turn), math.sin(turn)
    b = ARM3.base
    moved = PlanarArm(
        ARM3.links,
        Pose(c * b.x - s * b.y + dx, s * b.x + c * b.y + dy, b.heading + turn),
        ARM3.lower,
        ARM3.upper,
        ARM3.joint_names,
    )
    P = np.column_stack(
        [c * poses[:, 0] - s * poses[:, 1] + dx, s * poses[:, 0] + c * poses[:, 1] + dy, poses[:, 2] + turn]
    )
    np.testing.assert_allclose(moved.ik_path(P), q, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(joint, joint, TOOLS)
def test_round_trip_two_joints_with_tool_offset(q1, q2, tool):
    """The forearm to the tool point is one link of length |(L2 + tx, ty)|, turned by
    α = atan2(ty, L2 + tx): the branch is the sign of q2 + α (computed here by hand)."""
    a = arm([100.0, 80.0], Pose(5, -7, 0.4), tool=Pose(*tool))
    elbow = q2 + math.atan2(tool[1], 80.0 + tool[0])
    if abs(math.sin(elbow)) < 0.05:
        return  # folded or stretched: singular
    pose = a.fk([q1, q2])
    sol = a.ik(Pose(*pose), branch=1 if math.remainder(elbow, 2 * math.pi) > 0 else -1)
    np.testing.assert_allclose(a.fk(sol)[:2], pose[:2], atol=1e-8)
    np.testing.assert_allclose(np.remainder(sol - [q1, q2] + math.pi, 2 * math.pi) - math.pi, 0.0, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(joint, joint.filter(lambda v: abs(v) > 0.02), joint, TOOLS)
def test_round_trip_three_joints_with_tool_offset(q1, q2, q3, tool):
    a = arm([180.0, 150.0, 50.0], Pose(0, -250, math.pi / 2), tool=Pose(*tool))
    assert_three_joint_round_trip(a, np.array([q1, q2, q3]))


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1.2, 1.2), min_size=4, max_size=4), TOOLS)
@example([0.0, 0.0, 0.0, 0.0], (-19.0, 39.0, 0.0))  # stretched: the wrist on the edge of its annulus
def test_round_trip_dls_with_tool_offset(q, tool):
    """Damped least squares meets its stated tolerance, 1e-7 × reach on the residual that
    weighs a heading error like a position error of one reach — also at a singular stretch,
    where it converges only linearly."""
    a = arm([100.0, 90.0, 70.0, 40.0], Pose(5, 5, -0.2), tool=Pose(*tool))
    pose = a.fk(q)
    got = a.fk(a.ik(Pose(*pose), q_start=np.array(q) + 0.05))
    residual = math.hypot(*(got[:2] - pose[:2]), a.reach * math.remainder(got[2] - pose[2], 2 * math.pi))
    assert residual <= 1e-7 * a.reach


def circle_poses(n=400, radius=60.0, centre=(0.0, 0.0), turn=2 * math.pi):
    phi = np.linspace(0, turn, n)
    return np.column_stack([centre[0] + radius * np.cos(phi), centre[1] + radius * np.sin(phi), phi + math.pi / 2])


@pytest.mark.parametrize("a", [ARM3, ARM4], ids=["closed-form", "dls"])
def test_branch_continuity_along_a_path(a):
    poses = circle_poses(turn=math.pi)  # the tool heading turns by 180° (the wrist range allows it)
    q = a.ik_path(poses)
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T).max()  # ~0.94 mm between poses
    # no jumps: joint steps stay of the order of the pose step over the distance to the joints
    assert np.max(np.abs(np.diff(q, axis=0))) < step / 10.0
    np.testing.assert_allclose(a.fk(q)[:, :2], poses[:, :2], atol=1e-6)
    heading_err = np.remainder(a.fk(q)[:, 2] - poses[:, 2] + math.pi, 2 * math.pi) - math.pi
    assert np.max(np.abs(heading_err)) < 1e-7
    if a is ARM3:
        assert np.all(q[:, 1] > 0) or np.all(q[:, 1] < 0)  # one elbow branch all along


def test_heading_unwrapped_through_a_full_turn():
    """The tool heading turns by 2π along the circle; the wrist joint follows without a 2π jump
    as long as it stays inside its ±170° range, which a full turn would not: IK must fail."""
    a = arm([180.0, 150.0, 50.0], Pose(0, -250, math.pi / 2), limit=350.0 / 2)
    with pytest.raises(UnreachableError) as exc:
        a.ik_path(circle_poses(radius=60.0))
    assert exc.value.reason == "joint limit" and exc.value.index > 0


def test_other_branch_used_when_first_leaves_limits():
    lim = PlanarArm(
        links=(100.0, 80.0), base=Pose(0, 0, 0), lower=(-3.0, -2.5), upper=(3.0, -0.05), joint_names=("a", "b")
    )
    poses = np.array([[120.0, 30.0, 0.0], [110.0, 50.0, 0.0]])
    q = lim.ik_path(poses)
    assert np.all(q[:, 1] < 0)
    np.testing.assert_allclose(lim.fk(q)[:, :2], poses[:, :2], atol=1e-9)


def test_out_of_reach_names_waypoint_pose_and_reason():
    poses = circle_poses(radius=60.0)
    poses[7, :2] = [900.0, 0.0]
    with pytest.raises(InfeasibleError) as exc:
        ARM3.ik_path(poses)
    err = exc.value
    assert isinstance(err, UnreachableError)
    assert err.index == 7 and err.reason == "out of reach"
    assert "waypoint 7" in str(err) and "x=900.000" in str(err) and "reachable distances" in str(err)


def test_singular_stretched_arm():
    a = arm([100.0, 80.0])
    with pytest.raises(UnreachableError) as exc:
        a.ik(Pose(180.0, 0.0, 0.0))
    assert exc.value.reason == "singular"


def test_singular_waypoint_on_a_path_is_named():
    a = arm([100.0, 80.0])
    poses = np.array([[150.0, 0.0, 0.0], [170.0, 0.0, 0.0], [180.0, 0.0, 0.0], [170.0, 10.0, 0.0]])
    with pytest.raises(UnreachableError) as exc:
        a.ik_path(poses)
    assert exc.value.index == 2 and exc.value.reason == "singular"
    assert "waypoint 2" in str(exc.value) and "x=180.000" in str(exc.value) and "stretched or folded" in str(exc.value)


def test_dls_out_of_reach_names_waypoint():
    reach = sum(ARM4.links)
    poses = np.array([ARM4.fk([0.3, 0.2, 0.1, 0.0]), ARM4.fk([0.32, 0.2, 0.1, 0.0]), [reach + 50.0, 5.0, 0.0]])
    with pytest.raises(UnreachableError) as exc:
        ARM4.ik_path(poses)
    assert exc.value.index == 2 and exc.value.reason == "out of reach" and "waypoint 2" in str(exc.value)


def test_joint_limit_reason():
    lim = PlanarArm(
        links=(100.0, 80.0), base=Pose(0, 0, 0), lower=(-0.5, -2.0), upper=(0.5, 2.0), joint_names=("shoulder", "elbow")
    )
    with pytest.raises(UnreachableError) as exc:
        lim.ik_path(np.array([[170.0, 0.0, 0.0], [0.0, 150.0, 0.0]]))
    assert exc.value.reason == "joint limit" and exc.value.index == 1
    assert "shoulder" in str(exc.value)


def test_from_config():
    cfg = load_config("configs/blade_cell.toml")
    a = PlanarArm.from_spec(cfg.arms[0])
    assert a.dof == 3 and a.joint_names == ("shoulder", "elbow", "wrist")
    q = a.ik(Pose(0.0, 10.0, 0.3))
    np.testing.assert_allclose(a.fk(q), [0.0, 10.0, 0.3], atol=1e-9)


def test_bad_input():
    with pytest.raises(ValueError, match="at least 2 joints"):
        arm([100.0])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        ARM3.ik_path(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="branch"):
        ARM3.ik_path(np.zeros((1, 3)), branch=2)
