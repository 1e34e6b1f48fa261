"""Number formatting for the MJCF text the sim modules write (SI values, full precision)."""

from __future__ import annotations

import math


def numbers(*values: float) -> str:
    """``values`` as an MJCF attribute: space-separated, 17 significant digits (exact doubles)."""
    return " ".join(f"{v:.17g}" for v in values)


def quat_z(angle: float) -> str:
    """The unit quaternion (w, x, y, z) of a turn by ``angle`` (rad) about z, as an MJCF attribute."""
    return numbers(math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))
