"""The servos' give under the wire's end loads and their following lag, predicted without
the simulator, and joint commands that make up for both.

A Dynamixel in position mode (and the MuJoCo position actuator that models it, see
:mod:`sim.servo`) is a spring of stiffness ``kp`` towards its goal: at rest
``kp (q_goal − q) + τ_ext = 0``. The wire loads both grippers (its end reactions, from
:func:`planner.gnb.solve`), so the arms settle at ``q = q_goal + τ_ext(q) / kp`` with
``τ_ext = Jᵀ w`` (``J`` the tool Jacobian of :class:`planner.kinematics.PlanarArm`, ``w``
the force and moment the wire applies to the gripper at the clamp point), and the wire at
the GNB equilibrium between the clamp poses those joint angles reach. This module solves
that coupled equilibrium by fixed-point iteration (the wire is much softer than the
servos: each iteration gains about two digits).

:func:`load_compensated` turns this around: commanding ``q − τ_ext(q)/kp`` makes the arms
come to rest *at* the planned ``q`` (exactly: there the wire is the planned shape, so its
loads are the planned ones). It re-times the compensated joint path under the same limits.

In motion a position servo with back-EMF damping ``b`` also trails a ramp by the time
``b/kp`` (:func:`servo_lag`, 45 ms for the XM430-W350 at its factory P gain);
:func:`with_lead` streams every target that much earlier (same velocities and
accelerations, so the same limit checks pass). :func:`compensated` does both.

Units: rad, N·m (joint torques), N·m/rad (stiffness); poses mm and rad; GNB forces N and
moments N·mm (EI in N·mm²).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from planner import gnb, timing
from planner.config import CellConfig
from planner.errors import ConvergenceError
from planner.geometry import Pose
from planner.gnb import GNBResult
from planner.kinematics import PlanarArm
from planner.trajectory import JointTrajectory
from planner.wire import WirePlan, step_times
from sim import servo as sv
from sim.cell import CLAMP_YAW

FloatArray = NDArray[np.float64]


def joint_stiffness(config: CellConfig) -> FloatArray:
    """Position-servo stiffness ``kp`` (N·m/rad) of every joint, config order."""
    return np.array([sv.servo_dynamics(j.servo.model).kp for j in config.joints])


def clamp_poses(config: CellConfig, q: FloatArray) -> tuple[Pose, Pose]:
    """The wire's end poses (mm, rad) held by the two grippers at joint angles ``q`` (rad)."""
    arms = [PlanarArm.from_spec(a) for a in config.arms]
    tools = [arm.fk(part) for arm, part in zip(arms, np.split(np.asarray(q, float), [arms[0].dof]))]
    return tuple(Pose(float(t[0]), float(t[1]), float(t[2]) - yaw)  # type: ignore[return-value]
                 for t, yaw in zip(tools, CLAMP_YAW))


def wire_joint_torques(config: CellConfig, q: FloatArray, shape: GNBResult) -> FloatArray:
    """Joint torques (N·m, config order) that the wire of equilibrium ``shape`` exerts on the
    arms at joint angles ``q`` (rad): ``Jᵀ w`` per arm, ``w`` = minus the gripper's reaction."""
    arms = [PlanarArm.from_spec(a) for a in config.arms]
    loads = (np.array([-shape.force[0], -shape.force[1], -shape.moment]),
             np.array([-shape.end_force[0], -shape.end_force[1], -shape.end_moment]))
    out = []
    for arm, part, w in zip(arms, np.split(np.asarray(q, float), [arms[0].dof]), loads):
        J = arm.jacobian(part)  # d(x [mm], y [mm], heading)/dq: Jᵀw is in N·mm
        out.append(1e-3 * (J.T @ w))
    return np.concatenate(out)


def held_equilibrium(config: CellConfig, q_goal: FloatArray, guess: GNBResult, *, tol: float = 1e-12,
                     max_iterations: int = 30) -> tuple[FloatArray, GNBResult]:
    """Joint angles (rad) and wire shape at rest when the servos hold ``q_goal`` (rad) against
    the wire; ``guess`` is the wire's shape near there (e.g. the planned one). Raises
    :class:`ConvergenceError` if the joint update does not fall below ``tol`` rad."""
    assert config.wire is not None
    q_goal = np.asarray(q_goal, dtype=float)
    k = joint_stiffness(config)
    q, shape, step = q_goal.copy(), guess, np.inf
    for it in range(1, max_iterations + 1):
        a, b = clamp_poses(config, q)
        shape = gnb.solve(a, b, length=config.wire.length, EI=config.wire.bending_stiffness, guess=shape,
                          stability=False)
        q_new = q_goal + wire_joint_torques(config, q, shape) / k
        step, q = float(np.max(np.abs(q_new - q))), q_new
        if step < tol:
            a, b = clamp_poses(config, q)
            shape = gnb.solve(a, b, length=config.wire.length, EI=config.wire.bending_stiffness, guess=shape,
                              stability=False)
            return q, shape
    raise ConvergenceError(f"the arm-wire equilibrium did not converge: last joint update {step:.3g} rad",
                           iterations=max_iterations, residual=step)


def load_compensated(plan: WirePlan) -> WirePlan:
    """The plan with joint targets that pre-load the servos against the wire: each step's
    command is ``q − τ_ext(q, shape)/kp`` (rad), the joint path through those commands is
    time-parametrised under the config's velocity and acceleration limits and joint ranges,
    and the steps get their new times. Shapes, clamp poses and ``step.q`` (where the arms
    will be) are unchanged; ``info["load_compensation_rad"]`` is the largest correction."""
    config = plan.config
    k = joint_stiffness(config)
    q = np.array([st.q for st in plan.steps])
    command = q - np.array([wire_joint_torques(config, st.q, st.shape) for st in plan.steps]) / k
    joints = config.joints
    traj = timing.parametrize(command, np.array([j.max_velocity for j in joints]),
                              np.array([j.max_acceleration for j in joints]), rate_hz=plan.trajectory.rate_hz,
                              joint_names=tuple(j.name for j in joints), qmin=np.array([j.lower for j in joints]),
                              qmax=np.array([j.upper for j in joints]))
    times = step_times(traj, command)
    steps = tuple(dataclasses.replace(st, time=float(t)) for st, t in zip(plan.steps, times))
    info = {**plan.info, "load_compensation_rad": float(np.max(np.abs(command - q)))}
    return dataclasses.replace(plan, steps=steps, trajectory=traj, info=info)


def servo_lag(config: CellConfig) -> float:
    """The longest ramp-following lag ``b/kp`` (s) of the cell's servos (damping over gain)."""
    return max(sv.servo_dynamics(j.servo.model).following_lag for j in config.joints)


def with_lead(trajectory: JointTrajectory, lead: float) -> JointTrajectory:
    """``trajectory`` commanded ``lead`` seconds early: sample k holds the state at
    ``t_k + lead`` (linear interpolation; the last state is held at the end)."""
    if not lead >= 0:
        raise ValueError(f"lead must be >= 0 s, got {lead!r}")
    t = trajectory.t
    ahead = np.minimum(t + lead, t[-1])

    def shift(a: FloatArray) -> FloatArray:
        return np.column_stack([np.interp(ahead, t, a[:, j]) for j in range(a.shape[1])])

    hold = ahead >= t[-1]
    qd, qdd = shift(trajectory.qd), shift(trajectory.qdd)
    qd[hold], qdd[hold] = 0.0, 0.0
    return dataclasses.replace(trajectory, q=shift(trajectory.q), qd=qd, qdd=qdd,
                               info={**trajectory.info, "lead_s": float(lead)})


def compensated(plan: WirePlan) -> WirePlan:
    """:func:`load_compensated` and then :func:`with_lead` by :func:`servo_lag`: the commands
    to stream so that the arms (and the wire) follow the plan. Step times are those of the
    re-timed path (when the arms should be there)."""
    comp = load_compensated(plan)
    lead = servo_lag(plan.config)
    return dataclasses.replace(comp, trajectory=with_lead(comp.trajectory, lead),
                               info={**comp.info, "lead_s": lead})


__all__ = ["joint_stiffness", "clamp_poses", "wire_joint_torques", "held_equilibrium", "load_compensated",
           "servo_lag", "with_lead", "compensated"]
