"""Fuzz: the wireplan command and the config loader with random bad values.

Every command gets one option replaced by a random bad value (nan, inf, 1e308, -0, huge
integers, empty strings, garbage, paths to files, folders, /proc, ...); the built-in configs
get one random mutation (a value of the wrong type or out of range, nan, an unknown or a
missing key, an extra table, bytes that are not UTF-8). Asserted, for every example:

* no traceback: only a :class:`~planner.errors.WireplanError` or the parser's own rejection
  ends a command (an uncaught exception fails the example);
* a value that can never be valid (not a finite number, an output path that cannot be
  written, a config that does not load) gives exit status 2; an extreme but finite number
  gives 0 or 2;
* on status 2: the last line on stderr is the one error line ``wireplan CMD: error: ...``,
  anything before it is the command's usage (or progress lines); no file or folder is left
  behind in the working folder;
* the config loader raises :class:`~planner.errors.ConfigError` (naming the file) or returns
  a config, nothing else.

Bounded (``max_examples``) and deterministic (``derandomize=True``). Runs in-process (stdout
and stderr redirected) and, for a few fixed cases, as ``python -m planner.cli`` to check the
real exit status.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from unittest import mock

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.cli import main
from planner.config import builtin_config_dir, load_config
from planner.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
WIRE = (builtin_config_dir() / "wire_cell.toml").read_text(encoding="utf-8")
BLADE = (builtin_config_dir() / "blade_cell.toml").read_text(encoding="utf-8")
PROBLEM = (ROOT / "examples" / "synthesis_circle.toml").read_text(encoding="utf-8")


def _fuzz(examples: int) -> settings:
    return settings(max_examples=examples, derandomize=True, deadline=None)


# --------------------------------------------------------------------------- the working folder
def _sandbox(folder: Path) -> None:
    """The files the bad paths point at: a file, an empty folder, a folder of someone's files,
    a binary file, a Latin-1 config."""
    (folder / "AFILE").write_text("x")
    (folder / "ADIR").mkdir()
    (folder / "ADIR.png").mkdir()
    (folder / "MINE").mkdir()
    (folder / "MINE" / "notes.txt").write_text("mine")
    (folder / "BINARY").write_bytes(bytes(range(256)))
    (folder / "LATIN1").write_bytes(BLADE.replace('"blade_cell"', '"Zelle für Schaum"').encode("latin-1"))


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@contextlib.contextmanager
def _workdir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        folder = Path(tmp).resolve()
        _sandbox(folder)
        yield folder


def _run(argv: list[str]) -> tuple[int, str, str]:
    """``main(argv)`` with stdout and stderr captured; the emulator is never started."""
    out, err = io.StringIO(), io.StringIO()

    def no_emulator(*args, **kwargs):
        raise AssertionError("the emulator was started by a bad value")

    with (
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        mock.patch("drivers.emulator.run_emulator", no_emulator),
    ):
        try:
            code = main(argv)
        except SystemExit as exc:  # the parser's rejections (and --help)
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def _check(argv: list[str], folder: Path, *, must_fail: bool) -> None:
    before = _listing(folder)
    code, out, err = _run(argv)
    assert "Traceback" not in out + err
    assert code == 2 if must_fail else code in (0, 2), (code, err)
    if code == 2:
        _assert_one_error_line(err, argv[0])
        assert _listing(folder) == before


def _assert_one_error_line(err: str, command: str) -> None:
    lines = err.splitlines()
    assert lines, "status 2 without a message"
    assert lines[-1].startswith(f"wireplan {command}: error: "), lines[-1]
    assert all(line.startswith(("usage:", " ", "wireplan: ")) for line in lines[:-1]), lines  # usage, progress


# --------------------------------------------------------------------------- bad values
def _is_finite_float(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


NOT_NUMBERS = ["nan", "NaN", "inf", "-inf", "+Infinity", "1e400", "-1e400", "", " ", "0x10", "1e", "--1", "1..2"]
#: finite but extreme: a command may accept them (status 0) or refuse them (status 2), never crash
EXTREME = ["1e308", "-1e308", "1e-300", "5e-324", "-0", "0", "1" + "0" * 30, "-1" + "0" * 30]
ORDINARY = ["0", "1", "-20", "150", "45.5"]

garbage = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\0"), max_size=12)
not_a_number = st.one_of(st.sampled_from(NOT_NUMBERS), garbage.filter(lambda t: not _is_finite_float(t)))


@st.composite
def number_value(draw, extreme: bool = True) -> tuple[str, bool]:
    """(text, must_fail) for a numeric option."""
    if extreme and draw(st.booleans()):
        return draw(st.sampled_from(EXTREME)), False
    return draw(not_a_number), True


@st.composite
def tuple_value(draw, counts: tuple[int, ...], extreme: bool = True) -> tuple[str, bool]:
    """(text, must_fail) for ``X,Y[,DEG]``: a wrong count, a token that is no number, or extremes."""
    n = draw(st.sampled_from(counts + (1, 4) if draw(st.booleans()) else counts))
    kinds = draw(
        st.lists(
            st.sampled_from(("bad", "extreme", "ordinary") if extreme else ("bad", "ordinary")), min_size=n, max_size=n
        )
    )
    if "bad" not in kinds and n in counts and "extreme" not in kinds:
        kinds[draw(st.integers(0, n - 1))] = "bad"
    tokens = [
        draw(st.sampled_from(NOT_NUMBERS[:7]))
        if k == "bad"
        else draw(st.sampled_from(EXTREME if k == "extreme" else ORDINARY))
        for k in kinds
    ]
    return ",".join(tokens), n not in counts or "bad" in kinds


BAD_PATHS = {
    "figure": ["", ".", "..", "/", "/proc/x.png", "nope/x.png", "ADIR.png", "x.foo", "AFILE/x.png", "MINE/.."],
    "file": ["", ".", "..", "/", "/proc/x", "nope/x.csv", "ADIR", "AFILE/x.csv"],
    "folder": ["", ".", "..", "/", "/proc/x", "AFILE", "MINE", "AFILE/sub", "/proc/self"],
    "config": ["", "nope.toml", "ADIR", "AFILE", "BINARY", "LATIN1", "/dev/null", "/proc", "ADIR/"],
    "problem": ["", "nope.toml", "ADIR", "AFILE", "BINARY", "LATIN1", "/dev/null", "/proc"],
}
PREFIXES = {
    "figure": ("/proc/", "AFILE/", "nope/"),
    "file": ("/proc/", "AFILE/", "nope/"),
    "folder": ("/proc/", "AFILE/"),
    "config": ("nope/", "AFILE/"),
    "problem": ("nope/", "AFILE/"),
}
name = st.text(st.characters(whitelist_categories=("L", "N"), whitelist_characters="._-"), min_size=1, max_size=8)


@st.composite
def path_value(draw, kind: str) -> tuple[str, bool]:
    if draw(st.booleans()):
        return draw(st.sampled_from(BAD_PATHS[kind])), True
    return draw(st.sampled_from(PREFIXES[kind])) + draw(name), True


IDS = ["", "a", "1,1", "-1", "253", "1e3", "nan", "1,,2", "1.5"]
BAUD = ["", "nan", "5", "1e6", "9601", "-1000000", "1000000.0"]

# command -> (argv with valid values, {option: kind}); one option gets a bad value
COMMANDS = {
    "fairness": (
        ["fairness", "--start", "0,0,90", "--end", "150,0,-90", "--bezier", "110"],
        {"--start": "pose", "--end": "pose", "--bezier": "number", "--gnb": "number", "--plot": "figure"},
    ),
    "cbs": (["cbs", "--point", "0,0", "--point", "100,20"], {"--point": "point", "--plot": "figure", "--csv": "file"}),
    "gnb": (
        ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "240"],
        {
            "--start": "pose",
            "--end": "pose",
            "--length": "number",
            "--ei": "number",
            "--radius": "number",
            "--yield-strain": "number",
            "--accuracy": "slow-number",
            "--sweep": "sweep",
            "--plot": "figure",
            "--csv": "file",
        },
    ),
    "rod3d": (
        ["rod3d", "--start", "0,0,0,1,0,0,0", "--end", "80,20,30,0.8,0.2,0.4,0.4", "--length", "150", "--gj", "0.8"],
        {
            "--start": "pose3",
            "--end": "pose3",
            "--length": "number",
            "--ei-z": "number",
            "--ei-y": "number",
            "--gj": "number",
            "--gravity": "vector",
            "--natural-curvature": "vector",
            "--radius": "number",
            "--yield-strain": "number",
            "--accuracy": "slow-number",
            "--plot": "figure",
        },
    ),
    # a fit runs for seconds: only values that can never be valid
    "fit": (
        ["fit", "--point", "0,0,60", "--point", "60,40", "--point", "150,0,-70"],
        {"--point": "slow-point", "--length": "slow-number", "--out": "folder"},
    ),
    "plan": (["plan", "blade_cell"], {"config": "config", "--out": "folder"}),
    "synthesize": (
        ["synthesize", str(ROOT / "examples" / "synthesis_circle.toml")],
        {"problem": "problem", "--out": "folder"},
    ),
    "emulate": (["emulate"], {"--ids": "ids", "--baudrate": "baud", "--config": "config"}),
}


@st.composite
def bad_command(draw) -> tuple[list[str], bool]:
    """(argv, must_fail): a command with one option replaced by a bad value."""
    command = draw(st.sampled_from(sorted(COMMANDS)))
    base, options = COMMANDS[command]
    option = draw(st.sampled_from(sorted(options)))
    kind = options[option]
    argv = list(base)
    if kind in ("number", "slow-number"):
        value, must_fail = draw(number_value(extreme=kind == "number"))
    elif kind in ("pose", "point", "slow-point", "pose3", "vector"):
        counts = {"pose": (3,), "pose3": (7, 3), "vector": (3,)}.get(kind, (2, 3))
        value, must_fail = draw(tuple_value(counts, extreme=kind != "slow-point"))
    elif kind == "ids":
        value, must_fail = draw(st.sampled_from(IDS)), True
    elif kind == "baud":
        value, must_fail = draw(st.sampled_from(BAUD)), True
    elif kind == "sweep":
        value, must_fail = draw(number_value())
        sweep = ["230", "240", "5"]
        sweep[draw(st.integers(0, 2))] = value
        i = argv.index("--length")
        return argv[:i] + ["--sweep", *sweep], must_fail
    else:
        value, must_fail = draw(path_value(kind))
    if option in ("config", "problem"):  # the positional argument
        if command == "plan" or command == "synthesize":
            return [command, value, *argv[2:]], must_fail
    if option == "--point":
        positions = [i for i, a in enumerate(argv) if a == "--point"]
        i = draw(st.sampled_from(positions))
        return argv[:i] + [f"--point={value}"] + argv[i + 2 :], must_fail
    if option in argv:
        i = argv.index(option)
        argv = argv[:i] + argv[i + 2 :]
    joined = draw(st.booleans())
    return argv + ([f"{option}={value}"] if joined else [option, value]), must_fail


@_fuzz(40)
@given(bad_command())
def test_a_bad_option_value_is_one_line_and_status_2(case):
    argv, must_fail = case
    with _workdir() as folder:
        _check(argv, folder, must_fail=must_fail)


# --------------------------------------------------------------------------- config mutations
ASSIGNMENT = re.compile(r"^(\s*)([A-Za-z_]+)\s*=\s*(.*?)\s*(#.*)?$")
#: TOML values no key of a cell config accepts
NEVER_VALID = ["nan", "inf", "-inf", "{}", "{ a = 1 }", "[]", "1979-05-27", "1" + "0" * 5000]
#: values some keys accept and others refuse
SOMETIMES = [
    '"text"',
    '""',
    "true",
    "[1, 2]",
    "[[1, 2], [3]]",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "1" + "0" * 30,
    "2.5",
    "100000",
    '"∞"',
]


def _assignments(text: str) -> list[int]:
    return [i for i, line in enumerate(text.splitlines()) if ASSIGNMENT.match(line)]


@st.composite
def mutated_config(draw) -> tuple[bytes, bool]:
    """(file content, must_fail): a built-in config with one mutation."""
    kind, text = draw(st.sampled_from((("wire", WIRE), ("blade", BLADE))))
    lines = text.splitlines()
    what = draw(st.sampled_from(("value", "value", "rename", "delete", "table", "latin-1", "bytes")))
    i = draw(st.sampled_from(_assignments(text)))
    indent, key = ASSIGNMENT.match(lines[i]).group(1, 2)
    must_fail = True
    if what == "value":
        if draw(st.booleans()):
            value = draw(st.sampled_from(NEVER_VALID))
        else:
            value, must_fail = (
                draw(st.one_of(st.sampled_from(SOMETIMES), st.integers().map(str), st.floats().map(_toml_float))),
                False,
            )
        lines[i] = f"{indent}{key} = {value}"
    elif what == "rename":  # an unknown key (a typo)
        lines[i] = f"{indent}x_{draw(name.filter(str.isidentifier))}{lines[i][len(indent) + len(key) :]}"
    elif what == "delete":  # a missing key: refused, or its default is used
        del lines[i]
        must_fail = False
    elif what == "table":
        unused = "blade" if kind == "wire" else "wire"
        extra = draw(
            st.sampled_from(
                (f"[{unused}]\nlength = 60.0", "[extra]\na = 1", "[cell.more]\na = 1", '[[arm]]\nname = "third"')
            )
        )
        lines.append(extra)
    if what == "latin-1":
        lines[i] = f'{indent}{key} = "{draw(st.sampled_from(("für", "Größe", "café")))}"'
        return "\n".join(lines).encode("latin-1"), True
    content = "\n".join(lines).encode("utf-8")
    if what == "bytes":
        at = draw(st.integers(0, len(content)))
        content = content[:at] + draw(st.binary(min_size=1, max_size=6)) + content[at:]
        must_fail = False
    return content, must_fail


def _toml_float(x: float) -> str:
    return {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(x), repr(x))


@_fuzz(30)
@given(mutated_config())
def test_a_mutated_config_is_refused_in_one_line_or_loads(case):
    content, must_fail = case
    with _workdir() as folder:
        path = folder / "cell.toml"
        path.write_bytes(content)
        try:
            load_config(path)
        except ConfigError as exc:
            message = str(exc)
            assert message.startswith(f"{path}: ") and "\n" not in message
        else:
            assert not must_fail, "a config that can never be valid was accepted"
            return
        for argv in (["plan", str(path), "--out", "out"], ["emulate", "--config", str(path)]):
            _check(argv, folder, must_fail=True)


# --------------------------------------------------------------------------- the real exit status
@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "blade_cell", "--out", "/proc/x"],  # tracebacks (status 1) once
        ["synthesize", "ADIR"],
    ],
)
def test_the_process_exits_with_status_2_and_one_line(argv):
    with _workdir() as folder:
        before = _listing(folder)
        out = subprocess.run(
            [sys.executable, "-m", "planner.cli", *argv],
            capture_output=True,
            text=True,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            timeout=120,
        )
        assert out.returncode == 2 and "Traceback" not in out.stderr
        _assert_one_error_line(out.stderr, argv[0])
        assert _listing(folder) == before
