"""Figures of a planned blade job: the cut path with the arm, the contour's curvature, the joints."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from planner.config import BladeJob
from planner.jobs._output import plot_joints, save_figure, trajectory_limits
from planner.jobs.blade._types import BladePlan


def plot_plan(plan: BladePlan, out: Path) -> list[Path]:
    """path.png (contour, leads, tool poses, arm), curvature.png, joints.png (limits dashed)."""

    def save(fig: Figure, name: str) -> Path:
        return save_figure(fig, out / name, dpi=120)

    job = plan.config.job
    assert isinstance(job, BladeJob)
    c, p, arm = plan.contour, plan.poses, plan.arm
    fig = Figure(figsize=(9, 7), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(c.x, c.y, "-", color="tab:blue", lw=1.5, label="contour (CBS)")
    for k, style in ((0, "lead-in"), (2, "lead-out")):
        sel = plan.segment == k
        if np.any(sel):
            ax.plot(p.x[sel], p.y[sel], "--", color="tab:gray", lw=1.2, label=style)
    pts = np.array(job.points)
    ax.plot(pts[:, 0], pts[:, 1], "o", color="tab:red", ms=6, label="design points")
    blade = 0.5 * plan.config.blade.length if plan.config.blade is not None else 10.0
    every = max(1, len(p) // 60)
    for i in range(0, len(p), every):
        dx, dy = 0.5 * blade * math.cos(p.heading[i]), 0.5 * blade * math.sin(p.heading[i])
        ax.plot(
            [p.x[i] - dx, p.x[i] + dx],
            [p.y[i] - dy, p.y[i] + dy],
            "-",
            color="tab:orange",
            lw=0.8,
            alpha=0.7,
            label="blade at tool poses" if i == 0 else None,
        )
    ax.plot(p.x, p.y, ".", color="k", ms=2, label=f"tool poses ({len(p)})")
    for k, i in enumerate((0, len(p) // 2, len(p) - 1)):
        joints = np.vstack([arm.joint_points(plan.waypoints[i]), arm.fk(plan.waypoints[i])[:2]])  # + tool point
        ax.plot(
            joints[:, 0],
            joints[:, 1],
            "-o",
            color="tab:green",
            lw=2,
            ms=4,
            alpha=0.5 + 0.2 * k,
            label="arm (start, middle, end)" if k == 0 else None,
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    dev = plan.report["followed_path"]["max_deviation_mm"]
    ax.set_title(f"{plan.config.name}: cut path, {c.length:.1f} mm contour; followed within {dev:.2g} mm")
    ax.legend(loc="best", fontsize=8)
    files = [save(fig, "path.png")]

    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(c.s, c.curvature, "-", color="tab:blue", label="contour curvature")
    ax.plot(
        p.s[plan.segment == 1] - job.lead_in,
        p.curvature[plan.segment == 1],
        ".",
        color="k",
        ms=3,
        label="at tool poses",
    )
    real = getattr(c, "real_indices", None)
    if real is not None and len(real):
        for r in np.asarray(real, dtype=int):
            ax.axvline(c.s[r], color="tab:red", lw=0.6, ls=":")
    ax.set_xlabel("arc length along the contour s [mm] (dotted: design points)")
    ax.set_ylabel("curvature [1/mm]")
    ax.set_title("curvature profile of the cut contour")
    ax.legend(fontsize=8)
    files.append(save(fig, "curvature.png"))

    files.append(plot_joints(plan.trajectory, trajectory_limits(plan.trajectory, plan.config), out / "joints.png"))
    return files


__all__ = ["plot_plan"]
