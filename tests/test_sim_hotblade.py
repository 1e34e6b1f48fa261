"""The simulated hot-blade cell (sim.cell, sim.hotblade, drivers.mujoco) against independent references.

* Model: built from the shipped configs/hotblade_cell.toml; its numbers against arithmetic done
  here from the config and the XM430-W350 data sheet (4.1 N·m stall at 12 V, P gain 800, 885 =
  100 % PWM, 4096 ticks/rev, 46 rpm no load, gear 353.5).
* Blade: settled between the two grippers it is the GNB elastica (planner.gnb.solve) between the
  clamp poses the arms come to rest at (EI = E w t³/12, the shipped blade); the end loads it puts
  on the servos are the GNB's end wrench through the arms' Jacobians
  (planner.jobs._compensation.wire_joint_torques); every vertex stays in the cutting plane.
* Feed: the block's frame meets the cutting plane at z = f for slide position f; the feed servo
  trails a ramp by ``b v / kp`` (a position servo with back-EMF damping b; inertia adds no steady
  error) less the block's weight over the stiffness.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

from drivers.base import stream
from drivers.mujoco import MujocoDriver
from planner import gnb
from planner.clamps import tool_pose, wire_pose
from planner.config import load_config
from planner.geometry import Curve, Pose
from planner.jobs._compensation import wire_joint_torques
from planner.jobs.wire._evaluate import wire_distance
from planner.motion.kinematics import PlanarArm
from planner.motion.trajectory import JointTrajectory
from sim import cell as sc
from sim import hotblade as hb
from sim import wire as sw
from sim.sample import SimSample

pytestmark = pytest.mark.mujoco

CONFIG = load_config(Path(__file__).resolve().parents[1] / "configs" / "hotblade_cell.toml")
BLADE = CONFIG.hotblade
FEED = CONFIG.feed
ARMS = [PlanarArm.from_spec(a) for a in CONFIG.arms]
EI = 200e3 * 13.0 * 0.5**3 / 12  # N·mm², the shipped blade's weak axis: E w t³ / 12
#: the blade's end poses at a fitted station of the shipped example (360 mm blade, block [0, 200] x [0, 80])
STATION = (Pose(-72.0, 0.0, 0.3), Pose(277.0, 35.0, 0.25))
#: the same within a few mm: another station's end poses
STATION_2 = (Pose(-75.0, 10.0, 0.1), Pose(275.0, 20.0, -0.1))
#: XM430-W350 data sheet: stiffness kp (N·m/rad), back-EMF damping b (N·m·s/rad), armature (kg·m²)
KP = 4.1 * (800 / 128) * (4096 / (2 * math.pi)) / 885
B = 4.1 / (46 * 2 * math.pi / 60)
ARMATURE = 1e-7 * 353.5**2
GEAR = 2 * math.pi / 40.0 * 1000  # rad of motor per m of slide: 40 mm per revolution
BLOCK_MASS = 25.0 * 0.2 * 0.08 * 0.2  # kg: 200 x 80 x 200 mm of EPS foam (25 kg/m³)


def arm_q(station: tuple[Pose, Pose]) -> np.ndarray:
    """The arms' joint angles (rad) holding the blade's end poses ``station``."""
    return np.concatenate([arm.ik(tool_pose(p, k)) for k, (arm, p) in enumerate(zip(ARMS, station))])


def plane_z(data: mujoco.MjData, wire: sw.WireHandles) -> np.ndarray:
    """The z (m) of every blade vertex."""
    return data.flexvert_xpos[wire.vert_adr : wire.vert_adr + wire.nvert, 2].copy()


def block_z_at_plane(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """The block-frame z (mm) where the cutting plane meets the block: from the box geom's centre."""
    geom = model.geom(hb.BLOCK_BODY)
    bottom = data.geom_xpos[geom.id][2] - model.geom_size[geom.id][2]  # world z of the block's face z = 0
    return (sc.PLANE_HEIGHT - bottom) / sw.MM


def test_model_compiles_from_the_shipped_config():
    model, data, handles = sc.build_model(CONFIG)
    assert handles.joint_names == tuple(j.name for j in CONFIG.joints) and len(handles.joint_names) == 7
    assert model.nu == 7 and model.nflex == 1
    feed = handles.feed
    assert feed is not None and handles.actuator_ids[-1] == feed.actuator_id
    assert model.jnt_type[model.joint(FEED.name).id] == mujoco.mjtJoint.mjJNT_SLIDE
    # the feed servo: the servo's gain and torque limit in motor units, geared to the slide
    a, d = feed.actuator_id, feed.dof_adr
    assert model.actuator_gear[a, 0] == pytest.approx(GEAR, rel=1e-12)
    assert model.actuator_gainprm[a, 0] == pytest.approx(KP, rel=1e-12)
    assert tuple(model.actuator_forcerange[a]) == pytest.approx((-4.1, 4.1))
    assert tuple(model.actuator_ctrlrange[a]) == pytest.approx((-30 * GEAR / 1000, 230 * GEAR / 1000))
    assert model.dof_damping[d] == pytest.approx(B * GEAR**2, rel=1e-12)
    assert model.dof_armature[d] == pytest.approx(ARMATURE * GEAR**2, rel=1e-12)
    # the blade: the flex's E π r⁴/4 is the strip's weak-axis E w t³/12; its free vertices carry its mass per
    # length times their edge (the clamped ends' share is the grippers')
    r = model.flex_radius[0] / sw.MM
    assert 200e3 * math.pi * r**4 / 4 == pytest.approx(EI, rel=1e-9)
    mesh = handles.wire.mesh
    free = [model.body(f"wire_{i}").id for i in range(2, mesh.edges - 1)]
    mu = 7850 * 13 * 0.5 * 1e-9  # kg/mm
    assert model.body_mass[free] == pytest.approx(mu * mesh.interior_edge, rel=1e-9)
    # the block: its size, translucent, never in contact; the table top leaves its footprint free
    geom = model.geom(hb.BLOCK_BODY)
    assert tuple(2 * model.geom_size[geom.id] / sw.MM) == pytest.approx((200.0, 80.0, 200.0))
    assert model.geom_contype[geom.id] == 0 and model.geom_conaffinity[geom.id] == 0
    assert model.geom_rgba[geom.id][3] < 1 or model.mat_rgba[model.geom_matid[geom.id]][3] < 1
    assert model.body_mass[feed.block_body] == pytest.approx(BLOCK_MASS, rel=1e-12)
    mujoco.mj_forward(model, data)
    for i in range(model.ngeom):
        if model.geom(i).name.startswith("table"):
            cx, cy = data.geom_xpos[i][:2] / sw.MM
            hx, hy = model.geom_size[i][:2] / sw.MM
            assert cx + hx <= 0 or cx - hx >= 200 or cy + hy <= 0 or cy - hy >= 80, model.geom(i).name
    # rest: the blade straight between the grippers, the slide at 0
    assert handles.rest_q[-1] == 0.0 and block_z_at_plane(model, data) == pytest.approx(0.0, abs=1e-9)
    pts = sw.wire_centreline(data, handles.wire)
    assert np.hypot(*(pts[-1] - pts[0])) == pytest.approx(BLADE.length, rel=1e-12)


@pytest.mark.parametrize("f", [-20.0, 0.0, 73.5, 200.0])
def test_the_block_follows_the_slide(f):
    """Put the feed at slide position f and hold it there: the cutting plane meets the block at block z = f
    (to the 1.7 µm the block's 80 g weight pulls the slide down, m g / (gear kp) of motor angle)."""
    model, data, handles = sc.build_model(CONFIG)
    q = np.append(handles.rest_q[:6], FEED.to_motor(f))
    sc.set_joint_positions(model, data, handles, q)
    for _ in range(int(0.3 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)  # the geoms' positions at the final state
    sag = BLOCK_MASS * 9.81 / GEAR / KP * 1000 / GEAR  # mm of slide
    assert block_z_at_plane(model, data) == pytest.approx(f + sag, abs=2e-5)
    assert hb.slide_position(data, handles.feed) == pytest.approx(block_z_at_plane(model, data), abs=1e-9)
    assert FEED.to_slide(sc.joint_positions(data, handles)[-1]) == pytest.approx(f + sag, abs=2e-5)


def test_the_blade_settles_to_the_gnb_between_the_grippers():
    """Opened on the GNB shape at STATION, the servos give under the blade's end loads (the clamps move by ~4
    mm); settled, the blade is the GNB elastica between the clamps where they are: 0.054 mm at the default 40
    edges and 0.5 ms (the edges' length residual under the blade's 4 N compression, sim.wire.DEFAULT_TIMESTEP;
    0.030 mm at 0.25 ms)."""
    q = np.append(arm_q(STATION), FEED.to_motor(50.0))
    drv = MujocoDriver(CONFIG, initial_q=q, initial_wire=gnb.solve(*STATION, length=BLADE.length, EI=EI))
    drv.open()
    sample = drv.sample()
    assert len(sample.q) == 7 and sample.feed_mm == pytest.approx(50.0, abs=1e-2)
    a, b = sample.clamps
    shape = gnb.solve(a, b, length=BLADE.length, EI=EI)
    assert wire_distance(sample, shape) < 0.1
    # the clamps are the grippers' tool points, the blade leaving along the tool x axis (planner.clamps)
    for k, (clamp, tool) in enumerate(zip(sample.clamps, sample.tools)):
        held = wire_pose(tool, k)
        assert np.hypot(*(clamp.xy - held.xy)) < 1e-9
        assert math.remainder(clamp.heading - held.heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert np.hypot(*(sample.wire[0] - a.xy)) < 1e-9 and np.hypot(*(sample.wire[-1] - b.xy)) < 1e-9
    # the servos hold the blade's end wrench: kp (goal − q) + Jᵀ w = 0, w the GNB's end loads on the grippers
    q = sample.q[:6]
    expected = wire_joint_torques(ARMS, q, shape)
    held = KP * (drv.data.ctrl[drv.handles.actuator_ids[:6]] - q)
    assert np.max(np.abs(held + expected)) < 0.05 * np.max(np.abs(expected))
    assert np.max(np.abs(expected)) > 0.1  # N·m: a load the test can see
    # the blade stays in the cutting plane
    assert np.max(np.abs(plane_z(drv.data, drv.handles.wire) - sc.PLANE_HEIGHT)) < 1e-12


def mirrored(shape: gnb.GNBResult, y: float) -> Curve:
    """``shape`` mirrored in the line y = ``y`` (mm)."""
    return Curve(shape.s, shape.x, 2 * y - shape.y, -shape.heading, -shape.curvature)


def test_the_driver_opens_on_the_initial_blade_shape():
    """MujocoDriver(initial_wire=...) lays the blade on that shape before settling. The blade buckled between
    two grippers 340 mm apart along +x has two stable twins, arched up and down: opened on either, the blade
    settles on that one's branch (the GNB between the settled clamps, warm-started from it), ~100 mm from the
    other."""
    y = 40.0
    station = (Pose(-70.0, y, 0.0), Pose(270.0, y, 0.0))
    q = np.append(arm_q(station), 0.0)
    up = gnb.solve(*station, length=BLADE.length, EI=EI)
    down = gnb.solve(*station, length=BLADE.length, EI=EI, guess=mirrored(up, y))
    assert up.stable and down.stable and np.max(np.abs(up.y + down.y - 2 * y)) < 1e-6
    for initial, other in ((up, down), (down, up)):
        drv = MujocoDriver(CONFIG, initial_q=q, initial_wire=initial, record=False)
        drv.open()
        sample = drv.sample()
        here = gnb.solve(*sample.clamps, length=BLADE.length, EI=EI, guess=initial)
        assert wire_distance(sample, here) < 0.1
        assert wire_distance(sample, other) > 50.0


def _feed_trajectory(q_arms: np.ndarray, f0: float, speed: float, duration: float, rate: float) -> JointTrajectory:
    """Arms held at ``q_arms``, the feed from ``f0`` mm accelerating at 20 mm/s² to ``speed`` mm/s, then on."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    acc = 20.0
    ta = speed / acc
    f = np.where(t < ta, f0 + 0.5 * acc * t**2, f0 + 0.5 * acc * ta**2 + speed * (t - ta))
    fd = np.where(t < ta, acc * t, speed)
    fdd = np.where(t < ta, acc, 0.0)
    n = len(t)
    q = np.column_stack([np.tile(q_arms, (n, 1)), FEED.to_motor(f)])
    qd = np.column_stack([np.zeros((n, 6)), FEED.to_motor(fd)])
    qdd = np.column_stack([np.zeros((n, 6)), FEED.to_motor(fdd)])
    return JointTrajectory(t, q, qd, qdd, tuple(j.name for j in CONFIG.joints), rate)


def test_the_feed_servo_trails_a_ramp_by_b_over_kp():
    """Commanded every time step to move at 8 mm/s, the slide trails the command by 8 mm/s · b/kp = 0.361 mm
    (45 ms), less 0.002 mm the block's weight pulls it forward (down the slide)."""
    model, data, handles = sc.build_model(CONFIG)
    act, h, v = handles.feed.actuator_id, model.opt.timestep, 8.0
    lags = []
    for k in range(int(1.0 / h)):
        data.ctrl[act] = FEED.to_motor(v * (k + 1) * h)
        mujoco.mj_step(model, data)
        lags.append(FEED.to_slide(data.ctrl[act]) - hb.slide_position(data, handles.feed))
    sag = BLOCK_MASS * 9.81 / GEAR / KP * 1000 / GEAR  # mm
    assert lags[-1] == pytest.approx(v * B / KP - sag, rel=2e-3)
    assert np.max(np.abs(np.array(lags[-200:]) - lags[-1])) < 1e-6  # steady
    assert data.qvel[handles.feed.dof_adr] / sw.MM == pytest.approx(v, rel=1e-4)


def test_streamed_feed_and_recorded_samples():
    """Stream 7 joints at 100 Hz (arms held, the feed ramping to 8 mm/s): every sample has 7 joint angles, the
    blade's points and the slide position, the feed's q the motor angle of that position; the slide trails the
    commands by b/kp plus half a period (each command held for one period), 0.40 mm at 8 mm/s."""
    traj = _feed_trajectory(arm_q(STATION), 50.0, 8.0, 1.5, 100.0)
    drv = MujocoDriver(CONFIG, initial_q=traj.q[0], initial_wire=gnb.solve(*STATION, length=BLADE.length, EI=EI))
    log = stream(drv, traj, CONFIG.joints, realtime=False)
    assert log.ended == "completed" and len(drv.samples) == len(traj.t)
    for s in drv.samples:
        assert isinstance(s, SimSample) and s.q.shape == (7,) and s.wire.shape == (41, 2)
        assert s.feed_mm == pytest.approx(float(FEED.to_slide(s.q[-1])), abs=1e-9)
    last = drv.samples[-1]
    commanded = float(FEED.to_slide(traj.q[-1, -1]))
    expected = 8.0 * (B / KP + 0.5 / traj.rate_hz)  # mm behind the command sent one period before
    assert commanded + 8.0 / traj.rate_hz - last.feed_mm == pytest.approx(expected, rel=0.03)
    assert np.max(np.abs(plane_z(drv.data, drv.handles.wire) - sc.PLANE_HEIGHT)) < 1e-12


@pytest.mark.slow
def test_a_30_s_cut_stays_quasi_static_and_in_the_plane():
    """30 s of simulated cut: the feed from −20 mm through the block at 8 mm/s while the arms move the blade's
    ends from STATION to STATION_2 (joint-linear, smooth): at every 0.5 s the blade is the GNB elastica between
    its simulated clamps, and in the plane. Measured at the defaults (40 edges, 0.5 ms): 0.099 mm at worst, where
    the blade's compression is largest (4.8 N; the edges' length residual grows with it and with the time step:
    0.058 mm at 0.25 ms); asserted with a margin, 0.12 mm. Prints the real-time factor (not asserted; ~1.6 on a
    shared 2-core machine)."""
    rate, duration = 100.0, 30.0
    q_a, q_b = arm_q(STATION), arm_q(STATION_2)
    feed = _feed_trajectory(q_a, -20.0, 8.0, duration, rate)
    u = 0.5 * (1 - np.cos(np.pi * feed.t / duration))
    du = 0.5 * np.pi / duration * np.sin(np.pi * feed.t / duration)
    ddu = 0.5 * (np.pi / duration) ** 2 * np.cos(np.pi * feed.t / duration)
    q = feed.q.copy()
    q[:, :6] = q_a + np.outer(u, q_b - q_a)
    qd, qdd = feed.qd.copy(), feed.qdd.copy()
    qd[:, :6], qdd[:, :6] = np.outer(du, q_b - q_a), np.outer(ddu, q_b - q_a)
    traj = JointTrajectory(feed.t, q, qd, qdd, feed.joint_names, rate)
    drv = MujocoDriver(CONFIG, initial_q=q[0], initial_wire=gnb.solve(*STATION, length=BLADE.length, EI=EI))
    drv.open()
    t0 = time.perf_counter()
    stream(drv, traj, CONFIG.joints, realtime=False)
    wall = time.perf_counter() - t0
    print(f"\n30 s hot-blade cut: {wall:.1f} s wall, real-time factor {duration / wall:.2f}")
    worst, guess = 0.0, None
    for s in drv.samples[::50]:
        guess = gnb.solve(*s.clamps, length=BLADE.length, EI=EI, guess=guess, stability=False)
        worst = max(worst, wire_distance(s, guess))
    print(f"largest distance to the GNB between the simulated clamps: {worst:.4f} mm")
    assert worst < 0.12
    assert drv.samples[-1].feed_mm > 200.0
    assert np.max(np.abs(plane_z(drv.data, drv.handles.wire) - sc.PLANE_HEIGHT)) < 1e-12
