"""Figures and tables for comparing curves of any family.

* :func:`plot_curves` the curves in the plane (equal axes, start/end marked);
* :func:`plot_curvature` signed curvature versus arc length, as in seed 000 figs. 4, 7, 9, 11;
* :func:`plot_comparison` both panels side by side in one figure;
* :func:`format_table` a plain-text table of :class:`planner.fairness.FairnessRow`.

Figures are written to ``path`` (PNG by default; the format follows the file suffix). They
are built on :class:`matplotlib.figure.Figure` directly, so no pyplot state or interactive
backend is involved.
"""

from __future__ import annotations

import os
from typing import Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from planner.fairness import FairnessRow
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


def _save(fig: Figure, path: str | os.PathLike[str], title: str | None) -> None:
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=120)


def plot_curves(curves: Sequence[Curve], path: str | os.PathLike[str], *, title: str | None = None) -> None:
    """Draw ``curves`` in the x-y plane and save the figure to ``path``."""
    items = _check_curves(curves)
    fig = Figure(figsize=(6.4, 5.0), layout="constrained")
    _draw_curves(fig.add_subplot(), items)
    _save(fig, path, title)


def plot_curvature(curves: Sequence[Curve], path: str | os.PathLike[str], *, title: str | None = None) -> None:
    """Plot curvature versus arc length of ``curves`` and save the figure to ``path``."""
    items = _check_curves(curves)
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    _draw_curvature(fig.add_subplot(), items)
    _save(fig, path, title)


def plot_comparison(curves: Sequence[Curve], path: str | os.PathLike[str], *, title: str | None = None) -> None:
    """One figure: the curves (left) and their curvature versus arc length (right)."""
    items = _check_curves(curves)
    fig = Figure(figsize=(12.0, 4.8), layout="constrained")
    left, right = fig.subplots(1, 2)
    _draw_curves(left, items)
    _draw_curvature(right, items)
    _save(fig, path, title)


def format_table(rows: Sequence[FairnessRow]) -> str:
    """Fixed-width text table: curve, length, energy, reduced, int kappa'^2 ds, max |kappa|."""
    header = ("curve", "length", "energy", "reduced", "curv. variation", "max |kappa|")
    body = [
        (r.label or f"curve {i + 1}", f"{r.length:.4f}", f"{r.energy:.6g}",
         "-" if r.reduced is None else f"{r.reduced:.5f}", f"{r.curvature_variation:.4g}",
         f"{r.max_abs_curvature:.6g}")
        for i, r in enumerate(rows)
    ]
    widths = [max(len(line[j]) for line in [header, *body]) for j in range(len(header))]

    def fmt(line: tuple[str, ...]) -> str:
        return "  ".join(cell.ljust(w) if j == 0 else cell.rjust(w) for j, (cell, w) in enumerate(zip(line, widths)))

    return "\n".join([fmt(header), "  ".join("-" * w for w in widths), *map(fmt, body)])
