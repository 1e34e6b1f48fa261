"""The wireplan command: argument parsing in degrees and one-line errors without tracebacks."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from planner.cli import main, point_arg, pose_arg


def test_pose_and_point_arguments_are_degrees():
    p = pose_arg("1,2,90")
    assert (p.x, p.y) == (1.0, 2.0) and p.heading == pytest.approx(math.pi / 2)
    assert point_arg("3,4") == (3.0, 4.0, None)
    assert point_arg("3,4,-90")[2] == pytest.approx(-math.pi / 2)


@pytest.mark.parametrize("text", ["1,2", "a,b,c", "1,2,nan", "1,2,3,4"])
def test_bad_pose_is_a_usage_error(text, capsys):
    with pytest.raises(SystemExit) as info:
        main(["gnb", "--start", text, "--end", "150,0,-90", "--length", "240"])
    assert info.value.code == 2
    assert "X,Y,DEG" in capsys.readouterr().err


def test_config_error_is_one_line(tmp_path, capsys):
    bad = tmp_path / "cell.toml"
    bad.write_text("[cell]\nname = 'x'\njob = 'paint'\n")
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cell.job" in err and "Traceback" not in err


def test_missing_config_file_names_it(capsys):
    assert main(["run", "/nonexistent/cell.toml"]) == 2
    assert "/nonexistent/cell.toml" in capsys.readouterr().err


def test_console_script_help_mentions_degrees():
    out = subprocess.run([sys.executable, "-m", "planner.cli", "--help"], capture_output=True, text=True, check=True)
    assert "degrees" in out.stdout


def test_emulate_takes_ids_models_and_baud_rate_from_a_config(monkeypatch):
    from drivers import emulator

    seen = {}
    monkeypatch.setattr(emulator, "run_emulator", lambda ids, **kw: seen.update(ids=list(ids), **kw))
    assert main(["emulate", "--config", "wire_cell"]) == 0
    assert seen["ids"] == [1, 2, 3, 4, 5, 6] and seen["baudrate"] == 1000000
    assert set(seen["models"].values()) == {"XM430-W350"}


def test_negative_coordinates_are_values_not_options(capsys):
    assert main(["cbs", "--point", "-20,5,-60", "--point", "150,150", "--point", "200,-1e1,-90", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["start"]["x"] == -20.0 and out["end"]["y"] == pytest.approx(-10.0)


def test_gnb_sweep_follows_the_branch_and_plots(tmp_path, capsys):
    import json

    from planner import gnb

    plot = tmp_path / "fig5.png"
    assert (
        main(
            [
                "gnb",
                "--start",
                "0,0,90",
                "--end",
                "150,0,-90",
                "--sweep",
                "230",
                "240",
                "5",
                "--plot",
                str(plot),
                "--json",
            ]
        )
        == 0
    )
    rows = json.loads(capsys.readouterr().out)["sweep"]
    assert [r["length"] for r in rows] == [230.0, 235.0, 240.0]
    # each row equals an independent cold solve at that length (seed Table 1: 0.043024, 0.041181)
    for r in rows:
        cold = gnb.solve(pose_arg("0,0,90"), pose_arg("150,0,-90"), length=r["length"])
        assert r["bending_energy"] == pytest.approx(cold.bending_energy, rel=1e-9)
    assert plot.stat().st_size > 0
    assert main(["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--sweep", "240", "230", "5"]) == 2


def test_fit_finds_gripper_poses_for_a_target_shape(tmp_path, capsys):
    import json

    from planner import gnb

    assert (
        main(["fit", "--point", "0,0,60", "--point", "60,40", "--point", "150,0,-70", "--out", str(tmp_path), "--json"])
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["length_free"] and out["max_deviation"] < 0.01 * out["target_length"]
    assert all(Path(f).stat().st_size > 0 for f in out["files"])
    # the reported poses and length hold a wire whose equilibrium is that close (independent re-solve)
    s, e = out["start"], out["end"]
    w = gnb.solve(
        pose_arg(f"{s['x']},{s['y']},{s['heading_deg']}"),
        pose_arg(f"{e['x']},{e['y']},{e['heading_deg']}"),
        length=out["length"],
    )
    from scipy.spatial import cKDTree

    from planner import cbs

    target = cbs.solve([(0, 0), (60, 40), (150, 0)], start_heading=math.radians(60), end_heading=math.radians(-70))
    dense_w, dense_t = w.resample(samples=4001), target.resample(samples=4001)
    far = cKDTree(np.column_stack([dense_t.x, dense_t.y])).query(np.column_stack([dense_w.x, dense_w.y]))[0].max()
    assert w.stable and far <= out["max_deviation"] * (1 + 1e-3) + 1e-6
    assert (
        main(
            [
                "fit",
                "--point",
                "0,0,60",
                "--point",
                "60,40",
                "--point",
                "150,0,-70",
                "--length",
                "200",
                "--out",
                str(tmp_path / "fixed"),
                "--json",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["length"] == 200.0
