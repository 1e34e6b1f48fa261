"""gnb.sweep: continuation along one branch (warm starts, step halving), progress reporting,
and the seed's figure 5 (energy versus length, Task 1) written as a PNG."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import gnb
from planner.geometry import Pose
from planner.gnb import _plots as gnb_plots

S, E = Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90)


def test_sweep_matches_cold_solves_and_reports_progress() -> None:
    calls: list[tuple[str, float]] = []
    Ls = [230.0, 240.0, 300.0, 410.0]
    results = gnb.sweep(S, E, Ls, progress=lambda stage, fraction: calls.append((stage, fraction)))
    assert calls == [("GNB sweep", (i + 1) / 4) for i in range(4)]
    for r, L in zip(results, Ls):
        cold = gnb.solve(S, E, L)
        assert r.bending_energy == pytest.approx(cold.bending_energy, rel=1e-10)
        assert r.heading[-1] == pytest.approx(cold.heading[-1], abs=1e-9)


def test_sweep_prints_progress_to_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    gnb.sweep(S, E, [240.0, 250.0], progress=True)
    err = capsys.readouterr().err.splitlines()  # not a terminal: a line per quarter
    assert err == ["wireplan: GNB sweep  50.0 %", "wireplan: GNB sweep 100.0 %"]
    gnb.sweep(S, E, [240.0])
    assert capsys.readouterr().err == ""


def test_sweep_follows_a_branch_the_cold_start_would_leave() -> None:
    """From the winding-1 loop (turning +180°), warm starts stay on it across large steps."""
    first = gnb.solve(S, E, 300.0, winding=1)
    results = gnb.sweep(S, E, [300.0, 400.0, 600.0], guess=first)
    for r in results:
        assert r.heading[-1] - r.heading[0] == pytest.approx(math.pi, abs=1e-9)
    assert gnb.solve(S, E, 600.0).heading[-1] - S.heading == pytest.approx(-math.pi, abs=1e-9)


def test_short_wire_is_reached_by_continuation() -> None:
    """L = 1.02 × distance with a U-turn: the cold start falls back to continuation from 1.5×."""
    r = gnb.solve(S, E, 153.0)
    assert r.stable and r.length == pytest.approx(153.0)
    assert (r.x[-1], r.y[-1]) == pytest.approx((150.0, 0.0), abs=1e-9)
    e_near = gnb.sweep(S, E, [160.0, 153.0])[-1].bending_energy
    assert r.bending_energy == pytest.approx(e_near, rel=1e-8)


def test_sweep_rejects_empty_and_bad_lengths() -> None:
    with pytest.raises(ValueError, match="lengths is empty"):
        gnb.sweep(S, E, [])
    with pytest.raises(ValueError, match="length must be"):
        gnb.sweep(S, E, [240.0, -1.0])


def test_figure5_plot_is_written(tmp_path) -> None:
    results = gnb.sweep(S, E, np.arange(160.0, 501.0, 20.0))
    E_ = [r.bending_energy for r in results]
    assert np.all(np.diff(E_) < 0)  # seed fig. 5: energy falls with length
    out = gnb_plots.plot_energy_sweep(results, tmp_path / "fig5.png", reference=0.041888, title="Task 1")
    assert out.exists() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    with pytest.raises(ValueError, match="nothing to plot"):
        gnb_plots.plot_energy_sweep([], tmp_path / "x.png")
