"""How closely a simulated blade job followed its plan: the tool point against the planned
cut path, the blade's heading against the path's. Distances in mm, angles in rad, times in s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from planner.geometry import wrap_angle
from planner.jobs._evaluation import sample_times, statistics
from planner.jobs.blade._types import BladePlan
from planner.polyline import distance_to_polyline, project_to_polyline
from planner.types import FloatArray
from sim.sample import SimSample


def _tool(samples: Sequence[SimSample]) -> FloatArray:
    """(x, y, heading) of the simulated tool (the blade's holder, arm 0) at every sample."""
    sample_times(samples)
    return np.array([[sm.tools[0].x, sm.tools[0].y, sm.tools[0].heading] for sm in samples])


def tool_path_errors(plan: BladePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per sample (shape (len(samples),)): distance (mm) of the simulated tool point (the
    blade's holder, arm 0) from the planned tool path — the polyline through the planned
    tool poses (lead-in, contour, lead-out), itself within the plan's ``max_chord_error``
    of the contour."""
    return distance_to_polyline(_tool(samples)[:, :2], np.column_stack([plan.poses.x, plan.poses.y]))


def tool_heading_errors(plan: BladePlan, samples: Sequence[SimSample]) -> FloatArray:
    """Per sample: |simulated tool heading − planned heading at the simulated tool point's
    projection onto the planned tool path| (rad, wrapped to [0, π]); the blade should stay
    tangent to the cut. The planned heading is interpolated linearly between the two planned
    poses around the projection (comparing with the nearest pose instead would count the
    heading change across half a pose spacing, κ·Δs/2 — 1.9° on the built-in contour)."""
    tool = _tool(samples)
    planned = plan.poses.array
    _, i, u = project_to_polyline(tool[:, :2], planned[:, :2])
    heading = np.unwrap(planned[:, 2])
    along = heading[i] + u * (heading[i + 1] - heading[i])
    return np.abs(wrap_angle(tool[:, 2] - along))


def errors(plan: BladePlan, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
    """Per sample: ``time_s``, ``tool_path_error_mm``, ``tool_heading_error_rad``."""
    return {
        "time_s": sample_times(samples),
        "tool_path_error_mm": tool_path_errors(plan, samples),
        "tool_heading_error_rad": tool_heading_errors(plan, samples),
    }


def evaluation(plan: BladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray]) -> dict[str, Any]:
    """``tool_path_error_{max,median,final}_mm``, ``tool_heading_error_{max,median,final}_rad``,
    ``simulated_time_s`` and ``samples``."""
    return statistics(errs, samples)


def plot_evaluation(
    plan: BladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray], geometry: Axes, error_axes: Axes
) -> None:
    """The planned tool path and the simulated tool point's track; the path error against time."""
    tool = _tool(samples)
    geometry.plot(plan.poses.x, plan.poses.y, "-", color="tab:blue", lw=1.5, label="planned tool path")
    geometry.plot(tool[:, 0], tool[:, 1], ".", color="tab:red", ms=1.5, label="simulated tool point")
    error_axes.plot(errs["time_s"], errs["tool_path_error_mm"], color="tab:red", label="tool point vs planned path")
    geometry.set_title("cut path")


def format_evaluation(shape: dict[str, Any], plan_summary: dict[str, Any]) -> list[str]:
    """The simulated tool tip against the planned cut path, in words (mm, degrees)."""
    return [
        f"  simulated tool tip vs planned cut path: max {shape['tool_path_error_max_mm']:.3f} mm, "
        f"median {shape['tool_path_error_median_mm']:.3f} mm; blade heading within "
        f"{math.degrees(shape['tool_heading_error_max_rad']):.3f} deg of the tangent"
    ]


__all__ = ["errors", "evaluation", "format_evaluation", "plot_evaluation", "tool_heading_errors", "tool_path_errors"]
