"""The nearest point of a triangle to a point, compiled (numba): the point-to-mesh step of the cut's deviation.

:func:`closest_on_triangle` is Ericson's ``ClosestPtPointTriangle`` ("Real-Time Collision
Detection", 2005, § 5.1.5): the point's Voronoi region of the triangle (a vertex, an edge or the
face) found from six dot products, then the vertex, the projection on that edge or the projection
on the face (by barycentric coordinates). The same method as ``trimesh.triangles.closest_point``
(vectorised over pairs in numpy there, about 1 µs a pair; a few tens of ns here). A degenerate
triangle (its edge vectors exactly parallel: a segment or a point) is the union of its edges, and
its nearest point the nearest of theirs (trimesh handles only two coincident vertices). In a sliver
(the sine of the angle at its first vertex below 1e-4, :data:`SLIVER`) the face's barycentric
coordinates lose their precision to rounding: the nearer of that projection (kept inside the
triangle) and the edges' nearest point is taken, both points of the triangle.

:func:`lower_distances` runs it over candidate triangles per point and keeps the nearest (skipping
the triangles whose bounding ball is no nearer than the best so far); the search that chooses the
candidates, and proves no other triangle is nearer, is
:func:`planner.jobs.hotblade._surface.surface_distance`'s.

Units: those of the inputs (mm in the job); arrays of float64.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.types import FloatArray, IndexArray

#: A triangle whose squared sine of the angle at its first vertex is below this is a sliver: the
#: projection on its face (relative error about 1e-16 / SLIVER) is then checked against its edges'.
SLIVER = 1e-8


@numba.njit(cache=True)
def _on_segment(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float, px: float, py: float, pz: float
) -> tuple[float, float, float]:
    """The nearest point of the segment a–b (possibly a point) to p."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    uu = ux * ux + uy * uy + uz * uz
    if not uu > 0.0:
        return ax, ay, az
    t = min(1.0, max(0.0, ((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / uu))
    return ax + t * ux, ay + t * uy, az + t * uz


@numba.njit(cache=True)
def _on_edges(tri: FloatArray, px: float, py: float, pz: float) -> tuple[float, float, float]:
    """The nearest point to p of the three edges of the triangle ``tri`` (3, 3)."""
    best, qx, qy, qz = math.inf, 0.0, 0.0, 0.0
    for i in range(3):
        j = (i + 1) % 3
        x, y, z = _on_segment(tri[i, 0], tri[i, 1], tri[i, 2], tri[j, 0], tri[j, 1], tri[j, 2], px, py, pz)
        d = (x - px) ** 2 + (y - py) ** 2 + (z - pz) ** 2
        if d < best:
            best, qx, qy, qz = d, x, y, z
    return qx, qy, qz


@numba.njit(cache=True)
def closest_on_triangle(tri: FloatArray, px: float, py: float, pz: float) -> tuple[float, float, float]:
    """The point of the triangle ``tri`` (3, 3: its vertices a, b, c as rows) nearest to p (Ericson's
    ``ClosestPtPointTriangle``, his names; see the module docstring)."""
    ax, ay, az = tri[0, 0], tri[0, 1], tri[0, 2]
    abx, aby, abz = tri[1, 0] - ax, tri[1, 1] - ay, tri[1, 2] - az
    acx, acy, acz = tri[2, 0] - ax, tri[2, 1] - ay, tri[2, 2] - az
    if aby * acz - abz * acy == 0.0 and abz * acx - abx * acz == 0.0 and abx * acy - aby * acx == 0.0:
        return _on_edges(tri, px, py, pz)  # degenerate: below, an edge's denominator could vanish
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az  # vertex region of a
    bpx, bpy, bpz = px - tri[1, 0], py - tri[1, 1], pz - tri[1, 2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return tri[1, 0], tri[1, 1], tri[1, 2]  # vertex region of b
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:  # edge region of ab
        v = d1 / (d1 - d3)
        return ax + v * abx, ay + v * aby, az + v * abz
    cpx, cpy, cpz = px - tri[2, 0], py - tri[2, 1], pz - tri[2, 2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return tri[2, 0], tri[2, 1], tri[2, 2]  # vertex region of c
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:  # edge region of ac
        w = d2 / (d2 - d6)
        return ax + w * acx, ay + w * acy, az + w * acz
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:  # edge region of bc
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        bx, by, bz = tri[1, 0], tri[1, 1], tri[1, 2]
        return bx + w * (tri[2, 0] - bx), by + w * (tri[2, 1] - by), bz + w * (tri[2, 2] - bz)
    total = va + vb + vc  # = |ab × ac|² in exact arithmetic
    ab2, ac2 = abx * abx + aby * aby + abz * abz, acx * acx + acy * acy + acz * acz
    if total > SLIVER * ab2 * ac2:
        v, w = vb / total, vc / total
        return ax + v * abx + w * acx, ay + v * aby + w * acy, az + v * abz + w * acz
    # a sliver: the barycentric coordinates are rounding noise, and its edges are about as near
    ex, ey, ez = _on_edges(tri, px, py, pz)
    if not total > 0.0:
        return ex, ey, ez
    v, w = max(vb / total, 0.0), max(vc / total, 0.0)
    if v + w > 1.0:
        v, w = v / (v + w), w / (v + w)
    fx, fy, fz = ax + v * abx + w * acx, ay + v * aby + w * acy, az + v * abz + w * acz  # a point of it
    if (fx - px) ** 2 + (fy - py) ** 2 + (fz - pz) ** 2 < (ex - px) ** 2 + (ey - py) ** 2 + (ez - pz) ** 2:
        return fx, fy, fz
    return ex, ey, ez


def bounding_balls(tri: FloatArray) -> FloatArray:
    """Each triangle's (F, 3, 3) centroid and the distance from it to its farthest vertex, (F, 4): every
    point of the triangle is within that radius of its centroid (the farthest point of a triangle from
    any point is a vertex)."""
    centroid = tri.mean(axis=1)
    return np.column_stack([centroid, np.linalg.norm(tri - centroid[:, None, :], axis=2).max(axis=1)])


@numba.njit(cache=True)
def lower_distances(
    tri: FloatArray,
    balls: FloatArray,
    points: FloatArray,
    owners: IndexArray,
    groups: IndexArray,
    candidates: IndexArray,
    best: FloatArray,
    near: FloatArray,
) -> None:
    """For each r: lower ``best[i]`` (setting ``near[i]``, (3,)) to the distance from point i =
    ``owners[r]`` (a row of ``points``, (P, 3)) to the triangles ``candidates[g]`` (rows of ``tri``,
    (F, 3, 3), with their :func:`bounding_balls` ``balls``) for each g in ``groups[r]``, where one of
    them is nearer (strictly; the first of equals wins). Negative candidates are skipped, and so is a
    triangle whose ball is no nearer than the best distance so far (it cannot hold a nearer point)."""
    for r in range(len(owners)):
        i = owners[r]
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        d_best = best[i] * best[i] if best[i] < math.inf else math.inf
        found = False
        qx, qy, qz = 0.0, 0.0, 0.0
        for g in groups[r]:
            for f in candidates[g]:
                if f < 0:
                    continue
                centre = (balls[f, 0] - px) ** 2 + (balls[f, 1] - py) ** 2 + (balls[f, 2] - pz) ** 2
                gap = math.sqrt(centre) - balls[f, 3]
                if gap > 0.0 and gap * gap >= d_best:
                    continue
                x, y, z = closest_on_triangle(tri[f], px, py, pz)
                d = (x - px) ** 2 + (y - py) ** 2 + (z - pz) ** 2
                if d < d_best:
                    d_best, qx, qy, qz, found = d, x, y, z, True
        if found:
            best[i] = math.sqrt(d_best)
            near[i, 0], near[i, 1], near[i, 2] = qx, qy, qz
