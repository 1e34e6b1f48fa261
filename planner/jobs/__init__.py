"""The jobs of a cell: plan, write and summarise whatever the config's ``[cell] job`` asks for.

Every job (:class:`Job`: the wire job :mod:`planner.jobs.wire`, the blade job
:mod:`planner.jobs.blade`) is found in the registry by the config's kind (:func:`job_for`);
the functions here dispatch through it, so the command line and :mod:`planner.run` treat
all jobs alike. Units in summaries: mm, rad, s (keys say which).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from planner.config import CellConfig
from planner.jobs._output import joint_lines
from planner.jobs._protocol import Job, JobPlan
from planner.jobs._registry import JOBS, job_for, job_of_kind
from planner.outputs import Staging
from planner.progress import Progress, as_callback


def plan(config: CellConfig, progress: bool | Progress | None = False) -> Any:
    """Plan the job of ``config``; returns its plan (a ``WirePlan``, ``BladePlan`` or ``HotBladePlan``).

    ``progress``: ``True`` prints progress on stderr, a callable ``(stage, fraction)`` gets it.
    Raises ``InfeasibleError`` (unreachable, unstable, over-strained, ...) before anything
    is written.
    """
    return job_for(config).plan(config, as_callback(progress))


def write_plan(config: CellConfig, job_plan: Any, out_dir: str | Path | Staging, *, figures: bool = True) -> list[Path]:
    """Write trajectory, shapes or contour, and plots into the folder ``out_dir``, whole or not
    at all (:func:`planner.outputs.staged`: a path is staged and replaces an older report
    folder; an open :class:`~planner.outputs.Staging` gets the files among its own); returns
    the files' final paths. ``figures=False`` leaves the figures (``*.png``) out: the tables,
    trajectory and ``summary.json`` are the same."""
    return list(job_for(config).write(job_plan, out_dir, figures))


def summary(config: CellConfig, job_plan: Any, files: Sequence[Path] = ()) -> dict[str, Any]:
    """JSON-ready summary: duration, samples, per-joint peaks against the limits, files."""
    return job_for(config).summary(job_plan, list(files))


def format_summary(s: dict[str, Any]) -> str:
    """A human summary of :func:`summary`'s dictionary (a few lines and a joint table)."""
    lines = [
        f"{s['job']} job on cell '{s['cell']}': {s['duration_s']:.2f} s of motion, "
        f"{s['samples']} samples at {s['rate_hz']:g} Hz"
    ]
    lines += job_of_kind(s["job"]).format_lines(s)
    lines += joint_lines(s["joints"])
    lines += [f"  wrote {f}" for f in s.get("files", [])]
    return "\n".join(lines)


__all__ = ["JOBS", "Job", "JobPlan", "format_summary", "job_for", "job_of_kind", "plan", "summary", "write_plan"]
