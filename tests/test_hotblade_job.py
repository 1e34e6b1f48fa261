"""The hot-blade job end to end: planning a design, the cut it predicts, the files, the motion.

References built by the tests themselves (tests/hotblade_cells.py): a *cuttable* design (GNB
blades between smoothly varying end poses, offset by half the kerf toward the part), which the
job must recover to 1e-3 mm; an elliptical sheet no elastica follows, whose reported deviation
must be the distance between the written ``cut_surface.stl`` and the design file measured by
brute force over every triangle.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import hotblade_cells as hc
import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from planner.cli import main
from planner.config import load_config_text
from planner.errors import ConfigError, InfeasibleError
from planner.jobs import job_for
from planner.jobs.hotblade import plan_hotblade, write_plan
from planner.jobs.hotblade import summary as hotblade_summary

DEPTH = 10.0


@pytest.fixture(scope="module")
def cuttable(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cuttable")
    design = hc.cuttable_design(folder / "design.stl", DEPTH)
    config = load_config_text(hc.cell_text(design, depth=DEPTH), str(folder / "cell.toml"))
    return config, plan_hotblade(config)


@pytest.fixture(scope="module")
def elliptical(tmp_path_factory):
    folder = tmp_path_factory.mktemp("elliptical")
    design = hc.elliptical_design(folder / "design.stl", 4.0, points=201)
    config = load_config_text(hc.cell_text(design, depth=4.0, tolerance=5.0), str(folder / "cell.toml"))
    plan = plan_hotblade(config)
    return design, plan, write_plan(plan, folder / "out")


def test_the_job_is_in_the_registry(cuttable):
    config, plan = cuttable
    assert job_for(config).kind == "hotblade" and job_for(config).simulated_wire(plan) is plan.stations[0].shape


def test_a_cuttable_design_is_recovered_to_a_micrometre(cuttable):
    _, plan = cuttable
    assert len(plan.stations) == 11 and len(plan.sections) == 21  # a section between every two stations
    assert plan.deviation.max_mm <= 1e-3
    assert max(st.fit.max_deviation for st in plan.stations) <= 1e-5  # the blade on its target
    assert max(c.max_deviation for c in plan.sections if c.station is None) <= 1e-3  # between stations too


def test_the_end_poses_vary_continuously_along_the_feed(cuttable):
    _, plan = cuttable
    for a, b in zip(plan.stations, plan.stations[1:]):
        # as far as the design's own end poses move (the blade may slide along itself: +0.05 mm)
        (la, ra), (lb, rb) = hc.cuttable_poses(a.feed), hc.cuttable_poses(b.feed)
        assert a.left.distance_to(b.left) < la.distance_to(lb) + 0.05
        assert a.right.distance_to(b.right) < ra.distance_to(rb) + 0.05
        turn = max(abs(a.left.heading - b.left.heading), abs(a.right.heading - b.right.heading))
        assert turn < math.radians(0.5)
    margins = [st.stability_margin for st in plan.stations]
    assert min(margins) > 0.0 and all(st.shape.elastic for st in plan.stations)


def test_the_motion_moves_seven_joints_within_their_limits_and_the_feed_cap(cuttable):
    config, plan = cuttable
    traj, feed = plan.trajectory, config.feed
    assert traj.joint_names == tuple(j.name for j in config.joints) and traj.dof == 7
    lower = np.array([j.lower for j in config.joints])
    upper = np.array([j.upper for j in config.joints])
    speed = np.array([j.max_velocity for j in config.joints])
    assert np.all(traj.q >= lower - 1e-12) and np.all(traj.q <= upper + 1e-12)
    assert np.all(np.abs(traj.qd) <= speed * (1 + 1e-9))
    slide = feed.to_slide(traj.q[:, -1])
    assert slide[0] == pytest.approx(-config.job.approach) and slide[-1] == pytest.approx(DEPTH + config.job.approach)
    assert np.max(np.abs(feed.to_slide(traj.qd[:, -1]))) <= config.job.feed_speed * (1 + 1e-6)
    times = [st.time for st in plan.stations]
    assert all(b > a for a, b in zip(times, times[1:]))
    # the servo-load compensation moves the arms' commands only, never the feed's
    commands = np.array([st.command for st in plan.stations])
    where = np.array([st.q for st in plan.stations])
    assert np.all(commands[:, -1] == where[:, -1]) and np.max(np.abs(commands[:, :6] - where[:, :6])) > 1e-4


def test_the_reported_deviation_is_the_distance_between_the_written_meshes(elliptical):
    design_file, plan, files = elliptical
    names = {Path(f).name for f in files}
    assert {"cut_surface.stl", "summary.json", "cut_deviation.png", "stations.png", "along_feed.png"} <= names
    cut = trimesh.load(next(f for f in files if Path(f).name == "cut_surface.stl"), force="mesh")
    design = trimesh.load(design_file, force="mesh")
    facts = json.loads(next(Path(f) for f in files if Path(f).name == "summary.json").read_text())
    assert 0.005 < facts["max_deviation_mm"] < 5.0  # no elastica follows an ellipse (the recovery bound: 1e-3)
    # at every vertex and edge midpoint of the STL (float32), by brute force over every triangle of the design file
    vertices = np.asarray(cut.vertices)
    points = np.vstack([vertices, vertices[np.asarray(cut.edges_unique)].mean(axis=1)])
    independent = hc.point_mesh_distance(design, points)
    assert independent.max() == pytest.approx(facts["max_deviation_mm"], abs=1e-4)
    assert np.linalg.norm(points[np.argmax(independent)] - facts["worst_at_mm"]) < 1.0
    # vertex by vertex (the STL's vertices matched to the plan's mesh's)
    _, match = cKDTree(np.asarray(plan.cut.vertices)).query(vertices)
    assert np.max(np.abs(independent[: len(vertices)] - plan.deviation.vertex_mm[match])) < 1e-4
    assert 0.0 < facts["rms_deviation_mm"] < facts["max_deviation_mm"]


def test_a_design_out_of_tolerance_is_refused_naming_the_stations(tmp_path, capsys):
    design = hc.elliptical_design(tmp_path / "design.stl", 4.0, points=201)
    cell = tmp_path / "cell.toml"
    cell.write_text(hc.cell_text(design, depth=4.0, tolerance=0.005))
    out = tmp_path / "out"
    assert main(["plan", str(cell), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]  # after the progress lines
    assert "cannot be cut within its tolerance of 0.005 mm" in err and "stations 0–4" in err
    assert not out.exists()
    config = load_config_text(cell.read_text(), str(cell))
    with pytest.raises(InfeasibleError, match=r"stations 0–4 \(of 0–4"):
        plan_hotblade(config)


def test_plan_json_carries_the_deviation_and_the_report_holds_the_cut_surface(cuttable, tmp_path, capsys):
    config, _ = cuttable
    cell = tmp_path / "cell.toml"
    cell.write_text(hc.cell_text(config.job.design, depth=DEPTH))
    assert main(["plan", str(cell), "--out", str(tmp_path / "out"), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert facts["job"] == "hotblade" and facts["max_deviation_mm"] <= 1e-3 and facts["rms_deviation_mm"] >= 0.0
    assert (tmp_path / "out" / "cut_surface.stl").is_file() and facts["hotblade"]["stations"] == 11
    loaded = trimesh.load(tmp_path / "out" / "cut_surface.stl", force="mesh")
    assert len(loaded.faces) > 0 and np.all(loaded.bounds[0] >= [-1e-3, 0.0, -1e-3])


def test_the_summary_reports_strain_stability_and_the_feed(cuttable):
    config, plan = cuttable
    facts = hotblade_summary(plan)
    h = facts["hotblade"]
    assert h["strain_ratio"] == pytest.approx(h["max_strain"] / config.hotblade.yield_strain)
    assert h["min_stability_margin"] == min(st.stability_margin for st in plan.stations) > 0
    assert 0 < h["peak_feed_speed_mm_s"] <= config.job.feed_speed * (1 + 1e-6)
    assert facts["max_deviation_mm"] == plan.deviation.max_mm


def test_stations_of_design_points_are_lofted_and_cut(tmp_path):
    feeds = np.array([0.0, 5.0, DEPTH])
    rows = hc.cuttable_rows(feeds, points=9)
    stations = "\n".join(
        f"[[job.station]]\nfeed = {float(f)!r}\npoints = {[[float(x), float(y)] for x, y in row]}\n"
        for f, row in zip(feeds, rows)
    )
    config = load_config_text(hc.cell_text(None, depth=DEPTH, tolerance=1.0, extra_job=stations), "<stations>")
    plan = plan_hotblade(config)
    assert len(plan.stations) == 11 and plan.deviation.max_mm < 1.0


@pytest.mark.parametrize(
    "change, key, fragment",
    [
        (("thickness = 0.5", "thickness = 20.0"), "hotblade.thickness", "less than the width"),
        (("kerf = 0.5", "kerf = -1.0"), "hotblade.kerf", "at least 0"),
        (('part_side = "right"', 'part_side = "up"'), "block.part_side", "one of"),
        (("size = [200.0, 80.0, 10.0]", "size = [200.0, 80.0]"), "block.size", "array of 3"),
        (("feed_speed = 8.0", "feed_speed = 80.0"), "job.feed_speed", "max_velocity"),
        (("approach = 2.0", "approach = 50.0"), "feed.min", "must cover the cut"),
        (("tolerance = 0.5", "tolerance = 0.0"), "job.tolerance", "positive"),
        (("feed_step = 1.0", "feed_step = 1.0\ncolour = 1"), "job.colour", "not a known key"),
        (
            ("poissons_ratio = 0.29", "poissons_ratio = 0.29\nshear_modulus = 77000.0"),
            "hotblade.poissons_ratio",
            "not both",
        ),
        (("poissons_ratio = 0.29", "poissons_ratio = 0.5"), "hotblade.poissons_ratio", "below 0.5"),
        (("poissons_ratio = 0.29", "shear_modulus = 60000.0"), "hotblade.shear_modulus", "G > E/3"),
        (("poissons_ratio = 0.29", "shear_modulus = -1.0"), "hotblade.shear_modulus", "positive"),
    ],
)
def test_hotblade_config_errors_are_one_line_naming_the_key(cuttable, change, key, fragment):
    config, _ = cuttable
    text = hc.cell_text(config.job.design, depth=DEPTH).replace(*change)
    with pytest.raises(ConfigError) as info:
        load_config_text(text, "cell.toml")
    assert info.value.key == key and fragment in str(info.value) and "\n" not in str(info.value)


def test_the_design_must_be_a_mesh_file_or_stations_spanning_the_block(tmp_path):
    with pytest.raises(ConfigError, match=r"\[job.design\] .*no such file"):
        load_config_text(hc.cell_text(tmp_path / "missing.stl"), "cell.toml")
    with pytest.raises(ConfigError, match=r"\[job.design\] .*either a mesh file"):
        load_config_text(hc.cell_text(None), "cell.toml")
    short = "".join(f"[[job.station]]\nfeed = {f}\npoints = [[0.0, 30.0], [200.0, 30.0]]\n" for f in (0.0, 5.0))
    with pytest.raises(ConfigError, match=r"\[job.station\] the stations must span the block"):
        load_config_text(hc.cell_text(None, extra_job=short), "cell.toml")


@pytest.mark.emulator
@pytest.mark.slow
def test_run_streams_seven_servos_to_the_emulator(cuttable, tmp_path, capsys):
    config, _ = cuttable
    cell = tmp_path / "cell.toml"
    cell.write_text(hc.cell_text(config.job.design, depth=DEPTH))
    out = tmp_path / "run"
    assert main(["run", str(cell), "--driver", "dynamixel", "--port", "emulator", "--out", str(out), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    stream = facts["stream"]
    assert stream["ended"] == "completed" and set(stream["max_tracking_error_rad"]) == {j.name for j in config.joints}
    assert facts["plan"]["max_deviation_mm"] <= 1e-3 and (out / "cut_surface.stl").is_file()
    log = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1)
    feed = config.feed
    # the feed servo (extended position mode) took the block from before its face to past its far side
    column = (out / "log.csv").read_text().splitlines()[0].split(",").index("meas_feed")
    measured = feed.to_slide(log[:, column])
    assert measured.min() < 0.0 and measured.max() > DEPTH
