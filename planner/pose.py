"""The planar pose: position and heading, and the one angle rule every module uses.

Angles are radians, counter-clockwise from +x. :func:`wrap_angle` maps to (-π, π]; a heading
exactly at ±π is +π (the half-open interval decides, not rounding).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner import validate
from planner.errors import InputTypeError
from planner.types import FloatArray


def wrap_angle(angle: ArrayLike) -> Any:
    """Wrap angles to (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    wrapped = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return float(wrapped) if wrapped.ndim == 0 else wrapped


@dataclass(frozen=True)
class Pose:
    """A planar pose: position (x, y) and heading (radians, counter-clockwise from +x)."""

    x: float
    y: float
    heading: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "heading"):
            object.__setattr__(self, name, validate.number(f"Pose.{name}", getattr(self, name)))

    @classmethod
    def from_degrees(cls, x: float, y: float, heading_deg: float) -> Pose:
        """Build a pose from a heading given in degrees (counter-clockwise from +x)."""
        return cls(x, y, math.radians(heading_deg))

    @property
    def xy(self) -> FloatArray:
        """Position as a length-2 array."""
        return np.array([self.x, self.y])

    @property
    def tangent(self) -> FloatArray:
        """Unit vector along the heading."""
        return np.array([math.cos(self.heading), math.sin(self.heading)])

    def distance_to(self, other: Pose) -> float:
        """Euclidean distance between the two positions."""
        return math.hypot(other.x - self.x, other.y - self.y)


def poses_to_array(poses: Sequence[Pose]) -> FloatArray:
    """Stack poses into an (N, 3) array of (x, y, heading)."""
    return np.array([[p.x, p.y, p.heading] for p in poses], dtype=float).reshape(-1, 3)


def require_pose(name: str, value: Any) -> Pose:
    """``value`` if it is a :class:`Pose` (whose fields are checked when it is made), else
    :class:`~planner.errors.InputTypeError`."""
    if not isinstance(value, Pose):
        raise InputTypeError(f"{name} must be a Pose (planner.geometry.Pose), got {validate.show(value)}")
    return value


__all__ = ["Pose", "poses_to_array", "require_pose", "wrap_angle"]
