"""sim.cell / sim.servo: every config compiles and steps cleanly; the model's kinematics,
servo gains, force limits and back-EMF damping against independent references (the planner's
forward kinematics, datasheet arithmetic done here, closed-form responses)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from planner.config import load_config
from planner.geometry import Pose
from planner.motion.kinematics import PlanarArm
from planner.servos import SERVO_MODELS
from sim import cell as sc
from sim import servo as sv

pytestmark = pytest.mark.mujoco

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.toml"))


def warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(data.warning) if w.number}


@pytest.fixture(scope="module")
def blade_cell():
    return load_config(Path(__file__).resolve().parents[1] / "configs" / "blade_cell.toml")


def test_there_are_configs():
    assert {p.name for p in CONFIGS} >= {"wire_cell.toml", "blade_cell.toml"}


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_every_config_compiles_and_steps_without_warnings(path):
    config = load_config(path)
    model, data, handles = sc.build_model(config)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert handles.joint_names == tuple(j.name for j in config.joints)
    assert model.nu == len(config.joints)
    # move every joint a little off its start and let the servos pull it back: 0.1 s
    data.ctrl[handles.actuator_ids] = handles.rest_q + 0.05
    for _ in range(int(0.1 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert warnings(data) == {}
    assert np.all(np.isfinite(data.qpos))
    # the cell has its parts
    names = {model.body(i).name for i in range(model.nbody)}
    assert model.geom("table").type == mujoco.mjtGeom.mjGEOM_BOX
    for arm in config.arms:
        assert f"{arm.name}_link{arm.dof}" in names
        if config.job_kind in ("wire", "hotblade"):
            assert {f"{arm.name}_gripper", f"{arm.name}_clamp"} <= names
        else:
            assert f"{arm.name}_blade" in names
    assert (model.nflex == 1) == (config.job_kind in ("wire", "hotblade"))
    assert ("block" in names) == (config.job_kind == "hotblade")


@pytest.mark.parametrize("tool", [None, Pose(12.0, -5.0, 0.4)], ids=["no tool offset", "tool offset"])
@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_tool_site_is_the_planners_forward_kinematics(path, tool):
    config = load_config(path)
    if tool is not None:
        config = dataclasses.replace(config, arms=tuple(dataclasses.replace(a, tool=tool) for a in config.arms))
    model, data, handles = sc.build_model(config)
    arms = [PlanarArm.from_spec(a) for a in config.arms]
    rng = np.random.default_rng(3)
    lower = np.array([j.lower for j in config.joints])
    upper = np.array([j.upper for j in config.joints])
    for _ in range(5):
        q = lower + (upper - lower) * rng.uniform(0.1, 0.9, len(lower))
        data.qpos[handles.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        col = 0
        for k, arm in enumerate(arms):
            ref = arm.fk(q[col : col + arm.dof])
            col += arm.dof
            pose = sc.tool_pose(data, handles, k)
            assert pose.x == pytest.approx(ref[0], abs=1e-9)
            assert pose.y == pytest.approx(ref[1], abs=1e-9)
            assert math.remainder(pose.heading - ref[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-10)


def test_actuators_carry_the_servo_class_values(blade_cell):
    model, _, handles = sc.build_model(blade_cell)
    # datasheet arithmetic, independently of sim.servo: XM430-W350, 4.1 N·m stall at 12 V,
    # P gain register 800 (factory default), KPP = 800/128 PWM units per tick, 885 = 100 % PWM,
    # 4096 ticks per revolution, 46 rpm no load.
    kp = 4.1 * (800 / 128) * (4096 / (2 * math.pi)) / 885
    damping = 4.1 / (46 * 2 * math.pi / 60)
    for a, j in zip(handles.actuator_ids, handles.dof_adr):
        assert model.actuator_gainprm[a, 0] == pytest.approx(kp, rel=1e-12)
        assert model.actuator_biasprm[a, 1] == pytest.approx(-kp, rel=1e-12)
        assert tuple(model.actuator_forcerange[a]) == pytest.approx((-4.1, 4.1))
        assert model.dof_damping[j] == pytest.approx(damping, rel=1e-12)
        assert model.dof_armature[j] == pytest.approx(1e-7 * 353.5**2, rel=1e-12)
        assert model.actuator_ctrllimited[a]
    # ctrl range is inherited from the joint range (the config's limits)
    for a, joint in zip(handles.actuator_ids, blade_cell.joints):
        assert tuple(model.actuator_ctrlrange[a]) == pytest.approx((joint.lower, joint.upper))


def test_sim_servo_is_the_planners_servo_model_plus_armature():
    from planner.motion import servo_dynamics as servo_model

    for model in SERVO_MODELS.values():
        sim, planner = sv.servo_dynamics(model), servo_model.servo_dynamics(model)
        assert (sim.kp, sim.damping, sim.following_lag, sim.mass) == (
            planner.kp,
            planner.damping,
            planner.following_lag,
            planner.mass,
        )
        assert sim.armature == pytest.approx(1e-7 * planner.gear_ratio**2, rel=1e-12)


def _single_joint(blade_cell, joint: int):
    """The blade cell with every joint but ``joint`` held at 0 by its servo."""
    model, data, handles = sc.build_model(blade_cell)
    sc.set_joint_positions(model, data, handles, np.zeros(3))
    return model, data, handles, handles.dof_adr[joint], handles.actuator_ids[joint]


def test_static_stiffness_is_kp(blade_cell):
    """A constant external torque τ on the elbow: it settles at τ/kp off its goal."""
    model, data, handles, dof, _ = _single_joint(blade_cell, 1)
    kp = sv.servo_dynamics(blade_cell.joints[1].servo.model).kp
    tau = 0.5  # N·m, below saturation (4.1 N·m)
    data.qfrc_applied[dof] = tau
    for _ in range(int(1.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.max(np.abs(data.qvel)) < 1e-6
    assert data.qpos[handles.qpos_adr[1]] == pytest.approx(tau / kp, rel=1e-5)


def test_saturated_servo_runs_at_the_no_load_speed(blade_cell):
    """A goal far away saturates the torque at the stall torque; with the back-EMF damping
    τ_stall/ω₀ the wrist's speed tends to the datasheet no-load speed (46 rpm)."""
    model, data, handles, dof, act = _single_joint(blade_cell, 2)
    data.ctrl[act] = 2.5  # rad, the wrist's upper range is 2.79
    speeds = []
    for _ in range(int(0.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        speeds.append(data.qvel[dof])
    omega0 = 46 * 2 * math.pi / 60
    assert max(speeds) == pytest.approx(omega0, rel=1e-3)


def test_servo_trails_a_ramp_by_damping_over_gain(blade_cell):
    """A goal moving at a constant speed v: once the start transient has died out the elbow
    trails it by b v / kp (b = 4.1 N·m / 46 rpm, kp from the datasheet arithmetic above),
    whatever the inertia — the lag the wire planner's lead makes up for."""
    model, data, handles, dof, act = _single_joint(blade_cell, 1)
    v = 0.5  # rad/s, far below the no-load speed: no saturation
    h = model.opt.timestep
    for k in range(int(0.6 / h)):
        data.ctrl[act] = v * (k + 1) * h
        mujoco.mj_step(model, data)
    kp = 4.1 * (800 / 128) * (4096 / (2 * math.pi)) / 885
    b = 4.1 / (46 * 2 * math.pi / 60)
    assert data.ctrl[act] - data.qpos[handles.qpos_adr[1]] == pytest.approx(v * b / kp, rel=2e-3)
    assert data.qvel[dof] == pytest.approx(v, rel=1e-3)


def test_link_masses_and_inertia_are_sensible(blade_cell):
    model, _, _ = sc.build_model(blade_cell)
    link = model.body("cutter_link1")
    # 180 mm aluminium tube (0.184 kg/m) + the elbow servo (82 g)
    tube = 2700 * math.pi * (0.008**2 - 0.0065**2) * 0.18
    assert model.body_mass[link.id] == pytest.approx(tube + 0.082, rel=1e-6)
    assert np.all(model.body_inertia[1:] > 0)


def test_bad_options():
    with pytest.raises(ValueError, match="timestep"):
        sc.SimOptions(timestep=0.0)
    with pytest.raises(ValueError, match="wire_damping"):
        sc.SimOptions(wire_damping=-1.0)


def test_unreachable_straight_wire_layout_is_infeasible():
    import dataclasses

    from planner.errors import InfeasibleError

    config = load_config(Path(__file__).resolve().parents[1] / "configs" / "wire_cell.toml")
    long_wire = dataclasses.replace(config, wire=dataclasses.replace(config.wire, length=2000.0))
    with pytest.raises(InfeasibleError, match="no straight layout of the 2000 mm wire"):
        sc.build_model(long_wire)
