"""The compiled point-triangle kernel of the cut's deviation, and the search that feeds it.

References: points built in each Voronoi region of a triangle (a vertex's, an edge's, the face's), whose
nearest point is known in closed form (the vertex, the foot on the edge, the foot on the face);
``trimesh.triangles.closest_point`` (the same method in numpy, an independent implementation) on random
points; for degenerate triangles (segments and points) the nearest point of a densely sampled segment;
brute force over every triangle for the distances of the deviation's vertices and edge midpoints.
"""

from __future__ import annotations

import numpy as np
import pytest
from trimesh.triangles import closest_point

from planner.jobs.hotblade._closest import bounding_balls, lower_distances
from planner.jobs.hotblade._surface import _Search, _vertices_and_midpoints, cut_surface

RTOL = 1e-12


def kernel(triangles, points):
    """The kernel's nearest point of each triangle (n, 3, 3) to its point (n, 3), and the distance."""
    tri, p = np.ascontiguousarray(triangles, dtype=float), np.ascontiguousarray(points, dtype=float)
    index = np.arange(len(p))
    best, near = np.full(len(p), np.inf), np.zeros((len(p), 3))
    lower_distances(tri, bounding_balls(tri), p, index, index[:, None], index[:, None], best, near)
    return near, best


def assert_within(a, b, size):
    """Every coordinate of a within RTOL·size (a column, per row) of b's."""
    worst = float((np.abs(a - b) / size).max())
    assert worst <= RTOL, f"off by {worst:.2g} of the coordinates' size"


def random_triangles(rng, n):
    """Random triangles of sizes 1e-3 to 1e3 anywhere in a 1e3 cube, with their scale and unit normal."""
    scale = 10.0 ** rng.uniform(-3.0, 3.0, size=n)
    tri = rng.uniform(-1e3, 1e3, size=(n, 1, 3)) + scale[:, None, None] * rng.normal(size=(n, 3, 3))
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    return tri, scale, normal


def unit(v):
    return v / np.linalg.norm(v, axis=-1)[..., None]


def region_points(rng, tri, scale, normal, region):
    """Points whose nearest point of each triangle is known: (points, nearest)."""
    n = len(tri)
    height = scale[:, None] * rng.uniform(-2.0, 2.0, size=(n, 1)) * normal
    out = scale[:, None] * rng.uniform(0.01, 2.0, size=(n, 1))
    if region == "face":
        w = rng.dirichlet([1.0, 1.0, 1.0], size=n)
        foot = np.einsum("ni,nij->nj", w, tri)
        return foot + height, foot
    i = rng.integers(0, 3, size=n)
    a, b, c = (tri[np.arange(n), (i + k) % 3] for k in range(3))
    if region == "vertex":  # outward along the bisector of the corner at a: in its normal cone
        return a - out * unit(unit(b - a) + unit(c - a)) + height, a
    t = rng.uniform(0.0, 1.0, size=(n, 1))  # edge a–b: outward, in the plane, away from c
    foot = a + t * (b - a)
    away = unit(np.cross(b - a, normal))
    away *= np.sign(np.einsum("ij,ij->i", away, a - c))[:, None]
    return foot + out * away + height, foot


@pytest.mark.parametrize("region", ["vertex", "edge", "face"])
def test_the_nearest_point_in_each_region_is_the_closed_form_one_and_trimesh_s(region):
    rng = np.random.default_rng(["vertex", "edge", "face"].index(region))
    tri, scale, normal = random_triangles(rng, 20_000)
    points, foot = region_points(rng, tri, scale, normal, region)
    near, best = kernel(tri, points)
    size = (scale + np.abs(tri).max(axis=(1, 2)))[:, None]  # of the coordinates: what rounding is relative to
    assert_within(near, foot, size)
    assert_within(near, closest_point(tri, points), size)
    np.testing.assert_allclose(best, np.linalg.norm(near - points, axis=1), rtol=1e-15, atol=0.0)


def test_points_on_the_triangle_and_anywhere_else_match_trimesh():
    rng = np.random.default_rng(3)
    tri, scale, _ = random_triangles(rng, 30_000)
    w = rng.dirichlet([1.0, 1.0, 1.0], size=10_000)
    on_face = np.einsum("ni,nij->nj", w, tri[:10_000])
    t = rng.uniform(size=(10_000, 1))
    on_edge = tri[10_000:20_000, 0] + t * (tri[10_000:20_000, 1] - tri[10_000:20_000, 0])
    anywhere = tri[20_000:].mean(axis=1) + scale[20_000:, None] * rng.normal(scale=3.0, size=(10_000, 3))
    exact = tri[:, 0].copy()  # and the vertices themselves
    for points in (np.concatenate([on_face, on_edge, anywhere]), exact):
        near, best = kernel(tri, points)
        size = (scale + np.abs(tri).max(axis=(1, 2)))[:, None]
        assert_within(near, closest_point(tri, points), size)
    assert np.all(best == 0.0)  # at its own vertex, exactly


def test_degenerate_triangles_are_their_edges():
    """Segments (two vertices equal, or three collinear) and points: the nearest point is the nearest
    of a dense sample of the segment's points (within the sample's spacing), and equals trimesh's where
    trimesh handles it (a = b)."""
    rng = np.random.default_rng(5)
    n = 100
    a, b = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    u = rng.uniform(-0.5, 1.5, size=(n, 1))  # the third vertex on the line, inside the segment or beyond
    shapes = {
        "a = b": np.stack([a, a, b], axis=1),
        "b = c": np.stack([a, b, b], axis=1),
        "collinear": np.stack([a, b, a + u * (b - a)], axis=1),
        "point": np.stack([a, a, a], axis=1),
    }
    points = rng.normal(scale=2.0, size=(n, 3))
    s = np.linspace(0.0, 1.0, 20_001)[:, None]
    for name, tri in shapes.items():
        near, best = kernel(tri, points)
        assert np.isfinite(near).all(), name
        for k in range(n):
            hull = np.concatenate([tri[k, i] + s * (tri[k, (i + 1) % 3] - tri[k, i]) for i in range(3)])
            sampled = np.linalg.norm(hull - points[k], axis=1)
            assert sampled.min() - 1e-7 <= best[k] <= sampled.min() + 1e-12, name
        if name == "a = b":
            np.testing.assert_allclose(near, closest_point(tri, points), atol=1e-12)


def test_negative_candidates_are_skipped_and_only_a_nearer_triangle_lowers():
    tri = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0.0, 0.0, 5.0], [1, 0, 5], [0, 1, 5]]])
    p = np.array([[0.2, 0.2, 1.0], [0.2, 0.2, 4.5]])
    best, near = np.array([np.inf, 0.1]), np.zeros((2, 3))
    candidates = np.array([[-1, 1, 0], [0, 1, -1]])
    lower_distances(tri, bounding_balls(tri), p, np.array([0, 1]), np.array([[0], [1]]), candidates, best, near)
    assert best[0] == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(near[0], [0.2, 0.2, 0.0], atol=1e-15)
    assert best[1] == 0.1 and near[1].tolist() == [0.0, 0.0, 0.0]  # 0.5 away is not nearer than 0.1


def brute(design, points):
    """The distance from each point to its nearest of all the design's triangles (trimesh, all pairs)."""
    tri, n = design.triangles, len(design.triangles)
    return np.array([np.linalg.norm(closest_point(tri, np.repeat(p[None], n, 0)) - p, axis=1).min() for p in points])


@pytest.mark.parametrize("spacing, searched", [(0.5, (0.0, 0.2)), (40.0, (0.45, 1.0))])
def test_points_seeded_from_an_anchor_get_the_brute_force_distance(spacing, searched):
    """A wavy design of 4 mm triangles and a cut near it whose edges are short (the anchors' bound proves
    most points done) or long (it proves hardly any: they are searched)."""
    x = np.linspace(0.0, 100.0, 26)
    rows = np.stack(np.broadcast_arrays(x[None, :], 3.0 * np.sin(0.2 * x[None, :] + 0.1 * x[:, None])), axis=-1)
    design = cut_surface(x, list(rows))
    feeds = np.arange(0.0, 100.0 + 1e-9, spacing)[:20]
    c = np.linspace(5.0, 95.0, max(3, int(90 / spacing) + 1))[:20]
    wave = [3.0 * np.sin(0.2 * c + 0.1 * f) + 0.2 + 0.1 * np.cos(0.3 * c + 0.05 * f) for f in feeds]
    cut = cut_surface(feeds, [np.column_stack([c, y]) for y in wave])  # 0.1 to 0.3 off the design
    vertices, edges = np.asarray(cut.vertices), np.asarray(cut.edges_unique)
    points = np.concatenate([vertices, vertices[edges].mean(axis=1)])
    search = _Search(design)
    asked = []
    run = search.run
    search.run = lambda p, todo, best, near: asked.append(len(todo)) or run(p, todo, best, near)
    d = _vertices_and_midpoints(search, points, edges)
    np.testing.assert_allclose(d, brute(design, points), rtol=0.0, atol=1e-12)
    assert asked[0] == (len(vertices) + 1) // 2  # the anchors, then the points their bound leaves open
    assert searched[0] <= asked[1] / len(points) <= searched[1]
