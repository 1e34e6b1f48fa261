"""The joint limits of a trajectory, in its column order: one type for planning, reports and streaming."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.config import JointSpec
from planner.types import FloatArray


@dataclass(frozen=True)
class Limits:
    """Per-joint limits in trajectory column order: position (rad), velocity (rad/s),
    acceleration (rad/s²) and the largest command step of one streaming cycle (rad)."""

    names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    max_velocity: FloatArray
    max_acceleration: FloatArray
    max_step: FloatArray


def joint_limits(
    joint_names: Sequence[str],
    joints: Sequence[JointSpec],
    rate_hz: float,
    max_step: float | Sequence[float] | None = None,
) -> Limits:
    """Limits for the columns ``joint_names`` from the joint specs (matched by name).

    ``max_step`` (rad per cycle, scalar or one per joint) defaults to what the velocity limit
    allows in one period, ``max_velocity / rate_hz``.
    """
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be positive, got {rate_hz!r}")
    specs = joint_specs(joint_names, joints)
    vmax = np.array([j.max_velocity for j in specs], dtype=float)
    if max_step is None:
        step = vmax / rate_hz
    else:
        step = np.broadcast_to(np.asarray(max_step, dtype=float), vmax.shape).copy()
        if not np.all(step > 0):
            raise ValueError(f"max_step must be positive (rad per cycle), got {max_step!r}")
    return Limits(
        tuple(joint_names),
        np.array([j.lower for j in specs]),
        np.array([j.upper for j in specs]),
        vmax,
        np.array([j.max_acceleration for j in specs], dtype=float),
        step,
    )


def joint_specs(joint_names: Sequence[str], joints: Sequence[JointSpec]) -> list[JointSpec]:
    """The specs of the columns ``joint_names`` (matched by name); ValueError for a missing one."""
    by_name = {j.name: j for j in joints}
    missing = [n for n in joint_names if n not in by_name]
    if missing:
        raise ValueError(f"trajectory joints {missing} have no joint spec; configured joints: {sorted(by_name)}")
    return [by_name[n] for n in joint_names]


__all__ = ["Limits", "joint_limits", "joint_specs"]
