"""``wireplan run configs/hotblade_cell.toml`` on the simulated cell: the shipped example's cut,
simulated in MuJoCo, against its planned cut surface (the issue's bound: 0.5 mm, four times
better than the ±2 mm of industrial robotic hot-wire and hot-blade parts)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from planner.cli import main
from planner.config import builtin_config_dir, load_config

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]


@pytest.fixture(scope="module")
def shipped_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hotblade") / "run"
    assert main(["run", "hotblade_cell", "--out", str(out), "--json"]) == 0
    return out, json.loads((out / "run.json").read_text())


def test_the_simulated_cut_follows_the_planned_cut_surface(shipped_run):
    out, facts = shipped_run
    shape = facts["shape"]
    assert facts["stream"]["ended"] == "completed"
    assert shape["sim_vs_plan_max_mm"] <= 0.5
    # the design's own deviation bounds what the simulated cut can reach: within the plan's and its error
    plan_max = facts["plan"]["max_deviation_mm"]
    assert shape["sim_max_deviation_mm"] <= plan_max + shape["sim_vs_plan_max_mm"] + 1e-9
    # the sections cover the block from face to face (every 0.5 mm of feed at most)
    depth = load_config(builtin_config_dir() / "hotblade_cell.toml").block.size[2]
    assert shape["sim_sections"] >= depth / 0.5 * 0.8


def test_the_run_folder_holds_both_cut_surfaces(shipped_run):
    out, facts = shipped_run
    planned = trimesh.load(out / "cut_surface.stl", force="mesh")
    simulated = trimesh.load(out / "sim_cut_surface.stl", force="mesh")
    for mesh in (planned, simulated):
        low, high = mesh.bounds
        assert np.all(low > [-1.0, 0.0, -1.0]) and np.all(high < [201.0, 80.0, 201.0])
    # both span the block's depth, the simulated one from the samples cutting it
    assert planned.bounds[0][2] == pytest.approx(0.0, abs=1e-6) and planned.bounds[1][2] == pytest.approx(200.0)
    assert simulated.bounds[0][2] < 1.0 and simulated.bounds[1][2] > 199.0
    assert {"sim_cut_surface.stl", "cut_surface.stl", "sim_vs_plan.png"} <= {p.split("/")[-1] for p in facts["files"]}
