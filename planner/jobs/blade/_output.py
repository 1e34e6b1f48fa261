"""Files and summary of a planned blade job (:class:`~planner.jobs.blade.BladePlan`).

Units: mm, rad, s in the data (degrees only in columns and labels that say so).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.jobs._output import joint_peaks, trajectory_limits, write_csv
from planner.jobs.blade._plots import plot_plan
from planner.jobs.blade._types import BladePlan
from planner.outputs import Staging, staged


def summary(plan: BladePlan, files: Sequence[Path] = ()) -> dict[str, Any]:
    """Duration, samples and per-joint peaks against the limits (rad, rad/s, rad/s²), files written."""
    traj = plan.trajectory
    joints = joint_peaks(traj, trajectory_limits(plan.trajectory, plan.config))
    return {
        "job": "blade",
        "cell": plan.config.name,
        "duration_s": traj.duration,
        "samples": len(traj),
        "rate_hz": traj.rate_hz,
        "contour_length_mm": plan.contour.length,
        "poses": len(plan.poses),
        "max_deviation_mm": plan.report["followed_path"]["max_deviation_mm"],
        "feed_speed_mm_s": plan.report["feed"]["feed_speed_mm_s"],
        "joints": joints,
        "files": [str(f) for f in files],
    }


def write_plan(plan: BladePlan, out_dir: str | Path | Staging, figures: bool = True) -> list[Path]:
    """Write the plan into the folder ``out_dir``, whole or not at all
    (:func:`planner.outputs.staged`); returns the final paths of the files written, which
    ``summary.json`` lists too: ``trajectory.csv``/``.json``, ``contour.csv``, ``poses.csv``,
    ``path.png``, ``curvature.png``, ``joints.png`` (not with ``figures=False``) and
    ``summary.json``."""
    with staged(out_dir) as staging:
        out = staging.path
        files = [plan.trajectory.to_csv(out / "trajectory.csv"), plan.trajectory.to_json(out / "trajectory.json")]
        c = plan.contour
        files.append(
            write_csv(
                out / "contour.csv",
                ["s_mm", "x_mm", "y_mm", "heading_rad", "curvature_per_mm"],
                np.column_stack([c.s, c.x, c.y, c.heading, c.curvature]),
            )
        )
        p = plan.poses
        names = [f"q_{n}_rad" for n in plan.arm.joint_names]
        files.append(
            write_csv(
                out / "poses.csv",
                ["segment", "s_mm", "x_mm", "y_mm", "heading_rad", *names],
                np.column_stack([plan.segment, p.s, p.x, p.y, p.heading, plan.waypoints]),
            )
        )
        if figures:
            files += plot_plan(plan, out)
        summary_path = out / "summary.json"
        final = [staging.final(f) for f in [*files, summary_path]]
        summary_path.write_text(json.dumps({**summary(plan, final), "report": plan.report}, indent=2), encoding="utf-8")
    return final


def format_lines(s: dict[str, Any]) -> list[str]:
    """The blade facts of a blade-job summary (:func:`summary`) in words."""
    return [
        f"  contour {s['contour_length_mm']:.1f} mm through {s['poses']} tool poses, "
        f"feed {s['feed_speed_mm_s']:g} mm/s, max path deviation {s['max_deviation_mm']:.4f} mm"
    ]


__all__ = ["format_lines", "summary", "write_plan"]
