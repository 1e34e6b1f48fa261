"""Collision checks of the wire job: the sampled wire against itself and the arms' links.

Everything is planar and uses *proper* segment crossings (the two segments cut each
other at interior points): touching end points, or collinear overlap, do not count,
unless :func:`self_crossing` is given a contact distance ``gap`` (then two non-adjacent
segments closer than ``gap`` count too: touching, e.g. a wire whose two ends meet). The
wire is the polyline through its samples (its radius, 0.4 mm in the demo cell, is far
below the sample spacing and is ignored); a link is the segment between its two joints.
The wire leaves each clamp along the axis of the last link, so the wire's first (last)
segment is not tested against the left (right) arm's last link, which it touches at the
clamp by construction; every other pair is tested.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from planner.types import FloatArray


def _cross(o: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """z-component of (a − o) × (b − o), broadcasting over leading axes."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def crossing_pairs(p: FloatArray, q: FloatArray) -> NDArray[np.bool_]:
    """Boolean matrix (len(p), len(q)): segment ``p[i]`` properly crosses segment ``q[j]``.

    ``p`` and ``q`` are arrays of segments, shape (n, 2, 2) = (segment, end, xy).
    """
    p1, p2 = p[:, None, 0], p[:, None, 1]
    q1, q2 = q[None, :, 0], q[None, :, 1]
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _point_segment_distances(points: FloatArray, seg: FloatArray) -> FloatArray:
    """Matrix (len(points), len(seg)): distance from each point to each segment."""
    a, d = seg[None, :, 0], seg[None, :, 1] - seg[None, :, 0]
    rel = points[:, None, :] - a
    dd = np.einsum("ijk,ijk->ij", d, d)
    u = np.clip(np.einsum("ijk,ijk->ij", rel, d) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    return np.hypot(*np.moveaxis(rel - u[..., None] * d, -1, 0))


def sample_indices(count: int, segments: int) -> NDArray[np.intp]:
    """Indices of every k-th of ``count`` samples, both ends included, k the smallest step
    that leaves at most ``segments`` segments: the polyline the crossing tests use."""
    every = max(1, math.ceil((count - 1) / segments))
    return np.unique(np.append(np.arange(0, count, every), count - 1))


def polyline_segments(points: FloatArray) -> FloatArray:
    """Segments (n − 1, 2, 2) of the polyline through ``points`` (n, 2)."""
    pts = np.asarray(points, dtype=float)
    return np.stack([pts[:-1], pts[1:]], axis=1)


def self_crossing(points: FloatArray, heading: FloatArray | None = None, *, gap: float = 0.0) -> tuple[int, int] | None:
    """First pair (i, j), i < j − 1, of non-adjacent wire segments that cross or (``gap`` > 0)
    come closer than ``gap`` to each other, or None.

    With the sampled (unwrapped) ``heading`` a curve whose total absolute turning is at
    most π is accepted without the pairwise test: if two points of a curve coincide, the
    arc between them closes a loop with one corner of exterior angle < π, and a closed
    loop turns by 2π in total, so that arc must turn by more than π. (With ``gap`` > 0 a
    hairpin whose legs are closer than ``gap`` turns by π only; with ``gap`` of the order of
    the samples' chord error, as :class:`planner.gnb.GNBResult` uses, such a hairpin is far
    tighter than the sample spacing and not resolved by the samples anyway.)
    """
    if heading is not None and float(np.sum(np.abs(np.diff(heading)))) <= math.pi:
        return None
    seg = polyline_segments(points)
    hits = crossing_pairs(seg, seg)
    if gap > 0.0:
        to_seg = _point_segment_distances(np.asarray(points, dtype=float), seg)  # vertex a to segment j
        near = np.minimum(np.minimum(to_seg[:-1], to_seg[1:]), np.minimum(to_seg[:-1].T, to_seg[1:].T))
        hits |= near < gap
    hits = np.triu(hits, k=2)
    if not hits.any():
        return None
    i, j = np.argwhere(hits)[0]
    return int(i), int(j)


def wire_link_crossing(points: FloatArray, arms: Sequence[FloatArray]) -> tuple[int, int, int] | None:
    """First (wire segment, arm index, link index) where the wire crosses an arm link, or None.

    ``arms`` are the joint positions of each arm, base first and clamp last, shape
    (links + 1, 2): arm 0 holds the wire's start, arm 1 its end.
    """
    seg = polyline_segments(points)
    for a, joints in enumerate(arms):
        links = polyline_segments(joints)
        hits = crossing_pairs(seg, links)
        clamp_segment = 0 if a == 0 else len(seg) - 1
        hits[clamp_segment, -1] = False
        if hits.any():
            i, j = np.argwhere(hits)[0]
            return int(i), a, int(j)
    return None


def arm_arm_crossing(arms: Sequence[FloatArray]) -> tuple[int, int] | None:
    """First (link of arm 0, link of arm 1) that cross each other, or None."""
    hits = crossing_pairs(polyline_segments(arms[0]), polyline_segments(arms[1]))
    if not hits.any():
        return None
    i, j = np.argwhere(hits)[0]
    return int(i), int(j)
