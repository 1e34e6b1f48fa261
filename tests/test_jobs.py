"""planner.jobs and `wireplan plan`: both job kinds planned, written and summarised alike."""

import io
import json

import numpy as np
import pytest

from planner import jobs
from planner.cli import main
from planner.config import builtin_config_dir, load_config
from planner.errors import ConfigError
from planner.progress import StderrProgress


@pytest.fixture(scope="module", params=["blade_cell", "wire_cell"])
def planned(request):
    config = load_config(builtin_config_dir() / f"{request.param}.toml")
    return config, jobs.plan(config)


def test_plan_respects_limits_and_rests_at_both_ends(planned):
    config, plan = planned
    traj = plan.trajectory
    assert traj.joint_names == tuple(j.name for j in config.joints)
    dt = 1.0 / traj.rate_hz
    v = np.diff(traj.q, axis=0) / dt  # independent of the planner's qd
    vmax = np.array([j.max_velocity for j in config.joints])
    assert np.all(np.abs(v) <= vmax * (1 + 1e-6))
    lower = np.array([j.lower for j in config.joints])
    upper = np.array([j.upper for j in config.joints])
    assert np.all(traj.q >= lower) and np.all(traj.q <= upper)
    assert np.allclose(traj.qd[[0, -1]], 0.0, atol=1e-9)
    assert traj.duration <= 20.0 + 1e-9  # the demo jobs stay short


def test_write_and_summary_agree(planned, tmp_path):
    config, plan = planned
    files = jobs.write_plan(config, plan, tmp_path)
    assert all(f.exists() and f.stat().st_size > 0 for f in files)
    names = {f.name for f in files}
    assert {"trajectory.csv", "trajectory.json", "summary.json"} <= names
    assert any(n.endswith(".png") for n in names)
    s = jobs.summary(config, plan, files)
    assert s["job"] == config.job_kind and s["samples"] == len(plan.trajectory)
    assert s["duration_s"] == pytest.approx(plan.trajectory.duration)
    for j, joint in zip(s["joints"], config.joints):
        assert j["peak_velocity_rad_s"] <= joint.max_velocity * (1 + 1e-6)
    text = jobs.format_summary(s)
    assert config.name in text and "trajectory.csv" in text


def test_cli_plan_json(tmp_path, capsys):
    assert main(["plan", "blade_cell", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["job"] == "blade" and all((tmp_path / "trajectory.csv").exists() for _ in [0])


def test_progress_printer_lines_without_a_terminal():
    out = io.StringIO()
    progress = StderrProgress(out, step=0.5)
    for k in range(11):
        progress("equilibria", k / 10)
    progress("timing", 1.0)
    lines = out.getvalue().splitlines()
    assert lines == [
        "wireplan: equilibria   0.0 %",
        "wireplan: equilibria  50.0 %",
        "wireplan: equilibria 100.0 %",
        "wireplan: timing 100.0 %",
    ]
    with pytest.raises(ValueError):
        StderrProgress(out, step=0.0)


def test_unknown_job_kind_is_refused():
    config = load_config(builtin_config_dir() / "blade_cell.toml")
    import dataclasses

    with pytest.raises(ConfigError, match="unknown job kind 'paint'; expected one of 'wire', 'blade'"):
        jobs.job_for(dataclasses.replace(config, job_kind="paint"))
