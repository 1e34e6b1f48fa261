"""The Dynamixel driver (real dynamixel_sdk) streaming to the pty emulator: commands on the
wire, faults, limits, connect errors, Ctrl-C."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from dynamixel_sdk.robotis_def import COMM_RX_CORRUPT, COMM_RX_TIMEOUT

from drivers import DriverError
from drivers.base import stream
from drivers.dynamixel import DynamixelDriver
from drivers.emulator import ServoEmulator, emulated_bus
from drivers.protocol2 import ADDR_GOAL_POSITION, ADDR_OPERATING_MODE, ADDR_TORQUE_ENABLE
from planner.config import builtin_config_dir, load_config
from planner.errors import LimitError
from planner.motion.trajectory import JointTrajectory

pytestmark = pytest.mark.emulator

CONFIG = load_config(builtin_config_dir() / "wire_cell.toml")
JOINTS = CONFIG.joints
IDS = [j.servo.id for j in JOINTS]
NAMES = tuple(j.name for j in JOINTS)


def expected_ticks(q: np.ndarray) -> np.ndarray:
    """The e-Manual mapping written out here, independently of drivers.dynamixel:
    tick = 2048 + direction·(q − offset)·4096/2π, rounded half up."""
    off = np.array([j.servo.offset for j in JOINTS])
    d = np.array([j.servo.direction for j in JOINTS])
    return np.floor(2048 + d * (q - off) * 4096 / (2 * math.pi) + 0.5).astype(int)


TICK_LO = np.minimum(*[expected_ticks(np.array([getattr(j, side) for j in JOINTS])) for side in ("lower", "upper")])
TICK_HI = np.maximum(*[expected_ticks(np.array([getattr(j, side) for j in JOINTS])) for side in ("lower", "upper")])


def quintic(rate: float, duration: float, amplitude_fraction: float = 0.5) -> JointTrajectory:
    """Rest-to-rest quintic from 0 to a fraction of each joint's reach in ``duration`` s;
    peak speed 1.875·A/T, kept below each joint's velocity limit."""
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    s = t / t[-1]
    vmax = np.array([j.max_velocity for j in JOINTS])
    signs = np.array([1, -1, 1, -1, 1, -1])
    amp = signs * amplitude_fraction * vmax * duration / 1.875
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddshape = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return JointTrajectory(t, shape[:, None] * amp, dshape[:, None] * amp, ddshape[:, None] * amp, NAMES, rate)


# Reply timeouts here are generous: on a loaded 2-core machine the emulator thread can stall
# for tens of milliseconds (the driver's default is 2 ms + return delays + USB latency).
def driver_for(emu: ServoEmulator, rate: float, timeout_ms: float = 150.0, **bus) -> DynamixelDriver:
    return DynamixelDriver(replace(CONFIG.bus, **bus), JOINTS, port=emu.port, rate_hz=rate, timeout_ms=timeout_ms)


def sync_goal_writes(emu: ServoEmulator) -> np.ndarray:
    """Goal positions (ticks) of every sync write, one row per packet, columns in joint order
    (-1 where a servo did not take the write)."""
    emu.drain()
    rows: dict[int, dict[int, int]] = {}
    for w in emu.writes:
        if w.address == ADDR_GOAL_POSITION and w.instruction == 0x83:
            rows.setdefault(w.seq, {})[w.servo_id] = w.value
    return np.array([[row.get(i, -1) for i in IDS] for _, row in sorted(rows.items())])


def _u16(params: bytes) -> int:
    return params[0] | params[1] << 8


def assert_all_goals_within_limits(emu: ServoEmulator) -> None:
    emu.drain()
    goals = [(IDS.index(w.servo_id), w.value) for w in emu.writes if w.address == ADDR_GOAL_POSITION]
    assert goals and all(TICK_LO[j] <= v <= TICK_HI[j] for j, v in goals)


def test_stream_puts_commanded_ticks_on_the_wire_every_cycle():
    traj = quintic(rate=100.0, duration=0.5)
    with ServoEmulator(IDS) as emu:
        drv = driver_for(emu, 100.0)
        mismatches = []

        def check(stage, fraction):  # after cycle k-1 the goal registers hold q[k-1]
            k = round(fraction * len(traj))
            regs = [emu.register(i, ADDR_GOAL_POSITION) for i in IDS]
            if regs != expected_ticks(traj.q[k - 1]).tolist():
                mismatches.append(k)

        log = stream(drv, traj, JOINTS, realtime=True, progress=check)
        assert log.ended == "completed" and log.cycles == len(traj)
        assert mismatches == []
        goals = sync_goal_writes(emu)
        # write 0 holds the position at enable, then one write per cycle, then the hold at stop
        assert len(goals) == len(traj) + 2
        np.testing.assert_array_equal(goals[1:-1], expected_ticks(traj.q))
        np.testing.assert_array_equal(goals[-1], expected_ticks(traj.q[-1]))  # held where it ended
        assert_all_goals_within_limits(emu)
        # one sync read of Present Position per cycle (plus one at open and one for the hold),
        # Hardware Error Status every 10th cycle
        sync_reads = [_u16(pk.params) for pk in emu.received if pk.instruction == 0x82]
        assert sync_reads.count(132) == len(traj) + 2
        assert sync_reads.count(70) == len(traj) // 10
        # the measured positions follow within two cycles of motion at the velocity limit
        vmax = np.array([j.max_velocity for j in JOINTS])
        assert np.all(np.abs(log.tracking_error) <= 2 * vmax / 100.0 + 2 * 2 * math.pi / 4096)
        # paced on absolute deadlines: no cycle starts before its own (how late some start is
        # depends on the machine's load, so the achieved rate is not bounded from below here)
        assert log.summary()["driver"] == "dynamixel"
        assert np.all(log.t >= np.arange(log.cycles) / 100.0 - 1e-9) and np.all(log.jitter >= 0.0)
        assert [emu.register(i, ADDR_TORQUE_ENABLE, 1) for i in IDS] == [1] * 6  # torque stays on (config)


def test_driver_configures_servos_and_reads_signed_positions():
    with ServoEmulator(IDS) as emu:
        emu.set_position(1, -5)  # pushed just past tick 0
        with driver_for(emu, 100.0) as drv:
            q = drv.read()
        assert q[0] == pytest.approx((-5 - 2048) * 2 * math.pi / 4096)
        addresses = {(w.servo_id, w.address): w.value for w in emu.writes}
        assert addresses[(1, 9)] == 0  # return delay from config (0 µs)
        assert addresses[(1, 112)] == 66  # 90 deg/s in 0.229 rpm units, rounded up
        assert addresses[(3, 112)] == math.ceil(20 / 0.229)  # 120 deg/s = 20 rpm
        assert addresses[(1, 108)] == 17  # 360 deg/s² in 214.577 rev/min² units


def test_driver_sets_position_mode_with_torque_off_then_enables():
    with ServoEmulator(IDS) as emu:
        servo = emu.servos[3]
        servo.table[ADDR_OPERATING_MODE] = 4  # extended position mode, torque on: EEPROM locked
        servo.table[ADDR_TORQUE_ENABLE] = 1
        with driver_for(emu, 100.0) as drv:
            drv.enable()
            emu.drain()
            order = [(w.address, w.value) for w in emu.writes if w.servo_id == 3]
        # rev/min² per unit 214.577 (e-Manual), rounded up
        accel_units = math.ceil(JOINTS[2].max_acceleration / (2 * math.pi) * 3600 / 214.577)
        assert order[:4] == [(ADDR_TORQUE_ENABLE, 0), (ADDR_OPERATING_MODE, 3), (9, 0), (108, accel_units)]
        assert (ADDR_TORQUE_ENABLE, 1) in order[4:]
        assert emu.register(3, ADDR_OPERATING_MODE, 1) == 3


def test_torque_off_on_close_only_when_configured():
    for flag, expected in ((False, 1), (True, 0)):
        with ServoEmulator(IDS) as emu:
            drv = driver_for(emu, 100.0, torque_off_on_close=flag)
            drv.open()
            drv.enable()
            drv.close()
            assert [emu.register(i, ADDR_TORQUE_ENABLE, 1) for i in IDS] == [expected] * 6


def test_limit_violating_trajectory_sends_nothing():
    traj = quintic(rate=100.0, duration=0.5)
    q = traj.q.copy()
    q[30, 2] = JOINTS[2].upper + 0.01
    bad = JointTrajectory(traj.t, q, traj.qd, traj.qdd, NAMES, traj.rate_hz)
    with ServoEmulator(IDS) as emu:
        with pytest.raises(LimitError, match="left_wrist"):
            stream(driver_for(emu, 100.0), bad, JOINTS)
        time.sleep(0.02)
        assert emu.writes == [] and emu.received == []  # the port was not even opened


def test_start_away_from_the_servos_sends_only_holds():
    traj = quintic(rate=100.0, duration=0.5)
    start = expected_ticks(traj.q[0])
    with ServoEmulator(IDS, initial={4: start[3] + 200}) as emu:  # right_shoulder 200 ticks away
        with pytest.raises(LimitError, match="right_shoulder"):
            stream(driver_for(emu, 100.0), traj, JOINTS, start_tolerance=0.02)
        goals = sync_goal_writes(emu)
    held = start.copy()
    held[3] += 200
    assert len(goals) >= 1 and np.all(goals == held)  # every goal written is where the servos are


def test_servo_outside_its_joint_limits_is_not_enabled():
    beyond = int(TICK_HI[2]) + 40  # left_wrist, 40 ticks past the end of its range
    with ServoEmulator(IDS, initial={3: beyond}) as emu:
        with pytest.raises(LimitError, match=r"joint 'left_wrist' \(servo 3\) is at .* outside"):
            stream(driver_for(emu, 100.0), quintic(rate=100.0, duration=0.5), JOINTS)
        emu.drain()
        assert [
            w for w in emu.writes if w.address == ADDR_GOAL_POSITION or (w.address == ADDR_TORQUE_ENABLE and w.value)
        ] == []
        assert emu.register(3, 132) == beyond


def test_servo_resting_just_past_a_limit_is_held_at_the_limit():
    with ServoEmulator(IDS, initial={3: int(TICK_HI[2]) + 2}) as emu:
        with driver_for(emu, 100.0) as drv:
            drv.enable()
        goals = sync_goal_writes(emu)
    assert goals[0][2] == TICK_HI[2] and np.all(goals[:, 2] == TICK_HI[2])


def test_missing_servo_reported_with_ids_found():
    with ServoEmulator([1, 2, 3, 5, 6, 9]) as emu:
        with pytest.raises(DriverError) as info:
            driver_for(emu, 100.0, timeout_ms=20.0).open()
    msg = str(info.value)
    assert "servo 4 (right_shoulder) did not answer" in msg
    assert "id 1: model 1020" in msg and "id 9: model 1020" in msg and "id 4:" not in msg
    assert info.value.servo_id == 4 and info.value.result == COMM_RX_TIMEOUT
    assert emu.writes == []


def test_wrong_model_reported():
    with ServoEmulator(IDS, models={2: "XL430-W250"}) as emu:
        with pytest.raises(DriverError, match=r"servo 2 \(left_elbow\) is model number 1060, expected XM430-W350"):
            driver_for(emu, 100.0, timeout_ms=20.0).open()


FAULT_RATE = 5.0  # Hz: a 200 ms cycle budget holds 1 read + 2 retries of 40 ms timeout each


def run_with_fault(fault: str, at: int = 5, servo: int = 4, **kw):
    traj = quintic(rate=FAULT_RATE, duration=1.4)
    emu = ServoEmulator(IDS).start()
    drv = driver_for(emu, FAULT_RATE, timeout_ms=40.0)

    def inject(stage, fraction):
        if round(fraction * len(traj)) == at:
            if fault == "lost_port":
                emu.close()
            else:
                emu.inject(servo, fault, **kw)

    try:
        log = stream(drv, traj, JOINTS, progress=inject)
        return emu, drv, log, None
    except DriverError as exc:
        return emu, drv, exc.stream_log, exc
    finally:
        emu.close()


@pytest.mark.parametrize("fault, kw", [("drop", {}), ("corrupt_crc", {}), ("late", {"delay": 0.06})])
def test_transient_fault_is_retried_within_the_cycle(fault, kw):
    emu, drv, log, exc = run_with_fault(fault, **kw)
    assert exc is None and log.ended == "completed"
    assert drv.retries_used >= 1 and drv.stale_reads == 0
    assert_all_goals_within_limits(emu)


@pytest.mark.parametrize(
    "fault, kw, servo, result, blamed",
    [
        ("silent", {}, 4, COMM_RX_TIMEOUT, {4}),
        ("drop", {"count": 1000}, 4, COMM_RX_TIMEOUT, {4}),
        ("corrupt_crc", {"count": 1000}, 4, COMM_RX_CORRUPT, {4}),
        # the last servo on the bus, late by more than the cycle's three 40 ms tries: no reply
        # arrives within the cycle. (A servo answering late also holds up the replies queued
        # behind it, as on a real half-duplex bus: those timeouts use up the cycle's budget, and
        # whether its third try still fits depends on the machine's timing.)
        ("late", {"count": 1000, "delay": 0.3}, 6, COMM_RX_TIMEOUT, {6}),
    ],
)
def test_persistent_fault_aborts_within_one_cycle(fault, kw, servo, result, blamed):
    emu, drv, log, exc = run_with_fault(fault, at=5, servo=servo, **kw)
    assert isinstance(exc, DriverError)
    assert exc.servo_id in blamed and exc.address == 132 and exc.result == result
    assert f"servo {exc.servo_id} ({NAMES[exc.servo_id - 1]}) failed 3 consecutive reads" in str(exc)
    assert log.cycles == 5 and log.ended.startswith("error:")
    assert_all_goals_within_limits(emu)
    assert len(sync_goal_writes(emu)) <= 5 + 1 + 1 + 1  # enable hold, 5 good cycles, the failed one, stop hold


def test_hardware_error_aborts_within_one_cycle():
    emu, drv, log, exc = run_with_fault("hardware_error", at=3, servo=2, bits=0x20)
    assert isinstance(exc, DriverError)
    assert exc.servo_id == 2 and exc.address == 70 and exc.result == 0x20
    assert "overload" in str(exc)
    assert log.cycles == 3
    assert_all_goals_within_limits(emu)


def test_lost_port_aborts():
    emu, drv, log, exc = run_with_fault("lost_port", at=4)
    assert isinstance(exc, DriverError) and "lost" in str(exc)
    assert log.cycles == 4
    assert drv._port is None  # closed despite the failures of the controlled stop


def test_sigint_stops_cleanly_in_process():
    """SIGINT after cycle 20 (raised from the progress callback, not after a wall-clock delay
    whose cycle count would depend on how fast the bus opened on this machine)."""
    traj = quintic(rate=50.0, duration=3.0, amplitude_fraction=0.3)

    def interrupt(stage: str, fraction: float) -> None:
        if round(fraction * len(traj)) == 20:
            os.kill(os.getpid(), signal.SIGINT)

    with ServoEmulator(IDS) as emu:
        drv = driver_for(emu, 50.0)
        log = stream(drv, traj, JOINTS, realtime=True, progress=interrupt)
        assert log.ended == "interrupted" and log.cycles == 20
        goals = sync_goal_writes(emu)
        assert len(goals) == log.cycles + 2  # nothing after the hold
        measured_ticks = expected_ticks(log.measured[-1])
        assert np.all(np.abs(goals[-1] - measured_ticks) <= 20)  # held near where it was
        assert_all_goals_within_limits(emu)
        assert drv._port is None


SCRIPT = """
import json, sys
from drivers.base import stream
from drivers.dynamixel import DynamixelDriver
from drivers.emulator import emulated_bus
from planner.config import builtin_config_dir, load_config
sys.path.insert(0, {tests!r})
from test_emulator_stream import quintic
cfg = load_config(builtin_config_dir() / "wire_cell.toml")
traj = quintic(rate=50.0, duration=5.0, amplitude_fraction=0.3)
with emulated_bus(cfg) as port:
    drv = DynamixelDriver.from_config(cfg, port, rate_hz=50.0, timeout_ms=20.0)
    started = lambda stage, f: round(f * len(traj)) == 1 and print("streaming", flush=True)
    log = stream(drv, traj, cfg.joints, realtime=True, progress=started)
print(json.dumps(log.summary()), flush=True)
"""


def test_sigint_stops_cleanly_in_a_subprocess():
    tests = str(Path(__file__).resolve().parent)
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT.format(tests=tests)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "streaming"  # after the first cycle
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["ended"] == "interrupted" and 0 < summary["cycles"] < 250


def test_emulated_bus_and_from_config():
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.05, -0.1])
    with emulated_bus(CONFIG, initial_q=q0) as port:
        drv = DynamixelDriver.from_config(CONFIG, port, timeout_ms=20.0)
        assert drv.port_name == port and drv.cycle_budget == pytest.approx(1 / CONFIG.job.rate_hz)
        with drv:
            np.testing.assert_allclose(drv.read(), q0, atol=math.pi / 4096)  # within half a tick
            baud = drv.read_register(IDS[0], 8, 1)
            drv.write_register(IDS[1], 112, 4, 123)  # profile velocity (RAM)
            assert drv.read_register(IDS[1], 112, 4) == 123
        assert baud == {1_000_000: 3, 2_000_000: 4, 4_000_000: 6}[CONFIG.bus.baudrate]  # e-Manual table
        assert _pty_alive(port)  # closing the driver leaves a bus it did not start
    assert not _pty_alive(port)  # stopped on exit


def test_the_driver_knows_no_emulator():
    """The emulator is the bus's test double: the driver has no name for it (``--port emulator``
    is resolved where the driver is chosen, planner.run); ``"emulator"`` is just a port that
    does not open."""
    drv = DynamixelDriver.from_config(CONFIG, "emulator", timeout_ms=20.0)
    assert drv.name == "dynamixel" and drv.port_name == "emulator"
    with pytest.raises(DriverError, match="emulator"):
        drv.connect()
    drv.close()


def _pty_alive(port: str) -> bool:
    """Whether someone still serves the pty (a PING gets an answer)."""
    from dynamixel_sdk import PortHandler, Protocol2PacketHandler
    from dynamixel_sdk.robotis_def import COMM_SUCCESS

    ph = PortHandler(port)
    try:
        if not ph.openPort():
            return False
    except Exception:  # noqa: BLE001 - the device is gone
        return False
    try:
        return Protocol2PacketHandler().ping(ph, IDS[0])[1] == COMM_SUCCESS
    finally:
        ph.closePort()
