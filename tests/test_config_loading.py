"""The config loader refuses, with one message naming file and key, what it used to misreport
or let through: files that are not UTF-8 text, folders, joint ranges (degrees, not radians
printed as degrees), tables the job does not use, numbers too large for a double."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from planner.config import builtin_config_dir, load_config, load_config_text
from planner.errors import ConfigError

CONFIGS = builtin_config_dir()
WIRE_TEXT = (CONFIGS / "wire_cell.toml").read_text(encoding="utf-8")
BLADE_TEXT = (CONFIGS / "blade_cell.toml").read_text(encoding="utf-8")


def _replace(text: str, old: str, new: str, count: int = 1) -> str:
    assert old in text, old
    return text.replace(old, new, count)


@pytest.mark.parametrize(
    "content",
    [
        BLADE_TEXT.replace('"blade_cell"', '"Schneidzelle für Schaum"').encode("latin-1"),  # ü as byte 0xfc
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe",
    ],
)
def test_a_file_that_is_not_utf8_is_named_and_said_so(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "cell.toml"
    path.write_bytes(content)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "UTF-8" in message and "codec" not in message
    assert info.value.file == str(path)


def test_a_folder_given_as_config_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="it is a folder") as info:
        load_config(tmp_path)
    assert info.value.file == str(tmp_path)


def test_joint_range_is_reported_in_degrees() -> None:
    text = _replace(BLADE_TEXT, "min = -170.0\n  max = 170.0", "min = -200.0\n  max = 200.0")
    with pytest.raises(ConfigError) as info:
        load_config_text(text, "cell.toml")
    message = str(info.value)
    assert "[arm[0].joint[0].max]" in message and "joint range 400 deg" in message and "360 deg" in message


@pytest.mark.parametrize(
    "text, table, kind",
    [
        (WIRE_TEXT + "\n[blade]\nlenght = 60.0\n", "blade", "wire"),
        (_replace(BLADE_TEXT, "[job]", "[wire]\nlength = 240.0\n\n[job]"), "wire", "blade"),
    ],
)
def test_a_table_the_job_does_not_use_is_refused(text: str, table: str, kind: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config_text(text, "cell.toml")
    assert info.value.key == table
    assert f"not used by a {kind} job" in str(info.value)


@pytest.mark.parametrize(
    "old, new, fragment",
    [
        ("length = 60.0", "length = 1" + "0" * 400, "finite number"),
        ("base = [0.0, -250.0, 90.0]", "base = [0.0, -250.0, 9" + "9" * 400 + "]", "3 numbers"),
        ("length = 60.0", "length = 1" + "0" * 5000, "not valid TOML"),
    ],
)
def test_numbers_beyond_a_double_are_config_errors(old: str, new: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config_text(_replace(BLADE_TEXT, old, new), "cell.toml")
    message = str(info.value)
    assert fragment in message and message.startswith("cell.toml: ")
    assert len(message) < 400  # the value is shown cut short, not as 400 digits


def test_long_values_are_cut_short_in_messages() -> None:
    text = _replace(BLADE_TEXT, 'port = "/dev/ttyUSB0"', "port = [" + ", ".join(["1"] * 500) + "]")
    with pytest.raises(ConfigError, match="non-empty string") as info:
        load_config_text(text, "cell.toml")
    assert len(str(info.value)) < 200 and "…" in str(info.value)


def test_a_name_with_a_nul_character_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="cannot read the file"):
        load_config("cell\0.toml")


def test_the_description_must_be_text() -> None:
    with pytest.raises(ConfigError, match=r"\[cell.description\] must be a string"):
        load_config_text(re.sub(r"(?m)^description = .*$", "description = nan", BLADE_TEXT), "cell.toml")
