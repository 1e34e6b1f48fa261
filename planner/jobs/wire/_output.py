"""Files and summary of a planned wire job (:class:`planner.jobs.wire.WirePlan`).

:func:`write_plan` writes, into one folder:

* ``trajectory.csv`` / ``trajectory.json`` — the synchronised joint trajectory of both arms
  (:class:`~planner.motion.trajectory.JointTrajectory`: s, rad, rad/s, rad/s²);
* ``wire_shapes.csv`` — every quasi-static step's equilibrium: columns ``step, time_s, s_mm,
  x_mm, y_mm, heading_rad, curvature_per_mm`` (one row per sample of each shape);
* ``grippers.csv`` — per step: the wire poses at the left and right clamps (mm, rad), the
  joint positions where the arms are (``q_*``, rad) and the servo commands that hold them
  there (``command_*``, rad), the elastic energy (N·mm), the max bending strain, GNB's
  stability margin and the spatial one (NaN when the check is planar only);
* ``shapes.png``, ``curvature.png``, ``joints.png`` (see :mod:`planner.jobs.wire._plots`);
* ``summary.json`` — :func:`summary` plus the planner's report.

:func:`summary` has the keys of :func:`planner.jobs.blade.summary` (``job``, ``cell``,
``duration_s``, ``samples``, ``rate_hz``, ``joints``, ``files``) and ``wire`` (the wire facts).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.jobs._output import joint_peaks, shape_rows, trajectory_limits, write_csv
from planner.jobs.wire._plots import plot_plan
from planner.jobs.wire._spatial import stability_check
from planner.jobs.wire._types import WirePlan
from planner.outputs import Staging, staged
from planner.types import FloatArray


def summary(plan: WirePlan, files: Sequence[Path] = ()) -> dict[str, Any]:
    """Duration, samples, per-joint peaks against the limits, files written, and the wire facts:
    steps, method, max bending strain against the yield strain, smallest stability margin
    (GNB's μL²/EI, > 0 stable), which stability check held (``stability_check``: planar and
    spatial, or planar only) and the smallest spatial margin (``min_spatial_stability_margin``,
    μL²/EI of the Kirchhoff rod, None when planar only), largest elastic energy (N·mm) and
    the servo compensation (:mod:`planner.jobs._compensation`): on or off, the largest command correction
    ``servo_correction_max_deg`` and the commands' lead ``servo_lead_ms``."""
    traj = plan.trajectory
    wire = plan.config.wire
    assert wire is not None
    strain = max(s.max_strain for s in plan.steps)
    facts = {
        "steps": len(plan.steps) - 1,
        "method": plan.method,
        "alternative_search": bool(plan.attempts),
        "length_mm": wire.length,
        "max_strain": strain,
        "yield_strain": wire.yield_strain,
        "strain_ratio": strain / wire.yield_strain,
        "min_stability_margin": min(s.stability_margin for s in plan.steps),
        "stability_check": stability_check(wire),
        "min_spatial_stability_margin": _least(s.spatial_stability_margin for s in plan.steps),
        "max_elastic_energy_Nmm": max(s.energy for s in plan.steps),
    }
    servo = plan.info["servo_compensation"]
    facts.update(
        servo_compensation=servo["compensated"],
        servo_correction_max_deg=math.degrees(servo["max_correction_rad"]),
        servo_lead_ms=1e3 * servo["lead_s"],
    )
    return {
        "job": "wire",
        "cell": plan.config.name,
        "duration_s": traj.duration,
        "samples": len(traj),
        "rate_hz": traj.rate_hz,
        "wire": facts,
        "joints": joint_peaks(traj, trajectory_limits(plan.trajectory, plan.config)),
        "files": [str(f) for f in files],
    }


def _least(values: Iterable[float]) -> float | None:
    """The least of the values that are not NaN (not checked); None if none are."""
    checked = [v for v in values if not math.isnan(v)]
    return min(checked) if checked else None


def shapes_table(plan: WirePlan) -> FloatArray:
    """Rows (step, time_s, s, x, y, heading, curvature) of every step's wire shape (mm, rad, 1/mm)."""
    return shape_rows([((st.index, st.time), st.shape) for st in plan.steps])


def grippers_table(plan: WirePlan) -> tuple[list[str], FloatArray]:
    """Header and rows of ``grippers.csv`` (one row per step)."""
    names = [f"q_{n}_rad" for n in plan.trajectory.joint_names]
    commands = [f"command_{n}_rad" for n in plan.trajectory.joint_names]
    header = [
        "step",
        "time_s",
        "left_x_mm",
        "left_y_mm",
        "left_heading_rad",
        "right_x_mm",
        "right_y_mm",
        "right_heading_rad",
        *names,
        *commands,
        "energy_Nmm",
        "max_strain",
        "stability_margin",
        "spatial_stability_margin",
    ]
    rows = np.array(
        [
            [
                st.index,
                st.time,
                st.left.x,
                st.left.y,
                st.left.heading,
                st.right.x,
                st.right.y,
                st.right.heading,
                *st.q,
                *st.command,
                st.energy,
                st.max_strain,
                st.stability_margin,
                st.spatial_stability_margin,
            ]
            for st in plan.steps
        ]
    )
    return header, rows


def write_plan(plan: WirePlan, out_dir: str | Path | Staging, figures: bool = True) -> list[Path]:
    """Write the plan's files into the folder ``out_dir``, whole or not at all
    (:func:`planner.outputs.staged`: a path is staged and replaces an older report; an open
    :class:`~planner.outputs.Staging` gets the files among its own); returns their final
    paths, which ``summary.json`` lists too (see the module docstring); ``figures=False``
    leaves the figures out."""

    with staged(out_dir) as staging:
        out = staging.path
        files = [plan.trajectory.to_csv(out / "trajectory.csv"), plan.trajectory.to_json(out / "trajectory.json")]
        files.append(
            write_csv(
                out / "wire_shapes.csv",
                ["step", "time_s", "s_mm", "x_mm", "y_mm", "heading_rad", "curvature_per_mm"],
                shapes_table(plan),
            )
        )
        files.append(write_csv(out / "grippers.csv", *grippers_table(plan)))
        if figures:
            files += plot_plan(plan, out)
        path = out / "summary.json"
        final = [staging.final(f) for f in [*files, path]]
        report = {"attempts": list(plan.attempts), **{k: v for k, v in plan.info.items()}}
        path.write_text(json.dumps({**summary(plan, final), "report": report}, indent=2), encoding="utf-8")
    return final


def format_lines(s: dict[str, Any]) -> list[str]:
    """The wire facts of a wire-job summary (:func:`summary`) in words."""
    w = s["wire"]
    how = "straight interpolation of the gripper poses" if not w["alternative_search"] else w["method"]
    lines = [
        f"  wire {w['length_mm']:g} mm, {w['steps']} quasi-static steps ({how})",
        f"  max bending strain {w['max_strain']:.5f} = {100.0 * w['strain_ratio']:.0f} % of the yield strain "
        f"{w['yield_strain']:g}; every step stable (smallest margin {w['min_stability_margin']:.3g}); "
        f"max elastic energy {w['max_elastic_energy_Nmm']:.4g} N·mm",
    ]
    if w.get("stability_check"):
        spatial = w.get("min_spatial_stability_margin")
        held = "" if spatial is None else f"; smallest spatial margin {spatial:.3g}"
        lines.append(f"  stability check: {w['stability_check']}{held}")
    if w.get("servo_compensation"):
        lines.append(
            f"  servo-load compensation on: commands up to {w['servo_correction_max_deg']:.2f} deg off the "
            f"arm angles, {w['servo_lead_ms']:.0f} ms ahead"
        )
    else:
        lines.append("  servo-load compensation off")
    return lines
