"""The time parametrisation shared by the jobs whose arms hold a strip (the wire, the hot blade).

A job's joint path is ``copies`` side-by-side copies of the cell's joints (config order: the
arms' joints, then any further axis such as the hot blade's feed): with servo-load compensation
the commands and the joint angles the arms will reach, time-parametrised as one path so that
both stay within every joint's limits and, with a gripper speed cap, every gripper of every copy
stays under it. Units: rad, rad/s, rad/s², mm/s, s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.config import JointSpec
from planner.motion import timing
from planner.motion.kinematics import PlanarArm
from planner.motion.trajectory import JointTrajectory
from planner.types import FloatArray


def parametrize(
    joints: Sequence[JointSpec],
    arms: Sequence[PlanarArm],
    path: FloatArray,
    *,
    rate_hz: float,
    max_gripper_speed: float | None,
    max_velocity: Sequence[float] | None = None,
) -> JointTrajectory:
    """Time-parametrise ``path`` (N, c·len(joints)): c copies of the joint vector side by side
    (the commands, then where the arms will be), each within the joints' limits (``max_velocity``,
    rad/s per joint, overrides the joints' own speed limits, e.g. with a feed-speed cap) and, with
    ``max_gripper_speed`` (mm/s), every gripper of every copy under the cap. The arms' joints are
    the first columns of each copy, in arm order."""
    copies = path.shape[1] // len(joints)
    stride = len(joints)
    offsets = np.cumsum([0] + [a.dof for a in arms])
    slices = [(c * stride + a, c * stride + b) for c in range(copies) for a, b in zip(offsets[:-1], offsets[1:])]
    held = list(arms) * copies

    def fastest_gripper(qq: FloatArray, qd: FloatArray) -> FloatArray:
        """The fastest gripper (mm/s)."""
        return np.max([arm.tool_speed(qq[:, a:b], qd[:, a:b]) for arm, (a, b) in zip(held, slices)], axis=0)

    def per_joint(values: Sequence[float]) -> FloatArray:
        return np.tile(np.asarray(values, dtype=float), copies)

    speeds = [j.max_velocity for j in joints] if max_velocity is None else list(max_velocity)
    return timing.parametrize(
        path,
        per_joint(speeds),
        per_joint([j.max_acceleration for j in joints]),
        rate_hz=rate_hz,
        joint_names=tuple(j.name if c == 0 else f"{j.name} (arm)" for c in range(copies) for j in joints),
        qmin=per_joint([j.lower for j in joints]),
        qmax=per_joint([j.upper for j in joints]),
        tool_speed=max_gripper_speed,
        tool_speed_of=None if max_gripper_speed is None else fastest_gripper,
    )


def columns(traj: JointTrajectory, dof: int, names: tuple[str, ...]) -> JointTrajectory:
    """The first ``dof`` joint columns of ``traj``, named ``names`` (per-joint info sliced)."""
    info = {k: (v[:dof] if isinstance(v, list) and len(v) == traj.dof else v) for k, v in traj.info.items()}
    return JointTrajectory(traj.t, traj.q[:, :dof], traj.qd[:, :dof], traj.qdd[:, :dof], names, traj.rate_hz, info)


def waypoint_times(traj: JointTrajectory, q: FloatArray) -> FloatArray:
    """Time (s) at which the trajectory passes each waypoint of the joint path ``q`` (N, dof).

    :func:`planner.motion.timing.parametrize` follows the spline through the waypoints at the
    cumulative joint-space distance ``path_s``; its ``info["path_s"]`` gives the path
    parameter of every sample, which is interpolated in time.
    """
    s_way = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    return np.interp(s_way, np.asarray(traj.info["path_s"]), traj.t)


__all__ = ["columns", "parametrize", "waypoint_times"]
