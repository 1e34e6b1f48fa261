"""Figure of one 3D rod equilibrium (:func:`plot_rod3d`, the figure of ``wireplan rod3d --plot``).

Left, in 3D with equal axes: the centre line, the material frame's d2 axis drawn as short ticks
along it (so that twist shows: on an untwisted planar wire they all lie in one direction) and
the two gripper frames as axis triads (x red: the wire's tangent, y green, z blue). Right: the
body curvature components along the wire, u_x (twist rate about d1), u_y and u_z (bending about
d2 and d3; planar bending is u_z), 1/length. The title carries the elastic energy and the
stability verdict with its margin. Built on :class:`matplotlib.figure.Figure` (no pyplot state);
the format follows the file suffix (:func:`planner.plots.save_figure`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D

from planner.errors import InputTypeError
from planner.plots import save_figure
from planner.rod3d._solve import Rod3DResult
from planner.types import FloatArray

#: Material-frame ticks drawn along the wire, and their length and the triads' (fractions of L).
FRAME_TICKS = 24
TICK_LENGTH = 0.04
TRIAD_LENGTH = 0.12
#: Colours of the x (tangent, twist u_x), y (d2, u_y) and z (d3, u_z) axes in both panels.
AXIS_COLOURS = ("C3", "C2", "C0")


def _triad(ax: Axes3D, origin: FloatArray, rotation: FloatArray, size: float, label: str) -> FloatArray:
    """Draw a gripper frame's axes from ``origin``; returns their tips (3, 3)."""
    tips = origin + size * rotation.T
    for tip, colour in zip(tips, AXIS_COLOURS):
        ax.plot(*np.column_stack([origin, tip]), color=colour, lw=2.0)
    ax.text(*(origin - 0.5 * size * rotation[:, 0]), label, fontsize="small")
    return tips


def _equal_axes(ax: Axes3D, points: FloatArray) -> None:
    """A cube around ``points``, so that lengths are drawn alike on all three axes."""
    low, high = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (low + high), 0.5 * float((high - low).max()) or 1.0
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def _draw_shape(ax: Axes3D, r: Rod3DResult) -> None:
    L = r.length
    ax.plot(r.x, r.y, r.z, color="k", lw=1.6, label="centre line")
    picks = np.unique(np.linspace(0, len(r.s) - 1, FRAME_TICKS).round().astype(int))
    base = r.positions[picks]
    tips = base + TICK_LENGTH * L * r.rotations[picks, :, 1]
    for a, b in zip(base, tips):
        ax.plot(*np.column_stack([a, b]), color=AXIS_COLOURS[1], lw=0.9)
    for name, colour in zip(("gripper x (tangent)", "gripper y, material d2 ticks", "gripper z"), AXIS_COLOURS):
        ax.plot([], [], color=colour, lw=2.0, label=name)
    start = _triad(ax, r.start.position, r.start.rotation, TRIAD_LENGTH * L, "start")
    end = _triad(ax, r.end.position, r.end.rotation, TRIAD_LENGTH * L, "end")
    _equal_axes(ax, np.vstack([r.positions, tips, start, end]))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.legend(fontsize="small", loc="upper left")


def _draw_curvature(ax: Axes, r: Rod3DResult) -> None:
    names = ("u_x (twist)", "u_y (bending about d2)", "u_z (bending about d3)")
    for k, (name, colour) in enumerate(zip(names, AXIS_COLOURS)):
        ax.plot(r.s, r.curvature[:, k], color=colour, lw=1.4, label=name)
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.set_xlabel("arc length s")
    ax.set_ylabel("curvature (1/length)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize="small")


def plot_rod3d(result: Rod3DResult, path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Draw ``result`` (its shape with the material frame and the grippers, and its curvature
    along the wire) and save the figure to ``path``; returns the file's real name (``.png``
    added without a suffix; :class:`~planner.errors.OutputError` if it cannot be written).
    ``title`` defaults to the label, the elastic energy and the stability report."""
    if not isinstance(result, Rod3DResult):
        raise InputTypeError(f"result must be a Rod3DResult, got {type(result).__name__}")
    fig = Figure(figsize=(12.0, 5.4), layout="constrained")
    _draw_shape(cast(Axes3D, fig.add_subplot(1, 2, 1, projection="3d")), result)
    _draw_curvature(fig.add_subplot(1, 2, 2), result)
    fig.suptitle(title or f"{result.label}: elastic energy {result.elastic_energy:.6g}, {result.stability_report}")
    return save_figure(fig, path, dpi=120)
