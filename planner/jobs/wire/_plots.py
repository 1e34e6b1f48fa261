"""Figures of the wire job and of target-shape fits (matplotlib, Agg; files only).

* ``shapes.png`` — wire shapes at a dozen steps over the cell, with both arms drawn at the
  start, middle and goal;
* ``curvature.png`` — curvature profiles κ(s) of the same steps, with the yield curvature
  ± yield_strain / radius, and below them the stability margins μL²/EI along the steps: in
  the plane (GNB) and, beside it, in space (the Kirchhoff rod; absent when planar only);
* ``joints.png`` — positions, velocities and accelerations of all joints against time, their
  limits dashed (:func:`planner.jobs._output.plot_joints`);
* :func:`plot_target_fit` — a target curve beside its best GNB fit, and their curvatures.

Units on the axes: mm, 1/mm, s, degrees (the labels say so).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from planner.jobs._output import plot_joints, save_figure, trajectory_limits
from planner.jobs.wire._types import TargetFit, WirePlan
from planner.motion.kinematics import PlanarArm

SHOWN_SHAPES = 12


def _shown(n: int) -> list[int]:
    return sorted(set(np.linspace(0, n - 1, min(n, SHOWN_SHAPES)).round().astype(int).tolist()))


def _draw_arms(ax: Axes, plan: WirePlan, shown: Sequence[int]) -> None:
    arms = [PlanarArm.from_spec(a) for a in plan.config.arms]
    picks = (shown[0], shown[len(shown) // 2], shown[-1])
    for k, i in enumerate(picks):
        q = plan.steps[i].q
        offset = 0
        for arm in arms:
            pts = arm.joint_points(q[offset : offset + arm.dof])
            offset += arm.dof
            ax.plot(
                pts[:, 0],
                pts[:, 1],
                "-o",
                color="0.35",
                lw=2.5,
                ms=4,
                alpha=0.25 + 0.3 * k,
                label="arms (start, middle, goal)" if k == 0 and arm is arms[0] else None,
            )


def plot_plan(plan: WirePlan, out: Path) -> list[Path]:
    """``shapes.png``, ``curvature.png`` and ``joints.png`` of a wire plan in ``out``."""

    wire = plan.config.wire
    assert wire is not None
    shown = _shown(len(plan.steps))
    cmap = [(0.1 + 0.8 * k / max(1, len(shown) - 1)) for k in range(len(shown))]
    fig = Figure(figsize=(9, 7), layout="constrained")
    ax = fig.add_subplot()
    _draw_arms(ax, plan, shown)
    for c, i in zip(cmap, shown):
        w = plan.steps[i].shape
        ax.plot(
            w.x, w.y, "-", color=(c, 0.2, 1.0 - c), lw=1.4, label=f"step {i}" if i in (shown[0], shown[-1]) else None
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(
        f"{plan.config.name}: wire shapes (blue: start → red: goal), {len(plan.steps) - 1} steps\n{plan.method}"
    )
    ax.legend(fontsize=8, loc="best")
    files = [save_figure(fig, out / "shapes.png")]

    fig = Figure(figsize=(9, 7.5), layout="constrained")
    ax, margins = fig.subplots(2, 1, height_ratios=(3, 2))
    for c, i in zip(cmap, shown):
        w = plan.steps[i].shape
        ax.plot(
            w.s,
            w.curvature,
            "-",
            color=(c, 0.2, 1.0 - c),
            lw=1.2,
            label=f"step {i}" if i in (shown[0], shown[-1]) else None,
        )
    k_yield = wire.yield_strain / wire.radius
    ax.axhline(k_yield, color="k", ls="--", lw=0.8, label=f"yield curvature ±{k_yield:.3g}/mm")
    ax.axhline(-k_yield, color="k", ls="--", lw=0.8)
    ax.set_xlabel("arc length s [mm]")
    ax.set_ylabel("curvature [1/mm]")
    ax.set_title("curvature profiles of the wire along the motion")
    ax.legend(fontsize=8)
    _plot_margins(margins, plan)
    files.append(save_figure(fig, out / "curvature.png"))
    files.append(
        plot_joints(
            plan.trajectory,
            trajectory_limits(plan.trajectory, plan.config),
            out / "joints.png",
            "joint trajectory of both arms, synchronised (dashed: limits)",
        )
    )
    return files


def _plot_margins(ax: Axes, plan: WirePlan) -> None:
    """The planar and spatial stability margins (μL²/EI, > 0 stable) against the step."""
    k = [st.index for st in plan.steps]
    ax.plot(k, [st.stability_margin for st in plan.steps], "-", color="tab:blue", label="in the plane (GNB)")
    spatial = [st.spatial_stability_margin for st in plan.steps]
    if not all(math.isnan(m) for m in spatial):
        ax.plot(k, spatial, "-", color="tab:red", label="in space (Kirchhoff rod: out-of-plane and twist modes)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("step")
    ax.set_ylabel("stability margin μL²/EI")
    ax.set_title("stability margins along the motion (> 0: stable)")
    ax.legend(fontsize=8)


def plot_target_fit(fit: TargetFit, path: Path) -> Path:
    """The target curve and its best GNB equilibrium (top), and both curvatures along the
    normalised arc length (bottom), with the maximum deviation in the title."""
    fig = Figure(figsize=(9, 8), layout="constrained")
    top, bottom = fig.subplots(2, 1, height_ratios=(2, 1))
    t, w = fit.target, fit.shape
    top.plot(t.x, t.y, "-", color="tab:blue", lw=2.5, alpha=0.6, label="target")
    top.plot(w.x, w.y, "--", color="tab:red", lw=1.4, label=f"GNB fit (L = {w.length:.2f} mm)")
    for p in (w.start, w.end):
        d = 0.06 * w.length
        top.plot(
            [p.x - d * math.cos(p.heading), p.x + d * math.cos(p.heading)],
            [p.y - d * math.sin(p.heading), p.y + d * math.sin(p.heading)],
            "-",
            color="k",
            lw=3,
        )
    top.set_aspect("equal")
    top.set_xlabel("x [mm]")
    top.set_ylabel("y [mm]")
    top.set_title(
        f"target shape fit: max deviation {fit.max_deviation:.3g} mm, rms {fit.rms_deviation:.3g} mm "
        f"(black: gripper poses)"
    )
    top.legend(fontsize=8)
    bottom.plot(t.s / t.length, t.curvature, "-", color="tab:blue", label="target")
    bottom.plot(w.s / w.length, w.curvature, "--", color="tab:red", label="GNB fit")
    bottom.set_xlabel("normalised arc length s / L")
    bottom.set_ylabel("curvature [1/mm]")
    bottom.legend(fontsize=8)
    return save_figure(fig, path)
