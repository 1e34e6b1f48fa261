"""Figures of the hot-blade job (matplotlib, Agg; files only).

* ``cut_deviation.png`` — the predicted cut surface in the block frame coloured by its distance
  from the design (:func:`~planner.jobs.hotblade._surface.plot_deviation`);
* ``stations.png`` — the cell in the cutting plane at a few stations (the block's footprint, the
  blade, its target, both arms) and, below, the blade's signed distance from its target along
  the target at the same stations: where the cut leaves the design and by how much;
* ``along_feed.png`` — along the feed: the cut's largest deviation from the design per section
  (stations and between) against the tolerance, the blade's largest bending strain against the
  yield strain, and the stability margins: GNB's in the plane at the stations, and the blade's
  in space (:mod:`planner.jobs.hotblade._spatial`: the lateral-torsional modes too) at every
  section;
* ``joints.png`` — the arms' six joints against time, their limits dashed
  (:func:`planner.jobs._output.plot_joints`), and ``feed.png`` — the slide's position, speed
  and acceleration (mm, mm/s, mm/s²) against time, with the slide's limits and the feed-speed cap.

Units on the axes: mm, s, degrees (the labels say so).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from planner.jobs._motion import columns
from planner.jobs._output import COLORS, plot_joints, save_figure, trajectory_limits
from planner.jobs.hotblade._fit import _deviations
from planner.jobs.hotblade._surface import plot_deviation
from planner.jobs.hotblade._types import HotBladePlan, HotBladeStation
from planner.motion.kinematics import PlanarArm
from planner.types import FloatArray

#: Stations drawn in ``stations.png`` (evenly spread, and the one of the largest deviation).
SHOWN_STATIONS = 4


def shown_stations(plan: HotBladePlan) -> list[int]:
    """The stations drawn: ``SHOWN_STATIONS`` evenly spread along the feed and the one whose
    cut deviates most from the design."""
    n = len(plan.stations)
    spread = np.linspace(0, n - 1, min(n, SHOWN_STATIONS)).round().astype(int).tolist()
    worst = int(np.argmax([st.max_deviation for st in plan.stations]))
    return sorted({*spread, worst})


def signed_distance(station: HotBladeStation) -> tuple[FloatArray, FloatArray]:
    """Along the station's target (arc length from its start, mm): the signed distance (mm)
    from the target to the blade (to its foot point on the blade), positive where the blade is
    to the target's left."""
    t = station.target
    s = np.linspace(t.s[0], t.s[-1], 401)
    x, y, heading, _ = t.at(s)
    dist, foot = _deviations(station.shape, np.column_stack([x, y]))
    bx, by, _, _ = station.shape.at(foot)
    side = np.where(-np.sin(heading) * (bx - x) + np.cos(heading) * (by - y) < 0.0, -1.0, 1.0)
    return s - s[0], side * dist


def _draw_cell(ax: Axes, plan: HotBladePlan, picks: Sequence[int]) -> None:
    block = plan.config.block
    assert block is not None
    x0, y0, x1, y1 = block.footprint
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="wheat", alpha=0.6, label="foam block (footprint)"))
    arms = [PlanarArm.from_spec(a) for a in plan.config.arms]
    for n, k in enumerate(picks):
        st = plan.stations[k]
        colour = COLORS[n % len(COLORS)]
        ax.plot(st.shape.x, st.shape.y, color=colour, lw=1.4, label=f"blade, feed {st.feed:g} mm")
        ax.plot(st.target.x, st.target.y, "--", color="k", lw=0.7, label="target (design + ½ kerf)" if n == 0 else None)
        offset = 0
        for arm in arms:
            pts = arm.joint_points(st.q[offset : offset + arm.dof])
            offset += arm.dof
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=colour, lw=2.0, ms=3, alpha=0.35)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("the cell in the cutting plane at a few stations (arms faint)")


def plot_stations(plan: HotBladePlan, path: Path) -> Path:
    """``stations.png`` (see the module docstring)."""
    picks = shown_stations(plan)
    fig = Figure(figsize=(11, 8), layout="constrained")
    ax_cell, ax_dev = fig.subplots(2, 1, gridspec_kw={"height_ratios": [1.3, 1]})
    _draw_cell(ax_cell, plan, picks)
    for n, k in enumerate(picks):
        st = plan.stations[k]
        s, d = signed_distance(st)
        ax_dev.plot(s, d * 1e3, color=COLORS[n % len(COLORS)], label=f"feed {st.feed:g} mm")
    ax_dev.axhline(0.0, color="k", lw=0.7)
    ax_dev.set_xlabel("arc length along the target [mm]")
    ax_dev.set_ylabel("blade − target, signed [µm]")
    ax_dev.grid(alpha=0.3)
    ax_dev.legend(fontsize=8)
    ax_dev.set_title("the blade against its target (positive: to the target's left)")
    return save_figure(fig, path)


def plot_along_feed(plan: HotBladePlan, path: Path) -> Path:
    """``along_feed.png`` (see the module docstring)."""
    blade, job = plan.config.hotblade, plan.config.job
    assert blade is not None
    tolerance = getattr(job, "tolerance", None)
    feeds = np.array([st.feed for st in plan.stations])
    fig = Figure(figsize=(10, 8), layout="constrained")
    ax_dev, ax_strain, ax_margin = fig.subplots(3, 1, sharex=True)
    ax_dev.plot([c.feed for c in plan.sections], [c.max_deviation for c in plan.sections], lw=1.2, label="cut")
    if tolerance is not None:
        ax_dev.axhline(tolerance, color="tab:red", ls="--", lw=1.0, label=f"tolerance {tolerance:g} mm")
    ax_dev.set_ylabel("largest deviation\nfrom the design [mm]")
    ax_dev.legend(fontsize=8)
    ax_strain.plot(feeds, [st.max_strain for st in plan.stations], lw=1.2, label="largest bending strain")
    ax_strain.axhline(blade.yield_strain, color="tab:red", ls="--", lw=1.0, label=f"yield {blade.yield_strain:g}")
    ax_strain.set_ylim(bottom=0.0)
    ax_strain.set_ylabel("strain")
    ax_strain.legend(fontsize=8)
    ax_margin.plot(feeds, [st.stability_margin for st in plan.stations], lw=1.2, label="in the plane (GNB)")
    ax_margin.plot(
        [c.feed for c in plan.sections],
        [c.spatial_margin for c in plan.sections],
        lw=1.2,
        ls="--",
        label="in space (rod3d: lateral-torsional too)",
    )
    ax_margin.axhline(0.0, color="tab:red", ls="--", lw=1.0)
    ax_margin.set_ylabel("stability margin\n(μL²/EI, > 0 stable)")
    ax_margin.legend(fontsize=8)
    ax_margin.set_xlabel("feed (block depth in the cutting plane) [mm]")
    for ax in (ax_dev, ax_strain, ax_margin):
        ax.grid(alpha=0.3)
    ax_dev.set_title("along the feed")
    return save_figure(fig, path)


def plot_plan(plan: HotBladePlan, out: Path) -> list[Path]:
    """The job's figures in ``out`` (see the module docstring)."""
    worst = plan.deviation
    x, y, z = worst.where
    arm_dof = sum(len(a.joints) for a in plan.config.arms)
    arms = columns(plan.trajectory, arm_dof, plan.trajectory.joint_names[:arm_dof])
    return [
        plot_deviation(
            plan.cut,
            worst.vertex_mm,
            out / "cut_deviation.png",
            title=f"predicted cut: max deviation {worst.max_mm:.3g} mm at ({x:.0f}, {y:.0f}, {z:.0f}) mm, "
            f"RMS {worst.rms_mm:.3g} mm",
        ),
        plot_stations(plan, out / "stations.png"),
        plot_along_feed(plan, out / "along_feed.png"),
        plot_joints(
            arms, trajectory_limits(arms, plan.config), out / "joints.png", title="arm joints (dashed: limits)"
        ),
        plot_feed(plan, out / "feed.png"),
    ]


def plot_feed(plan: HotBladePlan, path: Path) -> Path:
    """``feed.png`` (see the module docstring)."""
    feed, job = plan.config.feed, plan.config.job
    assert feed is not None
    traj = plan.trajectory
    cap = getattr(job, "feed_speed", None)
    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    rows = (
        (traj.q[:, -1], "position [mm]", (feed.lower, feed.upper)),
        (traj.qd[:, -1], "speed [mm/s]", (-feed.max_velocity, feed.max_velocity)),
        (traj.qdd[:, -1], "acceleration [mm/s²]", (-feed.max_acceleration, feed.max_acceleration)),
    )
    for ax, (values, label, limits) in zip(axes, rows):
        ax.plot(traj.t, feed.to_slide(values), lw=1.2)
        ax.hlines(limits, traj.t[0], traj.t[-1], colors="k", linestyles="--", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if cap is not None:
        axes[1].axhline(cap, color="tab:red", ls=":", lw=1.0, label=f"feed-speed cap {cap:g} mm/s")
        axes[1].legend(fontsize=8)
    axes[0].set_title(f"feed axis {feed.name!r} (dashed: the slide's limits)")
    axes[-1].set_xlabel("time [s]")
    return save_figure(fig, path)


__all__ = ["plot_along_feed", "plot_feed", "plot_plan", "plot_stations", "shown_stations", "signed_distance"]
