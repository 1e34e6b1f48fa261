"""`wireplan cbs` through planner.cli.main: JSON summary, plot file, closed contours, errors.

References are closed forms (Task 1: the semicircle of radius 75, L = 75 pi, E = pi/75),
not planner.cbs output. CLI angles are degrees CCW from +x.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from planner.cli import main


def run_json(argv, capsys):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_task1_json(capsys):
    out = run_json(["cbs", "--point", "0,0,90", "--point", "150,0,-90"], capsys)
    assert out["label"] == "CBS"
    assert out["length"] == pytest.approx(75 * math.pi, rel=1e-9)
    assert out["bending_energy"] == pytest.approx(math.pi / 75, rel=1e-9)
    assert out["start"] == {"x": 0.0, "y": 0.0, "heading_deg": pytest.approx(90.0)}
    assert out["end"]["heading_deg"] == pytest.approx(-90.0)
    rep = out["report"]
    assert rep["start_condition"] == "clamped" and rep["end_condition"] == "clamped"
    assert rep["imaginary_points"] > 0 and rep["iterations"] >= 0 and rep["max_w"] < 0.15
    assert out["files"] == []


def test_plot_file_is_written(tmp_path, capsys):
    png = tmp_path / "x.png"
    assert main(["cbs", "--point", "0,0,90", "--point", "150,0,-90", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    assert str(png) in capsys.readouterr().out


def test_closed_circle_points(capsys):
    t = np.linspace(0, 2 * np.pi, 7)[:-1]
    argv = ["cbs", "--closed"]
    for a in t:
        argv.append(f"--point={40 * math.cos(a):.15g},{40 * math.sin(a):.15g}")  # '=': x may be negative
    out = run_json(argv, capsys)
    assert out["length"] == pytest.approx(2 * math.pi * 40, rel=1e-9)
    assert out["bending_energy"] == pytest.approx(2 * math.pi / 40, rel=1e-9)
    assert out["report"]["start_condition"] == "periodic"


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["cbs", "--point", "0,0,90"], "at least two"),
        (["cbs", "--point", "0,0", "--point", "0,0"], "coincide"),
        (["cbs", "--point", "0,0,90", "--point", "50,50", "--point", "100,0", "--closed"], "closed"),
    ],
)
def test_user_errors_are_one_line(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
