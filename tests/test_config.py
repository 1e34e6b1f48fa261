"""Loading and validating cell configurations (configs/*.toml)."""

import math
import re
from pathlib import Path

import pytest

from planner.config import builtin_config_dir, load_config, load_config_text
from planner.errors import ConfigError

CONFIGS = builtin_config_dir()
WIRE_TEXT = (CONFIGS / "wire_cell.toml").read_text()
BLADE_TEXT = (CONFIGS / "blade_cell.toml").read_text()


def test_wire_cell_loads_in_radians_and_mm():
    cfg = load_config(CONFIGS / "wire_cell.toml")
    assert cfg.job_kind == "wire"
    assert [a.name for a in cfg.arms] == ["left", "right"]
    assert [j.servo.id for j in cfg.joints] == [1, 2, 3, 4, 5, 6]
    assert all(j.servo.model.name == "XM430-W350" for j in cfg.joints)
    left = cfg.arms[0]
    assert left.joints[0].lower == pytest.approx(math.radians(-170.0))
    assert left.joints[0].max_velocity == pytest.approx(math.radians(90.0))
    assert cfg.job.start[0].heading == pytest.approx(math.pi / 2)
    assert cfg.job.start[1].heading == pytest.approx(-math.pi / 2)
    # EI = E * pi r^4 / 4 for E = 200 GPa, r = 0.4 mm, in N mm^2.
    assert cfg.wire.bending_stiffness == pytest.approx(200000.0 * math.pi * 0.4**4 / 4)


def test_blade_cell_loads():
    cfg = load_config(CONFIGS / "blade_cell.toml")
    assert cfg.job_kind == "blade"
    assert [j.servo.id for j in cfg.joints] == [1, 2, 3]
    assert len(cfg.job.points) >= 2 and cfg.job.feed_speed > 0


def _mutate(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.mark.parametrize(
    "old, new, key, fragment",
    [
        ("length = 240.0", "length = -240.0", "wire.length", "positive"),
        ("length = 240.0", 'length = "long"', "wire.length", "finite number"),
        ('model = "XM430-W350"', 'model = "AX-12"', "arm[0].joint[0].model", "one of"),
        ("servo_id = 4", "servo_id = 1", "arm", "unique"),
        ("direction = -1", "direction = 0", "arm[0].joint[2].direction", "one of 1, -1"),
        ("baudrate = 1000000", "baudrate = 12345", "bus.baudrate", "one of"),
        ("max = 170.0", "max = -171.0", "arm[0].joint[0].max", "greater than min"),
        ("max_velocity = 90.0", "max_velocity = 1000.0", "arm[0].joint[0].max_velocity", "no-load speed"),
        ("links = [200.0, 160.0, 60.0]", "links = [200.0, 160.0]", "arm[0].joint", "one joint per link"),
        ("steps = 120", "steps = 0", "job.steps", "at least 1"),
        ('job = "wire"', 'job = "paint"', "cell.job", "one of"),
        ("start = [[0.0, 0.0, 90.0], [150.0, 0.0, -90.0]]", "start = [[0.0, 0.0, 90.0]]", "job.start", "two poses"),
        ("[wire]", "[wire]\ncolour = 3", "wire.colour", "not a known key"),
    ],
)
def test_bad_values_name_file_key_and_value(old, new, key, fragment):
    with pytest.raises(ConfigError) as info:
        load_config_text(_mutate(WIRE_TEXT, old, new), "cell.toml")
    message = str(info.value)
    assert message.startswith("cell.toml: ")
    assert f"[{key}]" in message
    assert fragment in message


def test_missing_table_and_bad_toml():
    with pytest.raises(ConfigError, match=r"\[wire\] is missing"):
        load_config_text(re.sub(r"\[wire\].*?(?=\[job\])", "", WIRE_TEXT, flags=re.S), "c.toml")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config_text("[cell\nname=", "c.toml")
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(Path("/nonexistent/cell.toml"))


def test_blade_points_validated():
    with pytest.raises(ConfigError, match=r"\[job.points\].*coincide"):
        load_config_text(_mutate(BLADE_TEXT, "[-45.0, 35.0]", "[-90.0, 0.0]"), "b.toml")
    with pytest.raises(ConfigError, match=r"\[job.points.1\].*2 numbers"):
        load_config_text(_mutate(BLADE_TEXT, "[-45.0, 35.0]", "[-45.0]"), "b.toml")
    with pytest.raises(ConfigError, match=r"\[job.feed_speed\].*positive"):
        load_config_text(_mutate(BLADE_TEXT, "feed_speed = 25.0", "feed_speed = 0.0"), "b.toml")


def test_tool_offset_is_optional_and_reaches_the_kinematics():
    from planner.motion.kinematics import PlanarArm

    plain = load_config(CONFIGS / "blade_cell.toml").arms[0]
    assert (plain.tool.x, plain.tool.y, plain.tool.heading) == (0.0, 0.0, 0.0)
    line = next(ln for ln in BLADE_TEXT.splitlines() if ln.strip().startswith("links"))
    cfg = load_config_text(BLADE_TEXT.replace(line, line + "\ntool = [10.0, 5.0, 90.0]", 1))
    arm = cfg.arms[0]
    assert (arm.tool.x, arm.tool.y) == (10.0, 5.0) and arm.tool.heading == pytest.approx(math.pi / 2)
    q = [0.0] * arm.dof
    x, y, h = PlanarArm.from_spec(arm).fk(q)
    base = arm.base
    reach = sum(arm.links)
    # all joints at zero: the links lie along the base heading, the tool offset in that frame
    ex, ey = math.cos(base.heading), math.sin(base.heading)
    assert x == pytest.approx(base.x + (reach + 10.0) * ex - 5.0 * ey)
    assert y == pytest.approx(base.y + (reach + 10.0) * ey + 5.0 * ex)
    assert h == pytest.approx(base.heading + math.pi / 2)
    with pytest.raises(ConfigError, match="tool"):
        load_config_text(BLADE_TEXT.replace(line, line + "\ntool = [10.0, 5.0]", 1))


def test_wire_job_servo_compensation_switch():
    assert load_config(CONFIGS / "wire_cell.toml").job.compensate_servo_load is True  # the default
    off = load_config_text(_mutate(WIRE_TEXT, "steps = 120", "steps = 120\ncompensate_servo_load = false"))
    assert off.job.compensate_servo_load is False
    with pytest.raises(ConfigError, match=r"\[job.compensate_servo_load\].*true or false"):
        load_config_text(_mutate(WIRE_TEXT, "steps = 120", "steps = 120\ncompensate_servo_load = 1"))
