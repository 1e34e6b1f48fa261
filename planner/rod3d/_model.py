"""The rod's data and its nondimensional form: :class:`Rod` (length, stiffnesses, loads)
and the two poses it is held at become a :class:`planner.rod3d._newton.Problem`.

Scales: lengths by L, stiffnesses by EI_ref = EI_z (the planar bending stiffness, so a
planar wire's numbers are GNB's), moments by EI_z/L, forces by EI_z/L², loads per length by
EI_z/L³, curvatures by 1/L, energies by EI_z/L.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.errors import InputError
from planner.rod3d._newton import Problem
from planner.rod3d._pose3 import Pose3
from planner.rod3d._rotation import from_rotvec, multiply, rotvec
from planner.types import FloatArray

#: The largest ratio of two of the stiffnesses GJ, EI_y, EI_z. The second variation's
#: smallest eigenvalue is found to its error estimate up to about 1e6 (a strip 1000 times wider
#: than thick; the margin of a bent strip changes by 0.04 % from 1e4 to 1e6) and loses its
#: digits beyond (its error grows 15-fold from 1e6 to 1e7, and at 1e8 the verdict flips).
MAX_STIFFNESS_RATIO = 1e6


@dataclass(frozen=True)
class Rod:
    """A rod of ``length`` with stiffnesses (GJ, EI_y, EI_z) = ``stiffness`` (N·mm²), dead
    load ``gravity`` (3,, N/mm, world) and natural curvature ``u0`` (3,, 1/mm, body:
    twist, about y, about z)."""

    length: float
    stiffness: FloatArray
    gravity: FloatArray
    u0: FloatArray

    @property
    def EI_ref(self) -> float:
        return float(self.stiffness[2])

    @property
    def isotropic(self) -> bool:
        """EI_y = EI_z (a round wire: bending about any axis across it is alike)."""
        return bool(self.stiffness[1] == self.stiffness[2])

    def problem(self, start: Pose3, end: Pose3, segments: int, steps: int) -> Problem:
        """The nondimensional problem from ``start`` (whose position is the origin; its
        rotation is node 0's, set by the caller) to ``end``."""
        L = self.length
        return Problem(
            segments=segments,
            steps=steps,
            f=self.gravity * (L**3 / self.EI_ref),
            kinv=self.EI_ref / self.stiffness,
            u0=self.u0 * L,
            end=np.concatenate([(end.position - start.position) / L, end.quaternion]),
        )


def rod_of(
    length: Any, EI_y: Any, EI_z: Any, GJ: Any, gravity: ArrayLike | None, natural_curvature: ArrayLike | None
) -> Rod:
    """The rod of the public functions' arguments, each checked (:mod:`planner.validate`)."""

    def vector(name: str, value: ArrayLike | None) -> FloatArray:
        return np.zeros(3) if value is None else validate.array(name, value, shape=(3,))

    stiffness = np.array(
        [
            validate.number("GJ", GJ, positive=True, kind="stiffness"),
            validate.number("EI_y", EI_y, positive=True, kind="stiffness"),
            validate.number("EI_z", EI_z, positive=True, kind="stiffness"),
        ]
    )
    ratio = float(stiffness.max() / stiffness.min())
    if ratio > MAX_STIFFNESS_RATIO:
        raise InputError(
            f"the stiffnesses GJ, EI_y, EI_z = {stiffness[0]:.4g}, {stiffness[1]:.4g}, {stiffness[2]:.4g} "
            f"differ by a factor {ratio:.3g}, more than {MAX_STIFFNESS_RATIO:g} (the stability check "
            "loses its digits beyond)"
        )
    L = validate.number("length", length, positive=True, kind="length")
    return Rod(L, stiffness, vector("gravity", gravity), vector("natural_curvature", natural_curvature))


def slerp(q0: FloatArray, q1: FloatArray, t: float) -> FloatArray:
    """The rotation a fraction ``t`` of the way from ``q0`` to ``q1`` along the shorter
    geodesic: q0 rotated by t·log(q1 ⊗ q0*) (on the left, world axes)."""
    conj = q0 * np.array([1.0, -1.0, -1.0, -1.0])
    rel, phi, dq, out = np.empty(4), np.empty(3), np.empty(4), np.empty(4)
    multiply(np.ascontiguousarray(q1), conj, rel)
    rotvec(rel, phi)
    from_rotvec(phi * t, dq)
    multiply(dq, np.ascontiguousarray(q0), out)
    return out / math.sqrt(float(out @ out))


def rotation_between(R_from: FloatArray, R_to: FloatArray) -> FloatArray:
    """The rotation Q with Q R_from = R_to."""
    return R_to @ R_from.T
