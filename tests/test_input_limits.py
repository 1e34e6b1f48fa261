"""Requests the solvers cannot honour are refused up front, with messages that say why.

Tolerances below what the scheme or the geometry allows, numbers whose squares overflow,
unbounded sweeps, a wire too short for its target: each is refused before any work, as a
:class:`planner.errors.WireplanError` (the CLI: status 2 and one line on stderr).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import cbs, gnb
from planner.cli import main
from planner.config import builtin_config_dir, load_config_text
from planner.curves.bezier import Bezier
from planner.errors import ConfigError, InfeasibleError, InputError
from planner.geometry import Pose
from planner.jobs import blade
from planner.jobs.wire import _target as wire_target
from planner.motion import path

S, E = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)
BLADE = builtin_config_dir() / "blade_cell.toml"


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


# ----------------------------------------------------------------------- numbers too large
@pytest.mark.parametrize(
    "argv",
    [
        ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "1e308"],
        ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "1e200"],
        ["fairness", "--start", "0,0,90", "--end", "150,0,-90", "--gnb", "1e308"],
        ["fit", "--point", "0,0,60", "--point", "60,40", "--point", "150,0,-70", "--length", "1e308"],
        ["cbs", "--point", "0,0", "--point", "1e308,1e308"],
    ],
)
def test_numbers_too_large_for_the_computation_are_one_line_errors(capsys, argv, tmp_path) -> None:
    if argv[0] == "fit":
        argv = [*argv, "--out", str(tmp_path / "fit")]
    err = one_line_error(capsys, argv)
    assert "too large" in err and "1e+50" in err


def test_coordinates_whose_squares_overflow_are_refused_by_cbs() -> None:
    with pytest.raises(InputError, match=r"points has an entry 1e\+308, too large"):
        cbs.solve([(0.0, 0.0), (1e308, 1e308)])
    assert cbs.solve([(0.0, 0.0), (1e40, 1e40)]).length == pytest.approx(math.sqrt(2) * 1e40, rel=1e-9)


def test_small_and_large_scales_within_the_bounds_still_solve() -> None:
    """GNB scaled by 1e±40 (lengths, loads through L³/EI): the same shape, scaled."""
    base = gnb.solve(S, E, 240.0)
    for k in (1e-40, 1e40):
        w = gnb.solve(Pose(0.0, 0.0, S.heading), Pose(150.0 * k, 0.0, E.heading), 240.0 * k)
        assert np.max(np.abs(w.y / k - base.y)) < 1e-9 * 240.0


# ----------------------------------------------------------------------- GNB accuracy
def test_accuracy_below_the_floor_is_refused_up_front(capsys) -> None:
    with pytest.raises(InputError, match=r"accuracy must be in \[1e-12, 1\)"):
        gnb.solve(S, E, 240.0, accuracy=1e-300)
    err = one_line_error(
        capsys, ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "165", "--accuracy", "1e-300"]
    )
    assert "1e-12" in err and "iterations" not in err


def test_accuracy_at_the_floor_is_reached() -> None:
    w = gnb.solve(S, E, 165.0, accuracy=gnb.MIN_ACCURACY)
    assert w.info["error_estimate"] <= gnb.MIN_ACCURACY


# ----------------------------------------------------------------------- sweeps
@pytest.mark.parametrize(
    "sweep, words",
    [
        (["160", "inf", "10"], "finite"),
        (["160", "nan", "10"], "finite"),
        (["160", "200", "0"], "positive"),
        (["160", "1e6", "1e-3"], "at most 10000"),
    ],
)
def test_bad_sweep_ranges_are_one_line_errors(capsys, sweep, words) -> None:
    err = one_line_error(capsys, ["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--sweep", *sweep])
    assert words in err and "Maximum allowed size" not in err


def test_sweep_length_count_is_bounded() -> None:
    with pytest.raises(InputError, match="at most 10000 lengths"):
        gnb.sweep(S, E, np.linspace(200.0, 300.0, gnb.MAX_SWEEP_LENGTHS + 1))


# ----------------------------------------------------------------------- target fit
def test_a_wire_too_short_for_the_target_is_refused_before_the_fit(monkeypatch, capsys, tmp_path) -> None:
    def never(*args, **kwargs):
        raise AssertionError("the least squares should not run")

    monkeypatch.setattr(wire_target, "least_squares", never)
    target = cbs.solve(
        [(0.0, 0.0), (60.0, 40.0), (150.0, 0.0)], start_heading=math.radians(60), end_heading=math.radians(-70)
    )
    with pytest.raises(InfeasibleError, match="too short for the target.*150 apart"):
        wire_target.fit_target(target, 50.0)
    err = one_line_error(
        capsys,
        [
            "fit",
            "--point",
            "0,0,60",
            "--point",
            "60,40",
            "--point",
            "150,0,-70",
            "--length",
            "50",
            "--out",
            str(tmp_path / "fit"),
        ],
    )
    assert "too short" in err


# ----------------------------------------------------------------------- chord error floors
CURVE = Bezier([(0.0, 0.0), (40.0, 60.0), (120.0, -20.0), (160.0, 30.0)]).to_curve(201)


def test_chord_error_below_the_floor_is_refused() -> None:
    floor = path.smallest_chord_error(CURVE)
    size = math.hypot(np.ptp(CURVE.x), np.ptp(CURVE.y))
    assert floor >= path.MIN_RELATIVE_CHORD_ERROR * size
    with pytest.raises(InputError, match="too small for this curve"):
        path.discretize(CURVE, 1e-12)
    with pytest.raises(InputError, match="too small for this curve"):
        path.discretize(CURVE, 0.5 * floor)


def test_chord_error_at_the_floor_stays_within_the_pose_bound() -> None:
    p = path.discretize(CURVE, path.smallest_chord_error(CURVE))
    assert 2 <= len(p) <= path.MAX_POSES
    assert np.all(p.chord_bound <= p.max_chord_error * (1 + 1e-12))


def test_the_pose_count_floor_follows_the_curvature() -> None:
    """A tight curve: the pose bound, not the rounding floor, decides (K L² / (2 MAX_POSES²))."""
    tight = Bezier([(0.0, 0.0), (1e4, 1.0), (-1e4, 1.0), (0.5, 0.0)]).to_curve(4001)
    k_max = float(np.abs(tight.curvature).max() + np.abs(np.diff(tight.curvature)).max())
    by_count = k_max * tight.length**2 / (2.0 * path.MAX_POSES**2)
    assert by_count > path.MIN_RELATIVE_CHORD_ERROR * math.hypot(np.ptp(tight.x), np.ptp(tight.y))
    assert path.smallest_chord_error(tight) == pytest.approx(by_count)


def test_a_tiny_max_step_is_refused() -> None:
    with pytest.raises(InputError, match="max_step"):
        path.discretize(CURVE, 0.1, max_step=1e-4)


def test_blade_cell_with_a_tiny_chord_error_is_refused_at_load_and_plan(tmp_path, capsys) -> None:
    text = BLADE.read_text(encoding="utf-8")
    assert "max_chord_error = 0.1 " in text
    with pytest.raises(ConfigError, match=r"job.max_chord_error\] must be at least 1.8"):
        load_config_text(text.replace("max_chord_error = 0.1 ", "max_chord_error = 1e-12 "), "tiny.toml")
    cfg = load_config_text(text.replace("max_chord_error = 0.1 ", "max_chord_error = 1e-6 "), "fine.toml")
    with pytest.raises(ConfigError, match=r"job.max_chord_error\] 1e-06 mm is too small for this contour"):
        blade.plan_blade(cfg)
    bad = tmp_path / "tiny.toml"
    bad.write_text(text.replace("max_chord_error = 0.1 ", "max_chord_error = 1e-12 "), encoding="utf-8")
    assert "max_chord_error" in one_line_error(capsys, ["plan", str(bad), "--out", str(tmp_path / "out")])


def test_blade_leads_are_bounded_by_the_pose_count() -> None:
    text = BLADE.read_text(encoding="utf-8")
    assert "lead_in = 15.0 " in text
    cfg = load_config_text(text.replace("lead_in = 15.0 ", "lead_in = 1e300 "), "long.toml")
    with pytest.raises(ConfigError, match=r"job.lead_in\] 1e\+300 mm is too long"):
        blade.plan_blade(cfg)
