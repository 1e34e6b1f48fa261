"""Write the shipped hot-blade example design, ``planner/configs/hotblade_design.stl``.

The design surface of ``configs/hotblade_cell.toml``: a sheet across the 200 × 80 × 200 mm
block whose section at depth z (block frame, mm; u = x/200, v = z/200) is

    y(x, z) = 28 + (24 − 10 v) sin(π u) + 8 v (2u − 1) + 2 sin(π v) sin(2π u):

an arch 24 mm high at the near face that flattens to 14 mm and tilts by 16 mm at the far face,
with an S-shaped part (the last term) in the middle of the block that no elastica follows
exactly, so the blade must change shape all along the feed and the cut deviates from the
design by a few tenths of a millimetre where the S is strongest. The sheet overhangs the
footprint by 10 mm in x so every section crosses it; it is triangulated on a 4 mm grid (chord
error below 0.02 mm). Run ``python examples/hotblade_design.py`` to write it again.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh

OUT = Path(__file__).resolve().parent.parent / "planner" / "configs" / "hotblade_design.stl"


def design_height(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The design's y (mm) at block-frame x and z (mm), the formula of the module docstring."""
    u, v = np.asarray(x) / 200.0, np.asarray(z) / 200.0
    return (
        28.0
        + (24.0 - 10.0 * v) * np.sin(np.pi * u)
        + 8.0 * v * (2 * u - 1)
        + 2.0 * np.sin(np.pi * v) * np.sin(2 * np.pi * u)
    )


def design_mesh(step: float = 4.0) -> trimesh.Trimesh:
    """The design sheet triangulated on a grid of ``step`` mm in x and z (block frame, mm)."""
    x = np.linspace(-10.0, 210.0, math.ceil(220.0 / step) + 1)
    z = np.linspace(0.0, 200.0, math.ceil(200.0 / step) + 1)
    X, Z = np.meshgrid(x, z)
    vertices = np.column_stack([X.ravel(), design_height(X.ravel(), Z.ravel()), Z.ravel()])
    nx = len(x)
    i, k = np.meshgrid(np.arange(nx - 1), np.arange(len(z) - 1))
    a = (k * nx + i).ravel()
    faces = np.concatenate([np.column_stack([a, a + 1, a + nx + 1]), np.column_stack([a, a + nx + 1, a + nx])])
    return trimesh.Trimesh(vertices, faces, process=False)


if __name__ == "__main__":
    design_mesh().export(OUT)
    print(f"wrote {OUT}")
