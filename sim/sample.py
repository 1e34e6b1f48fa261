"""One recorded state of the simulated cell (what :class:`drivers.mujoco.MujocoDriver` logs)."""

from __future__ import annotations

from dataclasses import dataclass

from planner.geometry import Pose
from planner.types import FloatArray


@dataclass(frozen=True)
class SimSample:
    """The simulated cell after one advance: time (s), joint angles (rad, config order),
    tool pose of every arm (mm, rad), the wire's points (mm, (edges + 1, 2)) and their arc
    lengths along the unstretched wire (mm, (edges + 1,)), and the wire's end poses held by
    the two clamps (mm, rad; heading = wire tangent); the wire fields are None in a blade cell."""

    t: float
    q: FloatArray
    tools: tuple[Pose, ...]
    wire: FloatArray | None = None
    wire_s: FloatArray | None = None
    clamps: tuple[Pose, Pose] | None = None
