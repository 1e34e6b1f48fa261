"""The one reach check of the wire job: can both arms hold their grippers at two wire poses?"""

from __future__ import annotations

from collections.abc import Sequence

from planner.clamps import tool_pose
from planner.errors import InfeasibleError
from planner.motion.kinematics import PlanarArm, UnreachableError
from planner.pose import Pose


def check_reach(arms: Sequence[PlanarArm], left: Pose, right: Pose, context: str, pose_name: str) -> None:
    """Raise :class:`~planner.errors.InfeasibleError` ``"<context>the <arm> arm cannot hold
    <pose_name>: <why>"`` for the first arm whose tool pose (:func:`planner.clamps.tool_pose`
    of the wire pose ``left`` or ``right``, mm and rad) its inverse kinematics cannot reach."""
    for clamp, (arm, wire) in enumerate(zip(arms, (left, right))):
        try:
            arm.ik(tool_pose(wire, 0 if clamp == 0 else 1))
        except UnreachableError as exc:
            raise InfeasibleError(f"{context}the {arm.name} arm cannot hold {pose_name}: {exc}") from exc


__all__ = ["check_reach"]
