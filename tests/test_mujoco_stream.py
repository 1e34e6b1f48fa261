"""The planned jobs streamed to the simulated cell (drivers.base.stream + MujocoDriver), and
what sim.evaluate reports about them.

Wire job (configs/wire_cell.toml). The simulated wire is compared with two references at
every planned step (sim.evaluate, equal-arc-length distance):

* the GNB equilibrium between the clamp poses the *simulation* reached (the wire model
  alone, during the motion): within 0.1 mm = 0.04 % of the 240 mm wire;
* the GNB shape the planner predicted: within 10 mm. Almost all of this is the servos
  giving under the wire's end loads — a Dynamixel at its factory P gain is a 19 N·m/rad
  spring, the wire pushes the arms with ~0.3 N·m, the clamps end up 8 mm off — which
  sim.compliance predicts without the simulator (checked below to 0.1 mm after a hold).

Blade job (configs/blade_cell.toml): the simulated tool point stays within 0.1 mm (the
plan's max_chord_error) of the planned tool path, and the blade within 0.05 rad of tangent.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from drivers.base import stream
from drivers.mujoco import MujocoDriver
from planner.blade import plan_blade
from planner.config import load_config
from planner.wire import plan_wire
from sim import compliance
from sim import evaluate as ev

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
WIRE_MODEL_TOL = 0.1  # mm (0.04 % of L): the wire model during the motion
WIRE_PLAN_TOL = 10.0  # mm: against the planner's prediction, servo give and lag included
HELD_TOL = 0.1  # mm: after a hold, against the predicted servo-wire equilibrium
COMPENSATED_TOL = 2.5  # mm (~1 % of L): compensated commands, against the plan
TOOL_PATH_TOL = 0.1  # mm
TOOL_HEADING_TOL = 0.05  # rad


@pytest.fixture(scope="module")
def wire_run():
    config = load_config(ROOT / "configs" / "wire_cell.toml")
    plan = plan_wire(config)
    traj = plan.trajectory
    drv = MujocoDriver(config, initial_q=traj.q[0], initial_wire=plan.steps[0].shape)
    log = stream(drv, traj, config.joints, realtime=False)
    return config, plan, drv, log


@pytest.fixture(scope="module")
def blade_run():
    config = load_config(ROOT / "configs" / "blade_cell.toml")
    plan = plan_blade(config)
    drv = MujocoDriver(config, initial_q=plan.trajectory.q[0])
    log = stream(drv, plan.trajectory, config.joints, realtime=False)
    return config, plan, drv, log


def test_wire_stream_completes_with_one_sample_per_cycle(wire_run):
    _, plan, drv, log = wire_run
    assert log.ended == "completed" and log.cycles == len(plan.trajectory.t)
    assert len(drv.samples) == log.cycles
    assert drv.samples[-1].wire.shape == (drv.options.wire_edges + 1, 2)


def test_wire_model_follows_gnb_between_the_simulated_clamps_at_every_step(wire_run):
    _, plan, drv, _ = wire_run
    err = ev.wire_model_errors(plan, drv.samples)
    assert err.shape == (len(plan.steps),)
    assert err.max() < WIRE_MODEL_TOL, f"wire model error {err.max():.4f} mm at step {err.argmax()}"


def test_wire_stays_within_tolerance_of_the_planned_shapes(wire_run):
    _, plan, drv, _ = wire_run
    err = ev.wire_shape_errors(plan, drv.samples)
    assert err.shape == (len(plan.steps),)
    assert err.max() < WIRE_PLAN_TOL, f"{err.max():.3f} mm at step {err.argmax()}"
    # the start was laid on the planned shape and settled against the servos
    assert err[0] < 1.0


def test_the_deviation_from_the_plan_is_the_servos_give(wire_run):
    """Hold the goal for 0.3 s: the arms and the wire come to rest where sim.compliance
    predicts from the GNB end loads, the tool Jacobians and the servo stiffness."""
    config, plan, drv, _ = wire_run
    goal = plan.steps[-1]
    drv.open()
    drv.enable()
    drv.send(goal.q)
    for _ in range(30):
        drv.advance(0.01)
    held = drv.samples[-1]
    q, shape = compliance.held_equilibrium(config, goal.q, goal.shape)
    assert np.max(np.abs(held.q - q)) < 1e-4
    assert ev.wire_distance(held, shape) < HELD_TOL
    # and that explains the distance to the plan (the same to 0.1 mm)
    on_prediction = dataclasses.replace(held, wire=np.column_stack(shape.at(held.wire_s)[:2]))
    predicted = ev.wire_distance(on_prediction, goal.shape)
    assert ev.wire_distance(held, goal.shape) == pytest.approx(predicted, abs=0.1)
    assert predicted > 1.0  # a real effect, not noise


def test_wire_summary_for_the_cli(wire_run):
    _, plan, drv, _ = wire_run
    s = ev.summary(plan, drv.samples)
    assert s["samples"] == len(drv.samples)
    assert s["wire_model_error_max_mm"] < WIRE_MODEL_TOL
    assert s["wire_shape_error_max_mm"] == pytest.approx(ev.wire_shape_errors(plan, drv.samples).max())
    assert 0 < s["clamp_position_error_max_mm"] < WIRE_PLAN_TOL


def test_blade_tool_follows_the_cut(blade_run):
    _, plan, drv, log = blade_run
    assert log.ended == "completed"
    dist = ev.tool_path_errors(plan, drv.samples)
    assert dist.shape == (len(drv.samples),)
    assert dist.max() < TOOL_PATH_TOL, f"{dist.max():.4f} mm at sample {dist.argmax()}"
    heading = ev.tool_heading_errors(plan, drv.samples)
    assert heading.max() < TOOL_HEADING_TOL
    s = ev.summary(plan, drv.samples)
    assert s["tool_path_error_max_mm"] == pytest.approx(dist.max())


def test_tool_path_error_sees_an_offset(blade_run):
    """The metric is not blind: the same samples shifted 1 mm across the path read ~1 mm."""
    from planner.geometry import Pose

    _, plan, drv, _ = blade_run
    contour = [sm for sm in drv.samples[len(drv.samples) // 3: len(drv.samples) // 3 + 5]]
    shifted = []
    for sm in contour:
        t = sm.tools[0]
        n = np.array([-np.sin(t.heading), np.cos(t.heading)])
        shifted.append(dataclasses.replace(sm, tools=(Pose(t.x + n[0], t.y + n[1], t.heading),)))
    assert ev.tool_path_errors(plan, shifted) == pytest.approx(np.ones(5), abs=0.06)


def test_evaluate_rejects_empty_or_wrong_input(wire_run, blade_run):
    _, wplan, wdrv, _ = wire_run
    _, bplan, bdrv, _ = blade_run
    with pytest.raises(ValueError, match="no simulation samples"):
        ev.wire_shape_errors(wplan, [])
    with pytest.raises(ValueError, match="no wire"):
        ev.wire_shape_errors(wplan, bdrv.samples)
    with pytest.raises(TypeError, match="WirePlan or a BladePlan"):
        ev.summary(object(), wdrv.samples)  # type: ignore[arg-type]


def test_compensated_commands_keep_the_wire_near_the_plan(wire_run):
    """Streaming sim.compliance.compensated(plan) — targets pre-loaded against the wire's
    end loads (q − τ_wire/kp) and sent b/kp = 45 ms early — keeps the simulated wire within
    2.5 mm (~1 % of L) of the planned shapes during the motion (plain: 8 mm; what is left
    is the arms' inertia in the accelerations), and on the goal shape once held."""
    config, plan, _, _ = wire_run
    comp = compliance.compensated(plan)
    assert 0.005 < comp.info["load_compensation_rad"] < 0.05
    assert comp.info["lead_s"] == pytest.approx(0.0451, abs=1e-4)
    assert [st.q for st in comp.steps] == [st.q for st in plan.steps]
    drv = MujocoDriver(config, initial_q=comp.trajectory.q[0], initial_wire=plan.steps[0].shape)
    log = stream(drv, comp.trajectory, config.joints, realtime=False)
    assert log.ended == "completed"
    err = ev.wire_shape_errors(comp, drv.samples)
    assert err.max() < COMPENSATED_TOL, f"{err.max():.3f} mm at step {err.argmax()}"
    drv.open()
    drv.enable()
    drv.send(comp.trajectory.q[-1])
    for _ in range(30):
        drv.advance(0.01)
    assert ev.wire_distance(drv.samples[-1], plan.steps[-1].shape) < HELD_TOL


def test_with_lead_shifts_the_trajectory(wire_run):
    _, plan, _, _ = wire_run
    traj = plan.trajectory
    early = compliance.with_lead(traj, 0.05)  # 5 periods at 100 Hz: an exact shift
    assert np.array_equal(early.t, traj.t)
    assert np.allclose(early.q[:-5], traj.q[5:]) and np.allclose(early.q[-5:], traj.q[-1])
    assert np.allclose(early.qd[:-5], traj.qd[5:]) and np.all(early.qd[-5:] == 0)
    with pytest.raises(ValueError, match="lead"):
        compliance.with_lead(traj, -0.01)
