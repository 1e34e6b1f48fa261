"""planner.motion.servo_dynamics / planner.jobs._compensation: the servo numbers from datasheet arithmetic
done here, and the wire plan's servo commands checked against an independent statics.

The statics: a position servo is a spring kp towards its goal, and the wire is conservative,
so the torque it puts on the joints is −∂E/∂q, E the elastic energy of the wire's equilibrium
between the clamps the joints reach. Here E(q) comes from forward kinematics written out in
this file and a GNB solve per joint perturbation; the planner uses the GNB end reactions and
the tool Jacobians instead. At rest kp (q_cmd − q) − ∂E/∂q = 0 must hold at every planned
step for the arms to be where the plan says.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planner import gnb
from planner.config import builtin_config_dir, load_config
from planner.errors import ConvergenceError
from planner.geometry import Pose
from planner.jobs import _compensation as wc
from planner.jobs import wire
from planner.motion.kinematics import PlanarArm
from planner.motion.servo_dynamics import servo_dynamics
from planner.motion.trajectory import JointTrajectory
from planner.servos import SERVO_MODELS

CONFIG = builtin_config_dir() / "wire_cell.toml"
# XM430-W350: 4.1 N·m stall at 12 V, P gain register 800 (KPP/128 PWM units per tick),
# 885 = 100 % PWM, 4096 ticks per revolution, 46 rpm no load
KP = 4.1 * (800 / 128) * (4096 / (2 * math.pi)) / 885  # N·m/rad
DAMPING = 4.1 / (46 * 2 * math.pi / 60)  # N·m·s/rad


@pytest.fixture(scope="module")
def plan():
    return wire.plan_wire(load_config(CONFIG))


@pytest.fixture(scope="module")
def plain():
    config = load_config(CONFIG)
    return wire.plan_wire(dataclasses.replace(config, job=dataclasses.replace(config.job, compensate_servo_load=False)))


def test_servo_model_from_the_datasheet():
    xm = servo_dynamics(SERVO_MODELS["XM430-W350"])
    assert xm.kp == pytest.approx(KP, rel=1e-12)
    assert xm.damping == pytest.approx(DAMPING, rel=1e-12)
    assert xm.following_lag == pytest.approx(DAMPING / KP, rel=1e-12) == pytest.approx(0.0451, abs=1e-4)
    # PWM saturates where (800/128) · e · 4096/(2π) = 885 → e = 0.2172 rad (12.4 deg)
    assert xm.saturation_error == pytest.approx(885 * 128 / 800 * 2 * math.pi / 4096, rel=1e-12)
    assert xm.mass == 0.082
    xl = servo_dynamics(SERVO_MODELS["XL430-W250"])
    assert xl.stall_torque == 1.4 and xl.no_load_speed == pytest.approx(57 * 2 * math.pi / 60)
    assert xl.kp == pytest.approx(1.4 * (640 / 128) * (4096 / (2 * math.pi)) / 885, rel=1e-12)


def _fk(spec, q):
    """Tool pose (x, y, heading) of a planar serial arm without tool offset, written out."""
    heading, x, y = spec.base.heading, spec.base.x, spec.base.y
    for length, angle in zip(spec.links, q):
        heading += angle
        x, y = x + length * math.cos(heading), y + length * math.sin(heading)
    return x, y, heading


def _energy(config, q, guess):
    """Elastic energy (N·mm) of the wire's equilibrium between the clamps at joint angles q."""
    left, right = config.arms
    a, b = _fk(left, q[:3]), _fk(right, q[3:])
    w = gnb.solve(
        Pose(*a),
        Pose(b[0], b[1], b[2] - math.pi),
        config.wire.length,
        EI=config.wire.bending_stiffness,
        guess=guess,
        stability=False,
    )
    return w.elastic_energy


@pytest.mark.parametrize("which", [0, 60, -1])
def test_commands_hold_the_arms_at_the_planned_angles(plan, which):
    config = plan.config
    assert all(not any((a.tool.x, a.tool.y, a.tool.heading)) for a in config.arms)  # what _fk covers
    st = plan.steps[which]
    h = 1e-5
    grad = np.array(
        [
            (_energy(config, st.q + h * e, st.shape) - _energy(config, st.q - h * e, st.shape)) / (2 * h)
            for e in np.eye(6)
        ]
    )  # N·mm/rad
    spring = KP * (st.command - st.q)  # N·m the servos add to hold the arms at q
    assert np.max(np.abs(spring)) > 0.02  # a load worth compensating
    assert spring - 1e-3 * grad == pytest.approx(np.zeros(6), abs=1e-6 * np.max(np.abs(spring)) + 1e-9)


def test_held_equilibrium_of_a_command_is_the_planned_step(plan):
    config = plan.config
    for st in (plan.steps[0], plan.steps[-1]):
        q, shape = wc.held_equilibrium(config, st.command, st.shape)
        assert q == pytest.approx(st.q, abs=1e-10)
        assert np.max(np.hypot(shape.x - st.shape.x, shape.y - st.shape.y)) < 1e-6
        # commanding the planned angles themselves: the arms give the way the commands correct
        q_plain, _ = wc.held_equilibrium(config, st.q, st.shape)
        assert np.array_equal(np.sign(q_plain - st.q), np.sign(st.q - st.command))
        assert np.max(np.abs(q_plain - st.q)) > 5e-4
    with pytest.raises(ConvergenceError, match="did not converge"):
        wc.held_equilibrium(config, plan.steps[0].command, plan.steps[0].shape, max_iterations=1)


def test_clamp_poses_are_the_planned_wire_poses(plan):
    arms = [PlanarArm.from_spec(a) for a in plan.config.arms]
    for st in plan.steps[::30]:
        for got, want in zip(wc.clamp_poses(arms, st.q), (st.left, st.right)):
            assert [got.x, got.y] == pytest.approx([want.x, want.y], abs=1e-6)
            assert math.remainder(got.heading - want.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="6 joint angles"):
        wc.clamp_poses(arms, np.zeros(5))


def test_plan_reports_the_compensation(plan, plain):
    servo = plan.info["servo_compensation"]
    correction = max(float(np.max(np.abs(st.command - st.q))) for st in plan.steps)
    # the servos' lag b/kp and half the 10 ms streaming period
    assert servo == {
        "compensated": True,
        "lead_s": pytest.approx(DAMPING / KP + 0.005, rel=1e-12),
        "max_correction_rad": pytest.approx(correction, rel=1e-12),
    }
    facts = wire.summary(plan)["wire"]
    assert facts["servo_compensation"] is True
    assert facts["servo_correction_max_deg"] == pytest.approx(math.degrees(correction))
    assert 0.3 < facts["servo_correction_max_deg"] < 3.0
    assert facts["servo_lead_ms"] == pytest.approx(50.09, abs=0.01)
    # switched off: the planned angles are streamed as they are, at once
    assert plain.info["servo_compensation"] == {"compensated": False, "lead_s": 0.0, "max_correction_rad": 0.0}
    assert all(np.array_equal(st.command, st.q) for st in plain.steps)
    assert plain.trajectory.q[0] == pytest.approx(plain.steps[0].q, abs=1e-12)
    assert plain.steps[0].time == 0.0
    assert wire.summary(plain)["wire"]["servo_lead_ms"] == 0.0
    # the same wire motion either way
    for a, b in zip(plan.steps, plain.steps):
        assert np.array_equal(a.q, b.q) and a.left == b.left and a.right == b.right


def _ramp(n=11, rate=100.0):
    t = np.arange(n) / rate
    q = np.column_stack([t, -t])
    q[-1] = q[-2]
    qd = np.ones((n, 2)) * [1.0, -1.0]
    qd[-1] = 0.0
    return JointTrajectory(t, q, qd, np.zeros((n, 2)), ("a", "b"), rate, {"path_s": t.copy(), "note": "x"})


def test_hold_at_end_appends_samples_at_rest():
    traj = _ramp()
    held = wc.hold_at_end(traj, 0.0451)
    assert len(held) == len(traj) + 5
    assert np.allclose(np.diff(held.t), 0.01) and held.t[: len(traj)] == pytest.approx(traj.t)
    assert np.array_equal(held.q[len(traj) :], np.repeat(traj.q[-1:], 5, axis=0))
    assert np.all(held.qd[len(traj) - 1 :] == 0) and np.all(held.qdd[len(traj) - 1 :] == 0)
    assert len(held.info["path_s"]) == len(held) and held.info["note"] == "x"
    assert len(wc.hold_at_end(traj, 0.05)) == len(traj) + 5  # whole periods: no extra sample
    assert len(wc.hold_at_end(traj, 0.0)) == len(traj)
    with pytest.raises(ValueError, match=">= 0"):
        wc.hold_at_end(traj, -0.01)
    moving = dataclasses.replace(traj, qd=np.ones((len(traj), 2)))
    with pytest.raises(ValueError, match="end at rest"):
        wc.hold_at_end(moving, 0.05)
