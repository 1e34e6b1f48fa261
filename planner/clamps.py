"""Where a gripper holds the wire: the one rule between a wire's end pose and its tool pose.

The clamp point is the arm's tool point, and the tool's x-axis points **into the wire** at
both grippers (the gripper body is behind the wire's end). A wire pose is the clamp position
and the wire's tangent there, pointing along the wire from the first (left) gripper to the
second (right) one. Hence the tool heading is the wire heading at the first clamp and the wire
heading + π at the second: :data:`TOOL_YAW`. Angles in radians, counter-clockwise from +x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np

from planner.pose import Pose
from planner.types import FloatArray

#: Tool heading minus wire heading at the first and at the second clamp (rad).
TOOL_YAW = (0.0, math.pi)

Clamp = Literal[0, 1]


def tool_pose(wire: Pose, clamp: Clamp) -> Pose:
    """The tool pose that holds the wire pose ``wire`` at clamp 0 (first) or 1 (second)."""
    return Pose(wire.x, wire.y, wire.heading + TOOL_YAW[clamp])


def wire_pose(tool: Pose, clamp: Clamp) -> Pose:
    """The wire pose held by the tool pose ``tool`` at clamp 0 (first) or 1 (second)."""
    return Pose(tool.x, tool.y, tool.heading - TOOL_YAW[clamp])


def tool_poses(left: Sequence[Pose], right: Sequence[Pose]) -> tuple[FloatArray, FloatArray]:
    """Tool poses (N, 3) of the first and second arm for wire poses at the two clamps."""
    first, second = (
        np.array([[p.x, p.y, p.heading + TOOL_YAW[k]] for p in poses]).reshape(-1, 3)
        for k, poses in enumerate((left, right))
    )
    return first, second


__all__ = ["TOOL_YAW", "Clamp", "tool_pose", "tool_poses", "wire_pose"]
