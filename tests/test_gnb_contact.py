"""GNBResult.self_contact: the wire crossing or touching itself is detected and reported.

Checked against curves whose crossings are known in closed form (the nodal cubic crosses
itself at t = ±1; a circular arc of less than a full turn does not), against GNB shapes
whose contact follows from topology (both ends at one pose: a closed curve of rotation
index 0, which cannot be simple; a single loop back to the same point: touching at the
clamp only), and through the CLI.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from planner import crossings as wire_checks
from planner import gnb
from planner.cli import main
from planner.geometry import Pose
from planner.gnb import GNBResult


def sampled(t: np.ndarray, xy: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> GNBResult:
    """A GNBResult carrying a given parametric curve (arc length by dense trapezoids)."""
    speed = np.hypot(*d1.T)
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
    s = cumulative_trapezoid(speed, t, initial=0.0)
    return GNBResult(
        s=s,
        x=xy[:, 0],
        y=xy[:, 1],
        heading=np.unwrap(np.arctan2(d1[:, 1], d1[:, 0])),
        curvature=kappa,
        max_curvature=float(np.abs(kappa).max()),
    )


def nodal_cubic(n: int = 20001) -> tuple[GNBResult, float, float]:
    """r(t) = (t² − 1, t³ − t), t ∈ [−1.6, 1.6]: crosses itself at the origin, t = ±1."""
    t = np.linspace(-1.6, 1.6, n)
    c = sampled(
        t,
        np.column_stack([t**2 - 1, t**3 - t]),
        np.column_stack([2 * t, 3 * t**2 - 1]),
        np.column_stack([2 + 0 * t, 6 * t]),
    )
    return c, float(np.interp(-1.0, t, c.s)), float(np.interp(1.0, t, c.s))


def arc(turn: float, radius: float = 40.0, n: int = 2001) -> GNBResult:
    t = np.linspace(0.0, turn, n)
    c, s = np.cos(t), np.sin(t)
    return sampled(
        t, radius * np.column_stack([s, 1 - c]), radius * np.column_stack([c, s]), radius * np.column_stack([-s, c])
    )


def test_known_crossing_is_found_where_it_is() -> None:
    curve, s1, s2 = nodal_cubic()
    assert curve.self_contact
    a, b = curve.contact_at
    spacing = curve.length / gnb.CONTACT_SEGMENTS
    assert abs(a - s1) <= spacing and abs(b - s2) <= spacing


@pytest.mark.parametrize("turn_deg", [200.0, 300.0, 350.0])
def test_arcs_short_of_a_full_turn_do_not_touch(turn_deg: float) -> None:
    c = arc(math.radians(turn_deg))
    assert c.total_turning > math.pi  # the turning shortcut does not apply
    assert c.contact_at is None and not c.self_contact


def test_ends_closer_than_the_resolution_touch() -> None:
    """A 359.99° arc: its ends are 40·2·sin(0.005°) ≈ 0.007 apart, well within twice the chord
    error of the checked polyline (40·(2π/128)²/4 ≈ 0.024): they may touch."""
    c = arc(math.radians(359.99))
    assert c.self_contact and c.contact_at == (0.0, pytest.approx(c.length))
    # without the contact distance only proper crossings count: none here
    assert wire_checks.self_crossing(c.points, c.heading) is None


def test_identical_grippers_give_a_wire_in_contact_with_itself() -> None:
    """The issue's case: both grippers at (0, 0, 0°), L = 100. The wire is a closed curve with
    rotation index 0 (turning 0), which cannot be simple: it crosses itself, and its ends
    meet at the clamp."""
    w = gnb.solve(Pose(0.0, 0.0, 0.0), Pose(0.0, 0.0, 0.0), 100.0)
    assert w.total_turning == pytest.approx(0.0, abs=1e-9)
    assert w.self_contact
    assert w.contact_at[0] == 0.0 and w.contact_at[1] == pytest.approx(100.0)
    idx = wire_checks.sample_indices(len(w.s), gnb.CONTACT_SEGMENTS)
    assert wire_checks.self_crossing(w.points[idx], w.heading[idx]) is not None  # a proper crossing too


def test_a_single_loop_back_to_the_clamp_only_touches_there() -> None:
    """Both grippers at one point, end heading one turn on (winding 1): a teardrop loop, a
    simple closed curve; its only contact is the clamp, where the ends meet."""
    w = gnb.solve(Pose(0.0, 0.0, 0.0), Pose(0.0, 0.0, 0.0), 100.0, winding=1)
    assert w.total_turning == pytest.approx(2 * math.pi, abs=1e-9)
    assert w.contact_at == (0.0, pytest.approx(100.0))
    idx = wire_checks.sample_indices(len(w.s), gnb.CONTACT_SEGMENTS)
    assert wire_checks.self_crossing(w.points[idx], w.heading[idx]) is None


@pytest.mark.parametrize(
    "end, L",
    [
        (Pose.from_degrees(150, 0, -90), 240.0),
        (Pose.from_degrees(150, 0, -90), 410.0),
        (Pose.from_degrees(100, 20, -10), 130.0),
    ],
)
def test_ordinary_wires_are_free_of_contact(end: Pose, L: float) -> None:
    assert not gnb.solve(Pose.from_degrees(0, 0, 90), end, L).self_contact


def test_the_cli_reports_self_contact(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["gnb", "--start", "0,0,0", "--end", "0,0,0", "--length", "100"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["self_contact"] is True and out["contact_at"][0] == 0.0
    assert main(argv) == 0
    assert "self_contact: True" in capsys.readouterr().out
    assert main(["gnb", "--start", "0,0,90", "--end", "150,0,-90", "--length", "240", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["self_contact"] is False


def test_the_sweep_reports_self_contact(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gnb", "--start", "0,0,0", "--end", "0,0,0", "--sweep", "100", "110", "10", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["sweep"]
    assert [r["self_contact"] for r in rows] == [True, True]
    assert main(["gnb", "--start", "0,0,0", "--end", "0,0,0", "--sweep", "100", "110", "10"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split()[-1] == "self_contact" and [line.split()[-1] for line in table[1:3]] == ["True", "True"]
