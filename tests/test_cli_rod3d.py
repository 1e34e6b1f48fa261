"""`wireplan rod3d`: the 3D rod between two gripper poses on the command line — its JSON (the keys
of `wireplan gnb --json` with 3-vector reactions, the sampled shape), the same numbers as
`planner.rod3d.solve`, a planar input equal to `wireplan gnb`, the error convention (status 2,
the one-line error last, nothing written) and the figure."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from planner import rod3d
from planner.cli import main
from planner.errors import InputTypeError

#: A twisted, out-of-plane configuration with gravity and a pre-bent wire (quaternion (w, x, y, z)).
END_Q = (0.8, 0.2, 0.4, 0.4)
SPACE = [
    "rod3d",
    "--start",
    "0,0,0,1,0,0,0",
    "--end",
    "80,20,30," + ",".join(map(str, END_Q)),
    "--length",
    "150",
    "--ei-y",
    "2",
    "--ei-z",
    "1.5",
    "--gj",
    "0.8",
    "--gravity",
    "0,0,-2e-6",
    "--natural-curvature",
    "0,0.002,-0.001",
    "--radius",
    "0.5",
    "--yield-strain",
    "0.05",
]
GNB_KEYS = {
    "label",
    "length",
    "report",
    "start",
    "end",
    "start_force",
    "start_moment",
    "end_force",
    "end_moment",
    "elastic_energy",
    "stable",
    "stability_margin",
    "stability_margin_error",
    "stability",
    "self_contact",
    "contact_at",
    "max_strain",
    "elastic",
    "files",
}


def _json(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_json_has_gnbs_keys_as_3_vectors_and_the_sampled_shape(capsys):
    out = _json(SPACE, capsys)
    assert GNB_KEYS | {
        "s",
        "x",
        "y",
        "z",
        "quaternion",
        "curvature",
        "max_bending_strain",
        "max_torsional_strain",
    } <= set(out)
    for key in ("start_force", "start_moment", "end_force", "end_moment"):
        assert len(out[key]) == 3 and all(isinstance(v, float) for v in out[key])
    n = len(out["s"])
    assert n > 10 and all(len(out[k]) == n for k in ("x", "y", "z", "quaternion", "curvature"))
    assert out["s"][0] == 0.0 and out["s"][-1] == pytest.approx(150.0)
    assert np.asarray(out["quaternion"]).shape == (n, 4) and np.asarray(out["curvature"]).shape == (n, 3)
    assert np.linalg.norm(out["quaternion"], axis=1) == pytest.approx(np.ones(n))
    assert [out["x"][-1], out["y"][-1], out["z"][-1]] == pytest.approx([80.0, 20.0, 30.0], abs=1e-6)
    assert out["end"]["quaternion"] == pytest.approx(list(END_Q))
    assert set(out["report"]) >= {"method", "iterations", "residual", "segments", "steps"}
    assert out["stability"] in ("stable", "unstable", "not verified stable") and out["files"] == []


def test_the_json_numbers_are_those_of_rod3d_solve(capsys):
    """The wiring: every option reaches planner.rod3d.solve, every number comes back out."""
    out = _json(SPACE, capsys)
    r = rod3d.solve(
        rod3d.Pose3.from_quaternion([0, 0, 0], [1, 0, 0, 0]),
        rod3d.Pose3.from_quaternion([80, 20, 30], END_Q),
        150.0,
        EI_y=2.0,
        EI_z=1.5,
        GJ=0.8,
        gravity=[0, 0, -2e-6],
        natural_curvature=[0, 0.002, -0.001],
        radius=0.5,
        yield_strain=0.05,
    )
    close = {"rel": 1e-12, "abs": 1e-15}
    for key in ("elastic_energy", "stability_margin", "max_strain", "max_bending_strain", "max_torsional_strain"):
        assert out[key] == pytest.approx(getattr(r, key), **close), key
    assert out["stability_margin_error"] == pytest.approx(r.stability_error, **close)
    for key in ("start_force", "start_moment", "end_force", "end_moment", "s", "x", "y", "z", "curvature"):
        assert np.asarray(out[key]) == pytest.approx(np.asarray(getattr(r, key)), **close), key
    assert (out["stable"], out["stability"], out["elastic"]) == (r.stable, r.stability_verdict, r.elastic)
    frames = [rod3d.Pose3.from_quaternion([0, 0, 0], q).rotation for q in out["quaternion"]]
    assert np.asarray(frames) == pytest.approx(r.rotations, abs=1e-12)


def _quaternion_about_z(deg: float) -> str:
    half = math.radians(deg) / 2.0
    return f"{math.cos(half)!r},0,0,{math.sin(half)!r}"


def test_a_planar_input_equals_wireplan_gnb(capsys):
    """An independent path: the planar wire given as spatial poses (quaternions) against GNB's
    planar solver (energy 1e-9 relative, the issue's bound; rod3d's energy and end reactions come
    from its own integration of the 3D equations, its margin adds the out-of-plane and twist modes
    to the planar one, so it is at most GNB's)."""
    gnb = _json(["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "240", "--ei", "1.5"], capsys)
    space = [
        "rod3d",
        "--start",
        "0,0,0," + _quaternion_about_z(90.0),
        "--end",
        "150,0,0," + _quaternion_about_z(-90.0),
        "--length",
        "240",
        "--ei-z",
        "1.5",
        "--ei-y",
        "3",
        "--gj",
        "0.8",
    ]
    out = _json(space, capsys)
    assert out["elastic_energy"] == pytest.approx(gnb["elastic_energy"], rel=1e-9)
    scale = abs(gnb["start_moment"])  # the reactions' scale
    for key in ("start_force", "end_force"):
        assert out[key] == pytest.approx([*gnb[key], 0.0], abs=1e-8 * scale), key
    for key in ("start_moment", "end_moment"):
        assert out[key] == pytest.approx([0.0, 0.0, gnb[key]], abs=1e-8 * scale), key
    assert np.abs(out["z"]).max() < 1e-9 and out["self_contact"] is gnb["self_contact"] is False
    errors = out["stability_margin_error"] + gnb["stability_margin_error"]
    assert out["stable"] and out["stability_margin"] <= gnb["stability_margin"] + errors
    # the planar shorthand X,Y,DEG is the same pair of poses
    shorthand = _json([*space[:1], "--start", "0,0,90", "--end", "150,0,-90", *space[5:]], capsys)
    for key in ("elastic_energy", "start_force", "end_moment", "x", "y"):
        assert np.asarray(shorthand[key]) == pytest.approx(np.asarray(out[key]), rel=1e-9, abs=1e-9 * scale)


def test_a_quaternion_within_the_tolerance_of_unit_is_normalised(capsys):
    argv = [*SPACE[:2], "0,0,0,1.0000004,0,0,0", *SPACE[3:]]
    out = _json(argv, capsys)
    assert out["start"]["quaternion"] == pytest.approx([1.0, 0.0, 0.0, 0.0], abs=1e-15)


def _with(option: str, value: str | None) -> list[str]:
    """SPACE with ``option`` given ``value`` (replaced or added), or left out when ``value`` is None."""
    argv = list(SPACE)
    if option in argv:
        i = argv.index(option)
        del argv[i : i + 2]
    return argv if value is None else [*argv, option, value]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (_with("--gravity", "1,2"), "argument --gravity: a vector A,B,C needs 3 finite numbers, got '1,2'"),
        (_with("--natural-curvature", "0,0,nan"), "argument --natural-curvature: a vector A,B,C needs 3 finite"),
        (_with("--start", "0,0,0,1,0"), "argument --start: a pose X,Y,Z,QW,QX,QY,QZ (or planar X,Y,DEG) needs 7 or 3"),
        (_with("--end", "80,20,30,1,0,zero,0"), "argument --end: a pose X,Y,Z,QW,QX,QY,QZ (or planar X,Y,DEG) must be"),
        (_with("--end", "80,20,30,0.9,0,0,0"), "quaternion must be a unit quaternion (w, x, y, z), got length 0.9"),
        (_with("--gj", "-1"), "GJ must be a finite positive stiffness, got -1"),
        (_with("--ei-y", "0"), "EI_y must be a finite positive stiffness, got 0"),
        (_with("--length", "80"), "grippers are 87.7496 apart but the wire is only 80 long"),
        (_with("--radius", None), "yield_strain needs radius"),
        (_with("--accuracy", "2"), "accuracy must be in [1e-12, 1), got 2"),
        (_with("--gj", None), "the following arguments are required: --gj"),
        (_with("--end", None), "the following arguments are required: --end"),
    ],
)
def test_a_bad_input_is_one_error_line_status_2_and_writes_nothing(argv, fragment, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    try:
        code = main([*argv, "--plot", "shape.png", "--json"])
    except SystemExit as exc:  # the parser's rejections exit (status 2) after printing the usage
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "Traceback" not in err
    *before, last = err.splitlines()
    assert last.startswith("wireplan rod3d: error: ") and fragment in last
    assert all(line.startswith(("usage: wireplan rod3d", " ")) for line in before)  # the parser's usage, if any
    assert list(tmp_path.iterdir()) == []


def test_the_plot_is_written_and_reported(tmp_path, capsys):
    assert main([*SPACE, "--plot", str(tmp_path / "shape")]) == 0
    written = tmp_path / "shape.png"
    text = capsys.readouterr().out
    assert f"wrote: {written}\n" in text and "elastic_energy: " in text and "stability: " in text
    assert written.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and written.stat().st_size > 20_000
    written.unlink()
    out = _json([*SPACE, "--plot", str(written)], capsys)
    assert out["files"] == [str(written)] and written.exists()


def test_the_plot_path_is_checked_before_the_solve(tmp_path, monkeypatch, capsys):
    def never(*args, **kwargs):
        raise AssertionError("solved before the figure's path was checked")

    monkeypatch.setattr(rod3d, "solve", never)
    assert main([*SPACE, "--plot", str(tmp_path / "missing" / "shape.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_plot_rod3d_refuses_what_is_not_a_result(tmp_path):
    with pytest.raises(InputTypeError, match="must be a Rod3DResult"):
        rod3d.plot_rod3d("not a result", tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


def test_the_figure_draws_the_shape_the_material_frame_and_the_grippers(tmp_path, monkeypatch):
    """What the figure holds (captured before it is saved): the centre line; short ticks along
    it, each the material frame's d2 (across the tangent: a twist turns them); the grippers'
    axis triads; equal axes; the curvature components; energy and verdict in the title."""
    from planner.rod3d import _plots

    drawn = []
    monkeypatch.setattr(_plots, "save_figure", lambda fig, path, dpi: drawn.append(fig) or Path(path))
    r = rod3d.solve(
        rod3d.Pose3.from_quaternion([0, 0, 0], [1, 0, 0, 0]),
        rod3d.Pose3.from_quaternion([0, 60, 30], [0.5, -0.5, -0.5, -0.5]),
        200.0,
        EI_y=1.0,
        EI_z=1.0,
        GJ=0.77,
    )
    rod3d.plot_rod3d(r, tmp_path / "f.png")
    (fig,) = drawn
    space, profile = fig.axes
    assert space.name == "3d"
    lines = [np.array(line.get_data_3d()).T for line in space.lines if len(line.get_xdata()) > 0]
    assert any(len(p) == len(r.s) and np.allclose(p, r.positions) for p in lines)
    short = [p for p in lines if len(p) == 2]
    ticks = [p for p in short if np.isclose(np.linalg.norm(p[1] - p[0]), _plots.TICK_LENGTH * r.length)]
    assert len(ticks) == _plots.FRAME_TICKS
    for a, b in ticks:
        i = int(np.argmin(np.linalg.norm(r.positions - a, axis=1)))
        assert np.allclose(a, r.positions[i]) and np.allclose((b - a) / np.linalg.norm(b - a), r.rotations[i, :, 1])
    for pose in (r.start, r.end):
        size = _plots.TRIAD_LENGTH * r.length
        triad = [p for p in short if np.allclose(p[0], pose.position) and np.isclose(np.linalg.norm(p[1] - p[0]), size)]
        axes = np.array([(b - a) / size for a, b in triad])
        assert np.allclose(axes, pose.rotation.T)
    widths = [np.ptp(lim) for lim in (space.get_xlim(), space.get_ylim(), space.get_zlim())]
    assert widths == pytest.approx([widths[0]] * 3)
    twist, bend_y, bend_z = (line.get_ydata() for line in profile.lines[:3])
    assert np.array([twist, bend_y, bend_z]).T == pytest.approx(r.curvature)
    title = fig.get_suptitle()
    assert f"{r.elastic_energy:.6g}" in title and r.stability_report in title
