"""The hot-blade job's cut surface: lofted sections, the STL file, the deviation from the design.

References: a height-field sheet y = g(x, f) whose piecewise-linear interpolation error is bounded by
g's second derivatives (½ H Σλ_i |p_i − p|² at a point of a triangle with vertices p_i in (x, f));
spheres, whose distance from an outer point is |p − c| − R, against trimesh's own icosphere mesh; brute
force over every triangle for the point-to-mesh distance.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st
from trimesh.triangles import closest_point

from planner.errors import InputError, OutputError
from planner.jobs.hotblade._surface import (
    _areas,
    _unique_edges,
    cut_surface,
    deviation,
    plot_deviation,
    strip_mesh,
    surface_distance,
    write_stl,
)

A, K, M = 10.0, 0.05, 0.03  # g(x, f) = 50 + A sin(K x + M f) over x, f in [0, 100]
#: the largest |d²g/dd²| along a unit direction d of (x, f): A (K d_x + M d_f)² <= A (K² + M²)
HESSIAN = A * (K**2 + M**2)


def g(x, f):
    return 50.0 + A * np.sin(K * x + M * f)


def sheet_sections(feeds, samples=2001):
    """Sections of the sheet at ``feeds``: dense polylines on y = g(x, f), x in [0, 100]."""
    x = np.linspace(0.0, 100.0, samples)
    return [np.column_stack([x, g(x, f)]) for f in feeds]


def fine_design(n=301):
    """The sheet itself as a fine mesh, x and f on an n × n grid of [-1, 101]²."""
    x = np.linspace(-1.0, 101.0, n)
    xx, ff = np.meshgrid(x, x)
    rows = np.stack([xx, g(xx, ff)], axis=-1)
    return strip_mesh(x, rows)


def interpolation_bound(mesh):
    """max over the triangles of ½ H max_p Σλ_i |p_i − p|², in the parameters (x, f) of the sheet: the
    distance from a point of a triangle to the sheet is at most the error of the linear interpolant of
    g there. max_p Σλ_i |p_i − p|² = R² (circumradius) when the circumcentre is inside the triangle,
    else (longest edge / 2)²; both are at most (longest edge)² / 3."""
    tri = mesh.triangles[:, :, [0, 2]]
    longest = max(np.linalg.norm(tri[:, a] - tri[:, b], axis=1).max() for a, b in ((0, 1), (1, 2), (2, 0)))
    return 0.5 * HESSIAN * longest**2 / 3.0


def test_the_cut_surface_of_a_smooth_sheet_is_within_its_interpolation_bound():
    design = fine_design()
    design_error = interpolation_bound(design)
    previous = None
    for count in (11, 21):  # sections every 10 mm, then every 5 mm (and samples likewise)
        feeds = np.linspace(0.0, 100.0, count)
        cut = cut_surface(feeds, sheet_sections(feeds), samples=4 * count)
        assert len(cut.vertices) == count * 4 * count and len(cut.faces) == 2 * (count - 1) * (4 * count - 1)
        dev = deviation(cut, design)
        bound = interpolation_bound(cut) + design_error
        assert dev.max_mm <= bound
        assert dev.rms_mm <= dev.max_mm
        if previous is not None:  # second order: half the spacing, a quarter of the deviation
            assert 3.0 < previous / dev.max_mm < 5.0
        previous = dev.max_mm
    assert design_error < 0.03 * previous  # the design mesh's own error does not mask the cut's


def sphere_sections(center, radius, feeds, angles, bump=None):
    """Sections z = f of the sphere (``center``, ``radius``): arcs over the polar ``angles`` in x-y, each
    point pushed out radially by ``bump(angle, f)``."""
    out = []
    for f in feeds:
        rho = math.sqrt(radius**2 - (f - center[2]) ** 2)
        push = np.zeros_like(angles) if bump is None else bump(angles, f)
        out.append(np.column_stack([np.cos(angles), np.sin(angles)]) * (rho * (1.0 + push / radius))[:, None])
        out[-1] += center[:2]
    return out


CENTER = np.array([100.0, -50.0, 100.0])
R, DELTA = 150.0, 2.0
FEEDS = np.linspace(60.0, 140.0, 17)
ANGLES = np.linspace(math.pi / 2 + 0.5, math.pi / 2 - 0.5, 61)


def icosphere():
    mesh = trimesh.creation.icosphere(subdivisions=5, radius=R)
    mesh.apply_translation(CENTER)
    # its faces are planes at least R - sag from the centre (the mesh is inscribed in the sphere)
    sag = R - np.abs(np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles[:, 0] - CENTER)).min()
    return mesh, sag


def test_a_design_offset_by_delta_deviates_by_delta():
    """The cut: sections of the sphere of radius R + δ; the design: the sphere of radius R. From a point p
    outside, the inscribed design mesh is between |p − c| − R and |p − c| − R + sag away."""
    design, sag = icosphere()
    cut = cut_surface(FEEDS, sphere_sections(CENTER, R + DELTA, FEEDS, ANGLES))
    dev = deviation(cut, design)
    out = np.linalg.norm(cut.vertices - CENTER, axis=1) - R  # each vertex's distance from the sphere R
    assert sag < 0.05 and np.abs(out - DELTA).max() < 1e-9
    assert np.all(dev.vertex_mm >= out - 1e-9) and np.all(dev.vertex_mm <= out + sag + 1e-9)
    # the cut's triangles sag inside the sphere R + δ too (arcs 0.5 mm apart, sections 5 mm: < 0.03 mm)
    assert DELTA - 0.03 <= dev.rms_mm <= dev.max_mm <= DELTA + sag


def test_the_worst_point_is_where_the_bump_is():
    theta0, f0, height, width = math.pi / 2 + 0.2, 110.0, 0.7, 8.0

    def bump(angle, f):
        rho = math.sqrt(R**2 - (f - CENTER[2]) ** 2)
        return height * np.exp(-(((angle - theta0) * rho) ** 2 + (f - f0) ** 2) / width**2)

    design, sag = icosphere()
    cut = cut_surface(FEEDS, sphere_sections(CENTER, R + DELTA, FEEDS, ANGLES, bump))
    dev = deviation(cut, design)
    rho = math.sqrt(R**2 - (f0 - CENTER[2]) ** 2) * (1.0 + (DELTA + height) / R)
    top = CENTER + np.array([rho * math.cos(theta0), rho * math.sin(theta0), f0 - CENTER[2]])
    assert DELTA + height - 0.01 <= dev.max_mm <= DELTA + height + sag
    assert np.linalg.norm(np.array(dev.where) - top) < 1.0  # within a sample of the bump's top
    assert dev.rms_mm < DELTA + 0.1  # the bump is local


def random_rotation(a, b, c):
    """The rotation of the unit quaternion along (1, a, b, c)."""
    w, x, y, z = np.array([1.0, a, b, c]) / math.sqrt(1.0 + a * a + b * b + c * c)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@given(
    quaternion=st.tuples(*(st.floats(-3.0, 3.0) for _ in range(3))),
    shift=st.tuples(*(st.floats(-500.0, 500.0) for _ in range(3))),
)
def test_deviation_is_invariant_under_a_common_rigid_motion(quaternion, shift):
    design = trimesh.creation.icosphere(subdivisions=3, radius=R)
    design.apply_translation(CENTER)
    cut = cut_surface(FEEDS[::4], sphere_sections(CENTER, R + DELTA, FEEDS[::4], ANGLES[::6]))
    motion = np.eye(4)
    motion[:3, :3], motion[:3, 3] = random_rotation(*quaternion), shift
    before = deviation(cut, design)
    moved_cut, moved_design = cut.copy(), design.copy()
    moved_cut.apply_transform(motion)
    moved_design.apply_transform(motion)
    after = deviation(moved_cut, moved_design)
    assert after.max_mm == pytest.approx(before.max_mm, abs=1e-9)
    assert after.rms_mm == pytest.approx(before.rms_mm, abs=1e-9)
    np.testing.assert_allclose(after.vertex_mm, before.vertex_mm, atol=1e-9)


def test_point_to_mesh_distance_is_the_brute_force_one_near_and_far():
    design = trimesh.creation.icosphere(subdivisions=3, radius=50.0)
    rng = np.random.default_rng(7)
    directions = rng.normal(size=(300, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    radii = rng.choice([0.0, 49.0, 50.3, 60.0, 400.0], size=300)  # the centre, near, far: every search round
    points = directions * radii[:, None]
    d, near = surface_distance(design, points)
    tri = design.triangles
    for p, dp, q in zip(points, d, near):
        brute = np.linalg.norm(closest_point(tri, np.repeat(p[None], len(tri), axis=0)) - p, axis=1).min()
        assert dp == pytest.approx(brute, abs=1e-9)
        assert np.linalg.norm(q - p) == pytest.approx(dp, abs=1e-9)


def test_point_to_mesh_distance_finds_a_large_triangle_behind_a_cluster_of_small_ones():
    """The nearest triangle (a large one, 0.5 below the point) is not among the many nearest centroids
    (a cluster of 400 small triangles 2.5 above): only the exactness bound sends the search to it."""
    big = np.array([[[-60.0, -60.0, 0.0], [120.0, -60.0, 0.0], [-60.0, 120.0, 0.0]]])
    i, j = np.meshgrid(np.arange(20), np.arange(20), indexing="ij")
    corner = np.column_stack([30.0 + 0.1 * i.ravel(), -1.0 + 0.1 * j.ravel(), np.full(i.size, 3.0)])
    small = np.stack([corner, corner + [0.1, 0.0, 0.0], corner + [0.0, 0.1, 0.0]], axis=1)
    tri = np.concatenate([big, small])
    design = trimesh.Trimesh(tri.reshape(-1, 3), np.arange(len(tri) * 3).reshape(-1, 3), process=False)
    d, near = surface_distance(design, [[31.0, 0.0, 0.5]])
    assert d[0] == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(near[0], [31.0, 0.0, 0.0], atol=1e-12)


def test_rms_is_over_the_area_however_the_sections_are_spaced():
    """A cut plane y = 1 + f / 100 over the design plane y = 0, its sections crowded at small f: the
    distance is y, so the RMS over the area is sqrt(∫_0^1 (1 + u)² du) = sqrt(7/3), the maximum 2 at f = 100;
    a mean over the samples would lean toward the crowded, nearer sections."""
    design = trimesh.Trimesh(
        [[-10.0, 0.0, -10.0], [110.0, 0.0, -10.0], [-10.0, 0.0, 110.0], [110.0, 0.0, 110.0]],
        [[0, 1, 2], [1, 3, 2]],
        process=False,
    )
    feeds = np.concatenate([np.linspace(0.0, 10.0, 41), [40.0, 70.0, 100.0]])
    x = np.linspace(0.0, 100.0, 11)
    cut = cut_surface(feeds, [np.column_stack([x, np.full_like(x, 1.0 + f / 100.0)]) for f in feeds])
    dev = deviation(cut, design)
    assert dev.rms_mm == pytest.approx(math.sqrt(7.0 / 3.0), rel=1e-12)
    assert dev.max_mm == pytest.approx(2.0, abs=1e-12) and dev.where[1:] == pytest.approx((2.0, 100.0), abs=1e-12)


@pytest.mark.parametrize("kind", ["icosphere", "strip", "shuffled"])
def test_unique_edges_and_areas_are_trimesh_s(kind):
    """The deviation's own edges and areas (one sort of edge keys; cross products) against trimesh's
    edges_unique, faces_unique_edges and area_faces, as sets of edges (trimesh orders them otherwise)."""
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=7.0) if kind == "icosphere" else small_cut()
    if kind == "shuffled":  # faces in random order, each rotated, and one degenerate face (an edge i–i)
        rng = np.random.default_rng(2)
        faces = np.roll(mesh.faces[rng.permutation(len(mesh.faces))], 1, axis=1)
        mesh = trimesh.Trimesh(mesh.vertices, np.vstack([faces, [[3, 3, 4]]]), process=False)
    edges, face_edges = _unique_edges(np.asarray(mesh.faces))
    ours = {tuple(e) for e in edges.tolist()}
    theirs = {tuple(sorted(e)) for e in mesh.edges_unique.tolist()}
    assert ours == theirs and len(edges) == len(ours)
    for f, mine, their in zip(mesh.faces, face_edges, mesh.faces_unique_edges):
        assert [tuple(edges[k]) for k in mine] == [tuple(sorted(mesh.edges_unique[k])) for k in their]
        assert [tuple(edges[k]) for k in mine] == [tuple(sorted((f[i], f[(i + 1) % 3]))) for i in range(3)]
    np.testing.assert_allclose(_areas(np.asarray(mesh.vertices), np.asarray(mesh.faces)), mesh.area_faces, atol=1e-12)


def test_strip_mesh_layout_and_winding():
    rows = np.array([[[0.0, 5.0], [10.0, 5.0], [20.0, 5.0]], [[0.0, 5.0], [10.0, 5.0], [20.0, 5.0]]])
    mesh = strip_mesh([0.0, 2.0], rows)
    np.testing.assert_array_equal(mesh.vertices[4], [10.0, 5.0, 2.0])  # vertex k M + j
    np.testing.assert_allclose(mesh.face_normals, np.tile([0.0, -1.0, 0.0], (4, 1)), atol=1e-12)  # right of +x


def test_cut_surface_refuses_bad_sections():
    line = [[0.0, 0.0], [1.0, 0.0]]
    with pytest.raises(InputError, match="at least 2 sections"):
        cut_surface([0.0], [line])
    with pytest.raises(InputError, match="strictly increasing"):
        cut_surface([1.0, 1.0], [line, line])
    with pytest.raises(InputError, match="zero length"):
        cut_surface([0.0, 1.0], [line, [[2.0, 2.0], [2.0, 2.0]]])


def small_cut():
    feeds = np.linspace(0.0, 100.0, 6)
    return cut_surface(feeds, sheet_sections(feeds, samples=30))


def test_stl_round_trip_keeps_the_vertices_to_float32(tmp_path):
    cut = small_cut()
    path = write_stl(cut, tmp_path / "cut_surface.stl")
    assert sorted(os.listdir(tmp_path)) == ["cut_surface.stl"]
    loaded = trimesh.load(path, process=False)
    np.testing.assert_array_equal(loaded.triangles, cut.triangles.astype(np.float32).astype(np.float64))


def test_writing_into_a_missing_folder_fails_and_leaves_nothing(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        write_stl(small_cut(), tmp_path / "missing" / "cut_surface.stl")
    assert os.listdir(tmp_path) == []
    with pytest.raises(OutputError, match=".stl"):
        write_stl(small_cut(), tmp_path / "cut_surface.obj")
    assert os.listdir(tmp_path) == []


def test_plot_deviation_writes_the_figure(tmp_path):
    design, _ = icosphere()
    cut = cut_surface(FEEDS[::2], sphere_sections(CENTER, R + DELTA, FEEDS[::2], ANGLES[::3]))
    dev = deviation(cut, design)
    path = plot_deviation(cut, dev.vertex_mm, tmp_path / "deviation")
    assert path == tmp_path / "deviation.png" and path.stat().st_size > 10_000
    with pytest.raises(OutputError):
        plot_deviation(cut, dev.vertex_mm, tmp_path / "missing" / "deviation.png")
    with pytest.raises(InputError, match="distances"):
        plot_deviation(cut, dev.vertex_mm[:-1], tmp_path / "other.png")
