"""`wireplan run` refuses what it can before planning, writing or sending anything: commands
the calibration cannot map (checked before the first byte), a bad port or missing servo
(found before planning), options that do not apply, outputs that cannot be written; an
interrupted stream exits 130 with its report, a failed one leaves a complete report."""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drivers import DriverError
from drivers import emulator as emulator_mod
from drivers.base import DriverBase, stream
from drivers.dynamixel import DynamixelDriver
from drivers.emulator import ServoEmulator
from planner import jobs
from planner import run as run_mod
from planner.cli import main
from planner.config import CellConfig, builtin_config_dir, load_config
from planner.errors import LimitError
from planner.motion.trajectory import JointTrajectory
from planner.outputs import staged_dir

WIRE = load_config(builtin_config_dir() / "wire_cell.toml")
BLADE = load_config(builtin_config_dir() / "blade_cell.toml")
ROOT = Path(__file__).resolve().parents[1]


def with_offset(config: CellConfig, joint: int, offset: float) -> CellConfig:
    """``config`` with the servo offset (rad) of joint number ``joint`` replaced, built
    directly (the loader would refuse a calibration that cannot represent the joint range)."""
    arms, k = [], 0
    for arm in config.arms:
        joints = []
        for j in arm.joints:
            joints.append(replace(j, servo=replace(j.servo, offset=offset)) if k == joint else j)
            k += 1
        arms.append(replace(arm, joints=tuple(joints)))
    return replace(config, arms=tuple(arms))


def rest_to_rest(q0: np.ndarray, q1: np.ndarray, duration: float, rate: float, names) -> JointTrajectory:
    """Quintic rest-to-rest move q0 → q1 (rad) in ``duration`` s; peak speed 1.875 |q1 − q0| / T."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    s = t / t[-1]
    d = np.asarray(q1, float) - np.asarray(q0, float)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddshape = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return JointTrajectory(t, q0 + shape[:, None] * d, dshape[:, None] * d, ddshape[:, None] * d, tuple(names), rate)


@pytest.fixture
def emulators(monkeypatch) -> list[ServoEmulator]:
    """Every built-in emulator that ``--port emulator`` starts, for inspecting its bus."""
    made: list[ServoEmulator] = []
    real = emulator_mod.emulator_for

    def capture(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(emulator_mod, "emulator_for", capture)
    return made


@pytest.fixture
def no_planning(monkeypatch):
    """Fail the test if anything is planned."""

    def refuse(*args, **kwargs):
        raise AssertionError("planned, though the run should have been refused before planning")

    monkeypatch.setattr(jobs, "plan", refuse)


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("wireplan run: error: "), err
    return err


def leftovers(folder: Path) -> list[str]:
    """Hidden scratch folders (staged outputs) left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# --------------------------------------------------------------------------- calibration


@pytest.mark.emulator
def test_stream_refuses_commands_off_the_tick_range_before_opening_the_port():
    # offset -180 deg on left_shoulder: its ticks 0..4095 reach joint angles [-360, -0.088] deg,
    # so a move from -0.3 rad to +0.3 rad (inside the ±170 deg limits) leaves the tick range midway
    joints = with_offset(WIRE, 0, -math.pi).joints
    q0 = np.zeros(len(joints))
    q0[0] = -0.3
    q1 = q0.copy()
    q1[0] = 0.3
    traj = rest_to_rest(q0, q1, 1.0, 100.0, [j.name for j in joints])
    with ServoEmulator([j.servo.id for j in joints]) as emu:
        drv = DynamixelDriver(WIRE.bus, joints, port=emu.port, rate_hz=100.0, timeout_ms=150.0)
        with pytest.raises(
            LimitError,
            match=r"sample (\d+): joint 'left_shoulder' at .* maps to tick 4096 of "
            r"servo 1 .*nothing was sent",
        ) as info:
            stream(drv, traj, joints)
        emu.drain()
        assert emu.writes == [] and emu.received == []  # the port was not even opened
    assert 0 < int(re.match(r"sample (\d+)", str(info.value)).group(1)) < len(traj)


@pytest.mark.emulator
@pytest.mark.slow
def test_run_refuses_a_plan_off_the_tick_range_before_anything_is_written(tmp_path, emulators):
    plan = jobs.plan(BLADE)
    shoulder = plan.trajectory.q[:, 0]
    q0 = shoulder[0]
    # an offset whose reach (one revolution) ends halfway between the start and the far end of
    # the shoulder's motion: the start maps to a tick, the far end does not
    if shoulder.max() - q0 > q0 - shoulder.min():
        offset = 0.5 * (q0 + shoulder.max()) - math.pi + 2 * math.pi / 4096
    else:
        offset = 0.5 * (q0 + shoulder.min()) + math.pi
    assert abs(shoulder - q0).max() > 0.1
    config = with_offset(BLADE, 0, offset)
    out = tmp_path / "report"
    with pytest.raises(LimitError, match=r"sample \d+: joint 'shoulder' .*nothing was sent"):
        run_mod.run(config, driver="dynamixel", port="emulator", out_dir=out, progress=False)
    (emu,) = emulators
    emu.drain()
    assert emu.writes == []  # pinged and read, never written
    assert emu.received and not emu._running
    assert not out.exists() and leftovers(tmp_path) == []


@pytest.mark.emulator
@pytest.mark.slow
def test_the_move_to_the_start_is_checked_through_the_calibration_too(tmp_path):
    from planner.calibration import Calibration

    # shoulder offset -10 deg: ticks 0..4095 reach [-190, 169.91] deg, short of the 170 deg limit
    # (the loader would refuse it); the job itself stays below 65 deg. The shoulder servo reads
    # tick 4096 = 170 deg: inside the joint limits, so the move to the start begins there, at a
    # tick the servo does not take
    config = with_offset(BLADE, 0, math.radians(-10.0))
    q0 = jobs.plan(config).trajectory.q[0]
    ticks = Calibration.from_joints(config.joints).to_ticks(q0)
    initial = {1: 4096, 2: int(ticks[1]), 3: int(ticks[2])}
    out = tmp_path / "report"
    with ServoEmulator([1, 2, 3], initial=initial, baudrate=config.bus.baudrate) as emu:
        with pytest.raises(LimitError, match=r"sample 0: joint 'shoulder' at 2.96706 rad maps to tick 4096"):
            run_mod.run(config, driver="dynamixel", port=emu.port, out_dir=out, progress=False)
        emu.drain()
        assert emu.writes == []
    assert not out.exists() and leftovers(tmp_path) == []


@pytest.mark.mujoco
def test_simulated_servos_refuse_what_the_real_ones_would():
    from drivers.mujoco import MujocoDriver

    drv = MujocoDriver(with_offset(BLADE, 0, -math.pi), record=False)
    drv.open()
    drv.enable()
    drv.send(np.array([-0.5, 0.0, 0.0]))  # -0.5 rad is inside the shoulder's reach [-2π, 0)
    with pytest.raises(LimitError, match="joint 'shoulder' at 0.1 rad maps to tick 4161"):
        drv.send(np.array([0.1, 0.0, 0.0]))


# --------------------------------------------------------------------------- the bus first


def test_a_bad_port_is_found_before_planning(tmp_path, capsys, no_planning):
    out = tmp_path / "report"
    assert (
        main(["run", "blade_cell", "--driver", "dynamixel", "--port", str(tmp_path / "ttyNOPE"), "--out", str(out)])
        == 2
    )
    err = one_line_error(capsys)
    assert f"cannot open serial port {tmp_path / 'ttyNOPE'}: No such file or directory" in err
    assert not out.exists()


@pytest.mark.emulator
def test_a_missing_servo_is_found_before_planning(tmp_path, capsys, no_planning):
    out = tmp_path / "report"
    with ServoEmulator([1, 2], baudrate=BLADE.bus.baudrate) as emu:  # the blade cell has servos 1, 2, 3
        assert main(["run", "blade_cell", "--driver", "dynamixel", "--port", emu.port, "--out", str(out)]) == 2
        emu.drain()
        assert emu.writes == []
    err = one_line_error(capsys)
    assert "servo 3 (wrist) did not answer a ping" in err and "id 1: model 1020, id 2: model 1020" in err
    assert not out.exists()


@pytest.mark.emulator
def test_connect_pings_and_reads_but_writes_nothing():
    joints = WIRE.joints
    with ServoEmulator([j.servo.id for j in joints]) as emu:
        drv = DynamixelDriver(replace(WIRE.bus, torque_off_on_close=True), joints, port=emu.port, timeout_ms=150.0)
        drv.connect()
        np.testing.assert_allclose(drv.read(), 0.0, atol=math.pi / 4096)  # the servos at their centre ticks
        drv.close()
        emu.drain()
        assert emu.writes == []
        assert {pk.instruction for pk in emu.received} <= {0x01, 0x02, 0x82}  # ping, read, sync read
        drv.open()  # opening configures: the operating mode is read, the profiles written
        emu.drain()
        assert {w.address for w in emu.writes} >= {108, 112}
        drv.close()


# --------------------------------------------------------------------------- exit status

INTERRUPTED = ["--driver dynamixel --port emulator", "--driver sim --realtime"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "options",
    [pytest.param(INTERRUPTED[0], marks=pytest.mark.emulator), pytest.param(INTERRUPTED[1], marks=pytest.mark.mujoco)],
)
def test_an_interrupted_run_exits_130_with_its_report(tmp_path, options):
    out = tmp_path / "report"
    code = "import sys; from planner.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["run", "blade_cell", *options.split(), "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *argv], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        for line in proc.stderr:  # progress lines; the blade job streams for 10 s
            if line.startswith("wireplan: streaming"):
                break
        else:
            pytest.fail(f"the run ended before streaming: {proc.communicate(timeout=60)}")
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "ended: interrupted" in stdout and stderr.strip().splitlines()[-1] == "wireplan run: interrupted"
    report = json.loads((out / "run.json").read_text())
    assert report["stream"]["ended"] == "interrupted" and 0 < report["stream"]["cycles"] < report["plan"]["samples"]
    assert all(Path(f).is_file() for f in report["files"])


# --------------------------------------------------------------------------- outputs


@pytest.mark.parametrize(
    "option, value, message",
    [
        ("--out", "afile", "a file of that name exists"),
        ("--video", "/proc/x.gif", "cannot write '/proc/x.gif'"),
        ("--video", "run.avi", "its name must end in .gif or .mp4"),
        ("--video", "nodir/run.gif", "the folder 'nodir' does not exist"),
    ],
)
def test_outputs_are_checked_before_planning(tmp_path, monkeypatch, capsys, no_planning, option, value, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("keep me")
    argv = ["run", "blade_cell", option, value] + (["--out", "report"] if option != "--out" else [])
    assert main(argv) == 2
    assert message in one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    assert (tmp_path / "afile").read_text() == "keep me"


@pytest.mark.emulator
@pytest.mark.slow
def test_a_failed_stream_leaves_a_complete_report_with_the_error(tmp_path, emulators):
    out = tmp_path / "report"

    def fault(stage, fraction):
        if stage == "streaming" and fraction >= 0.03 and not emulators[0].servos[2].faults.silent:
            emulators[0].inject(2, "silent")  # servo 2 stops answering mid-stream

    with pytest.raises(DriverError, match="servo 2 .* failed 3 consecutive reads") as info:
        run_mod.run(BLADE, driver="dynamixel", port="emulator", out_dir=out, progress=fault)
    report = json.loads((out / "run.json").read_text())
    assert report["error"] == str(info.value)
    assert report["stream"]["ended"] == f"error: {info.value}"
    cycles = report["stream"]["cycles"]
    assert 0 < cycles < report["plan"]["samples"]
    assert len(np.genfromtxt(out / "log.csv", delimiter=",", names=True)) == cycles
    names = {Path(f).name for f in report["files"]}
    assert {"run.json", "log.csv", "tracking.png", "trajectory.csv", "summary.json"} <= names
    assert all(Path(f).parent == out and Path(f).is_file() for f in report["files"])
    assert leftovers(tmp_path) == []


@pytest.mark.mujoco
def test_a_failure_before_streaming_leaves_the_old_report_untouched(tmp_path):
    out = tmp_path / "report"
    with staged_dir(out) as old:  # an old report, written as wireplan writes one
        (old.path / "run.json").write_text("{}")
    before = sorted(p.name for p in out.iterdir())
    bad = with_offset(BLADE, 0, -math.pi)  # the blade job's shoulder angles are positive: off the tick range
    with pytest.raises(LimitError, match="sample 0: joint 'shoulder'"):
        run_mod.run(bad, driver="sim", out_dir=out, progress=False)
    assert sorted(p.name for p in out.iterdir()) == before and (out / "run.json").read_text() == "{}"
    assert leftovers(tmp_path) == []


# --------------------------------------------------------------------------- options


@pytest.mark.parametrize(
    "options, message",
    [
        (["--port", "/dev/ttyUSB0"], "--port /dev/ttyUSB0 applies to --driver dynamixel only"),
        (["--driver", "dynamixel", "--port", "emulator", "--realtime"], "--realtime applies to --driver sim only"),
        (["--driver", "dynamixel", "--port", "emulator", "--video", "run.gif"], "--video applies to --driver sim only"),
    ],
)
def test_options_that_do_not_apply_are_refused(tmp_path, monkeypatch, capsys, no_planning, options, message):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "blade_cell", *options]) == 2
    assert message in one_line_error(capsys)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- the stream's end


class FailingClose(DriverBase):
    """A driver whose ``close`` fails after an otherwise complete stream."""

    joint_names = ("a", "b")

    def open(self):
        pass

    def enable(self):
        pass

    def send(self, q):
        self.q = np.array(q)

    def read(self):
        return getattr(self, "q", np.zeros(2))

    def stop(self):
        pass

    def close(self):
        raise DriverError("port lost while closing")


def test_a_fault_of_the_controlled_stop_fails_the_stream_with_its_log():
    from planner.config import JointSpec
    from planner.servos import SERVO_MODELS, ServoSpec

    joints = [
        JointSpec(n, -1.0, 1.0, 1.5, 10.0, ServoSpec(i + 1, SERVO_MODELS["XM430-W350"], 0.0, 1))
        for i, n in enumerate("ab")
    ]
    traj = rest_to_rest(np.zeros(2), np.array([0.2, -0.1]), 0.5, 200.0, "ab")  # peak 0.75 rad/s
    with pytest.raises(DriverError, match="port lost while closing") as info:
        stream(FailingClose(), traj, joints, realtime=False)
    log = info.value.stream_log
    assert log.cycles == len(traj) and log.ended == "error: port lost while closing"
