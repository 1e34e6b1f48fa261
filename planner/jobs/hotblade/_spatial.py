"""The blade in space: its lateral-torsional stability.

GNB's check (:mod:`planner.gnb`) sees the blade only in the cutting plane. A thin strip bent
about its weak axis can also buckle out of the plane with a twist (lateral-torsional buckling);
here every checked blade is lifted into space (:func:`planner.rod3d.solve`) and its spatial
stability margin taken with the shared verdict rule (:mod:`planner.verdicts`).

*The strip in space* (:func:`stiffnesses`). Each end pose ``(x, y, θ)`` of the cutting plane
(world x-y) is :meth:`planner.rod3d.Pose3.from_planar`: tangent along the blade, material
y-axis the blade's in-plane normal (its thickness), material z-axis = world z, the blade's
width. So EI_z = E·w·t³/12 (weak, in-plane bending; GNB's EI), EI_y = E·t·w³/12 (stiff,
out of the plane) and GJ = G·w·t³/3·(1 − 0.630·t/w) (St Venant torsion of a thin rectangle,
:attr:`planner.config.HotBladeSpec.torsional_stiffness`).

*The load* (:func:`weight`). The arms stand on a table top: the cutting plane is horizontal
and gravity is world −z, along the blade's width. The weight q = ρ·w·t·g per length is a dead
load on the stiff axis; in space it is included exactly. It moves the blade out of the plane
(18 µm and a small twist for the shipped blade, whose in-plane shape it leaves as GNB's to
O(q²)) and changes the margin by O(q²) only: mirroring the cell in the cutting plane maps the
load q to −q and the strip (symmetric across its width) onto itself, so the margin is even in
q (for the shipped cell, by 2e-4 on a margin of 40 with an error estimate of 0.03).

*The cost.* ``rod3d.solve(guess=<GNBResult>)`` lifts a planar blade exactly but costs about
2 ms with the load (two Newton iterations from the lift, the stability search from scratch);
the blades of a plan are checked instead in feed order as one continuation
(:func:`in_space`): each from the previous blade in space (its nodes and Newton factor, and its
margin as the start of the stability search), about 0.8 ms each, the same equilibrium to the
same tolerance and the same margin. A warm solve that fails or lands off the blade's planar
shape by more than :data:`BRANCH_TOL`·L is redone from the GNB blade. If that fails too, the
weight has pushed the blade off its planar equilibrium: that equilibrium, lifted without the
weight (exact, at once), is checked, and if it is not verified stable in space it is the
blade refused as buckling sideways (the weight is the imperfection that starts the buckle; a
blade unstable in space has no nearby equilibrium to settle in); if it is, the blade is
refused because its weight moves it off its planar shape.

Units: mm, N, N·mm² (stiffnesses), N/mm (the load); margins are rod3d's μL²/EI_z.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner import rod3d
from planner.config import HotBladeSpec
from planner.errors import ConvergenceError, InfeasibleError
from planner.gnb import GNBResult
from planner.rod3d import Pose3, Rod3DResult
from planner.types import FloatArray

#: A blade in space farther than this (fraction of its length) from its planar shape, in the
#: cutting plane, is on another branch.
BRANCH_TOL = 1e-3


def stiffnesses(blade: HotBladeSpec) -> dict[str, float]:
    """``EI_y``, ``EI_z``, ``GJ`` (N·mm²) of the blade in :func:`planner.rod3d.solve`'s frame."""
    return {"EI_y": blade.stiff_bending_stiffness, "EI_z": blade.bending_stiffness, "GJ": blade.torsional_stiffness}


def weight(blade: HotBladeSpec) -> FloatArray:
    """The blade's weight per length (N/mm, world): −q along z, the width."""
    return np.array([0.0, 0.0, -blade.weight_per_length])


@dataclass(frozen=True, eq=False)
class SpatialCheck:
    """The blades of a plan in space, in feed order: ``names`` (as the plan's errors name them),
    ``feeds`` (mm), ``stations`` (the station a blade is, or −1), the spatial ``margins`` and
    their ``errors`` (rod3d's μL²/EI_z), the planar (GNB) margins ``planar``, and the blades
    ``blades``."""

    names: tuple[str, ...]
    feeds: FloatArray
    stations: np.ndarray
    margins: FloatArray
    errors: FloatArray
    planar: FloatArray
    blades: tuple[Rod3DResult, ...]

    @property
    def least(self) -> int:
        """The index of the blade of the least spatial margin."""
        return int(np.argmin(self.margins))

    @property
    def mode(self) -> str:
        """Which mode the least margin is: ``"lateral-torsional"`` when the spatial margin is
        below the planar one there by more than their error estimates, else ``"in-plane"``
        (the spatial margin is then GNB's)."""
        k = self.least
        return "lateral-torsional" if self.margins[k] + self.errors[k] < self.planar[k] else "in-plane"


def _off_branch(blade: Rod3DResult, planar: GNBResult) -> float:
    """The largest distance (mm), in the cutting plane, of the blade in space from its planar
    shape, at the blade's samples (the planar shape's own samples where they coincide: both
    equally spaced, one count a multiple of the other)."""
    n, m = len(planar.s) - 1, len(blade.s) - 1
    if n % m == 0:
        x, y = planar.x[:: n // m], planar.y[:: n // m]
    else:
        x, y, _, _ = planar.at(blade.s)
    return float(np.max(np.hypot(blade.x - x, blade.y - y)))


def _solve(spec: HotBladeSpec, w: GNBResult, guess: Rod3DResult | GNBResult, loaded: bool) -> Rod3DResult:
    """The blade between ``w``'s end poses in space (under its weight if ``loaded``), from ``guess``."""
    return rod3d.solve(
        Pose3.from_planar(w.start),
        Pose3.from_planar(w.end),
        spec.length,
        EI_y=spec.stiff_bending_stiffness,
        EI_z=spec.bending_stiffness,
        GJ=spec.torsional_stiffness,
        gravity=weight(spec) if loaded else None,
        guess=guess,
    )


def _lifted(spec: HotBladeSpec, w: GNBResult, near: Rod3DResult | None, name: str) -> Rod3DResult:
    """The blade ``w`` in space under its weight, warm from ``near`` (the blade before it in
    space) or lifted from ``w``. When no equilibrium under the weight is found near the planar
    shape, the blade without its weight (the planar equilibrium itself, lifted exactly) is
    returned if it is not verified stable in space: the weight, out of the plane, has only
    shown that it is not; otherwise the blade is refused."""
    limit = BRANCH_TOL * spec.length
    if near is not None:
        try:
            out = _solve(spec, w, near, True)
            if _off_branch(out, w) <= limit:
                return out
        except ConvergenceError:
            pass
    try:
        out = _solve(spec, w, w, True)
        off = _off_branch(out, w)
        if off <= limit:
            return out
        why = f"settles {off:.3g} mm (in the cutting plane) from its planar shape"
    except ConvergenceError as exc:
        why = f"has no equilibrium near its planar shape ({exc})"
    planar = _solve(spec, w, w, False)
    if not planar.stable:
        return planar
    raise InfeasibleError(f"{name}: under its weight the blade in space {why}")


def in_space(
    spec: HotBladeSpec,
    shapes: Sequence[GNBResult],
    names: Sequence[str],
    feeds: Sequence[float],
    stations: Sequence[int],
) -> SpatialCheck:
    """Every blade of ``shapes`` (GNB, in feed order) in space, as one continuation (see the
    module); ``names``, ``feeds`` (mm) and ``stations`` (index or −1) as in :class:`SpatialCheck`."""
    blades: list[Rod3DResult] = []
    near = None
    for w, name in zip(shapes, names):
        near = _lifted(spec, w, near, name)
        blades.append(near)
    return SpatialCheck(
        names=tuple(names),
        feeds=np.asarray(feeds, dtype=float),
        stations=np.asarray(stations, dtype=int),
        margins=np.array([b.stability_margin for b in blades]),
        errors=np.array([b.stability_error for b in blades]),
        planar=np.array([w.stability_margin for w in shapes]),
        blades=tuple(blades),
    )


def unstable(check: SpatialCheck) -> list[int]:
    """Indices of the blades not verified stable in space (unstable, or within their error of
    zero: :func:`planner.verdicts.verdict`)."""
    return [k for k, b in enumerate(check.blades) if not b.stable]


def refusal(check: SpatialCheck, bad: Sequence[int], where: str) -> InfeasibleError:
    """The one-line refusal of the blades ``bad`` (indices, :func:`unstable`), stable in the plane
    and not in space; ``where``: the plan's words for them (the stations named)."""
    k = min(bad, key=lambda i: check.margins[i])
    return InfeasibleError(
        f"the blade buckles sideways (lateral-torsional: out of the cutting plane with a twist) though it is stable "
        f"in the plane, at {where}: {check.blades[k].stability_verdict} in space at {check.names[k]}, margin "
        f"{check.margins[k]:.4g} ± {check.errors[k]:.2g} (in the plane {check.planar[k]:.4g})"
    )


__all__ = ["BRANCH_TOL", "SpatialCheck", "in_space", "refusal", "stiffnesses", "unstable", "weight"]
