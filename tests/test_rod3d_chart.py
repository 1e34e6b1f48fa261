"""The costate chart's conjugate points where det J does not change sign (planner/rod3d/_chart.py).

*Greenhill's double conjugate point.* A straight round rod (EI_y = EI_z = EI) twisted by a
moment M from a clamped base: the second variation of the clamped–clamped rod of length s,
ζ = η_y + i η_z, is ∫ EI|ζ'|² − M Im(ζ̄ζ') on ζ(0) = ζ(s) = 0, ∫ζ = 0; its Euler–Lagrange
problem EI ζ'' − iMζ' = c has ζ = A + Bσ + C e^{ikσ} (k = M/EI) and is singular when
s(1 + e^{iks}) = 2(e^{iks} − 1)/(ik), i.e. x = tan x with x = ks/2: the first conjugate point
is at **s* = 2 × 4.4934 EI/M** (the next at 2 × 7.7253 EI/M). ζ is complex: its real and imaginary parts are two
independent Jacobi fields (the two transverse directions, turned into each other by the rod's
symmetry about its axis), so the point is double: det J touches zero without a sign change
(and J of a straight rod has an identically zero axial row and column besides, det J ≡ 0).
A strip (EI_y ≠ EI_z) splits it into two simple points, which move apart with the anisotropy;
a chart fine enough to separate them by sign changes locates them independently.

*Against solve's second variation.* The chart's verdict (Bretl & McCarthy) and solve's
(the constrained Rayleigh quotient) are independent routes to the same stability: they agree
on families crossing the threshold — the twisted straight rod (round: M L/EI = 8.9868;
a strip later), the pure-bending arc of a round wire turning α (it flips out of its plane at
α = 2π) and the same arc twisted.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner import rod3d
from planner.rod3d import Pose3

L, EI, GJ = 100.0, 1.0e3, 0.7e3
ROOTS = (4.493409457909064, 7.725251836937707)  # tan x = x, the first positive roots
X1 = ROOTS[0]
START = Pose3(np.array([1.0, 2.0, 3.0]), Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix())


def _chart(a: list[float], EI_y: float = EI, steps: int = rod3d.DEFAULT_CHART_STEPS) -> rod3d.Rod3DChart:
    return rod3d.from_costates(START, a, L, EI_y=EI_y, EI_z=EI, GJ=GJ, steps=steps)


@pytest.mark.parametrize("M", [9.5, 12.0, 16.0])
def test_the_twisted_round_rod_has_a_double_conjugate_point_at_greenhill(M: float) -> None:
    chart = _chart([M, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert np.abs(chart.det_j).max() <= 1e-12  # straight: det J vanishes identically
    assert not chart.stable and chart.stability_margin == -1.0
    expected = [2.0 * x / M * L for x in ROOTS if 2.0 * x < M for _ in range(2)]  # M is M L/EI
    assert chart.conjugate_points == pytest.approx(expected, rel=1e-8)
    inner = chart.reduced_det[chart.s >= 0.05 * L]
    assert np.all(inner > 0.0) or np.all(inner < 0.0)  # no sign change: a sign test misses it


@pytest.mark.parametrize("split", [1e-3, 1e-2, 0.2])
def test_a_strip_splits_it_into_two_simple_points_found_within_one_step(split: float) -> None:
    a = [12.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    chart = _chart(a, EI_y=EI * (1.0 + split))
    fine = _chart(a, EI_y=EI * (1.0 + split), steps=1 << 16)  # steps shorter than the split
    inner = fine.reduced_det[fine.s >= 0.05 * L]
    assert np.count_nonzero(np.sign(inner[1:]) != np.sign(inner[:-1])) == 2
    assert len(chart.conjugate_points) == 2 and chart.conjugate_points[1] > chart.conjugate_points[0]
    assert chart.conjugate_points == pytest.approx(fine.conjugate_points, rel=1e-8)
    assert chart.conjugate_points[0] == pytest.approx(2.0 * X1 / 12.0 * L, rel=2 * split)


FAMILIES = [
    *[("twisted straight round rod", [M, 0, 0, 0, 0, 0], EI) for M in (7.0, 8.5, 9.5, 11.0)],
    *[("twisted straight strip", [M, 0, 0, 0, 0, 0], 1.2 * EI) for M in (8.5, 9.5, 11.0)],
    *[("pure-bending arc", [0, 0, alpha, 0, 0, 0], EI) for alpha in (5.5, 6.0, 6.6, 7.0)],
    *[("twisted arc", [0.8, 0, alpha, 0, 0, 0], EI) for alpha in (5.5, 6.0, 6.6, 7.0)],
]


@pytest.mark.parametrize(("family", "a", "EI_y"), FAMILIES)
def test_the_chart_and_the_second_variation_agree_across_the_threshold(
    family: str, a: list[float], EI_y: float
) -> None:
    chart = _chart([float(v) for v in a], EI_y=EI_y)
    r = rod3d.solve(START, chart.end, L, EI_y=EI_y, EI_z=EI, GJ=GJ, guess=chart)
    assert r.elastic_energy == pytest.approx(chart.elastic_energy, rel=1e-9)  # the chart's own equilibrium
    assert r.stability_verdict in ("stable", "unstable")
    assert chart.stable == (r.stability_verdict == "stable")


def test_the_families_cross_the_threshold_where_the_closed_forms_say() -> None:
    assert [_chart([M, 0, 0, 0, 0, 0]).stable for M in (8.9, 9.1)] == [True, False]  # 2 × 4.4934
    arcs = [_chart([0, 0, alpha, 0, 0, 0]) for alpha in (6.2, 6.4)]
    assert [c.stable for c in arcs] == [True, False]  # 2π
    assert arcs[1].conjugate_points == pytest.approx([2.0 * np.pi / 6.4 * L], rel=1e-6)
