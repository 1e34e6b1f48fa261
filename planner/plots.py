"""Figures and tables for comparing curves of any family.

* :func:`plot_curves` the curves in the plane (equal axes, start/end marked);
* :func:`plot_curvature` signed curvature versus arc length, as in seed 000 figs. 4, 7, 9, 11;
* :func:`plot_comparison` both panels side by side in one figure.

(The comparison table is :func:`planner.fairness.format_table`.)

Each function writes ``path`` (PNG by default; the format follows the file suffix) and
returns it as a :class:`pathlib.Path` (:class:`planner.export.OutputError` if it cannot be
written). Figures
are built on :class:`matplotlib.figure.Figure` directly, so no pyplot state or interactive
backend is involved.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from planner.export import writing
from planner.geometry import Curve


def _check_curves(curves: Sequence[Curve]) -> list[Curve]:
    items = list(curves)
    if not items:
        raise ValueError("nothing to plot: the list of curves is empty")
    for c in items:
        if not isinstance(c, Curve):
            raise TypeError(f"expected planner.geometry.Curve objects, got {type(c).__name__}")
    return items


def _label(c: Curve, i: int) -> str:
    return c.label or f"curve {i + 1}"


def _draw_curves(ax: Axes, curves: list[Curve]) -> None:
    for i, c in enumerate(curves):
        (line,) = ax.plot(c.x, c.y, label=_label(c, i), lw=1.4)
        ax.plot([c.x[0], c.x[-1]], [c.y[0], c.y[-1]], "o", ms=3.5, color=line.get_color())
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize="small")


def _draw_curvature(ax: Axes, curves: list[Curve]) -> None:
    for i, c in enumerate(curves):
        ax.plot(c.s - c.s[0], c.curvature, label=_label(c, i), lw=1.4)
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.set_xlabel("arc length s")
    ax.set_ylabel("curvature κ (1/length)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize="small")


def _save(fig: Figure, path: str | os.PathLike[str], title: str | None) -> Path:
    if title:
        fig.suptitle(title)
    with writing(path):
        fig.savefig(path, dpi=120)
    return Path(path)


def plot_curves(curves: Sequence[Curve], path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Draw ``curves`` in the x-y plane and save the figure to ``path``."""
    items = _check_curves(curves)
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    _draw_curves(fig.add_subplot(), items)
    return _save(fig, path, title)


def plot_curvature(curves: Sequence[Curve], path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Plot curvature versus arc length of ``curves`` and save the figure to ``path``."""
    items = _check_curves(curves)
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    _draw_curvature(fig.add_subplot(), items)
    return _save(fig, path, title)


def plot_comparison(curves: Sequence[Curve], path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """One figure: the curves (left) and their curvature versus arc length (right)."""
    items = _check_curves(curves)
    fig = Figure(figsize=(12.0, 4.8), layout="constrained")
    left, right = fig.subplots(1, 2)
    _draw_curves(left, items)
    _draw_curvature(right, items)
    return _save(fig, path, title)
