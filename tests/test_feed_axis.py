"""The feed axis of a hot-blade cell: one more Dynamixel, in extended position mode, turning a
lead screw that moves the foam block (planner.config.FeedSpec and the [feed] table).

Checked against the closed form of the e-Manual mapping written out here: a slide position x
(mm) of a screw of lead p (mm per revolution) is the tick 2048 + d·(x − offset)·4096/p of a
4096-tick servo (offset in mm, direction d = ±1), rounded half up; extended position mode takes
the ticks −1 048 575 .. 1 048 575.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from drivers.base import stream
from drivers.dynamixel import DynamixelDriver
from drivers.emulator import emulator_for
from drivers.protocol2 import ADDR_GOAL_POSITION, ADDR_OPERATING_MODE, ADDR_PRESENT_POSITION, ADDR_TORQUE_ENABLE
from planner import config as config_module
from planner.calibration import EXTENDED_POSITION_MODE, POSITION_MODE, Calibration
from planner.config import FeedSpec, builtin_config_dir, load_config, load_config_text
from planner.errors import ConfigError, InputError, LimitError
from planner.motion.trajectory import JointTrajectory
from planner.servos import SERVO_MODELS

CONFIGS = builtin_config_dir()
WIRE_TEXT = (CONFIGS / "wire_cell.toml").read_text()
BLADE_TEXT = (CONFIGS / "blade_cell.toml").read_text()
HOTBLADE_TEXT = (CONFIGS / "hotblade_cell.toml").read_text()
WIRE_CELL = load_config(CONFIGS / "wire_cell.toml")

FEED_TABLE = """
[feed]
name = "feed"
servo_id = 7
model = "XM430-W350"
mm_per_revolution = 8.0
min = -10.0
max = 250.0
max_velocity = 5.0
max_acceleration = 20.0
offset = 120.0
direction = -1
"""


def hotblade_text(feed: str = FEED_TABLE) -> str:
    """The shipped hot-blade cell with ``feed`` for its [feed] table (and a slower cut with a shorter
    approach, within FEED_TABLE's slide)."""
    text = HOTBLADE_TEXT.replace("approach = 20.0", "approach = 10.0").replace("feed_speed = 8.0", "feed_speed = 4.0")
    return text[: text.index("[feed]")] + feed.strip() + "\n\n" + text[text.index("[hotblade]") :]


def feed_of(table: str = FEED_TABLE) -> FeedSpec:
    """The FeedSpec of a [feed] table, read by the config loader's own reader of that table."""
    data = tomllib.loads(table)["feed"]
    return config_module._feed(config_module._Table(data, "cell.toml", "feed"))


def within_ulps(a: np.ndarray, b: np.ndarray, n: int) -> bool:
    """Whether a and b agree to n units in the last place of b (a few roundings apart)."""
    return bool(np.all(np.abs(np.asarray(a) - b) <= n * np.spacing(np.abs(b))))


def closed_form_ticks(x: np.ndarray, pitch: float, offset: float, direction: int) -> np.ndarray:
    return np.floor(2048 + direction * (np.asarray(x) - offset) * 4096 / pitch + 0.5).astype(np.int64)


# --------------------------------------------------------------------------- the [feed] table


def test_a_hotblade_cell_reads_its_feed_after_the_arms():
    cell = load_config_text(hotblade_text(), str(CONFIGS / "hotblade_cell.toml"))
    assert cell.job_kind == "hotblade" and cell.feed == feed_of()
    assert [j.name for j in cell.joints][-1] == "feed" and len(cell.joints) == 7


def test_the_feed_is_a_joint_in_motor_units():
    feed = feed_of()
    rad_per_mm = 2 * math.pi / 8.0
    joint = feed.joint
    assert feed.name == joint.name == "feed" and feed.mm_per_revolution == 8.0
    assert (joint.lower, joint.upper) == pytest.approx((-10.0 * rad_per_mm, 250.0 * rad_per_mm), rel=1e-15)
    assert joint.max_velocity == pytest.approx(5.0 * rad_per_mm, rel=1e-15)
    assert joint.max_acceleration == pytest.approx(20.0 * rad_per_mm, rel=1e-15)
    servo = feed.servo
    assert (servo.id, servo.model, servo.direction, servo.mode) == (7, SERVO_MODELS["XM430-W350"], -1, 4)
    assert servo.offset == pytest.approx(120.0 * rad_per_mm, rel=1e-15)
    # and back in slide units
    assert (feed.lower, feed.upper, feed.offset) == pytest.approx((-10.0, 250.0, 120.0), rel=1e-15)
    assert (feed.max_velocity, feed.max_acceleration) == pytest.approx((5.0, 20.0), rel=1e-15)


def test_a_feed_spec_holds_a_multi_turn_servo_and_a_positive_lead():
    feed = feed_of()
    with pytest.raises(InputError, match="must run in extended position mode"):
        FeedSpec(replace(feed.joint, servo=replace(feed.servo, mode=POSITION_MODE)), 8.0)
    for bad in (0.0, -8.0, math.inf, math.nan):
        with pytest.raises(InputError, match="mm_per_revolution must be a positive number"):
            FeedSpec(feed.joint, bad)


@pytest.mark.parametrize("pitch", [8.0, 2.0, 5.0, 40.0, 1.25, 0.7, 3.0])
def test_conversions_round_trip_to_rounding(pitch):
    slow = {"mm_per_revolution = 8.0": f"mm_per_revolution = {pitch}", "max = 250.0": "max = 100.0"}
    slow |= {"offset = 120.0": "offset = 50.0", "max_velocity = 5.0": "max_velocity = 0.1"}
    feed = feed_of(re.sub("|".join(map(re.escape, slow)), lambda m: slow[m.group()], FEED_TABLE))
    x = np.random.default_rng(14).uniform(-300.0, 300.0, size=(50, 3))
    q = feed.to_motor(x)
    assert q.shape == x.shape
    assert within_ulps(q, x / pitch * 2 * math.pi, 2)  # revolutions × 2π, rounded in another order
    assert within_ulps(feed.to_slide(q), x, 2)
    # whole revolutions of the screw are whole turns of the motor
    n = np.arange(-256, 257)
    assert within_ulps(feed.to_motor(n * pitch), 2 * math.pi * n, 2)
    assert within_ulps(feed.to_slide(2 * math.pi * n), n * pitch, 2)


def test_one_tick_of_an_8_mm_lead_screw_is_8_4096_mm():
    feed = feed_of()  # 8 mm per revolution, offset 120 mm, direction -1, 4096 ticks per revolution
    cal = Calibration.from_joints([feed.joint])
    tick_mm = 8.0 / 4096
    k = np.array([-1_046_527, -409_600, -4096, -1, 0, 1, 2, 4096, 409_600, 1_050_623])  # ticks from the centre
    x = 120.0 + k * tick_mm
    ticks = np.array([cal.to_ticks(feed.to_motor([xi]))[0] for xi in x])
    np.testing.assert_array_equal(ticks, 2048 - k)  # direction -1
    np.testing.assert_array_equal(ticks, closed_form_ticks(x, 8.0, 120.0, -1))
    np.testing.assert_allclose(feed.to_slide(cal.to_rad(ticks[:, None]))[:, 0], x, rtol=0, atol=1e-9)
    # rounding to the nearest tick: 0.49 tick past a tick stays, 0.51 goes to the next
    assert cal.to_ticks(feed.to_motor([120.0 + 0.49 * tick_mm]))[0] == 2048
    assert cal.to_ticks(feed.to_motor([120.0 + 0.51 * tick_mm]))[0] == 2047
    # one tick past the end of extended position mode is refused
    with pytest.raises(LimitError, match=r"tick -1048576 of servo 7 \(XM430-W350, extended position mode"):
        cal.to_ticks(feed.to_motor([120.0 + 1_050_624 * tick_mm]))


def _with(old: str, new: str) -> str:
    assert old in FEED_TABLE, old
    return FEED_TABLE.replace(old, new, 1)


@pytest.mark.parametrize(
    "feed, key, fragment",
    [
        (_with("max_velocity = 5.0\n", ""), "feed.max_velocity", "is missing"),
        (_with('name = "feed"\n', ""), "feed.name", "is missing"),
        (_with("mm_per_revolution = 8.0", "mm_per_revolution = 0.0"), "feed.mm_per_revolution", "positive"),
        (_with("mm_per_revolution = 8.0", "mm_per_revolution = -8.0"), "feed.mm_per_revolution", "positive"),
        (_with("mm_per_revolution = 8.0", 'mm_per_revolution = "T8"'), "feed.mm_per_revolution", "finite number"),
        # 625 revolutions of an 8 mm screw: more than the 512 of extended position mode
        (_with("max = 250.0", "max = 4990.0"), "feed.max", "no offset covers it"),
        (_with("offset = 120.0", "offset = 3000.0"), "feed.offset", "offsets from"),
        (_with("max = 250.0", "max = -20.0"), "feed.max", "greater than min"),
        (_with("max_velocity = 5.0", "max_velocity = 7.0"), "feed.max_velocity", "no-load speed 46 rpm"),
        (_with("servo_id = 7", "servo_id = 3"), "feed.servo_id", "unique"),
        (_with('name = "feed"', 'name = "left_wrist"'), "feed.name", "unique"),
        (_with("direction = -1", "direction = 0"), "feed.direction", "one of 1, -1"),
        (_with('model = "XM430-W350"', 'model = "AX-12"'), "feed.model", "one of"),
        (_with("direction = -1", "direction = -1\ncolour = 3"), "feed.colour", "not a known key"),
    ],
)
def test_feed_errors_are_one_line_naming_file_and_key(feed, key, fragment):
    with pytest.raises(ConfigError) as info:
        load_config_text(hotblade_text(feed), "cell.toml")
    message = str(info.value)
    assert message.startswith(f"cell.toml: [{key}] ") and fragment in message and "\n" not in message
    assert info.value.file == "cell.toml" and info.value.key == key


def test_a_range_beyond_extended_position_mode_names_revolutions_and_mm():
    with pytest.raises(ConfigError) as info:
        load_config_text(hotblade_text(_with("max = 250.0", "max = 4990.0")), "cell.toml")
    message = str(info.value)
    # offset 120 mm at the centre tick 2048, direction -1: tick 1048575 is 120 - (1048575 - 2048)·8/4096 mm
    assert "reaches slide positions [-1924, 2172] mm, not the whole range [-10, 4990] mm" in message
    assert "wider than the 4096 mm (512 revolutions)" in message


@pytest.mark.parametrize("side", ["min", "max"])
def test_the_slide_range_is_refused_exactly_at_the_end_of_the_tick_range(side):
    # offset 0, direction +1: ticks -1048575 .. 1048575 are the slide positions
    # (-1048575 - 2048)·8/4096 = -2051.998046875 mm .. (1048575 - 2048)·8/4096 = 2043.998046875 mm
    end = {"min": -2051.998046875, "max": 2043.998046875}[side]
    past = {"min": -2051.999, "max": 2043.999}[side]
    base = _with("offset = 120.0", "offset = 0.0").replace("direction = -1", "direction = 1")

    def table(value: float) -> str:
        return re.sub(rf"^{side} = .*$", f"{side} = {value!r}", base, flags=re.M)

    feed = feed_of(table(end))
    assert getattr(feed, "lower" if side == "min" else "upper") == pytest.approx(end, rel=1e-15)
    with pytest.raises(ConfigError, match=r"\[feed\.offset\] .*not the whole range"):
        feed_of(table(past))


@pytest.mark.parametrize("text, kind", [(WIRE_TEXT + FEED_TABLE, "wire"), (BLADE_TEXT + FEED_TABLE, "blade")])
def test_the_feed_table_is_refused_in_wire_and_blade_cells(text, kind):
    with pytest.raises(ConfigError) as info:
        load_config_text(text, "cell.toml")
    assert info.value.key == "feed"
    assert f"not used by a {kind} job" in str(info.value) and "set cell.job = 'hotblade'" in str(info.value)


def test_a_hotblade_cell_needs_its_feed_and_two_arms_and_no_wire():
    with pytest.raises(ConfigError, match=r"\[feed\] is missing"):
        load_config_text(hotblade_text(""), "cell.toml")
    with pytest.raises(ConfigError, match=r"\[wire\] is not used by a hotblade job"):
        load_config_text(hotblade_text() + "\n[wire]\nlength = 240.0\n", "cell.toml")
    one_arm = BLADE_TEXT.replace('job = "blade"', 'job = "hotblade"')
    with pytest.raises(ConfigError, match=r"\[arm\] a hotblade cell needs exactly two arms"):
        load_config_text(one_arm[: one_arm.index("[blade]")] + FEED_TABLE, "cell.toml")


# --------------------------------------------------------------------------- the feed among the joints


def test_the_feed_joint_follows_the_arms_and_keeps_its_own_tick_range():
    cell = replace(WIRE_CELL, feed=feed_of())
    assert [j.name for j in cell.joints] == [j.name for j in WIRE_CELL.joints] + ["feed"]
    assert WIRE_CELL.joints == tuple(j for a in WIRE_CELL.arms for j in a.joints)  # no feed, no extra joint
    cal = Calibration.from_joints(cell.joints)
    assert cal.modes == (POSITION_MODE,) * 6 + (EXTENDED_POSITION_MODE,)
    # the same motor angle, 30 revolutions (240 mm of slide): a goal the feed servo takes ...
    q = np.zeros(7)
    q[6] = feed_of().to_motor(240.0)
    assert cal.to_ticks(q)[6] == closed_form_ticks(240.0, 8.0, 120.0, -1) == 2048 - 120 * 512
    # ... and one an arm servo refuses (with a calibration alone: its joint limit would refuse it first)
    q[0] = q[6]
    with pytest.raises(LimitError, match=r"joint 'left_shoulder' .* \(XM430-W350, position mode: ticks 0..4095"):
        cal.to_ticks(q)


# --------------------------------------------------------------------------- streaming to the emulator

# An 8 mm screw on an XL430-W250 (57 rpm no-load: 7.6 mm/s). The slide starts at its offset,
# the centre tick (where a servo in extended position mode reads after power-on: its turn count
# is not kept), and moves 2 revolutions (16 mm) while the arms move too: with direction -1 the
# goals run from tick 2048 down to 2048 - 2·4096 = -6144, outside the 0..4095 of position mode.
STREAM_FEED = (
    FEED_TABLE.replace('model = "XM430-W350"', 'model = "XL430-W250"')
    .replace("max_velocity = 5.0", "max_velocity = 7.0")
    .replace("offset = 120.0", "offset = 0.0")
)
RATE = 50.0


def seven_joint_trajectory(feed: FeedSpec, duration: float = 4.5) -> tuple[JointTrajectory, np.ndarray]:
    """Rest-to-rest quintics: the arms by a fifth of their velocity limits' reach, the slide
    from 0 to 16 mm (peak 1.875·16/4.5 = 6.7 mm/s). Returns the trajectory and the slide
    positions (mm) of its samples."""
    n = int(round(duration * RATE)) + 1
    t = np.arange(n) / RATE
    s = t / t[-1]
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    dshape = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddshape = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    arms = np.array([j.max_velocity for j in WIRE_CELL.joints]) * duration / 1.875 * 0.2 * np.array([1, -1] * 3)
    x = 16.0 * shape
    q = np.column_stack([shape[:, None] * arms, feed.to_motor(x)])
    qd = np.column_stack([dshape[:, None] * arms, feed.to_motor(16.0 * dshape)])
    qdd = np.column_stack([ddshape[:, None] * arms, feed.to_motor(16.0 * ddshape)])
    names = tuple(j.name for j in WIRE_CELL.joints) + (feed.name,)
    return JointTrajectory(t, q, qd, qdd, names, RATE), x


@pytest.mark.emulator
def test_seven_servos_stream_with_the_feed_in_extended_position_mode():
    feed = feed_of(STREAM_FEED)
    cell = replace(WIRE_CELL, feed=feed)
    traj, x = seven_joint_trajectory(feed)
    ids = [j.servo.id for j in cell.joints]
    with emulator_for(cell) as emu:  # every servo at its centre tick, in position mode (factory default)
        assert emu.register(7, ADDR_OPERATING_MODE, 1) == POSITION_MODE
        # generous reply timeouts: the emulator thread can stall on a loaded 2-core machine
        drv = DynamixelDriver(cell.bus, cell.joints, port=emu.port, rate_hz=RATE, timeout_ms=150.0)
        log = stream(drv, traj, cell.joints, realtime=True, start_tolerance=0.01)
        assert log.ended == "completed" and log.cycles == len(traj)
        emu.drain()
        # each servo in its own mode: the feed switched (torque off first: EEPROM), the arms left as they were
        assert [emu.register(i, ADDR_OPERATING_MODE, 1) for i in ids] == [3] * 6 + [4]
        feed_writes = [(w.address, w.value) for w in emu.writes if w.servo_id == 7]
        assert feed_writes[:2] == [(ADDR_TORQUE_ENABLE, 0), (ADDR_OPERATING_MODE, EXTENDED_POSITION_MODE)]
        assert not [w for w in emu.writes if w.address == ADDR_OPERATING_MODE and w.servo_id != 7]
        # every cycle's goal on the wire is the closed form of the slide position
        rows: dict[int, dict[int, int]] = {}
        for w in emu.writes:
            if w.address == ADDR_GOAL_POSITION and w.instruction == 0x83:  # SYNC_WRITE
                rows.setdefault(w.seq, {})[w.servo_id] = w.value
        goals = np.array([[row[i] for i in ids] for _, row in sorted(rows.items())])
        assert len(goals) == len(traj) + 2  # the hold at enable, one per cycle, the hold at stop
        np.testing.assert_array_equal(goals[1:-1, 6], closed_form_ticks(x, 8.0, 0.0, -1))
        assert goals[1, 6] == 2048 and goals[-2, 6] == 2048 - 2 * 4096
        # the servo went the two revolutions, following within two cycles at the speed limit
        # (the emulator answers from a thread of this process: on a loaded machine a cycle's
        # goal can reach it late, so a few cycles may lag more, none by over a quarter second)
        assert emu.register(7, ADDR_PRESENT_POSITION) == pytest.approx(2048 - 2 * 4096, abs=2)
        tracking = np.abs(feed.to_slide(log.tracking_error[:, 6]))
        ticks = 2 * 8.0 / 4096  # mm
        assert np.mean(tracking > 2 * feed.max_velocity / RATE + ticks) <= 0.02
        assert np.all(tracking <= 0.25 * feed.max_velocity + ticks)


@pytest.mark.emulator
def test_the_feed_servo_in_position_mode_would_refuse_those_goals():
    """The control of the test above: in position mode the same goals are outside 0..4095, and
    the stream is refused before anything is sent."""
    feed = feed_of(STREAM_FEED)
    traj, _ = seven_joint_trajectory(feed)
    one_turn = replace(feed.joint, servo=replace(feed.servo, mode=POSITION_MODE))
    joints = WIRE_CELL.joints + (one_turn,)
    with emulator_for(replace(WIRE_CELL, feed=feed)) as emu:
        drv = DynamixelDriver(WIRE_CELL.bus, joints, port=emu.port, rate_hz=RATE, timeout_ms=150.0)
        with pytest.raises(LimitError, match=r"sample \d+: joint 'feed' .* position mode: ticks 0..4095"):
            stream(drv, traj, joints)
        assert emu.writes == []
