"""What a wire plan is made of: its steps, the plan, and the failure of a step.

Units: mm, rad, s; energies in N·mm (½∫EIκ²ds). Wire poses and tool poses follow
:mod:`planner.clamps` (the tool's x-axis points into the wire at both grippers).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from planner.config import CellConfig
from planner.errors import InfeasibleError
from planner.geometry import Curve
from planner.gnb import GNBResult
from planner.motion.trajectory import JointTrajectory
from planner.pose import Pose
from planner.types import FloatArray


@dataclass(frozen=True, eq=False)
class WireStep:
    """One quasi-static step: wire poses at both clamps, the equilibrium, the joints."""

    index: int
    time: float  # s, when the arms pass this step
    left: Pose  # wire pose at the left clamp
    right: Pose  # wire pose at the right clamp
    shape: GNBResult
    q: FloatArray  # (6,) joint positions, rad, in config order: where the arms are
    command: FloatArray  # (6,) servo goals (rad) that hold the arms at q against the wire
    energy: float  # N·mm, ½∫EIκ²ds
    max_strain: float  # max |κ|·r
    stability_margin: float  # GNB's dimensionless criterion (> 0: stable)
    #: μL²/EI of the equilibrium as a Kirchhoff rod in space, with the out-of-plane and twist
    #: modes (> 0: stable; :mod:`planner.jobs.wire._spatial`); NaN when the check is planar only
    spatial_stability_margin: float = math.nan


@dataclass(frozen=True, eq=False)
class WirePlan:
    """The planned wire job: steps (shapes, where the arms are and when) and one trajectory
    for both arms — the servo commands to stream (see the module docstring, *Streaming*);
    ``info["servo_compensation"]``: ``compensated``, ``lead_s``, ``max_correction_rad``."""

    config: CellConfig
    steps: tuple[WireStep, ...]
    trajectory: JointTrajectory
    method: str
    attempts: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)


class StepFailure(InfeasibleError):
    """A step of a candidate gripper path is not admissible (index and reason)."""

    def __init__(self, index: int, steps: int, reason: str):
        super().__init__(f"step {index} of {steps}: {reason}")
        self.index = index
        self.reason = reason


@dataclass(frozen=True, eq=False)
class TargetFit:
    """The best equilibrium for a target curve.

    ``start``/``end``: the wire poses at the two clamps (mm, rad; the tangent points along
    the wire from start to end, as in the wire job's ``[job]``). ``length``: the wire length
    (given, or fitted when free). ``costates``: the dimensionless base costates
    (m0 L/EI, nx L²/EI, ny L²/EI in the start frame). ``shape``: the GNB equilibrium between
    the poses. ``max_deviation``: Hausdorff distance between target and shape (mm);
    ``rms_deviation``: RMS of the matched residuals (mm). ``info``: what the solver did.
    """

    target: Curve
    shape: GNBResult
    start: Pose
    end: Pose
    length: float
    length_free: bool
    costates: FloatArray
    max_deviation: float
    rms_deviation: float
    info: Mapping[str, Any] = field(default_factory=dict)


__all__ = ["StepFailure", "TargetFit", "WirePlan", "WireStep"]
