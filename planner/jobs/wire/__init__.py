"""The wire job: two arms move an elastic wire quasi-statically through stable equilibria.

Public: :func:`plan_wire`, :func:`write_plan`, :func:`summary`, the plan's types
(:class:`WirePlan`, :class:`WireStep`, :class:`StepFailure`) and the gripper-to-tool rule
:func:`tool_poses`; the target-shape fit :func:`fit_for_cell`, :func:`fit_target`,
:func:`write_fit`.
"""

from planner.clamps import tool_poses
from planner.jobs.wire._job import WIRE
from planner.jobs.wire._output import summary, write_plan
from planner.jobs.wire._plan import interpolate_poses, plan_wire
from planner.jobs.wire._target import fit_for_cell, fit_target, write_fit
from planner.jobs.wire._types import StepFailure, TargetFit, WirePlan, WireStep

__all__ = [
    "WIRE",
    "StepFailure",
    "TargetFit",
    "WirePlan",
    "WireStep",
    "fit_for_cell",
    "fit_target",
    "interpolate_poses",
    "plan_wire",
    "summary",
    "tool_poses",
    "write_fit",
    "write_plan",
]
