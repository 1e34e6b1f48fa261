"""The planned jobs streamed to the simulated cell (drivers.base.stream + MujocoDriver), and
what the jobs' evaluations report about them.

Wire job (configs/wire_cell.toml). The plan streams servo commands that make up for the
servos' give under the wire's end loads and their ramp lag (planner.jobs._compensation); the
simulated wire is compared with two references at every planned step (planner.jobs.wire._evaluate,
equal-arc-length distance):

* the GNB shape the planner predicted: within 0.5 mm = 0.2 % of the 240 mm wire
  (measured 0.37 mm, median 0.18 mm; without the lead 1.6 mm, without any compensation
  8 mm, checked below);
* the GNB equilibrium between the clamp poses the *simulation* reached (the wire model
  alone, during the motion): within 0.1 mm.

The driver starts at the first command (as ``wireplan run`` does); the wire's loads settle
the arms at the planned start, exactly as they do on the real servos.

Blade job (configs/blade_cell.toml): the simulated tool point stays within 0.1 mm (the
plan's max_chord_error) of the planned tool path, and the blade within 0.05 rad of tangent.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from drivers.base import stream
from drivers.mujoco import MujocoDriver
from planner.config import load_config
from planner.geometry import Pose
from planner.jobs import job_for
from planner.jobs._compensation import held_equilibrium
from planner.jobs.blade import _evaluate as blade_ev
from planner.jobs.blade import plan_blade
from planner.jobs.wire import _evaluate as wire_ev
from planner.jobs.wire import plan_wire

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
WIRE_MODEL_TOL = 0.1  # mm (0.04 % of L): the wire model during the motion
WIRE_PLAN_TOL = 0.5  # mm (0.2 % of L): against the planner's prediction, servos included
HELD_TOL = 0.1  # mm: after a hold, against the predicted servo-wire equilibrium
REST_TOL = 1e-4  # rad: arms at rest against the prediction
TOOL_PATH_TOL = 0.1  # mm
TOOL_HEADING_TOL = math.radians(0.2)  # the plan allows 0.057° (0.1 mm over the 100 mm blade)


def _evaluation(plan, samples):
    """What ``wireplan run`` reports of a simulated run: the job's evaluation of its errors."""
    job = job_for(plan.config)
    return job.evaluation(plan, samples, job.errors(plan, samples))


def _stream_wire(config):
    plan = plan_wire(config)
    drv = MujocoDriver(config, initial_q=plan.trajectory.q[0], initial_wire=plan.steps[0].shape)
    log = stream(drv, plan.trajectory, config.joints, realtime=False)
    return plan, drv, log


@pytest.fixture(scope="module")
def wire_run():
    config = load_config(ROOT / "configs" / "wire_cell.toml")
    return (config, *_stream_wire(config))


def _hold(drv, q, seconds=0.3):
    drv.open()
    drv.enable()
    drv.send(q)
    for _ in range(round(seconds / 0.01)):
        drv.advance(0.01)
    return drv.samples[-1]


def test_wire_stream_completes_with_one_sample_per_cycle(wire_run):
    _, plan, drv, log = wire_run
    assert log.ended == "completed" and log.cycles == len(plan.trajectory.t)
    assert len(drv.samples) == log.cycles
    assert drv.samples[-1].wire.shape == (drv.options.wire_edges + 1, 2)


def test_started_at_the_first_command_the_arms_rest_at_the_planned_start(wire_run):
    config, plan, _, _ = wire_run
    drv = MujocoDriver(config, initial_q=plan.trajectory.q[0], initial_wire=plan.steps[0].shape, record=False)
    drv.open()
    assert np.max(np.abs(plan.trajectory.q[0] - plan.steps[0].q)) > 10 * REST_TOL  # not where the arms rest
    assert np.max(np.abs(drv.read() - plan.steps[0].q)) < REST_TOL
    assert wire_ev.wire_distance(drv.sample(), plan.steps[0].shape) < HELD_TOL


def test_wire_model_follows_gnb_between_the_simulated_clamps_at_every_step(wire_run):
    _, plan, drv, _ = wire_run
    err = wire_ev.wire_model_errors(plan, drv.samples)
    assert err.shape == (len(plan.steps),)
    assert err.max() < WIRE_MODEL_TOL, f"wire model error {err.max():.4f} mm at step {err.argmax()}"


def test_wire_stays_on_the_planned_shapes(wire_run):
    config, plan, drv, _ = wire_run
    err = wire_ev.wire_shape_errors(plan, drv.samples)
    assert err.shape == (len(plan.steps),)
    assert err.max() < WIRE_PLAN_TOL < 0.01 * config.wire.length, f"{err.max():.3f} mm at step {err.argmax()}"
    # the lead includes half a streaming period (zero-order hold): without it the median is 0.26 mm
    assert np.median(err) < 0.22


def test_held_at_the_last_command_the_arms_rest_at_the_planned_goal(wire_run):
    _, plan, drv, _ = wire_run
    held = _hold(drv, plan.trajectory.q[-1])
    assert np.max(np.abs(held.q - plan.steps[-1].q)) < REST_TOL
    assert wire_ev.wire_distance(held, plan.steps[-1].shape) < HELD_TOL


def test_commanding_the_planned_angles_leaves_the_servos_give(wire_run):
    """Hold the goal's planned joint angles themselves as the command: the arms and the wire
    come to rest where held_equilibrium predicts from the GNB end loads, the tool Jacobians
    and the servo stiffness — millimetres off the plan."""
    config, plan, drv, _ = wire_run
    goal = plan.steps[-1]
    held = _hold(drv, goal.q, 0.8)
    q, shape = held_equilibrium(config, goal.q, goal.shape)
    assert np.max(np.abs(held.q - q)) < REST_TOL
    assert wire_ev.wire_distance(held, shape) < HELD_TOL
    # and that explains the distance to the plan (the same to 0.1 mm)
    on_prediction = dataclasses.replace(held, wire=np.column_stack(shape.at(held.wire_s)[:2]))
    predicted = wire_ev.wire_distance(on_prediction, goal.shape)
    assert wire_ev.wire_distance(held, goal.shape) == pytest.approx(predicted, abs=0.1)
    assert predicted > 5.0  # a real effect, not noise


def test_without_compensation_the_wire_is_millimetres_off(wire_run):
    config, _, _, _ = wire_run
    plain = dataclasses.replace(config, job=dataclasses.replace(config.job, compensate_servo_load=False))
    plan, drv, log = _stream_wire(plain)
    assert log.ended == "completed"
    assert np.array_equal(plan.trajectory.q[0], plan.steps[0].q)
    err = wire_ev.wire_shape_errors(plan, drv.samples)
    assert 5.0 < err.max() < 0.05 * config.wire.length


def test_wire_summary_for_the_cli(wire_run):
    _, plan, drv, _ = wire_run
    s = _evaluation(plan, drv.samples)
    assert s["samples"] == len(drv.samples)
    assert s["wire_model_error_max_mm"] < WIRE_MODEL_TOL
    assert s["wire_shape_error_max_mm"] == pytest.approx(wire_ev.wire_shape_errors(plan, drv.samples).max())
    assert 0 < s["clamp_position_error_max_mm"] < WIRE_PLAN_TOL


@pytest.fixture(scope="module")
def blade_run():
    config = load_config(ROOT / "configs" / "blade_cell.toml")
    plan = plan_blade(config)
    drv = MujocoDriver(config, initial_q=plan.trajectory.q[0])
    log = stream(drv, plan.trajectory, config.joints, realtime=False)
    return config, plan, drv, log


def test_blade_tool_follows_the_cut(blade_run):
    _, plan, drv, log = blade_run
    assert log.ended == "completed"
    dist = blade_ev.tool_path_errors(plan, drv.samples)
    assert dist.shape == (len(drv.samples),)
    assert dist.max() < TOOL_PATH_TOL, f"{dist.max():.4f} mm at sample {dist.argmax()}"
    heading = blade_ev.tool_heading_errors(plan, drv.samples)
    assert heading.max() < TOOL_HEADING_TOL
    s = _evaluation(plan, drv.samples)
    assert s["tool_path_error_max_mm"] == pytest.approx(dist.max())


def test_tool_path_error_sees_an_offset(blade_run):
    """The metric is not blind: the same samples shifted 1 mm across the path read ~1 mm."""
    _, plan, drv, _ = blade_run
    contour = [sm for sm in drv.samples[len(drv.samples) // 3 : len(drv.samples) // 3 + 5]]
    shifted = []
    for sm in contour:
        t = sm.tools[0]
        n = np.array([-np.sin(t.heading), np.cos(t.heading)])
        shifted.append(dataclasses.replace(sm, tools=(Pose(t.x + n[0], t.y + n[1], t.heading),)))
    assert blade_ev.tool_path_errors(plan, shifted) == pytest.approx(np.ones(5), abs=0.06)


def test_tool_heading_error_sees_a_turned_blade(blade_run):
    """The heading metric is not blind either, and does not read the heading change between
    planned poses as an error: samples turned by 0.5° read 0.5° (± the servos' 0.1°)."""
    _, plan, drv, _ = blade_run
    some = drv.samples[len(drv.samples) // 3 : len(drv.samples) // 3 + 20]
    turned = [
        dataclasses.replace(sm, tools=(Pose(sm.tools[0].x, sm.tools[0].y, sm.tools[0].heading + math.radians(0.5)),))
        for sm in some
    ]
    base = blade_ev.tool_heading_errors(plan, some)
    assert np.degrees(base).max() < 0.1
    assert np.degrees(blade_ev.tool_heading_errors(plan, turned)) == pytest.approx(np.full(20, 0.5), abs=0.1)


def test_evaluate_rejects_empty_or_wrong_input(wire_run, blade_run):
    _, wplan, wdrv, _ = wire_run
    _, bplan, bdrv, _ = blade_run
    with pytest.raises(ValueError, match="no simulation samples"):
        wire_ev.wire_shape_errors(wplan, [])
    with pytest.raises(ValueError, match="no wire"):
        wire_ev.wire_shape_errors(wplan, bdrv.samples)
