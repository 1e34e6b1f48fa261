"""The wireplan command's error convention and outputs: status 2 with the one-line error last
(usage lines first only for what the parser rejects), no traceback, output paths checked
before any work, the real file names reported, report folders written whole or not at all."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from planner.cli import main
from planner.errors import OutputError
from planner.outputs import MARKER

FIT = ["fit", "--point", "0,0,60", "--point", "60,40", "--point", "150,0,-70"]
ROOT = Path(__file__).resolve().parents[1]


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _one_line_error(err: str, command: str) -> str:
    lines = err.splitlines()
    assert lines and "Traceback" not in err
    assert lines[-1].startswith(f"wireplan {command}: error: ")
    assert all(line.startswith(("usage:", " ")) for line in lines[:-1])  # anything before: usage lines
    return lines[-1]


def _never(*args, **kwargs):
    raise AssertionError("the work started before the output path was checked")


@pytest.mark.parametrize(
    "argv, patch, fragment",
    [
        (["plan", "blade_cell", "--out", "/proc/x"], ("planner.jobs", "plan"), "/proc/x"),
        ([*FIT, "--out", "AFILE"], ("planner.jobs.wire", "fit_target"), "a file of that name exists"),
        (["cbs", "--point", "0,0", "--point", "100,0", "--plot", "ADIR"], ("planner.cbs", "solve"), "it is a folder"),
        (["cbs", "--point", "0,0", "--point", "100,0", "--plot", "x.foo"], ("planner.cbs", "solve"), "figure format"),
        (["cbs", "--point", "0,0", "--point", "100,0", "--csv", "ADIR"], ("planner.cbs", "solve"), "it is a folder"),
        (
            ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "240", "--plot", "nope/fig.png"],
            ("planner.gnb", "solve"),
            "does not exist",
        ),
        (
            ["fairness", "--start", "0,0,90", "--end", "150,0,-90", "--cbs", "--plot", "/proc/x.png"],
            ("planner.cbs", "solve"),
            "/proc/x.png",
        ),
        (
            ["synthesize", str(ROOT / "examples" / "synthesis_circle.toml"), "--out", "AFILE"],
            ("planner.curves.synthesis", "solve_problem"),
            "a file of that name exists",
        ),
        (["plan", "blade_cell", "--out", "mine"], ("planner.jobs", "plan"), "files wireplan did not write"),
    ],
)
def test_output_paths_are_checked_before_the_work(argv, patch, fragment, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "AFILE").write_text("x")
    (tmp_path / "ADIR.png").mkdir()
    (tmp_path / "ADIR").mkdir()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    before = _listing(tmp_path)
    module, name = patch
    monkeypatch.setattr(module + "." + name, _never)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in _one_line_error(err, argv[0])
    assert _listing(tmp_path) == before


def test_an_empty_config_name_for_the_emulator_is_refused(monkeypatch, capsys):
    from drivers import emulator

    monkeypatch.setattr(emulator, "run_emulator", _never)
    assert main(["emulate", "--config", ""]) == 2
    assert "cannot read the file" in _one_line_error(capsys.readouterr().err, "emulate")


@pytest.mark.parametrize("extra", [["--ids", "1,2"], ["--baudrate", "57600"], ["--ids", "4", "--baudrate", "57600"]])
def test_emulator_options_that_the_config_sets_are_refused_beside_it(extra, monkeypatch, capsys):
    from drivers import emulator

    monkeypatch.setattr(emulator, "run_emulator", _never)
    assert main(["emulate", "--config", "wire_cell", *extra]) == 2
    assert "cannot be given with --config" in _one_line_error(capsys.readouterr().err, "emulate")


def test_a_folder_as_the_synthesis_problem_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ADIR").mkdir()
    assert main(["synthesize", "ADIR"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "ADIR" in err and "it is a folder" in _one_line_error(err, "synthesize")
    assert _listing(tmp_path) == ["ADIR"]


@pytest.mark.parametrize("given, written", [("myplot", "myplot.png"), ("adir", "adir.png")])
def test_the_real_figure_name_is_reported(given, written, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir").mkdir()
    assert main(["cbs", "--point", "0,0", "--point", "100,0", "--plot", given]) == 0
    assert f"wrote: {written}\n" in capsys.readouterr().out
    assert (tmp_path / written).stat().st_size > 0
    assert main(["cbs", "--point", "0,0", "--point", "100,0", "--plot", given, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["files"] == [written]


def test_parser_rejections_end_with_the_error_line_naming_the_command():
    for argv, needle in [
        (["gnb", "--start", "0,0,0", "--end", "1,1,1", "--length", "3", "--bogus"], "unrecognized arguments: --bogus"),
        (["emulate", "--baudrate", "5"], "invalid choice: 5"),
        (["plan"], "the following arguments are required: config"),
    ]:
        out = subprocess.run(
            [sys.executable, "-m", "planner.cli", *argv],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )
        assert out.returncode == 2 and out.stdout == ""
        assert needle in _one_line_error(out.stderr, argv[0])
        assert out.stderr.startswith(f"usage: wireplan {argv[0]} ")


def test_an_error_message_is_printed_on_one_line(monkeypatch, capsys):
    from planner import cbs
    from planner.errors import InfeasibleError

    def fail(*args, **kwargs):
        raise InfeasibleError("first line\nsecond line")

    monkeypatch.setattr(cbs, "solve", fail)
    assert main(["cbs", "--point", "0,0", "--point", "100,0"]) == 2
    assert capsys.readouterr().err == "wireplan cbs: error: first line second line\n"


def test_a_bug_is_not_disguised_as_a_user_error(monkeypatch):
    """Only WireplanError is a user error; anything else is a bug and keeps its traceback."""
    from planner import cbs

    def bug(*args, **kwargs):
        raise ValueError("an internal mistake")

    monkeypatch.setattr(cbs, "solve", bug)
    with pytest.raises(ValueError, match="an internal mistake"):
        main(["cbs", "--point", "0,0", "--point", "100,0"])


def test_a_failed_synthesis_leaves_no_folder(tmp_path, capsys):
    problem = tmp_path / "flat.toml"  # curvature 0 is out of reach of four points on an ellipse
    problem.write_text(
        '[synthesis]\nangles_deg = [0, 90]\nsymmetry = "xy"\ntarget_curvature = 0.0\ninitial_radii = 1.0\n'
    )
    assert main(["synthesize", str(problem), "--out", str(tmp_path / "o")]) == 2
    assert "residual" in _one_line_error(capsys.readouterr().err, "synthesize")
    assert _listing(tmp_path) == ["flat.toml"]


def test_a_plan_that_fails_while_writing_leaves_the_old_report_whole(tmp_path, monkeypatch, capsys):
    out = tmp_path / "report"
    assert main(["plan", "blade_cell", "--out", str(out), "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    # summary.json lists the files where they are now, not where they were staged
    listed = json.loads((out / "summary.json").read_text())["files"]
    assert listed == files and all(Path(f).parent == out and Path(f).exists() for f in listed)
    assert {Path(f).name for f in listed} | {MARKER} == set(old)

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("planner.jobs.blade._plots.plot_joints", disk_full)
    assert main(["plan", "blade_cell", "--out", str(out), "--json"]) == 2
    assert "No space left on device" in _one_line_error(capsys.readouterr().err, "plan")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old
    assert _listing(tmp_path) == sorted(["report", *(f"report/{n}" for n in old)])


def test_fit_writes_its_folder_whole(tmp_path, monkeypatch, capsys):
    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("planner.jobs.wire._target.plot_target_fit", disk_full)
    assert main([*FIT, "--out", str(tmp_path / "fit")]) == 2
    assert "No space left on device" in _one_line_error(capsys.readouterr().err, "fit")
    assert _listing(tmp_path) == []


def test_writers_raise_output_errors_not_oserror(tmp_path):
    import numpy as np
    from matplotlib.figure import Figure

    from planner.jobs._output import write_csv
    from planner.plots import save_figure

    with pytest.raises(OutputError, match="cannot write"):
        write_csv(tmp_path / "missing" / "t.csv", ["a"], np.zeros((2, 1)))
    with pytest.raises(OutputError, match="cannot write"):
        save_figure(Figure(), tmp_path / "missing" / "f.png")
    with pytest.raises(OutputError, match="not a figure format"):
        save_figure(Figure(), tmp_path / "f.foo")
    assert save_figure(Figure(), tmp_path / "f") == tmp_path / "f.png"


def test_a_plan_joining_a_larger_staged_folder_lists_its_final_paths(tmp_path):
    """As ``wireplan run`` writes it: the plan's files among the run's, summary.json naming them
    where they will be, not in the scratch folder."""
    from planner import jobs
    from planner.config import builtin_config_dir, load_config
    from planner.outputs import staged_dir

    config = load_config(builtin_config_dir() / "blade_cell.toml")
    plan = jobs.plan(config)
    out = tmp_path / "run"
    with staged_dir(out) as stage:
        files = jobs.write_plan(config, plan, stage)
        (stage.path / "log.csv").write_text("t\n")
        scratch = stage.path
    listed = json.loads((out / "summary.json").read_text())["files"]
    assert listed == [str(f) for f in files] and all(Path(f).parent == out and Path(f).exists() for f in files)
    assert str(scratch) not in (out / "summary.json").read_text()
    assert (out / "log.csv").exists() and not scratch.exists()
