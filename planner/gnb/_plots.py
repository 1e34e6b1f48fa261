"""Figure for a GNB length sweep: bending energy ∫κ² ds versus wire length (seed 000, fig. 5).

:func:`plot_energy_sweep` takes the results of :func:`planner.gnb.sweep` and writes a PNG
(the format follows the file suffix); unstable equilibria are drawn as open markers, and an
optional reference energy (e.g. the semicircle's, 0.041888 for Task 1) as a dashed line.
Built on :class:`matplotlib.figure.Figure` directly (no pyplot state).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from planner.gnb._solve import GNBResult
from planner.plots import save_figure


def plot_energy_sweep(
    results: Sequence[GNBResult],
    path: str | os.PathLike[str],
    *,
    reference: float | None = None,
    title: str | None = None,
) -> Path:
    """Plot energy versus length for ``results`` and save to ``path``; return the path."""
    items = list(results)
    if not items:
        raise ValueError("nothing to plot: the list of GNB results is empty")
    L = np.array([r.reference_length for r in items])
    E = np.array([r.bending_energy for r in items])
    unstable = np.array([r.stable is False for r in items])
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot()
    ax.plot(L, E, "-", color="C0", label="GNB")
    if unstable.any():
        ax.plot(L[unstable], E[unstable], "o", mfc="none", color="C3", label="unstable")
    if reference is not None:
        ax.axhline(reference, ls="--", color="0.4", label=f"reference {reference:.6g}")
    ax.set_xlabel("wire length L")
    ax.set_ylabel("bending energy ∫κ² ds")
    ax.grid(True, alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return save_figure(fig, path, dpi=120)
