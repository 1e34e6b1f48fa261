"""JointTrajectory export: CSV and JSON round trips of a parametrised trajectory, bad files."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from planner.motion.timing import JointTrajectory, parametrize


@pytest.fixture(scope="module")
def traj() -> JointTrajectory:
    W = np.cumsum(np.random.default_rng(3).normal(size=(6, 3)), axis=0)
    return parametrize(W, 1.5, 6.0, rate_hz=50.0, joint_names=("shoulder", "elbow", "wrist"))


def assert_same(a: JointTrajectory, b: JointTrajectory) -> None:
    for name in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.joint_names == b.joint_names


def test_csv_round_trip(traj, tmp_path):
    path = traj.to_csv(tmp_path / "traj.csv")
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    # layout read with the csv module, independently of from_csv
    assert rows[0] == [
        "t",
        "q_shoulder",
        "q_elbow",
        "q_wrist",
        "qd_shoulder",
        "qd_elbow",
        "qd_wrist",
        "qdd_shoulder",
        "qdd_elbow",
        "qdd_wrist",
    ]
    assert len(rows) == len(traj) + 1 and float(rows[2][0]) == traj.t[1]
    back = JointTrajectory.from_csv(path)
    assert_same(back, traj)
    assert back.rate_hz == pytest.approx(50.0, rel=1e-12)


def test_json_round_trip(traj, tmp_path):
    path = traj.to_json(tmp_path / "traj.json")
    d = json.loads(path.read_text())
    assert d["rate_hz"] == 50.0 and d["joint_names"] == ["shoulder", "elbow", "wrist"]
    assert np.array(d["q"]).shape == (len(traj), 3)
    back = JointTrajectory.from_json(path)
    assert_same(back, traj)
    assert back.rate_hz == 50.0


def test_bad_csv(tmp_path, traj):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,a,b\n0,1,2\n")
    with pytest.raises(ValueError, match="header"):
        JointTrajectory.from_csv(bad)
    one = JointTrajectory(traj.t[:1], traj.q[:1], traj.qd[:1], traj.qdd[:1], traj.joint_names, 50.0)
    path = one.to_csv(tmp_path / "one.csv")
    with pytest.raises(ValueError, match="rate_hz"):
        JointTrajectory.from_csv(path)
    assert JointTrajectory.from_csv(path, rate_hz=50.0).rate_hz == 50.0
