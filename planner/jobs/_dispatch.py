"""The job of a cell config, whatever its kind: plan it, write it, summarise it.

A config's ``[job]`` is either a wire job (:mod:`planner.jobs.wire`: two grippers move a wire
quasi-statically) or a blade job (:mod:`planner.jobs.blade`: one arm cuts a contour). This module
dispatches on ``config.job_kind`` so the CLI and :mod:`planner.run` treat both alike.

Units in summaries follow the module that made them: mm, rad, s (keys say which).
"""

from __future__ import annotations

import math
from pathlib import Path
from types import ModuleType
from typing import Any, Sequence

from planner.config import CellConfig
from planner.outputs import Staging
from planner.progress import Progress, as_callback


def job_module(config: CellConfig) -> ModuleType:
    """The planner module of the config's job kind (``planner.jobs.wire`` or ``planner.jobs.blade``)."""
    if config.job_kind == "wire":
        from planner.jobs import wire

        return wire
    if config.job_kind == "blade":
        from planner.jobs import blade

        return blade
    raise ValueError(f"unknown job kind {config.job_kind!r} in {config.path}; expected 'wire' or 'blade'")


def plan(config: CellConfig, progress: bool | Progress | None = False) -> Any:
    """Plan the job of ``config``; returns a ``WirePlan`` or ``BladePlan``.

    ``progress``: ``True`` prints progress on stderr, a callable ``(stage, fraction)`` gets it.
    Raises ``InfeasibleError`` (unreachable, unstable, over-strained, ...) before anything
    is written.
    """
    module = job_module(config)
    planner_fn = module.plan_wire if config.job_kind == "wire" else module.plan_blade
    return planner_fn(config, progress=as_callback(progress))


def write_plan(config: CellConfig, job_plan: Any, out_dir: str | Path | Staging) -> list[Path]:
    """Write trajectory, shapes or contour, and plots into the folder ``out_dir``, whole or not
    at all (:func:`planner.outputs.staged`: a path is staged and replaces an older report
    folder; an open :class:`~planner.outputs.Staging` gets the files among its own); returns
    the files' final paths."""
    return list(job_module(config).write_plan(job_plan, out_dir))


def summary(config: CellConfig, job_plan: Any, files: Sequence[Path] = ()) -> dict[str, Any]:
    """JSON-ready summary: duration, samples, per-joint peaks against the limits, files."""
    return job_module(config).summary(job_plan, list(files))


def _joint_lines(joints: Sequence[dict[str, Any]]) -> list[str]:
    lines = [f"  {'joint':<16}{'peak vel':>10}{'limit':>8}{'peak acc':>11}{'limit':>8}   (deg/s, deg/s²)"]
    for j in joints:
        v, vmax = math.degrees(j["peak_velocity_rad_s"]), math.degrees(j["max_velocity_rad_s"])
        a, amax = math.degrees(j["peak_acceleration_rad_s2"]), math.degrees(j["max_acceleration_rad_s2"])
        lines.append(f"  {j['name']:<16}{v:10.1f}{vmax:8.1f}{a:11.1f}{amax:8.1f}")
    return lines


def format_summary(s: dict[str, Any]) -> str:
    """A human summary of :func:`summary`'s dictionary (a few lines and a joint table)."""
    lines = [f"{s['job']} job on cell '{s['cell']}': {s['duration_s']:.2f} s of motion, "
             f"{s['samples']} samples at {s['rate_hz']:g} Hz"]
    if s["job"] == "blade":
        lines.append(f"  contour {s['contour_length_mm']:.1f} mm through {s['poses']} tool poses, "
                     f"feed {s['feed_speed_mm_s']:g} mm/s, max path deviation {s['max_deviation_mm']:.4f} mm")
    if s["job"] == "wire":
        lines += _wire_lines(s["wire"])
    lines += _joint_lines(s["joints"])
    lines += [f"  wrote {f}" for f in s.get("files", [])]
    return "\n".join(lines)


def _wire_lines(w: dict[str, Any]) -> list[str]:
    """The wire facts of a wire-job summary (:func:`planner.jobs.wire._output.summary`) in words."""
    how = "straight interpolation of the gripper poses" if not w["alternative_search"] else w["method"]
    lines = [f"  wire {w['length_mm']:g} mm, {w['steps']} quasi-static steps ({how})",
             f"  max bending strain {w['max_strain']:.5f} = {100.0 * w['strain_ratio']:.0f} % of the yield strain "
             f"{w['yield_strain']:g}; every step stable (smallest margin {w['min_stability_margin']:.3g}); "
             f"max elastic energy {w['max_elastic_energy_Nmm']:.4g} N·mm"]
    if w.get("servo_compensation"):
        lines.append(f"  servo-load compensation on: commands up to {w['servo_correction_max_deg']:.2f} deg off the "
                     f"arm angles, {w['servo_lead_ms']:.0f} ms ahead")
    else:
        lines.append("  servo-load compensation off")
    return lines
