"""Nearest points on a polyline: distances (same unit as the points) and where they fall."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from planner.types import FloatArray, IndexArray


def project_to_polyline(points: FloatArray, poly: FloatArray, k: int = 4) -> tuple[FloatArray, IndexArray, FloatArray]:
    """Nearest point of the polyline ``poly`` (P, 2) to each point (M, 2): its distance, the
    segment index i and the fraction u ∈ [0, 1] along segment i → i + 1. Searches the
    segments next to the ``k`` nearest vertices (exact when the nearest segment touches
    one of them)."""
    tree = cKDTree(poly)
    _, idx = tree.query(points, k=min(k, len(poly)))
    idx = np.atleast_2d(idx.T).T if idx.ndim == 1 else idx
    best = np.full(len(points), np.inf)
    segment = np.zeros(len(points), dtype=np.intp)
    fraction = np.zeros(len(points))
    for col in range(idx.shape[1]):
        for off in (-1, 0):
            a = np.clip(idx[:, col] + off, 0, len(poly) - 2)
            p0, p1 = poly[a], poly[a + 1]
            d = p1 - p0
            dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
            u = np.clip(np.einsum("ij,ij->i", points - p0, d) / dd, 0.0, 1.0)
            dist = np.hypot(*(points - p0 - u[:, None] * d).T)
            closer = dist < best
            best[closer], segment[closer], fraction[closer] = dist[closer], a[closer], u[closer]
    return best, segment, fraction


def distance_to_polyline(points: FloatArray, poly: FloatArray, k: int = 4) -> FloatArray:
    """Distance from each point (M, 2) to the polyline ``poly`` (P, 2) (see
    :func:`project_to_polyline`)."""
    return project_to_polyline(points, poly, k)[0]


__all__ = ["distance_to_polyline", "project_to_polyline"]
