"""TOML description of a synthesis problem: loading, validation, errors naming file/key/value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.curves import synthesis as S
from planner.errors import ConfigError

EXAMPLE2 = """
[synthesis]
angles_deg = [0, 22.5, 45, 67.5, 90]
symmetry = "xy"
target_curvature = 1.0
initial_ellipse = [2.0, 1.0]
tolerance = 1e-4
"""


def write(tmp_path, text):
    p = tmp_path / "problem.toml"
    p.write_text(text)
    return p


def test_example2_from_toml(tmp_path):
    problem = S.load_problem(write(tmp_path, EXAMPLE2))
    assert problem.symmetry == "xy"
    np.testing.assert_allclose(problem.angles, np.radians([0, 22.5, 45, 67.5, 90]))
    np.testing.assert_allclose(problem.target, 1.0)
    # ellipse radius at 45 deg: ab / sqrt((b cos)^2 + (a sin)^2) = 2 / sqrt(2.5)
    assert problem.z0[2] == pytest.approx(2 / math.sqrt(2.5))
    res = S.solve_problem(problem)
    assert res.iterations == 8 and res.residual < 1e-9


@pytest.mark.parametrize(
    "text,key,fragment",
    [
        ("[other]\n", "synthesis", "missing"),
        ("[synthesis]\ntarget_curvature = 1\ninitial_radii = 1\n", "synthesis.angles_deg", "missing"),
        (EXAMPLE2.replace('"xy"', '"diagonal"'), "synthesis.symmetry", "'diagonal'"),
        (
            EXAMPLE2.replace("target_curvature = 1.0", "target_curvature = [1, 2]"),
            "synthesis.target_curvature",
            "[1, 2]",
        ),
        (EXAMPLE2.replace("target_curvature = 1.0", 'target_curvature = "one"'), "synthesis.target_curvature", "'one'"),
        (
            EXAMPLE2.replace("initial_ellipse = [2.0, 1.0]", "initial_ellipse = [2.0, -1.0]"),
            "synthesis.initial_ellipse",
            "-1.0",
        ),
        (
            EXAMPLE2.replace("initial_ellipse = [2.0, 1.0]", "initial_radii = [1, 1, 0, 1, 1]"),
            "synthesis.initial_radii",
            "0",
        ),
        (EXAMPLE2 + "initial_radii = 1\n", "synthesis.initial_radii", "exactly one"),
        (EXAMPLE2.replace("90]", "120]"), "synthesis.angles_deg", "120"),
        (EXAMPLE2 + "max_iterations = 0\n", "synthesis.max_iterations", "0"),
        (EXAMPLE2 + "tolerance2 = 1\n", "synthesis.tolerance2", "unknown"),
    ],
)
def test_errors_name_file_key_and_value(tmp_path, text, key, fragment):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        S.load_problem(path)
    assert info.value.file == str(path)
    assert info.value.key == key
    assert fragment in str(info.value)


def test_invalid_toml_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="invalid TOML"):
        S.load_problem(write(tmp_path, "[synthesis\n"))
    with pytest.raises(ConfigError, match="not found"):
        S.load_problem(tmp_path / "nope.toml")


def test_run_writes_files_and_reports(tmp_path):
    problem = S.load_problem(write(tmp_path, EXAMPLE2))
    summary = S.run(problem, csv=tmp_path / "c.csv", svg=tmp_path / "c.svg", plot=tmp_path / "c.png")
    assert summary["iterations"] == 8 and len(summary["history"]) == 8
    assert summary["history"][-1]["correction"] < 1e-4
    assert set(summary["outputs"]) == {"csv", "svg", "plot"}
    for path in summary["outputs"].values():
        assert (tmp_path / path).stat().st_size > 0
    # the result is a circle of radius r = κ_16 (see test_synthesis): energy 2π/r
    r = summary["z"][0]
    assert summary["bending_energy"] == pytest.approx(2 * math.pi / r, rel=2e-3)


def test_problem_from_options():
    problem = S.problem_from_options(
        angles_deg=[0, 45, 90], symmetry="xy", target_curvature=[1, 2, 1], initial_radii=1.0, initial_ellipse=None
    )
    assert problem.z0.tolist() == [1.0, 1.0, 1.0]
    with pytest.raises(ConfigError, match="synthesis.symmetry"):
        S.problem_from_options(angles_deg=[0], symmetry="q", target_curvature=1, initial_radii=1)


def test_damped_key_widens_the_basin(tmp_path):
    from planner.errors import ConvergenceError

    far = (
        EXAMPLE2.replace("target_curvature = 1.0", "target_curvature = 1000.0")
        .replace("initial_ellipse = [2.0, 1.0]", "initial_radii = 1.0")
        .replace("tolerance = 1e-4", "tolerance = 1e-12")
    )
    plain = S.load_problem(write(tmp_path, far))
    assert plain.damped is False
    with pytest.raises(ConvergenceError):
        S.solve_problem(plain)
    damped = S.load_problem(write(tmp_path, far + "damped = true\n"))
    assert damped.damped is True
    # 16 points on a circle of radius r: node curvature 1.0131887 / r (closed form, test_synthesis)
    np.testing.assert_allclose(S.solve_problem(damped).z, 1.0131887099655268 / 1000.0, rtol=1e-9)
