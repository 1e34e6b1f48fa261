"""The blade job: one arm cuts a fair contour with the blade tangent to it.

Public: :func:`plan_blade`, :func:`write_plan`, :func:`summary`, :class:`BladePlan`,
:func:`tool_path`, :func:`lead_heading`.
"""

from planner.jobs.blade._job import BLADE
from planner.jobs.blade._output import summary, write_plan
from planner.jobs.blade._plan import lead_heading, plan_blade, tool_path
from planner.jobs.blade._types import SEGMENTS, BladePlan

__all__ = ["BLADE", "SEGMENTS", "BladePlan", "lead_heading", "plan_blade", "summary", "tool_path", "write_plan"]
