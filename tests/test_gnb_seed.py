"""GNB on the seed's tasks (seed 000, Tables 1–2, fig. 5), convergence order in the number of
elements, branch selection, and stable/unstable equilibria cross-checked by the shooting
reference's conjugate-point test.

Seed poses (its angles are clockwise; ours CCW): Task 1 (0,0) heading +90°, (150,0) heading
−90°; Task 2 the same points with ±60°; Task 3 (0,0) and (150,150), both 60°.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import rod_shooting as rs

from planner import gnb
from planner.geometry import Curve, Pose

T1 = (Pose.from_degrees(0, 0, 90), Pose.from_degrees(150, 0, -90))
T2 = (Pose.from_degrees(0, 0, 60), Pose.from_degrees(150, 0, -60))
T3 = (Pose.from_degrees(0, 0, 60), Pose.from_degrees(150, 150, 60))
E0 = (2 / 150) ** 2 * math.pi * 75  # semicircle of diameter 150: 0.041888
HORN = 0.913893  # Horn's closed form, curve of least energy / E0


@pytest.mark.parametrize("L,printed", [(230, 0.043024), (240, 0.041181), (410, 0.037927)])
def test_table1_quality(L: float, printed: float) -> None:
    assert round(gnb.solve(*T1, L).bending_energy, 6) == printed


def test_table1_reduced_quality_of_gnb230_is_misprinted() -> None:
    """The seed's reduced quality is its printed quality / 0.041888 for GNB 240 and 410, but
    for GNB 230 it prints 1.04475 where 0.043024 / 0.041888 = 1.02712: we keep 1.02712."""
    assert round(0.041181 / 0.041888, 5) == 0.98312 and round(0.037927 / 0.041888, 5) == 0.90544
    r230 = gnb.solve(*T1, 230).bending_energy / 0.041888
    assert round(r230, 5) == 1.02712
    assert abs(r230 - 1.04475) > 0.01


@pytest.mark.parametrize("L,printed", [(170, 0.0303), (181, 0.0242), (190, 0.0243)])
def test_table2_quality(L: float, printed: float) -> None:
    assert round(gnb.solve(*T2, L).bending_energy, 4) == printed


@pytest.mark.parametrize("task,radius", [(T1, 75.0), (T2, 150 / math.sqrt(3))])
def test_length_of_the_ideal_arc_gives_the_arc(task: tuple[Pose, Pose], radius: float) -> None:
    turning = abs(task[1].heading - task[0].heading)
    w = gnb.solve(*task, radius * turning)
    np.testing.assert_allclose(w.curvature, -1 / radius, rtol=1e-7)
    assert w.bending_energy == pytest.approx(turning / radius, rel=1e-9)
    assert np.max(np.abs(w.force)) < 1e-9


def test_figure5_plateau_matches_horn() -> None:
    """Seed: E is almost flat for 310 < L < 340, 0.03828 at L = 320, reduced 0.9138 ≈ Horn.

    Computed: the flattest point (|dE/dL| smallest) is at L ≈ 330 with E/E0 = 0.91389, Horn's
    closed-form 0.913893 (the seed prints both 0.913893 and, later, 0.91383)."""
    Ls = np.arange(300.0, 361.0, 5.0)
    E = np.array([r.bending_energy for r in gnb.sweep(*T1, Ls)])
    assert round(float(E[Ls == 320][0]), 5) == 0.03828
    slope = np.abs(np.gradient(E, Ls))
    flat = int(np.argmin(slope))
    assert 310 <= Ls[flat] <= 340
    assert slope[flat] < 1e-7 < slope[0] / 10
    assert E[flat] / E0 == pytest.approx(HORN, abs=2e-5)


def _errors(task: tuple[Pose, Pose], L: float, counts: list[int]) -> np.ndarray:
    s, e = task
    ref = rs.solve_clamped((s.x, s.y, s.heading), (e.x, e.y, e.heading), L)
    return np.array([abs(gnb.solve(s, e, L, elements=n).bending_energy - ref.quality) / ref.quality for n in counts])


@pytest.mark.parametrize("task,L", [(T1, 320.0), (T3, 294.0)])
def test_fourth_order_convergence_in_elements(task: tuple[Pose, Pose], L: float) -> None:
    counts = [16, 32, 64]
    err = _errors(task, L, counts)
    order = np.log2(err[:-1] / err[1:])
    assert np.all((order > 3.8) & (order < 4.2)), order
    assert gnb.DEFAULT_ELEMENTS == 128


@pytest.mark.parametrize("task,L", [(T1, 230), (T1, 240), (T1, 410), (T2, 170), (T2, 181), (T2, 190), (T3, 294)])
def test_default_guess_finds_lowest_energy_branch(task: tuple[Pose, Pose], L: float) -> None:
    s, e = task
    w = gnb.solve(s, e, L)
    assert w.stable
    others = []
    for winding in (-1, 1):
        try:
            others.append(gnb.solve(s, e, L, winding=winding).bending_energy)
        except gnb.ConvergenceError:
            pass
    ref = rs.solve_clamped((s.x, s.y, s.heading), (e.x, e.y, e.heading), L, end_theta=w.heading[-1])
    others.append(ref.quality)  # the reference's own multi-start minimum
    assert others and w.bending_energy <= min(others) * (1 + 1e-7)


def _s_shape(amplitude: float) -> Curve:
    """Heading θ = a (sin 3πσ − sin πσ / 3): zero at both ends, zero mean — an S."""
    sig = np.linspace(0.0, 1.0, 201)
    th = amplitude * (np.sin(3 * np.pi * sig) - np.sin(np.pi * sig) / 3)
    k = amplitude * np.pi * (3 * np.cos(3 * np.pi * sig) - np.cos(np.pi * sig) / 3)
    return Curve(s=sig, x=np.cumsum(np.cos(th)) / 200, y=np.cumsum(np.sin(th)) / 200, heading=th, curvature=k)


def test_stable_bump_and_unstable_s_between_aligned_clamps() -> None:
    """Clamps 100 apart, both heading 0, L = 150: the symmetric bump (default) is stable, the
    S (second buckling mode, reached from an S-shaped guess) is unstable — as the shooting
    reference's conjugate-point test says for each of its own solutions."""
    s, e, L = Pose(0, 0, 0), Pose(100, 0, 0), 150.0
    bump = gnb.solve(s, e, L)
    s_mode = gnb.solve(s, e, L, guess=_s_shape(1.2), elements=256)
    assert bump.stable and bump.stability_margin > 10
    assert s_mode.stable is False and s_mode.stability_margin < -10
    assert s_mode.bending_energy > bump.bending_energy
    ref_bump = rs.solve_clamped((0, 0, 0), (100, 0, 0), L, end_theta=0.0)
    ref_s = rs.solve_clamped(
        (0, 0, 0), (100, 0, 0), L, end_theta=0.0, guess=(-s_mode.moment, -s_mode.force[0], -s_mode.force[1])
    )
    assert ref_bump.stable and not ref_s.stable
    assert bump.bending_energy == pytest.approx(ref_bump.quality, rel=1e-7)
    assert s_mode.bending_energy == pytest.approx(ref_s.quality, rel=1e-7)
    # the S is symmetric about the mid-point in heading, the bump antisymmetric
    np.testing.assert_allclose(s_mode.heading, s_mode.heading[::-1], atol=1e-7)
    np.testing.assert_allclose(bump.heading, -bump.heading[::-1], atol=1e-7)


def test_stability_margin_changes_sign_through_the_s_branch() -> None:
    """Along the S branch, shortening the wire at fixed clamps keeps it unstable; the verdict
    and the conjugate-point test agree at each step."""
    s, e = Pose(0, 0, 0), Pose(100, 0, 0)
    w = gnb.solve(s, e, 150.0, guess=_s_shape(1.2), elements=256)
    for L in (140.0, 125.0):
        w = gnb.solve(s, e, L, guess=w)
        ref = rs.solve_clamped((0, 0, 0), (100, 0, 0), L, end_theta=0.0, guess=(-w.moment, -w.force[0], -w.force[1]))
        assert w.bending_energy == pytest.approx(ref.quality, rel=1e-7)
        assert w.stable is ref.stable is False
