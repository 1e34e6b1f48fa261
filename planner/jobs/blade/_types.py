"""What a blade plan is made of. Units: mm, rad, s."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from planner.config import CellConfig
from planner.geometry import Curve
from planner.motion.kinematics import PlanarArm
from planner.motion.path import ToolPath
from planner.motion.trajectory import JointTrajectory
from planner.types import FloatArray

#: Names of the three parts of the tool path, by the ``segment`` value of a pose.
SEGMENTS = ("lead-in", "contour", "lead-out")


@dataclass(frozen=True, eq=False)
class BladePlan:
    """A planned cut.

    ``contour``: the CBS cut contour (a :class:`~planner.geometry.Curve`). ``poses``: the tool
    poses along lead-in, contour and lead-out (arc length ``s`` from the start of the
    lead-in, mm). ``segment``: 0 / 1 / 2 per pose for lead-in / contour / lead-out.
    ``waypoints``: joint angles (N, dof) at the poses. ``trajectory``: the timed joint
    trajectory. ``arm``: the kinematic model. ``report``: what was done (see :func:`plan_blade`).
    """

    config: CellConfig
    arm: PlanarArm
    contour: Curve
    poses: ToolPath
    segment: FloatArray
    waypoints: FloatArray
    trajectory: JointTrajectory
    report: Mapping[str, Any] = field(default_factory=dict)


__all__ = ["SEGMENTS", "BladePlan"]
