"""How closely a simulated hot-blade cut followed its plan: the simulated cut surface.

At every recorded sample of the simulated cell the blade's vertices (world x-y, mm) and the
slide position ``f`` (mm, the feed joint through :meth:`planner.config.FeedSpec.to_slide`) give
one section of the cut the simulated blade makes: the blade through its vertices (a cubic
spline in the vertices' arc length, so the section is the smooth blade, not the chords between
vertices), the part inside the block's footprint, offset by half the kerf toward the part and
put in the block frame at z = f. Sections are kept while the feed advances through the block,
every :data:`SECTION_STEP` mm of feed at most; lofted, they are the **simulated cut surface**
(``sim_cut_surface.stl`` beside the planned one).

Reported, per kept section and over the whole cut (mm): the largest distance of the simulated
cut's points from the planned cut surface (``sim_vs_plan``: what the servos, the blade's
dynamics and the MuJoCo model add to the plan) and from the design (``sim_vs_design``, whose
maximum is ``sim_max_deviation_mm``). Times in s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from matplotlib.axes import Axes
from scipy.interpolate import CubicSpline

from planner.jobs._evaluation import statistics
from planner.jobs.hotblade._surface import cut_surface, surface_distance, write_stl
from planner.jobs.hotblade._types import HotBladePlan
from planner.outputs import Staging
from planner.types import FloatArray
from sim.sample import SimSample

#: Largest feed (mm) between two kept sections of the simulated cut.
SECTION_STEP = 0.5
#: Spacing (mm) of a simulated section's points along the blade.
POINT_SPACING = 1.0


def blade_face(plan: HotBladePlan, vertices: FloatArray) -> FloatArray:
    """The part's face cut by the simulated blade of ``vertices`` ((n, 2), world x-y, mm, from
    the left gripper to the right one): points (m, 2) in the block frame, every
    :data:`POINT_SPACING` mm along the blade inside the footprint, offset by half the kerf
    toward the part. Empty when the blade does not pass through the footprint."""
    block, blade = plan.config.block, plan.config.hotblade
    assert block is not None and blade is not None
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(vertices, axis=0).T))])
    spline = CubicSpline(arc, vertices, axis=0)
    s = np.linspace(0.0, arc[-1], max(2, math.ceil(arc[-1] / POINT_SPACING) + 1))
    p, d = spline(s), spline(s, 1)
    x0, y0, x1, y1 = block.footprint
    inside = (p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1)
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    sigma = 1.0 if block.part_side == "left" else -1.0
    face = p + sigma * blade.kerf / 2.0 * normal - np.array(block.origin)
    return face[inside]


def simulated_sections(plan: HotBladePlan, samples: Sequence[SimSample]) -> list[tuple[SimSample, float, FloatArray]]:
    """The kept sections of the simulated cut (see the module docstring): (sample, feed mm,
    face points (m, 2) in the block frame), in increasing feed."""
    feed, block = plan.config.feed, plan.config.block
    assert feed is not None and block is not None
    out: list[tuple[SimSample, float, FloatArray]] = []
    for sm in samples:
        if sm.wire is None:
            raise ValueError("the samples hold no blade (not a hot-blade cell?)")
        f = float(feed.to_slide(sm.q[-1]))
        if not 0.0 <= f <= block.size[2] or (out and f < out[-1][1] + SECTION_STEP):
            continue
        face = blade_face(plan, np.asarray(sm.wire, dtype=float)[:, :2])
        if len(face) >= 2:
            out.append((sm, f, face))
    if len(out) < 2:
        raise ValueError("the simulated blade cut fewer than two sections of the block (did the feed run?)")
    return out


def _distances(plan: HotBladePlan, sections: Sequence[tuple[SimSample, float, FloatArray]]) -> tuple[FloatArray, ...]:
    points = np.vstack([np.column_stack([face, np.full(len(face), f)]) for _, f, face in sections])
    owner = np.repeat(np.arange(len(sections)), [len(face) for _, _, face in sections])
    to_plan, _ = surface_distance(plan.cut, points)
    to_design, _ = surface_distance(plan.design, points)
    per_plan = np.zeros(len(sections))
    per_design = np.zeros(len(sections))
    np.maximum.at(per_plan, owner, to_plan)
    np.maximum.at(per_design, owner, to_design)
    return per_plan, per_design


def errors(plan: HotBladePlan, samples: Sequence[SimSample]) -> dict[str, FloatArray]:
    """Per kept section of the simulated cut: ``time_s``, ``feed_mm``, and the largest distance
    of its points from the planned cut surface (``sim_vs_plan_mm``) and from the design
    (``sim_vs_design_mm``)."""
    sections = simulated_sections(plan, samples)
    to_plan, to_design = _distances(plan, sections)
    return {
        "time_s": np.array([sm.t for sm, _, _ in sections]),
        "feed_mm": np.array([f for _, f, _ in sections]),
        "sim_vs_plan_mm": to_plan,
        "sim_vs_design_mm": to_design,
    }


def evaluation(plan: HotBladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray]) -> dict[str, Any]:
    """``sim_max_deviation_mm`` (the simulated cut against the design, max), the statistics of
    both distances (``sim_vs_plan_{max,median,final}_mm``, ``sim_vs_design_…``), where along the
    feed the simulated cut is farthest from the plan (``sim_vs_plan_worst_feed_mm``), the
    sections kept, ``simulated_time_s`` and ``samples``."""
    stats = {k: v for k, v in errs.items() if k != "feed_mm"}
    out = statistics(stats, samples)
    out["sim_max_deviation_mm"] = float(np.max(errs["sim_vs_design_mm"]))
    out["sim_vs_plan_worst_feed_mm"] = float(errs["feed_mm"][int(np.argmax(errs["sim_vs_plan_mm"]))])
    out["sim_sections"] = len(errs["time_s"])
    return out


def simulated_cut(plan: HotBladePlan, samples: Sequence[SimSample]) -> trimesh.Trimesh:
    """The simulated cut surface (a mesh in the block frame, mm) lofted through the kept sections."""
    sections = simulated_sections(plan, samples)
    return cut_surface(np.array([f for _, f, _ in sections]), [face for _, _, face in sections])


def write_evaluation(plan: HotBladePlan, samples: Sequence[SimSample], stage: Staging) -> list[Path]:
    """``sim_cut_surface.stl``: the simulated cut surface, into the run's folder."""
    return [stage.final(write_stl(simulated_cut(plan, samples), stage.path / "sim_cut_surface.stl"))]


def plot_evaluation(
    plan: HotBladePlan, samples: Sequence[SimSample], errs: dict[str, FloatArray], geometry: Axes, error_axes: Axes
) -> None:
    """Planned and simulated blade at the first, middle and last station (the sample nearest each
    station's feed); both distances against time."""
    stations = plan.stations
    picks = sorted({0, len(stations) // 2, len(stations) - 1})
    feed = plan.config.feed
    assert feed is not None
    feeds = np.array([float(feed.to_slide(sm.q[-1])) for sm in samples])
    for n, k in enumerate(picks):
        st = stations[k]
        geometry.plot(st.shape.x, st.shape.y, "-", color="tab:blue", lw=1.5, label="planned blade" if n == 0 else None)
        sm = samples[int(np.argmin(np.abs(feeds - st.feed)))]  # the sample cutting the station's section
        assert sm.wire is not None
        geometry.plot(
            sm.wire[:, 0], sm.wire[:, 1], "o", color="tab:red", ms=2.5, label="simulated blade" if n == 0 else None
        )
    error_axes.plot(errs["time_s"], errs["sim_vs_plan_mm"], color="tab:red", label="simulated cut vs planned cut")
    error_axes.plot(errs["time_s"], errs["sim_vs_design_mm"], color="tab:gray", label="simulated cut vs design")
    geometry.set_title("blade at the first, middle and last station")


def format_evaluation(shape: dict[str, Any], plan_summary: dict[str, Any]) -> list[str]:
    """The simulated cut against the planned cut and the design, in words (mm)."""
    return [
        f"  simulated cut vs planned cut surface: max {shape['sim_vs_plan_max_mm']:.3f} mm (at feed "
        f"{shape['sim_vs_plan_worst_feed_mm']:.1f} mm), median {shape['sim_vs_plan_median_mm']:.3f} mm, "
        f"over {shape['sim_sections']} sections",
        f"  simulated cut vs design: max {shape['sim_max_deviation_mm']:.3f} mm (planned cut: "
        f"{plan_summary['max_deviation_mm']:.3f} mm)",
    ]


__all__ = [
    "blade_face",
    "errors",
    "evaluation",
    "format_evaluation",
    "plot_evaluation",
    "simulated_cut",
    "simulated_sections",
    "write_evaluation",
]
