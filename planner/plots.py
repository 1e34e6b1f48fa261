"""Figures and tables for comparing curves of any family.

* :func:`plot_curves` the curves in the plane (equal axes, start/end marked);
* :func:`plot_curvature` signed curvature versus arc length, as in seed 000 figs. 4, 7, 9, 11;
* :func:`plot_comparison` both panels side by side in one figure.

(The comparison table is :func:`planner.curves.fairness.format_table`.)

Each function writes ``path`` (the format follows the file suffix, one of
:data:`FIGURE_FORMATS`; a name without a suffix gets ``.png``, as matplotlib does) and
returns the file's real name as a :class:`pathlib.Path` (:class:`~planner.errors.OutputError`
if it cannot be written). :func:`save_figure` is the one figure writer of the package and
:func:`check_figure_path` checks a figure's path before the work that makes the figure.
Figures are built on :class:`matplotlib.figure.Figure` directly, so no pyplot state or
interactive backend is involved.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from planner.errors import OutputError
from planner.geometry import Curve
from planner.outputs import check_output_file, file_name, writing

#: File formats a figure can be written in (by its suffix); PNG when the name has none.
FIGURE_FORMATS = ("png", "pdf", "svg", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def figure_path(path: str | os.PathLike[str]) -> Path:
    """The file a figure saved as ``path`` is written to: ``.png`` added when the name has no
    suffix. Raises :class:`OutputError` for a suffix not in :data:`FIGURE_FORMATS` (or a path
    that cannot name a file)."""
    target = file_name(path)
    if not target.suffix:
        target = target.with_name(target.name + ".png")
    if target.suffix[1:].lower() not in FIGURE_FORMATS:
        raise OutputError(
            f"cannot write {str(target)!r}: {target.suffix!r} is not a figure format; "
            f"use one of {', '.join('.' + f for f in FIGURE_FORMATS)}"
        )
    return target


def check_figure_path(path: str | os.PathLike[str]) -> Path:
    """:func:`figure_path`, checked writable before any work (:func:`planner.outputs.check_output_file`)."""
    return check_output_file(figure_path(path))


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 110) -> Path:
    """Render ``fig`` with the Agg backend (no display needed) into :func:`figure_path` of
    ``path``; returns that real file name (:class:`OutputError` if it cannot be written)."""
    target = figure_path(path)
    FigureCanvasAgg(fig)
    with writing(target):
        fig.savefig(target, dpi=dpi)
    return target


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
    return save_figure(fig, path, dpi=120)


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
