"""The GNB stability margin converges with the elements and carries an error estimate that
holds: against the grid-converged second variation (tests/second_variation.py, linear
finite elements on 4096 intervals, Richardson) of independent equilibria — single shooting
(tests/rod_shooting.py) and, for taut wires with tight loops where shooting cannot follow
the exponential modes, collocation (tests/rod_collocation.py).

The three cases of issue 12 are here: a loop free to slide along a taut wire (the
converged margin is 0: GNB said 110.3, "stable"), a loop between grippers pointing up
(579.05; GNB said 548.35 on its fixed coarse grids) and a stiffness step with a pinned
end (46.61; GNB said 48.42, the coarse grids taking the EI of one element per interval).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import rod_collocation as rc
import rod_shooting as rs
import second_variation as sv

from planner import gnb
from planner.cli import main
from planner.geometry import Pose

SAMPLES = 4097  # reference grid: 4096 intervals (32 per element of 128)


def _step_profile(n: int = 128, at: int = 107, ratio: float = 0.504) -> np.ndarray:
    """EI 1, dropping to ``ratio`` from element ``at`` of ``n`` on."""
    EI = np.ones(n)
    EI[at:] = ratio
    return EI


def _shooting_reference(w: gnb.GNBResult, EI: float | np.ndarray = 1.0) -> tuple[float, float, float]:
    """(margin, its error estimate, largest distance to the GNB shape) of the shooting
    solution started from GNB's reactions (they only pick the equilibrium)."""
    a, b = w.start, w.end
    pinned_start = w.start_condition == "pinned"
    if w.end_condition == "free":
        ref = rs.solve_free(
            (a.x, a.y, a.heading), w.length, EI, f=GRAVITY, samples=SAMPLES, guess=(-w.moment, -w.force[0], -w.force[1])
        )
    else:
        guess = (a.heading if pinned_start else -w.moment, -w.force[0], -w.force[1])
        ref = rs.solve_clamped(
            (a.x, a.y, a.heading),
            (b.x, b.y, b.heading),
            w.length,
            EI,
            end_theta=b.heading,
            guess=guess,
            samples=SAMPLES,
            pinned=w.end_condition == "pinned",
            pinned_start=pinned_start,
        )
    x, y, _, _ = w.at(ref.s)
    margin, error = sv.margin(ref.s, ref.theta, ref.nx, ref.ny, EI, not pinned_start, w.end_condition)
    return margin, error, float(np.max(np.hypot(x - ref.x, y - ref.y)))


def _collocation_reference(w: gnb.GNBResult, samples: int = SAMPLES) -> tuple[float, float, float]:
    """The same from the collocation solution (EI = 1) started from GNB's node states."""
    a, b = w.start, w.end
    ref = rc.solve(
        (a.x, a.y, a.heading),
        (b.x, b.y, b.heading),
        w.length,
        np.linspace(0.0, w.length, w.elements + 1),
        w.nodes.T,
        samples=samples,
    )
    x, y, _, _ = w.at(ref.s)
    margin, error = sv.margin(ref.s, ref.theta, ref.nx, ref.ny, 1.0)
    return margin, error, float(np.max(np.hypot(x - ref.x, y - ref.y)))


GRAVITY = (0.0, -2e-4)
CASES = {  # name: (start, end, length, keyword arguments, reference)
    "Task 1, L = 240": (Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90), 240.0, {}, "shooting"),
    "loop between grippers pointing up": (
        Pose(0, 0, math.pi / 2),
        Pose(100, 0, math.pi / 2),
        120.0,
        {"winding": 1},
        "collocation",
    ),
    "stiffness step, pinned end": (
        Pose.from_degrees(0, 0, 90),
        Pose.from_degrees(150, 0, -90),
        240.0,
        {"EI": _step_profile(), "end_condition": "pinned"},
        "shooting",
    ),
    "stiffness step, buckled between clamps": (
        Pose(0, 0, 0),
        Pose(100, 0, 0),
        150.0,
        {"EI": _step_profile(ratio=3.0)},
        "shooting",
    ),
    "360° loop, L = 2 d": (Pose(0, 0, 0), Pose(100, 0, 0), 200.0, {"winding": 1}, "shooting"),
    "pinned–pinned": (
        Pose.from_degrees(0, 0, 20),
        Pose.from_degrees(80, 30, 0),
        130.0,
        {"start_condition": "pinned", "end_condition": "pinned"},
        "shooting",
    ),
    "pinned start, clamped end, stiffness step": (
        Pose.from_degrees(0, 0, 30),
        Pose.from_degrees(100, 0, -30),
        125.0,
        {"start_condition": "pinned", "EI": _step_profile(at=20, ratio=0.5)},
        "shooting",
    ),
    "cantilever under its weight": (
        Pose.from_degrees(0, 0, 30),
        None,
        100.0,
        {"end_condition": "free", "gravity": GRAVITY},
        "shooting",
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_margin_is_within_its_error_of_the_converged_second_variation(name: str) -> None:
    start, end, L, kwargs, method = CASES[name]
    w = gnb.solve(start, end, L, **kwargs)
    if method == "shooting":
        reference, reference_error, distance = _shooting_reference(w, kwargs.get("EI", 1.0))
    else:
        reference, reference_error, distance = _collocation_reference(w)
    assert distance < 1e-4 * L  # the same equilibrium
    assert reference_error < 0.1 * w.stability_error  # a converged reference
    assert abs(w.stability_margin - reference) <= w.stability_error
    assert w.stable and w.stability_verdict == "stable"


@pytest.mark.slow
def test_a_loop_free_to_slide_along_a_taut_wire_is_not_verified_stable() -> None:
    """Clamps 100 apart facing each other along the chord, L = 110, one extra turn: the loop
    can slide along the wire at (exponentially) no cost, the converged margin is 0. The
    margin ± its error must contain it at every element count, and the verdict must never be
    'stable'; the estimate shrinks with the elements like h²."""
    start, end, L = Pose(0, 0, 0), Pose(100, 0, 0), 110.0
    errors = []
    for n in (128, 256, 512):
        w = gnb.solve(start, end, L, winding=1, elements=n)
        reference, reference_error, distance = _collocation_reference(w)
        assert distance < 1e-4 * L
        assert abs(reference) <= reference_error < 0.03  # converged: ≈ 0
        assert abs(w.stability_margin - reference) <= w.stability_error
        assert w.stable is False and w.stability_verdict == "not verified stable"
        assert w.stability_report.startswith("not verified stable: margin ")
        errors.append(w.stability_error)
    assert 3.0 < errors[0] / errors[1] < 5.0 and 3.0 < errors[1] / errors[2] < 5.0


@pytest.mark.slow
def test_margin_converges_with_the_elements() -> None:
    """The loop between grippers pointing up: margin and error at 64 … 512 elements. The
    error estimate falls like h² (it is the estimated error of the finer grid's value), the
    reported (extrapolated) margin faster, always inside the estimate."""
    start, end, L = Pose(0, 0, math.pi / 2), Pose(100, 0, math.pi / 2), 120.0
    w = gnb.solve(start, end, L, winding=1, elements=512)
    reference, reference_error, _ = _collocation_reference(w, 4 * SAMPLES - 3)  # 16384 intervals
    margins, errors = [], []
    for n in (64, 128, 256, 512):
        w = gnb.solve(start, end, L, winding=1, elements=n)
        margins.append(w.stability_margin)
        errors.append(w.stability_error)
    deviations = np.abs(np.array(margins) - reference)
    assert np.all(deviations <= np.array(errors))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.0))
    assert deviations[1] < 0.05 * errors[1] and deviations[2] < 0.05 * errors[2]
    assert reference_error < 0.1 * errors[-1]


def test_cli_reports_the_margin_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "240", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stability"] == "stable"
    assert 0.0 < out["stability_margin_error"] < 1e-3 * out["stability_margin"]
