"""The GNB commands of the CLI: `wireplan gnb ... --json` and GNB rows in `wireplan fairness`."""

from __future__ import annotations

import json

import pytest

from planner.cli import main


def test_gnb_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "240", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert round(out["bending_energy"], 6) == 0.041181  # seed Table 1
    assert out["length"] == pytest.approx(240.0)
    assert out["stable"] is True and out["stability_margin"] > 0
    assert out["start_force"][0] == pytest.approx(-out["end_force"][0])
    assert out["end"]["heading_deg"] == pytest.approx(-90.0)


def test_gnb_accuracy_refines_and_reports_the_estimate(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "165", "--json"]
    assert main(argv) == 0
    default = json.loads(capsys.readouterr().out)
    assert default["elements"] == 128 and "error_estimate" not in default
    assert main([*argv, "--accuracy", "1e-9"]) == 0
    refined = json.loads(capsys.readouterr().out)
    assert refined["elements"] > 128 and refined["error_estimate"] <= 1e-9
    assert refined["bending_energy"] == pytest.approx(default["bending_energy"], rel=1e-6)
    assert main([*argv, "--accuracy", "2"]) == 2
    assert "accuracy must be in [1e-12, 1)" in capsys.readouterr().err


def test_gnb_too_short_is_a_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "100"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "150 apart" in err and "100 long" in err


def test_fairness_with_gnb_rows(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [
        "fairness",
        "--start",
        "0,0,90",
        "--end",
        "150,0,-90",
        "--gnb",
        "230",
        "240",
        "410",
        "--cbs",
        "--bezier",
        "50",
    ]
    assert main(argv) == 0
    table = capsys.readouterr().out
    for label, energy in (("GNB 230", "0.0430238"), ("GNB 240", "0.0411809"), ("GNB 410", "0.0379274")):
        row = next(line for line in table.splitlines() if line.startswith(label))
        assert energy in row
    assert main([*argv, "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["curves"]
    assert [r["label"] for r in rows][-3:] == ["GNB 230", "GNB 240", "GNB 410"]
