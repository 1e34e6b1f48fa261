"""Hot-blade cells and designs built for the tests, without the job under test.

:func:`cell_text` is the shipped ``configs/hotblade_cell.toml`` with its block, design and job
keys replaced. :func:`cuttable_design` sweeps GNB blades between end poses that vary smoothly
along the feed (:func:`cuttable_poses`) and offsets each by half the kerf toward the part: a
surface the blade cuts exactly, written as a mesh whose rows are sections at every
``row_step`` mm of feed. :func:`elliptical_design` is a sheet of elliptical arcs no elastica
follows. :func:`point_mesh_distance` measures point-to-mesh distances by brute force over every
triangle (the plane when the projection falls inside, else the nearest edge): an independent
check of the job's own search.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh

from planner import gnb
from planner.config import builtin_config_dir
from planner.geometry import Pose

SHIPPED = builtin_config_dir() / "hotblade_cell.toml"
#: The shipped blade and footprint.
LENGTH, EI, KERF = 360.0, 200000.0 * 13.0 * 0.5**3 / 12.0, 0.5
FOOTPRINT = (0.0, 0.0, 200.0, 80.0)


def cell_text(
    design: str | Path | None = None,
    *,
    depth: float = 10.0,
    feed_step: float = 1.0,
    tolerance: float = 0.5,
    approach: float = 2.0,
    extra_job: str = "",
) -> str:
    """The shipped cell with a block ``depth`` mm deep, the design mesh ``design`` (absolute
    path; None: no ``design`` key, for [[job.station]] tables in ``extra_job``) and the job's
    keys replaced."""
    text = SHIPPED.read_text()
    text = text.replace("size = [200.0, 80.0, 200.0]", f"size = [200.0, 80.0, {depth!r}]")
    job = text.index("[job]")
    lines = [
        "[job]",
        *([f'design = "{Path(design).as_posix()}"'] if design is not None else []),
        f"feed_step = {feed_step!r}",
        f"tolerance = {tolerance!r}",
        "clearance = 10.0",
        "feed_speed = 8.0",
        f"approach = {approach!r}",
        "rate_hz = 100.0",
        "max_gripper_speed = 25.0",
        extra_job,
    ]
    return text[:job] + "\n".join(lines) + "\n"


def cuttable_poses(f: float) -> tuple[Pose, Pose]:
    """Blade end poses (world = block frame here, mm, rad) that vary smoothly along the feed f (mm)."""
    return (
        Pose(-72.0, -5.0 + 3.0 * math.sin(f / 20.0), 0.30 + 0.05 * math.sin(f / 15.0)),
        Pose(277.0, 35.0 + 0.5 * f, 0.25 + 0.04 * math.cos(f / 18.0)),
    )


def _inside(x: np.ndarray, y: np.ndarray, margin: float) -> np.ndarray:
    x0, y0, x1, y1 = FOOTPRINT
    return (x > x0 - margin) & (x < x1 + margin) & (y > y0 - margin) & (y < y1 + margin)


def cuttable_rows(feeds: np.ndarray, points: int = 1001, overhang: float = 2.0) -> np.ndarray:
    """(K, points, 2): at each feed, the part's face cut by the GNB blade between
    :func:`cuttable_poses` (the blade offset by half the kerf to its right, the part side of
    the shipped cell), from ``overhang`` mm before the footprint to as far after it, at points
    equally spaced in the blade's arc length."""
    rows = []
    guess = None
    for f in feeds:
        a, b = cuttable_poses(float(f))
        w = gnb.solve(a, b, LENGTH, EI=EI, guess=guess)
        guess = w
        rows.append(part_face(w, points, overhang))
    return np.array(rows)


def part_face(w: gnb.GNBResult, points: int = 1001, overhang: float = 2.0) -> np.ndarray:
    """(points, 2): the part's face cut by the blade ``w`` (world = block frame, the shipped
    footprint): the blade from ``overhang`` mm before the footprint to as far after it, offset by
    half the kerf to its right (the part side of the shipped cell), equally spaced in arc length."""
    s = np.linspace(0.0, w.length, 40001)
    x, y, _, _ = w.at(s)
    keep = np.flatnonzero(_inside(x, y, overhang))
    x, y, h, _ = w.at(np.linspace(s[keep[0]], s[keep[-1]], points))
    return np.column_stack([x + KERF / 2.0 * np.sin(h), y - KERF / 2.0 * np.cos(h)])


def grid_mesh(feeds: np.ndarray, rows: np.ndarray) -> trimesh.Trimesh:
    """The mesh through ``rows`` (K, M, 2) at ``feeds`` (K,): vertex (k, j) at (rows[k, j], feeds[k]),
    each grid cell split into two triangles."""
    k, m = rows.shape[:2]
    vertices = np.column_stack([rows.reshape(-1, 2), np.repeat(feeds, m)])
    i, r = np.meshgrid(np.arange(m - 1), np.arange(k - 1))
    a = (r * m + i).ravel()
    faces = np.concatenate([np.column_stack([a, a + 1, a + m + 1]), np.column_stack([a, a + m + 1, a + m])])
    return trimesh.Trimesh(vertices, faces, process=False)


def cuttable_design(path: Path, depth: float, row_step: float = 0.25) -> Path:
    """Write the cuttable design of a block ``depth`` mm deep (rows every ``row_step`` mm) as an STL."""
    feeds = np.linspace(0.0, depth, round(depth / row_step) + 1)
    grid_mesh(feeds, cuttable_rows(feeds)).export(path)
    return path


def elliptical_design(path: Path, depth: float, row_step: float = 1.0, points: int = 801) -> Path:
    """Write a sheet of elliptical arcs (block frame, mm) as an STL: at depth z the upper arc of
    the ellipse centred at (100, −10) with semi-axes 150 and 50 + 0.5 z, from x = −5 to 205."""
    feeds = np.linspace(0.0, depth, round(depth / row_step) + 1)
    x = np.linspace(-5.0, 205.0, points)
    rows = np.array(
        [np.column_stack([x, -10.0 + (50.0 + 0.5 * z) * np.sqrt(1.0 - ((x - 100.0) / 150.0) ** 2)]) for z in feeds]
    )
    grid_mesh(feeds, rows).export(path)
    return path


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(np.einsum("...i,...i", p - a, ab) / np.maximum(np.einsum("...i,...i", ab, ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def point_mesh_distance(mesh: trimesh.Trimesh, points: np.ndarray, chunk: int = 64) -> np.ndarray:
    """Distance from each point (N, 3) to the nearest triangle of ``mesh``, by brute force over
    every triangle: the distance to the triangle's plane where the point projects inside it
    (barycentric coordinates all ≥ 0), else to the nearest of its three edges."""
    tri = np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    area2 = np.einsum("ij,ij->i", n, n)
    out = np.empty(len(points))
    for start in range(0, len(points), chunk):
        p = np.asarray(points[start : start + chunk], dtype=float)[:, None, :]
        d = p - a
        plane = np.einsum("pti,ti->pt", d, n) / np.sqrt(area2)
        q = p - (plane / np.sqrt(area2))[..., None] * n
        u = np.einsum("pti,ti->pt", np.cross(b - q, c - q), n) / area2
        v = np.einsum("pti,ti->pt", np.cross(c - q, a - q), n) / area2
        inside = (u >= 0.0) & (v >= 0.0) & (1.0 - u - v >= 0.0)
        edges = np.minimum(
            np.minimum(_segment_distance(p, a, b), _segment_distance(p, b, c)), _segment_distance(p, c, a)
        )
        out[start : start + chunk] = np.min(np.where(inside, np.abs(plane), edges), axis=1)
    return out
