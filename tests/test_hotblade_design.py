"""The hot-blade job's design input: mesh files, plane sections, station profiles, kerf offsets.

References are closed forms: a height-field sheet y = g(x, z) whose section at z = f is y = g(x, f),
with the chord error of its triangulation bounded from g's second derivatives; circle arcs (an offset
arc is the concentric arc; a CBS through points of a circle with its tangents at the ends is that
circle, since a circle is a clothoid spline); a cone-like loft of arcs whose radius is linear in f.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from planner.curves.rational import circular_arc
from planner.errors import InfeasibleError, InputError
from planner.geometry import arc_length_parametric, curve_from_parametric, parametric_curvature
from planner.jobs.hotblade._design import (
    Station,
    load_design_mesh,
    offset_profile,
    section_polylines,
    section_profiles,
    station_profiles,
    stations_mesh,
)
from planner.jobs.hotblade._slice import plane_sections

BX, BY, BZ = 200.0, 200.0, 200.0
A, K, M = 20.0, 0.02, 0.01  # g(x, z) = 100 + A sin(K x + M z)
#: |d²g/dd²| along any unit direction d of (x, z): A (K d_x + M d_z)² <= A (K² + M²)
HESSIAN = A * (K**2 + M**2)


def g(x, z):
    return 100.0 + A * np.sin(K * x + M * z)


def sheet(nx=111, nz=101, x=(-10.0, 210.0), z=(0.0, BZ), height=g, flip=False):
    """The sheet y = height(x, z) on an nx × nz grid, each cell split along its (i, j)-(i+1, j+1) diagonal,
    triangulated here (independently of the job's strip meshes); ``flip`` runs the rows toward -x."""
    xs = np.linspace(*x, nx)[:: -1 if flip else 1]
    zs = np.linspace(*z, nz)
    xx, zz = np.meshgrid(xs, zs)
    vertices = np.column_stack([xx.ravel(), height(xx, zz).ravel(), zz.ravel()])
    i, j = np.meshgrid(np.arange(nz - 1), np.arange(nx - 1), indexing="ij")
    v00 = (i * nx + j).ravel()
    v01, v11, v10 = v00 + 1, v00 + nx + 1, v00 + nx
    faces = np.concatenate([np.column_stack([v00, v01, v11]), np.column_stack([v00, v11, v10])])
    return trimesh.Trimesh(vertices, faces, process=False)


def chord_bound(mesh):
    """The sheet's largest distance to y = g: at a point of a triangle with barycentric λ and
    vertices p_i in (x, z), |g - Σλ_i g(p_i)| <= ½ H Σλ_i |p_i - p|² = ½ H (R² - |p - c|²) <= ½ H R²,
    R the circumradius; for these right triangles R is half the hypotenuse, the longest edge."""
    tri = mesh.triangles[:, :, [0, 2]]
    longest = max(np.linalg.norm(tri[:, a] - tri[:, b], axis=1).max() for a, b in ((0, 1), (1, 2), (2, 0)))
    return 0.5 * HESSIAN * (longest / 2.0) ** 2


FEEDS = np.array([0.0, 37.3, 50.0, 123.45, 198.0, BZ])  # off and on the grid's rows, and its two ends


def test_sections_of_a_sheet_are_its_closed_form_profile_within_the_chord_error():
    mesh = sheet()
    bound = chord_bound(mesh)
    assert 1e-3 < bound < 0.1  # a bound that means something at this size
    for f, poly in zip(FEEDS, section_polylines(mesh, FEEDS, (BX, BY))):
        assert np.abs(poly[:, 1] - g(poly[:, 0], f)).max() <= bound
        assert poly[0, 0] == 0.0 and poly[-1, 0] == BX  # clipped to the footprint, walked toward +x
        if f in (0.0, 50.0, BZ):  # the plane through a row of vertices: the section is that row, exact
            assert np.abs(poly[:, 1] - g(poly[:, 0], f)).max() <= 1e-9
    for f, prof in zip(FEEDS, section_profiles(mesh, FEEDS, (BX, BY), spacing=0.5)):
        # the least-squares spline of the section averages its facets: it stays within the bound too
        assert np.abs(prof.y - g(prof.x, f)).max() <= bound
        steps = np.diff(prof.s)
        assert steps.max() <= 0.5 + 1e-9 and steps.min() > 0.49
        assert abs(prof.x[0]) <= bound and abs(prof.x[-1] - BX) <= bound
        # heading and curvature are the section's own (dy/dx = g_x; the graph's curvature, up to 0.0075/mm
        # here), not the facets' kinks: an interpolating spline through the section is off by 0.05/mm
        gx = A * K * np.cos(K * prof.x + M * f)
        gxx = -A * K**2 * np.sin(K * prof.x + M * f)
        np.testing.assert_allclose(np.tan(prof.heading), gx, atol=1e-3)
        np.testing.assert_allclose(prof.curvature, gxx / (1 + gx**2) ** 1.5, atol=5e-4)


def test_a_profile_is_its_source_spline_sampled_with_its_arc_length():
    """The samples, headings, curvatures and arc lengths of a profile are those of its source spline (the
    planner's :class:`BSpline`, evaluated independently of the compiled evaluation the profile uses)."""
    prof = section_profiles(sheet(), [37.3], (BX, BY), spacing=0.5)[0]
    spline, t = prof.source, prof.parameter
    np.testing.assert_allclose(spline.evaluate(t), prof.points, rtol=0.0, atol=1e-10)
    d1, d2 = spline.derivative(t, 1), spline.derivative(t, 2)
    np.testing.assert_allclose(np.arctan2(d1[:, 1], d1[:, 0]), prof.heading, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(parametric_curvature(d1, d2), prof.curvature, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(arc_length_parametric(spline, t), prof.s, rtol=0.0, atol=1e-10)
    assert (t[0], t[-1]) == spline.domain


def test_orientation_does_not_depend_on_how_the_mesh_is_triangulated():
    a = section_polylines(sheet(), [77.0], (BX, BY))[0]
    b = section_polylines(sheet(flip=True), [77.0], (BX, BY))[0]
    assert a[0, 0] == b[0, 0] == 0.0 and a[-1, 0] == b[-1, 0] == BX
    assert np.abs(b[:, 1] - g(b[:, 0], 77.0)).max() <= chord_bound(sheet())


@given(
    angle=st.floats(-math.pi, math.pi),
    shift=st.tuples(st.floats(-300.0, 300.0), st.floats(-300.0, 300.0)),
    feed=st.floats(1.0, 199.0),
)
def test_a_rigid_motion_of_the_design_in_x_y_moves_its_sections_with_it(angle, shift, feed):
    mesh = sheet(nx=23, nz=21)
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    moved = mesh.copy()
    moved.vertices[:, :2] = mesh.vertices[:, :2] @ rot.T + np.array(shift)
    (before,), (after,) = plane_sections(mesh, np.array([feed])), plane_sections(moved, np.array([feed]))
    assert len(before) == len(after) == 1 and before[0][1] is after[0][1] is False
    np.testing.assert_allclose(after[0][0], before[0][0] @ rot.T + np.array(shift), atol=1e-9)


def arc_curve(center, radius, start, sweep, samples=801):
    return curve_from_parametric(circular_arc(center, radius, start, sweep), samples, label="arc")


@pytest.mark.parametrize("sweep", [2.5, -2.5])
def test_offset_of_an_arc_is_the_concentric_arc(sweep):
    center, r, d = np.array([100.0, 50.0]), 40.0, 5.0
    arc = arc_curve(center, r, -1.0, sweep)
    inner, outer = ("left", "right") if sweep > 0 else ("right", "left")  # CCW: the centre is on the left
    for side, radius in ((inner, r - d), (outer, r + d)):
        off = offset_profile(arc, d, side)
        np.testing.assert_allclose(np.hypot(off.x - center[0], off.y - center[1]), radius, rtol=1e-12)
        np.testing.assert_allclose(np.abs(off.curvature), 1.0 / radius, rtol=1e-9)
        assert off.length == pytest.approx(radius * abs(sweep), rel=1e-9)
        np.testing.assert_array_equal(off.heading, arc.heading)
    offset_profile(arc, 0.999 * r, inner)
    with pytest.raises(InfeasibleError, match="would cusp"):
        offset_profile(arc, r, inner)
    offset_profile(arc, 10 * r, outer)  # the outer side never cusps


def test_offset_refuses_a_bad_side_and_distance():
    arc = arc_curve([0.0, 0.0], 10.0, 0.0, 1.0)
    with pytest.raises(InputError, match="side"):
        offset_profile(arc, 1.0, "up")
    with pytest.raises(InputError, match="distance"):
        offset_profile(arc, -1.0, "left")


def arc_points(center, radius, angles):
    return np.column_stack([center[0] + radius * np.cos(angles), center[1] + radius * np.sin(angles)])


def test_a_station_on_a_circle_gives_that_circle_whichever_way_it_is_given():
    center, r = np.array([100.0, -100.0]), 250.0
    angles = np.linspace(2.2, 0.9, 6)  # from x < 0 to x > 200: the clockwise way, toward +x
    pts = arc_points(center, r, angles)
    h0, h1 = angles[0] - math.pi / 2, angles[-1] - math.pi / 2  # clockwise tangents
    forward = Station(10.0, pts, h0, h1)
    backward = Station(20.0, pts[::-1], h1 + math.pi, h0 + math.pi)
    for prof in station_profiles([forward, backward], spacing=1.0):
        np.testing.assert_allclose(np.hypot(prof.x - center[0], prof.y - center[1]), r, atol=1e-6)
        assert prof.x[0] < prof.x[-1]
        np.testing.assert_allclose(prof.points[[0, -1]], pts[[0, -1]], atol=1e-9)
        assert np.diff(prof.s).max() <= 1.0 + 1e-9


def test_a_design_lofted_from_stations_is_sliced_like_a_mesh():
    """Arcs of a common centre and angular range with radius linear in f: the loft's corresponding points
    move on straight lines (a natural spline through linear data is linear), so its section at any
    feed is the arc of the interpolated radius, within the loft's chord error."""
    center = np.array([100.0, -150.0])
    angles = np.linspace(2.05, 1.09, 7)
    radius = {0.0: 250.0, 120.0: 262.0, 200.0: 270.0}  # 250 + 0.1 f

    def station(f):
        r = radius[f]
        return Station(f, arc_points(center, r, angles), angles[0] - math.pi / 2, angles[-1] - math.pi / 2)

    mesh = stations_mesh([station(f) for f in radius], spacing=1.0, feed_step=2.0)
    assert mesh.vertices[:, 2].min() == 0.0 and mesh.vertices[:, 2].max() == 200.0
    # chord error of a triangle: the arc between samples 1 mm apart sags 1²/(8 r); the straight
    # generators are exact; the diagonal spans them both: well below 1e-3 mm
    for f, prof in zip([55.0, 121.0], section_profiles(mesh, [55.0, 121.0], (BX, BY), spacing=0.5)):
        np.testing.assert_allclose(np.hypot(prof.x - center[0], prof.y - center[1]), 250.0 + 0.1 * f, atol=1e-3)


def test_load_design_mesh_reads_stl_obj_and_ply(tmp_path):
    mesh = sheet(nx=12, nz=11)
    for suffix in ("stl", "obj", "ply"):
        path = tmp_path / f"design.{suffix}"
        mesh.export(path)
        loaded = load_design_mesh(path, (0.0, BZ))
        assert len(loaded.faces) == len(mesh.faces)
        np.testing.assert_allclose(np.sort(loaded.vertices, axis=0), np.sort(mesh.vertices, axis=0), atol=1e-4)


def test_load_design_mesh_refuses_bad_files_with_one_clear_error(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_design_mesh(tmp_path / "missing.stl", (0.0, BZ))
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"\0" * 80 + struct.pack("<I", 0))  # a binary STL of no triangles
    with pytest.raises(InputError, match="no triangles"):
        load_design_mesh(empty, (0.0, BZ))
    garbage = tmp_path / "garbage.ply"
    garbage.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    with pytest.raises(InputError, match="not a readable PLY"):
        load_design_mesh(garbage, (0.0, BZ))
    with pytest.raises(InputError, match="use one of .stl, .obj, .ply"):
        load_design_mesh(tmp_path / "design.step", (0.0, BZ))
    short = tmp_path / "short.stl"
    sheet(nx=12, nz=11, z=(0.0, 150.0)).export(short)
    with pytest.raises(InputError, match=r"spans z_block from 0 to 150 mm, not the feed range \[0, 200\] mm"):
        load_design_mesh(short, (0.0, BZ))


def test_sections_refuse_a_feed_outside_the_mesh():
    with pytest.raises(InputError, match="is empty inside the footprint at feed 250 mm"):
        section_profiles(sheet(nx=12, nz=11), [10.0, 250.0], (BX, BY))


def test_sections_refuse_a_section_in_two_pieces():
    def high(x, z):  # leaves the footprint across y = By between x ~ 70 and ~ 130
        return 100.0 + 150.0 * np.sin(math.pi * x / BX)

    with pytest.raises(InputError, match="splits into several pieces inside the footprint at feeds 10, 20 mm"):
        section_polylines(sheet(nx=60, nz=11, height=high), [10.0, 20.0], (BX, BY))


def test_sections_refuse_a_design_that_stops_short_or_closes_on_itself():
    with pytest.raises(InputError, match="ends inside the footprint"):
        section_polylines(sheet(nx=12, nz=11, x=(20.0, 180.0)), [10.0], (BX, BY))
    tube = trimesh.creation.cylinder(radius=30.0, height=BZ, sections=64)
    tube.apply_translation([100.0, 100.0, BZ / 2])
    with pytest.raises(InputError, match="closed loop inside the footprint"):
        section_polylines(tube, [50.0], (BX, BY))


def test_stations_refuse_feeds_out_of_order_and_a_single_station():
    pts = [[0.0, 100.0], [200.0, 100.0]]
    with pytest.raises(InputError, match="strictly increasing"):
        station_profiles([Station(5.0, pts), Station(5.0, pts)])
    with pytest.raises(InputError, match="at least 2 stations"):
        stations_mesh([Station(5.0, pts)])
