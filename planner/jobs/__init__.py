"""The jobs of a cell: plan, write, summarise whatever the config's ``[job]`` asks for."""

from planner.jobs._dispatch import format_summary, job_module, plan, summary, write_plan

__all__ = ["format_summary", "job_module", "plan", "summary", "write_plan"]
