"""planner.jobs.wire._target: the gripper poses and length whose equilibrium best fits a target.

A target that is itself an equilibrium (by GNB, and by the independent shooting
reference) is recovered; a CBS target gets a fit whose reported deviation is recomputed
independently, which is an equilibrium by shooting and a local least-squares minimum
(every pose/length perturbation, re-solved by GNB, fits worse); fits move with the target
under rigid motions.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import rod_shooting
import wire_reference as ref
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import cbs, gnb
from planner.geometry import Curve, Pose
from planner.jobs.wire._target import fit_target, write_fit

P0, P1, L = Pose.from_degrees(10, 5, 80), Pose.from_degrees(160, 20, -70), 240.0
DESIGN = np.array([[0.0, 0.0], [60.0, 90.0], [150.0, 110.0], [220.0, 40.0]])


@pytest.fixture(scope="module")
def cbs_target():
    return cbs.solve(DESIGN, start_heading=math.radians(80), end_heading=math.radians(-60))


@pytest.fixture(scope="module")
def cbs_fit(cbs_target):
    return fit_target(cbs_target, radius=0.4, yield_strain=0.01)


def moved(c: Curve, angle: float, dx: float, dy: float) -> Curve:
    co, si = math.cos(angle), math.sin(angle)
    return Curve(
        s=c.s, x=dx + co * c.x - si * c.y, y=dy + si * c.x + co * c.y, heading=c.heading + angle, curvature=c.curvature
    )


def matched_sse(target: Curve, shape: Curve, samples: int = 201) -> float:
    """Sum of squared distances at equal normalised arc lengths (the fit's objective)."""
    u = np.linspace(0.0, 1.0, samples)
    tx, ty, _, _ = target.at(target.s[0] + u * target.length)
    wx, wy, _, _ = shape.at(u * shape.length)
    return float(np.sum((tx - wx) ** 2 + (ty - wy) ** 2))


def point_to_polyline(points, poly):
    """Exact distance from each point to a polyline (all segments, vectorised)."""
    a, b = poly[:-1], poly[1:]
    d = b - a
    t = np.clip(np.einsum("pij,ij->pi", points[:, None, :] - a[None], d) / np.einsum("ij,ij->i", d, d), 0, 1)
    foot = a[None] + t[..., None] * d[None]
    return np.min(np.hypot(*(points[:, None, :] - foot).transpose(2, 0, 1)), axis=1)


@pytest.mark.parametrize("length", [None, L])
def test_an_equilibrium_target_is_recovered(length):
    target = gnb.solve(P0, P1, L)
    fit = fit_target(target, length)
    assert fit.length_free == (length is None)
    assert fit.length == pytest.approx(L, abs=1e-5)
    for got, want in ((fit.start, P0), (fit.end, P1)):
        assert [got.x, got.y] == pytest.approx([want.x, want.y], abs=1e-5)
        assert math.remainder(got.heading - want.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-7)
    assert fit.max_deviation < 1e-5 and fit.rms_deviation < 1e-5
    assert fit.shape.stable


def test_a_shooting_equilibrium_is_recovered():
    # the target is the Kirchhoff rod integrated by DOP853 from chosen base costates
    # (EI = 1, L = 200: m0 = 3 / L, n = (-20, 10) / L²), not a GNB shape
    s = np.linspace(0.0, 200.0, 801)
    sol = rod_shooting.integrate((5.0, -3.0, math.radians(60)), (3 / 200, -20 / 200**2, 10 / 200**2), 200.0, dense_s=s)
    x, y, th, m = sol.y[:4]
    target = Curve(s=s, x=x, y=y, heading=th, curvature=m)
    fit = fit_target(target)
    assert fit.length == pytest.approx(200.0, abs=1e-5)
    assert [fit.start.x, fit.start.y, fit.start.heading] == pytest.approx([5.0, -3.0, math.radians(60)], abs=1e-5)
    assert [fit.end.x, fit.end.y, fit.end.heading] == pytest.approx([x[-1], y[-1], th[-1]], abs=1e-5)
    # costates: n in the start frame (rotated by -60 deg)
    c, si = math.cos(math.radians(60)), math.sin(math.radians(60))
    assert fit.costates == pytest.approx([3.0, c * -20 + si * 10, -si * -20 + c * 10], abs=1e-4)
    assert fit.max_deviation < 1e-5


def test_cbs_target_fit_reports_its_deviation(cbs_target, cbs_fit):
    fit = cbs_fit
    # the CBS is no single elastica: a small but non-zero deviation, recomputed independently
    # (exact point-to-polyline distances; polyline chord error κh²/8 < 1e-3 mm)
    dense_t = np.column_stack(cbs_target.at(np.linspace(0, cbs_target.length, 801))[:2])
    dense_w = np.column_stack(fit.shape.at(np.linspace(0, fit.length, 801))[:2])
    hausdorff = max(point_to_polyline(dense_t, dense_w).max(), point_to_polyline(dense_w, dense_t).max())
    assert 0.5 < fit.max_deviation < 0.02 * cbs_target.length
    assert fit.max_deviation == pytest.approx(hausdorff, rel=1e-3)
    assert fit.rms_deviation == pytest.approx(math.sqrt(matched_sse(cbs_target, fit.shape) / 201), rel=1e-3)
    # the fitted wire is an equilibrium between its poses, by the shooting reference
    gap, sol = ref.shooting_check(fit.shape, 1.0)
    assert gap < 1e-6 * fit.length and sol.stable
    assert fit.shape.elastic


def test_cbs_fit_is_a_least_squares_minimum(cbs_target, cbs_fit):
    fit = cbs_fit
    best = matched_sse(cbs_target, fit.shape)
    # naive choice: the target's own end poses and length
    naive = gnb.solve(cbs_target.start, cbs_target.end, cbs_target.length)
    assert matched_sse(cbs_target, naive) > 2 * best
    for k, delta in enumerate([0.5, 0.5, 0.005, 0.5, 0.5, 0.005, 0.5]):
        for sign in (1, -1):
            p = [fit.start.x, fit.start.y, fit.start.heading, fit.end.x, fit.end.y, fit.end.heading, fit.length]
            p[k] += sign * delta
            w = gnb.solve(Pose(*p[:3]), Pose(*p[3:6]), p[6], guess=fit.shape)
            assert matched_sse(cbs_target, w) > best


def test_fixed_length_is_kept(cbs_target, cbs_fit):
    fit = fit_target(cbs_target, 280.0)
    assert fit.length == 280.0 and fit.shape.length == pytest.approx(280.0)
    assert fit.rms_deviation > cbs_fit.rms_deviation


@settings(max_examples=4)
@given(st.floats(-math.pi, math.pi), st.floats(-500, 500), st.floats(-500, 500))
def test_rigid_motion_moves_the_fit(cbs_target, cbs_fit, angle, dx, dy):
    fit = fit_target(moved(cbs_target, angle, dx, dy))
    co, si = math.cos(angle), math.sin(angle)
    for got, want in ((fit.start, cbs_fit.start), (fit.end, cbs_fit.end)):
        assert got.x == pytest.approx(dx + co * want.x - si * want.y, abs=1e-6)
        assert got.y == pytest.approx(dy + si * want.x + co * want.y, abs=1e-6)
        assert math.remainder(got.heading - want.heading - angle, 2 * math.pi) == pytest.approx(0.0, abs=1e-8)
    assert fit.length == pytest.approx(cbs_fit.length, abs=1e-6)
    assert fit.max_deviation == pytest.approx(cbs_fit.max_deviation, rel=1e-5)


def test_bad_targets():
    closed = cbs.solve(np.array([[0, 0], [100, 0], [100, 100], [0, 100]], float), closed=True)
    with pytest.raises(ValueError, match="open curve"):
        fit_target(closed)
    with pytest.raises(ValueError, match="length must be a finite positive"):
        fit_target(gnb.solve(P0, P1, L), -3.0)


def test_write_fit(tmp_path, cbs_fit):
    files = write_fit(cbs_fit, tmp_path)
    assert {f.name for f in files} == {"target_fit.csv", "target_fit.png", "target_fit.json"}
    report = json.loads((tmp_path / "target_fit.json").read_text())
    assert report["max_deviation_mm"] == pytest.approx(cbs_fit.max_deviation)
    assert report["end"][2] == pytest.approx(math.degrees(cbs_fit.end.heading))
    data = np.genfromtxt(tmp_path / "target_fit.csv", delimiter=",", names=True)
    assert np.allclose(data["x_mm"], cbs_fit.shape.x)


def test_fit_for_the_demo_cell():
    from planner.config import builtin_config_dir, load_config
    from planner.errors import InfeasibleError
    from planner.jobs.wire._target import fit_for_cell

    config = load_config(builtin_config_dir() / "wire_cell.toml")
    # the demo start shape moved a little: recovered with the cell's fixed length
    target = gnb.solve(Pose.from_degrees(10, 5, 85), Pose.from_degrees(150, 10, -95), config.wire.length)
    fit = fit_for_cell(config, target)
    assert fit.length == config.wire.length and fit.max_deviation < 1e-5
    assert fit.shape.elastic and fit.shape.stable
    # far outside the arms' reach
    with pytest.raises(InfeasibleError, match="cannot hold the fitted gripper pose"):
        fit_for_cell(config, moved(target, 0.0, 0.0, 400.0))
