"""`wireplan run`: plan, stream to the simulated cell or the emulated servos, report folder."""

import json
import math

import numpy as np
import pytest

from planner import run as run_mod
from planner.cli import main
from planner.config import builtin_config_dir, load_config


def _config(name):
    return load_config(builtin_config_dir() / f"{name}.toml")


@pytest.mark.mujoco
@pytest.mark.slow
@pytest.mark.parametrize("name", ["blade_cell", "wire_cell"])
def test_run_on_the_simulated_cell(name, tmp_path):
    config = _config(name)
    s = run_mod.run(config, driver="sim", out_dir=tmp_path, progress=False)
    st = s["stream"]
    assert st["ended"] == "completed" and st["cycles"] == s["plan"]["samples"]
    assert st["duration_s"] == pytest.approx(s["plan"]["duration_s"], abs=1.5 / config.job.rate_hz)
    # the simulated servos follow within a few degrees (servo lag under load)
    assert max(st["max_tracking_error_rad"].values()) < math.radians(5)
    shape = s["shape"]
    if name == "wire_cell":
        assert shape["wire_shape_error_max_mm"] < 0.01 * config.wire.length
    else:
        assert shape["tool_path_error_max_mm"] < 2.0
    for f in ("log.csv", "tracking.png", "sim_vs_plan.png", "run.json", "trajectory.csv"):
        assert (tmp_path / f).stat().st_size > 0
    assert json.loads((tmp_path / "run.json").read_text())["stream"]["cycles"] == st["cycles"]
    text = run_mod.format_summary(s)
    assert "streamed to" in text and "commanded − measured" in text


@pytest.mark.emulator
@pytest.mark.slow
def test_run_on_the_emulated_servo_bus(tmp_path, capsys):
    assert (
        main(["run", "blade_cell", "--driver", "dynamixel", "--port", "emulator", "--out", str(tmp_path), "--json"])
        == 0
    )
    s = json.loads(capsys.readouterr().out)
    st = s["stream"]
    assert st["ended"] == "completed" and st["cycles"] == s["plan"]["samples"]
    assert s["shape"] == {}
    # the emulated servos move toward the goal at their profile velocity: they follow within a
    # few cycles' motion (more when the emulator process waits for a core on a loaded machine)
    assert max(st["max_tracking_error_rad"].values()) < math.radians(10)
    log = np.genfromtxt(tmp_path / "log.csv", delimiter=",", names=True)
    assert len(log) == st["cycles"]


def test_unknown_driver_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown driver"):
        run_mod.run(_config("blade_cell"), driver="ros", out_dir=tmp_path, progress=False)


def test_approach_move_joins_at_rest_within_scaled_limits():
    from planner import jobs

    config = _config("blade_cell")
    traj = jobs.plan(config).trajectory
    q_now = traj.q[0] + np.array([0.3, -0.2, 0.5])
    moved = run_mod.with_approach(traj, q_now, config.joints)
    n = moved.info["approach_samples"]
    assert np.allclose(moved.q[0], q_now) and np.allclose(moved.q[n:], traj.q)
    assert len(moved) == len(traj) + n and moved.t[1] - moved.t[0] == pytest.approx(1 / traj.rate_hz)
    assert np.allclose(moved.qd[[0, n]], 0.0, atol=1e-9)
    v = np.abs(np.diff(moved.q[: n + 1], axis=0)) * traj.rate_hz  # finite differences
    vmax = np.array([j.max_velocity for j in config.joints]) * run_mod.APPROACH_SCALE
    assert np.all(v <= vmax * (1 + 1e-6))
    assert run_mod.with_approach(traj, traj.q[0], config.joints) is traj


@pytest.mark.emulator
def test_the_emulated_bus_waits_for_replies_the_scheduler_delays():
    # The emulator answers from a thread of this process; on a loaded machine that thread can
    # wait for the CPU for hundreds of milliseconds. A 240 ms stall (one reply that late, the
    # emulator answering nothing meanwhile) is three failed cycles on a serial port's allowance
    # (22 ms a packet on a pseudo-terminal, 3 tries a cycle), not on the emulated bus.
    config = load_config(builtin_config_dir() / "blade_cell.toml")
    bus = run_mod._connect(config, run_mod.EMULATOR_PORT)
    try:
        assert bus.emulator is not None and bus.driver.timeout_ms == run_mod.EMULATOR_TIMEOUT_MS
        bus.driver.open()
        bus.emulator.inject(bus.driver.ids[0], "late", count=1, delay=0.24)
        for _ in range(4):
            q = bus.driver.read()
        assert q.shape == (len(config.joints),) and np.all(np.isfinite(q))
    finally:
        bus.close()
