"""The Kirchhoff rod in space: equilibria of a wire between two gripper poses in 3D, with
twist, anisotropic bending, gravity, natural curvature and stability.

Public: :class:`Pose3` (a gripper pose: position and rotation), :func:`solve` (one
equilibrium between two clamped poses, with reactions, energy, strain, self-contact and a
stability margin), :func:`sweep` (continuation along a path of end poses),
:class:`Rod3DResult`, :func:`from_costates` and :class:`Rod3DChart` (the base-costate chart
of Bretl & McCarthy: the equilibrium of six costates at a base pose, with the Jacobian of its
poses and the conjugate-point test), :func:`plot_rod3d` (the figure of one equilibrium), and
the limits and defaults below. The method (multiple shooting with
exact transfer matrices and a banded Newton, the 3D form of :mod:`planner.gnb`) is private;
its derivation is in ``docs/rod3d.md``.
"""

from planner.errors import ConvergenceError
from planner.rod3d._chart import DEFAULT_CHART_STEPS, Rod3DChart, from_costates
from planner.rod3d._model import MAX_STIFFNESS_RATIO
from planner.rod3d._plots import plot_rod3d
from planner.rod3d._pose3 import ORTHONORMAL_TOL, Pose3
from planner.rod3d._solve import (
    DEFAULT_SEGMENTS,
    DEFAULT_STEPS,
    MAX_SEGMENTS,
    MAX_STEPS,
    MIN_ACCURACY,
    Rod3DResult,
    solve,
    sweep,
)
from planner.verdicts import STABILITY_THRESHOLD

__all__ = [
    "DEFAULT_CHART_STEPS",
    "DEFAULT_SEGMENTS",
    "DEFAULT_STEPS",
    "MAX_SEGMENTS",
    "MAX_STEPS",
    "MAX_STIFFNESS_RATIO",
    "MIN_ACCURACY",
    "ORTHONORMAL_TOL",
    "STABILITY_THRESHOLD",
    "ConvergenceError",
    "Pose3",
    "Rod3DChart",
    "Rod3DResult",
    "from_costates",
    "plot_rod3d",
    "solve",
    "sweep",
]
