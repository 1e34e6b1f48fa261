"""planner.jobs.wire: the quasi-static wire job, checked step by step with independent references.

Every step's shape is an equilibrium (moment balance fit, shooting on the Kirchhoff
equations for a few), stable (the shooting reference's conjugate-point test and the base-
costate chart), elastic, free of crossings (a parametric segment test unlike
planner.crossings) and held by both arms (forward kinematics); the trajectory is checked
by finite differences. A snap-through on the straight interpolation triggers the costate
search; impossible requests fail with clear errors before anything is written.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
import rod_shooting
import wire_reference as ref
from hypothesis import given, settings
from hypothesis import strategies as hst

from planner import gnb
from planner.config import builtin_config_dir, load_config, load_config_text
from planner.errors import ConfigError, InfeasibleError
from planner.geometry import Pose
from planner.jobs import wire
from planner.jobs.wire import _plan as wire_plan
from planner.motion.kinematics import PlanarArm
from planner.rod._costate_chart import costates_from_shape, integrate

CONFIG = builtin_config_dir() / "wire_cell.toml"
THIN = ("radius = 0.4 ", "radius = 0.15 ")  # a thinner wire: stability, not strain, limits the motion
#: the planar check only (no shear modulus): the planar fold, not the flip out of the plane
#: that the spatial check finds first on these motions (tests/test_wire_spatial.py)
PLANAR = ("shear_modulus = ", "# shear_modulus = ")
# Arch up to arch down (both tangents flipped): the straight interpolation reaches a fold.
FLIP = ([[0, 0, 80], [180, 0, -80]], [[0, 0, -80], [180, 0, 80]])


def cell(start=None, goal=None, steps=None, edits=()):
    text = CONFIG.read_text(encoding="utf-8")
    for key, value in (("start", start), ("goal", goal), ("steps", steps)):
        if value is not None:
            text, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
            assert n == 1
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    return load_config_text(text, "edited_wire_cell.toml")


@pytest.fixture(scope="module")
def demo():
    calls = []
    plan = wire.plan_wire(load_config(CONFIG), progress=lambda stage, f: calls.append((stage, f)))
    return plan, calls


@pytest.fixture(scope="module")
def detour():
    return wire.plan_wire(cell(*FLIP, steps=60, edits=[THIN, PLANAR]))


def arms_of(config):
    return [PlanarArm.from_spec(a) for a in config.arms]


def check_every_step(plan):
    """Equilibrium, stability, strain, crossings and reach at every step, independently."""
    config, spec = plan.config, plan.config.wire
    L = spec.length
    left_arm, right_arm = arms_of(config)
    shapes = [st.shape for st in plan.steps]
    # equilibrium: moment affine in position (the elastica), ends at the commanded clamps
    for st in plan.steps:
        w = st.shape
        assert ref.equilibrium_residual(w.s, w.x, w.y, w.curvature, L) < 1e-6
        assert w.length == pytest.approx(L, rel=1e-9)
        for pose, k in ((st.left, 0), (st.right, -1)):
            assert math.hypot(w.x[k] - pose.x, w.y[k] - pose.y) < 1e-8 * L
            assert math.remainder(w.heading[k] - pose.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    # stability by the conjugate-point test in the base-costate chart, every step
    a = np.array([costates_from_shape(w.start, w.s, w.x, w.y, w.curvature, L) for w in shapes])
    chart = integrate(Pose(0, 0, 0), a, L)
    assert np.all(chart.stable)
    assert all(st.stability_margin > 0 and st.shape.stable for st in plan.steps)
    # strain from the sampled curvature
    strains = [float(np.max(np.abs(w.curvature))) * spec.radius for w in shapes]
    assert max(strains) <= spec.yield_strain
    assert [st.max_strain for st in plan.steps] == pytest.approx(strains, rel=1e-12)
    for st in plan.steps:
        w = st.shape
        assert not ref.self_crosses(w.points[::4])  # the element nodes (chord error < 0.05 mm)
        ql, qr = st.q[:3], st.q[3:]
        # both arms hold their clamps: tool pose = wire pose (left) and wire pose + pi (right)
        for arm, q, pose, flip in ((left_arm, ql, st.left, 0.0), (right_arm, qr, st.right, math.pi)):
            tool = arm.fk(q)
            assert tool[:2] == pytest.approx([pose.x, pose.y], abs=1e-6)
            assert math.remainder(tool[2] - pose.heading - flip, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
            assert np.all(q >= arm.lower) and np.all(q <= arm.upper)
        # no link crosses the wire, except the clamp segment against the clamping link
        wire_seg = ref.polyline(w.points)
        for side, (arm, q) in enumerate(((left_arm, ql), (right_arm, qr))):
            hits = ref.segments_cross(wire_seg, ref.polyline(arm.joint_points(q)))
            hits[0 if side == 0 else -1, -1] = False
            assert not hits.any()
        assert not ref.segments_cross(
            ref.polyline(left_arm.joint_points(ql)), ref.polyline(right_arm.joint_points(qr))
        ).any()


def check_trajectory(plan):
    traj, config = plan.trajectory, plan.config
    joints = config.joints
    assert traj.dof == 6 and traj.joint_names == tuple(j.name for j in joints)
    vmax = np.array([j.max_velocity for j in joints])
    amax = np.array([j.max_acceleration for j in joints])
    dt = 1.0 / traj.rate_hz
    assert np.allclose(np.diff(traj.t), dt)
    # finite differences of the sampled positions: averages of the true velocity/acceleration
    v_fd = np.diff(traj.q, axis=0) / dt
    a_fd = np.diff(traj.q, 2, axis=0) / dt**2
    assert np.all(np.abs(v_fd) <= vmax * (1 + 1e-6))
    assert np.all(np.abs(a_fd) <= amax * (1 + 1e-6))
    assert np.all(np.abs(traj.qd) <= vmax * (1 + 1e-9)) and np.all(np.abs(traj.qdd) <= amax * (1 + 1e-9))
    # the reported velocities are the derivative of the positions (central differences)
    mid = 0.5 * (traj.qd[2:] + traj.qd[:-2])
    assert np.max(np.abs((traj.q[2:] - traj.q[:-2]) / (2 * dt) - mid)) < 0.02 * np.max(vmax)
    # start and end at rest, at the first and last step's commands
    assert np.all(traj.qd[0] == 0) and np.all(traj.qd[-1] == 0) and np.all(traj.qdd[-1] == 0)
    assert traj.q[0] == pytest.approx(plan.steps[0].command, abs=1e-9)
    assert traj.q[-1] == pytest.approx(plan.steps[-1].command, abs=1e-9)
    # synchronised: the lead before each step's time both arms are commanded that step's
    # servo goals (within the joint motion of half a sample)
    lead = plan.info["servo_compensation"]["lead_s"]
    times = np.array([st.time for st in plan.steps])
    assert np.all(np.diff(times) > 0) and times[0] == lead
    half = 0.5 * np.max(np.abs(np.diff(traj.q, axis=0)), axis=0) + 1e-9
    for st in plan.steps:
        k = int(round((st.time - lead) * traj.rate_hz))
        assert np.all(np.abs(traj.q[k] - st.command) <= half)
    # the stream ends once the arms have arrived (the lead after the last command)
    assert traj.t[-1] >= times[-1] and traj.t[-2] < times[-1] + dt
    cap = config.job.max_gripper_speed
    if cap is not None:
        check_gripper_speed(plan, cap)


def check_gripper_speed(plan, cap):
    """Both grippers within ``cap`` (mm/s): commanded (finite differences of the forward
    kinematics of the streamed samples) and real (chords between the steps' clamp positions
    over the time between the steps)."""
    traj = plan.trajectory
    left_arm, right_arm = arms_of(plan.config)
    for arm, q in ((left_arm, traj.q[:, :3]), (right_arm, traj.q[:, 3:])):
        p = arm.fk(q)[:, :2]
        assert np.max(np.hypot(*np.diff(p, axis=0).T)) * traj.rate_hz <= cap * (1 + 1e-6)
    times = np.array([st.time for st in plan.steps])
    for poses in ([st.left for st in plan.steps], [st.right for st in plan.steps]):
        xy = np.array([[p.x, p.y] for p in poses])
        assert np.max(np.hypot(*np.diff(xy, axis=0).T) / np.diff(times)) <= cap * (1 + 1e-6)


def test_demo_every_step_is_an_admissible_equilibrium(demo):
    plan, _ = demo
    assert plan.method == "straight interpolation of the gripper poses" and plan.attempts == ()
    assert len(plan.steps) == plan.config.job.steps + 1
    job = plan.config.job
    assert plan.steps[0].left == job.start[0] and plan.steps[-1].right.x == pytest.approx(job.goal[1].x)
    check_every_step(plan)


@pytest.mark.parametrize("which", [0, "mid", -1])
def test_demo_shapes_match_the_shooting_reference(demo, which):
    plan, _ = demo
    st = plan.steps[len(plan.steps) // 2 if which == "mid" else which]
    EI = plan.config.wire.bending_stiffness
    gap, sol = ref.shooting_check(st.shape, EI)
    assert gap < 1e-6 * st.shape.length
    assert sol.stable
    assert st.energy == pytest.approx(0.5 * EI * sol.quality, rel=1e-7)


def test_demo_trajectory(demo):
    plan, calls = demo
    check_trajectory(plan)
    assert plan.trajectory.duration <= 20.0
    # the demo's gripper speed cap binds, on the real grippers (so check_gripper_speed tests
    # something): the chords between steps over the time between them
    times = np.diff([st.time for st in plan.steps])
    fastest = max(
        np.max(np.hypot(np.diff([p.x for p in poses]), np.diff([p.y for p in poses])) / times)
        for poses in ([st.left for st in plan.steps], [st.right for st in plan.steps])
    )
    assert 0.99 * plan.config.job.max_gripper_speed < fastest
    # progress: (stage, fraction) with fractions in [0, 1], ending with done
    assert all(isinstance(s, str) and 0.0 <= f <= 1.0 for s, f in calls)
    assert calls[-1] == ("done", 1.0)
    assert any(s.startswith("equilibria") for s, _ in calls)


def test_straight_interpolation_through_a_fold_finds_a_detour(detour):
    plan = detour
    assert len(plan.attempts) == 1
    assert re.search(r"unstable|no wire equilibrium near the previous step's \(a fold", plan.attempts[0])
    assert "costate path" in plan.method
    failed = int(re.search(r"fails at step (\d+)", plan.attempts[0]).group(1))
    # independently: the shooting reference, continued along the straight interpolation
    # from a few steps before, reaches an unstable equilibrium or loses it (a fold: no
    # equilibrium nearby) by the step after the reported one
    job, spec = plan.config.job, plan.config.wire
    u = np.linspace(0.0, 1.0, job.steps + 1)
    left = wire.interpolate_poses(job.start[0], job.goal[0], u)
    right = wire.interpolate_poses(job.start[1], job.goal[1], u)
    first = max(0, failed - 3)
    w = None
    for k in range(first + 1):
        w = gnb.solve(left[k], right[k], spec.length, guess=w)
    guess, turning, lost = w.nodes[0, 3:6], w.heading[-1] - w.heading[0], None
    for k in range(first, min(failed + 1, job.steps) + 1):
        a, b = left[k], right[k]
        end_theta = b.heading + 2 * math.pi * round((a.heading + turning - b.heading) / (2 * math.pi))
        try:
            sol = rod_shooting.solve_clamped(
                (a.x, a.y, a.heading), (b.x, b.y, b.heading), spec.length, guess=guess, end_theta=end_theta, samples=401
            )
        except RuntimeError:
            lost = k
            break
        if not sol.stable:
            lost = k
            break
        guess, turning = (sol.m[0], sol.nx[0], sol.ny[0]), sol.theta[-1] - sol.theta[0]
    assert lost is not None and first < lost <= failed + 1
    # the detour starts and ends at the requested grippers, and every step is admissible
    for st, (a, b) in ((plan.steps[0], job.start), (plan.steps[-1], job.goal)):
        for got, want in ((st.left, a), (st.right, b)):
            assert [got.x, got.y] == pytest.approx([want.x, want.y], abs=1e-6)
            assert math.remainder(got.heading - want.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
    # the goal shape is the other arch (bulging downwards), reached without a snap
    assert np.mean(plan.steps[0].shape.y) > 0 > np.mean(plan.steps[-1].shape.y)
    check_every_step(plan)
    check_trajectory(plan)


def test_no_alternative_is_reported_with_the_step_and_reason():
    # tangents turned past vertical on a thin wire: the strain limit blocks every attempt
    with pytest.raises(InfeasibleError) as info:
        wire.plan_wire(cell([[0, 0, 100], [150, 0, -100]], [[0, 0, -100], [150, 0, 100]], steps=40, edits=[THIN]))
    msg = str(info.value)
    assert msg.startswith("no admissible wire motion: the straight interpolation of the gripper poses fails at step ")
    assert (
        "exceeds the yield strain 0.01" in msg and "the search in the wire's base costates found no alternative" in msg
    )
    assert "the straight costate path:" in msg


@pytest.mark.parametrize(
    "start, goal, edits, pattern",
    [
        # goal beyond the left arm's reach
        (
            [[0, 0, 90], [150, 0, -90]],
            [[0, 300, 90], [150, 300, -90]],
            [],
            r"^the goal state is not admissible: the left arm cannot hold its gripper there: .*out of reach",
        ),
        # the thick demo wire bent too sharply at the start
        (
            [[0, 0, 30], [150, 0, -30]],
            None,
            [],
            r"^the start state is not admissible: bending strain 0.011\d* exceeds "
            r"the yield strain 0.01 .*bent permanently",
        ),
        # the arch flip on a wider grip: the straight interpolation reaches a fold, no detour
        (
            [[0, 0, 80], [200, 0, -80]],
            [[0, 0, -80], [200, 0, 80]],
            [THIN, PLANAR],
            r"^no admissible wire motion: the straight interpolation of the gripper poses fails at step \d+ of 20: "
            r"(the wire equilibrium is unstable|no wire equilibrium near the previous step's \(a fold: the wire would "
            r"snap through\)).*found no alternative",
        ),
        # grippers farther apart than the wire is long
        (
            None,
            [[0, 0, 90], [400, 0, -90]],
            [],
            r"^the goal state is not admissible: the grippers are 400.0 mm apart "
            r"but the wire is 240 mm long",
        ),
    ],
)
def test_bad_requests_fail_before_anything_is_written(tmp_path, start, goal, edits, pattern):
    config = cell(start, goal, steps=20, edits=edits)
    out = tmp_path / "plan"
    with pytest.raises(InfeasibleError) as info:
        wire.write_plan(wire.plan_wire(config), out)
    assert re.search(pattern, str(info.value)), str(info.value)
    assert not out.exists()


def test_blade_cell_is_refused():
    with pytest.raises(ConfigError, match="wire planner needs"):
        wire.plan_wire(load_config(builtin_config_dir() / "blade_cell.toml"))


@pytest.mark.parametrize("heading, crosses", [(0.0, True), (90.0, False), (-30.0, False)])
def test_step_check_finds_self_crossings_like_the_reference(heading, crosses):
    # one full extra turn between clamps 30 mm apart: a loop, which crosses itself when the
    # clamps point along the chord
    c = wire_plan._Cell.from_config(cell(edits=[THIN]))
    w = gnb.solve(
        Pose.from_degrees(0, 0, heading),
        Pose.from_degrees(30, 0, heading),
        240.0,
        winding=1,
        radius=0.15,
        yield_strain=0.01,
    )
    assert w.stable and w.elastic and w.total_turning == pytest.approx(2 * math.pi)
    assert ref.self_crosses(w.points) == crosses
    if crosses:
        with pytest.raises(wire.StepFailure, match=r"^step 7 of 120: the wire crosses itself \(near s = "):
            wire_plan._check_shape(c, w, None, 7)
    else:
        wire_plan._check_shape(c, w, None, 7)


def test_step_check_names_the_link_a_wire_crosses(demo):
    plan, _ = demo
    c = wire_plan._Cell.from_config(plan.config)
    shapes = [st.shape for st in plan.steps[:3]]
    ql = np.array([st.q[:3] for st in plan.steps[:3]])
    qr = np.array([st.q[3:] for st in plan.steps[:3]])
    assert wire_plan._first_collision(c, ql, qr, shapes) is None
    # stretch the right arm straight at the top of the first arch: its first link cuts the wire
    top = np.argmax(shapes[0].y)
    base = plan.config.arms[1].base
    aim = math.atan2(shapes[0].y[top] - base.y, shapes[0].x[top] - base.x) - base.heading
    qr_bad = qr.copy()
    qr_bad[1] = [aim, 0.0, 0.0]
    right = PlanarArm.from_spec(plan.config.arms[1])
    hits = ref.segments_cross(ref.polyline(shapes[1].points), ref.polyline(right.joint_points(qr_bad[1])))
    assert hits.any()
    link = int(np.argwhere(hits)[0][1]) + 1
    failure = wire_plan._first_collision(c, ql, qr_bad, shapes)
    assert failure is not None and failure.index == 1
    assert re.search(rf"crosses link {link} of the right arm", str(failure))


def _moved_cell(config, angle, dx, dy):
    co, si = math.cos(angle), math.sin(angle)

    def move(p):
        return Pose(dx + co * p.x - si * p.y, dy + si * p.x + co * p.y, p.heading + angle)

    arms = tuple(dataclasses.replace(a, base=move(a.base)) for a in config.arms)
    job = dataclasses.replace(
        config.job, start=tuple(map(move, config.job.start)), goal=tuple(map(move, config.job.goal))
    )
    return dataclasses.replace(config, arms=arms, job=job), move


@settings(max_examples=3)
@given(hst.floats(-math.pi, math.pi), hst.floats(-1000, 1000), hst.floats(-1000, 1000))
def test_moving_the_whole_cell_changes_nothing_but_the_frame(angle, dx, dy):
    config = cell(steps=20)
    plan = wire.plan_wire(config)
    moved_config, move = _moved_cell(config, angle, dx, dy)
    moved = wire.plan_wire(moved_config)
    assert moved.trajectory.duration == pytest.approx(plan.trajectory.duration, abs=1e-9)
    assert np.allclose(moved.trajectory.q, plan.trajectory.q, atol=1e-7)
    for a, b in zip(plan.steps, moved.steps):
        p = move(Pose(float(a.shape.x[-1]), float(a.shape.y[-1]), float(a.shape.heading[-1])))
        assert [b.shape.x[-1], b.shape.y[-1]] == pytest.approx([p.x, p.y], abs=1e-7)
        assert b.energy == pytest.approx(a.energy, rel=1e-9)
        assert b.stability_margin == pytest.approx(a.stability_margin, rel=1e-6)
