"""The blade job: one arm cuts a fair contour with the blade tangent to it.

Public: :func:`plan_blade`, :func:`write_plan`, :func:`summary`, :class:`BladePlan`,
:func:`tool_path`, :func:`lead_heading`.
"""

from planner.jobs.blade._plan import BladePlan, lead_heading, plan_blade, summary, tool_path, write_plan

__all__ = ["BladePlan", "lead_heading", "plan_blade", "summary", "tool_path", "write_plan"]
