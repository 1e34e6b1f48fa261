"""Files and summary of a planned hot-blade job (:class:`~planner.jobs.hotblade.HotBladePlan`).

:func:`write_plan` writes, into one folder:

* ``cut_surface.stl`` — the predicted cut surface (block frame, mm; binary STL), the nearest
  surface to the design the blade can cut, for the designer's CAD;
* ``trajectory.csv`` / ``trajectory.json`` — the seven joints' trajectory (s, rad, rad/s,
  rad/s²; the feed in motor rad);
* ``stations.csv`` — per station: feed (mm), time (s), the blade's end poses (mm, rad), the
  joints where the arms are (``q_*``, rad) and the servo commands (``command_*``, rad), the
  cut's largest deviation from the design at that section (mm), the blade's deviation from its
  target (max and RMS, mm), its largest bending strain, its stability margins (GNB's in the
  plane, and in space: :mod:`planner.jobs.hotblade._spatial`), its elastic energy (N·mm);
* ``blade_shapes.csv`` — every station's blade: ``station, feed_mm, s_mm, x_mm, y_mm,
  heading_rad, curvature_per_mm`` (world frame);
* ``cut_sections.csv`` — every checked section of the cut (stations and between):
  ``section, feed_mm, station, x_mm, y_mm`` (block frame; ``station`` −1 between stations);
* the figures of :mod:`planner.jobs.hotblade._plots`;
* ``summary.json`` — :func:`summary` plus the planner's report.

:func:`summary` has the keys every job's summary has (``job``, ``cell``, ``duration_s``,
``samples``, ``rate_hz``, ``joints``, ``files``), the cut against the design
(``max_deviation_mm``, ``rms_deviation_mm``, ``worst_at_mm``: x, y, z of the block frame) and
``hotblade`` (the blade and cut facts).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.jobs._output import joint_peaks, shape_rows, trajectory_limits, write_csv
from planner.jobs.hotblade._plots import plot_plan
from planner.jobs.hotblade._surface import write_stl
from planner.jobs.hotblade._types import HotBladePlan
from planner.outputs import Staging, staged
from planner.types import FloatArray


def summary(plan: HotBladePlan, files: Sequence[Path] = ()) -> dict[str, Any]:
    """The plan in numbers (see the module docstring): ``hotblade`` holds the stations and
    feed step, the sections checked, the blade (length, EI, kerf), the largest deviation of
    the blade from its targets, strain against the yield, the smallest stability margin, the
    blade in space (``min_spatial_stability_margin`` and its error, where, and
    ``least_margin_mode``: whether the least spatial margin is lateral-torsional or GNB's
    in-plane one; the stiff-axis and torsional stiffnesses, the weight), the peak feed speed
    against its cap and the servo-load compensation."""
    traj = plan.trajectory
    blade, feed, job = plan.config.hotblade, plan.config.feed, plan.config.job
    assert blade is not None and feed is not None
    strain = max(st.max_strain for st in plan.stations)
    servo = plan.info["servo_compensation"]
    worst = int(np.argmax([st.max_deviation for st in plan.stations]))
    facts = {
        "stations": len(plan.stations),
        "feed_step_mm": float(np.diff([st.feed for st in plan.stations]).max()) if len(plan.stations) > 1 else 0.0,
        "sections_checked": len(plan.sections),
        "tolerance_mm": getattr(job, "tolerance", None),
        "worst_station": worst,
        "worst_station_feed_mm": plan.stations[worst].feed,
        "length_mm": blade.length,
        "bending_stiffness_Nmm2": blade.bending_stiffness,
        "kerf_mm": blade.kerf,
        "blade_vs_target_max_mm": max(st.fit.max_deviation for st in plan.stations),
        "max_strain": strain,
        "yield_strain": blade.yield_strain,
        "strain_ratio": strain / blade.yield_strain,
        "min_stability_margin": min(st.stability_margin for st in plan.stations),
        **_spatial_facts(plan),
        "peak_feed_speed_mm_s": float(np.max(np.abs(feed.to_slide(traj.qd[:, -1])))),
        "feed_speed_cap_mm_s": getattr(job, "feed_speed", None),
        "servo_compensation": servo["compensated"],
        "servo_correction_max_deg": math.degrees(servo["max_correction_rad"]),
        "servo_lead_ms": 1e3 * servo["lead_s"],
        "plan_time_s": plan.info["timing_s"]["total"],
    }
    return {
        "job": "hotblade",
        "cell": plan.config.name,
        "duration_s": traj.duration,
        "samples": len(traj),
        "rate_hz": traj.rate_hz,
        "max_deviation_mm": plan.deviation.max_mm,
        "rms_deviation_mm": plan.deviation.rms_mm,
        "worst_at_mm": list(plan.deviation.where),
        "hotblade": facts,
        "joints": joint_peaks(traj, trajectory_limits(traj, plan.config)),
        "files": [str(f) for f in files],
    }


def _spatial_facts(plan: HotBladePlan) -> dict[str, Any]:
    """The blade in space (:mod:`planner.jobs.hotblade._spatial`): its stiffnesses and weight,
    the least spatial margin over every held blade, where, and which check held."""
    blade, space = plan.config.hotblade, plan.spatial
    assert blade is not None
    k = space.least
    return {
        "stability_checks": "in the plane (GNB) and in space (rod3d, lateral-torsional)",
        "min_spatial_stability_margin": float(space.margins[k]),
        "spatial_stability_error": float(space.errors[k]),
        "spatial_least_at": space.names[k],
        "spatial_least_feed_mm": float(space.feeds[k]),
        "least_margin_mode": space.mode,
        "blades_checked_in_space": len(space.blades),
        "stiff_bending_stiffness_Nmm2": blade.stiff_bending_stiffness,
        "torsional_stiffness_Nmm2": blade.torsional_stiffness,
        "weight_N_per_mm": blade.weight_per_length,
    }


def stations_table(plan: HotBladePlan) -> tuple[list[str], FloatArray]:
    """Header and rows of ``stations.csv`` (one row per station)."""
    names = plan.trajectory.joint_names
    header = [
        "station",
        "feed_mm",
        "time_s",
        "left_x_mm",
        "left_y_mm",
        "left_heading_rad",
        "right_x_mm",
        "right_y_mm",
        "right_heading_rad",
        *(f"q_{n}_rad" for n in names),
        *(f"command_{n}_rad" for n in names),
        "cut_max_deviation_mm",
        "blade_vs_target_max_mm",
        "blade_vs_target_rms_mm",
        "max_strain",
        "stability_margin",
        "spatial_stability_margin",
        "energy_Nmm",
    ]
    rows = np.array(
        [
            [
                st.index,
                st.feed,
                st.time,
                st.left.x,
                st.left.y,
                st.left.heading,
                st.right.x,
                st.right.y,
                st.right.heading,
                *st.q,
                *st.command,
                st.max_deviation,
                st.fit.max_deviation,
                st.fit.rms_deviation,
                st.max_strain,
                st.stability_margin,
                st.spatial_margin,
                st.shape.elastic_energy,
            ]
            for st in plan.stations
        ]
    )
    return header, rows


def shapes_table(plan: HotBladePlan) -> FloatArray:
    """Rows (station, feed, s, x, y, heading, curvature) of every station's blade."""
    return shape_rows([((st.index, st.feed), st.shape) for st in plan.stations])


def sections_table(plan: HotBladePlan) -> FloatArray:
    """Rows (section, feed, station or −1, x, y) of every checked section of the cut."""
    return np.vstack(
        [
            np.column_stack(
                [
                    np.full(len(c.points), k),
                    np.full(len(c.points), c.feed),
                    np.full(len(c.points), -1 if c.station is None else c.station),
                    c.points,
                ]
            )
            for k, c in enumerate(plan.sections)
        ]
    )


def write_plan(plan: HotBladePlan, out_dir: str | Path | Staging, figures: bool = True) -> list[Path]:
    """Write the plan's files into the folder ``out_dir``, whole or not at all
    (:func:`planner.outputs.staged`); returns their final paths, which ``summary.json`` lists
    too (see the module docstring); ``figures=False`` leaves the figures out."""
    with staged(out_dir) as staging:
        out = staging.path
        files = [
            write_stl(plan.cut, out / "cut_surface.stl"),
            plan.trajectory.to_csv(out / "trajectory.csv"),
            plan.trajectory.to_json(out / "trajectory.json"),
            write_csv(out / "stations.csv", *stations_table(plan)),
            write_csv(
                out / "blade_shapes.csv",
                ["station", "feed_mm", "s_mm", "x_mm", "y_mm", "heading_rad", "curvature_per_mm"],
                shapes_table(plan),
            ),
            write_csv(
                out / "cut_sections.csv", ["section", "feed_mm", "station", "x_mm", "y_mm"], sections_table(plan)
            ),
        ]
        if figures:
            files += plot_plan(plan, out)
        path = out / "summary.json"
        final = [staging.final(f) for f in [*files, path]]
        path.write_text(json.dumps({**summary(plan, final), "report": dict(plan.info)}, indent=2), encoding="utf-8")
    return final


def format_lines(s: dict[str, Any]) -> list[str]:
    """The hot-blade facts of a summary (:func:`summary`) in words."""
    h = s["hotblade"]
    x, y, z = s["worst_at_mm"]
    lines = [
        f"  blade {h['length_mm']:g} mm (EI {h['bending_stiffness_Nmm2']:.4g} N·mm², kerf {h['kerf_mm']:g} mm), "
        f"{h['stations']} stations every {h['feed_step_mm']:.3g} mm, {h['sections_checked']} sections checked",
        f"  cut vs design: max {s['max_deviation_mm']:.3f} mm at ({x:.1f}, {y:.1f}, {z:.1f}) mm (block frame), "
        f"RMS {s['rms_deviation_mm']:.3f} mm; tolerance {h['tolerance_mm']:g} mm",
        f"  max bending strain {h['max_strain']:.5f} = {100.0 * h['strain_ratio']:.0f} % of the yield strain "
        f"{h['yield_strain']:g}; every station stable (smallest margin {h['min_stability_margin']:.3g})",
        f"  in space (lateral-torsional too): every blade stable, smallest margin "
        f"{h['min_spatial_stability_margin']:.3g} ± {h['spatial_stability_error']:.2g} "
        f"{'' if h['spatial_least_at'].startswith('between ') else 'at '}{h['spatial_least_at']} "
        f"({h['least_margin_mode']} mode)",
        f"  feed up to {h['peak_feed_speed_mm_s']:.2f} mm/s (cap {h['feed_speed_cap_mm_s']:g} mm/s)",
    ]
    if h["servo_compensation"]:
        lines.append(
            f"  servo-load compensation on: commands up to {h['servo_correction_max_deg']:.2f} deg off the "
            f"arm angles, {h['servo_lead_ms']:.0f} ms ahead"
        )
    else:
        lines.append("  servo-load compensation off")
    return lines


__all__ = ["format_lines", "sections_table", "shapes_table", "stations_table", "summary", "write_plan"]
