"""The spatial pose of a gripper: a position and a rotation (:class:`Pose3`).

Conventions (so that the plane is a special case of space): the rotation's columns are the
gripper frame's axes in world components; the wire leaves a gripper along the frame's
x-axis, and the wire's material frame is the gripper frame at both clamps (GJ is the
torsional stiffness about x, EI_y and EI_z the bending stiffnesses about y and z). The
planar ``Pose(x, y, θ)`` is the :class:`Pose3` at (x, y, 0) rotated by θ about z
(:meth:`Pose3.from_planar`): planar bending is bending about z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.errors import InputError, InputTypeError
from planner.pose import Pose
from planner.rod3d._rotation import matrix_of, quaternion_of
from planner.types import FloatArray

#: A rotation matrix may be off orthonormal (max |RᵀR − I|) by this much; it is then
#: replaced by the nearest rotation. A quaternion's length may be off 1 by as much.
ORTHONORMAL_TOL = 1e-6


def _frozen(a: FloatArray) -> FloatArray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def _nearest_rotation(name: str, value: Any) -> FloatArray:
    """``value`` as a rotation matrix: (3, 3), finite, orthonormal within ORTHONORMAL_TOL,
    determinant +1; returned exactly orthonormal (the nearest rotation, by SVD)."""
    R = validate.array(name, value, shape=(3, 3))
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    if off > ORTHONORMAL_TOL:
        raise InputError(
            f"{name} must be a rotation matrix (orthonormal columns), but RᵀR differs from the identity "
            f"by {off:.3g} (at most {ORTHONORMAL_TOL:g} allowed)"
        )
    if np.linalg.det(R) < 0.0:
        raise InputError(f"{name} is a reflection (determinant −1), not a rotation: flip one axis")
    u, _, vt = np.linalg.svd(R)
    return u @ vt


@dataclass(frozen=True, eq=False)
class Pose3:
    """A position (3,) and a rotation matrix (3, 3) whose columns are the gripper frame's
    x-, y- and z-axes in world components. Both are stored read-only; the rotation exactly
    orthonormal (a matrix within ORTHONORMAL_TOL of a rotation is projected onto it).

    Build from a quaternion with :meth:`from_quaternion`, from a rotation matrix with
    :meth:`from_matrix` (or the constructor), from a planar pose with :meth:`from_planar`.
    """

    position: FloatArray
    rotation: FloatArray

    def __post_init__(self) -> None:
        p = validate.array("Pose3.position", self.position, shape=(3,))
        R = _nearest_rotation("Pose3.rotation", self.rotation)
        object.__setattr__(self, "position", _frozen(p))
        object.__setattr__(self, "rotation", _frozen(R))

    @classmethod
    def from_quaternion(cls, position: ArrayLike, quaternion: ArrayLike) -> Pose3:
        """From a unit quaternion (w, x, y, z) (its length within ORTHONORMAL_TOL of 1; it is
        normalised)."""
        q = validate.array("quaternion", quaternion, shape=(4,))
        length = float(np.linalg.norm(q))
        if abs(length - 1.0) > ORTHONORMAL_TOL:
            raise InputError(
                f"quaternion must be a unit quaternion (w, x, y, z), got length {length:.9g} "
                f"(1 ± {ORTHONORMAL_TOL:g} allowed)"
            )
        return cls(np.asarray(position), matrix_of(q / length))

    @classmethod
    def from_matrix(cls, position: ArrayLike, rotation: ArrayLike) -> Pose3:
        """From a rotation matrix (columns: the frame's axes in world components)."""
        return cls(np.asarray(position), np.asarray(rotation))

    @classmethod
    def from_planar(cls, pose: Pose) -> Pose3:
        """The planar pose at z = 0, rotated by its heading about z."""
        if not isinstance(pose, Pose):
            raise InputTypeError(f"pose must be a Pose (planner.geometry.Pose), got {validate.show(pose)}")
        c, s = math.cos(pose.heading), math.sin(pose.heading)
        return cls(np.array([pose.x, pose.y, 0.0]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))

    @property
    def quaternion(self) -> FloatArray:
        """The rotation as a unit quaternion (w, x, y, z), w ≥ 0."""
        return quaternion_of(self.rotation)

    @property
    def tangent(self) -> FloatArray:
        """The frame's x-axis: the direction the wire leaves the gripper."""
        return self.rotation[:, 0].copy()

    def moved(self, rotation: ArrayLike, translation: ArrayLike = (0.0, 0.0, 0.0)) -> Pose3:
        """This pose after the rigid motion x ↦ Q x + t (Q a rotation matrix, t a vector)."""
        Q = _nearest_rotation("rotation", rotation)
        t = validate.array("translation", translation, shape=(3,))
        return Pose3(Q @ self.position + t, Q @ self.rotation)

    def __repr__(self) -> str:
        p = ", ".join(f"{v:g}" for v in self.position)
        q = ", ".join(f"{v:.6g}" for v in self.quaternion)
        return f"Pose3(position=({p}), quaternion=({q}))"


def require_pose3(name: str, value: Any) -> Pose3:
    """``value`` if it is a :class:`Pose3`, else :class:`~planner.errors.InputTypeError`."""
    if not isinstance(value, Pose3):
        raise InputTypeError(f"{name} must be a Pose3 (planner.rod3d.Pose3), got {validate.show(value)}")
    return value
