"""The wire job's check in space: a step's planar equilibrium is stable as a Kirchhoff rod.

A round wire held in a plane by two grippers can be stable against in-plane perturbations and
still flip out of the plane (with a twist). With a shear modulus in ``[wire]``
(:attr:`planner.config.WireSpec.shear_modulus`) every step's GNB equilibrium is lifted into
space (:func:`planner.rod3d.solve` warm-started from it: the planar equilibrium is an
equilibrium in space, so the lift takes no Newton step) and its stability margin there —
the second variation with the out-of-plane and twist modes, μL²/EI (> 0 stable) — must pass
the shared verdict rule (:mod:`planner.verdicts`). The planar spectrum is part of the spatial
one; a spatial margin within the two error estimates of GNB's is the in-plane mode, which GNB
has verified, so only a lower, out-of-plane mode refuses a step. Stiffnesses of a solid round section:
EI_y = EI_z = E·πr⁴/4, GJ = G·πr⁴/2 (N·mm²). Without a shear modulus the check is planar only.
"""

from __future__ import annotations

import math

import numpy as np

from planner import rod3d
from planner.config import WireSpec
from planner.errors import ConvergenceError, InfeasibleError
from planner.gnb import GNBResult
from planner.jobs.wire._types import StepFailure
from planner.rod3d import Pose3

#: Largest distance (fraction of the length) of the lifted equilibrium from the plane: the
#: planar equilibrium is one in space, so its lift stays in the plane to rounding.
PLANE_TOL = 1e-9


def stability_check(wire: WireSpec) -> str:
    """Which stability check the wire job makes, in words (the summary's ``stability_check``)."""
    GJ = wire.torsional_stiffness
    if GJ is None:
        return "planar only (no shear_modulus or poissons_ratio in [wire])"
    return (
        f"planar and spatial (Kirchhoff rod, EI = {wire.bending_stiffness:.4g} N·mm² about both axes, "
        f"GJ = {GJ:.4g} N·mm²)"
    )


def spatial_margin(wire: WireSpec, w: GNBResult, index: int, steps: int) -> float:
    """The spatial stability margin μL²/EI of the planar equilibrium ``w`` of step ``index``
    (of ``steps``), NaN when ``wire`` has no shear modulus (planar only). Raises
    :class:`StepFailure` when the lifted equilibrium is not verified stable (naming the margin,
    its error and the planar margin) or cannot be lifted."""
    GJ = wire.torsional_stiffness
    if GJ is None:
        return math.nan
    EI = wire.bending_stiffness
    try:
        r = rod3d.solve(
            Pose3.from_planar(w.start),
            Pose3.from_planar(w.end),
            wire.length,
            EI_y=EI,
            EI_z=EI,
            GJ=GJ,
            guess=w,
            radius=wire.radius,
            yield_strain=wire.yield_strain,
        )
    except (ConvergenceError, InfeasibleError) as exc:
        raise StepFailure(index, steps, f"the planar equilibrium could not be lifted into space: {exc}") from exc
    lift = float(np.max(np.abs(r.z)))
    if lift > PLANE_TOL * wire.length:
        raise StepFailure(
            index,
            steps,
            f"the planar equilibrium lifted into space leaves its plane by {lift:.3g} mm (not an equilibrium)",
        )
    # the planar spectrum is part of the spatial one: a margin within the errors of GNB's is
    # the in-plane mode, already verified stable by GNB (whose estimate is the finer one)
    in_plane = abs(r.stability_margin - w.stability_margin) <= r.stability_error + w.stability_error
    if not (r.stable or in_plane):
        why = (
            "it would flip out of its plane"
            if r.stability_verdict == "unstable"
            else "within its error estimate of zero: it may flip out of its plane"
        )
        raise StepFailure(
            index,
            steps,
            f"the wire equilibrium is stable in the plane (margin {w.stability_margin:.3g}) but {r.stability_verdict} "
            f"in space (spatial stability margin {r.stability_margin:.3g} ± {r.stability_error:.2g}: {why})",
        )
    return float(r.stability_margin)
