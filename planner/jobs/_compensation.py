"""Joint commands that make position servos hold the wire job's planned joint angles.

A Dynamixel in position mode is a spring of stiffness ``kp`` towards its goal
(:mod:`planner.motion.servo_dynamics`): at rest ``kp (q_goal − q) + τ_ext = 0``. The wire loads both
grippers with its end reactions (:func:`planner.gnb.solve`), which act on the joints as
``τ_ext = Jᵀ w`` (``J`` the tool Jacobian of :class:`planner.motion.kinematics.PlanarArm`, ``w``
the force and moment the wire applies to the gripper at the clamp point). Commanding
the planned ``q`` would leave the arms at ``q + τ_ext/kp``; commanding

    ``q_cmd = q − τ_ext(q) / kp``                       (:func:`load_corrections`)

makes them come to rest *at* ``q``, exactly: there the wire is the planned shape, so its
loads are the planned ones. :func:`held_equilibrium` predicts, the other way round, where
arms and wire come to rest for a given command (fixed-point iteration on the coupled
servo-wire equilibrium; the wire is much softer than the servos, each iteration gains
about two digits).

In motion a position servo with back-EMF damping ``b`` also trails a ramp by the time
``b/kp`` (:func:`servo_lag`, 45 ms for the XM430-W350 at its factory P gain), and a goal
streamed at ``rate_hz`` is held for a period, half a period late on average: the commands
lead the arms by the sum (:func:`command_lead`, 50 ms at 100 Hz), so the arms pass each
planned step that long after the command does, and the stream ends with the last command
held that long (:func:`hold_at_end`) while the arms arrive. :func:`planner.jobs.wire.plan_wire` does all this
when ``[job] compensate_servo_load`` is true.

Units: rad, N·m (joint torques), N·m/rad (stiffness), s; poses mm and rad; GNB forces N
and moments N·mm (EI in N·mm²).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from planner import gnb
from planner.clamps import wire_pose
from planner.config import CellConfig, JointSpec
from planner.errors import ConvergenceError
from planner.geometry import Pose
from planner.gnb import GNBResult
from planner.motion.kinematics import PlanarArm
from planner.motion.servo_dynamics import servo_dynamics
from planner.motion.trajectory import JointTrajectory
from planner.types import FloatArray

__all__ = [
    "joint_stiffness",
    "servo_lag",
    "command_lead",
    "clamp_poses",
    "wire_joint_torques",
    "load_corrections",
    "held_equilibrium",
    "hold_at_end",
]


def joint_stiffness(joints: Sequence[JointSpec]) -> FloatArray:
    """Position-servo stiffness ``kp`` (N·m/rad) of every joint, in the order given."""
    return np.array([servo_dynamics(j.servo.model).kp for j in joints])


def servo_lag(joints: Sequence[JointSpec]) -> float:
    """The longest ramp-following lag ``b/kp`` (s) of the joints' servos."""
    return max(servo_dynamics(j.servo.model).following_lag for j in joints)


def command_lead(joints: Sequence[JointSpec], rate_hz: float) -> float:
    """How long (s) the commands streamed at ``rate_hz`` must lead the arms: the servos'
    lag :func:`servo_lag` plus half a period (each goal is held for the period after it is
    sent, so on average the goal is half a period behind the trajectory)."""
    return servo_lag(joints) + 0.5 / rate_hz


def _split(arms: Sequence[PlanarArm], q: FloatArray) -> list[FloatArray]:
    q = np.asarray(q, dtype=float)
    if q.shape[-1] != sum(a.dof for a in arms):
        raise ValueError(f"expected {sum(a.dof for a in arms)} joint angles per row, got shape {q.shape}")
    return np.split(q, np.cumsum([a.dof for a in arms])[:-1], axis=-1)


def clamp_poses(arms: Sequence[PlanarArm], q: FloatArray) -> tuple[Pose, Pose]:
    """The wire's end poses (mm, rad) held by the two grippers at joint angles ``q`` (rad):
    the left tool pose, and the right tool pose turned by π (the wire leaves both clamps
    along +x_tool, see :mod:`planner.jobs.wire`)."""
    left, right = (Pose(*(float(v) for v in arm.fk(part))) for arm, part in zip(arms, _split(arms, q)))
    return wire_pose(left, 0), wire_pose(right, 1)


def wire_joint_torques(arms: Sequence[PlanarArm], q: FloatArray, shape: GNBResult) -> FloatArray:
    """Joint torques (N·m, both arms' joints in order) that the wire of equilibrium ``shape``
    exerts on the arms at joint angles ``q`` (rad): ``Jᵀ w`` per arm, ``w`` = minus the
    gripper's reaction (force N, moment N·mm; ``J`` maps rad to mm, so ``Jᵀ w`` is N·mm)."""
    loads = (
        np.array([-shape.force[0], -shape.force[1], -shape.moment]),
        np.array([-shape.end_force[0], -shape.end_force[1], -shape.end_moment]),
    )
    return np.concatenate([1e-3 * (arm.jacobian(part).T @ w) for arm, part, w in zip(arms, _split(arms, q), loads)])


def load_corrections(
    arms: Sequence[PlanarArm], stiffness: FloatArray, q: FloatArray, shapes: Sequence[GNBResult]
) -> FloatArray:
    """The servos' give ``τ_ext / kp`` (rad, shape of ``q`` (N, dof)) at every planned joint
    position ``q[k]`` holding the wire of equilibrium ``shapes[k]``; command ``q − give``
    to hold the arms at ``q``. ``stiffness``: ``kp`` per joint (N·m/rad)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if len(shapes) != len(q):
        raise ValueError(f"{len(q)} joint positions but {len(shapes)} wire shapes")
    return np.array([wire_joint_torques(arms, qk, w) for qk, w in zip(q, shapes)]) / np.asarray(stiffness, float)


def held_equilibrium(
    config: CellConfig, q_goal: FloatArray, guess: GNBResult, *, tol: float = 1e-12, max_iterations: int = 30
) -> tuple[FloatArray, GNBResult]:
    """Joint angles (rad) and wire shape at rest when the servos hold the goal ``q_goal``
    (rad) against the wire of ``config``; ``guess`` is the wire's shape near there (e.g. the
    planned one). Raises :class:`ConvergenceError` if the joint update does not fall below
    ``tol`` rad within ``max_iterations``."""
    wire = config.wire
    if wire is None:
        raise ValueError(f"the cell {config.name!r} holds no wire")
    arms = [PlanarArm.from_spec(a) for a in config.arms]
    k = joint_stiffness(config.joints)
    q_goal = np.asarray(q_goal, dtype=float)

    def wire_at(q: FloatArray, near: GNBResult) -> GNBResult:
        a, b = clamp_poses(arms, q)
        return gnb.solve(a, b, length=wire.length, EI=wire.bending_stiffness, guess=near, stability=False)

    q, shape, step = q_goal.copy(), guess, math.inf
    for _ in range(max_iterations):
        shape = wire_at(q, shape)
        q_new = q_goal + wire_joint_torques(arms, q, shape) / k
        step, q = float(np.max(np.abs(q_new - q))), q_new
        if step < tol:
            return q, wire_at(q, shape)
    raise ConvergenceError(
        f"the arm-wire equilibrium did not converge: last joint update {step:.3g} rad",
        iterations=max_iterations,
        residual=step,
    )


def hold_at_end(trajectory: JointTrajectory, seconds: float) -> JointTrajectory:
    """``trajectory`` (which must end at rest) followed by ⌈seconds · rate⌉ samples at rest at
    its last position: the arms, ``seconds`` behind the commands, arrive before it ends.
    Per-sample arrays in ``info`` (e.g. ``path_s``) are held at their last value too."""
    if not (math.isfinite(seconds) and seconds >= 0):
        raise ValueError(f"the hold must be a finite time >= 0 s, got {seconds!r}")
    if np.any(trajectory.qd[-1] != 0) or np.any(trajectory.qdd[-1] != 0):
        raise ValueError("the trajectory does not end at rest: there is no position to hold")
    extra = math.ceil(seconds * trajectory.rate_hz - 1e-9)
    t = np.concatenate([trajectory.t, trajectory.t[-1] + np.arange(1, extra + 1) / trajectory.rate_hz])

    def pad(a: FloatArray) -> FloatArray:
        return np.concatenate([a, np.repeat(a[-1:], extra, axis=0)])

    info = {
        k: pad(v) if isinstance(v, np.ndarray) and len(v) == len(trajectory) else v for k, v in trajectory.info.items()
    }
    return dataclasses.replace(
        trajectory, t=t, q=pad(trajectory.q), qd=pad(trajectory.qd), qdd=pad(trajectory.qdd), info=info
    )
