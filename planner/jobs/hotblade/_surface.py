"""The cut surface of the hot-blade job: sections lofted into a mesh, its STL, its deviation from the design.

Frame and units: the block frame (mm), x-y the block's footprint, z = the feed position f at which a
section is cut (HB conventions: at feed f the cutting plane meets the block at z_block = f).

* :func:`cut_surface` lofts the blade-cut curves of increasing feeds f_0 < f_1 < ... into an open
  triangle mesh: each section is resampled to the same count M by normalised arc length
  (:func:`resample_sections`, linear along the given polyline, so the samples lie on it) and
  consecutive sections are joined by strips of triangles (:func:`strip_mesh`). Its accuracy
  against the smooth surface the sections come from is that of piecewise-linear interpolation:
  at any point of a triangle, the distance to the surface is at most ½·H·Σ λ_i |p_i − p|² ≤ ½·H·h²,
  with λ the barycentric coordinates, p_i the vertices in the parameters (f, arc length),
  h the triangle's longest edge in those parameters and H the largest second derivative of the
  surface's position along a unit direction of them (the Taylor remainder at each vertex).
* :func:`deviation` measures the distance from the cut surface to the design mesh at its vertices
  and edge midpoints: the maximum over all of them, where it is, and the RMS
  over the surface's area by the edge-midpoint rule (exact for a squared distance that is quadratic
  on each face; ``δ`` everywhere gives RMS = δ). Only every other vertex queries the k-d tree; the
  other points start from the candidate triangles of an anchor near them (no query of their own
  where that provably suffices).
* :func:`write_stl` and :func:`plot_deviation` write the mesh and the figure of the deviation.

The point-to-mesh distance (:func:`surface_distance`) is exact: the nearest point of the nearest
triangle (Ericson's point-triangle step, as ``trimesh.triangles.closest_point``, compiled:
:mod:`planner.jobs.hotblade._closest`), with the candidate triangles taken from a k-d tree of their
centroids (scipy) and a bound proving no other is closer, instead of the R-tree trimesh would need
(the ``rtree`` package). About 8 point-triangle pairs a point (tens of ns each) while the distances
are below the triangles' size; the cost grows with (distance / triangle size)² beyond.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree
from trimesh.exchange.stl import export_stl

from planner import validate
from planner.errors import InputError, InputTypeError, OutputError
from planner.geometry import MAX_SAMPLES, Curve
from planner.jobs.hotblade._closest import bounding_balls, lower_distances
from planner.outputs import check_output_file, writing
from planner.plots import check_figure_path, save_figure
from planner.types import FloatArray, IndexArray

#: Nearest centroids searched per point, round by round, until no other triangle can be closer.
_ROUNDS = (8, 32, 128)


def _polyline(name: str, section: Curve | ArrayLike) -> FloatArray:
    """A section as an (N, 2) polyline of finite points with a positive length; repeats dropped."""
    pts = section.points if isinstance(section, Curve) else validate.array(name, section)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise InputError(f"{name} must be (N, 2) points with N >= 2, got shape {pts.shape}")
    if not np.isfinite(pts).all():
        raise InputError(f"{name} must have finite points")
    step = np.hypot(*np.diff(pts, axis=0).T)
    keep = np.concatenate([[True], step > 0.0])
    if keep.sum() < 2:
        raise InputError(f"{name} has zero length: all its points coincide")
    return pts[keep]


def resample_polyline(points: FloatArray, count: int) -> FloatArray:
    """``count`` points at equal steps of arc length along the polyline (N, 2), both ends kept:
    linear interpolation, so every point lies on the polyline."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    u = np.linspace(0.0, s[-1], count)
    return np.column_stack([np.interp(u, s, points[:, 0]), np.interp(u, s, points[:, 1])])


def resample_sections(sections: Sequence[Curve | ArrayLike], samples: int | None = None) -> FloatArray:
    """The sections (each a :class:`Curve` or an (N, 2) polyline, mm) resampled to ``samples``
    points each by normalised arc length (default: the largest sample count given): shape (K, M, 2)."""
    items = [_polyline(f"sections[{i}]", c) for i, c in enumerate(sections)]
    if len(items) < 2:
        raise InputError(f"a surface needs at least 2 sections, got {len(items)}")
    count = max(len(p) for p in items) if samples is None else samples
    count = validate.integer("samples", count, low=2, high=MAX_SAMPLES)
    return np.stack([resample_polyline(p, count) for p in items])


def strip_mesh(feeds: ArrayLike, rows: FloatArray) -> trimesh.Trimesh:
    """The open mesh through ``rows`` (K, M, 2) of x-y points at the increasing ``feeds`` (K,), mm.

    Vertex k·M + j is (rows[k, j], feeds[k]); the quad (k, j), (k, j+1), (k+1, j+1), (k+1, j) is
    split along its (k, j)–(k+1, j+1) diagonal. Faces are wound (k, j) → (k, j+1) → (k+1, j+1), so
    their normals point to the right of the sections' direction (toward −y for sections walked
    toward +x). Vertices are kept as given (no merging).
    """
    f = validate.array("feeds", feeds, ndim=1)
    k, m = rows.shape[0], rows.shape[1]
    if len(f) != k:
        raise InputError(f"feeds has {len(f)} values for {k} sections")
    if (np.diff(f) <= 0.0).any():
        raise InputError(f"feeds must be strictly increasing, got {np.array2string(f, threshold=8)}")
    vertices = np.column_stack([rows.reshape(-1, 2), np.repeat(f, m)])
    a = (np.arange(k - 1)[:, None] * m + np.arange(m - 1)[None, :]).ravel()
    b, c, d = a + 1, a + m + 1, a + m
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def cut_surface(
    feeds: ArrayLike, sections: Sequence[Curve | ArrayLike], *, samples: int | None = None
) -> trimesh.Trimesh:
    """The cut surface through the blade-cut ``sections`` (block x-y, mm) at increasing ``feeds`` (mm):
    :func:`resample_sections` then :func:`strip_mesh`; an open triangle mesh in the block frame."""
    return strip_mesh(feeds, resample_sections(sections, samples))


def check_mesh(name: str, mesh: object) -> trimesh.Trimesh:
    """``mesh`` if it is a :class:`trimesh.Trimesh` with triangles and finite vertices (else InputError)."""
    if not isinstance(mesh, trimesh.Trimesh):
        raise InputTypeError(f"{name} must be a trimesh.Trimesh, got {type(mesh).__name__}")
    if len(mesh.faces) == 0:
        raise InputError(f"{name} has no triangles")
    if not np.isfinite(mesh.vertices).all():
        raise InputError(f"{name} has vertices that are not finite")
    return mesh


def write_stl(mesh: trimesh.Trimesh, path: str | os.PathLike[str]) -> Path:
    """Write ``mesh`` as a binary STL file at ``path`` (a ``.stl`` name; float32 coordinates, mm).

    The path is checked before the mesh is encoded (:func:`planner.outputs.check_output_file`) and
    the file is written whole: into a scratch file beside it, renamed onto ``path`` at the end, so a
    failure leaves neither a partial file nor the scratch. :class:`~planner.errors.OutputError` when
    it cannot be written. Returns the path.
    """
    mesh = check_mesh("mesh", mesh)
    target = check_output_file(path)
    if target.suffix.lower() != ".stl":
        raise OutputError(f"cannot write {str(target)!r}: write_stl writes .stl files")
    data = export_stl(mesh)
    scratch = target.with_name(f".{target.name}.partial-{os.getpid()}")
    with writing(target):
        try:
            scratch.write_bytes(data)
            os.replace(scratch, target)
        finally:
            scratch.unlink(missing_ok=True)
    return target


def surface_distance(design: trimesh.Trimesh, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Distance (mm) from each point (P, 3) to the triangle mesh ``design``, and the nearest point (P, 3).

    Exact: the triangles of the k nearest centroids are searched (k = 8, then 32 and 128 for the
    points still open, then every triangle whose centroid is within reach). A triangle not searched
    has its centroid at least D (the k-th centroid's distance) away, so it is at least D − r away
    (r the largest centroid-to-vertex distance of the mesh): a point whose best distance is at most
    that is done.
    """
    search = _Search(check_mesh("design", design))
    p = validate.array("points", points, shape=(None, 3))
    best, near = np.full(len(p), np.inf), np.zeros((len(p), 3))
    search.run(p, np.arange(len(p)), best, near)
    return best, near


class _Search:
    """The nearest-triangle search of :func:`surface_distance` over one mesh: its triangles (F, 3, 3),
    their bounding balls (centroid and radius, :func:`~planner.jobs.hotblade._closest.bounding_balls`),
    the k-d tree of the centroids and the largest radius ``reach``."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.tri = np.ascontiguousarray(mesh.triangles, dtype=np.float64)
        self.balls = bounding_balls(self.tri)
        self.reach = float(self.balls[:, 3].max())
        self.tree = cKDTree(self.balls[:, :3])

    def run(self, p: FloatArray, todo: IndexArray, best: FloatArray, near: FloatArray) -> tuple[IndexArray, FloatArray]:
        """Lower ``best`` and ``near`` at the points ``p[todo]`` to their exact distance and nearest point
        (see :func:`surface_distance`). Returns the first round's candidates (len(todo), k) and the k-th
        centroid's distance (len(todo),): every triangle not among those candidates has its centroid
        at least that far from the point."""
        if not len(todo):
            return np.zeros((0, 0), dtype=np.intp), np.zeros(0)
        first: tuple[IndexArray, FloatArray] | None = None
        for k in _ROUNDS:
            k = min(k, len(self.tri))
            far, idx = self.tree.query(p[todo], k=k)
            idx = np.asarray(idx, dtype=np.intp).reshape(len(todo), k)
            far = np.asarray(far, dtype=np.float64).reshape(len(todo), k)[:, -1]
            if first is None:
                first = (idx, far)
            lower_distances(self.tri, self.balls, p, todo, np.arange(len(todo))[:, None], idx, best, near)
            if k == len(self.tri):
                return first
            todo = todo[far - self.reach < best[todo]]
            if not todo.size:
                return first
        # the last few: every triangle that may be closer
        balls = self.tree.query_ball_point(p[todo], best[todo] + self.reach)
        faces = np.full((len(todo), max(len(b) for b in balls)), -1, dtype=np.intp)
        for row, ball in zip(faces, balls):
            row[: len(ball)] = ball
        lower_distances(self.tri, self.balls, p, todo, np.arange(len(todo))[:, None], faces, best, near)
        assert first is not None
        return first


def _vertices_and_midpoints(search: _Search, points: FloatArray, edges: IndexArray) -> FloatArray:
    """Distances from ``points`` to the mesh: the vertices (the first N rows), then the midpoints of
    the ``edges`` (E, 2) between them (the last E rows). Only every other vertex (an anchor a: 0, 2,
    4, …) is searched; every point p first takes the candidates of an anchor near it (a vertex: the
    anchor just before it; a midpoint: its edge's first vertex's): a triangle not among them has its
    centroid at least D_a (a's k-th centroid distance) from a, so at least D_a − |p − a| from p, and is
    at least D_a − |p − a| − r away (r the search's reach), proving p done where its best distance is
    at most that; the others are searched. (Consecutive vertices of a cut are neighbours along its
    sections: the bound holds for nearly all.)"""
    nv = len(points) - len(edges)
    best, near = np.full(len(points), np.inf), np.zeros((len(points), 3))
    idx, far = search.run(points, np.arange(0, nv, 2), best, near)
    anchor = np.concatenate([np.arange(nv) // 2, edges[:, 0] // 2])  # a row of idx per point
    lower_distances(search.tri, search.balls, points, np.arange(len(points)), anchor[:, None], idx, best, near)
    gap = np.sqrt(np.sum((points - points[2 * anchor]) ** 2, axis=1))
    search.run(points, np.flatnonzero(far[anchor] - gap - search.reach < best), best, near)
    return best


def _unique_edges(faces: IndexArray) -> tuple[IndexArray, IndexArray]:
    """The edges of the triangles ``faces`` (F, 3), each once, as vertex pairs (E, 2) (smaller index
    first, in increasing order), and the three edges of each face (F, 3): its vertices 0–1, 1–2, 2–0
    (as trimesh's ``edges_unique`` and ``faces_unique_edges``, by one sort of the pairs' keys)."""
    a, b = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * (int(faces.max()) + 1) + hi
    order = np.argsort(key, kind="stable")
    ordered = key[order]
    first = np.concatenate([[True], ordered[1:] != ordered[:-1]])
    face_edges = np.empty(len(key), dtype=np.intp)
    face_edges[order] = np.cumsum(first) - 1
    return np.column_stack([lo[order][first], hi[order][first]]), face_edges.reshape(-1, 3)


def _areas(vertices: FloatArray, faces: IndexArray) -> FloatArray:
    """The area of each triangle (F,): half the norm of the cross product of two edges."""
    a = vertices[faces[:, 0]]
    ab, ac = vertices[faces[:, 1]] - a, vertices[faces[:, 2]] - a
    x = ab[:, 1] * ac[:, 2] - ab[:, 2] * ac[:, 1]
    y = ab[:, 2] * ac[:, 0] - ab[:, 0] * ac[:, 2]
    z = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
    return 0.5 * np.sqrt(x * x + y * y + z * z)


@dataclass(frozen=True)
class Deviation:
    """The distance from a cut surface to the design (mm).

    ``max_mm`` over the cut's vertices and edge midpoints, at ``where`` (x, y, z of
    the block frame, mm); ``rms_mm`` over the cut's area (edge-midpoint rule); ``vertex_mm`` the
    distance at each vertex of the cut (for the figure).
    """

    max_mm: float
    rms_mm: float
    where: tuple[float, float, float]
    vertex_mm: FloatArray


def deviation(cut: trimesh.Trimesh, design: trimesh.Trimesh) -> Deviation:
    """The deviation of the ``cut`` surface from the ``design`` mesh (see :class:`Deviation`)."""
    cut = check_mesh("cut", cut)
    vertices = np.asarray(cut.vertices, dtype=np.float64)
    faces = np.asarray(cut.faces, dtype=np.intp)
    edges, face_edges = _unique_edges(faces)
    points = np.concatenate([vertices, 0.5 * (vertices[edges[:, 0]] + vertices[edges[:, 1]])])
    d = _vertices_and_midpoints(_Search(check_mesh("design", design)), points, edges)
    nv = len(vertices)
    at_edges = d[nv:][face_edges]  # (F, 3)
    area = _areas(vertices, faces)
    if not area.sum() > 0.0:
        raise InputError("cut has zero area: every triangle is degenerate")
    worst = int(np.argmax(d))
    return Deviation(
        max_mm=float(d[worst]),
        rms_mm=float(np.sqrt(area @ np.mean(at_edges**2, axis=1) / area.sum())),
        where=(float(points[worst, 0]), float(points[worst, 1]), float(points[worst, 2])),
        vertex_mm=d[:nv],
    )


def plot_deviation(
    cut: trimesh.Trimesh, distances: ArrayLike, path: str | os.PathLike[str], *, title: str | None = None
) -> Path:
    """Figure of the ``cut`` surface in the block frame (3-D axes, mm; an axis spanning less than a quarter
    of the longest is drawn a quarter as long) coloured by ``distances`` (mm, from 0,
    one per vertex, e.g. :attr:`Deviation.vertex_mm`; a face takes the mean of its vertices'), with a
    colour bar. Written to ``path`` (checked first); returns the file's real name."""
    cut = check_mesh("cut", cut)
    d = validate.array("distances", distances, shape=(len(cut.vertices),))
    target = check_figure_path(path)
    faces = np.asarray(cut.faces, dtype=np.intp)
    tri = np.asarray(cut.vertices, dtype=np.float64)[faces]
    norm = Normalize(vmin=0.0, vmax=max(float(d.max()), 1e-12))
    cmap = colormaps["viridis"]
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    colours = cmap(norm(d[faces].mean(axis=1)))
    ax.add_collection3d(Poly3DCollection(tri, facecolors=colours, edgecolors=colours, linewidths=0.3))  # no seams
    low, high = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    ax.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), zlim=(low[2], high[2]))
    ax.set_box_aspect(tuple(np.maximum(high - low, 0.25 * float((high - low).max()))))  # thin axes stretched
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z = feed [mm]")
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.7, label="deviation from the design [mm]")
    ax.set_title(title or f"cut surface: max deviation {float(d.max()):.3g} mm at the vertices")
    return save_figure(fig, target)


__all__ = [
    "Deviation",
    "check_mesh",
    "cut_surface",
    "deviation",
    "plot_deviation",
    "resample_polyline",
    "resample_sections",
    "strip_mesh",
    "surface_distance",
    "write_stl",
]
