"""``wireplan synthesize PROBLEM`` end to end through planner.cli.main.

References (not computed by planner.curves.synthesis): the closed form of the node curvature of
the chord-length spline through a regular n-gon (tests/test_synthesis.py), and
scipy.interpolate.CubicSpline(bc_type="periodic") on the chord-length parameter for the
curvature at the supporting points rebuilt from the printed radii.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from planner.cli import main
from planner.curves.export import read_csv

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
KAPPA_16 = 1.01318871  # node curvature of the 16-point spline through the unit circle


def regular_polygon_curvature(n: int) -> float:
    theta = 2.0 * math.pi / n
    h = 2.0 * math.sin(theta / 2.0)
    mu = 3.0 / (2.0 + math.cos(theta))
    return mu / (math.sin(theta) * (1.0 / h + h * mu / 6.0)) ** 2


def doubly_symmetric_points(z, angles_deg):
    """The 16 supporting points of radii z at the quadrant angles, mirrored about both axes."""
    phi = np.radians(angles_deg)
    quadrant = [(r * math.cos(p), r * math.sin(p)) for r, p in zip(z, phi)]
    pts = quadrant + [(-x, y) for x, y in reversed(quadrant[:-1])]
    pts += [(x, -y) for x, y in reversed(pts[1:-1])]
    return np.array(pts)


def scipy_node_curvature(pts):
    closed = np.vstack([pts, pts[:1]])
    t = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    cs = CubicSpline(t, closed, bc_type="periodic")
    d1, d2 = cs(t[:-1], 1), cs(t[:-1], 2)
    return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_closed_form_constant():
    assert regular_polygon_curvature(16) == pytest.approx(KAPPA_16, rel=1e-9)


def test_seed_example2_prints_iterations_and_writes_files(tmp_path, capsys):
    code, out, err = run(["synthesize", str(EXAMPLES / "synthesis_circle.toml"), "--out", str(tmp_path)], capsys)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split()[0] == "iteration"
    rows = [line.split() for line in lines[1:] if line.split()[0].isdigit()]
    assert [int(r[0]) for r in rows] == list(range(1, 9))  # 8 iterations; the seed reports 7
    assert float(rows[-1][2]) < 1e-4 <= float(rows[-2][2])  # the seed's stopping rule
    assert "converged after 8 iterations" in out
    for suffix in ("csv", "svg", "png"):
        f = tmp_path / f"synthesis_circle.{suffix}"
        assert f.stat().st_size > 0 and str(f) in out
    assert (tmp_path / "synthesis_circle.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<path" in (tmp_path / "synthesis_circle.svg").read_text()
    # the written curve is the circle of radius kappa_16 (to the spline's accuracy)
    curve = read_csv(tmp_path / "synthesis_circle.csv", closed=True)
    r = np.hypot(curve.x, curve.y)
    assert np.max(np.abs(r - KAPPA_16)) < 2e-3
    assert curve.s[-1] == pytest.approx(2 * math.pi * KAPPA_16, rel=2e-3)


def test_json_summary(tmp_path, capsys):
    code, out, _ = run(
        ["synthesize", str(EXAMPLES / "synthesis_circle.toml"), "--out", str(tmp_path), "--json"], capsys
    )
    assert code == 0
    data = json.loads(out)
    assert data["iterations"] == 8 and len(data["history"]) == 8
    assert data["history"][-1]["correction"] < 1e-4
    np.testing.assert_allclose(data["z"], KAPPA_16, rtol=1e-9)
    assert set(data["outputs"]) == {"csv", "svg", "plot"}
    assert data["problem"].endswith("synthesis_circle.toml")


def test_prescribed_distribution_is_met(tmp_path, capsys):
    code, out, _ = run(["synthesize", str(EXAMPLES / "synthesis_slot.toml"), "--out", str(tmp_path), "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    pts = doubly_symmetric_points(data["z"], [0, 22.5, 45, 67.5, 90])
    kappa = scipy_node_curvature(pts)
    np.testing.assert_allclose(kappa[:5], [2.0, 1.5, 1.0, 0.7, 0.5], atol=1e-9)


def test_unreachable_target_is_one_line_with_the_residual(tmp_path, capsys):
    # four points (+-a, 0), (0, +-b) have curvature 4a/(3b^2) > 0: zero is out of reach
    problem = tmp_path / "flat.toml"
    problem.write_text(
        '[synthesis]\nangles_deg = [0, 90]\nsymmetry = "xy"\ntarget_curvature = 0.0\ninitial_radii = 1.0\n'
    )
    code, out, err = run(["synthesize", str(problem), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "residual" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "text, fragment",
    [
        ('[synthesis]\nangles_deg = [0, 90]\nsymmetry = "xy"\ntarget_curvature = 1\n', "initial_radii"),
        (
            '[synthesis]\nangles_deg = [0, 90]\nsymmetry = "xy"\ntarget_curvature = 1\ninitial_radii = 1\ndamped = 1\n',
            "synthesis.damped",
        ),
        ("[synthesis\n", "invalid TOML"),
    ],
)
def test_bad_problem_file_is_one_line_naming_file_and_key(tmp_path, capsys, text, fragment):
    problem = tmp_path / "bad.toml"
    problem.write_text(text)
    code, _, err = run(["synthesize", str(problem), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and err.count("\n") == 1
    assert str(problem) in err and fragment in err


def test_missing_problem_and_unusable_output_folder(tmp_path, capsys):
    code, _, err = run(["synthesize", str(tmp_path / "nope.toml"), "--out", str(tmp_path)], capsys)
    assert code == 2 and "not found" in err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = run(["synthesize", str(EXAMPLES / "synthesis_circle.toml"), "--out", str(blocker)], capsys)
    assert code == 2 and err.count("\n") == 1 and f"cannot write {str(blocker)!r}" in err
