"""Self-contact of a 3D centre line: the least distance between parts of it that are apart
along the wire (compiled segment–segment distances on the polyline through the samples).

"Apart" means an arc-length gap of at least π/κ_max between the two segments, κ_max the
largest curvature: two points closer along the wire than that cannot meet (their chord is at
least (2/κ_max) sin(κ_max Δs / 2) > 0), so the parts within it are the wire's own
neighbourhood, not contact. For an elastic wire (κ_max · radius below its yield strain ≪ 1)
that neighbourhood's chord 2/κ_max far exceeds the wire's diameter.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.types import FloatArray


@numba.njit(cache=True)
def _clamp01(v: float) -> float:
    return 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)


@numba.njit(cache=True)
def _dot(a: FloatArray, b: FloatArray) -> float:
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


@numba.njit(cache=True)
def segment_distance(p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray) -> float:
    """The least distance between the segments p1–q1 and p2–q2 (Ericson, *Real-Time
    Collision Detection*, §5.1.9)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = _dot(d1, d1)
    e = _dot(d2, d2)
    f = _dot(d2, r)
    if a <= 1e-300 and e <= 1e-300:
        return math.sqrt(_dot(r, r))
    if a <= 1e-300:
        s, t = 0.0, _clamp01(f / e)
    else:
        c = _dot(d1, r)
        if e <= 1e-300:
            s, t = _clamp01(-c / a), 0.0
        else:
            b = _dot(d1, d2)
            denom = a * e - b * b
            s = _clamp01((b * f - c * e) / denom) if denom > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = _clamp01(-c / a), 0.0
            elif t > 1.0:
                s, t = _clamp01((b - c) / a), 1.0
    dv = p1 + s * d1 - (p2 + t * d2)
    return math.sqrt(_dot(dv, dv))


@numba.njit(cache=True)
def closest_apart(points: FloatArray, s: FloatArray, gap: float) -> tuple[float, int, int]:
    """The least distance between segments i and j of the polyline ``points`` (N, 3) whose
    arc-length gap s[j] − s[i + 1] is at least ``gap``, and (i, j); (inf, −1, −1) if no
    segments are so far apart."""
    best, bi, bj = math.inf, -1, -1
    n = points.shape[0] - 1
    for i in range(n):
        for j in range(i + 1, n):
            if s[j] - s[i + 1] < gap:
                continue
            d = segment_distance(points[i], points[i + 1], points[j], points[j + 1])
            if d < best:
                best, bi, bj = d, i, j
    return best, bi, bj


def contact(points: FloatArray, s: FloatArray, max_curvature: float) -> tuple[float, int, int]:
    """:func:`closest_apart` with the gap π/κ_max (see the module)."""
    if max_curvature <= 0.0:
        return math.inf, -1, -1
    return closest_apart(np.ascontiguousarray(points), np.ascontiguousarray(s), math.pi / max_curvature)
