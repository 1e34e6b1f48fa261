"""Geometrically nonlinear beam (GNB): the equilibrium of an elastic wire between two grippers.

Public: :func:`solve` (one equilibrium, with its stability verdict), :func:`sweep` (a branch
by continuation over lengths), :class:`GNBResult` (the shape, a :class:`planner.geometry.Curve`,
with reactions, energies and stability), :func:`chord_turning`, :func:`plot_energy_sweep`, and the
limits and defaults below. The transfer-matrix method itself is private (``_elements``,
``_newton``, ``_guess``, ``_stability``, ``_twins``, ``_element_sampling``, ``_banded``,
``_jacobi``); its derivation is in ``docs/gnb.md``.
"""

from planner.errors import ConvergenceError
from planner.gnb._plots import plot_energy_sweep
from planner.gnb._solve import (
    CONTACT_SEGMENTS,
    DEFAULT_ELEMENTS,
    MAX_ELEMENTS,
    MAX_SWEEP_LENGTHS,
    MIN_ACCURACY,
    STABILITY_THRESHOLD,
    GNBResult,
    chord_turning,
    solve,
    sweep,
)

__all__ = [
    "CONTACT_SEGMENTS",
    "DEFAULT_ELEMENTS",
    "MAX_ELEMENTS",
    "MAX_SWEEP_LENGTHS",
    "MIN_ACCURACY",
    "STABILITY_THRESHOLD",
    "ConvergenceError",
    "GNBResult",
    "chord_turning",
    "plot_energy_sweep",
    "solve",
    "sweep",
]
