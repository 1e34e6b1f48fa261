"""Hypothesis: the CBS shape is invariant under rigid motions and covariant under scaling.

Rotating/translating the points and headings must move the curve rigidly (same length,
energy, curvature); scaling lengths by c scales length by c, curvature by 1/c and energy
by 1/c. Both are consequences of the corotational formulation (local frames, angles from
atan2), not of any global axis.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import cbs

angles = st.floats(-math.pi, math.pi, allow_nan=False)


@st.composite
def problems(draw):
    n = draw(st.integers(2, 5))
    steps = draw(st.lists(st.tuples(st.floats(20, 80), st.floats(-1.2, 1.2)), min_size=n - 1, max_size=n - 1))
    pts = [(0.0, 0.0)]
    heading = 0.0
    for length, turn in steps:
        heading += turn
        pts.append((pts[-1][0] + length * math.cos(heading), pts[-1][1] + length * math.sin(heading)))
    h0 = draw(st.floats(-1.3, 1.3))
    h1 = heading + draw(st.floats(-1.3, 1.3))
    return np.array(pts), h0, h1


def _transform(pts, angle, shift, scale=1.0):
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    return scale * pts @ rot.T + shift


@settings(max_examples=30, deadline=None)
@given(problems(), angles, st.tuples(st.floats(-500, 500), st.floats(-500, 500)))
def test_rigid_motion_invariance(problem, angle, shift):
    pts, h0, h1 = problem
    a = cbs.solve(pts, start_heading=h0, end_heading=h1)
    b = cbs.solve(_transform(pts, angle, np.array(shift)), start_heading=h0 + angle, end_heading=h1 + angle)
    assert math.isclose(a.length, b.length, rel_tol=1e-9)
    assert math.isclose(a.bending_energy, b.bending_energy, rel_tol=1e-7, abs_tol=1e-14)
    ka, kb = a.curvature[a.real_indices], b.curvature[b.real_indices]
    assert np.allclose(ka, kb, atol=1e-9 * max(1.0, np.max(np.abs(ka))))
    moved = _transform(a.points, angle, np.array(shift))
    assert np.allclose(a.s[a.real_indices], b.s[b.real_indices], atol=1e-9 * a.length)
    assert np.allclose(moved[a.real_indices], b.points[b.real_indices], atol=1e-9 * (1 + np.abs(shift).max()))


@settings(max_examples=25, deadline=None)
@given(problems(), st.floats(0.01, 100.0))
def test_scaling_covariance(problem, scale):
    pts, h0, h1 = problem
    a = cbs.solve(pts, start_heading=h0, end_heading=h1)
    b = cbs.solve(pts * scale, start_heading=h0, end_heading=h1)
    assert math.isclose(b.length, scale * a.length, rel_tol=1e-9)
    assert math.isclose(b.bending_energy, a.bending_energy / scale, rel_tol=1e-7, abs_tol=1e-14)
    assert np.allclose(
        b.curvature[b.real_indices] * scale,
        a.curvature[a.real_indices],
        atol=1e-9 * max(1.0, np.max(np.abs(a.curvature))),
    )


@settings(max_examples=25, deadline=None)
@given(problems())
def test_reversal_and_mirror_symmetry(problem):
    """Traversing the points backwards (headings turned by pi) gives the same curve with the
    curvature negated and reversed; mirroring in the x axis negates headings and curvature."""
    pts, h0, h1 = problem
    a = cbs.solve(pts, start_heading=h0, end_heading=h1)
    b = cbs.solve(pts[::-1], start_heading=h1 + math.pi, end_heading=h0 + math.pi)
    assert math.isclose(a.length, b.length, rel_tol=1e-9)
    assert math.isclose(a.bending_energy, b.bending_energy, rel_tol=1e-7, abs_tol=1e-14)
    ka, kb = a.curvature[a.real_indices], b.curvature[b.real_indices][::-1]
    tol = 1e-9 * max(1.0, np.max(np.abs(ka)))
    assert np.allclose(ka, -kb, atol=tol)
    m = cbs.solve(pts * [1.0, -1.0], start_heading=-h0, end_heading=-h1)
    assert math.isclose(a.length, m.length, rel_tol=1e-9)
    assert np.allclose(ka, -m.curvature[m.real_indices], atol=tol)
