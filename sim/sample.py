"""One recorded state of the simulated cell (what :class:`drivers.mujoco.MujocoDriver` logs)."""

from __future__ import annotations

from dataclasses import dataclass

from planner.geometry import Pose
from planner.types import FloatArray


@dataclass(frozen=True)
class SimSample:
    """The simulated cell after one advance: time (s), joint angles (rad, config order: the
    arms', then in a hot-blade cell the feed's in motor radians), tool pose of every arm (mm,
    rad), the wire's points (mm, (edges + 1, 2), world x-y) and their arc lengths along the
    unstretched wire (mm, (edges + 1,)), and the wire's end poses held by the two clamps (mm,
    rad; heading = wire tangent); the wire fields are None in a blade cell. In a hot-blade
    cell the "wire" is the hot blade and ``feed_mm`` the slide position f (mm: the cutting
    plane meets the block at block-frame z = f; None in the other cells)."""

    t: float
    q: FloatArray
    tools: tuple[Pose, ...]
    wire: FloatArray | None = None
    wire_s: FloatArray | None = None
    clamps: tuple[Pose, Pose] | None = None
    feed_mm: float | None = None
