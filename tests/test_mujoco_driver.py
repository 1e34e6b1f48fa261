"""drivers.mujoco.MujocoDriver: the Driver protocol on the simulated cell, the StreamLog the
other drivers return, MuJoCo warnings as DriverError, and the optional video."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drivers import DriverError
from drivers.base import Driver, StreamLog, stream
from drivers.mujoco import MujocoDriver, SimSample
from planner.config import load_config
from planner.errors import LimitError
from planner.motion.trajectory import JointTrajectory
from sim import servo as sv

pytestmark = pytest.mark.mujoco

ROOT = Path(__file__).resolve().parents[1]
BLADE = load_config(ROOT / "configs" / "blade_cell.toml")


def ramp(config, amplitude=0.2, duration=0.3, rate=100.0) -> JointTrajectory:
    """A cosine move of every joint by ``amplitude`` rad from 0 (peak speed π A / 2T)."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    u = 0.5 * (1 - np.cos(np.pi * t / duration))
    du = 0.5 * np.pi / duration * np.sin(np.pi * t / duration)
    ddu = 0.5 * (np.pi / duration) ** 2 * np.cos(np.pi * t / duration)
    n = len(config.joints)
    names = tuple(j.name for j in config.joints)
    return JointTrajectory(
        t,
        np.outer(u, np.full(n, amplitude)),
        np.outer(du, np.full(n, amplitude)),
        np.outer(ddu, np.full(n, amplitude)),
        names,
        rate,
    )


def test_satisfies_the_driver_protocol():
    assert isinstance(MujocoDriver(BLADE), Driver)


def test_send_before_open_or_enable_raises():
    drv = MujocoDriver(BLADE)
    with pytest.raises(DriverError, match="not open"):
        drv.send(np.zeros(3))
    drv.open()
    with pytest.raises(DriverError, match="before enable"):
        drv.send(np.zeros(3))
    drv.enable()
    with pytest.raises(DriverError, match="3 finite joint angles"):
        drv.send(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(DriverError, match="3 finite joint angles"):
        drv.send(np.zeros(2))


def test_read_stop_close_and_context_manager():
    with MujocoDriver(BLADE, initial_q=np.array([0.1, -0.2, 0.3])) as drv:
        drv.enable()
        assert drv.read() == pytest.approx([0.1, -0.2, 0.3], abs=1e-12)
        drv.send(np.array([0.3, -0.2, 0.3]))
        drv.advance(0.2)
        moved = drv.read()
        assert moved[0] > 0.2  # the shoulder went most of the way in 0.2 s
        drv.stop()  # hold here: the targets become the measured angles
        drv.advance(0.2)
        assert np.max(np.abs(drv.read() - moved)) < 0.02
    with pytest.raises(DriverError, match="not open"):
        drv.read()
    assert drv.samples and isinstance(drv.samples[-1], SimSample)
    assert drv.samples[-1].wire is None and len(drv.samples[-1].tools) == 1
    drv.close()  # twice is fine


def test_initial_q_outside_limits_is_refused():
    with pytest.raises(LimitError, match="inside the joint limits"):
        MujocoDriver(BLADE, initial_q=np.array([0.0, 3.0, 0.0])).open()


def test_stream_returns_the_same_streamlog_as_other_drivers():
    traj = ramp(BLADE)
    drv = MujocoDriver(BLADE)
    log = stream(drv, traj, BLADE.joints, realtime=False)
    assert isinstance(log, StreamLog)
    assert log.ended == "completed" and log.cycles == len(traj.t)
    assert log.driver == "MujocoDriver"
    assert np.allclose(log.t, traj.t)  # simulated time: one period per cycle
    assert np.array_equal(log.commanded, traj.q)
    # a position servo with back-EMF damping b follows a ramp of speed v with the lag v·b/kp
    # (first-order closed form; inertia adds a little): peak speed π A / 2T = 1.05 rad/s
    servo = sv.servo_dynamics(BLADE.joints[0].servo.model)
    lag = (np.pi * 0.2 / (2 * 0.3)) * servo.damping / servo.kp
    assert servo.following_lag == pytest.approx(servo.damping / servo.kp)
    assert np.abs(log.tracking_error).max() == pytest.approx(lag, rel=0.2)
    assert len(drv.samples) == log.cycles
    assert drv.samples[-1].t == pytest.approx(traj.t[-1] + 1 / traj.rate_hz)
    summary = log.summary()
    assert summary["cycles"] == log.cycles and summary["ended"] == "completed"


def test_limit_violating_trajectory_simulates_nothing():
    traj = ramp(BLADE, amplitude=3.5)
    drv = MujocoDriver(BLADE)
    with pytest.raises(LimitError):
        stream(drv, traj, BLADE.joints, realtime=False)
    assert drv.model is None and drv.samples == []


def test_mujoco_warning_becomes_driver_error():
    drv = MujocoDriver(BLADE)
    drv.open()
    drv.enable()
    drv.data.qpos[0] = np.nan  # MuJoCo warns BADQPOS and resets the state
    with pytest.raises(DriverError, match="mjWARN_BADQPOS") as info:
        drv.advance(0.01)
    assert info.value.result == "mjWARN_BADQPOS"


def test_realtime_advance_paces_to_the_wall_clock():
    import time

    drv = MujocoDriver(BLADE, realtime=True)
    drv.open()
    t0 = time.perf_counter()  # before enable(), where the driver starts its wall clock
    drv.enable()
    for _ in range(10):
        drv.advance(0.01)
    assert time.perf_counter() - t0 >= drv.data.time > 0.095


def _video_run(tmp_path: Path, backend: str) -> subprocess.CompletedProcess:
    """Record 0.1 s of the blade cell at 20 fps in a fresh process with MUJOCO_GL=backend
    (MuJoCo picks its GL backend once, at import)."""
    code = (
        "import sys\n"
        "from drivers.mujoco import MujocoDriver\n"
        "from planner.config import load_config\n"
        "from sim.render import RenderUnavailable\n"
        f"drv = MujocoDriver(load_config({str(ROOT / 'configs' / 'blade_cell.toml')!r}))\n"
        "try:\n"
        f"    drv.start_video({str(tmp_path / 'run.gif')!r}, fps=20, width=160, height=90)\n"
        "except RenderUnavailable as exc:\n"
        "    print('UNAVAILABLE', exc); sys.exit(0)\n"
        "drv.enable()\n"
        "drv.send([0.5, 0.0, 0.0])\n"  # move, so that no two frames are alike (GIF merges those)
        "for _ in range(10):\n"
        "    drv.advance(0.01)\n"
        "drv.close()\n"
        "print('RENDERED', drv.video_path)\n"
    )
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def test_video_with_egl(tmp_path):
    proc = _video_run(tmp_path, "egl")
    if proc.stdout.startswith("UNAVAILABLE"):
        assert "set MUJOCO_GL=egl or MUJOCO_GL=osmesa" in proc.stdout
        pytest.skip(f"no EGL here: {proc.stdout.strip()}")
    from PIL import Image

    assert proc.stdout.strip() == f"RENDERED {tmp_path / 'run.gif'}"
    with Image.open(tmp_path / "run.gif") as im:
        assert im.size == (160, 90) and im.n_frames == 3  # 0.1 s at 20 fps, first frame at t = 0


def test_without_gl_render_unavailable_names_the_backend(tmp_path):
    """A backend that cannot work here (osmesa without libOSMesa) must end in
    RenderUnavailable with the fix in the message, not a crash."""
    proc = _video_run(tmp_path, "osmesa")
    if proc.stdout.startswith("RENDERED"):
        pytest.skip("OSMesa works on this machine: nothing to refuse")
    assert proc.stdout.startswith("UNAVAILABLE no offscreen OpenGL context (MUJOCO_GL=osmesa)")
    assert "set MUJOCO_GL=egl or MUJOCO_GL=osmesa" in proc.stdout


def test_video_format_checked_before_rendering(tmp_path):
    drv = MujocoDriver(BLADE)
    with pytest.raises(ValueError, match=".gif or .mp4"):
        drv.start_video(tmp_path / "run.avi")
