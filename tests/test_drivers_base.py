"""drivers.base: limit checks before anything moves, the fixed-rate loop, the controlled stop."""

from __future__ import annotations

import gc
import math
import os
import signal

import numpy as np
import pytest

from drivers import DriverError, base
from drivers.base import Driver, DriverBase, StreamLog, check_command, check_trajectory, stream
from planner.config import JointSpec
from planner.errors import LimitError
from planner.motion.limits import joint_limits
from planner.motion.trajectory import JointTrajectory
from planner.servos import SERVO_MODELS, ServoSpec

XM = SERVO_MODELS["XM430-W350"]


def joint(name: str, sid: int, lower=-2.0, upper=2.0, vmax=1.5, amax=10.0) -> JointSpec:
    return JointSpec(name, lower, upper, vmax, amax, ServoSpec(sid, XM, 0.0, 1))


JOINTS = (joint("a", 1), joint("b", 2, lower=-1.0, upper=1.0, vmax=1.0))


def smooth(amplitudes, duration=0.5, rate=200.0, names=("a", "b")) -> JointTrajectory:
    """Quintic rest-to-rest move 0 → amplitudes (rad); peak speed 1.875·A/T (closed form)."""
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    s = t / t[-1]
    a = np.asarray(amplitudes, dtype=float)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / t[-1]
    ddshape = (60 * s - 180 * s**2 + 120 * s**3) / t[-1] ** 2
    return JointTrajectory(t, shape[:, None] * a, dshape[:, None] * a, ddshape[:, None] * a, names, rate)


class FakeDriver(DriverBase):
    """Records every call; the measured position lags the command by one cycle."""

    def __init__(self, names=("a", "b"), fail_at: int | None = None, exc: BaseException | None = None, on_send=None):
        self.joint_names = tuple(names)
        self.calls: list[str] = []
        self.sent: list[np.ndarray] = []
        self.q = np.zeros(len(names))
        self.fail_at, self.exc, self.on_send = fail_at, exc, on_send

    def open(self):
        self.calls.append("open")

    def enable(self):
        self.calls.append("enable")

    def send(self, q):
        k = len(self.sent)
        if self.on_send is not None:
            self.on_send(k)
        if self.fail_at is not None and k == self.fail_at:
            raise self.exc
        self.sent.append(np.array(q))

    def read(self):
        measured = self.q.copy()
        if self.sent:
            self.q = self.sent[-1].copy()
        return measured

    def stop(self):
        self.calls.append("stop")

    def close(self):
        self.calls.append("close")


class SimDriver(FakeDriver):
    simulated_time = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.advanced: list[float] = []

    def advance(self, dt):
        self.advanced.append(dt)


class FakeClock:
    """Stands in for the ``time`` module of drivers.base, so the pacing is tested on a clock
    no machine's load can disturb: ``perf_counter`` advances 1 µs per call (a spinning loop
    makes progress), ``sleep(dt)`` advances dt plus Linux's typical 80 µs overshoot, and
    ``work(dt)`` is time a driver spends in a call."""

    TICK = 1e-6
    OVERSHOOT = 8e-5

    def __init__(self) -> None:
        self.now = 0.0
        self.sleeps = 0

    def perf_counter(self) -> float:
        self.now += self.TICK
        return self.now

    def sleep(self, dt: float) -> None:
        self.sleeps += 1
        self.now += max(dt, 0.0) + self.OVERSHOOT

    def work(self, dt: float) -> None:
        self.now += dt


@pytest.fixture
def clock(monkeypatch) -> FakeClock:
    fake = FakeClock()
    monkeypatch.setattr(base, "time", fake)
    return fake


def test_fake_driver_satisfies_protocol():
    assert isinstance(FakeDriver(), Driver)


def test_stream_completes_and_logs_commanded_and_measured(clock):
    traj = smooth([0.3, -0.2])
    drv = FakeDriver()
    log = stream(drv, traj, JOINTS, realtime=False)
    assert drv.calls == ["open", "enable", "stop", "close"]
    assert log.ended == "completed" and log.cycles == len(traj)
    np.testing.assert_array_equal(log.commanded, traj.q)
    np.testing.assert_array_equal(np.array(drv.sent), traj.q)
    np.testing.assert_array_equal(log.measured[1:], traj.q[:-1])  # one-cycle lag of the fake
    s = log.summary()
    # tracking error of a one-cycle lag = the largest step, known in closed form for the quintic
    # (peak speed 1.875 A / T times the period, up to sampling): check against the data directly
    np.testing.assert_allclose(s["max_tracking_error_rad"]["a"], np.abs(np.diff(traj.q[:, 0])).max())
    assert s["cycles"] == len(traj) and s["ended"] == "completed"
    # a real (not simulated) driver is paced even with realtime=False: commands must not run
    # ahead of the joints (on the fake clock: exactly on schedule, up to its 1 µs ticks)
    assert log.wall_time >= traj.duration and s["achieved_rate_hz"] == pytest.approx(traj.rate_hz, rel=1e-4)


@pytest.mark.parametrize(
    "bad, match",
    [
        ("position", "position .* joint 'b'"),
        ("velocity", "velocity .* joint 'a'"),
        ("fd_velocity", "finite-difference velocity"),
    ],
)
def test_limit_violation_refused_before_driver_is_touched(bad, match):
    traj = smooth([0.3, -0.2])
    q, qd = traj.q.copy(), traj.qd.copy()
    if bad == "position":
        q[40, 1] = 1.2  # b is limited to ±1 rad
    elif bad == "velocity":
        qd[10, 0] = 1.6  # a is limited to 1.5 rad/s
    else:
        q[50:, 0] += 0.05  # a jump of 0.05 rad in 5 ms = 10 rad/s
    bad_traj = JointTrajectory(traj.t, q, qd, traj.qdd, traj.joint_names, traj.rate_hz)
    drv = FakeDriver()
    with pytest.raises(LimitError, match=match):
        stream(drv, bad_traj, JOINTS)
    assert drv.calls == [] and drv.sent == []


def test_start_far_from_the_joints_is_refused():
    traj = smooth([0.3, -0.2])
    q = traj.q + np.array([0.0, 0.05])  # b starts at 0.05 rad; the fake's joints are at 0
    shifted = JointTrajectory(traj.t, q, traj.qd, traj.qdd, traj.joint_names, traj.rate_hz)
    drv = FakeDriver()
    with pytest.raises(LimitError, match="joint 'b' is at 0 rad but the trajectory starts at 0.05"):
        stream(drv, shifted, JOINTS, start_tolerance=0.01)
    assert drv.calls == ["open", "enable", "stop", "close"] and drv.sent == []
    log = stream(FakeDriver(), shifted, JOINTS, start_tolerance=0.06)
    assert log.ended == "completed"


def test_step_limit_checked_separately():
    traj = smooth([0.3, -0.2])
    step = np.abs(np.diff(traj.q, axis=0)).max()
    with pytest.raises(LimitError, match="step per cycle"):
        stream(FakeDriver(), traj, JOINTS, max_step=0.5 * step)
    check_trajectory(traj, JOINTS, max_step=1.01 * step)  # no error


def test_check_command_rejects_out_of_range_and_big_steps():
    lim = joint_limits(("a", "b"), JOINTS, 100.0)
    check_command(np.array([2.0, -1.0]), None, lim)  # exactly on the limits is allowed
    with pytest.raises(LimitError, match="joint 'a'"):
        check_command(np.array([2.001, 0.0]), None, lim)
    with pytest.raises(LimitError, match="step"):
        check_command(np.array([0.0, 0.02]), np.array([0.0, 0.0]), lim)  # 1 rad/s · 10 ms = 0.01 rad
    with pytest.raises(LimitError, match="finite"):
        check_command(np.array([np.nan, 0.0]), None, lim)


def test_mismatched_joint_names_is_a_value_error():
    with pytest.raises(ValueError, match="differ"):
        stream(FakeDriver(names=("b", "a")), smooth([0.1, 0.1]), JOINTS)
    with pytest.raises(ValueError, match="no joint spec"):
        stream(FakeDriver(names=("a", "c")), smooth([0.1, 0.1], names=("a", "c")), JOINTS)


def test_error_mid_stream_stops_closes_and_reraises_with_log():
    drv = FakeDriver(fail_at=7, exc=DriverError("bus fault", servo_id=2, address=132, result=-3001))
    with pytest.raises(DriverError, match="bus fault") as info:
        stream(drv, smooth([0.3, -0.2]), JOINTS)
    assert drv.calls == ["open", "enable", "stop", "close"]
    log = info.value.stream_log
    assert log.cycles == 7 and log.ended == "error: bus fault"


def test_keyboard_interrupt_is_a_controlled_stop():
    drv = FakeDriver(fail_at=5, exc=KeyboardInterrupt())
    log = stream(drv, smooth([0.3, -0.2]), JOINTS)
    assert log.ended == "interrupted" and log.cycles == 5
    assert drv.calls == ["open", "enable", "stop", "close"]


def test_sigint_stops_between_cycles():
    """SIGINT while cycle 20 sends (not after a wall-clock delay: the count would depend on
    the machine's load): that cycle completes, no further one starts."""
    traj = smooth([0.3, -0.2], duration=2.0, rate=100.0)
    drv = FakeDriver(on_send=lambda k: os.kill(os.getpid(), signal.SIGINT) if k == 20 else None)
    before = signal.getsignal(signal.SIGINT)  # Python's default, or SIG_IGN when started in the background
    log = stream(drv, traj, JOINTS, realtime=True)
    assert log.ended == "interrupted"
    assert log.cycles == 21 and len(drv.sent) == 21
    assert drv.calls == ["open", "enable", "stop", "close"]
    assert len(drv.sent) == log.cycles  # nothing sent after the stop
    assert signal.getsignal(signal.SIGINT) is before  # handler restored


def test_failing_stop_does_not_hide_the_first_error():
    class BadStop(FakeDriver):
        def stop(self):
            super().stop()
            raise DriverError("port gone")

    drv = BadStop(fail_at=3, exc=DriverError("first"))
    with pytest.raises(DriverError, match="first") as info:
        stream(drv, smooth([0.1, 0.1]), JOINTS)
    assert "close" in drv.calls
    assert any("port gone" in note for note in info.value.__notes__)


def test_realtime_schedule_has_no_drift(clock):
    """A driver whose cycles take a random 0-3 ms at 200 Hz: absolute deadlines keep cycle k
    starting at k/200 s (a relative sleep would accumulate the work time, ~0.3 s here). On the
    fake clock, so the bounds are the loop's own (its spin ticks), not the machine's load."""
    rng = np.random.default_rng(1)
    traj = smooth([0.3, -0.2], duration=1.0, rate=200.0)
    drv = FakeDriver(on_send=lambda k: clock.work(rng.uniform(0, 0.003)))
    log = stream(drv, traj, JOINTS, realtime=True)
    assert log.ended == "completed"
    ideal = np.arange(log.cycles) / traj.rate_hz
    late = log.t - ideal
    assert np.all(np.abs(late) < 1e-5)  # every cycle on its deadline, none drifts
    np.testing.assert_allclose(log.jitter, late, atol=1e-5)
    assert log.summary()["achieved_rate_hz"] == pytest.approx(200.0, rel=1e-4)


def test_simulated_time_driver_is_advanced_one_period_per_cycle(clock):
    traj = smooth([0.3, -0.2], rate=500.0)
    drv = SimDriver()
    log = stream(drv, traj, JOINTS, realtime=False)
    assert clock.sleeps == 0 and clock.now < 0.01 * traj.duration  # never waits: faster than real time
    assert drv.advanced == [pytest.approx(1 / 500.0)] * len(traj)
    np.testing.assert_allclose(log.t, traj.t)
    assert np.all(log.jitter == 0.0)


def test_progress_and_csv(tmp_path):
    seen = []
    log = stream(FakeDriver(), smooth([0.1, 0.2]), JOINTS, progress=lambda stage, f: seen.append((stage, f)))
    assert seen[0] == ("streaming", 1 / log.cycles) and seen[-1] == ("streaming", 1.0)
    assert [round(f * log.cycles) for _, f in seen] == list(range(1, log.cycles + 1))
    path = log.to_csv(tmp_path / "log.csv")
    rows = path.read_text().splitlines()
    assert rows[0] == "t,jitter,cmd_a,cmd_b,meas_a,meas_b"
    assert len(rows) == log.cycles + 1
    data = np.genfromtxt(path, delimiter=",", skip_header=1)
    np.testing.assert_allclose(data[:, 2:4], log.commanded)


def test_summary_of_known_log():
    t = np.arange(5) * 0.01
    cmd = np.zeros((5, 1))
    meas = np.array([[0.0], [0.1], [-0.3], [0.0], [0.2]])
    jit = np.array([0.0, 1e-3, 2e-3, 3e-3, 4e-3])
    log = StreamLog(t, cmd, meas, jit, 5, "completed", ("a",), 100.0)
    s = log.summary()
    assert s["max_tracking_error_rad"]["a"] == pytest.approx(0.3)
    assert s["jitter_p50_ms"] == pytest.approx(2.0)
    assert s["achieved_rate_hz"] == pytest.approx(100.0)
    assert s["duration_s"] == pytest.approx(0.04)
    assert math.isclose(s["jitter_max_ms"], 4.0)


@pytest.mark.parametrize("enabled_before", [True, False])
def test_garbage_collector_is_paused_while_streaming_and_restored(enabled_before: bool):
    states: list[bool] = []
    drv = FakeDriver(on_send=lambda k: states.append(gc.isenabled()))
    (gc.enable if enabled_before else gc.disable)()
    try:
        stream(drv, smooth([0.3, -0.2], duration=1.0, rate=100.0), JOINTS, realtime=False)
        assert states and not any(states)
        assert gc.isenabled() is enabled_before
        drv = FakeDriver(fail_at=3, exc=DriverError("bus gone"))
        with pytest.raises(DriverError):
            stream(drv, smooth([0.3, -0.2], duration=1.0, rate=100.0), JOINTS, realtime=False)
        assert gc.isenabled() is enabled_before  # restored on errors too
    finally:
        gc.enable()
