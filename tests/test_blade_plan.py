"""planner.jobs.blade: the demo cut, checked independently (finite differences, forward kinematics
against the contour), and clear failures before anything is written."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from planner.config import builtin_config_dir, load_config, load_config_text
from planner.errors import ConfigError, InfeasibleError
from planner.jobs import blade
from planner.motion.kinematics import UnreachableError
from planner.motion.trajectory import JointTrajectory

CONFIG = builtin_config_dir() / "blade_cell.toml"


@pytest.fixture(scope="module")
def plan():
    return blade.plan_blade(load_config(CONFIG))


def edited(old: str, new: str):
    text = CONFIG.read_text(encoding="utf-8")
    assert old in text
    return load_config_text(text.replace(old, new), "edited_blade_cell.toml")


def dense_contour(plan):
    """The contour as a dense polyline, resampled independently of planner.motion.path."""
    c = plan.contour.resample(step=0.05)
    return np.column_stack([c.x, c.y]), c.heading


def distance_to(points, poly):
    tree = cKDTree(poly)
    _, k = tree.query(points)
    best = np.full(len(points), np.inf)
    for a in (np.clip(k - 1, 0, len(poly) - 2), np.clip(k, 0, len(poly) - 2)):
        p0, d = poly[a], poly[a + 1] - poly[a]
        u = np.clip(np.einsum("ij,ij->i", points - p0, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        best = np.minimum(best, np.hypot(*(points - p0 - u[:, None] * d).T))
    return best, k


def test_joint_limits_by_finite_differences_and_rest(plan):
    traj, spec = plan.trajectory, plan.config.arms[0]
    dt = 1.0 / traj.rate_hz
    v = np.diff(traj.q, axis=0) / dt
    a = np.diff(traj.q, 2, axis=0) / dt**2
    assert np.all(np.abs(v) <= spec.max_velocity * (1 + 1e-9))
    assert np.all(np.abs(a) <= spec.max_acceleration * (1 + 1e-6))
    assert np.all(traj.q >= spec.lower) and np.all(traj.q <= spec.upper)
    assert np.all(traj.qd[0] == 0) and np.all(traj.qd[-1] == 0)
    assert np.max(np.abs(traj.q[1] - traj.q[0])) < 0.5 * spec.max_acceleration.max() * dt**2 * (1 + 1e-9)
    assert traj.duration < 20.0


def test_tool_follows_the_contour_tangentially_at_feed(plan):
    job = plan.config.job
    traj = plan.trajectory
    tool = plan.arm.fk(traj.q)
    # which samples are on the contour: by the forward kinematics' distance along the path
    poly, heading = dense_contour(plan)
    dist, k = distance_to(tool[:, :2], poly)
    on = (k > 0) & (k < len(poly) - 1)
    assert on.sum() > 0.8 * len(traj)
    assert np.max(dist[on]) <= job.max_chord_error
    herr = np.remainder(tool[on, 2] - heading[k[on]] + math.pi, 2 * math.pi) - math.pi
    assert np.max(np.abs(herr)) <= job.max_chord_error / plan.config.blade.length + 2e-3  # + grid of the check
    # feed speed from finite differences of the tool positions, on the contour
    speed = np.hypot(*np.diff(tool[:, :2], axis=0).T) * traj.rate_hz
    mid = on[1:] & on[:-1]
    # The planner caps the tool point's true speed |J q̇| all along every interval of its grid; a
    # finite difference (chord over one period) is at most the mean true speed over it. 1e-6
    # allows for round-off and for the speed's variation between the points where the planner
    # evaluates it. (Capping the path parameter's speed instead overshoots by 1.3e-3: between
    # the poses, the joint spline's tool point runs up to 1.0014 mm per mm of the parameter.)
    assert np.max(speed[mid]) <= job.feed_speed * (1 + 1e-6), np.max(speed[mid])
    assert np.median(speed[mid]) == pytest.approx(job.feed_speed, rel=1e-3)


def test_leads_are_straight_along_the_end_headings(plan):
    job, c = plan.config.job, plan.contour
    tool = plan.arm.fk(plan.trajectory.q)[:, :2]
    h0, h1 = job.start_heading, job.end_heading
    start = np.array([c.x[0], c.y[0]]) - job.lead_in * np.array([math.cos(h0), math.sin(h0)])
    np.testing.assert_allclose(tool[0], start, atol=1e-6)
    end = np.array([c.x[-1], c.y[-1]]) + job.lead_out * np.array([math.cos(h1), math.sin(h1)])
    np.testing.assert_allclose(tool[-1], end, atol=1e-6)
    n0 = np.array([-math.sin(h0), math.cos(h0)])
    rel = tool - start
    along = rel @ np.array([math.cos(h0), math.sin(h0)])
    first_half = np.arange(len(tool)) < len(tool) // 2
    lead = (along > 0.5) & (along < job.lead_in - 0.5) & first_half
    assert lead.sum() > 3
    assert np.max(np.abs(rel[lead] @ n0)) <= job.max_chord_error


def test_lead_heading_blend_is_c1_at_the_junction():
    h, k, L = 0.4, 0.03, 15.0
    eps = 1e-6
    assert blade.lead_heading(np.array([0.0]), h, k, L)[0] == h
    slope_in = (blade.lead_heading(np.array([0.0]), h, k, L) - blade.lead_heading(np.array([-eps]), h, k, L)) / eps
    slope_out = (blade.lead_heading(np.array([eps]), h, k, L) - blade.lead_heading(np.array([0.0]), h, k, L)) / eps
    assert slope_in[0] == pytest.approx(k, rel=1e-4) and slope_out[0] == pytest.approx(k, rel=1e-4)
    far = (blade.lead_heading(np.array([-L + eps]), h, k, L) - blade.lead_heading(np.array([-L]), h, k, L)) / eps
    assert abs(far[0]) < 1e-5  # stops turning at the lead's far end
    assert blade.lead_heading(np.array([-L]), h, k, L)[0] == pytest.approx(h - k * L / 2)


def test_chord_bound_and_report(plan):
    rep = plan.report
    assert rep["poses"]["max_chord_bound_mm"] <= plan.config.job.max_chord_error
    assert rep["followed_path"]["max_deviation_mm"] <= plan.config.job.max_chord_error
    assert rep["feed"]["fraction_of_contour_samples_at_feed"] > 0.95
    s = blade.summary(plan)
    assert s["samples"] == len(plan.trajectory) and s["duration_s"] == plan.trajectory.duration
    for j in s["joints"]:
        assert j["peak_velocity_rad_s"] <= j["max_velocity_rad_s"]
        assert j["peak_acceleration_rad_s2"] <= j["max_acceleration_rad_s2"]


def test_write_plan(plan, tmp_path):
    files = blade.write_plan(plan, tmp_path / "out")
    names = {f.name for f in files}
    assert names == {
        "trajectory.csv",
        "trajectory.json",
        "contour.csv",
        "poses.csv",
        "path.png",
        "curvature.png",
        "joints.png",
        "summary.json",
    }
    assert all(f.exists() and f.stat().st_size > 0 for f in files)
    back = JointTrajectory.from_json(tmp_path / "out" / "trajectory.json")
    np.testing.assert_array_equal(back.q, plan.trajectory.q)
    contour = np.loadtxt(tmp_path / "out" / "contour.csv", delimiter=",", skiprows=1)
    assert contour.shape == (len(plan.contour.s), 5)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["files"][-1].endswith("summary.json") and summary["samples"] == len(plan.trajectory)


def test_progress_is_reported():
    seen = []
    blade.plan_blade(load_config(CONFIG), progress=lambda stage, f: seen.append((stage, f)))
    fractions = [f for _, f in seen]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0 and len(seen) >= 4


def test_unreachable_contour_fails_before_anything_is_written(tmp_path):
    cfg = edited("[90.0, 20.0]]", "[400.0, 20.0]]")
    out = tmp_path / "never"
    with pytest.raises(InfeasibleError) as exc:
        blade.write_plan(blade.plan_blade(cfg), out)
    err = exc.value
    assert isinstance(err, UnreachableError) and err.reason == "out of reach"
    assert f"waypoint {err.index}" in str(err) and "on the contour at arc length" in str(err)
    assert not out.exists()


def test_joint_limit_is_named():
    cfg = edited(
        'name = "wrist"\n  servo_id = 3\n  model = "XM430-W350"\n  min = -160.0\n  max = 160.0',
        'name = "wrist"\n  servo_id = 3\n  model = "XM430-W350"\n  min = -60.0\n  max = 160.0',
    )
    with pytest.raises(UnreachableError) as exc:
        blade.plan_blade(cfg)
    assert exc.value.reason == "joint limit" and "wrist" in str(exc.value)


def test_wrong_cell_kinds():
    wire = load_config(builtin_config_dir() / "wire_cell.toml")
    with pytest.raises(ConfigError, match="blade"):
        blade.plan_blade(wire)


def test_two_joint_arm_cannot_hold_the_blade_tangent():
    text = CONFIG.read_text(encoding="utf-8")
    start = text.index('  [[arm.joint]]\n  name = "wrist"')
    end = text.index("[blade]")
    text = text[:start] + text[end:]
    text = text.replace("links = [180.0, 150.0, 50.0]", "links = [180.0, 200.0]")
    cfg = load_config_text(text, "two_joint.toml")
    with pytest.raises(ConfigError, match="at least 3"):
        blade.plan_blade(cfg)
