"""gnb.solve(accuracy=...): element refinement until the Richardson estimate meets the
wanted error, checked against the shooting reference on a nearly taut wire (where the
default 128 elements are not enough)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rod_shooting as rs

from planner import gnb
from planner.errors import ConvergenceError
from planner.geometry import Pose
from planner.gnb import _solve as gnb_solve

S, E = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)
TAUT = 165.0  # 1.1 × the gripper distance: tension boundary layers at both ends


@pytest.fixture(scope="module")
def taut_reference() -> rs.RodSolution:
    seed = gnb.solve(S, E, TAUT)
    old = rs.RTOL, rs.ATOL
    rs.RTOL = rs.ATOL = 1e-13
    try:  # shooting from GNB's costates: its own root, to 1e-13
        return rs.solve_clamped(
            (S.x, S.y, S.heading),
            (E.x, E.y, E.heading),
            TAUT,
            end_theta=-math.pi / 2,
            guess=(-seed.moment, -seed.force[0], -seed.force[1]),
        )
    finally:
        rs.RTOL, rs.ATOL = old


def _errors(w: gnb.GNBResult, ref: rs.RodSolution) -> tuple[float, float]:
    x, y, _, _ = w.at(ref.s)
    return abs(w.bending_energy - ref.quality) / ref.quality, float(np.hypot(x - ref.x, y - ref.y).max()) / TAUT


def test_default_elements_are_not_enough_on_a_taut_wire(taut_reference) -> None:
    energy, _ = _errors(gnb.solve(S, E, TAUT), taut_reference)
    assert energy > 1e-7


@pytest.mark.parametrize("accuracy", [1e-7, 1e-9, 1e-10])
def test_accuracy_is_met_and_the_estimate_is_honest(taut_reference, accuracy: float) -> None:
    w = gnb.solve(S, E, TAUT, accuracy=accuracy)
    energy, position = _errors(w, taut_reference)
    estimate = w.info["error_estimate"]
    assert w.elements > gnb.DEFAULT_ELEMENTS and estimate <= accuracy
    assert energy <= 1.5 * accuracy and position <= 1.5 * accuracy
    assert energy <= 2.0 * estimate + 1e-12  # the estimate is not optimistic (to the reference's 1e-12)
    assert w.stable


def test_an_easy_wire_stops_after_one_doubling() -> None:
    w = gnb.solve(S, E, 240.0, accuracy=1e-9)
    assert w.elements == 2 * gnb.DEFAULT_ELEMENTS and w.info["error_estimate"] < 1e-9


def test_per_element_stiffness_is_refined_with_the_elements() -> None:
    EI = np.linspace(1.0, 3.0, 64)
    w = gnb.solve(S, E, 240.0, EI, elements=64, accuracy=1e-9)
    same = gnb.solve(S, E, 240.0, np.repeat(EI, w.elements // 64), elements=w.elements)
    assert w.elements > 64
    assert w.bending_energy == pytest.approx(same.bending_energy, rel=1e-12)


@pytest.mark.parametrize("bad", [0.0, 1.0, -1e-9, float("nan"), float("inf")])
def test_bad_accuracy_is_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="accuracy"):
        gnb.solve(S, E, 240.0, accuracy=bad)


def test_unreachable_accuracy_raises_with_the_estimate(monkeypatch) -> None:
    monkeypatch.setattr(gnb_solve, "MAX_ELEMENTS", 512)
    with pytest.raises(ConvergenceError, match="not reached: error estimate .* with 512 elements") as info:
        gnb.solve(S, E, TAUT, accuracy=1e-11)
    assert info.value.residual > 1e-11
    assert info.value.iterations == 2 and "after 2 iterations" in str(info.value)  # doublings 128 → 512
