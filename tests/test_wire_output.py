"""planner.jobs.wire.write_plan / summary: the files of a wire plan read back, and the summary
shaped like planner.jobs.blade's (the lead's jobs module treats both alike)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from planner.config import builtin_config_dir, load_config
from planner.jobs import wire
from planner.motion.trajectory import JointTrajectory

CONFIG = builtin_config_dir() / "wire_cell.toml"
# the keys planner.jobs.blade.summary shares with every job summary, and its per-joint entries
COMMON = {"job", "cell", "duration_s", "samples", "rate_hz", "joints", "files"}
JOINT = {
    "name",
    "peak_velocity_rad_s",
    "max_velocity_rad_s",
    "peak_acceleration_rad_s2",
    "max_acceleration_rad_s2",
    "min_position_rad",
    "max_position_rad",
    "lower_limit_rad",
    "upper_limit_rad",
}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    plan = wire.plan_wire(load_config(CONFIG))
    out = tmp_path_factory.mktemp("wire_plan")
    return plan, out, wire.write_plan(plan, out)


def test_files_are_written(written):
    _, out, files = written
    names = {f.name for f in files}
    assert names == {
        "trajectory.csv",
        "trajectory.json",
        "wire_shapes.csv",
        "grippers.csv",
        "shapes.png",
        "curvature.png",
        "joints.png",
        "summary.json",
    }
    for f in files:
        assert f.parent == out and f.stat().st_size > 0
    for png in ("shapes.png", "curvature.png", "joints.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_trajectory_and_shapes_read_back(written):
    plan, out, _ = written
    traj = JointTrajectory.from_json(out / "trajectory.json")
    assert np.allclose(traj.q, plan.trajectory.q) and traj.joint_names == plan.trajectory.joint_names
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == len(plan.trajectory) + 1
    data = np.genfromtxt(out / "wire_shapes.csv", delimiter=",", names=True)
    for st in (plan.steps[0], plan.steps[len(plan.steps) // 2], plan.steps[-1]):
        sel = data["step"] == st.index
        assert np.allclose(data["x_mm"][sel], st.shape.x, atol=1e-7)
        assert np.allclose(data["curvature_per_mm"][sel], st.shape.curvature, rtol=1e-8, atol=1e-12)
        assert np.allclose(data["time_s"][sel], st.time)
    grip = np.genfromtxt(out / "grippers.csv", delimiter=",", names=True)
    assert len(grip) == len(plan.steps)
    assert np.allclose(grip["right_heading_rad"], [st.right.heading for st in plan.steps])
    assert np.allclose(grip["q_right_wrist_rad"], [st.q[5] for st in plan.steps])
    assert np.allclose(grip["command_left_elbow_rad"], [st.command[1] for st in plan.steps])
    assert np.allclose(grip["max_strain"], [st.max_strain for st in plan.steps])


def test_summary_shape_and_numbers(written):
    plan, out, files = written
    s = json.loads((out / "summary.json").read_text())
    assert COMMON <= set(s) and s["job"] == "wire" and s["cell"] == "wire_cell"
    assert s["files"] == [str(f) for f in files]
    assert s["duration_s"] == pytest.approx(plan.trajectory.duration) and s["samples"] == len(plan.trajectory)
    assert len(s["joints"]) == 6
    joints = plan.config.joints
    for entry, spec, j in zip(s["joints"], joints, range(6)):
        assert set(entry) == JOINT and entry["name"] == spec.name
        assert entry["peak_velocity_rad_s"] == pytest.approx(np.max(np.abs(plan.trajectory.qd[:, j])))
        assert entry["peak_velocity_rad_s"] <= entry["max_velocity_rad_s"] == pytest.approx(spec.max_velocity)
        assert entry["peak_acceleration_rad_s2"] <= entry["max_acceleration_rad_s2"]
        assert (
            entry["lower_limit_rad"]
            <= entry["min_position_rad"]
            <= entry["max_position_rad"]
            <= entry["upper_limit_rad"]
        )
    facts = s["wire"]
    assert facts["steps"] == plan.config.job.steps and facts["method"] == plan.method
    strains = [float(np.max(np.abs(st.shape.curvature))) * plan.config.wire.radius for st in plan.steps]
    assert facts["max_strain"] == pytest.approx(max(strains)) and facts["max_strain"] <= facts["yield_strain"]
    assert facts["min_stability_margin"] > 0
    assert facts["servo_compensation"] is True and facts["servo_lead_ms"] > 0
    assert facts["servo_correction_max_deg"] == pytest.approx(
        np.degrees(max(np.max(np.abs(st.command - st.q)) for st in plan.steps))
    )
    # elastic energy ½ EI ∫κ² ds, by the trapezoidal rule on the samples
    EI = plan.config.wire.bending_stiffness
    energies = [0.5 * EI * np.trapezoid(st.shape.curvature**2, st.shape.s) for st in plan.steps]
    assert facts["max_elastic_energy_Nmm"] == pytest.approx(max(energies), rel=1e-4)
    assert s["report"]["timing_s"]["total"] > 0
    assert wire.summary(plan)["files"] == []
